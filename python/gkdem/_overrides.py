"""Overrides as the command line's ``--set key.path=VALUE`` strings, from a
dict, a list of such strings, or one string."""

from __future__ import annotations

import math
from typing import Any, Iterable, List, Mapping, Union

Overrides = Union[None, str, Mapping[str, Any], Iterable[str]]


def toml_value(v: Any) -> str:
    """A Python value as the TOML text ``--set`` parses.

    Strings are passed as written, so unit strings (``"6 MPa"``) and bare
    words work as on the command line; booleans, numbers, lists and dicts
    become their TOML forms.
    """
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return v
    if isinstance(v, Mapping):
        inner = ", ".join(f"{k} = {_quoted(x)}" for k, x in v.items())
        return "{ " + inner + " }"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_quoted(x) for x in v) + "]"
    raise TypeError(f"override value {v!r}: expected str, bool, int, float, list or dict")


def _quoted(v: Any) -> str:
    """Inside arrays and tables a string must be quoted."""
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return toml_value(v)


def as_list(overrides: Overrides) -> List[str]:
    """The ``--set`` strings for ``overrides``."""
    if overrides is None:
        return []
    if isinstance(overrides, str):
        return [overrides]
    if isinstance(overrides, Mapping):
        return [f"{k}={toml_value(v)}" for k, v in overrides.items()]
    out = []
    for o in overrides:
        if not isinstance(o, str):
            raise TypeError(f"override {o!r}: expected a 'key.path=VALUE' string")
        out.append(o)
    return out
