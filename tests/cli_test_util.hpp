// Helpers for the command-line tests: run `clshade` under a time bound and capture what
// it printed. CLSHADE_CLI_PATH is the built tool (tests/CMakeLists.txt).
#pragma once
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>

#include "io_test_util.hpp"

namespace clshade::test {

/// A shell word.
inline std::string q(const std::string& s) {
    std::string out = "'";
    for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return out + "'";
}

struct Result {
    int code = -1;
    std::string out, err;
    /// The "clshade: error: ..." lines of stderr.
    std::vector<std::string> error_lines() const {
        std::vector<std::string> lines;
        std::istringstream in(err);
        for (std::string l; std::getline(in, l);)
            if (l.rfind("clshade: error: ", 0) == 0) lines.push_back(l);
        return lines;
    }
};

/// Runs `clshade <args>` under `timeout` (exit 124 if it runs past `seconds`), after an
/// optional shell prefix such as environment assignments, capturing stdout and stderr
/// in files of `dir`. Safe to call from several threads at once.
inline Result run(const TempDir& dir, const std::string& args, int seconds = 240, const std::string& prefix = "") {
    static std::atomic<int> counter{0};
    const std::string tag = std::to_string(counter++);
    const std::string out = dir.file(".stdout" + tag), err = dir.file(".stderr" + tag);
    const std::string cmd = prefix + " timeout -k 5 " + std::to_string(seconds) + " " + q(CLSHADE_CLI_PATH) + " " +
                            args + " > " + q(out) + " 2> " + q(err);
    const int status = std::system(("sh -c " + q(cmd)).c_str());
    Result r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
    r.out = read_file(out);
    r.err = read_file(err);
    std::filesystem::remove(out);
    std::filesystem::remove(err);
    return r;
}

} // namespace clshade::test
