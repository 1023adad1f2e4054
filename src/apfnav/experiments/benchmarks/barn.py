"""The BARN benchmark (300 cluttered 2D worlds) as apfnav scenarios.

BARN (Perille et al., "Benchmarking Metric Ground Navigation", SSRR 2020) is 300 worlds of
0.075 m cylinders on a 0.15 m lattice: a pen of walls around the start, a 4.5 x 4.5 m
obstacle field, then open space up to the goal. The data (``data/barn300_cylinders.npz``,
MIT licence, see ``data/SOURCE.md``) ships with apfnav.

>>> from apfnav.experiments.benchmarks.barn import barn_scenario, load_world
>>> w = load_world(42)
>>> len(w.centers), round(w.t_opt, 2)                        # doctest: +SKIP
>>> s = barn_scenario(42)                                    # an apfnav Scenario
>>> apfnav.simulate(s, "potential").outcome                  # doctest: +SKIP

The task as the benchmark defines it, which :func:`barn_scenario` encodes:

- a ground robot (Clearpath Jackal: a disc of radius :data:`ROBOT_RADIUS` 0.22 m, top
  speed :data:`TOP_SPEED` 2 m/s), here the ``unicycle`` vehicle, starts at (-2.25, 3.0)
  facing +y and must come within :data:`GOAL_TOLERANCE` (1 m) of (-2.25, 13.0);
- touching a cylinder is a collision; :data:`TIME_LIMIT` (100 s) is the limit;
- score of one run (:func:`score`): ``success * t_opt / clip(t, 2 t_opt, 8 t_opt)`` with
  ``t_opt = L / 2 m/s`` and ``L`` the length of the world's reference path.

The sensor is a planar LiDAR like the Jackal's Hokuyo UTM-30LX: 270 deg field of view
centred ahead, 720 rays, 30 m range, Gaussian range noise of :data:`DEFAULT_NOISE_STD`
(0.01 m). This is a kinematic simulation, not the benchmark's Gazebo protocol: label
results "BARN geometry, kinematic protocol".
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from importlib import resources
from typing import Any

import numpy as np

from apfnav.errors import ConfigError
from apfnav.experiments.suites import RunSpec
from apfnav.experiments.suites.identity import backend, run_identity
from apfnav.scenarios import Scenario
from apfnav.sim.controllers import names, resolve

__all__ = [
    "CONTROLLER_PRESETS",
    "SUITE_NAME",
    "DEFAULT_NOISE_STD",
    "GOAL_TOLERANCE",
    "N_WORLDS",
    "ROBOT_RADIUS",
    "TIME_LIMIT",
    "TOP_SPEED",
    "BarnWorld",
    "barn_rows",
    "barn_scenario",
    "barn_suite",
    "controller_preset",
    "load_world",
    "parse_worlds",
    "reference_results",
    "scenario_name",
    "score",
    "world_index",
]

N_WORLDS = 300
"""Number of BARN worlds (indices 0 .. 299)."""
ROBOT_RADIUS = 0.22
"""Collision radius of the robot, m (the usual disc simplification of the Jackal)."""
TOP_SPEED = 2.0
"""Top speed of the robot, m/s; also the speed of ``t_opt``."""
TIME_LIMIT = 100.0
"""Time limit of one run, s."""
GOAL_TOLERANCE = 1.0
"""A run succeeds within this distance of the goal, m."""
DEFAULT_NOISE_STD = 0.01
"""Range noise of the LiDAR, m (one standard deviation)."""

#: Controller labels of ``apfnav barn``: label -> (controller name, config overrides).
#: ``potential`` is the design for BARN's robot and LiDAR (no hand-picked set: the
#: default of every scenario); ``paper`` the paper's literal logic on the same robot.
CONTROLLER_PRESETS: dict[str, tuple[str, dict[str, Any]]] = {
    "potential": ("potential", {}),
    "paper": ("potential", {"preset": "paper"}),
    "plain": ("plain", {}),
}

SUITE_NAME = "barn"
"""The ``suite`` of BARN runs in a results store."""

_NAME = re.compile(r"^barn-(\d{3})$")


@functools.cache
def _data() -> dict[str, np.ndarray]:
    ref = resources.files("apfnav.experiments.benchmarks").joinpath("data", "barn300_cylinders.npz")
    with ref.open("rb") as fh, np.load(fh, allow_pickle=False) as npz:
        return {k: npz[k] for k in npz.files}


def _index(i: Any) -> int:
    if isinstance(i, bool) or not isinstance(i, int | np.integer) or not 0 <= i < N_WORLDS:
        raise ConfigError(f"world: expected an integer in 0..{N_WORLDS - 1}, got {i!r}")
    return int(i)


@dataclass(frozen=True, eq=False)
class BarnWorld:
    """One BARN world (metres, radians).

    Attributes:
        index: world index, 0 .. 299.
        centers: (N, 2) cylinder centres.
        radius: radius of every cylinder (0.075 m).
        start: (2,) start position.
        heading: initial heading, rad (pi/2: facing +y).
        goal: (2,) goal position.
        path: (M, 2) the benchmark's reference path.
        grid: (30, 30) uint8 occupancy of the obstacle field (see ``data/SOURCE.md``).
    """

    index: int
    centers: np.ndarray
    radius: float
    start: np.ndarray
    heading: float
    goal: np.ndarray
    path: np.ndarray
    grid: np.ndarray

    @property
    def path_length(self) -> float:
        """Length ``L`` of the reference path, m."""
        return float(np.linalg.norm(np.diff(self.path, axis=0), axis=1).sum())

    @property
    def t_opt(self) -> float:
        """``L / TOP_SPEED``, s: the time of the score's formula."""
        return self.path_length / TOP_SPEED

    @property
    def name(self) -> str:
        """Scenario name, ``barn-007``."""
        return scenario_name(self.index)


