"""Suite files: what a batch runs (see ``docs/batch.md``).

A suite is TOML: a ``name``, the ``seeds`` every scenario is run with, a list of
``[[scenarios]]`` (built-in names, scenario files, or generator blocks) and a list of
``[[controllers]]`` (a registered controller ``name`` and a table of config
``overrides``, or a user's ``entry = "package.module:factory"`` and a table of its
``params``, called as ``factory(scenario, **params)``). It is validated
with pydantic on load (unknown keys rejected); every problem is reported as one line
``file: field: what was expected`` in a :class:`~apfnav.errors.SuiteError` whose
``problems`` attribute lists the ``(field, message)`` pairs. All the problems of a file
come in one error, not one stage at a time: the suite's own keys are checked even when
an entry is malformed, and loading also checks what pydantic cannot see (built-in
scenario names, scenario files, a user's ``entry`` that does not import or does not take
its ``params``, a controller with no scenario of a dimension it supports).

:meth:`Suite.runs` expands a suite to its deterministic list of :class:`RunSpec`
(scenario, controller, overrides, seed): scenarios in file order (a generator block's
scenarios in index order), then controllers in file order, then seeds. A controller that
cannot run a scenario (``sequential`` on a 2D scenario) is skipped for it. Each run is
keyed by its resolved configuration, the backend and apfnav's version
(:mod:`apfnav.experiments.suites.identity`).
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import re
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from apfnav.control.config import ControllerConfig
from apfnav.control.plain import PlainConfig
from apfnav.control.presets import check_preset
from apfnav.errors import ConfigError, ScenarioError, SuiteError
from apfnav.experiments.suites.identity import backend, run_identity
from apfnav.scenarios import bounds as lim
from apfnav.scenarios import builtin_scenarios, load_scenario
from apfnav.scenarios.common import (
    PROBLEMS,
    BaseModel,
    ConfigDict,
    Field,
    Problem,
    ValidationError,
    builtin_dir,
    builtin_index,
    field_validator,
    got,
    join_path,
    model_validator,
    problems_error,
    raise_problems,
    table_kwargs,
    unknown_key_text,
)
from apfnav.scenarios.common import override_problems as table_problems
from apfnav.scenarios.generators import GENERATORS
from apfnav.sim.controllers import entries, resolve

__all__ = [
    "GENERATOR_SEED_STRIDE",
    "ControllerEntry",
    "RunSpec",
    "ScenarioEntry",
    "Suite",
    "SuiteSpec",
    "builtin_suites",
    "config_hash",
    "load_suite",
    "parse_suite",
]

GENERATOR_SEED_STRIDE = 1_000_000
"""Scenario ``i`` of a generator block with ``seed = s`` is generated with seed
``s * GENERATOR_SEED_STRIDE + i`` (so blocks with different seeds never overlap)."""

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$")
_SOURCE_KEYS = ("builtin", "file", "generator")


# --------------------------------------------------------------------------------------
# controllers and their overrides
# --------------------------------------------------------------------------------------


def _controllers() -> dict[str, str]:

    return {e.name: e.description for e in entries()}


def _entry(controller: str) -> Any:
    """The registry entry of ``controller`` (a name or ``"package.module:factory"``)."""

    return resolve(controller)


def _config_class(controller: str) -> type | None:
    return _entry(controller).config_class


def override_problems(controller: str, overrides: dict[str, Any]) -> list[Problem]:
    """``(key, message)`` for each unknown key or bad value of a controller's overrides
    (keys as in scenario files: angles of ``sequential`` as ``<name>_deg``)."""
    cls = _config_class(controller)
    if cls is None:  # a user's factory: its signature must take the parameters
        return [("", msg.split(": ", 1)[-1]) for msg in _entry(controller).param_problems(
            overrides)]
    if "preset" in overrides and cls in (ControllerConfig, PlainConfig):
        try:
            check_preset(overrides["preset"])
        except ConfigError as exc:
            return [("preset", str(exc))]
        overrides = {k: v for k, v in overrides.items() if k != "preset"}
    return table_problems(cls, overrides)


def override_kwargs(controller: str, overrides: dict[str, Any]) -> dict[str, Any]:
    """The overrides as constructor keywords for :func:`apfnav.simulate` (degrees in
    ``<name>_deg`` keys converted to radians)."""
    if not overrides:
        return {}
    cls = _config_class(controller)
    if cls is None:
        return dict(overrides)
    return table_kwargs(cls, overrides)


def _canonical(value: Any) -> Any:
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int | float):
        return float(value)
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_canonical(v) for v in value]
    return str(value)


def config_hash(controller: str, overrides: dict[str, Any] | None = None) -> str:
    """sha256 (hex) of the canonical JSON of the controller name and its overrides (as
    written in the suite file; keys sorted, numbers as floats): ``w_o = 1`` and
    ``w_o = 1.0`` hash alike. It tells a suite's entries apart (a duplicate is an error);
    the results store keys a run by :attr:`RunSpec.config_hash` instead, which also
    covers the resolved configuration, the backend and the version
    (:mod:`apfnav.experiments.suites.identity`)."""
    payload = json.dumps(
        {"controller": controller, "overrides": _canonical(overrides or {})},
        sort_keys=True,
        separators=(",", ":"),
        allow_nan=False,
    )
    return hashlib.sha256(f"apfnav-config-v1\n{payload}".encode()).hexdigest()


# --------------------------------------------------------------------------------------
# pydantic models
# --------------------------------------------------------------------------------------


def _seeds_problems(value: Any, path: str) -> list[Problem]:
    if isinstance(value, bool):
        return [(path, f"expected an integer count or an array of integers, {got(value)}")]
    if isinstance(value, int):
        if value < 1:
            return [(path, f"a count of seeds must be >= 1, got {value}")]
        if value > lim.MAX_SEEDS:
            return [(path, f"a count of seeds must be <= {lim.MAX_SEEDS}, got {value}")]
        return []
    if not isinstance(value, list | tuple):
        return [(path, f"expected an integer count or an array of integers, {got(value)}")]
    if not value:
        return [(path, "needs at least one seed")]
    if len(value) > lim.MAX_SEEDS:
        return [(path, f"at most {lim.MAX_SEEDS} seeds are allowed, got {len(value)}")]
    out: list[Problem] = []
    for i, s in enumerate(value):
        if isinstance(s, bool) or not isinstance(s, int):
            out.append((f"{path}[{i}]", f"expected an integer >= 0, {got(s)}"))
        elif s < 0:
            out.append((f"{path}[{i}]", f"expected an integer >= 0, got {s}"))
        elif s > lim.MAX_SEED:
            out.append((f"{path}[{i}]", f"expected an integer <= {lim.MAX_SEED}, got {s}"))
    if not out and len(set(value)) != len(value):
        out.append((path, f"seeds must be distinct, got {list(value)}"))
    return out


def _seed_list(value: Any) -> tuple[int, ...]:
    return tuple(range(value)) if isinstance(value, int) else tuple(value)


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class ScenarioEntry(BaseModel):
    """One ``[[scenarios]]`` table: exactly one of ``builtin``, ``file`` (relative to the
    suite file) or ``generator`` (with ``count``, ``seed`` and the generator's parameters
    as further keys); optional ``seeds`` overrides the suite's."""

    model_config = ConfigDict(extra="allow", frozen=True, strict=True)

    builtin: str | None = Field(None, description="a built-in scenario name")
    file: str | None = Field(None, description="a scenario file, relative to the suite file")
    generator: str | None = Field(None, description="a generator name (see `GENERATORS`)")
    count: int | None = Field(None, ge=1, le=GENERATOR_SEED_STRIDE, description="scenarios")
    seed: int | None = Field(None, ge=0, le=lim.MAX_SEED, description="generator seed of the block")
    seeds: Any = Field(None, description="seeds of the runs (count or list)")

    @model_validator(mode="after")
    def _check(self) -> ScenarioEntry:
        problems: list[Problem] = []
        given = [k for k in _SOURCE_KEYS if getattr(self, k) is not None]
        extra = dict(self.model_extra or {})
        if len(given) != 1:
            what = "none" if not given else " and ".join(given)
            problems.append(("", f"expected exactly one of builtin, file or generator, got {what}"))
        if self.seeds is not None:
            problems += _seeds_problems(self.seeds, "seeds")
        if self.generator is None:
            for key in ("count", "seed"):
                if getattr(self, key) is not None:
                    problems.append((key, f"{key!r} is only for generator blocks"))
            valid = [*_SOURCE_KEYS, "seeds"]
            for key in extra:
                problems.append((key, unknown_key_text(key, valid, "key", " in [[scenarios]]")))
        elif self.generator not in GENERATORS:
            problems.append(
                ("generator", unknown_key_text(self.generator, list(GENERATORS), "generator")))
        else:
            problems += GENERATORS[self.generator].problems(extra)
        raise_problems(problems)
        return self

    @property
    def params(self) -> dict[str, Any]:
        """The generator parameters (the table's other keys)."""
        return dict(self.model_extra or {})


