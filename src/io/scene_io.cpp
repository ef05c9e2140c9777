// Scene files: docs/formats.md's JSON to clshade::Scene / RenderScene and back.
//
// Parsing is in two passes: the form (keys, types, required fields; every message
// names the JSON path and the value) while building the Scene, then clshade::validate
// for the value ranges, its messages prefixed with the file name.
#include <clshade/error.hpp>
#include <clshade/io.hpp>
#include <clshade/scene_io.hpp>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "io/scene_io_detail.hpp"

namespace clshade {

namespace fs = std::filesystem;
using json = nlohmann::json;

FileValidationError::FileValidationError(std::string file, std::string path, std::string message)
    : ValidationError(path, message), file_(std::move(file)), message_(std::move(message)) {
    full_ = file_;
    if (!path.empty()) full_ += (full_.empty() ? "" : ": ") + path;
    full_ += (full_.empty() ? "" : ": ") + message_;
}

namespace detail {

namespace {

/// A JSON value as it would appear in the file, shortened for a message.
std::string show(const json& j) {
    std::string s = j.dump();
    if (s.size() > 60) s = s.substr(0, 57) + "...";
    return s;
}

const char* kind_of(const json& j) {
    switch (j.type()) {
    case json::value_t::null: return "null";
    case json::value_t::object: return "an object";
    case json::value_t::array: return "an array";
    case json::value_t::string: return "a string";
    case json::value_t::boolean: return "a boolean";
    case json::value_t::binary: return "binary data";
    case json::value_t::discarded: return "nothing";
    default: return "a number";
    }
}

/// "null", or the kind and the value: `got null`, `got a string "x"` (not "null null").
std::string got(const json& j) { return j.is_null() ? std::string("null") : std::string(kind_of(j)) + " " + show(j); }

std::size_t edit_distance(const std::string& a, const std::string& b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diag = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            std::size_t up = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1,
                               diag + (std::tolower(a[i - 1]) == std::tolower(b[j - 1]) ? 0u : 1u)});
            diag = up;
        }
    }
    return row[b.size()];
}

std::string join(const std::vector<std::string>& names) {
    std::string s;
    for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
    return s;
}

} // namespace

[[noreturn]] void Context::fail(const std::string& path, const std::string& message) const {
    throw FileValidationError(file, path, message);
}

std::string Context::sub(const std::string& path, const std::string& key) {
    const std::string k = shorten(key);
    return path.empty() ? k : path + "." + k;
}

std::string shorten(const std::string& text, std::size_t max_chars) {
    if (text.size() <= max_chars) return text;
    std::size_t cut = max_chars > 24 ? max_chars - 24 : max_chars;
    while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut; // whole UTF-8 characters
    return text.substr(0, cut) + "...(" + std::to_string(text.size()) + " bytes)";
}

std::string Context::index(const std::string& path, std::size_t i) {
    return path + "[" + std::to_string(i) + "]";
}

// --- Typed access to one JSON object ---------------------------------------------

Object::Object(const Context& ctx, const json& j, std::string path,
               std::vector<std::string> allowed)
    : ctx_(ctx), j_(j), path_(std::move(path)), allowed_(std::move(allowed)) {
    if (!j_.is_object())
        ctx_.fail(path_, std::string("must be an object {...}, got ") + got(j_));
    for (const auto& item : j_.items()) {
        const std::string& key = item.key();
        if (std::find(allowed_.begin(), allowed_.end(), key) != allowed_.end()) continue;
        std::string message = "unknown key";
        std::size_t best = 3;
        std::string suggestion;
        for (const std::string& a : allowed_) {
            if (key.size() > a.size() + best) continue; // too far apart (and a huge key costs nothing)
            std::size_t d = edit_distance(key, a);
            if (d < best) best = d, suggestion = a;
        }
        if (!suggestion.empty()) message += "; did you mean \"" + suggestion + "\"?";
        message += " (allowed here: " + join(allowed_) + ")";
        ctx_.fail(Context::sub(path_, key), message);
    }
}

const json* Object::find(const std::string& key) const {
    auto it = j_.find(key);
    return it == j_.end() ? nullptr : &*it;
}

const json& Object::required(const std::string& key) const {
    const json* v = find(key);
    if (!v) ctx_.fail(path_.empty() ? key : path_, path_.empty() ? "missing required key"
                                                         : "missing required key \"" + key + "\"");
    return *v;
}

double Object::number_of(const json& v, const std::string& path) const {
    if (!v.is_number())
        ctx_.fail(path, std::string("must be a number, got ") + got(v));
    return v.get<double>();
}

