// clshade/io.hpp - G-buffer and image files (OpenEXR, PNG), read and written with
// OpenImageIO behind this interface (OIIO never appears in a public header).
//
// File names and channel names follow docs/formats.md. Errors name the file, the channel
// and, for bad pixel values, the first bad pixel (x, y) in scanline order.
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <clshade/error.hpp>
#include <clshade/gbuffer.hpp>
#include <clshade/image.hpp>
#include <clshade/output.hpp>

namespace clshade {

/// A value in a file is invalid. `path()` is the field or channel inside the file
/// (`lights[2].inner_angle`, `N.X`; empty for a whole-file problem such as a JSON
/// syntax error); `file()` the file as it was named; what() reads
/// "<file>: <path>: <message>".
class FileValidationError : public ValidationError {
public:
    FileValidationError(std::string file, std::string path, std::string message);
    const std::string& file() const noexcept { return file_; }
    /// The message without the file and path prefixes.
    const std::string& message() const noexcept { return message_; }
    const char* what() const noexcept override { return full_.c_str(); }

private:
    std::string file_, message_, full_;
};

// --- G-buffers ---------------------------------------------------------------------

struct GBufferReadOptions {
    /// Material indices must be below this (the scene's material count); 0: not checked.
    std::size_t material_count = 0;
    /// false: the first bad pixel (NaN/Inf, bad material index) throws. true: every bad
    /// pixel becomes background and is listed in the report instead.
    bool lenient = false;
    /// The layer to read (`ViewLayer` for `ViewLayer.Position.X`; in a multi-part file a
    /// part name can be the layer). Empty: the only layer that holds a position; with
    /// more than one the read fails, listing them.
    std::string layer;
    /// How the renderer wrote the positions of a G-buffer with alpha (resolve_positions):
    /// Stored (from one sample: Cycles, Arnold, RenderMan, V-Ray) or Filtered
    /// (premultiplied by the coverage like the colour passes).
    Positions positions = Positions::Stored;

    /// Defaults of the size limits: 16384 pixels a side (as `clshade render`), 2^26
    /// pixels in all (8192 x 8192, about 2.3 GB while read).
    static constexpr int kDefaultMaxSide = 16384;
    static constexpr std::uint64_t kDefaultMaxPixels = std::uint64_t(1) << 26;
    /// A file whose header claims more is an IoError before anything is allocated.
    int max_side = kDefaultMaxSide;
    std::uint64_t max_pixels = kDefaultMaxPixels;

