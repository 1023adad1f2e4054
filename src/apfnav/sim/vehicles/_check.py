"""One conformance check for every vehicle model (in the spirit of Gymnasium's check_env)."""

from __future__ import annotations

import math

import numpy as np

from apfnav.errors import InputError
from apfnav.sim.state import VehicleState

__all__ = ["check_vehicle"]


def _fail(msg: str) -> None:
    raise AssertionError(f"check_vehicle: {msg}")


def _check_state(vehicle, s, where: str) -> None:
    D, K = vehicle.dimension, len(vehicle.actuator_names)
    if not isinstance(s, VehicleState):
        _fail(f"{where} returned {type(s).__name__}, expected VehicleState")
    for name, shape in (
        ("position", (D,)),
        ("velocity", (D,)),
        ("attitude", (3,)),
        ("actuators", (K,)),
    ):
        arr = getattr(s, name)
        if not isinstance(arr, np.ndarray) or arr.shape != shape or arr.dtype != np.float64:
            _fail(f"{where}: state.{name} must be a float64 array of shape {shape}, got {arr!r}")
        if not np.all(np.isfinite(arr)):
            _fail(f"{where}: state.{name} is not finite: {arr}")
    if not (isinstance(s.t, float) and math.isfinite(s.t)):
        _fail(f"{where}: state.t must be a finite float, got {s.t!r}")
    if not (isinstance(s.speed, float) and math.isfinite(s.speed)):
        _fail(f"{where}: state.speed must be a finite float, got {s.speed!r}")
    if not (-math.pi <= s.attitude[2] <= math.pi):
        _fail(f"{where}: yaw {s.attitude[2]} is not wrapped to [-pi, pi]")


def _directions(D: int, n: int) -> list[np.ndarray]:
    rng = np.random.default_rng(12345)
    out = []
    d = np.zeros(D)
    d[0] = 1.0
    for _ in range(n):
        d = d + 0.6 * rng.standard_normal(D)
        if D == 3:
            d[2] *= 0.3
        d = d / np.linalg.norm(d)
        out.append(d.copy())
    return out


def _same(a: VehicleState, b: VehicleState) -> bool:
    return (
        a.t == b.t
        and a.speed == b.speed
        and all(
            np.array_equal(getattr(a, k), getattr(b, k))
            for k in ("position", "velocity", "attitude", "actuators")
        )
    )


def check_vehicle(vehicle, *, dt: float = 0.05, steps: int = 40) -> None:
    """Check that ``vehicle`` honours the vehicle contract; raise AssertionError if not.

    Checks the attributes, the state returned by ``reset`` and ``step`` (shapes, dtypes,
    finiteness, time), that returned arrays never alias each other or the vehicle, that
    the same commands give bit-identical states after a reset (determinism), that a
    non-unit direction is normalised, that bad directions raise :class:`InputError` and
    leave the vehicle untouched, that ``speed`` is accepted, and, for a vehicle with the
    optional ``advance``, that it gives the states of as many ``step`` calls. The vehicle is left
    reset at its start position.
    """
    D = vehicle.dimension
    if D not in (2, 3):
        _fail(f"dimension must be 2 or 3, got {D!r}")
    r = vehicle.radius
    if not (isinstance(r, float) and r > 0.0 and math.isfinite(r)):
        _fail(f"radius must be a positive finite float, got {r!r}")
    names = vehicle.actuator_names
    if not (isinstance(names, tuple) and names and all(isinstance(n, str) for n in names)):
        _fail(f"actuator_names must be a non-empty tuple of str, got {names!r}")
    w = vehicle.energy_weights
    if not (isinstance(w, np.ndarray) and w.shape == (len(names),)):
        _fail(f"energy_weights must be an array of shape ({len(names)},), got {w!r}")
    if not (np.all(np.isfinite(w)) and np.all(w >= 0.0)):
        _fail(f"energy_weights must be finite and >= 0, got {w}")

    start = np.arange(1.0, D + 1.0)
    s0 = vehicle.reset(start, yaw=0.3)
    _check_state(vehicle, s0, "reset()")
    if s0.t != 0.0:
        _fail(f"reset() must return t = 0, got {s0.t}")
    if not np.allclose(s0.position, start):
        _fail(f"reset() position {s0.position} != {start}")
    if abs(s0.yaw - 0.3) > 1e-12:
        _fail(f"reset(yaw=0.3) gave yaw {s0.yaw}")
    if vehicle.state is not s0:
        _fail("state property must return the state reset() returned")

    cmds = _directions(D, steps)
    run1 = []
    for i, d in enumerate(cmds):
        s = vehicle.step(d, dt)
        _check_state(vehicle, s, f"step #{i}")
        if vehicle.state is not s:
            _fail("state property must return the state step() returned")
        if abs(s.t - (i + 1) * dt) > 1e-9 * (i + 1):
            _fail(f"step #{i}: t = {s.t}, expected {(i + 1) * dt}")
        if run1:
            prev = run1[-1]
            for k in ("position", "velocity", "attitude", "actuators"):
                if np.shares_memory(getattr(prev, k), getattr(s, k)):
                    _fail(f"step #{i}: state.{k} shares memory with the previous state")
        run1.append(s)

    # determinism, and returned arrays must not alias the vehicle: scribble on them
    vehicle.reset(start, yaw=0.3)
    for i, d in enumerate(cmds):
        s = vehicle.step(d, dt)
        if not _same(s, run1[i]):
            _fail(f"not deterministic: step #{i} differs after reset with the same commands")
        for k in ("position", "velocity", "attitude", "actuators"):
            arr = getattr(s, k)
            if arr.flags.writeable:
                arr += 1000.0

    # normalisation of a non-unit direction
    vehicle.reset(start, yaw=0.3)
    a = vehicle.step(cmds[0], dt)
    vehicle.reset(start, yaw=0.3)
    b = vehicle.step(3.5 * cmds[0], dt)
    if not np.allclose(a.position, b.position, rtol=0.0, atol=1e-12):
        _fail("a non-unit direction must be normalised (3.5*d moved differently from d)")

    # bad directions raise InputError and leave the vehicle untouched
    before = vehicle.state
    bad = [np.zeros(D), np.full(D, np.nan), np.r_[np.inf, np.zeros(D - 1)], np.ones(D + 1)]
    bad.append(np.ones((D, 1)))
    for d in bad:
        try:
            vehicle.step(d, dt)
        except InputError:
            pass
        else:
            _fail(f"step({d!r}) must raise InputError")
        if vehicle.state is not before:
            _fail(f"a rejected step({d!r}) changed the state")

    # a commanded speed is accepted
    s = vehicle.step(cmds[1], dt, speed=0.5)
    _check_state(vehicle, s, "step(speed=0.5)")

    # the optional advance(direction, dt, speed, steps): the states of ``steps`` steps
    if callable(getattr(vehicle, "advance", None)):
        vehicle.reset(start, yaw=0.3)
        one = [vehicle.step(cmds[0], dt, speed=0.5) for _ in range(3)]
        vehicle.reset(start, yaw=0.3)
        block = vehicle.advance(cmds[0], dt, 0.5, 3)
        if len(block) != 3 or not all(_same(a, b) for a, b in zip(one, block, strict=True)):
            _fail("advance(d, dt, speed, 3) must give the states of three step() calls")
        if vehicle.state is not block[-1]:
            _fail("state property must return the last state advance() returned")
        for i, s in enumerate(block):
            _check_state(vehicle, s, f"advance #{i}")
    vehicle.reset(start)
