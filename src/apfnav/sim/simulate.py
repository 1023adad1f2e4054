"""The fixed-step simulation loop: world -> sensor -> controller -> vehicle -> recorder.

``simulate(scenario, controller="potential", seed=0)`` runs one scenario to arrival,
collision or timeout and returns a :class:`SimResult` (metrics + trajectory). The dynamics
advance every ``scenario.dt`` seconds; the sensor and the controller run at
``scenario.controller_rate`` Hz (default 10), the command holding in between. All
randomness (sensor noise, dropouts, false returns) comes from one
``numpy.random.Generator`` seeded with ``seed``: same seed, same trajectory.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np

from apfnav.control.controller import AvoidanceController, Command
from apfnav.errors import ConfigError, InputError
from apfnav.sim import controllers as _registry
from apfnav.sim.build import make_vehicle, vehicle_hints
from apfnav.sim.identify import avoidance_distance
from apfnav.sim.metrics import compute_metrics
from apfnav.sim.sensor_build import make_sensor
from apfnav.sim.trajectory import Trajectory, TrajectoryRecorder
from apfnav.sim.vehicles._common import CompiledAdvance

__all__ = ["CONTROLLERS", "ControlRecord", "SimResult", "simulate", "make_controller",
           "make_vehicle", "make_sensor", "vehicle_hints"]

CONTROLLERS = _registry.RegistryView("description")
"""The registered controller names (see :mod:`apfnav.control.registry`), each with its
one-line description; :func:`simulate` also takes ``"package.module:factory"``."""


@dataclass(frozen=True, eq=False)
class ControlRecord:
    """What the sensor and the controller did at each of the S control steps of a run
    simulated with ``record=True`` (world frame, z up, metres, seconds), for the
    browser view (:mod:`apfnav.plots.html`). Recording changes nothing in the run.

    Attributes:
        row: (S,) trajectory row (index into :class:`~apfnav.sim.trajectory.Trajectory`)
            of each control step.
        t: (S,) time of each step, s.
        origin: (S, D) ray origin of each scan (the vehicle position), m.
        beam_ends: S arrays (R, D): the end of each ray of the scan, at its true hit or
            at the sensor's range, m.
        detections: S arrays (N, D): the scan's detection points (what the controller
            was given), m.
        stored: S arrays (M, D): the controller's stored obstacle coordinates after the
            step (its ``memory.points``), m; None when the controller exposes none.
        direction: (S, D) commanded unit direction.
        mode: (S,) controller mode after the step (``"track"``, ``"escape"``, ...).
        sensor_range: the sensor's maximum range, m.
    """

    row: np.ndarray
    t: np.ndarray
    origin: np.ndarray
    beam_ends: tuple[np.ndarray, ...]
    detections: tuple[np.ndarray, ...]
    stored: tuple[np.ndarray, ...] | None
    direction: np.ndarray
    mode: np.ndarray
    sensor_range: float

    def __len__(self) -> int:
        return int(self.row.shape[0])


class _ControlRecorder:
    """Collects a :class:`ControlRecord`: copies only, no random numbers drawn, nothing
    of the run's objects modified (the rays are cast again, without the error model)."""

    def __init__(self, sensor: Any, world: Any, ctrl: Any, dimension: int) -> None:
        self.sensor, self.world, self.dim = sensor, world, dimension
        memory = getattr(ctrl, "memory", None)
        self.memory = memory if memory is not None and hasattr(memory, "points") else None
        self.rows: list[int] = []
        self.t: list[float] = []
        self.origin: list[np.ndarray] = []
        self.ends: list[np.ndarray] = []
        self.det: list[np.ndarray] = []
        self.stored: list[np.ndarray] = []
        self.direction: list[np.ndarray] = []
        self.mode: list[str] = []

    def add(self, row: int, state: Any, det: Any, cmd: Command) -> None:
        """One control step: the scan taken at ``state`` and the command it gave."""
        pos = np.array(state.position, dtype=float)
        dirs, _ = self.sensor.ray_directions(state)
        true = self.sensor._raycast(self.world, pos, dirs, state)
        reach = np.minimum(true, self.sensor.max_range)
        self.rows.append(row)
        self.t.append(float(state.t))
        self.origin.append(pos)
        self.ends.append(pos + reach[:, None] * dirs)
        self.det.append(np.array(det.points, dtype=float))
        if self.memory is not None:
            try:  # a user's memory: anything that reads as (M, D) points, else none
                pts = np.array(self.memory.points, dtype=float).reshape(-1, self.dim)
            except (TypeError, ValueError):
                pts = np.zeros((0, self.dim))
            self.stored.append(pts)
        self.direction.append(np.array(cmd.direction, dtype=float))
        self.mode.append(str(cmd.mode))

    def freeze(self) -> ControlRecord:
        D = self.dim
        return ControlRecord(
            row=np.asarray(self.rows, dtype=np.int64), t=np.asarray(self.t, dtype=float),
            origin=np.asarray(self.origin, dtype=float).reshape(-1, D),
            beam_ends=tuple(self.ends), detections=tuple(self.det),
            stored=tuple(self.stored) if self.memory is not None else None,
            direction=np.asarray(self.direction, dtype=float).reshape(-1, D),
            mode=np.asarray(self.mode, dtype=str),
            sensor_range=float(self.sensor.max_range),
        )


