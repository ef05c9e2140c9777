// `clshade figures -o DIR`: the lecture's figures (figures.hpp), one PNG each.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <clshade/engine.hpp>
#include <clshade/error.hpp>
#include <clshade/figures.hpp>
#include <clshade/io.hpp>

#include "commands.hpp"

namespace clshade::cli {

int run_figures(const FiguresArgs& a) {
    const auto t0 = std::chrono::steady_clock::now();
    FigureOptions options;
    options.shade = a.common.shade_options();
    options.quick = a.quick;
    options.labels = !a.no_labels;
    if (a.width) options.width = a.width;
    if (a.height) options.height = a.height;
    figure_panel_size(options); // validates the size before any work
    if (a.output.empty()) throw UsageError("-o: an output directory is required");
    std::vector<const FigureInfo*> selected;
    for (const std::string& name : a.only) selected.push_back(&figure_info(name)); // ValidationError: exit 2

    Engine engine(a.common.engine_options());
    std::vector<std::string> written;
    if (selected.empty()) {
        as_output_failure([&] { written = write_figures(engine, a.output, options); });
    } else {
        namespace fs = std::filesystem;
        std::error_code ec;
        fs::create_directories(a.output, ec);
        if (ec) throw IoError(a.output + ": cannot create directory: " + ec.message());
        for (const FigureInfo* info : selected) {
            const std::string path = (fs::path(a.output) / info->file).string();
            const Image image = render_figure(engine, *info, options);
            as_output_failure([&] { write_image(path, image); });
            written.push_back(path);
        }
    }
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!a.common.quiet) {
        for (const std::string& p : written) std::fprintf(stderr, "clshade: wrote %s\n", p.c_str());
        std::fprintf(stderr, "clshade: %zu file(s) in %.1f s on %s\n", written.size(), ms / 1e3,
                     engine.device().name.c_str());
    }
    if (a.common.json) {
        nlohmann::ordered_json j{{"command", "figures"}, {"output", a.output}, {"files", written},
                                 {"device", engine.device().platform + " / " + engine.device().name},
                                 {"total_ms", ms}};
        print_json(j);
        std::fflush(stdout);
    }
    return kExitOk;
}

} // namespace clshade::cli
