"""The search space of ``apfnav tune``: which parameters a trial sets, over what range.

Two kinds of parameter (:class:`Param`):

- ``constant``: a free constant of the design method
  (:data:`apfnav.control.design.FREE_CONSTANTS`, dimensionless). A trial's constants go
  through :func:`apfnav.control.design.design` for each world's vehicle and sensor, so
  the tuned set stays a function of the vehicle's facts.
- ``config``: a :class:`~apfnav.control.config.ControllerConfig` field, set directly on
  top of the design. Weights, gains and fractions are searched as they are; lengths are
  searched in units of the sensor range ``S`` (``unit = "S"``; the paper's own scaling,
  :data:`~apfnav.control.config.DERIVED_FROM_SENSOR_RANGE`) and written out in metres.

:data:`CATALOGUE` holds every parameter the tuner knows, each with its default range,
its scale (log or linear) and the hard bounds a ``--space`` file may not leave.
:func:`default_space` is the design method's constants that bear on the suite's vehicles
(a constant that changes no designed value of any training world is left out).

A ``--space`` file (TOML) lists the parameters to search::

    defaults = true              # also search the default space (default: false)

    [params.balance_fraction]    # a catalogue range, narrowed
    low = 0.3
    high = 0.8

    [params.w_o]                 # a ControllerConfig field, catalogue range and scale
    [params.path_halfwidth]
    low = 0.1                    # x S (the sensor range)
    high = 0.6
    log = false

An unknown name, an unknown key, a range outside the hard bounds, ``low >= high`` or a
log scale over a range that reaches 0 is a :class:`~apfnav.errors.ConfigError` naming
the file and the key.
"""

from __future__ import annotations

import json
import math
import os
import tomllib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from apfnav.control.design import FREE_CONSTANTS
from apfnav.errors import ConfigError, unknown_names

__all__ = ["CATALOGUE", "Param", "Space", "default_space", "load_space", "parse_space"]


@dataclass(frozen=True)
class Param:
    """One searched parameter.

    Attributes:
        name: the constant's or the field's name.
        kind: ``"constant"`` (a design constant) or ``"config"`` (a ControllerConfig field).
        low: smallest value searched (in ``unit``).
        high: largest value searched (in ``unit``).
        log: sampled on a log scale (else linear).
        unit: ``""`` (as the parameter is) or ``"S"`` (times the world's sensor range, m).
        bound_low: the smallest ``low`` a space file may give.
        bound_high: the largest ``high`` a space file may give.
        doc: one line: what it does.
    """

    name: str
    kind: str
    low: float
    high: float
    log: bool
    unit: str = ""
    bound_low: float = 0.0
    bound_high: float = 1e6
    doc: str = ""

    def as_dict(self) -> dict[str, Any]:
        """The fields that define the search (name, kind, low, high, log, unit)."""
        d = asdict(self)
        return {k: d[k] for k in ("name", "kind", "low", "high", "log", "unit")}


def _c(name: str, low: float, high: float, log: bool, doc: str, bound_low: float = 0.0,
       bound_high: float = 1e6) -> Param:
    return Param(name, "constant", low, high, log, "", bound_low, bound_high, doc)


def _f(name: str, low: float, high: float, log: bool, doc: str, unit: str = "",
       bound_low: float = 0.0, bound_high: float = 1e9) -> Param:
    return Param(name, "config", low, high, log, unit, bound_low, bound_high, doc)


