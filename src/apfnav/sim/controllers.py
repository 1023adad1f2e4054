"""The built-in controllers, registered in :mod:`apfnav.control.registry` like a user's.

- ``potential``: :class:`~apfnav.AvoidanceController`, the paper's control logic;
- ``plain``: :class:`~apfnav.PlainPotential`, eq. 1-4 alone (the textbook reference);
- ``sequential``: :class:`~apfnav.baselines.sequential.SequentialOperation` (3D only).

Each factory is ``factory(scenario, **overrides)``: the potential controllers start from
the design for the scenario's vehicle and sensor (:func:`base_table`; or a named preset),
then the scenario's ``[controller]`` table, then ``overrides``; sequential
operation from the scenario's ``[sequential]`` table, then ``overrides`` (radians,
constructor keywords). Importing this module registers them; the modules above the
simulator ask the registry through the names re-exported here (:func:`get`,
:func:`names`, :func:`resolve`), which makes sure they are registered.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Mapping
from typing import Any

from apfnav.baselines.sequential import SequentialConfig, SequentialOperation
from apfnav.control.config import ControllerConfig, merge_tables
from apfnav.control.controller import AvoidanceController, PlainPotential
from apfnav.control.plain import PLAIN_KEYS, PlainConfig
from apfnav.control.presets import check_preset, preset
from apfnav.control.registry import (
    ControllerEntry,
    check_controller,
    entries,
    get,
    names,
    register,
    resolve,
)
from apfnav.errors import ConfigError
from apfnav.sim.build import make_vehicle, vehicle_hints
from apfnav.sim.designed import scenario_design

__all__ = [
    "BUILTIN",
    "ControllerEntry",
    "RegistryView",
    "check_controller",
    "entries",
    "get",
    "base_table",
    "names",
    "potential_config",
    "register",
    "reference_order",
    "resolve",
    "sequential_config",
]


def base_table(scenario: Any, name: str | None = None, vehicle: Any = None) -> dict[str, Any]:
    """The parameters under ``scenario``'s ``[controller]`` table: with no preset ``name``
    the design for its vehicle and sensor (:func:`apfnav.sim.designed.scenario_design`);
    ``"paper"``: the defaults with the vehicle's facts (:func:`vehicle_hints`); another
    preset: its fields (:mod:`apfnav.presets`)."""
    if name is None:
        return dict(scenario_design(scenario).values)
    if check_preset(name) == "paper":
        return vehicle_hints(scenario, vehicle)
    return preset(name)


def potential_config(scenario: Any, overrides: Mapping[str, Any] | None = None,
                     vehicle: Any = None) -> ControllerConfig:
    """The :class:`~apfnav.ControllerConfig` the ``potential`` and ``plain`` controllers
    use on ``scenario``: the base (:func:`base_table`: the design, unless the table or
    ``overrides`` name a ``preset``; ``overrides``' wins), then the ``[controller]``
    table, then ``overrides`` (``vehicle``: the simulated vehicle, built from the scenario
    if None and needed)."""
    table = merge_tables(scenario.controller_overrides(), overrides or {})
    name = table.pop("preset", None)
    values = merge_tables(base_table(scenario, name, vehicle), table)
    return ControllerConfig().with_overrides(**values)


def sequential_config(scenario: Any, overrides: Mapping[str, Any] | None = None
                      ) -> SequentialConfig:
    """The :class:`SequentialConfig` of ``scenario``'s ``[sequential]`` table, then
    ``overrides`` (radians, constructor keywords)."""
    values = dict(scenario.sequential_overrides())
    values.update(overrides or {})
    return SequentialConfig().with_overrides(**values)


def _potential(scenario: Any, *, vehicle: Any = None, **overrides: Any) -> AvoidanceController:
    return AvoidanceController(potential_config(scenario, overrides, vehicle),
                               scenario.goal_position)


def _plain(scenario: Any, *, vehicle: Any = None, **overrides: Any) -> PlainPotential:
    PlainConfig.from_table({k: v for k, v in overrides.items() if k != "preset"})  # eq. 1-4
    return PlainPotential(potential_config(scenario, overrides, vehicle), scenario.goal_position)


def _sequential(scenario: Any, **overrides: Any) -> SequentialOperation:
    if scenario.dimension != 3:
        raise ConfigError("controller: 'sequential' moves up and down and needs a 3D scenario")
    return SequentialOperation(sequential_config(scenario, overrides), scenario.goal_position)


def _json(config: Any) -> dict[str, Any]:
    """A config dataclass as a dict of JSON values (tuples as lists)."""
    def plain(v: Any) -> Any:
        if isinstance(v, tuple | list):
            return [plain(x) for x in v]
        if isinstance(v, dict):
            return {str(k): plain(x) for k, x in v.items()}
        if isinstance(v, bool | int | float | str) or v is None:
            return v
        return float(v) if hasattr(v, "__float__") else str(v)

    return {k: plain(v) for k, v in dataclasses.asdict(config).items()}


_last_vehicle: list[Any] = [None, None]
"""(scenario, its vehicle) of the last :func:`_potential_configuration` (a suite asks for
every controller of one scenario in a row; scenarios are immutable)."""


def _potential_configuration(scenario: Any, params: Mapping[str, Any]) -> dict[str, Any]:
    if _last_vehicle[0] is not scenario:
        _last_vehicle[:] = [scenario, make_vehicle(scenario)]
    return _json(potential_config(scenario, params, _last_vehicle[1]).resolved())


def _plain_configuration(scenario: Any, params: Mapping[str, Any]) -> dict[str, Any]:
    full = _potential_configuration(scenario, params)
    return {k: full[k] for k in PLAIN_KEYS}


def _sequential_configuration(scenario: Any, params: Mapping[str, Any]) -> dict[str, Any]:
    return _json(sequential_config(scenario, params))


BUILTIN: tuple[ControllerEntry, ...] = (
    ControllerEntry(
        "potential", _potential, label="potential method", color="#1f4fbf",  # blue (paper)
        description="the paper's control logic: memory, adapted weights, deadlock escape",
        escapes=True, config_class=ControllerConfig, compiled=True, takes_vehicle=True,
        configuration=_potential_configuration),
    ControllerEntry(
        "plain", _plain, label="plain potential (eq. 1-4 only)",
        color="#e08000",  # orange: the textbook reference
        description="eq. 1-4 alone on the current detections, fixed weights (textbook "
                    "reference)",
        reference=1, config_class=PlainConfig, compiled=True, takes_vehicle=True,
        configuration=_plain_configuration),
    ControllerEntry(
        "sequential", _sequential, label="sequential operation", color="#d62728",  # red
        description="sequential operation: turn, up, straight, down (3D only)",
        reference=2, dimensions=(3,), config_class=SequentialConfig,
        configuration=_sequential_configuration),
)
"""The built-in entries, registered on import."""

for _entry in BUILTIN:
    register(_entry)


def reference_order() -> tuple[str, ...]:
    """Names of the registered controllers a report may compare against, best first
    (highest ``reference`` rank first; ties in registration order)."""
    refs = [e for e in entries() if e.reference > 0]
    return tuple(e.name for e in sorted(refs, key=lambda e: -e.reference))


class RegistryView(Mapping[str, Any]):
    """A read-only mapping name -> one field of every registered entry, always current
    (e.g. ``RegistryView("color")``: the colour of each registered controller)."""

    def __init__(self, field: str) -> None:
        self._field = field

    def __getitem__(self, name: str) -> Any:
        try:
            return getattr(get(name), self._field)
        except ConfigError:
            raise KeyError(name) from None

    def __iter__(self) -> Iterator[str]:
        return iter(names())

    def __len__(self) -> int:
        return len(names())

    def __repr__(self) -> str:
        return f"RegistryView({self._field!r}: {dict(self)!r})"
