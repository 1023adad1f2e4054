"""Seeded scenario generators: random worlds for Monte-Carlo suites.

>>> from apfnav.scenarios.generators import GENERATORS, generate
>>> s = generate("sphere_forest", seed=3, density=0.002)      # doctest: +SKIP
>>> s2 = GENERATORS["random_circles"](seed=0, distance=30.0)  # doctest: +SKIP

Every generator is a pure function of its seed and parameters: the same call gives the
same :class:`~apfnav.scenarios.Scenario` (same :meth:`~apfnav.scenarios.Scenario.scenario_hash`)
in every process. The randomness comes from ``numpy.random.default_rng(seed)``; when a draw
is rejected (start or goal too close to an obstacle, no free route), the world is drawn
again from ``numpy.random.default_rng([seed, attempt])`` (attempt = 1, 2, ...) up to
:data:`MAX_ATTEMPTS` times, then :class:`~apfnav.errors.ConfigError` is raised.

Vehicle, sensor, ``dt``, ``controller_rate`` and the ``[controller]`` / ``[sequential]``
tables are copied from the built-in scenario of the same kind (``vertical-3d`` for the 3D
AUV worlds, ``deadlock-2d`` for the 2D point-robot worlds), so suites use the vehicle and
sensor of the paper's scenarios; the 3D parameter ``sensor = "fls"`` replaces the paper's
forward beam by a forward-looking multibeam sonar (:data:`FLS_AZIMUTHS_DEG` x
:data:`FLS_ELEVATIONS_DEG`), keeping its oblique beams and range: the world's ``[sensor]``
is ``model = "fls"``, the named sensor kind with the same 77 beams. The other 3D
variant parameters (``vehicle``, ``speed``, ``fin_max_deg``, ``autopilot_speed``,
``cross_current``, ``course_compensation``, ``sensor_range``, ``variant``; see
:func:`_variant`) change the vehicle and the sensor, never the obstacles of a seed, and
add nothing to the world at their defaults. The 2D generators have their own
(``vehicle = "unicycle"``, BARN's ground robot with BARN's time step and controller
rate; ``sensor = "lidar"`` with ``sensor_range``, ``fov_deg`` and ``rays``; ``variant``;
see :func:`_variant_2d`), under the same rules. No world carries
hand-picked controller parameters: the design for its vehicle and sensor is the default
(:func:`apfnav.sim.designed.scenario_design`; with the sonar fan it picks the reachable
descent). The run's ``duration`` is
``min(max_duration, time_factor * distance / speed)``.

Frame: the start is at the origin (3D: at ``z = -depth``, the cruise depth), heading
``+x``; the goal is ``distance`` metres ahead on the ``x`` axis, so the start–goal line is
the ``x`` axis (exactly, in floating point).

Guarantees, checked on every generated world (a draw that fails is regenerated):

- the start and the goal have a clearance of at least ``vehicle.radius + margin`` to
  every obstacle;
- a collision-free route exists, certified by :func:`has_route` on a grid: cells whose
  centre is at least ``vehicle.radius + cell / 2`` from every obstacle are free, so the
  straight segment between two face-adjacent free cell centres keeps the vehicle's hull
  clear (the signed distance is 1-Lipschitz; the heightfield's is a lower bound, which
  keeps the argument sound). The start and the goal are joined to the free cell they sit
  in (or a neighbouring one) by a sampled straight segment. The search is confined to a
  box around the start–goal line (3D: from the seabed up to ``SURFACE_CLEARANCE`` below
  the surface), so a route found is a real route; a route that leaves the box is not
  searched for, and the draw is rejected instead.

  2D worlds: an occupancy grid (``cell`` 0.25 m). 3D worlds: first the horizontal slice at
  the cruise depth (one layer of cells, but the 3D signed distance, so seabed, pillar tops
  and overhangs count: the vertical check), and, if that slice has no route, a coarse
  voxel grid (``cell`` 2 m) of the whole water column, which finds routes over ridges,
  traps and spheres.
"""

from __future__ import annotations

import copy
import difflib
import functools
import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from apfnav.errors import ConfigError
from apfnav.scenarios import bounds as lim
from apfnav.scenarios.loader import load_scenario
from apfnav.scenarios.schema import Scenario

__all__ = [
    "FLS_AZIMUTHS_DEG",
    "FLS_ELEVATIONS_DEG",
    "GENERATORS",
    "MAX_ATTEMPTS",
    "SURFACE_CLEARANCE",
    "WALL_FAMILIES",
    "Generator",
    "Param",
    "generate",
    "generator_descriptions",
    "has_route",
]

MAX_ATTEMPTS = 30
"""Draws tried per call before a generator gives up."""

SURFACE_CLEARANCE = 1.0
"""3D route checks stay this far below the surface (z = 0), m."""

_CELL_2D = 0.25  # m, occupancy grid of the 2D route check
_CELL_3D = 2.0  # m, voxel grid of the 3D route check
_PAD_2D = 4.0  # m, route-check box beyond the obstacles' area, 2D
_PAD_3D = 20.0  # m, same in 3D
_DECIMALS = 3  # coordinates are rounded to mm (short TOML, same hash everywhere)


# --------------------------------------------------------------------------------------
# route check
# --------------------------------------------------------------------------------------