def _entry_label(spec: str) -> str:
    """The default label of a user's ``entry``: the factory's name."""
    return spec.rsplit(":", 1)[-1].rsplit(".", 1)[-1]


class ControllerEntry(_Model):
    """One ``[[controllers]]`` table: a registered ``name`` with config ``overrides``, or
    a user's ``entry = "package.module:factory"`` with its ``params`` (the factory is
    called as ``factory(scenario, **params)`` with each loaded scenario)."""

    name: str | None = Field(None, description="a registered controller: potential, plain, "
                                               "sequential, ...")
    entry: str | None = Field(None, description="a user's factory: 'package.module:factory'")
    label: str | None = Field(None, description="name in reports (default: the name, or the "
                                                "entry's factory name)")
    overrides: dict[str, Any] = Field(default_factory=dict, description="config overrides")
    params: dict[str, Any] = Field(default_factory=dict,
                                   description="keyword parameters of the entry's factory")

    @model_validator(mode="after")
    def _check(self) -> ControllerEntry:
        problems: list[Problem] = []
        if self.name is None and self.entry is None:
            problems.append(("name", "required key is missing (or give a user's controller "
                                     "as entry = 'package.module:factory')"))
        elif self.name is not None and self.entry is not None:
            problems.append(("", "expected exactly one of name (a registered controller) or "
                                 "entry ('package.module:factory'), got both"))
        elif self.name is not None:
            known = _controllers()
            if ":" in self.name:
                problems.append(("name", f"{self.name!r} is a factory, not a registered name: "
                                         f"write entry = {self.name!r}"))
            elif self.name not in known:
                problems.append(("name", unknown_key_text(self.name, list(known), "controller")))
            elif wild := lim.magnitude_problems(self.overrides):
                problems += [(f"overrides.{key}", msg) for key, msg in wild]
            else:
                for key, msg in override_problems(self.name, self.overrides):
                    problems.append((f"overrides.{key}" if key else "overrides", msg))
            if self.params:
                problems.append(("params", "'params' are the parameters of an entry's "
                                           "factory; a registered controller takes overrides"))
        else:
            try:
                _entry(self.entry)
            except ConfigError as exc:
                problems.append(("entry", str(exc).removeprefix("controller: ")))
            else:
                wild = lim.magnitude_problems(self.params)
                problems += [(f"params.{key}", msg) for key, msg in wild]
                for key, msg in [] if wild else override_problems(self.entry, self.params):
                    problems.append((f"params.{key}" if key else "params", msg))
            if self.overrides:
                problems.append(("overrides", "'overrides' are for a registered controller; "
                                              "give an entry's factory its params"))
        if self.label is not None and not _NAME.match(self.label):
            problems.append(
                ("label", f"expected letters, digits, '_', '-' or '.', got {self.label!r}")
            )
        raise_problems(problems)
        return self

    @property
    def controller(self) -> str:
        """What runs: the registered name, or the ``entry`` string."""
        return self.name if self.name is not None else str(self.entry)

    @property
    def table(self) -> dict[str, Any]:
        """The ``overrides`` (a registered controller) or the ``params`` (an entry)."""
        return self.overrides if self.name is not None else self.params

    @property
    def display(self) -> str:
        """The label (default: the controller name, or the entry's factory name)."""
        return self.label or self.name or _entry_label(str(self.entry))


