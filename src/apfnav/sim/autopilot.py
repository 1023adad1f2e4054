"""Autopilots: turn a commanded world-frame moving direction into actuator commands.

:class:`HeadingDepthAutopilot` is the classic torpedo-AUV autopilot (heading, pitch and
speed loops), written on plain floats because it runs inside every dynamics substep.
:func:`response_gains` gives the gains of a slower or faster one (``autopilot_speed`` of a
scenario's ``[vehicle]``); :func:`course_direction` turns a commanded course over ground
into the heading direction that holds it in a current (the crab angle; the AUV's
``course_compensation``).

Sign conventions (apfnav world frame: z up, yaw counter-clockwise from +x, pitch nose up):

* ``rudder > 0`` turns the vehicle to port: yaw (counter-clockwise) increases.
* ``elevator > 0`` (stern planes, Prestero's delta_s) pitches the nose **down**.
* ``thrust`` is the propeller thrust, N.

These are the fin conventions of Prestero (2001), so his REMUS coefficients apply as
printed; :class:`~apfnav.sim.vehicles.AUV` does the frame conversion, and maps them to
the signs of Fossen's MSS model for its default ``REMUS100_MSS`` parameters.
"""

from __future__ import annotations

import math

from apfnav.errors import ConfigError
from apfnav.sim.checks import finite_number

__all__ = ["MAX_RESPONSE", "MIN_RESPONSE", "HeadingDepthAutopilot", "course_direction",
           "response_gains"]

_PI = math.pi
_TWO_PI = 2.0 * math.pi


def _wrap(a: float) -> float:
    return (a + _PI) % _TWO_PI - _PI


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x

# Limits of the parameters: generous bounds that keep the loop's outputs finite.
MAX_GAIN = 1e6
"""Largest gain and drag coefficient."""
MAX_THRUST = 1e6
"""Largest thrust, N."""
MIN_RATE = 1e-4
"""Smallest rate limit (rad/s), pitch and fin limit (rad), and largest thrust (N)."""
MAX_RATE = 100.0
"""Largest rate limit, rad/s."""
MAX_TAU = 1e3
"""Longest setpoint time constant, s."""
MIN_RESPONSE = 0.5
"""Slowest autopilot response factor (:func:`response_gains`): half the bandwidth."""
MAX_RESPONSE = 2.0
"""Fastest autopilot response factor: twice the bandwidth."""
MAX_CRAB = math.radians(60.0)
"""Largest crab angle :func:`course_direction` adds, rad (a cross current of up to
``sin(60 deg)`` = 87 % of the speed through the water is fully compensated)."""

#: The default gains of :class:`HeadingDepthAutopilot` that :func:`response_gains` scales.
_BASE_GAINS = {
    "kp_heading": 2.0, "kd_heading": 3.2, "ki_heading": 0.1,
    "kp_path": 1.0, "ki_path": 0.5, "setpoint_tau": 2.0,
}  # fmt: skip
#: Power of the response factor each of them is scaled with (see :func:`response_gains`).
_GAIN_POWERS = {
    "kp_heading": 1, "kd_heading": 1, "ki_heading": 1,
    "kp_path": 1, "ki_path": 1, "setpoint_tau": -1,
}  # fmt: skip


def response_gains(factor: float) -> dict[str, float]:
    """Gains of a :class:`HeadingDepthAutopilot` that responds ``factor`` times as fast as
    the default one to a heading or flight-path set-point change (``factor`` in [0.5, 2],
    dimensionless; the ``autopilot_speed`` of a scenario's ``[vehicle]``).

    The set-point filter's time constant ``setpoint_tau`` (s) is divided by ``factor``; the
    heading loop's gains (``kp_heading``, ``kd_heading``, ``ki_heading``) and the
    flight-path loop's (``kp_path``, ``ki_path``) are multiplied by it. The pitch
    attitude loop, the set-point rate limits, the fin limit and the fin rate stay: they
    are what the hull and its actuators allow (scaling the pitch loop as well, or the
    proportional gains by ``factor**2``, makes the Prestero model limit-cycle at
    ``factor = 2``). Measured with :func:`apfnav.sim.identify.identify` (heading lag of
    the turning-circle step, MSS model, 15 deg fins): 2.7 s, 1.7 s and 1.2 s at 0.5, 1
    and 2 (``docs/vehicles.md``). ``factor = 1`` gives the default gains exactly (the
    same floats). Raises :class:`~apfnav.errors.ConfigError` outside [0.5, 2].
    """
    k = finite_number(factor, "autopilot_speed", low=MIN_RESPONSE, high=MAX_RESPONSE)
    return {name: value * k**_GAIN_POWERS[name] for name, value in _BASE_GAINS.items()}


