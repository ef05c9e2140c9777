#include "engine/tiers.hpp"

namespace clshade::detail {

namespace {

/// `ft`'s program from the cache, built now on a miss.
ProgramChoice built(ProgramCache& cache, const ProgramKey& ft, ProgramTier tier) {
    const ProgramCache::Lookup look = cache.get(ft);
    ProgramChoice c;
    c.program = look.program;
    c.features = ft;
    c.tier = tier;
    c.hit = look.hit;
    c.build_ms = look.build_ms;
    return c;
}
} // namespace

ProgramChoice choose_program(ProgramCache& cache, const ProgramKey& ft, TierPolicy policy) {
    if (ft.is_general()) return built(cache, ft, ProgramTier::General);
    // The general program serves every configuration: it gives the same bits
    // (tests/test_tiers.cpp), so no feature set waits for its specialised program.
    if (policy == TierPolicy::Off) return built(cache, ft, ProgramTier::Specialised);
    ProgramChoice c;
    c.features = ft;
    c.hit = true;
    if ((c.program = cache.find(ft))) return c;
    const ProgramKey general = general_features(ft);
    if ((c.program = cache.find(general))) {
        cache.build_async(ft);
        c.features = general;
        c.tier = ProgramTier::General;
        return c;
    }
    if (policy == TierPolicy::GeneralFirst) { // the general program now, its stand-in
        c = built(cache, general, ProgramTier::General);
        cache.build_async(ft);
        return c;
    }
    c = built(cache, ft, ProgramTier::Specialised); // and the general one for the next change
    cache.build_async(general);
    return c;
}

void note_choice(const ProgramChoice& c, ShadeStats& st) {
    st.build_ms += c.build_ms;
    st.cache_hit = c.hit;
    st.tier = c.tier;
    st.build_options = c.program->options + "\n" + c.features.normalised().prolog();
}

} // namespace clshade::detail
