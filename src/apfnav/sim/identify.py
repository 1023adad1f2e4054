"""Manoeuvring trials with the vehicle's own autopilot in the loop, and the fit of a
:class:`~apfnav.control.profiles.VehicleProfile` from their log.

Vehicle teams run these at sea anyway (IMO MSC.137(76) turning circle and zig-zag; pitch
steps for an underwater vehicle), so the log of them is the input a real vehicle can give.
Here every manoeuvre is flown through the autopilot's set-points, the way a team flies
them with the vehicle's guidance interface, not by fixing the rudder:

* **turning circle**: the heading set-point is held ``turn_offset_deg`` (default 120 deg)
  ahead of the heading, so the autopilot turns the vehicle at its tightest steady rate
  (the rudder saturates; a unicycle stops and turns on the spot), for at least 720 deg;
* **zig-zag**: heading set-points alternating ``base +- zigzag_deg`` (default 20 deg),
  switched when the heading reaches the set-point (as the IMO zig-zag reverses the
  rudder at the heading), four holds;
* **pitch steps** (3D): pitch set-point up to ``+pitch_step_deg`` (default 45 deg, past
  most vehicles' limit), back to level, down to ``-pitch_step_deg``, back to level;

separated by straight runs at a held heading. :func:`identify` flies them in the
simulator on any of its vehicle models and fits the log; :func:`identify_log` fits a
recorded log (CSV) with the same code, so the two paths can be tested against each other;
:func:`fit_trials` returns the fit with all its details (:class:`TrialFit`: the
companion result with the manoeuvre windows, every overshoot and the Nomoto check).

Log format (one row per sample, 2 Hz or faster; row k holds the state at ``t`` and the
set-points commanded from ``t`` on):

=============  =====  ====================================================================
column         unit   meaning
=============  =====  ====================================================================
``t``          s      time, strictly increasing
``x y z``      m      position, world frame, z up (``z`` only for 3D)
``yaw``        rad    heading, from +x towards +y; wrapped or not
``pitch``      rad    pitch, nose up (3D)
``yaw_cmd``    rad    heading set-point given to the autopilot; wrapped or not
``pitch_cmd``  rad    pitch (flight-path) set-point given to the autopilot (3D)
``rudder``     rad    optional: rudder angle, > 0 turning to port; used when present
=============  =====  ====================================================================

Extra columns are ignored. A 2D log may leave out ``z``, ``pitch`` and ``pitch_cmd`` or
hold zeros there: a log without pitch steps whose ``z`` and ``pitch`` are absent or all
zero is fitted as 2D (no climb limits); one with non-zero ``z`` or ``pitch`` but no
pitch steps is an error (a 3D vehicle flown level says nothing of its climb) unless
``dimension=2`` says to ignore the vertical.

The manoeuvres may come in any order; they are recognised from the set-points:

* turning circle: a level set-point at least 30 deg off the heading while the heading
  turns 450 deg or more (steady turning is taken after the first 360 deg);
* zig-zag: three or more consecutive held, level set-points alternating by the same step
  (>= 10 deg, equal within 15 %);
* pitch step: a held pitch set-point beyond +-1 deg (one up and one down needed in 3D);
* straight run: a level set-point within 5 deg of the heading while the yaw rate stays
  below 5 % of the steady turn rate (the nominal speed is its median speed over ground).

Fitted quantities (:class:`TrialFit`, units SI and rad):

* steady turning radius: path over ground divided by the heading change after the first
  360 deg of the turning circle (a Kasa circle fit is reported beside it); 0 (turns on the
  spot) when the turn is tighter than one sample's travel at the nominal speed;
* heading step response of the turning circle, the first 180 deg: first order plus dead
  time, ``r(t) = R (1 - exp(-(t - t0 - d) / T))``, fitted on the heading; the effective
  heading lag is ``d + T`` (the time the heading trails an instant turn at rate R);
* first-order Nomoto ``T r' + r = K delta``: the profile's T is the step response's T
  (the autopilot puts the rudder at its limit, K delta_max = R), the same with or
  without a rudder column; with one, K = steady rate / steady rudder, and T, K are also
  fitted with the logged rudder (output-error least squares). **Checked on the zig-zag**
  (the first-order fit depends on the manoeuvre, Artyszuk 2018): the step model
  predicts the yaw-rate reversal after each set-point switch, until the heading has come
  back a quarter of the step, with the rudder at its opposite limit; the rudder model is
  driven by the logged rudder over the whole zig-zag. ``check_error`` is the RMS of the
  predicted minus the measured yaw rate over the steady turn rate;
  ``check_time_constant`` is T refitted on the zig-zag (:class:`NomotoFit`);
* overshoot: the largest excursion of the heading past a zig-zag set-point it was
  approaching (the profile holds the largest over all holds);
* climb: steady pitch and climb rate over the second half of each pitch step; the
  profile holds the smaller of up and down (flagged when the vehicle followed the
  set-point: then the limit is at least the step, not measured).

numpy only; the fits are closed-form least squares inside a deterministic grid search.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from apfnav.control.feasibility import feasibility
from apfnav.control.profiles import SensorProfile, VehicleProfile
from apfnav.errors import ApfnavError, ConfigError, InputError, unknown_names
from apfnav.io import write_csv
from apfnav.sim.build import make_vehicle
from apfnav.sim.checks import finite_number
from apfnav.sim.sensors import BeamSensor, LidarSensor, OmniSensor
from apfnav.sim.vehicles import AUV, REMUS100, REMUS100_MSS, PointVehicle, Unicycle

__all__ = [
    "LOG_COLUMNS",
    "VEHICLE_PRESETS",
    "NomotoFit",
    "PitchStep",
    "TrialFit",
    "TurnFit",
    "ZigzagFit",
    "fit_trials",
    "fly_trials",
    "identify",
    "identify_log",
    "make_preset",
    "read_log",
    "scenario_vehicle_profile",
    "sensor_profile",
    "vehicle_facts",
    "write_log",
]

LOG_COLUMNS = ("t", "x", "y", "z", "yaw", "pitch", "yaw_cmd", "pitch_cmd")
"""The columns of a trial log, in the order :func:`fly_trials` writes them (plus
``rudder`` for a vehicle with a rudder)."""
_REQUIRED = ("t", "x", "y", "yaw", "yaw_cmd")
_VERTICAL = ("z", "pitch", "pitch_cmd")

MIN_ROWS = 20
MAX_SAMPLE_INTERVAL = 0.5  # s: 2 Hz or faster
HOLD_TOL = 1e-3  # rad: a set-point changing less than this between rows is held
TURN_OFFSET_MIN = math.radians(30.0)
TURN_MIN_ANGLE = 2.0 * math.pi  # the turning circle must turn at least this
TURN_SHORT_MIN = 0.5 * math.pi  # a shorter held-offset turn is not called a turning circle
STEADY_AFTER = 2.0 * math.pi  # steady turning is taken after the first full turn
STEADY_MIN_ANGLE = 0.5 * math.pi  # ... and must cover at least this much more heading
FIT_ANGLE = math.pi  # the step response is fitted on the first half turn
STRAIGHT_OFFSET_MAX = math.radians(5.0)
STRAIGHT_RATE_FRACTION = 0.05  # straight: yaw rate below 5 % of the steady turn rate
LEVEL_TOL = math.radians(0.5)
PITCH_STEP_MIN = math.radians(1.0)
ZIGZAG_STEP_MIN = math.radians(10.0)
NUMERICAL_ZERO = 1e-9  # rad: a smaller overshoot is rounding
ZIGZAG_STEP_SPREAD = 0.15  # consecutive zig-zag steps equal within 15 %
STOP_FRACTION = 0.05  # a vehicle below 5 % of its nominal speed for 1 s has stopped
SETTLE_TIME = 5.0  # s: a straight run ends when heading and pitch settled this long
SETTLE_HEADING = math.radians(0.5)
SETTLE_SPREAD = math.radians(0.5)
FOLLOW_TOL = math.radians(1.0)  # a pitch step followed within this did not hit a limit


# --------------------------------------------------------------------------- presets


def _point2() -> Any:

    return PointVehicle(dimension=2, speed=1.0, radius=0.5)


def _point3() -> Any:

    return PointVehicle(dimension=3, speed=1.0, radius=0.5)


def _unicycle() -> Any:

    return Unicycle()


def _auv() -> Any:

    return AUV(REMUS100_MSS)


def _auv_prestero() -> Any:

    return AUV(REMUS100)


VEHICLE_PRESETS: Mapping[str, Callable[[], Any]] = {
    "point": _point2,
    "point-3d": _point3,
    "unicycle": _unicycle,
    "auv": _auv,
    "auv-prestero": _auv_prestero,
}
"""Vehicle models by name, each with its defaults: ``point`` (2D, 1 m/s, 0.5 m),
``point-3d``, ``unicycle`` (Jackal class, 2 m/s), ``auv`` (REMUS 100 after Fossen's MSS
model, :data:`~apfnav.sim.vehicles.REMUS100_MSS`, 1.5 m/s; what a scenario's
``model = "auv"`` builds) and ``auv-prestero`` (REMUS 100 after Prestero 2001,
:data:`~apfnav.sim.vehicles.REMUS100`)."""


def make_preset(name: str) -> Any:
    """A new vehicle of the preset ``name`` (:data:`VEHICLE_PRESETS`)."""
    try:
        factory = VEHICLE_PRESETS[name]
    except (KeyError, TypeError):

        raise ConfigError("vehicle: " + unknown_names([name], VEHICLE_PRESETS, "preset")
                          ) from None
    return factory()


def vehicle_facts(vehicle: Any) -> dict[str, Any]:
    """``{"speed_range": (lowest, highest), "hull_radius": r}`` of a vehicle model (m/s,
    m): the facts a log cannot show. AUV: ``(min_speed, max_speed)``; point robot and
    unicycle: ``(0, speed)``; another model: its ``min_speed`` and ``max_speed``."""

    if isinstance(vehicle, AUV):
        lo, hi = float(vehicle.min_speed), float(vehicle.max_speed)
    elif isinstance(vehicle, PointVehicle | Unicycle):
        lo, hi = 0.0, float(vehicle.speed)
    else:
        try:
            lo, hi = float(vehicle.min_speed), float(vehicle.max_speed)
        except (AttributeError, TypeError, ValueError):
            raise ConfigError(
                f"vehicle: {type(vehicle).__name__} has no min_speed and max_speed (m/s); "
                "pass speed_range=(lowest, highest) to identify()") from None
    return {"speed_range": (lo, hi), "hull_radius": float(vehicle.radius)}


def sensor_profile(sensor: Any) -> SensorProfile:
    """The :class:`SensorProfile` of a simulator sensor (:class:`~apfnav.sim.sensors.
    OmniSensor`, :class:`~apfnav.sim.sensors.BeamSensor`, :class:`~apfnav.sim.sensors.
    LidarSensor`: its range and field of view, its ray count, which sets the angular
    step of the scan, its false-echo rate and its range noise)."""

    false = float(getattr(sensor, "false_rate", 0.0))
    noise = float(getattr(sensor, "noise_std", 0.0))
    if isinstance(sensor, BeamSensor):
        beams = [(round(math.degrees(b.azimuth), 9), round(math.degrees(b.elevation), 9))
                 for b in sensor.beams]
        return SensorProfile(range=sensor.max_range, beams_deg=beams, false_rate=false,
                             noise_std=noise)
    if isinstance(sensor, LidarSensor):
        return SensorProfile(range=sensor.max_range, kind="lidar",
                             fov_deg=math.degrees(sensor.fov), rays=int(sensor.rays),
                             false_rate=false, noise_std=noise)
    if isinstance(sensor, OmniSensor):
        return SensorProfile(range=sensor.max_range, kind="omni", false_rate=false,
                             noise_std=noise)
    raise ConfigError(f"sensor: expected an OmniSensor, BeamSensor or LidarSensor, "
                      f"got {type(sensor).__name__}")


# --------------------------------------------------------------------------- flying


def _wrap(a: Any) -> Any:
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


def _wrap1(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _option(value: Any, name: str, low: float, high: float, unit: str) -> float:

    x = finite_number(value, name, low=low, unit=unit)
    if x > high:
        raise ConfigError(f"{name} must be a finite number >= {low} and <= {high}{unit}, "
                          f"got {value!r}")
    return x


def fly_trials(
    vehicle: Any,
    *,
    dt: float = 0.1,
    straight_time: float = 20.0,
    turn_offset_deg: float = 120.0,
    turn_angle_deg: float = 720.0,
    turn_direction: int = 1,
    zigzag_deg: float = 20.0,
    zigzag_holds: int = 4,
    zigzag_min_hold: float = 3.0,
    pitch_step_deg: float = 45.0,
    pitch_hold: float = 30.0,
    max_time: float = 1800.0,
) -> dict[str, np.ndarray]:
    """Fly the trials (module docstring) and return the log (dict of column arrays).

    ``vehicle`` is a vehicle model (reset here: at the origin, 50 m deep in 3D, heading
    0) or a preset name. Order: straight, turning circle, straight, zig-zag, straight,
    and in 3D pitch up, level, pitch down, level. Options, with units: ``dt`` control
    and log period, s, in (0, 0.5]; ``straight_time``, ``zigzag_min_hold``,
    ``pitch_hold`` s; ``turn_offset_deg`` in [45, 170] deg; ``turn_angle_deg`` >= 450 deg;
    ``turn_direction`` +1 (port, yaw increasing) or -1; ``zigzag_deg`` in [5, 60] deg;
    ``zigzag_holds`` >= 3; ``pitch_step_deg`` in [2, 89] deg; ``max_time`` bounds the
    turning circle and each zig-zag hold, s.

    Raises:
        ConfigError: an option out of range, or the vehicle fails a manoeuvre (does not
            complete the turning circle or reach a zig-zag set-point in ``max_time``).
    """
    if isinstance(vehicle, str):
        vehicle = make_preset(vehicle)
    h = _option(dt, "dt", 1e-3, MAX_SAMPLE_INTERVAL, " s")
    straight = _option(straight_time, "straight_time", 0.0, 3600.0, " s")
    offset = math.radians(_option(turn_offset_deg, "turn_offset_deg", 45.0, 170.0, " deg"))
    turn_total = math.radians(_option(turn_angle_deg, "turn_angle_deg", 450.0, 7200.0,
                                      " deg"))
    if turn_direction not in (1, -1) or isinstance(turn_direction, bool):
        raise ConfigError(f"turn_direction must be +1 (port) or -1 (starboard), "
                          f"got {turn_direction!r}")
    amp = math.radians(_option(zigzag_deg, "zigzag_deg", 5.0, 60.0, " deg"))
    if isinstance(zigzag_holds, bool) or not isinstance(zigzag_holds, int) or zigzag_holds < 3:
        raise ConfigError(f"zigzag_holds must be an integer >= 3, got {zigzag_holds!r}")
    min_hold = _option(zigzag_min_hold, "zigzag_min_hold", 0.0, 3600.0, " s")
    pstep = math.radians(_option(pitch_step_deg, "pitch_step_deg", 2.0, 89.0, " deg"))
    phold = _option(pitch_hold, "pitch_hold", 1.0, 3600.0, " s")
    tmax = _option(max_time, "max_time", 1.0, 1e5, " s")

    dim = int(vehicle.dimension)
    rudder_index = (list(vehicle.actuator_names).index("rudder")
                    if "rudder" in tuple(vehicle.actuator_names) else None)
    start = [0.0, 0.0] if dim == 2 else [0.0, 0.0, -50.0]
    state = vehicle.reset(start, yaw=0.0)
    rows: list[tuple[float, ...]] = []
    yaw_u = [float(state.yaw)]  # unwrapped heading, for the flight logic only

    def fly(yaw_cmd: float, pitch_cmd: float) -> None:
        nonlocal state
        s = state
        p = s.position
        z = float(p[2]) if dim == 3 else 0.0
        row = (s.t, float(p[0]), float(p[1]), z, s.yaw, s.pitch if dim == 3 else 0.0,
               _wrap1(yaw_cmd), pitch_cmd)
        if rudder_index is not None:
            row += (float(s.actuators[rudder_index]),)
        rows.append(row)
        cp = math.cos(pitch_cmd)
        d = ((math.cos(yaw_cmd), math.sin(yaw_cmd)) if dim == 2 else
             (cp * math.cos(yaw_cmd), cp * math.sin(yaw_cmd), math.sin(pitch_cmd)))
        state = vehicle.step(d, h)
        yaw_u.append(yaw_u[-1] + _wrap1(state.yaw - yaw_u[-1]))

    def hold(yaw_cmd: float, seconds: float, pitch_cmd: float = 0.0) -> None:
        for _ in range(max(1, round(seconds / h))):
            fly(yaw_cmd, pitch_cmd)

    settle_rows = max(2, round(SETTLE_TIME / h))

    def straight_run(yaw_cmd: float) -> None:
        """Hold a level heading for ``straight`` s and then until heading and pitch have
        settled (over the last SETTLE_TIME s: heading within 0.5 deg of the set-point,
        heading and pitch each varying less than 0.5 deg): an autopilot with a reference
        model may still be unwinding a hard turn when the set-point is reached."""
        t_run = state.t
        first = len(rows)
        while True:
            fly(yaw_cmd, 0.0)
            if state.t - t_run < straight - 1e-9 or len(rows) - first < settle_rows:
                continue
            psi = np.array(yaw_u[-settle_rows:])
            pit = np.array([r_[5] for r_ in rows[-settle_rows:]] + [state.pitch if dim == 3
                                                                     else 0.0])
            if (float(np.max(np.abs(psi - yaw_cmd))) < SETTLE_HEADING
                    and float(np.ptp(psi)) < SETTLE_SPREAD
                    and float(np.ptp(pit)) < SETTLE_SPREAD):
                return
            if state.t - t_run > tmax:
                raise ConfigError(f"vehicle: the heading did not settle on a straight run in "
                                  f"max_time = {tmax:g} s")

    heading = 0.0
    straight_run(heading)
    # turning circle: the set-point held `offset` ahead of the heading
    psi0, t0 = yaw_u[-1], state.t
    while abs(yaw_u[-1] - psi0) < turn_total or state.t - t0 < 10.0:
        if state.t - t0 > tmax:
            raise ConfigError(f"vehicle: turned only {math.degrees(abs(yaw_u[-1] - psi0)):.0f}"
                              f" deg of the {math.degrees(turn_total):.0f} deg turning circle "
                              f"in max_time = {tmax:g} s")
        fly(yaw_u[-1] + turn_direction * offset, 0.0)
    heading = yaw_u[-1]
    straight_run(heading)
    # zig-zag about the heading held last
    base, sign = heading, 1
    for _ in range(zigzag_holds):
        target = base + sign * amp
        t_hold = state.t
        while not (sign * (yaw_u[-1] - target) >= -HOLD_TOL
                   and state.t - t_hold >= min_hold - 1e-9):
            if state.t - t_hold > tmax:
                raise ConfigError(f"vehicle: did not reach the zig-zag set-point "
                                  f"{math.degrees(sign * amp):+.0f} deg in max_time = "
                                  f"{tmax:g} s")
            fly(target, 0.0)
        sign = -sign
    straight_run(base)
    if dim == 3:
        for pc in (pstep, -pstep):
            hold(base, phold, pc)
            straight_run(base)
    names = LOG_COLUMNS + (("rudder",) if rudder_index is not None else ())
    table = np.array(rows, dtype=float)
    return {n: table[:, i].copy() for i, n in enumerate(names)}


def identify(vehicle: Any, *, speed_range: tuple[float, float] | None = None,
             can_stop: bool | None = None, hull_radius: float | None = None,
             **trial_options: Any) -> tuple[VehicleProfile, dict[str, np.ndarray]]:
    """Fly the trials on ``vehicle`` (a model or a :data:`VEHICLE_PRESETS` name) in the
    simulator and fit them: ``(profile, log)``.

    The log is what :func:`fly_trials` returns (``trial_options`` go there); the profile
    is :func:`fit_trials` of that log with the facts a log cannot show (speed range,
    whether it can stop, hull radius) taken from the model unless given. So
    ``identify_log(log, **facts)`` of the same log gives the same profile.
    """
    if isinstance(vehicle, str):
        vehicle = make_preset(vehicle)
    if speed_range is None:
        speed_range = vehicle_facts(vehicle)["speed_range"]
    if hull_radius is None:
        hull_radius = float(vehicle.radius)
    facts = {"speed_range": speed_range, "can_stop": can_stop, "hull_radius": hull_radius}
    log = fly_trials(vehicle, **trial_options)
    fit = fit_trials(log, dimension=int(vehicle.dimension), **facts)
    return fit.profile, log


# --------------------------------------------------------------------------- log I/O


def write_log(log: Mapping[str, Any], path: str | os.PathLike[str],
              decimals: int | None = None) -> Path:
    """Write a trial log as CSV (header row; full float precision, or rounded to
    ``decimals`` decimal places as a real logger would)."""

    cols = {k: np.asarray(v, dtype=float) for k, v in log.items()}
    if decimals is not None:
        cols = {k: np.round(v, decimals) for k, v in cols.items()}
    return write_csv(path, cols)


def read_log(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """The numeric columns a fit uses (those of :data:`LOG_COLUMNS` and ``rudder``
    present in the header) of a CSV trial log; other columns are not read.

    Raises:
        InputError: naming the file: no header, a row of the wrong length or a cell that
            is not a number (row and column named).
        OSError: the file cannot be read.
    """
    p = Path(path)
    wanted = set(LOG_COLUMNS) | {"rudder"}
    with p.open(newline="", encoding="utf-8-sig") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if not header:
            raise InputError(f"{p}: empty file, expected a header row naming the columns "
                             f"({', '.join(LOG_COLUMNS)})")
        header = [h.strip() for h in header]
        index = {name: i for i, name in enumerate(header) if name in wanted}
        cols: dict[str, list[float]] = {name: [] for name in index}
        for line, row in enumerate(reader, start=2):
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) < len(header):
                raise InputError(f"{p}: line {line}: {len(row)} cells, the header has "
                                 f"{len(header)}")
            for name, i in index.items():
                cell = row[i].strip()
                try:
                    cols[name].append(float(cell))
                except ValueError:
                    raise InputError(f"{p}: line {line}, column {name!r}: expected a number, "
                                     f"got {cell!r}") from None
    return {k: np.array(v, dtype=float) for k, v in cols.items()}


def _as_columns(table: Any) -> tuple[dict[str, np.ndarray], str]:
    """Columns of a path, a mapping of arrays or a structured array, and the source name."""
    if isinstance(table, str | os.PathLike):
        return read_log(table), str(table)
    names = getattr(getattr(table, "dtype", None), "names", None)
    if names:
        keys = list(names)
    elif hasattr(table, "keys"):
        keys = list(table.keys())
    else:
        raise InputError(f"log: expected a CSV path, a dict of column arrays or a numpy "
                         f"structured array, got {type(table).__name__}")
    out = {}
    for k in keys:
        if k in LOG_COLUMNS or k == "rudder":
            try:
                out[str(k)] = np.asarray(table[k], dtype=float).reshape(-1)
            except (TypeError, ValueError):
                raise InputError(f"log: column {k!r}: expected numbers") from None
    return out, "log"


# --------------------------------------------------------------------------- results


@dataclass(frozen=True)
class TurnFit:
    """The turning circle (row indices into the log; ``stop`` exclusive).

    Attributes:
        start, stop: rows of the manoeuvre; ``steady_start``: first row of steady turning
            (after the first 360 deg); ``fit_stop``: end of the step-response fit window.
        direction: +1 to port (yaw increasing), -1 to starboard.
        turned: heading change over the manoeuvre, rad.
        radius: path over ground / heading change in steady turning, m.
        circle_radius: Kasa circle fit of the steady track, m (NaN when on the spot).
        steady_rate: steady yaw rate, rad/s; ``ground_speed``: in the steady turn, m/s.
        rate: R of the step-response fit, rad/s; ``dead_time`` d and ``time_constant`` T
            of the fit, s; ``fit_rms``: RMS heading residual of the fit, rad.
    """

    start: int
    stop: int
    steady_start: int
    fit_stop: int
    direction: int
    turned: float
    radius: float
    circle_radius: float
    steady_rate: float
    ground_speed: float
    rate: float
    dead_time: float
    time_constant: float
    fit_rms: float

    @property
    def lag(self) -> float:
        """Effective heading lag ``d + T``, s."""
        return self.dead_time + self.time_constant

    def step_rate(self, tau: Any) -> np.ndarray:
        """The fitted yaw rate ``R (1 - exp(-(tau - d) / T))`` (0 before ``d``), rad/s,
        ``tau`` s after the start of the turn, signed like the turn."""
        u = np.maximum(np.asarray(tau, dtype=float) - self.dead_time, 0.0)
        T = self.time_constant
        shape = -np.expm1(-u / T) if T > 0.0 else (u > 0.0).astype(float)
        return self.direction * self.rate * shape


@dataclass(frozen=True)
class ZigzagFit:
    """A zig-zag: ``holds`` are ``(start, stop, set-point)`` rows and the set-point in the
    heading's unwrapped branch, rad; ``overshoots`` one per hold, rad."""

    holds: tuple[tuple[int, int, float], ...]
    base: float
    amplitude: float
    overshoots: tuple[float, ...]

    @property
    def start(self) -> int:
        return self.holds[0][0]

    @property
    def stop(self) -> int:
        return self.holds[-1][1]