    /// Called once the header has passed the limits and the file's last chunk has been
    /// decoded (a truncated file fails before), just before the frame's buffers are
    /// allocated, with their size in bytes (gbuffer_bytes). A batch reader may wait
    /// here for memory, or throw to refuse the frame.
    std::function<void(int width, int height, std::size_t bytes)> before_allocate;
    /// Called before each strip of rows is decoded (64 rows, or the whole chunks or tile
    /// rows nearest it: 256 for DWAB). A batch reader may wait here while a kernel runs,
    /// so that the decode (OpenEXR's threads) does not take the kernel's cores; or throw
    /// to stop the read.
    std::function<void()> between_strips;
};

/// The bytes a width x height GBuffer holds (a read takes up to twice as much while
/// it decodes).
std::size_t gbuffer_bytes(int width, int height, bool with_material = true, bool with_coverage = false,
                          int extra_planes = 0);

/// One bad pixel: (x, y) from the top-left, the channel as named in the file.
struct GBufferIssue {
    int x = 0;
    int y = 0;
    std::string channel;
    std::string what; ///< e.g. "NaN", "inf", "material index 7 out of range [0, 2)"
};

/// One channel the reader took, and what for.
struct GBufferChannelUse {
    std::string role;    ///< "position.x" .. "normal.z", "material", "mask", "alpha", "kd.r" .. "ks.b"
    std::string channel; ///< as named in the file (multi-part: qualified by the part, see read_gbuffer_exr)
    int part = 0;        ///< the part (subimage) it came from
    std::string type;    ///< "half", "float", "uint"
};

/// Data channels of one part that its codec compresses lossily: OpenEXR's DWAA and DWAB
/// quantise channels named `*.R`, `*.G`, `*.B` or `*.Y` (half or float), B44 and B44A
/// every half channel. Position, normal and colour channels only.
struct GBufferLossyChannels {
    std::string codec;                 ///< "dwaa", "dwab", "b44", "b44a"
    int part = 0;                      ///< the part (subimage)
    std::vector<std::string> channels; ///< as named in the file (GBufferChannelUse::channel)
    /// "<file>: ViewLayer.Position.Y, ViewLayer.Normal.Y come through the lossy dwaa
    /// codec: ..." (what `clshade shade` prints).
    std::string warning(const std::string& file) const;
};

struct GBufferReadReport {
    /// The file's channels that were used, in the order P.xyz, N.xyz, material, mask,
    /// alpha (the last three empty when absent).
    std::vector<std::string> channels;
    /// Every channel taken and its role (position, normal, then the optional ones present).
    std::vector<GBufferChannelUse> taken;
    std::string layer;            ///< the layer read ("" for unlayered names)
    int parts = 1;                ///< parts (subimages) in the file
    bool half = false;            ///< position or normal stored as half
    std::size_t bad_pixels = 0;   ///< lenient mode: how many pixels were made background
    std::vector<GBufferIssue> issues; ///< the first kMaxIssues of them, scanline order
    static constexpr std::size_t kMaxIssues = 100;
    /// With alpha: how the positions were read (GBufferReadOptions::positions) and
    /// what resolve_positions did (estimated, left out); all 0 without alpha.
    Positions positions = Positions::Stored;
    PositionRepair repair;
    /// Parts whose codec is lossy for some position, normal or colour channel.
    std::vector<GBufferLossyChannels> lossy;
    /// The header attributes of the part holding the position (frame, camera matrices,
    /// renderer metadata), for OutputOptions::header: every EXR output keeps them.
    std::shared_ptr<const InputHeader> header;
};

/// Reads a G-buffer from an OpenEXR file (half or float channels; see docs/formats.md for the
/// accepted channel names; a Blender material index pass `*.IndexMA.X` is accepted as
/// `material`, `A`, `alpha` or the layer's `Combined.A` / `A` as alpha, `DiffCol` / `kd`
/// and `GlossCol` / `ks` as per-pixel colours). Throws IoError for a missing,
/// unreadable, truncated or non-EXR file and FileValidationError for missing channels
/// or bad pixel values. The data window is the image; its origin and the display
/// window are kept (GBuffer::origin_x, origin_y, display). Only a regular file is
/// opened (a FIFO or a device is an IoError, not a wait). The passes are looked for
/// across all parts of a multi-part file: a part's name stands for a missing layer or
/// pass prefix (`X` in part `ViewLayer.Position`, `Position.X` in part `ViewLayer`;
/// a name with a layer already, `ViewLayer.Position.X`, is kept). When more than one
/// layer holds a position and options.layer is empty, the error lists the layers; a
/// missing channel's error lists every part's channels. Only the channels used are
/// decoded. With alpha, the positions are then resolved (resolve_positions with
/// options.positions; the report says how many were estimated or left out), and parts
/// whose codec is lossy for the data channels taken are listed (report->lossy; not an
/// error). An image above options' size limits, or whose last chunk is missing
/// (truncated), fails before its buffers are allocated; the limits apply to every
/// part's data window, checked on the headers before OpenEXR opens the file.
///
/// `kept`, when given, receives every channel of every part as stored (what
/// read_input_channels gives, for OutputOptions::keep) from the same decode of the
/// file: each chunk is decompressed once, and the G-buffer's channels are taken from
/// it. Deep parts are then an IoError, and options.max_pixels applies to all parts
/// together; before_allocate's bytes include the kept pixels.
GBuffer read_gbuffer_exr(const std::string& path, const GBufferReadOptions& options = {},
                         GBufferReadReport* report = nullptr, std::shared_ptr<const InputChannels>* kept = nullptr);

struct GBufferWriteOptions {
    bool half = false; ///< position and normal as half instead of float
};

/// Writes channels P.X P.Y P.Z N.X N.Y N.Z (float or half), `material` (32-bit
/// unsigned) when the G-buffer has materials, `mask` (float) when it has coverage,
/// `A` (alpha), `kd.R/G/B` and `ks.R/G/B` (float) when it has those, and the data
/// window at (origin_x, origin_y) with the display window: read_gbuffer_exr reads it back.
/// Atomic, like write_image.
void write_gbuffer_exr(const std::string& path, const GBuffer& gbuffer,
                       const GBufferWriteOptions& options = {});

// --- Images ------------------------------------------------------------------------

/// Writes `.exr` (linear RGB, plus A where the image has alpha, premultiplied; float or
/// half; options' codec; options' layers and kept input channels) or `.png` (sRGB 8-bit
/// after options.exposure; RGBA with straight alpha where the image has alpha), chosen
/// by the extension (case-insensitive); anything else is a ValidationError, as are
/// layers or kept channels with PNG. Both windows are written: an EXR's data window is
/// the image's (origin_x, origin_y, width, height), its display window
/// image.display_window(); a PNG covers the display window, pixels outside the data
/// window transparent (with alpha) or black. The file is written whole or not at all:
/// into a temporary file in the same directory, renamed over `path` at the end; on
/// failure the temporary is removed and an existing `path` is left as it was. IoError
/// names `path`.
void write_image(const std::string& path, const Image& image, const OutputOptions& options);
/// The same with the defaults (float, zip, no layers).
void write_image(const std::string& path, const Image& image);

/// Removes the temporaries that the atomic writers left next to these outputs when
/// their process died mid-write (".<name>.tmp-<pid>-<n>-<random><ext>" of a pid that
/// no longer runs on this machine); returns how many. One directory scan per
/// directory. A batch calls it with every output it will write.
std::size_t remove_stale_temporaries(const std::vector<std::string>& outputs);

/// Reads an image as linear float RGB: float/half files as stored, 8-bit files decoded
/// from sRGB. Grey is replicated, alpha dropped.
Image read_image(const std::string& path);

/// Reads an 8-bit image's RGB bytes as stored (no decoding): 3 * width * height bytes.
std::vector<std::uint8_t> read_image8(const std::string& path, int& width, int& height);

} // namespace clshade
