// The shadow builder (src/engine/shadows/impl.hpp): planes kept for reuse.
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

const ShadowBuilder::Impl::Kept* ShadowBuilder::Impl::find(const PlaneKey& k) {
    for (auto it = kept.begin(); it != kept.end(); ++it)
        if (it->generation == generation && it->key == k) {
            kept.splice(kept.end(), kept, it); // most recently used last
            return &kept.back();
        }
    return nullptr;
}

void ShadowBuilder::Impl::keep(const PlaneKey& k, const std::shared_ptr<PlaneBlock>& block, std::size_t offset, std::size_t bytes,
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

std::shared_ptr<PlaneBlock> ShadowBuilder::Impl::block_of(std::size_t bytes) {
    std::size_t best = spare.size();
    for (std::size_t i = 0; i < spare.size(); ++i)
        if (spare[i]->size() >= bytes && (best == spare.size() || spare[i]->size() < spare[best]->size())) best = i;
    if (best == spare.size()) return std::make_shared<PlaneBlock>(bytes);
    std::shared_ptr<PlaneBlock> b = std::move(spare[best]);
    spare.erase(spare.begin() + std::ptrdiff_t(best));
    return b;
}

} // namespace clshade::detail
