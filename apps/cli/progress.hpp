// Batch progress on stderr: a bar with frames/s and ETA on a terminal, one plain line
// per frame otherwise, nothing but errors with --quiet.
#pragma once
#include <chrono>
#include <cstddef>
#include <string>

namespace clshade::cli {

class Progress {
public:
    enum class Style { Bar, Lines, Quiet };
    /// Bar when stderr is a terminal, Lines when not; Quiet when asked.
    static Style choose(bool quiet);

    Progress(std::size_t total, Style style);
    ~Progress();
    Progress(const Progress&) = delete;
    Progress& operator=(const Progress&) = delete;

    /// One frame finished; `line` describes it (printed in Lines style).
    void frame_done(const std::string& line, bool failed);
    /// Printed in every style, above the bar.
    void error(const std::string& message);
    /// Printed unless quiet, above the bar.
    void warning(const std::string& message);
    /// Removes the bar (the summary follows on a clean line).
    void finish();

    std::size_t done() const { return done_; }
    std::size_t failed() const { return failed_; }
    double elapsed_s() const;

private:
    void draw(bool force);
    void clear_bar();

    std::size_t total_;
    Style style_;
    std::size_t done_ = 0, failed_ = 0;
    std::chrono::steady_clock::time_point start_, last_draw_;
    bool bar_visible_ = false;
};

/// "1.5 s", "2:05", "1:02:03".
std::string format_duration(double seconds);

} // namespace clshade::cli