def _flood(free: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    """Cells of ``free`` (bool, any dimension) face-connected to ``seeds`` (bool).

    Scan-line flooding: in each pass, reachability spreads along every run of free cells
    on every axis at once (one ``bincount`` per axis), so the number of passes is the
    number of turns of the route, not its length.
    """
    reached = seeds & free
    if not reached.any():
        return reached
    while True:
        before = int(reached.sum())
        for axis in range(free.ndim):
            f = np.moveaxis(free, axis, -1).reshape(-1, free.shape[axis])
            r = np.moveaxis(reached, axis, -1).reshape(-1, free.shape[axis])
            start = f.copy()
            start[:, 1:] &= ~f[:, :-1]  # a run starts where a free cell follows a blocked one
            label = np.cumsum(start.ravel()).reshape(f.shape)  # run id (valid on free cells)
            hit = np.bincount(label[r], minlength=int(label.max()) + 1) > 0
            r = f & hit[label]
            reached = np.moveaxis(r.reshape(np.moveaxis(free, axis, -1).shape), -1, axis)
        after = int(reached.sum())
        if after == before:
            return reached


def _segment_clear(world: Any, a: np.ndarray, b: np.ndarray, radius: float) -> bool:
    n = max(2, int(math.ceil(float(np.linalg.norm(b - a)) / 0.05)) + 1)
    pts = a[None, :] + np.linspace(0.0, 1.0, n)[:, None] * (b - a)[None, :]
    return bool(np.all(world.signed_distance(pts) >= radius))


def _attach(
    world: Any, p: np.ndarray, free: np.ndarray, lo: np.ndarray, cell: float, radius: float
) -> np.ndarray:
    """Free cells near ``p`` (its own and the neighbouring ones) joined to ``p`` by a clear
    straight segment, as a bool grid."""
    out = np.zeros_like(free)
    idx = np.floor((p - lo) / cell).astype(int)
    shape = np.array(free.shape)
    for offset in np.ndindex(*([3] * free.ndim)):
        k = idx + np.array(offset) - 1
        if np.any(k < 0) or np.any(k >= shape) or not free[tuple(k)]:
            continue
        centre = lo + (k + 0.5) * cell
        if _segment_clear(world, p, centre, radius):
            out[tuple(k)] = True
    return out


_BLOCK = 4  # cells per side of the blocks certified free from one signed distance


def _centres(lo: np.ndarray, n: np.ndarray, step: float) -> np.ndarray:
    axes = [lo[i] + (np.arange(n[i]) + 0.5) * step for i in range(lo.size)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, lo.size)


def _free_cells(world: Any, lo: np.ndarray, n: np.ndarray, cell: float, need: float):
    """Bool grid of shape ``n``: signed distance at the cell centre ``>= need``.

    Two levels: a block of ``_BLOCK**D`` cells whose centre is farther than ``need`` plus
    its half-diagonal from every obstacle is free as a whole (the distance is 1-Lipschitz;
    for the heightfield's lower bound the true distance is, which is enough); only the
    other blocks are evaluated cell by cell.
    """
    d = lo.size
    if not len(world):
        return np.ones(tuple(n), dtype=bool)
    nb = -(-n // _BLOCK)
    big = cell * _BLOCK
    sd_block = world.signed_distance(_centres(lo, nb, big)).reshape(tuple(nb))
    sure = sd_block >= need + 0.5 * big * math.sqrt(d)
    full = np.kron(sure, np.ones((_BLOCK,) * d, dtype=bool))[tuple(slice(0, k) for k in n)]
    free = full.copy()
    todo = np.flatnonzero(~full.ravel())
    if todo.size:
        idx = np.stack(np.unravel_index(todo, tuple(n)), axis=1)
        pts = lo + (idx + 0.5) * cell
        free.ravel()[todo] = world.signed_distance(pts) >= need
    return free


def has_route(
    world: Any,
    start: Any,
    goal: Any,
    radius: float,
    *,
    lo: Any,
    hi: Any,
    cell: float,
) -> bool:
    """Whether a collision-free route for a ball (disc) of ``radius`` joins ``start`` to
    ``goal`` inside the box ``[lo, hi]``, checked on a grid of ``cell``-sized cells.

    A cell is free when the signed distance at its centre is ``>= radius + cell / 2``;
    free cells are connected through their faces (4-neighbours in 2D, 6 in 3D). The answer
    is conservative: True means a route exists (the polyline start → cell centres → goal
    keeps the hull clear); False means none was found at this resolution inside the box.
    Works for any object with ``signed_distance(points (N, D)) -> (N,)`` and either
    dimension (``lo``/``hi`` give it; a 3D box one cell thick checks one horizontal slice).
    """
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    if not cell > 0:
        raise ConfigError(f"cell: expected a value > 0, got {cell!r}")
    n = np.maximum(1, np.ceil((hi - lo) / cell - 1e-9).astype(int))
    free = _free_cells(world, lo, n, cell, radius + 0.5 * cell)
    for p in (start, goal):
        if np.any(p < lo) or np.any(p > hi):
            return False
        if float(world.signed_distance(p[None, :])[0]) < radius:
            return False
    a = _attach(world, start, free, lo, cell, radius)
    b = _attach(world, goal, free, lo, cell, radius)
    if not a.any() or not b.any():
        return _segment_clear(world, start, goal, radius)
    if (a & b).any():
        return True
    return bool((_flood(free, a) & b).any())


# --------------------------------------------------------------------------------------
# parameters
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Param:
    """One generator parameter: default, type, range and a one-line help text.

    ``kind`` is ``float`` (an int is accepted), ``int``, ``bool`` or ``str`` (one of
    ``choices``, when given);
    ``lo`` / ``hi`` are inclusive bounds unless ``lo_open`` / ``hi_open``; a bound not
    given is :data:`~apfnav.scenarios.bounds.MAX_GENERATOR_VALUE` (``-`` that below).
    """

    default: Any
    help: str
    kind: type = float
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[str, ...] | None = None

    def problem(self, value: Any) -> str | None:
        """Why ``value`` is not acceptable, or None."""
        if self.kind is bool:
            return None if isinstance(value, bool) else f"expected true or false, {_got(value)}"
        if self.kind is str:
            if not isinstance(value, str):
                return f"expected a string, {_got(value)}"
            if self.choices and value not in self.choices:
                return f"expected one of {', '.join(map(repr, self.choices))}, got {value!r}"
            return None
        if isinstance(value, bool) or not isinstance(value, int | float):
            what = "an integer" if self.kind is int else "a number"
            return f"expected {what}, {_got(value)}"
        if self.kind is int and not isinstance(value, int):
            return f"expected an integer, {_got(value)}"
        if not math.isfinite(value):
            return f"expected a finite number, got {value!r}"
        if self.lo is not None and (value <= self.lo if self.lo_open else value < self.lo):
            return f"must be {'>' if self.lo_open else '>='} {self.lo:g}, got {value!r}"
        if self.hi is not None and (value >= self.hi if self.hi_open else value > self.hi):
            return f"must be {'<' if self.hi_open else '<='} {self.hi:g}, got {value!r}"
        cap = lim.MAX_GENERATOR_VALUE
        if self.hi is None and value > cap or self.lo is None and value < -cap:
            return (f"must be {lim.range_text(self.lo if self.lo is not None else -cap, cap)} "
                    f"(the limit of generator parameters), got {value!r}")
        return None


def _got(value: Any) -> str:
    if isinstance(value, bool):
        return f"got boolean {value!r}"
    if isinstance(value, int):
        return f"got integer {value!r}"
    if isinstance(value, float):
        return f"got float {value!r}"
    if isinstance(value, str):
        return f"got string {value!r}"
    if isinstance(value, list | tuple):
        return "got array"
    if isinstance(value, dict):
        return "got table"
    return f"got {type(value).__name__}"


def _positive(default: float, help: str) -> Param:
    return Param(default, help, lo=0.0, lo_open=True)


def _nonneg(default: float, help: str) -> Param:
    return Param(default, help, lo=0.0)


def _fraction(default: float, help: str) -> Param:
    return Param(default, help, lo=0.0, hi=1.0)


_COMMON_3D: dict[str, Param] = {
    "distance": Param(150.0, "start-goal distance, m", lo=20.0),
    "depth": Param(40.0, "cruise depth of start and goal, m below the surface", lo=5.0),
    "seabed_depth": Param(60.0, "depth of the (flat) seabed, m, >= depth + 5", lo=10.0),
    "margin": _nonneg(2.0, "clearance of start and goal beyond the vehicle radius, m"),
    "time_factor": Param(3.0, "duration = time_factor * distance / speed (capped)", lo=1.0),
    "max_duration": _positive(400.0, "cap of the run duration, s"),
    "noise_std": _nonneg(0.0, "sensor range noise standard deviation, m"),
    "sensor": Param(
        "beams",
        'sonar: "beams", the paper\'s three beams (from vertical-3d); "fls", a '
        "forward-looking multibeam sonar (FLS_AZIMUTHS_DEG x FLS_ELEVATIONS_DEG) plus the "
        "paper's two oblique beams",
        kind=str,
        choices=("beams", "fls"),
    ),
    # vehicle and sensor variants (the transfer suite): the defaults are vertical-3d's
    # vehicle and sensor, and a parameter left at its default changes nothing in the world
    "vehicle": Param(
        "auv",
        'REMUS 100 parameter set: "auv" (Fossen 2021 / MSS, vertical-3d\'s) or '
        '"auv-prestero" (Prestero 2001)',
        kind=str,
        choices=("auv", "auv-prestero"),
    ),
    "speed": Param(1.5, "cruise speed through the water, m/s (both AUVs: 1.2 to 2.4)",
                   lo=1.2, hi=2.4),
    "fin_max_deg": Param(15.0, "rudder and stern-plane limit, deg", lo=10.0, hi=25.0),
    "autopilot_speed": Param(
        1.0, "response factor of the heading and pitch autopilot (1: the tuned one)",
        lo=0.5, hi=2.0),
    "cross_current": Param(
        0.0, "steady current across the track (+y, to the left of it), fraction of the "
        "cruise speed", lo=-0.2, hi=0.2),
    "course_compensation": Param(
        True, "with a current, the autopilot steers the course over ground (crab angle)",
        kind=bool),
    "sensor_range": Param(30.0, "sonar range, m", lo=10.0, hi=100.0),
    "variant": Param(
        "", "a label of the variant, put in the scenario names (<generator>-<variant>-<seed>"
        "): letters, digits, '_', '-', '.'; empty: none", kind=str),
}

_COMMON_2D: dict[str, Param] = {
    "distance": Param(40.0, "start-goal distance, m", lo=5.0),
    "margin": _nonneg(0.5, "clearance of start and goal beyond the vehicle radius, m"),
    "time_factor": Param(3.0, "duration = time_factor * distance / speed (capped)", lo=1.0),
    "max_duration": _positive(150.0, "cap of the run duration, s"),
    "noise_std": _nonneg(0.0, "sensor range noise standard deviation, m"),
    # vehicle and sensor variants (see _variant_2d): the defaults are deadlock-2d's point
    # robot and all-round sensor, and a parameter left at its default changes nothing
    "vehicle": Param(
        "point",
        'robot: "point" (deadlock-2d\'s ideal point robot, 1 m/s, 0.3 m) or "unicycle" '
        "(BARN's Jackal-class robot: 2 m/s, 0.22 m disc, turns on the spot; with BARN's "
        "time step 0.05 s and controller rate 20 Hz)",
        kind=str,
        choices=("point", "unicycle"),
    ),
    "sensor": Param(
        "omni",
        'sensor: "omni" (deadlock-2d\'s all-round sensor) or "lidar" (a planar scan '
        "centred on the heading, BARN's by default: fov_deg 270, rays 720)",
        kind=str,
        choices=("omni", "lidar"),
    ),
    "sensor_range": Param(8.0, "sensor range, m (deadlock-2d's 8 m; BARN's LiDAR: 30 m)",
                          lo=1.0, hi=100.0),
    "fov_deg": Param(270.0, "field of view of the lidar, deg (lidar only)", lo=1.0,
                     hi=360.0),
    "rays": Param(0, "rays of the scan; 0: the sensor's own (omni: deadlock-2d's 72, lidar: "
                     "720)", kind=int, lo=0, hi=100_000),
    "variant": Param(
        "", "a label of the variant, put in the scenario names (<generator>-<variant>-<seed>"
        "): letters, digits, '_', '-', '.'; empty: none", kind=str),
}

UNICYCLE_SPEED = 2.0
"""Speed of the 2D ``vehicle = "unicycle"`` variant, m/s (BARN's ``TOP_SPEED``)."""
UNICYCLE_RADIUS = 0.22
"""Hull radius of the 2D ``vehicle = "unicycle"`` variant, m (BARN's ``ROBOT_RADIUS``)."""
UNICYCLE_DT = 0.05
"""Time step of the ``unicycle`` variant's worlds, s (BARN's scenarios)."""
UNICYCLE_RATE = 20.0
"""Controller rate of the ``unicycle`` variant's worlds, Hz (BARN's scenarios)."""
LIDAR_RAYS = 720
"""Rays of the 2D ``sensor = "lidar"`` variant when ``rays`` is 0 (BARN's LiDAR)."""


def _size_problems(gen: Generator, p: Mapping[str, Any]) -> list[tuple[str, str]]:
    """The world a generator would build is too big: more than
    :data:`~apfnav.scenarios.bounds.MAX_GENERATED_OBSTACLES` obstacles, or a heightfield
    of more than :data:`~apfnav.scenarios.bounds.MAX_HEIGHTFIELD_POINTS` grid points."""
    out: list[tuple[str, str]] = []
    if "density" in p and "width" in p:
        n = p["density"] * p["distance"] * 2 * p["width"]
        if n > lim.MAX_GENERATED_OBSTACLES:
            out.append(("density", f"density * distance * 2 * width gives {n:.3g} obstacles, "
                                   f"at most {lim.MAX_GENERATED_OBSTACLES} are allowed"))
    if "spacing" in p:
        half = p.get("width", 0.0)
        if gen.name == "seabed_canyon":
            half = p["amplitude_max"] + p["canyon_width"] / 2 + p["wall_width"] + 10.0
        s = p["spacing"]
        points = ((p["distance"] + 2 * _PAD_3D + 3 * s) / s + 1) * (
            2 * (half + _PAD_3D + s) / s + 3)
        if points > lim.MAX_HEIGHTFIELD_POINTS:
            out.append(("spacing", f"the seabed grid would have {points:.3g} points, at most "
                                   f"{lim.MAX_HEIGHTFIELD_POINTS} are allowed; raise spacing"))
    return out


def _route_cells(plan: _Plan, dimension: int) -> float:
    cell = _CELL_2D if dimension == 2 else _CELL_3D
    return float(np.prod(np.maximum(plan.hi - plan.lo, cell) / cell + 1))


def _range_problem(p: Mapping[str, Any], low: str, high: str) -> list[tuple[str, str]]:
    if p[low] > p[high]:
        return [(high, f"{high} ({p[high]:g}) must be >= {low} ({p[low]:g})")]
    return []


_VARIANT = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$")


def _check_label(p: Mapping[str, Any]) -> list[tuple[str, str]]:
    label = p.get("variant", "")
    if label and (len(label) > 64 or not _VARIANT.match(label)):
        return [("variant", "expected at most 64 letters, digits, '_', '-' or '.' "
                            f"(starting with a letter or digit), got {label!r}")]
    return []


def _check_2d(p: Mapping[str, Any]) -> list[tuple[str, str]]:
    out = _check_label(p)
    if p["sensor"] != "lidar" and p["fov_deg"] != 270.0:
        out.append(("fov_deg", f"only sensor = \"lidar\" has a field of view, got "
                               f"sensor = {p['sensor']!r}"))
    return out


def _check_3d(p: Mapping[str, Any]) -> list[tuple[str, str]]:
    out: list[tuple[str, str]] = []
    if p["seabed_depth"] < p["depth"] + 5.0:
        out.append(
            (
                "seabed_depth",
                f"seabed_depth ({p['seabed_depth']:g}) must be >= depth + 5 ({p['depth'] + 5.0:g})",
            )
        )
    out += _check_label(p)
    return out


# --------------------------------------------------------------------------------------
# the generator object
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Plan:
    """What a builder returns: obstacles (file tables) and the route-check box."""

    obstacles: list[dict[str, Any]]
    lo: np.ndarray
    hi: np.ndarray


@dataclass(frozen=True)
class Generator:
    """A named scenario generator; call it: ``gen(seed=0, **params) -> Scenario``.

    Attributes:
        name: registry name.
        description: one line.
        dimension: 2 or 3.
        params: parameter name → :class:`Param`.
    """

    name: str
    description: str
    dimension: int
    params: Mapping[str, Param]
    _build: Callable[[np.random.Generator, dict[str, Any]], _Plan] = field(repr=False)
    _cross: Callable[[Mapping[str, Any]], list[tuple[str, str]]] | None = field(
        default=None, repr=False
    )

    def problems(self, params: Mapping[str, Any]) -> list[tuple[str, str]]:
        """``(parameter, message)`` for every unknown or bad parameter (empty if valid)."""
        out: list[tuple[str, str]] = []
        valid = list(self.params)
        for key in params:
            if key not in self.params:
                close = difflib.get_close_matches(key, valid, n=1, cutoff=0.6)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                out.append(
                    (
                        key,
                        f"unknown parameter {key!r} of generator {self.name!r}{hint} "
                        f"(valid: {', '.join(valid)})",
                    )
                )
        for key, value in params.items():
            if key in self.params and (msg := self.params[key].problem(value)):
                out.append((key, msg))
        if out:
            return out
        full = self.resolve_defaults(params)
        checks = [_check_3d] if self.dimension == 3 else [_check_2d]
        if self._cross is not None:
            checks.append(self._cross)
        for check in checks:
            out += check(full)
        if not out:
            out += _size_problems(self, full)
        return out

    def resolve_defaults(self, params: Mapping[str, Any]) -> dict[str, Any]:
        """``params`` with every default filled in (numbers as float / int)."""
        out: dict[str, Any] = {}
        for key, spec in self.params.items():
            value = params.get(key, spec.default)
            out[key] = float(value) if spec.kind is float else value
        return out

    def resolve(self, params: Mapping[str, Any]) -> dict[str, Any]:
        """Validated parameters with defaults; raises :class:`ConfigError` naming the
        first bad parameter."""
        problems = self.problems(params)
        if problems:
            key, msg = problems[0]
            raise ConfigError(f"{self.name}.{key}: {msg}")
        return self.resolve_defaults(params)

    def __call__(self, seed: int = 0, **params: Any):
        """The scenario of ``seed`` (an int >= 0) and ``params`` (see :attr:`params`)."""
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise ConfigError(f"seed: expected an integer >= 0, got {seed!r}")
        seed = int(seed)
        p = self.resolve(params)
        base = _base(self.dimension)
        speed = float(p.get("speed", base["vehicle"]["speed"]))
        radius = _radius(p, self.dimension)
        start, goal = _endpoints(self.dimension, p)
        for attempt in range(MAX_ATTEMPTS):
            rng = np.random.default_rng(seed if attempt == 0 else [seed, attempt])
            plan = self._build(rng, p)
            cells = _route_cells(plan, self.dimension)
            if cells > lim.MAX_ROUTE_CELLS:
                raise ConfigError(
                    f"{self.name}: the route check would need {cells:.3g} grid cells, at most "
                    f"{lim.MAX_ROUTE_CELLS:g}; shorten distance or narrow the world")
            data = _assemble(self, seed, p, base, plan.obstacles, start, goal, speed)
            scenario = Scenario.from_dict(data, f"generator {self.name}(seed={seed})")
            world = scenario.build_world()
            if _accept(world, scenario, radius, p["margin"], plan):
                return scenario
        raise ConfigError(
            f"{self.name}: no world with clear start and goal and a free route in "
            f"{MAX_ATTEMPTS} draws (seed {seed}); lower the density or the obstacle sizes"
        )


def _accept(world: Any, scenario: Any, radius: float, margin: float, plan: _Plan) -> bool:
    start, goal = scenario.start_position, scenario.goal_position
    if len(world):
        sd = world.signed_distance(np.stack([start, goal]))
        if np.any(sd < radius + margin):
            return False
    else:
        return True
    if scenario.dimension == 2:
        return has_route(world, start, goal, radius, lo=plan.lo, hi=plan.hi, cell=_CELL_2D)
    # 3D: the slice at the cruise depth first (one layer of cells), then the water column.
    z = float(start[2])
    lo_s = np.array([plan.lo[0], plan.lo[1], z - 0.5 * _CELL_3D])
    hi_s = np.array([plan.hi[0], plan.hi[1], z + 0.5 * _CELL_3D])
    if has_route(world, start, goal, radius, lo=lo_s, hi=hi_s, cell=_CELL_3D):
        return True
    return has_route(world, start, goal, radius, lo=plan.lo, hi=plan.hi, cell=_CELL_3D)


@functools.cache
def _base_cached(dimension: int) -> dict[str, Any]:
    source = load_scenario("vertical-3d" if dimension == 3 else "deadlock-2d")
    data = source.to_toml_dict()
    base = {k: data[k] for k in ("dt", "controller_rate", "vehicle", "sensor") if k in data}
    for section in ("controller", "sequential"):
        if data.get(section):
            base[section] = data[section]
    base["goal_radius"] = float(source.goal.radius)
    return base


def _base(dimension: int) -> dict[str, Any]:
    return copy.deepcopy(_base_cached(dimension))


def _endpoints(dimension: int, p: Mapping[str, Any]) -> tuple[list[float], list[float]]:
    if dimension == 2:
        return [0.0, 0.0], [p["distance"], 0.0]
    z = -p["depth"]
    return [0.0, 0.0, z], [p["distance"], 0.0, z]


def _assemble(
    gen: Generator,
    seed: int,
    p: Mapping[str, Any],
    base: dict[str, Any],
    obstacles: list[dict[str, Any]],
    start: list[float],
    goal: list[float],
    speed: float,
) -> dict[str, Any]:
    given = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in p.items())
    if gen.dimension == 2:
        vehicle, sensor = _variant_2d(p, base["vehicle"], base["sensor"])
        if vehicle["model"] == "unicycle":
            base = {**base, "dt": UNICYCLE_DT, "controller_rate": UNICYCLE_RATE}
    else:
        vehicle, sensor = _variant(p, base["vehicle"], base["sensor"])
    speed = float(vehicle["speed"])
    duration = min(p["max_duration"], p["time_factor"] * p["distance"] / speed)
    if p["noise_std"] > 0:
        sensor["noise_std"] = p["noise_std"]
    label = p.get("variant", "")
    data: dict[str, Any] = {
        "name": f"{gen.name}-{label}-{seed}" if label else f"{gen.name}-{seed}",
        "description": f"generated: {gen.name}(seed={seed}, {given})",
        "dimension": gen.dimension,
        "dt": base["dt"],
        "duration": round(max(duration, 10.0 * base["dt"]), 3),
        "controller_rate": base.get("controller_rate", 10.0),
        "start": {"position": start, "heading_deg": 0.0},
        "goal": {"position": goal, "radius": base["goal_radius"]},
        "vehicle": vehicle,
        "sensor": sensor,
        "obstacles": obstacles,
    }
    for section in ("controller", "sequential"):
        if section in base:
            data[section] = base[section]
    return data


def _variant(p: Mapping[str, Any], vehicle: dict[str, Any], sensor: dict[str, Any]
             ) -> tuple[dict[str, Any], dict[str, Any]]:
    """The ``[vehicle]`` and ``[sensor]`` tables of a 3D world: copies of the base's with
    the variant parameters applied. A parameter at the base's value adds no key, so a
    world generated without them is the one generated before they existed (same tables,
    same scenario hash). 2D generators use :func:`_variant_2d` instead (given a 2D
    parameter set, this returns the tables copied unchanged).

    ``sensor = "fls"`` makes the ``[sensor]`` table ``model = "fls"`` (the forward-looking
    fan of :func:`apfnav.control.profiles.fls_beams_deg`, which builds the same 77 beams
    as :func:`_fls_beams` did for the generators before it was a sensor kind); the range
    is ``sensor_range``. ``cross_current`` is a current of ``cross_current * speed`` m/s
    towards +y (across the track, which is the x axis).
    """
    vehicle, sensor = dict(vehicle), dict(sensor)
    if "vehicle" not in p:  # a 2D generator
        return vehicle, sensor
    if p["vehicle"] != vehicle.get("preset", "auv"):
        vehicle["preset"] = p["vehicle"]
    if p["speed"] != float(vehicle["speed"]):
        vehicle["speed"] = p["speed"]
    if p["fin_max_deg"] != float(vehicle.get("fin_max_deg", 15.0)):
        vehicle["fin_max_deg"] = p["fin_max_deg"]
    if p["autopilot_speed"] != float(vehicle.get("autopilot_speed", 1.0)):
        vehicle["autopilot_speed"] = p["autopilot_speed"]
    if p["cross_current"] != 0.0:
        vehicle["current"] = [0.0, _r(p["cross_current"] * p["speed"]), 0.0]
        if not p["course_compensation"]:
            vehicle["course_compensation"] = False
    if p["sensor"] == "fls":
        sensor.pop("beams", None)
        sensor["model"] = "fls"
    if p["sensor_range"] != float(sensor["range"]):
        sensor["range"] = p["sensor_range"]
    return vehicle, sensor


def _variant_2d(p: Mapping[str, Any], vehicle: dict[str, Any], sensor: dict[str, Any]
                ) -> tuple[dict[str, Any], dict[str, Any]]:
    """The ``[vehicle]`` and ``[sensor]`` tables of a 2D world: copies of deadlock-2d's
    (the point robot, 1 m/s, 0.3 m; the all-round sensor, 8 m, 72 rays) with the 2D
    variant parameters applied; at their defaults the tables are unchanged (same scenario
    hash as before the parameters existed).

    ``vehicle = "unicycle"``: BARN's ground robot, ``{model = "unicycle", speed =``
    :data:`UNICYCLE_SPEED` ``, radius =`` :data:`UNICYCLE_RADIUS` ``}`` (the world then has
    BARN's time step and controller rate, :func:`_assemble`). ``sensor = "lidar"``: a
    planar LiDAR of ``sensor_range`` m, ``fov_deg`` and ``rays`` (:data:`LIDAR_RAYS` when
    0); ``sensor = "omni"`` keeps the all-round sensor, with ``sensor_range`` and
    ``rays`` when they differ from its own.
    """
    vehicle, sensor = dict(vehicle), dict(sensor)
    if p["vehicle"] == "unicycle":
        vehicle = {"model": "unicycle", "speed": UNICYCLE_SPEED, "radius": UNICYCLE_RADIUS}
    if p["sensor"] == "lidar":
        sensor = {"model": "lidar", "range": p["sensor_range"],
                  "rays": int(p["rays"]) or LIDAR_RAYS, "fov_deg": p["fov_deg"]}
    else:
        if p["sensor_range"] != float(sensor["range"]):
            sensor["range"] = p["sensor_range"]
        if p["rays"] and p["rays"] != sensor.get("rays"):
            sensor["rays"] = int(p["rays"])
    return vehicle, sensor


def _radius(p: Mapping[str, Any], dimension: int) -> float:
    """Hull radius of the world's vehicle, m: the 2D ``unicycle`` variant's, else the base
    scenario's."""
    if dimension == 2 and p.get("vehicle") == "unicycle":
        return UNICYCLE_RADIUS
    return float(_base_cached(dimension)["vehicle"].get("radius", 0.5))


FLS_AZIMUTHS_DEG = tuple(float(a) for a in range(-60, 61, 5))
"""Azimuths of the forward-looking sonar's beams, deg: a 120 deg horizontal fan every 5 deg."""
FLS_ELEVATIONS_DEG = (-8.0, 0.0, 8.0)
"""Elevations of the forward-looking sonar's rows of beams, deg (a 16 deg vertical span)."""


def _fls_beams(paper: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """A forward-looking multibeam sonar: the fan of ``FLS_AZIMUTHS_DEG`` x
    ``FLS_ELEVATIONS_DEG`` (75 beams; a REMUS-class vehicle's FLS spans about 90-130 deg
    horizontally and 15-20 deg vertically), plus the paper's oblique beams (those of
    ``paper`` not looking straight ahead), so the seabed is watched as before.

    The explicit ``[[sensor.beams]]`` form of ``[sensor] model = "fls"`` (which the
    generators write since it is a sensor kind; the tests check the two are the same
    beams and fly the same runs)."""
    fan = [
        {"azimuth_deg": a, "elevation_deg": e}
        for e in FLS_ELEVATIONS_DEG
        for a in FLS_AZIMUTHS_DEG
    ]
    oblique = [dict(b) for b in paper if float(b.get("elevation_deg", 0.0)) != 0.0]
    return oblique + fan


# --------------------------------------------------------------------------------------
# geometry helpers
# --------------------------------------------------------------------------------------


def _r(x: Any) -> Any:
    """Round to mm, as plain floats / nested lists."""
    if isinstance(x, np.ndarray):
        return _r(x.tolist())
    if isinstance(x, list | tuple):
        return [_r(v) for v in x]
    return round(float(x), _DECIMALS)


def _seabed(p: Mapping[str, Any]) -> dict[str, Any]:
    """A flat seabed at ``-seabed_depth`` (a 2 x 2 heightfield: the edges extend)."""
    z = -p["seabed_depth"]
    return {
        "type": "heightfield",
        "origin": [-100.0, -100.0],
        "spacing": _r(p["distance"] + 200.0),
        "heights": [[z, z], [z, z]],
    }


_FREE_RADIUS_HELP = (
    "no obstacle within this horizontal distance of the start or the goal, m (room to "
    "manoeuvre: a vehicle that starts at cruise speed, or must turn into the goal, needs "
    "about one turning radius); > 0 measures the whole keep-out in plan, and the obstacle "
    "count is unchanged (denser outside the free discs)"
)


def _keepout(p: Mapping[str, Any], dimension: int) -> tuple[np.ndarray, float]:
    """(start and goal (2, D), extra clearance) for rejection sampling of obstacles: the
    vehicle radius plus ``margin``, or ``free_radius`` where a generator has it and it is
    larger (measured horizontally by the builders that place obstacles in plan)."""
    start, goal = _endpoints(dimension, p)
    radius = _radius(p, dimension)
    return np.array([start, goal]), max(radius + p["margin"], p.get("free_radius", 0.0))


def _box3(p: Mapping[str, Any], width: float) -> tuple[np.ndarray, np.ndarray]:
    """Route-check box of a 3D world: around the track, seabed to below the surface."""
    lo = np.array([-_PAD_3D, -(width + _PAD_3D), -p["seabed_depth"]])
    hi = np.array([p["distance"] + _PAD_3D, width + _PAD_3D, -SURFACE_CLEARANCE])
    return lo, hi


def _box2(p: Mapping[str, Any], width: float) -> tuple[np.ndarray, np.ndarray]:
    lo = np.array([-_PAD_2D, -(width + _PAD_2D)])
    hi = np.array([p["distance"] + _PAD_2D, width + _PAD_2D])
    return lo, hi


def _rot(xy: np.ndarray, yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return xy @ np.array([[c, s], [-s, c]])


def _rect(x0: float, x1: float, y0: float, y1: float) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


def _u_shape(width: float, depth: float, wall: float) -> np.ndarray:
    """A U (cup) polygon, opening towards -x at x = 0, inner width ``width``, inner depth
    ``depth``, wall thickness ``wall``; counter-clockwise."""
    a, b = width / 2.0, width / 2.0 + wall
    return np.array(
        [
            [0, -b],
            [depth + wall, -b],
            [depth + wall, b],
            [0, b],
            [0, a],
            [depth, a],
            [depth, -a],
            [0, -a],
        ],
        dtype=float,
    )


def _star_polygon(rng: np.random.Generator, n: int, size: float, irregularity: float):
    """A random simple polygon, star-shaped about the origin (sorted angles, radii > 0)."""
    step = 2.0 * math.pi / n
    angles = np.arange(n) * step + rng.uniform(-0.4, 0.4, n) * step + rng.uniform(0, 2 * math.pi)
    radii = size * (1.0 - irregularity * rng.uniform(0.0, 1.0, n))
    return np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1)


def _place(
    rng: np.random.Generator,
    n: int,
    draw: Callable[[np.random.Generator], tuple[np.ndarray, float, dict[str, Any]]],
    keep: np.ndarray,
    clearance: float,
    dims: int,
) -> list[dict[str, Any]]:
    """``n`` obstacles from ``draw`` (-> centre (D,), bounding radius, table), each at least
    ``clearance`` from the keep-out points (distance measured in the first ``dims``
    coordinates); a draw too close is redrawn (up to 20 times, then dropped)."""
    out = []
    for _ in range(n):
        for _try in range(20):
            centre, bound, table = draw(rng)
            gap = np.linalg.norm(keep[:, :dims] - centre[None, :dims], axis=1) - bound
            if np.all(gap >= clearance):
                out.append(table)
                break
    return out


# --------------------------------------------------------------------------------------
# 3D builders
# --------------------------------------------------------------------------------------


def _sphere_forest(rng: np.random.Generator, p: dict[str, Any]) -> _Plan:
    D, W, z0 = p["distance"], p["width"], -p["depth"]
    n = int(round(p["density"] * D * 2 * W))
    keep, clear = _keepout(p, 3)

    def draw(rng):
        r = rng.uniform(p["radius_min"], p["radius_max"])
        c = np.array(
            [
                rng.uniform(0, D),
                rng.uniform(-W, W),
                z0 + rng.uniform(-p["depth_spread"], p["depth_spread"]),
            ]
        )
        return c, r, {"type": "sphere", "center": _r(c), "radius": _r(r)}

    # in plan when a free radius is asked for (a sphere above or below the start is as much
    # in the way of a turn as one beside it)
    dims = 2 if p["free_radius"] > 0 else 3
    obstacles = [_seabed(p)] + _place(rng, n, draw, keep, clear, dims)
    return _Plan(obstacles, *_box3(p, W))


def _pillar_field(rng: np.random.Generator, p: dict[str, Any]) -> _Plan:
    D, W, z0 = p["distance"], p["width"], -p["depth"]
    n = int(round(p["density"] * D * 2 * W))
    keep, clear = _keepout(p, 3)
    z_min = -p["seabed_depth"] - 1.0

    def draw(rng):
        r = rng.uniform(p["radius_min"], p["radius_max"])
        c = np.array([rng.uniform(0, D), rng.uniform(-W, W)])
        top = z0 + rng.uniform(p["top_min"], p["top_max"])
        table = {
            "type": "cylinder",
            "center": _r(c),
            "radius": _r(r),
            "z_min": _r(z_min),
            "z_max": _r(max(top, z_min + 1.0)),
        }
        return c, r, table

    obstacles = [_seabed(p)] + _place(rng, n, draw, keep, clear, 2)
    return _Plan(obstacles, *_box3(p, W))


def _heightfield(xs: np.ndarray, ys: np.ndarray, H: np.ndarray) -> dict[str, Any]:
    return {
        "type": "heightfield",
        "origin": [_r(xs[0]), _r(ys[0])],
        "spacing": _r(xs[1] - xs[0]),
        "heights": _r(H),
    }


def _grid(p: dict[str, Any], half_width: float, spacing: float):
    xs = np.arange(-_PAD_3D - spacing, p["distance"] + _PAD_3D + 2 * spacing, spacing)
    ny = int(math.ceil((half_width + _PAD_3D + spacing) / spacing))
    ys = np.arange(-ny, ny + 1) * spacing
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    return xs, ys, X, Y


def _smooth_noise(rng: np.random.Generator, shape: tuple[int, int], amplitude: float):
    """Random bumps of about ``amplitude`` m: white noise smoothed by a 3 x 3 box, twice."""
    if amplitude <= 0:
        return np.zeros(shape)
    z = rng.normal(0.0, 1.0, shape)
    for _ in range(2):
        pad = np.pad(z, 1, mode="edge")
        z = sum(pad[i : i + shape[0], j : j + shape[1]] for i in range(3) for j in range(3)) / 9
    return amplitude * z / max(float(z.std()), 1e-12)


def _seabed_ridges(rng: np.random.Generator, p: dict[str, Any]) -> _Plan:
    D, W, z0 = p["distance"], p["width"], -p["depth"]
    base = -p["seabed_depth"]
    xs, ys, X, Y = _grid(p, W, p["spacing"])
    H = np.full(X.shape, base) + _smooth_noise(rng, X.shape, p["roughness"])
    n = p["n_ridges"]
    # Ridge crossings of the track, spread over the middle of the run (never near its ends).
    slots = (np.arange(n) + rng.uniform(0.2, 0.8, n)) / n
    xc = D * (0.25 + 0.5 * slots)
    for i in range(n):
        yaw = math.radians(rng.uniform(-p["max_yaw_deg"], p["max_yaw_deg"]))
        crest = z0 + rng.uniform(p["crest_min"], p["crest_max"])
        across = (X - xc[i]) * math.cos(yaw) + Y * math.sin(yaw)  # distance from the crest line
        along = -(X - xc[i]) * math.sin(yaw) + Y * math.cos(yaw)
        # Saddles: the crest dips by up to `saddle` of its height along the ridge.
        phase = rng.uniform(0, 2 * math.pi)
        dip = 1.0 - p["saddle"] * 0.5 * (
            1.0 + np.cos(2 * math.pi * along / p["saddle_length"] + phase)
        )
        ridge = base + (crest - base) * dip * np.exp(-((across / p["ridge_width"]) ** 2))
        H = np.maximum(H, ridge)
    H = np.minimum(H, -SURFACE_CLEARANCE - 2.0)
    return _Plan([_heightfield(xs, ys, H)], *_box3(p, W))


def _seabed_canyon(rng: np.random.Generator, p: dict[str, Any]) -> _Plan:
    D, z0 = p["distance"], -p["depth"]
    floor = -p["seabed_depth"]
    rim = min(z0 + p["rim_above"], -SURFACE_CLEARANCE - 2.0)
    amp = rng.uniform(p["amplitude_min"], p["amplitude_max"]) * rng.choice([-1.0, 1.0])
    bends = int(rng.integers(1, p["max_bends"] + 1))
    half = p["canyon_width"] / 2.0
    W = abs(amp) + half + p["wall_width"] + 10.0
    xs, ys, X, Y = _grid(p, W, p["spacing"])
    xc = np.clip(X, 0.0, D)
    centre = amp * np.sin(math.pi * bends * xc / D)  # 0 at the start and at the goal
    off = (np.abs(Y - centre) - half) / p["wall_width"]
    s = np.clip(off, 0.0, 1.0)
    H = floor + (rim - floor) * s * s * (3.0 - 2.0 * s)  # smoothstep walls
    H = H + _smooth_noise(rng, X.shape, p["roughness"]) * (s > 0)
    return _Plan([_heightfield(xs, ys, H)], *_box3(p, W))


def _trap_3d(rng: np.random.Generator, p: dict[str, Any]) -> _Plan:
    D, z0 = p["distance"], -p["depth"]
    width = rng.uniform(p["width_min"], p["width_max"])
    depth = rng.uniform(p["depth_min"], p["depth_max"])
    yaw = math.radians(rng.uniform(-p["max_yaw_deg"], p["max_yaw_deg"]))
    cx = D * rng.uniform(0.4, 0.6)
    cy = rng.uniform(-p["max_offset"], p["max_offset"])
    U = _u_shape(width, depth, p["wall"]) - np.array([(depth + p["wall"]) / 2.0, 0.0])
    V = _rot(U, yaw) + np.array([cx, cy])
    top = z0 + rng.uniform(p["height_min"], p["height_max"])
    z_min = -p["seabed_depth"] - 1.0
    trap = {"type": "prism", "vertices": _r(V), "z_min": _r(z_min), "z_max": _r(top)}
    W = width / 2.0 + p["wall"] + depth + p["max_offset"]
    return _Plan([_seabed(p), trap], *_box3(p, W))


def _corridor_walls(rng: np.random.Generator, p: dict[str, Any]) -> tuple[list[np.ndarray], float]:
    """Footprints of the corridor walls and baffles (rectangles), and the half-width."""
    D, t = p["distance"], p["wall"]
    width = rng.uniform(p["width_min"], p["width_max"])
    x0, x1 = D * p["start_fraction"], D * p["end_fraction"]
    a = width / 2.0
    rects = [_rect(x0, x1, a, a + t), _rect(x0, x1, -a - t, -a)]
    n = p["n_baffles"]
    if n:
        xs = x0 + (x1 - x0) * (np.arange(n) + 0.5 + rng.uniform(-0.2, 0.2, n)) / n
        side = rng.choice([-1.0, 1.0])
        for i in range(n):
            reach = width * rng.uniform(p["blockage_min"], p["blockage_max"])
            sgn = side * (-1.0) ** i
            y_wall, y_tip = sgn * a, sgn * (a - reach)
            rects.append(
                _rect(xs[i] - t / 2, xs[i] + t / 2, min(y_wall, y_tip), max(y_wall, y_tip))
            )
    return rects, a + t


def _corridor_3d(rng: np.random.Generator, p: dict[str, Any]) -> _Plan:
    rects, half = _corridor_walls(rng, p)
    z_min, top = -p["seabed_depth"] - 1.0, -p["depth"] + p["wall_top"]
    obstacles = [_seabed(p)] + [
        {"type": "prism", "vertices": _r(R), "z_min": _r(z_min), "z_max": _r(top)} for R in rects
    ]
    return _Plan(obstacles, *_box3(p, half + 10.0))


def _symmetric_3d(rng: np.random.Generator, p: dict[str, Any]) -> _Plan:
    D, z0 = p["distance"], -p["depth"]
    shape = p["shape"]
    if shape == "random":
        shape = str(rng.choice(["sphere", "cylinder", "box"]))
    size = rng.uniform(p["size_min"], p["size_max"])
    x = _r(D * rng.uniform(0.35, 0.65))
    z_min = -p["seabed_depth"] - 1.0
    if shape == "sphere":
        ob = {"type": "sphere", "center": [x, 0.0, z0], "radius": _r(size)}
    elif shape == "cylinder":
        ob = {
            "type": "cylinder",
            "center": [x, 0.0],
            "radius": _r(size),
            "z_min": _r(z_min),
            "z_max": _r(z0 + p["top_above"]),
        }
    else:
        s = _r(size)
        ob = {
            "type": "box",
            "min": [x - s, -s, _r(z_min)],
            "max": [x + s, s, _r(z0 + p["top_above"])],
        }
    return _Plan([_seabed(p), ob], *_box3(p, p["size_max"] + 10.0))


WALL_FAMILIES = ("across", "low", "goal")
"""The worlds of the ``wall_3d`` generator: a long wall across the track at an angle
(around one of its ends), a low wall across the whole area (over it), a rock just before
the goal (around it, then turn into the goal)."""


def _segment_gap(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance (m, in plan) from each of ``points`` (N, 2) to the segment ``a``-``b``."""
    ab = b - a
    t = np.clip(((points - a) @ ab) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * ab), axis=1)


def _wall_3d(rng: np.random.Generator, p: dict[str, Any]) -> _Plan:
    """One of :data:`WALL_FAMILIES` (``family``, or drawn per seed for ``"random"``).

    * ``across``: a prism wall ``thickness`` thick and ``length_min``-``length_max`` long,
      its centre ``position_min``-``position_max`` of the way to the goal and up to
      ``max_offset`` off the track, turned up to ``max_yaw_deg`` from across-track, from
      the seabed to ``wall_top`` above the cruise depth (default: out of the water), so
      the way is round one of its ends;
    * ``low``: the same wall, long enough to cross the whole area (twice the distance
      plus 400 m), with its top ``low_top_min``-``low_top_max`` above the cruise depth:
      the way is over it;
    * ``goal``: a rock (a cylinder from the seabed to ``rock_top`` above the cruise depth)
      of radius ``rock_radius_min``-``rock_radius_max`` whose centre is
      ``rock_gap_min``-``rock_gap_max`` before the goal on the track (up to
      ``rock_offset`` off it): the goal is just behind it.

    Walls keep ``free_radius`` (in plan) from the start and the goal, the rock from the
    start (a wall draw that does not is redrawn, up to 20 times, then the world is
    rejected and drawn again).
    """
    D, z0 = p["distance"], -p["depth"]
    family = p["family"]
    if family == "random":
        family = str(rng.choice(list(WALL_FAMILIES)))
    z_min = -p["seabed_depth"] - 1.0
    keep = np.array([[0.0, 0.0], [D, 0.0]])
    if family == "goal":
        gap = rng.uniform(p["rock_gap_min"], p["rock_gap_max"])
        size = rng.uniform(p["rock_radius_min"], p["rock_radius_max"])
        off = rng.uniform(-p["rock_offset"], p["rock_offset"])
        rock = {"type": "cylinder", "center": [_r(D - gap), _r(off)], "radius": _r(size),
                "z_min": _r(z_min), "z_max": _r(z0 + p["rock_top"])}
        return _Plan([_seabed(p), rock], *_box3(p, size + abs(off) + 10.0))
    t = p["thickness"]
    for _ in range(20):
        yaw = math.radians(rng.uniform(-p["max_yaw_deg"], p["max_yaw_deg"]))
        cx = D * rng.uniform(p["position_min"], p["position_max"])
        if family == "across":
            length = rng.uniform(p["length_min"], p["length_max"])
            cy = rng.uniform(-p["max_offset"], p["max_offset"])
            top = z0 + p["wall_top"]
        else:
            length, cy = 2.0 * D + 400.0, 0.0
            top = z0 + rng.uniform(p["low_top_min"], p["low_top_max"])
        # the wall's centre line runs along its own y axis, turned by yaw from across-track
        half = 0.5 * length * np.array([-math.sin(yaw), math.cos(yaw)])
        centre = np.array([cx, cy])
        gap = _segment_gap(keep, centre - half, centre + half) - 0.5 * t
        if np.all(gap >= max(p["free_radius"], p["margin"] + 0.5)):
            break
    else:
        return _Plan([_seabed(p)], np.zeros(3), np.zeros(3))  # rejected: drawn again
    V = _rot(_rect(-0.5 * t, 0.5 * t, -0.5 * length, 0.5 * length), yaw) + centre
    wall = {"type": "prism", "vertices": _r(V), "z_min": _r(z_min), "z_max": _r(top)}
    span = abs(cy) + 0.5 * length + t + 5.0 if family == "across" else p["width"]
    return _Plan([_seabed(p), wall], *_box3(p, span))


def _wall_check(p: Mapping[str, Any]) -> list[tuple[str, str]]:
    out = _ranges(("position_min", "position_max"), ("length_min", "length_max"),
                  ("low_top_min", "low_top_max"), ("rock_gap_min", "rock_gap_max"),
                  ("rock_radius_min", "rock_radius_max"))(p)
    if p["low_top_max"] > p["depth"] - SURFACE_CLEARANCE - 2.0:
        out.append(("low_top_max", f"low_top_max ({p['low_top_max']:g}) must be <= depth - "
                                   f"{SURFACE_CLEARANCE + 2.0:g} ({p['depth'] - 3.0:g}): "
                                   "the low wall must leave water to pass over it"))
    need = p["rock_radius_max"] + p["rock_offset"] + p["margin"] + 1.0
    if p["rock_gap_min"] < need:
        out.append(("rock_gap_min", f"rock_gap_min ({p['rock_gap_min']:g}) must be >= "
                                    f"rock_radius_max + rock_offset + margin + 1 ({need:g}): "
                                    "the goal must be clear of the rock"))
    return out


# --------------------------------------------------------------------------------------
# 2D builders
# --------------------------------------------------------------------------------------


def _random_circles(rng: np.random.Generator, p: dict[str, Any]) -> _Plan:
    D, W = p["distance"], p["width"]
    n = int(round(p["density"] * D * 2 * W))
    keep, clear = _keepout(p, 2)

    def draw(rng):
        r = rng.uniform(p["radius_min"], p["radius_max"])
        c = np.array([rng.uniform(0, D), rng.uniform(-W, W)])
        return c, r, {"type": "circle", "center": _r(c), "radius": _r(r)}

    return _Plan(_place(rng, n, draw, keep, clear, 2), *_box2(p, W))


def _random_polygons(rng: np.random.Generator, p: dict[str, Any]) -> _Plan:
    D, W = p["distance"], p["width"]
    n = int(round(p["density"] * D * 2 * W))
    keep, clear = _keepout(p, 2)

    def draw(rng):
        k = int(rng.integers(p["vertices_min"], p["vertices_max"] + 1))
        size = rng.uniform(p["size_min"], p["size_max"])
        c = np.array([rng.uniform(0, D), rng.uniform(-W, W)])
        V = _star_polygon(rng, k, size, p["irregularity"]) + c
        return c, size, {"type": "polygon", "vertices": _r(V)}

    return _Plan(_place(rng, n, draw, keep, clear, 2), *_box2(p, W))


def _trap_2d(rng: np.random.Generator, p: dict[str, Any]) -> _Plan:
    D = p["distance"]
    width = rng.uniform(p["width_min"], p["width_max"])
    depth = rng.uniform(p["depth_min"], p["depth_max"])
    yaw = math.radians(rng.uniform(-p["max_yaw_deg"], p["max_yaw_deg"]))
    cx = D * rng.uniform(0.4, 0.6)
    cy = rng.uniform(-p["max_offset"], p["max_offset"])
    U = _u_shape(width, depth, p["wall"]) - np.array([(depth + p["wall"]) / 2.0, 0.0])
    V = _rot(U, yaw) + np.array([cx, cy])
    W = width / 2.0 + p["wall"] + depth + p["max_offset"]
    return _Plan([{"type": "polygon", "vertices": _r(V)}], *_box2(p, W))


def _corridor_2d(rng: np.random.Generator, p: dict[str, Any]) -> _Plan:
    rects, half = _corridor_walls(rng, p)
    return _Plan([{"type": "polygon", "vertices": _r(R)} for R in rects], *_box2(p, half + 3.0))


def _symmetric_2d(rng: np.random.Generator, p: dict[str, Any]) -> _Plan:
    D = p["distance"]
    shape = p["shape"]
    if shape == "random":
        shape = str(rng.choice(["circle", "square", "diamond"]))
    size = _r(rng.uniform(p["size_min"], p["size_max"]))
    x = _r(D * rng.uniform(0.35, 0.65))
    if shape == "circle":
        ob = {"type": "circle", "center": [x, 0.0], "radius": size}
    elif shape == "square":
        ob = {
            "type": "polygon",
            "vertices": [[x - size, -size], [x + size, -size], [x + size, size], [x - size, size]],
        }
    else:  # a diamond: a vertex pointing at the start, symmetric about the line
        ob = {
            "type": "polygon",
            "vertices": [[x - size, 0.0], [x, -size], [x + size, 0.0], [x, size]],
        }
    return _Plan([ob], *_box2(p, p["size_max"] + 4.0))


# --------------------------------------------------------------------------------------
# the registry
# --------------------------------------------------------------------------------------


def _with(common: dict[str, Param], **params: Param) -> dict[str, Param]:
    out = dict(common)
    out.update(params)
    return out


def _ranges(*pairs: tuple[str, str]) -> Callable[[Mapping[str, Any]], list[tuple[str, str]]]:
    def check(p: Mapping[str, Any]) -> list[tuple[str, str]]:
        out: list[tuple[str, str]] = []
        for low, high in pairs:
            out += _range_problem(p, low, high)
        return out

    return check


def _corridor_check(p: Mapping[str, Any]) -> list[tuple[str, str]]:
    out = _ranges(("width_min", "width_max"), ("blockage_min", "blockage_max"))(p)
    if p["start_fraction"] >= p["end_fraction"]:
        out.append(("end_fraction", "end_fraction must be > start_fraction"))
    return out


_G: list[Generator] = [
    Generator(
        "sphere_forest",
        "3D: random spheres around the cruise depth over a flat seabed (AUV, beams sonar)",
        3,
        _with(
            _COMMON_3D,
            density=_nonneg(0.002, "spheres per m^2 of the forest's plan area"),
            radius_min=_positive(2.0, "smallest sphere radius, m"),
            radius_max=_positive(6.0, "largest sphere radius, m"),
            width=_positive(40.0, "half-width of the forest across the track, m"),
            depth_spread=_nonneg(10.0, "sphere centres within this of the cruise depth, m"),
            free_radius=_nonneg(0.0, _FREE_RADIUS_HELP),
        ),
        _sphere_forest,
        _ranges(("radius_min", "radius_max")),
    ),
    Generator(
        "pillar_field",
        "3D: vertical cylinders from the seabed, some passable over, most around (AUV)",
        3,
        _with(
            _COMMON_3D,
            density=_nonneg(0.0015, "pillars per m^2 of the field's plan area"),
            radius_min=_positive(2.0, "smallest pillar radius, m"),
            radius_max=_positive(5.0, "largest pillar radius, m"),
            width=_positive(40.0, "half-width of the field across the track, m"),
            top_min=Param(5.0, "lowest pillar top, m above the cruise depth"),
            top_max=Param(45.0, "highest pillar top, m above the cruise depth"),
            free_radius=_nonneg(0.0, _FREE_RADIUS_HELP),
        ),
        _pillar_field,
        _ranges(("radius_min", "radius_max"), ("top_min", "top_max")),
    ),
    Generator(
        "seabed_ridges",
        "3D: a rough seabed with ridges across the track, crests near the cruise depth",
        3,
        _with(
            _COMMON_3D,
            n_ridges=Param(2, "number of ridges across the track", kind=int, lo=1, hi=10),
            crest_min=Param(-5.0, "lowest crest, m above the cruise depth"),
            crest_max=Param(12.0, "highest crest, m above the cruise depth"),
            ridge_width=_positive(8.0, "width scale of a ridge's (Gaussian) profile, m"),
            max_yaw_deg=Param(
                30.0, "ridge direction within this of across-track, deg", lo=0.0, hi=80.0
            ),
            saddle=_fraction(0.4, "depth of saddles along a crest, fraction of its height"),
            saddle_length=_positive(80.0, "distance between saddles along a crest, m"),
            roughness=_nonneg(1.0, "standard deviation of the seabed bumps, m"),
            width=_positive(60.0, "half-width of the seabed area across the track, m"),
            spacing=Param(5.0, "heightfield grid spacing, m", lo=1.0),
        ),
        _seabed_ridges,
        _ranges(("crest_min", "crest_max")),
    ),
    Generator(
        "seabed_canyon",
        "3D: a meandering canyon cut into a plateau above the cruise depth (AUV inside it)",
        3,
        _with(
            _COMMON_3D,
            canyon_width=Param(24.0, "width of the canyon floor, m", lo=4.0),
            wall_width=_positive(12.0, "horizontal width of each canyon wall, m"),
            rim_above=_positive(10.0, "plateau (rim) height above the cruise depth, m"),
            amplitude_min=_nonneg(5.0, "smallest lateral meander amplitude, m"),
            amplitude_max=_nonneg(25.0, "largest lateral meander amplitude, m"),
            max_bends=Param(2, "most half-waves of the meander", kind=int, lo=1, hi=6),
            roughness=_nonneg(0.5, "standard deviation of the wall bumps, m"),
            spacing=Param(5.0, "heightfield grid spacing, m", lo=1.0),
        ),
        _seabed_canyon,
        _ranges(("amplitude_min", "amplitude_max")),
    ),
    Generator(
        "u_trap_3d",
        "3D: a U-shaped wall (prism) open towards the start on the track (AUV)",
        3,
        _with(
            _COMMON_3D,
            distance=Param(200.0, "start-goal distance, m", lo=60.0),
            width_min=_positive(30.0, "smallest inner width of the U, m"),
            width_max=_positive(50.0, "largest inner width of the U, m"),
            depth_min=_positive(20.0, "smallest inner depth of the U, m"),
            depth_max=_positive(35.0, "largest inner depth of the U, m"),
            wall=_positive(3.0, "wall thickness, m"),
            height_min=Param(5.0, "lowest wall top, m above the cruise depth"),
            height_max=Param(15.0, "highest wall top, m above the cruise depth"),
            max_yaw_deg=Param(15.0, "rotation of the U, deg", lo=0.0, hi=90.0),
            max_offset=_nonneg(5.0, "lateral offset of the U from the track, m"),
        ),
        _trap_3d,
        _ranges(
            ("width_min", "width_max"), ("depth_min", "depth_max"), ("height_min", "height_max")
        ),
    ),
    Generator(
        "corridor_3d",
        "3D: a corridor of walls along the track with baffles from alternate sides (AUV)",
        3,
        _with(
            _COMMON_3D,
            distance=Param(200.0, "start-goal distance, m", lo=60.0),
            width_min=_positive(20.0, "narrowest corridor width, m"),
            width_max=_positive(30.0, "widest corridor width, m"),
            wall=_positive(2.0, "wall and baffle thickness, m"),
            n_baffles=Param(2, "baffles inside the corridor", kind=int, lo=0, hi=10),
            blockage_min=_fraction(0.3, "smallest baffle reach, fraction of the width"),
            blockage_max=_fraction(0.5, "largest baffle reach, fraction of the width"),
            start_fraction=_fraction(0.2, "corridor entrance, fraction of the distance"),
            end_fraction=_fraction(0.8, "corridor exit, fraction of the distance"),
            wall_top=Param(45.0, "wall top, m above the cruise depth (>= depth: to the surface)"),
        ),
        _corridor_3d,
        _corridor_check,
    ),
    Generator(
        "symmetric_3d",
        "3D: one sphere, pillar or box centred exactly on the start-goal line (AUV)",
        3,
        _with(
            _COMMON_3D,
            shape=Param(
                "random",
                "obstacle shape",
                kind=str,
                choices=("random", "sphere", "cylinder", "box"),
            ),
            size_min=_positive(6.0, "smallest radius / half-size, m"),
            size_max=_positive(12.0, "largest radius / half-size, m"),
            top_above=Param(45.0, "top of a pillar or box, m above the cruise depth"),
        ),
        _symmetric_3d,
        _ranges(("size_min", "size_max")),
    ),
    Generator(
        "wall_3d",
        "3D: a long wall across the track at an angle, a low wall to pass over, or a rock "
        "just before the goal (AUV)",
        3,
        _with(
            _COMMON_3D,
            family=Param(
                "random",
                'world: "across" (round a long wall), "low" (over a low wall), "goal" (a rock '
                'just before the goal) or "random" (one of them per seed)',
                kind=str,
                choices=("random", *WALL_FAMILIES),
            ),
            position_min=_fraction(0.35, "nearest wall centre, fraction of the distance"),
            position_max=_fraction(0.65, "farthest wall centre, fraction of the distance"),
            max_yaw_deg=Param(40.0, "wall turned up to this from across-track, deg",
                              lo=0.0, hi=70.0),
            length_min=Param(60.0, "shortest long wall, m", lo=5.0, hi=2000.0),
            length_max=Param(120.0, "longest long wall, m", lo=5.0, hi=2000.0),
            max_offset=Param(20.0, "wall centre up to this off the track (across), m",
                             lo=0.0, hi=500.0),
            thickness=Param(2.0, "wall thickness, m", lo=0.5, hi=50.0),
            wall_top=Param(45.0, "top of the long wall, m above the cruise depth (>= depth: "
                                 "out of the water)", lo=1.0, hi=1000.0),
            low_top_min=Param(3.0, "lowest top of the low wall, m above the cruise depth",
                              lo=0.0, hi=1000.0),
            low_top_max=Param(8.0, "highest top of the low wall, m above the cruise depth",
                              lo=0.0, hi=1000.0),
            width=Param(60.0, "half-width of the route check across the track (low), m",
                        lo=10.0, hi=1000.0),
            rock_gap_min=Param(12.0, "nearest rock centre before the goal, m", lo=1.0,
                               hi=1000.0),
            rock_gap_max=Param(25.0, "farthest rock centre before the goal, m", lo=1.0,
                               hi=1000.0),
            rock_radius_min=Param(3.0, "smallest rock radius, m", lo=0.5, hi=100.0),
            rock_radius_max=Param(6.0, "largest rock radius, m", lo=0.5, hi=100.0),
            rock_offset=Param(3.0, "rock centre up to this off the track, m", lo=0.0,
                              hi=100.0),
            rock_top=Param(45.0, "rock top, m above the cruise depth", lo=1.0, hi=1000.0),
            free_radius=Param(21.0, "no wall within this (in plan) of the start or the goal, "
                                    "no rock of the start, m (one turning radius)",
                              lo=0.0, hi=1000.0),
        ),
        _wall_3d,
        _wall_check,
    ),
    Generator(
        "random_circles",
        "2D: random circles between start and goal (point robot, all-round sensor)",
        2,
        _with(
            _COMMON_2D,
            density=_nonneg(0.02, "circles per m^2 of the cluttered area"),
            radius_min=_positive(0.5, "smallest circle radius, m"),
            radius_max=_positive(2.0, "largest circle radius, m"),
            width=_positive(10.0, "half-width of the cluttered area across the track, m"),
        ),
        _random_circles,
        _ranges(("radius_min", "radius_max")),
    ),
    Generator(
        "random_polygons",
        "2D: random star-shaped polygons between start and goal (point robot)",
        2,
        _with(
            _COMMON_2D,
            density=_nonneg(0.015, "polygons per m^2 of the cluttered area"),
            size_min=_positive(0.8, "smallest circumradius, m"),
            size_max=_positive(2.5, "largest circumradius, m"),
            vertices_min=Param(3, "fewest vertices", kind=int, lo=3, hi=32),
            vertices_max=Param(7, "most vertices", kind=int, lo=3, hi=32),
            irregularity=Param(0.5, "radius jitter, fraction of the size", lo=0.0, hi=0.9),
            width=_positive(10.0, "half-width of the cluttered area across the track, m"),
        ),
        _random_polygons,
        _ranges(("size_min", "size_max"), ("vertices_min", "vertices_max")),
    ),
    Generator(
        "u_trap_2d",
        "2D: a U-shaped polygon open towards the start on the track (point robot)",
        2,
        _with(
            _COMMON_2D,
            width_min=_positive(4.0, "smallest inner width of the U, m"),
            width_max=_positive(8.0, "largest inner width of the U, m"),
            depth_min=_positive(3.0, "smallest inner depth of the U, m"),
            depth_max=_positive(6.0, "largest inner depth of the U, m"),
            wall=_positive(0.5, "wall thickness, m"),
            max_yaw_deg=Param(15.0, "rotation of the U, deg", lo=0.0, hi=90.0),
            max_offset=_nonneg(1.0, "lateral offset of the U from the track, m"),
        ),
        _trap_2d,
        _ranges(("width_min", "width_max"), ("depth_min", "depth_max")),
    ),
    Generator(
        "corridor_2d",
        "2D: a corridor along the track with baffles from alternate sides (point robot)",
        2,
        _with(
            _COMMON_2D,
            width_min=_positive(3.0, "narrowest corridor width, m"),
            width_max=_positive(5.0, "widest corridor width, m"),
            wall=_positive(0.4, "wall and baffle thickness, m"),
            n_baffles=Param(3, "baffles inside the corridor", kind=int, lo=0, hi=20),
            blockage_min=_fraction(0.3, "smallest baffle reach, fraction of the width"),
            blockage_max=_fraction(0.55, "largest baffle reach, fraction of the width"),
            start_fraction=_fraction(0.2, "corridor entrance, fraction of the distance"),
            end_fraction=_fraction(0.8, "corridor exit, fraction of the distance"),
        ),
        _corridor_2d,
        _corridor_check,
    ),
    Generator(
        "symmetric_2d",
        "2D: one circle, square or diamond centred exactly on the start-goal line",
        2,
        _with(
            _COMMON_2D,
            shape=Param(
                "random",
                "obstacle shape",
                kind=str,
                choices=("random", "circle", "square", "diamond"),
            ),
            size_min=_positive(1.5, "smallest radius / half-size, m"),
            size_max=_positive(4.0, "largest radius / half-size, m"),
        ),
        _symmetric_2d,
        _ranges(("size_min", "size_max")),
    ),
]

GENERATORS: dict[str, Generator] = {g.name: g for g in _G}
"""Generator name → :class:`Generator` (callable: ``GENERATORS[name](seed, **params)``)."""


def generator_descriptions() -> dict[str, str]:
    """Generator name → one-line description."""
    return {name: g.description for name, g in GENERATORS.items()}


def generate(name: str, seed: int = 0, **params: Any):
    """The scenario of generator ``name`` for ``seed`` and ``params``.

    Raises:
        ConfigError: unknown generator (with a suggestion), unknown or bad parameter, or
            no acceptable world within :data:`MAX_ATTEMPTS` draws.
    """
    gen = GENERATORS.get(name)
    if gen is None:
        close = difflib.get_close_matches(name, list(GENERATORS), n=1, cutoff=0.6)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ConfigError(
            f"generator: unknown generator {name!r}{hint} (valid: {', '.join(GENERATORS)})"
        )
    return gen(seed, **params)
