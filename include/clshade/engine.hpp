// clshade/engine.hpp - the OpenCL engine: device choice, specialised programs, shading.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <clshade/gbuffer.hpp>
#include <clshade/image.hpp>
#include <clshade/mesh.hpp>
#include <clshade/output.hpp>
#include <clshade/scene.hpp>

namespace clshade {

/// Named precision modes: each is a measured trade of error for run time
/// (docs/performance.md, "Precision modes").
enum class Precision : std::uint8_t {
    Precise, ///< accurate math, camera-relative extended-precision positions (default)
    Native,  ///< OpenCL native_* builtins (rsqrt, divide, powr) where they apply
    Half,    ///< precise math on a half-precision G-buffer (positions and normals)
    Oct16,   ///< precise math, float positions, octahedral 2x16-bit unit normals
};
const char* to_string(Precision p) noexcept;
/// "precise", "native", "half", "oct16"; throws ValidationError otherwise ("fast", a
/// mode that was removed, with a message that says so).
Precision parse_precision(const std::string& name);
std::vector<Precision> all_precisions();
/// The precision Engine::shade_vertices and Engine::shade_facets use for `p`: Half and
/// Oct16 are G-buffer storage formats, so points are shaded Precise there (reported in
/// ShadeStats::precision); the other modes are kept.
Precision point_precision(Precision p) noexcept;

/// How visibility (docs/model.md section 7) is computed, when a scene has occluders.
/// Both cast rays on the host (Embree, in float, from the points' double positions taken
/// relative to the occluders' centre) into a visibility input the kernel reads.
enum class ShadowMode : std::uint8_t {
    Exact, ///< a ray per point and shadowed light (per area sample): agrees with the reference
    Fast,  ///< rays at every shadow_stride-th pixel of a 2-D image, every pixel only in
           ///< cells whose corners disagree: a precision trade (docs/performance.md, "Shadows")
};
const char* to_string(ShadowMode m) noexcept;
/// "exact", "fast"; throws ValidationError otherwise.
ShadowMode parse_shadow_mode(const std::string& name);

enum class KernelKind : std::uint8_t {
    Specialised, ///< compiled for the scene's features and light counts (default)
    Generic,     ///< every feature compiled in, counts at run time
};
const char* to_string(KernelKind k) noexcept;
/// "specialised" (or "specialized"), "generic"; throws ValidationError (field "kernel")
/// otherwise.
KernelKind parse_kernel_kind(const std::string& name);

/// "premultiplied", "composite" (to_string, image.hpp); throws ValidationError (field "alpha") otherwise.
AlphaOutput parse_alpha_output(const std::string& name);

/// The items of a comma-separated list, spaces around each trimmed, empty ones dropped
/// ("diffuse, lights" -> {"diffuse", "lights"}).
std::vector<std::string> split_list(const std::string& text);
/// The split outputs (AovRequest, output.hpp) that `items` name: "ambient", "diffuse",
/// "specular", "light.<name>" (one light) and "lights": every light but the ambient
/// ones, or with `lights` given (and not empty), those it names. A light is named by its name
/// (light_name: an unnamed one by its index), or by its index in the scene's lights.
/// Each light is split out once, in the order first named. Throws ValidationError
/// naming the item ("aov[1]", "aov_lights[0]", "aov_lights") and the value: an unknown
/// item, a light `scene_name` (in messages) does not have, an ambient light, `lights`
/// without "lights" among the items. AovRequest::half is left false.
AovRequest parse_aov_request(const std::vector<std::string>& items, const std::vector<std::string>* lights,
                             const Scene& scene, const std::string& scene_name = "the scene");

struct EngineOptions {
    /// Case-insensitive substring of "platform name / device name". Empty: the
    /// environment variable CLSHADE_DEVICE, else PoCL's CPU device, else the first device.
    std::string device;
    /// Appended to every program's build options; the environment variable
    /// CLSHADE_BUILD_OPTIONS is appended too.
    std::string build_options;
    /// Directory to write each assembled kernel source, its options and build log
    /// into; empty: the environment variable CLSHADE_DUMP_DIR, else none. One that is not
    /// a directory is a ValidationError from the Engine's constructor.
    std::string dump_dir;
    /// Pixels per work-item: 0 chooses (16 with float16 vectors on a CPU device, 1 on
    /// others); 1 forces the one-pixel-per-work-item (GPU) kernels, e.g. to test them.
    int vector_width = 0;
    /// Programs kept by the program cache (least recently used out first); >= 1.
    std::size_t program_cache_capacity = 32;
    /// Build tiers (docs/cpp.md, "Build tiers"): a frame whose specialised program is not
    /// built yet is shaded at once by the general program of its configuration (built
    /// once, cached), which gives the same image bit for bit, while the specialised
    /// program builds on a background thread and takes over when it is ready. The first
    /// frame of a configuration builds its specialised program (and queues the general
    /// one). prepare() always builds the specialised program. false: every frame whose
    /// program is not built waits for it.
    bool tiered = true;
    /// With tiered: the first frame of a configuration builds the general program (and
    /// queues its specialised one) instead, so that it waits only for the general build,
    /// which a warm PoCL cache holds for every scene of the configuration.
    bool general_first = false;
};

/// Which program shaded a frame (ShadeStats::tier).
enum class ProgramTier : std::uint8_t {
    Specialised, ///< compiled for the scene's features (KernelKind::Specialised, built)
    General,     ///< the general program (KernelKind::Generic, or a build tier's stand-in)
};
/// "specialised", "general".
const char* to_string(ProgramTier t) noexcept;

struct ShadeOptions {
    Precision precision = Precision::Precise;
    KernelKind kernel = KernelKind::Specialised;
    /// Tiled culling of lights that have a finite range: exact (the window is 0 outside).
    bool cull = true;
    /// > 0: also cull unranged point/spot lights where max(colour)*att(d)*2 < this
    /// radiance. A precision trade, reported as such; 0: off.
    double cull_threshold = 0.0;
    /// A lit pixel (coverage > 0, non-zero normal) with a NaN or Inf position or normal:
    /// false (default) throws ValidationError naming the first such pixel (x, y) in
    /// scanline order, after the kernel ran (the image is then unspecified); true shades
    /// it as background and counts it in ShadeStats::invalid_pixels. Either way no NaN
    /// reaches another pixel.
    bool mask_invalid = false;
    /// With culling, measure ShadeStats::lights_per_pixel from the tiles' masks: one
    /// blocking read-back per call, so off by default.
    bool cull_stats = false;
    /// Split outputs computed in the same pass (output.hpp): only with the shade()
    /// overloads that take a std::vector<Layer>&. None asked for: no AOV code is compiled.
    /// Gouraud and flat shading (shade_vertices, shade_facets) ignore it.
    AovRequest aovs;
    /// Visibility of shadowed lights (scenes with occluders). The visibility input is
    /// kept per light and reused while the points, the light's geometry and the
    /// occluders stay the same (a relighting batch recomputes only what changed).
    ShadowMode shadows = ShadowMode::Exact;
    /// ShadowMode::Fast: the grid step in pixels, 2..64.
    int shadow_stride = 16;
    /// The G-buffer's identity, so that reusing visibility needs no comparison of its
    /// points: calls with the same non-zero value promise the same positions, normals
    /// and background (give a new value to a changed G-buffer); 0: the points are
    /// compared with the last call's (some 40 MB read at 1080p). An EncodedGBuffer has
    /// an identity of its own and ignores it; so do vertex and facet shading.
    std::uint64_t frame_id = 0;
    /// With a G-buffer that has alpha: a premultiplied RGBA image (Image::alpha filled)
    /// or one composited over the scene's background (RGB, no alpha). Without alpha
    /// it changes nothing.
    AlphaOutput alpha = AlphaOutput::Premultiplied;
};

/// What one call did. Returned by the call (safe with several threads); last_stats()
/// keeps a copy of the latest.
struct ShadeStats {
    double kernel_ms = 0;     ///< device time of the shading (and culling, facet) kernels
    double total_ms = 0;      ///< wall time of the call, waiting for the engine's lock included
    double build_ms = 0;      ///< program build time in this call (0 on a cache hit)
    bool cache_hit = false;   ///< the program came from the cache
    /// The program that shaded the frame: ProgramTier::General while the specialised
    /// program builds in the background (EngineOptions::tiered), or for KernelKind::Generic.
    ProgramTier tier = ProgramTier::Specialised;
    /// Light evaluations per pixel: the light count (area lights: their samples); with
    /// culling and ShadeOptions::cull_stats, the lights each tile kept, averaged over
    /// tiles (without cull_stats the light count, an upper bound).
    double lights_per_pixel = 0;
    std::size_t invalid_pixels = 0; ///< lit pixels with NaN/Inf input, shaded as background
    double shadow_ms = 0;           ///< host time building visibility (0 when all of it was reused)
    std::size_t shadow_planes = 0;  ///< visibility planes the frame read (a light each, an area light per sample)
    std::size_t shadow_planes_built = 0; ///< of those, computed in this call (the rest reused)
    std::size_t shadow_rays = 0;    ///< rays cast in this call
    std::string build_options;   ///< full option string of the program used
    /// The precision mode used: options.precision, except point_precision() for
    /// shade_vertices and shade_facets.
    Precision precision = Precision::Precise;
};

struct ProgramCacheStats {
    std::size_t builds = 0;        ///< programs built (misses)
    std::size_t hits = 0;          ///< lookups served from the cache
    double build_ms_total = 0;     ///< wall time of all builds
    std::size_t evictions = 0;     ///< programs dropped, least recently used first
    std::size_t entries = 0;       ///< programs held now
    std::size_t capacity = 0;      ///< EngineOptions::program_cache_capacity
    std::size_t background_builds = 0; ///< builds queued for the background (build tiers)
};

struct DeviceInfo {
    std::string platform;
    std::string name;
    std::string version;
    int compute_units = 0;
    bool is_cpu = false;
};

/// A G-buffer converted once into a precision mode's storage format (half planes,
/// octahedral normals, or a float copy), with its material indices and NaN/Inf pixels
/// found. For shading one G-buffer many times (relighting), Engine::shade then
/// converts, scans and copies nothing per frame. Immutable; copies share the data.
class EncodedGBuffer {
public:
    /// Encodes `g` (validated as Engine::shade does) for `precision`. Half positions are
    /// stored relative to `origin`: pass the eye of the scenes it will be shaded with
    /// (half holds 11 bits and magnitudes up to 65504). The other formats ignore it.
    EncodedGBuffer(const GBuffer& g, Precision precision, const dvec3& origin = dvec3(0.0));

