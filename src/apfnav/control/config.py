"""Controller configuration: one frozen, validated dataclass.

Lengths are metres, times seconds. Length parameters left at ``None`` are derived from
``sensor_range`` (the vehicle's detection range: the paper's conclusion names the sensor's
detection range as what a weighting design must consider), so one parameter set scales
from a 10 m 2D test to a 30 m sonar. :meth:`ControllerConfig.resolved` gives the values in
force.

Options of one feature go together (:data:`FEATURES`): a setting of a feature that is off
(``reach_horizon`` with ``descent = "gradient"``) is an error, never ignored. In a file's
``[controller]`` table they are written in sub-tables, ``descent = { kind = "reachable",
horizon = 65 }`` and ``speed = { clearance = 1.5 }`` (:func:`flatten_table`,
:data:`DESCENT_TABLE`, :data:`SPEED_TABLE`); named sets are in :mod:`apfnav.presets`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from apfnav.control.limits import (
    MAX_CAPACITY,
    MAX_COUNT,
    MAX_DIRECTIONS,
    MAX_DURATION,
    MAX_GROWTH,
    MAX_LENGTH,
    MAX_MAGNITUDE,
    MAX_REACH_HORIZON,
    MAX_SENSOR_RANGE,
    MAX_VEHICLE_RADIUS,
    MIN_LENGTH,
    MIN_MAGNITUDE,
)
from apfnav.errors import ConfigError, unknown_names

__all__ = ["CHOICES", "DESCENT_TABLE", "FEATURES", "SPEED_TABLE", "ControllerConfig",
           "flatten_table", "merge_tables", "nested_table", "ResolvedConfig",
           "DERIVED_FROM_SENSOR_RANGE"]

DERIVED_FROM_SENSOR_RANGE: dict[str, float] = {
    "reaction_distance": 0.1,
    "merge_distance": 0.05,
    "forget_distance": 0.5,
    "influence_distance": 1.5,
    "path_halfwidth": 0.5,
    "approach_distance": 0.5,
    "near_goal_distance": 0.25,
    "min_progress": 0.05,
    "escape_distance": 0.5,
    "pin_radius": 1.0,
    "reach_horizon": 1.0,
}
"""Factor times ``sensor_range`` used for each length parameter left at ``None``."""


@dataclass(frozen=True)
class ControllerConfig:
    """Parameters of :class:`apfnav.AvoidanceController` (and :class:`apfnav.PlainPotential`).

    Attributes:
        sensor_range: detection range of the vehicle's sensor, m (> 0). Sets the scale of
            every length left at ``None``.
        reaction_distance: distance at which the vehicle must start reacting to an
            obstacle ahead, m: a property of its dynamics (an ideal robot that stops at
            once needs little; a torpedo AUV about its turning radius). Sets the scale of
            the obstacle weight, and is the turning radius of ``descent = "reachable"``.
            The simulator takes it from the vehicle model.
        w_o: obstacle weight in units of ``reaction_distance^2`` (> 0): one stored
            coordinate at ``sqrt(w_o / w_d) * reaction_distance`` balances the far-goal pull.
        w_d: destination weight (> 0); with ``adapt_goal_weight`` it is the magnitude of
            the attractive gradient beyond ``near_goal_distance``.
        min_distance: softening radius of 1/r, m (> 0), see :mod:`apfnav.control.field`.
        capacity: most obstacle coordinates stored (>= 1).
        merge_distance: detections closer than this to a stored coordinate merge, m.
        forget_distance: stored coordinates behind and farther than this are forgotten, m.
        influence_distance: stored coordinates farther than this get weight 0, m.
        path_halfwidth: coordinates this far off the line to the goal get half weight, m.
        behind_factor: weight of a coordinate straight behind relative to straight ahead.
        braking_factor: in track mode, of the obstacles' push that points against
            "ahead" (it would brake or reverse the vehicle) only this fraction, in [0, 1],
            is kept; the rest is turned sideways, towards the side the push already leans
            to (left, then up, of "ahead" when it leans to none), keeping its magnitude.
            1 is the paper's field. A vehicle that cannot stop (an AUV has a minimum
            speed) avoids better with less: the push then steers it round the obstacle
            instead of turning it back.
        approach_gain: how much the weight rises when closing on a coordinate ahead (>= 0).
        approach_distance: the rise starts inside this distance, m.
        near_goal_distance: inside this distance of the goal eq. 2 applies unscaled, m.
        adapt_goal_weight: schedule ``w_d`` with the goal distance (see
            :mod:`apfnav.control.weights`); False uses ``w_d * sensor_range^2`` throughout.
        deadlock_window: progress window of the deadlock detector, s (> 0).
        progress_ratio: a window with less progress than this fraction of the path
            travelled is a deadlock (in [0, 1)).
        min_progress: a window with less travel and less progress than this is a
            deadlock (a stopped vehicle), m.
        alternation_steps: consecutive sign flips of the goal-ward command component that
            count as a deadlock (>= 0; 0 disables).
        escape_goal_factor: ``w_d`` is multiplied by this during an escape (in [0, 1)).
        escape_distance: an escape ends this far from where it began, m; it grows by
            ``escape_growth`` for each further escape in a row.
        escape_duration: an escape ends after this long at most, s.
        escape_bias: weight of the symmetry-breaking side vector during an escape (>= 0).
        escape_growth: growth factor of ``escape_distance`` per repeated escape (>= 1).
        pin_radius: stored coordinates within this distance are pinned on escape, m.
        confirm_hits: a stored coordinate takes part in the field (and blocks the free
            way of the clutter extensions) once it has absorbed this many detections,
            integer in [1, 16]. 1 (the paper): every return counts at once. 2 or 3: a
            false echo (a fish, bubbles), seen once and never again at that place, adds
            nothing, at the price of reacting one or two sensor scans later to a real
            obstacle. An unconfirmed entry adds no push, does not block the free way and
            does not let a deadlock start an escape, but it is stored like any other
            (it takes a slot under the capacity rule, can be pinned, and a detection
            merging into it moves it). :class:`~apfnav.PlainPotential` ignores it.
        virtual_obstacle_gain: weight multiplier of the virtual obstacle stored at the
            deadlock position (>= 0; 0 stores none).
        escape_scale: what the escape's side vector is weighed against (see
            :func:`apfnav.control.escape.escape_direction`): ``"goal"`` (default), the
            destination's full pull, so the obstacles' push keeps priority near them;
            ``"unit"`` (apfnav 0.1), the field's direction, which lets the side bias drive
            the vehicle into an obstacle beside it (a wall of a corridor or a trap).
        escape_weights: obstacle weights during an escape: ``"goal"``, "ahead" and the
            path are the destination's direction, as when the escape began (what the
            escape runs into, on the far side from the destination, counts little);
            ``"both"``, the larger of that weight and the weight with the direction of
            motion as "ahead" and as the path.

    Extensions for cluttered 2D worlds (see :class:`apfnav.AvoidanceController`; the
    defaults keep the paper's logic; :class:`apfnav.PlainPotential` ignores them):

    Attributes:
        repulsion_law: ``"inverse"``: eq. 1 on the centre distance (the paper);
            ``"clearance"``: ``(1/s - 1/s_0)^2 / 2`` on the hull clearance ``s = r -
            body_radius``, 0 beyond ``s_0 = influence_distance - body_radius`` (see
            :func:`apfnav.control.field.clearance_potential`).
        body_radius: radius of the vehicle's hull, m (>= 0): used by the clearance law,
            the lookahead's free way and the speed control.
        descent: ``"gradient"``: the direction of ``-grad P`` (eq. 4, the paper);
            ``"lookahead"`` (2D only): the free direction whose step ends at the lowest
            potential; ``"reachable"`` (2D and 3D, for a vehicle with a turning radius):
            the direction whose predicted path (an arc of radius ``reaction_distance``)
            scores best on the potential, see :mod:`apfnav.control.descent.reachable`.
        lookahead: step of the lookahead descent, m (> 0).
        lookahead_directions: candidate directions of the lookahead descent (>= 4).
        lookahead_inertia: metres of progress a full reversal of the last direction must
            be worth to the lookahead descent (>= 0).
        memory_relevance: ``"goal"``: a full memory drops entries behind the vehicle (on
            the far side from the destination) first, then the farthest (the paper's
            list); ``"distance"``: the farthest first.
        speed_clearance: free distance ahead for full speed, m (>= 0; 0: no speed
            control, every command at full speed as in the paper).
        slow_clearance: hull clearance to the nearest coordinate in front for full
            speed, m (>= 0; 0: not used).
        speed_margin: added to ``body_radius`` for the free-way corridor, m (>= 0).
        min_speed: smallest speed fraction commanded while the way is open, in (0, 1].

    Reachable descent (``descent = "reachable"``, see :mod:`apfnav.control.descent.reachable`; the
    turning radius is ``reaction_distance``, the hull radius ``body_radius``):

    Attributes:
        reach_horizon: length of each predicted path, m (> 0; default: ``sensor_range``).
        reach_delay: straight run before the predicted turn starts, m (>= 0): the
            autopilot's lag.
        reach_clearance: closest approach wanted to a sensed coordinate, m (> 0).
        reach_headings: candidate azimuths, integer in [4, 360] (in 3D at each of 5
            elevations).
        reach_inertia: cost of a full reversal of the last choice (>= 0).
        reach_vertical_cost: cost per unit of difference between a candidate's vertical
            component and the field's (>= 0, 3D).
        reach_barrier: cost per m^2 of shortfall from ``reach_clearance`` (>= 0).
        reach_carry_turn: the delay run of each predicted path follows the turn the vehicle
            is in (measured from its axis at the last step, at most its turning radius)
            instead of a straight line (true/false; default false).
        reach_truncate: a path earns no progress towards the destination past its first
            sample within ``body_radius`` + 1 m of a stored coordinate (true/false;
            default false).
        reach_path_model: how a path is predicted: ``"arc"`` (default: one arc of the
            turning radius in the plane of the heading and the candidate,
            :func:`apfnav.control.descent.reachable.predicted_paths`) or ``"plan"`` (3D: a
            turn in plan and a separate climb to the candidate's elevation, clipped to
            ``reach_climb_deg``, as the heading and pitch autopilots fly it:
            :func:`apfnav.control.descent.paths.plan_climb_paths`; in 2D the arc).
        reach_climb_deg: steepest flight-path angle the vehicle holds, deg, in [0, 90),
            read by ``reach_path_model = "plan"`` (0, the default: no limit).

    The costs are in units of ``w_d`` x m, "metres of progress" towards a far
    destination (see :mod:`apfnav.control.descent.reachable`). The defaults of ``reach_delay`` and
    ``reach_clearance`` (absolute metres, not scaled) and of the costs were set for the
    REMUS 100 class AUV (30 m sonar, 20.8 m turning radius); a smaller vehicle needs
    smaller ones.

    Limits (:mod:`apfnav.control.limits`): ``sensor_range`` in [1e-6, 1e5] m; other
    lengths in (0, 1e6] m (``body_radius`` <= 1e3 m; those that may be 0 say so above);
    ``reach_horizon`` (or ``sensor_range`` when it is None) <= 5000 m with the reachable
    descent; times in (0, 1e8] s; weights, gains and costs <= 1e9; ``escape_growth`` <=
    1e3; ``capacity`` <= 100000, ``lookahead_directions`` <= 3600, ``alternation_steps``
    <= 1e6; a non-zero value has magnitude >= 1e-12. Anything else raises
    :class:`ConfigError` naming the field and the allowed range.
    """

    sensor_range: float = 10.0
    reaction_distance: float | None = None
    w_o: float = 1.0
    w_d: float = 1.0
    min_distance: float = 0.01
    capacity: int = 64
    merge_distance: float | None = None
    forget_distance: float | None = None
    influence_distance: float | None = None
    path_halfwidth: float | None = None
    behind_factor: float = 0.25
    braking_factor: float = 1.0
    approach_gain: float = 1.0
    approach_distance: float | None = None
    near_goal_distance: float | None = None
    adapt_goal_weight: bool = True
    deadlock_window: float = 10.0
    progress_ratio: float = 0.1
    min_progress: float | None = None
    alternation_steps: int = 4
    escape_goal_factor: float = 0.1
    escape_distance: float | None = None
    escape_duration: float = 30.0
    escape_bias: float = 1.0
    escape_growth: float = 1.5
    pin_radius: float | None = None
    virtual_obstacle_gain: float = 2.0
    confirm_hits: int = 1
    escape_scale: str = "goal"
    escape_weights: str = "goal"
    repulsion_law: str = "inverse"
    body_radius: float = 0.0
    descent: str = "gradient"
    lookahead: float = 0.5
    lookahead_directions: int = 72
    lookahead_inertia: float = 0.1
    memory_relevance: str = "goal"
    speed_clearance: float = 0.0
    slow_clearance: float = 0.0
    speed_margin: float = 0.05
    min_speed: float = 0.02
    reach_horizon: float | None = None
    reach_delay: float = 3.0
    reach_clearance: float = 4.0
    reach_headings: int = 36
    reach_inertia: float = 6.0
    reach_vertical_cost: float = 9.0
    reach_barrier: float = 10.0
    reach_carry_turn: bool = False
    reach_truncate: bool = False
    reach_path_model: str = "arc"
    reach_climb_deg: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in CHOICES:
                if not isinstance(value, str) or value not in CHOICES[f.name]:
                    raise ConfigError(
                        f"{f.name}: expected one of {', '.join(map(repr, CHOICES[f.name]))}, "
                        f"got {value!r}"
                    )
                continue
            if f.name in _BOOLEAN:
                if not isinstance(value, bool):
                    raise ConfigError(f"{f.name}: expected true or false, got {value!r}")
                continue
            if f.name in _INTEGER_LOW:
                if isinstance(value, bool) or not isinstance(value, int):
                    raise ConfigError(f"{f.name}: expected an integer, got {value!r}")
                low = _INTEGER_LOW[f.name]
                high = _INTEGER_HIGH[f.name]
                if value < low or value > high:
                    raise ConfigError(f"{f.name}: expected an integer in [{low}, {high}], "
                                      f"got {value!r}")
                continue
            if value is None and f.name in DERIVED_FROM_SENSOR_RANGE:
                continue
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ConfigError(f"{f.name}: expected a number, got {value!r}")
            try:
                x = float(value)
            except OverflowError:  # an int beyond the float range
                x = math.inf if value > 0 else -math.inf
            if math.isnan(x):
                raise ConfigError(f"{f.name}: expected a finite number, got {value!r}")
            lo, lo_ok, hi, hi_ok = _RANGES.get(f.name, _LENGTH)
            if x < lo or (x == lo and not lo_ok) or x > hi or (x == hi and not hi_ok):
                lo_s = "[" if lo_ok else "("
                hi_s = "]" if hi_ok else ")"
                raise ConfigError(
                    f"{f.name}: expected a value in {lo_s}{lo:g}, {hi:g}{hi_s}, got {value!r}"
                )
            if 0.0 < abs(x) < MIN_MAGNITUDE:
                either = "0 or " if lo_ok else ""
                raise ConfigError(
                    f"{f.name}: expected {either}a value >= {MIN_MAGNITUDE:g} (smaller "
                    f"numbers underflow), got {value!r}"
                )
        if self.descent == "reachable":
            horizon = (self.sensor_range if self.reach_horizon is None
                       else self.reach_horizon)
            if horizon > MAX_REACH_HORIZON:
                given = ("" if self.reach_horizon is not None
                         else f" (left at None: sensor_range {self.sensor_range:g})")
                raise ConfigError(
                    f"reach_horizon: expected a value in (0, {MAX_REACH_HORIZON:g}] with "
                    f"descent = 'reachable' (every path is sampled at most "
                    f"1 m apart), got {horizon!r}{given}"
                )
        if type(self) is ControllerConfig:  # a resolved config has its lengths filled in
            self._check_features()

    def _check_features(self) -> None:
        """Every parameter set away from its default is read by a feature that is on."""
        defaults = _DEFAULTS
        for feature, names in FEATURES.items():
            if _feature_on(self, feature):
                continue
            for name in names:
                if getattr(self, name) != defaults[name]:
                    want = ("speed_clearance > 0" if feature == "speed"
                            else f"descent = {feature!r}")
                    raise ConfigError(
                        f"{name}: read only with {want} (descent is {self.descent!r}, "
                        f"speed_clearance {self.speed_clearance:g}; in a file: "
                        f"{_file_name(name)}), got {getattr(self, name)!r}"
                    )
        if self.approach_distance is not None and self.approach_gain == 0.0:
            raise ConfigError(
                f"approach_distance: read only with approach_gain > 0 (the rise of the "
                f"weights on approach is off), got {self.approach_distance!r}"
            )
        if (self.speed_margin != defaults["speed_margin"] and self.descent != "lookahead"
                and self.speed_clearance <= 0.0):
            raise ConfigError(
                f"speed_margin: read only with descent = 'lookahead' or speed_clearance > 0, "
                f"got {self.speed_margin!r}"
            )

    @classmethod
    def file_keys(cls) -> list[str]:
        """The keys of a file's ``[controller]`` table (:func:`flatten_table`)."""
        return [f.name for f in fields(cls) if f.init and f.name not in _GROUPED] + [
            "descent", "speed", "preset"]

    @classmethod
    def from_table(cls, table: Mapping[str, Any]) -> ControllerConfig:
        """The configuration of a file's ``[controller]`` table (:func:`flatten_table`) on
        top of the defaults. A table naming a ``preset`` raises :class:`ConfigError`: the
        preset is the base under the table (:func:`apfnav.presets.preset_config`, or the
        simulator's :func:`apfnav.sim.controllers.potential_config`)."""
        kwargs = flatten_table(table)
        if "preset" in kwargs:
            raise ConfigError("preset: a table naming a preset is built on that preset: "
                              "apfnav.presets.preset_config(name, **rest)")
        return cls(**kwargs)

    @classmethod
    def table_kwargs(cls, table: Mapping[str, Any]) -> dict[str, Any]:
        """A file's ``[controller]`` table as validated keyword arguments (flat names; a
        ``preset`` key, if any, kept as it is: the name of the base under them)."""
        kwargs = flatten_table(table)
        name = kwargs.pop("preset", None)
        cls(**kwargs)
        return kwargs if name is None else {"preset": name, **kwargs}

    @staticmethod
    def key_hint(key: str) -> str | None:
        """Where a field that a file writes in a sub-table goes (``reach_horizon``: in the
        descent table), or None for any other key."""
        return _where(key) if key in _GROUPED and key != "descent" else None

    @staticmethod
    def key_context(name: str) -> dict[str, Any]:
        """The settings under which parameter ``name`` is read (e.g. ``{"descent":
        "reachable"}`` for ``reach_horizon``): what a check of that one value needs."""
        for feature, names in FEATURES.items():
            if name in names:
                return {"speed_clearance": 1.0} if feature == "speed" else {"descent": feature}
        return {"speed_clearance": 1.0} if name == "speed_margin" else {}

    def resolved(self) -> ResolvedConfig:
        """All parameters with the derived lengths filled in (m)."""
        values = asdict(self)
        for name, factor in DERIVED_FROM_SENSOR_RANGE.items():
            if values[name] is None:
                values[name] = factor * self.sensor_range
        return ResolvedConfig(**values)

    def with_overrides(self, **overrides: Any) -> ControllerConfig:
        """A copy with some fields replaced; unknown names raise :class:`ConfigError`."""
        valid = [f.name for f in fields(self) if f.init]
        unknown = [k for k in overrides if k not in valid]
        if unknown:
            raise ConfigError(unknown_names(unknown, valid, "controller parameter"))
        if "descent" in overrides and overrides["descent"] != self.descent:
            # the descent and its settings go together: the old one's values do not stay
            for feature in ("lookahead", "reachable"):
                if feature != overrides["descent"]:
                    for name in FEATURES[feature]:
                        overrides.setdefault(name, _DEFAULTS[name])
        return replace(self, **overrides)


FEATURES: dict[str, tuple[str, ...]] = {
    "lookahead": ("lookahead", "lookahead_directions", "lookahead_inertia"),
    "reachable": ("reach_horizon", "reach_delay", "reach_clearance", "reach_headings",
                  "reach_inertia", "reach_vertical_cost", "reach_barrier", "reach_carry_turn",
                  "reach_truncate", "reach_path_model", "reach_climb_deg"),
    "speed": ("slow_clearance", "min_speed"),
}
"""The parameters read only by one feature: ``"lookahead"`` and ``"reachable"`` (the
descents of those names), ``"speed"`` (speed control, on when ``speed_clearance > 0``).
Setting one while its feature is off is an error (it would be ignored); switching
``descent`` with :meth:`ControllerConfig.with_overrides` drops the other descents' values.
``speed_margin`` is read by the lookahead descent and by speed control. The vehicle's
facts (``sensor_range``, ``reaction_distance``, ``body_radius``) are accepted whatever is
on: a design from the vehicle sets them all."""


DESCENT_TABLE: dict[str, dict[str, str]] = {
    "gradient": {},
    "lookahead": {"step": "lookahead", "directions": "lookahead_directions",
                  "inertia": "lookahead_inertia", "margin": "speed_margin"},
    "reachable": {"horizon": "reach_horizon", "delay": "reach_delay",
                  "clearance": "reach_clearance", "headings": "reach_headings",
                  "inertia": "reach_inertia", "vertical_cost": "reach_vertical_cost",
                  "barrier": "reach_barrier", "carry_turn": "reach_carry_turn",
                  "truncate": "reach_truncate", "path_model": "reach_path_model",
                  "climb_deg": "reach_climb_deg"},
}
"""File-table keys of each descent (``[controller.descent]``, with ``kind``) -> the
:class:`ControllerConfig` field they set."""

SPEED_TABLE: dict[str, str] = {"clearance": "speed_clearance", "slow_clearance": "slow_clearance",
                               "margin": "speed_margin", "min_speed": "min_speed"}
"""File-table keys of speed control (``[controller.speed]``) -> the field they set."""

_GROUPED = {name for keys in DESCENT_TABLE.values() for name in keys.values()} | set(
    SPEED_TABLE.values()) | {"descent"}


def flatten_table(table: Mapping[str, Any]) -> dict[str, Any]:
    """A file's ``[controller]`` table, with its ``descent`` and ``speed`` sub-tables, as
    :class:`ControllerConfig` keyword arguments (a new dict).

    ``descent = "reachable"`` is short for ``descent = { kind = "reachable" }``; a descent
    table always names its ``kind`` (a suite's override of it merges key by key into the
    scenario's when the kind is the same, and replaces it otherwise). A feature's field
    written at the top level (``reach_horizon``), a key of another descent than ``kind``,
    or an unknown key raises :class:`ConfigError` naming it (``descent.horizon``).
    """
    out: dict[str, Any] = {}
    for key, value in table.items():
        if key in ("descent", "speed"):
            continue
        if key in _GROUPED:
            raise ConfigError(f"{key}: {_where(key)}")
        out[key] = value
    if "descent" in table:
        out.update(_flatten_descent(table["descent"]))
    if "speed" in table:
        speed = table["speed"]
        if not isinstance(speed, Mapping):
            raise ConfigError(f"speed: expected a table of {', '.join(SPEED_TABLE)}, got "
                              f"{speed!r}")
        for key, value in speed.items():
            if key not in SPEED_TABLE:
                raise ConfigError(unknown_names([f"speed.{key}"],
                                                [f"speed.{k}" for k in SPEED_TABLE],
                                                "speed control setting"))
            name = SPEED_TABLE[key]
            if name in out and out[name] != value:
                raise ConfigError(f"speed.{key}: the lookahead descent's margin is the same "
                                  f"setting, given as {out[name]!r}; got {value!r}")
            out[name] = value
    return out


def _flatten_descent(descent: Any) -> dict[str, Any]:
    if isinstance(descent, str):
        descent = {"kind": descent}
    if not isinstance(descent, Mapping):
        raise ConfigError(f"descent: expected a table with a kind ({', '.join(DESCENT_TABLE)})"
                          f" and its settings, got {descent!r}")
    kind = descent.get("kind")
    keys = [k for k in descent if k != "kind"]
    if not isinstance(kind, str) or kind not in DESCENT_TABLE:
        raise ConfigError(f"descent.kind: expected one of "
                          f"{', '.join(map(repr, DESCENT_TABLE))}, got {kind!r}")
    out: dict[str, Any] = {"descent": kind}
    valid = DESCENT_TABLE[kind]
    for key in keys:
        if key not in valid:
            owners = [k for k, table in DESCENT_TABLE.items() if key in table]
            if owners:
                raise ConfigError(f"descent.{key}: a setting of the {owners[0]!r} descent, "
                                  f"not of {kind!r}")
            raise ConfigError(unknown_names([f"descent.{key}"],
                                            [f"descent.{k}" for k in valid] or ["descent.kind"],
                                            f"setting of the {kind!r} descent"))
        out[valid[key]] = descent[key]
    return out


def _where(name: str) -> str:
    """Where the grouped field ``name`` goes in a file table."""
    if name == "descent":
        return "goes in the descent table"  # pragma: no cover - handled by flatten_table
    for kind, table in DESCENT_TABLE.items():
        for key, field_name in table.items():
            if field_name == name and name != "speed_margin":
                return (f"a setting of the {kind!r} descent: write it in the descent table, "
                        f"descent = {{ kind = {kind!r}, {key} = ... }}")
    key = next(k for k, v in SPEED_TABLE.items() if v == name)
    return f"a setting of speed control: write it in the speed table, speed = {{ {key} = ... }}"


def _file_name(name: str) -> str:
    """The file-table spelling of the grouped field ``name`` (``descent.horizon``)."""
    for table, prefix in [(t, "descent") for t in DESCENT_TABLE.values()] + [
            (SPEED_TABLE, "speed")]:
        for key, field_name in table.items():
            if field_name == name:
                return f"{prefix}.{key}"
    return name  # pragma: no cover - every grouped field has a file key


def nested_table(values: Mapping[str, Any]) -> dict[str, Any]:
    """:class:`ControllerConfig` keyword arguments (flat field names) in the file form of
    :func:`flatten_table`: the descent's and speed control's fields in their sub-tables."""
    out: dict[str, Any] = {}
    descent: dict[str, Any] = {}
    speed: dict[str, Any] = {}
    kind = values.get("descent")
    for name, value in values.items():
        if name == "descent":
            descent["kind"] = value
        elif name in _GROUPED:
            speed_key = next((k for k, v in SPEED_TABLE.items() if v == name), None)
            owner = next((k for k, t in DESCENT_TABLE.items() if name in t.values()
                          and (kind in (None, k) or name != "speed_margin")), None)
            if speed_key is not None and (owner is None or kind != "lookahead"):
                speed[speed_key] = value
            else:
                key = next(k for k, v in DESCENT_TABLE[owner].items() if v == name)
                descent[key] = value
        else:
            out[name] = value
    if descent:
        out["descent"] = descent
    if speed:
        out["speed"] = speed
    return out


def merge_tables(*tables: Mapping[str, Any]) -> dict[str, Any]:
    """Parameter tables (name -> value) merged, later ones on top, key by key; except that
    a table setting ``descent`` to another kind than the tables below it drops their
    values of the other descents' parameters, and one setting ``speed_clearance = 0``
    (speed control off) drops their speed control settings (a feature and its settings
    go together, see :data:`FEATURES`)."""
    out: dict[str, Any] = {}
    for table in tables:
        kind = table.get("descent")
        if kind is not None and kind != out.get("descent", "gradient"):
            for feature in ("lookahead", "reachable"):
                if feature != kind:
                    for name in FEATURES[feature]:
                        out.pop(name, None)
        if table.get("speed_clearance") == 0.0:  # speed control off: its settings go too
            for name in FEATURES["speed"]:
                out.pop(name, None)
        out.update(table)
    return out


def _feature_on(config: ControllerConfig, feature: str) -> bool:
    if feature == "speed":
        return config.speed_clearance > 0.0
    return config.descent == feature


CHOICES: dict[str, tuple[str, ...]] = {
    "escape_scale": ("goal", "unit"),
    "escape_weights": ("goal", "both"),
    "repulsion_law": ("inverse", "clearance"),
    "descent": ("gradient", "lookahead", "reachable"),
    "memory_relevance": ("goal", "distance"),
    "reach_path_model": ("arc", "plan"),
}
"""The string parameters and their allowed values (the first is the default)."""

# true/false parameters
_BOOLEAN = ("adapt_goal_weight", "reach_carry_turn", "reach_truncate")
# integer parameters: smallest value
_INTEGER_LOW = {"capacity": 1, "alternation_steps": 0, "lookahead_directions": 4,
                "confirm_hits": 1, "reach_headings": 4}
# integer parameters: largest value (confirm_hits: the cap of an entry's merge count,
# apfnav.control.memory.MAX_MERGE_COUNT, which a test keeps equal)
_INTEGER_HIGH = {"capacity": MAX_CAPACITY, "alternation_steps": MAX_COUNT,
                 "lookahead_directions": MAX_DIRECTIONS, "confirm_hits": 16,
                 "reach_headings": 360}

# name: (low, low inclusive, high, high inclusive); a length (m) is _LENGTH unless listed.
# Every non-zero value must also have a magnitude >= MIN_MAGNITUDE (apfnav.control.limits).
_LENGTH = (0.0, False, MAX_LENGTH, True)
_COST = (0.0, True, MAX_MAGNITUDE, True)  # a weight, gain or cost that may be 0
_CLEARANCE = (0.0, True, MAX_LENGTH, True)  # a length that may be 0
_RANGES: dict[str, tuple[float, bool, float, bool]] = {
    "sensor_range": (MIN_LENGTH, True, MAX_SENSOR_RANGE, True),
    "w_o": (0.0, False, MAX_MAGNITUDE, True),
    "w_d": (0.0, False, MAX_MAGNITUDE, True),
    "deadlock_window": (0.0, False, MAX_DURATION, True),
    "escape_duration": (0.0, False, MAX_DURATION, True),
    "body_radius": (0.0, True, MAX_VEHICLE_RADIUS, True),
    "lookahead_inertia": _CLEARANCE,
    "reach_delay": _CLEARANCE,
    "reach_inertia": _COST,
    "reach_vertical_cost": _COST,
    "reach_barrier": _COST,
    "reach_climb_deg": (0.0, True, 90.0, False),
    "speed_clearance": _CLEARANCE,
    "slow_clearance": _CLEARANCE,
    "speed_margin": _CLEARANCE,
    "min_speed": (0.0, False, 1.0, True),
    "behind_factor": (0.0, True, 1.0, True),
    "braking_factor": (0.0, True, 1.0, True),
    "approach_gain": _COST,
    "progress_ratio": (0.0, True, 1.0, False),
    "escape_goal_factor": (0.0, True, 1.0, False),
    "escape_bias": _COST,
    "escape_growth": (1.0, True, MAX_GROWTH, True),
    "virtual_obstacle_gain": _COST,
}


_DEFAULTS: dict[str, Any] = {f.name: f.default for f in fields(ControllerConfig)}


@dataclass(frozen=True)
class ResolvedConfig(ControllerConfig):
    """A :class:`ControllerConfig` whose derived lengths are all filled in (floats, m)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in DERIVED_FROM_SENSOR_RANGE:
            if getattr(self, name) is None:  # pragma: no cover - resolved() fills them
                raise ConfigError(f"{name}: must be resolved")
