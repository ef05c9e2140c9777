// Scene files (docs/formats.md): defaults, presets, every error with its JSON path and value,
// JSON syntax errors with line and column, the render part, and the round trip.
#include <catch2/catch.hpp>

#include <clshade/error.hpp>
#include <clshade/io.hpp>
#include <clshade/scene_io.hpp>

#include <cmath>
#include <string>

#include "io_test_util.hpp"

using namespace clshade;
using Catch::Matchers::Contains;
using Catch::Matchers::Equals;
using Catch::Matchers::StartsWith;

namespace {

const char* const kSceneMdExample = R"({
  "eye": [0, 0, 3],
  "specular": "phong",
  "ambient": [0.1, 0.1, 0.1],
  "background": [0, 0, 0],
  "lights": [
    {"type": "directional", "direction": [0, -1, -1], "color": [1, 1, 1]},
    {"type": "point", "position": [1, 2, 1], "color": [4, 4, 4],
     "attenuation": [0, 0, 1], "radius": 0.0, "range": 10.0},
    {"type": "spot", "position": [0, 3, 0], "direction": [0, -1, 0], "color": [8, 8, 8],
     "outer_angle": 30, "inner_angle": 25, "exponent": 2, "attenuation": [0, 0, 1]},
    {"type": "area", "center": [0, 2, 0], "u": [1, 0, 0], "v": [0, 0, 1],
     "color": [10, 10, 10], "samples": 4, "attenuation": [0, 0, 1]},
    {"type": "ambient", "color": [0.05, 0.05, 0.05]}
  ],
  "materials": [
    {"ka": [0.1, 0.1, 0.1], "kd": [0.7, 0.6, 0.5], "ks": [0.3, 0.3, 0.3], "shininess": 32},
    {"preset": "metal", "color": [0.9, 0.6, 0.2], "shininess": 100}
  ],
  "fog": {"mode": "linear", "start": 2, "end": 20, "density": 0.1, "color": [0.5, 0.5, 0.5]}
})";

const std::string kMaterial = R"({"ka": [0.1, 0.1, 0.1], "kd": [0.5, 0.5, 0.5], "ks": [0.2, 0.2, 0.2], "shininess": 8})";

/// A scene with the given lights (a JSON array's contents) and a valid material.
std::string with_lights(const std::string& lights, const std::string& extra = "") {
    return R"({"eye": [0, 0, 3], "lights": [)" + lights + R"(], "materials": [)" + kMaterial + "]" +
           (extra.empty() ? "" : ", " + extra) + "}";
}

std::string with_materials(const std::string& materials, const std::string& extra = "") {
    return R"({"eye": [0, 0, 3], "lights": [], "materials": [)" + materials + "]" +
           (extra.empty() ? "" : ", " + extra) + "}";
}

/// The message parse_scene gives for `text` (named "scene.json"); fails if it parses.
std::string error_of(const std::string& text) {
    try {
        parse_scene(text, "scene.json");
    } catch (const FileValidationError& e) {
        return e.what();
    }
    FAIL("no error for: " << text);
    return "";
}

} // namespace

TEST_CASE("the example of docs/formats.md parses to the documented values", "[scene_io][unit]") {
    const Scene s = parse_scene(kSceneMdExample, "example.json");
    CHECK(s.eye == dvec3(0, 0, 3));
    CHECK(s.specular == SpecularModel::Phong);
    CHECK(s.ambient == dvec3(0.1));
    REQUIRE(s.lights.size() == 5);
    CHECK(s.lights[0].type == LightType::Directional);
    CHECK(s.lights[0].direction == dvec3(0, -1, -1));
    CHECK(s.lights[1].type == LightType::Point);
    REQUIRE(s.lights[1].range.has_value());
    CHECK(*s.lights[1].range == 10.0);
    CHECK(s.lights[2].type == LightType::Spot);
    CHECK(s.lights[2].outer_angle == 30.0);
    CHECK(s.lights[2].inner_angle == 25.0);
    CHECK(s.lights[2].exponent == 2.0);
    CHECK(s.lights[3].type == LightType::Area);
    CHECK(s.lights[3].position == dvec3(0, 2, 0));
    CHECK(s.lights[3].u == dvec3(1, 0, 0));
    CHECK(s.lights[3].v == dvec3(0, 0, 1));
    CHECK(s.lights[3].samples == 4);
    CHECK(s.lights[4].type == LightType::Ambient);
    // Top-level ambient and ambient lights add up.
    CHECK(s.total_ambient().x == Approx(0.15));
    REQUIRE(s.materials.size() == 2);
    CHECK(s.materials[0].kd == dvec3(0.7, 0.6, 0.5));
    CHECK(s.materials[0].shininess == 32.0);
    CHECK(s.fog.mode == FogMode::Linear);
    CHECK(s.fog.start == 2.0);
    CHECK(s.fog.end == 20.0);
    CHECK(s.fog.color == dvec3(0.5));
}

