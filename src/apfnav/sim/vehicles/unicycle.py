"""A differential-drive ground robot (Clearpath Jackal class) as a unicycle."""

from __future__ import annotations

import math

import numpy as np

from apfnav.control import jit as _cjit
from apfnav.control.limits import MAX_SPEED, MAX_VEHICLE_RADIUS, MIN_LENGTH, MIN_SPEED
from apfnav.errors import InputError
from apfnav.sim.checks import finite_number
from apfnav.sim.state import VehicleState
from apfnav.sim.vehicles._common import (
    CompiledAdvance,
    as_angle,
    as_direction,
    as_dt,
    as_position,
    as_speed,
    make_state,
    wrap_angle,
)

__all__ = ["Unicycle"]

# Limits of the parameters (speed and radius: apfnav.control.limits): generous physical
# bounds that keep the stopping distance, the substep count and the state finite.
MIN_RATE = 1e-3
"""Smallest turn rate (rad/s), turn acceleration (rad/s^2) and heading gain (1/s)."""
MAX_RATE = 100.0
"""Largest turn rate, rad/s."""
MIN_ACCEL = 1e-2
"""Smallest acceleration, m/s^2 (the stopping distance from 50 m/s is then 125 km)."""
MAX_ACCEL = 1e4
"""Largest acceleration (m/s^2), turn acceleration (rad/s^2) and heading gain (1/s)."""
MIN_SUBSTEP = 1e-4
"""Shortest integration substep, s (a step of dt takes dt / max_substep substeps)."""
MAX_SUBSTEP = 1.0
"""Longest integration substep, s."""


