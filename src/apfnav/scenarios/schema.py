"""Pydantic models of a scenario file, and the translation of their errors.

A scenario file is TOML (see ``docs/scenario-format.md``). :meth:`Scenario.from_dict`
validates a parsed file in two layers:

1. field-level rules (types, units, ranges, unknown keys), reported by pydantic for every
   field at once;
2. cross-field rules (``duration >= dt``, ``z_min < z_max``, the dimension of positions,
   obstacle types and vehicle/sensor models, controller overrides, start and goal outside
   every obstacle), checked by the models' ``after`` validators once the fields are valid.

Every problem becomes one ``(field, message)`` pair with the field path in TOML terms
(``obstacles[2].radius``, ``sensor.beams[0].azimuth_deg``); all of them are raised together
as one :class:`~apfnav.errors.ScenarioError` whose ``problems`` attribute lists the pairs.

Units in the file: metres, seconds, degrees. Units of the built objects: metres, seconds,
radians (the ``heading``, ``yaw``, ``azimuth`` ... properties convert).
"""

from __future__ import annotations

import hashlib
import json
import math
import types
import typing
from collections.abc import Sequence
from typing import Annotated, Any, ClassVar, Literal, Union

import numpy as np

from apfnav.baselines.sequential import SequentialConfig
from apfnav.control.config import ControllerConfig
from apfnav.control.presets import check_preset
from apfnav.control.profiles import (
    FLS_FAN_BEAMS,
    FLS_FAN_WIDTH_DEG,
    FLS_MAX_FAN_BEAMS,
    FLS_MAX_FAN_WIDTH_DEG,
    FLS_MIN_FAN_BEAMS,
    SensorProfile,
    fls_beams_deg,
)
from apfnav.errors import ConfigError, ScenarioError
from apfnav.scenarios import bounds as lim
from apfnav.scenarios.bounds import between
from apfnav.scenarios.common import (
    PROBLEMS,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    Problem,
    PydanticCustomError,
    ValidationError,
    field_validator,
    format_problems,
    from_table,
    got,
    join_path,
    model_validator,
    override_problems,
    problems_error,
    raise_problems,
    table_kwargs,
    type_name,
    unknown_key_text,
)
from apfnav.scenarios.toml_writer import dump_toml
from apfnav.sim import vehicles
from apfnav.sim.build import auv_kwargs
from apfnav.sim.controllers import potential_config
from apfnav.sim.navigation import DRIFT_CORRELATION, MAX_DRIFT, MIN_CORRELATION
from apfnav.sim.world import (
    Box,
    Circle,
    Cylinder,
    Heightfield,
    OBox,
    Point,
    Polygon,
    Prism,
    Sphere,
    World,
)

__all__ = [
    "DEFAULT_BEAMS",
    "OBSTACLE_TYPES",
    "BeamSpec",
    "BoxSpec",
    "CircleSpec",
    "CylinderSpec",
    "GoalSpec",
    "HeightfieldSpec",
    "NavigationSpec",
    "OBoxSpec",
    "ObstacleSpec",
    "PointSpec",
    "PolygonSpec",
    "PrismSpec",
    "Problem",
    "Scenario",
    "SensorSpec",
    "SphereSpec",
    "StartSpec",
    "VehicleSpec",
    "format_problems",
    "problems_from_validation_error",
    "scenario_error",
]

#: Version tag mixed into :meth:`Scenario.scenario_hash`; bump when the meaning of a field changes.
_HASH_VERSION = "apfnav-scenario-v1"


# --------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------


def _as_tuple(value: Any) -> Any:
    """TOML arrays arrive as lists; store them as tuples so the models stay immutable."""
    return tuple(value) if isinstance(value, list) else value


def _freeze(value: Any) -> Any:
    """Recursively turn lists into tuples (for free-form override tables)."""
    if isinstance(value, list | tuple):
        return tuple(_freeze(v) for v in value)
    if isinstance(value, dict):
        return {k: _freeze(v) for k, v in value.items()}
    return value


def _thaw(value: Any) -> Any:
    """Recursively turn tuples into lists (for TOML output)."""
    if isinstance(value, list | tuple):
        return [_thaw(v) for v in value]
    if isinstance(value, dict):
        return {k: _thaw(v) for k, v in value.items() if v is not None}
    return value


#: An array of numbers (length checked by the model that uses it).
Vec = Annotated[tuple[float, ...], BeforeValidator(_as_tuple)]
#: An array of arrays of numbers.
VecList = Annotated[tuple[Vec, ...], BeforeValidator(_as_tuple)]

# bounded numbers (the limits: apfnav.scenarios.bounds, docs/scenario-format.md "Limits")
_COORD_NOTE = "the limit of coordinates"
#: A coordinate, m.
Coord = Annotated[float, between(-lim.MAX_COORD, lim.MAX_COORD, unit="m", what=_COORD_NOTE)]
#: A length (radius, edge, spacing), m.
Length = Annotated[float, between(lim.MIN_LENGTH, lim.MAX_LENGTH, unit="m",
                                  what="the limit of lengths")]
#: An angle about the vertical, deg.
Angle = Annotated[float, between(-lim.MAX_ANGLE_DEG, lim.MAX_ANGLE_DEG, unit="deg")]
#: An array of coordinates (length checked by the model that uses it).
Coords = Annotated[tuple[Coord, ...], BeforeValidator(_as_tuple)]
#: An array of edge lengths (each > 0: checked by the model that uses it).
Lengths = Annotated[
    tuple[Annotated[float, between(None, lim.MAX_LENGTH, unit="m", what="the limit of lengths")],
          ...],
    BeforeValidator(_as_tuple),
]
#: An array of polygon vertices [[x, y], ...].
Vertices = Annotated[tuple[Coords, ...], BeforeValidator(_as_tuple),
                     Field(max_length=lim.MAX_VERTICES)]
#: The rows of a heightfield.
Heights = Annotated[
    tuple[Annotated[tuple[Coord, ...], BeforeValidator(_as_tuple),
                    Field(max_length=lim.MAX_HEIGHTFIELD_POINTS)], ...],
    BeforeValidator(_as_tuple), Field(max_length=lim.MAX_HEIGHTFIELD_POINTS),
]
#: A water current vector, m/s.
Current = Annotated[
    tuple[Annotated[float, between(-lim.MAX_SPEED, lim.MAX_SPEED, unit="m/s")], ...],
    BeforeValidator(_as_tuple),
]


def _fmt(x: float) -> str:
    return f"{x:g}"


def _check_len(problems: list[Problem], field: str, vec: Sequence[float], n: int, what: str):
    if len(vec) != n:
        problems.append((field, f"expected {n} numbers {what}, got {len(vec)}"))
        return False
    return True


