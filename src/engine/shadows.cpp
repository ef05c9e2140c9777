// The visibility input of kernels/shadow.cl: shadow rays cast with Embree 3.
//
// docs/model.md section 7 defines vis by exact ray casting in double: the open segment
// from P (starting delta = 1e-4 (1 + max |P_i|) away) to the light, against two-sided
// triangles. Here the occluders and the ray origins are taken relative to the
// occluders' bounding-box centre in double and then rounded to float, so positions at
// 1e6 from the origin keep their relative precision; delta is far larger than that
// rounding. Embree's robust mode is watertight: a ray through a shared edge of a closed
// mesh hits one of the two triangles.
#include "engine/shadows.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <list>
#include <map>
#include <thread>
#include <tuple>

#include <glm/geometric.hpp>

#include <clshade/error.hpp>
#include <clshade/reference.hpp>

#include "types.h"

namespace clshade::detail {

std::uint64_t new_shadow_points_id() {
    static std::atomic<std::uint64_t> next{1};
    return next++;
}

namespace {

using Clock = std::chrono::steady_clock;

constexpr std::uint8_t kVisible = 255, kHidden = 0;
/// States of a fast plane's pixel while it is built: not yet known, its ray queued.
constexpr std::uint8_t kUnknown = 1, kQueued = 2;
/// A point where the light adds nothing whatever the visibility (ShadowTarget): no ray.
/// Its low bit is 0, so packing (pack8) settles it, and every pixel of its cell, as hidden.
constexpr std::uint8_t kIdle = 4;

/// A cell of the fast grid's quadtree: corners (x0, y0) and (x1, y1), inclusive; the
/// value its corners agree on once it is uniform.
struct Cell {
    int x0, y0, x1, y1;
    std::uint8_t value;
};
/// Planes kept for reuse, in bytes of their bit-packed form (beyond this the least
/// recently used go first): 256 planes at 1920 x 1080.
constexpr std::size_t kPlaneBudget = std::size_t(64) << 20;

/// The threads a build may use: the machine's cores.
int hardware_threads() { return std::max(1, int(std::thread::hardware_concurrency())); }

/// Runs f(row) for rows [0, n) on up to `threads` threads (1: inline, nothing started).
template <class F>
void parallel_rows(int n, int threads, F&& f) {
    threads = std::max(1, std::min(threads, n));
    std::atomic<int> next{0};
    auto work = [&] {
        for (int r = next++; r < n; r = next++) f(r);
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
    for (std::thread& t : pool) t.join();
}

/// A kept plane, one bit per point (planes hold only 0 and 255): 8x less memory to
/// keep, to touch and to copy than the bytes. Eight bytes go to one by a multiply
/// that gathers their low bits (a bijection on the 256 patterns; unpacking inverts it
/// by table).
inline std::uint8_t pack8(std::uint64_t bytes) {
    return std::uint8_t(((bytes & 0x0101010101010101ull) * 0x0102040810204080ull) >> 56);
}

const std::uint64_t* unpack_table() {
    static const auto table = [] {
        std::array<std::uint64_t, 256> t{};
        for (unsigned m = 0; m < 256; ++m) {
            std::uint64_t bytes = 0;
            for (int k = 0; k < 8; ++k)
                if ((m >> k) & 1) bytes |= std::uint64_t(0xff) << (8 * k);
            t[pack8(bytes)] = bytes;
        }
        return t;
    }();
    return table.data();
}

/// Packs words [w0, w1) of a plane of n points (word w: points 8w .. 8w + 7) into
/// out[w0, w1), and settles them: a byte other than 0 and 255 (kIdle) becomes what its
/// low bit packs to, so the plane the kernel reads holds only 0 and 255.
void pack_words(std::uint8_t* in, std::size_t n, std::uint8_t* out, std::size_t w0, std::size_t w1) {
    const std::uint64_t* table = unpack_table();
    const std::size_t full = std::min(w1, n / 8);
    for (std::size_t w = w0; w < full; ++w) {
        std::uint64_t bytes;
        std::memcpy(&bytes, in + 8 * w, 8);
        const std::uint8_t b = pack8(bytes);
        out[w] = b;
        if (bytes != table[b]) std::memcpy(in + 8 * w, &table[b], 8);
    }
    if (full < w1 && 8 * full < n) { // the last, partial word
        std::uint64_t bytes = 0;
        std::memcpy(&bytes, in + 8 * full, n - 8 * full);
        const std::uint8_t b = pack8(bytes);
        out[full] = b;
        std::memcpy(in + 8 * full, &table[b], n - 8 * full);
    }
}

/// Packs a plane as it is finished, front to back (pack_words): each pixel once, while
/// its rows are still in cache.
struct Packer {
    std::uint8_t* plane;
    std::size_t n;
    std::vector<std::uint8_t>& out;
    std::size_t done = 0; ///< words packed
    Packer(std::uint8_t* p, std::size_t points, std::vector<std::uint8_t>& o) : plane(p), n(points), out(o) {
        out.resize((n + 7) / 8);
    }
    /// Points [0, end) are final.
    void upto(std::size_t end) {
        const std::size_t w1 = end >= n ? out.size() : end / 8;
        if (w1 > done) pack_words(plane, n, out.data(), done, w1);
        done = std::max(done, w1);
    }
};

void unpack_plane(const std::vector<std::uint8_t>& in, std::size_t n, std::uint8_t* out) {
    const std::uint64_t* table = unpack_table();
    const std::size_t full = n / 8;
    for (std::size_t w = 0; w < full; ++w) std::memcpy(out + 8 * w, &table[in[w]], 8);
    if (full < in.size()) std::memcpy(out + 8 * full, &table[in[full]], n - 8 * full);
}

/// A plane's identity besides the points and occluders: its target and the mode.
/// The region where the light adds something (ShadowTarget) is part of it: a change of a
/// spot's cone or of a range rebuilds the plane, one of colour or attenuation does not.
struct PlaneKey {
    bool directional;
    double x, y, z;
    int mode, stride;
    std::array<double, 10> region; ///< range, spot (axis, cosines, exponent), emitter normal
    bool operator<(const PlaneKey& o) const {
        return std::tie(directional, x, y, z, mode, stride, region) <
               std::tie(o.directional, o.x, o.y, o.z, o.mode, o.stride, o.region);
    }
    bool operator==(const PlaneKey& o) const { return !(*this < o) && !(o < *this); }
};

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

} // namespace

struct ShadowBuilder::Impl {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    OccluderCopy occluders;
    glm::dvec3 centre{0.0};
    bool have_scene = false;

