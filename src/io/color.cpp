// OpenColorIO view transforms for display outputs (color.hpp).
#include "io/color.hpp"

#include <clshade/error.hpp>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <mutex>
#include <string>
#include <tuple>
#include <vector>

#include <sys/stat.h>

#include <OpenColorIO/OpenColorIO.h>

namespace clshade::detail {

namespace OCIO = OCIO_NAMESPACE;

namespace {

std::string listed(const std::vector<std::string>& v, std::size_t most = 16) {
    std::string s;
    for (std::size_t i = 0; i < v.size() && i < most; ++i) s += (i ? ", " : "") + v[i];
    if (v.size() > most) s += ", ... (" + std::to_string(v.size()) + " in all)";
    return s.empty() ? "none" : s;
}

std::string one_line_text(std::string s) {
    for (char& c : s)
        if (c == '\n' || c == '\r') c = ' ';
    return s;
}

class OcioTransform final : public DisplayTransform {
public:
    OcioTransform(OCIO::ConstCPUProcessorRcPtr cpu, std::string description)
        : cpu_(std::move(cpu)), description_(std::move(description)) {}
    void apply(float* rgb, std::size_t pixels) const override {
        // One row of at most 2^20 pixels at a time: OCIO's image descriptions take a long width.
        constexpr std::size_t kRow = std::size_t(1) << 20;
        for (std::size_t at = 0; at < pixels; at += kRow) {
            const std::size_t n = std::min(kRow, pixels - at);
            OCIO::PackedImageDesc img(rgb + 3 * at, long(n), 1, 3);
            cpu_->apply(img);
        }
    }
    const std::string& description() const override { return description_; }

private:
    OCIO::ConstCPUProcessorRcPtr cpu_;
    std::string description_;
};

/// Where the config comes from, for messages: "--ocio-config X" or "$OCIO=X".
struct ConfigSource {
    std::string path, shown;
};

std::string file_stamp(const std::string& path) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) return "";
    return std::to_string(st.st_size) + ":" + std::to_string(st.st_mtim.tv_sec) + "." +
           std::to_string(st.st_mtim.tv_nsec);
}

std::mutex cache_mutex;

OCIO::ConstConfigRcPtr load_config(const ConfigSource& src, const std::string& out) {
    static std::map<std::pair<std::string, std::string>, OCIO::ConstConfigRcPtr> configs;
    const auto key = std::make_pair(src.path, file_stamp(src.path));
    if (auto it = configs.find(key); it != configs.end()) return it->second;
    struct stat st {};
    if (::stat(src.path.c_str(), &st) != 0 || !S_ISREG(st.st_mode))
        throw ValidationError("ocio_config", out + ": " + src.shown + ": no such OpenColorIO config file");
    try {
        OCIO::ConstConfigRcPtr c = OCIO::Config::CreateFromFile(src.path.c_str());
        c->validate();
        configs.emplace(key, c);
        return c;
    } catch (const OCIO::Exception& e) {
        throw ValidationError("ocio_config", out + ": " + src.shown + ": not a readable OpenColorIO config: " +
                                                 one_line_text(e.what()));
    }
}

std::vector<std::string> displays_of(const OCIO::ConstConfigRcPtr& c) {
    std::vector<std::string> v;
    for (int i = 0; i < c->getNumDisplays(); ++i) v.push_back(c->getDisplay(i));
    return v;
}
std::vector<std::string> views_of(const OCIO::ConstConfigRcPtr& c, const std::string& display) {
    std::vector<std::string> v;
    for (int i = 0; i < c->getNumViews(display.c_str()); ++i) v.push_back(c->getView(display.c_str(), i));
    return v;
}
std::vector<std::string> looks_of(const OCIO::ConstConfigRcPtr& c) {
    std::vector<std::string> v;
    for (int i = 0; i < c->getNumLooks(); ++i) v.push_back(c->getLookNameByIndex(i));
    return v;
}
std::vector<std::string> spaces_of(const OCIO::ConstConfigRcPtr& c) {
    std::vector<std::string> v;
    for (int i = 0; i < c->getNumColorSpaces(); ++i) v.push_back(c->getColorSpaceNameByIndex(i));
    return v;
}

bool contains(const std::vector<std::string>& v, const std::string& s) {
    for (const std::string& x : v)
        if (x == s) return true;
    return false;
}

/// The looks of an OCIO look string ("a, +b, -c"), without their direction signs.
std::vector<std::string> look_names(const std::string& text) {
    std::vector<std::string> v;
    std::size_t at = 0;
    while (at <= text.size()) {
        std::size_t end = text.find_first_of(",:", at);
        if (end == std::string::npos) end = text.size();
        std::string n = text.substr(at, end - at);
        const std::size_t b = n.find_first_not_of(" \t"), e = n.find_last_not_of(" \t");
        n = b == std::string::npos ? "" : n.substr(b, e - b + 1);
        if (!n.empty() && (n[0] == '+' || n[0] == '-')) n = n.substr(1);
        v.push_back(n);
        at = end + 1;
    }
    return v;
}

