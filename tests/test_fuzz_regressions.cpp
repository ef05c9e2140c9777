// Replays the fuzzers' seed corpora and saved findings (tests/data/fuzz/) through the
// same code the libFuzzer targets run (fuzz/fuzz_inputs.hpp): for every input the
// parsers must either succeed or throw a clshade::Error. Anything else escaping - a
// std::exception that is not a clshade::Error, or a crash - fails the test.
//
// tests/data/fuzz/regressions/<target>/KNOWN_OPEN lists inputs of findings that are
// not fixed yet (one file name a line, '#' comments): they are skipped with a warning
// so that the suite stays green; delete the line with the fix.
#include <catch2/catch.hpp>

#include <clshade/error.hpp>
#include <clshade/io.hpp>
#include <clshade/scene_io.hpp>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include "fuzz/fuzz_inputs.hpp"

namespace fs = std::filesystem;

namespace {

const fs::path kFuzzData = fs::path(CLSHADE_TEST_DATA_DIR) / "fuzz";

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::set<std::string> known_open(const fs::path& dir) {
    std::set<std::string> names;
    std::ifstream in(dir / "KNOWN_OPEN");
    for (std::string line; std::getline(in, line);) {
        line.erase(std::find(line.begin(), line.end(), '#'), line.end());
        while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
        if (!line.empty()) names.insert(line);
    }
    return names;
}

/// The inputs of one target: its seed corpus and its regressions, sorted, without
/// README/KNOWN_OPEN and the inputs KNOWN_OPEN lists.
std::vector<fs::path> inputs(const std::string& seeds, const std::string& target) {
    std::vector<fs::path> files;
    for (const fs::path& dir : {kFuzzData / seeds, kFuzzData / "regressions" / target}) {
        if (!fs::is_directory(dir)) continue;
        const std::set<std::string> skip = known_open(dir);
        for (const auto& e : fs::directory_iterator(dir)) {
            const std::string name = e.path().filename().string();
            if (!e.is_regular_file() || name == "KNOWN_OPEN" || name.rfind("README", 0) == 0) continue;
            if (skip.count(name)) {
                WARN("skipped (KNOWN_OPEN, unfixed fuzz finding): " << e.path().string());
                continue;
            }
            files.push_back(e.path());
        }
    }
    std::sort(files.begin(), files.end());
    return files;
}

template <class Run>
void replay(const std::vector<fs::path>& files, Run run) {
    for (const fs::path& f : files) {
        const std::string bytes = slurp(f);
        INFO("input " << f.string() << " (" << bytes.size() << " bytes)");
        try {
            run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
            SUCCEED();
        } catch (const std::exception& e) { // clshade::Error is caught inside run
            FAIL_CHECK("not a clshade::Error escaped: " << e.what());
        } catch (...) {
            FAIL_CHECK("a non-std::exception escaped");
        }
    }
}

} // namespace

TEST_CASE("fuzz corpora: scene inputs throw only clshade::Error", "[fuzz][unit]") {
    const auto files = inputs("scene", "fuzz_scene");
    REQUIRE(files.size() >= 5);
    replay(files, clshade::fuzz::run_scene_input);
}

TEST_CASE("fuzz corpora: G-buffer inputs throw only clshade::Error", "[fuzz][unit]") {
    const auto files = inputs("gbuffer", "fuzz_gbuffer");
    REQUIRE(files.size() >= 5);
    replay(files, clshade::fuzz::run_gbuffer_input);
}

TEST_CASE("fuzz corpora: OBJ inputs throw only clshade::Error and give usable meshes", "[fuzz][unit]") {
    const auto files = inputs("obj", "fuzz_obj");
    REQUIRE(files.size() >= 4);
    replay(files, clshade::fuzz::run_obj_input);
    for (const char* seed : {"tri.obj", "quad.obj", "mixed.obj", "crlf.obj"})
        CHECK_NOTHROW(clshade::load_obj((kFuzzData / "obj" / seed).string()));
}

TEST_CASE("fuzz seeds are valid inputs", "[fuzz][unit]") {
    // The seeds must reach past the first checks, or the fuzzer starts from nothing.
    CHECK_NOTHROW(clshade::parse_scene(slurp(kFuzzData / "scene" / "scene_md_example.json")));
    CHECK_NOTHROW(clshade::parse_render_scene(slurp(kFuzzData / "scene" / "render_shapes.json"), "render_shapes.json"));
    const clshade::GBuffer g = clshade::read_gbuffer_exr((kFuzzData / "gbuffer" / "material_mask_5x4.exr").string());
    CHECK(g.width == 5);
    CHECK(g.height == 4);
    CHECK_THROWS_AS(clshade::read_gbuffer_exr((kFuzzData / "gbuffer" / "bad_pixels_3x2.exr").string()),
                    clshade::FileValidationError);
    for (const auto& e : fs::directory_iterator(kFuzzData / "gbuffer"))
        CHECK(fs::file_size(e.path()) < 20 * 1024);
}

TEST_CASE("fuzz finding: deeply nested JSON in an error message", "[fuzz][unit]") {
    // {"eye": [[[...]]]} nested 10^6 deep overflowed the stack in show() -> json::dump()
    // (recursive) while building the "must be an array of 3 numbers" message; the parser
    // now rejects nesting beyond 64 levels. 2 MB, so generated rather than stored.
    const std::size_t depth = 1000000;
    const std::string text = "{\"eye\": " + std::string(depth, '[') + std::string(depth, ']') + "}";
    CHECK_THROWS_AS(clshade::parse_scene(text), clshade::FileValidationError);
    CHECK_THROWS_AS(clshade::parse_render_scene(text, "deep.json"), clshade::FileValidationError);
}
