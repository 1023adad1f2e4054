"""Can this sensor serve this vehicle? The geometric figures of an avoidance manoeuvre.

The paper's future work is "a weighting coefficients design method in consideration of
the detection range of the sensor and the dynamic characteristics of the robot". Before
any weight is chosen, geometry alone says how far ahead and how wide a vehicle must see
to avoid what is in front of it. :func:`feasibility` states it from a
:class:`~apfnav.control.profiles.VehicleProfile` and a
:class:`~apfnav.control.profiles.SensorProfile`:

* **lag run** ``L = v * lag`` (m): the vehicle runs straight on for its heading lag before
  the turn takes hold;
* **turning away from a wall across the track** (m): ``L + R + hull``: the lag run, then
  the advance of a 90 deg turn on the tightest radius ``R`` (a circle's advance at 90 deg
  is its radius), then the hull. A vehicle that can stop or turn on the spot needs only
  ``L + hull`` (its braking distance is not in the profile; the lag run stands for it);
* **stepping aside** by a lateral offset ``s`` (m): ``L + sqrt(s (2R - s))`` for
  ``s <= R`` (the advance of the arc of radius ``R`` that ends ``s`` to the side), ``L +
  R`` beyond (after 90 deg the vehicle moves sideways); ``L`` for a vehicle that turns
  on the spot;
* **climbing over** an obstacle of height ``h`` (m, 3D): ``L + (h + hull) / tan(gamma)``,
  ``gamma`` the steepest steady climb (the smaller of ``max_pitch`` and ``asin(climb rate
  / v)``);
* **bearing of the turn's end** (rad): seen from where the vehicle starts to react, the
  end of its 90 deg avoiding turn lies ``atan2(R, L + R)`` off the track (90 deg for a
  vehicle that turns on the spot): the water it turns into, which the sensor should see
  at the vehicle's depth before the turn.

Against these stand the sensor's facts: its forward range at the vehicle's depth
(:attr:`~apfnav.control.profiles.SensorProfile.forward_range`) and the widest angle off
the track it sees, at any elevation and at the vehicle's depth (level beams, within 1 deg
of the horizontal). :attr:`Feasibility.avoidance_distance` is the wall figure: the
conservative distance a collision classifier compares a hit's first-detection distance
with (a hit on something first seen farther than this was avoidable whatever its shape:
a control failure, not a sensing one).

Units: m, s, rad (``*_deg`` properties in degrees). numpy/stdlib only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from apfnav.control.profiles import LEVEL_TOLERANCE_DEG, SensorProfile, VehicleProfile
from apfnav.errors import ConfigError

__all__ = ["Feasibility", "climb_distance", "feasibility", "sidestep_distance",
           "view_capacity"]

DEFAULT_SIDESTEP = 4.0
"""Lateral offset of the default sidestep figure, m (an obstacle edge 4 m into the track:
e.g. a 6 m pillar 2.5 m off the track with a 0.5 m hull)."""

DEFAULT_CLIMB = 10.0
"""Height of the default climb figure, m (3D)."""


def sidestep_distance(vehicle: VehicleProfile, offset: float) -> float:
    """Advance needed to step aside by ``offset`` m, m: ``L + sqrt(s (2R - s))`` for
    ``s <= R``, ``L + R`` beyond, ``L`` for a vehicle that turns on the spot (``L`` the
    lag run ``v * lag``, ``R`` the turning radius). The hull is not added: pass the
    offset the hull's edge must move."""
    s = _length("offset", offset)
    lag = vehicle.lag_distance
    r = vehicle.turn_radius
    if vehicle.can_turn_on_spot:
        return lag
    if s >= r:
        return lag + r
    return lag + math.sqrt(s * (2.0 * r - s))


def climb_angle(vehicle: VehicleProfile) -> float | None:
    """Steepest steady climb, rad: the smaller of ``max_pitch`` and ``asin(max_climb_rate
    / speed)``; None for a 2D vehicle."""
    if vehicle.dimension == 2:
        return None
    angles = []
    if vehicle.max_pitch is not None:
        angles.append(vehicle.max_pitch)
    if vehicle.max_climb_rate is not None:
        angles.append(math.asin(min(vehicle.max_climb_rate / vehicle.speed, 1.0)))
    return min(angles)