double Object::number(const std::string& key) const { return number_of(required(key), sub(key)); }

double Object::number(const std::string& key, double fallback) const {
    const json* v = find(key);
    return v ? number_of(*v, sub(key)) : fallback;
}

std::optional<double> Object::optional_number(const std::string& key) const {
    const json* v = find(key);
    if (!v) return std::nullopt;
    return number_of(*v, sub(key));
}

long long Object::integer_of(const json& v, const std::string& path) const {
    double x = number_of(v, path);
    if (!std::isfinite(x) || x != std::floor(x))
        ctx_.fail(path, "must be an integer, got " + show(v));
    if (std::fabs(x) > 2147483647.0) ctx_.fail(path, "integer out of range, got " + show(v));
    return static_cast<long long>(x);
}

long long Object::integer(const std::string& key) const { return integer_of(required(key), sub(key)); }

long long Object::integer(const std::string& key, long long fallback) const {
    const json* v = find(key);
    return v ? integer_of(*v, sub(key)) : fallback;
}

bool Object::boolean(const std::string& key, bool fallback) const {
    const json* v = find(key);
    if (!v) return fallback;
    if (!v->is_boolean())
        ctx_.fail(sub(key), std::string("must be true or false, got ") + got(*v));
    return v->get<bool>();
}

dvec3 Object::vec3_of(const json& v, const std::string& path) const {
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() ||
        !v[2].is_number())
        ctx_.fail(path, "must be an array of 3 numbers [x, y, z], got " + show(v));
    return dvec3(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
}

dvec3 Object::vec3(const std::string& key) const { return vec3_of(required(key), sub(key)); }

dvec3 Object::vec3(const std::string& key, const dvec3& fallback) const {
    const json* v = find(key);
    return v ? vec3_of(*v, sub(key)) : fallback;
}

std::string Object::string(const std::string& key) const {
    const json& v = required(key);
    if (!v.is_string())
        ctx_.fail(sub(key), std::string("must be a string, got ") + got(v));
    return v.get<std::string>();
}

std::string quoted_list(const std::vector<std::string>& names) {
    std::string list;
    for (const std::string& n : names) list += (list.empty() ? "\"" : ", \"") + n + "\"";
    return list;
}

std::string checked_choice(const Context& ctx, const json& v, const std::string& path,
                           const std::vector<std::string>& names) {
    if (!v.is_string() ||
        std::find(names.begin(), names.end(), v.get<std::string>()) == names.end())
        ctx.fail(path, "must be one of " + quoted_list(names) + ", got " + show(v));
    return v.get<std::string>();
}

std::string Object::choice(const std::string& key, const std::vector<std::string>& names) const {
    return checked_choice(ctx_, required(key), sub(key), names);
}

std::string Object::choice(const std::string& key, const std::vector<std::string>& names,
                           const std::string& fallback) const {
    return has(key) ? choice(key, names) : fallback;
}

const json& Object::array(const std::string& key) const {
    const json& v = required(key);
    if (!v.is_array())
        ctx_.fail(sub(key), std::string("must be an array [...], got ") + got(v));
    return v;
}

// --- JSON text --------------------------------------------------------------------

namespace {

/// Line and column (1-based; the column counts characters, not UTF-8 bytes) of the
/// 0-based byte offset `at`.
std::pair<std::size_t, std::size_t> line_column(const std::string& text, std::size_t at) {
    at = std::min(at, text.size());
    std::size_t line = 1, column = 1;
    for (std::size_t i = 0; i < at; ++i) {
        unsigned char c = static_cast<unsigned char>(text[i]);
        if (c == '\n') ++line, column = 1;
        else if ((c & 0xC0) != 0x80) ++column; // not a UTF-8 continuation byte
    }
    return {line, column};
}

/// The literal-like token starting at `at` (for "invalid literal 'NaN'").
std::string token_at(const std::string& text, std::size_t at) {
    std::size_t end = at;
    while (end < text.size() && end - at < 24 &&
           (std::isalnum(static_cast<unsigned char>(text[end])) || text[end] == '.' ||
            text[end] == '+' || text[end] == '-' || text[end] == '_'))
        ++end;
    return text.substr(at, end - at);
}

/// nlohmann's description without its "[json.exception...] parse error at ...: " prefix
/// and "; last read: ..." suffix (we print our own position and token).
std::string describe(const std::string& what) {
    std::string s = what;
    std::size_t p = s.find("parse error");
    if (p != std::string::npos) {
        std::size_t colon = s.find(": ", p);
        if (colon != std::string::npos) s = s.substr(colon + 2);
    } else if ((p = s.find("] ")) != std::string::npos) {
        s = s.substr(p + 2);
    }
    std::size_t last = s.find("; last read");
    if (last != std::string::npos) s = s.substr(0, last);
    return s;
}

/// Builds the DOM through nlohmann's SAX interface and rejects a key given twice in
/// one object (nlohmann would keep the last silently). Not a parse callback: the
/// callback parser scans the enclosing container at every object's end (quadratic in
/// a list of a million lights); here each event costs O(log keys).
class SceneSax {
public:
    explicit SceneSax(const Context& ctx) : ctx_(ctx) {}
    json result;