_PARAMS: tuple[Param, ...] = (
    # design constants (seeded values in FREE_CONSTANTS inside each range)
    _c("balance_fraction", 0.2, 1.2, True, "balance distance of one coordinate / (R + L)"),
    _c("braking_no_stop", 0.1, 1.0, False, "braking_factor of a vehicle that cannot stop",
       bound_high=1.0),
    _c("near_goal_turns", 0.5, 5.0, True, "near_goal_distance in turning radii (cannot stop)"),
    _c("path_fraction", 0.05, 1.0, True, "path_halfwidth of a turner / D_w"),
    _c("escape_repeats", 1.0, 8.0, False, "escapes in a row the escape_duration cap allows"),
    _c("escape_growth_spot", 1.1, 4.0, True, "escape_growth of a vehicle that stops and "
       "turns on the spot", bound_low=1.0, bound_high=1e3),
    _c("window_ranges", 0.5, 4.0, True, "deadlock_window in sensor ranges at cruise speed"),
    _c("speed_clearance_factor", 1.0, 5.0, True, "free way for full speed / D_w (can stop)"),
    _c("min_speed_stop", 0.005, 0.5, True, "smallest speed fraction (can stop)",
       bound_high=1.0),
    # ControllerConfig fields: weights, gains, fractions
    _f("w_o", 0.03, 3.0, True, "obstacle weight, units of reaction_distance^2"),
    _f("braking_factor", 0.0, 1.0, False, "fraction of a braking push kept", bound_high=1.0),
    _f("behind_factor", 0.0, 1.0, False, "weight of a coordinate behind", bound_high=1.0),
    _f("approach_gain", 0.1, 10.0, True, "rise of the weights when closing in"),
    _f("escape_goal_factor", 0.0, 0.5, False, "w_d factor during an escape",
       bound_high=0.999),
    _f("escape_growth", 1.0, 3.0, False, "growth of escape_distance per repeated escape",
       bound_low=1.0, bound_high=1e3),
    _f("escape_bias", 0.1, 5.0, True, "weight of the escape's side vector"),
    _f("virtual_obstacle_gain", 0.0, 5.0, False, "weight of the virtual obstacle at a "
       "deadlock"),
    _f("progress_ratio", 0.02, 0.5, True, "progress fraction below which a window is a "
       "deadlock", bound_high=0.999),
    # ControllerConfig lengths, in sensor ranges
    _f("path_halfwidth", 0.05, 1.0, True, "coordinates this far off the path count half",
       unit="S", bound_high=100.0),
    _f("merge_distance", 0.01, 0.2, True, "detections this close merge", unit="S",
       bound_high=100.0),
    _f("forget_distance", 0.2, 2.0, True, "passed coordinates this far behind are "
       "forgotten", unit="S", bound_high=100.0),
    _f("escape_distance", 0.1, 2.0, True, "an escape ends this far from its start",
       unit="S", bound_high=100.0),
    _f("influence_distance", 0.5, 3.0, True, "coordinates beyond push nothing", unit="S",
       bound_high=100.0),
    _f("near_goal_distance", 0.1, 3.0, True, "eq. 2 unscaled inside it", unit="S",
       bound_high=100.0),
    _f("pin_radius", 0.3, 2.0, True, "coordinates within are pinned on escape", unit="S",
       bound_high=100.0),
)

AUTO_FACTOR = 2.5
"""A design constant with no range listed here (the design method may gain some) is
searched over ``seeded / AUTO_FACTOR .. seeded x AUTO_FACTOR``, log scale."""


def _catalogue() -> dict[str, Param]:
    listed = {p.name: p for p in _PARAMS}
    out: dict[str, Param] = {}
    for name, value in FREE_CONSTANTS.items():  # the design's constants first, its order
        out[name] = listed.pop(name, None) or _c(
            name, value / AUTO_FACTOR, value * AUTO_FACTOR, True,
            f"design constant (seeded {value:g}; range seeded /{AUTO_FACTOR:g} .. "
            f"x{AUTO_FACTOR:g})")
    out.update({n: p for n, p in listed.items() if p.kind == "config"})
    return out


CATALOGUE: Mapping[str, Param] = _catalogue()
"""Every parameter the tuner knows, by name (module docstring): the design method's
constants (in :data:`~apfnav.control.design.FREE_CONSTANTS` order), then the
ControllerConfig fields; the ranges are the defaults a space file may narrow or widen
within ``bound_low`` .. ``bound_high``. A constant the design method no longer has is
left out."""


@dataclass(frozen=True)
class Space:
    """An ordered set of :class:`Param` (the order is the order trials suggest them in,
    which the sampler's random stream depends on)."""

    params: tuple[Param, ...]

    def __post_init__(self) -> None:
        if not self.params:
            raise ConfigError("space: no parameter to search")

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.params]

    def __getitem__(self, name: str) -> Param:
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(name)

    def __iter__(self):
        return iter(self.params)

    def __len__(self) -> int:
        return len(self.params)

    def fingerprint(self) -> str:
        """Canonical JSON of the space (stored in the study: continuing a study with
        another space is an error)."""
        return json.dumps([p.as_dict() for p in self.params], sort_keys=True)

    def constants(self, values: Mapping[str, Any]) -> dict[str, float]:
        """The design constants among ``values`` (name -> value)."""
        return {p.name: float(values[p.name]) for p in self.params
                if p.kind == "constant" and p.name in values}

    def fields(self, values: Mapping[str, Any]) -> dict[str, tuple[float, str]]:
        """The ControllerConfig fields among ``values``: name -> (value, unit)."""
        return {p.name: (float(values[p.name]), p.unit) for p in self.params
                if p.kind == "config" and p.name in values}


def default_space(relevant: Iterable[str] | None = None) -> Space:
    """The design method's free constants (catalogue ranges), in
    :data:`~apfnav.control.design.FREE_CONSTANTS` order; only those in ``relevant`` when
    given (see :func:`apfnav.experiments.tune.mapping.relevant_constants`)."""
    keep = None if relevant is None else set(relevant)
    params = tuple(CATALOGUE[n] for n in FREE_CONSTANTS if keep is None or n in keep)
    if not params:
        raise ConfigError("space: no design constant bears on the suite's vehicles; give "
                          "--space FILE with the ControllerConfig fields to search")
    return Space(params)


