"""Vehicle adapters: sonar returns to world points, a direction to autopilot set-points.

The two conversions every vehicle needs around :class:`~apfnav.AvoidanceController`, in
numpy only (no simulator import). A control loop around a NED vehicle's own autopilot,
sonar ranges in, set-points out (the same code as ``docs/integration.md``, "The
adapters", where a test runs it against a stub vehicle)::

    import numpy as np

    from apfnav import AvoidanceController, ControllerConfig
    from apfnav.vehicle_io import (attitude_from_ned, beams_to_points,
                                   direction_to_setpoints, ned_enu)

    BEAMS = np.radians([[0.0, 0.0], [30.0, -30.0], [-30.0, -30.0]])  # azimuth, elevation
    ctrl = AvoidanceController(ControllerConfig(sensor_range=30.0, reaction_distance=20.8),
                               destination=np.array([0.0, 150.0, -40.0]))  # ENU, z up
    while vehicle.running():
        nav = vehicle.navigation()  # NED: position, velocity; heading, pitch, roll; t
        position, velocity = ned_enu(nav.position), ned_enu(nav.velocity)
        attitude = attitude_from_ned(nav.heading, nav.pitch, nav.roll)
        ranges = vehicle.sonar_ranges()  # one per beam, m; NaN or 30.0: no echo
        points = beams_to_points(ranges, BEAMS, position, attitude, max_range=30.0)
        cmd = ctrl.step(position, points, nav.t)
        speed = 1.5 * cmd.speed  # m/s, the cruise speed scaled by the controller
        sp = direction_to_setpoints(cmd.direction, frame="ned", velocity=velocity,
                                    heading=nav.heading, speed=speed)
        vehicle.autopilot(heading=sp.heading, pitch=sp.pitch, depth_rate=sp.depth_rate,
                          speed=speed)
        vehicle.wait(0.1)  # a fixed 10 Hz

Conventions (those of the simulator, :mod:`apfnav.sim.sensors` and
:class:`~apfnav.sim.vehicles.AUV`):

- **World frame** (the controller's): x, y horizontal, z up, metres. For
  ``frame="ned"`` it is read as ENU: x east, y north, z up (:func:`ned_enu`).
- **Body frame**: x forward (bow), y left (port), z up. A beam at ``azimuth`` (positive
  towards port) and ``elevation`` (positive up) points along
  ``(cos el cos az, cos el sin az, sin el)`` (:attr:`apfnav.sim.sensors.Beam.axis`).
- **Attitude** ``(yaw, pitch[, roll])``, rad: yaw from +x towards +y (counter-clockwise
  seen from above), pitch positive nose up, roll positive right (starboard) side down;
  body to world is ``Rz(yaw) Ry(pitch) Rx(roll)`` (ZYX,
  :func:`apfnav.sim.sensors.body_to_world`). Note the order: the simulator's
  ``VehicleState.attitude`` is ``(roll, pitch, yaw)``; pass ``state.attitude[::-1]``.
- **Set-points**: ENU heading counter-clockwise from +x (east), in (-pi, pi]; NED
  heading clockwise from north, in [0, 2 pi). Pitch nose up positive in both;
  ``depth_rate`` positive descending in both (depth does not depend on the frame).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from apfnav.errors import InputError

__all__ = [
    "SetPoints",
    "beams_to_points",
    "direction_to_setpoints",
    "ned_enu",
    "attitude_from_ned",
    "FRAMES",
]

#: The set-point conventions :func:`direction_to_setpoints` knows.
FRAMES = ("enu", "ned")

_TWO_PI = 2.0 * math.pi


def _wrap(a: float) -> float:
    """``a`` wrapped to [-pi, pi)."""
    return (a + math.pi) % _TWO_PI - math.pi


def _finite(value: object, name: str, *, low: float | None = None,
            positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InputError(f"{name}: expected a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise InputError(f"{name}: expected a finite number, got {v!r}")
    if positive and not v > 0.0:
        raise InputError(f"{name}: expected a number > 0, got {v!r}")
    if low is not None and v < low:
        raise InputError(f"{name}: expected a number >= {low:g}, got {v!r}")
    return v


def _vector(value: ArrayLike, name: str) -> np.ndarray:
    """A finite float vector of shape (2,) or (3,)."""
    try:
        v = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected shape (2,) or (3,) numbers, got {value!r}") from None
    if v.ndim != 1 or v.shape[0] not in (2, 3):
        raise InputError(f"{name}: expected shape (2,) or (3,), got {v.shape}")
    if not np.isfinite(v).all():
        raise InputError(f"{name}: expected finite values, got {v.tolist()}")
    return v


def _attitude(value: ArrayLike) -> tuple[float, float, float]:
    """(yaw, pitch, roll) from a scalar yaw or a sequence (yaw[, pitch[, roll]])."""
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(
            f"attitude: expected yaw or shape (2,) or (3,) (yaw, pitch[, roll]) rad, "
            f"got {value!r}") from None
    a = a.reshape(1) if a.ndim == 0 else a
    if a.ndim != 1 or not 1 <= a.shape[0] <= 3:
        raise InputError(f"attitude: expected yaw or shape (2,) or (3,) (yaw, pitch[, roll]) "
                         f"rad, got shape {a.shape}")
    if not np.isfinite(a).all():
        raise InputError(f"attitude: expected finite angles (rad), got {a.tolist()}")
    yaw, pitch, roll = [*a.tolist(), 0.0, 0.0][:3]
    return yaw, pitch, roll


def _body_to_world(yaw: float, pitch: float, roll: float) -> np.ndarray:
    """``Rz(yaw) Ry(pitch) Rx(roll)``, pitch nose up: the simulator's ``body_to_world``."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [cy * cp, -cy * sp * sr - sy * cr, -cy * sp * cr + sy * sr],
            [sy * cp, -sy * sp * sr + cy * cr, -sy * sp * cr - cy * sr],
            [sp, cp * sr, cp * cr],
        ]
    )


