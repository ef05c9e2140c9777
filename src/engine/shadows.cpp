// The visibility input of kernels/shadow.cl: shadow rays cast with Embree 3.
//
// docs/model.md section 7 defines vis by exact ray casting in double: the open segment
// from P (starting delta = 1e-4 (1 + max |P_i|) away; with a scene's shadow_bias b, from
// P + b n starting b away) to the light, against two-sided triangles. Here the occluders and the ray origins are taken relative to the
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
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <functional>
#include <limits>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <new>
#include <thread>
#include <tuple>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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

/// The fast grid's working lists (ShadowBuilder::Impl::refine_band), one per thread,
/// kept across bands and builds.
struct Scratch {
    std::vector<Cell> cells, next;
    std::vector<std::size_t> pending;       ///< the level's new corners: their points
    std::vector<std::uint8_t*> pending_at;  ///< and their states
    std::vector<std::uint8_t> top_lit;      ///< any_lit of the band's grid cells, in order
    std::vector<std::uint8_t> inner;        ///< the states of the rows between its grid rows
    std::vector<std::uint8_t*> rows;        ///< row y0 + r's states: rows[r]
};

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

/// The threads a build may use: the machine's cores.
int hardware_threads() { return std::max(1, int(std::thread::hardware_concurrency())); }

/// Threads kept from build to build (starting one took about 0.2 ms in a VM here, 2%
/// of a fast build): run(n, threads, f) runs f(row, worker) for rows [0, n) on up to
/// `threads` threads, the caller's among them (worker 0; 1 thread: inline, nothing
/// woken), rows shared out as they come; worker in [0, threads) names the thread
/// running the row. The first exception a row throws is rethrown, once every row has
/// run or been given up.
class Workers {
public:
    Workers() = default;
    Workers(const Workers&) = delete;
    Workers& operator=(const Workers&) = delete;
    ~Workers() {
        {
            std::lock_guard<std::mutex> lock(mutex_);
            stop_ = true;
        }
        wake_.notify_all();
        for (std::thread& t : pool_) t.join();
    }

    template <class F>
    void run(int n, int threads, F&& f) {
        threads = std::max(1, std::min(threads, n));
        failed_ = false;
        if (threads == 1) {
            for (int r = 0; r < n; ++r) f(r, 0);
            return;
        }
        std::atomic<int> next{0};
        std::exception_ptr error;
        std::mutex error_mutex;
        const std::function<void(int)> work = [&](int worker) {
            try {
                for (int r = next++; r < n && !failing(); r = next++) f(r, worker);
            } catch (...) {
                std::lock_guard<std::mutex> lock(error_mutex);
                if (!error) error = std::current_exception();
                failed_ = true;
            }
        };
        while (int(pool_.size()) < threads - 1) {
            const int index = int(pool_.size()) + 1;
            pool_.emplace_back([this, index] { serve(index); });
        }
        {
            std::lock_guard<std::mutex> lock(mutex_);
            job_ = &work;
            helpers_ = threads - 1;
            running_ = threads - 1;
            ++round_;
        }
        wake_.notify_all();
        work(0);
        {
            std::unique_lock<std::mutex> lock(mutex_);
            done_.wait(lock, [&] { return running_ == 0; });
            job_ = nullptr;
        }
        if (error) std::rethrow_exception(error);
    }

    /// Whether a row of the run under way has thrown (a row waiting on another row can
    /// give up: the run rethrows that row's exception).
    bool failing() const { return failed_.load(std::memory_order_relaxed); }

private:
    void serve(int index) {
        std::uint64_t seen = 0;
        std::unique_lock<std::mutex> lock(mutex_);
        for (;;) {
            wake_.wait(lock, [&] { return stop_ || (round_ != seen && index <= helpers_); });
            if (stop_) return;
            seen = round_;
            const std::function<void(int)>* job = job_;
            lock.unlock();
            (*job)(index);
            lock.lock();
            if (--running_ == 0) done_.notify_one();
        }
    }

    std::vector<std::thread> pool_;
    std::mutex mutex_;
    std::condition_variable wake_, done_;
    const std::function<void(int)>* job_ = nullptr;
    std::uint64_t round_ = 0;
    int helpers_ = 0, running_ = 0;
    bool stop_ = false;
    std::atomic<bool> failed_{false};
};

/// The low bits of eight state bytes as one byte, byte k to bit k: a multiply that
/// gathers them (the plane the kernel reads: a bit per point, 1 visible; docs/model.md
/// section 7). Of the build's states, kVisible and kUnknown (an unlit pixel, or one of
/// a visible uniform cell) pack to 1, kHidden and kIdle to 0.
inline std::uint8_t pack8(std::uint64_t bytes) {
    return std::uint8_t(((bytes & 0x0101010101010101ull) * 0x0102040810204080ull) >> 56);
}