@dataclass(frozen=True)
class PitchStep:
    """A held pitch set-point: rows ``start:stop``, ``command`` rad, the steady ``pitch``
    (rad) and ``climb_rate`` (m/s, > 0 up) over its second half; ``limited`` when the
    vehicle stayed more than 1 deg short of the set-point (it hit its limit)."""

    start: int
    stop: int
    command: float
    pitch: float
    climb_rate: float
    limited: bool


@dataclass(frozen=True)
class NomotoFit:
    """The first-order heading model and its check on another manoeuvre.

    The heading model is fitted on the turning circle and checked on the zig-zag (the
    first-order fit depends on the manoeuvre it is fitted on, Artyszuk 2018).

    Attributes:
        time_constant: T of the heading step response with the autopilot in the loop, s
            (:attr:`TurnFit.time_constant`): Nomoto's T when the autopilot puts the rudder
            hard over at once, and with a slower rudder the time constant that also
            holds the rudder's travel. This is the profile's ``nomoto_time_constant``,
            with or without a rudder column.
        gain: K, 1/s per rad: steady turn rate over steady rudder angle in the turning
            circle (None without a rudder column).
        check_time_constant: T refitted on the zig-zag reversals, s.
        check_error: RMS of the yaw rate the step model predicts after each zig-zag
            reversal (rudder at its opposite limit from the switch plus the dead time)
            minus the measured one, over the steady turn rate.
        check_windows: ``(start, stop)`` rows of the reversals the check used.
        rudder_time_constant, rudder_gain: T and K of ``T r' + r = K delta`` fitted by
            output-error least squares with the logged rudder on the turning circle's
            first half turn (None without a rudder column).
        rudder_check_time_constant, rudder_check_error: the same refitted on the whole
            zig-zag, and the RMS error of the turning-circle model driven by the logged
            rudder over the zig-zag, over the steady turn rate.
        note: why a check was skipped, or "".
    """

    time_constant: float
    gain: float | None
    check_time_constant: float | None
    check_error: float | None
    check_windows: tuple[tuple[int, int], ...] = ()
    rudder_time_constant: float | None = None
    rudder_gain: float | None = None
    rudder_check_time_constant: float | None = None
    rudder_check_error: float | None = None
    note: str = ""

    @property
    def source(self) -> str:
        """``"rudder"`` when the log had a rudder column, else ``"heading"``."""
        return "heading" if self.rudder_time_constant is None else "rudder"


