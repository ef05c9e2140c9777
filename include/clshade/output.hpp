// clshade/output.hpp - what an output file holds: its codec and sample type, the
// extra layers (split outputs), and the input's channels kept beside the result.
//
// write_image (io.hpp) takes an OutputOptions; `clshade shade`'s output flags map
// one to one onto it (--half, --compression, --exposure, --keep-channels, --layer-name,
// --layer-model, --lossy-data). validate(OutputOptions, ...) checks them before shading.
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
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

/// How a layer stores its samples (its sample format).
enum class LayerFormat : std::uint8_t {
    Float, ///< 32-bit float: Layer::image.rgb
    Half,  ///< IEEE binary16: Layer::half_rgb
};
/// "float", "half".
const char* to_string(LayerFormat f) noexcept;

/// One extra RGB layer of an output: channels `<name>.R`, `<name>.G`, `<name>.B`
/// ("diffuse", "light.key"). Its image has the size and windows of the result.
///
/// A float layer holds its samples in image.rgb. A half layer (the engine's with
/// AovRequest::half) holds them in half_rgb, as the kernel stored them, and image.rgb
/// is empty (image still gives the size and windows); written to an EXR with
/// OutputOptions::half its bits go to the file as they are, and to a float EXR each
/// becomes the float of the same value. float_image() reads either as float.
struct Layer {
    std::string name;
    Image image;
    LayerFormat format = LayerFormat::Float;
    /// Half layers: 3 * padded_pixels(image.pixel_count()) halves' bits, interleaved
    /// RGB like Image::rgb; empty for a float layer.
    AlignedVector<std::uint16_t> half_rgb;