def course_direction(direction, current_x: float, current_y: float,
                     water_speed: float) -> tuple[float, float, float]:
    """The heading direction whose velocity over ground follows ``direction``.

    Course compensation (what integral line-of-sight guidance converges to, here with the
    current known): the commanded world-frame unit ``direction`` is the wanted course over
    ground; its horizontal part is turned by the crab angle
    ``beta = asin(-c_perp / U_h)`` (clipped to +-:data:`MAX_CRAB`) towards the current, where
    ``c_perp`` is the horizontal current across the course (m/s, positive to the left of
    it) and ``U_h`` the horizontal speed through the water (m/s). The vertical component
    is kept, so the flight-path loop is unchanged. With no horizontal current, no speed or
    a vertical ``direction`` it is returned unchanged. World frame, z up.

    Args:
        direction: commanded unit direction (3 floats), world frame.
        current_x, current_y: horizontal water current, world frame, m/s.
        water_speed: horizontal speed through the water, m/s (> 0 to compensate).
    """
    dx, dy, dz = float(direction[0]), float(direction[1]), float(direction[2])
    h2 = dx * dx + dy * dy
    if h2 < 1e-12 or water_speed <= 0.0 or (current_x == 0.0 and current_y == 0.0):
        return dx, dy, dz
    h = math.sqrt(h2)
    ex, ey = dx / h, dy / h  # course, unit
    c_perp = -ey * current_x + ex * current_y  # current to the left of the course
    beta = math.asin(_clip(-c_perp / water_speed, -math.sin(MAX_CRAB), math.sin(MAX_CRAB)))
    cb, sb = math.cos(beta), math.sin(beta)
    return h * (cb * ex - sb * ey), h * (sb * ex + cb * ey), dz


