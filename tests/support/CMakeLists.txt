# clshade_testsupport: the double reference image and the error metrics that the tests
# (tests/fixtures.hpp) and the benchmarks (bench/bench_util.hpp) both use. Included
# from the top level when CLSHADE_BUILD_TESTS or CLSHADE_BUILD_BENCH is on.
add_library(clshade_testsupport STATIC ${CMAKE_CURRENT_SOURCE_DIR}/image_compare.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/blender_render.cpp)
add_library(clshade::testsupport ALIAS clshade_testsupport)
# Included as "support/image_compare.hpp".
target_include_directories(clshade_testsupport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(clshade_testsupport PUBLIC clshade PRIVATE clshade_warnings clshade_sanitize OpenImageIO::OpenImageIO)
# The reference runs in parallel over rows where OpenMP is available.
find_package(OpenMP)
if(OpenMP_CXX_FOUND)
  target_link_libraries(clshade_testsupport PRIVATE OpenMP::OpenMP_CXX)
endif()