def _polygon_problems(vertices: Sequence[Sequence[float]], field: str) -> list[Problem]:
    """Vertex count, vertex length, zero area and self-intersection of a closed polygon."""
    out: list[Problem] = []
    bad = [i for i, v in enumerate(vertices) if len(v) != 2]
    for i in bad:
        out.append((f"{field}[{i}]", f"expected 2 numbers [x, y], got {len(vertices[i])}"))
    if len(vertices) < 3:
        out.append((field, f"a polygon needs at least 3 vertices, got {len(vertices)}"))
    if out:
        return out
    pts = [(float(v[0]), float(v[1])) for v in vertices]
    if len(pts) > 3 and pts[0] == pts[-1]:
        pts = pts[:-1]  # an explicit closing vertex is allowed
    k = len(pts)
    for i in range(k):
        if pts[i] == pts[(i + 1) % k]:
            out.append((field, f"vertices {i} and {(i + 1) % k} coincide"))
    if out:
        return out
    for i in range(k):
        for j in range(i + 1, k):
            if j == i + 1 or (i == 0 and j == k - 1):
                continue  # adjacent edges share a vertex
            if _segments_touch(pts[i], pts[(i + 1) % k], pts[j], pts[(j + 1) % k]):
                out.append((field, f"the polygon is self-intersecting (edges {i} and {j} cross)"))
                return out
    area = 0.5 * sum(
        pts[i][0] * pts[(i + 1) % k][1] - pts[(i + 1) % k][0] * pts[i][1] for i in range(k)
    )
    scale = max(max(abs(c) for p in pts for c in p), 1.0)
    if abs(area) <= 1e-12 * scale * scale:
        out.append((field, "the polygon has zero area (all vertices on one line)"))
    return out


