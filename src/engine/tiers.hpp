// Internal: the build tiers. A frame whose specialised program is not built yet is shaded
// by the general program of its configuration (features.hpp general_features: the same
// operations, so the same bits), while the specialised program builds in the background
// and takes over when it is ready.
#pragma once
#include <memory>

#include <clshade/engine.hpp>

#include "engine/features.hpp"
#include "engine/program_cache.hpp"

namespace clshade::detail {

/// The program that shades one frame and the features it was built for.
struct ProgramChoice {
    std::shared_ptr<Program> program;
    ProgramKey features;
    ProgramTier tier = ProgramTier::Specialised;
    bool hit = false;
    double build_ms = 0; ///< built in this call, waited for
};

/// How a frame whose specialised program is not built yet is shaded.
enum class TierPolicy {
    Off,          ///< built now (prepare(); EngineOptions::tiered false)
    Tiered,       ///< the general program if it is built, else the specialised one built now
    GeneralFirst, ///< the general program, built now if it is not (EngineOptions::general_first)
};

/// The program for a frame of `ft` (the features derive_features chose: specialised, or
/// general for KernelKind::Generic). Tiered: a specialised program not yet built is
/// queued for the background and the general program shades if it is built; if it is
/// not, the specialised program is built now and the general one queued behind it, for
/// the next change. GeneralFirst: the general program is built now instead.
ProgramChoice choose_program(ProgramCache& cache, const ProgramKey& ft, TierPolicy policy);

/// The choice into a call's statistics: build_ms (added), cache_hit, tier, build_options.
void note_choice(const ProgramChoice& c, ShadeStats& st);

} // namespace clshade::detail