    bool null() { return value(nullptr); }
    bool boolean(bool v) { return value(v); }
    bool number_integer(json::number_integer_t v) { return value(v); }
    bool number_unsigned(json::number_unsigned_t v) { return value(v); }
    bool number_float(json::number_float_t v, const json::string_t&) { return value(v); }
    bool string(json::string_t& v) { return value(std::move(v)); }
    bool binary(json::binary_t& v) { return value(json::binary(std::move(v))); }
    bool start_object(std::size_t) { return open(json::value_t::object, false); }
    bool start_array(std::size_t) { return open(json::value_t::array, true); }
    bool key(json::string_t& k) {
        Frame& f = frames_.back();
        f.key = k;
        if (stack_.back()->contains(k)) ctx_.fail(path(), "duplicate key (each key may appear once in an object)");
        slot_ = &(*stack_.back())[k];
        return true;
    }
    bool end_object() { return close(); }
    bool end_array() { return close(); }
    [[noreturn]] bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception& ex) {
        if (ex.id / 100 == 1) throw static_cast<const json::parse_error&>(ex);
        if (ex.id / 100 == 4) throw static_cast<const json::out_of_range&>(ex);
        throw std::runtime_error(ex.what());
    }

private:
    /// No scene needs more than a handful of levels; a document nested thousands deep
    /// would overflow the stack when printed in a message (found by fuzzing).
    static constexpr std::size_t kMaxDepth = 64;

    struct Frame {
        bool is_array;
        std::size_t count; ///< elements begun so far (arrays)
        std::string key;   ///< the current key (objects)
    };

    /// Where the next value goes: the root, the end of an array, an object's slot.
    json* place(json&& v) {
        if (stack_.empty()) {
            result = std::move(v);
            return &result;
        }
        if (frames_.back().is_array) {
            ++frames_.back().count;
            stack_.back()->push_back(std::move(v));
            return &stack_.back()->back();
        }
        *slot_ = std::move(v);
        return slot_;
    }
    template <class V>
    bool value(V&& v) {
        place(json(std::forward<V>(v)));
        return true;
    }
    bool open(json::value_t type, bool is_array) {
        json* j = place(json(type));
        if (frames_.size() >= kMaxDepth)
            ctx_.fail(path(), "nested more than " + std::to_string(kMaxDepth) + " levels deep");
        stack_.push_back(j);
        frames_.push_back(Frame{is_array, 0, {}});
        return true;
    }
    bool close() {
        stack_.pop_back();
        frames_.pop_back();
        return true;
    }
    std::string path() const {
        std::string p;
        for (const Frame& f : frames_)
            p = f.is_array ? Context::index(p, f.count - 1) : Context::sub(p, f.key);
        return p;
    }

    const Context& ctx_;
    std::vector<json*> stack_;
    std::vector<Frame> frames_;
    json* slot_ = nullptr;
};

} // namespace