/// display, view, look and input_space checked against the config, defaults filled in.
struct Resolved {
    std::string display, view, look, space;
};

Resolved resolve(const OCIO::ConstConfigRcPtr& c, const OutputOptions& o, const ConfigSource& src,
                 const std::string& out) {
    Resolved r{o.display, o.view, o.look, o.input_space};
    const std::string in = " in the OpenColorIO config " + src.path;
    const std::vector<std::string> displays = displays_of(c);
    if (r.display.empty()) r.display = c->getDefaultDisplay();
    if (!contains(displays, r.display))
        throw ValidationError("display", out + ": --display: unknown display '" + r.display + "'" + in +
                                             " (its displays: " + listed(displays) + ")");
    const std::vector<std::string> views = views_of(c, r.display);
    if (r.view.empty()) r.view = c->getDefaultView(r.display.c_str());
    if (!contains(views, r.view))
        throw ValidationError("view", out + ": --view: unknown view '" + r.view + "' of display '" + r.display +
                                          "'" + in + " (its views: " + listed(views) + ")");
    if (!r.look.empty())
        for (const std::string& name : look_names(r.look))
            if (name.empty() || !c->getLook(name.c_str()))
                throw ValidationError("look", out + ": --look: unknown look '" + name + "'" + in +
                                                  " (its looks: " + listed(looks_of(c)) + ")");
    if (r.space.empty()) {
        if (!c->hasRole(OCIO::ROLE_SCENE_LINEAR))
            throw ValidationError("input_space", out + ": the OpenColorIO config " + src.path +
                                                     " has no scene_linear role: name the colour space of the "
                                                     "shaded image with --input-space (its colour spaces: " +
                                                     listed(spaces_of(c)) + ")");
        r.space = OCIO::ROLE_SCENE_LINEAR;
    }
    if (!c->getColorSpace(r.space.c_str()))
        throw ValidationError("input_space", out + ": --input-space: unknown colour space '" + r.space + "'" + in +
                                                 " (its colour spaces: " + listed(spaces_of(c)) + ")");
    return r;
}

} // namespace

std::shared_ptr<const DisplayTransform> display_transform(const OutputOptions& o, const std::string& out) {
    ConfigSource src;
    if (!o.ocio_config.empty()) {
        src = {o.ocio_config, "--ocio-config " + o.ocio_config};
    } else if (const char* env = std::getenv("OCIO"); env && *env) {
        src = {env, "$OCIO=" + std::string(env)};
    } else {
        for (const auto& [value, field, flag] :
             {std::make_tuple(&o.display, "display", "--display"), std::make_tuple(&o.view, "view", "--view"),
              std::make_tuple(&o.look, "look", "--look"), std::make_tuple(&o.input_space, "input_space", "--input-space")})
            if (!value->empty())
                throw ValidationError(field, out + ": " + flag + " " + *value +
                                                 " needs an OpenColorIO config (--ocio-config FILE or $OCIO)");
        return nullptr;
    }
    std::lock_guard<std::mutex> lock(cache_mutex);
    const OCIO::ConstConfigRcPtr config = load_config(src, out);
    const Resolved r = resolve(config, o, src, out);
    static std::map<std::tuple<const OCIO::Config*, std::string, std::string, std::string, std::string>,
                    std::shared_ptr<const DisplayTransform>>
        transforms;
    const auto key = std::make_tuple(config.get(), r.display, r.view, r.look, r.space);
    if (auto it = transforms.find(key); it != transforms.end()) return it->second;
    try {
        OCIO::DisplayViewTransformRcPtr dv = OCIO::DisplayViewTransform::Create();
        dv->setSrc(r.space.c_str());
        dv->setDisplay(r.display.c_str());
        dv->setView(r.view.c_str());
        OCIO::ConstProcessorRcPtr proc;
        if (r.look.empty()) {
            proc = config->getProcessor(dv);
        } else { // the looks given in place of the view's own (as OCIO's viewing pipeline does)
            OCIO::LegacyViewingPipelineRcPtr vp = OCIO::LegacyViewingPipeline::Create();
            vp->setDisplayViewTransform(dv);
            vp->setLooksOverrideEnabled(true);
            vp->setLooksOverride(r.look.c_str());
            proc = vp->getProcessor(config);
        }
        const std::string space = config->getColorSpace(r.space.c_str())->getName(); // a role: its space
        const std::string description = "OpenColorIO: display \"" + r.display + "\", view \"" + r.view +
                                        "\", look \"" + r.look + "\", from \"" + space + "\" (config " +
                                        src.path + ")";
        auto t = std::make_shared<OcioTransform>(proc->getDefaultCPUProcessor(), description);
        transforms.emplace(key, t);
        return t;
    } catch (const OCIO::Exception& e) {
        throw ValidationError("view", out + ": the OpenColorIO view '" + r.view + "' of display '" + r.display +
                                          "' cannot be built from '" + r.space + "': " + one_line_text(e.what()));
    }
}

} // namespace clshade::detail
