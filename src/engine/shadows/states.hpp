// Internal to the shadow builder (src/engine/shadows/): the states of a plane's pixels
// while it is built, the fast grid's cells, and packing states into visibility bits.
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace clshade::detail::shadow_build {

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

/// The low bits of eight state bytes as one byte, byte k to bit k: a multiply that
/// gathers them (the plane the kernel reads: a bit per point, 1 visible; docs/model.md
/// section 7). Of the build's states, kVisible and kUnknown (an unlit pixel, or one of
/// a visible uniform cell) pack to 1, kHidden and kIdle to 0.
inline std::uint8_t pack8(std::uint64_t bytes) {
    return std::uint8_t(((bytes & 0x0101010101010101ull) * 0x0102040810204080ull) >> 56);
}

/// Packs words [w0, w1) of n state bytes (word w: points 8w .. 8w + 7) into bits[w0, w1).
inline void pack_words(const std::uint8_t* in, std::size_t n, std::uint8_t* bits, std::size_t w0, std::size_t w1) {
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

} // namespace clshade::detail::shadow_build
