"""A data-only byte format for FMU states (``fmi2SerializeFMUstate``), never pickle.

A state is nested plain data: ``None``, bools, ints (any size), floats (also NaN/Inf), strings,
lists, tuples, dicts, sets, numpy arrays of numbers, numpy scalars, numpy ``Generator`` objects,
and instances of classes *of the FMU's own bundled code* (blocks' helpers: integrators, fault
channels, profiles), stored as their attributes.

Bytes: the header ``b"FTCFMU-STATE\\n"``, a format version line ``b"1\\n"``, then UTF-8 JSON in
which every non-JSON value is a one-key object:

``{"$tuple": [...]}``, ``{"$set": [...]}``, ``{"$dict": [[key, value], ...]}`` (every dict; keys
any encodable value), ``{"$float": "nan" | "inf" | "-inf"}``,
``{"$ndarray": [dtype, shape, base64 bytes]}`` (numeric and bool dtypes only),
``{"$npscalar": [dtype, base64 bytes]}``,
``{"$generator": [bit generator name, state]}`` (PCG64, PCG64DXSM, MT19937, Philox, SFC64),
``{"$object": [module, qualified name, attributes]}`` with ``module`` relative to the bundle
(e.g. ``ftc_fmu.core.integrators``).

Decoding runs no code of the data: it builds only the types above, and an ``$object`` only for a
class that is already imported from the decoding FMU's own bundle, created with
``object.__new__`` (no ``__init__``, ``__setstate__`` or ``__reduce__``). Anything else, pickle
data included, is refused with :class:`StateFormatError`.
"""

from __future__ import annotations

import base64
import json
import math
import sys
from typing import Any, Dict, List

import numpy as np

MAGIC = b"FTCFMU-STATE\n"
VERSION = 1
_BIT_GENERATORS = ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64")
_MAX_DEPTH = 200


class StateFormatError(ValueError):
    """Bytes that are not an FMU state of this format, or a value that cannot be encoded."""


def _bundle_prefix() -> str:
    """The private package this module was imported under plus a dot ('' when imported as ftc_fmu)."""
    package = __name__.rsplit(".ftc_fmu.", 1)
    return package[0] + "." if len(package) == 2 else ""


def _relative_module(module: str, prefix: str) -> str:
    """``module`` relative to the bundle ('' if it is not bundled code of this FMU)."""
    if prefix:
        return module[len(prefix):] if module.startswith(prefix) else ""
    return module if module.startswith("ftc_fmu.") else ""


def _attributes(obj: Any) -> Dict[str, Any]:
    values = dict(getattr(obj, "__dict__", {}))
    for klass in type(obj).__mro__:
        for slot in getattr(klass, "__slots__", ()):
            if slot not in ("__dict__", "__weakref__") and hasattr(obj, slot):
                values[slot] = getattr(obj, slot)
    return values


def _encode(value: Any, prefix: str, depth: int) -> Any:
    if depth > _MAX_DEPTH:
        raise StateFormatError("the state is nested too deeply")
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, int) and not isinstance(value, np.integer):
        return value
    if isinstance(value, float) and not isinstance(value, np.floating):
        return value if math.isfinite(value) else {"$float": repr(value)}
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "biufc":
            raise StateFormatError(f"cannot store a numpy array of dtype {value.dtype}")
        array = np.ascontiguousarray(value)
        return {"$ndarray": [array.dtype.str, list(array.shape), base64.b64encode(array.tobytes()).decode("ascii")]}
    if isinstance(value, np.generic):
        if value.dtype.kind not in "biufc":
            raise StateFormatError(f"cannot store a numpy scalar of dtype {value.dtype}")
        return {"$npscalar": [value.dtype.str, base64.b64encode(value.tobytes()).decode("ascii")]}
    if isinstance(value, np.random.Generator):
        bit_generator = value.bit_generator
        name = type(bit_generator).__name__
        if name not in _BIT_GENERATORS:
            raise StateFormatError(f"cannot store a numpy Generator with bit generator {name}")
        return {"$generator": [name, _encode(bit_generator.state, prefix, depth + 1)]}
    if isinstance(value, list):
        return [_encode(v, prefix, depth + 1) for v in value]
    if isinstance(value, tuple) and type(value) is tuple:
        return {"$tuple": [_encode(v, prefix, depth + 1) for v in value]}
    if isinstance(value, (set, frozenset)):
        items = [_encode(v, prefix, depth + 1) for v in value]
        return {"$set": sorted(items, key=lambda item: json.dumps(item, sort_keys=True)),
                "frozen": isinstance(value, frozenset)}
    if isinstance(value, dict) and type(value) is dict:
        return {"$dict": [[_encode(k, prefix, depth + 1), _encode(v, prefix, depth + 1)] for k, v in value.items()]}
    klass = type(value)
    module = klass.__module__
    relative = _relative_module(module, prefix)
    if relative and not callable(value) and "<locals>" not in klass.__qualname__:
        return {"$object": [relative, klass.__qualname__, _encode(_attributes(value), prefix, depth + 1)]}
    raise StateFormatError(f"cannot store a value of type {module}.{klass.__qualname__} in an FMU state")


def encode_state(state: Any) -> bytes:
    """The bytes of ``state`` (see the module docstring); raises :class:`StateFormatError`."""
    document = _encode(state, _bundle_prefix(), 0)
    return MAGIC + f"{VERSION}\n".encode("ascii") + json.dumps(document, separators=(",", ":"),
                                                                allow_nan=False).encode("utf-8")


