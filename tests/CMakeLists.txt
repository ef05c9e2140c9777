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
catch_discover_tests(clshade_tests PROPERTIES TIMEOUT 300)

# Sanitizer runs (CLSHADE_SANITIZE=ON): ctest runs every test (and the CLI processes
# the tests start) with these options; PoCL's and LLVM's exit-time leaks are suppressed
# by tests/sanitize/lsan.supp. Variables already set in the environment win. An
# ENVIRONMENT test property cannot carry three variables through catch_discover_tests
# (its PROPERTIES list is flattened), so they are set in a script ctest includes.
if(CLSHADE_SANITIZE)
  set(CLSHADE_ASAN_OPTIONS "detect_leaks=1:abort_on_error=0:halt_on_error=1:detect_stack_use_after_return=0:strict_string_checks=1:check_initialization_order=1")
  set(CLSHADE_LSAN_OPTIONS "suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitize/lsan.supp:print_suppressions=0")
  set(CLSHADE_UBSAN_OPTIONS "print_stacktrace=1:halt_on_error=1")
  configure_file(${CMAKE_CURRENT_SOURCE_DIR}/sanitize/ctest_env.cmake.in
                 ${CMAKE_CURRENT_BINARY_DIR}/sanitize_env.cmake @ONLY)
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/sanitize_env.cmake)
endif()
