// The fuzz targets' bodies, shared by the libFuzzer entry points (tests/fuzz/*.cpp) and
// the regression test (tests/test_fuzz_regressions.cpp), so that a saved input is
// replayed in the normal test build exactly as the fuzzer ran it.
//
// Contract under test: for any bytes, the parsers either succeed or throw a
// clshade::Error (FileValidationError, IoError, ...). Any other exception, a crash, a
// sanitizer report, a hang or an out-of-memory is a finding. These functions swallow
// clshade::Error and let everything else escape.
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include <unistd.h>

#include <clshade/error.hpp>
#include <clshade/io.hpp>
#include <clshade/scene_io.hpp>
#include <clshade/shapes.hpp>

#include <cmath>

namespace clshade::fuzz {

/// Relative OBJ paths in fuzzed scenes resolve here (never the working directory).
inline const char* const kFuzzBaseDir = "/nonexistent-clshade-fuzz";

/// parse_scene and parse_render_scene on the bytes as text.
inline void run_scene_input(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    try {
        (void)clshade::parse_scene(text, "fuzz.json");
    } catch (const clshade::Error&) {
    }
    try {
        (void)clshade::parse_render_scene(text, "fuzz.json", kFuzzBaseDir);
    } catch (const clshade::Error&) {
    }
}

/// A scratch .exr file, in /dev/shm when it exists (no disk I/O per input).
inline std::string gbuffer_scratch_path() {
    static const std::string path = [] {
        const char* dir = ::access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
        return std::string(dir) + "/clshade-fuzz-" + std::to_string(::getpid()) + ".exr";
    }();
    return path;
}

/// Writes the bytes to a scratch .exr file and reads it with read_gbuffer_exr, strict
/// and lenient (the latter with a material count, to exercise the range check).
inline void run_gbuffer_input(const std::uint8_t* data, std::size_t size) {
    const std::string path = gbuffer_scratch_path();
    {
        std::FILE* f = std::fopen(path.c_str(), "wb");
        if (!f) return; // not the library's fault
        if (size) std::fwrite(data, 1, size, f);
        std::fclose(f);
    }
    try {
        (void)clshade::read_gbuffer_exr(path);
    } catch (const clshade::Error&) {
    }
    try {
        clshade::GBufferReadOptions options;
        options.lenient = true;
        options.material_count = 2;
        clshade::GBufferReadReport report;
        (void)clshade::read_gbuffer_exr(path, options, &report);
    } catch (const clshade::Error&) {
    }
    std::remove(path.c_str());
}

/// Writes the bytes to a scratch .obj file and loads it with load_obj (tinyobjloader
/// behind a pre-scan). A mesh it returns must be usable: every index in range, every
/// position and normal finite; anything else is a finding (abort).
inline void run_obj_input(const std::uint8_t* data, std::size_t size) {
    static const std::string path = [] {
        const char* dir = ::access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
        return std::string(dir) + "/clshade-fuzz-" + std::to_string(::getpid()) + ".obj";
    }();
    {
        std::FILE* f = std::fopen(path.c_str(), "wb");
        if (!f) return;
        if (size) std::fwrite(data, 1, size, f);
        std::fclose(f);
    }
    try {
        const clshade::Mesh m = clshade::load_obj(path);
        if (m.indices.empty() || m.indices.size() % 3 != 0 || m.normals.size() != m.positions.size()) std::abort();
        for (std::uint32_t i : m.indices)
            if (i >= m.positions.size()) std::abort();
        for (std::size_t i = 0; i < m.positions.size(); ++i)
            for (int c = 0; c < 3; ++c)
                if (!std::isfinite(m.positions[i][c]) || !std::isfinite(m.normals[i][c])) std::abort();
    } catch (const clshade::Error&) {
    }
    std::remove(path.c_str());
}

} // namespace clshade::fuzz