json parse_json(const std::string& text, const Context& ctx) {
    // nlohmann's lexer takes a NUL byte for the end of the input: whatever follows
    // would be ignored. JSON text has no raw NUL, so any is an error.
    if (const std::size_t nul = text.find('\0'); nul != std::string::npos) {
        auto [line, column] = line_column(text, nul);
        throw FileValidationError(ctx.file + ":" + std::to_string(line) + ":" + std::to_string(column), "",
                                  "invalid JSON: a NUL byte (JSON text cannot contain one)");
    }
    try {
        SceneSax sax(ctx);
        json::sax_parse(text, &sax, json::input_format_t::json, /*strict=*/true);
        return std::move(sax.result);
    } catch (const json::parse_error& e) {
        std::size_t at = e.byte > 0 ? e.byte - 1 : 0;
        auto [line, column] = line_column(text, at);
        std::string message = describe(e.what());
        std::string token = at < text.size() ? token_at(text, at) : "";
        if (!token.empty()) message += " '" + token + "'";
        std::string lower = token;
        for (char& c : lower) c = char(std::tolower(static_cast<unsigned char>(c)));
        if (lower.find("nan") != std::string::npos || lower.find("inf") != std::string::npos)
            message += " (JSON has no NaN or Infinity)";
        throw FileValidationError(ctx.file + ":" + std::to_string(line) + ":" + std::to_string(column),
                                  "", "invalid JSON: " + message);
    } catch (const json::out_of_range& e) {
        // A number beyond double range ("1e400"): nlohmann reports it without a
        // position; find the literal it names.
        std::string message = describe(e.what());
        std::string where = ctx.file;
        std::size_t q1 = message.find('\''), q2 = message.rfind('\'');
        if (q1 != std::string::npos && q2 > q1) {
            std::size_t at = text.find(message.substr(q1 + 1, q2 - q1 - 1));
            if (at != std::string::npos) {
                auto [line, column] = line_column(text, at);
                where += ":" + std::to_string(line) + ":" + std::to_string(column);
            }
        }
        throw FileValidationError(where, "", "invalid JSON: " + message);
    }
}

std::string read_text_file(const std::string& path, std::uint64_t max_bytes) {
    // A regular file only: "/dev/zero" would be read forever and a FIFO would block
    // (O_NONBLOCK: opening a FIFO without a writer returns at once, then fails below).
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        const int e = errno;
        if (e == ENOENT) throw IoError(path + ": no such file");
        throw IoError(path + ": cannot open for reading: " + std::strerror(e));
    }
    struct Closer {
        int fd;
        ~Closer() { ::close(fd); }
    } closer{fd};
    struct stat st {};
    if (::fstat(fd, &st) != 0) throw IoError(path + ": cannot open for reading: " + std::strerror(errno));
    if (S_ISDIR(st.st_mode)) throw IoError(path + ": is a directory, not a file");
    if (!S_ISREG(st.st_mode)) throw IoError(path + ": not a regular file (a device, FIFO or socket)");
    auto too_big = [&](std::uint64_t size, bool at_least) {
        return IoError(path + ": " + (at_least ? "more than " : "") + std::to_string(size) +
                       " bytes, above the scene file size limit of " + std::to_string(max_bytes) + " bytes");
    };
    if (std::uint64_t(st.st_size) > max_bytes) throw too_big(std::uint64_t(st.st_size), false);
    std::string text;
    text.reserve(std::size_t(st.st_size));
    char buf[1 << 16];
    for (;;) {
        const ssize_t k = ::read(fd, buf, sizeof buf);
        if (k < 0 && (errno == EINTR || errno == EAGAIN)) continue;
        if (k < 0) throw IoError(path + ": read error: " + std::strerror(errno));
        if (k == 0) break;
        text.append(buf, std::size_t(k));
        if (text.size() > max_bytes) throw too_big(max_bytes, true); // it grew while read
    }
    return text;
}

// --- The lighting part ------------------------------------------------------------

