// libFuzzer target: bytes -> a scratch .exr file -> read_gbuffer_exr (strict, lenient).
// Only clshade::Error may escape (see fuzz_inputs.hpp).
#include "fuzz_inputs.hpp"

#include <OpenImageIO/imageio.h>

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    // One thread: reproducible runs, no thread-pool noise in reports, and the 2-core
    // machines stay usable.
    OIIO::attribute("threads", 1);
    OIIO::attribute("exr_threads", 1);
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    clshade::fuzz::run_gbuffer_input(data, size);
    return 0;
}