/// Packs words [w0, w1) of n state bytes (word w: points 8w .. 8w + 7) into bits[w0, w1).
void pack_words(const std::uint8_t* in, std::size_t n, std::uint8_t* bits, std::size_t w0, std::size_t w1) {
    const std::size_t full = std::min(w1, n / 8);
    std::size_t w = w0;
#if defined(__SSE2__)
    for (; w + 2 <= full; w += 2) { // 16 states at a time: each low bit to the sign bit, gathered
        const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(in + 8 * w));
        const int m = _mm_movemask_epi8(_mm_slli_epi16(v, 7));
        bits[w] = std::uint8_t(m);
        bits[w + 1] = std::uint8_t(m >> 8);
    }
#endif
    for (; w < full; ++w) {
        std::uint64_t bytes;
        std::memcpy(&bytes, in + 8 * w, 8);
        bits[w] = pack8(bytes);
    }
    if (full < w1 && full >= w0 && 8 * full < n) { // the last, partial word
        std::uint64_t bytes = 0;
        std::memcpy(&bytes, in + 8 * full, n - 8 * full);
        bits[full] = pack8(bytes);
    }
}

/// A plane's identity besides the points and occluders: its target and the mode.
/// The region where the light adds something (ShadowTarget) is part of it: a change of a
/// spot's cone or of a range rebuilds the plane, one of colour or attenuation does not.
struct PlaneKey {
    bool directional;
    double x, y, z;
    int mode, stride;
    std::array<double, 10> region; ///< range, spot (axis, cosines, exponent), emitter normal
    double bias;                   ///< the scene's shadow_bias
    bool operator<(const PlaneKey& o) const {
        return std::tie(directional, x, y, z, mode, stride, region, bias) <
               std::tie(o.directional, o.x, o.y, o.z, o.mode, o.stride, o.region, o.bias);
    }
    bool operator==(const PlaneKey& o) const { return !(*this < o) && !(o < *this); }
};

