// The shadow builder (src/engine/shadows/impl.hpp): the fast mode: the band-ordered quadtree.
#include "engine/shadows/idle.hpp"
#include "engine/shadows/impl.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <thread>

#include <glm/geometric.hpp>

#include <clshade/error.hpp>
#include <clshade/reference.hpp>

namespace clshade::detail {

/// One fast build (compute_fast): its planes, its grid (gw x gh points, x and y
/// multiples of s and the last column and row), and how far its bands have come.
struct ShadowBuilder::Impl::FastBuild {
    Impl& im;
    const std::vector<const ShadowTarget*>& ts;
    const std::vector<std::uint8_t*>& bits;
    const std::vector<std::uint8_t*>& copies;
    const int s;
    const std::size_t planes, W;
    const int gw, gh, bands;
    std::atomic<std::size_t> rays{0};
    std::vector<int> order; ///< the bands in the order they go out
    std::unique_ptr<std::atomic<int>[]> band_done, row_done;

    FastBuild(Impl& impl, const std::vector<const ShadowTarget*>& targets, int stride,
              const std::vector<std::uint8_t*>& bits_, const std::vector<std::uint8_t*>& copies_)
        : im(impl), ts(targets), bits(bits_), copies(copies_), s(stride), planes(targets.size()),
          W(std::size_t(impl.width)), gw((impl.width - 1 + stride - 1) / stride + 1),
          gh((impl.height - 1 + stride - 1) / stride + 1), bands(gh - 1),
          band_done(new std::atomic<int>[std::size_t(std::max(bands, 1))]),
          row_done(new std::atomic<int>[std::size_t(gh)]) {
        // The bands go out in one pass, in the order E0 E2 E4 O1 E6 O3 E8 O5 ...: an odd
        // band comes two even bands after those it waits for, which are done by then but
        // for a rare straggler.
        order.reserve(std::size_t(std::max(bands, 0)));
        for (int e = 0, o = 1; e < bands || o < bands;) { // e, o: the next even and odd band
            if (o < bands && (e > o + 3 || e >= bands)) order.push_back(o), o += 2;
            else order.push_back(e), e += 2;
        }
        for (int b = 0; b < bands; ++b) band_done[std::size_t(b)].store(0, std::memory_order_relaxed);
        for (int ky = 0; ky < gh; ++ky) row_done[std::size_t(ky)].store(0, std::memory_order_relaxed);
    }

    int gx(int k) const { return std::min(k * s, im.width - 1); }
    int gy(int k) const { return std::min(k * s, im.height - 1); }
    /// Grid row ky's states of plane q (Impl::edges_, for the whole build).
    std::uint8_t* edge(std::size_t q, int ky) const {
        return im.edges_.data() + (q * std::size_t(gh) + std::size_t(ky)) * W;
    }
    /// A row's states: every pixel starts unknown. An unknown pixel packs visible, and
    /// those left unknown are the visible ones: unlit pixels (a corner among them is
    /// settled visible, with no ray) and the pixels of visible uniform cells, which are
    /// therefore never filled.
    void init_row(std::uint8_t* dst) const { std::memset(dst, kUnknown, W); }
    /// Bands row ky borders.
    int bordered(int ky) const { return (ky > 0 ? 1 : 0) + (ky + 1 < gh ? 1 : 0); }
    /// leaves_[band * planes + q]: plane q's hidden and idle uniform cells of that band.
    std::vector<Cell>& leaves(int band, std::size_t q) const {
        return im.leaves_[std::size_t(band) * planes + q];
    }

    /// Grid rows [ky0, ky1) of every plane: their states, then their grid points' rays,
    /// in columns of kBlock grid points (a packet's rays start close together: coherent
    /// traversal).
    void grid_rows(int ky0, int ky1, Scratch& scratch) {
        constexpr int kBlock = 8;
        std::vector<std::size_t>& idx = scratch.pending;
        std::vector<std::uint8_t*>& at = scratch.pending_at;
        const std::uint8_t* const lit_of = im.lit.data();
        // Their points, from memory once (every plane reads them; the first would
        // wait on each in turn). A point's 24 bytes can straddle two lines.
        for (int ky = ky0; ky < ky1; ++ky)
            for (int kx = 0; kx < gw; ++kx) {
                const float* r = im.pn.data() + 6 * (std::size_t(gy(ky)) * W + std::size_t(gx(kx)));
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
                        if (im.normals && im.idle(i, *ts[q])) *st = kIdle;
                        else idx.push_back(i), at.push_back(st);
                    }
            im.cast_to(idx.data(), at.data(), idx.size(), *ts[q]);
            rays += idx.size();
        }
    }