@dataclass(frozen=True)
class SimResult:
    """The outcome of one run.

    Attributes:
        scenario: the :class:`~apfnav.scenarios.Scenario` that was run.
        controller: controller name.
        seed: the seed.
        outcome: ``"arrived"``, ``"collided"`` or ``"timeout"`` (truncated by duration).
        metrics: see :mod:`apfnav.sim.metrics`.
        trajectory: the recorded :class:`~apfnav.sim.trajectory.Trajectory`.
        world: the :class:`~apfnav.sim.world.World` the run took place in.
        wall_s: wall-clock seconds the run took.
        record: per control step, the beams, detections, stored coordinates and
            commanded direction (:class:`ControlRecord`); None unless simulated with
            ``record=True``.
    """

    scenario: Any
    controller: str
    seed: int
    outcome: str
    metrics: dict[str, Any]
    trajectory: Trajectory
    world: Any
    wall_s: float
    record: ControlRecord | None = None

    def plot(self, path: str | None = None, **kwargs: Any):
        """Draw the path over the world (needs the ``plot`` extra); save to ``path`` if given."""
        from apfnav.plots.paths import plot_result

        return plot_result(self, path, **kwargs)

    def to_html(self, path: Any, **kwargs: Any):
        """Write the run as one self-contained interactive HTML page (needs the ``view``
        extra, plotly); see :func:`apfnav.plots.html.write_html`. Returns the path."""
        from apfnav.plots.html import write_html

        return write_html([self], path, **kwargs)


def make_controller(name: Any, scenario: Any, overrides: dict[str, Any] | None = None,
                    vehicle: Any = None):
    """The controller ``name`` (a registered name, an entry or ``"package.module:factory"``,
    see :func:`apfnav.control.registry.resolve`) built for ``scenario``:
    ``factory(scenario, **overrides)``.

    The built-in potential controllers start from :func:`vehicle_hints` (sensor range,
    vehicle reaction distance; from ``vehicle`` when given), then the scenario's
    ``[controller]`` table, then ``overrides``; sequential operation from its
    ``[sequential]`` table, then ``overrides`` (see :mod:`apfnav.sim.controllers`).
    """
    return _registry.resolve(name).build(scenario, overrides, vehicle)


def _command(cmd: Any, dimension: int, who: str) -> Command:
    """``cmd`` as a :class:`Command` (a user's command object may carry only a
    ``direction``), its direction checked to be a finite unit vector."""
    if type(cmd) is not Command:
        d = getattr(cmd, "direction", None)
        if d is None:
            raise InputError(f"controller {who!r}: step() returned {type(cmd).__name__}, "
                             "expected an object with a 'direction'")
        speed = getattr(cmd, "speed", None)
        cmd = Command(np.asarray(d, dtype=float), str(getattr(cmd, "mode", "track")),
                      float(getattr(cmd, "w_d", math.nan)),
                      int(getattr(cmd, "memory_size", 0)), int(getattr(cmd, "escapes", 0)),
                      1.0 if speed is None else float(speed))
    d = cmd.direction
    if type(d) is not np.ndarray:  # a user's Command with a list, say
        d = np.asarray(d, dtype=float)
        cmd = Command(d, cmd.mode, cmd.w_d, cmd.memory_size, cmd.escapes, cmd.speed)
    if d.shape != (dimension,) or not abs(float(d @ d) - 1.0) <= 1e-6:
        raise InputError(f"controller {who!r}: expected a finite unit direction of shape "
                         f"({dimension},), got {np.asarray(d).tolist()}")
    return cmd