@dataclass(frozen=True)
class TrialFit:
    """Everything :func:`fit_trials` found: the profile and the manoeuvres behind it.

    ``log`` holds the columns used, cleaned: ``yaw`` and ``yaw_cmd`` unwrapped in one
    branch (``yaw_cmd`` = heading + its wrapped offset), ``z``, ``pitch``,
    ``pitch_cmd`` zeros for a 2D log. ``straight_speed`` is the median speed over ground
    of the straight runs, m/s; ``notes`` say which facts were assumed or bounded.
    """

    profile: VehicleProfile
    log: dict[str, np.ndarray]
    turns: tuple[TurnFit, ...]
    zigzags: tuple[ZigzagFit, ...]
    pitch_steps: tuple[PitchStep, ...]
    nomoto: NomotoFit
    straight_speed: float
    source: str = "log"
    notes: tuple[str, ...] = field(default=())

    @property
    def turn(self) -> TurnFit:
        """The turning circle the step response and the Nomoto model were fitted on."""
        return self.turns[0]

    def summary(self) -> dict[str, Any]:
        """The fitted values and checks as plain numbers (angles in degrees)."""
        tf = self.turn
        out: dict[str, Any] = {
            "source": self.source,
            "straight_speed": self.straight_speed,
            "turn_radius_path": tf.radius,
            "turn_radius_circle_fit": tf.circle_radius,
            "steady_turn_rate_deg_s": math.degrees(tf.steady_rate),
            "step_dead_time": tf.dead_time,
            "step_time_constant": tf.time_constant,
            "heading_model": self.nomoto.source,
            "overshoots_deg": [math.degrees(o) for z in self.zigzags for o in z.overshoots],
        }
        nm = self.nomoto
        if nm.check_error is not None:
            out["check_time_constant"] = nm.check_time_constant
            out["check_error"] = nm.check_error
        if nm.rudder_time_constant is not None:
            out["rudder_time_constant"] = nm.rudder_time_constant
            out["rudder_gain"] = nm.rudder_gain
            out["rudder_check_time_constant"] = nm.rudder_check_time_constant
            out["rudder_check_error"] = nm.rudder_check_error
        if nm.note:
            out["check_note"] = nm.note
        if self.pitch_steps:
            out["pitch_steps"] = [
                {"command_deg": math.degrees(p.command), "pitch_deg": math.degrees(p.pitch),
                 "climb_rate": p.climb_rate, "limited": p.limited}
                for p in self.pitch_steps]
        if self.notes:
            out["notes"] = list(self.notes)
        return out