    /// Waits for band b to be done. A band that throws (an allocation): a band waiting
    /// on it gives up instead of waiting for ever (false), and Workers::run rethrows the
    /// failed band's exception.
    bool wait_for(int b) const {
        if (b < 0 || b >= bands) return true;
        while (!band_done[std::size_t(b)].load(std::memory_order_acquire)) {
            if (im.workers_.failing()) return false;
            std::this_thread::yield();
        }
        return true;
    }

    /// Grid row ky, final once every band it borders is done: it takes the uniform
    /// cells of the band that owns it (the band below; the last row, the last band).
    void finish_row(int ky) {
        const int y = gy(ky), band = ky + 1 < gh ? ky : ky - 1;
        for (std::size_t q = 0; q < planes; ++q) {
            std::uint8_t* row = edge(q, ky);
            if (band >= 0) im.fill(leaves(band, q), &row, y, y, y + 1);
            im.pack_rows(row, y, y + 1, bits[q], copies[q]);
        }
    }

    /// The k-th band of `order` on thread `worker`: an even band casts its grid rows'
    /// rays first (every grid row is an even band's; the last may be left over: the
    /// last even band's then), just before it refines, while their points are in cache;
    /// an odd band waits for the even bands on either side. Then every plane's band is
    /// refined, filled and packed, and the grid rows it borders are finished once every
    /// band they border is done.
    void band(int k, int worker) {
        const int ky = order[std::size_t(k)];
        const int y0 = gy(ky), y1 = gy(ky + 1); // its grid rows
        Scratch& scratch = im.scratch_[std::size_t(worker)];
        if (ky % 2 == 0) grid_rows(ky, ky + 3 == gh ? gh : ky + 2, scratch);
        else if (!wait_for(ky - 1) || !wait_for(ky + 1)) return; // the build has failed
        scratch.inner.resize(std::size_t(std::max(y1 - y0 - 1, 0)) * W);
        scratch.rows.resize(std::size_t(y1 - y0 + 1));
        // Whether each grid cell of the band owns a lit pixel: the same for every plane.
        scratch.top_lit.resize(std::size_t(gw - 1));
        for (int kx = 0; kx + 1 < gw; ++kx)
            scratch.top_lit[std::size_t(kx)] = im.any_lit(Cell{gx(kx), y0, gx(kx + 1), y1, 0});
        auto gxf = [this](int i) { return gx(i); };
        auto gyf = [this](int i) { return gy(i); };
        for (std::size_t q = 0; q < planes; ++q) {
            std::vector<Cell>& lv = leaves(ky, q);
            std::uint8_t** rows = scratch.rows.data(); // rows[y - y0]: row y's states
            rows[0] = edge(q, ky);
            rows[y1 - y0] = edge(q, ky + 1);
            for (int y = y0 + 1; y < y1; ++y) {
                rows[y - y0] = scratch.inner.data() + std::size_t(y - y0 - 1) * W;
                init_row(rows[y - y0]);
            }
            rays += im.refine_band(*ts[q], gw, ky, gxf, gyf, rows, lv, scratch);
            im.fill(lv, rows, y0, y0 + 1, y1);
            if (y1 > y0 + 1) im.pack_rows(rows[1], y0 + 1, y1, bits[q], copies[q]);
        }
        band_done[std::size_t(ky)].store(1, std::memory_order_release);
        for (int r = ky; r <= ky + 1; ++r)
            if (row_done[std::size_t(r)].fetch_add(1, std::memory_order_acq_rel) + 1 == bordered(r)) finish_row(r);
    }
};