# --------------------------------------------------------------------------- beams


def beams_to_points(
    ranges: ArrayLike,
    beam_angles: ArrayLike,
    position: ArrayLike,
    attitude: ArrayLike,
    *,
    max_range: float | None = None,
    drop: bool = False,
) -> np.ndarray:
    """Sonar or lidar returns to world-frame points, ready for ``AvoidanceController.step``.

    Args:
        ranges: (N,) measured range of each beam, m. NaN or +inf (and, with
            ``max_range``, any value at or beyond it) is a no-return.
        beam_angles: (N, 2) body-frame ``(azimuth, elevation)`` of each beam, rad
            (azimuth from the bow towards port, elevation up positive). In 2D (N,)
            azimuths are accepted too.
        position: (3,) or (2,) world-frame position of the sensor, m; its length is the
            dimension of the result.
        attitude: ``(yaw, pitch[, roll])`` rad (module docstring; not the simulator's
            ``(roll, pitch, yaw)`` order); a scalar is a yaw. In 2D only the yaw matters
            for level beams; otherwise the 3D point is projected on the plane.
        max_range: returns at or beyond this range (m, > 0) are no-returns (a sonar that
            reports its maximum range when it hears nothing). None: only NaN and inf.
        drop: False (default): the result has one row per beam, NaN for a no-return
            (row i is beam i; the controller drops NaN rows). True: no-return rows are
            removed.

    Returns:
        (N, D) float array of points (or (M, D), M <= N, with ``drop``).

    Raises:
        InputError: naming the argument and the expected shape, for a wrong shape, a
            negative range, a non-finite angle, position or attitude.
    """
    r = np.array(ranges, dtype=float)
    if r.ndim != 1:
        raise InputError(f"ranges: expected shape (N,) m, got {r.shape}")
    n = r.shape[0]
    if np.any(r < 0.0):  # NaN compares False: allowed
        raise InputError(f"ranges: expected ranges >= 0 m (NaN: no return), got "
                         f"{r[r < 0.0][:3].tolist()}")
    pos = _vector(position, "position")
    dim = pos.shape[0]
    ang = np.array(beam_angles, dtype=float)
    if dim == 2 and ang.shape == (n,):
        ang = np.column_stack([ang, np.zeros(n)])
    if ang.shape != (n, 2):
        want = f"({n}, 2) azimuth, elevation" + (f" or ({n},) azimuths" if dim == 2 else "")
        raise InputError(f"beam_angles: expected shape {want} rad (one row per range), "
                         f"got {ang.shape}")
    if not np.isfinite(ang).all():
        raise InputError("beam_angles: expected finite angles (rad)")
    yaw, pitch, roll = _attitude(attitude)
    if max_range is not None:
        max_range = _finite(max_range, "max_range", positive=True)
    az, el = ang[:, 0], ang[:, 1]
    ce = np.cos(el)
    body = np.column_stack([ce * np.cos(az), ce * np.sin(az), np.sin(el)])
    world = body @ _body_to_world(yaw, pitch, roll).T
    miss = ~np.isfinite(r)
    if max_range is not None:
        miss |= r >= max_range
    r = np.where(miss, np.nan, r)
    points = pos + r[:, None] * world[:, :dim]
    return points[~miss] if drop else points


