"""Navigation drift and fault injection: what the controller is told, against the truth.

A real vehicle does not know where it is: between fixes it dead-reckons (DVL and INS), and
its position estimate drifts from the truth by a small fraction of the distance travelled
(0.1 % to 1 % for a DVL-aided INS). :class:`DeadReckoning` models that drift and
:class:`DriftingController` hands a controller the *estimated* pose: its ``position``
argument, the ``state`` it is given, and the detections converted to world points with the
estimated pose, as the vehicle's own software would. The simulator keeps the truth for
everything else (collisions, arrival, the recorded trajectory and the metrics).

Drift model (world frame, z up, metres): after a path of length ``s`` (m, summed over the
controller's steps from the true positions), the estimate is

    estimate = true position + drift * s * u

with ``u`` a horizontal unit vector (x, y; z = 0 in 3D: depth comes from a pressure
sensor, which does not drift) at the azimuth ``drift_heading`` (rad from +x towards +y),
or, when none is given, at an azimuth drawn uniformly from the run's seed (its own random
stream, ``numpy.random.default_rng([seed, DRIFT_STREAM])``, so the sensor's noise of a
drifting run is the one of the run without drift). Heading and attitude are taken as
exact (a gyrocompass), so a detection at range r along the true ray direction d becomes
``estimate + r d`` = its true point shifted by the same error. The controller's stored
points therefore smear as the error grows, as on a vehicle; a drift that ends larger than
the goal radius leaves the vehicle short of the goal by design (it stops where it *thinks*
the goal is).

:func:`equip` is the simulator's hook (:func:`apfnav.sim.simulate.simulate`): it builds
the run's sensor with the scenario's ``[sensor] dead_beams`` and wraps the controller when
the scenario's ``[navigation] drift`` is > 0. Without either (every scenario written before
them) it returns the sensor of ``make_sensor`` and the controller unchanged, so the run is
the same bit for bit.

:data:`with_faults` is a controller entry for suites (``entry =
"apfnav.sim.navigation:with_faults"``): it runs a registered controller (``controller``,
default ``"potential"``, with its ``overrides``) under a fault variant given as ``params``
(``noise_std``, ``dropout``, ``false_rate``, ``dead_beams``, ``drift``,
``drift_heading_deg``), which replace the scenario's values in :func:`equip`. One suite
then runs the same worlds and seeds under each fault, and ``apfnav report`` pairs each
variant with the variant without faults (``params = { controller = "potential" }``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from apfnav.control.limits import MAX_LENGTH
from apfnav.control.registry import ControllerEntry
from apfnav.errors import ConfigError
from apfnav.sim.checks import finite_number
from apfnav.sim.controllers import resolve

__all__ = [
    "DRIFT_STREAM",
    "FAULT_KEYS",
    "MAX_DRIFT",
    "DeadReckoning",
    "DriftingController",
    "FaultedController",
    "Faults",
    "equip",
    "with_faults",
]

MAX_DRIFT = 1.0
"""Largest drift, as a fraction of the distance travelled (1.0: the error grows as fast as
the vehicle moves)."""

DRIFT_STREAM = 0x6E6176
"""Second word of the seed of the drift direction's random stream (``[seed, this]``)."""

FAULT_KEYS = ("noise_std", "dropout", "false_rate", "dead_beams", "drift",
              "drift_heading_deg")
"""The fault parameters of a :data:`with_faults` variant."""


# --------------------------------------------------------------------------- drift