class SuiteSpec(_Model):
    """A suite file, validated."""

    name: str = Field(description="suite name")
    description: str = Field("", description="one line")
    seeds: Any = Field(default=(0,), description="seeds of the runs (count or list)")
    scenarios: list[ScenarioEntry] = Field(min_length=1, description="[[scenarios]] tables")
    controllers: list[ControllerEntry] = Field(min_length=1, description="[[controllers]] tables")
    tune: dict[str, Any] | None = Field(
        None, description="[tune] table of `apfnav tune` (train, holdout: world index "
                          "ranges); read by apfnav tune, ignored by a batch")

    # field validators, not the model validator: they run even when another key (an
    # entry, say) is malformed, so every problem of the file is reported at once
    @field_validator("name")
    @classmethod
    def _name(cls, v: str) -> str:
        if not _NAME.match(v):
            raise_problems([("", f"expected letters, digits, '_', '-' or '.', got {v!r}")])
        return v

    @field_validator("description")
    @classmethod
    def _description(cls, v: str) -> str:
        if "\n" in v:
            raise_problems([("", "must be a single line")])
        return v

    @field_validator("seeds")
    @classmethod
    def _seeds(cls, v: Any) -> Any:
        raise_problems(_seeds_problems(v, ""))
        return v

    @model_validator(mode="after")
    def _check(self) -> SuiteSpec:
        raise_problems(_duplicate_problems(
            [(i, c.controller, c.label, c.table) for i, c in enumerate(self.controllers)]))
        return self


