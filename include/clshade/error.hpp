// clshade/error.hpp - one exception hierarchy for the whole library.
#pragma once
#include <stdexcept>
#include <string>

namespace clshade {

/// Base of every exception clshade throws.
class Error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// A scene, material, G-buffer or option is out of its documented range.
/// `path()` names the offending field (`lights[2].inner_angle`).
class ValidationError : public Error {
public:
    ValidationError(std::string path, const std::string& message)
        : Error(path.empty() ? message : path + ": " + message), path_(std::move(path)) {}
    const std::string& path() const noexcept { return path_; }
private:
    std::string path_;
};

/// A file could not be read, decoded or written.
class IoError : public Error {
public:
    using Error::Error;
};

/// The OpenCL runtime failed: no platform, no device, an API call failed.
class DeviceError : public Error {
public:
    using Error::Error;
};

/// A kernel program failed to build; carries the build log and the options used.
class BuildError : public DeviceError {
public:
    BuildError(const std::string& message, std::string log, std::string options)
        : DeviceError(message + "\nbuild options: " + options + "\nbuild log:\n" + log),
          log_(std::move(log)), options_(std::move(options)) {}
    const std::string& log() const noexcept { return log_; }
    const std::string& options() const noexcept { return options_; }
private:
    std::string log_, options_;
};

} // namespace clshade