@dataclass(frozen=True)
class DeadReckoning:
    """A position estimate whose error grows linearly with the distance travelled.

    Attributes:
        drift: error per metre travelled (0.01 = 1 % of the distance), in [0, MAX_DRIFT].
        direction: (D,) unit world-frame direction of the error (horizontal, z = 0).
    """

    drift: float
    direction: np.ndarray

    def __post_init__(self) -> None:
        drift = finite_number(self.drift, "drift", owner="DeadReckoning", low=0.0,
                              high=MAX_DRIFT)
        u = np.array(self.direction, dtype=float)
        if u.ndim != 1 or u.shape[0] not in (2, 3) or not np.all(np.isfinite(u)) \
                or not abs(float(u @ u) - 1.0) <= 1e-9:
            raise ConfigError(f"DeadReckoning.direction: expected a unit vector of shape "
                              f"(2,) or (3,), got {np.asarray(self.direction).tolist()}")
        u.setflags(write=False)
        object.__setattr__(self, "drift", drift)
        object.__setattr__(self, "direction", u)

    @classmethod
    def for_run(cls, drift: float, dimension: int, seed: int,
                heading: float | None = None) -> DeadReckoning:
        """The drift of a run: at azimuth ``heading`` (rad, from +x towards +y) or, when
        None, at an azimuth drawn from ``seed`` (stream ``[seed, DRIFT_STREAM]``)."""
        if heading is None:
            rng = np.random.default_rng([int(seed), DRIFT_STREAM])
            heading = float(rng.uniform(0.0, 2.0 * math.pi))
        else:
            heading = finite_number(heading, "drift_heading", owner="DeadReckoning",
                                    low=-4.0 * math.pi, high=4.0 * math.pi)
        u = [math.cos(heading), math.sin(heading)] + ([0.0] if dimension == 3 else [])
        return cls(drift, np.array(u))

    def error(self, travelled: float) -> np.ndarray:
        """Estimate minus truth, m, (D,), after ``travelled`` metres."""
        return (self.drift * float(travelled)) * self.direction


class DriftingController:
    """A controller given the dead-reckoned pose instead of the true one.

    Each :meth:`step` adds the distance from the previous step's true position to the
    path length ``s``, then calls the wrapped controller with ``position + e``, the
    detections shifted by ``e`` and the ``state`` with that position, where
    ``e = model.error(s)`` (see the module docstring). Other attributes (``memory``,
    ``name``, ...) are the wrapped controller's.
    """

    def __init__(self, controller: Any, model: DeadReckoning) -> None:
        self.controller = controller
        self.model = model
        self.travelled = 0.0
        self._last: np.ndarray | None = None

    def __getattr__(self, name: str) -> Any:
        if name in ("controller", "model", "travelled", "_last"):  # not yet set
            raise AttributeError(name)
        return getattr(self.controller, name)

    @property
    def error(self) -> np.ndarray:
        """Present estimate minus truth, m, (D,)."""
        return self.model.error(self.travelled)

    def reset(self) -> None:
        """Reset the wrapped controller and the dead reckoning (no distance travelled)."""
        self.controller.reset()
        self.travelled = 0.0
        self._last = None

    def step(self, position: Any, detections: Any, t: float, state: Any = None) -> Any:
        """The wrapped controller's command for the estimated pose (true ``position``,
        m, world frame; ``detections`` (N, D) world points from the true pose)."""
        p = np.asarray(position, dtype=float)
        if self._last is not None:
            d = p - self._last
            self.travelled += math.sqrt(float(d @ d))
        self._last = p.copy()
        e = self.model.error(self.travelled)
        believed = p + e
        pts = np.asarray(detections, dtype=float)
        if pts.size:
            pts = pts + e
        if state is not None:
            state = dataclasses.replace(state, position=believed)
        return self.controller.step(believed, pts, t, state)


# --------------------------------------------------------------------------- fault variants