def scenario_name(i: int) -> str:
    """The scenario name of world ``i``: ``barn-007``."""
    return f"barn-{_index(i):03d}"


def world_index(name: str) -> int | None:
    """The world index of a scenario name ``barn-007``, or None for another name."""
    m = _NAME.match(str(name))
    return int(m.group(1)) if m and int(m.group(1)) < N_WORLDS else None


def barn_rows(rows: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """The stored runs whose scenario is a BARN world (``barn-NNN``), each with its
    ``world`` index added (new dicts)."""
    out = []
    for r in rows:
        i = world_index(r.get("scenario", ""))
        if i is not None:
            out.append({**r, "world": i})
    return out


@functools.cache
def load_world(i: int) -> BarnWorld:
    """World ``i`` (0 .. 299) of the shipped data (arrays read-only)."""
    i = _index(i)
    d = _data()
    arrays = {}
    for key in ("centers", "path", "grid"):
        a = np.array(d[f"{key}_{i}"])
        a.setflags(write=False)
        arrays[key] = a
    start = np.array(d["start"], dtype=float)
    goal = np.array(d["goal"], dtype=float)
    for a in (start, goal):
        a.setflags(write=False)
    return BarnWorld(i, arrays["centers"].astype(float, copy=False), float(d["radius"]),
                     start, math.pi / 2.0, goal, arrays["path"], arrays["grid"])


def score(success: bool, time_s: float | None, t_opt: float, lower_clip: float = 2.0) -> float:
    """BARN score of one run: ``success * t_opt / clip(t, lower_clip t_opt, 8 t_opt)``.

    ``lower_clip`` is 2 since 2024 (ceiling 0.5 per run), 4 before (ceiling 0.25).
    A failed run (or one without a time) scores 0.
    """
    if not success or time_s is None or not math.isfinite(float(time_s)):
        return 0.0
    t = min(max(float(time_s), lower_clip * t_opt), 8.0 * t_opt)
    return t_opt / t


def barn_scenario(
    i: int,
    *,
    rays: int = 720,
    fov_deg: float = 270.0,
    sensor_range: float = 30.0,
    noise_std: float = DEFAULT_NOISE_STD,
    dt: float = 0.05,
    controller_rate: float = 20.0,
    controller: Mapping[str, Any] | None = None,
):
    """World ``i`` as a validated apfnav 2D :class:`~apfnav.scenarios.Scenario`.

    Cylinders become ``circle`` obstacles; start, heading (+y), goal, goal tolerance (1 m)
    and time limit (100 s) are the benchmark's; the vehicle is the ``unicycle`` (radius
    0.22 m, 2 m/s, 2 rad/s); the sensor a ``lidar`` (``fov_deg``, ``rays``,
    ``sensor_range`` m, ``noise_std`` m). ``controller`` replaces the scenario's
    ``[controller]`` table (default: none, the design for the robot and the LiDAR).
    """
    table = dict({} if controller is None else controller)
    return _scenario(_index(i), int(rays), float(fov_deg), float(sensor_range),
                     float(noise_std), float(dt), float(controller_rate),
                     tuple(sorted(table.items())))


@functools.lru_cache(maxsize=8)
def _scenario(i, rays, fov_deg, sensor_range, noise_std, dt, controller_rate, table):
    w = load_world(i)
    data = {
        "name": scenario_name(i),
        "description": f"BARN world {i} (Perille et al. 2020): kinematic protocol, "
                       "unicycle and 2D LiDAR",
        "dimension": 2,
        "dt": dt,
        "duration": TIME_LIMIT,
        "controller_rate": controller_rate,
        "start": {"position": [float(v) for v in w.start],
                  "heading_deg": math.degrees(w.heading)},
        "goal": {"position": [float(v) for v in w.goal], "radius": GOAL_TOLERANCE},
        "vehicle": {"model": "unicycle", "speed": TOP_SPEED, "radius": ROBOT_RADIUS},
        "sensor": {"model": "lidar", "range": sensor_range, "rays": rays,
                   "fov_deg": fov_deg, "noise_std": noise_std},
        "obstacles": [
            {"type": "circle", "center": [float(x), float(y)], "radius": w.radius}
            for x, y in w.centers
        ],
        "controller": dict(table),
    }
    return Scenario.from_dict(data, source=f"BARN world {i}")


def parse_worlds(text: str) -> tuple[int, ...]:
    """World indices from ``"0-299"``, ``"5"``, ``"0,6,12-20"`` (sorted, distinct).

    Raises:
        ConfigError: a malformed list or an index outside 0 .. 299.
    """
    out: set[int] = set()
    parts = [p.strip() for p in str(text).split(",")]
    if not any(parts):
        raise ConfigError(f"--worlds: expected e.g. 0-299 or 0,6,12-20, got {text!r}")
    for part in parts:
        m = re.fullmatch(r"(\d+)(?:\s*-\s*(\d+))?", part)
        if not m:
            raise ConfigError(f"--worlds: expected e.g. 0-299 or 0,6,12-20, got {text!r}")
        lo = int(m.group(1))
        hi = int(m.group(2)) if m.group(2) is not None else lo
        if hi < lo:
            raise ConfigError(f"--worlds: range {part!r} runs backwards")
        if hi >= N_WORLDS:
            raise ConfigError(f"--worlds: world {hi} does not exist (0..{N_WORLDS - 1})")
        out.update(range(lo, hi + 1))
    return tuple(sorted(out))


@dataclass(frozen=True, eq=False)
class BarnSuite:
    """The BARN worlds as a batch suite (what :func:`apfnav.experiments.batch.run_batch` takes):
    every (world, controller label, seed), worlds first."""

    worlds: tuple[int, ...]
    labels: tuple[str, ...]
    seeds: tuple[int, ...]
    name: str = SUITE_NAME
    description: str = "the 300 BARN worlds (kinematic protocol)"

    def runs(self) -> list[Any]:
        """One :class:`apfnav.experiments.suites.RunSpec` per (world, label, seed), keyed
        by its resolved configuration, backend and version
        (:mod:`apfnav.experiments.suites.identity`)."""

        be = backend()
        out = []
        for i in self.worlds:
            sc = barn_scenario(i)
            h = sc.scenario_hash()
            straight = float(np.linalg.norm(sc.goal_position - sc.start_position))
            for label in self.labels:
                controller, overrides = controller_preset(label)
                ident = run_identity(sc, controller, overrides, backend_name=be)
                for seed in self.seeds:
                    out.append(RunSpec(self.name, sc, h, controller, label, dict(overrides),
                                       dict(overrides), ident.config_hash, int(seed),
                                       straight, ident.config_json, ident.backend,
                                       ident.apfnav_version))
        return out


def controller_preset(label: str) -> tuple[str, dict[str, Any]]:
    """(controller, overrides) of a label of ``apfnav barn``: one of
    :data:`CONTROLLER_PRESETS`, or any registered 2D controller or
    ``"package.module:factory"`` with no overrides.

    Raises:
        ConfigError: none of these, or a controller that cannot run in 2D.
    """
    if label in CONTROLLER_PRESETS:
        controller, overrides = CONTROLLER_PRESETS[label]
        return controller, dict(overrides)

    if ":" not in label and label not in names():
        known = list(dict.fromkeys([*CONTROLLER_PRESETS, *names()]))
        raise ConfigError(f"--controllers: unknown controller {label!r}; expected one of "
                          f"{', '.join(known)} or 'package.module:factory'")
    try:
        entry = resolve(label)
    except ConfigError as exc:
        raise ConfigError(f"--controllers: {str(exc).removeprefix('controller: ')}") from None
    if not entry.supports(2):
        raise ConfigError(f"--controllers: {label!r} cannot run the 2D BARN worlds")
    return entry.name, {}


def barn_suite(worlds: Iterable[int] | str = "0-299",
               controllers: Iterable[str] | str = ("potential", "paper", "plain"),
               seeds: Iterable[int] = (0,)) -> BarnSuite:
    """A :class:`BarnSuite`; ``worlds`` as indices or text for :func:`parse_worlds`,
    ``controllers`` labels of :data:`CONTROLLER_PRESETS`, registered controllers or
    ``"package.module:factory"`` (a list or ``"a,b"``, see :func:`controller_preset`).

    Raises:
        ConfigError: an unknown label, a bad world or a bad seed.
    """
    ws = parse_worlds(worlds) if isinstance(worlds, str) else tuple(
        sorted({_index(i) for i in worlds}))
    if not ws:
        raise ConfigError("--worlds: expected at least one world")
    labels = controllers.split(",") if isinstance(controllers, str) else list(controllers)
    labels = [c.strip() for c in labels if c.strip()]
    if not labels:
        raise ConfigError("--controllers: expected at least one controller")
    for c in labels:
        controller_preset(c)  # raises for an unknown one
    seed_list = []
    for sd in seeds:
        if isinstance(sd, bool) or not isinstance(sd, int | np.integer) or sd < 0:
            raise ConfigError(f"--seeds: expected integers >= 0, got {sd!r}")
        seed_list.append(int(sd))
    if not seed_list:
        raise ConfigError("--seeds: expected at least one seed")
    return BarnSuite(ws, tuple(dict.fromkeys(labels)), tuple(dict.fromkeys(seed_list)))


def _read_table(name: str) -> np.ndarray:
    ref = resources.files("apfnav.experiments.benchmarks").joinpath("data", name)
    with ref.open("r", encoding="utf-8") as fh:
        return np.loadtxt(fh, ndmin=2)


@dataclass(frozen=True)
class ReferenceResults:
    """Published results of the ROS DWA planner (``data/SOURCE.md``).

    Attributes:
        name: a short label.
        worlds: (K,) world index of each run.
        success, collision, timeout: (K,) bool (collision and timeout are NaN-free only
            where the source gives them; otherwise False).
        time_s: (K,) time of each run, s.
        source: the data file.
    """

    name: str
    worlds: np.ndarray
    success: np.ndarray
    collision: np.ndarray | None
    timeout: np.ndarray | None
    time_s: np.ndarray
    source: str

    def scores(self, lower_clip: float = 2.0) -> np.ndarray:
        """The BARN score of each run, from its time and the world's reference path."""
        return np.array([
            score(bool(s), float(t), load_world(int(w)).t_opt, lower_clip)
            for w, s, t in zip(self.worlds, self.success, self.time_s, strict=True)
        ])

    def subset(self, worlds: Iterable[int]) -> ReferenceResults:
        """The runs on ``worlds`` only."""
        keep = np.isin(self.worlds, np.fromiter(worlds, dtype=int))
        def cut(a):
            return None if a is None else a[keep]
        return ReferenceResults(self.name, self.worlds[keep], self.success[keep],
                                cut(self.collision), cut(self.timeout), self.time_s[keep],
                                self.source)


@functools.cache
def reference_results() -> dict[str, ReferenceResults]:
    """The shipped DWA results: ``"dwa-300"`` (all 300 worlds x 20 runs, 93.5 % success)
    and ``"dwa-50"`` (the 50 challenge test worlds x 10 runs, 85 % success)."""
    a = _read_table("applr_dwa_300worlds_x20.txt")
    b = _read_table("dwa_out.txt")
    return {
        "dwa-300": ReferenceResults(
            "DWA (published, 300 worlds x 20)", a[:, 0].astype(int), a[:, 3] > 0.5,
            None, None, a[:, 4], "applr_dwa_300worlds_x20.txt"),
        "dwa-50": ReferenceResults(
            "DWA (published, 50 test worlds x 10)", b[:, 0].astype(int), b[:, 1] > 0.5,
            b[:, 2] > 0.5, b[:, 3] > 0.5, b[:, 4], "dwa_out.txt"),
    }