class HeadingDepthAutopilot:
    """Heading, flight-path/pitch and speed autopilot of a torpedo AUV.

    Setpoints from the commanded world direction ``d`` (unit vector):

    * heading ``psi_d = atan2(d_y, d_x)`` (the previous setpoint is held while ``d`` is
      vertical);
    * flight-path angle ``gamma_d = clip(asin(d_z), +-max_pitch)``; the pitch setpoint is
      ``theta_d = clip(gamma_d + kp_path (gamma_d - gamma) + I, +-max_pitch)`` where
      ``gamma`` is the measured flight-path angle and ``I`` integrates the error. The
      outer loop removes the angle of attack the vehicle needs to carry its net buoyancy,
      so a level command holds depth instead of drifting.

    Reference model: the heading and flight-path setpoints follow their targets through a
    first-order filter of time constant ``setpoint_tau`` (s, default 2; 0 disables it) and
    slew at no more than ``heading_rate_max`` and ``path_rate_max`` (rad/s; defaults 5 and 8 deg/s;
    :class:`~apfnav.sim.vehicles.AUV` sets the heading rate to 1.25 times its own turn
    rate at full rudder), so a command that jumps for one control period (a new
    detection) moves the fins little, and a large change is still followed as fast as the
    vehicle can turn.

    Loops (all outputs saturated; rate limits belong to the actuators):

    * ``rudder = kp_heading (psi_d - psi) - kd_heading r + I_psi`` (``r`` yaw rate);
    * ``elevator = -(kp_pitch (theta_d - theta) - kd_pitch q + I_theta)`` (``q`` pitch
      rate; minus because a positive stern plane pitches the nose down; the small integral
      takes out the restoring and Munk moments at steep pitch);
    * ``thrust = drag_coefficient u_d |u_d| + kp_speed (u_d - u) + I_u`` (feed-forward on
      the axial drag, plus PI).

    The default gains were tuned in simulation on the REMUS 100 of Prestero (2001) at
    1.2-2.5 m/s and a control period of 0.05 s, and suit the default ``REMUS100_MSS``
    model (Fossen 2021 / MSS) unchanged: 90 deg heading step with 1.2 deg overshoot on
    the MSS model, 1.9 deg on Prestero's (see ``docs/vehicles.md``). The speed
    feed-forward ``drag_coefficient`` comes from the vehicle's parameters.
    """

    def __init__(
        self,
        *,
        kp_heading: float = 2.0,
        kd_heading: float = 3.2,
        ki_heading: float = 0.1,
        kp_pitch: float = 2.0,
        kd_pitch: float = 2.0,
        ki_pitch: float = 0.2,
        kp_path: float = 1.0,
        ki_path: float = 0.5,
        max_pitch: float = math.radians(30.0),
        fin_max: float = math.radians(15.0),
        kp_speed: float = 10.0,
        ki_speed: float = 1.0,
        drag_coefficient: float = 1.62,
        thrust_min: float = 0.0,
        thrust_max: float = 10.0,
        heading_rate_max: float = math.radians(5.0),
        path_rate_max: float = math.radians(8.0),
        setpoint_tau: float = 2.0,
    ) -> None:
        self.kp_heading = finite_number(kp_heading, "kp_heading", low=0, high=MAX_GAIN)
        self.kd_heading = finite_number(kd_heading, "kd_heading", low=0, high=MAX_GAIN)
        self.ki_heading = finite_number(ki_heading, "ki_heading", low=0, high=MAX_GAIN)
        self.kp_pitch = finite_number(kp_pitch, "kp_pitch", low=0, high=MAX_GAIN)
        self.kd_pitch = finite_number(kd_pitch, "kd_pitch", low=0, high=MAX_GAIN)
        self.ki_pitch = finite_number(ki_pitch, "ki_pitch", low=0, high=MAX_GAIN)
        self.kp_path = finite_number(kp_path, "kp_path", low=0, high=MAX_GAIN)
        self.ki_path = finite_number(ki_path, "ki_path", low=0, high=MAX_GAIN)
        self.max_pitch = finite_number(max_pitch, "max_pitch", low=MIN_RATE)
        if self.max_pitch >= 0.5 * _PI:
            raise ConfigError(f"max_pitch must be in (0, pi/2) rad, got {max_pitch!r}")
        self.fin_max = finite_number(fin_max, "fin_max", low=MIN_RATE, high=0.5 * _PI)
        self.kp_speed = finite_number(kp_speed, "kp_speed", low=0, high=MAX_GAIN)
        self.ki_speed = finite_number(ki_speed, "ki_speed", low=0, high=MAX_GAIN)
        self.drag_coefficient = finite_number(drag_coefficient, "drag_coefficient",
                                              low=0, high=MAX_GAIN)
        self.thrust_min = finite_number(thrust_min, "thrust_min", low=0, high=MAX_THRUST)
        self.thrust_max = finite_number(thrust_max, "thrust_max",
                                        low=MIN_RATE, high=MAX_THRUST)
        self.heading_rate_max = finite_number(heading_rate_max, "heading_rate_max",
                                              low=MIN_RATE, high=MAX_RATE)
        self.path_rate_max = finite_number(path_rate_max, "path_rate_max",
                                           low=MIN_RATE, high=MAX_RATE)
        self.setpoint_tau = finite_number(setpoint_tau, "setpoint_tau", low=0, high=MAX_TAU)
        if self.thrust_min >= self.thrust_max:
            raise ConfigError(
                f"thrust_min must be < thrust_max, got {thrust_min!r} >= {thrust_max!r}"
            )
        # integrator limits: the heading and pitch integrators may hold a third of the fin
        # range, the path integrator a third of the pitch range (the trim angle of attack is
        # a few degrees)
        self._i_fin_max = self.fin_max / 3.0
        self._i_path_max = self.max_pitch / 3.0
        self.reset()

    def reset(self) -> None:
        """Clear the integrators, the held heading and the reference model."""
        self._psi_hold: float | None = None
        self._psi_ref: float | None = None
        self._gamma_ref: float | None = None
        self._i_psi = 0.0
        self._i_path = 0.0
        self._i_theta = 0.0
        self._i_speed = 0.0

    def heading_setpoint(self, direction, yaw: float) -> float:
        """``atan2(d_y, d_x)``; for a vertical direction, the last heading setpoint (or
        ``yaw`` if there was none since :meth:`reset`) is held."""
        dx, dy = float(direction[0]), float(direction[1])
        if dx * dx + dy * dy < 1e-12:
            return yaw if self._psi_hold is None else self._psi_hold
        return math.atan2(dy, dx)

    def path_setpoint(self, direction) -> float:
        """Flight-path angle setpoint ``clip(asin(d_z), +-max_pitch)``, rad."""
        dz = _clip(float(direction[2]), -1.0, 1.0)
        return _clip(math.asin(dz), -self.max_pitch, self.max_pitch)

    def update(
        self,
        direction,
        speed: float,
        yaw: float,
        pitch: float,
        yaw_rate: float,
        pitch_rate: float,
        path_angle: float,
        surge: float,
        dt: float,
    ) -> tuple[float, float, float]:
        """One control period: returns ``(rudder, elevator, thrust)`` commands.

        Args:
            direction: commanded world-frame unit direction (3 floats).
            speed: commanded surge speed, m/s.
            yaw, pitch: current attitude, rad (world conventions).
            yaw_rate, pitch_rate: d(yaw)/dt and d(pitch)/dt, rad/s.
            path_angle: current flight-path angle (climb angle of the velocity), rad.
            surge: current surge speed through the water, m/s.
            dt: control period, s (integrators).
        """
        fin_max = self.fin_max
        # --- heading -> rudder ---
        psi_target = self.heading_setpoint(direction, yaw)
        self._psi_hold = psi_target
        if self._psi_ref is None:
            self._psi_ref = psi_target
        step = self.heading_rate_max * dt
        gain = dt / (self.setpoint_tau + dt)
        self._psi_ref = _wrap(self._psi_ref + _clip(gain * _wrap(psi_target - self._psi_ref),
                                                    -step, step))
        psi_d = self._psi_ref
        e_psi = _wrap(psi_d - yaw)
        rudder_u = self.kp_heading * e_psi - self.kd_heading * yaw_rate + self._i_psi
        rudder = _clip(rudder_u, -fin_max, fin_max)
        # integrate only near the setpoint (the integrator trims roll/prop-torque coupling,
        # it must not wind up during large turns)
        if abs(e_psi) < 0.2 and rudder == rudder_u:
            self._i_psi = _clip(
                self._i_psi + self.ki_heading * e_psi * dt, -self._i_fin_max, self._i_fin_max
            )
        # --- flight path -> pitch setpoint -> elevator ---
        max_pitch = self.max_pitch
        gamma_target = self.path_setpoint(direction)
        if self._gamma_ref is None:
            self._gamma_ref = path_angle
        step = self.path_rate_max * dt
        self._gamma_ref += _clip(gain * (gamma_target - self._gamma_ref), -step, step)
        gamma_d = self._gamma_ref
        e_gamma = gamma_d - path_angle
        theta_u = gamma_d + self.kp_path * e_gamma + self._i_path
        theta_d = _clip(theta_u, -max_pitch, max_pitch)
        if theta_d == theta_u or (theta_u > max_pitch) != (e_gamma > 0.0):
            self._i_path = _clip(
                self._i_path + self.ki_path * e_gamma * dt, -self._i_path_max, self._i_path_max
            )
        e_theta = theta_d - pitch
        elev_u = -(self.kp_pitch * e_theta - self.kd_pitch * pitch_rate + self._i_theta)
        elevator = _clip(elev_u, -fin_max, fin_max)
        if elevator == elev_u:
            self._i_theta = _clip(
                self._i_theta + self.ki_pitch * e_theta * dt, -self._i_fin_max, self._i_fin_max
            )
        # --- speed -> thrust ---
        e_u = speed - surge
        thrust_u = self.drag_coefficient * speed * abs(speed) + self.kp_speed * e_u + self._i_speed
        thrust = _clip(thrust_u, self.thrust_min, self.thrust_max)
        if thrust == thrust_u or (thrust_u > self.thrust_max) != (e_u > 0.0):
            self._i_speed = _clip(
                self._i_speed + self.ki_speed * e_u * dt, -self.thrust_max, self.thrust_max
            )
        return rudder, elevator, thrust