@dataclass(frozen=True)
class Faults:
    """A fault variant: each field replaces the scenario's value; None keeps it.

    Attributes:
        noise_std: range noise standard deviation, m, >= 0.
        dropout: probability a true hit is lost, in [0, 1].
        false_rate: probability per ray and scan of a spurious echo, in [0, 1].
        dead_beams: beam (beams sensor) or ray (omni, lidar) indices that never return.
        drift: navigation drift, fraction of the distance travelled, in [0, MAX_DRIFT].
        drift_heading_deg: azimuth of the drift, deg from +x towards +y (None: from the
            seed).
    """

    noise_std: float | None = None
    dropout: float | None = None
    false_rate: float | None = None
    dead_beams: tuple[int, ...] | None = None
    drift: float | None = None
    drift_heading_deg: float | None = None

    @classmethod
    def from_params(cls, params: Mapping[str, Any], owner: str = "with_faults") -> Faults:
        """Checked values of the fault keys of ``params`` (others are ignored).

        Raises:
            ConfigError: naming ``owner.key`` and the allowed range.
        """
        def num(key: str, high: float) -> float | None:
            v = params.get(key)
            return None if v is None else finite_number(v, key, owner=owner, low=0.0,
                                                        high=high)

        dead = params.get("dead_beams")
        if dead is not None:
            if isinstance(dead, str | bytes) or not isinstance(dead, list | tuple):
                raise ConfigError(f"{owner}.dead_beams: expected an array of beam indices, "
                                  f"got {dead!r}")
            for i, b in enumerate(dead):
                if isinstance(b, bool) or not isinstance(b, int | np.integer) or b < 0:
                    raise ConfigError(f"{owner}.dead_beams[{i}]: expected an integer >= 0, "
                                      f"got {b!r}")
            dead = tuple(int(b) for b in dead)
        heading = params.get("drift_heading_deg")
        if heading is not None:
            heading = finite_number(heading, "drift_heading_deg", owner=owner, low=-360.0,
                                    high=360.0)
        return cls(num("noise_std", MAX_LENGTH), num("dropout", 1.0), num("false_rate", 1.0),
                   dead, num("drift", MAX_DRIFT), heading)

    @property
    def sensor_changes(self) -> dict[str, Any]:
        """The sensor error parameters it sets (for ``sensor.with_errors``)."""
        keys = ("noise_std", "dropout", "false_rate", "dead_beams")
        return {k: getattr(self, k) for k in keys if getattr(self, k) is not None}

    @property
    def none(self) -> bool:
        """True when it sets nothing (the fault-free variant)."""
        return all(getattr(self, f.name) is None for f in dataclasses.fields(self))


class FaultedController:
    """What :data:`with_faults` builds: a controller and the :class:`Faults` its runs are
    simulated under (applied by :func:`equip` in :func:`apfnav.simulate`; stepped on its
    own it is the wrapped controller)."""

    def __init__(self, controller: Any, faults: Faults) -> None:
        self.controller = controller
        self.injected_faults = faults

    def __getattr__(self, name: str) -> Any:
        if name in ("controller", "injected_faults"):
            raise AttributeError(name)
        return getattr(self.controller, name)

    def reset(self) -> None:
        """Reset the wrapped controller."""
        self.controller.reset()

    def step(self, position: Any, detections: Any, t: float, state: Any = None) -> Any:
        """The wrapped controller's step."""
        return self.controller.step(position, detections, t, state)


def _split(params: Mapping[str, Any]) -> tuple[str, dict[str, Any], Faults]:
    controller = params.get("controller", "potential")
    if not isinstance(controller, str) or not controller:
        raise ConfigError(f"with_faults.controller: expected a controller name, got "
                          f"{controller!r}")
    if controller.endswith(":with_faults") or controller == "with_faults":
        raise ConfigError("with_faults.controller: expected a controller to run, not "
                          "with_faults itself")
    overrides = params.get("overrides") or {}
    if not isinstance(overrides, Mapping):
        raise ConfigError(f"with_faults.overrides: expected a table, got {overrides!r}")
    return controller, dict(overrides), Faults.from_params(params)


def _factory(scenario: Any, controller: str = "potential",
             overrides: Mapping[str, Any] | None = None, noise_std: float | None = None,
             dropout: float | None = None, false_rate: float | None = None,
             dead_beams: Any = None, drift: float | None = None,
             drift_heading_deg: float | None = None, vehicle: Any = None) -> FaultedController:
    """A registered controller run under a fault variant (see the module docstring)."""
    params = {"controller": controller, "overrides": overrides, "noise_std": noise_std,
              "dropout": dropout, "false_rate": false_rate, "dead_beams": dead_beams,
              "drift": drift, "drift_heading_deg": drift_heading_deg}
    name, inner_overrides, faults = _split(params)
    _check_dead_beams(scenario, faults.dead_beams, "with_faults")
    inner = resolve(name).build(_faulted(scenario, faults), inner_overrides, vehicle)
    return FaultedController(inner, faults)