class Unicycle(CompiledAdvance):
    """2D differential-drive robot with speed, turn-rate and acceleration limits.

    The commanded direction sets the heading setpoint ``atan2(d_y, d_x)``; with the heading
    error ``e`` (wrapped to [-pi, pi)):

    * turn rate ``omega_d = sign(e) min(turn_rate, heading_gain |e|, sqrt(2 turn_accel |e|))``
      (the square-root term lets the robot brake to zero turn rate at the setpoint);
    * speed ``v_d = v_cmd max(0, cos e)``: it slows down for large errors and turns in
      place when the error exceeds 90 deg;
    * ``v`` and ``omega`` move towards ``v_d``, ``omega_d`` by at most ``accel`` and
      ``turn_accel`` per second; the pose is integrated exactly along the arc.

    Args:
        speed: maximum (and nominal) linear speed, m/s (Jackal: 2.0 m/s).
        turn_rate: maximum turn rate, rad/s (Jackal: about 2 rad/s).
        accel: linear acceleration limit, m/s^2 (default 2.0).
        turn_accel: angular acceleration limit, rad/s^2 (default 4.0).
        radius: collision radius, m (default 0.22).
        heading_gain: proportional heading gain, 1/s (default 4.0).
        max_substep: longest substep, s (default 0.05).

    The robot starts at rest. Actuators ``("v", "omega")`` in m/s and rad/s; energy
    weights ``1/speed`` and ``1/(2 turn_rate)`` (their ranges ``[0, speed]`` and
    ``[-turn_rate, turn_rate]``).

    ``step(direction, dt, speed)``: the simulator passes ``speed = Command.speed * speed``
    (the controller's fraction of the nominal speed). The potential controller commands
    full speed unless its speed control is on (``ControllerConfig.speed_clearance > 0``):
    then the fraction falls with the free way ahead and the hull clearance in front, and
    drops to ``STOP_SPEED`` (turn in place) when the way is blocked; see
    :class:`apfnav.AvoidanceController`.

    :attr:`reaction_distance` (what :func:`apfnav.sim.simulate.vehicle_hints` passes to
    the controller) is the stopping distance from the nominal speed, ``speed^2 / (2
    accel)``: the robot turns in place, so stopping is all it needs to react. It defines
    no ``reaction_time``: the controller's default deadlock window applies.
    """

    dimension = 2
    actuator_names = ("v", "omega")

    def __init__(
        self,
        speed: float = 2.0,
        turn_rate: float = 2.0,
        accel: float = 2.0,
        turn_accel: float = 4.0,
        radius: float = 0.22,
        heading_gain: float = 4.0,
        max_substep: float = 0.05,
    ) -> None:
        self.speed = finite_number(speed, "speed", low=MIN_SPEED, high=MAX_SPEED, unit=" m/s")
        self.turn_rate = finite_number(turn_rate, "turn_rate", low=MIN_RATE, high=MAX_RATE,
                                       unit=" rad/s")
        self.accel = finite_number(accel, "accel", low=MIN_ACCEL, high=MAX_ACCEL, unit=" m/s^2")
        self.turn_accel = finite_number(turn_accel, "turn_accel", low=MIN_RATE,
                                        high=MAX_ACCEL, unit=" rad/s^2")
        self.radius = finite_number(radius, "radius", low=MIN_LENGTH, high=MAX_VEHICLE_RADIUS,
                                    unit=" m")
        self.heading_gain = finite_number(heading_gain, "heading_gain", low=MIN_RATE,
                                          high=MAX_ACCEL, unit=" 1/s")
        self.max_substep = finite_number(max_substep, "max_substep", low=MIN_SUBSTEP,
                                         high=MAX_SUBSTEP, unit=" s")
        self.energy_weights = np.array([1.0 / self.speed, 0.5 / self.turn_rate])
        self.energy_weights.setflags(write=False)
        # the compiled step (apfnav.sim.jit_vehicle), unless a subclass changes the state
        self._jit = None
        if type(self)._make_state is Unicycle._make_state and _cjit.enabled():
            from apfnav.sim.jit_vehicle import load, unicycle_kernel

            self._jit = load(unicycle_kernel)
            self._jst = np.zeros(5)
        self._state: VehicleState | None = None
        self.reset(np.zeros(2))

    @property
    def reaction_distance(self) -> float:
        """Stopping distance from the nominal speed, m: ``speed^2 / (2 accel)``."""
        return self.speed * self.speed / (2.0 * self.accel)

    @property
    def state(self) -> VehicleState:
        """The current state (frozen; a new object after every step)."""
        return self._state

    def reset(self, position, yaw: float = 0.0, pitch: float = 0.0) -> VehicleState:
        """Place the robot at rest at ``position`` heading ``yaw``; ``pitch`` must be 0."""
        self._x, self._y = as_position(position, 2)
        self._th = as_angle(yaw, "yaw")
        if as_angle(pitch, "pitch") != 0.0:
            raise InputError(f"pitch must be 0 for a 2D vehicle, got {pitch!r}")
        self._v = 0.0
        self._w = 0.0
        self._t = 0.0
        self._jload = True
        self._state = self._make_state()
        return self._state

    def step(self, direction, dt: float, speed: float | None = None) -> VehicleState:
        """Drive towards ``direction`` for ``dt`` s at up to ``speed`` (m/s, <= max)."""
        dx, dy = as_direction(direction, 2)
        h_total = as_dt(dt)
        v_cmd = as_speed(speed, self.speed, self.speed)
        psi_d = math.atan2(dy, dx)
        n = max(1, math.ceil(h_total / self.max_substep - 1e-9))
        h = h_total / n
        if self._jit is not None:  # the same loop, compiled (bit for bit)
            return self._step_compiled(psi_d, v_cmd, h, n, h_total, 1)[0]
        wmax, k, aw, av = self.turn_rate, self.heading_gain, self.turn_accel, self.accel
        x, y, th, v, w = self._x, self._y, self._th, self._v, self._w
        for _ in range(n):
            e = wrap_angle(psi_d - th)
            ae = abs(e)
            w_d = min(wmax, k * ae, math.sqrt(2.0 * aw * ae))
            if e < 0.0:
                w_d = -w_d
            v_d = v_cmd * max(0.0, math.cos(e))
            dw = w_d - w
            lim = aw * h
            w += lim if dw > lim else -lim if dw < -lim else dw
            dv = v_d - v
            lim = av * h
            v += lim if dv > lim else -lim if dv < -lim else dv
            dth = w * h
            if abs(dth) > 1e-9:
                rr = v / w
                x += rr * (math.sin(th + dth) - math.sin(th))
                y -= rr * (math.cos(th + dth) - math.cos(th))
            else:
                x += v * h * math.cos(th + 0.5 * dth)
                y += v * h * math.sin(th + 0.5 * dth)
            th += dth
        self._x, self._y, self._th, self._v, self._w = x, y, th, v, w
        self._t += h_total
        self._state = self._make_state()
        return self._state

    def _advance_compiled(self, direction, dt: float, speed: float | None,
                          steps: int) -> list[VehicleState]:
        """:meth:`advance` with the compiled kernel (``steps`` already checked)."""
        dx, dy = as_direction(direction, 2)
        h_total = as_dt(dt)
        v_cmd = as_speed(speed, self.speed, self.speed)
        n = max(1, math.ceil(h_total / self.max_substep - 1e-9))
        return self._step_compiled(math.atan2(dy, dx), v_cmd, h_total / n, n, h_total, steps)

    def _step_compiled(self, psi_d: float, v_cmd: float, h: float, n: int, h_total: float,
                       steps: int) -> list[VehicleState]:
        """``steps`` steps in one call of the compiled kernel."""
        st = self._jst
        if self._jload:  # after a reset: the state and the constants into the kernel's
            st[:] = (self._x, self._y, self._th, self._v, self._w)
            self._jpc = np.array((self.turn_rate, self.heading_gain, self.turn_accel,
                                  self.accel))
            self._jload = False
        out = np.empty((steps, 10))
        self._jit(st, self._jpc, psi_d, v_cmd, h, n, out)
        self._x, self._y, self._th, self._v, self._w = st.tolist()
        states = []
        t = self._t
        for o in out:
            t += h_total
            states.append(VehicleState(t, o[0:2], o[2:4], o[4:7], float(o[7]), o[8:10]))
        self._t = t
        self._state = states[-1]
        return states

    def _make_state(self) -> VehicleState:
        c, s = math.cos(self._th), math.sin(self._th)
        return make_state(
            self._t,
            (self._x, self._y),
            (self._v * c, self._v * s),
            (0.0, 0.0, wrap_angle(self._th)),
            self._v,
            (self._v, self._w),
        )

    def __repr__(self) -> str:
        return (
            f"Unicycle(speed={self.speed}, turn_rate={self.turn_rate}, accel={self.accel}, "
            f"turn_accel={self.turn_accel}, radius={self.radius})"
        )
