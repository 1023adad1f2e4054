"""Helpers shared by the vehicle models: argument validation and the vehicle protocol."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Protocol, runtime_checkable

import numpy as np

from apfnav.errors import InputError
from apfnav.sim.state import VehicleState

__all__ = ["Vehicle", "as_direction", "as_position", "as_speed", "as_steps", "unit_tuple",
           "wrap_angle"]

_TWO_PI = 2.0 * math.pi


@runtime_checkable
class Vehicle(Protocol):
    """What the simulator codes against (see ``docs/vehicles.md``)."""

    dimension: int
    radius: float
    actuator_names: tuple[str, ...]
    energy_weights: np.ndarray

    @property
    def state(self) -> VehicleState: ...

    def reset(self, position, yaw: float = 0.0, pitch: float = 0.0) -> VehicleState: ...

    def step(self, direction, dt: float, speed: float | None = None) -> VehicleState: ...


# Optional: ``advance(direction, dt, speed, steps) -> list[VehicleState]``, ``steps``
# consecutive ``step`` calls with the same arguments (the built-in vehicles take them in
# one compiled call); :func:`apfnav.sim.simulate.simulate` uses it between control steps
# when a vehicle has it.


def wrap_angle(a: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return (a + math.pi) % _TWO_PI - math.pi


def as_direction(direction, dimension: int) -> tuple[float, ...]:
    """Return ``direction`` as a unit tuple of ``dimension`` floats, or raise InputError.

    Accepts any array-like of shape (dimension,); normalises it; rejects zero, NaN, inf.
    """
    unit = unit_tuple(direction, dimension)  # a finite, non-zero float64 vector
    if unit is not None:
        return unit
    try:
        arr = np.asarray(direction, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"direction must be a numeric vector of shape ({dimension},), got {direction!r}"
        ) from exc
    if arr.shape != (dimension,):
        raise InputError(f"direction must have shape ({dimension},), got shape {arr.shape}")
    vals = arr.tolist()
    try:
        n2 = math.fsum(c * c for c in vals)
    except TypeError as exc:  # complex or object input
        raise InputError(f"direction must be real-valued, got {direction!r}") from exc
    if not math.isfinite(n2) or not all(math.isfinite(c) for c in vals):
        raise InputError(f"direction must be finite, got {vals}")
    if n2 == 0.0:
        raise InputError("direction must be non-zero (it is normalised to a unit vector)")
    return _unit(vals, n2)


def _unit(vals: list[float], n2: float) -> tuple[float, ...]:
    """``vals`` divided by ``sqrt(n2)``, their norm (> 0, finite); as they are at norm 1."""
    n = math.sqrt(n2)
    if n == 1.0:
        return tuple(vals)
    return tuple(c / n for c in vals)


def unit_tuple(direction: np.ndarray, dimension: int) -> tuple[float, ...] | None:
    """:func:`as_direction` of a float64 ``(dimension,)`` array, the same floats; None
    when ``direction`` is anything else or zero, NaN or inf (then :func:`as_direction`
    names the problem)."""
    if not (type(direction) is np.ndarray and direction.dtype == np.float64
            and direction.shape == (dimension,)):
        return None
    vals = direction.tolist()
    n2 = math.fsum([c * c for c in vals])  # finite only when every component is
    if not 0.0 < n2 < math.inf:
        return None
    return _unit(vals, n2)


def as_position(position, dimension: int) -> list[float]:
    """Return ``position`` as a list of finite floats of length ``dimension`` or raise."""
    try:
        arr = np.asarray(position, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"position must be a numeric vector of shape ({dimension},), got {position!r}"
        ) from exc
    if arr.shape != (dimension,):
        raise InputError(f"position must have shape ({dimension},), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"position must be finite, got {arr.tolist()}")
    return arr.tolist()


def as_angle(value, name: str) -> float:
    """A finite float angle (rad) or InputError naming ``name``."""
    try:
        a = float(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a finite angle in rad, got {value!r}") from exc
    if not math.isfinite(a):
        raise InputError(f"{name} must be a finite angle in rad, got {value!r}")
    return a


def as_dt(dt) -> float:
    """A finite, positive time step (s) or InputError."""
    try:
        h = float(dt)
    except (TypeError, ValueError) as exc:
        raise InputError(f"dt must be a positive finite time step in s, got {dt!r}") from exc
    if not (h > 0.0 and math.isfinite(h)):
        raise InputError(f"dt must be a positive finite time step in s, got {dt!r}")
    return h


class CompiledAdvance:
    """:meth:`advance` for a vehicle with an optional compiled step (``self._jit``, None
    without one): ``steps`` consecutive :meth:`step` calls, or one call of its
    ``_advance_compiled``."""

    _jit: object | None

    def advance(self, direction, dt: float, speed: float | None = None,
                steps: int = 1) -> list[VehicleState]:
        """``steps`` consecutive :meth:`step` calls with the same arguments (one call of
        the compiled kernel when the vehicle has one; the same states either way).
        Returns the state after each step; the last is :attr:`state`."""
        steps = as_steps(steps)
        if self._jit is None:
            return [self.step(direction, dt, speed) for _ in range(steps)]  # type: ignore[attr-defined]
        return self._advance_compiled(direction, dt, speed, steps)

    def _advance_compiled(self, direction, dt: float, speed: float | None,
                          steps: int) -> list[VehicleState]:  # pragma: no cover - overridden
        raise NotImplementedError

    def advancer(self, dt: float) -> Callable[[np.ndarray, float, int], list[VehicleState]] | None:
        """``run(direction, speed, steps)``: :meth:`advance` with this ``dt`` (s) for the
        simulator's loop, the same states bit for bit, with the step's constants (``dt``
        checked, the substeps) computed once; None without a compiled kernel (then
        :meth:`advance` and :meth:`step` as they are). ``direction`` and ``speed`` (m/s)
        are checked as by :meth:`advance` only for what the kernel needs: anything else
        (another array type, a zero or non-finite direction, a bad speed) goes through
        :meth:`advance`, which names it."""
        if self._jit is None:
            return None
        as_dt(dt)
        return self._compiled_advancer(float(dt))

    def _compiled_advancer(self, dt: float) -> Callable[[np.ndarray, float, int],
                                                        list[VehicleState]]:
        """:meth:`advancer` of a vehicle with a kernel; this default calls :meth:`advance`."""
        def run(direction: np.ndarray, speed: float, steps: int) -> list[VehicleState]:
            return self.advance(direction, dt, speed, steps)

        return run


def as_steps(steps) -> int:
    """A step count >= 1 (``advance(steps=...)``) or InputError."""
    if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 1:
        raise InputError(f"steps must be an integer >= 1, got {steps!r}")
    return int(steps)


def as_speed(speed, default: float, maximum: float) -> float:
    """The commanded speed: ``default`` if None, else a finite value >= 0 clipped to ``maximum``."""
    if speed is None:
        return default
    try:
        s = float(speed)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"speed must be None or a finite speed >= 0 in m/s, got {speed!r}"
        ) from exc
    if not (s >= 0.0 and math.isfinite(s)):
        raise InputError(f"speed must be None or a finite speed >= 0 in m/s, got {speed!r}")
    return s if s < maximum else maximum


def make_state(t, position, velocity, attitude, speed, actuators) -> VehicleState:
    """Build a fresh VehicleState from sequences of Python floats (new arrays, never aliased).

    Callers pass floats only (``np.array`` then infers float64 without the slower
    ``dtype=`` path; this is on the hot path of every step).
    """
    return VehicleState(
        float(t),
        np.array(position),
        np.array(velocity),
        np.array(attitude),
        float(speed),
        np.array(actuators),
    )
