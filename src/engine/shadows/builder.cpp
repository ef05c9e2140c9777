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

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <clshade/error.hpp>

#include "engine/shadows/impl.hpp"
#include "types.h"

namespace clshade::detail {

std::uint64_t new_shadow_points_id() {
    static std::atomic<std::uint64_t> next{1};
    return next++;
}

namespace {
using Clock = std::chrono::steady_clock;
} // namespace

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
