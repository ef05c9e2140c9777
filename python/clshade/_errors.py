"""clshade's exceptions: one base class, as in C++ (include/clshade/error.hpp)."""


class Error(Exception):
    """Base of every exception clshade raises."""


class ValidationError(Error, ValueError):
    """A scene, G-buffer, array or option is out of its documented range.

    ``path`` names the field or channel (``lights[2].inner_angle``, ``N.X``, ``P``; empty
    for a whole-file problem such as a JSON syntax error), ``file`` the file or source
    the value came from (None when it came from an argument), ``message`` the text
    without those prefixes.
    """

    path = ""
    file = None
    message = ""


class IoError(Error, OSError):
    """A file could not be read, decoded or written."""


class DeviceError(Error, RuntimeError):
    """The OpenCL runtime failed: no platform, no device, an API call failed."""


class BuildError(DeviceError):
    """A kernel program failed to build: ``log`` and ``options`` say how."""

    log = ""
    options = ""


for _cls in (Error, ValidationError, IoError, DeviceError, BuildError):
    _cls.__module__ = "clshade"  # shown as clshade.ValidationError in tracebacks