    int width() const;
    int height() const;
    Precision precision() const;
    const dvec3& origin() const;
    /// Lit pixels with NaN/Inf input: shading rejects them unless ShadeOptions::mask_invalid.
    std::size_t invalid_pixels() const;

    struct Data;

private:
    std::shared_ptr<const Data> d_;
    friend class Engine;
};

/// Thread safety: one Engine may be used from several threads; its calls are
/// serialised by a lock (they share one device queue, kernels and buffers), so they do
/// not run in parallel. For parallel shading use one Engine per thread. A moved-from
/// Engine throws clshade::Error from every call but destruction and assignment.
class Engine {
public:
    explicit Engine(EngineOptions options = {});
    ~Engine();
    Engine(Engine&&) noexcept;
    Engine& operator=(Engine&&) noexcept;
    Engine(const Engine&) = delete;
    Engine& operator=(const Engine&) = delete;

    /// Every platform/device the OpenCL ICD loader sees.
    static std::vector<DeviceInfo> list_devices();
    const DeviceInfo& device() const;

    /// Deferred (Phong) shading of every pixel. Validates the scene and the G-buffer
    /// (sizes, before anything is allocated; material indices) first. Buffers and
    /// programs are reused across calls. `stats`, if given, receives the call's statistics.
    Image shade(const GBuffer& gbuffer, const Scene& scene, const ShadeOptions& options = {},
                ShadeStats* stats = nullptr);
    ShadeStats shade(const GBuffer& gbuffer, const Scene& scene, Image& out,
                     const ShadeOptions& options = {});
    /// The same from an encoded G-buffer (`options.precision` must be the one it was
    /// encoded for): per frame only the scene is packed and the kernel runs.
    Image shade(const EncodedGBuffer& gbuffer, const Scene& scene, const ShadeOptions& options = {},
                ShadeStats* stats = nullptr);
    ShadeStats shade(const EncodedGBuffer& gbuffer, const Scene& scene, Image& out,
                     const ShadeOptions& options = {});
    /// The same, and options.aovs' split outputs into `aovs` (resized to
    /// options.aovs.count(), named by aov_layer_names, each with `out`'s size and
    /// windows; their images are reused when they have the size already). The overloads
    /// without `aovs` throw ValidationError when options.aovs asks for any.
    ShadeStats shade(const GBuffer& gbuffer, const Scene& scene, Image& out, std::vector<Layer>& aovs,
                     const ShadeOptions& options);
    ShadeStats shade(const EncodedGBuffer& gbuffer, const Scene& scene, Image& out, std::vector<Layer>& aovs,
                     const ShadeOptions& options);

