"""The fixed-step simulation loop: world -> sensor -> controller -> vehicle -> recorder.

``simulate(scenario, controller="potential", seed=0)`` runs one scenario to arrival,
collision or timeout and returns a :class:`SimResult` (metrics + trajectory). The dynamics
advance every ``scenario.dt`` seconds; the sensor and the controller run at
``scenario.controller_rate`` Hz (default 10), the command holding in between. All
randomness (sensor noise, dropouts, false returns) comes from one
``numpy.random.Generator`` seeded with ``seed``: same seed, same trajectory.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from apfnav.baselines.sequential import SequentialConfig, SequentialOperation
from apfnav.control.config import ControllerConfig
from apfnav.control.controller import AvoidanceController, PlainPotential
from apfnav.errors import ConfigError
from apfnav.sim.metrics import compute_metrics
from apfnav.sim.trajectory import Trajectory, TrajectoryRecorder

__all__ = ["CONTROLLERS", "SimResult", "simulate", "make_controller", "make_vehicle",
           "make_sensor", "vehicle_hints"]

CONTROLLERS = {
    "potential": "the paper's control logic: memory, adapted weights, deadlock escape",
    "plain": "eq. 1-4 alone on the current detections, fixed weights (textbook reference)",
    "sequential": "sequential operation: turn, up, straight, down (3D only)",
}
"""Controller names accepted by :func:`simulate`, with a one-line description."""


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
    """

    scenario: Any
    controller: str
    seed: int
    outcome: str
    metrics: dict[str, Any]
    trajectory: Trajectory
    world: Any
    wall_s: float

    def plot(self, path: str | None = None, **kwargs: Any):
        """Draw the path over the world (needs ``apfnav[plot]``); save to ``path`` if given."""
        from apfnav.plots.paths import plot_result

        return plot_result(self, path, **kwargs)


def vehicle_hints(scenario: Any, vehicle: Any = None) -> dict[str, float]:
    """Controller parameters that are facts of the vehicle and its sensor, not tuning.

    ``sensor_range`` is the scenario's sensor range; ``reaction_distance`` (m) and a
    ``deadlock_window`` (s) of at least ``reaction_time`` come from the vehicle model when
    it defines them (a torpedo AUV needs about its turning radius to react and about half
    a turn's time before "no progress" means a deadlock).
    """
    hints: dict[str, float] = {"sensor_range": float(scenario.sensor.range)}
    if vehicle is None:
        vehicle = make_vehicle(scenario)
    reaction = getattr(vehicle, "reaction_distance", None)
    if reaction is not None:
        hints["reaction_distance"] = float(reaction)
    reaction_time = getattr(vehicle, "reaction_time", None)
    if reaction_time is not None:
        hints["deadlock_window"] = max(ControllerConfig.deadlock_window, float(reaction_time))
    return hints


def make_controller(name: str, scenario: Any, overrides: dict[str, Any] | None = None,
                    vehicle: Any = None):
    """The controller ``name`` (see :data:`CONTROLLERS`) configured for ``scenario``.

    Starts from :func:`vehicle_hints` (sensor range, vehicle reaction distance), then the
    scenario's ``[controller]`` (or ``[sequential]``) table, then ``overrides``.
    """
    goal = scenario.goal_position
    if name in ("potential", "plain"):
        values = vehicle_hints(scenario, vehicle)
        values.update(scenario.controller_overrides())
        values.update(overrides or {})
        cfg = ControllerConfig().with_overrides(**values)
        return (AvoidanceController if name == "potential" else PlainPotential)(cfg, goal)
    if name == "sequential":
        if scenario.dimension != 3:
            raise ConfigError("controller: 'sequential' moves up and down and needs a 3D scenario")
        values = dict(scenario.sequential_overrides())  # radians, constructor keywords
        values.update(overrides or {})
        return SequentialOperation(SequentialConfig().with_overrides(**values), goal)
    raise ConfigError(
        f"controller: expected one of {', '.join(CONTROLLERS)}, got {name!r}"
    )


