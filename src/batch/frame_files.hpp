// The files of a batch's frames: no output may be an input, nor two frames one output.
#pragma once
#include <vector>

#include <clshade/batch.hpp>

namespace clshade::detail {

/// Throws ValidationError (frames[k].output) where a frame's output is the same file as
/// any frame's input (device and inode where it exists, else the normalised path) or as
/// an earlier frame's output.
void check_frame_files(const std::vector<BatchFrame>& frames);

} // namespace clshade::detail