def _duplicate_problems(controllers: Sequence[tuple[int, str, Any, Any]]) -> list[Problem]:
    """Controllers sharing a label, or the same controller and overrides, given as
    ``(index, name, label, overrides)``."""
    problems: list[Problem] = []
    labels: dict[str, int] = {}
    configs: dict[str, int] = {}
    for i, name, label, overrides in controllers:
        display = label or (_entry_label(name) if ":" in name else name)
        if display in labels:
            problems.append(
                (
                    f"controllers[{i}].label",
                    f"label {display!r} is already used by controllers[{labels[display]}]"
                    "; give each configuration its own label",
                )
            )
        labels.setdefault(display, i)
        try:
            h = config_hash(name, overrides)
        except (TypeError, ValueError):  # not a table of plain values: reported elsewhere
            continue
        if h in configs:
            problems.append(
                (f"controllers[{i}]", f"same controller and overrides as controllers[{configs[h]}]")
            )
        configs.setdefault(h, i)
    return problems


# --------------------------------------------------------------------------------------
# pydantic errors -> problems
# --------------------------------------------------------------------------------------

_EXPECTED = {
    "string_type": "a string",
    "int_type": "an integer",
    "int_from_float": "an integer",
    "int_parsing": "an integer",
    "float_type": "a number",
    "bool_type": "true or false",
    "dict_type": "a table",
    "list_type": "an array",
    "model_type": "a table",
    "model_attributes_type": "a table",
}

_FIELD_HELP = {
    "scenarios": " (write a [[scenarios]] header for each entry)",
    "controllers": " (write a [[controllers]] header for each entry)",
}


def _path(loc: Sequence[str | int]) -> str:
    out = ""
    for part in loc:
        out = join_path(out, part)
    return out


_MODELS = {"": SuiteSpec, "scenarios": ScenarioEntry, "controllers": ControllerEntry}