# --------------------------------------------------------------------------- frames


def ned_enu(vector: ArrayLike) -> np.ndarray:
    """NED (north, east, down) to ENU (east, north, up), and back: the map swaps the
    first two components and negates the third, so it is its own inverse.

    ``vector``: (3,) or (N, 3) positions, velocities or directions.
    """
    v = np.array(vector, dtype=float)
    if v.ndim not in (1, 2) or v.shape[-1] != 3:
        raise InputError(f"vector: expected shape (3,) or (N, 3), got {v.shape}")
    return np.stack([v[..., 1], v[..., 0], -v[..., 2]], axis=-1)


def attitude_from_ned(heading: float, pitch: float = 0.0, roll: float = 0.0
                      ) -> tuple[float, float, float]:
    """A NED attitude (heading clockwise from north, pitch nose up, roll starboard down;
    rad) as the ENU ``(yaw, pitch, roll)`` :func:`beams_to_points` takes:
    ``yaw = pi/2 - heading``, pitch and roll unchanged."""
    h = _finite(heading, "heading")
    return (_wrap(0.5 * math.pi - h), _finite(pitch, "pitch"), _finite(roll, "roll"))


# --------------------------------------------------------------------------- set-points


@dataclass(frozen=True, slots=True)
class SetPoints:
    """Autopilot set-points for one control period (:func:`direction_to_setpoints`).

    Attributes:
        heading: heading (bow) set-point, rad, in the frame's convention; the course
            minus the crab angle. NaN for a vertical direction when no present
            ``heading`` was given (hold the last set-point).
        pitch: pitch (flight-path) set-point, rad, nose up positive.
        depth_rate: ``-speed sin(pitch)``, m/s, positive descending; None without speed.
        course: desired course over ground, rad, in the frame's convention.
        crab: crab (drift) angle removed from the heading, rad, in the frame's
            convention (``course - heading``); 0 without ``velocity``.
        frame: ``"enu"`` or ``"ned"``.
    """

    heading: float
    pitch: float
    depth_rate: float | None
    course: float
    crab: float
    frame: str

    @property
    def climb_rate(self) -> float | None:
        """``-depth_rate`` (the rate of the ENU z, up positive), m/s; None without speed."""
        return None if self.depth_rate is None else -self.depth_rate


def _out(angle_enu: float, frame: str) -> float:
    """An ENU yaw-like angle in the frame's convention and range."""
    if frame == "ned":
        return (0.5 * math.pi - angle_enu) % _TWO_PI
    return -_wrap(-angle_enu)  # (-pi, pi]


