"""The controller protocol and the one registry of controllers (numpy and stdlib only).

A controller is any object with ``reset()`` and ``step(position, detections, t,
state=None)`` returning an object with a unit ``direction`` (optional ``speed``, a
fraction of the vehicle's nominal speed, and ``mode``); :class:`apfnav.Command` is one.
A :class:`ControllerEntry` says how to build one for a scenario and what the rest of
apfnav needs to know about it (label, colour, whether a report compares against it, ...).
The built-ins (``potential``, ``plain``, ``sequential``) register themselves when
:mod:`apfnav.sim.controllers` is imported, exactly as a user's would::

    from apfnav.control.registry import ControllerEntry, register
    register(ControllerEntry("bug", my_factory, label="bug algorithm", color="#2a9d8f"))

Anything that takes a controller (``apfnav.simulate``, a suite's ``[[controllers]]``,
``apfnav run --controller``) takes a *spec*, resolved by :func:`resolve`: a registered
name, a :class:`ControllerEntry`, or ``"package.module:factory"``, imported on demand
(the factory is called as ``factory(scenario, **params)``). The name of an entry resolved
from such a string is the string itself, so a worker process resolves it the same way.

:func:`check_controller` is the conformance check run over every registered controller
(finite unit directions, ``reset()`` starts again, same inputs give the same outputs).
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from apfnav.errors import ApfnavError, ConfigError, unknown_names

__all__ = [
    "Controller",
    "ControllerCheckError",
    "ControllerEntry",
    "check_controller",
    "entries",
    "get",
    "names",
    "register",
    "resolve",
    "unregister",
]

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$")
_SPEC = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_][\w.]*$")


class ControllerCheckError(ApfnavError, AssertionError):
    """A controller does not keep the controller contract (the message says how)."""


@runtime_checkable
class Controller(Protocol):
    """What the simulator, the batch runner and a vehicle's software call.

    ``step`` returns an object with ``direction``: a finite unit (D,) vector in the world
    frame; optionally ``speed`` (a fraction of the nominal speed in (0, 1], default 1),
    ``mode`` (a short string, default ``"track"``), ``w_d``, ``memory_size`` and
    ``escapes`` (recorded when present). ``state`` is the full vehicle state when the
    simulator has one (position, velocity, yaw, ...), ``None`` otherwise.
    """

    def reset(self) -> None:
        """Forget everything learnt since construction (start a new run)."""

    def step(self, position: Any, detections: Any, t: float, state: Any = None) -> Any:
        """One control step: the command for ``position`` given this step's
        ``detections`` (N x D, world frame) at time ``t`` (s)."""


@dataclass(frozen=True)
class ControllerEntry:
    """A controller as the rest of apfnav knows it.

    Attributes:
        name: the registered name (letters, digits, ``_ - .``), or the
            ``"package.module:factory"`` string an entry was resolved from.
        factory: called as ``factory(scenario, **params)``; returns a :class:`Controller`
            for that scenario (destination, dimension and parameters set). It may raise
            :class:`~apfnav.errors.ConfigError` for parameters or a scenario it cannot take.
        label: legend label in figures (default: the name).
        color: line colour in figures (any matplotlib colour; None: a fallback palette).
        description: one line, for listings (``apfnav run --help``, docs).
        reference: 0 if a report never compares against it by default; otherwise a rank:
            a report's reference is the present controller of highest rank (sequential 2,
            plain 1).
        escapes: it counts deadlock escapes (``Command.escapes``): the metrics report
            them and path figures highlight the escape segments.
        dimensions: the world dimensions it runs in (2, 3 or both).
        config_class: the configuration class that validates its parameter overrides
            (a frozen dataclass with ``with_overrides``, and optionally ``from_table`` and
            ``file_keys`` for scenario and suite tables); None: the parameters go to the
            factory unchecked.
        compiled: it runs compiled kernels when :func:`apfnav.control.jit.enabled` (its
            results then depend on the backend to the last digits).
        takes_vehicle: the factory also accepts ``vehicle=`` (the simulated vehicle, for
            facts such as its reaction distance); user factories usually do not.
        configuration: ``configuration(scenario, params) -> dict`` of every parameter the
            controller built for ``scenario`` uses, after defaults and hints (JSON
            values); None: the entry's name and ``params`` are its configuration. The
            results store keys runs by it.
    """

    name: str
    factory: Callable[..., Any]
    label: str = ""
    color: str | None = None
    description: str = ""
    reference: int = 0
    escapes: bool = False
    dimensions: tuple[int, ...] = (2, 3)
    config_class: type | None = None
    compiled: bool = False
    takes_vehicle: bool = False
    configuration: Callable[[Any, Mapping[str, Any]], Mapping[str, Any]] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not (_NAME.match(self.name)
                                                  or _SPEC.match(self.name)):
            raise ConfigError(f"name: expected letters, digits, '_', '-' or '.' (or a "
                              f"'package.module:factory' string), got {self.name!r}")
        if not callable(self.factory):
            raise ConfigError(f"{self.name}: factory: expected a callable, "
                              f"got {type(self.factory).__name__}")
        dims = tuple(self.dimensions)
        if not dims or any(d not in (2, 3) for d in dims):
            raise ConfigError(f"{self.name}: dimensions: expected 2, 3 or both, got {dims!r}")
        object.__setattr__(self, "dimensions", tuple(sorted(set(dims))))
        if isinstance(self.reference, bool) or not isinstance(self.reference, int) \
                or self.reference < 0:
            raise ConfigError(f"{self.name}: reference: expected an integer >= 0, "
                              f"got {self.reference!r}")
        if not self.label:
            object.__setattr__(self, "label", self.name)

    def supports(self, dimension: int) -> bool:
        """Whether it runs in worlds of ``dimension``."""
        return int(dimension) in self.dimensions

    def build(self, scenario: Any, params: Mapping[str, Any] | None = None,
              vehicle: Any = None) -> Any:
        """``factory(scenario, **params)`` (plus ``vehicle=`` when it takes one).

        Raises:
            ConfigError: the scenario's dimension is not one it supports.
        """
        dim = getattr(scenario, "dimension", None)
        if dim is not None and not self.supports(dim):
            need = " or ".join(f"{d}D" for d in self.dimensions)
            raise ConfigError(f"controller: {self.name!r} needs a {need} scenario, "
                              f"got a {dim}D one")
        kwargs = dict(params or {})
        if self.takes_vehicle and vehicle is not None:
            kwargs["vehicle"] = vehicle
        return self.factory(scenario, **kwargs)

    def resolved_config(self, scenario: Any, params: Mapping[str, Any] | None = None
                        ) -> dict[str, Any]:
        """Every parameter a controller built for ``scenario`` with ``params`` uses
        (see ``configuration``), as a dict of JSON values."""
        params = dict(params or {})
        if self.configuration is None:
            return {"entry": self.name, "params": params}
        return dict(self.configuration(scenario, params))

    def param_problems(self, params: Mapping[str, Any]) -> list[str]:
        """Why ``factory(scenario, **params)`` cannot be called: names its signature
        does not take (empty when it takes them, or when it cannot be inspected)."""
        try:
            sig = inspect.signature(self.factory)
        except (TypeError, ValueError):  # a builtin or C callable: cannot tell
            return []
        try:
            sig.bind(None, **dict(params))
        except TypeError as exc:
            return [f"{self.name}: {exc}"]
        return []


_REGISTRY: dict[str, ControllerEntry] = {}


def register(entry: ControllerEntry, *, replace: bool = False) -> ControllerEntry:
    """Add ``entry`` under ``entry.name`` (the same entry again is a no-op).

    Raises:
        ConfigError: another entry has that name (pass ``replace=True`` to replace it),
            or the name is a ``"module:factory"`` string (those are resolved, not
            registered).
    """
    if not isinstance(entry, ControllerEntry):
        raise ConfigError(f"register: expected a ControllerEntry, got {type(entry).__name__}")
    if ":" in entry.name:
        raise ConfigError(f"register: {entry.name!r}: a registered name cannot contain ':'")
    old = _REGISTRY.get(entry.name)
    if old is not None and old != entry and not replace:
        raise ConfigError(f"register: a controller named {entry.name!r} is already "
                          "registered (pass replace=True to replace it)")
    _REGISTRY[entry.name] = entry
    return entry


def unregister(name: str) -> None:
    """Remove the entry ``name`` (nothing if there is none)."""
    _REGISTRY.pop(name, None)


def names() -> tuple[str, ...]:
    """The registered names, in registration order."""
    return tuple(_REGISTRY)


def entries() -> tuple[ControllerEntry, ...]:
    """The registered entries, in registration order."""
    return tuple(_REGISTRY.values())


def get(name: str) -> ControllerEntry:
    """The entry registered as ``name``.

    Raises:
        ConfigError: no such name (the message lists the registered ones).
    """
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        pass
    if not _REGISTRY:
        raise ConfigError(f"controller: {name!r}: no controller is registered (the built-ins "
                          "register when apfnav.sim.controllers is imported)")
    raise ConfigError("controller: " + unknown_names([name], _REGISTRY, "controller")
                      + " (or 'package.module:factory')")


def resolve(spec: str | ControllerEntry) -> ControllerEntry:
    """The entry of ``spec``: a registered name, an entry (returned as is), or
    ``"package.module:factory"`` (imported; ``factory`` may be a dotted attribute path,
    a callable or a :class:`ControllerEntry`). The entry of a string spec is named by the
    string; a callable's optional ``label``, ``color``, ``dimensions``, ``escapes`` and
    ``configuration`` attributes fill the entry's fields, its docstring's first line the
    description.

    Raises:
        ConfigError: an unknown name, or a module that does not import, an attribute
            that does not exist or is not callable (naming the spec).
    """
    if isinstance(spec, ControllerEntry):
        return spec
    if not isinstance(spec, str):
        raise ConfigError(f"controller: expected a name, a ControllerEntry or "
                          f"'package.module:factory', got {type(spec).__name__}")
    if ":" not in spec:
        return get(spec)
    return _import_entry(spec)


def _import_entry(spec: str) -> ControllerEntry:
    module_name, _, attr = spec.partition(":")
    if not _SPEC.match(spec):
        raise ConfigError(f"controller: {spec!r}: expected 'package.module:factory'")
    try:
        obj: Any = importlib.import_module(module_name)
    except ImportError as exc:
        raise ConfigError(f"controller: {spec!r}: cannot import module {module_name!r} "
                          f"({exc}); is it on the Python path?") from None
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ConfigError(f"controller: {spec!r}: module {module_name!r} has no "
                              f"attribute {attr!r}") from None
    if isinstance(obj, ControllerEntry):
        return dataclasses.replace(obj, name=spec, label=obj.label)
    if not callable(obj):
        raise ConfigError(f"controller: {spec!r}: {attr!r} is not callable "
                          f"(got {type(obj).__name__}); expected a factory "
                          "factory(scenario, **params) returning a controller")
    doc = (inspect.getdoc(obj) or "").strip()
    label = getattr(obj, "label", None)
    fields: dict[str, Any] = {
        "label": label if isinstance(label, str) and label else attr.rsplit(".", 1)[-1],
        "description": doc.splitlines()[0] if doc else "",
    }
    for key, ok in _ATTRIBUTES.items():
        value = getattr(obj, key, None)
        if value is not None and ok(value):
            fields[key] = value
    return ControllerEntry(spec, obj, **fields)


#: the optional attributes of an imported factory that fill its entry, with their check
_ATTRIBUTES: dict[str, Callable[[Any], bool]] = {
    "color": lambda v: isinstance(v, str),
    "dimensions": lambda v: isinstance(v, tuple | list),
    "escapes": lambda v: isinstance(v, bool),
    "configuration": lambda v: callable(v) and not inspect.isclass(v),
}


# --------------------------------------------------------------------------------------
# conformance
# --------------------------------------------------------------------------------------


def _fail(who: str, message: str) -> ControllerCheckError:
    return ControllerCheckError(f"{who}: {message}")


def _episode(ctrl: Any, who: str, start: np.ndarray, goal: np.ndarray,
             obstacle: np.ndarray, steps: int, sensor_range: float, dt: float
             ) -> list[tuple[np.ndarray, float]]:
    """Drive ``ctrl`` along its own commands past ``obstacle`` points; (direction, speed)
    of each step, every output checked."""
    dim = start.shape[0]
    x = start.copy()
    # 0.8 of the way at full speed: past the obstacle, short of the goal (a controller
    # never runs on the goal itself: the simulator stops at the goal radius)
    travel = 0.8 * float(np.linalg.norm(goal - start)) / max(steps, 1)
    out = []
    for k in range(steps):
        near = obstacle[np.linalg.norm(obstacle - x, axis=1) <= sensor_range]
        det = None if k % 7 == 3 else near  # None (no sensor data) is allowed too
        try:
            cmd = ctrl.step(x.copy(), det, k * dt, None)
        except ApfnavError as exc:
            raise _fail(who, f"step {k} raised {type(exc).__name__}: {exc}") from exc
        d = getattr(cmd, "direction", None)
        if d is None:
            raise _fail(who, f"step {k}: the command has no 'direction'")
        d = np.asarray(d, dtype=float)
        if d.shape != (dim,):
            raise _fail(who, f"step {k}: direction of shape {d.shape}, expected ({dim},)")
        if not np.all(np.isfinite(d)):
            raise _fail(who, f"step {k}: direction {d.tolist()} is not finite")
        if abs(float(d @ d) - 1.0) > 1e-9:
            raise _fail(who, f"step {k}: direction {d.tolist()} has norm "
                             f"{float(np.linalg.norm(d))!r}, expected 1")
        speed = getattr(cmd, "speed", None)
        speed = 1.0 if speed is None else speed
        if not (isinstance(speed, int | float | np.floating) and 0.0 < speed <= 1.0):
            raise _fail(who, f"step {k}: speed {speed!r}, expected a fraction in (0, 1]")
        mode = getattr(cmd, "mode", "track")
        if not isinstance(mode, str):
            raise _fail(who, f"step {k}: mode {mode!r}, expected a string")
        out.append((d.copy(), float(speed)))
        x = x + travel * float(speed) * d
    return out


def _same(a: list, b: list) -> bool:
    return len(a) == len(b) and all(
        np.array_equal(da, db) and sa == sb for (da, sa), (db, sb) in zip(a, b, strict=True))


def check_controller(controller_or_entry: Any, scenario: Any = None, *,
                     params: Mapping[str, Any] | None = None, start: Any = None,
                     destination: Any = None, dimension: int | None = None,
                     steps: int = 80, sensor_range: float = 10.0, dt: float = 0.1) -> None:
    """Check that a controller keeps the contract; raise :class:`ControllerCheckError`
    saying how it does not.

    Drives the controller along its own commands from ``start`` towards ``destination``
    past a ring of obstacle points on the straight line between them (detections: the
    points within ``sensor_range``; every seventh step ``None``), ``steps`` steps of
    ``dt`` s, and checks that:

    - it has ``reset()`` and ``step()`` (:class:`Controller`);
    - every ``direction`` is a finite unit vector of the world's dimension, ``speed``
      (if given) a fraction in (0, 1] and ``mode`` (if given) a string;
    - after ``reset()`` the same inputs give the same commands, bit for bit;
    - for an entry (or a spec), a second controller built the same way gives them too.

    Args:
        controller_or_entry: a controller object, a :class:`ControllerEntry` or a spec
            for :func:`resolve`.
        scenario: for an entry: the scenario to build it for (its ``start_position``,
            ``goal_position`` and ``dimension`` are used when present).
        params: for an entry: the factory's keyword parameters.
        start, destination: (D,) positions, m (default: the scenario's, or the origin
            and the controller's ``destination`` attribute).
        dimension: the world's dimension (default: from the scenario, the start, the
            destination or the controller's ``dimension``).
    """
    entry = None
    if isinstance(controller_or_entry, ControllerEntry | str):
        try:
            entry = resolve(controller_or_entry)
        except ConfigError as exc:
            raise ControllerCheckError(str(exc)) from exc
        if scenario is None:
            raise ControllerCheckError(f"{entry.name}: an entry is checked on a scenario "
                                       "(pass scenario=...)")
        who = f"controller {entry.name!r}"
        try:
            ctrl = entry.build(scenario, params)
        except ApfnavError as exc:
            raise _fail(who, f"the factory raised {type(exc).__name__}: {exc}") from exc
    else:
        ctrl = controller_or_entry
        who = f"controller {type(ctrl).__name__}"
    if not isinstance(ctrl, Controller):
        raise _fail(who, f"{type(ctrl).__name__} has no reset() and step(position, "
                         "detections, t, state=None)")
    if destination is None:
        destination = getattr(scenario, "goal_position", None)
        if destination is None:
            destination = getattr(ctrl, "destination", None)
    if start is None:
        start = getattr(scenario, "start_position", None)
    dim = dimension or getattr(scenario, "dimension", None)
    for v in (start, destination):
        if dim is None and v is not None:
            dim = int(np.asarray(v).shape[0])
    dim = dim or getattr(ctrl, "dimension", None)
    if dim not in (2, 3):
        raise _fail(who, "cannot tell the world's dimension (pass dimension=2 or 3)")
    start = np.zeros(dim) if start is None else np.asarray(start, dtype=float).reshape(dim)
    if destination is None:
        raise _fail(who, "cannot tell the destination (pass destination=...)")
    goal = np.asarray(destination, dtype=float).reshape(dim)
    length = float(np.linalg.norm(goal - start))
    if not length > 0.0 or not math.isfinite(length):
        raise _fail(who, "the start and the destination must differ")
    # a ring (a sphere's equator in 3D) of points around the midpoint, radius 1/10 of
    # the distance, so the straight line runs into it
    mid = 0.5 * (start + goal)
    u = (goal - start) / length
    side = np.zeros(dim)
    side[int(np.argmin(np.abs(u)))] = 1.0
    side -= (side @ u) * u
    side /= np.linalg.norm(side)
    angles = np.linspace(0.0, 2.0 * math.pi, 24, endpoint=False)
    obstacle = mid + 0.1 * length * (np.cos(angles)[:, None] * u + np.sin(angles)[:, None]
                                     * side)
    sensor_range = max(float(sensor_range), 0.3 * length)
    try:
        ctrl.reset()
    except ApfnavError as exc:
        raise _fail(who, f"reset() raised {type(exc).__name__}: {exc}") from exc
    first = _episode(ctrl, who, start, goal, obstacle, steps, sensor_range, dt)
    ctrl.reset()
    again = _episode(ctrl, who, start, goal, obstacle, steps, sensor_range, dt)
    if not _same(first, again):
        raise _fail(who, "after reset() the same inputs gave other commands (reset() must "
                         "forget everything, and step() must not depend on hidden state "
                         "such as a clock or an unseeded random generator)")
    if entry is not None:
        other = entry.build(scenario, params)
        if not _same(first, _episode(other, who, start, goal, obstacle, steps,
                                     sensor_range, dt)):
            raise _fail(who, "two controllers built alike gave other commands for the "
                             "same inputs")