/// A slot's key while it holds no plane (no mode is -1).
const PlaneKey kNoPlane{false, 0.0, 0.0, 0.0, -1, -1, {}, 0.0};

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
    Workers workers_; ///< the builds' threads besides the caller's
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
        reach = lo.x <= hi.x ? 0.5 * glm::length(hi - lo) * 1.001 + 1e-30 : 0.0;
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

    /// Points [i0, i0 + m) of p's position and normal planes as pn holds them.
    static void interleave(const ShadowPoints& p, std::size_t i0, std::size_t m, float* __restrict out) {
        const float* __restrict px = p.p[0] + i0;
        const float* __restrict py = p.p[1] + i0;
        const float* __restrict pz = p.p[2] + i0;
        if (p.n[0] && p.n[1] && p.n[2]) {
            const float* __restrict nx = p.n[0] + i0;
            const float* __restrict ny = p.n[1] + i0;
            const float* __restrict nz = p.n[2] + i0;
            for (std::size_t i = 0; i < m; ++i) {
                out[6 * i] = px[i], out[6 * i + 1] = py[i], out[6 * i + 2] = pz[i];
                out[6 * i + 3] = nx[i], out[6 * i + 4] = ny[i], out[6 * i + 5] = nz[i];
            }
        } else {
            for (std::size_t i = 0; i < m; ++i) {
                out[6 * i] = px[i], out[6 * i + 1] = py[i], out[6 * i + 2] = pz[i];
                out[6 * i + 3] = out[6 * i + 4] = out[6 * i + 5] = 0.0f;
            }
        }
    }
    /// Whether p's points are pn, bit for bit (an early exit at the first difference).
    bool same_points(const ShadowPoints& p, std::size_t n) const {
        if (pn.size() != 6 * n) return false;
        constexpr std::size_t kBlock = 1024;
        float block[6 * kBlock];
        for (std::size_t i0 = 0; i0 < n; i0 += kBlock) {
            const std::size_t m = std::min(kBlock, n - i0);
            interleave(p, i0, m, block);
            if (std::memcmp(block, pn.data() + 6 * i0, m * 6 * sizeof(float)) != 0) return false;
        }
        return true;
    }

    /// The frame's points: kept as they are while their id (or, without one, their
    /// values) stay the same; otherwise copied, and every plane expires.
    void set_points(const ShadowPoints& p) {
        const std::size_t n = std::size_t(p.width) * std::size_t(p.height);
        const bool with_normals = p.n[0] != nullptr && p.n[1] != nullptr && p.n[2] != nullptr;
        const bool same_shape = p.width == width && p.height == height && with_normals == normals;
        const bool known = p.id != 0 || p.frame != 0;
        if (known && p.id == points_id && p.frame == points_frame && same_shape) return;
        if (!known && same_shape && std::memcmp(lit.data(), p.lit, n) == 0 &&
            same_points(p, n))
            return;
        points_id = p.id;
        points_frame = p.frame;
        width = p.width;
        height = p.height;
        normals = with_normals;
        ShadowPoints q = p;
        if (!normals) q.n[0] = q.n[1] = q.n[2] = nullptr;
        pn.resize(6 * n);
        interleave(q, 0, n, pn.data());
        lit.assign(p.lit, p.lit + n);
        ++generation;
    }

    /// Whether light t adds nothing at point i whatever the visibility (ShadowTarget):
    /// the reference's own zero tests (reference::add_positional, add_light, spot_factor,
    /// emitter_factor, the range window), from the same double values. Far from a test's
    /// boundary its sign decides; near it the value is formed as the reference forms it.
    /// False where the normals are not known, or not finite.
    bool idle(std::size_t i, const ShadowTarget& t) const {
        if (!normals) return false;
        const float* r = pn.data() + 6 * i;
        const glm::dvec3 P(r[0], r[1], r[2]);
        const glm::dvec3 N(r[3], r[4], r[5]);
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

    /// Embree takes ray origins within about 1.8e18 (its FLT_LARGE) of the occluders'
    /// frame; a ray from farther (a far point, a shadow_bias of 1e30) starts where it
    /// enters the sphere `reach` about the occluders instead (t_start along D; 0 for a
    /// near origin). False: the segment [delta, dist) misses that sphere, nothing hides it.
    bool near_occluders(const glm::dvec3& rel, const glm::dvec3& D, double delta, double dist,
                        double& t_start) const {
        constexpr double kFar = 1e18;
        t_start = 0;
        if (std::max({std::abs(rel.x), std::abs(rel.y), std::abs(rel.z)}) <= kFar) return true;
        const double b = glm::dot(rel, D);
        const double disc = b * b - (glm::dot(rel, rel) - reach * reach);
        if (!(disc >= 0)) return false;
        const double root = std::sqrt(disc);
        const double t0 = -b - root, t1 = -b + root;
        if (!(t1 > delta) || !(t0 < dist)) return false;
        t_start = std::max(t0, delta);
        return true;
    }

    /// The shadow ray of point i towards target t, in the occluders' frame; false where
    /// none is needed (the point is not finite, or the light within delta of it).
    bool ray_of(std::size_t i, const ShadowTarget& t, float org[3], float dir[3], float& tnear, float& tfar) const {
        const float* r = pn.data() + 6 * i;
        glm::dvec3 P(r[0], r[1], r[2]);
        if (!std::isfinite(P.x) || !std::isfinite(P.y) || !std::isfinite(P.z)) return false;
        // A scene's shadow_bias: the ray starts that far along the normal, and skips
        // that much (reference::shadow_origin); else the default offset from P.
        const double delta = bias > 0 ? bias : reference::shadow_offset(P);
        if (bias > 0 && normals) P = reference::shadow_origin(P, glm::dvec3(r[3], r[4], r[5]), bias);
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
        glm::dvec3 rel = P - centre;
        double t_start = 0; // where the ray handed to Embree starts, along D
        if (!near_occluders(rel, D, delta, dist, t_start)) return false;
        if (t_start > 0) {
            rel += t_start * D;
            dist -= t_start;
        }
        for (int c = 0; c < 3; ++c) {
            org[c] = float(rel[c]);
            dir[c] = float(D[c]);
        }
        tnear = float(std::max(delta - t_start, 0.0));
        // The open segment: the light's own position is not part of it.
        // (float(dist) >= delta > 0: the next float towards 0 is one ulp down.)
        if (std::isfinite(dist)) {
            std::uint32_t u;
            const float fd = float(dist);
            std::memcpy(&u, &fd, 4);
            --u;
            std::memcpy(&tfar, &u, 4);
        } else {
            tfar = std::numeric_limits<float>::infinity();
        }
        return tfar > tnear;
    }

    /// The visibility of points idx[0..n) towards t into out[k] (kVisible or kHidden), 16 rays a packet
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
                out[k0 + k] = valid[k] && r.tfar[k] < 0 ? kHidden : kVisible;
        }
    }

    /// cast, with the results put at *at[k].
    void cast_to(const std::size_t* idx, std::uint8_t* const* at, std::size_t n, const ShadowTarget& t) const {
        constexpr std::size_t kBatch = 256;
        std::uint8_t hit[kBatch];
        for (std::size_t k0 = 0; k0 < n; k0 += kBatch) {
            const std::size_t m = std::min(kBatch, n - k0);
            cast(idx + k0, m, t, hit);
            for (std::size_t k = 0; k < m; ++k) *at[k0 + k] = hit[k];
        }
    }

    /// Whether a build of width x height points in mode o uses the fast grid (it needs
    /// an image: a one-row dispatch of vertices or facets gets a ray per point).
    bool grid(const ShadeOptions& o) const { return o.shadows == ShadowMode::Fast && height >= 2 && width >= 2; }

    /// One plane, a ray per lit point (the exact mode, and any one-row dispatch), into
    /// bits: chunks of whole bytes, so threads never share one.
    std::size_t compute(const ShadowTarget& t, std::uint8_t* bits, int threads) {
        const std::size_t n = std::size_t(width) * std::size_t(height);
        std::atomic<std::size_t> rays{0};
        const bool skip = normals;
        constexpr std::size_t kChunk = 4096;
        const int chunks = int((n + kChunk - 1) / kChunk);
        workers_.run(chunks, threads, [&](int c, int) {
            std::vector<std::size_t> idx;
            std::uint8_t state[kChunk];
            std::uint8_t hit[kChunk];
            const std::size_t i0 = std::size_t(c) * kChunk, m = std::min(n - i0, kChunk);
            for (std::size_t k = 0; k < m; ++k) {
                const std::size_t i = i0 + k;
                state[k] = kVisible;
                if (!lit[i]) continue;
                if (skip && idle(i, t)) state[k] = kHidden; // the kernel multiplies it by 0 anyway
                else idx.push_back(i);
            }
            cast(idx.data(), idx.size(), t, hit);
            for (std::size_t k = 0; k < idx.size(); ++k) state[idx[k] - i0] = hit[k];
            rays += idx.size();
            pack_words(state, m, bits + i0 / 8, 0, (m + 7) / 8);
        });
        return rays;
    }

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
                             const std::vector<std::uint8_t*>& copies, int threads) {
        const std::size_t planes = ts.size();
        const std::size_t W = std::size_t(width);
        std::atomic<std::size_t> rays{0};
        const int gw = (width - 1 + s - 1) / s + 1, gh = (height - 1 + s - 1) / s + 1;
        auto gx = [&](int k) { return std::min(k * s, width - 1); };
        auto gy = [&](int k) { return std::min(k * s, height - 1); };
        const bool skip = normals;
        const std::uint8_t* const lit_of = lit.data();
        // A row's states: every pixel starts unknown. An unknown pixel packs visible,
        // and those left unknown are the visible ones: unlit pixels (a corner among them
        // is settled visible, with no ray) and the pixels of visible uniform cells, which
        // are therefore never filled.
        auto init_row = [&](std::uint8_t* dst) { std::memset(dst, kUnknown, W); };
        // The states: the grid rows', per plane, for the whole build (edge(q, ky)); the
        // rows between two grid rows are a band's, in a buffer of its thread while the
        // band is refined, filled and packed (in cache throughout).
        if (edges_.size() < planes * std::size_t(gh) * W) edges_.resize(planes * std::size_t(gh) * W);
        auto edge = [&](std::size_t q, int ky) { return edges_.data() + (q * std::size_t(gh) + std::size_t(ky)) * W; };
        for (std::size_t q = 0; q < planes; ++q) zero_shared(bits[q]), zero_shared(copies[q]);
        // Grid rows [ky0, ky1) of every plane: their states, then their grid points'
        // rays, in columns of kBlock grid points (a packet's rays start close together:
        // coherent traversal).
        constexpr int kBlock = 8;
        if (scratch_.size() < std::size_t(threads)) scratch_.resize(std::size_t(threads));
        auto grid_rows = [&](int ky0, int ky1, Scratch& scratch) {
            std::vector<std::size_t>& idx = scratch.pending;
            std::vector<std::uint8_t*>& at = scratch.pending_at;
            // Their points, from memory once (every plane reads them; the first would
            // wait on each in turn). A point's 24 bytes can straddle two lines.
            for (int ky = ky0; ky < ky1; ++ky)
                for (int kx = 0; kx < gw; ++kx) {
                    const float* r = pn.data() + 6 * (std::size_t(gy(ky)) * W + std::size_t(gx(kx)));
                    __builtin_prefetch(r);
                    __builtin_prefetch(r + 5);
                }
            for (std::size_t q = 0; q < planes; ++q) {
                for (int ky = ky0; ky < ky1; ++ky) init_row(edge(q, ky));
                idx.clear();
                at.clear();
                for (int kx0 = 0; kx0 < gw; kx0 += kBlock)
                    for (int ky = ky0; ky < ky1; ++ky)
                        for (int kx = kx0; kx < std::min(gw, kx0 + kBlock); ++kx) {
                            const std::size_t i = std::size_t(gy(ky)) * W + std::size_t(gx(kx));
                            if (!lit_of[i]) continue;
                            std::uint8_t* st = edge(q, ky) + gx(kx);
                            if (skip && idle(i, *ts[q])) *st = kIdle;
                            else idx.push_back(i), at.push_back(st);
                        }
                cast_to(idx.data(), at.data(), idx.size(), *ts[q]);
                rays += idx.size();
            }
        };
        // The bands. A band's grid rows are shared with its neighbours (their midpoints),
        // so an odd band is refined only once the even bands on either side are done,
        // and a grid row is filled and packed once every band it borders is. An even
        // band casts its grid rows' rays first (every grid row is an even band's; the
        // last may be left over: the last even band's then), just before it refines,
        // while their points are in cache. The bands go out in one pass, in the order
        // E0 E2 E4 O1 E6 O3 E8 O5 ...: an odd band comes two even bands after those it
        // waits for, which are done by then but for a rare straggler.
        // leaves[band * planes + q]: plane q's hidden and idle uniform cells of that band.
        std::vector<std::vector<Cell>>& leaves = leaves_; // kept across builds: no allocation once grown
        const int bands = gh - 1;
        if (leaves.size() < std::size_t(bands) * planes) leaves.resize(std::size_t(bands) * planes);
        for (auto& l : leaves) l.clear();
        std::vector<int> order;
        order.reserve(std::size_t(std::max(bands, 0)));
        for (int e = 0, o = 1; e < bands || o < bands;) { // e, o: the next even and odd band
            if (o < bands && (e > o + 3 || e >= bands)) order.push_back(o), o += 2;
            else order.push_back(e), e += 2;
        }
        std::unique_ptr<std::atomic<int>[]> band_done(new std::atomic<int>[std::size_t(std::max(bands, 1))]);
        std::unique_ptr<std::atomic<int>[]> row_done(new std::atomic<int>[std::size_t(gh)]);
        for (int b = 0; b < bands; ++b) band_done[std::size_t(b)].store(0, std::memory_order_relaxed);
        for (int ky = 0; ky < gh; ++ky) row_done[std::size_t(ky)].store(0, std::memory_order_relaxed);
        // A band that throws (an allocation): a band waiting on it gives up instead of
        // waiting for ever (wait_for is false), and Workers::run rethrows the failed
        // band's exception.
        auto wait_for = [&](int b) {
            if (b < 0 || b >= bands) return true;
            while (!band_done[std::size_t(b)].load(std::memory_order_acquire)) {
                if (workers_.failing()) return false;
                std::this_thread::yield();
            }
            return true;
        };
        // Grid row ky, final once every band it borders is done: it takes the uniform
        // cells of the band that owns it (the band below; the last row, the last band).
        auto finish_row = [&](int ky) {
            const int y = gy(ky), band = ky + 1 < gh ? ky : ky - 1;
            for (std::size_t q = 0; q < planes; ++q) {
                std::uint8_t* row = edge(q, ky);
                if (band >= 0) fill(leaves[std::size_t(band) * planes + q], &row, y, y, y + 1);
                pack_rows(row, y, y + 1, bits[q], copies[q]);
            }
        };
        auto bordered = [&](int ky) { return (ky > 0 ? 1 : 0) + (ky + 1 < gh ? 1 : 0); }; // bands row ky borders
        workers_.run(bands, threads, [&](int k, int worker) {
            const int ky = order[std::size_t(k)];
            const int y0 = gy(ky), y1 = gy(ky + 1); // its grid rows
            Scratch& scratch = scratch_[std::size_t(worker)];
            if (ky % 2 == 0) grid_rows(ky, ky + 3 == gh ? gh : ky + 2, scratch);
            else if (!wait_for(ky - 1) || !wait_for(ky + 1)) return; // the build has failed
            scratch.inner.resize(std::size_t(std::max(y1 - y0 - 1, 0)) * W);
            scratch.rows.resize(std::size_t(y1 - y0 + 1));
            // Whether each grid cell of the band owns a lit pixel: the same for every plane.
            scratch.top_lit.resize(std::size_t(gw - 1));
            for (int kx = 0; kx + 1 < gw; ++kx)
                scratch.top_lit[std::size_t(kx)] = any_lit(Cell{gx(kx), y0, gx(kx + 1), y1, 0});
            for (std::size_t q = 0; q < planes; ++q) {
                std::vector<Cell>& lv = leaves[std::size_t(ky) * planes + q];
                std::uint8_t** rows = scratch.rows.data(); // rows[y - y0]: row y's states
                rows[0] = edge(q, ky);
                rows[y1 - y0] = edge(q, ky + 1);
                for (int y = y0 + 1; y < y1; ++y) {
                    rows[y - y0] = scratch.inner.data() + std::size_t(y - y0 - 1) * W;
                    init_row(rows[y - y0]);
                }
                rays += refine_band(*ts[q], gw, ky, gx, gy, rows, lv, scratch);
                fill(lv, rows, y0, y0 + 1, y1);
                if (y1 > y0 + 1) pack_rows(rows[1], y0 + 1, y1, bits[q], copies[q]);
            }
            band_done[std::size_t(ky)].store(1, std::memory_order_release);
            for (int r = ky; r <= ky + 1; ++r)
                if (row_done[std::size_t(r)].fetch_add(1, std::memory_order_acq_rel) + 1 == bordered(r)) finish_row(r);
        });
        return rays;
    }

    /// Zeroes the bytes of a plane's bits that pack_rows ORs into: those shared by two
    /// rows (widths not a multiple of 8), and a last, partial one. pack_rows writes every
    /// other byte whole.
    void zero_shared(std::uint8_t* bits) const {
        const std::size_t W = std::size_t(width), n = W * std::size_t(height);
        if (W % 8)
            for (std::size_t i = W; i < n; i += W)
                if (i % 8) bits[i / 8] = 0;
        if (n % 8) bits[n / 8] = 0;
    }

    /// Fills the uniform cells `leaves` (hidden or idle ones: unknown pixels pack
    /// visible) into rows [r0, r1), row y's states at rows[y - y0]: each cell's value
    /// goes to the lit pixels it owns (its half-open rectangle, and the image's last row
    /// and column) that are still unknown.
    void fill(const std::vector<Cell>& leaves, std::uint8_t* const* rows, int y0, int r0, int r1) const {
        for (const Cell& c : leaves) {
            const int xe = c.x1 == width - 1 ? width : c.x1;
            const int ya = std::max(c.y0, r0), yb = std::min(c.y1 == height - 1 ? height : c.y1, r1);
            const std::uint8_t v = c.value;
            for (int y = ya; y < yb; ++y) {
                std::uint8_t* __restrict row = rows[y - y0];
                const std::uint8_t* __restrict l = lit.data() + std::size_t(y) * std::size_t(width);
                for (int x = c.x0; x < xe; ++x) {
                    const std::uint8_t m = std::uint8_t(-std::uint8_t((row[x] == kUnknown) & (l[x] != 0)));
                    row[x] = std::uint8_t((row[x] & ~m) | (v & m)); // v where unknown and lit
                }
            }
        }
    }

    /// Packs the states of rows [y0, y1) (contiguous, from `states`) into their bits
    /// (pack8), in bits and in copy; a byte shared with other rows (widths not a
    /// multiple of 8) is ORed in atomically, so bands packed at the same time never lose
    /// each other's bits (zero_shared zeroed those bytes).
    void pack_rows(const std::uint8_t* states, int y0, int y1, std::uint8_t* bits, std::uint8_t* copy) const {
        if (y1 <= y0) return;
        const std::size_t i0 = std::size_t(y0) * std::size_t(width), i1 = std::size_t(y1) * std::size_t(width);
        auto partial = [&](std::size_t a, std::size_t b) { // points [a, b) within one byte
            std::uint8_t v = 0;
            for (std::size_t i = a; i < b; ++i) v = std::uint8_t(v | ((states[i - i0] & 1u) << (i % 8)));
            if (v) {
                __atomic_fetch_or(bits + a / 8, v, __ATOMIC_RELAXED);
                __atomic_fetch_or(copy + a / 8, v, __ATOMIC_RELAXED);
            }
        };
        const std::size_t w0 = (i0 + 7) / 8, w1 = i1 / 8; // the whole bytes
        if (w0 > w1) return partial(i0, i1);                // all in one byte
        if (i0 % 8) partial(i0, 8 * w0);
        pack_words(states + (8 * w0 - i0), 8 * (w1 - w0), bits + w0, 0, w1 - w0);
        std::memcpy(copy + w0, bits + w0, w1 - w0);
        if (i1 % 8) partial(8 * w1, i1);
    }


    /// The quadtree refinement of grid cell row ky (compute_fast), breadth first so
    /// that each level's new corners are cast together in packets. Returns the rays
    /// cast; the hidden and idle uniform cells go to `leaves` (fill).
    template <class GX, class GY>
    std::size_t refine_band(const ShadowTarget& t, int gw, int ky, const GX& gx, const GY& gy,
                            std::uint8_t* const* rows, std::vector<Cell>& leaves, Scratch& scratch) const {
        const bool skip = normals;
        std::vector<Cell>& cells = scratch.cells;
        std::vector<Cell>& next = scratch.next;
        std::vector<std::size_t>& pending = scratch.pending;
        std::vector<std::uint8_t*>& pending_at = scratch.pending_at;
        const int y0 = gy(ky);
        cells.clear();
        for (int kx = 0; kx + 1 < gw; ++kx) cells.push_back(Cell{gx(kx), gy(ky), gx(kx + 1), gy(ky + 1), 0});
        std::size_t rays = 0;
        const std::size_t W = std::size_t(width);
        auto at = [&](int x, int y) { return std::size_t(y) * W + std::size_t(x); };
        auto state = [&](int x, int y) -> std::uint8_t& { return rows[y - y0][x]; };
        auto want = [&](int x, int y) { // a new corner: cast unless known or queued
            std::uint8_t& st = state(x, y);
            if (st == kUnknown) {
                st = kQueued;
                const std::size_t i = at(x, y);
                pending.push_back(i);
                pending_at.push_back(&st);
                __builtin_prefetch(pn.data() + 6 * i); // its point: read when the level's rays are cast
                __builtin_prefetch(pn.data() + 6 * i + 5); // (its 24 bytes can straddle two lines)
            }
        };
        for (bool top = true; !cells.empty(); top = false) {
            next.clear();
            pending.clear();
            pending_at.clear();
            std::size_t place = 0; // the cell's place in `cells` (top level: its grid column)
            for (Cell c : cells) {
                const std::size_t ck = place++;
                const std::size_t i00 = at(c.x0, c.y0), i10 = at(c.x1, c.y0), i01 = at(c.x0, c.y1), i11 = at(c.x1, c.y1);
                // Uniform: the lit corners where the light adds something (one at least)
                // agree. Unlit pixels keep their value (visible), lit ones take the
                // corners'. A cell whose lit corners are all idle is idle throughout.
                const std::uint8_t a00 = lit[i00], a10 = lit[i10], a01 = lit[i01], a11 = lit[i11];
                const std::uint8_t s00 = state(c.x0, c.y0), s10 = state(c.x1, c.y0), s01 = state(c.x0, c.y1),
                                   s11 = state(c.x1, c.y1);
                const std::uint8_t l00 = a00 && s00 != kIdle, l10 = a10 && s10 != kIdle, l01 = a01 && s01 != kIdle,
                                   l11 = a11 && s11 != kIdle;
                const int nlit = l00 + l10 + l01 + l11;
                if (nlit == 0 && a00 + a10 + a01 + a11 > 0) { // lit corners, all idle
                    c.value = kIdle;
                    leaves.push_back(c);
                    continue;
                }
                if (nlit > 0) {
                    const std::uint8_t v = l00 ? s00 : l10 ? s10 : l01 ? s01 : s11;
                    if ((!l00 || s00 == v) && (!l10 || s10 == v) && (!l01 || s01 == v) && (!l11 || s11 == v)) {
                        if (v == kVisible) continue; // its unknown pixels pack visible: nothing to fill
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
                if (nlit == 0 && !(top ? scratch.top_lit[ck] != 0 : any_lit(c))) continue;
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
                // Its halves or quarters are single pixels, every pixel they own a corner
                // now queued: nothing of them to test or fill.
                if (w <= 2 && h <= 2) continue;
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
            for (std::size_t j = 0; j < pending.size(); ++j) {
                const std::size_t i = pending[j];
                if (!lit[i]) *pending_at[j] = kVisible;
                else if (skip && idle(i, t)) *pending_at[j] = kIdle;
                else pending[k] = i, pending_at[k++] = pending_at[j];
            }
            pending.resize(k);
            pending_at.resize(k);
            cast_to(pending.data(), pending_at.data(), pending.size(), t);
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

    /// Keeps a plane under k: `bytes` bytes at `offset` in block (pack_words), within
    /// `budget` bytes of kept planes.
    void keep(const PlaneKey& k, const std::shared_ptr<PlaneBlock>& block, std::size_t offset, std::size_t bytes,
              std::size_t budget) {
        while (!kept.empty() && (kept_bytes + bytes > budget || kept.front().generation != generation)) {
            kept_bytes -= kept.front().bytes;
            std::shared_ptr<PlaneBlock> b = std::move(kept.front().block);
            kept.pop_front();
            if (b.use_count() == 1 && spare.size() < kSpareBlocks) spare.push_back(std::move(b)); // its last plane
        }
        kept_bytes += bytes;
        kept.push_back({k, generation, block, offset, bytes});
    }

    /// A block of at least `bytes`: the smallest spare one that fits, else a new one.
    std::shared_ptr<PlaneBlock> block_of(std::size_t bytes) {
        std::size_t best = spare.size();
        for (std::size_t i = 0; i < spare.size(); ++i)
            if (spare[i]->size() >= bytes && (best == spare.size() || spare[i]->size() < spare[best]->size())) best = i;
        if (best == spare.size()) return std::make_shared<PlaneBlock>(bytes);
        std::shared_ptr<PlaneBlock> b = std::move(spare[best]);
        spare.erase(spare.begin() + std::ptrdiff_t(best));
        return b;
    }
};

ShadowBuilder::ShadowBuilder() : impl_(std::make_unique<Impl>()) {}
ShadowBuilder::~ShadowBuilder() = default;

const std::uint8_t* ShadowBuilder::build(const std::vector<Mesh>& occluders, double bias, const ShadowPoints& pts,
                                         const std::vector<ShadowTarget>& targets, const ShadeOptions& o,
                                         ShadeStats& st, std::size_t& stride, std::size_t& bytes) {
    const auto t0 = Clock::now();
    if (o.shadows == ShadowMode::Fast && (o.shadow_stride < 2 || o.shadow_stride > 64))
        throw ValidationError("shadow_stride", "must be in [2, 64] pixels, got " + std::to_string(o.shadow_stride));
    Impl& im = *impl_;
    im.set_occluders(occluders);
    im.set_points(pts);
    im.bias = bias;
    const std::size_t n = std::size_t(pts.width) * std::size_t(pts.height);
    const std::size_t words = (n + 7) / 8; // a plane's bytes: a bit per point
    stride = (n + CLS_PIXEL_PADDING - 1) / CLS_PIXEL_PADDING * CLS_PIXEL_PADDING / 8 + CLS_VIS_PAD;
    bytes = std::max<std::size_t>(targets.size(), 1) * stride;
    if (im.assembled_generation != im.generation || im.assembled_stride != stride) {
        im.slot_keys.clear();
        im.assembled_generation = im.generation;
        im.assembled_stride = stride;
    }
    if (im.assembled.size() < bytes) im.assembled.resize(bytes, 0xff);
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
                            t.emitter ? 1.0 : 0.0, t.emitter_normal.x, t.emitter_normal.y, t.emitter_normal.z},
                           bias};
        keys[j] = key;
        if (j < im.slot_keys.size() && im.slot_keys[j] == key) continue; // already in place
        // About to be overwritten: it names no plane until the build has succeeded (a
        // build that throws part way leaves no slot claiming a plane it half holds).
        if (j < im.slot_keys.size()) im.slot_keys[j] = kNoPlane;
        std::uint8_t* dst = im.assembled.data() + j * stride;
        if (const Impl::Kept* k = im.find(key)) std::memcpy(dst, k->bits(), words);
        else todo.push_back(j);
        std::memset(dst + words, 0xff, stride - words); // past the points: visible
    }
    const int threads = hardware_threads();
    // The planes cast now, one block (compute and compute_fast write every byte), and
    // their slots (compute_fast writes both as it goes; compute's are copied after).
    const std::shared_ptr<PlaneBlock> block = todo.empty() ? nullptr : im.block_of(todo.size() * words);
    std::vector<std::uint8_t*> packed(todo.size());
    for (std::size_t q = 0; q < todo.size(); ++q) packed[q] = block->data() + q * words;
    if (im.grid(o)) {
        // The fast grid: every plane together, band by band (Impl::compute_fast).
        std::vector<const ShadowTarget*> ts;
        for (std::size_t j : todo) ts.push_back(&targets[j]);
        std::vector<std::uint8_t*> slots;
        for (std::size_t j : todo) slots.push_back(im.assembled.data() + j * stride);
        if (!todo.empty()) rays += im.compute_fast(ts, o.shadow_stride, packed, slots, threads);
    } else {
        // A ray per point: planes in whole rounds of the threads, one per thread at a
        // time (each cast by one thread, nothing to synchronise within it); the rest:
        // all threads on each.
        const std::size_t whole = todo.size() / std::size_t(threads) * std::size_t(threads);
        auto one = [&](std::size_t q, int plane_threads) {
            rays += im.compute(targets[todo[q]], packed[q], plane_threads);
        };
        im.workers_.run(int(whole), threads, [&](int q, int) { one(std::size_t(q), 1); });
        for (std::size_t q = whole; q < todo.size(); ++q) one(q, threads);
        for (std::size_t q = 0; q < todo.size(); ++q) std::memcpy(im.assembled.data() + todo[q] * stride, packed[q], words);
    }
    const std::size_t budget = std::clamp(2 * targets.size() * words, kMinBudget, kMaxBudget);
    for (std::size_t q = 0; q < todo.size(); ++q) im.keep(keys[todo[q]], block, q * words, words, budget);
    built = todo.size();
    if (im.slot_keys.size() < targets.size()) im.slot_keys.resize(targets.size(), kNoPlane);
    for (std::size_t j = 0; j < targets.size(); ++j) im.slot_keys[j] = keys[j];
    st.shadow_planes += targets.size();
    st.shadow_planes_built += built;
    st.shadow_rays += rays;
    st.shadow_ms += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    return im.assembled.data();
}

} // namespace clshade::detail