def _problems(exc: ValidationError) -> list[Problem]:
    out: list[Problem] = []
    for err in exc.errors(include_url=False):
        loc = tuple(err["loc"])
        path = _path(loc)
        kind = err["type"]
        value = err.get("input")
        if kind == PROBLEMS:
            for sub, msg in err["ctx"]["problems"]:
                out.append((join_path(path, sub), msg))
            continue
        if kind == "extra_forbidden":
            parent = next((str(p) for p in reversed(loc[:-1]) if isinstance(p, str)), "")
            model = _MODELS.get(parent, SuiteSpec) if len(loc) > 1 else SuiteSpec
            where = f" in [[{parent}]]" if parent else ""
            noun = "key" if parent else "top-level key"
            valid = list(model.model_fields)
            out.append((path, unknown_key_text(str(loc[-1]), valid, noun, where)))
        elif kind == "missing":
            out.append((path, "required key is missing"))
        elif kind in _EXPECTED:
            last = next((str(p) for p in reversed(loc) if isinstance(p, str)), "")
            hint = _FIELD_HELP.get(last, "") if isinstance(value, dict) else ""
            expected = "an array of tables" if last in _FIELD_HELP else _EXPECTED[kind]
            out.append((path, f"expected {expected}, {got(value)}{hint}"))
        elif kind == "too_short":
            out.append((path, f"needs at least {err['ctx'].get('min_length')} entry"))
        elif kind in ("greater_than_equal", "less_than_equal", "greater_than", "less_than"):
            ops = {
                "greater_than_equal": (">=", "ge"),
                "less_than_equal": ("<=", "le"),
                "greater_than": (">", "gt"),
                "less_than": ("<", "lt"),
            }
            op, key = ops[kind]
            out.append((path, f"must be {op} {err['ctx'].get(key)}, got {value!r}"))
        else:
            out.append((path, str(err.get("msg", kind))))
    return out


def _raw_duplicate_problems(data: Any) -> list[Problem]:
    """:func:`_duplicate_problems` of the raw ``[[controllers]]`` tables (when pydantic
    failed elsewhere, the model validator that checks them did not run)."""
    controllers = data.get("controllers") if isinstance(data, dict) else None
    if not isinstance(controllers, list):
        return []
    quads = []
    for i, c in enumerate(controllers):
        name = _raw_controller(c)
        if name is None:
            continue
        label = c.get("label")
        overrides = c.get("overrides" if "name" in c else "params", {})
        if (label is None or isinstance(label, str)) and isinstance(overrides, dict):
            quads.append((i, name, label, overrides))
    return _duplicate_problems(quads)


class _EntryError(Exception):
    """A scenario entry that does not give a scenario (the message says why)."""


_Loaded = dict[tuple[str, str], Any]
"""Scenarios of ``builtin`` and ``file`` entries by :func:`_entry_source`."""


def _entry_source(key: str, value: str, base_dir: Path | None) -> tuple[str, str]:
    """``(key, name or path)`` of a ``builtin`` or ``file`` entry: the one rule for where
    its scenario comes from (a relative file is below ``base_dir``, when given)."""
    if key == "builtin":
        return key, value
    path = Path(value)
    if not path.is_absolute() and base_dir is not None:
        path = base_dir / path
    return key, str(path)


def _load_entry(key: str, value: str, base_dir: Path | None, loaded: _Loaded) -> Any:
    """The scenario of a ``builtin`` or ``file`` entry, from ``loaded`` or loaded once and
    kept there.

    Raises:
        _EntryError: an unknown built-in name or a file that does not load.
    """
    origin = _entry_source(key, value, base_dir)
    if origin in loaded:
        return loaded[origin]
    try:
        if key == "builtin":
            if value not in builtin_scenarios():
                raise _EntryError(unknown_key_text(value, list(builtin_scenarios()),
                                             "built-in scenario"))
            scenario = load_scenario(value)
        else:
            scenario = load_scenario(Path(origin[1]))
    except ScenarioError as exc:
        raise _EntryError(" | ".join(str(exc).splitlines())) from None
    loaded[origin] = scenario
    return scenario


def _raw_controller(table: Any) -> str | None:
    """The ``name`` or ``entry`` of a raw ``[[controllers]]`` table (None: neither, both,
    or not a string: pydantic reports it)."""
    if not isinstance(table, dict):
        return None
    given = [table[k] for k in ("name", "entry") if k in table]
    return given[0] if len(given) == 1 and isinstance(given[0], str) else None


def _runs_on(controller: str, dimension: int) -> bool:
    """Whether ``controller`` can run a scenario of ``dimension`` (sequential operation
    moves up and down: 3D only); True for a controller that does not resolve (reported
    elsewhere)."""
    try:
        return _entry(controller).supports(dimension)
    except ConfigError:
        return True


def _cannot_run(name: str) -> str:
    try:
        need = " or ".join(f"{d}D" for d in _entry(name).dimensions)
    except ConfigError:  # pragma: no cover - reported elsewhere
        need = "another"
    return f"{name!r} cannot run any scenario of this suite (it needs a {need} scenario)"


