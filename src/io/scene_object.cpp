// Scene files: typed, path-naming access to one JSON object (scene_io_detail.hpp's
// Context and Object) and the messages that name a key's path and value.
#include <clshade/error.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "io/scene_io_detail.hpp"

namespace clshade::detail {

using json = nlohmann::json;

namespace {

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

std::string show(const json& j) {
    std::string s = j.dump();
    if (s.size() > 60) s = s.substr(0, 57) + "...";
    return s;
}

std::string got(const json& j) { return j.is_null() ? std::string("null") : std::string(kind_of(j)) + " " + show(j); }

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

} // namespace clshade::detail
