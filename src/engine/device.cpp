#include "engine/device.hpp"

#include <cctype>
#include <cstdlib>

#include <clshade/error.hpp>

namespace clshade::detail {
namespace {

const char* kNoPlatform =
    "no OpenCL platform found: install an OpenCL driver, e.g. PoCL's CPU device "
    "(Debian: apt-get install pocl-opencl-icd)";

std::string lower(std::string s) {
    for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

} // namespace

std::string env(const char* name) {
    const char* v = std::getenv(name);
    return v ? std::string(v) : std::string();
}

DeviceInfo info_of(const cl::Platform& p, const cl::Device& d) {
    DeviceInfo i;
    i.platform = p.getInfo<CL_PLATFORM_NAME>();
    i.name = d.getInfo<CL_DEVICE_NAME>();
    i.version = d.getInfo<CL_DEVICE_VERSION>();
    i.compute_units = int(d.getInfo<CL_DEVICE_MAX_COMPUTE_UNITS>());
    i.is_cpu = (d.getInfo<CL_DEVICE_TYPE>() & CL_DEVICE_TYPE_CPU) != 0;
    return i;
}

std::vector<std::pair<cl::Platform, cl::Device>> all_devices() {
    std::vector<cl::Platform> platforms;
    try {
        cl::Platform::get(&platforms);
    } catch (const cl::Error&) {
        throw DeviceError(kNoPlatform);
    }
    if (platforms.empty()) throw DeviceError(kNoPlatform);
    std::vector<std::pair<cl::Platform, cl::Device>> out;
    for (const cl::Platform& p : platforms) {
        std::vector<cl::Device> devs;
        try {
            p.getDevices(CL_DEVICE_TYPE_ALL, &devs);
        } catch (const cl::Error&) {
            continue; // a platform without devices
        }
        for (const cl::Device& d : devs) out.emplace_back(p, d);
    }
    if (out.empty()) throw DeviceError("OpenCL platforms found, but no device on any of them");
    return out;
}

SelectedDevice select_device(const std::string& wanted_arg) {
    const auto devices = all_devices();
    std::string wanted = wanted_arg.empty() ? env("CLSHADE_DEVICE") : wanted_arg;
    if (!wanted.empty()) {
        std::string names;
        for (const auto& [p, d] : devices) {
            DeviceInfo i = info_of(p, d);
            const std::string full = i.platform + " / " + i.name;
            if (lower(full).find(lower(wanted)) != std::string::npos) return {p, d, i};
            names += "\n  " + full;
        }
        throw DeviceError("no OpenCL device matches '" + wanted + "'; devices seen:" + names);
    }
    for (const auto& [p, d] : devices) {
        DeviceInfo i = info_of(p, d);
        if (lower(i.platform).find("portable computing language") != std::string::npos && i.is_cpu)
            return {p, d, i};
    }
    return {devices.front().first, devices.front().second, info_of(devices.front().first, devices.front().second)};
}

} // namespace clshade::detail