def simulate(
    scenario: Any,
    controller: Any = "potential",
    seed: int = 0,
    *,
    overrides: dict[str, Any] | None = None,
    record_hits: bool = True,
    record: bool = False,
    record_every: int = 1,
) -> SimResult:
    """Run ``scenario`` with ``controller`` until arrival, collision or timeout.

    Args:
        scenario: a :class:`~apfnav.scenarios.Scenario` (:func:`apfnav.simulate`, in
            :mod:`apfnav.scenarios.run`, also takes a built-in name or a TOML path).
        controller: a registered name (``"potential"``, ``"plain"``, ``"sequential"``,
            see :data:`CONTROLLERS`), a :class:`~apfnav.control.registry.ControllerEntry`,
            ``"package.module:factory"`` (called as ``factory(scenario, **overrides)``),
            or a controller object (``reset()`` is called first; its ``name`` attribute,
            else its class name, names it in the result).
        seed: seed of the sensor's randomness (an int >= 0).
        overrides: controller parameter overrides on top of the scenario's (the
            factory's keyword parameters); not with a controller object.
        record_hits: keep every detection point in the trajectory (for plots).
        record: also keep, per control step, the rays, the scan's detections, the
            controller's stored coordinates and the commanded direction
            (:attr:`SimResult.record`, for :meth:`SimResult.to_html`); the run itself is
            the same bit for bit.
        record_every: keep every ``record_every``-th control step's row of the
            trajectory (an integer >= 1; 1: every dynamics step), plus the first and
            last rows and every row where the controller's mode or escape count changes
            (:class:`~apfnav.sim.trajectory.TrajectoryRecorder`); for long runs. The run
            and its metrics are the same bit for bit (computed from every step);
            ``hit_rows`` and ``record.row`` then index the kept rows.
    """
    if not hasattr(scenario, "build_world"):  # a name or a path: loading is a layer above
        raise ConfigError(
            f"scenario: expected a Scenario (apfnav.simulate also takes a built-in name or "
            f"a TOML path), got {scenario!r}"
        )
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ConfigError(f"seed: expected an integer >= 0, got {seed!r}")
    if (isinstance(record_every, bool) or not isinstance(record_every, int | np.integer)
            or not 1 <= record_every <= _MAX_RECORD_EVERY):
        raise ConfigError(f"record_every: expected an integer in [1, {_MAX_RECORD_EVERY}] "
                          f"(control steps between recorded rows), got {record_every!r}")
    wall0 = time.perf_counter()
    rng = np.random.default_rng(int(seed))
    world = scenario.build_world()
    vehicle = make_vehicle(scenario)
    if isinstance(controller, str | _registry.ControllerEntry):
        entry = _registry.resolve(controller)
        name, count_escapes = entry.name, entry.escapes
        ctrl = entry.build(scenario, overrides, vehicle)
    else:
        if overrides:
            raise ConfigError("overrides: expected none with a controller object (give "
                              "the controller its parameters when constructing it)")
        ctrl = controller
        name = str(getattr(ctrl, "name", type(ctrl).__name__))
        count_escapes = bool(getattr(ctrl, "counts_escapes", False))
        ctrl.reset()
    dim = int(scenario.dimension)
    # sensor faults ([sensor] dead_beams, a with_faults variant) and navigation drift
    # ([navigation] drift): the controller may be handed the dead-reckoned pose
    from apfnav.sim.navigation import equip
    sensor, ctrl = equip(scenario, ctrl, int(seed), make_sensor)
    goal = scenario.goal_position
    goal_r2 = scenario.goal.radius ** 2
    # a row whose x or y is farther than this from the goal's is outside the goal ball
    # whatever the rounding of ``rel @ rel`` (each of its non-negative terms rounds by a
    # relative 2^-53 at most): the exact test is skipped there (for a radius below
    # 1e-100 m, where the squares could underflow, never)
    g0, g1 = goal.tolist()[:2]
    far = float(scenario.goal.radius) * (1.0 + 1e-6)
    far = far if far > 1e-100 else math.inf
    radius = vehicle.radius
    dt = float(scenario.dt)
    n_steps = int(math.floor(scenario.duration / dt + 1e-9))
    every = max(1, int(round(1.0 / (scenario.controller_rate * dt))))
    rec = TrajectoryRecorder(vehicle.actuator_names, vehicle.energy_weights,
                             every=1 if record_every == 1 else int(record_every) * every,
                             rows=n_steps + 1 if record_every > 1 else 0,
                             dimension=dim)
    nominal = float(scenario.vehicle.speed)
    has_obstacles = len(world) > 0
    log = _ControlRecorder(sensor, world, ctrl, dim) if record else None

    # a vehicle with ``advance`` (the built-in ones) takes the dynamics steps between two
    # control steps in one call (one compiled call when it has kernels); the states
    # are the same as step by step, taken from ``ahead`` one per loop iteration
    advance = getattr(vehicle, "advance", None) if every > 1 else None
    # the per-run fast paths (the same bits): the sensor's scan with its constants
    # prepared, the controller's step without re-validating what this loop made, the
    # vehicle's compiled advance with the step's constants computed once
    scanner = getattr(sensor, "scanner", None)
    sense = scanner(world) if scanner is not None else partial(sensor.sense, world)
    trusted = (isinstance(ctrl, AvoidanceController) and "step" not in vars(ctrl)
               and type(ctrl).step is AvoidanceController.step)
    ctrl_step = ctrl._sim_step if trusted else ctrl.step  # the built-in step's Command as is
    run = _advancer(vehicle, dt, every)
    ahead: list[Any] = []
    record_row = rec.record
    state = vehicle.state
    cmd = None
    n_det = 0
    outcome = "timeout"
    clear, travelled = 0.0, 0.0
    for k in range(n_steps + 1):
        if k % every == 0:
            det = sense(state, rng)
            n_det = det.points.shape[0]
            cmd = ctrl_step(state.position, det.points, state.t, state)
            if not trusted:
                cmd = _command(cmd, dim, name)
            rec.record_returns(det.points)  # a reference, for the collision-cause metrics
            if record_hits:
                rec.record_hits(det.points)
            if log is not None:
                log.add(k, state, det, cmd)
        record_row(state, cmd.mode, cmd.w_d, cmd.memory_size, n_det, cmd.escapes)
        pos = state.position
        if type(pos) is not np.ndarray or not (abs(pos.item(0) - g0) > far
                                               or abs(pos.item(1) - g1) > far):
            rel = pos - goal
            if float(rel @ rel) <= goal_r2:
                outcome = "arrived"
                break
        if has_obstacles and travelled >= clear:
            # the signed distance is a lower bound of the true distance, which changes by
            # at most the distance travelled: until the vehicle has moved ``clear`` metres
            # it cannot have touched anything, so it is not queried again before then
            gap = float(world.signed_distance(state.position[None, :])[0]) - radius
            if gap < 0.0:
                outcome = "collided"
                break
            clear, travelled = gap, 0.0
        if k == n_steps:
            break
        prev = state.position
        if ahead:
            state = ahead.pop()
        elif run is not None:  # until the next control step (or the last step)
            ahead = run(cmd.direction, cmd.speed * nominal,
                        min(every - k % every, n_steps - k))[::-1]
            state = ahead.pop()
        elif advance is not None:  # until the next control step (or the last step)
            ahead = advance(cmd.direction, dt, cmd.speed * nominal,
                            min(every - k % every, n_steps - k))[::-1]
            state = ahead.pop()
        else:
            state = vehicle.step(cmd.direction, dt, speed=cmd.speed * nominal)
        if has_obstacles:  # read by the collision check only
            step = state.position - prev
            travelled += math.sqrt(float(step @ step))

    traj = rec.freeze(scenario.dimension)
    collided = outcome == "collided"
    metrics = compute_metrics(  # from every row, whatever the decimation
        rec.full(dim) if rec.decimated else traj, world, goal,
        goal_radius=scenario.goal.radius, vehicle_radius=radius,
        count_escapes=count_escapes,
        returns=rec.returns(dim) if collided else None,
        avoidance_distance=avoidance_distance(scenario) if collided else None,
    )
    control = log.freeze() if log is not None else None
    if control is not None and rec.decimated:  # the rows of the kept trajectory
        control = dataclasses.replace(control, row=rec.kept_index(control.row))
    return SimResult(scenario, name, int(seed), outcome, metrics, traj, world,
                     time.perf_counter() - wall0, control)


_MAX_RECORD_EVERY = 10**9
"""Largest ``record_every`` of :func:`simulate` (control steps)."""


def _advancer(vehicle: Any, dt: float, every: int) -> Any:
    """The vehicle's ``advancer(dt)`` (:class:`~apfnav.sim.vehicles._common.CompiledAdvance`)
    when it has one and nothing overrides what it stands for (``advance`` between control
    steps; with one dynamics step per control step, ``step`` too); else None."""
    make = getattr(vehicle, "advancer", None)
    if make is None:
        return None
    cls = type(vehicle)
    owner = next((c for c in cls.__mro__ if "_compiled_advancer" in c.__dict__), None)
    base = CompiledAdvance.__dict__.get("advance")
    if owner is None or base is None or getattr(cls, "advance", None) is not base:
        return None
    if every == 1 and cls.step is not owner.__dict__.get("step"):
        return None
    return make(dt)
