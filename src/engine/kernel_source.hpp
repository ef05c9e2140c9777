// Internal: assembling a program's source from the embedded kernel files.
#pragma once
#include <string>
#include <vector>

namespace clshade::detail {

/// The text of embedded kernel file `name` ("common.cl"); throws Error if there is none.
const std::string& embedded_file(const std::string& name);

/// The text of embedded file `name` with every `#include "x"` replaced by the text of
/// embedded file x (each file once, like an include guard), prefixed by `prolog`.
std::string assemble_source(const std::string& prolog, const std::vector<std::string>& roots);

/// The engine's program: `prolog` then deferred.cl, cull.cl and vertex.cl, includes resolved.
std::string kernel_source(const std::string& prolog);

} // namespace clshade::detail
