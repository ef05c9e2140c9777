// Where `clshade shade` writes each frame: a file, a directory, or a %d pattern.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include <clshade/batch.hpp>

namespace clshade::cli {

/// One input G-buffer and its output image; `index` is its place in the whole input
/// list (the pattern's %d), whatever the shard.
using Frame = BatchFrame;

/// True when `pattern` holds one printf-style integer conversion (%d, %4d, %04d: the
/// input's index in the list) or one run of '#' (the frame number from the input's
/// file name, zero-padded to the run's length); "%%" is a literal %. Throws UsageError
/// for any other use of %, for more than one conversion or more than one run of #.
bool is_output_pattern(const std::string& pattern);
/// The frame number of an input: the last run of digits in its file name without the
/// extension, leading zeros dropped ("shot_0101.exr" -> "101"); empty: none.
std::string frame_number(const std::string& input);
/// The pattern with its conversion replaced by `index` and its # run by `frame`.
std::string format_output_pattern(const std::string& pattern, std::size_t index, const std::string& frame = "");
/// Creates the folders the outputs go into (UsageError naming `shown`, the -o value,
/// when one cannot be made).
void make_output_directories(const std::vector<Frame>& frames, const std::string& shown);

/// Outputs for every input. OUT is a file for one input; for several it must be a
/// directory (existing, or named with a trailing '/'; outputs are named after the
/// inputs with `format`'s extension) or a pattern. Missing folders are not checked
/// here (make_output_directories creates them). Throws UsageError for: several inputs
/// and a plain file name, an unsupported extension, an input without a frame number
/// for a # pattern, two inputs writing the same output, an output that is an input or
/// the `scene` file (same device and inode: clshade::file_identity).
std::vector<Frame> plan_outputs(const std::vector<std::string>& inputs, const std::string& output,
                                const std::string& format, const std::string& scene = "");

/// Throws UsageError when a frame's output is one of `files` (same device and inode):
/// "<input>: its output <output> would overwrite the <what> <file>".
void refuse_overwrite(const std::vector<Frame>& frames, const std::vector<std::string>& files, const std::string& what);

/// "I/N" with 0 <= I < N; throws UsageError otherwise.
struct Shard {
    std::size_t index = 0;
    std::size_t count = 1;
};
Shard parse_shard(const std::string& text);
/// Every count-th frame starting at index.
std::vector<Frame> select_shard(const std::vector<Frame>& frames, const Shard& shard);

} // namespace clshade::cli