# --------------------------------------------------------------------------- checks


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Maximal runs ``(start, stop)`` of True in a boolean array."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    d = np.flatnonzero(np.diff(m.astype(np.int8)))
    return [(int(a), int(b)) for a, b in zip(d[::2], d[1::2], strict=True)]


def _constant_runs(values: np.ndarray, tol: float, wrap: bool) -> list[tuple[int, int]]:
    """Runs of rows with the same value (consecutive changes within ``tol``)."""
    d = np.diff(values)
    if wrap:
        d = _wrap(d)
    breaks = np.flatnonzero(np.abs(d) > tol) + 1
    edges = np.concatenate([[0], breaks, [values.shape[0]]])
    return [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:], strict=True)]


def _clean(cols: dict[str, np.ndarray], src: str, dimension: int | None
           ) -> tuple[dict[str, np.ndarray], int]:
    """Check the columns and return the cleaned log and its dimension (see module)."""
    if dimension is not None and (isinstance(dimension, bool) or dimension not in (2, 3)):
        raise ConfigError(f"dimension must be 2, 3 or None, got {dimension!r}")
    missing = [c for c in _REQUIRED if c not in cols]
    if missing:
        raise InputError(f"{src}: missing column(s) {', '.join(missing)} "
                         f"(a trial log needs {', '.join(_REQUIRED)}; 3D also "
                         f"{', '.join(_VERTICAL)})")
    if dimension == 3:
        missing = [c for c in _VERTICAL if c not in cols]
        if missing:
            raise InputError(f"{src}: missing column(s) {', '.join(missing)} for a 3D fit")
    n = cols["t"].shape[0]
    for name, v in cols.items():
        if v.shape[0] != n:
            raise InputError(f"{src}: column {name!r} has {v.shape[0]} rows, 't' has {n}")
    if n < MIN_ROWS:
        raise InputError(f"{src}: too short: {n} rows, a trial log needs at least {MIN_ROWS} "
                         "(and every manoeuvre in it)")
    for name, v in cols.items():
        bad = np.flatnonzero(~np.isfinite(v))
        if bad.size:
            k = int(bad[0])
            when = float(cols["t"][k])
            raise InputError(f"{src}: column {name!r} has {bad.size} NaN or infinite "
                             f"value(s), the first at row {k + 1} (t = {when:.6g} s)")
    t = cols["t"]
    dt = np.diff(t)
    back = np.flatnonzero(dt <= 0.0)
    if back.size:
        k = int(back[0]) + 1
        raise InputError(f"{src}: time must increase: row {k + 1} has t = {float(t[k]):.6g} s "
                         f"after t = {float(t[k - 1]):.6g} s")
    slow = np.flatnonzero(dt > MAX_SAMPLE_INTERVAL * (1.0 + 1e-9))
    if slow.size:
        k = int(slow[0]) + 1
        raise InputError(f"{src}: samples {float(dt[k - 1]):.3g} s apart at row {k + 1} "
                         f"(t = {float(t[k]):.6g} s): a trial log needs 2 Hz or faster")
    has_vertical = all(c in cols for c in _VERTICAL)
    if dimension is None:
        steps = "pitch_cmd" in cols and bool(np.any(np.abs(cols["pitch_cmd"]) > PITCH_STEP_MIN))
        vertical = [c for c in ("z", "pitch") if c in cols and bool(np.any(cols[c] != 0.0))]
        if steps:
            dimension = 3
            missing = [c for c in _VERTICAL if c not in cols]
            if missing:
                raise InputError(f"{src}: missing column(s) {', '.join(missing)}: the log "
                                 "has pitch steps, a 3D fit needs z, pitch and pitch_cmd")
        elif vertical:
            raise InputError(f"{src}: no pitch steps (a held pitch_cmd beyond "
                             f"+-{math.degrees(PITCH_STEP_MIN):.0f} deg), but "
                             f"{' and '.join(vertical)} are not zero: a 3D fit needs pitch "
                             "steps up and down; pass dimension=2 to fit the horizontal "
                             "manoeuvres only")
        else:
            dimension = 2
    yaw = np.unwrap(cols["yaw"])
    off = _wrap(cols["yaw_cmd"] - cols["yaw"])
    zeros = np.zeros(n)
    use_v = dimension == 3 and has_vertical
    log = {
        "t": t.copy(), "x": cols["x"].copy(), "y": cols["y"].copy(),
        "z": cols["z"].copy() if use_v else zeros.copy(),
        "yaw": yaw, "yaw_cmd": yaw + off,
        "pitch": cols["pitch"].copy() if use_v else zeros.copy(),
        "pitch_cmd": cols["pitch_cmd"].copy() if use_v else zeros.copy(),
    }
    if "rudder" in cols:
        log["rudder"] = cols["rudder"].copy()
    return log, int(dimension)