TEST_CASE("optional keys take the defaults of docs/model.md", "[scene_io][unit]") {
    const Scene s = parse_scene(with_lights(R"(
        {"type": "point", "position": [1, 2, 3], "color": [1, 1, 1]},
        {"type": "spot", "position": [0, 3, 0], "direction": [0, -1, 0], "color": [1, 1, 1], "outer_angle": 20},
        {"type": "area", "center": [0, 2, 0], "u": [1, 0, 0], "v": [0, 0, 1], "color": [1, 1, 1]})"));
    REQUIRE(s.lights.size() == 3);
    for (const Light& l : s.lights) {
        CHECK(l.attenuation == Attenuation{0, 0, 1});
        CHECK(l.radius == 0.0);
        CHECK_FALSE(l.range.has_value());
    }
    CHECK(s.lights[1].inner_angle == 20.0); // = outer_angle: a hard edge
    CHECK(s.lights[1].exponent == 0.0);
    CHECK(s.lights[2].samples == 4);
    CHECK(s.specular == SpecularModel::Phong);
    CHECK(s.fog.mode == FogMode::None);
    CHECK(s.background == dvec3(0.0));
    CHECK(s.ambient == dvec3(0.0));

    const Scene b = parse_scene(R"({"eye": [1, 2, 3], "specular": "blinn-phong", "lights": [],
                                    "materials": [)" + kMaterial + "]}");
    CHECK(b.specular == SpecularModel::BlinnPhong);
    CHECK(b.eye == dvec3(1, 2, 3));
    CHECK(b.lights.empty());
}

