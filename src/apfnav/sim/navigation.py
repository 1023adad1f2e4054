"""Navigation drift and fault injection: what the controller is told, against the truth.

A real vehicle does not know where it is: between fixes it dead-reckons (DVL and INS), and
its position estimate drifts from the truth by a small fraction of the distance travelled
(0.1 % to 1 % for a DVL-aided INS). :class:`DeadReckoning` models that drift and
:class:`DriftingController` hands a controller the *estimated* pose: its ``position``
argument, the ``state`` it is given, and the detections converted to world points with the
estimated pose, as the vehicle's own software would. The simulator keeps the truth for
everything else (collisions, arrival, the recorded trajectory and the metrics).

Drift model (world frame, z up, metres, radians; ``docs/reliability.md``). A DVL/INS
(or compass/DVL) dead reckoning integrates the measured velocity. Its error is dominated
by biases fixed in the *vehicle's* frame: a scale-factor error of the velocity log (an
error along the track) and a heading or alignment error (across it); the white noise of
the velocity measurement adds a much smaller sqrt(distance) part, neglected here. A
bias makes the error grow in proportion to the distance travelled, which is how drift is
specified ("0.1 % of distance travelled"); the biases wander slowly (sound speed, bottom
type and altitude change the log's scale; the heading error of a compass changes with
heading and local anomalies, that of a gyrocompass with its Schuler and earth-rate
terms). :class:`DeadReckoning` therefore models the error ``e`` after a horizontal path
``s`` (m) as

    de = drift * R(alpha(s)) t(s) ds,    alpha(s + ds) = alpha(s) + sqrt(2 ds / L) N(0, 1)

with ``t`` the unit horizontal direction of the true track, ``R(alpha)`` a rotation by
``alpha`` (rad, counter-clockwise seen from above: 0 along the track, the believed
position runs ahead; pi/2 to the left), and ``alpha`` a random walk with correlation
length ``L`` (m): ``E[cos(alpha(s + l) - alpha(s))] = exp(-l / L)``. So:

- the error grows at exactly ``drift`` metres per metre travelled, and
  ``|e(s)| <= drift * s`` always (equal on a straight track with ``L`` infinite);
- on a straight track ``E|e(s)|^2 = 2 drift^2 L^2 (x - 1 + exp(-x))``, ``x = s / L``:
  ``drift * s`` for ``s << L``, a random walk ``drift * sqrt(2 L s)`` for ``s >> L``;
- the error turns with the vehicle (a bias in its frame): on a closed loop with ``L``
  infinite it returns to zero.

``L`` defaults to :data:`DRIFT_CORRELATION` (1 km: the biases change over hundreds of
metres to kilometres, so over one avoidance run the error stays close to its stated rate;
the walk shows in long runs and in the error's direction turning with the course); a
fault variant's ``drift_correlation_m`` (or a scenario's ``[navigation]
drift_correlation_m``, read when the scenario has one) replaces it. ``alpha(0)``
is ``drift_heading`` (rad) or, when none is given, drawn uniformly from the
run's seed. The walk has a random stream of its own,
``numpy.random.default_rng([seed, DRIFT_STREAM])`` (first the initial angle, drawn even
when one is given, then one normal per step that moves), so the sensor's noise of a
drifting run is the one of the run without drift. Depth is exact (a pressure sensor, no
vertical error, ``s`` is the horizontal path); heading and attitude are taken as exact
for the sensor, so a detection at range r along the true ray direction d becomes
``estimate + r d`` = its true point shifted by the same error. The controller's stored
points therefore smear as the error changes, as on a vehicle; an error that ends larger
than the goal radius leaves the vehicle short of the goal by design (it stops where it
*thinks* the goal is).

:func:`equip` is the simulator's hook (:func:`apfnav.sim.simulate.simulate`): it builds
the run's sensor with the scenario's ``[sensor] dead_beams`` and wraps the controller when
the scenario's ``[navigation] drift`` is > 0. Without either (every scenario written before
them) it returns the sensor of ``make_sensor`` and the controller unchanged, so the run is
the same bit for bit.

:data:`with_faults` is a controller entry for suites (``entry =
"apfnav.sim.navigation:with_faults"``): it runs a registered controller (``controller``,
default ``"potential"``, with its ``overrides``) under a fault variant given as ``params``
(``noise_std``, ``dropout``, ``false_rate``, ``dead_beams``, ``drift``,
``drift_heading_deg``, ``drift_correlation_m``), which replace the scenario's values in
:func:`equip`. One suite then runs the same worlds and seeds under each fault, and
``apfnav report`` pairs each variant with the variant without faults
(``params = { controller = "potential" }``).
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
    "DRIFT_CORRELATION",
    "DRIFT_STREAM",
    "FAULT_KEYS",
    "MIN_CORRELATION",
    "MAX_DRIFT",
    "DeadReckoning",
    "DriftWalk",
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
"""Second word of the seed of the drift walk's random stream (``[seed, this]``)."""

