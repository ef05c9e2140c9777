#include "progress.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <sys/ioctl.h>
#include <unistd.h>

#include "common.hpp"

namespace clshade::cli {

namespace {

int terminal_width() {
    struct winsize ws {};
    if (::ioctl(STDERR_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 20) return ws.ws_col;
    return 80;
}

} // namespace

std::string format_duration(double seconds) {
    char buf[32];
    if (!std::isfinite(seconds) || seconds < 0) return "?";
    if (seconds < 60) {
        std::snprintf(buf, sizeof buf, "%.1f s", seconds);
        return buf;
    }
    const long s = std::lround(seconds);
    if (s < 3600) std::snprintf(buf, sizeof buf, "%ld:%02ld", s / 60, s % 60);
    else std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
    return buf;
}

Progress::Style Progress::choose(bool quiet) {
    if (quiet) return Style::Quiet;
    return ::isatty(STDERR_FILENO) ? Style::Bar : Style::Lines;
}

Progress::Progress(std::size_t total, Style style)
    : total_(total), style_(style), start_(std::chrono::steady_clock::now()), last_draw_(start_) {
    if (style_ == Style::Bar) draw(true);
}

Progress::~Progress() { clear_bar(); }

double Progress::elapsed_s() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::frame_done(const std::string& line, bool failed) {
    ++done_;
    failed_ += failed ? 1 : 0;
    if (style_ == Style::Lines && !failed) {
        std::fprintf(stderr, "clshade: [%zu/%zu] %s\n", done_, total_, line.c_str());
        std::fflush(stderr);
    }
    if (style_ == Style::Bar) draw(done_ == total_);
}

void Progress::error(const std::string& message) {
    clear_bar();
    print_error(message);
    if (style_ == Style::Bar) draw(true);
}

void Progress::warning(const std::string& message) {
    if (style_ == Style::Quiet) return;
    clear_bar();
    print_warning(message);
    if (style_ == Style::Bar) draw(true);
}

void Progress::finish() { clear_bar(); }

void Progress::clear_bar() {
    if (!bar_visible_) return;
    std::fputs("\r\033[K", stderr);
    std::fflush(stderr);
    bar_visible_ = false;
}

void Progress::draw(bool force) {
    const auto now = std::chrono::steady_clock::now();
    if (!force && now - last_draw_ < std::chrono::milliseconds(100)) return;
    last_draw_ = now;
    const double elapsed = elapsed_s();
    const double rate = elapsed > 0 && done_ > 0 ? double(done_) / elapsed : 0.0;
    char buf[96];
    std::snprintf(buf, sizeof buf, " %zu/%zu  %.1f frames/s  ETA ", done_, total_, rate);
    std::string stats = buf;
    stats += rate > 0 ? format_duration(double(total_ - done_) / rate) : "?";
    if (failed_) stats += "  " + std::to_string(failed_) + " failed";
    const int width = std::clamp(terminal_width() - int(stats.size()) - 3, 10, 60);
    const int filled = total_ ? int(double(width) * double(done_) / double(total_)) : width;
    std::string bar = "[" + std::string(std::size_t(filled), '#') + std::string(std::size_t(width - filled), '.') + "]";
    std::fprintf(stderr, "\r\033[K%s%s", bar.c_str(), stats.c_str());
    std::fflush(stderr);
    bar_visible_ = true;
}

} // namespace clshade::cli