def _source_problems(data: Any, base_dir: Path | None, loaded: _Loaded) -> list[Problem]:
    """What pydantic cannot see, on the raw tables (so it is reported alongside pydantic's
    problems): unknown built-in scenarios, scenario files that do not load, and a
    ``sequential`` controller in a suite with no 3D scenario. The scenarios it loads are
    kept in ``loaded``."""
    entries = data.get("scenarios") if isinstance(data, dict) else None
    if not isinstance(entries, list):
        return []
    problems: list[Problem] = []
    dims: set[int] = set()
    known = True  # every entry's dimension is known
    for i, entry in enumerate(entries):
        given = [k for k in _SOURCE_KEYS if isinstance(entry, dict) and entry.get(k) is not None]
        if len(given) != 1 or not isinstance(entry[given[0]], str):
            known = False  # pydantic reports it
            continue
        key, value = given[0], entry[given[0]]
        if key == "generator":
            if value in GENERATORS:
                dims.add(GENERATORS[value].dimension)
            else:
                known = False
            continue
        try:
            dims.add(_load_entry(key, value, base_dir, loaded).dimension)
        except _EntryError as exc:
            problems.append((f"scenarios[{i}].{key}", str(exc)))
            known = False
    controllers = data.get("controllers")
    if known and dims and isinstance(controllers, list):
        for j, c in enumerate(controllers):
            name = _raw_controller(c)
            if name is not None and not any(_runs_on(name, d) for d in dims):
                key = "name" if "name" in c else "entry"
                problems.append((f"controllers[{j}].{key}", _cannot_run(name)))
    return problems


def suite_error(source: str, problems: Sequence[Problem]) -> SuiteError:
    """A :class:`SuiteError`: one ``source: field: message`` line per problem (attributes
    ``source`` and ``problems``)."""
    return problems_error(SuiteError, source, problems, "suite")


# --------------------------------------------------------------------------------------
# runs
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RunSpec:
    """One run of a batch: a pure function of (scenario, controller, overrides, seed).

    Attributes:
        suite: suite name.
        scenario: the :class:`~apfnav.scenarios.Scenario`.
        scenario_hash: ``scenario.scenario_hash()``.
        controller: controller name (or a user's ``"package.module:factory"``).
        label: the controller's label in reports.
        overrides: config overrides as :func:`apfnav.simulate` takes them (radians; a
            user's factory's params).
        overrides_table: the overrides as written in the suite (stored as JSON).
        config_hash: the run's identity
            (:attr:`apfnav.experiments.suites.identity.RunIdentity.config_hash`: resolved
            configuration, backend, apfnav version).
        seed: the run's seed.
        straight_m: straight start-goal distance, m.
        config_json: the resolved configuration (canonical JSON).
        backend: ``"numba"`` (compiled kernels) or ``"numpy"``.
        apfnav_version: the apfnav version the run is keyed by.
    """

    suite: str
    scenario: Any = field(repr=False)
    scenario_hash: str
    controller: str
    label: str
    overrides: dict[str, Any]
    overrides_table: dict[str, Any]
    config_hash: str
    seed: int
    straight_m: float
    config_json: str = "{}"
    backend: str = ""
    apfnav_version: str = ""

    @property
    def key(self) -> tuple[str, str, str, str, int]:
        """The results store's unique key: (suite, scenario_hash, controller, config_hash,
        seed)."""
        return (self.suite, self.scenario_hash, self.controller, self.config_hash, self.seed)

    @property
    def scenario_name(self) -> str:
        return str(self.scenario.name)


