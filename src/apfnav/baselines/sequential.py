"""Sequential operation: the preset avoidance sequence the paper compares against (section 4).

Triggered by a detection ahead, it runs a fixed sequence of phases, each for a fixed acting
time: **turn** (change of direction by ``turn_angle`` to the freer side), **up** (climb at
``climb_angle`` on the new heading), **straight** (level on the new heading), **down**
(descend at ``climb_angle``, until back at the depth where the sequence began or for
``down_time`` at most), then **track** (head for the goal). If an obstacle is still detected
ahead when a sequence ends, it starts again. The acting times are tuned once, for the
vertical scenario, and used unchanged everywhere (the paper's point: a preset sequence does
not adapt to the obstacle's shape).

Same ``step()`` contract as the potential controllers; it needs the vehicle heading, so it
reads ``state.yaw`` when a :class:`~apfnav.sim.state.VehicleState` is passed (otherwise the
heading is taken from the last commanded direction). 3D only (it moves up and down).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from apfnav.control.base import Command
from apfnav.control.inputs import as_detections, as_vector
from apfnav.control.limits import MAX_DURATION, MAX_LENGTH, MIN_MAGNITUDE
from apfnav.errors import ConfigError, InputError, unknown_names

__all__ = ["SequentialConfig", "SequentialOperation", "PHASES"]

ANGLE_FIELDS = ("trigger_cone", "turn_angle", "climb_angle")
"""Fields in radians in code, given as ``<name>_deg`` in scenario files."""

_HIGH: dict[str, tuple[float, str]] = {
    "trigger_range": (MAX_LENGTH, "m"), "trigger_cone": (math.pi, "rad"),
    "turn_angle": (math.pi, "rad"), "climb_angle": (math.pi / 2, "rad"),
    "turn_time": (MAX_DURATION, "s"), "up_time": (MAX_DURATION, "s"),
    "straight_time": (MAX_DURATION, "s"), "down_time": (MAX_DURATION, "s"),
    "side_deadband": (MAX_LENGTH, "m"),
}
# Largest value of each field (its unit): lengths and times as for the controller
# (apfnav.control.limits), angles a half turn (the climb a quarter, checked below).

PHASES = ("track", "turn", "up", "straight", "down")
"""Modes a :class:`SequentialOperation` reports, in sequence order (track = head for goal)."""


@dataclass(frozen=True)
class SequentialConfig:
    """Acting times and angles of the sequence (s, rad, m).

    The defaults were tuned once, on the built-in ``vertical-3d`` scenario (a grid over
    trigger range, turn, up and straight times, keeping the fastest setting that clears
    the ridge by at least 1 m), and are used unchanged everywhere else.

    Limits: every value is a finite number >= 0 (``trigger_range`` and ``trigger_cone``
    > 0), non-zero ones >= 1e-12; lengths <= 1e6 m, times <= 1e8 s, angles <= pi rad
    (``climb_angle`` < pi/2); anything else raises :class:`ConfigError` naming the field.

    Attributes:
        trigger_range: a detection closer than this (m) and inside ``trigger_cone`` of the
            heading starts the sequence.
        trigger_cone: half-angle of the cone ahead that counts, rad.
        turn_angle: change of direction, rad (the side with fewer detections; left on a tie).
        side_deadband: triggering detections within this lateral distance of the heading
            line, m, count for neither side (a point dead ahead says nothing about the
            freer side; without it, the sign of rounding dust in its lateral offset, about
            1e-21 m, chose the side, and a sensor's noise flipped the choice run to run).
        turn_time: acting time of the turn, s.
        climb_angle: flight-path angle of the up and down phases, rad.
        up_time: acting time of the climb, s.
        straight_time: acting time of the straight phase, s.
        down_time: longest acting time of the descent, s (it ends earlier once back at the
            depth where the sequence began).
    """

    trigger_range: float = 30.0
    trigger_cone: float = math.radians(40.0)
    turn_angle: float = math.radians(30.0)
    turn_time: float = 2.0
    climb_angle: float = math.radians(25.0)
    up_time: float = 25.0
    straight_time: float = 5.0
    down_time: float = 40.0
    side_deadband: float = 0.5

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise ConfigError(f"{f.name}: expected a finite number, got {v!r}")
            try:
                x = float(v)
            except OverflowError:  # an int beyond the float range
                x = math.inf if v > 0 else -math.inf
            if math.isnan(x) or (math.isinf(x) and isinstance(v, float)):
                raise ConfigError(f"{f.name}: expected a finite number, got {v!r}")
            if x < 0 or (x == 0 and f.name in ("trigger_range", "trigger_cone")):
                raise ConfigError(f"{f.name}: expected a value > 0, got {v!r}")
            high, unit = _HIGH[f.name]
            if x > high:
                raise ConfigError(f"{f.name}: expected a value <= {high:g} {unit}, got {v!r}")
            if 0 < x < MIN_MAGNITUDE:
                raise ConfigError(f"{f.name}: expected 0 or a value >= {MIN_MAGNITUDE:g} "
                                  f"(smaller numbers underflow), got {v!r}")
        if self.climb_angle >= math.pi / 2:
            raise ConfigError(f"climb_angle: expected < pi/2 rad, got {self.climb_angle!r}")

    @classmethod
    def from_table(cls, table: dict[str, Any]) -> SequentialConfig:
        """From a scenario file's ``[sequential]`` table: angles are given in degrees, as
        ``<name>_deg`` (``turn_angle_deg``, ``climb_angle_deg``, ``trigger_cone_deg``)."""
        values: dict[str, Any] = {}
        for key, value in table.items():
            name = key[:-4] if key.endswith("_deg") else key
            if key.endswith("_deg") and name in ANGLE_FIELDS:
                if isinstance(value, bool) or not isinstance(value, int | float):
                    raise ConfigError(f"{key}: expected a number of degrees, got {value!r}")
                try:
                    values[name] = math.radians(value)
                except OverflowError:  # an int beyond the float range
                    raise ConfigError(f"{key}: expected a value <= 180 deg, got "
                                      f"{value!r}") from None
            elif name in ANGLE_FIELDS:
                raise ConfigError(f"{key}: angles are given in degrees in files: use {key}_deg")
            else:
                values[key] = value
        return cls().with_overrides(**values)

    @classmethod
    def file_keys(cls) -> list[str]:
        """The keys a ``[sequential]`` table accepts."""
        return sorted(f"{f.name}_deg" if f.name in ANGLE_FIELDS else f.name for f in fields(cls))

    def with_overrides(self, **overrides: Any) -> SequentialConfig:
        """A copy with some fields replaced; unknown names raise :class:`ConfigError`."""
        valid = [f.name for f in fields(self) if f.init]
        unknown = [k for k in overrides if k not in valid]
        if unknown:
            raise ConfigError(unknown_names(unknown, valid, "sequential parameter"))
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(overrides)
        return SequentialConfig(**values)


class SequentialOperation:
    """The sequential-operation baseline (turn, up, straight, down, then the goal).

    Args:
        config: acting times (``None``: defaults, tuned for ``vertical-3d``).
        destination: (3,) world-frame destination, m.
    """

    def __init__(self, config: SequentialConfig | None, destination: ArrayLike) -> None:
        self.config = config if config is not None else SequentialConfig()
        if not isinstance(self.config, SequentialConfig):
            raise InputError(
                f"config: expected a SequentialConfig, got {type(self.config).__name__}"
            )
        self.destination = as_vector(destination, "destination", 3)
        self.dimension = 3
        self.reset()

    def reset(self) -> None:
        """Back to tracking the goal, no sequence running."""
        self.mode = "track"
        self._phase_t0 = 0.0
        self._heading = 0.0
        self._depth0 = 0.0
        self._last: np.ndarray | None = None
        self.sequences = 0

    def _yaw(self, state: object | None) -> float:
        if state is not None and hasattr(state, "yaw"):
            return float(state.yaw)  # type: ignore[attr-defined]
        if self._last is not None:
            return math.atan2(self._last[1], self._last[0])
        g = self.destination
        return math.atan2(g[1], g[0])

    def _ahead(self, x: np.ndarray, det: np.ndarray, yaw: float) -> tuple[bool, float]:
        """(an obstacle is ahead within trigger range, lateral balance: + means more left)."""
        if det.shape[0] == 0:
            return False, 0.0
        rel = det - x
        dist = np.linalg.norm(rel, axis=1)
        h = np.array([math.cos(yaw), math.sin(yaw), 0.0])
        cos = (rel @ h) / np.maximum(dist, 1e-9)
        hit = (dist < self.config.trigger_range) & (cos > math.cos(self.config.trigger_cone))
        if not hit.any():
            return False, 0.0
        lateral = rel[hit] @ np.array([-math.sin(yaw), math.cos(yaw), 0.0])
        lateral[np.abs(lateral) <= self.config.side_deadband] = 0.0  # dead ahead: no side
        return True, float(np.sign(lateral).sum())

    def step(self, position: ArrayLike, detections: ArrayLike | None, t: float = 0.0,
             state: object | None = None) -> Command:
        """One control step: returns the phase's direction; ``mode`` is the phase name,
        ``w_d`` is NaN (no weights), ``memory_size`` the detections seen this step and
        ``escapes`` the sequences started."""
        cfg = self.config
        x = as_vector(position, "position", 3)
        det = as_detections(detections, 3)
        yaw = self._yaw(state)
        seen, balance = self._ahead(x, det, yaw)
        elapsed = t - self._phase_t0
        if self.mode == "track" and seen:
            self._start(t, x, yaw, balance)
        elif self.mode == "turn" and elapsed >= cfg.turn_time:
            self._enter("up", t)
        elif self.mode == "up" and elapsed >= cfg.up_time:
            self._enter("straight", t)
        elif self.mode == "straight" and elapsed >= cfg.straight_time:
            self._enter("down", t)
        elif self.mode == "down" and (elapsed >= cfg.down_time or x[2] <= self._depth0):
            if seen:
                self._start(t, x, yaw, balance)
            else:
                self._enter("track", t)
        d = self._direction(x)
        self._last = d
        return Command(d, self.mode, math.nan, int(det.shape[0]), self.sequences)

    def _start(self, t: float, x: np.ndarray, yaw: float, balance: float) -> None:
        side = -1.0 if balance > 0 else 1.0  # obstacles more to the left: turn right
        self._heading = yaw + side * self.config.turn_angle
        if self.mode == "track":  # a re-trigger keeps the depth of the first sequence
            self._depth0 = float(x[2])
        self.sequences += 1
        self._enter("turn", t)

    def _enter(self, mode: str, t: float) -> None:
        self.mode = mode
        self._phase_t0 = t

    def _direction(self, x: np.ndarray) -> np.ndarray:
        cfg = self.config
        if self.mode == "track":
            rel = self.destination - x
            n = float(np.linalg.norm(rel))
            return rel / n if n > 1e-12 else (self._last if self._last is not None
                                              else np.array([1.0, 0.0, 0.0]))
        elev = {"turn": 0.0, "up": cfg.climb_angle, "straight": 0.0,
                "down": -cfg.climb_angle}[self.mode]
        c = math.cos(elev)
        return np.array([c * math.cos(self._heading), c * math.sin(self._heading),
                         math.sin(elev)])
