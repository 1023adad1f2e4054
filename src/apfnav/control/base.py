"""What every potential-method controller shares: its configuration, its destination
and the fallbacks that keep the commanded direction a finite unit vector."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from apfnav.control.config import ControllerConfig, ResolvedConfig
from apfnav.control.inputs import as_vector
from apfnav.errors import InputError

__all__ = ["Command", "ControllerBase"]


@dataclass(frozen=True, slots=True)
class Command:
    """One control step's output.

    Attributes:
        direction: (D,) finite unit moving direction, world frame.
        mode: ``"track"`` (following the field) or ``"escape"`` (deadlock escape).
        w_d: destination weight used this step (m^2, see :mod:`apfnav.control.weights`).
        memory_size: number of obstacle coordinates stored after this step.
        escapes: deadlock escapes started since ``reset()``.
        speed: commanded speed as a fraction of the vehicle's nominal speed, in (0, 1].
    """

    direction: np.ndarray
    mode: str
    w_d: float
    memory_size: int
    escapes: int = 0
    speed: float = 1.0


class ControllerBase:
    """Shared set-up: configuration, destination, dimension, direction fallbacks.

    Fallbacks (never NaN): if the field's vector is zero (the vehicle exactly at a balanced
    point, on a stored coordinate or on the destination), the previous direction is kept;
    at the very first step, the direction to the destination; if that is zero too, the
    first axis (+x).
    """

    def __init__(self, config: ControllerConfig | None, destination: ArrayLike) -> None:
        self.config = config if config is not None else ControllerConfig()
        if not isinstance(self.config, ControllerConfig):
            raise InputError(
                f"config: expected a ControllerConfig, got {type(self.config).__name__}"
            )
        self.destination = as_vector(destination, "destination", None)
        self.destination.flags.writeable = False
        self.dimension = int(self.destination.shape[0])
        self._p: ResolvedConfig = self.config.resolved()
        self._axis = np.zeros(self.dimension)
        self._axis[0] = 1.0
        self._last: np.ndarray | None = None

    def _goal_geometry(self, x: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
        """Offset to the destination, its length (m) and unit direction (fallbacks as in
        the class docstring)."""
        rel = self.destination - x
        r = math.sqrt(np.dot(rel, rel))
        g = rel * (1.0 / r) if r > 1e-12 else (
            self._last if self._last is not None else self._axis)
        return rel, r, g

    def _finish(self, vector: np.ndarray, g: np.ndarray) -> np.ndarray:
        """``vector`` normalised (or the fallback), remembered as the last command."""
        n = math.sqrt(np.dot(vector, vector))
        if n > 1e-12 and math.isfinite(n):
            d = vector * (1.0 / n)
        elif self._last is not None:
            d = self._last
        else:
            d = g
        self._last = d
        return d
