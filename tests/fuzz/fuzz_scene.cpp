// libFuzzer target: scene JSON text -> parse_scene, parse_render_scene.
// Only clshade::Error may escape the parsers (see fuzz_inputs.hpp).
#include "fuzz_inputs.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    clshade::fuzz::run_scene_input(data, size);
    return 0;
}