def _class(module: str, qualname: str, prefix: str) -> type:
    if not module or not _relative_module(prefix + module, prefix):
        raise StateFormatError(f"the state names class {module}.{qualname}, which is not code of this FMU")
    loaded = sys.modules.get(prefix + module)
    if loaded is None:
        raise StateFormatError(f"the state names class {module}.{qualname}, which is not loaded code of this FMU")
    target: Any = loaded
    for part in qualname.split("."):
        target = getattr(target, part, None)
    if not isinstance(target, type) or target.__module__ != prefix + module:
        raise StateFormatError(f"the state names {module}.{qualname}, which is not a class of this FMU")
    if target.__new__ is not object.__new__:
        raise StateFormatError(f"class {module}.{qualname} has its own __new__; it cannot be restored as data")
    return target


def _decode(node: Any, prefix: str, depth: int) -> Any:
    if depth > _MAX_DEPTH:
        raise StateFormatError("the state is nested too deeply")
    if node is None or isinstance(node, (bool, int, float, str)):
        return node
    if isinstance(node, list):
        return [_decode(v, prefix, depth + 1) for v in node]
    if not isinstance(node, dict) or not node:
        raise StateFormatError(f"unexpected JSON value {node!r:.60}")
    tag = next(iter(node))
    body = node[tag]
    if tag == "$tuple":
        return tuple(_decode(v, prefix, depth + 1) for v in _list(body, tag))
    if tag == "$set":
        items = [_decode(v, prefix, depth + 1) for v in _list(body, tag)]
        return frozenset(items) if node.get("frozen") else set(items)
    if tag == "$dict":
        result = {}
        for pair in _list(body, tag):
            if not isinstance(pair, list) or len(pair) != 2:
                raise StateFormatError("a $dict entry is not a [key, value] pair")
            result[_decode(pair[0], prefix, depth + 1)] = _decode(pair[1], prefix, depth + 1)
        return result
    if tag == "$float":
        if body not in ("nan", "inf", "-inf"):
            raise StateFormatError(f"unexpected $float {body!r:.40}")
        return float(body)
    if tag == "$ndarray":
        dtype, shape, data = _list(body, tag, 3)
        dtype = _dtype(dtype)
        if not isinstance(shape, list) or not all(isinstance(n, int) and n >= 0 for n in shape):
            raise StateFormatError("a $ndarray shape is not a list of sizes")
        raw = base64.b64decode(data.encode("ascii"), validate=True)
        count = math.prod(shape)
        if len(raw) != count * dtype.itemsize:
            raise StateFormatError("a $ndarray has the wrong number of bytes for its shape")
        return np.frombuffer(raw, dtype=dtype).reshape(shape).copy()
    if tag == "$npscalar":
        dtype, data = _list(body, tag, 2)
        dtype = _dtype(dtype)
        raw = base64.b64decode(data.encode("ascii"), validate=True)
        if len(raw) != dtype.itemsize:
            raise StateFormatError("a $npscalar has the wrong number of bytes")
        return np.frombuffer(raw, dtype=dtype)[0]
    if tag == "$generator":
        name, state = _list(body, tag, 2)
        if name not in _BIT_GENERATORS:
            raise StateFormatError(f"unknown bit generator {name!r:.40}")
        bit_generator = getattr(np.random, name)()
        try:
            bit_generator.state = _decode(state, prefix, depth + 1)
        except (TypeError, ValueError, KeyError) as exc:
            raise StateFormatError(f"invalid {name} state: {exc}") from None
        return np.random.Generator(bit_generator)
    if tag == "$object":
        module, qualname, attributes = _list(body, tag, 3)
        if not isinstance(module, str) or not isinstance(qualname, str):
            raise StateFormatError("an $object names no class")
        klass = _class(module, qualname, prefix)
        values = _decode(attributes, prefix, depth + 1)
        if not isinstance(values, dict) or not all(isinstance(k, str) for k in values):
            raise StateFormatError("the attributes of an $object are not a dict of names")
        obj = object.__new__(klass)
        for key, value in values.items():
            object.__setattr__(obj, key, value)
        return obj
    raise StateFormatError(f"unknown tag {tag!r:.40}")


def _list(body: Any, tag: str, length: int = -1) -> List[Any]:
    if not isinstance(body, list) or (length >= 0 and len(body) != length):
        raise StateFormatError(f"malformed {tag}")
    return body


def _dtype(text: Any) -> np.dtype:
    try:
        dtype = np.dtype(text) if isinstance(text, str) else None
    except TypeError:
        dtype = None
    if dtype is None or dtype.kind not in "biufc":
        raise StateFormatError(f"dtype {text!r:.40} is not a numeric dtype")
    return dtype


def decode_state(data: bytes) -> Any:
    """The state stored in ``data``; raises :class:`StateFormatError` for anything else."""
    data = bytes(data)
    if not data.startswith(MAGIC):
        what = "pickle data" if data[:1] == b"\x80" else "not an ftc-fmu FMU state"
        raise StateFormatError(f"refusing to restore the FMU state: {what} (expected bytes starting with "
                               f"{MAGIC!r}; pickle data is never loaded)")
    version, newline, body = data[len(MAGIC):].partition(b"\n")
    if not newline or version != str(VERSION).encode("ascii"):
        raise StateFormatError(f"refusing to restore the FMU state: format version {version[:10]!r}, "
                               f"this FMU reads version {VERSION}")
    try:
        document = json.loads(body.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise StateFormatError(f"refusing to restore the FMU state: invalid JSON ({exc})") from None
    return _decode(document, _bundle_prefix(), 0)
