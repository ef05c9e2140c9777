// Internal to the shadow builder (src/engine/shadows/): ShadowBuilder's state, one file a
// concept:
//   embree_scene.cpp  the occluders' BVH (Embree 3)
//   points.cpp        the frame's points, kept and compared
//   casting.cpp       the shadow rays, a ray per point (the exact mode)
//   idle.hpp          where a light adds nothing (no ray), inline for both modes' loops
//   quadtree.cpp      the fast mode: the band-ordered quadtree
//   plane_cache.cpp   planes kept for reuse
//   builder.cpp       ShadowBuilder::build, which drives them
//   states.hpp        a pixel's states while a plane is built, packed into bits
//   workers.hpp       the builds' workers, on the library's thread pool
#pragma once
#include <embree3/rtcore.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <list>
#include <memory>
#include <tuple>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/shadows.hpp"
#include "engine/shadows/states.hpp"
#include "engine/shadows/workers.hpp"

namespace clshade::detail {

namespace shadow_build {

/// Planes kept for reuse, in bytes of their bit-packed form (beyond this the least
/// recently used go first): the planes of the last two builds, at least kMinBudget
/// (16 planes at 1920 x 1080) and at most kMaxBudget (256 of them). A budget far
/// above what is reused only grows: every build's planes in fresh pages.
constexpr std::size_t kMinBudget = std::size_t(4) << 20, kMaxBudget = std::size_t(64) << 20;
/// One allocation holding the bit-packed planes of one build (Kept refers into it).
/// Blocks are recycled (ShadowBuilder::Impl::spare): a fresh page costs a fault, dear
/// in a VM (a build's 8 fresh planes at 1080p, 512 faults, took longer than the rays).
using PlaneBlock = std::vector<std::uint8_t>;
/// Blocks of planes let go, kept for the next builds.
constexpr std::size_t kSpareBlocks = 4;

/// A plane's identity besides the points and occluders: its target and the mode.
/// The region where the light adds something (ShadowTarget) is part of it: a change of a
/// spot's cone or of a range rebuilds the plane, one of colour or attenuation does not.
struct PlaneKey {
    bool directional;
    double x, y, z;
    int mode, stride;
    std::array<double, 10> region; ///< range, spot (axis, cosines, exponent), emitter normal
    double bias;                   ///< the scene's shadow_bias
    /// An area sample's visibility points (ShadowTarget::jittered): C, U, W, k, a, b and
    /// the light's index; all 0 for other targets.
    std::array<double, 13> cell;
    bool operator<(const PlaneKey& o) const {
        return std::tie(directional, x, y, z, mode, stride, region, bias, cell) <
               std::tie(o.directional, o.x, o.y, o.z, o.mode, o.stride, o.region, o.bias, o.cell);
    }
    bool operator==(const PlaneKey& o) const { return !(*this < o) && !(o < *this); }
};

/// A slot's key while it holds no plane (no mode is -1).
inline const PlaneKey kNoPlane{false, 0.0, 0.0, 0.0, -1, -1, {}, 0.0, {}};

struct OccluderCopy {
    std::vector<std::vector<glm::vec3>> positions;
    std::vector<std::vector<std::uint32_t>> indices;
    bool same(const std::vector<Mesh>& m) const {
        if (m.size() != positions.size()) return false;
        for (std::size_t i = 0; i < m.size(); ++i)
            if (m[i].positions != positions[i] || m[i].indices != indices[i]) return false;
        return true;
    }
};

} // namespace shadow_build

using namespace shadow_build;

struct ShadowBuilder::Impl {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    OccluderCopy occluders;
    glm::dvec3 centre{0.0};
    double reach = 0; ///< radius about `centre` of a sphere holding every occluder vertex
    double bias = 0; ///< the scene's shadow_bias (0: the default offset)
    bool have_scene = false;

    // The points of the last frame, x y z interleaved (one cache line per ray): also what
    // the next frame's points are compared with when they come without an id.
    std::uint64_t points_id = 0, points_frame = 0; ///< ShadowPoints::id and frame
    int width = 0, height = 0;
    /// Per point P x y z and N x y z, side by side (a shadow ray's point and the test
    /// whether it needs one read one cache line, not two).
    std::vector<float> pn;
    bool normals = false; ///< N known (without, every lit point is cast)
    std::vector<std::uint8_t> lit;
    std::uint64_t generation = 0; ///< bumped when points or occluders change: planes expire

