"""Checks of the environment's keyword arguments: finite numbers, one value per dimension."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np


def finite(value: Any, what: str) -> float:
    """``float(value)``; ``ValueError`` naming ``what`` unless it is a finite number."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{what} must be a finite number, got {v}")
    return v


def per_dim(value: float | Sequence[float], n: int, what: str) -> np.ndarray:
    """``value`` as ``n`` finite floats (one number is repeated); ``ValueError`` naming ``what``
    otherwise."""
    try:
        arr = np.atleast_1d(np.asarray(value, dtype=float))
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a number or a list of numbers, got {value!r}") from None
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} must be finite, got {arr.tolist()}")
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.shape != (n,):
        raise ValueError(f"{what} must have {n} entries (one per dimension), got {value!r}")
    return arr