    // The points of the last frame, x y z interleaved (one cache line per ray): also what
    // the next frame's points are compared with when they come without an id.
    std::uint64_t points_id = 0, points_frame = 0; ///< ShadowPoints::id and frame
    int width = 0, height = 0;
    std::vector<float> xyz;
    std::vector<float> nxyz;       ///< the normals, interleaved; empty: not known (every lit point cast)
    std::vector<std::uint8_t> lit;
    std::uint64_t generation = 0; ///< bumped when points or occluders change: planes expire

    // Planes kept for reuse, least recently used first.
    struct Kept {
        PlaneKey key;
        std::uint64_t generation;
        std::vector<std::uint8_t> bits; ///< pack_plane
    };
    std::list<Kept> kept;
    std::size_t kept_bytes = 0;

    // The assembled input: slot i holds the plane of slot_keys[i].
    std::vector<std::uint8_t> assembled;
    std::vector<PlaneKey> slot_keys;
    std::uint64_t assembled_generation = ~std::uint64_t(0);
    std::size_t assembled_stride = 0;

    ~Impl() {
        if (scene) rtcReleaseScene(scene);
        if (device) rtcReleaseDevice(device);
    }

    [[noreturn]] void fail(const char* what) const {
        const RTCError e = device ? rtcGetDeviceError(device) : RTC_ERROR_UNKNOWN;
        throw Error(std::string("shadows: Embree ") + what + " failed (error " + std::to_string(int(e)) + ")");
    }

