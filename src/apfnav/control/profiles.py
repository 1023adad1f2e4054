"""Vehicle and sensor facts a parameter design needs, as validated, frozen values.

The paper's future work is "a weighting coefficients design method in consideration of
the detection range of the sensor and the dynamic characteristics of the robot". This
module holds the inputs of such a design, nothing else:

* :class:`VehicleProfile`: what the vehicle can do (speeds, tightest steady turn, heading
  response as a first-order Nomoto model, overshoot, climb limits, hull size). It is
  measured by the manoeuvring trials of :mod:`apfnav.sim.identify` (in the simulator or
  from a log recorded at sea) or written by hand from a vehicle's data sheet.
* :class:`SensorProfile`: what the sensor sees (range and beam directions, or an
  all-round / planar scanner), with the few derived facts a designer asks for.

Units inside the code are SI and radians; the file form (:meth:`VehicleProfile.to_dict`,
:meth:`VehicleProfile.from_dict`) and the beam directions of :class:`SensorProfile` are in
degrees, as in scenario files. Frames are the simulator's (``apfnav.sim.sensors``): world
x, y horizontal, z up; body x forward, y left, z up; a beam's azimuth is measured from the
bow towards +y (port, left), its elevation positive up.

Every value is checked on construction; a bad one raises :class:`~apfnav.errors.ConfigError`
naming the field and the allowed range. numpy only (no simulator imports).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import MISSING, dataclass, fields
from typing import Any

from apfnav.errors import ConfigError, unknown_names

__all__ = ["NAMED_VEHICLES", "SensorProfile", "VehicleProfile", "fls_beams_deg"]

# Physical ranges: generous bounds that catch unit mistakes (deg for rad, mm for m),
# not a judgement on any real vehicle.
MAX_SPEED = 50.0  # m/s
MAX_LENGTH = 10_000.0  # m (turn radius)
MAX_TIME = 1_000.0  # s (time constant, lag)
MAX_GAIN = 1_000.0  # 1/s per rad
MAX_HULL = 100.0  # m
MAX_RANGE = 100_000.0  # m (sensor range)


def _number(owner: str, name: str, value: Any, low: float, high: float, unit: str, *,
            open_low: bool = False, open_high: bool = False) -> float:
    """``value`` as a finite float in the range, else ConfigError ``owner.name: ...``."""
    lo = "(" if open_low else "["
    hi = ")" if open_high else "]"
    allowed = f"a finite number in {lo}{low:g}, {high:g}{hi}{' ' + unit if unit else ''}"
    if isinstance(value, bool):
        raise ConfigError(f"{owner}.{name}: expected {allowed}, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError, OverflowError):  # OverflowError: an int beyond 1e308
        raise ConfigError(f"{owner}.{name}: expected {allowed}, got {value!r}") from None
    if (not math.isfinite(x) or (x <= low if open_low else x < low)
            or (x >= high if open_high else x > high)):
        raise ConfigError(f"{owner}.{name}: expected {allowed}, got {value!r}")
    return x


def _flag(owner: str, name: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ConfigError(f"{owner}.{name}: expected true or false, got {value!r}")
    return value


# --------------------------------------------------------------------------- vehicle


@dataclass(frozen=True)
class VehicleProfile:
    """The facts of a vehicle that a parameter design needs (SI units, radians).

    Attributes:
        speed: nominal (cruise) speed, m/s, in (0, 50].
        speed_range: ``(lowest, highest)`` speed the vehicle can hold, m/s, with
            ``0 <= lowest <= speed <= highest <= 50``. ``lowest`` is 0 exactly when the
            vehicle can stop.
        turn_radius: tightest steady turning radius at the nominal speed, m, in
            [0, 10000]; 0 for a vehicle that turns on the spot.
        nomoto_time_constant: T of the first-order Nomoto model ``T r' + r = K delta``
            of the heading response (r the yaw rate, delta the rudder), s, in [0, 1000];
            0 for a vehicle whose heading follows without delay.
        nomoto_gain: K of the same model, 1/s per rad of rudder, in (0, 1000], or None
            when the rudder was not measured (the design does not need it: the steady
            turn rate ``speed / turn_radius`` is what the rudder limit gives).
        heading_lag: effective heading lag, s, in [0, 1000]: the time by which the
            heading trails an instant turn at the steady rate after a hard heading
            command (the dead time plus the time constant of the fitted step response).
        overshoot: zig-zag overshoot angle, rad, in [0, pi] (deg in files): how far the
            heading goes past a commanded heading it has just reached.
        max_pitch: steepest steady pitch, rad, in (0, pi/2], or None (2D, or not
            measured); a 3D profile needs ``max_pitch`` or ``max_climb_rate``.
        max_climb_rate: fastest steady climb or dive, m/s, in (0, 50], or None.
        can_stop: the vehicle can hold zero speed (``speed_range[0] == 0``).
        can_turn_on_spot: the vehicle turns without moving (``turn_radius == 0``).
        hull_radius: radius of a sphere (3D) or disc (2D) around the hull, m, in (0, 100].
        dimension: 2 (planar) or 3.

    The climb limits hold both ways: ``max_pitch`` and ``max_climb_rate`` are the smaller
    of the climbing and diving values.
    """

    speed: float
    speed_range: tuple[float, float]
    turn_radius: float
    nomoto_time_constant: float
    heading_lag: float
    overshoot: float
    hull_radius: float
    dimension: int
    can_stop: bool
    can_turn_on_spot: bool
    nomoto_gain: float | None = None
    max_pitch: float | None = None
    max_climb_rate: float | None = None

    def __post_init__(self) -> None:
        o = "VehicleProfile"
        set_ = object.__setattr__
        if isinstance(self.dimension, bool) or self.dimension not in (2, 3):
            raise ConfigError(f"{o}.dimension: expected 2 or 3, got {self.dimension!r}")
        set_(self, "dimension", int(self.dimension))
        speed = _number(o, "speed", self.speed, 0.0, MAX_SPEED, "m/s", open_low=True)
        set_(self, "speed", speed)
        try:
            lo, hi = self.speed_range
        except (TypeError, ValueError):
            raise ConfigError(f"{o}.speed_range: expected (lowest, highest) in m/s, "
                              f"got {self.speed_range!r}") from None
        lo = _number(o, "speed_range[0]", lo, 0.0, MAX_SPEED, "m/s")
        hi = _number(o, "speed_range[1]", hi, 0.0, MAX_SPEED, "m/s", open_low=True)
        if not lo <= speed <= hi:
            raise ConfigError(f"{o}.speed_range: expected lowest <= speed = {speed:g} <= "
                              f"highest, got ({lo:g}, {hi:g}) m/s")
        set_(self, "speed_range", (lo, hi))
        set_(self, "turn_radius",
             _number(o, "turn_radius", self.turn_radius, 0.0, MAX_LENGTH, "m"))
        set_(self, "nomoto_time_constant",
             _number(o, "nomoto_time_constant", self.nomoto_time_constant, 0.0, MAX_TIME, "s"))
        if self.nomoto_gain is not None:
            set_(self, "nomoto_gain", _number(o, "nomoto_gain", self.nomoto_gain, 0.0,
                                              MAX_GAIN, "1/s per rad", open_low=True))
        set_(self, "heading_lag", _number(o, "heading_lag", self.heading_lag, 0.0, MAX_TIME, "s"))
        set_(self, "overshoot", _number(o, "overshoot", self.overshoot, 0.0, math.pi,
                                        "rad (0 to 180 deg)"))
        set_(self, "hull_radius",
             _number(o, "hull_radius", self.hull_radius, 0.0, MAX_HULL, "m", open_low=True))
        can_stop = _flag(o, "can_stop", self.can_stop)
        spot = _flag(o, "can_turn_on_spot", self.can_turn_on_spot)
        if can_stop != (lo == 0.0):
            raise ConfigError(
                f"{o}.can_stop: expected {lo == 0.0} for speed_range[0] = {lo:g} m/s "
                "(a vehicle can stop exactly when its lowest speed is 0)")
        if spot != (self.turn_radius == 0.0):
            raise ConfigError(
                f"{o}.can_turn_on_spot: expected {self.turn_radius == 0.0} for turn_radius = "
                f"{self.turn_radius:g} m (a vehicle turns on the spot exactly when its "
                "tightest turning radius is 0)")
        if self.max_pitch is not None:
            set_(self, "max_pitch", _number(o, "max_pitch", self.max_pitch, 0.0, 0.5 * math.pi,
                                            "rad (0 to 90 deg)", open_low=True))
        if self.max_climb_rate is not None:
            set_(self, "max_climb_rate", _number(o, "max_climb_rate", self.max_climb_rate, 0.0,
                                                 MAX_SPEED, "m/s", open_low=True))
        climb = self.max_pitch is not None or self.max_climb_rate is not None
        if self.dimension == 2 and climb:
            raise ConfigError(f"{o}.max_pitch: expected None for a 2D vehicle (and "
                              "max_climb_rate None), got a climb limit")
        if self.dimension == 3 and not climb:
            raise ConfigError(f"{o}.max_pitch: a 3D vehicle needs max_pitch (rad, in (0, pi/2]) "
                              "or max_climb_rate (m/s, in (0, 50]), got neither")

    # ------------------------------------------------------------------ derived facts
    @property
    def max_turn_rate(self) -> float:
        """Steady yaw rate of the tightest turn at the nominal speed, rad/s
        (``speed / turn_radius``; inf for a vehicle that turns on the spot)."""
        return math.inf if self.turn_radius == 0.0 else self.speed / self.turn_radius

    @property
    def lag_distance(self) -> float:
        """Distance run during the heading lag at the nominal speed, m."""
        return self.speed * self.heading_lag

    # ------------------------------------------------------------------ file form
    def to_dict(self) -> dict[str, Any]:
        """Plain values for a file (TOML, JSON): SI units, angles in degrees (keys ending
        in ``_deg``); None values are left out. :meth:`from_dict` reads it back."""
        out: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if value is None:
                continue
            if f.name in _ANGLES:
                out[f"{f.name}_deg"] = math.degrees(value)
            elif f.name == "speed_range":
                out[f.name] = list(value)
            else:
                out[f.name] = value
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> VehicleProfile:
        """The profile of :meth:`to_dict`'s form (angles in degrees); unknown keys raise
        ConfigError naming them."""
        if not isinstance(data, Mapping):
            raise ConfigError(f"VehicleProfile: expected a table, got {type(data).__name__}")
        names = [f.name for f in fields(cls)]
        file_names = [f"{n}_deg" if n in _ANGLES else n for n in names]
        unknown = [k for k in data if k not in file_names]
        if unknown:
            raise ConfigError("VehicleProfile: " + unknown_names(unknown, file_names, "key"))
        kwargs: dict[str, Any] = {}
        for name, key in zip(names, file_names, strict=True):
            if key not in data:
                continue
            value = data[key]
            if name in _ANGLES:
                v = _number("VehicleProfile", key, value, -math.inf, math.inf, "deg",
                            open_low=True, open_high=True)
                value = math.radians(v)
            elif name == "speed_range" and isinstance(value, list):
                value = tuple(value)
            kwargs[name] = value
        missing = [k for n, k in zip(names, file_names, strict=True)
                   if n not in kwargs and n in _REQUIRED]
        if missing:
            raise ConfigError(f"VehicleProfile: missing key(s) {', '.join(missing)}")
        return cls(**kwargs)


_ANGLES = frozenset({"overshoot", "max_pitch"})
_REQUIRED = frozenset(f.name for f in fields(VehicleProfile) if f.default is MISSING)


# --------------------------------------------------------------------------- sensor

#: Paper's beams (deg): forward, left-down, right-down; as ``apfnav.sim.sensors.PAPER_BEAMS``.
PAPER_BEAMS_DEG: tuple[tuple[float, float], ...] = ((0.0, 0.0), (30.0, -30.0), (-30.0, -30.0))
#: Forward-looking sonar fan (deg), as ``apfnav.scenarios.generators.FLS_*``: a 120 deg
#: horizontal fan every 5 deg in three rows 8 deg apart.
FLS_AZIMUTHS_DEG: tuple[float, ...] = tuple(float(a) for a in range(-60, 61, 5))
FLS_ELEVATIONS_DEG: tuple[float, ...] = (-8.0, 0.0, 8.0)
#: Width (deg) and azimuths per row of that fan: the defaults of :func:`fls_beams_deg`.
FLS_FAN_WIDTH_DEG = 120.0
FLS_FAN_BEAMS = 25
#: Bounds of the fan: width in (0, 180] deg, 2 to 300 azimuths per row (3 rows).
FLS_MAX_FAN_WIDTH_DEG = 180.0
FLS_MIN_FAN_BEAMS = 2
FLS_MAX_FAN_BEAMS = 300


def fls_beams_deg(fan_width_deg: float = FLS_FAN_WIDTH_DEG,
                  fan_beams: int = FLS_FAN_BEAMS) -> tuple[tuple[float, float], ...]:
    """The beams of the forward-looking multibeam sonar, ``(azimuth, elevation)`` in deg
    (body frame: azimuth from the bow towards port, elevation up): the paper's two oblique
    beams (``PAPER_BEAMS_DEG`` not looking straight ahead), then for each elevation of
    ``FLS_ELEVATIONS_DEG`` a row of ``fan_beams`` azimuths spread evenly over
    ``fan_width_deg`` centred on the bow (``-w/2 + i w / (n - 1)``). The defaults (120
    deg, 25 beams per row: every 5 deg) give the 77 beams of the generators' ``sensor =
    "fls"`` and of a scenario's ``[sensor] model = "fls"``, the same floats.

    Raises:
        ConfigError: ``fan_width_deg`` outside (0, 180] or ``fan_beams`` not an integer
            in [2, 300].
    """
    width = _number("SensorProfile", "fan_width_deg", fan_width_deg, 0.0,
                    FLS_MAX_FAN_WIDTH_DEG, "deg", open_low=True)
    if (isinstance(fan_beams, bool) or not isinstance(fan_beams, int)
            or not FLS_MIN_FAN_BEAMS <= fan_beams <= FLS_MAX_FAN_BEAMS):
        raise ConfigError(f"SensorProfile.fan_beams: expected an integer in "
                          f"[{FLS_MIN_FAN_BEAMS}, {FLS_MAX_FAN_BEAMS}], got {fan_beams!r}")
    half, step = 0.5 * width, width / (fan_beams - 1)
    azimuths = tuple(-half + i * step for i in range(fan_beams))
    oblique = tuple(b for b in PAPER_BEAMS_DEG if b[1] != 0.0)
    return oblique + tuple((a, e) for e in FLS_ELEVATIONS_DEG for a in azimuths)


_KINDS = ("beams", "omni", "lidar")
LIDAR_RAYS = 720
"""Rays of a lidar profile that does not say (the simulator's LidarSensor default)."""
OMNI_RAYS = 64
"""Rays of an all-round profile that does not say (the simulator's OmniSensor default)."""
MAX_RAYS = 100_000
"""Most rays of a lidar profile."""
LEVEL_TOLERANCE_DEG = 1.0
"""A beam within this many degrees of the horizontal looks ahead at cruise depth."""


@dataclass(frozen=True)
class SensorProfile:
    """What a range sensor sees, for a parameter design.

    Attributes:
        range: detection range, m, in (0, 100000].
        beams_deg: the beams of a beam sonar (``kind="beams"``): ``(azimuth, elevation)``
            pairs in degrees, body frame (azimuth from the bow towards port/left, in
            [-360, 360]; elevation positive up, in [-90, 90]), as the ``[[sensor.beams]]``
            of a scenario file and :class:`apfnav.sim.sensors.Beam` (there in rad).
        kind: ``"beams"`` (body-fixed beams, 3D; the default when ``beams_deg`` is given),
            ``"omni"`` (all-round, 2D or 3D) or ``"lidar"`` (planar scan centred on the
            heading, 2D).
        fov_deg: field of view of a lidar, deg, in (0, 360] (default 270, the simulator's
            :class:`~apfnav.sim.sensors.LidarSensor`); lidar only.
        rays: number of rays of a lidar's scan, an integer in [1, 100000] (default 720,
            the simulator's :class:`~apfnav.sim.sensors.LidarSensor`, a Hokuyo UTM-30LX
            class scanner); lidar only. It sets the angular step
            (:attr:`angular_step`): how densely the scan samples an obstacle's outline.
        false_rate: probability per ray and scan of a spurious return (a fish, bubbles,
            the sea surface), in [0, 1] (default 0): the design confirms stored
            coordinates when it is above 0.
        noise_std: standard deviation of the measured range, m, in [0, 100000] (default
            0): the design merges the scatter of one surface's returns into one stored
            coordinate.

    Examples::

        SensorProfile(range=30, beams_deg=[(0, 0), (30, -30), (-30, -30)])
        SensorProfile.paper_beams(range=30)        # the same
        SensorProfile.forward_looking(range=30)    # the FLS fan of the generators
        SensorProfile(range=30, kind="omni")
        SensorProfile(range=30, kind="lidar", fov_deg=270)
        SensorProfile(range=30, kind="lidar", fov_deg=270, rays=720)  # the same
    """

    range: float
    beams_deg: tuple[tuple[float, float], ...] = ()
    kind: str | None = None
    fov_deg: float | None = None
    rays: int | None = None
    false_rate: float = 0.0
    noise_std: float = 0.0

    def __post_init__(self) -> None:
        o = "SensorProfile"
        set_ = object.__setattr__
        set_(self, "range", _number(o, "range", self.range, 0.0, MAX_RANGE, "m", open_low=True))
        try:
            raw = tuple(self.beams_deg)
        except TypeError:
            raise ConfigError(f"{o}.beams_deg: expected a list of (azimuth, elevation) in deg, "
                              f"got {self.beams_deg!r}") from None
        kind = self.kind
        if kind is None:
            kind = "beams"
        if kind not in _KINDS:
            raise ConfigError(f"{o}.kind: expected one of {', '.join(_KINDS)}, got {kind!r}")
        set_(self, "kind", kind)
        beams = []
        for i, b in enumerate(raw):
            try:
                az, el = b
            except (TypeError, ValueError):
                raise ConfigError(f"{o}.beams_deg[{i}]: expected (azimuth, elevation) in deg, "
                                  f"got {b!r}") from None
            az = _number(o, f"beams_deg[{i}].azimuth", az, -360.0, 360.0, "deg")
            el = _number(o, f"beams_deg[{i}].elevation", el, -90.0, 90.0, "deg")
            beams.append((az, el))
        if kind == "beams" and not beams:
            raise ConfigError(f"{o}.beams_deg: a beam sonar needs at least one "
                              "(azimuth, elevation) beam, got none")
        if kind != "beams" and beams:
            raise ConfigError(f"{o}.beams_deg: only kind='beams' takes beams, not {kind!r}")
        set_(self, "beams_deg", tuple(beams))
        if kind == "lidar":
            fov = 270.0 if self.fov_deg is None else self.fov_deg
            set_(self, "fov_deg", _number(o, "fov_deg", fov, 0.0, 360.0, "deg", open_low=True))
        elif self.fov_deg is not None:
            raise ConfigError(f"{o}.fov_deg: only kind='lidar' takes a field of view, "
                              f"not {kind!r}")
        if kind == "lidar":
            rays = LIDAR_RAYS if self.rays is None else self.rays
            if (isinstance(rays, bool) or not isinstance(rays, int)
                    or not 1 <= rays <= MAX_RAYS):
                raise ConfigError(f"{o}.rays: expected an integer in [1, {MAX_RAYS}], "
                                  f"got {rays!r}")
            set_(self, "rays", int(rays))
        elif self.rays is not None:
            raise ConfigError(f"{o}.rays: only kind='lidar' takes a ray count, not {kind!r}")
        set_(self, "false_rate", _number(o, "false_rate", self.false_rate, 0.0, 1.0, ""))
        set_(self, "noise_std", _number(o, "noise_std", self.noise_std, 0.0, MAX_RANGE, "m"))

    # ------------------------------------------------------------------ presets
    @classmethod
    def paper_beams(cls, range: float = 30.0) -> SensorProfile:
        """The paper's three beams: forward, and 30 deg left and right, 30 deg down
        (``apfnav.sim.sensors.PAPER_BEAMS``)."""
        return cls(range=range, beams_deg=PAPER_BEAMS_DEG)

    @classmethod
    def forward_looking(cls, range: float = 30.0, fan_width_deg: float = FLS_FAN_WIDTH_DEG,
                        fan_beams: int = FLS_FAN_BEAMS) -> SensorProfile:
        """The forward-looking multibeam sonar of a scenario's ``[sensor] model = "fls"``
        and of the generators' ``sensor = "fls"`` (:func:`fls_beams_deg`): the paper's two
        oblique beams, then a fan of ``fan_beams`` azimuths over ``fan_width_deg`` (default
        -60 to 60 deg every 5 deg) in rows at elevations -8, 0 and 8 deg (77 beams)."""
        return cls(range=range, beams_deg=fls_beams_deg(fan_width_deg, fan_beams))

    # ------------------------------------------------------------------ derived facts
    @property
    def dimensions(self) -> frozenset[int]:
        """The world dimensions the sensor works in: beams 3D, lidar 2D, omni both."""
        return {"beams": frozenset({3}), "lidar": frozenset({2}),
                "omni": frozenset({2, 3})}[self.kind]

    @property
    def azimuths(self) -> tuple[float, ...]:
        """Beam azimuths, rad, wrapped to [-pi, pi) (beams only; empty otherwise)."""
        return tuple(_wrap(math.radians(a)) for a, _ in self.beams_deg)

    @property
    def elevations(self) -> tuple[float, ...]:
        """Beam elevations, rad (beams only; empty otherwise)."""
        return tuple(math.radians(e) for _, e in self.beams_deg)

    @property
    def max_azimuth(self) -> float:
        """The widest azimuth seen either side of the bow, rad, in [0, pi]: the largest
        ``|azimuth|`` of the beams, half the lidar's field of view, pi for all-round."""
        if self.kind == "omni":
            return math.pi
        if self.kind == "lidar":
            return math.radians(0.5 * self.fov_deg)
        return max(abs(a) for a in self.azimuths)

    @property
    def ray_count(self) -> int:
        """Rays a scan casts: one per beam of a beam sonar, the lidar's rays,
        :data:`OMNI_RAYS` for an all-round sensor (its profile has no ray count). With
        :attr:`false_rate` it gives the false echoes a scan returns
        (``ray_count * false_rate``)."""
        if self.kind == "beams":
            return len(self.beams_deg)
        if self.kind == "lidar":
            return int(self.rays)
        return OMNI_RAYS

    @property
    def angular_step(self) -> float | None:
        """Angle between neighbouring rays of a lidar's scan, rad: ``fov / (rays - 1)``
        (the rays span the field of view end to end), ``2 pi / rays`` for a full circle,
        the field of view itself for a single ray; None for other kinds."""
        if self.kind != "lidar":
            return None
        fov = math.radians(self.fov_deg)
        if self.rays == 1:
            return fov
        if self.fov_deg >= 360.0 - 1e-9:
            return 2.0 * math.pi / self.rays
        return fov / (self.rays - 1)

    @property
    def looks_ahead(self) -> bool:
        """True when something looks forward at the vehicle's own depth: a beam within
        ``LEVEL_TOLERANCE_DEG`` (1 deg) of the horizontal and less than 90 deg off the
        bow; always for an all-round sensor or a lidar (its fan is centred on the bow)."""
        if self.kind != "beams":
            return True
        return any(abs(e) <= LEVEL_TOLERANCE_DEG and abs(math.degrees(a)) < 90.0
                   for a, (_, e) in zip(self.azimuths, self.beams_deg, strict=True))

    @property
    def forward_range(self) -> float:
        """How far ahead along the track, at the vehicle's depth, an obstacle is first
        seen, m: ``range * cos(azimuth)`` of the most forward level beam (the range for
        an all-round sensor or a lidar; 0 when nothing looks ahead)."""
        if self.kind != "beams":
            return self.range
        reach = [self.range * math.cos(a)
                 for a, (_, e) in zip(self.azimuths, self.beams_deg, strict=True)
                 if abs(e) <= LEVEL_TOLERANCE_DEG and abs(math.degrees(a)) < 90.0]
        return max(reach, default=0.0)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


# --------------------------------------------------------------------------- named vehicles

NAMED_VEHICLES: dict[str, VehicleProfile] = {
    # the simulator's REMUS 100 class AUV (Fossen's MSS parameters, model "auv", 1.5 m/s),
    # as identified by apfnav.sim.identify.identify("auv") (tests/sim check they agree)
    "remus100": VehicleProfile(
        speed=1.5116, speed_range=(1.2, 2.5006), turn_radius=20.793,
        nomoto_time_constant=1.3991, heading_lag=1.6606, overshoot=0.0037635,
        hull_radius=0.5, dimension=3, can_stop=False, can_turn_on_spot=False,
        nomoto_gain=0.27705, max_pitch=0.37342, max_climb_rate=0.50264),
    # the ideal point robot of the paper's 2D simulation (deadlock-2d: 1 m/s, 0.3 m)
    "point": VehicleProfile(
        speed=1.0, speed_range=(0.0, 1.0), turn_radius=0.0, nomoto_time_constant=0.0,
        heading_lag=0.0, overshoot=0.0, hull_radius=0.3, dimension=2, can_stop=True,
        can_turn_on_spot=True),
    # BARN's ground robot (Jackal class unicycle, 2 m/s, 2 rad/s, 0.22 m disc), as
    # identified by identify("unicycle")
    "jackal": VehicleProfile(
        speed=2.0, speed_range=(0.0, 2.0), turn_radius=0.0, nomoto_time_constant=0.17004,
        heading_lag=0.23480, overshoot=0.0, hull_radius=0.22, dimension=2, can_stop=True,
        can_turn_on_spot=True),
}
"""Vehicle profiles by name (see the comments): what the named presets of
:mod:`apfnav.control.presets` are designed for."""
