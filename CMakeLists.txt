cmake_minimum_required(VERSION 3.18)
project(clshade VERSION 0.1.0 LANGUAGES C CXX)

option(CLSHADE_BUILD_TESTS "Build the Catch2 test suite" ON)
option(CLSHADE_BUILD_BENCH "Build the benchmarks" ON)
option(CLSHADE_BUILD_CLI "Build the clshade command-line tool" ON)
option(CLSHADE_SANITIZE "Build host code with AddressSanitizer and UBSan" OFF)
option(CLSHADE_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(CLSHADE_BUILD_PYTHON "Build the Python module (needs python3-dev, pybind11-dev, python3-numpy)" ON)
# BUILD_SHARED_LIBS=ON builds libclshade.so (and libclshade_content.so) instead of
# static archives; both install, export and link the same way.
option(BUILD_SHARED_LIBS "Build shared libraries" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

find_package(OpenCL REQUIRED)
find_package(glm REQUIRED)
find_package(OpenImageIO REQUIRED)
# Debian 12's OpenImageIO config lists /usr/include/opencv4 even when OpenCV's headers
# are not installed; drop include paths that do not exist.
get_target_property(_oiio_inc OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
if(_oiio_inc)
  set(_oiio_keep "")
  foreach(_d IN LISTS _oiio_inc)
    if(EXISTS "${_d}" OR _d MATCHES "^\\$<")
      list(APPEND _oiio_keep "${_d}")
    endif()
  endforeach()
  set_target_properties(OpenImageIO::OpenImageIO PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_keep}")
endif()
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(tinyobjloader QUIET)
# Embree 3 casts the shadow rays (src/engine/shadows/): a private dependency.
find_package(embree 3 REQUIRED)
# oneTBB is the library's thread pool (src/util/parallel.hpp), the one Embree and
# OpenImageIO load too: a private dependency.
find_package(TBB REQUIRED)

include(GNUInstallDirs)

# Warnings for our own targets only (never the global flags).
add_library(clshade_warnings INTERFACE)
target_compile_options(clshade_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wno-missing-field-initializers>)

# Sanitizers, for the host code.
add_library(clshade_sanitize INTERFACE)
if(CLSHADE_SANITIZE)
  target_compile_options(clshade_sanitize INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(clshade_sanitize INTERFACE -fsanitize=address,undefined)
endif()
# Fuzzing (tests/fuzz, scripts/fuzz.sh): the whole build with clang, every target that
# links clshade_sanitize (the library included) instrumented for libFuzzer's coverage
# plus ASan/UBSan; the fuzz executables add -fsanitize=fuzzer themselves.
if(CLSHADE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "CLSHADE_FUZZ=ON needs clang: configure with CC=clang CXX=clang++ "
                        "in a separate build directory (scripts/fuzz.sh does)")
  endif()
  target_compile_options(clshade_sanitize INTERFACE -fsanitize=fuzzer-no-link,address,undefined
    -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(clshade_sanitize INTERFACE -fsanitize=address,undefined)
endif()

# --- Kernel sources embedded at build time -----------------------------------------
set(CLSHADE_KERNELS
  kernels/types.h
  kernels/common.cl
  kernels/mathlib.cl
  kernels/coverage.cl
  kernels/gbuffer.cl
  kernels/lights.cl
  kernels/aov.cl
  kernels/shadow.cl
  kernels/illumination.cl
  kernels/deferred.cl
  kernels/vertex.cl
  kernels/cull.cl)
set(CLSHADE_EMBEDDED ${CMAKE_CURRENT_BINARY_DIR}/generated/embedded_kernels.cpp)
list(TRANSFORM CLSHADE_KERNELS PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/ OUTPUT_VARIABLE CLSHADE_KERNEL_PATHS)
add_custom_command(
  OUTPUT ${CLSHADE_EMBEDDED}
  COMMAND ${CMAKE_COMMAND} -DOUT=${CLSHADE_EMBEDDED} "-DFILES=${CLSHADE_KERNEL_PATHS}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_kernels.cmake
  DEPENDS ${CLSHADE_KERNEL_PATHS} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_kernels.cmake
  COMMENT "Embedding OpenCL kernel sources"
  VERBATIM)

# --- The library -------------------------------------------------------------------
# One folder a layer: model (scene, G-buffer, image, camera), engine (OpenCL), geometry
# (rasterizer, shapes, OBJ, render), io (scene JSON, EXR, images), batch (the frame
# pipeline: reader, queue, kernel gate). src/content (the
# built-in scene and the lecture's figures) is a library of its own, clshade::content.
file(GLOB CLSHADE_HOST_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/src/model/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/engine/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/engine/shadows/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/geometry/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/io/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/batch/*.cpp)
# The version, for clshade::version() and `clshade --version` (include/clshade/version.hpp.in).
configure_file(include/clshade/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/include/clshade/version.hpp @ONLY)
add_library(clshade ${CLSHADE_HOST_SOURCES} ${CLSHADE_EMBEDDED})
add_library(clshade::clshade ALIAS clshade)
set_target_properties(clshade PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
target_include_directories(clshade
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR}/kernels)
target_compile_definitions(clshade PRIVATE CL_HPP_TARGET_OPENCL_VERSION=120
  CL_HPP_MINIMUM_OPENCL_VERSION=120 CL_HPP_ENABLE_EXCEPTIONS CL_TARGET_OPENCL_VERSION=120)
target_link_libraries(clshade
  PUBLIC glm::glm
  PRIVATE OpenCL::OpenCL OpenImageIO::OpenImageIO nlohmann_json::nlohmann_json Threads::Threads embree TBB::tbb
          $<BUILD_INTERFACE:clshade_warnings> $<BUILD_INTERFACE:clshade_sanitize>)
if(tinyobjloader_FOUND)
  target_link_libraries(clshade PRIVATE tinyobjloader::tinyobjloader)
  target_compile_definitions(clshade PRIVATE CLSHADE_HAVE_TINYOBJLOADER=1)
endif()

# --- Content: the built-in scene and the lecture's figures --------------------------
# Not part of the umbrella header clshade.hpp; include <clshade/defaults.hpp> or
# <clshade/figures.hpp> and link clshade::content.
file(GLOB CLSHADE_CONTENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/content/*.cpp)
add_library(clshade_content ${CLSHADE_CONTENT_SOURCES})
add_library(clshade::content ALIAS clshade_content)
set_target_properties(clshade_content PROPERTIES EXPORT_NAME content
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
target_link_libraries(clshade_content PUBLIC clshade
  PRIVATE $<BUILD_INTERFACE:clshade_warnings> $<BUILD_INTERFACE:clshade_sanitize>)

# --- Command-line tool -------------------------------------------------------------
if(CLSHADE_BUILD_CLI)
  find_package(CLI11 CONFIG QUIET)
  file(GLOB CLSHADE_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/cli/*.cpp)
  if(CLSHADE_CLI_SOURCES)
    add_executable(clshade_cli ${CLSHADE_CLI_SOURCES})
    set_target_properties(clshade_cli PROPERTIES OUTPUT_NAME clshade)
    target_include_directories(clshade_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
    target_link_libraries(clshade_cli PRIVATE clshade clshade_content OpenImageIO::OpenImageIO
      nlohmann_json::nlohmann_json Threads::Threads clshade_warnings clshade_sanitize)
    if(TARGET CLI11::CLI11)
      target_link_libraries(clshade_cli PRIVATE CLI11::CLI11)
    endif()
    # An installed shared build finds its libraries beside bin/ (prefix/lib).
    set_target_properties(clshade_cli PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
    install(TARGETS clshade_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endif()

# --- The README's library example, compiled so it cannot rot -----------------------
add_executable(clshade_example examples/hello.cpp)
target_link_libraries(clshade_example PRIVATE clshade clshade_warnings)

# The reference image and error metrics that tests and benchmarks share.
if(CLSHADE_BUILD_TESTS OR CLSHADE_BUILD_BENCH)
  add_subdirectory(tests/support)
endif()
if(CLSHADE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  add_test(NAME readme_library_example COMMAND clshade_example) # examples/hello.cpp runs
  set_tests_properties(readme_library_example PROPERTIES LABELS device)
endif()
if(CLSHADE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(CLSHADE_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
# The Python module (python/CMakeLists.txt): built when its dependencies are there,
# with a message saying which one is missing when not.
if(CLSHADE_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# --- Install and export ------------------------------------------------------------
install(TARGETS clshade clshade_content clshade_warnings clshade_sanitize EXPORT clshadeTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/clshade DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} PATTERN "*.in" EXCLUDE)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/generated/include/clshade/version.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/clshade)
# pkg-config: `pkg-config --cflags --libs clshade` links the library as built. A static
# archive carries none of its dependencies, so a static build's .pc names them in
# Requires and Libs (not only under --static: a plain `--libs` must link it); a shared
# build's library links them itself, so its .pc names glm only (the public headers'
# one dependency: a consumer needs no other -dev package).
# Imath: the reader's Imath::half (its conversion table lives in libImath); Embree 3
# ships no .pc file.
set(CLSHADE_PC_DEPS "OpenCL OpenImageIO Imath tbb")
if(tinyobjloader_FOUND)
  string(APPEND CLSHADE_PC_DEPS " tinyobjloader")
endif()
set(CLSHADE_PC_DEP_LIBS "-lembree3 -pthread")
if(BUILD_SHARED_LIBS)
  set(CLSHADE_PC_REQUIRES "glm")
  set(CLSHADE_PC_LIBS "")
else()
  set(CLSHADE_PC_REQUIRES "glm ${CLSHADE_PC_DEPS}")
  set(CLSHADE_PC_LIBS " ${CLSHADE_PC_DEP_LIBS}")
endif()
# Relocatable: the prefix is found from the .pc file's own directory.
file(RELATIVE_PATH CLSHADE_PC_TO_PREFIX "/p/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/p")
configure_file(cmake/clshade.pc.in ${CMAKE_CURRENT_BINARY_DIR}/clshade.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/clshade.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
# The documents the headers and `clshade --help` point to: share/doc/clshade/.
install(FILES README.md LICENSE CHANGES.md docs/model.md docs/formats.md docs/cli.md docs/python.md docs/cpp.md
              docs/performance.md docs/development.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(EXPORT clshadeTargets NAMESPACE clshade:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/clshade)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/clshadeConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/clshadeConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/clshade)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/clshadeConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/clshadeConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/clshadeConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/clshade)