// The states: the grid rows', per plane, for the whole build (FastBuild::edge); the rows
// between two grid rows are a band's, in a buffer of its thread while the band is
// refined, filled and packed (in cache throughout). A band's grid rows are shared with
// its neighbours (their midpoints), so an odd band is refined only once the even bands
// on either side are done, and a grid row is filled and packed once every band it
// borders is (FastBuild::band).
std::size_t ShadowBuilder::Impl::compute_fast(const std::vector<const ShadowTarget*>& ts, int s, const std::vector<std::uint8_t*>& bits,
                                              const std::vector<std::uint8_t*>& copies, int threads) {
    FastBuild build(*this, ts, s, bits, copies);
    const std::size_t planes = ts.size();
    if (edges_.size() < planes * std::size_t(build.gh) * build.W) edges_.resize(planes * std::size_t(build.gh) * build.W);
    for (std::size_t q = 0; q < planes; ++q) zero_shared(bits[q]), zero_shared(copies[q]);
    if (scratch_.size() < std::size_t(threads)) scratch_.resize(std::size_t(threads));
    // Kept across builds: no allocation once grown.
    if (leaves_.size() < std::size_t(build.bands) * planes) leaves_.resize(std::size_t(build.bands) * planes);
    for (auto& l : leaves_) l.clear();
    workers_.run(build.bands, threads, [&](int k, int worker) { build.band(k, worker); });
    return build.rays;
}

void ShadowBuilder::Impl::zero_shared(std::uint8_t* bits) const {
    const std::size_t W = std::size_t(width), n = W * std::size_t(height);
    if (W % 8)
        for (std::size_t i = W; i < n; i += W)
            if (i % 8) bits[i / 8] = 0;
    if (n % 8) bits[n / 8] = 0;
}

void ShadowBuilder::Impl::fill(const std::vector<Cell>& leaves, std::uint8_t* const* rows, int y0, int r0, int r1) const {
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

void ShadowBuilder::Impl::pack_rows(const std::uint8_t* states, int y0, int y1, std::uint8_t* bits, std::uint8_t* copy) const {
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

namespace {

/// Splits cell c (w x h, not a single pixel) at its midpoints: want(x, y) for each new
/// corner, and its halves or quarters into next, unless they are single pixels (every
/// pixel they own a corner now queued: nothing of them to test or fill).
template <class Want>
void split(const Cell& c, int w, int h, Want& want, std::vector<Cell>& next) {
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
    if (w <= 2 && h <= 2) return;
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

} // namespace

void ShadowBuilder::Impl::settle_unneeded(const ShadowTarget& t, std::vector<std::size_t>& pending,
                                          std::vector<std::uint8_t*>& pending_at) const {
    std::size_t k = 0;
    for (std::size_t j = 0; j < pending.size(); ++j) {
        const std::size_t i = pending[j];
        if (!lit[i]) *pending_at[j] = kVisible;
        else if (normals && idle(i, t)) *pending_at[j] = kIdle;
        else pending[k] = i, pending_at[k++] = pending_at[j];
    }
    pending.resize(k);
    pending_at.resize(k);
}

template <class GX, class GY>
std::size_t ShadowBuilder::Impl::refine_band(const ShadowTarget& t, int gw, int ky, const GX& gx, const GY& gy,
                                             std::uint8_t* const* rows, std::vector<Cell>& leaves, Scratch& scratch) const {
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
            split(c, w, h, want, next);
        }
        settle_unneeded(t, pending, pending_at);
        cast_to(pending.data(), pending_at.data(), pending.size(), t);
        rays += pending.size();
        cells.swap(next);
    }
    return rays;
}

bool ShadowBuilder::Impl::any_lit(const Cell& c) const {
    const int xe = c.x1 == width - 1 ? width : c.x1, ye = c.y1 == height - 1 ? height : c.y1;
    for (int y = c.y0; y < ye; ++y) {
        const std::uint8_t* row = lit.data() + std::size_t(y) * std::size_t(width);
        std::uint8_t any = 0;
        for (int x = c.x0; x < xe; ++x) any |= row[x];
        if (any) return true;
    }
    return false;
}

} // namespace clshade::detail