def climb_distance(vehicle: VehicleProfile, height: float) -> float | None:
    """Advance needed to climb over an obstacle ``height`` m high, m: ``L + (height +
    hull) / tan(gamma)`` (``gamma``: :func:`climb_angle`); None for a 2D vehicle."""
    h = _length("height", height)
    gamma = climb_angle(vehicle)
    if gamma is None:
        return None
    if gamma >= 0.5 * math.pi - 1e-12:
        return vehicle.lag_distance
    return vehicle.lag_distance + (h + vehicle.hull_radius) / math.tan(gamma)


def wall_distance(vehicle: VehicleProfile) -> float:
    """Distance ahead needed to turn away from a wall across the track, m: ``L + R +
    hull``, or ``L + hull`` for a vehicle that can stop or turn on the spot."""
    if vehicle.can_stop or vehicle.can_turn_on_spot:
        return vehicle.lag_distance + vehicle.hull_radius
    return vehicle.lag_distance + vehicle.turn_radius + vehicle.hull_radius


def turn_bearing(vehicle: VehicleProfile) -> float:
    """Bearing off the track of the end of a 90 deg avoiding turn, seen from where the
    vehicle starts to react, rad: ``atan2(R, L + R)``; pi/2 for a vehicle that turns on
    the spot (it may move off at right angles at once)."""
    if vehicle.can_turn_on_spot:
        return 0.5 * math.pi
    return math.atan2(vehicle.turn_radius, vehicle.lag_distance + vehicle.turn_radius)


def level_azimuth(sensor: SensorProfile) -> float:
    """The widest azimuth seen either side of the bow at the vehicle's own depth, rad:
    of the beams within 1 deg of the horizontal (0 when there is none); the sensor's
    :attr:`~apfnav.control.profiles.SensorProfile.max_azimuth` for an all-round sensor
    or a lidar."""
    if sensor.kind != "beams":
        return sensor.max_azimuth
    level = [abs(a) for a, (_, e) in zip(sensor.azimuths, sensor.beams_deg, strict=True)
             if abs(e) <= LEVEL_TOLERANCE_DEG]
    return max(level, default=0.0)


def level_spacing(sensor: SensorProfile) -> float:
    """The widest angle between two neighbouring beams seen at the vehicle's own depth
    (beams within 1 deg of the horizontal, sorted by azimuth), rad: a surface between two
    such beams can come closer than any return by up to half that angle times its
    distance. 0 for fewer than two level beams, and for an all-round sensor or a lidar
    (their rays are dense: the design does not need it)."""
    if sensor.kind != "beams":
        return 0.0
    level = sorted(a for a, (_, e) in zip(sensor.azimuths, sensor.beams_deg, strict=True)
                   if abs(e) <= LEVEL_TOLERANCE_DEG)
    gaps = [b - a for a, b in zip(level, level[1:], strict=False) if b - a > 1e-12]
    return max(gaps, default=0.0)


def view_capacity(sensor: SensorProfile, merge_distance: float) -> int | None:
    """Stored coordinates a beam sonar's view of one surface needs, merged
    ``merge_distance`` m apart: ``n (max(1, (S g / merge)^2) + 1)``, ``n`` the beams,
    ``S`` the range, ``g`` :func:`level_spacing` (rad).

    At the range, neighbouring beams' returns lie ``S g`` apart: a surface across the
    whole view (a wall, a seabed) fills ``max(1, (S g / merge)^2)`` merged coordinates per
    beam as the vehicle closes on it (the returns sweep the gaps), and one scan more must
    fit beside them (an escape pins what is stored within the range; the next scan must
    still be stored). None for a sensor that is not a beam sonar or has fewer than two
    level beams (no spacing to go by)."""
    merge = _length("merge_distance", merge_distance)
    gap = level_spacing(sensor)
    if sensor.kind != "beams" or gap <= 0.0 or merge <= 0.0:
        return None
    n = len(sensor.beams_deg)
    per_beam = max(1.0, (sensor.range * gap / merge) ** 2)
    return math.ceil(n * (per_beam + 1.0) - 1e-9)


