// C++ exceptions as the Python classes of clshade/_errors.py: ValidationError is a
// ValueError carrying the field path (and the file, for files); IoError an OSError;
// DeviceError and BuildError RuntimeErrors (BuildError with the log and options).
// Anything else keeps pybind11's mapping (std::bad_alloc: MemoryError, ...).
#include "bindings.hpp"

#include <clshade/error.hpp>
#include <clshade/io.hpp>

namespace clshade::py_binding {

namespace {

/// Sets the Python error to clshade._errors.<cls>(what) with `attrs` set on it.
void set_error(const char* cls, const char* what, const py::dict& attrs) {
    try {
        py::object type = py::module_::import("clshade._errors").attr(cls);
        py::object exc = type(what);
        for (auto item : attrs) py::setattr(exc, item.first, item.second);
        PyErr_SetObject(type.ptr(), exc.ptr());
    } catch (py::error_already_set& e) {
        e.restore(); // the import failed: that error is the one the caller sees
    }
}

} // namespace

void bind_errors(py::module_&) {
    py::register_exception_translator([](std::exception_ptr p) {
        if (!p) return;
        try {
            std::rethrow_exception(p);
        } catch (const FileValidationError& e) {
            set_error("ValidationError", e.what(),
                      py::dict(py::arg("path") = e.path(), py::arg("file") = e.file(),
                               py::arg("message") = e.message()));
        } catch (const ValidationError& e) {
            const std::string w = e.what();
            set_error("ValidationError", e.what(),
                      py::dict(py::arg("path") = e.path(), py::arg("file") = py::none(),
                               py::arg("message") = e.path().empty() ? w : w.substr(e.path().size() + 2)));
        } catch (const IoError& e) {
            set_error("IoError", e.what(), py::dict());
        } catch (const BuildError& e) {
            set_error("BuildError", e.what(), py::dict(py::arg("log") = e.log(), py::arg("options") = e.options()));
        } catch (const DeviceError& e) {
            set_error("DeviceError", e.what(), py::dict());
        } catch (const Error& e) {
            set_error("Error", e.what(), py::dict());
        }
    });
}

} // namespace clshade::py_binding
