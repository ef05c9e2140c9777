#include "outputs.hpp"

#include <cctype>

#include <clshade/io.hpp>
#include <filesystem>
#include <algorithm>
#include <map>
#include <set>
#include <string>
#include <system_error>

#include "common.hpp"

namespace clshade::cli {

namespace fs = std::filesystem;

namespace {

struct Conversion {
    std::size_t begin = std::string::npos, end = 0; ///< [begin, end) in the pattern
    bool zero_pad = false;
    int width = 0;
};

/// Finds the single integer conversion; throws for anything else after a '%'.
Conversion find_conversion(const std::string& p) {
    Conversion conv;
    for (std::size_t i = 0; i < p.size(); ++i) {
        if (p[i] != '%') continue;
        if (i + 1 < p.size() && p[i + 1] == '%') {
            ++i;
            continue;
        }
        std::size_t j = i + 1;
        bool zero = j < p.size() && p[j] == '0';
        if (zero) ++j;
        int width = 0;
        while (j < p.size() && std::isdigit(static_cast<unsigned char>(p[j])) && width < 100)
            width = width * 10 + (p[j++] - '0');
        if (j >= p.size() || p[j] != 'd' || width > 32)
            throw UsageError("-o " + p + ": unsupported '%' in an output pattern (use %d or %04d, and %% for a literal %)");
        if (conv.begin != std::string::npos)
            throw UsageError("-o " + p + ": an output pattern takes one %d, got more");
        conv = Conversion{i, j + 1, zero, width};
        i = j;
    }
    return conv;
}

/// The run of '#' in the pattern ([begin, end)); none: begin = npos. Throws for two runs.
std::pair<std::size_t, std::size_t> find_hashes(const std::string& p) {
    const std::size_t b = p.find('#');
    if (b == std::string::npos) return {b, b};
    const std::size_t e = p.find_first_not_of('#', b);
    const std::size_t end = e == std::string::npos ? p.size() : e;
    if (p.find('#', end) != std::string::npos)
        throw UsageError("-o " + p + ": an output pattern takes one run of # (the frame number), got more");
    if (end - b > 32) throw UsageError("-o " + p + ": more than 32 # in an output pattern");
    return {b, end};
}

std::string unescape_percent(const std::string& s) {
    std::string out;
    for (std::size_t i = 0; i < s.size(); ++i) {
        out += s[i];
        if (s[i] == '%' && i + 1 < s.size() && s[i + 1] == '%') ++i;
    }
    return out;
}

std::string lower_extension(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    return ext;
}

void check_extension(const std::string& shown, const std::string& path) {
    const std::string ext = lower_extension(path);
    if (ext != ".exr" && ext != ".png")
        throw UsageError("-o " + shown + ": unsupported output format \"" + ext +
                         "\" (use .exr for linear float RGB or .png for sRGB 8-bit)");
}


/// A path's identity for "same file" checks (it need not exist yet): device and inode
/// (clshade::file_identity), so that a bind mount, a hard link, `..` or a symlink naming
/// an input is the input.
std::string identity(const std::string& path) { return file_identity(path); }

} // namespace

bool is_output_pattern(const std::string& pattern) {
    return find_conversion(pattern).begin != std::string::npos || find_hashes(pattern).first != std::string::npos;
}

bool has_frame_number(const std::string& pattern) { return find_hashes(pattern).first != std::string::npos; }

std::string frame_number(const std::string& input) {
    const std::string name = fs::path(input).stem().string();
    const std::size_t last = name.find_last_of("0123456789");
    if (last == std::string::npos) return "";
    std::size_t first = last;
    while (first > 0 && std::isdigit(static_cast<unsigned char>(name[first - 1]))) --first;
    std::string digits = name.substr(first, last + 1 - first);
    const std::size_t nz = digits.find_first_not_of('0');
    return nz == std::string::npos ? "0" : digits.substr(nz);
}

std::string format_output_pattern(const std::string& pattern, std::size_t index, const std::string& frame) {
    const Conversion c = find_conversion(pattern);
    const auto [hb, he] = find_hashes(pattern);
    // Text pieces between the conversions, each unescaped; the numbers put in between.
    struct Piece {
        std::size_t begin, end;
        std::string number;
    };
    std::vector<Piece> subs;
    if (c.begin != std::string::npos) {
        std::string number = std::to_string(index);
        if (int(number.size()) < c.width)
            number.insert(0, std::size_t(c.width) - number.size(), c.zero_pad ? '0' : ' ');
        subs.push_back({c.begin, c.end, number});
    }
    if (hb != std::string::npos) {
        std::string number = frame;
        if (number.size() < he - hb) number.insert(0, he - hb - number.size(), '0');
        subs.push_back({hb, he, number});
    }
    std::sort(subs.begin(), subs.end(), [](const Piece& a, const Piece& b) { return a.begin < b.begin; });
    std::string out;
    std::size_t at = 0;
    for (const Piece& p : subs) {
        out += unescape_percent(pattern.substr(at, p.begin - at)) + p.number;
        at = p.end;
    }
    return out + unescape_percent(pattern.substr(at));
}

void make_output_directories(const std::vector<Frame>& frames, const std::string& shown) {
    std::set<std::string> done;
    for (const Frame& f : frames) {
        const fs::path parent = fs::path(f.output).parent_path();
        if (parent.empty() || !done.insert(parent.string()).second) continue;
        std::error_code ec;
        if (fs::is_directory(parent, ec)) continue;
        if (fs::exists(parent, ec))
            throw UsageError("-o " + shown + ": cannot create output directory " + parent.string() + ": it is a file");
        fs::create_directories(parent, ec);
        if (ec || !fs::is_directory(parent))
            throw UsageError("-o " + shown + ": cannot create output directory " + parent.string() + ": " +
                             (ec ? ec.message() : std::string("a file is in the way")));
    }
}

std::vector<Frame> plan_outputs(const std::vector<std::string>& inputs, const std::string& output,
                                const std::string& format, const std::string& scene) {
    if (inputs.empty()) throw UsageError("no input G-buffers given");
    if (output.empty()) throw UsageError("-o: an output is required");
    if (!format.empty() && format != "png" && format != "exr")
        throw UsageError("--format: must be \"png\" or \"exr\", got \"" + format + "\"");

    std::error_code ec;
    const bool pattern = is_output_pattern(output);
    const bool directory = !pattern && (fs::is_directory(output, ec) || output.back() == '/');
    std::vector<Frame> frames;
    for (std::size_t i = 0; i < inputs.size(); ++i) frames.push_back(Frame{i, inputs[i], ""});

    if (pattern) {
        const bool numbered = has_frame_number(output);
        for (Frame& f : frames) {
            const std::string number = numbered ? frame_number(f.input) : "";
            if (numbered && number.empty())
                throw UsageError("-o " + output + ": " + f.input +
                                 " has no frame number (digits) in its file name for the pattern's #");
            f.output = format_output_pattern(output, f.index, number);
        }
        check_extension(output, frames[0].output);
        if (!format.empty() && lower_extension(frames[0].output) != "." + format)
            throw UsageError("--format " + format + " contradicts the output pattern " + output);
    } else if (directory) {
        const std::string ext = "." + (format.empty() ? std::string("png") : format);
        for (Frame& f : frames) f.output = (fs::path(output) / (fs::path(f.input).stem().string() + ext)).string();
    } else {
        if (inputs.size() > 1)
            throw UsageError("-o " + output + ": " + std::to_string(inputs.size()) +
                             " inputs need an output directory or a pattern such as out/%04d.png");
        check_extension(output, output);
        if (!format.empty() && lower_extension(output) != "." + format)
            throw UsageError("--format " + format + " contradicts the output file " + output);
        frames[0].output = output;
    }

    // No two frames may write one file, and no frame may overwrite an input.
    std::map<std::string, std::size_t> inputs_by_id, outputs_by_id;
    for (const Frame& f : frames) inputs_by_id.emplace(identity(f.input), f.index);
    for (const Frame& f : frames) {
        const std::string id = identity(f.output);
        auto [it, fresh] = outputs_by_id.emplace(id, f.index);
        if (!fresh)
            throw UsageError("inputs " + inputs[it->second] + " and " + f.input + " would both write " + f.output +
                             (!pattern ? "; use a pattern such as out/%04d.png"
                              : has_frame_number(output) ? " (the same frame number " + frame_number(f.input) + ")"
                                                         : ""));
        if (inputs_by_id.count(id)) throw UsageError(f.input + ": its output " + f.output + " would overwrite an input");
        if (!scene.empty() && identity(scene) == id)
            throw UsageError(f.input + ": its output " + f.output + " would overwrite the scene file " + scene);
    }
    return frames;
}

void refuse_overwrite(const std::vector<Frame>& frames, const std::vector<std::string>& files, const std::string& what) {
    std::map<std::string, const Frame*> output_of;
    for (const Frame& f : frames) output_of.emplace(identity(f.output), &f);
    for (const std::string& file : files)
        if (auto it = output_of.find(identity(file)); it != output_of.end())
            throw UsageError(it->second->input + ": its output " + it->second->output + " would overwrite the " + what +
                             " " + file);
}

Shard parse_shard(const std::string& text) {
    const std::size_t slash = text.find('/');
    auto digits = [](const std::string& s) {
        return !s.empty() && s.size() < 10 &&
               s.find_first_not_of("0123456789") == std::string::npos;
    };
    if (slash == std::string::npos || !digits(text.substr(0, slash)) || !digits(text.substr(slash + 1)))
        throw UsageError("--shard: must be I/N (0-based shard I of N), got \"" + text + "\"");
    Shard s{std::stoul(text.substr(0, slash)), std::stoul(text.substr(slash + 1))};
    if (s.count < 1 || s.index >= s.count)
        throw UsageError("--shard: must be I/N with 0 <= I < N, got " + text);
    return s;
}

std::vector<Frame> select_shard(const std::vector<Frame>& frames, const Shard& shard) {
    std::vector<Frame> out;
    for (std::size_t i = shard.index; i < frames.size(); i += shard.count) out.push_back(frames[i]);
    return out;
}

} // namespace clshade::cli