@dataclass(frozen=True, eq=False)
class Suite:
    """A validated suite; :meth:`runs` expands it (scenarios generated once, cached).

    ``loaded`` holds the scenarios of its ``builtin`` and ``file`` entries (those loaded
    by :func:`parse_suite`, then any loaded later): each is loaded once per suite.
    """

    spec: SuiteSpec
    source: str
    base_dir: Path | None = None
    loaded: _Loaded = field(default_factory=dict, repr=False)

    def _entry(self, entry: ScenarioEntry) -> Any:
        """The scenario of a ``builtin`` or ``file`` entry (raises :class:`_EntryError`)."""
        key = "builtin" if entry.builtin is not None else "file"
        return _load_entry(key, getattr(entry, key), self.base_dir, self.loaded)

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def description(self) -> str:
        return self.spec.description

    def scenarios(self) -> list[tuple[int, Any, tuple[int, ...]]]:
        """``(entry index, Scenario, seeds)`` in expansion order.

        Raises:
            SuiteError: a built-in name or file that does not load, or a generator that
                cannot produce a world, naming the entry.
        """
        return self._scenarios()

    @functools.cache  # noqa: B019 - one cache per (immutable) suite object is intended
    def _scenarios(self) -> list[tuple[int, Any, tuple[int, ...]]]:
        out = []
        problems: list[Problem] = []
        default_seeds = _seed_list(self.spec.seeds)
        for i, entry in enumerate(self.spec.scenarios):
            seeds = default_seeds if entry.seeds is None else _seed_list(entry.seeds)
            where = f"scenarios[{i}]"
            try:
                if entry.generator is None:
                    out.append((i, self._entry(entry), seeds))
                else:
                    gen = GENERATORS[entry.generator]
                    base = (entry.seed or 0) * GENERATOR_SEED_STRIDE
                    for k in range(entry.count or 1):
                        out.append((i, gen(base + k, **entry.params), seeds))
            except _EntryError as exc:  # every entry is tried: all problems at once
                key = "builtin" if entry.builtin is not None else "file"
                problems.append((f"{where}.{key}", str(exc)))
            except (ConfigError, ScenarioError) as exc:
                problems.append((f"{where}.generator", " | ".join(str(exc).splitlines())))
        if problems:
            raise suite_error(self.source, problems)
        return out

    def planned_runs(self) -> int:
        """The number of runs :meth:`runs` gives, without generating any scenario (built-in
        and file scenarios are loaded, once per suite; a scenario listed twice counts twice
        here)."""
        default_seeds = _seed_list(self.spec.seeds)
        total = 0
        for entry in self.spec.scenarios:
            seeds = default_seeds if entry.seeds is None else _seed_list(entry.seeds)
            if entry.generator is not None:
                dim, n = GENERATORS[entry.generator].dimension, entry.count or 1
            else:
                try:
                    dim, n = self._entry(entry).dimension, 1
                except _EntryError:
                    return len(self.runs())  # raises the error naming the entry
            ctrls = sum(1 for c in self.spec.controllers if _runs_on(c.controller, dim))
            total += n * ctrls * len(seeds)
        return total

    def runs(self) -> list[RunSpec]:
        """The suite's runs, in a deterministic order (see the module docstring).

        Raises:
            SuiteError: as :meth:`scenarios`, or a controller with no scenario it can run.
        """
        return list(self._runs())

    @functools.cache  # noqa: B019
    def _runs(self) -> tuple[RunSpec, ...]:

        scenarios = self.scenarios()
        controllers = [(c, override_kwargs(c.controller, c.table))
                       for c in self.spec.controllers]
        be = backend()
        out: list[RunSpec] = []
        used = [0] * len(controllers)
        seen: set[tuple] = set()
        problems: list[Problem] = []
        for _, scenario, seeds in scenarios:
            h = scenario.scenario_hash()
            straight = float(
                math.dist(scenario.start_position.tolist(), scenario.goal_position.tolist())
            )
            for j, (c, kwargs) in enumerate(controllers):
                if not _runs_on(c.controller, scenario.dimension):
                    continue
                used[j] += 1
                where = f"controllers[{j}]"
                try:
                    ident = run_identity(scenario, c.controller, kwargs, c.table,
                                         backend_name=be)
                except ConfigError as exc:  # a parameter the scenario's table makes invalid
                    problems.append((where, f"on scenario {scenario.name!r}: {exc}"))
                    continue
                for seed in seeds:
                    key = (h, c.controller, ident.config_hash, seed)
                    if key in seen:  # the same scenario listed twice: run it once
                        continue
                    seen.add(key)
                    out.append(
                        RunSpec(
                            self.name,
                            scenario,
                            h,
                            c.controller,
                            c.display,
                            dict(kwargs),
                            dict(c.table),
                            ident.config_hash,
                            int(seed),
                            straight,
                            ident.config_json,
                            ident.backend,
                            ident.apfnav_version,
                        )
                    )
        problems += [
            (f"controllers[{j}].{'name' if c.name is not None else 'entry'}",
             _cannot_run(c.controller))
            for j, ((c, _), n) in enumerate(zip(controllers, used, strict=True))
            if n == 0
        ]
        if problems:
            raise suite_error(self.source, list(dict.fromkeys(problems)))
        return tuple(out)


