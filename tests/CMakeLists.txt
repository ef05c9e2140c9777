find_package(Catch2 2 REQUIRED)
include(Catch)

file(GLOB CLSHADE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(clshade_tests main.cpp ${CLSHADE_TEST_SOURCES})
target_include_directories(clshade_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
  ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/kernels)
target_link_libraries(clshade_tests PRIVATE clshade clshade_content clshade_testsupport Catch2::Catch2 OpenImageIO::OpenImageIO
  nlohmann_json::nlohmann_json clshade_warnings clshade_sanitize)
target_compile_definitions(clshade_tests PRIVATE
  CLSHADE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  $<$<TARGET_EXISTS:clshade_cli>:CLSHADE_CLI_PATH="$<TARGET_FILE:clshade_cli>">)
if(TARGET clshade_cli)
  add_dependencies(clshade_tests clshade_cli)
endif()
# Tiers, as ctest labels (`ctest -L unit`): `unit` is host code only, no OpenCL device
# (parsers, io, records, raster: a test case tagged [unit]); `cli` starts the clshade
# tool ([cli]); `device` is everything else (kernels against the reference). The Python
# tests carry `python` (python/CMakeLists.txt). Every test case is in exactly one tier.
# The unit tier runs where the OpenCL loader finds no platform (an empty vendors
# directory), so a [unit] case that reaches for a device fails instead of passing slowly.
set(CLSHADE_NO_OPENCL_VENDORS ${CMAKE_CURRENT_BINARY_DIR}/no-opencl-vendors)
file(MAKE_DIRECTORY ${CLSHADE_NO_OPENCL_VENDORS})
catch_discover_tests(clshade_tests TEST_SPEC "[unit]" PROPERTIES TIMEOUT 900 LABELS unit
  ENVIRONMENT OCL_ICD_VENDORS=${CLSHADE_NO_OPENCL_VENDORS})
catch_discover_tests(clshade_tests TEST_SPEC "[cli]~[unit]" PROPERTIES TIMEOUT 900 LABELS cli)
catch_discover_tests(clshade_tests TEST_SPEC "~[unit]~[cli]" PROPERTIES TIMEOUT 900 LABELS device)

# Sanitizer runs (CLSHADE_SANITIZE=ON): ctest runs every test (and the CLI processes
# the tests start) with these options; PoCL's and LLVM's exit-time leaks are suppressed
# by tests/sanitize/lsan.supp. Variables already set in the environment win. An
# ENVIRONMENT test property cannot carry three variables through catch_discover_tests
# (its PROPERTIES list is flattened), so they are set in a script ctest includes.
#
# intercept_tls_get_addr=0: GCC 12's sanitizer runtime (Debian 12's libasan8) guesses
# from an address whether a dynamic TLS block carries the header glibc 2.19 to 2.24 put
# before it: a block that lands 16 bytes past a 4 KiB boundary is taken to have one,
# the two words before it are read as its bounds, and LeakSanitizer's tracer dies with
# "Tracer caught signal 11" when it scans that bogus range at exit. Debian 12's glibc
# 2.36 has no such header. Dynamic TLS here belongs to what the ICD loader dlopens (PoCL,
# LLVM, compiled kernels), allocated in their worker threads; where a block lands
# depends on the run (a cold PoCL cache reproduced it in one test; with verbosity=2:
# "__tls_get_addr: glibc >=2.19 suspected; tls={0x600002e90 0x1800001102}", then the
# crash at addr=0x600002e90). Without the interceptor LSan does not scan dynamic TLS:
# the only pointers it could miss are those libraries', whose leaks lsan.supp
# suppresses anyway (clshade's own TLS is static, in the executable).
if(CLSHADE_SANITIZE)
  set(CLSHADE_ASAN_OPTIONS "detect_leaks=1:abort_on_error=0:halt_on_error=1:detect_stack_use_after_return=0:strict_string_checks=1:check_initialization_order=1:intercept_tls_get_addr=0")
  set(CLSHADE_LSAN_OPTIONS "suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitize/lsan.supp:print_suppressions=0")
  set(CLSHADE_UBSAN_OPTIONS "print_stacktrace=1:halt_on_error=1")
  configure_file(${CMAKE_CURRENT_SOURCE_DIR}/sanitize/ctest_env.cmake.in
                 ${CMAKE_CURRENT_BINARY_DIR}/sanitize_env.cmake @ONLY)
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/sanitize_env.cmake)
endif()
