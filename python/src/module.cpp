// _clshade: the native part of the Python package clshade (python/clshade/__init__.py).
#include "bindings.hpp"

#include <clshade/version.hpp>

PYBIND11_MODULE(_clshade, m) {
    using namespace clshade::py_binding;
    m.doc() = "clshade's native extension; import clshade, not this.";
    m.attr("__version__") = clshade::version();
    bind_errors(m);
    bind_scene(m);
    bind_gbuffer(m);
    bind_engine(m);
    bind_io(m);
    bind_reference(m);
    bind_batch(m);
    bind_render(m);
}
