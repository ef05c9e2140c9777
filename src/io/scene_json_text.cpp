// Scene files: the JSON text. Parsing (duplicate keys, nesting depth, line and column
// in every syntax error) and reading a regular file whole, within a size limit.
#include <clshade/error.hpp>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "io/scene_io_detail.hpp"

namespace clshade::detail {

using json = nlohmann::json;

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

} // namespace clshade::detail
