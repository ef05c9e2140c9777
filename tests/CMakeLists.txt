find_package(Catch2 2 REQUIRED)
include(Catch)

file(GLOB CLSHADE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(clshade_tests main.cpp ${CLSHADE_TEST_SOURCES})
target_include_directories(clshade_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
  ${PROJECT_SOURCE_DIR}/host ${PROJECT_SOURCE_DIR}/kernels)
target_link_libraries(clshade_tests PRIVATE clshade Catch2::Catch2 OpenImageIO::OpenImageIO
  nlohmann_json::nlohmann_json clshade_warnings clshade_sanitize)
target_compile_definitions(clshade_tests PRIVATE
  CLSHADE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  $<$<TARGET_EXISTS:clshade_cli>:CLSHADE_CLI_PATH="$<TARGET_FILE:clshade_cli>">)
if(TARGET clshade_cli)
  add_dependencies(clshade_tests clshade_cli)
endif()
catch_discover_tests(clshade_tests PROPERTIES TIMEOUT 300)