# --------------------------------------------------------------------------------------
# loading
# --------------------------------------------------------------------------------------


def parse_suite(text: str, source: str = "<string>", base_dir: str | os.PathLike | None = None):
    """Parse and validate suite TOML ``text``; ``source`` names it in errors; scenario
    ``file`` entries are relative to ``base_dir`` (default: the current directory)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise suite_error(source, [("", f"invalid TOML syntax: {exc}")]) from None
    if _looks_like_scenario(data):
        raise suite_error(source, [("", _SCENARIO_FILE)])
    base = Path(base_dir) if base_dir is not None else None
    problems: list[Problem] = []
    try:
        spec = SuiteSpec.model_validate(data)
    except ValidationError as exc:
        problems += _problems(exc) + _raw_duplicate_problems(data)
    loaded: _Loaded = {}
    problems += _source_problems(data, base, loaded)
    if problems:  # all of them, each once, in one error
        raise suite_error(source, list(dict.fromkeys(problems)))
    return Suite(spec, source, base, loaded)


_SCENARIO_KEYS = frozenset({"dimension", "start", "goal", "obstacles", "vehicle", "sensor",
                            "dt", "duration"})
_SCENARIO_FILE = (
    "this is a scenario file, not a suite file; a suite file lists scenarios "
    "([[scenarios]] tables with builtin = NAME, file = PATH or generator = NAME) and "
    "controllers ([[controllers]] tables with name = NAME); run a scenario file with "
    "'apfnav run FILE', or list it in a suite as file = 'FILE'"
)


def _looks_like_scenario(data: Any) -> bool:
    """A scenario file given where a suite file is expected: two or more of a scenario's
    top-level keys and neither ``scenarios`` nor ``controllers``."""
    if not isinstance(data, dict) or "scenarios" in data or "controllers" in data:
        return False
    return len(_SCENARIO_KEYS & set(data)) >= 2


def _builtin_dir():
    return builtin_dir("apfnav.experiments.suites")


def _builtin_index() -> tuple[tuple[str, str], ...]:
    return builtin_index("apfnav.experiments.suites")


def builtin_suites() -> dict[str, str]:
    """Shipped suite name → one-line description."""
    return dict(_builtin_index())


def load_suite(name_or_path: str | os.PathLike[str]) -> Suite:
    """A shipped suite by name (``"forest-3d"``) or a suite file by path.

    Raises:
        SuiteError: unknown name (lists the shipped ones), unreadable file, invalid TOML
            or an invalid suite (naming the file and the field).
    """
    if isinstance(name_or_path, str) and name_or_path in builtin_suites():
        res = _builtin_dir().joinpath(f"{name_or_path}.toml")
        # a shipped suite's `file` entries are relative to it, like any suite file's (the
        # package is installed as files, so its folder is a real directory)
        base = Path(str(_builtin_dir()))
        return parse_suite(res.read_text("utf-8"), f"suite {name_or_path!r}", base)
    path = Path(name_or_path)
    if not path.exists():
        looks = str(name_or_path).endswith(".toml") or os.sep in str(name_or_path)
        if not looks:
            known = list(builtin_suites())
            raise suite_error(
                str(name_or_path),
                [
                    (
                        "",
                        unknown_key_text(str(name_or_path), known, "suite")
                        + " or give the path of a suite file",
                    )
                ],
            )
        raise suite_error(str(path), [("", "suite file not found")])
    if path.is_dir():
        raise suite_error(str(path), [("", "is a directory, not a suite file")])
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError:
        raise suite_error(str(path), [("", "not UTF-8 text")]) from None
    except OSError as exc:
        raise suite_error(
            str(path), [("", f"cannot read the file: {exc.strerror or exc}")]
        ) from None
    return parse_suite(text, str(path), path.parent)
