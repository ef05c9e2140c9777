#include "engine/tiers.hpp"

namespace clshade::detail {

namespace {
bool is_general(const Features& ft) { return ft.spec_int < 0; } // general_features' mark

/// `ft`'s program from the cache, built now on a miss.
ProgramChoice built(ProgramCache& cache, const Features& ft, ProgramTier tier) {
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

ProgramChoice choose_program(ProgramCache& cache, const Features& ft, TierPolicy policy) {
    if (is_general(ft)) return built(cache, ft, ProgramTier::General);
    // The general program serves every configuration: it gives the same bits
    // (tests/test_tiers.cpp), so no feature set waits for its specialised program.
    if (policy == TierPolicy::Off) return built(cache, ft, ProgramTier::Specialised);
    ProgramChoice c;
    c.features = ft;
    c.hit = true;
    if ((c.program = cache.find(ft))) return c;
    const Features general = general_features(ft);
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
    st.build_options = c.program->options + "\n" + c.features.defines();
}

} // namespace clshade::detail
