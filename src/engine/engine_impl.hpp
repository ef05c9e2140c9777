// Internal: the engine's state behind the facade (engine.cpp, engine_meshes.cpp): one
// dispatcher, one lock per engine, the last statistics and the split-output storage.
#pragma once
#include <chrono>
#include <mutex>
#include <string>
#include <vector>

#include <clshade/engine.hpp>
#include <clshade/error.hpp>

#include "engine/dispatch.hpp"
#include "engine/frame.hpp"

namespace clshade {

namespace detail {
using Clock = std::chrono::steady_clock;
inline double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}
} // namespace detail

struct Engine::Impl {
    std::mutex mutex; ///< one call at a time: kernels, buffers and the queue are shared
    detail::Dispatcher dispatcher;
    ShadeStats last;
    /// Split outputs land here (one buffer: one kernel argument), then are copied
    /// into the caller's layers.
    AlignedVector<float> aov_storage;
    bool aov_grouped = false; ///< the last dispatch stored its layers grouped (dispatch.hpp)
    void prepare_layers(const Scene& scene, const ShadeOptions& o, int width, int height);
    void fill_layers(const Scene& scene, const ShadeOptions& o, const Image& out, std::vector<Layer>& aovs);
    /// The one body of every Engine::shade of an image: `frame` gives the size, windows
    /// and alpha; make_inputs() makes its inputs (under the lock); invalid_error() is
    /// the error for the invalid pixels the kernel counted.
    template <class MakeInputs, class InvalidError>
    ShadeStats shade_frame(const detail::Frame& frame, const Scene& scene, Image& out, std::vector<Layer>& aovs,
                           const ShadeOptions& o, MakeInputs&& make_inputs, InvalidError&& invalid_error);

    static detail::Dispatcher open(const EngineOptions& o); ///< the device, or DeviceError
    explicit Impl(const EngineOptions& o) : dispatcher(open(o)) {}

    /// Runs `f` under the lock, translating OpenCL errors; records the statistics.
    template <class F>
    ShadeStats locked(const char* what, Precision precision, F&& f) {
        const auto t0 = detail::Clock::now();
        std::lock_guard<std::mutex> lock(mutex);
        ShadeStats st;
        st.precision = precision;
        try {
            f(st);
        } catch (const cl::Error& e) {
            throw DeviceError(std::string(what) + " on '" + dispatcher.info().name + "': " + detail::describe(e));
        }
        st.total_ms = detail::ms_since(t0);
        last = st; // a copy into the same capacity each frame: no allocation
        return st;
    }
};

} // namespace clshade
