# A program built against an installed clshade (scripts/check_install.sh): the CMake
# package, with only the dependencies the public headers use.
cmake_minimum_required(VERSION 3.18)
project(clshade_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(clshade 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE clshade::clshade)