@dataclass(frozen=True)
class Feasibility:
    """The geometric figures of avoidance for one vehicle and one sensor (m, rad).

    Attributes:
        lag_distance: run during the heading lag at cruise speed, m.
        wall_distance: distance ahead needed to turn away from a wall across the
            track, m (lag run + 90 deg advance R + hull; lag run + hull for a vehicle
            that can stop or turn on the spot).
        sidestep_offset: lateral offset of the sidestep figure, m.
        sidestep_distance: advance needed to step aside by ``sidestep_offset``, m.
        climb_height: height of the climb figure, m (None in 2D).
        climb_distance: advance needed to climb over ``climb_height`` plus the hull, m
            (None in 2D).
        climb_angle: steepest steady climb, rad (None in 2D).
        turn_bearing: bearing off the track of the end of the avoiding 90 deg turn,
            seen from where the turn starts, rad.
        forward_range: how far ahead along the track, at the vehicle's depth, the
            sensor sees, m.
        max_azimuth: widest angle off the track the sensor sees at any elevation, rad.
        level_azimuth: widest angle off the track the sensor sees at the vehicle's
            depth, rad.
        looks_ahead: something looks ahead at the vehicle's depth.
        avoidance_distance: the distance a collision classifier compares a hit's
            first-detection distance with, m: ``wall_distance`` (conservative: a hit on
            something first seen farther than this was avoidable whatever its shape).
        warnings: plain sentences on what the sensor cannot see far or wide enough.
    """

    lag_distance: float
    wall_distance: float
    sidestep_offset: float
    sidestep_distance: float
    climb_height: float | None
    climb_distance: float | None
    climb_angle: float | None
    turn_bearing: float
    forward_range: float
    max_azimuth: float
    level_azimuth: float
    looks_ahead: bool
    avoidance_distance: float
    warnings: tuple[str, ...]

    @property
    def feasible(self) -> bool:
        """No warning: the sensor sees far and wide enough for every figure."""
        return not self.warnings

    @property
    def turn_bearing_deg(self) -> float:
        """:attr:`turn_bearing` in degrees."""
        return math.degrees(self.turn_bearing)

    @property
    def level_azimuth_deg(self) -> float:
        """:attr:`level_azimuth` in degrees."""
        return math.degrees(self.level_azimuth)

    @property
    def max_azimuth_deg(self) -> float:
        """:attr:`max_azimuth` in degrees."""
        return math.degrees(self.max_azimuth)

    def lines(self) -> list[str]:
        """The figures as short printable lines (m, deg)."""
        out = [f"lag run {self.lag_distance:.2f} m",
               f"turn away from a wall across the track: {self.wall_distance:.2f} m",
               f"step aside {self.sidestep_offset:g} m: {self.sidestep_distance:.2f} m"]
        if self.climb_distance is not None:
            out.append(f"climb over {self.climb_height:g} m (at "
                       f"{math.degrees(self.climb_angle):.1f} deg): "
                       f"{self.climb_distance:.2f} m")
        out += [f"end of the avoiding turn: {self.turn_bearing_deg:.1f} deg off the track",
                f"sensor: {self.forward_range:.1f} m ahead, {self.level_azimuth_deg:.1f} deg "
                f"either side at the vehicle's depth ({self.max_azimuth_deg:.1f} deg at any "
                "elevation)",
                f"avoidance distance {self.avoidance_distance:.2f} m"]
        return out