def _orient(a, b, c) -> float:
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _on_segment(a, b, p) -> bool:
    return min(a[0], b[0]) <= p[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= p[1] <= max(a[1], b[1])


def _segments_touch(p1, p2, q1, q2) -> bool:
    d1, d2 = _orient(q1, q2, p1), _orient(q1, q2, p2)
    d3, d4 = _orient(p1, p2, q1), _orient(p1, p2, q2)
    if ((d1 > 0 > d2) or (d1 < 0 < d2)) and ((d3 > 0 > d4) or (d3 < 0 < d4)):
        return True
    return (
        (d1 == 0 and _on_segment(q1, q2, p1))
        or (d2 == 0 and _on_segment(q1, q2, p2))
        or (d3 == 0 and _on_segment(p1, p2, q1))
        or (d4 == 0 and _on_segment(p1, p2, q2))
    )


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


# --------------------------------------------------------------------------------------
# start, goal, vehicle, sensor
# --------------------------------------------------------------------------------------


class StartSpec(_Model):
    """``[start]``: where the vehicle starts."""

    position: Coords = Field(description="start position [x, y] or [x, y, z], m, z up")
    heading_deg: Angle = Field(0.0, description="initial heading, deg, from +x towards +y")

    @property
    def heading(self) -> float:
        """Initial heading, rad."""
        return math.radians(self.heading_deg)


class GoalSpec(_Model):
    """``[goal]``: the destination."""

    position: Coords = Field(description="goal position [x, y] or [x, y, z], m, z up")
    radius: Length = Field(
        1.0, gt=0, description="the goal is reached within this distance, m, > 0")


class VehicleSpec(_Model):
    """``[vehicle]``: the vehicle model and its size."""

    model: Literal["auv", "point", "unicycle"] = Field(
        description='"auv" (3D), "point" (2D or 3D) or "unicycle" (2D)'
    )
    speed: Annotated[float, between(lim.MIN_SPEED, lim.MAX_SPEED, unit="m/s")] = Field(
        gt=0, description="cruise speed, m/s, > 0")
    radius: Annotated[float, between(lim.MIN_LENGTH, lim.MAX_VEHICLE_RADIUS, unit="m")] = Field(
        0.5, gt=0, description="collision radius, m, > 0")
    current: Current | None = Field(
        None, description="water current [x, y, z], m/s (auv only); default still water"
    )
    fin_max_deg: float | None = Field(
        None, gt=0, le=90, description="fin deflection limit, deg, in (0, 90] (auv only)"
    )
    # The keys below are left out of the canonical JSON while unset, so a file without
    # them keeps its scenario_hash (and builds exactly the vehicle it built before).
    preset: Literal["auv", "auv-prestero"] | None = Field(
        None, exclude_if=lambda v: v is None,
        description='REMUS 100 parameter set of the auv model: "auv" (Fossen 2021 / MSS, '
                    'the default) or "auv-prestero" (Prestero 2001) (auv only)')
    autopilot_speed: Annotated[float, between(0.5, 2.0)] | None = Field(
        None, exclude_if=lambda v: v is None,
        description="response factor of the heading and pitch autopilot, in [0.5, 2]; 1 "
                    "(the default) is the tuned autopilot (auv only)")
    course_compensation: bool | None = Field(
        None, exclude_if=lambda v: v is None,
        description="with a current, steer the course over ground (add the crab angle); "
                    "default true (auv only)")

    DIMENSIONS: ClassVar[dict[str, frozenset[int]]] = {
        "auv": frozenset({3}),
        "point": frozenset({2, 3}),
        "unicycle": frozenset({2}),
    }

    @model_validator(mode="after")
    def _check(self) -> VehicleSpec:
        problems: list[Problem] = []
        if self.current is not None:
            if self.model != "auv":
                problems.append(
                    ("current", f"only the auv model takes a current, not {self.model!r}")
                )
            else:
                _check_len(problems, "current", self.current, 3, "[x, y, z] (m/s)")
        if self.fin_max_deg is not None and self.model != "auv":
            problems.append(("fin_max_deg", f"only the auv model has fins, not {self.model!r}"))
        for key, what in (("preset", "has presets"), ("autopilot_speed", "has an autopilot"),
                          ("course_compensation", "has an autopilot")):
            if getattr(self, key) is not None and self.model != "auv":
                problems.append((key, f"only the auv model {what}, not {self.model!r}"))
        raise_problems(problems)
        return self

    def model_problems(self) -> list[Problem]:
        """What the vehicle model itself rejects (e.g. an AUV speed outside its envelope)."""
        try:
            if self.model == "auv":
                vehicles.AUV(**auv_kwargs(self))
            elif self.model == "unicycle":
                vehicles.Unicycle(speed=self.speed, radius=self.radius)
        except ValueError as exc:
            message = " ".join(str(exc).split())
            field = next((f for f in ("speed", "radius", "fin_max") if message.startswith(f)),
                         "model")
            return [("fin_max_deg" if field == "fin_max" else field, message)]
        return []

    @property
    def current_vector(self) -> np.ndarray:
        """Water current, m/s, (3,) (zeros when not given)."""
        return np.zeros(3) if self.current is None else np.array(self.current, dtype=float)

    @property
    def fin_max(self) -> float | None:
        """Fin deflection limit, rad (``None``: the vehicle model's default)."""
        return None if self.fin_max_deg is None else math.radians(self.fin_max_deg)

    @property
    def vehicle_preset(self) -> str | None:
        """The simulator preset this table builds (a name of
        :data:`apfnav.sim.identify.VEHICLE_PRESETS`): ``preset`` for the auv model
        (default ``"auv"``), ``"unicycle"``, or None for the point robot (its preset
        depends on the scenario's dimension)."""
        if self.model == "auv":
            return self.preset or "auv"
        return "unicycle" if self.model == "unicycle" else None


class BeamSpec(_Model):
    """``[[sensor.beams]]``: one beam of a ``beams`` sensor."""

    azimuth_deg: Angle = Field(
        ge=-360, le=360, description="beam azimuth, deg, from the bow towards port (left)"
    )
    elevation_deg: Annotated[float, between(-90, 90, unit="deg")] = Field(
        0.0, ge=-90, le=90, description="beam elevation, deg, positive up, in [-90, 90]"
    )
    cone_width_deg: Annotated[float, between(0, 180, unit="deg")] = Field(
        0.0, ge=0, lt=180, description="full cone width, deg, in [0, 180); 0 = a single ray"
    )
    rays: Annotated[int, between(1, lim.MAX_RAYS)] = Field(
        1, ge=1, description="rays spread over the cone, >= 1")

    @property
    def azimuth(self) -> float:
        """Beam azimuth, rad."""
        return math.radians(self.azimuth_deg)

    @property
    def elevation(self) -> float:
        """Beam elevation, rad."""
        return math.radians(self.elevation_deg)

    @property
    def cone_width(self) -> float:
        """Full cone width, rad."""
        return math.radians(self.cone_width_deg)


#: The paper's three beams: to the front, and to the left and right obliquely downward
#: (30 deg either side, 30 deg down: the built-in 3D scenarios', ``apfnav.sim.sensors.PAPER_BEAMS``
#: and ``apfnav.control.profiles.PAPER_BEAMS_DEG``).
DEFAULT_BEAMS: tuple[BeamSpec, ...] = (
    BeamSpec(azimuth_deg=0.0, elevation_deg=0.0),
    BeamSpec(azimuth_deg=30.0, elevation_deg=-30.0),
    BeamSpec(azimuth_deg=-30.0, elevation_deg=-30.0),
)


class SensorSpec(_Model):
    """``[sensor]``: what the vehicle can see."""

    model: Literal["beams", "omni", "lidar", "fls"] = Field(
        description='"beams" (3D), "omni" (2D or 3D), "lidar" (2D) or "fls" (3D: the '
                    'forward-looking multibeam sonar fan plus the paper\'s oblique beams)'
    )
    range: Annotated[float, between(lim.MIN_LENGTH, lim.MAX_SENSOR_RANGE, unit="m")] = Field(
        gt=0, description="maximum detection range, m, > 0")
    # fls only; left out of the canonical JSON while unset (the built fan is in `beams`)
    fan_width_deg: Annotated[float, between(0, FLS_MAX_FAN_WIDTH_DEG, open_low=True,
                                            unit="deg")] | None = Field(
        None, exclude_if=lambda v: v is None,
        description="horizontal width of the fls fan, deg, in (0, 180]; default 120 (fls only)")
    fan_beams: Annotated[int, between(FLS_MIN_FAN_BEAMS, FLS_MAX_FAN_BEAMS)] | None = Field(
        None, exclude_if=lambda v: v is None,
        description="beams per row of the fls fan (3 rows), in [2, 300]; default 25 (fls only)")
    rays: Annotated[int, between(1, lim.MAX_RAYS)] = Field(
        64, ge=1, description="number of rays (omni / lidar only), >= 1")
    noise_std: Annotated[float, between(0, lim.MAX_SENSOR_RANGE, unit="m")] = Field(
        0.0, ge=0, description="range noise standard deviation, m, >= 0")
    dropout: Annotated[float, between(0, 1)] = Field(
        0.0, ge=0, le=1, description="probability a ray returns nothing, in [0, 1]"
    )
    false_rate: Annotated[float, between(0, 1)] = Field(
        0.0, ge=0, le=1, description="probability a ray returns a false echo, in [0, 1]"
    )
    fov_deg: Annotated[float, between(0, 360, open_low=True, unit="deg")] = Field(
        270.0, gt=0, le=360, description="field of view, deg, in (0, 360] (lidar only)"
    )
    beams: Annotated[tuple[BeamSpec, ...], BeforeValidator(_as_tuple),
                     Field(max_length=lim.MAX_BEAMS)] = Field(
        DEFAULT_BEAMS,
        description="beams of a beams sensor (beams only); default: the paper's three",
    )
    # a fault (docs/reliability.md); left out of the canonical JSON while empty
    dead_beams: Annotated[tuple[Annotated[int, between(0, lim.MAX_TOTAL_RAYS - 1)], ...],
                          BeforeValidator(_as_tuple), Field(max_length=lim.MAX_TOTAL_RAYS)] = Field(
        (), exclude_if=lambda v: not v,
        description="indices of the beams (beams, fls: sensor.beams order) or rays (omni, "
                    "lidar) that never return, distinct; default none")

    DIMENSIONS: ClassVar[dict[str, frozenset[int]]] = {
        "beams": frozenset({3}),
        "omni": frozenset({2, 3}),
        "lidar": frozenset({2}),
        "fls": frozenset({3}),
    }

    @model_validator(mode="after")
    def _check(self) -> SensorSpec:
        given = self.model_fields_set
        problems: list[Problem] = []
        if self.model == "fls":
            if "beams" not in given:  # the fan is the sensor's beams (read-only)
                width = FLS_FAN_WIDTH_DEG if self.fan_width_deg is None else self.fan_width_deg
                count = FLS_FAN_BEAMS if self.fan_beams is None else self.fan_beams
                self.__dict__["beams"] = tuple(BeamSpec(azimuth_deg=a, elevation_deg=e)
                                               for a, e in fls_beams_deg(width, count))
            if "rays" in given:
                problems.append(("rays", "only omni and lidar sensors take rays; an fls "
                                         "sensor's beams are single rays"))
        else:
            for key in ("fan_width_deg", "fan_beams"):
                if getattr(self, key) is not None:
                    problems.append((key, f"only an fls sensor takes {key}, not "
                                          f"{self.model!r}"))
        if "rays" in given and self.model == "beams":
            problems.append(
                ("rays", "only omni and lidar sensors take rays; use sensor.beams[i].rays")
            )
        if "fov_deg" in given and self.model != "lidar":
            problems.append(("fov_deg", f"only a lidar sensor takes fov_deg, not {self.model!r}"))
        if "beams" in given and self.model != "beams":
            problems.append(("beams", f"only a beams sensor takes beams, not {self.model!r}"))
        if not self.beams:
            problems.append(("beams", "needs at least one beam"))
        by_beam = self.model in ("beams", "fls")
        total = sum(b.rays for b in self.beams) if by_beam else self.rays
        if total > lim.MAX_TOTAL_RAYS:
            problems.append(("beams" if by_beam else "rays",
                             f"the sensor has {total} rays, at most {lim.MAX_TOTAL_RAYS} are "
                             f"allowed (all beams together)"))
        if self.dead_beams:
            count = len(self.beams) if by_beam else self.rays
            what = "beams" if by_beam else "rays"
            for i, b in enumerate(self.dead_beams):
                if b >= count:
                    problems.append((f"dead_beams[{i}]", f"the {self.model!r} sensor has "
                                     f"{count} {what} (indices 0 to {count - 1}), got {b}"))
            if len(set(self.dead_beams)) != len(self.dead_beams):
                problems.append(("dead_beams", f"indices must be distinct, got "
                                               f"{list(self.dead_beams)}"))
        raise_problems(problems)
        return self

    @property
    def fov(self) -> float:
        """Lidar field of view, rad."""
        return math.radians(self.fov_deg)

    def profile(self) -> Any:
        """The :class:`~apfnav.control.profiles.SensorProfile` of this table (what
        :func:`apfnav.sim.identify.sensor_profile` gives for the sensor the simulator
        builds from it): beam and fls sensors as their beams (an fls sensor's equal
        ``SensorProfile.forward_looking(range, fan_width_deg, fan_beams)``), omni and
        lidar as those kinds."""
        if self.model == "omni":
            return SensorProfile(range=self.range, kind="omni")
        if self.model == "lidar":
            return SensorProfile(range=self.range, kind="lidar", fov_deg=self.fov_deg,
                                 rays=self.rays)
        return SensorProfile(range=self.range,
                             beams_deg=[(b.azimuth_deg, b.elevation_deg) for b in self.beams])


class NavigationSpec(_Model):
    """``[navigation]``: the position estimate the controller is given (a fault:
    ``docs/reliability.md``). The vehicle dead-reckons: its believed position drifts from
    the true one at ``drift`` m per metre travelled, horizontally, in a direction at an
    angle to the track that does a random walk of correlation length
    ``drift_correlation_m``, starting at ``drift_heading_deg`` (default: drawn from the
    run's seed); the controller gets that position and the detections converted with it,
    collisions and arrival use the true one (:mod:`apfnav.sim.navigation`)."""

    drift: Annotated[float, between(0, MAX_DRIFT)] = Field(
        0.0, ge=0, le=MAX_DRIFT,
        description="position error per metre travelled (0.01 = 1 % of the distance), "
                    "in [0, 1]; 0: exact navigation")
    drift_heading_deg: Annotated[float, between(-360, 360, unit="deg")] | None = Field(
        None, description="initial angle of the error's growth from the track, deg, "
                          "counter-clockwise seen from above (0: along the track, 90: to its "
                          "left); default: drawn from the run's seed")
    drift_correlation_m: Annotated[float, between(MIN_CORRELATION, 1e6, unit="m")] | None = (
        Field(None, description="correlation length of the drift angle's random walk, m; "
                                f"default {DRIFT_CORRELATION:g} m"))

    @model_validator(mode="after")
    def _check(self) -> NavigationSpec:
        if self.drift_heading_deg is not None and self.drift == 0.0:
            raise_problems([("drift_heading_deg", "gives the direction of a drift: set "
                                                  "navigation.drift > 0 too")])
        if self.drift_correlation_m is not None and self.drift == 0.0:
            raise_problems([("drift_correlation_m", "shapes a drift: set navigation.drift > 0 "
                                                    "too")])
        return self

    @property
    def drift_heading(self) -> float | None:
        """Initial angle of the drift from the track, rad (None: from the seed)."""
        return None if self.drift_heading_deg is None else math.radians(self.drift_heading_deg)


# --------------------------------------------------------------------------------------
# obstacles
# --------------------------------------------------------------------------------------


class _Obstacle(_Model):
    """What every obstacle spec shares: the dimensions it works in, one ``after`` check
    (:meth:`geometry_problems`, raised together) and :meth:`build`."""

    #: Dimensions a scenario may have to use this obstacle type.
    DIMENSIONS: ClassVar[frozenset[int]] = frozenset({3})

    @model_validator(mode="after")
    def _check(self) -> _Obstacle:
        raise_problems(self.geometry_problems())
        return self

    def geometry_problems(self) -> list[Problem]:
        """The rules across this obstacle's fields that pydantic cannot express (paths
        relative to the obstacle); none by default."""
        return []

    def build(self) -> Any:  # pragma: no cover - overridden
        """The :mod:`apfnav.sim.world` object, in metres and radians."""
        raise NotImplementedError


class SphereSpec(_Obstacle):
    """``type = "sphere"`` (3D)."""

    type: Literal["sphere"]
    center: Coords = Field(description="centre [x, y, z], m")
    radius: Length = Field(gt=0, description="radius, m, > 0")

    def geometry_problems(self) -> list[Problem]:
        problems: list[Problem] = []
        _check_len(problems, "center", self.center, 3, "[x, y, z]")
        return problems

    def build(self):
        return Sphere(np.array(self.center, dtype=float), self.radius)


class BoxSpec(_Obstacle):
    """``type = "box"`` (3D, axis-aligned)."""

    type: Literal["box"]
    min: Coords = Field(description="minimum corner [x, y, z], m")
    max: Coords = Field(description="maximum corner [x, y, z], m, > min on every axis")

    def geometry_problems(self) -> list[Problem]:
        problems: list[Problem] = []
        ok = _check_len(problems, "min", self.min, 3, "[x, y, z]")
        ok = _check_len(problems, "max", self.max, 3, "[x, y, z]") and ok
        if ok:
            for axis, lo, hi in zip("xyz", self.min, self.max, strict=True):
                if not lo < hi:
                    problems.append(
                        ("max", f"max.{axis} ({_fmt(hi)}) must be > min.{axis} ({_fmt(lo)})")
                    )
        return problems

    def build(self):
        return Box(np.array(self.min, dtype=float), np.array(self.max, dtype=float))


class OBoxSpec(_Obstacle):
    """``type = "obox"`` (3D, a box turned about the vertical axis)."""

    type: Literal["obox"]
    center: Coords = Field(description="centre [x, y, z], m")
    size: Lengths = Field(description="full edge lengths [lx, ly, lz], m, each > 0")
    yaw_deg: Angle = Field(0.0, description="rotation about +z, deg, from +x towards +y")

    def geometry_problems(self) -> list[Problem]:
        problems: list[Problem] = []
        _check_len(problems, "center", self.center, 3, "[x, y, z]")
        if _check_len(problems, "size", self.size, 3, "[lx, ly, lz]"):
            for i, s in enumerate(self.size):
                if not s > 0:
                    problems.append((f"size[{i}]", f"must be > 0, got {_fmt(s)}"))
                elif s < lim.MIN_LENGTH:
                    problems.append((f"size[{i}]", f"must be >= {lim.MIN_LENGTH:g} m (the limit "
                                                   f"of lengths), got {_fmt(s)}"))
        return problems

    @property
    def yaw(self) -> float:
        """Rotation about +z, rad."""
        return math.radians(self.yaw_deg)

    def build(self):
        return OBox(np.array(self.center, dtype=float), np.array(self.size, dtype=float), self.yaw)


def _z_range(problems: list[Problem], z_min: float, z_max: float) -> None:
    if not z_min < z_max:
        problems.append(("z_max", f"z_max ({_fmt(z_max)}) must be > z_min ({_fmt(z_min)})"))


class CylinderSpec(_Obstacle):
    """``type = "cylinder"`` (3D, vertical axis)."""

    type: Literal["cylinder"]
    center: Coords = Field(description="axis position [x, y], m")
    radius: Length = Field(gt=0, description="radius, m, > 0")
    z_min: Coord = Field(description="bottom, m")
    z_max: Coord = Field(description="top, m, > z_min")

    def geometry_problems(self) -> list[Problem]:
        problems: list[Problem] = []
        _check_len(problems, "center", self.center, 2, "[x, y]")
        _z_range(problems, self.z_min, self.z_max)
        return problems

    def build(self):
        return Cylinder(np.array(self.center, dtype=float), self.radius, self.z_min, self.z_max)


class PrismSpec(_Obstacle):
    """``type = "prism"`` (3D, a vertical extrusion of a simple polygon)."""

    type: Literal["prism"]
    vertices: Vertices = Field(
        description="footprint [[x, y], ...], m, >= 3, not self-crossing")
    z_min: Coord = Field(description="bottom, m")
    z_max: Coord = Field(description="top, m, > z_min")

    def geometry_problems(self) -> list[Problem]:
        problems = _polygon_problems(self.vertices, "vertices")
        _z_range(problems, self.z_min, self.z_max)
        return problems

    def build(self):
        return Prism(np.array(self.vertices, dtype=float), self.z_min, self.z_max)


class HeightfieldSpec(_Obstacle):
    """``type = "heightfield"`` (3D, a seabed: everything below the surface is solid)."""

    type: Literal["heightfield"]
    origin: Coords = Field(description="position [x, y] of heights[0][0], m")
    spacing: Length = Field(gt=0, description="grid spacing in x and y, m, > 0")
    heights: Heights = Field(
        description="heights[i][j] = z at (origin_x + i*spacing, origin_y + j*spacing), m; "
        "rectangular, at least 2 x 2"
    )

    def geometry_problems(self) -> list[Problem]:
        problems: list[Problem] = []
        _check_len(problems, "origin", self.origin, 2, "[x, y]")
        if len(self.heights) < 2:
            problems.append(("heights", f"needs at least 2 rows, got {len(self.heights)}"))
        elif len(self.heights[0]) < 2:
            problems.append(("heights[0]", f"needs at least 2 values, got {len(self.heights[0])}"))
        else:
            n = len(self.heights[0])
            if n * len(self.heights) > lim.MAX_HEIGHTFIELD_POINTS:
                problems.append(("heights", f"{len(self.heights)} x {n} grid points, at most "
                                            f"{lim.MAX_HEIGHTFIELD_POINTS} are allowed"))
            for i, row in enumerate(self.heights):
                if len(row) != n:
                    problems.append(
                        (f"heights[{i}]", f"ragged: this row has {len(row)}, heights[0] has {n}")
                    )
        return problems

    @property
    def extent(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """((x_min, x_max), (y_min, y_max)) covered by the grid, m."""
        ox, oy = self.origin
        return (
            (ox, ox + (len(self.heights) - 1) * self.spacing),
            (oy, oy + (len(self.heights[0]) - 1) * self.spacing),
        )

    def build(self):
        return Heightfield(
            np.array(self.origin, dtype=float), self.spacing, np.array(self.heights, dtype=float)
        )


class PointSpec(_Obstacle):
    """``type = "point"`` (2D or 3D): a small ball around one coordinate."""

    DIMENSIONS: ClassVar[frozenset[int]] = frozenset({2, 3})

    type: Literal["point"]
    position: Coords = Field(
        description="position [x, y] or [x, y, z] (the scenario's dimension), m")
    radius: Length = Field(0.1, gt=0, description="radius, m, > 0")

    def build(self):
        return Point(np.array(self.position, dtype=float), radius=self.radius)


class CircleSpec(_Obstacle):
    """``type = "circle"`` (2D)."""

    DIMENSIONS: ClassVar[frozenset[int]] = frozenset({2})

    type: Literal["circle"]
    center: Coords = Field(description="centre [x, y], m")
    radius: Length = Field(gt=0, description="radius, m, > 0")

    def geometry_problems(self) -> list[Problem]:
        problems: list[Problem] = []
        _check_len(problems, "center", self.center, 2, "[x, y]")
        return problems

    def build(self):
        return Circle(np.array(self.center, dtype=float), self.radius)


class PolygonSpec(_Obstacle):
    """``type = "polygon"`` (2D, a simple polygon)."""

    DIMENSIONS: ClassVar[frozenset[int]] = frozenset({2})

    type: Literal["polygon"]
    vertices: Vertices = Field(description="[[x, y], ...], m, >= 3, not self-crossing")

    def geometry_problems(self) -> list[Problem]:
        return _polygon_problems(self.vertices, "vertices")

    def build(self):
        return Polygon(np.array(self.vertices, dtype=float))


_OBSTACLE_CLASSES: tuple[type[_Obstacle], ...] = (
    SphereSpec,
    BoxSpec,
    OBoxSpec,
    CylinderSpec,
    PrismSpec,
    HeightfieldSpec,
    PointSpec,
    CircleSpec,
    PolygonSpec,
)
#: obstacle ``type`` → model class.
OBSTACLE_TYPES: dict[str, type[_Obstacle]] = {
    typing.get_args(c.model_fields["type"].annotation)[0]: c for c in _OBSTACLE_CLASSES
}

_OBSTACLE_LIST = ", ".join(f'"{t}"' for t in OBSTACLE_TYPES)

ObstacleSpec = Annotated[
    Union[  # noqa: UP007 - a discriminated union needs the Union form here
        SphereSpec,
        BoxSpec,
        OBoxSpec,
        CylinderSpec,
        PrismSpec,
        HeightfieldSpec,
        PointSpec,
        CircleSpec,
        PolygonSpec,
    ],
    Field(discriminator="type"),
]

Overrides = Annotated[dict[str, Any], BeforeValidator(_freeze)]


# --------------------------------------------------------------------------------------
# the scenario
# --------------------------------------------------------------------------------------


class Scenario(_Model):
    """A validated scenario: build it with :meth:`from_dict`, ``parse_scenario`` or
    ``load_scenario`` (which raise :class:`~apfnav.errors.ScenarioError`)."""

    name: str = Field(min_length=1, description="scenario name (one line)")
    description: str = Field("", description="one-line description, shown by `apfnav scenarios`")
    dimension: int = Field(description="2 or 3")
    dt: Annotated[float, between(lim.MIN_DT, lim.MAX_DT, unit="s")] = Field(
        gt=0, description="dynamics step, s, > 0")
    duration: Annotated[float, between(0, lim.MAX_DURATION, open_low=True, unit="s")] = Field(
        gt=0, description="timeout, s, >= dt")
    controller_rate: Annotated[float, between(lim.MIN_CONTROLLER_RATE, None, unit="Hz")] = Field(
        10.0, gt=0, description="controller update rate, Hz, > 0, with 1/controller_rate >= dt"
    )
    start: StartSpec = Field(description="[start] table")
    goal: GoalSpec = Field(description="[goal] table")
    vehicle: VehicleSpec = Field(description="[vehicle] table")
    sensor: SensorSpec = Field(description="[sensor] table")
    # left out of the canonical JSON while it is the default (no drift): hashes unchanged
    navigation: NavigationSpec = Field(
        default_factory=lambda: NavigationSpec(), exclude_if=lambda v: v == NavigationSpec(),
        description="[navigation] table: the position estimate the controller is given")
    obstacles: Annotated[tuple[ObstacleSpec, ...], BeforeValidator(_as_tuple),
                         Field(max_length=lim.MAX_OBSTACLES)] = Field(
        (), description="[[obstacles]] tables"
    )
    controller: Overrides = Field(
        default_factory=dict, description="[controller] overrides of ControllerConfig fields"
    )
    sequential: Overrides = Field(
        default_factory=dict, description="[sequential] overrides of SequentialConfig fields"
    )

    @field_validator("controller", mode="before")
    @classmethod
    def _preset(cls, v: Any) -> Any:
        """``preset = "NAME"`` names the base under the table's other keys
        (:mod:`apfnav.presets`; without it the base is the design for the vehicle and the
        sensor); the name is checked here, the table keeps it."""
        if isinstance(v, dict) and "preset" in v:
            try:
                check_preset(v["preset"])
            except ConfigError as exc:
                raise PydanticCustomError("preset", str(exc)) from None
        return v

    @field_validator("name", "description")
    @classmethod
    def _one_line(cls, v: str) -> str:
        if "\n" in v or "\r" in v:
            raise PydanticCustomError("one_line", "must be a single line")
        return v

    @field_validator("dimension")
    @classmethod
    def _dimension(cls, v: int) -> int:
        if v not in (2, 3):
            raise PydanticCustomError("dimension", "expected 2 or 3, got {v}", {"v": v})
        return v

    @model_validator(mode="after")
    def _check(self) -> Scenario:
        d = self.dimension
        problems: list[Problem] = []
        if self.duration < self.dt:
            problems.append(
                (
                    "duration",
                    f"duration ({_fmt(self.duration)} s) must be >= dt ({_fmt(self.dt)} s)",
                )
            )
        elif self.duration / self.dt > lim.MAX_STEPS:
            problems.append(
                (
                    "duration",
                    f"duration / dt ({_fmt(self.duration / self.dt)} steps) must be <= "
                    f"{lim.MAX_STEPS} steps (the limit of a run; raise dt or shorten duration)",
                )
            )
        if 1.0 / self.controller_rate < self.dt * (1 - 1e-9):
            problems.append(
                (
                    "controller_rate",
                    f"the controller period 1/controller_rate "
                    f"({_fmt(1.0 / self.controller_rate)} s) must be >= dt ({_fmt(self.dt)} s)",
                )
            )
        coords = "[x, y]" if d == 2 else "[x, y, z]"
        geometry_ok = _check_len(problems, "start.position", self.start.position, d, coords)
        geometry_ok &= _check_len(problems, "goal.position", self.goal.position, d, coords)
        vehicle_dims = VehicleSpec.DIMENSIONS[self.vehicle.model]
        if d not in vehicle_dims:
            text = f"the {self.vehicle.model!r} vehicle {_dims_text(vehicle_dims)}"
            problems.append(("vehicle.model", f"{text}, this scenario is {d}D"))
        else:
            problems.extend((f"vehicle.{f}", m) for f, m in self.vehicle.model_problems())
        sensor_dims = SensorSpec.DIMENSIONS[self.sensor.model]
        if d not in sensor_dims:
            text = f"the {self.sensor.model!r} sensor {_dims_text(sensor_dims)}"
            problems.append(("sensor.model", f"{text}, this scenario is {d}D"))
        for i, ob in enumerate(self.obstacles):
            if d not in ob.DIMENSIONS:
                geometry_ok = False
                text = f"a {ob.type!r} obstacle {_dims_text(ob.DIMENSIONS)}"
                problems.append((f"obstacles[{i}].type", f"{text}, this scenario is {d}D"))
            elif isinstance(ob, PointSpec):
                geometry_ok &= _check_len(
                    problems, f"obstacles[{i}].position", ob.position, d, coords
                )
        if geometry_ok:
            gap = float(np.linalg.norm(self.start_position - self.goal_position))
            if gap <= self.goal.radius:
                problems.append(
                    (
                        "goal.position",
                        f"the start is already within goal.radius ({_fmt(self.goal.radius)} m) "
                        f"of the goal (distance {_fmt(gap)} m)",
                    )
                )
        for section in ("controller", "sequential"):
            table = getattr(self, section)
            wild = [(f"{section}.{k}", m) for k, m in lim.magnitude_problems(table)]
            problems += wild or _override_problems(section, table)
        if geometry_ok and self.obstacles:
            problems += self._clearance_problems()
        raise_problems(problems)
        return self

    def _clearance_problems(self) -> list[Problem]:
        """Start clearance >= vehicle.radius and goal outside, for every obstacle.

        First for the whole world at once (one grouped signed distance); only when that
        finds a problem, or comes within rounding of one, obstacle by obstacle (which words
        the messages)."""
        start = self.start_position
        goal = self.goal_position
        r = self.vehicle.radius
        try:
            built = [spec.build() for spec in self.obstacles]
        except ConfigError:
            built = None  # worded per obstacle below
        if built is not None:
            ds, dg = World(built, self.dimension).signed_distance(np.stack([start, goal]))
            slack = 1e-9 * (1.0 + abs(r))  # a margin for the grouped kernels' rounding
            if ds >= r + slack and dg > slack:
                return []
        return self._clearance_problems_each(start, goal, r)

    def _clearance_problems_each(self, start: np.ndarray, goal: np.ndarray,
                                 r: float) -> list[Problem]:
        """:meth:`_clearance_problems`, obstacle by obstacle."""
        out: list[Problem] = []
        for i, spec in enumerate(self.obstacles):
            try:
                ob = spec.build()
            except ConfigError as exc:  # a rule of the geometry kernel not mirrored here
                out.append((f"obstacles[{i}]", str(exc)))
                continue
            ds = float(ob.signed_distance(start[None, :])[0])
            dg = float(ob.signed_distance(goal[None, :])[0])
            if ds < r:
                where = "inside" if ds < 0 else "too close to"
                out.append(
                    (
                        "start.position",
                        f"the start is {where} obstacles[{i}] ({spec.type}): clearance "
                        f"{ds:.3g} m, need >= vehicle.radius ({_fmt(r)} m)",
                    )
                )
            if dg <= 0:
                out.append(
                    (
                        "goal.position",
                        f"the goal is inside obstacles[{i}] ({spec.type}): signed distance "
                        f"{dg:.3g} m, need > 0",
                    )
                )
        return out

    # ---- construction ----------------------------------------------------------------

    @classmethod
    def from_dict(cls, data: Any, source: str = "<dict>") -> Scenario:
        """Validate a parsed scenario (e.g. from ``tomllib``).

        Raises:
            ScenarioError: naming ``source``, each bad field and what was expected; the
                ``problems`` attribute lists ``(field, message)`` pairs.
        """
        if not isinstance(data, dict):
            raise scenario_error(source, [("", f"expected a table, got {type_name(data)}")])
        try:
            return cls.model_validate(data)
        except ValidationError as exc:
            raise scenario_error(source, problems_from_validation_error(exc)) from None

    # ---- derived values --------------------------------------------------------------

    @property
    def start_position(self) -> np.ndarray:
        """Start position, m, shape (dimension,)."""
        return np.array(self.start.position, dtype=float)

    @property
    def goal_position(self) -> np.ndarray:
        """Goal position, m, shape (dimension,)."""
        return np.array(self.goal.position, dtype=float)

    @property
    def heading(self) -> float:
        """Initial heading, rad."""
        return self.start.heading

    def build_world(self):
        """The :class:`apfnav.sim.world.World` of this scenario (metres, radians, numpy)."""
        return World([ob.build() for ob in self.obstacles], self.dimension)

    def controller_overrides(self) -> dict[str, Any]:
        """The ``[controller]`` table as keyword arguments for ``ControllerConfig`` (a new
        dict; arrays as tuples; ``<name>_deg`` file keys, if the config defines any,
        converted to ``<name>`` in radians). The file's own table is ``self.controller``."""
        return table_kwargs(ControllerConfig, self.controller)

    def sequential_overrides(self) -> dict[str, Any]:
        """The ``[sequential]`` table as keyword arguments for ``SequentialConfig`` (a new
        dict; ``turn_angle_deg`` etc. converted to ``turn_angle`` in radians). The file's
        own table is ``self.sequential``."""
        return table_kwargs(SequentialConfig, self.sequential)

    def controller_config(self, overrides: dict[str, Any] | None = None) -> ControllerConfig:
        """The ``ControllerConfig`` the simulator's ``potential`` and ``plain`` controllers
        use on this scenario: the vehicle's and the sensor's facts (``sensor_range``,
        ``reaction_distance``, ``deadlock_window``, see
        :func:`apfnav.sim.build.vehicle_hints`), then the ``[controller]`` table, then
        ``overrides``: a team reusing it in its own loop gets the simulator's scales."""
        return potential_config(self, overrides)

    def sequential_config(self):
        """The ``SequentialConfig`` with this scenario's ``[sequential]`` overrides."""
        return from_table(SequentialConfig, self.sequential)

    # ---- serialisation ---------------------------------------------------------------

    def canonical_json(self) -> str:
        """Canonical JSON of everything that affects a run (all fields but ``description``,
        defaults filled in, keys sorted)."""
        data = self.model_dump(mode="json", exclude={"description"})
        return json.dumps(
            data, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False
        )

    def scenario_hash(self) -> str:
        """sha256 (hex) of :meth:`canonical_json`: stable across runs and processes; the
        same for two files that differ only in layout, comments, explicit defaults,
        ``1`` vs ``1.0`` or ``description``."""
        payload = f"{_HASH_VERSION}\n{self.canonical_json()}".encode()
        return hashlib.sha256(payload).hexdigest()

    def to_toml_dict(self) -> dict[str, Any]:
        """A plain dict (lists, no ``None``) that writes back to an equivalent TOML file;
        sensor keys that do not apply to the sensor model are left out."""
        data = _thaw(self.model_dump(mode="python", exclude_none=True))
        sensor = data["sensor"]
        for key in _SENSOR_KEYS_NOT_FOR[self.sensor.model]:
            sensor.pop(key, None)
        for section in ("controller", "sequential"):
            if not data[section]:
                del data[section]
        return data

    def to_toml(self) -> str:
        """This scenario as TOML text (``parse_scenario(s.to_toml()) == s``)."""
        return dump_toml(self.to_toml_dict())

    def __hash__(self) -> int:
        return hash(self.scenario_hash())


#: sensor model → keys of [sensor] that do not apply to it
_SENSOR_KEYS_NOT_FOR = {
    "beams": ("rays", "fov_deg"),
    "omni": ("fov_deg", "beams"),
    "lidar": ("beams",),
    "fls": ("rays", "fov_deg", "beams"),  # an fls sensor's beams are built from its fan
}


def _dims_text(dims: frozenset[int]) -> str:
    return "works in 2D and 3D" if len(dims) == 2 else f"is {min(dims)}D only"


# --------------------------------------------------------------------------------------
# [controller] / [sequential] overrides
# --------------------------------------------------------------------------------------

#: section → the config class its table overrides
_OVERRIDE_TARGETS: dict[str, type] = {
    "controller": ControllerConfig,
    "sequential": SequentialConfig,
}


def _override_problems(section: str, overrides: dict[str, Any]) -> list[Problem]:
    """Unknown keys and bad values of a ``[controller]`` or ``[sequential]`` table (the
    controller's ``preset`` name is checked by its field validator)."""
    if section == "controller":
        overrides = {k: v for k, v in overrides.items() if k != "preset"}
    return [
        (f"{section}.{key}" if key else section, message)
        for key, message in override_problems(_OVERRIDE_TARGETS[section], overrides)
    ]


# --------------------------------------------------------------------------------------
# pydantic errors → problems
# --------------------------------------------------------------------------------------


def _unwrap(annotation: Any) -> Any:
    """Strip Annotated / Optional from a type annotation."""
    while True:
        origin = typing.get_origin(annotation)
        if origin is Annotated:
            annotation = typing.get_args(annotation)[0]
        elif origin in (Union, types.UnionType):
            args = [a for a in typing.get_args(annotation) if a is not type(None)]
            if len(args) != 1:
                return annotation
            annotation = args[0]
        else:
            return annotation


def _walk(loc: Sequence[str | int]) -> tuple[Any, Any]:
    """Follow a raw pydantic ``loc`` from :class:`Scenario`; return (annotation, FieldInfo)
    of the last element (either may be ``None`` when the walk leaves the schema)."""
    ann: Any = Scenario
    info = None
    for part in loc:
        ann = _unwrap(ann)
        origin = typing.get_origin(ann)
        if isinstance(part, int) and origin in (tuple, list):
            ann, info = typing.get_args(ann)[0], None
        elif isinstance(part, str) and origin in (Union, types.UnionType):
            ann, info = OBSTACLE_TYPES.get(part), None
        elif isinstance(part, str) and isinstance(ann, type) and issubclass(ann, BaseModel):
            info = ann.model_fields.get(part)
            if info is None:
                return None, None
            ann = info.annotation
        else:
            return None, None
        if ann is None:
            return None, None
    return ann, info


def _expected(ann: Any) -> str:
    """What a value of this annotation looks like, in TOML words."""
    ann = _unwrap(ann)
    origin = typing.get_origin(ann)
    if ann is float:
        return "a number"
    if ann is int:
        return "an integer"
    if ann is str:
        return "a string"
    if ann is bool:
        return "true or false"
    if origin is Literal:
        return "one of " + ", ".join(json.dumps(a) for a in typing.get_args(ann))
    if origin in (tuple, list):
        inner = _unwrap(typing.get_args(ann)[0])
        if inner is float:
            return "an array of numbers"
        if inner is int:
            return "an array of integers"
        if typing.get_origin(inner) in (tuple, list):
            return "an array of arrays of numbers"
        return "an array of tables"
    if origin is dict or origin in (Union, types.UnionType):
        return "a table"
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return "a table"
    return "a value"


_TABLES = ("a table", "an array of tables")


def _path(loc: Sequence[str | int]) -> str:
    """A raw pydantic ``loc`` as a TOML field path (drops discriminated-union tags)."""
    out = ""
    for i, part in enumerate(loc):
        if (
            isinstance(part, str)
            and i > 0
            and isinstance(loc[i - 1], int)
            and part in OBSTACLE_TYPES
            and _is_obstacle_union(loc[:i])
        ):
            continue
        out = join_path(out, part)
    return out


def _is_obstacle_union(prefix: Sequence[str | int]) -> bool:
    ann, _ = _walk(prefix)
    return typing.get_origin(_unwrap(ann)) in (Union, types.UnionType)


def _message(err: dict[str, Any]) -> str:
    kind = err["type"]
    loc = err["loc"]
    value = err.get("input")
    ctx = err.get("ctx") or {}
    ann, info = _walk(loc)
    description = ""
    if info is not None and info.description and _expected(ann) not in _TABLES:
        description = f" — {info.description}"
    if kind == "missing":
        unwrapped = _unwrap(ann)
        if isinstance(unwrapped, type) and issubclass(unwrapped, BaseModel):
            return f"required table [{_path(loc)}] is missing"
        expected = _expected(ann) if ann is not None else "a value"
        return f"required key is missing; expected {expected}{description}"
    if kind == "extra_forbidden":
        parent, _ = _walk(loc[:-1])
        parent = _unwrap(parent)
        if isinstance(parent, type) and issubclass(parent, BaseModel):
            valid = list(parent.model_fields)
            noun, where = _where(loc[:-1], parent)
            return unknown_key_text(str(loc[-1]), valid, noun, where)
        return "unknown key"
    if kind in {
        "float_type",
        "int_type",
        "string_type",
        "bool_type",
        "tuple_type",
        "list_type",
        "dict_type",
        "model_type",
        "model_attributes_type",
        "int_from_float",
        "float_parsing",
        "int_parsing",
    }:
        expected = _expected(ann) if ann is not None else "another type"
        hint = ""
        if expected == "an array of tables" and isinstance(value, dict):
            hint = f" (write a [[{_path(loc)}]] header for each entry)"
        return f"expected {expected}, {got(value)}{hint}{description}"
    if kind == "literal_error":
        expected = _expected(ann) if ann is not None else str(ctx.get("expected", "?"))
        return f"expected {expected}, {got(value)}"
    if kind == "union_tag_invalid":
        return f"unknown obstacle type {ctx.get('tag')!r}; expected one of {_OBSTACLE_LIST}"
    if kind == "union_tag_not_found":
        return f"required key is missing; expected one of {_OBSTACLE_LIST}"
    if kind == "finite_number":
        return f"expected a finite number, {got(value)}"
    bounds = {
        "greater_than": ("gt", ">"),
        "greater_than_equal": ("ge", ">="),
        "less_than": ("lt", "<"),
        "less_than_equal": ("le", "<="),
    }
    if kind in bounds:
        key, op = bounds[kind]
        limit = ctx.get(key)
        limit_text = _fmt(limit) if isinstance(limit, int | float) else str(limit)
        return f"must be {op} {limit_text}, got {value!r}{description}"
    if kind == "too_short":
        return f"needs at least {ctx.get('min_length')} item(s), got {ctx.get('actual_length')}"
    if kind == "too_long":
        return f"takes at most {ctx.get('max_length')} item(s), got {ctx.get('actual_length')}"
    if kind == "string_too_short":
        return "must not be empty"
    return str(err.get("msg", kind))


def _where(loc: Sequence[str | int], model: type[BaseModel]) -> tuple[str, str]:
    """(noun, location) of an unknown key, e.g. ("key", " in a sphere obstacle")."""
    if not loc:
        return "top-level key", ""
    if model in OBSTACLE_TYPES.values():
        return "key", f" in a {loc[-1]} obstacle"
    if isinstance(loc[-1], int):
        return "key", f" in [[{_path(loc[:-1])}]]"
    return "key", f" in [{_path(loc)}]"


def problems_from_validation_error(exc: ValidationError) -> list[Problem]:
    """One ``(field, message)`` per problem, field paths in TOML terms."""
    out: list[Problem] = []
    for err in exc.errors(include_url=False):
        base = _path(err["loc"])
        if err["type"] in ("union_tag_invalid", "union_tag_not_found"):
            base = join_path(base, "type")
        if err["type"] == PROBLEMS:
            for sub, msg in err["ctx"]["problems"]:
                out.append((join_path(base, sub) if sub else base, msg))
        else:
            out.append((base, _message(err)))
    return out


def scenario_error(source: str, problems: Sequence[Problem]) -> ScenarioError:
    """A :class:`ScenarioError` with ``source`` and ``problems`` attributes; its text is
    :func:`format_problems` of them."""
    return problems_error(ScenarioError, source, problems, "scenario")
