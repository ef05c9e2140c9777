// Private to the I/O sources: the OpenColorIO display transform of a display output
// (OutputOptions::ocio_config, display, view, look, input_space; docs/color.md).
#pragma once
#include <cstddef>
#include <memory>
#include <string>

#include <clshade/output.hpp>

namespace clshade::detail {

/// A display view transform resolved from a config: scene-linear RGB to display values.
class DisplayTransform {
public:
    virtual ~DisplayTransform() = default;
    /// Applies the transform in place to `pixels` interleaved RGB float triples.
    virtual void apply(float* rgb, std::size_t pixels) const = 0;
    /// What it is, for the file's metadata: "OpenColorIO: display "sRGB", view "Filmic",
    /// look "", from "Linear" (config /path/config.ocio)".
    virtual const std::string& description() const = 0;
};

/// The transform `o` asks for an output at `path`, or nullptr where no config is given
/// (no ocio_config, no $OCIO): the fixed sRGB curve. Checked whole here, before
/// anything is shaded: ValidationError naming the field and value for an unreadable
/// config, an unknown display, view, look or colour space, or display/view/look/
/// input_space without a config. Configs and transforms are read once per process
/// (per file's size and modification time) and shared.
std::shared_ptr<const DisplayTransform> display_transform(const OutputOptions& o, const std::string& path);

} // namespace clshade::detail