def feasibility(vehicle: VehicleProfile, sensor: SensorProfile, *,
                sidestep: float = DEFAULT_SIDESTEP,
                climb: float | None = None) -> Feasibility:
    """The figures of avoidance for ``vehicle`` with ``sensor`` (module docstring).

    Args:
        vehicle: the vehicle's facts.
        sensor: the sensor's facts.
        sidestep: lateral offset of the sidestep figure, m (>= 0; default 4).
        climb: height of the climb figure, m (>= 0; 3D only). None (the default) gives
            the figure for :data:`DEFAULT_CLIMB` (10 m) without a warning: a 3D vehicle
            may turn instead of climbing; a height given warns when it cannot be climbed
            within the forward range.

    Warnings (plain sentences, in :attr:`Feasibility.warnings`) when nothing looks ahead
    at the vehicle's depth, when the forward range is shorter than the wall, sidestep or
    climb figure, when the sensor sees narrower at the vehicle's depth than the bearing
    of the avoiding turn's end, and when the sensor's kind does not fit the vehicle's
    dimension.
    """
    if not isinstance(vehicle, VehicleProfile):
        raise ConfigError(f"vehicle: expected a VehicleProfile, got {type(vehicle).__name__}")
    if not isinstance(sensor, SensorProfile):
        raise ConfigError(f"sensor: expected a SensorProfile, got {type(sensor).__name__}")
    wall = wall_distance(vehicle)
    side = sidestep_distance(vehicle, sidestep)
    height = DEFAULT_CLIMB if climb is None else _length("climb", climb)
    climb_h = height if vehicle.dimension == 3 else None
    climb_d = climb_distance(vehicle, height) if vehicle.dimension == 3 else None
    gamma = climb_angle(vehicle)
    bearing = turn_bearing(vehicle)
    fwd = sensor.forward_range
    level = level_azimuth(sensor)
    warnings: list[str] = []
    if vehicle.dimension not in sensor.dimensions:
        warnings.append(f"a {sensor.kind} sensor works in "
                        f"{' or '.join(f'{d}D' for d in sorted(sensor.dimensions))}; "
                        f"this vehicle is {vehicle.dimension}D")
    if not sensor.looks_ahead:
        warnings.append("nothing looks ahead at cruise depth: no beam lies within "
                        f"{LEVEL_TOLERANCE_DEG:g} deg of the horizontal and less than 90 deg "
                        "off the bow, so an obstacle across the track at the vehicle's depth "
                        "is seen late or not at all")
    if fwd < wall:
        warnings.append(f"this sensor sees {fwd:.0f} m ahead; this vehicle needs {wall:.0f} m "
                        "to turn away from a wall across its track")
    elif fwd < side:
        warnings.append(f"this sensor sees {fwd:.0f} m ahead; this vehicle needs {side:.0f} m "
                        f"to step {sidestep:g} m aside")
    if climb is not None and climb_d is not None and fwd < climb_d:
        warnings.append(f"this sensor sees {fwd:.0f} m ahead; this vehicle needs "
                        f"{climb_d:.0f} m to climb over an obstacle {climb_h:g} m high")
    if sensor.looks_ahead and level + 1e-9 < bearing:
        warnings.append(f"this sensor sees {math.degrees(level):.0f} deg either side of the "
                        "track at the vehicle's depth; the turn away from an obstacle ahead "
                        f"ends {math.degrees(bearing):.0f} deg off the track, in water it "
                        "has not seen")
    return Feasibility(
        lag_distance=vehicle.lag_distance, wall_distance=wall,
        sidestep_offset=float(sidestep), sidestep_distance=side,
        climb_height=climb_h, climb_distance=climb_d, climb_angle=gamma,
        turn_bearing=bearing, forward_range=fwd, max_azimuth=sensor.max_azimuth,
        level_azimuth=level, looks_ahead=sensor.looks_ahead, avoidance_distance=wall,
        warnings=tuple(warnings))


def _length(name: str, value: float) -> float:
    if isinstance(value, bool):
        raise ConfigError(f"{name}: expected a finite length >= 0 in m, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: expected a finite length >= 0 in m, got {value!r}") from None
    if not math.isfinite(x) or x < 0.0:
        raise ConfigError(f"{name}: expected a finite length >= 0 in m, got {value!r}")
    return x