namespace {

Attenuation parse_attenuation(const Object& o) {
    Attenuation a;
    if (o.has("attenuation")) {
        dvec3 k = o.vec3("attenuation");
        a.kc = k.x, a.kl = k.y, a.kq = k.z;
    }
    return a;
}

void parse_point_like(const Object& o, Light& l) {
    l.shadows = o.boolean("shadows", true);
    l.attenuation = parse_attenuation(o);
    l.radius = o.number("radius", 0.0);
    l.range = o.optional_number("range");
}

/// A light's "name": absent is its index; given, 1 to 64 characters (clshade::validate
/// checks the characters; an empty string would silently mean the index).
std::string light_name_of(const Context& ctx, const Object& o) {
    if (!o.has("name")) return {};
    std::string name = o.string("name");
    if (name.empty())
        ctx.fail(o.sub("name"), "must be 1 to 64 letters, digits, '_' or '-' (leave the key out to name the "
                                "light by its index), got \"\"");
    return name;
}

Light parse_light(const Context& ctx, const json& j, const std::string& path) {
    // The type decides which keys are allowed: read it before checking the keys.
    if (!j.is_object())
        ctx.fail(path, std::string("must be an object {\"type\": ...}, got ") + got(j));
    const std::vector<std::string> types{"ambient", "directional", "point", "spot", "area"};
    auto it = j.find("type");
    if (it == j.end())
        ctx.fail(path, "missing required key \"type\" (" + quoted_list(types) + ")");
    const std::string type = checked_choice(ctx, *it, Context::sub(path, "type"), types);
    Light l;
    if (type == "ambient") {
        Object o(ctx, j, path, {"type", "color"});
        l = Light::ambient(o.vec3("color"));
    } else if (type == "directional") {
        Object o(ctx, j, path, {"type", "color", "direction", "shadows", "name"});
        l = Light::directional(o.vec3("direction"), o.vec3("color"));
        l.shadows = o.boolean("shadows", true);
        l.name = light_name_of(ctx, o);
    } else if (type == "point") {
        Object o(ctx, j, path, {"type", "color", "position", "attenuation", "radius", "range", "shadows", "name"});
        l = Light::point(o.vec3("position"), o.vec3("color"));
        parse_point_like(o, l);
        l.name = light_name_of(ctx, o);
    } else if (type == "spot") {
        Object o(ctx, j, path, {"type", "color", "position", "direction", "outer_angle",
                                "inner_angle", "exponent", "attenuation", "radius", "range", "shadows", "name"});
        double outer = o.number("outer_angle");
        l = Light::spot(o.vec3("position"), o.vec3("direction"), o.vec3("color"), outer,
                        o.number("inner_angle", outer), o.number("exponent", 0.0));
        parse_point_like(o, l);
        l.name = light_name_of(ctx, o);
    } else {
        Object o(ctx, j, path, {"type", "color", "center", "u", "v", "samples", "attenuation",
                                "radius", "range", "shadows", "name"});
        l = Light::area(o.vec3("center"), o.vec3("u"), o.vec3("v"), o.vec3("color"),
                        static_cast<int>(o.integer("samples", 4)));
        parse_point_like(o, l);
        l.name = light_name_of(ctx, o);
    }
    return l;
}

Material parse_material(const Context& ctx, const json& j, const std::string& path) {
    Object o(ctx, j, path, {"preset", "color", "shininess", "ka", "kd", "ks"});
    if (o.has("preset")) {
        std::string preset = o.choice("preset", {"plastic", "metal"});
        for (const char* k : {"ka", "kd", "ks"})
            if (o.has(k))
                ctx.fail(o.sub(k), "not allowed with \"preset\" (a preset material takes "
                                   "\"color\" and \"shininess\"), got " + show(*o.find(k)));
        dvec3 color = o.vec3("color");
        for (int c = 0; c < 3; ++c)
            if (!(color[c] >= 0 && color[c] <= 1))
                ctx.fail(o.sub("color"), "must be in [0, 1] per channel, got " + show(*o.find("color")));
        double s = o.number("shininess");
        return preset == "plastic" ? Material::plastic(color, s) : Material::metal(color, s);
    }
    if (o.has("color"))
        ctx.fail(o.sub("color"), "needs \"preset\" (\"plastic\" or \"metal\"); without one give "
                                 "\"ka\", \"kd\", \"ks\" and \"shininess\"");
    Material m;
    m.ka = o.vec3("ka");
    m.kd = o.vec3("kd");
    m.ks = o.vec3("ks");
    m.shininess = o.number("shininess");
    return m;
}

Fog parse_fog(const Context& ctx, const json& j) {
    Object o(ctx, j, "fog", {"mode", "start", "end", "density", "color"});
    std::string mode = o.choice("mode", {"none", "linear", "exp", "exp2"});
    Fog f;
    if (mode == "none") return f;
    f.color = o.vec3("color");
    if (mode == "linear") {
        f.mode = FogMode::Linear;
        f.start = o.number("start");
        f.end = o.number("end");
        f.density = o.number("density", f.density); // allowed, unused
    } else {
        f.mode = mode == "exp" ? FogMode::Exp : FogMode::Exp2;
        f.density = o.number("density");
        f.start = o.number("start", f.start); // allowed, unused
        f.end = o.number("end", f.end);
    }
    return f;
}

} // namespace

const std::vector<std::string>& top_level_keys() {
    static const std::vector<std::string> keys{"eye", "specular", "ambient", "background",
                                               "lights", "materials", "fog", "meshes", "occluders",
                                               "camera", "width", "height", "shadow_bias"};
    return keys;
}