def make_vehicle(scenario: Any):
    """The vehicle of ``scenario.vehicle``, reset at the start pose."""
    from apfnav.sim.vehicles import AUV, PointVehicle, Unicycle

    v = scenario.vehicle
    if v.model == "point":
        vehicle = PointVehicle(dimension=scenario.dimension, speed=v.speed, radius=v.radius)
    elif v.model == "auv":
        kwargs: dict[str, Any] = {"speed": v.speed, "radius": v.radius}
        if v.current is not None:
            kwargs["current"] = tuple(v.current)
        if v.fin_max is not None:
            kwargs["fin_max"] = v.fin_max
        vehicle = AUV(**kwargs)
    elif v.model == "unicycle":
        vehicle = Unicycle(speed=v.speed, radius=v.radius)
    else:  # pragma: no cover - the schema rejects other names
        raise ConfigError(f"vehicle.model: unknown model {v.model!r}")
    vehicle.reset(scenario.start_position, yaw=scenario.heading)
    return vehicle


def make_sensor(scenario: Any):
    """The sensor of ``scenario.sensor``."""
    from apfnav.sim import sensors

    s = scenario.sensor
    common = {"range": s.range, "noise_std": s.noise_std, "dropout": s.dropout,
              "false_rate": s.false_rate}
    if s.model == "omni":
        return sensors.OmniSensor(rays=s.rays, **common)
    if s.model == "lidar":
        return sensors.LidarSensor(fov=s.fov, rays=s.rays, **common)
    beams = tuple(
        sensors.Beam(b.azimuth, b.elevation, b.cone_width, b.rays) for b in s.beams
    ) or sensors.PAPER_BEAMS
    return sensors.BeamSensor(beams=beams, **common)


def simulate(
    scenario: Any,
    controller: str = "potential",
    seed: int = 0,
    *,
    overrides: dict[str, Any] | None = None,
    record_hits: bool = True,
) -> SimResult:
    """Run ``scenario`` with ``controller`` until arrival, collision or timeout.

    Args:
        scenario: a :class:`~apfnav.scenarios.Scenario`, a built-in name or a TOML path.
        controller: ``"potential"``, ``"plain"`` or ``"sequential"``.
        seed: seed of the sensor's randomness (an int >= 0).
        overrides: controller parameter overrides on top of the scenario's.
        record_hits: keep every detection point in the trajectory (for plots).
    """
    from apfnav.scenarios import Scenario, load_scenario

    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ConfigError(f"seed: expected an integer >= 0, got {seed!r}")
    wall0 = time.perf_counter()
    rng = np.random.default_rng(int(seed))
    world = scenario.build_world()
    vehicle = make_vehicle(scenario)
    ctrl = make_controller(controller, scenario, overrides, vehicle)
    sensor = make_sensor(scenario)
    goal = scenario.goal_position
    goal_r2 = scenario.goal.radius ** 2
    radius = vehicle.radius
    dt = float(scenario.dt)
    n_steps = int(math.floor(scenario.duration / dt + 1e-9))
    every = max(1, int(round(1.0 / (scenario.controller_rate * dt))))
    rec = TrajectoryRecorder(vehicle.actuator_names, vehicle.energy_weights)
    nominal = float(scenario.vehicle.speed)
    has_obstacles = len(world) > 0

    state = vehicle.state
    cmd = None
    n_det = 0
    outcome = "timeout"
    clear, travelled = 0.0, 0.0
    for k in range(n_steps + 1):
        if k % every == 0:
            det = sensor.sense(world, state, rng)
            n_det = int(det.points.shape[0])
            cmd = ctrl.step(state.position, det.points, state.t, state)
            if record_hits:
                rec.record_hits(det.points)
        rec.record(state, cmd.mode, cmd.w_d, cmd.memory_size, n_det, cmd.escapes)
        rel = state.position - goal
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
        state = vehicle.step(cmd.direction, dt, speed=cmd.speed * nominal)
        step = state.position - prev
        travelled += math.sqrt(float(step @ step))

    traj = rec.freeze(scenario.dimension)
    metrics = compute_metrics(
        traj, world, goal, goal_radius=scenario.goal.radius, vehicle_radius=radius,
        count_escapes=controller == "potential",
    )
    return SimResult(scenario, controller, int(seed), outcome, metrics, traj, world,
                     time.perf_counter() - wall0)