    /// Builds (or finds in the cache) the program that shade(gbuffer, scene, options)
    /// would use once built, without shading: warm-up ahead of a batch. It blocks until
    /// the specialised program is built (build tiers or not). The statistics carry
    /// build_ms, cache_hit and build_options.
    ShadeStats prepare(const GBuffer& gbuffer, const Scene& scene, const ShadeOptions& options = {});
    ShadeStats prepare(const EncodedGBuffer& gbuffer, const Scene& scene, const ShadeOptions& options = {});

    /// Gouraud: the equation at every vertex of `mesh`; 3 floats (linear RGB) per vertex.
    /// Half and Oct16 shade as Precise (point_precision).
    std::vector<float> shade_vertices(const Mesh& mesh, const Scene& scene,
                                      const ShadeOptions& options = {}, ShadeStats* stats = nullptr);
    /// Flat: the equation at every triangle's centroid with its facet normal;
    /// 3 floats per triangle. Half and Oct16 shade as Precise (point_precision).
    std::vector<float> shade_facets(const Mesh& mesh, const Scene& scene,
                                    const ShadeOptions& options = {}, ShadeStats* stats = nullptr);

    /// A copy of the statistics of the latest completed call on this engine, from any
    /// thread (a convenience for single-threaded callers; prefer the returned ones).
    ShadeStats last_stats() const;
    ProgramCacheStats cache_stats() const;
    /// Waits until the programs building in the background (EngineOptions::tiered) are
    /// built; frames shaded afterwards with the same scenes use their specialised programs.
    void wait_for_builds() const;

private:
    struct Impl;
    Impl& impl() const; ///< throws Error on a moved-from engine
    std::unique_ptr<Impl> impl_;
};

} // namespace clshade
