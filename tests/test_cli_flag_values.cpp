// Flag values that used to mean "not given": an explicit empty value (`--compression ""`,
// a script's unset variable) or a size of 0 was silently the default. Each is a usage
// error now (exit 2, --json summary), before anything is read or shaded.
#include <catch2/catch.hpp>

#ifdef CLSHADE_CLI_PATH

#include <clshade/io.hpp>

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_test_util.hpp"

using namespace clshade;
using Catch::Matchers::Contains;
namespace fs = std::filesystem;

namespace {

using test::q;
using test::Result;
using test::run;

void make_inputs(const test::TempDir& dir) {
    test::write_file(dir.file("scene.json"), R"({"eye": [0, 0, 4],
      "lights": [{"type": "point", "name": "key", "position": [1, 2, 2], "color": [5, 5, 5]}],
      "materials": [{"ka": [0.1, 0.1, 0.1], "kd": [0.7, 0.5, 0.3], "ks": [0.3, 0.3, 0.3], "shininess": 16}]})");
    GBuffer g(8, 6, true, false);
    for (std::size_t i = 0; i < g.pixel_count(); ++i) g.nz[i] = 1.0f;
    write_gbuffer_exr(dir.file("in.exr"), g);
}

} // namespace

TEST_CASE("red team: an explicit empty flag value is an error, not the default", "[cli][hardening]") {
    test::TempDir dir;
    make_inputs(dir);
    const std::string shade = "shade --json --scene " + q(dir.file("scene.json")) + " " + q(dir.file("in.exr"));
    const std::string exr = " -o " + q(dir.file("o.exr"));
    for (const std::string& args : {shade + exr + " --compression ''", shade + exr + " --keep-channels --layer-name ''",
                                    shade + " -o " + q(dir.file("d/")) + " --format ''", shade + exr + " --layer ''",
                                    shade + exr + " --aov ''", shade + exr + " --aov lights --aov-lights ''",
                                    shade + exr + " --device ''",
                                    "render --json -o " + q(dir.file("r.png")) + " --gbuffer ''"}) {
        INFO(args);
        const Result r = run(dir, args);
        CHECK(r.code == 2);
        CHECK_THAT(r.err, Contains("must not be empty"));
        REQUIRE_FALSE(r.out.empty());
        CHECK(nlohmann::json::parse(r.out)["exit_code"] == 2);
    }
    CHECK(!fs::exists(dir.file("o.exr")));
    CHECK(!fs::exists(dir.file("r.png")));
}

TEST_CASE("red team: render and figures sizes of 0 or below are errors", "[cli][hardening]") {
    test::TempDir dir;
    for (const std::string& args : {"render -o " + q(dir.file("r.png")) + " --width 0",
                                    "render -o " + q(dir.file("r.png")) + " --height 0",
                                    "figures -o " + q(dir.file("f")) + " --quick --width 0",
                                    "figures -o " + q(dir.file("f")) + " --quick --height -3"}) {
        INFO(args);
        const Result r = run(dir, args);
        CHECK(r.code == 2);
        CHECK_THAT(r.err, Contains("must be at least 1"));
    }
    CHECK(!fs::exists(dir.file("r.png")));
    CHECK(!fs::exists(dir.file("f")));
}

TEST_CASE("red team: --quality 0 and --bits 0 are errors, not the format's default", "[cli][hardening]") {
    test::TempDir dir;
    make_inputs(dir);
    const std::string shade = "shade --scene " + q(dir.file("scene.json")) + " " + q(dir.file("in.exr"));
    for (const std::string& args : {shade + " -o " + q(dir.file("o.jpg")) + " --quality 0",
                                    shade + " -o " + q(dir.file("o.png")) + " --bits 0"}) {
        INFO(args);
        const Result r = run(dir, args);
        CHECK(r.code == 2);
        CHECK_THAT(r.err, Contains("must be at least 1"));
    }
    CHECK(!fs::exists(dir.file("o.jpg")));
    CHECK(!fs::exists(dir.file("o.png")));
}

#endif // CLSHADE_CLI_PATH
