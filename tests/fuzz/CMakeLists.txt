# libFuzzer targets (CLSHADE_FUZZ=ON; clang only). The top-level CMakeLists.txt gives
# the whole build -fsanitize=fuzzer-no-link,address,undefined through clshade_sanitize,
# so the clshade library linked here is the instrumented copy; these executables add the
# libFuzzer driver (-fsanitize=fuzzer). Run them with scripts/fuzz.sh.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "tests/fuzz needs clang (CC=clang CXX=clang++)")
endif()

set(CLSHADE_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined)

foreach(_target fuzz_scene fuzz_gbuffer fuzz_obj)
  add_executable(${_target} ${_target}.cpp)
  target_include_directories(${_target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${_target} PRIVATE clshade OpenImageIO::OpenImageIO clshade_warnings)
  target_compile_options(${_target} PRIVATE ${CLSHADE_FUZZ_FLAGS})
  target_link_options(${_target} PRIVATE ${CLSHADE_FUZZ_FLAGS})
endforeach()

# Writes the G-buffer seed corpus (tests/data/fuzz/gbuffer) with write_gbuffer_exr:
#   clshade_fuzz_seeds <dir>
add_executable(clshade_fuzz_seeds make_gbuffer_seeds.cpp)
target_link_libraries(clshade_fuzz_seeds PRIVATE clshade clshade_warnings clshade_sanitize)
