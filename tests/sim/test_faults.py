"""Sensor faults of apfnav.sim.sensors: dead beams (never return, leave the other rays'
randomness unchanged) and with_errors (a checked copy with other error parameters)."""

from __future__ import annotations

import numpy as np
import pytest

from apfnav.errors import ConfigError
from apfnav.sim.sensors import PAPER_BEAMS, Beam, BeamSensor, LidarSensor, OmniSensor
from apfnav.sim.state import VehicleState
from apfnav.sim.world import Box, Circle, World


def state(position, yaw: float = 0.0) -> VehicleState:
    p = np.asarray(position, dtype=float)
    return VehicleState(0.0, p, np.zeros_like(p), np.array([0.0, 0.0, yaw]), 1.0, np.zeros(0))


def room_3d() -> World:
    """Walls 20 m away on every side and a seabed 10 m below: every paper beam hits."""
    return World([
        Box([20, -50, -50], [21, 50, 50]), Box([-21, -50, -50], [-20, 50, 50]),
        Box([-50, 20, -50], [50, 21, 50]), Box([-50, -21, -50], [50, -20, 50]),
        Box([-50, -50, -11], [50, 50, -10]),
    ], 3)


def ring_2d() -> World:
    """A circle of 12 discs around the origin: many omni rays hit."""
    a = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    return World([Circle([6 * np.cos(t), 6 * np.sin(t)], 2.0) for t in a], 2)


def by_beam(det) -> dict[int, list[tuple]]:
    out: dict[int, list[tuple]] = {}
    for b, p, r in zip(det.beams.tolist(), det.points.tolist(), det.ranges.tolist(),
                       strict=True):
        out.setdefault(b, []).append((tuple(p), r))
    return out


def test_a_dead_beam_never_returns_and_the_others_see_the_same():
    beams = tuple(Beam(b.azimuth, b.elevation, 0.2, 7) for b in PAPER_BEAMS)
    errors = {"noise_std": 0.3, "dropout": 0.2, "false_rate": 0.05}
    ok = BeamSensor(beams, range=30.0, **errors)
    dead = BeamSensor(beams, range=30.0, dead_beams=[0], **errors)
    world, s = room_3d(), state([0.0, 0.0, 0.0])
    for seed in range(5):
        a = by_beam(ok.sense(world, s, np.random.default_rng(seed)))
        b = by_beam(dead.sense(world, s, np.random.default_rng(seed)))
        assert 0 in a and 0 not in b  # the forward beam saw the wall; dead, nothing
        assert {k: v for k, v in a.items() if k != 0} == b  # same noise, dropouts, echoes
    # spurious echoes on every ray: still nothing from the dead beam
    always = BeamSensor(PAPER_BEAMS, range=30.0, false_rate=1.0, dead_beams=(1, 2))
    det = always.sense(World([], 3), s, np.random.default_rng(0))
    assert det.beams.tolist() == [0]


def test_dead_rays_of_omni_and_lidar_sensors():
    world = ring_2d()
    omni = OmniSensor(range=10.0, rays=36)
    det = omni.sense(world, state([0.0, 0.0]))
    seen = set(det.beams.tolist())
    dead = sorted(seen)[:3]
    det2 = OmniSensor(range=10.0, rays=36, dead_beams=dead).sense(world, state([0.0, 0.0]))
    assert set(det2.beams.tolist()) == seen - set(dead)
    lidar = LidarSensor(rays=90, range=10.0, dead_beams=list(range(45)))  # the right half
    d3 = lidar.sense(world, state([0.0, 0.0]))
    assert len(d3) and d3.beams.min() >= 45
    assert repr(lidar).endswith(f"dead_beams={tuple(range(45))})")
    assert "dead_beams" not in repr(omni)


@pytest.mark.parametrize(
    "make, dead, match",
    [
        (lambda d: BeamSensor(PAPER_BEAMS, dead_beams=d), [3],
         r"BeamSensor.dead_beams\[0\]: the sensor has 3 beam indices \(0 to 2\), got 3"),
        (lambda d: OmniSensor(rays=8, dead_beams=d), [0, 8], r"dead_beams\[1\].*8 beam"),
        (lambda d: LidarSensor(rays=4, dead_beams=d), [-1], r"integer >= 0, got -1"),
        (lambda d: OmniSensor(dead_beams=d), [True], r"integer >= 0, got True"),
        (lambda d: OmniSensor(dead_beams=d), [1, 1], r"distinct indices, got \[1, 1\]"),
        (lambda d: OmniSensor(dead_beams=d), 3, r"expected a sequence of beam indices"),
    ],
)
def test_dead_beams_are_checked(make, dead, match):
    with pytest.raises(ConfigError, match=match):
        make(dead)


def test_with_errors_is_a_checked_copy():
    base = BeamSensor(PAPER_BEAMS, range=25.0, noise_std=0.1)
    copy = base.with_errors(dropout=0.3, dead_beams=[2])
    assert (copy.dropout, copy.dead_beams, copy.noise_std, copy.max_range) == (0.3, (2,), 0.1,
                                                                               25.0)
    assert (base.dropout, base.dead_beams) == (0.0, ())  # unchanged: sensors are immutable
    assert copy.beams == base.beams and type(copy) is BeamSensor
    with pytest.raises(ConfigError, match=r"BeamSensor.dropout: .*<= 1.0, got 1.5"):
        base.with_errors(dropout=1.5)
    with pytest.raises(ConfigError, match=r"unknown parameter\(s\) range"):
        base.with_errors(range=3.0)
    with pytest.raises(ConfigError, match=r"dead_beams\[0\]"):
        base.with_errors(dead_beams=[7])
    # a copy with the same parameters senses exactly as the original
    world, s = room_3d(), state([0.0, 0.0, 0.0])
    a = base.sense(world, s, np.random.default_rng(3))
    b = base.with_errors(noise_std=0.1).sense(world, s, np.random.default_rng(3))
    assert a == b
