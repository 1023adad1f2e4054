"""The recorded trajectory of one simulation: plain column arrays, one row per dynamics step.

Recording is kept apart from dynamics and plotting: the simulation loop appends to a
:class:`TrajectoryRecorder`, which freezes into a :class:`Trajectory`. Metrics
(:mod:`apfnav.sim.metrics`) and plots read a ``Trajectory`` only; nothing recomputes the run.
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["Trajectory", "TrajectoryRecorder"]


@dataclass(frozen=True)
class Trajectory:
    """Columns of a run (world frame, z up, m, s, rad).

    Attributes:
        t: (K,) time, s.
        position: (K, D) m.
        attitude: (K, 3) roll, pitch, yaw, rad.
        speed: (K,) forward speed, m/s.
        actuators: (K, A) actuator positions, units per ``actuator_names``.
        actuator_names: names of the A actuator columns.
        energy_weights: (A,) weights of the energy index (see :mod:`apfnav.sim.metrics`).
        mode: (K,) controller mode in force at each row.
        w_d: (K,) destination weight in force (NaN where the controller has none).
        memory_size: (K,) stored obstacle coordinates after the latest control step.
        detections: (K,) detections returned by the latest sensor scan.
        escapes: (K,) deadlock escapes (or sequences) started so far.
        hits: (H, D) every detection point seen, world frame, m.
        hit_rows: (H,) the row index at which each hit was seen.
    """

    t: np.ndarray
    position: np.ndarray
    attitude: np.ndarray
    speed: np.ndarray
    actuators: np.ndarray
    actuator_names: tuple[str, ...]
    energy_weights: np.ndarray
    mode: np.ndarray
    w_d: np.ndarray
    memory_size: np.ndarray
    detections: np.ndarray
    escapes: np.ndarray
    hits: np.ndarray = field(repr=False)
    hit_rows: np.ndarray = field(repr=False)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def dimension(self) -> int:
        """2 or 3."""
        return int(self.position.shape[1])

    def columns(self) -> dict[str, np.ndarray]:
        """The table as named 1-D columns (x, y[, z], roll, pitch, yaw, actuators...)."""
        cols: dict[str, np.ndarray] = {"t": self.t}
        for i, axis in enumerate("xyz"[: self.dimension]):
            cols[axis] = self.position[:, i]
        for i, name in enumerate(("roll", "pitch", "yaw")):
            cols[name] = self.attitude[:, i]
        cols["speed"] = self.speed
        for i, name in enumerate(self.actuator_names):
            cols[f"act_{name}"] = self.actuators[:, i]
        cols["mode"] = self.mode
        cols["w_d"] = self.w_d
        cols["memory_size"] = self.memory_size
        cols["detections"] = self.detections
        cols["escapes"] = self.escapes
        return cols

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Write the table as CSV (atomically: a temporary file, then a rename)."""
        path = Path(path)
        cols = self.columns()
        tmp = path.with_name(path.name + ".part")
        with tmp.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(cols)
            for row in zip(*(c.tolist() for c in cols.values()), strict=True):
                w.writerow(row)
        os.replace(tmp, path)
        return path


class TrajectoryRecorder:
    """Appends rows in Python lists; :meth:`freeze` makes the arrays once."""

    def __init__(self, actuator_names: tuple[str, ...], energy_weights: np.ndarray) -> None:
        self.actuator_names = tuple(actuator_names)
        self.energy_weights = np.asarray(energy_weights, dtype=float)
        self._rows: list[tuple] = []
        self._hits: list[np.ndarray] = []
        self._hit_rows: list[np.ndarray] = []
        self._returns: list[tuple[int, np.ndarray]] = []

    def record(self, state, mode: str, w_d: float, memory_size: int, detections: int,
               escapes: int) -> None:
        """One row from a VehicleState and the command in force."""
        self._rows.append((state.t, state.position, state.attitude, state.speed,
                           state.actuators, mode, w_d, memory_size, detections, escapes))

    def record_hits(self, points: np.ndarray) -> None:
        """Detection points of the scan taken at the current row."""
        if points.shape[0]:
            self._hits.append(points)
            self._hit_rows.append(np.full(points.shape[0], len(self._rows), dtype=np.int64))

    def record_returns(self, points: np.ndarray) -> None:
        """Keep a reference to the detection points of the scan taken at the current row,
        whatever ``record_hits``: one list append per control step (no copy), read back by
        :meth:`returns` only when needed (the collision-cause metrics of a collided run).
        ``points`` must not be modified afterwards (the sensor makes a new array per scan).
        """
        if points.shape[0]:
            self._returns.append((len(self._rows), points))

    def returns(self, dimension: int) -> tuple[np.ndarray, np.ndarray]:
        """Every recorded return: points (H, D), m, and the row (H,) at which each was
        seen (the vehicle's position and time at that row are the trajectory's)."""
        if not self._returns:
            return np.empty((0, dimension)), np.empty(0, dtype=np.int64)
        rows = np.repeat(np.fromiter((r for r, _ in self._returns), dtype=np.int64,
                                     count=len(self._returns)),
                         [p.shape[0] for _, p in self._returns])
        return np.concatenate([p for _, p in self._returns]), rows

    def freeze(self, dimension: int) -> Trajectory:
        rows = self._rows
        cols = list(zip(*rows, strict=True)) if rows else [[] for _ in range(10)]
        A = len(self.actuator_names)
        return Trajectory(
            t=np.asarray(cols[0], dtype=float),
            position=np.asarray(cols[1], dtype=float).reshape(-1, dimension),
            attitude=np.asarray(cols[2], dtype=float).reshape(-1, 3),
            speed=np.asarray(cols[3], dtype=float),
            actuators=np.asarray(cols[4], dtype=float).reshape(-1, A),
            actuator_names=self.actuator_names,
            energy_weights=self.energy_weights,
            mode=np.asarray(cols[5], dtype=str),
            w_d=np.asarray(cols[6], dtype=float),
            memory_size=np.asarray(cols[7], dtype=np.int64),
            detections=np.asarray(cols[8], dtype=np.int64),
            escapes=np.asarray(cols[9], dtype=np.int64),
            hits=(np.concatenate(self._hits) if self._hits else np.empty((0, dimension))),
            hit_rows=(np.concatenate(self._hit_rows) if self._hit_rows
                      else np.empty(0, dtype=np.int64)),
        )