def direction_to_setpoints(
    direction: ArrayLike,
    frame: str = "enu",
    *,
    velocity: ArrayLike | None = None,
    heading: float | None = None,
    speed: float | None = None,
    max_pitch: float = math.radians(30.0),
    max_crab: float = math.radians(45.0),
    min_ground_speed: float = 0.05,
) -> SetPoints:
    """The controller's world-frame direction as heading, pitch and depth-rate set-points.

    With ``velocity`` None this is what the simulator's
    :class:`~apfnav.sim.autopilot.HeadingDepthAutopilot` does: heading
    ``atan2(d_y, d_x)`` (held when ``d`` is vertical) and pitch (its flight-path target)
    ``clip(asin(d_z), +-max_pitch)``.

    Crab correction: in a current the bow must point off the course. Given the velocity
    over ground ``velocity`` (world frame) and the present bow ``heading``, the crab
    angle is ``beta = course_over_ground - heading``, and the heading set-point is
    ``desired course - beta``, ``beta`` clipped to ``+-max_crab``. At the fixed point (the
    vehicle on the set-point in a steady current) the course over ground is the desired
    course: water speed ``u`` and current ``c`` give
    ``v = u (cos psi, sin psi) + c``, and ``psi = chi - beta(psi)`` makes
    ``atan2(v_y, v_x) = chi``. Below ``min_ground_speed`` (m/s, horizontal) the course is
    not measurable and no correction is made.

    Args:
        direction: (3,) or (2,) world-frame direction (``Command.direction``; normalised
            here). In 2D the pitch is 0.
        frame: ``"enu"`` (heading counter-clockwise from +x, east) or ``"ned"`` (heading
            clockwise from north; the world frame read as x east, y north, z up).
        velocity: (3,) or (2,) world-frame velocity over ground, m/s (navigation).
        heading: present bow heading, rad, in the ``frame`` convention. Required with
            ``velocity``; also held as the set-point when ``direction`` is vertical.
        speed: forward speed, m/s (>= 0), for ``depth_rate = -speed sin(pitch)``.
        max_pitch: pitch limit, rad, in (0, pi/2) (the autopilot's default 30 deg).
        max_crab: largest crab correction, rad, in [0, pi/2].
        min_ground_speed: horizontal ground speed, m/s, below which no correction.

    Raises:
        InputError: naming the argument, for a wrong shape, a zero or non-finite
            direction, an unknown frame, ``velocity`` without ``heading``.
    """
    if frame not in FRAMES:
        raise InputError(f"frame: expected one of {', '.join(map(repr, FRAMES))}, "
                         f"got {frame!r}")
    d = _vector(direction, "direction")
    norm = float(np.linalg.norm(d))
    if not norm > 0.0:
        raise InputError("direction: expected a non-zero vector, got zeros")
    d = d / norm
    max_pitch = _finite(max_pitch, "max_pitch", positive=True)
    if max_pitch >= 0.5 * math.pi:
        raise InputError(f"max_pitch: expected a value in (0, pi/2) rad, got {max_pitch!r}")
    max_crab = _finite(max_crab, "max_crab", low=0.0)
    if max_crab > 0.5 * math.pi:
        raise InputError(f"max_crab: expected a value in [0, pi/2] rad, got {max_crab!r}")
    min_ground_speed = _finite(min_ground_speed, "min_ground_speed", low=0.0)
    if speed is not None:
        speed = _finite(speed, "speed", low=0.0)
    yaw_now = None  # the present bow heading, ENU
    if heading is not None:
        h = _finite(heading, "heading")
        yaw_now = _wrap(0.5 * math.pi - h) if frame == "ned" else _wrap(h)
    v = None
    if velocity is not None:
        v = _vector(velocity, "velocity")
        if yaw_now is None:
            raise InputError("heading: required with velocity (the present bow heading, rad, "
                             f"in the {frame!r} convention) for the crab angle")

    dz = float(d[2]) if d.shape[0] == 3 else 0.0
    pitch = min(max(math.asin(min(max(dz, -1.0), 1.0)), -max_pitch), max_pitch)
    depth_rate = None if speed is None else -speed * math.sin(pitch)
    dx, dy = float(d[0]), float(d[1])
    if dx * dx + dy * dy < 1e-12:  # vertical: hold the present heading, as the autopilot
        held = math.nan if yaw_now is None else _out(yaw_now, frame)
        return SetPoints(held, pitch, depth_rate, held, 0.0, frame)
    course = math.atan2(dy, dx)
    crab = 0.0
    if v is not None and math.hypot(v[0], v[1]) >= max(min_ground_speed, 1e-12):
        crab = _wrap(math.atan2(v[1], v[0]) - yaw_now)
        crab = min(max(crab, -max_crab), max_crab)
    psi = _wrap(course - crab)
    crab_out = -crab if frame == "ned" else crab
    return SetPoints(_out(psi, frame), pitch, depth_rate, _out(course, frame),
                     crab_out + 0.0, frame)