    bool is_half() const noexcept { return format == LayerFormat::Half; }
    /// Sample c (0 R, 1 G, 2 B) of pixel i (row-major) as float, exactly.
    float value(std::size_t i, int c) const;
    /// The layer as a float Image with its windows: image itself for a float layer, the
    /// halves converted (exactly) for a half layer.
    Image float_image() const;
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
    /// layers returned are half layers (LayerFormat::Half, Layer::half_rgb), handed to
    /// the writer as the kernel stored them: relative error at most 2^-11 (4.9e-4)
    /// against float layers for values from 2^-14 (6.1e-5) to 65504, an absolute error
    /// at most 2^-25 (3e-8) below 2^-14, and Inf from 65520 up.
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

/// The header attributes of an input that an output keeps (OutputOptions::header):
/// every attribute of the part the G-buffer was read from but those derived from the
/// file's layout or codec (compression, part name and type, tiles, line order, chunk
/// count, version, views, OpenImageIO's own `oiio:*`). Opaque, like InputChannels.
class InputHeader {
public:
    struct Data;
    explicit InputHeader(std::shared_ptr<const Data> d) : d_(std::move(d)) {}
    /// The names of the attributes kept, in file order.
    std::vector<std::string> names() const;
    const Data& data() const { return *d_; }

private:
    std::shared_ptr<const Data> d_;
};

/// The header attributes kept from part `part` of the OpenEXR file `path` (what
/// read_gbuffer_exr gives in GBufferReadReport::header for the part holding the
/// position). IoError for a missing or unreadable file or a part it does not have.
std::shared_ptr<const InputHeader> read_input_header(const std::string& path, int part = 0);

/// How an EXR names the result and its layers (docs/formats.md "Layers and passes").
/// Blender reads a channel `A.B.C` as layer A, pass B, channel C; Nuke takes what is
/// before the last dot as the layer.
enum class LayerModel {
    /// Passes of the input's view layer (the default): with kept channels the result is
    /// `<view>.Relit.R/G/B(/A)` and each layer `<view>.Relit_<pass>.R/G/B` (`Relit_diffuse`,
    /// `Relit_key` for light "key", as Cycles names its light groups `Combined_<group>`),
    /// where `<view>` is the view layer the G-buffer was read from (none: no prefix);
    /// without kept channels the result is `R G B (A)` (Blender: the Combined pass of the
    /// unnamed layer) and each layer `Relit_<pass>.R/G/B` beside it.
    ViewLayer,
    /// Layers of their own: the result `relit.R/G/B(/A)` (kept channels; else `R G B (A)`),
    /// the layers under their own names (`diffuse.R/G/B`, `light.key.R/G/B`).
    Flat,
};
/// "view-layer", "flat".
const char* to_string(LayerModel m) noexcept;
/// The model named `name`; ValidationError (field "layer_model") listing the names otherwise.
LayerModel parse_layer_model(const std::string& name);

struct OutputOptions {
    /// EXR: the result and its layers as half instead of float (kept channels keep
    /// their own types). An error with a PNG output.
    bool half = false;
    /// EXR codec of every part written; unset: zip. Kept channels are never re-encoded
    /// lossily (see lossy_data). Set with a PNG output: an error.
    std::optional<Compression> compression;
    /// Display outputs (every format but EXR: PNG, TIFF, JPEG, DPX, ...): the image is
    /// scaled by 2^exposure (stops, in [-64, 64]) before the display encode. Non-zero
    /// with an EXR output: an error (EXR holds the linear values as shaded).
    double exposure = 0.0;
    /// Display outputs: bits per channel; 0: the format's default (8; DPX 10). PNG and
    /// TIFF take 8 or 16, JPEG 8, DPX 8, 10, 12 or 16 (output_formats()). An error with EXR.
    int bits = 0;
    /// JPEG only: quality 1 to 100; 0: the default, 95.
    int quality = 0;
    /// TIFF only: the codec, "none", "lzw", "zip" or "packbits"; empty: zip.
    std::string tiff_compression;
    /// Display outputs: colour management with OpenColorIO (docs/color.md). The config
    /// file; empty: the environment's $OCIO, and without it no config: the fixed sRGB
    /// curve of docs/model.md (to_srgb8). With a config the image goes from
    /// `input_space` (empty: the config's scene_linear role) through the view transform
    /// of `display` and `view` (empty: the config's default display, and its default
    /// view), with the looks `look` ("" : the view's own) in place of the view's.
    /// display, view, look or input_space given without a config (and no $OCIO): an
    /// error. Every one of them with an EXR output: an error.
    std::string ocio_config;
    std::string display;
    std::string view;
    std::string look;
    std::string input_space;
    /// EXR only: extra layers (split outputs), beside R,G,B(,A), named as layer_model says.
    std::vector<Layer> layers;
    /// EXR only: when set, the output holds every channel and header attribute of this
    /// input, its windows, and the result (layer_model). A single-part input gives one
    /// part; a multi-part input keeps its parts and gains one for the result. With a
    /// codec that is lossy for some kept channel (is_lossless) and without lossy_data,
    /// the kept parts are written with zip and the result in a part of its own with the
    /// codec. The result must have the size of the input's (first part's) data window.
    std::shared_ptr<const InputChannels> keep;
    /// The result's name: with LayerModel::ViewLayer its pass (and the prefix of its
    /// layers' passes), default "Relit"; with Flat its layer (kept channels only),
    /// default "relit". Letters, digits, `_` and `-`, at most 63 (Blender's longest pass
    /// name); empty: the default.
    std::string layer_name;
    std::optional<LayerModel> layer_model; ///< unset: LayerModel::ViewLayer
    /// The view layer the G-buffer was read from (GBufferReadReport::layer; "" for none),
    /// the prefix of the result's passes with kept channels. Unset: the one layer of
    /// `keep` that holds a position (`<view>.Position.X` or `<view>.P.X`).
    std::optional<std::string> view_layer;
    /// The input's header attributes (GBufferReadReport::header), written into an EXR
    /// output without kept channels (kept channels bring their own).
    std::shared_ptr<const InputHeader> header;
    /// With kept channels and a codec lossy for some of them: every part takes the
    /// codec, the kept data passes included (--lossy-data).
    bool lossy_data = false;
};

/// The channels of the result and of layers named `layer_names`, as an EXR written with
/// `options` holds them (in that order: R, G, B, A when `alpha`, then each layer's R, G,
/// B). ValidationError where the names cannot be made (see validate).
std::vector<std::string> output_channel_names(const OutputOptions& options, bool alpha,
                                              const std::vector<std::string>& layer_names);

/// What one output format takes: the file name extensions (lower case, with the dot),
/// the bits per channel (the first is the default), and which of quality, codec and
/// alpha apply. EXR is listed first (linear float; every other format is a display
/// output, docs/formats.md section 4).
struct OutputFormat {
    std::string name;                ///< "openexr", "png", "tiff", "jpeg", "dpx", ...
    std::vector<std::string> extensions;
    std::vector<int> bits;           ///< display formats; empty for EXR
    bool quality = false;            ///< OutputOptions::quality applies
    bool compression = false;        ///< EXR: compression; TIFF: tiff_compression
    bool alpha = false;              ///< stores straight alpha (else the colour over black)
};
/// The formats this build writes (OpenImageIO's writers that are present).
const std::vector<OutputFormat>& output_formats();
/// The format of `path`'s extension (any case); nullptr for one no format has.
const OutputFormat* output_format_of(const std::string& path);
/// ".exr, .png, .tif, ..." for messages; display_only: without ".exr".
std::string output_extension_list(bool display_only = false);

/// Checks before anything is shaded that `options` fit an output at `path` (by its
/// extension) whose split outputs are `layer_names` (aov_layer_names) and that keeps the
/// input's channels when `keeps_channels`: an option that applies only to the other
/// format is an error (half, compression, layers, kept channels, layer_name,
/// layer_model and lossy_data with a display format; a non-zero exposure, bits,
/// quality and the OpenColorIO options with .exr; quality but with JPEG, compression
/// but with EXR and TIFF); bits the format has; the OpenColorIO config readable and
/// display, view, looks and input_space in it; exposure in
/// [-64, 64]; layer_name's characters and length; the output's channel names distinct
/// (a layer_name or light whose name another output takes) and valid Blender passes
/// (63 characters at most); with options.keep, no result channel in a layer or pass the
/// input has already (`--layer-name P` beside `P.X`). ValidationError naming the field.
void validate(const OutputOptions& options, const std::string& path, const std::vector<std::string>& layer_names,
              bool keeps_channels);
/// The same for options.layers and options.keep as they are (write_image calls it).
void validate(const OutputOptions& options, const std::string& path);

} // namespace clshade