# --------------------------------------------------------------------------- fits


def _zoom_search(sse: Callable[[np.ndarray, np.ndarray], np.ndarray],
                 bounds: list[tuple[float, float]], points: int = 25, levels: int = 12
                 ) -> tuple[float, ...]:
    """Minimise ``sse`` over a box by a grid search zooming in on the best point.

    ``sse(*grids)`` takes broadcastable arrays of candidate values (one per parameter)
    and returns their costs. Deterministic; each level shrinks the box 4 times around
    the best point, kept inside ``bounds``.
    """
    lo = np.array([b[0] for b in bounds], dtype=float)
    hi = np.array([b[1] for b in bounds], dtype=float)
    full_lo, full_hi = lo.copy(), hi.copy()
    k = len(bounds)
    best = 0.5 * (lo + hi)
    for _ in range(levels):
        axes = [np.linspace(lo[i], hi[i], points) for i in range(k)]
        grids = np.meshgrid(*axes, indexing="ij")
        cost = sse(*grids)
        cost = np.where(np.isfinite(cost), cost, np.inf)
        idx = np.unravel_index(int(np.argmin(cost)), cost.shape)
        best = np.array([axes[i][idx[i]] for i in range(k)])
        half = (hi - lo) / 8.0
        lo = np.maximum(full_lo, best - half)
        hi = np.minimum(full_hi, best + half)
    return tuple(float(b) for b in best)