Scene parse_lighting(const Context& ctx, const Object& top) {
    Scene s;
    // `eye` may come from the camera (render scenes): checked in parse_document.
    if (top.has("eye")) s.eye = top.vec3("eye");
    std::string spec = top.choice("specular", {"phong", "blinn-phong"}, "phong");
    s.specular = spec == "phong" ? SpecularModel::Phong : SpecularModel::BlinnPhong;
    s.ambient = top.vec3("ambient", dvec3(0.0));
    s.background = top.vec3("background", dvec3(0.0));

    const json& lights = top.array("lights");
    s.lights.clear();
    s.lights.reserve(lights.size());
    for (std::size_t i = 0; i < lights.size(); ++i)
        s.lights.push_back(parse_light(ctx, lights[i], Context::index("lights", i)));

    const json& materials = top.array("materials");
    if (materials.empty()) ctx.fail("materials", "at least one material is needed, got []");
    s.materials.clear();
    for (std::size_t i = 0; i < materials.size(); ++i)
        s.materials.push_back(parse_material(ctx, materials[i], Context::index("materials", i)));

    if (top.has("fog")) s.fog = parse_fog(ctx, top.required("fog"));
    parse_shot_keys(ctx, top, s);
    return s;
}

void validate_in_file(const Context& ctx, const Scene& scene) {
    try {
        validate(scene);
    } catch (const FileValidationError&) {
        throw;
    } catch (const ValidationError& e) {
        std::string what = e.what();
        const std::string prefix = e.path() + ": ";
        if (!e.path().empty() && what.compare(0, prefix.size(), prefix) == 0)
            what = what.substr(prefix.size());
        ctx.fail(e.path(), what);
    }
}

} // namespace detail

// --- Public entry points ----------------------------------------------------------

Scene parse_scene(const std::string& text, const std::string& source_name, const std::string& base_dir) {
    detail::Context ctx{source_name, base_dir};
    return detail::parse_document(ctx, text, /*build_meshes=*/false).scene;
}

Scene load_scene(const std::string& path, const SceneReadOptions& options) {
    return detail::parse_scene_file(detail::read_text_file(path, options.max_file_bytes), path, options, nullptr);
}

RenderScene parse_render_scene(const std::string& text, const std::string& source_name,
                               const std::string& base_dir) {
    detail::Context ctx{source_name, base_dir};
    return detail::parse_document(ctx, text, /*build_meshes=*/true);
}

RenderScene load_render_scene(const std::string& path, const SceneReadOptions& options) {
    detail::Context ctx = detail::file_context(path, options);
    return detail::parse_document(ctx, detail::read_text_file(path, options.max_file_bytes), /*build_meshes=*/true);
}

// --- Writing ----------------------------------------------------------------------

namespace {

using ojson = nlohmann::ordered_json;

ojson to_j(const dvec3& v) { return ojson::array({v.x, v.y, v.z}); }

ojson light_to_json(const Light& l) {
    ojson j;
    j["type"] = to_string(l.type);
    if (!l.name.empty()) j["name"] = l.name;
    auto positional = [&] {
        const Attenuation& a = l.attenuation;
        if (!(a == Attenuation{})) j["attenuation"] = ojson::array({a.kc, a.kl, a.kq});
        if (l.radius != 0.0) j["radius"] = l.radius;
        if (l.range) j["range"] = *l.range;
    };
    switch (l.type) {
    case LightType::Ambient: break;
    case LightType::Directional: j["direction"] = to_j(l.direction); break;
    case LightType::Point:
        j["position"] = to_j(l.position);
        positional();
        break;
    case LightType::Spot:
        j["position"] = to_j(l.position);
        j["direction"] = to_j(l.direction);
        j["outer_angle"] = l.outer_angle;
        if (l.inner_angle != l.outer_angle) j["inner_angle"] = l.inner_angle;
        if (l.exponent != 0.0) j["exponent"] = l.exponent;
        positional();
        break;
    case LightType::Area:
        j["center"] = to_j(l.position);
        j["u"] = to_j(l.u);
        j["v"] = to_j(l.v);
        if (l.samples != 4) j["samples"] = l.samples;
        positional();
        break;
    }
    j["color"] = to_j(l.color);
    if (!l.shadows) j["shadows"] = false;
    return j;
}

} // namespace

