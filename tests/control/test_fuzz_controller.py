"""Controller fuzzing: random valid configurations of every descent, on both backends,
fed hostile inputs (NaN and inf rows, duplicates, points at the vehicle, far and near
points, repeated and huge time steps). Every step gives a finite unit direction, or
apfnav's own error for an input that is wrong (never a foreign exception)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apfnav import AvoidanceController, ControllerConfig, PlainPotential
from apfnav.control import jit
from apfnav.errors import ApfnavError

CASES = 120
"""Random configurations per backend; each runs 40 hostile steps (about 10,000 steps)."""


def _config(rng: np.random.Generator, dim: int) -> ControllerConfig:
    descents = ["gradient", "reachable"] + (["lookahead"] if dim == 2 else [])
    descent = descents[int(rng.integers(len(descents)))]
    values: dict[str, object] = {
        "sensor_range": float(rng.uniform(1.0, 60.0)),
        "w_o": float(10 ** rng.uniform(-2, 1)),
        "w_d": float(10 ** rng.uniform(-1, 1)),
        "capacity": int(rng.integers(1, 80)),
        "braking_factor": float(rng.uniform(0, 1)),
        "confirm_hits": int(rng.integers(1, 4)),
        "escape_scale": str(rng.choice(["goal", "unit"])),
        "escape_weights": str(rng.choice(["goal", "both"])),
        "memory_relevance": str(rng.choice(["goal", "distance"])),
        "alternation_steps": int(rng.integers(0, 6)),
        "descent": descent,
        "body_radius": float(rng.uniform(0, 0.5)),
    }
    if rng.random() < 0.3:
        values["repulsion_law"] = "clearance"
        values["influence_distance"] = float(values["body_radius"]) + float(rng.uniform(0.5, 5))
    if descent == "reachable":
        values["reaction_distance"] = float(rng.uniform(0.5, 25.0))
        values["reach_horizon"] = float(rng.uniform(2.0, 70.0))
        values["reach_carry_turn"] = bool(rng.random() < 0.5)
        values["reach_truncate"] = bool(rng.random() < 0.5)
    if descent == "lookahead":
        values["lookahead_directions"] = int(rng.integers(4, 40))
    if rng.random() < 0.3:
        values["speed_clearance"] = float(rng.uniform(0.1, 3.0))
        values["slow_clearance"] = float(rng.uniform(0.0, 2.0))
    return ControllerConfig(**values)


def _detections(rng: np.random.Generator, x: np.ndarray, dim: int) -> np.ndarray:
    n = int(rng.integers(0, 12))
    det = x + rng.normal(0.0, float(10 ** rng.uniform(-3, 2)), (n, dim))
    if n:
        kind = rng.random()
        if kind < 0.15:
            det[int(rng.integers(n))] = np.nan  # a no-return
        elif kind < 0.25:
            det[int(rng.integers(n))] = np.inf
        elif kind < 0.4:
            det[int(rng.integers(n))] = x  # a point at the vehicle
        elif kind < 0.5:
            det = np.vstack([det, det])  # duplicates
        elif kind < 0.6:
            det[int(rng.integers(n))] = x + 1e9  # very far
    return det


@pytest.mark.parametrize("compiled", [False, True])
@pytest.mark.parametrize("dim", [2, 3])
def test_every_descent_survives_hostile_steps_on_both_backends(compiled, dim):
    if compiled:
        pytest.importorskip("numba")
    jit.set_enabled(compiled)
    try:
        rng = np.random.default_rng(1000 * dim + int(compiled))
        for _ in range(CASES):
            cfg = _config(rng, dim)
            goal = rng.uniform(-50, 50, dim)
            for ctrl in (AvoidanceController(cfg, goal), PlainPotential(cfg, goal)):
                x = rng.uniform(-50, 50, dim)
                t = 0.0
                for _step in range(40):
                    det = _detections(rng, x, dim)
                    t += float(rng.choice([0.0, 0.1, 1e-9, 1e6]))  # repeated, tiny, huge
                    cmd = ctrl.step(x, det, t, None)
                    d = cmd.direction
                    assert d.shape == (dim,) and np.isfinite(d).all()
                    assert math.isclose(float(d @ d), 1.0, rel_tol=1e-9)
                    assert 0.0 < cmd.speed <= 1.0
                    x = x + float(rng.uniform(0, 2)) * d
    finally:
        jit.set_enabled(None)  # back to the environment's default


@pytest.mark.parametrize("bad", [
    {"position": [np.nan, 0.0]}, {"position": [0.0, 0.0, 0.0]}, {"t": -1.0},
    {"t": math.inf}, {"t": "now"}, {"detections": np.zeros((3, 3))},
])
def test_a_wrong_input_is_apfnavs_own_error(bad):
    ctrl = AvoidanceController(ControllerConfig(), [10.0, 0.0])
    ctrl.step([0.0, 0.0], None, 0.0)
    args = {"position": [0.0, 0.0], "detections": None, "t": 0.1, **bad}
    with pytest.raises(ApfnavError):
        ctrl.step(args["position"], args["detections"], args["t"])
