// libFuzzer target: OBJ text -> load_obj (the pre-scan, then tinyobjloader).
// Only clshade::Error may escape, and a mesh it returns must be usable (fuzz_inputs.hpp).
#include "fuzz_inputs.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    clshade::fuzz::run_obj_input(data, size);
    return 0;
}