std::string scene_to_json(const Scene& s, int indent) {
    ojson j;
    j["eye"] = to_j(s.eye);
    j["specular"] = to_string(s.specular);
    if (s.shadow_bias != 0.0) j["shadow_bias"] = s.shadow_bias;
    if (s.ambient != dvec3(0.0)) j["ambient"] = to_j(s.ambient);
    if (s.background != dvec3(0.0)) j["background"] = to_j(s.background);
    j["lights"] = ojson::array();
    for (const Light& l : s.lights) j["lights"].push_back(light_to_json(l));
    j["materials"] = ojson::array();
    for (const Material& m : s.materials) {
        // A preset's ka follows a per-pixel kd (DiffCol): written as the preset, so that
        // it reads back the same (an explicit ka stays as given).
        const bool plastic = m.ks == dvec3(1.0), metal = m.ks == m.kd;
        const bool unit = glm::all(glm::greaterThanEqual(m.kd, dvec3(0.0))) && glm::all(glm::lessThanEqual(m.kd, dvec3(1.0)));
        if (m.ka_follows_kd && m.ka == m.kd && (plastic || metal) && unit)
            j["materials"].push_back(ojson{{"preset", plastic ? "plastic" : "metal"}, {"color", to_j(m.kd)},
                                           {"shininess", m.shininess}});
        else
            j["materials"].push_back(ojson{{"ka", to_j(m.ka)}, {"kd", to_j(m.kd)},
                                           {"ks", to_j(m.ks)}, {"shininess", m.shininess}});
    }
    if (s.fog.mode != FogMode::None) {
        ojson f;
        f["mode"] = to_string(s.fog.mode);
        if (s.fog.mode == FogMode::Linear) {
            f["start"] = s.fog.start;
            f["end"] = s.fog.end;
        } else {
            f["density"] = s.fog.density;
        }
        f["color"] = to_j(s.fog.color);
        j["fog"] = f;
    }
    return j.dump(indent);
}

namespace {

bool same_light(const Light& a, const Light& b) {
    if (a.type != b.type || a.color != b.color || a.shadows != b.shadows || a.name != b.name) return false;
    auto positional = [&] {
        return a.attenuation == b.attenuation && a.radius == b.radius && a.range == b.range;
    };
    switch (a.type) {
    case LightType::Ambient: return true;
    case LightType::Directional: return a.direction == b.direction;
    case LightType::Point: return a.position == b.position && positional();
    case LightType::Spot:
        return a.position == b.position && a.direction == b.direction &&
               a.outer_angle == b.outer_angle && a.inner_angle == b.inner_angle &&
               a.exponent == b.exponent && positional();
    case LightType::Area:
        return a.position == b.position && a.u == b.u && a.v == b.v && a.samples == b.samples &&
               positional();
    }
    return false;
}

bool same_fog(const Fog& a, const Fog& b) {
    if (a.mode != b.mode) return false;
    switch (a.mode) {
    case FogMode::None: return true;
    case FogMode::Linear: return a.start == b.start && a.end == b.end && a.color == b.color;
    default: return a.density == b.density && a.color == b.color;
    }
}

} // namespace

bool scenes_equal(const Scene& a, const Scene& b) {
    if (a.eye != b.eye || a.specular != b.specular || a.ambient != b.ambient ||
        a.background != b.background || !same_fog(a.fog, b.fog) || a.shadow_bias != b.shadow_bias ||
        a.lights.size() != b.lights.size() || a.materials.size() != b.materials.size() ||
        a.occluders.size() != b.occluders.size())
        return false;
    for (std::size_t i = 0; i < a.occluders.size(); ++i)
        if (a.occluders[i].positions != b.occluders[i].positions || a.occluders[i].indices != b.occluders[i].indices)
            return false;
    for (std::size_t i = 0; i < a.lights.size(); ++i)
        if (!same_light(a.lights[i], b.lights[i])) return false;
    for (std::size_t i = 0; i < a.materials.size(); ++i) {
        const Material &x = a.materials[i], &y = b.materials[i];
        if (x.ka != y.ka || x.kd != y.kd || x.ks != y.ks || x.shininess != y.shininess ||
            x.ka_follows_kd != y.ka_follows_kd)
            return false;
    }
    return true;
}

// --- Shots: frame patterns, shared meshes, shadow_bias ------------------------------

namespace {

/// The last run of `#` in `path`: [begin, end); none: begin = npos.
std::pair<std::size_t, std::size_t> hash_run(const std::string& path) {
    const std::size_t last = path.rfind('#');
    if (last == std::string::npos) return {last, last};
    const std::size_t before = path.find_last_not_of('#', last);
    return {before == std::string::npos ? 0 : before + 1, last + 1};
}

} // namespace

bool is_frame_pattern(const std::string& path) { return path.find('#') != std::string::npos; }

std::string frame_path(const std::string& path, const std::string& frame) {
    const auto [b, e] = hash_run(path);
    if (b == std::string::npos) return path;
    const std::size_t width = e - b;
    const std::string number = frame.size() >= width ? frame : std::string(width - frame.size(), '0') + frame;
    return path.substr(0, b) + number + path.substr(e);
}

std::shared_ptr<const Mesh> MeshCache::get(const std::string& key, const std::function<Mesh()>& build) {
    auto it = meshes_.find(key);
    if (it != meshes_.end()) {
        ++reused_;
        return it->second;
    }
    auto mesh = std::make_shared<const Mesh>(build());
    ++built_;
    meshes_.emplace(key, mesh);
    return mesh;
}

