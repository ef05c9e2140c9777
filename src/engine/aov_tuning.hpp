// Internal: overrides of the split-output kernels' shape, for a bench that compares
// variants in one run (bench_outputs --aov-variants). Not API.
#pragma once

namespace clshade::detail {

/// 0 / -1 leave the engine's own choice. A plain global, set between shade() calls of
/// one thread.
struct AovTuning {
    int pixvec = 0;  ///< > 0: PIXVEC of every program with split outputs (VW 16)
    int direct = -1; ///< 0: per-light layers accumulated even where AOV_DIRECT applies
};
AovTuning& aov_tuning();

} // namespace clshade::detail
