"""``apfnav/Avoid-v0``: reach the goal of a scenario without touching an obstacle.

The environment runs the simulator's own pieces (the scenario's world, the sensor of
:func:`apfnav.sim.simulate.make_sensor`, the vehicle of :func:`apfnav.sim.build.make_vehicle`)
with the loop of :func:`apfnav.sim.simulate.simulate`: the dynamics advance every
``scenario.dt`` seconds, and one :meth:`AvoidEnv.step` is one control period
(``1 / scenario.controller_rate`` s, the command holding in between), so a policy acts
exactly where a controller acts in the simulator. Arrival, collision and timeout are
decided as the simulator decides them, and the sensor's randomness comes from one
``numpy.random.Generator`` seeded with the episode's ``sim_seed``, as ``simulate(...,
seed=sim_seed)`` seeds it: the same directions give the same run, step for step.

Frames and units: world frame x, y horizontal, z up, metres, seconds, radians; body frame
x forward, y left, z up (:func:`apfnav.sim.sensors.body_to_world`). See ``docs/gym.md``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from apfnav.control.limits import MAX_SPEED
from apfnav.envs.worlds import WorldSource, world_source
from apfnav.errors import ConfigError, InputError
from apfnav.scenarios.schema import Scenario
from apfnav.sim.build import make_vehicle
from apfnav.sim.sensors import BeamSensor, Detections, body_to_world
from apfnav.sim.simulate import make_sensor
from apfnav.sim.state import VehicleState

__all__ = ["GOAL_BOUND", "SPEED_BOUND", "AvoidEnv", "Reward", "observation_layout", "run_sensor"]

_UNIT_TOL = 1e-6  # an action this close to unit length (squared) is taken as given
_MAX_SIM_SEED = 2**31 - 1  # sim seeds drawn per episode are in [0, this)
GOAL_BOUND = 1e7
"""Bound of the ``goal`` observation's components, m (beyond it they are clipped)."""
SPEED_BOUND = MAX_SPEED
"""Bound of the ``speed`` observation, m/s (the largest speed a scenario may give)."""


@dataclass(frozen=True)
class Reward:
    """Weights of the reward of one :meth:`AvoidEnv.step` (all >= 0)::

        r = progress * (d_before - d_after)     # m closer to the goal (negative: away)
            - time * elapsed                    # s of simulated time in the step
            - energy * energy_used              # energy index spent in the step
            - collision * [the step ended in a collision]
            + arrival * [the step ended within the goal radius]

    ``d`` is the distance from the vehicle to the goal centre (m); ``energy_used`` the
    increase of the run's energy index (:mod:`apfnav.sim.metrics`: weighted actuator
    travel; the point robot's turning in rad). A timeout adds nothing.
    """

    progress: float = 1.0
    time: float = 0.05
    energy: float = 0.1
    collision: float = 50.0
    arrival: float = 50.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, int | float | np.number) or not (
                    math.isfinite(float(v)) and 0.0 <= float(v) <= 1e9):
                raise ConfigError(f"reward.{f.name}: expected a finite number in [0, 1e9], "
                                  f"got {v!r}")
            object.__setattr__(self, f.name, float(v))

    @classmethod
    def of(cls, value: Reward | Mapping[str, Any] | None) -> Reward:
        """``value`` as a :class:`Reward` (a table of weights, or None for the defaults)."""
        if value is None:
            return cls()
        if isinstance(value, Reward):
            return value
        if not isinstance(value, Mapping):
            raise ConfigError(f"reward: expected a Reward or a table of weights, got {value!r}")
        valid = [f.name for f in fields(cls)]
        bad = [k for k in value if k not in valid]
        if bad:
            raise ConfigError(f"reward: unknown weight {bad[0]!r} (valid: {', '.join(valid)})")
        return cls(**value)


def _ranges_count(sensor: Any) -> int:
    """Entries of the ``ranges`` observation: one per beam of a beams sensor, one per ray
    of an omni or lidar sensor (the index the sensor reports with each return)."""
    return len(sensor.beams) if isinstance(sensor, BeamSensor) else int(sensor.rays)


def observation_layout(scenario: Scenario) -> dict[str, tuple[int, ...]]:
    """The shapes of the observation of ``scenario`` (see :class:`AvoidEnv`)."""
    sensor = make_sensor(scenario)
    dim = int(scenario.dimension)
    return {"ranges": (_ranges_count(sensor),), "goal": (dim,), "speed": (1,),
            "attitude": (1,) if dim == 2 else (3,)}


def run_sensor(scenario: Scenario, sim_seed: int) -> Any:
    """The sensor of a run of ``scenario`` as the simulator builds it: that of
    :func:`~apfnav.sim.simulate.make_sensor`, with the scenario's sensor faults
    (``[sensor] dead_beams``) where the simulator injects them (:mod:`apfnav.sim.navigation`)."""
    try:
        from apfnav.sim.navigation import equip
    except ImportError:  # a simulator without fault injection
        return make_sensor(scenario)
    return equip(scenario, None, int(sim_seed), make_sensor)[0]


