// G-buffer planes written as half: the values half cannot hold.
#pragma once
#include <clshade/gbuffer.hpp>

namespace clshade::detail {

/// Throws ValidationError (the channel, e.g. "P.X") at the first lit pixel whose
/// position or normal component is finite but beyond half range (|v| > 65504): half
/// would store it as Inf. Background pixels are not checked (their values are ignored).
void check_half_range(const GBuffer& g);

} // namespace clshade::detail