TEST_CASE("material presets: plastic has a white highlight, metal a coloured one", "[scene_io][unit]") {
    const Scene s = parse_scene(with_materials(R"(
        {"preset": "plastic", "color": [0.8, 0.2, 0.1], "shininess": 50},
        {"preset": "metal", "color": [0.9, 0.6, 0.2], "shininess": 100})"));
    REQUIRE(s.materials.size() == 2);
    CHECK(s.materials[0].ka == dvec3(0.8, 0.2, 0.1));
    CHECK(s.materials[0].kd == dvec3(0.8, 0.2, 0.1));
    CHECK(s.materials[0].ks == dvec3(1.0));
    CHECK(s.materials[0].shininess == 50.0);
    CHECK(s.materials[1].ka == dvec3(0.9, 0.6, 0.2));
    CHECK(s.materials[1].kd == dvec3(0.9, 0.6, 0.2));
    CHECK(s.materials[1].ks == dvec3(0.9, 0.6, 0.2));
}

TEST_CASE("fog modes and their required keys", "[scene_io][unit]") {
    const Scene e = parse_scene(with_lights("", R"("fog": {"mode": "exp2", "density": 0.25, "color": [1, 1, 1]})"));
    CHECK(e.fog.mode == FogMode::Exp2);
    CHECK(e.fog.density == 0.25);
    CHECK(parse_scene(with_lights("", R"("fog": {"mode": "exp", "density": 0, "color": [0, 0, 0]})")).fog.mode ==
          FogMode::Exp);
    CHECK(parse_scene(with_lights("", R"("fog": {"mode": "none"})")).fog.mode == FogMode::None);
    // start = end is a step, allowed.
    CHECK(parse_scene(with_lights("", R"("fog": {"mode": "linear", "start": 5, "end": 5, "color": [0, 0, 0]})"))
              .fog.end == 5.0);

    CHECK_THAT(error_of(with_lights("", R"("fog": {"start": 1, "end": 2, "color": [0, 0, 0]})")),
               Equals("scene.json: fog: missing required key \"mode\""));
    CHECK_THAT(error_of(with_lights("", R"("fog": {"mode": "linear", "start": 1, "color": [0, 0, 0]})")),
               Equals("scene.json: fog: missing required key \"end\""));
    CHECK_THAT(error_of(with_lights("", R"("fog": {"mode": "exp", "color": [0, 0, 0]})")),
               Equals("scene.json: fog: missing required key \"density\""));
    CHECK_THAT(error_of(with_lights("", R"("fog": {"mode": "exp", "density": 0.1})")),
               Equals("scene.json: fog: missing required key \"color\""));
    CHECK_THAT(error_of(with_lights("", R"("fog": {"mode": "fast", "density": 0.1, "color": [0, 0, 0]})")),
               Equals("scene.json: fog.mode: must be one of \"none\", \"linear\", \"exp\", \"exp2\", got \"fast\""));
    CHECK_THAT(error_of(with_lights("", R"("fog": {"mode": "linear", "start": 5, "end": 2, "color": [0, 0, 0]})")),
               Equals("scene.json: fog.start: must not exceed fog.end 2, got 5"));
    CHECK_THAT(error_of(with_lights("", R"("fog": {"mode": "exp", "density": -0.5, "color": [0, 0, 0]})")),
               Equals("scene.json: fog.density: must be >= 0, got -0.5"));
    CHECK_THAT(error_of(with_lights("", R"("fog": {"mode": "exp", "density": 1, "color": [0, -1, 0]})")),
               Equals("scene.json: fog.color: colour must be >= 0, got [0, -1, 0]"));
}

TEST_CASE("every scene file error names the JSON path and the value", "[scene_io][unit]") {
    const std::string spot = R"({"type": "spot", "position": [0, 3, 0], "direction": [0, -1, 0], "color": [1, 1, 1], )";
    const std::string point = R"({"type": "point", "position": [0, 3, 0], "color": [1, 1, 1]})";
    struct Case {
        std::string text;
        const char* message;
    };
    const Case cases[] = {
        // The brief's example, word for word.
        {with_lights(point + ", " + point + ", " + spot + R"("outer_angle": 30, "inner_angle": 40})"),
         "scene.json: lights[2].inner_angle: must not exceed outer_angle 30, got 40"},
        {with_materials(R"({"ka": [0, 0, 0], "kd": [0.5, 0.5, 0.5], "ks": [0, 0, 0], "shininess": -1})"),
         "scene.json: materials[0].shininess: must be >= 0, got -1"},
        {with_lights(R"({"type": "directional", "direction": [0, 0, 0], "color": [1, 1, 1]})"),
         "scene.json: lights[0].direction: direction must be non-zero, got [0, 0, 0]"},
        {with_lights(R"({"type": "area", "center": [0, 2, 0], "u": [1, 0, 0], "v": [0, 0, 1], "color": [1, 1, 1], "samples": 0})"),
         "scene.json: lights[0].samples: must be >= 1, got 0"},
        {with_lights(R"({"type": "area", "center": [0, 2, 0], "u": [1, 0, 0], "v": [0, 0, 1], "color": [1, 1, 1], "samples": 2.5})"),
         "scene.json: lights[0].samples: must be an integer, got 2.5"},
        {with_lights(R"({"type": "area", "center": [0, 2, 0], "u": [1, 0, 0], "v": [2, 0, 0], "color": [1, 1, 1]})"),
         "scene.json: lights[0].u: area light has zero area (u x v = 0): u = [1, 0, 0], v = [2, 0, 0]"},
        {with_lights(R"({"type": "point", "position": [0, 3, 0], "color": [1, 1, 1], "attenuation": [0, 0, 0]})"),
         "scene.json: lights[0].attenuation: coefficients must not all be zero, got [0, 0, 0]"},
        {with_lights(R"({"type": "point", "position": [0, 3, 0], "color": [1, 1, 1], "attenuation": [0, -1, 1]})"),
         "scene.json: lights[0].attenuation: coefficients must be >= 0, got [0, -1, 1]"},
        {with_lights(R"({"type": "point", "position": [0, 3, 0], "color": [-1, 0, 0]})"),
         "scene.json: lights[0].color: colour must be >= 0, got [-1, 0, 0]"},
        {with_lights(R"({"type": "point", "position": [0, 3, 0], "color": [1, 1, 1], "radius": -2})"),
         "scene.json: lights[0].radius: must be >= 0, got -2"},
        {with_lights(R"({"type": "point", "position": [0, 3, 0], "color": [1, 1, 1], "range": 0})"),
         "scene.json: lights[0].range: must be > 0, got 0"},
        {with_lights(spot + R"("outer_angle": 0})"), "scene.json: lights[0].outer_angle: must be in (0, 180] degrees, got 0"},
        {with_lights(spot + R"("outer_angle": 190})"), "scene.json: lights[0].outer_angle: must be in (0, 180] degrees, got 190"},
        {with_lights(spot + R"("outer_angle": 30, "inner_angle": -5})"),
         "scene.json: lights[0].inner_angle: must be >= 0 degrees, got -5"},
        {with_lights(spot + R"("outer_angle": 30, "exponent": -1})"), "scene.json: lights[0].exponent: must be >= 0, got -1"},
        {with_lights(spot + R"("inner_angle": 10})"), "scene.json: lights[0]: missing required key \"outer_angle\""},
        // Wrong types.
        {with_lights(R"({"type": "point", "position": [0, 3, 0], "color": "white"})"),
         "scene.json: lights[0].color: must be an array of 3 numbers [x, y, z], got \"white\""},
        {with_lights(R"({"type": "point", "position": [0, 3], "color": [1, 1, 1]})"),
         "scene.json: lights[0].position: must be an array of 3 numbers [x, y, z], got [0,3]"},
        {with_lights(R"({"type": "point", "position": [0, 3, "1"], "color": [1, 1, 1]})"),
         "scene.json: lights[0].position: must be an array of 3 numbers [x, y, z], got [0,3,\"1\"]"},
        {with_lights(R"({"type": "point", "position": [0, 3, 0], "color": [1, 1, 1], "radius": true})"),
         "scene.json: lights[0].radius: must be a number, got a boolean true"},
        {with_materials(R"({"ka": [0, 0, 0], "kd": [0, 0, 0], "ks": [0, 0, 0], "shininess": "high"})"),
         "scene.json: materials[0].shininess: must be a number, got a string \"high\""},
        {with_lights(R"("point")"), "scene.json: lights[0]: must be an object {\"type\": ...}, got a string \"point\""},
        {R"({"eye": [0, 0, 3], "lights": {}, "materials": [{}]})", "scene.json: lights: must be an array [...], got an object {}"},
        {"[1, 2]", "scene.json: must be an object {...}, got an array [1,2]"},
        {with_lights("", R"("specular": "blinn")"),
         "scene.json: specular: must be one of \"phong\", \"blinn-phong\", got \"blinn\""},
        // Unknown keys, with a suggestion when one is close.
        {with_lights(R"({"type": "point", "position": [0, 3, 0], "colour": [1, 1, 1]})"),
         "scene.json: lights[0].colour: unknown key; did you mean \"color\"? (allowed here: type, color, position, attenuation, radius, range, shadows, name)"},
        {with_lights(R"({"type": "directional", "direction": [0, -1, 0], "color": [1, 1, 1], "range": 5})"),
         "scene.json: lights[0].range: unknown key (allowed here: type, color, direction, shadows, name)"},
        {with_lights(R"({"type": "laser", "color": [1, 1, 1]})"),
         "scene.json: lights[0].type: must be one of \"ambient\", \"directional\", \"point\", \"spot\", \"area\", got \"laser\""},
        {with_lights(R"({"color": [1, 1, 1]})"),
         "scene.json: lights[0]: missing required key \"type\" (\"ambient\", \"directional\", \"point\", \"spot\", \"area\")"},
        {with_lights(R"({"type": "point", "color": [1, 1, 1]})"), "scene.json: lights[0]: missing required key \"position\""},
        // Materials.
        {with_materials(R"({"ka": [0, 0, 0], "kd": [1.5, 0, 0], "ks": [0, 0, 0], "shininess": 1})"),
         "scene.json: materials[0].kd: must be in [0, 1] per channel, got [1.5, 0, 0]"},
        {with_materials(R"({"ka": [0, 0, 0], "kd": [0, 0, 0], "shininess": 1})"),
         "scene.json: materials[0]: missing required key \"ks\""},
        {with_materials(R"({"preset": "wood", "color": [0.5, 0.5, 0.5], "shininess": 10})"),
         "scene.json: materials[0].preset: must be one of \"plastic\", \"metal\", got \"wood\""},
        {with_materials(R"({"preset": "metal", "color": [0.5, 0.5, 0.5], "shininess": 10, "ks": [1, 1, 1]})"),
         "scene.json: materials[0].ks: not allowed with \"preset\" (a preset material takes \"color\" and \"shininess\"), got [1,1,1]"},
        {with_materials(R"({"preset": "plastic", "color": [0.5, 2, 0.5], "shininess": 10})"),
         "scene.json: materials[0].color: must be in [0, 1] per channel, got [0.5,2,0.5]"},
        {with_materials(R"({"preset": "plastic", "color": [0.5, 0.5, 0.5]})"),
         "scene.json: materials[0]: missing required key \"shininess\""},
        {with_materials(R"({"color": [0.5, 0.5, 0.5], "shininess": 1})"),
         "scene.json: materials[0].color: needs \"preset\" (\"plastic\" or \"metal\"); without one give \"ka\", \"kd\", \"ks\" and \"shininess\""},
        {R"({"eye": [0, 0, 3], "lights": [], "materials": []})", "scene.json: materials: at least one material is needed, got []"},
        // Top level.
        {R"({"lights": [], "materials": [)" + kMaterial + "]}", "scene.json: eye: missing required key"},
        {R"({"eye": [0, 0, 3], "materials": [)" + kMaterial + "]}", "scene.json: lights: missing required key"},
        {with_lights("", R"("background": [0, 0, -0.5])"), "scene.json: background: colour must be >= 0, got [0, 0, -0.5]"},
        {with_lights("", R"("ambient": [0.1, 0.1])"), "scene.json: ambient: must be an array of 3 numbers [x, y, z], got [0.1,0.1]"},
    };
    for (const Case& c : cases) {
        INFO(c.text);
        CHECK_THAT(error_of(c.text), Equals(c.message));
    }
    CHECK_THAT(error_of(with_lights("", R"("lightz": [])")),
               StartsWith("scene.json: lightz: unknown key; did you mean \"lights\"? (allowed here: eye, specular,"));
}

TEST_CASE("errors carry the file and the path separately", "[scene_io][unit]") {
    try {
        parse_scene(with_materials(R"({"ka": [0, 0, 0], "kd": [0, 0, 0], "ks": [0, 0, 0], "shininess": -3})"), "a/b.json");
        FAIL("no error");
    } catch (const FileValidationError& e) {
        CHECK(e.file() == "a/b.json");
        CHECK(e.path() == "materials[0].shininess");
        CHECK(e.message() == "must be >= 0, got -3");
        const ValidationError& base = e; // catchable as the library's ValidationError
        CHECK_THAT(base.what(), Equals("a/b.json: materials[0].shininess: must be >= 0, got -3"));
    }
}

TEST_CASE("a duplicate key is an error, not a silent overwrite", "[scene_io][unit]") {
    CHECK_THAT(error_of(with_lights(R"({"type": "point", "position": [0, 3, 0], "color": [1, 1, 1], "color": [2, 2, 2]})")),
               Equals("scene.json: lights[0].color: duplicate key (each key may appear once in an object)"));
    CHECK_THAT(error_of(R"({"eye": [0, 0, 3], "eye": [0, 0, 4], "lights": [], "materials": [{}]})"),
               Equals("scene.json: eye: duplicate key (each key may appear once in an object)"));
    // The same key in different objects is fine.
    CHECK(parse_scene(with_lights(R"({"type": "ambient", "color": [1, 1, 1]}, {"type": "ambient", "color": [1, 1, 1]})"))
              .lights.size() == 2);
}

TEST_CASE("JSON syntax errors give the line and column, NaN is one", "[scene_io][unit]") {
    // Line 3 is `  "ambient": [0, NaN, 0],`: the N is its 18th character.
    const std::string nan_text = "{\n  \"eye\": [0, 0, 3],\n  \"ambient\": [0, NaN, 0],\n  \"lights\": [], \"materials\": []\n}";
    CHECK_THAT(error_of(nan_text),
               Equals("scene.json:3:18: invalid JSON: syntax error while parsing value - invalid literal 'NaN' "
                      "(JSON has no NaN or Infinity)"));
    CHECK_THAT(error_of("{\"eye\": [0, 0, Infinity]}"),
               StartsWith("scene.json:1:16: invalid JSON: ") && Contains("'Infinity' (JSON has no NaN or Infinity)"));
    CHECK_THAT(error_of("{\"eye\": [0, 0, 3],\n \"lights\": [],\n}"), StartsWith("scene.json:3:1: invalid JSON: "));
    CHECK_THAT(error_of("{\"eye\": [0, 0, 3]"), StartsWith("scene.json:1:18: invalid JSON: ") && Contains("end of input"));
    CHECK_THAT(error_of(""), StartsWith("scene.json:1:1: invalid JSON: "));
    // Columns count characters, not UTF-8 bytes: "é" is one column.
    CHECK_THAT(error_of("{\"\xC3\xA9\": ?}"), StartsWith("scene.json:1:7: invalid JSON: "));
    // A number beyond double range.
    CHECK_THAT(error_of("{\n \"eye\": [0, 0, 1e400]}"), StartsWith("scene.json:2:16: invalid JSON: number overflow"));
}

TEST_CASE("load_scene reads a file and names it in messages", "[scene_io][unit]") {
    test::TempDir dir;
    const std::string good = dir.file("good.json");
    test::write_file(good, kSceneMdExample);
    CHECK(load_scene(good).lights.size() == 5);

    const std::string bad = dir.file("bad.json");
    test::write_file(bad, with_materials(R"({"ka": [0, 0, 0], "kd": [0, 0, 0], "ks": [0, 0, 0], "shininess": -1})"));
    CHECK_THROWS_WITH(load_scene(bad), Equals(bad + ": materials[0].shininess: must be >= 0, got -1"));

    CHECK_THROWS_AS(load_scene(dir.file("missing.json")), IoError);
    CHECK_THROWS_WITH(load_scene(dir.file("missing.json")), Equals(dir.file("missing.json") + ": no such file"));
    CHECK_THROWS_WITH(load_scene(dir.path().string()), Contains("is a directory"));
}

TEST_CASE("scene_to_json round-trips", "[scene_io][unit]") {
    Scene s;
    s.eye = {0.1, 1.0 / 3.0, -1e-300};
    s.specular = SpecularModel::BlinnPhong;
    s.ambient = {0.01, 0.02, 0.03};
    s.background = {0.2, 0.3, 0.4};
    s.lights.push_back(Light::ambient({0.1, 0.2, 0.3}));
    s.lights.push_back(Light::directional({1, -2, 3}, {0.5, 0.5, 0.5}));
    Light p = Light::point({1, 2, 3}, {4, 5, 6}, Attenuation{1, 0.5, 0.25});
    p.radius = 0.125;
    p.range = 7.5;
    s.lights.push_back(p);
    s.lights.push_back(Light::spot({0, 3, 0}, {0, -1, 0}, {8, 8, 8}, 30, 25, 2));
    s.lights.push_back(Light::spot({0, 3, 0}, {0, -1, 0}, {8, 8, 8}, 45, 45));
    s.lights.push_back(Light::area({0, 2, 0}, {1, 0, 0}, {0, 0, 1}, {10, 10, 10}, 7));
    s.materials = {Material::plastic({0.8, 0.1, 0.1}, 1e6), Material::metal({0.9, 0.6, 0.2}, 0)};
    s.fog.mode = FogMode::Exp;
    s.fog.density = 0.1;
    s.fog.color = {0.5, 0.5, 0.5};

    const std::string text = scene_to_json(s);
    const Scene back = parse_scene(text, "round-trip.json");
    CHECK(scenes_equal(s, back));
    CHECK(scene_to_json(back) == text);

    // A changed field is noticed (scenes_equal can fail).
    Scene changed = back;
    changed.lights[3].inner_angle = 26;
    CHECK_FALSE(scenes_equal(s, changed));

    // The docs/formats.md example survives the trip too, linear fog included.
    const Scene example = parse_scene(kSceneMdExample);
    CHECK(scenes_equal(example, parse_scene(scene_to_json(example, -1))));
}

// --- The render part ---------------------------------------------------------------

TEST_CASE("render scenes: camera, size, shapes, transforms, OBJ files", "[scene_io][unit]") {
    test::TempDir dir;
    test::write_file(dir.file("tri.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    const std::string path = dir.file("render.json");
    test::write_file(path, R"({
      "width": 64, "height": 32,
      "camera": {"position": [0, 1, 5], "target": [0, 0, 0], "fov": 40},
      "lights": [{"type": "directional", "direction": [0, -1, -1], "color": [1, 1, 1]}],
      "materials": [)" + kMaterial + ", " + kMaterial + R"(],
      "meshes": [
        {"shape": "sphere", "radius": 0.5, "segments": 8, "rings": 4},
        {"shape": "cube", "size": 1, "material": 1, "transform": {"translate": [10, 0, 0], "scale": 2}},
        {"shape": "plane", "size_x": 4, "size_z": 4, "transform": {"rotate": [90, 0, 0]}},
        {"shape": "icosphere", "subdivisions": 1},
        {"shape": "torus", "major_radius": 1, "minor_radius": 0.2, "segments": 8, "sides": 6},
        {"shape": "cylinder", "capped": false, "segments": 6},
        {"obj": "tri.obj", "material": 1, "transform": {"axis": [0, 0, 1], "angle": 90}}
      ]
    })");
    const RenderScene rs = load_render_scene(path);
    CHECK(rs.width == 64);
    CHECK(rs.height == 32);
    CHECK(rs.camera.position == dvec3(0, 1, 5));
    CHECK(rs.camera.fov_y == 40.0);
    CHECK(rs.scene.eye == rs.camera.position); // shading uses the camera's eye
    REQUIRE(rs.meshes.size() == 7);
    CHECK(rs.meshes[0].triangle_count() == 2u * 8u * 3u);
    CHECK(rs.meshes[1].material == 1u);
    // The cube (edge 1, scaled by 2) is centred at x = 10.
    float lo = 1e9f, hi = -1e9f;
    for (const auto& p : rs.meshes[1].positions) lo = std::min(lo, p.x), hi = std::max(hi, p.x);
    CHECK(lo == Approx(9.0));
    CHECK(hi == Approx(11.0));
    // The plane rotated 90 degrees about x faces +z (or -z): its normals have no y.
    CHECK(std::fabs(rs.meshes[2].normals[0].y) < 1e-6f);
    CHECK(rs.meshes[6].triangle_count() == 1u);
    CHECK(rs.meshes[6].material == 1u);
    // Rotated 90 degrees about z, the OBJ's (1, 0, 0) lands on (0, 1, 0).
    bool found = false;
    for (const auto& p : rs.meshes[6].positions) found = found || (std::fabs(p.x) < 1e-6f && std::fabs(p.y - 1) < 1e-6f);
    CHECK(found);

    // Lighting-only loading accepts the same file without building anything.
    CHECK(load_scene(path).lights.size() == 1);
}

TEST_CASE("render scene errors name the path and the value", "[scene_io][unit]") {
    auto render_error = [](const std::string& extra) -> std::string {
        try {
            parse_render_scene(with_lights("", extra), "r.json");
        } catch (const Error& e) {
            return e.what();
        }
        return "(no error)";
    };
    CHECK_THAT(render_error(R"("meshes": [{"shape": "teapot"}])"),
               StartsWith("r.json: meshes[0].shape: must be one of \"sphere\", \"uvsphere\", \"icosphere\""));
    CHECK_THAT(render_error(R"("meshes": [{"shape": "sphere", "material": 1}])"),
               Equals("r.json: meshes[0].material: index 1 out of range, the scene has 1 materials"));
    CHECK_THAT(render_error(R"("meshes": [{"shape": "sphere", "segments": 2}])"),
               Equals("r.json: meshes[0].segments: must be in [3, 4096], got 2"));
    CHECK_THAT(render_error(R"("meshes": [{"shape": "sphere", "size": 2}])"),
               StartsWith("r.json: meshes[0].size: unknown key (allowed here: material, transform, shape, radius, segments, rings)"));
    CHECK_THAT(render_error(R"("meshes": [{"shape": "cube", "transform": {"scale": [1, 0, 1]}}])"),
               Equals("r.json: meshes[0].transform.scale: must be non-zero on every axis, got [1, 0, 1]"));
    CHECK_THAT(render_error(R"("meshes": [{"shape": "cube", "transform": {"rotate": 90}}])"),
               Equals("r.json: meshes[0].transform.rotate: must be an array of 3 numbers [x, y, z], got 90"));
    CHECK_THAT(render_error(R"("meshes": [{"obj": "nope.obj"}])"),
               StartsWith("r.json: meshes[0].obj: ") && Contains("nope.obj"));
    CHECK_THAT(render_error(R"("meshes": [{"radius": 1}])"),
               StartsWith("r.json: meshes[0]: missing \"shape\""));
    CHECK_THAT(render_error(R"("camera": {"fov": 0})"), Equals("r.json: camera.fov: must be in (0, 180) degrees, got 0"));
    CHECK_THAT(render_error(R"("camera": {"position": [0, 0, 0], "target": [0, 0, 0]})"),
               StartsWith("r.json: camera.target: must differ from camera.position"));
    CHECK_THAT(render_error(R"("camera": {"up": [0, 0, -1]})"), StartsWith("r.json: camera.up: must not be parallel"));
    CHECK_THAT(render_error(R"("camera": {"projection": "fisheye"})"),
               Equals("r.json: camera.projection: must be one of \"perspective\", \"orthographic\", got \"fisheye\""));
    CHECK_THAT(render_error(R"("camera": {"position": [0, 0, 5]})"),
               Equals("r.json: eye: must equal camera.position [0, 0, 5] (shading and projection share one eye), got [0, 0, 3]"));
    CHECK_THAT(render_error(R"("width": 0)"), Equals("r.json: width: must be in [1, 16384] pixels, got 0"));
    CHECK_THAT(render_error(R"("height": 1.5)"), Equals("r.json: height: must be an integer, got 1.5"));
    // The form of meshes is checked even when only the lighting is loaded.
    CHECK_THAT(error_of(with_lights("", R"("meshes": [{"shape": "cube", "sise": 1}])")),
               StartsWith("scene.json: meshes[0].sise: unknown key; did you mean \"size\"?"));
    // Without "eye", the camera's position is the eye.
    const RenderScene rs = parse_render_scene(R"({"camera": {"position": [1, 2, 3]}, "lights": [], "materials": [)" +
                                              kMaterial + "]}", "r.json");
    CHECK(rs.scene.eye == dvec3(1, 2, 3));
}