def _step_shape(tau: np.ndarray, d: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Heading of a first-order-plus-dead-time rate step of unit rate at ``tau``:
    ``u - T (1 - exp(-u / T))`` with ``u = max(tau - d, 0)`` (``u`` when T = 0)."""
    u = np.maximum(tau - d, 0.0)
    Ts = np.maximum(T, 1e-12)
    with np.errstate(over="ignore", invalid="ignore"):
        g = u - Ts * -np.expm1(-u / Ts)
    return np.where(T > 1e-12, g, u)


def _fit_step(tau: np.ndarray, h: np.ndarray) -> tuple[float, float, float, float]:
    """Fit ``h = R g(tau; d, T)`` (:func:`_step_shape`): ``(R, d, T, rms)``."""
    span = float(tau[-1])

    def sse(d: np.ndarray, T: np.ndarray) -> np.ndarray:
        g = _step_shape(tau, d[..., None], T[..., None])
        gg = np.einsum("...n,...n->...", g, g)
        gh = g @ h
        R = np.where(gg > 0, gh / np.where(gg > 0, gg, 1.0), 0.0)
        return np.einsum("...n,...n->...", h - R[..., None] * g, h - R[..., None] * g)

    d, T = _zoom_search(sse, [(0.0, 0.5 * span), (0.0, 0.5 * span)])
    g = _step_shape(tau, np.float64(d), np.float64(T))
    R = float(g @ h / (g @ g)) if float(g @ g) > 0 else 0.0
    rms = float(np.sqrt(np.mean((h - R * g) ** 2)))
    return R, d, T, rms


def _rates(log: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Yaw rate over each interval (forward difference), rad/s, and its mid time."""
    t, psi = log["t"], log["yaw"]
    return np.diff(psi) / np.diff(t), 0.5 * (t[1:] + t[:-1])


def _find_zigzags(log: Mapping[str, np.ndarray]) -> list[ZigzagFit]:
    psi, cmd, pcmd = log["yaw"], log["yaw_cmd"], log["pitch_cmd"]
    n = psi.shape[0]
    runs = _constant_runs(cmd, HOLD_TOL, wrap=False)
    value = [float(cmd[a]) for a, _ in runs]
    held = [b - a >= 2 and float(np.max(np.abs(pcmd[a:b]))) <= LEVEL_TOL for a, b in runs]
    diffs = [value[i + 1] - value[i] for i in range(len(runs) - 1)]

    def joins(i: int) -> bool:  # runs i and i+1 are consecutive zig-zag holds
        return held[i] and held[i + 1] and abs(diffs[i]) >= ZIGZAG_STEP_MIN

    out = []
    i = 0
    while i < len(runs) - 1:
        if not joins(i):
            i += 1
            continue
        j = i + 1
        ref = abs(diffs[i])
        while (j < len(runs) - 1 and joins(j) and diffs[j] * diffs[j - 1] < 0.0
               and abs(abs(diffs[j]) - ref) <= ZIGZAG_STEP_SPREAD * ref):
            j += 1
        if j - i >= 2:  # at least three holds, two reversals
            holds = tuple((runs[k][0], runs[k][1], value[k]) for k in range(i, j + 1))
            vals = np.array([v for _, _, v in holds])
            base = 0.5 * (float(vals.max()) + float(vals.min()))
            amp = 0.5 * float(np.mean(np.abs(np.diff(vals))))
            overs = []
            for m, (a, _, c) in enumerate(holds):
                s = 1.0 if c > base else -1.0
                end = runs[i + m + 1][1] if i + m + 1 < len(runs) else n
                over = float(np.max(s * (psi[a:end] - c)))
                overs.append(over if over > NUMERICAL_ZERO else 0.0)
            out.append(ZigzagFit(holds, base, amp, tuple(overs)))
            i = j
        else:
            i += 1
    return out


def _find_turns(log: Mapping[str, np.ndarray], exclude: np.ndarray, src: str
                ) -> list[TurnFit]:
    t, x, y, psi = log["t"], log["x"], log["y"], log["yaw"]
    n = t.shape[0]
    off = log["yaw_cmd"] - psi
    mask = (np.abs(off) >= TURN_OFFSET_MIN) & ~exclude & (np.abs(log["pitch_cmd"]) <= LEVEL_TOL)
    best_short = 0.0
    out = []
    for a, b in _runs(mask):
        if b - a < 3:
            continue
        end = min(b, n - 1)  # the command of the last row acts until the next sample
        s = 1 if float(np.median(off[a:b])) > 0 else -1
        turned = s * (psi[end] - psi[a])
        if turned < TURN_MIN_ANGLE:
            best_short = max(best_short, turned)
            continue
        h = s * (psi[a:end + 1] - psi[a])
        steady = a + int(np.argmax(h >= STEADY_AFTER))
        if h[-1] - h[steady - a] < STEADY_MIN_ANGLE or end - steady < 5:
            best_short = max(best_short, turned)
            continue
        fit_stop = a + max(int(np.argmax(h >= FIT_ANGLE)), 10)
        fit_stop = min(fit_stop, end)
        tau = t[a:fit_stop + 1] - t[a]
        R, d, T, rms = _fit_step(tau, h[:fit_stop - a + 1])
        dx, dy = np.diff(x[steady:end + 1]), np.diff(y[steady:end + 1])
        path = float(np.sum(np.hypot(dx, dy)))
        dpsi = float(h[-1] - h[steady - a])
        dur = float(t[end] - t[steady])
        radius = path / dpsi
        circle = _circle_radius(x[steady:end + 1], y[steady:end + 1])
        out.append(TurnFit(a, b, steady, fit_stop, s, float(turned), radius, circle,
                           dpsi / dur, path / dur, R, d, T, rms))
    if not out:
        if best_short >= TURN_SHORT_MIN:
            raise InputError(
                f"{src}: turning circle too short: the heading turned only "
                f"{math.degrees(best_short):.0f} deg with the set-point held ahead; the fit "
                f"needs at least {math.degrees(STEADY_AFTER + STEADY_MIN_ANGLE):.0f} deg "
                "(steady turning is taken after the first full turn)")
        raise InputError(
            f"{src}: no turning circle: a heading set-point held at least "
            f"{math.degrees(TURN_OFFSET_MIN):.0f} deg ahead of the heading while the "
            f"heading turns {math.degrees(STEADY_AFTER + STEADY_MIN_ANGLE):.0f} deg or more")
    return out


def _circle_radius(x: np.ndarray, y: np.ndarray) -> float:
    """Kasa least-squares circle through the points; NaN when they do not span one."""
    if x.shape[0] < 5 or float(np.ptp(x)) + float(np.ptp(y)) < 1e-6:
        return math.nan
    xm, ym = float(np.mean(x)), float(np.mean(y))
    u, v = x - xm, y - ym
    A = np.column_stack([2.0 * u, 2.0 * v, np.ones_like(u)])
    sol, *_ = np.linalg.lstsq(A, u * u + v * v, rcond=None)
    r2 = float(sol[2] + sol[0] ** 2 + sol[1] ** 2)
    return math.sqrt(r2) if r2 > 0 else math.nan


def _find_pitch_steps(log: Mapping[str, np.ndarray]) -> list[PitchStep]:
    t, z, pitch, pcmd = log["t"], log["z"], log["pitch"], log["pitch_cmd"]
    out = []
    for a, b in _constant_runs(pcmd, HOLD_TOL, wrap=False):
        c = float(pcmd[a])
        if abs(c) <= PITCH_STEP_MIN or b - a < 4:
            continue
        m = a + (b - a) // 2
        end = b - 1
        p = float(np.median(pitch[m:b]))
        rate = float((z[end] - z[m]) / (t[end] - t[m]))
        out.append(PitchStep(a, b, c, p, rate, abs(p) < abs(c) - FOLLOW_TOL))
    return out


def _nomoto_response(r0: float, gap: np.ndarray, u: np.ndarray, T: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Free and unit-gain forced yaw-rate responses of ``T r' + r = K delta`` sampled at
    the mid-interval times (``gap`` between them, ``u[k]`` the rudder acting before
    sample ``k + 1``), for every candidate ``T`` (any shape): ``(free, forced)`` with the
    sample axis last; the prediction is ``free + K forced``."""
    T = np.asarray(T, dtype=float)
    m = gap.shape[0] + 1
    free = np.empty(T.shape + (m,))
    forced = np.empty(T.shape + (m,))
    free[..., 0] = r0
    forced[..., 0] = 0.0
    Ts = np.maximum(T, 1e-12)
    for k in range(1, m):
        phi = np.where(T > 1e-12, np.exp(-gap[k - 1] / Ts), 0.0)
        free[..., k] = phi * free[..., k - 1]
        forced[..., k] = phi * forced[..., k - 1] + (1.0 - phi) * u[k - 1]
    return free, forced


def _nomoto_fit(r: np.ndarray, tm: np.ndarray, u: np.ndarray, span: float
                ) -> tuple[float, float]:
    """T and K of ``T r' + r = K delta`` by output-error least squares: the model driven
    by the rudder from the measured first rate, compared with the measured rates."""
    gap = np.diff(tm)

    def gain_cost(T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        free, forced = _nomoto_response(float(r[0]), gap, u, T)
        rest = r - free
        ff = np.einsum("...n,...n->...", forced, forced)
        K = np.where(ff > 0, np.einsum("...n,...n->...", forced, rest)
                     / np.where(ff > 0, ff, 1.0), 0.0)
        e = rest - K[..., None] * forced
        return K, np.einsum("...n,...n->...", e, e)

    (T,) = _zoom_search(lambda T: gain_cost(T)[1], [(0.0, span)], points=41)
    K, _ = gain_cost(np.array(T))
    return T, float(K)


def _rudder_fit(log: Mapping[str, np.ndarray], turn: TurnFit, zz: ZigzagFit,
                r: np.ndarray, tm: np.ndarray, scale: float, src: str) -> dict[str, float]:
    """Gain, and T, K fitted with the rudder on the turn, checked on the zig-zag."""
    rudder = log["rudder"]
    end = min(turn.stop, r.shape[0])
    d_ss = float(np.mean(rudder[turn.steady_start:end]))
    r_ss = float(np.mean(r[turn.steady_start:end]))
    gain = r_ss / d_ss if d_ss != 0.0 else math.nan
    if not gain > 0.0:
        raise InputError(f"{src}: the rudder column does not turn the vehicle as 'rudder > 0 "
                         f"turns to port' says (steady yaw rate {r_ss:.3g} rad/s at rudder "
                         f"{d_ss:.3g} rad); check its sign")
    # intervals k = a .. b - 1; the rudder at row k + 1 acts between the mid-interval
    # times around it
    a, b = turn.start, turn.fit_stop
    T, K = _nomoto_fit(r[a:b], tm[a:b], rudder[a + 1:b], 0.5 * float(tm[b - 1] - tm[a]))
    a, b = zz.start, min(zz.stop, r.shape[0])
    zr, zt, zu = r[a:b], tm[a:b], rudder[a + 1:b]
    free, forced = _nomoto_response(float(zr[0]), np.diff(zt), zu, np.array(T))
    err = float(np.sqrt(np.mean((free + K * forced - zr) ** 2)) / scale)
    Tc, _ = _nomoto_fit(zr, zt, zu, 0.5 * float(zt[-1] - zt[0]))
    return {"gain": gain, "rudder_time_constant": T, "rudder_gain": K,
            "rudder_check_time_constant": Tc, "rudder_check_error": err}


def _nomoto(log: Mapping[str, np.ndarray], turn: TurnFit, zigzags: list[ZigzagFit],
            dt_med: float, src: str) -> NomotoFit:
    r, tm = _rates(log)
    t, psi = log["t"], log["yaw"]
    scale = turn.steady_rate if turn.steady_rate > 0 else abs(turn.rate)
    extra: dict[str, Any] = {"gain": None}
    if "rudder" in log:
        extra = _rudder_fit(log, turn, zigzags[0], r, tm, scale, src)
    T, d, R = turn.time_constant, turn.dead_time, abs(turn.rate)
    if turn.lag < dt_med:
        return NomotoFit(T, check_time_constant=None, check_error=None,
                         note="the heading follows within one sample: nothing to check",
                         **extra)
    windows: list[tuple[int, int, int, float, float]] = []  # (a, e, sign, t_s, r0)
    for zz in zigzags:
        for (_, _, c_prev), (a, b, c) in zip(zz.holds[:-1], zz.holds[1:], strict=True):
            s = 1 if c > c_prev else -1
            goal = 0.25 * abs(c - c_prev)
            moved = s * (psi[a:b] - psi[a]) >= goal
            e = a + int(np.argmax(moved)) if moved.any() else b - 1
            e = max(e, a + 2)
            if e >= r.shape[0] or a < 1:
                continue
            windows.append((a, e, s, float(t[a]), float(r[a - 1])))
    if not windows:  # pragma: no cover - a zig-zag has two reversals inside the log
        return NomotoFit(T, check_time_constant=None, check_error=None,
                         note="no zig-zag reversal inside the log to check on", **extra)
    idx = np.concatenate([np.arange(a, e) for a, e, *_ in windows])
    sgn = np.concatenate([np.full(e - a, s) for a, e, s, *_ in windows])
    ts = np.concatenate([np.full(e - a, t_s) for a, e, _, t_s, _ in windows])
    r0 = np.concatenate([np.full(e - a, q) for a, e, *_, q in windows])
    meas, when = r[idx], tm[idx] - ts

    def predict(d_: np.ndarray, T_: np.ndarray) -> np.ndarray:
        u = when - d_
        Ts = np.maximum(T_, 1e-12)
        with np.errstate(over="ignore", invalid="ignore"):
            decay = np.where(T_ > 1e-12, np.exp(-np.maximum(u, 0.0) / Ts), 0.0)
        return np.where(u <= 0.0, r0, sgn * R + (r0 - sgn * R) * decay)

    err = float(np.sqrt(np.mean((predict(np.float64(d), np.float64(T)) - meas) ** 2)) / scale)
    span = float(np.max(when))

    def sse(d_: np.ndarray, T_: np.ndarray) -> np.ndarray:
        e_ = predict(d_[..., None], T_[..., None]) - meas
        return np.einsum("...n,...n->...", e_, e_)

    _, Tc = _zoom_search(sse, [(0.0, span), (0.0, 4.0 * span)])  # T may outlast the window
    return NomotoFit(T, check_time_constant=Tc, check_error=err,
                     check_windows=tuple((a, e) for a, e, *_ in windows), **extra)


def fit_trials(table: Any, *, hull_radius: float,
               speed_range: tuple[float, float] | None = None, can_stop: bool | None = None,
               dimension: int | None = None) -> TrialFit:
    """Fit a :class:`VehicleProfile` to a trial log (module docstring): the full result.

    Args:
        table: a CSV path, a dict of column arrays or a numpy structured array.
        hull_radius: the hull radius, m (a log cannot show it).
        speed_range: ``(lowest, highest)`` speed, m/s. Default: ``(0, v)`` if the log shows
            the vehicle stopped (below 5 % of v for 1 s), else ``(v, v)``, with v the
            straight runs' speed (a log at one speed shows no other); a note says so.
        can_stop: default ``speed_range[0] == 0``.
        dimension: 2, 3 or None (from the log: 3 when it has pitch steps).

    Raises:
        InputError: a missing column, NaN, time not increasing, samples further apart
            than 0.5 s, too few rows, or a manoeuvre the fit needs not in the log; the
            message names the file (or ``log``) and what is missing.
        ConfigError: a fact out of range (``hull_radius``, ``speed_range``).
    """
    cols, src = _as_columns(table)
    log, dim = _clean(cols, src, dimension)
    t = log["t"]
    n = t.shape[0]
    dt_med = float(np.median(np.diff(t)))
    notes: list[str] = []
    zigzags = _find_zigzags(log)
    if not zigzags:
        raise InputError(f"{src}: no zig-zag: three or more consecutive held, level heading "
                         f"set-points alternating by the same step (>= "
                         f"{math.degrees(ZIGZAG_STEP_MIN):.0f} deg), e.g. base +20, -20, +20, "
                         "-20 deg; the overshoot and the Nomoto check need it")
    in_zz = np.zeros(n, dtype=bool)
    for zz in zigzags:
        in_zz[zz.start:zz.stop] = True
    turns = _find_turns(log, in_zz, src)
    steps = _find_pitch_steps(log) if dim == 3 else []
    # straight runs: speed over ground
    pos = np.column_stack([log["x"], log["y"], log["z"]])
    speed_i = np.linalg.norm(np.diff(pos, axis=0), axis=1) / np.diff(t)
    off = np.abs(log["yaw_cmd"] - log["yaw"])
    in_turn = np.zeros(n, dtype=bool)
    for tf in turns:
        in_turn[tf.start:tf.stop] = True
    # settled straight flight only: a vehicle still unwinding a turn drifts sideways
    rate, _ = _rates(log)
    calm = np.abs(rate) <= STRAIGHT_RATE_FRACTION * max(tf.steady_rate for tf in turns)
    straight = ((off < STRAIGHT_OFFSET_MAX) & (np.abs(log["pitch_cmd"]) <= LEVEL_TOL)
                & ~in_zz & ~in_turn)[:-1] & calm
    if int(straight.sum()) < 5:
        raise InputError(f"{src}: no straight run: a held, level heading set-point within "
                         f"{math.degrees(STRAIGHT_OFFSET_MAX):.0f} deg of the heading for a few "
                         "samples (the nominal speed is measured there)")
    v = float(np.median(speed_i[straight]))
    if not v > 0.0:
        raise InputError(f"{src}: the vehicle does not move in the straight runs "
                         f"(median speed {v:g} m/s)")
    # facts a log cannot show
    stopped = False
    for a, b in _runs(speed_i < STOP_FRACTION * v):
        if t[b] - t[a] >= 1.0:
            stopped = True
            break
    if speed_range is None:
        lo = 0.0 if (can_stop if can_stop is not None else stopped) else v
        speed_range = (lo, v)
        notes.append(f"speed_range not given: ({lo:g}, {v:g}) m/s from the log (it shows "
                     "one speed" + (" and a stop" if lo == 0.0 else "") + ")")
    try:
        lo, hi = (float(s) for s in speed_range)
    except (TypeError, ValueError):
        raise ConfigError(f"speed_range: expected (lowest, highest) in m/s, "
                          f"got {speed_range!r}") from None
    if not lo * 0.98 <= v <= hi * 1.02:
        raise InputError(f"{src}: the straight runs' speed {v:.3f} m/s is outside "
                         f"speed_range ({lo:g}, {hi:g}) m/s")
    speed = min(max(v, lo), hi)
    if can_stop is None:
        can_stop = lo == 0.0
    # turning: the tightest of the turning circles flown (port and starboard)
    radius = max(tf.radius for tf in turns)
    spot = radius <= speed * dt_med
    if spot:
        notes.append(f"turns on the spot: steady radius {radius:.3g} m is within one "
                     f"sample's travel ({speed * dt_med:.3g} m)")
    turn = turns[0]
    nomoto = _nomoto(log, turn, zigzags, dt_med, src)
    if nomoto.note:
        notes.append(f"Nomoto check skipped: {nomoto.note}")
    overshoot = max(o for zz in zigzags for o in zz.overshoots)
    max_pitch = climb = None
    if dim == 3:
        ups = [p for p in steps if p.command > 0]
        downs = [p for p in steps if p.command < 0]
        for name, group in (("up", ups), ("down", downs)):
            if not group:
                raise InputError(f"{src}: no pitch step {name}: a 3D fit needs a held pitch "
                                 f"set-point {'above' if name == 'up' else 'below'} "
                                 f"{'+' if name == 'up' else '-'}"
                                 f"{math.degrees(PITCH_STEP_MIN):.0f} deg (pitch_cmd, rad)")
        pitch_up = max(p.pitch for p in ups)
        pitch_down = -min(p.pitch for p in downs)
        climb_up = max(p.climb_rate for p in ups)
        climb_down = -min(p.climb_rate for p in downs)
        if min(pitch_up, pitch_down, climb_up, climb_down) <= 0.0:
            raise InputError(f"{src}: the pitch steps did not make the vehicle climb and dive "
                             f"(steady pitch {math.degrees(pitch_up):.1f} / "
                             f"{-math.degrees(pitch_down):.1f} deg, climb rate "
                             f"{climb_up:.3f} / {-climb_down:.3f} m/s)")
        max_pitch = min(pitch_up, pitch_down)
        climb = min(climb_up, climb_down)
        if not any(p.limited for p in steps):
            notes.append("climb limits are lower bounds: the vehicle followed every pitch "
                         "set-point (up to "
                         f"{math.degrees(max(abs(p.command) for p in steps)):.0f} deg)")
    profile = VehicleProfile(
        speed=speed, speed_range=(lo, hi), turn_radius=0.0 if spot else radius,
        nomoto_time_constant=nomoto.time_constant, nomoto_gain=nomoto.gain,
        heading_lag=turn.lag, overshoot=overshoot, max_pitch=max_pitch,
        max_climb_rate=climb, can_stop=bool(can_stop), can_turn_on_spot=spot,
        hull_radius=hull_radius, dimension=dim)
    return TrialFit(profile, log, tuple(turns), tuple(zigzags), tuple(steps), nomoto, v,
                    src, tuple(notes))


def identify_log(path_or_table: Any, *, hull_radius: float,
                 speed_range: tuple[float, float] | None = None, can_stop: bool | None = None,
                 dimension: int | None = None) -> VehicleProfile:
    """The :class:`VehicleProfile` of a recorded trial log (:func:`fit_trials`, whose
    result also holds the check of the Nomoto model and every manoeuvre)."""
    return fit_trials(path_or_table, hull_radius=hull_radius, speed_range=speed_range,
                      can_stop=can_stop, dimension=dimension).profile



_STILL: dict[tuple[str, int], VehicleProfile | str] = {}
"""Profile per (vehicle table, dimension), or the trials' error text:
:func:`scenario_vehicle_profile`'s cache."""


def scenario_vehicle_profile(scenario: Any) -> VehicleProfile:
    """The profile of ``scenario``'s vehicle: :func:`identify` on a fresh model of its
    ``[vehicle]`` in still water (a current is a fact of the world), cached per vehicle
    table and dimension, so the design and the collision metrics identify a vehicle once
    per process.

    Raises:
        ConfigError: the trials cannot be flown or fitted (the message says why).
    """
    vehicle = scenario.vehicle
    dump = getattr(vehicle, "model_dump_json", None)
    key = (dump() if callable(dump) else repr(vehicle), int(scenario.dimension))
    if key not in _STILL:
        still = scenario
        if getattr(vehicle, "current", None) is not None:
            still = scenario.model_copy(
                update={"vehicle": vehicle.model_copy(update={"current": None})})
        try:
            _STILL[key] = identify(make_vehicle(still))[0]
        except (ApfnavError, ValueError, FloatingPointError) as exc:
            _STILL[key] = str(exc)
    found = _STILL[key]
    if isinstance(found, str):
        raise ConfigError(f"vehicle: its manoeuvring trials failed ({found}); the design "
                          "needs them: give the [controller] parameters yourself, or "
                          "preset = \"paper\"")
    return found


def avoidance_distance(scenario: Any) -> float | None:
    """The avoidance distance of ``scenario``'s vehicle, m
    (:attr:`apfnav.control.feasibility.Feasibility.avoidance_distance`, which depends on
    the vehicle alone) from :func:`scenario_vehicle_profile`; None when the trials cannot
    be flown or fitted."""
    try:
        profile = scenario_vehicle_profile(scenario)
    except ConfigError:
        return None
    sensor = (SensorProfile(range=1.0, kind="omni") if int(scenario.dimension) == 2
              else SensorProfile.paper_beams(30.0))
    return feasibility(profile, sensor).avoidance_distance
