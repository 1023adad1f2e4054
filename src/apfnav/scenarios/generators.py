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
:data:`FLS_ELEVATIONS_DEG`), keeping its oblique beams and range, and puts the parameter
set of that vehicle, :data:`FLS_CONTROLLER`, on top of the AUV's ``[controller]`` table
(a suite's controller overrides still come last). The run's ``duration`` is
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
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from apfnav.control.presets import preset_difference
from apfnav.errors import ConfigError
from apfnav.scenarios import bounds as lim
from apfnav.scenarios.loader import load_scenario
from apfnav.scenarios.schema import Scenario

__all__ = [
    "FLS_AZIMUTHS_DEG",
    "FLS_CONTROLLER",
    "FLS_ELEVATIONS_DEG",
    "GENERATORS",
    "MAX_ATTEMPTS",
    "SURFACE_CLEARANCE",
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

    ``kind`` is ``float`` (an int is accepted), ``int`` or ``str`` (one of ``choices``);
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
}

_COMMON_2D: dict[str, Param] = {
    "distance": Param(40.0, "start-goal distance, m", lo=5.0),
    "margin": _nonneg(0.5, "clearance of start and goal beyond the vehicle radius, m"),
    "time_factor": Param(3.0, "duration = time_factor * distance / speed (capped)", lo=1.0),
    "max_duration": _positive(150.0, "cap of the run duration, s"),
    "noise_std": _nonneg(0.0, "sensor range noise standard deviation, m"),
}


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


def _check_3d(p: Mapping[str, Any]) -> list[tuple[str, str]]:
    if p["seabed_depth"] < p["depth"] + 5.0:
        return [
            (
                "seabed_depth",
                f"seabed_depth ({p['seabed_depth']:g}) must be >= depth + 5 ({p['depth'] + 5.0:g})",
            )
        ]
    return []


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
        checks = [_check_3d] if self.dimension == 3 else []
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
        speed = float(base["vehicle"]["speed"])
        radius = float(base["vehicle"].get("radius", 0.5))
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
    duration = min(p["max_duration"], p["time_factor"] * p["distance"] / speed)
    sensor = dict(base["sensor"])
    fls = p.get("sensor") == "fls"
    if fls:
        sensor["beams"] = _fls_beams(sensor["beams"])
    if p["noise_std"] > 0:
        sensor["noise_std"] = p["noise_std"]
    data: dict[str, Any] = {
        "name": f"{gen.name}-{seed}",
        "description": f"generated: {gen.name}(seed={seed}, {given})",
        "dimension": gen.dimension,
        "dt": base["dt"],
        "duration": round(max(duration, 10.0 * base["dt"]), 3),
        "controller_rate": base.get("controller_rate", 10.0),
        "start": {"position": start, "heading_deg": 0.0},
        "goal": {"position": goal, "radius": base["goal_radius"]},
        "vehicle": base["vehicle"],
        "sensor": sensor,
        "obstacles": obstacles,
    }
    for section in ("controller", "sequential"):
        if section in base:
            data[section] = base[section]
    if fls:
        data["controller"] = {**data.get("controller", {}), "preset": "auv-fls"}
    return data


FLS_AZIMUTHS_DEG = tuple(float(a) for a in range(-60, 61, 5))
"""Azimuths of the forward-looking sonar's beams, deg: a 120 deg horizontal fan every 5 deg."""
FLS_ELEVATIONS_DEG = (-8.0, 0.0, 8.0)
"""Elevations of the forward-looking sonar's rows of beams, deg (a 16 deg vertical span)."""
FLS_CONTROLLER: Mapping[str, Any] = MappingProxyType(preset_difference("auv-fls", "auv"))
"""The parameter set of the AUV with the forward-looking sonar, added to the AUV set of
``vertical-3d`` in every ``sensor = "fls"`` world: the reachable descent (paths of the
turning radius, a 0.5 m hull), on the present turn, counting progress only up to a path's
first contact, over 65 m (half a turn of the 20.8 m radius). The sonar has seen the water
those paths cross; with the three beams the same set is worse than the gradient (README,
"Experiments at scale")."""


def _fls_beams(paper: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """A forward-looking multibeam sonar: the fan of ``FLS_AZIMUTHS_DEG`` x
    ``FLS_ELEVATIONS_DEG`` (75 beams; a REMUS-class vehicle's FLS spans about 90-130 deg
    horizontally and 15-20 deg vertically), plus the paper's oblique beams (those of
    ``paper`` not looking straight ahead), so the seabed is watched as before."""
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
    radius = float(_base_cached(dimension)["vehicle"].get("radius", 0.5))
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
