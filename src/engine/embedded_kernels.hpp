// Kernel sources embedded at build time (cmake/embed_kernels.cmake).
#pragma once
#include <string>
#include <vector>

namespace clshade::detail {

struct EmbeddedFile {
    const char* name;
    std::string text;
};

const std::vector<EmbeddedFile>& embedded_kernels();

} // namespace clshade::detail
