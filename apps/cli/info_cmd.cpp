// `clshade info`: the OpenCL platforms and devices, and the one clshade would use.
#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

#include <clshade/engine.hpp>
#include <clshade/error.hpp>

#include "commands.hpp"

namespace clshade::cli {

int run_info(const InfoArgs& a) {
    const std::vector<DeviceInfo> devices = Engine::list_devices();
    std::string chosen, error;
    try {
        Engine engine(a.common.engine_options());
        chosen = engine.device().platform + " / " + engine.device().name;
    } catch (const DeviceError& e) {
        error = e.what();
    }
    if (a.common.json) {
        nlohmann::ordered_json j;
        j["command"] = "info";
        auto& list = j["devices"] = nlohmann::ordered_json::array();
        for (const DeviceInfo& d : devices)
            list.push_back({{"platform", d.platform}, {"name", d.name}, {"version", d.version},
                            {"compute_units", d.compute_units}, {"cpu", d.is_cpu},
                            {"selected", d.platform + " / " + d.name == chosen}});
        j["selected"] = chosen.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(chosen);
        j["error"] = error.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(error);
        print_json(j);
    } else {
        std::printf("OpenCL devices (%zu):\n", devices.size());
        for (std::size_t i = 0; i < devices.size(); ++i) {
            const DeviceInfo& d = devices[i];
            const std::string full = d.platform + " / " + d.name;
            std::printf("  [%zu] %s\n      %s, %d compute units, %s%s\n", i, full.c_str(), d.version.c_str(),
                        d.compute_units, d.is_cpu ? "CPU" : "GPU/accelerator",
                        full == chosen ? "  <- selected" : "");
        }
        if (!chosen.empty())
            std::printf("clshade would use: %s\n  (choose with --device NAME or CLSHADE_DEVICE: a substring of "
                        "\"platform / device\")\n",
                        chosen.c_str());
    }
    std::fflush(stdout);
    if (!error.empty()) {
        print_error(error);
        return kExitDevice;
    }
    return kExitOk;
}

} // namespace clshade::cli
