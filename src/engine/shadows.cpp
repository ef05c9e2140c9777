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
/// Planes kept for reuse, in bytes (beyond this the least recently used go first).
constexpr std::size_t kPlaneBudget = std::size_t(512) << 20;

/// Runs f(row) for rows [0, n) on the machine's cores.
template <class F>
void parallel_rows(int n, F&& f) {
    const int threads = std::max(1, std::min<int>(int(std::thread::hardware_concurrency()), n));
    std::atomic<int> next{0};
    auto work = [&] {
        for (int r = next++; r < n; r = next++) f(r);
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
    for (std::thread& t : pool) t.join();
}

/// A plane's identity besides the points and occluders: its target and the mode.
struct PlaneKey {
    bool directional;
    double x, y, z;
    int mode, stride;
    bool operator<(const PlaneKey& o) const {
        return std::tie(directional, x, y, z, mode, stride) < std::tie(o.directional, o.x, o.y, o.z, o.mode, o.stride);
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

    // The points of the last frame.
    std::uint64_t points_id = 0;
    int width = 0, height = 0;
    std::vector<float> px, py, pz;
    std::vector<std::uint8_t> lit;
    std::uint64_t generation = 0; ///< bumped when points or occluders change: planes expire

    // Planes kept for reuse, least recently used first.
    struct Kept {
        PlaneKey key;
        std::uint64_t generation;
        std::vector<std::uint8_t> plane;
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

    void set_points(const ShadowPoints& p) {
        const std::size_t n = std::size_t(p.width) * std::size_t(p.height);
        if (p.id != 0 && p.id == points_id && p.width == width && p.height == height) return;
        const bool same = p.id == 0 && points_id == 0 && p.width == width && p.height == height &&
                          std::equal(px.begin(), px.end(), p.p[0], [](float a, float b) { return std::memcmp(&a, &b, 4) == 0; }) &&
                          std::memcmp(py.data(), p.p[1], n * 4) == 0 && std::memcmp(pz.data(), p.p[2], n * 4) == 0 &&
                          std::memcmp(lit.data(), p.lit, n) == 0;
        if (same) return;
        points_id = p.id;
        width = p.width;
        height = p.height;
        px.assign(p.p[0], p.p[0] + n);
        py.assign(p.p[1], p.p[1] + n);
        pz.assign(p.p[2], p.p[2] + n);
        lit.assign(p.lit, p.lit + n);
        ++generation;
    }

    /// The shadow ray of point i towards target t, in the occluders' frame; false where
    /// none is needed (the point is not finite, or the light within delta of it).
    bool ray_of(std::size_t i, const ShadowTarget& t, float org[3], float dir[3], float& tnear, float& tfar) const {
        const glm::dvec3 P(px[i], py[i], pz[i]);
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
            D = toward / dist;
        }
        for (int c = 0; c < 3; ++c) {
            org[c] = float(P[c] - centre[c]);
            dir[c] = float(D[c]);
        }
        tnear = float(delta);
        // The open segment: the light's own position is not part of it.
        tfar = std::isfinite(dist) ? std::nextafter(float(dist), 0.0f) : std::numeric_limits<float>::infinity();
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
    std::size_t compute(const ShadowTarget& t, const ShadeOptions& o, std::uint8_t* out) const {
        const std::size_t n = std::size_t(width) * std::size_t(height);
        std::atomic<std::size_t> rays{0};
        const int s = o.shadow_stride;
        if (o.shadows == ShadowMode::Exact || height < 2 || width < 2) {
            // Rows of an image; a one-row dispatch (vertices, facets) in chunks.
            const std::size_t per_row = height > 1 ? std::size_t(width) : 4096;
            const int rows = int((n + per_row - 1) / per_row);
            parallel_rows(rows, [&](int y) {
                std::vector<std::size_t> idx;
                for (std::size_t i = std::size_t(y) * per_row, e = std::min(n, i + per_row); i < e; ++i) {
                    out[i] = kVisible;
                    if (lit[i]) idx.push_back(i);
                }
                cast(idx.data(), idx.size(), t, out);
                rays += idx.size();
            });
            return rays;
        }
        // Fast: rays at the grid points (x, y multiples of s, and the last row/column);
        // a cell whose four corners are lit and agree takes their value; any other
        // cell casts a ray at each of its lit pixels.
        const int gw = (width - 1 + s - 1) / s + 1, gh = (height - 1 + s - 1) / s + 1;
        auto gx = [&](int k) { return std::min(k * s, width - 1); };
        auto gy = [&](int k) { return std::min(k * s, height - 1); };
        constexpr std::uint8_t kUnknown = 1;
        std::vector<std::uint8_t> grid(std::size_t(gw) * std::size_t(gh));
        parallel_rows(gh, [&](int ky) {
            std::vector<std::size_t> idx;
            for (int kx = 0; kx < gw; ++kx) {
                const std::size_t i = std::size_t(gy(ky)) * std::size_t(width) + std::size_t(gx(kx));
                if (lit[i]) idx.push_back(i);
            }
            cast(idx.data(), idx.size(), t, out);
            for (int kx = 0; kx < gw; ++kx) {
                const std::size_t i = std::size_t(gy(ky)) * std::size_t(width) + std::size_t(gx(kx));
                grid[std::size_t(ky) * std::size_t(gw) + std::size_t(kx)] = lit[i] ? out[i] : kUnknown;
            }
            rays += idx.size();
        });
        parallel_rows(gh - 1, [&](int ky) {
            std::vector<std::size_t> idx; // pixels of this cell row that need a ray
            const int y0 = gy(ky), y1 = ky + 2 == gh ? height : gy(ky + 1); // the last cell row takes its end row
            for (int kx = 0; kx + 1 < gw; ++kx) {
                const std::uint8_t* g0 = &grid[std::size_t(ky) * std::size_t(gw) + std::size_t(kx)];
                const std::uint8_t* g1 = g0 + gw;
                const std::uint8_t v = g0[0];
                const bool uniform = v != kUnknown && g0[1] == v && g1[0] == v && g1[1] == v;
                const int x0 = gx(kx), x1 = kx + 2 == gw ? width : gx(kx + 1);
                for (int y = y0; y < y1; ++y)
                    for (int x = x0; x < x1; ++x) {
                        const std::size_t i = std::size_t(y) * std::size_t(width) + std::size_t(x);
                        if (!lit[i]) out[i] = kVisible;
                        else if (uniform) out[i] = v;
                        else idx.push_back(i);
                    }
            }
            cast(idx.data(), idx.size(), t, out);
            rays += idx.size();
        });
        return rays;
    }

    const std::vector<std::uint8_t>* find(const PlaneKey& k) {
        for (auto it = kept.begin(); it != kept.end(); ++it)
            if (it->generation == generation && it->key == k) {
                kept.splice(kept.end(), kept, it); // most recently used last
                return &kept.back().plane;
            }
        return nullptr;
    }

    void keep(const PlaneKey& k, std::vector<std::uint8_t> plane) {
        kept_bytes += plane.size();
        kept.push_back({k, generation, std::move(plane)});
        while (kept.size() > 1 && (kept_bytes > kPlaneBudget || kept.front().generation != generation)) {
            kept_bytes -= kept.front().plane.size();
            kept.pop_front();
        }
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
    std::size_t built = 0, rays = 0;
    for (std::size_t j = 0; j < targets.size(); ++j) {
        const ShadowTarget& t = targets[j];
        const PlaneKey key{t.directional, t.target.x, t.target.y, t.target.z, mode, fast_stride};
        if (j < im.slot_keys.size() && im.slot_keys[j] == key) continue; // already in place
        std::uint8_t* dst = im.assembled.data() + j * stride;
        if (const std::vector<std::uint8_t>* p = im.find(key)) {
            std::memcpy(dst, p->data(), n);
        } else {
            std::vector<std::uint8_t> plane(n);
            rays += im.compute(t, o, plane.data());
            std::memcpy(dst, plane.data(), n);
            im.keep(key, std::move(plane));
            ++built;
        }
        std::memset(dst + n, kVisible, stride - n);
        if (im.slot_keys.size() <= j) im.slot_keys.resize(j + 1, PlaneKey{false, 0.0, 0.0, 0.0, -1, -1});
        im.slot_keys[j] = key;
    }
    st.shadow_planes += targets.size();
    st.shadow_planes_built += built;
    st.shadow_rays += rays;
    st.shadow_ms += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    return im.assembled.data();
}

} // namespace clshade::detail