    // Planes kept for reuse, least recently used first.
    struct Kept {
        PlaneKey key;
        std::uint64_t generation;
        std::shared_ptr<PlaneBlock> block; ///< the build's planes, bit-packed (pack_words)
        std::size_t offset, bytes;              ///< this one's, in block
        const std::uint8_t* bits() const { return block->data() + offset; }
    };
    std::list<Kept> kept;
    std::size_t kept_bytes = 0;
    std::vector<std::shared_ptr<PlaneBlock>> spare; ///< blocks no plane refers to any more

    // The assembled input: slot i holds the plane of slot_keys[i], a bit per point.
    std::vector<std::uint8_t> assembled;
    std::vector<std::uint8_t> edges_; ///< compute_fast's states of the grid rows, per plane
    std::vector<std::vector<Cell>> leaves_; ///< compute_fast's hidden and idle uniform cells, band by plane
    std::vector<Scratch> scratch_;          ///< compute_fast's working lists, one per thread
    std::vector<PlaneKey> slot_keys;
    Workers workers_; ///< runs the builds' rows on the pool
    std::uint64_t assembled_generation = ~std::uint64_t(0);
    std::size_t assembled_stride = 0;

    // embree_scene.cpp: the occluders' BVH (Embree 3)

    ~Impl();

    [[noreturn]] void fail(const char* what) const;

    void set_occluders(const std::vector<Mesh>& meshes);

    // points.cpp: the frame's points, kept and compared

    /// Points [i0, i0 + m) of p's position and normal planes as pn holds them.
    static void interleave(const ShadowPoints& p, std::size_t i0, std::size_t m, float* __restrict out);

    /// Whether p's points are pn, bit for bit (an early exit at the first difference).
    bool same_points(const ShadowPoints& p, std::size_t n) const;

    /// The frame's points: kept as they are while their id (or, without one, their
    /// values) stay the same; otherwise copied, and every plane expires.
    void set_points(const ShadowPoints& p);

    // casting.cpp: the shadow rays, a ray per point (the exact mode); idle.hpp: idle

    /// Whether light t adds nothing at point i whatever the visibility (ShadowTarget):
    /// the reference's own zero tests (reference::add_positional, add_light, spot_factor,
    /// emitter_factor, the range window), from the same double values. Far from a test's
    /// boundary its sign decides; near it the value is formed as the reference forms it.
    /// False where the normals are not known, or not finite.
    bool idle(std::size_t i, const ShadowTarget& t) const;

    /// Embree takes ray origins within about 1.8e18 (its FLT_LARGE) of the occluders'
    /// frame: far_origin tells an origin `rel` (relative to `centre`) beyond 1e18. A ray
    /// from that far (a far point, a shadow_bias of 1e30) starts where it enters the
    /// sphere `reach` about the occluders instead: far_ray_start is that t along D (at
    /// least delta), or -1 where the segment [delta, dist) misses the sphere (nothing
    /// hides it). Inline and apart, so that the near rays' test costs a compare and
    /// their values stay in registers (rel and D by value: no address of theirs taken).
    static bool far_origin(const glm::dvec3& rel) {
        constexpr double kFar = 1e18;
        return !(std::max({std::abs(rel.x), std::abs(rel.y), std::abs(rel.z)}) <= kFar);
    }
    double far_ray_start(glm::dvec3 rel, glm::dvec3 D, double delta, double dist) const;

    /// The shadow ray of point i towards target t, in the occluders' frame; false where
    /// none is needed (the point is not finite, or the light within delta of it).
    bool ray_of(std::size_t i, const ShadowTarget& t, float org[3], float dir[3], float& tnear, float& tfar) const;

    /// The visibility of points idx[0..n) towards t into out[k] (kVisible or kHidden), 16 rays a packet
    /// (neighbouring pixels' rays to one light are coherent).
    void cast(const std::size_t* idx, std::size_t n, const ShadowTarget& t, std::uint8_t* out) const;

    /// cast, with the results put at *at[k].
    void cast_to(const std::size_t* idx, std::uint8_t* const* at, std::size_t n, const ShadowTarget& t) const;

    /// One plane, a ray per lit point (the exact mode, and any one-row dispatch), into
    /// bits: chunks of whole bytes, so threads never share one.
    std::size_t compute(const ShadowTarget& t, std::uint8_t* bits, int threads);

