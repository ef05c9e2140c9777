// OpenCL after fork(): the child of a process that has used OpenCL inherits the
// runtime's state but not its threads (PoCL's worker pool, the ICD's locks), so its
// first OpenCL call waits forever. The guard turns that hang into a DeviceError.
#include <atomic>
#include <mutex>

#include <pthread.h>

#include "bindings.hpp"

#include <clshade/error.hpp>

namespace clshade::py_binding {

namespace {

std::atomic<bool> g_used{false};   ///< this process (or its parent) created an Engine
std::atomic<bool> g_forked{false}; ///< this process is a child forked after that
std::once_flag g_registered;

void on_fork_child() {
    if (g_used.load()) g_forked.store(true);
}

} // namespace

void opencl_guard() {
    if (g_forked.load())
        throw DeviceError("OpenCL cannot be used in a process forked after clshade created an Engine (its "
                          "runtime's threads are not in the child, which would wait forever): start workers with "
                          "multiprocessing's 'spawn' or 'forkserver' method, and end the child with os._exit");
    std::call_once(g_registered, [] { pthread_atfork(nullptr, nullptr, on_fork_child); });
    g_used.store(true);
}

} // namespace clshade::py_binding
