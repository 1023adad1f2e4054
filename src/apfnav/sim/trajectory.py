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
    """Appends rows in Python lists; :meth:`freeze` makes the arrays once.

    Decimation (``every`` > 1, a long run): a row is kept when its index (the dynamics
    step, from 0) is a multiple of ``every``, when the controller's mode or escape count
    differs from the previous row's, and the last row always; the others are dropped.
    What the metrics read of every row (time, position, actuators, escapes) is then
    copied into arrays of ``rows`` rows (the run's most, ``dimension`` D) and given back
    by :meth:`full`, so the metrics are those of the undecimated run bit for bit; hit
    rows index the kept rows (the last kept row at or before the scan).
    """

    def __init__(self, actuator_names: tuple[str, ...], energy_weights: np.ndarray,
                 every: int = 1, rows: int = 0, dimension: int = 3) -> None:
        self.actuator_names = tuple(actuator_names)
        self.energy_weights = np.asarray(energy_weights, dtype=float)
        self._rows: list[tuple] = []
        self._hits: list[np.ndarray] = []
        self._hit_rows: list[np.ndarray] = []
        self._returns: list[tuple[int, np.ndarray]] = []
        self.every = int(every)
        if self.every < 1:
            raise ValueError(f"every: expected an integer >= 1, got {every!r}")
        self._n = 0  # rows seen (kept or not)
        if self.decimated:
            A = len(self.actuator_names)
            self._kept: list[int] = []
            self._tail: tuple[int, tuple] | None = None
            self._last_event: tuple[str, int] | None = None
            self._ft = np.empty(rows)
            self._fp = np.empty((rows, dimension))
            self._fa = np.empty((rows, A))
            self._fe = np.empty(rows, dtype=np.int64)
            self.record = self._record_decimated  # type: ignore[method-assign]

    @property
    def decimated(self) -> bool:
        """True when rows are dropped (``every`` > 1)."""
        return self.every > 1

    def record(self, state, mode: str, w_d: float, memory_size: int, detections: int,
               escapes: int) -> None:
        """One row from a VehicleState and the command in force."""
        self._rows.append((state.t, state.position, state.attitude, state.speed,
                           state.actuators, mode, w_d, memory_size, detections, escapes))

    def _record_decimated(self, state, mode: str, w_d: float, memory_size: int,
                          detections: int, escapes: int) -> None:
        """:meth:`record` with decimation (class docstring)."""
        i = self._n
        if i >= self._ft.shape[0]:
            raise ValueError(f"rows: the recorder holds {self._ft.shape[0]} rows, got more")
        self._n = i + 1
        self._ft[i] = state.t
        self._fp[i] = state.position
        self._fa[i] = state.actuators
        self._fe[i] = escapes
        row = (state.t, state.position, state.attitude, state.speed, state.actuators, mode,
               w_d, memory_size, detections, escapes)
        event = (mode, escapes)
        if i % self.every == 0 or event != self._last_event:
            self._rows.append(row)
            self._kept.append(i)
        self._last_event = event
        self._tail = (i, row)

    def _row(self) -> int:
        """Index of the current row among every row seen (kept or not)."""
        return self._n if self.decimated else len(self._rows)

    def record_hits(self, points: np.ndarray) -> None:
        """Detection points of the scan taken at the current row."""
        if points.shape[0]:
            self._hits.append(points)
            self._hit_rows.append(np.full(points.shape[0], self._row(), dtype=np.int64))

    def record_returns(self, points: np.ndarray) -> None:
        """Keep a reference to the detection points of the scan taken at the current row,
        whatever ``record_hits``: one list append per control step (no copy), read back by
        :meth:`returns` only when needed (the collision-cause metrics of a collided run).
        ``points`` must not be modified afterwards (the sensor makes a new array per scan).
        """
        if points.shape[0]:
            self._returns.append((self._row(), points))

    def returns(self, dimension: int) -> tuple[np.ndarray, np.ndarray]:
        """Every recorded return: points (H, D), m, and the row (H,) at which each was
        seen (the vehicle's position and time at that row are the trajectory's)."""
        if not self._returns:
            return np.empty((0, dimension)), np.empty(0, dtype=np.int64)
        rows = np.repeat(np.fromiter((r for r, _ in self._returns), dtype=np.int64,
                                     count=len(self._returns)),
                         [p.shape[0] for _, p in self._returns])
        return np.concatenate([p for _, p in self._returns]), rows

    def kept_index(self, rows: np.ndarray) -> np.ndarray:
        """The index among the kept rows of the last kept row at or before each of
        ``rows`` (indices among every row seen), int64; ``rows`` itself without
        decimation."""
        rows = np.asarray(rows, dtype=np.int64)
        if not self.decimated:
            return rows
        kept = np.asarray(self._kept, dtype=np.int64)
        return np.searchsorted(kept, rows, side="right").astype(np.int64) - 1

    def full(self, dimension: int) -> Trajectory:
        """A decimated run's every row as far as the metrics read it (:mod:`apfnav.sim.
        metrics`: ``t``, ``position``, ``actuators``, ``escapes``; the other columns are
        empty): the metrics of the undecimated run, bit for bit. Without decimation:
        :meth:`freeze`."""
        if not self.decimated:
            return self.freeze(dimension)
        n, A = self._n, len(self.actuator_names)
        return Trajectory(
            t=self._ft[:n], position=self._fp[:n].reshape(-1, dimension),
            attitude=np.empty((0, 3)), speed=np.empty(0),
            actuators=self._fa[:n].reshape(-1, A), actuator_names=self.actuator_names,
            energy_weights=self.energy_weights, mode=np.empty(0, dtype=str),
            w_d=np.empty(0), memory_size=np.empty(0, dtype=np.int64),
            detections=np.empty(0, dtype=np.int64), escapes=self._fe[:n],
            hits=np.empty((0, dimension)), hit_rows=np.empty(0, dtype=np.int64))

    def freeze(self, dimension: int) -> Trajectory:
        rows = self._rows
        hit_rows = self._hit_rows
        if self.decimated and self._tail is not None:
            if self._kept[-1] != self._tail[0]:  # the last row, always kept
                rows.append(self._tail[1])
                self._kept.append(self._tail[0])
            hit_rows = [self.kept_index(r) for r in hit_rows]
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
            hit_rows=(np.concatenate(hit_rows) if hit_rows
                      else np.empty(0, dtype=np.int64)),
        )