def _faulted(scenario: Any, faults: Faults) -> Any:
    """``scenario`` with the variant's sensor faults in its ``[sensor]`` table: the
    controller is built (designed) for the sensor the vehicle has, as a team that knows
    its sonar's false echoes or its dead beam would; the faults themselves are applied
    to the simulated sensor by :func:`equip`."""
    changes = dict(faults.sensor_changes)
    spec = getattr(scenario, "sensor", None)
    if not changes or spec is None or not hasattr(spec, "model_copy"):
        return scenario
    return scenario.model_copy(update={"sensor": spec.model_copy(update=changes)})


def _configuration(scenario: Any, params: Mapping[str, Any]) -> dict[str, Any]:
    """The identity of a faulted run: the wrapped controller's resolved configuration and
    the faults (checks the parameters: a suite names a bad one on loading)."""
    name, inner_overrides, faults = _split(params)
    if hasattr(scenario, "sensor"):
        _check_dead_beams(scenario, faults.dead_beams, "with_faults")
    entry = resolve(name)
    fault_table = {k: (list(v) if isinstance(v, tuple) else v)
                   for k, v in dataclasses.asdict(faults).items() if v is not None}
    return {"entry": "with_faults", "controller": entry.name,
            "config": entry.resolved_config(_faulted(scenario, faults), inner_overrides),
            "faults": fault_table}


def _check_dead_beams(scenario: Any, dead: tuple[int, ...] | None, owner: str) -> None:
    if not dead:
        return
    s = scenario.sensor
    count = len(s.beams) if s.model in ("beams", "fls") else int(s.rays)
    for i, b in enumerate(dead):
        if b >= count:
            raise ConfigError(f"{owner}.dead_beams[{i}]: the {s.model!r} sensor of scenario "
                              f"{scenario.name!r} has {count} beam indices (0 to "
                              f"{count - 1}), got {b}")


with_faults = ControllerEntry(
    "with_faults", _factory, label="with_faults",
    description="a registered controller under a sensor / navigation fault variant",
    escapes=True, takes_vehicle=True, configuration=_configuration,
)
"""Controller entry ``"apfnav.sim.navigation:with_faults"`` (not registered by name):
``params = { controller = "potential", dropout = 0.3 }`` and so on (:data:`FAULT_KEYS`)."""


# --------------------------------------------------------------------------- the hook


def equip(scenario: Any, ctrl: Any, seed: int,
          make_sensor: Callable[[Any], Any]) -> tuple[Any, Any]:
    """The sensor and the controller of a run of ``scenario`` with seed ``seed``.

    The sensor is ``make_sensor(scenario)`` with the scenario's ``[sensor] dead_beams``;
    a :class:`FaultedController` (:data:`with_faults`) replaces the scenario's error
    parameters and drift with its own and is unwrapped; a drift > 0 (the scenario's
    ``[navigation] drift`` or the variant's) wraps the controller in a
    :class:`DriftingController`. Nothing set: ``make_sensor(scenario)`` and ``ctrl``.
    """
    sensor = make_sensor(scenario)
    changes: dict[str, Any] = {}
    dead = tuple(getattr(scenario.sensor, "dead_beams", ()) or ())
    if dead:
        changes["dead_beams"] = dead
    nav = getattr(scenario, "navigation", None)
    drift = float(getattr(nav, "drift", 0.0) or 0.0)
    heading_deg = getattr(nav, "drift_heading_deg", None)
    faults = getattr(ctrl, "injected_faults", None)
    if isinstance(ctrl, FaultedController):
        ctrl = ctrl.controller
    if isinstance(faults, Faults):
        changes.update(faults.sensor_changes)
        if faults.drift is not None:
            drift = faults.drift
            heading_deg = faults.drift_heading_deg
    if changes:
        sensor = sensor.with_errors(**changes)
    if drift > 0.0:
        heading = None if heading_deg is None else math.radians(float(heading_deg))
        model = DeadReckoning.for_run(drift, int(scenario.dimension), int(seed), heading)
        ctrl = DriftingController(ctrl, model)
    return sensor, ctrl
