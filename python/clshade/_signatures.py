"""Signatures that inspect.signature (and IDEs) read, for the native functions.

pybind11 writes each function's parameters, with their defaults, on the first line of
its docstring but gives CPython nothing inspect can read. signed() wraps a native
function in a Python one whose ``__signature__`` is that line's (types left to the .pyi
stubs); the wrapper passes its arguments on unchanged, so the native function still
checks them (an unknown keyword is its TypeError).
"""
import functools
import inspect
import re
from typing import Any, Callable, Dict, Iterable, List, Optional

_LINE = re.compile(r"^\s*(\w+)\((.*)\)\s*->.*$")


def _split_params(text: str) -> List[str]:
    """The parameters of a pybind11 signature line, split at top-level commas."""
    depth, cur, out = 0, "", []  # type: int, str, List[str]
    quote: Optional[str] = None
    for ch in text:
        if quote:
            cur += ch
            if ch == quote:
                quote = None
            continue
        if ch in "'\"":
            quote = ch
        elif ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
        elif ch == "," and depth == 0:
            out.append(cur.strip())
            cur = ""
            continue
        cur += ch
    if cur.strip():
        out.append(cur.strip())
    return out


def signature_of(native: Callable[..., Any]) -> inspect.Signature:
    """The inspect.Signature of a pybind11 function, from its docstring's first line."""
    first = (native.__doc__ or "").strip().splitlines()[0]
    m = _LINE.match(first)
    if not m:
        raise ValueError("no pybind11 signature line in %r" % first)
    params = []
    kind: inspect._ParameterKind = inspect.Parameter.POSITIONAL_OR_KEYWORD
    for p in _split_params(m.group(2)):
        if p == "*":
            kind = inspect.Parameter.KEYWORD_ONLY
            continue
        name, _, rest = p.partition(":")
        default: Any = inspect.Parameter.empty
        if "=" in rest:
            text = rest.split("=", 1)[1].strip()
            try:
                default = eval(text, {"__builtins__": {}}, {})  # literals only: None, True, 0.0, 'x'
            except Exception:
                default = text
        params.append(inspect.Parameter(name.strip(), kind, default=default))
    return inspect.Signature(params)


def signed(native: Callable[..., Any]) -> Callable[..., Any]:
    """``native`` behind a Python function with its real signature."""

    @functools.wraps(native)
    def call(*args: Any, **kwargs: Any) -> Any:
        return native(*args, **kwargs)

    call.__signature__ = signature_of(native)  # type: ignore[attr-defined]
    return call


def sign_methods(cls: type, names: Iterable[str]) -> None:
    for n in names:
        setattr(cls, n, signed(cls.__dict__[n]))


def require_init(cls: type) -> None:
    """Every public method and property of ``cls`` raises TypeError on an instance whose
    ``__init__`` never ran (``cls.__new__(cls)`` alone: no C++ object behind it), instead
    of reading garbage; ``cls._constructed(self)`` tells."""

    def guard(f: Callable[..., Any], what: str) -> Callable[..., Any]:
        @functools.wraps(f)
        def checked(self: Any, *args: Any, **kwargs: Any) -> Any:
            if not cls._constructed(self):  # type: ignore[attr-defined]
                raise TypeError("%s.%s: this %s's __init__ was never called" % (cls.__name__, what, cls.__name__))
            return f(self, *args, **kwargs)
        return checked

    for name, attr in list(vars(cls).items()):
        if name.startswith("_") or isinstance(attr, (staticmethod, classmethod)):
            continue
        if isinstance(attr, property):
            setattr(cls, name, property(guard(attr.fget, name), doc=attr.__doc__))  # type: ignore[arg-type]
        elif callable(attr):
            setattr(cls, name, guard(attr, name))


def sign_functions(namespace: Dict[str, Any], names: Iterable[str]) -> None:
    for n in names:
        namespace[n] = signed(namespace[n])
