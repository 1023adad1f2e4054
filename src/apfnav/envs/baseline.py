"""The potential-method controller as a policy of :class:`~apfnav.envs.avoid.AvoidEnv`.

>>> env = gymnasium.make("apfnav/Avoid-v0", generator="random_circles", seeds=range(10))
>>> policy = PotentialPolicy(env)                                    # doctest: +SKIP
>>> obs, info = env.reset(seed=0)                                    # doctest: +SKIP
>>> obs, r, terminated, truncated, info = env.step(policy(obs, info))  # doctest: +SKIP

The policy builds the controller for each episode's scenario exactly as the simulator
does (:func:`apfnav.sim.simulate.make_controller`: vehicle hints, the scenario's
``[controller]`` table, then ``overrides``) and returns its direction for this scan's
detections (:attr:`AvoidEnv.detections <apfnav.envs.avoid.AvoidEnv.detections>`, the
world-frame returns the observation's ranges are made from). With the same world and
``sim_seed`` it therefore drives the run ``apfnav.simulate(scenario, "potential",
seed=sim_seed)`` drives: same outcome, same trajectory.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from apfnav.envs.avoid import AvoidEnv
from apfnav.errors import ConfigError
from apfnav.sim.simulate import make_controller, make_sensor

__all__ = ["PotentialPolicy", "VectorPotentialPolicy"]


def _unwrap(env: Any) -> AvoidEnv:
    inner = getattr(env, "unwrapped", env)
    if not isinstance(inner, AvoidEnv):
        raise ConfigError(f"env: expected an apfnav/Avoid-v0 environment, got {env!r}")
    return inner


class PotentialPolicy:
    """Directions of a registered controller (default ``"potential"``) for one env.

    Args:
        env: an :class:`~apfnav.envs.avoid.AvoidEnv` (or a wrapper of one).
        controller: a registered controller name (``"potential"``, ``"plain"``, ...).
        overrides: controller parameter overrides on top of the scenario's (radians).

    Call it with the observation and info of the env's last ``reset`` or ``step``; it
    reads the env's current scan and state (the observation is not needed), builds a new
    controller at the start of each episode, and returns a unit direction (D,), world
    frame, float64 (with a ``throttle`` env: and the controller's speed fraction, (D + 1,)).

    Raises:
        ConfigError: the controller has its speed stage on (``speed_clearance`` > 0) and
            the env has no ``throttle``: it would run at the nominal speed, not the
            simulator's run.
    """

    def __init__(self, env: Any, controller: str = "potential",
                 overrides: Mapping[str, Any] | None = None) -> None:
        self.env = _unwrap(env)
        self.controller_name = controller
        self.overrides = dict(overrides or {})
        self.controller: Any = None
        self._episode = -1

    def reset(self) -> None:
        """Build the controller for the env's current episode (called by :meth:`act` when
        a new episode starts)."""
        env = self.env
        ctrl = make_controller(self.controller_name, env.scenario, self.overrides or None,
                               env.vehicle)
        if getattr(ctrl, "speed_control", None) is not None and not env.throttle:
            raise ConfigError(f"controller: {self.controller_name!r} on {env.scenario.name!r}"
                              f" has speed control on (speed_clearance > 0); make the "
                              f"environment with throttle=True to command its speed")
        try:  # navigation drift ([navigation] drift): the controller gets the estimate
            from apfnav.sim.navigation import equip
        except ImportError:  # a simulator without drift
            pass
        else:
            ctrl = equip(env.scenario, ctrl, env.sim_seed, make_sensor)[1]
        self.controller = ctrl
        self._episode = env.episode

    def act(self, observation: Any = None, info: Any = None) -> np.ndarray:
        """The controller's direction for the env's current scan (arguments unused)."""
        env = self.env
        if not getattr(env, "_started", False):
            raise ConfigError("env: reset the environment before asking the policy")
        if self._episode != env.episode:
            self.reset()
        s = env.state
        cmd = self.controller.step(s.position, env.detections.points, s.t, s)
        d = np.array(cmd.direction, dtype=np.float64)
        if env.throttle:
            return np.append(d, float(getattr(cmd, "speed", 1.0)))
        return d

    __call__ = act


class VectorPotentialPolicy:
    """:class:`PotentialPolicy` for each sub-environment of a
    ``gymnasium.vector.SyncVectorEnv`` of :class:`~apfnav.envs.avoid.AvoidEnv`: returns
    the batch of directions (num_envs, D)."""

    def __init__(self, vector_env: Any, controller: str = "potential",
                 overrides: Mapping[str, Any] | None = None) -> None:
        envs = getattr(vector_env, "envs", None)
        if envs is None:
            raise ConfigError(f"vector_env: expected a SyncVectorEnv (with .envs), got "
                              f"{vector_env!r}")
        self.policies = [PotentialPolicy(e, controller, overrides) for e in envs]

    def act(self, observation: Any = None, info: Any = None) -> np.ndarray:
        """Directions (num_envs, D) for the sub-environments' current scans."""
        return np.stack([p.act() for p in self.policies])

    __call__ = act