DRIFT_CORRELATION = 1000.0
"""Default correlation length of the drift angle's random walk, m (module docstring)."""

MIN_CORRELATION = 1.0
"""Smallest correlation length, m (shorter: the error's direction would turn faster than
a vehicle's biases change)."""

FAULT_KEYS = ("noise_std", "dropout", "false_rate", "dead_beams", "drift",
              "drift_heading_deg", "drift_correlation_m")
"""The fault parameters of a :data:`with_faults` variant."""


# --------------------------------------------------------------------------- drift


@dataclass(frozen=True)
class DeadReckoning:
    """The parameters of a run's dead-reckoning drift (module docstring): the error grows
    at ``drift`` m per m of horizontal path, in a direction at ``angle`` from the track
    that does a random walk of correlation length ``correlation``.

    Attributes:
        drift: error per metre travelled (0.01 = 1 % of the distance), in [0, MAX_DRIFT].
        angle: initial angle of the error's growth from the track, rad, counter-clockwise
            seen from above (0: along the track, pi/2: to its left).
        correlation: correlation length of the angle's random walk, m, in
            [MIN_CORRELATION, inf] (inf: a fixed angle, the error of constant biases).
        seed: seed of the walk's random stream (``[seed, DRIFT_STREAM]``), an int >= 0.
        dimension: 2 or 3 (the error is (D,), horizontal: z = 0 in 3D).
    """

    drift: float
    angle: float = 0.0
    correlation: float = DRIFT_CORRELATION
    seed: int = 0
    dimension: int = 2

    def __post_init__(self) -> None:
        drift = finite_number(self.drift, "drift", owner="DeadReckoning", low=0.0,
                              high=MAX_DRIFT)
        angle = finite_number(self.angle, "angle", owner="DeadReckoning",
                              low=-4.0 * math.pi, high=4.0 * math.pi)
        corr = self.correlation
        if not (isinstance(corr, int | float | np.floating) and not isinstance(corr, bool)
                and (corr == math.inf or MIN_CORRELATION <= corr <= MAX_LENGTH)):
            raise ConfigError(f"DeadReckoning.correlation: expected a number in "
                              f"[{MIN_CORRELATION:g}, {MAX_LENGTH:g}] m or inf, got {corr!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int | np.integer) \
                or self.seed < 0:
            raise ConfigError(f"DeadReckoning.seed: expected an integer >= 0, got "
                              f"{self.seed!r}")
        if self.dimension not in (2, 3):
            raise ConfigError(f"DeadReckoning.dimension: expected 2 or 3, got "
                              f"{self.dimension!r}")
        object.__setattr__(self, "drift", drift)
        object.__setattr__(self, "angle", angle)
        object.__setattr__(self, "correlation", float(corr))
        object.__setattr__(self, "seed", int(self.seed))

    @classmethod
    def for_run(cls, drift: float, dimension: int, seed: int,
                heading: float | None = None,
                correlation: float | None = None) -> DeadReckoning:
        """The drift of a run: initial angle ``heading`` (rad from the track, counter-
        clockwise) or, when None, one drawn uniformly from ``seed`` (the walk's stream);
        ``correlation`` m (None: :data:`DRIFT_CORRELATION`)."""
        if heading is None:
            heading = float(cls._stream(int(seed)).uniform(0.0, 2.0 * math.pi))
        else:
            heading = finite_number(heading, "drift_heading", owner="DeadReckoning",
                                    low=-4.0 * math.pi, high=4.0 * math.pi)
        corr = DRIFT_CORRELATION if correlation is None else correlation
        return cls(drift, heading, corr, int(seed), int(dimension))

    @staticmethod
    def _stream(seed: int) -> np.random.Generator:
        return np.random.default_rng([int(seed), DRIFT_STREAM])

    def walk(self) -> DriftWalk:
        """A new error walk from zero error (its own random stream, from the seed)."""
        return DriftWalk(self)


class DriftWalk:
    """The error of one run, advanced step by step with the true displacement.

    Attributes:
        error: (D,) estimate minus truth, m, world frame (z = 0).
        travelled: horizontal path length so far, m.
        angle: present angle of the error's growth from the track, rad.
    """

    def __init__(self, model: DeadReckoning) -> None:
        self.model = model
        self._rng = DeadReckoning._stream(model.seed)
        self._rng.uniform(0.0, 2.0 * math.pi)  # the seeded initial angle's draw
        self.angle = model.angle
        self.travelled = 0.0
        self.error = np.zeros(model.dimension)
        self._sigma = (0.0 if model.correlation == math.inf
                       else math.sqrt(2.0 / model.correlation))

    def advance(self, displacement: Any) -> np.ndarray:
        """Add a true displacement (m, (D,), world frame) and return the new error."""
        d = np.asarray(displacement, dtype=float)
        dx, dy = float(d[0]), float(d[1])
        ds = math.hypot(dx, dy)
        if not ds > 0.0 or not math.isfinite(ds):
            return self.error
        c, s = math.cos(self.angle), math.sin(self.angle)
        k = self.model.drift  # drift * ds * R(angle) (d / ds)
        self.error = self.error.copy()
        self.error[0] += k * (c * dx - s * dy)
        self.error[1] += k * (s * dx + c * dy)
        self.travelled += ds
        if self._sigma > 0.0:
            self.angle += self._sigma * math.sqrt(ds) * float(self._rng.standard_normal())
        return self.error


class DriftingController:
    """A controller given the dead-reckoned pose instead of the true one.

    Each :meth:`step` advances the run's :class:`DriftWalk` with the displacement from
    the previous step's true position, then calls the wrapped controller with
    ``position + e``, the detections shifted by ``e`` and the ``state`` with that
    position (see the module docstring). Other attributes (``memory``, ``name``, ...)
    are the wrapped controller's.
    """

    def __init__(self, controller: Any, model: DeadReckoning) -> None:
        self.controller = controller
        self.model = model
        self.walk = model.walk()
        self._last: np.ndarray | None = None

    def __getattr__(self, name: str) -> Any:
        if name in ("controller", "model", "walk", "_last"):  # not yet set
            raise AttributeError(name)
        return getattr(self.controller, name)

    @property
    def error(self) -> np.ndarray:
        """Present estimate minus truth, m, (D,)."""
        return self.walk.error

    @property
    def travelled(self) -> float:
        """Horizontal path length so far, m."""
        return self.walk.travelled

    def reset(self) -> None:
        """Reset the wrapped controller and the dead reckoning (a new walk, zero error)."""
        self.controller.reset()
        self.walk = self.model.walk()
        self._last = None

    def step(self, position: Any, detections: Any, t: float, state: Any = None) -> Any:
        """The wrapped controller's command for the estimated pose (true ``position``,
        m, world frame; ``detections`` (N, D) world points from the true pose)."""
        p = np.asarray(position, dtype=float)
        if self._last is not None:
            self.walk.advance(p - self._last)
        self._last = p.copy()
        e = self.walk.error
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
        drift_heading_deg: initial angle of the drift's growth from the track, deg,
            counter-clockwise (0: along the track; None: from the seed).
        drift_correlation_m: correlation length of the drift angle's random walk, m, in
            [MIN_CORRELATION, MAX_LENGTH] (None: the scenario's, else DRIFT_CORRELATION).
    """

    noise_std: float | None = None
    dropout: float | None = None
    false_rate: float | None = None
    dead_beams: tuple[int, ...] | None = None
    drift: float | None = None
    drift_heading_deg: float | None = None
    drift_correlation_m: float | None = None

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
        corr = params.get("drift_correlation_m")
        if corr is not None:
            corr = finite_number(corr, "drift_correlation_m", owner=owner,
                                 low=MIN_CORRELATION, high=MAX_LENGTH)
        return cls(num("noise_std", MAX_LENGTH), num("dropout", 1.0), num("false_rate", 1.0),
                   dead, num("drift", MAX_DRIFT), heading, corr)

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
             drift_heading_deg: float | None = None,
             drift_correlation_m: float | None = None,
             vehicle: Any = None) -> FaultedController:
    """A registered controller run under a fault variant (see the module docstring)."""
    params = {"controller": controller, "overrides": overrides, "noise_std": noise_std,
              "dropout": dropout, "false_rate": false_rate, "dead_beams": dead_beams,
              "drift": drift, "drift_heading_deg": drift_heading_deg,
              "drift_correlation_m": drift_correlation_m}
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
    parameters and drift (rate, initial angle, correlation length) with its own and is
    unwrapped; a drift > 0 (the scenario's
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
    corr = getattr(nav, "drift_correlation_m", None)  # a scenario field, when there is one
    faults = getattr(ctrl, "injected_faults", None)
    if isinstance(ctrl, FaultedController):
        ctrl = ctrl.controller
    if isinstance(faults, Faults):
        changes.update(faults.sensor_changes)
        if faults.drift is not None:
            drift = faults.drift
            heading_deg = faults.drift_heading_deg
        if faults.drift_correlation_m is not None:
            corr = faults.drift_correlation_m
    if changes:
        sensor = sensor.with_errors(**changes)
    if drift > 0.0:
        heading = None if heading_deg is None else math.radians(float(heading_deg))
        model = DeadReckoning.for_run(drift, int(scenario.dimension), int(seed), heading,
                                      None if corr is None else float(corr))
        ctrl = DriftingController(ctrl, model)
    return sensor, ctrl
