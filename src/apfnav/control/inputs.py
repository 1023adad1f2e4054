"""Validation of one control step's inputs (world frame, z up, metres, seconds).

Each function returns a plain numpy value or raises :class:`~apfnav.errors.InputError`
naming the argument: the controller checks its inputs once per call, here.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from apfnav.errors import InputError

__all__ = ["as_vector", "as_time", "as_detections", "as_detections_raw"]


def as_vector(value: ArrayLike, name: str, dimension: int | None) -> np.ndarray:
    """``value`` as a new finite float vector of ``dimension`` entries (2 or 3 if None)."""
    v = np.array(value, dtype=float)
    if v.ndim != 1 or (dimension is not None and v.shape[0] != dimension):
        want = f"({dimension},)" if dimension is not None else "(2,) or (3,)"
        raise InputError(f"{name}: expected shape {want}, got {v.shape}")
    if dimension is None and v.shape[0] not in (2, 3):
        raise InputError(f"{name}: expected shape (2,) or (3,), got {v.shape}")
    values = v.tolist()
    if not all(map(math.isfinite, values)):
        raise InputError(f"{name}: expected finite values, got {values}")
    return v


def as_time(t: object, last: float | None) -> float:
    """``t`` as a finite float of seconds, not earlier than ``last`` (the previous step)."""
    if isinstance(t, bool) or not isinstance(t, int | float | np.integer | np.floating):
        raise InputError(f"t: expected a time in seconds (a number), got {t!r}")
    t = float(t)
    if not math.isfinite(t):
        raise InputError(f"t: expected a finite time in seconds, got {t!r}")
    if last is not None and t < last:
        raise InputError(f"t: expected a time >= the previous step's {last!r} s (call reset() "
                         f"to start again), got {t!r}")
    return t


def _shaped_detections(value: ArrayLike | None, dimension: int) -> np.ndarray:
    """``value`` as a float array of shape (N, dimension) (None or empty: (0, dimension));
    a wrong shape raises."""
    if value is None:
        return np.empty((0, dimension))
    d = np.asarray(value, dtype=float)
    if d.size == 0:
        return np.empty((0, dimension))
    if d.ndim != 2 or d.shape[1] != dimension:
        raise InputError(f"detections: expected shape (N, {dimension}), got {d.shape}")
    return d


def as_detections(value: ArrayLike | None, dimension: int) -> np.ndarray:
    """``value`` as an (N, dimension) float array; rows with NaN or inf (a sensor's
    no-return) are dropped, a wrong shape raises."""
    d = _shaped_detections(value, dimension)
    if math.isfinite(np.add.reduce(d, axis=None)):  # one reduction; NaN/inf make it so
        return d
    return d[np.isfinite(d).all(axis=1)]


def as_detections_raw(value: ArrayLike | None, dimension: int) -> np.ndarray:
    """``value`` as an (N, dimension) C-contiguous, writable float64 array with the checks
    of :func:`as_detections` but its rows with NaN or inf kept (the compiled tracking step,
    :func:`apfnav.control.jit.track_kernel`, drops them itself)."""
    d = _shaped_detections(value, dimension)
    if not (d.flags.c_contiguous and d.flags.writeable):
        d = np.array(d, dtype=np.float64, order="C")
    return d
