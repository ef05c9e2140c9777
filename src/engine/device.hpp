// Internal: OpenCL platform and device discovery and choice.
#pragma once
#include <string>
#include <utility>
#include <vector>

#include <clshade/engine.hpp>

#include "engine/opencl.hpp"

namespace clshade::detail {

struct SelectedDevice {
    cl::Platform platform;
    cl::Device device;
    DeviceInfo info;
};

/// The value of environment variable `name`, empty when unset.
std::string env(const char* name);

DeviceInfo info_of(const cl::Platform& p, const cl::Device& d);
/// Every (platform, device) pair; throws DeviceError when there is none.
std::vector<std::pair<cl::Platform, cl::Device>> all_devices();
/// The first device whose "platform / device" name contains `wanted` (case-insensitive;
/// empty: CLSHADE_DEVICE), else PoCL's CPU device, else the first device.
SelectedDevice select_device(const std::string& wanted);

} // namespace clshade::detail
