// clshade command-line tool: what the subcommands share.
#pragma once
#include <stdexcept>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include <clshade/engine.hpp>
#include <clshade/error.hpp>

namespace clshade::cli {

/// Exit codes (documented in --help).
enum ExitCode : int {
    kExitOk = 0,
    kExitFrameFailed = 1, ///< some frames (or the render) failed; the others were written
    kExitUsage = 2,       ///< bad arguments or an invalid scene: nothing was shaded
    kExitDevice = 3,      ///< no usable OpenCL device, or a kernel failed to build
    kExitInterrupted = 130,
};

/// Flags every shading subcommand takes.
struct CommonOptions {
    std::string device;                   ///< --device: substring of "platform / device"
    std::string precision = "precise";    ///< --precision
    std::string kernel = "specialised";   ///< --kernel specialised|generic
    bool no_cull = false;                 ///< --no-cull
    std::string shadows = "exact";        ///< --shadows exact|fast
    int shadow_stride = 16;                ///< --shadow-stride (fast)
    bool quiet = false;                   ///< --quiet: errors only
    bool json = false;                    ///< --json: machine-readable summary on stdout

    /// The engine options these flags select (throws ValidationError for a bad mode).
    ShadeOptions shade_options() const;
    EngineOptions engine_options() const;
};

/// A usage error found after parsing (a bad combination, a bad --shard).
struct UsageError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// parse(text), its ValidationError's field named as the flag ("kernel" -> "--kernel",
/// "aov[1]" -> "--aov", "aov_lights[0]" -> "--aov-lights").
ValidationError as_flag_error(const ValidationError& e);
template <class Parse, class... Args>
auto as_flag(Parse&& parse, Args&&... args) {
    try {
        return parse(std::forward<Args>(args)...);
    } catch (const ValidationError& e) {
        throw as_flag_error(e);
    }
}

/// Runs `write`; its IoError (a full disk, a directory in the way) becomes a failure of
/// the command's output (exit 1), not the usage error (exit 2) that an unreadable input
/// is.
template <class Write>
void as_output_failure(Write&& write) {
    try {
        write();
    } catch (const IoError& e) {
        throw std::runtime_error(e.what());
    }
}

/// Prints "clshade: error: <message>" (one line; newlines in the message folded).
void print_error(const std::string& message);
void print_warning(const std::string& message);

/// The version of the --json output's layout: raised when a key is renamed or removed
/// or its meaning changes (adding keys keeps it).
inline constexpr int kJsonSchema = 1;
/// Prints a --json document on stdout: {"schema": kJsonSchema, "clshade_version":
/// "X.Y.Z", then `j`'s keys}.
void print_json(const nlohmann::ordered_json& j);
/// `code`, or where a --json document could not be written (stdout closed, a full
/// disk) an error line and exit 1 in place of 0: a script asking for the summary must
/// not take its absence for success.
int with_json_written(int code);

/// A JSON string literal (quotes and escapes included).
std::string json_string(const std::string& s);

/// Set by SIGINT/SIGTERM: the batch stops after the frame in flight, and the handler
/// says so on stderr ("interrupted; finishing frame N (Ctrl-C again to stop now)").
/// A second signal kills the process the default way.
bool interrupted();
void install_interrupt_handler(bool json = false);
/// The frame (its index in the input list) the handler names; -1: none in flight.
void set_frame_in_flight(long index);

} // namespace clshade::cli