namespace detail {

std::string frame_obj_path(const Context& ctx, const std::string& path) {
    if (ctx.frame.empty() || !is_frame_pattern(path)) return path;
    ctx.frame_used = true;
    return frame_path(path, ctx.frame);
}

Mesh cached_mesh(const Context& ctx, const std::string& key, const std::function<Mesh()>& build) {
    if (!ctx.meshes) return build();
    return *ctx.meshes->get(key, build);
}

void parse_shot_keys(const Context& ctx, const Object& top, Scene& scene) {
    if (!top.has("shadow_bias")) return;
    const double b = top.number("shadow_bias");
    // A distance in the scene's units: positive and finite (absent: the default offset).
    if (!(b > 0) || !std::isfinite(b) || b > 1e30)
        ctx.fail("shadow_bias", "must be a positive distance (at most 1e30; leave it out for the default "
                                "1e-4 (1 + max |P|)), got " + show(top.required("shadow_bias")));
    scene.shadow_bias = b;
}

Context file_context(const std::string& path, const SceneReadOptions& options) {
    const std::string base = fs::path(path).parent_path().string();
    Context ctx{path, base.empty() ? "." : base};
    ctx.frame = options.frame;
    ctx.meshes = options.meshes.get();
    return ctx;
}

Scene parse_scene_file(const std::string& text, const std::string& path, const SceneReadOptions& options,
                       bool* frame_used) {
    const Context ctx = file_context(path, options);
    Scene scene = parse_document(ctx, text, /*build_meshes=*/false).scene;
    if (frame_used) *frame_used = ctx.frame_used;
    return scene;
}

} // namespace detail

ShotScenes load_shot_scenes(const std::string& pattern, const std::vector<std::string>& frame_numbers,
                            const SceneReadOptions& options) {
    ShotScenes shot;
    const bool per_frame = is_frame_pattern(pattern);
    for (std::size_t k = 0; k < frame_numbers.size(); ++k) {
        if (per_frame && frame_numbers[k].empty())
            throw ValidationError("scene", pattern + ": frame " + std::to_string(k) +
                                               " has no frame number for the pattern's #");
        shot.files.push_back(per_frame ? frame_path(pattern, frame_numbers[k]) : pattern);
    }
    // Every frame's file before any is parsed: a shot with a hole fails at once.
    for (std::size_t k = 0; per_frame && k < shot.files.size(); ++k) {
        std::error_code ec;
        if (!fs::exists(shot.files[k], ec))
            throw IoError(shot.files[k] + ": no such file (the scene of frame " + frame_numbers[k] + ", " + pattern + ")");
    }
    SceneReadOptions o = options;
    if (!o.meshes) o.meshes = std::make_shared<MeshCache>();
    const std::size_t built0 = o.meshes->built(), reused0 = o.meshes->reused();
    struct File {
        std::string text;
        bool per_frame = false;       ///< its obj paths take the frame number
        std::size_t scene = 0;        ///< without: its one scene
        std::map<std::string, std::size_t> by_frame; ///< with: the scene of each frame number
    };
    std::map<std::string, File> files;
    for (std::size_t k = 0; k < shot.files.size(); ++k) {
        const std::string& path = shot.files[k];
        o.frame = frame_numbers.empty() ? std::string() : frame_numbers[k];
        auto it = files.find(path);
        if (it == files.end()) {
            File f;
            f.text = detail::read_text_file(path, o.max_file_bytes);
            ++shot.files_read;
            shot.scenes.push_back(detail::parse_scene_file(f.text, path, o, &f.per_frame));
            f.scene = shot.scenes.size() - 1;
            if (f.per_frame) f.by_frame[o.frame] = f.scene;
            it = files.emplace(path, std::move(f)).first;
        } else if (it->second.per_frame) {
            File& f = it->second;
            auto at = f.by_frame.find(o.frame);
            if (at == f.by_frame.end()) {
                shot.scenes.push_back(detail::parse_scene_file(f.text, path, o, nullptr));
                at = f.by_frame.emplace(o.frame, shot.scenes.size() - 1).first;
            }
            shot.of_frame.push_back(at->second);
            continue;
        }
        shot.of_frame.push_back(it->second.per_frame ? it->second.by_frame.at(o.frame) : it->second.scene);
    }
    shot.meshes_built = o.meshes->built() - built0;
    shot.meshes_reused = o.meshes->reused() - reused0;
    return shot;
}

} // namespace clshade
