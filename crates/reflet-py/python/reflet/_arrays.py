"""Arrays from Python values: the one check the wrappers share before the native module's own."""

from __future__ import annotations

from typing import Any

import numpy as np


def float_array(name: str, x: Any) -> np.ndarray:
    """``x`` as a float32 or float64 array, without a copy when it is one: lists are converted, other
    float dtypes widened to float64, anything else refused with a ``TypeError`` naming ``name``."""
    if not isinstance(x, np.ndarray):
        try:
            x = np.asarray(x, dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise TypeError(f"{name} must be an array of floats: {e}") from None
    if x.dtype.kind != "f":
        raise TypeError(f"{name} has dtype {x.dtype}: give float values (float32 or float64)")
    if x.dtype not in (np.float32, np.float64):
        x = x.astype(np.float64)
    return x
