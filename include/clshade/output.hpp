// clshade/output.hpp - what an output file holds: its codec and sample type, the
// extra layers (split outputs), and the input's channels kept beside the result.
//
// write_image (io.hpp) takes an OutputOptions; `clshade shade`'s output flags map
// one to one onto it (--half, --compression, --exposure, --keep-channels, --layer-name).
#pragma once
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include <clshade/image.hpp>

namespace clshade {

/// The OpenEXR codecs (every one OpenEXR 3.1 has). Lossless: None, Rle, Zips, Zip,
/// Piz; Pxr24 is lossless for half (rounds float to 24 bits); B44, B44a, Dwaa and Dwab
/// are lossy for half (B44/B44a store float channels uncompressed).
enum class Compression { None, Rle, Zips, Zip, Piz, Pxr24, B44, B44a, Dwaa, Dwab };
/// "none", "rle", "zips", "zip", "piz", "pxr24", "b44", "b44a", "dwaa", "dwab".
const char* to_string(Compression c) noexcept;
std::vector<Compression> all_compressions();
/// The codec named `name` (as to_string writes it); throws ValidationError listing the
/// names for anything else.
Compression parse_compression(const std::string& name);
/// Whether a round trip keeps every bit of a channel of this type (`half`: a half
/// channel; otherwise float or uint).
bool is_lossless(Compression c, bool half) noexcept;

/// One extra RGB layer of an output: channels `<name>.R`, `<name>.G`, `<name>.B`
/// ("diffuse", "light.key"). Its image has the size and windows of the result.
struct Layer {
    std::string name;
    Image image;
};

/// Split outputs (AOVs, docs/model.md "Split outputs"): the layers one shading pass
/// writes besides the beauty. They add up to the beauty before fog:
/// ambient + diffuse + specular = ambient + sum_j light_j. Background pixels are 0.
struct AovRequest {
    bool ambient = false;  ///< layer "ambient": ka Ia
    bool diffuse = false;  ///< layer "diffuse": kd sum_j w_j I_j max(n.L_j, 0)
    bool specular = false; ///< layer "specular": ks sum_j w_j I_j spec_j
    /// Layers "light.<name>" (light_name): one light's diffuse + specular; indices into
    /// Scene::lights, each once, none of them ambient.
    std::vector<std::size_t> lights;
    /// The kernel stores the layers as half (IEEE binary16, rounded to nearest even)
    /// instead of float: half the bytes it writes (10 layers at 1080p: 124 MB instead
    /// of 249 MB), for outputs written with OutputOptions::half (`--half`), which
    /// round to the same half values: such a file is bit-identical either way. The
    /// layers returned still hold float, each value that half exactly: relative error
    /// at most 2^-11 (4.9e-4) against float layers for values from 2^-14 (6.1e-5) to
    /// 65504, an absolute error at most 2^-25 (3e-8) below 2^-14, and Inf from 65520 up.
    bool half = false;
    bool any() const { return ambient || diffuse || specular || !lights.empty(); }
    std::size_t count() const { return std::size_t(ambient) + diffuse + specular + lights.size(); }
};

struct Scene;
/// The layer names of `request` in the order the engine returns them: "ambient",
/// "diffuse", "specular" (those asked for), then "light.<light_name>" per light asked
/// for, in request order.
std::vector<std::string> aov_layer_names(const Scene& scene, const AovRequest& request);
/// Throws ValidationError (field "aovs.lights[k]") for a light index out of range, an
/// ambient light, or a light asked for twice.
void validate(const AovRequest& request, const Scene& scene);

/// Every channel, part and header attribute of an OpenEXR input, as stored (sample
/// types kept, pixels not converted), read once to be written again beside a result
/// (OutputOptions::keep). Opaque: OpenImageIO stays out of public headers.
class InputChannels {
public:
    struct Data;
    explicit InputChannels(std::shared_ptr<const Data> d) : d_(std::move(d)) {}
    const std::string& path() const;
    int parts() const;
    /// Channel names of every part, in file order (part after part).
    std::vector<std::string> channel_names() const;
    /// The data and display windows of part `part`.
    Window data_window(int part = 0) const;
    Window display_window(int part = 0) const;
    const Data& data() const { return *d_; }

private:
    std::shared_ptr<const Data> d_;
};

/// Reads every part and channel of `path` natively. IoError for a missing, unreadable
/// or non-EXR file (it names the file); the same size limits as the G-buffer reader.
std::shared_ptr<const InputChannels> read_input_channels(const std::string& path);

struct OutputOptions {
    /// EXR: the result and its layers as half instead of float (kept channels keep
    /// their own types).
    bool half = false;
    Compression compression = Compression::Zip; ///< EXR codec of every part written
    /// PNG: the image is scaled by 2^exposure (stops) before the sRGB encode; EXR
    /// ignores it (linear data is written as shaded).
    double exposure = 0.0;
    /// EXR only: extra layers (split outputs), beside R,G,B(,A).
    std::vector<Layer> layers;
    /// EXR only: when set, the output holds every channel and header attribute of this
    /// input, its windows, and the result as layer `layer_name` (`relit.R/G/B(/A)`,
    /// plus `layers`). A single-part input gives one part; a multi-part input keeps its
    /// parts and gains one named `layer_name`. The result must have the size of the
    /// input's (first part's) data window.
    std::shared_ptr<const InputChannels> keep;
    std::string layer_name = "relit";
};

} // namespace clshade