    /// Whether a build of width x height points in mode o uses the fast grid (it needs
    /// an image: a one-row dispatch of vertices or facets gets a ray per point).
    bool grid(const ShadeOptions& o) const { return o.shadows == ShadowMode::Fast && height >= 2 && width >= 2; }

    // quadtree.cpp: the fast mode: the band-ordered quadtree

    struct FastBuild; ///< one build's grid, planes and bands

    /// The fast grid (docs/model.md section 7, README "Shadows") of several planes at
    /// once: rays at the grid points (x, y multiples of s, and the last row/column),
    /// then a quadtree per grid cell: a cell whose lit corners agree (one at least)
    /// takes their value; any other cell is split at its midpoints, rays are cast at
    /// the new corners, and so on down to single pixels. The rays follow the
    /// visibility edges: their number grows with the edges' length, not with the
    /// stride times it.
    ///
    /// The work goes band by band (a row of grid cells), every plane's band in turn,
    /// so the band's points and normals, which every plane reads, stay in cache, and
    /// so do the states of its rows (a buffer of the thread's, refined, filled and
    /// packed in one go). The bands are shared out among the threads as they come
    /// (planes differ in work: a plane per thread balances badly). Neighbouring bands
    /// share the grid row between them (its midpoints), so the even bands are refined
    /// first, then the odd ones, and the grid rows are filled and packed after both.
    /// Every order gives the same planes: a point is cast once, when it is first
    /// wanted, and each band decides its splits from its own corners' rays. Writes the
    /// planes of ts into bits and into copies (a bit per point); returns the rays cast.
    std::size_t compute_fast(const std::vector<const ShadowTarget*>& ts, int s, const std::vector<std::uint8_t*>& bits,
                             const std::vector<std::uint8_t*>& copies, int threads);

    /// Zeroes the bytes of a plane's bits that pack_rows ORs into: those shared by two
    /// rows (widths not a multiple of 8), and a last, partial one. pack_rows writes every
    /// other byte whole.
    void zero_shared(std::uint8_t* bits) const;

    /// Fills the uniform cells `leaves` (hidden or idle ones: unknown pixels pack
    /// visible) into rows [r0, r1), row y's states at rows[y - y0]: each cell's value
    /// goes to the lit pixels it owns (its half-open rectangle, and the image's last row
    /// and column) that are still unknown.
    void fill(const std::vector<Cell>& leaves, std::uint8_t* const* rows, int y0, int r0, int r1) const;

    /// Packs the states of rows [y0, y1) (contiguous, from `states`) into their bits
    /// (pack8), in bits and in copy; a byte shared with other rows (widths not a
    /// multiple of 8) is ORed in atomically, so bands packed at the same time never lose
    /// each other's bits (zero_shared zeroed those bytes).
    void pack_rows(const std::uint8_t* states, int y0, int y1, std::uint8_t* bits, std::uint8_t* copy) const;

    /// The quadtree refinement of grid cell row ky (compute_fast), breadth first so
    /// that each level's new corners are cast together in packets. Returns the rays
    /// cast; the hidden and idle uniform cells go to `leaves` (fill).
    template <class GX, class GY>
    std::size_t refine_band(const ShadowTarget& t, int gw, int ky, const GX& gx, const GY& gy,
                            std::uint8_t* const* rows, std::vector<Cell>& leaves, Scratch& scratch) const;

    /// Whether cell c owns a lit pixel (its half-open rectangle, the image's last row
    /// and column included).
    bool any_lit(const Cell& c) const;

    /// Of a level's new corners (refine_band), the unlit ones need no ray (they stay
    /// visible, and are never uniform), nor do idle ones: settled, and dropped from
    /// pending and pending_at.
    void settle_unneeded(const ShadowTarget& t, std::vector<std::size_t>& pending,
                         std::vector<std::uint8_t*>& pending_at) const;

    // plane_cache.cpp: planes kept for reuse

    const Kept* find(const PlaneKey& k);

    /// Keeps a plane under k: `bytes` bytes at `offset` in block (pack_words), within
    /// `budget` bytes of kept planes.
    void keep(const PlaneKey& k, const std::shared_ptr<PlaneBlock>& block, std::size_t offset, std::size_t bytes,
              std::size_t budget);

    /// A block of at least `bytes`: the smallest spare one that fits, else a new one.
    std::shared_ptr<PlaneBlock> block_of(std::size_t bytes);
};

} // namespace clshade::detail
