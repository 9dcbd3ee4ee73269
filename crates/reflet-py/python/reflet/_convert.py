"""Python values to the JSON the native module reads, and back."""

from __future__ import annotations

import json
import math
from typing import Any

try:  # numpy is a dependency, but keep the conversion usable without it.
    import numpy as _np
except ImportError:  # pragma: no cover
    _np = None


def _plain(value: Any) -> Any:
    """numpy arrays and scalars, tuples and paths as JSON's lists, numbers and strings."""
    if _np is not None:
        if isinstance(value, _np.ndarray):
            return value.tolist()
        if isinstance(value, _np.generic):
            return value.item()
    if isinstance(value, (tuple, set, frozenset)):
        return list(value)
    if hasattr(value, "__fspath__"):
        return str(value)
    raise TypeError(f"{type(value).__name__} is not a scene value: give numbers, strings, booleans, lists or dicts")


def _check_finite(value: Any, where: str) -> None:
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"{where}: {value} is not finite: scene values are finite numbers")
    if isinstance(value, dict):
        for k, v in value.items():
            _check_finite(v, f"{where}.{k}" if where else str(k))
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            _check_finite(v, f"{where}[{i}]")


def to_json(value: Any, where: str = "") -> str:
    """``value`` as JSON text; NaN and infinities are refused with a ``ValueError`` naming them."""
    plain = json.loads(json.dumps(value, default=_plain))
    _check_finite(plain, where)
    return json.dumps(plain, allow_nan=False)