def _wrap(a: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi], rad."""
    return np.clip((a + math.pi) % (2.0 * math.pi) - math.pi, -math.pi, math.pi)


class AvoidEnv(gym.Env):
    """Drive a vehicle of an apfnav scenario to its goal around the obstacles.

    Args:
        scenario: a :class:`~apfnav.scenarios.Scenario`, a built-in name or a TOML path
            (default ``"deadlock-2d"``; not with ``generator``).
        generator: a scenario generator name (:data:`apfnav.scenarios.generators.GENERATORS`);
            each episode runs the world of one of ``seeds``.
        seeds: the generator's world seeds: a ``range``, a sequence of distinct integers or
            one integer (default ``range(1000)``; a suite block's:
            :func:`apfnav.envs.suite_seeds`).
        params: the generator's parameters (as in a suite's generator block).
        sim_seed: seed of the sensor's randomness in every episode (as ``simulate(...,
            seed=sim_seed)``); None (default): drawn per episode from the environment's
            ``np_random``.
        reward: a :class:`Reward` or a table of its weights.
        throttle: add a speed component to the action (below).
        render_mode: only None (no rendering).

    Observation (a ``Dict`` of float32 boxes; its sizes follow the scenario's sensor and
    dimension D, see :func:`observation_layout`):

    - ``ranges`` (N,): the measured range of each beam (beams sensor: N beams, the nearest
      return of the beam's rays) or ray (omni and lidar sensors: N rays), m, in
      ``[0, sensor range]``; the sensor range where there is no return;
    - ``goal`` (D,): the goal centre relative to the vehicle in the body frame, m
      (2D: x forward, y left; 3D: x forward, y left, z up, rotated by roll, pitch, yaw),
      each component clipped to :data:`GOAL_BOUND`;
    - ``speed`` (1,): forward speed through the water (surge), m/s, within
      :data:`SPEED_BOUND`;
    - ``attitude``: 2D (1,) yaw; 3D (3,) roll, pitch, yaw; rad in [-pi, pi].

    Action: a world-frame direction, a ``Box(-1, 1, (D,), float64)``; the environment
    normalises it (an action within 1e-6 of unit squared length is taken as given, as the
    simulator takes a controller's direction), and an action of norm below 1e-9 keeps the
    previous direction (at the start: the vehicle's heading). The vehicle runs at the
    scenario's nominal speed; with ``throttle=True`` the action is a ``Box`` of D + 1
    components, the last a fraction of the nominal speed in [0, 1] (clipped), as a
    controller's ``Command.speed``. A non-finite action raises
    :class:`~apfnav.errors.InputError`.

    Episode: ``terminated`` on arrival (within ``goal.radius``) or collision (hull
    touching an obstacle), ``truncated`` when the scenario's ``duration`` is over, as the
    simulator's outcomes ``arrived``, ``collided``, ``timeout`` (a start already within
    the goal radius or touching an obstacle ends the episode at the first step, which
    does not move the vehicle). Reward: :class:`Reward`.

    ``reset(options=...)`` takes ``world_seed`` (one of ``seeds``) and ``sim_seed``; both
    are otherwise drawn from ``np_random`` (``sim_seed`` unless fixed by the argument).
    ``info``: ``t`` (s), ``outcome`` (``"running"``, ``"arrived"``, ``"collided"``,
    ``"timeout"``), ``distance_m`` (to the goal centre), ``path_length_m``,
    ``energy_index``, ``control_step``, ``world_seed`` (None for one scenario),
    ``sim_seed``, ``scenario`` (its name).

    The simulator's objects of the current episode are attributes: :attr:`scenario`,
    :attr:`world`, :attr:`vehicle`, :attr:`sensor`, :attr:`state` and :attr:`detections`
    (this scan's world-frame returns; what :class:`~apfnav.envs.PotentialPolicy` feeds
    the controller). The sensor carries the scenario's faults (``[sensor] dead_beams``)
    as in the simulator; the observation uses the true pose even with navigation drift
    (``[navigation] drift``, which the baseline's controller is given as in the simulator).
    """

    metadata = {"render_modes": [], "render_fps": 10}

    def __init__(
        self,
        scenario: Any = None,
        *,
        generator: str | None = None,
        seeds: Any = None,
        params: Mapping[str, Any] | None = None,
        sim_seed: int | None = None,
        reward: Reward | Mapping[str, Any] | None = None,
        throttle: bool = False,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None:
            raise ConfigError(f"render_mode: expected None (no rendering), got {render_mode!r}")
        self.render_mode = None
        self.source: WorldSource = world_source(scenario, generator, seeds, params)
        if sim_seed is not None and (isinstance(sim_seed, bool) or not isinstance(
                sim_seed, int | np.integer) or not 0 <= sim_seed <= _MAX_SIM_SEED):
            raise ConfigError(f"sim_seed: expected None or an integer in [0, {_MAX_SIM_SEED}]"
                              f", got {sim_seed!r}")
        self.fixed_sim_seed = None if sim_seed is None else int(sim_seed)
        self.reward_weights = Reward.of(reward)
        if not isinstance(throttle, bool):
            raise ConfigError(f"throttle: expected True or False, got {throttle!r}")
        self.throttle = throttle
        first = self.source.scenario(None if self.source.seeds is None else
                                     int(self.source.seeds[0]))
        self.scenario: Scenario = first  # the current episode's (before reset: the first)
        self._layout = observation_layout(first)
        self.dimension = int(first.dimension)
        self.max_range = float(first.sensor.range)
        self.observation_space = spaces.Dict({
            "ranges": spaces.Box(0.0, self.max_range, self._layout["ranges"], np.float32),
            "goal": spaces.Box(-GOAL_BOUND, GOAL_BOUND, (self.dimension,), np.float32),
            "speed": spaces.Box(-SPEED_BOUND, SPEED_BOUND, (1,), np.float32),
            "attitude": spaces.Box(-np.pi, np.pi, self._layout["attitude"], np.float32),
        })
        low = [-1.0] * self.dimension + ([0.0] if throttle else [])
        self.action_space = spaces.Box(np.array(low), np.ones(len(low)), dtype=np.float64)
        self.episode = 0
        self._started = False
        self._done = False

    # ------------------------------------------------------------------ episode set-up

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[dict[str, np.ndarray], dict]:
        """Start an episode in a world of the source (see the class docstring)."""
        super().reset(seed=seed)
        opts = dict(options or {})
        bad = [k for k in opts if k not in ("world_seed", "sim_seed")]
        if bad:
            raise ConfigError(f"options: unknown option {bad[0]!r} (valid: world_seed, "
                              f"sim_seed)")
        world_seed = self.source.pick(self.np_random)  # always drawn: a fixed sequence
        sim_seed = int(self.np_random.integers(_MAX_SIM_SEED))
        if self.fixed_sim_seed is not None:
            sim_seed = self.fixed_sim_seed
        if "world_seed" in opts:
            world_seed = opts["world_seed"]
        if "sim_seed" in opts:
            s = opts["sim_seed"]
            if isinstance(s, bool) or not isinstance(s, int | np.integer) or not (
                    0 <= s <= _MAX_SIM_SEED):
                raise ConfigError(f"options.sim_seed: expected an integer in "
                                  f"[0, {_MAX_SIM_SEED}], got {s!r}")
            sim_seed = int(s)
        scenario = self.source.scenario(world_seed)
        if observation_layout(scenario) != self._layout or int(scenario.dimension) != (
                self.dimension) or float(scenario.sensor.range) != self.max_range:
            raise ConfigError(f"world_seed: the world of {world_seed} has another sensor or "
                              f"dimension than this environment's spaces")
        self.world_seed = None if world_seed is None else int(world_seed)
        self.sim_seed = sim_seed
        self.scenario = scenario
        self.world = scenario.build_world()
        self.vehicle = make_vehicle(scenario)
        self.sensor = run_sensor(scenario, sim_seed)
        self._rng = np.random.default_rng(sim_seed)
        self._goal = np.asarray(scenario.goal_position, dtype=float)
        self._goal_r2 = float(scenario.goal.radius) ** 2
        self._radius = float(self.vehicle.radius)
        self._dt = float(scenario.dt)
        self._n_steps = int(math.floor(scenario.duration / self._dt + 1e-9))
        self._every = max(1, int(round(1.0 / (scenario.controller_rate * self._dt))))
        self._nominal = float(scenario.vehicle.speed)
        self._has_obstacles = len(self.world) > 0
        self._weights = np.asarray(self.vehicle.energy_weights, dtype=float)
        self._k = 0
        self._clear = 0.0
        self._travelled = 0.0
        self._path = 0.0
        self._energy = 0.0
        self.control_step = 0
        self.state: VehicleState = self.vehicle.state
        att = self.state.attitude
        heading = [math.cos(att[1]) * math.cos(att[2]), math.cos(att[1]) * math.sin(att[2]),
                   math.sin(att[1])]
        self._direction = np.asarray(heading[: self.dimension], dtype=float)
        self.episode += 1
        self._started = True
        self._done = False
        self.detections: Detections = self.sensor.sense(self.world, self.state, self._rng)
        self.outcome = self._check()  # a start inside the goal or an obstacle ends at once
        return self._observation(), self._info()

    # ------------------------------------------------------------------ the loop

    def _check(self) -> str:
        """The simulator's end-of-row checks: arrival, then collision (the signed distance
        queried only once the vehicle may have used up the last clearance)."""
        pos = self.state.position
        rel = pos - self._goal
        if float(rel @ rel) <= self._goal_r2:
            return "arrived"
        if self._has_obstacles and self._travelled >= self._clear:
            gap = float(self.world.signed_distance(pos[None, :])[0]) - self._radius
            if gap < 0.0:
                return "collided"
            self._clear, self._travelled = gap, 0.0
        if self._k == self._n_steps:
            return "timeout"
        return "running"

    def _command_of(self, action: Any) -> tuple[np.ndarray, float]:
        """(unit direction, speed fraction) of ``action``."""
        a = np.asarray(action, dtype=float)
        n = self.dimension + (1 if self.throttle else 0)
        if a.shape != (n,):
            what = "a direction and a speed" if self.throttle else "a direction"
            raise InputError(f"action: expected {what}, shape ({n},), got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise InputError(f"action: expected finite numbers, got {a.tolist()}")
        speed = min(1.0, max(0.0, float(a[-1]))) if self.throttle else 1.0
        a = a[: self.dimension]
        n2 = float(a @ a)
        if abs(n2 - 1.0) <= _UNIT_TOL:
            return a.copy(), speed
        if n2 < 1e-18:
            return self._direction, speed
        return a / math.sqrt(n2), speed

    def step(self, action: Any) -> tuple[dict[str, np.ndarray], float, bool, bool, dict]:
        """Hold the direction ``action`` for one control period (or until the episode
        ends) and return the next observation, the reward and the end flags."""
        if not self._started:
            raise InputError("step: call reset() first")
        if self._done:
            raise InputError(f"step: the episode is over ({self.outcome}); call reset()")
        d, speed = self._command_of(action)
        self._direction = d
        speed = speed * self._nominal
        w = self.reward_weights
        d0 = self._distance()
        e0, t0 = self._energy, float(self.state.t)
        if self.outcome == "running":
            while True:
                prev = self.state
                self.state = self.vehicle.step(d, self._dt, speed=speed)
                step = self.state.position - prev.position
                moved = math.sqrt(float(step @ step))
                self._travelled += moved
                self._path += moved
                if self._weights.size:
                    self._energy += float(
                        self._weights @ np.abs(self.state.actuators - prev.actuators))
                self._k += 1
                self.outcome = self._check()
                if self.outcome != "running" or self._k % self._every == 0:
                    break
            self.control_step += 1
            self.detections = self.sensor.sense(self.world, self.state, self._rng)
        reward = (w.progress * (d0 - self._distance()) - w.time * (float(self.state.t) - t0)
                  - w.energy * (self._energy - e0))
        if self.outcome == "collided":
            reward -= w.collision
        elif self.outcome == "arrived":
            reward += w.arrival
        terminated = self.outcome in ("arrived", "collided")
        truncated = self.outcome == "timeout"
        self._done = terminated or truncated
        return self._observation(), float(reward), terminated, truncated, self._info()

    # ------------------------------------------------------------------ observation

    def _distance(self) -> float:
        rel = self._goal - self.state.position
        return math.sqrt(float(rel @ rel))

    def _observation(self) -> dict[str, np.ndarray]:
        s = self.state
        ranges = np.full(self._layout["ranges"], self.max_range)
        det = self.detections
        if len(det):
            np.minimum.at(ranges, det.beams, np.clip(det.ranges, 0.0, self.max_range))
        rel = self._goal - s.position
        att = np.asarray(s.attitude, dtype=float)
        if self.dimension == 2:
            cy, sy = math.cos(att[2]), math.sin(att[2])
            goal = np.array([cy * rel[0] + sy * rel[1], -sy * rel[0] + cy * rel[1]])
            attitude = _wrap(att[2:3])
        else:
            goal = body_to_world(att).T @ rel
            attitude = _wrap(att)
        return {
            "ranges": ranges.astype(np.float32),
            "goal": np.clip(goal, -GOAL_BOUND, GOAL_BOUND).astype(np.float32),
            "speed": np.clip([s.speed], -SPEED_BOUND, SPEED_BOUND).astype(np.float32),
            "attitude": attitude.astype(np.float32),
        }

    def _info(self) -> dict[str, Any]:
        return {
            "t": float(self.state.t),
            "outcome": self.outcome,
            "distance_m": self._distance(),
            "path_length_m": self._path,
            "energy_index": self._energy,
            "control_step": self.control_step,
            "world_seed": self.world_seed,
            "sim_seed": self.sim_seed,
            "scenario": str(self.scenario.name),
        }

    def render(self) -> None:
        """No rendering (``render_mode`` is None); see ``apfnav view`` for pictures."""
        return None
