#include "common.hpp"

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <sys/stat.h>

#include <clshade/error.hpp>
#include <clshade/version.hpp>

#include <unistd.h>

namespace clshade::cli {

ShadeOptions CommonOptions::shade_options() const {
    ShadeOptions o;
    o.precision = parse_precision(precision);
    o.kernel = as_flag(parse_kernel_kind, kernel);
    o.cull = !no_cull;
    o.shadows = parse_shadow_mode(shadows);
    if (shadow_stride < 2 || shadow_stride > 64)
        throw ValidationError("--shadow-stride", "must be in [2, 64] pixels, got " + std::to_string(shadow_stride));
    o.shadow_stride = shadow_stride;
    return o;
}

ValidationError as_flag_error(const ValidationError& e) {
    std::string field = e.path();
    const std::string prefix = field + ": ";
    std::string what = e.what();
    if (!field.empty() && what.compare(0, prefix.size(), prefix) == 0) what = what.substr(prefix.size());
    field = field.substr(0, field.find('['));
    for (char& c : field)
        if (c == '_') c = '-';
    return ValidationError(field.empty() ? field : "--" + field, what);
}

EngineOptions CommonOptions::engine_options() const {
    EngineOptions o;
    o.device = device;
    // A command shades its frames and exits: a background build of a second program
    // would only delay the exit (the engine joins it).
    o.tiered = false;
    // CLSHADE_DUMP_DIR names where kernel sources and build logs go: one that is not a
    // writable directory would silently dump nothing, so it is a usage error.
    if (const char* dump = std::getenv("CLSHADE_DUMP_DIR"); dump && *dump) {
        struct stat st {};
        const std::string d = dump;
        if (::stat(dump, &st) != 0)
            throw UsageError("CLSHADE_DUMP_DIR=" + d + ": no such directory (create it, or unset the variable)");
        if (!S_ISDIR(st.st_mode)) throw UsageError("CLSHADE_DUMP_DIR=" + d + ": not a directory");
        if (::access(dump, W_OK | X_OK) != 0) throw UsageError("CLSHADE_DUMP_DIR=" + d + ": not writable");
    }
    return o;
}

namespace {

std::string one_line(const std::string& message) {
    std::string s = message;
    while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
    for (char& c : s)
        if (c == '\n') c = ' ';
    return s;
}

/// One line, and not a megabyte of it: a message quoting a huge value is cut.
std::string bounded_line(const std::string& message) {
    constexpr std::size_t kMax = 2000;
    std::string s = one_line(message);
    if (s.size() > kMax) {
        std::size_t cut = kMax;
        while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xC0) == 0x80) --cut;
        s = s.substr(0, cut) + "...(" + std::to_string(s.size()) + " bytes)";
    }
    return s;
}

} // namespace

void print_error(const std::string& message) {
    std::fprintf(stderr, "clshade: error: %s\n", bounded_line(message).c_str());
    std::fflush(stderr);
}

void print_warning(const std::string& message) {
    std::fprintf(stderr, "clshade: warning: %s\n", bounded_line(message).c_str());
    std::fflush(stderr);
}

namespace {
std::string g_json_error; ///< why a --json document could not be written; empty: none failed
} // namespace

void print_json(const nlohmann::ordered_json& j) {
    nlohmann::ordered_json doc{{"schema", kJsonSchema}, {"clshade_version", clshade::version()}};
    for (auto it = j.begin(); it != j.end(); ++it) doc[it.key()] = it.value();
    errno = 0;
    const int n = std::printf("%s\n", doc.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace).c_str());
    if ((n < 0 || std::fflush(stdout) != 0 || std::ferror(stdout)) && g_json_error.empty())
        g_json_error = errno ? std::strerror(errno) : "write error";
}

int with_json_written(int code) {
    if (g_json_error.empty()) return code;
    print_error("cannot write the --json summary to stdout: " + g_json_error);
    return code == kExitOk ? kExitFrameFailed : code;
}

std::string json_string(const std::string& s) {
    std::string out = "\"";
    for (unsigned char c : s) {
        switch (c) {
        case '"': out += "\\\""; break;
        case '\\': out += "\\\\"; break;
        case '\n': out += "\\n"; break;
        case '\r': out += "\\r"; break;
        case '\t': out += "\\t"; break;
        default:
            if (c < 0x20) {
                char buf[8];
                std::snprintf(buf, sizeof buf, "\\u%04x", c);
                out += buf;
            } else {
                out += char(c);
            }
        }
    }
    return out + "\"";
}

namespace {

std::atomic<bool> g_interrupted{false};
std::atomic<long> g_frame_in_flight{-1};
std::atomic<bool> g_json{false};
static_assert(std::atomic<long>::is_always_lock_free, "read in a signal handler");

/// Appends the decimal digits of v (async-signal-safe: no allocation, no stdio).
char* append_number(char* p, long v) {
    char digits[24];
    int n = 0;
    do digits[n++] = char('0' + v % 10), v /= 10;
    while (v > 0 && n < 24);
    while (n > 0) *p++ = digits[--n];
    return p;
}

char* append(char* p, const char* s) {
    while (*s) *p++ = *s++;
    return p;
}

/// `with` and the frame in flight, or `without` when there is none.
char* append_frame(char* p, const char* with, const char* without) {
    const long frame = g_frame_in_flight.load();
    return frame >= 0 ? append_number(append(p, with), frame) : append(p, without);
}

/// A second SIGINT/SIGTERM/SIGHUP: ends the process at once (exit 130), with --json's
/// summary line (what a signal handler can write: no allocation, no stdio).
extern "C" void on_second_interrupt(int) {
    if (g_json.load()) {
        char buf[200];
        char* p = append(buf, "{\"error\": \"interrupted again: stopped at once\", \"exit_code\": 130");
        p = append(append_frame(p, ", \"frame_in_flight\": ", ""), "}\n");
        ssize_t ignored = ::write(1, buf, std::size_t(p - buf));
        (void)ignored;
    }
    ::_exit(130);
}

extern "C" void on_interrupt(int) {
    const int saved = errno;
    // A second signal ends the process at once, whichever of the three it is (^C after
    // a SIGTERM too).
    for (int s : {SIGINT, SIGTERM, SIGHUP}) std::signal(s, on_second_interrupt);
    g_interrupted.store(true);
    char buf[160];
    char* p = append(buf, "clshade: interrupted; ");
    p = append_frame(p, "finishing frame ", "stopping");
    p = append(p, " (Ctrl-C again to stop now)\n");
    ssize_t ignored = ::write(2, buf, std::size_t(p - buf));
    (void)ignored;
    errno = saved;
}

} // namespace

bool interrupted() { return g_interrupted.load(); }

void set_frame_in_flight(long index) { g_frame_in_flight.store(index); }

void install_interrupt_handler(bool json) {
    g_json.store(json);
    std::signal(SIGINT, on_interrupt);
    std::signal(SIGTERM, on_interrupt);
    std::signal(SIGHUP, on_interrupt); // a closed terminal: stop as for SIGTERM, with the summary
    // SIGQUIT is not clshade's: the OpenCL runtime the engine loads catches it (docs/cli.md).
}

} // namespace clshade::cli
