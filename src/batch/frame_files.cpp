#include "batch/frame_files.hpp"

#include <filesystem>
#include <map>
#include <string>

#include <sys/stat.h>

#include <clshade/error.hpp>

namespace clshade::detail {

namespace {

/// A file's identity: "dev:inode" where it exists (hard links, bind mounts and `..` all
/// meet there), else its absolute, normalised path.
std::string identity(const std::string& path) {
    struct stat st {};
    if (::stat(path.c_str(), &st) == 0) return std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
    std::error_code ec;
    const std::filesystem::path p = std::filesystem::weakly_canonical(std::filesystem::absolute(path, ec), ec);
    return "path:" + p.lexically_normal().string();
}

} // namespace

void check_frame_files(const std::vector<BatchFrame>& frames) {
    std::map<std::string, std::size_t> inputs, outputs;
    for (std::size_t k = 0; k < frames.size(); ++k) inputs.emplace(identity(frames[k].input), k);
    for (std::size_t k = 0; k < frames.size(); ++k) {
        const std::string field = "frames[" + std::to_string(k) + "].output";
        const std::string id = identity(frames[k].output);
        if (auto in = inputs.find(id); in != inputs.end())
            throw ValidationError(field, frames[k].output + " is the input " + frames[in->second].input +
                                             " (the same file): it would be overwritten");
        auto [at, fresh] = outputs.emplace(id, k);
        if (!fresh)
            throw ValidationError(field, frames[k].output + " is also the output of frames[" +
                                             std::to_string(at->second) + "] (" + frames[at->second].input + ")");
    }
}

} // namespace clshade::detail
