"""A scene dict as the JSON text that clshade's scene parser validates (docs/formats.md).

The dict takes the keys of a scene file; numpy scalars and arrays are accepted as
numbers and lists. NaN and Inf cannot be written as JSON: they are reported here with
the same ValidationError and field path the parser gives for other bad values.
"""
import json
import math

from ._errors import ValidationError


def _plain(obj):
    if hasattr(obj, "tolist"):  # numpy arrays and scalars
        return obj.tolist()
    raise TypeError(f"a scene value must be a number, string, bool, list or dict, not {type(obj).__name__}")


def _check_finite(obj, path):
    if isinstance(obj, float):
        if not math.isfinite(obj):
            err = ValidationError(f"<dict>: {path}: must be finite, got {obj}")
            err.path, err.file, err.message = path, "<dict>", f"must be finite, got {obj}"
            raise err
    elif isinstance(obj, dict):
        for k, v in obj.items():
            _check_finite(v, f"{path}.{k}" if path else str(k))
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            _check_finite(v, f"{path}[{i}]")


def dict_to_json(scene):
    if not isinstance(scene, dict):
        raise TypeError(f"a scene dict expected, got {type(scene).__name__}")
    plain = json.loads(json.dumps(scene, default=_plain))  # numpy values as Python ones
    _check_finite(plain, "")
    return json.dumps(plain, allow_nan=False)
