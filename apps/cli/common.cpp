#include "common.hpp"

#include <atomic>
#include <csignal>
#include <cstdio>
#include <string>

#include <clshade/error.hpp>

namespace clshade::cli {

ShadeOptions CommonOptions::shade_options() const {
    ShadeOptions o;
    o.precision = parse_precision(precision);
    if (kernel == "specialised" || kernel == "specialized") o.kernel = KernelKind::Specialised;
    else if (kernel == "generic") o.kernel = KernelKind::Generic;
    else
        throw ValidationError("--kernel", "must be \"specialised\" or \"generic\", got \"" + kernel + "\"");
    o.cull = !no_cull;
    return o;
}

EngineOptions CommonOptions::engine_options() const {
    EngineOptions o;
    o.device = device;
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

} // namespace

void print_error(const std::string& message) {
    std::fprintf(stderr, "clshade: error: %s\n", one_line(message).c_str());
    std::fflush(stderr);
}

void print_warning(const std::string& message) {
    std::fprintf(stderr, "clshade: warning: %s\n", one_line(message).c_str());
    std::fflush(stderr);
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

extern "C" void on_interrupt(int sig) {
    g_interrupted.store(true);
    std::signal(sig, SIG_DFL); // a second ^C ends the process at once
}

} // namespace

bool interrupted() { return g_interrupted.load(); }

void install_interrupt_handler() {
    std::signal(SIGINT, on_interrupt);
    std::signal(SIGTERM, on_interrupt);
}

} // namespace clshade::cli