_PARAM_KEYS = ("low", "high", "log")
_TOP_KEYS = ("defaults", "params")


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(
            float(value)):
        raise ConfigError(f"{where}: expected a finite number, got {value!r}")
    return float(value)


def parse_space(data: Mapping[str, Any], source: str,
                default: Space | None = None) -> Space:
    """The :class:`Space` of a parsed space file ``data``; ``source`` names it in errors;
    ``default`` is the space ``defaults = true`` adds (default: :func:`default_space`).

    Raises:
        ConfigError: ``source: key: what is wrong`` (the first problem).
    """
    for key in data:
        if key not in _TOP_KEYS:
            raise ConfigError(f"{source}: " + unknown_names([str(key)], list(_TOP_KEYS),
                                                            "top-level key"))
    use_defaults = data.get("defaults", False)
    if not isinstance(use_defaults, bool):
        raise ConfigError(f"{source}: defaults: expected true or false, got {use_defaults!r}")
    table = data.get("params", {})
    if not isinstance(table, Mapping):
        raise ConfigError(f"{source}: params: expected a table of [params.NAME] tables, "
                          f"got {table!r}")
    chosen: dict[str, Param] = {}
    if use_defaults:
        for p in (default or default_space()).params:
            chosen[p.name] = p
    for name, spec in table.items():
        where = f"{source}: params.{name}"
        if name not in CATALOGUE:
            raise ConfigError(f"{source}: " + unknown_names(
                [f"params.{name}"], [f"params.{n}" for n in CATALOGUE], "tunable parameter"))
        if not isinstance(spec, Mapping):
            raise ConfigError(f"{where}: expected a table (low, high, log), got {spec!r}")
        for key in spec:
            if key not in _PARAM_KEYS:
                raise ConfigError(f"{where}: " + unknown_names(
                    [f"{key}"], list(_PARAM_KEYS), "key"))
        base = CATALOGUE[name]
        low = _number(spec["low"], f"{where}.low") if "low" in spec else base.low
        high = _number(spec["high"], f"{where}.high") if "high" in spec else base.high
        log = spec.get("log", base.log)
        if not isinstance(log, bool):
            raise ConfigError(f"{where}.log: expected true or false, got {log!r}")
        unit = " x S" if base.unit == "S" else ""
        if low < base.bound_low:
            raise ConfigError(f"{where}.low: expected >= {base.bound_low:g}{unit}, got {low:g}")
        if high > base.bound_high:
            raise ConfigError(f"{where}.high: expected <= {base.bound_high:g}{unit}, "
                              f"got {high:g}")
        if not low < high:
            raise ConfigError(f"{where}: expected low < high, got low = {low:g}, "
                              f"high = {high:g}")
        if base.kind == "constant" and low <= 0.0:
            raise ConfigError(f"{where}.low: a design constant is > 0, got {low:g}")
        if log and low <= 0.0:
            raise ConfigError(f"{where}: a log scale needs low > 0, got {low:g} (write "
                              "log = false)")
        chosen[name] = replace(base, low=low, high=high, log=log)
    if not chosen:
        raise ConfigError(f"{source}: no parameter to search (add [params.NAME] tables or "
                          "defaults = true)")
    order = {n: i for i, n in enumerate(CATALOGUE)}
    return Space(tuple(sorted(chosen.values(), key=lambda p: order[p.name])))


def load_space(path: str | os.PathLike[str], default: Space | None = None,
               option: str = "--space") -> Space:
    """The :class:`Space` of the TOML file ``path`` (:func:`parse_space`); errors name
    ``option`` and the file."""
    p = Path(path)
    source = f"{option}: {p}"
    if not p.is_file():
        raise ConfigError(f"{source}: no such file")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{source}: not a TOML file ({' '.join(str(exc).split())})"
                          ) from None
    return parse_space(data, source, default)


def describe(space: Space | Sequence[Param]) -> str:
    """A text table of a space: name, kind, range, scale, what it does."""
    params = space.params if isinstance(space, Space) else tuple(space)
    rows = [(p.name, p.kind, f"{p.low:g} .. {p.high:g}{' x S' if p.unit == 'S' else ''}",
             "log" if p.log else "linear", p.doc) for p in params]
    heads = ("parameter", "kind", "range", "scale", "what")
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(heads[:-1])]
    lines = ["  ".join(h.ljust(w) for h, w in zip(heads[:-1], widths, strict=True))
             + "  " + heads[-1]]
    for r in rows:
        lines.append("  ".join(c.ljust(w) for c, w in zip(r[:-1], widths, strict=True))
                     + "  " + r[-1])
    return "\n".join(lines)