    void set_occluders(const std::vector<Mesh>& meshes) {
        if (have_scene && occluders.same(meshes)) return;
        if (!device) {
            device = rtcNewDevice("verbose=0");
            if (!device) fail("device creation");
        }
        if (scene) rtcReleaseScene(scene);
        scene = rtcNewScene(device);
        if (!scene) fail("scene creation");
        rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
        rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
        glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
        for (const Mesh& m : meshes)
            for (const glm::vec3& p : m.positions) {
                lo = glm::min(lo, glm::dvec3(p));
                hi = glm::max(hi, glm::dvec3(p));
            }
        centre = lo.x <= hi.x ? 0.5 * (lo + hi) : glm::dvec3(0.0);
        for (const Mesh& m : meshes) {
            const std::size_t nt = m.indices.size() / 3;
            if (nt == 0 || m.positions.empty()) continue;
            RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
            if (!g) fail("geometry creation");
            auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                                  3 * sizeof(float), m.positions.size()));
            auto* ix = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                      3 * sizeof(unsigned), nt));
            if (!v || !ix) fail("buffer allocation");
            for (std::size_t i = 0; i < m.positions.size(); ++i)
                for (int c = 0; c < 3; ++c) v[3 * i + std::size_t(c)] = float(double(m.positions[i][c]) - centre[c]);
            std::memcpy(ix, m.indices.data(), nt * 3 * sizeof(unsigned));
            rtcCommitGeometry(g);
            rtcAttachGeometry(scene, g);
            rtcReleaseGeometry(g);
        }
        rtcCommitScene(scene);
        if (rtcGetDeviceError(device) != RTC_ERROR_NONE) fail("BVH build");
        occluders.positions.clear();
        occluders.indices.clear();
        for (const Mesh& m : meshes) {
            occluders.positions.push_back(m.positions);
            occluders.indices.push_back(m.indices);
        }
        have_scene = true;
        ++generation;
    }

    /// Whether planes a, b, c (n floats each) interleaved are `abc`, bit for bit.
    static bool same_interleaved(const float* const src[3], const std::vector<float>& abc, std::size_t n) {
        if (abc.size() != 3 * n) return false;
        constexpr std::size_t kBlock = 1024;
        float block[3 * kBlock];
        for (std::size_t i0 = 0; i0 < n; i0 += kBlock) {
            const std::size_t m = std::min(kBlock, n - i0);
            interleave(src, i0, m, block);
            if (std::memcmp(block, abc.data() + 3 * i0, m * 3 * sizeof(float)) != 0) return false;
        }
        return true;
    }
    static void interleave(const float* const src[3], std::size_t i0, std::size_t m, float* out) {
        const float* __restrict a = src[0] + i0;
        const float* __restrict b = src[1] + i0;
        const float* __restrict c = src[2] + i0;
        for (std::size_t i = 0; i < m; ++i) {
            out[3 * i] = a[i];
            out[3 * i + 1] = b[i];
            out[3 * i + 2] = c[i];
        }
    }

    /// The frame's points: kept as they are while their id (or, without one, their
    /// values) stay the same; otherwise copied, and every plane expires.
    void set_points(const ShadowPoints& p) {
        const std::size_t n = std::size_t(p.width) * std::size_t(p.height);
        const bool normals = p.n[0] != nullptr && p.n[1] != nullptr && p.n[2] != nullptr;
        const bool same_shape = p.width == width && p.height == height && normals == !nxyz.empty();
        const bool known = p.id != 0 || p.frame != 0;
        if (known && p.id == points_id && p.frame == points_frame && same_shape) return;
        if (!known && same_shape && std::memcmp(lit.data(), p.lit, n) == 0 &&
            same_interleaved(p.p, xyz, n) && (!normals || same_interleaved(p.n, nxyz, n)))
            return;
        points_id = p.id;
        points_frame = p.frame;
        width = p.width;
        height = p.height;
        xyz.resize(3 * n);
        interleave(p.p, 0, n, xyz.data());
        nxyz.resize(normals ? 3 * n : 0);
        if (normals) interleave(p.n, 0, n, nxyz.data());
        lit.assign(p.lit, p.lit + n);
        ++generation;
    }

    /// Whether light t adds nothing at point i whatever the visibility (ShadowTarget):
    /// the reference's own zero tests (reference::add_positional, add_light, spot_factor,
    /// emitter_factor, the range window), from the same double values. Far from a test's
    /// boundary its sign decides; near it the value is formed as the reference forms it.
    /// False where the normals are not known, or not finite.
    bool idle(std::size_t i, const ShadowTarget& t) const {
        if (nxyz.empty()) return false;
        const glm::dvec3 P(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
        const glm::dvec3 N(nxyz[3 * i], nxyz[3 * i + 1], nxyz[3 * i + 2]);
        const glm::dvec3 D = t.directional ? t.target : t.target - P; // directional: L itself
        const double d2 = glm::dot(D, D), n2 = glm::dot(N, N), nd = glm::dot(N, D);
        if (!std::isfinite(d2) || !std::isfinite(n2) || !std::isfinite(nd) || n2 == 0) return false;
        if (d2 == 0) return true; // the light on the point: it adds nothing
        constexpr double kBand = 1e-24; // (1e-12)^2: a sign this far from 0 is the reference's
        auto clear = [&](double v, double scale2) { return v * v > kBand * scale2; };
        // n.L <= 0: a back-facing light.
        if (clear(nd, n2 * d2) ? nd < 0
                               : glm::dot(glm::normalize(N), t.directional ? D : D / glm::length(D)) <= 0)
            return true;
        if (t.directional) return false;
        double d = -1; // |D|, as the reference forms it, when needed
        auto length = [&] { return d >= 0 ? d : (d = glm::length(D)); };
        if (t.range > 0 && d2 >= 0.25 * t.range * t.range) { // the window reaches 0 at the range
            const double q = length() / t.range;
            const double w = std::clamp(1.0 - q * q * q * q, 0.0, 1.0);
            if (w * w == 0) return true;
        }
        if (t.spot) { // c = -L . axis: nothing where c <= cos theta_o, or c <= 0 with an exponent
            const double c = -glm::dot(D / length(), t.axis);
            if (c <= t.cos_outer || (t.exponent != 0 && c <= 0)) return true;
        }
        if (t.emitter) { // behind the emitter: m . (-L) <= 0
            const double e = -glm::dot(t.emitter_normal, D);
            if (clear(e, d2) ? e < 0 : glm::dot(t.emitter_normal, -(D / length())) <= 0) return true;
        }
        return false;
    }

    /// The shadow ray of point i towards target t, in the occluders' frame; false where
    /// none is needed (the point is not finite, or the light within delta of it).
    bool ray_of(std::size_t i, const ShadowTarget& t, float org[3], float dir[3], float& tnear, float& tfar) const {
        const glm::dvec3 P(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
        if (!std::isfinite(P.x) || !std::isfinite(P.y) || !std::isfinite(P.z)) return false;
        const double delta = reference::shadow_offset(P);
        glm::dvec3 D;
        double dist;
        if (t.directional) {
            D = t.target;
            dist = std::numeric_limits<double>::infinity();
        } else {
            const glm::dvec3 toward = t.target - P;
            dist = glm::length(toward);
            if (!(dist > delta)) return false; // nothing fits between P and the light
            D = toward * (1.0 / dist); // one division, not three
        }
        for (int c = 0; c < 3; ++c) {
            org[c] = float(P[c] - centre[c]);
            dir[c] = float(D[c]);
        }
        tnear = float(delta);
        // The open segment: the light's own position is not part of it.
        // (float(dist) >= 1e-4 > 0: the next float towards 0 is one ulp down.)
        if (std::isfinite(dist)) {
            std::uint32_t u;
            const float fd = float(dist);
            std::memcpy(&u, &fd, 4);
            --u;
            std::memcpy(&tfar, &u, 4);
        } else {
            tfar = std::numeric_limits<float>::infinity();
        }
        return true;
    }

    /// The visibility of points idx[0..n) towards t into out[idx[k]], 16 rays a packet
    /// (neighbouring pixels' rays to one light are coherent).
    void cast(const std::size_t* idx, std::size_t n, const ShadowTarget& t, std::uint8_t* out) const {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
        for (std::size_t k0 = 0; k0 < n; k0 += 16) {
            RTCRay16 r;
            alignas(64) int valid[16];
            const std::size_t m = std::min<std::size_t>(16, n - k0);
            for (std::size_t k = 0; k < 16; ++k) {
                valid[k] = 0;
                r.tfar[k] = 0;
                if (k >= m) continue;
                float org[3], dir[3], tn, tf;
                if (!ray_of(idx[k0 + k], t, org, dir, tn, tf)) continue;
                valid[k] = -1;
                r.org_x[k] = org[0]; r.org_y[k] = org[1]; r.org_z[k] = org[2];
                r.dir_x[k] = dir[0]; r.dir_y[k] = dir[1]; r.dir_z[k] = dir[2];
                r.tnear[k] = tn;
                r.tfar[k] = tf;
                r.time[k] = 0;
                r.mask[k] = ~0u;
                r.id[k] = unsigned(k);
                r.flags[k] = 0;
            }
            rtcOccluded16(valid, scene, &ctx, &r);
            for (std::size_t k = 0; k < m; ++k) // Embree sets tfar to -inf on a hit
                out[idx[k0 + k]] = valid[k] && r.tfar[k] < 0 ? kHidden : kVisible;
        }
    }

    /// One plane: a ray per lit point (exact), or the fast grid (docs/model.md section 7,
    /// README "Shadows").
    std::size_t compute(const ShadowTarget& t, const ShadeOptions& o, std::uint8_t* out, int threads,
                        std::vector<std::uint8_t>& packed) const {
        Packer pack(out, std::size_t(width) * std::size_t(height), packed);
        const std::size_t n = std::size_t(width) * std::size_t(height);
        std::atomic<std::size_t> rays{0};
        const int s = o.shadow_stride;
        const bool skip = !nxyz.empty();
        if (o.shadows == ShadowMode::Exact || height < 2 || width < 2) {
            // Rows of an image; a one-row dispatch (vertices, facets) in chunks.
            const std::size_t per_row = height > 1 ? std::size_t(width) : 4096;
            const int rows = int((n + per_row - 1) / per_row);
            parallel_rows(rows, threads, [&](int y) {
                std::vector<std::size_t> idx;
                for (std::size_t i = std::size_t(y) * per_row, e = std::min(n, i + per_row); i < e; ++i) {
                    out[i] = kVisible;
                    if (!lit[i]) continue;
                    if (skip && idle(i, t)) out[i] = kHidden; // the kernel multiplies it by 0 anyway
                    else idx.push_back(i);
                }
                cast(idx.data(), idx.size(), t, out);
                rays += idx.size();
                if (threads <= 1) pack.upto(std::min(n, std::size_t(y + 1) * per_row)); // rows in order
            });
            pack.upto(n);
            return rays;
        }
        // Fast: rays at the grid points (x, y multiples of s, and the last row/column),
        // then a quadtree per grid cell: a cell whose lit corners agree (one at least)
        // takes their value; any other cell is split at its midpoints, rays are cast at
        // the new corners, and so on down to single pixels. The rays follow the
        // visibility edges: their number grows with the edges' length, not with the
        // stride times it.
        const int gw = (width - 1 + s - 1) / s + 1, gh = (height - 1 + s - 1) / s + 1;
        auto gx = [&](int k) { return std::min(k * s, width - 1); };
        auto gy = [&](int k) { return std::min(k * s, height - 1); };
        const std::size_t W = std::size_t(width);
        const std::uint8_t* const lit_of = lit.data();
        // Every lit pixel starts unknown, every other one visible (it gets no ray).
        auto init_rows = [out, lit_of, W](int y0, int y1) {
            std::uint8_t* __restrict dst = out;
            const std::uint8_t* __restrict l = lit_of;
            const std::size_t i0 = std::size_t(y0) * W, e = std::size_t(y1) * W;
            for (std::size_t i = i0; i < e; ++i) dst[i] = std::uint8_t(kVisible - (kVisible - kUnknown) * l[i]); // lit is 0 or 1
        };
        auto grid_row = [&](int ky, std::vector<std::size_t>& idx) {
            idx.clear();
            for (int kx = 0; kx < gw; ++kx) {
                const std::size_t i = std::size_t(gy(ky)) * W + std::size_t(gx(kx));
                if (!lit[i]) continue;
                if (skip && idle(i, t)) out[i] = kIdle;
                else idx.push_back(i);
            }
            cast(idx.data(), idx.size(), t, out);
            return idx.size();
        };
        // Uniform cells take their corners' value: each fills the pixels it owns, its
        // half-open rectangle (and the image's last row and column).
        auto fill = [&](const std::vector<Cell>& leaves) {
            for (const Cell& c : leaves) {
                const int xe = c.x1 == width - 1 ? width : c.x1, ye = c.y1 == height - 1 ? height : c.y1;
                const std::uint8_t v = c.value;
                for (int y = c.y0; y < ye; ++y) {
                    std::uint8_t* __restrict row = out + std::size_t(y) * W;
                    for (int x = c.x0; x < xe; ++x) {
                        const std::uint8_t m = std::uint8_t(-std::uint8_t(row[x] == kUnknown)); // 0xff where unknown
                        row[x] = std::uint8_t((row[x] & ~m) | (v & m));
                    }
                }
            }
        };
        if (threads <= 1) {
            // One thread: a sweep down the image, band by band, while its rows are in cache.
            std::vector<std::size_t> idx;
            std::vector<Cell> leaves;
            init_rows(0, 1);
            std::size_t r = grid_row(0, idx);
            for (int ky = 0; ky + 1 < gh; ++ky) {
                init_rows(gy(ky) + 1, gy(ky + 1) + 1);
                r += grid_row(ky + 1, idx);
                leaves.clear();
                r += refine_band(t, gw, ky, gx, gy, out, leaves);
                fill(leaves);
                // The band's rows are final (the next band starts at its last row).
                pack.upto(ky + 2 < gh ? std::size_t(gy(ky + 1)) * W : n);
            }
            pack.upto(n);
            return r;
        }
        parallel_rows(height, threads, [&](int y) { init_rows(y, y + 1); });
        parallel_rows(gh, threads, [&](int ky) {
            std::vector<std::size_t> idx;
            rays += grid_row(ky, idx);
        });
        // One band per row of grid cells; neighbouring bands share the grid row between
        // them (its midpoints), so the even bands are refined first, then the odd ones.
        std::vector<std::vector<Cell>> leaves(std::size_t(gh - 1));
        for (int parity = 0; parity < 2; ++parity)
            parallel_rows(gh / 2, threads, [&](int b) {
                const int ky = 2 * b + parity;
                if (ky + 1 >= gh) return;
                rays += refine_band(t, gw, ky, gx, gy, out, leaves[std::size_t(ky)]);
            });
        parallel_rows(int(leaves.size()), threads, [&](int ky) { fill(leaves[std::size_t(ky)]); });
        pack.upto(n);
        return rays;
    }

    /// The quadtree refinement of grid cell row ky (docs above), breadth first so that
    /// each level's new corners are cast together in packets. Returns the rays cast; the
    /// uniform cells go to `leaves`.
    template <class GX, class GY>
    std::size_t refine_band(const ShadowTarget& t, int gw, int ky, const GX& gx, const GY& gy, std::uint8_t* out,
                            std::vector<Cell>& leaves) const {
        const bool skip = !nxyz.empty();
        std::vector<Cell> cells, next;
        std::vector<std::size_t> pending;
        for (int kx = 0; kx + 1 < gw; ++kx) cells.push_back(Cell{gx(kx), gy(ky), gx(kx + 1), gy(ky + 1), 0});
        std::size_t rays = 0;
        const std::size_t W = std::size_t(width);
        auto at = [&](int x, int y) { return std::size_t(y) * W + std::size_t(x); };
        auto want = [&](int x, int y) { // a new corner: cast unless known or queued
            const std::size_t i = at(x, y);
            if (out[i] == kUnknown) {
                out[i] = kQueued;
                pending.push_back(i);
            }
        };
        while (!cells.empty()) {
            next.clear();
            pending.clear();
            for (Cell c : cells) {
                const std::size_t i00 = at(c.x0, c.y0), i10 = at(c.x1, c.y0), i01 = at(c.x0, c.y1), i11 = at(c.x1, c.y1);
                // Uniform: the lit corners where the light adds something (one at least)
                // agree. Unlit pixels keep their value (visible), lit ones take the
                // corners'. A cell whose lit corners are all idle is idle throughout.
                const std::uint8_t a00 = lit[i00], a10 = lit[i10], a01 = lit[i01], a11 = lit[i11];
                const std::uint8_t l00 = a00 && out[i00] != kIdle, l10 = a10 && out[i10] != kIdle,
                                   l01 = a01 && out[i01] != kIdle, l11 = a11 && out[i11] != kIdle;
                const int nlit = l00 + l10 + l01 + l11;
                if (nlit == 0 && a00 + a10 + a01 + a11 > 0) { // lit corners, all idle
                    c.value = kIdle;
                    leaves.push_back(c);
                    continue;
                }
                if (nlit > 0) {
                    const std::uint8_t v = l00 ? out[i00] : l10 ? out[i10] : l01 ? out[i01] : out[i11];
                    if ((!l00 || out[i00] == v) && (!l10 || out[i10] == v) && (!l01 || out[i01] == v) &&
                        (!l11 || out[i11] == v)) {
                        c.value = v;
                        // A run along the row: the fill's loops get long.
                        Cell* last = leaves.empty() ? nullptr : &leaves.back();
                        if (last && last->y0 == c.y0 && last->y1 == c.y1 && last->x1 == c.x0 && last->value == v)
                            last->x1 = c.x1;
                        else
                            leaves.push_back(c);
                        continue;
                    }
                }
                const int w = c.x1 - c.x0, h = c.y1 - c.y0;
                if (w <= 1 && h <= 1) continue; // every pixel it owns is a corner, cast
                if (nlit == 0 && !any_lit(c)) continue;
                const int xm = w > 1 ? c.x0 + w / 2 : c.x0, ym = h > 1 ? c.y0 + h / 2 : c.y0;
                if (w > 1) {
                    want(xm, c.y0);
                    want(xm, c.y1);
                }
                if (h > 1) {
                    want(c.x0, ym);
                    want(c.x1, ym);
                }
                if (w > 1 && h > 1) want(xm, ym);
                if (w > 1 && h > 1) {
                    next.push_back(Cell{c.x0, c.y0, xm, ym, 0});
                    next.push_back(Cell{xm, c.y0, c.x1, ym, 0});
                    next.push_back(Cell{c.x0, ym, xm, c.y1, 0});
                    next.push_back(Cell{xm, ym, c.x1, c.y1, 0});
                } else if (w > 1) {
                    next.push_back(Cell{c.x0, c.y0, xm, c.y1, 0});
                    next.push_back(Cell{xm, c.y0, c.x1, c.y1, 0});
                } else {
                    next.push_back(Cell{c.x0, c.y0, c.x1, ym, 0});
                    next.push_back(Cell{c.x0, ym, c.x1, c.y1, 0});
                }
            }
            // Unlit new corners need no ray (they stay visible, and are never uniform),
            // nor do idle ones.
            std::size_t k = 0;
            for (std::size_t i : pending)
                if (!lit[i]) out[i] = kVisible;
                else if (skip && idle(i, t)) out[i] = kIdle;
                else pending[k++] = i;
            pending.resize(k);
            cast(pending.data(), pending.size(), t, out);
            rays += pending.size();
            cells.swap(next);
        }
        return rays;
    }

    /// Whether cell c owns a lit pixel (its half-open rectangle, the image's last row
    /// and column included).
    bool any_lit(const Cell& c) const {
        const int xe = c.x1 == width - 1 ? width : c.x1, ye = c.y1 == height - 1 ? height : c.y1;
        for (int y = c.y0; y < ye; ++y) {
            const std::uint8_t* row = lit.data() + std::size_t(y) * std::size_t(width);
            std::uint8_t any = 0;
            for (int x = c.x0; x < xe; ++x) any |= row[x];
            if (any) return true;
        }
        return false;
    }

    const Kept* find(const PlaneKey& k) {
        for (auto it = kept.begin(); it != kept.end(); ++it)
            if (it->generation == generation && it->key == k) {
                kept.splice(kept.end(), kept, it); // most recently used last
                return &kept.back();
            }
        return nullptr;
    }

    /// Keeps a plane under k, packed (pack_plane, n points).
    void keep(const PlaneKey& k, std::vector<std::uint8_t> bits) {
        const std::size_t add = bits.size();
        while (!kept.empty() && (kept_bytes + add > kPlaneBudget || kept.front().generation != generation)) {
            kept_bytes -= kept.front().bits.size();
            kept.pop_front();
        }
        kept_bytes += add;
        kept.push_back({k, generation, std::move(bits)});
    }
};

ShadowBuilder::ShadowBuilder() : impl_(std::make_unique<Impl>()) {}
ShadowBuilder::~ShadowBuilder() = default;

const std::uint8_t* ShadowBuilder::build(const std::vector<Mesh>& occluders, const ShadowPoints& pts,
                                         const std::vector<ShadowTarget>& targets, const ShadeOptions& o,
                                         ShadeStats& st, std::size_t& stride, std::size_t& bytes) {
    const auto t0 = Clock::now();
    if (o.shadows == ShadowMode::Fast && (o.shadow_stride < 2 || o.shadow_stride > 64))
        throw ValidationError("shadow_stride", "must be in [2, 64] pixels, got " + std::to_string(o.shadow_stride));
    Impl& im = *impl_;
    im.set_occluders(occluders);
    im.set_points(pts);
    const std::size_t n = std::size_t(pts.width) * std::size_t(pts.height);
    stride = (n + CLS_PIXEL_PADDING - 1) / CLS_PIXEL_PADDING * CLS_PIXEL_PADDING + CLS_VIS_PAD;
    bytes = std::max<std::size_t>(targets.size(), 1) * stride;
    if (im.assembled_generation != im.generation || im.assembled_stride != stride) {
        im.slot_keys.clear();
        im.assembled_generation = im.generation;
        im.assembled_stride = stride;
    }
    if (im.assembled.size() < bytes) im.assembled.resize(bytes, kVisible);
    const int mode = o.shadows == ShadowMode::Exact ? 0 : 1;
    const int fast_stride = mode == 0 ? 0 : o.shadow_stride;
    std::size_t built = 0;
    std::atomic<std::size_t> rays{0};
    std::vector<std::size_t> todo; // the slots whose plane is cast
    std::vector<PlaneKey> keys(targets.size());
    for (std::size_t j = 0; j < targets.size(); ++j) {
        const ShadowTarget& t = targets[j];
        const PlaneKey key{t.directional, t.target.x, t.target.y, t.target.z, mode, fast_stride,
                           {t.range, t.spot ? t.axis.x : 0.0, t.axis.y, t.axis.z, t.cos_outer, t.exponent,
                            t.emitter ? 1.0 : 0.0, t.emitter_normal.x, t.emitter_normal.y, t.emitter_normal.z}};
        keys[j] = key;
        if (j < im.slot_keys.size() && im.slot_keys[j] == key) continue; // already in place
        std::uint8_t* dst = im.assembled.data() + j * stride;
        if (const Impl::Kept* k = im.find(key)) unpack_plane(k->bits, n, dst);
        else todo.push_back(j);
        std::memset(dst + n, kVisible, stride - n);
    }
    // Planes in whole rounds of the threads: one per thread at a time (each cast by one
    // thread, nothing to synchronise within it); the rest: all threads on each.
    const int threads = hardware_threads();
    const std::size_t whole = todo.size() / std::size_t(threads) * std::size_t(threads);
    std::vector<std::vector<std::uint8_t>> packed(todo.size());
    auto one = [&](std::size_t q, int plane_threads) {
        std::uint8_t* plane = im.assembled.data() + todo[q] * stride;
        rays += im.compute(targets[todo[q]], o, plane, plane_threads, packed[q]);
    };
    parallel_rows(int(whole), threads, [&](int q) { one(std::size_t(q), 1); });
    for (std::size_t q = whole; q < todo.size(); ++q) one(q, threads);
    for (std::size_t q = 0; q < todo.size(); ++q) im.keep(keys[todo[q]], std::move(packed[q]));
    built = todo.size();
    if (im.slot_keys.size() < targets.size()) im.slot_keys.resize(targets.size(), PlaneKey{false, 0.0, 0.0, 0.0, -1, -1, {}});
    for (std::size_t j = 0; j < targets.size(); ++j) im.slot_keys[j] = keys[j];
    st.shadow_planes += targets.size();
    st.shadow_planes_built += built;
    st.shadow_rays += rays;
    st.shadow_ms += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    return im.assembled.data();
}

} // namespace clshade::detail
