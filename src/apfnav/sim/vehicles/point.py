"""The ideal point robot of the paper: it moves exactly along the commanded direction."""

from __future__ import annotations

import math

import numpy as np

from apfnav.control import jit as _cjit
from apfnav.control.limits import MAX_SPEED, MAX_VEHICLE_RADIUS, MIN_LENGTH, MIN_SPEED
from apfnav.errors import ConfigError, InputError
from apfnav.sim.checks import finite_number
from apfnav.sim.state import VehicleState, new_state
from apfnav.sim.vehicles._common import (
    CompiledAdvance,
    as_angle,
    as_direction,
    as_dt,
    as_position,
    as_speed,
    make_state,
    unit_tuple,
    wrap_angle,
)

__all__ = ["PointVehicle"]


class PointVehicle(CompiledAdvance):
    """An ideal point robot in 2D or 3D: no dynamics, no delay.

    ``step(direction, dt, speed)`` moves it ``speed * dt`` exactly along ``direction``.

    Args:
        dimension: 2 or 3.
        speed: nominal speed, m/s (used when ``step`` gets ``speed=None``).
        radius: collision radius, m.

    Actuators: ``("heading",)`` in 2D, ``("heading", "elevation")`` in 3D: the azimuth
    (unwrapped, so its travel is the total turning) and the elevation angle of the motion,
    rad, with energy weights 1: the energy index of a point robot is its total turning in
    rad. The attitude's yaw and pitch follow the motion direction; a vertical command keeps
    the previous heading.
    """

    def __init__(self, dimension: int = 2, speed: float = 1.0, radius: float = 0.5) -> None:
        if isinstance(dimension, bool) or dimension not in (2, 3):
            raise ConfigError(f"dimension must be 2 or 3, got {dimension!r}")
        self.dimension = int(dimension)
        self.speed = finite_number(speed, "speed", low=MIN_SPEED, high=MAX_SPEED, unit=" m/s")
        self.radius = finite_number(radius, "radius", low=MIN_LENGTH, high=MAX_VEHICLE_RADIUS,
                                    unit=" m")
        if self.dimension == 2:
            self.actuator_names: tuple[str, ...] = ("heading",)
        else:
            self.actuator_names = ("heading", "elevation")
        self.energy_weights = np.ones(self.dimension - 1)
        self.energy_weights.setflags(write=False)
        # the compiled step (apfnav.sim.jit_vehicle), unless a subclass changes the state
        self._jit = None
        if type(self)._make_state is PointVehicle._make_state and _cjit.enabled():
            from apfnav.sim.jit_vehicle import load, point_kernel

            self._jit = load(point_kernel)
            self._jst = np.zeros(self.dimension + 2)
        self._state: VehicleState | None = None
        self.reset(np.zeros(self.dimension))

    @property
    def state(self) -> VehicleState:
        """The current state (frozen; a new object after every step)."""
        return self._state

    def reset(self, position, yaw: float = 0.0, pitch: float = 0.0) -> VehicleState:
        """Place the robot at ``position`` heading ``yaw`` (and ``pitch`` in 3D), t = 0."""
        self._pos = as_position(position, self.dimension)
        self._heading = as_angle(yaw, "yaw")
        pitch = as_angle(pitch, "pitch")
        if self.dimension == 2 and pitch != 0.0:
            raise InputError(f"pitch must be 0 for a 2D vehicle, got {pitch!r}")
        if abs(pitch) > 0.5 * math.pi:
            raise InputError(f"pitch must be within [-pi/2, pi/2] rad, got {pitch!r}")
        self._elev = pitch
        self._t = 0.0
        self._jload = True
        self._speed = self.speed
        ce = math.cos(pitch)
        d = [ce * math.cos(self._heading), ce * math.sin(self._heading), math.sin(pitch)]
        self._vel = [self.speed * c for c in d[: self.dimension]]
        self._state = self._make_state()
        return self._state

    def step(self, direction, dt: float, speed: float | None = None) -> VehicleState:
        """Move ``speed * dt`` (``speed`` None = nominal, m/s, >= 0) along ``direction``."""
        d = as_direction(direction, self.dimension)
        h = as_dt(dt)
        sp = as_speed(speed, self.speed, math.inf)
        if self._jit is not None:  # the same arithmetic, compiled (bit for bit)
            return self._step_compiled(d, sp, h, 1)[0]
        step = sp * h
        self._pos = [x + step * c for x, c in zip(self._pos, d, strict=True)]
        self._vel = [sp * c for c in d]
        horiz = d[0] * d[0] + d[1] * d[1]
        if horiz > 1e-24:
            self._heading += wrap_angle(math.atan2(d[1], d[0]) - self._heading)
        if self.dimension == 3:
            self._elev = math.asin(max(-1.0, min(1.0, d[2])))
        self._speed = sp
        self._t += h
        self._state = self._make_state()
        return self._state

    def _advance_compiled(self, direction, dt: float, speed: float | None,
                          steps: int) -> list[VehicleState]:
        """:meth:`advance` with the compiled kernel (``steps`` already checked)."""
        d = as_direction(direction, self.dimension)
        h = as_dt(dt)
        return self._step_compiled(d, as_speed(speed, self.speed, math.inf), h, steps)

    def _compiled_advancer(self, dt: float):
        """:meth:`advancer`: per call the unit direction and speed of
        :meth:`_advance_compiled`, then the kernel."""
        D = self.dimension
        compiled = self._step_compiled

        def run(direction: np.ndarray, speed: float, steps: int) -> list[VehicleState]:
            d = unit_tuple(direction, D)
            if (d is None or type(speed) is not float or not 0.0 <= speed < math.inf
                    or type(steps) is not int or steps < 1):
                return self.advance(direction, dt, speed, steps)
            return compiled(d, speed, dt, steps)

        return run

    def _step_compiled(self, d: tuple[float, ...], sp: float, h: float,
                       steps: int) -> list[VehicleState]:
        """``steps`` steps in one call of the compiled kernel (the state then lives in
        its buffer; :meth:`reset` loads it)."""
        D = self.dimension
        st = self._jst
        if self._jload:  # after a reset: the state into the kernel's buffer
            st[:] = (*self._pos, self._heading, self._elev)
            self._jload = False
        out = np.empty((steps, 3 * D + 3))
        self._jit(st, d[0], d[1], d[D - 1], sp, h, out)
        self._speed = sp
        states = []
        t = self._t
        a, b = 2 * D, 2 * D + 3
        for i in range(steps):
            o = out[i]
            t += h
            states.append(new_state(t, o[0:D], o[D:a], o[a:b], sp, o[b + 1:]))
        self._t = t
        self._state = states[-1]
        return states

    def _make_state(self) -> VehicleState:
        act = (self._heading,) if self.dimension == 2 else (self._heading, self._elev)
        return make_state(
            self._t,
            self._pos,
            self._vel,
            (0.0, self._elev, wrap_angle(self._heading)),
            self._speed,
            act,
        )

    def __repr__(self) -> str:
        return f"PointVehicle(dimension={self.dimension}, speed={self.speed}, radius={self.radius})"
