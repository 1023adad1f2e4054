"""Benchmark: ray casting, signed distance and sensing cost, in microseconds per call.

Run: ``python benchmarks/bench_raycast.py [--number N] [--no-sim]``. Prints the best of 5
repeats of ``timeit`` for each case. Target: ``World.raycast`` of 9 rays against 10 mixed
primitives under ~100 us (the simulator casts 3-30 rays every 0.1 s simulated and must
run >= 200x real time overall).

Then, side by side in the same run, the numpy ray casts and the compiled ones of
:mod:`apfnav.sim.jit_raycast` (when numba is installed): per primitive kind (a world of
10 of a kind, 1 height field, 9 and 77 rays), a whole sensor scan (the paper's three
beams and the 77-beam forward-looking fan in a forest-3d-beams world, the 720-ray planar
LiDAR in a 2D clutter), and whole runs (``apfnav.simulate`` of vertical-3d and of a
forest-3d-beams world with the potential method; only the ray casts switched, the
controller's kernels as installed). Times drift 2-3x between minutes on a shared
machine: compare within one run.
"""

from __future__ import annotations

import argparse
import platform
import sys
import timeit

import numpy as np

import apfnav
from apfnav.scenarios import load_scenario
from apfnav.scenarios.generators import generate
from apfnav.sim import jit_raycast
from apfnav.sim.sensor_build import make_sensor
from apfnav.sim.sensors import BeamSensor, LidarSensor, OmniSensor
from apfnav.sim.state import VehicleState
from apfnav.sim.world import (
    Box,
    Circle,
    Cylinder,
    Heightfield,
    OBox,
    Point,
    Polygon,
    Prism,
    Sphere,
    World,
)


def mixed_world() -> World:
    """10 primitives of every analytic 3D kind."""
    return World(
        [
            Sphere([5, 0, 0], 1),
            Sphere([8, 3, 1], 2),
            Box([3, -1, -1], [4, 1, 1]),
            Box([-5, -5, -3], [-4, 5, 3]),
            OBox([0, 5, 0], [2, 1, 1], 0.3),
            Cylinder([0, -5], 1, -1, 1),
            Cylinder([6, -6], 2, -3, 3),
            Prism([[10, 0], [12, 0], [12, 2], [11, 1], [10, 2]], -1, 1),  # non-convex
            Prism([[0, 10], [3, 10], [2, 12]], -2, 2),
            Sphere([-8, -8, 0], 1.5),
        ],
        dimension=3,
    )


def seabed_world() -> World:
    x = np.arange(201)[:, None]
    y = np.arange(201)[None, :]
    heights = -20.0 + 2.0 * np.sin(0.05 * x) * np.cos(0.07 * y)
    hf = Heightfield([-100.0, -100.0], 1.0, heights)
    return World([*mixed_world(), hf], dimension=3)


def state(dim: int) -> VehicleState:
    z = np.zeros(dim)
    return VehicleState(0.0, z, z, np.array([0.0, 0.05, 0.3]), 1.0, np.zeros(0))


def best_us(fn, number: int) -> float:
    return min(timeit.repeat(fn, number=number, repeat=5)) / number * 1e6


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--number", type=int, default=2000, help="calls per repeat")
    parser.add_argument("--no-sim", action="store_true", help="skip the whole-run timings")
    args = parser.parse_args(argv)
    jit_raycast.set_enabled(False)  # the first table: the numpy reference
    n = args.number
    rng = np.random.default_rng(0)
    d9 = rng.normal(size=(9, 3))
    d9 /= np.linalg.norm(d9, axis=1, keepdims=True)
    o = np.zeros(3)
    w = mixed_world()
    ws = seabed_world()
    w2 = World(
        [Circle([5, 0], 1), Polygon([[3, 3], [6, 3], [6, 6], [4, 4], [3, 6]]), Circle([-4, 2], 2)],
        dimension=2,
    )
    cases = [
        ("World.raycast 9 rays x 10 primitives", lambda: w.raycast(o, d9, 30.0)),
        (
            "World.raycast 30 rays x 10 primitives",
            lambda: w.raycast(o, np.tile(d9, (4, 1))[:30], 30.0),
        ),
        ("World.raycast 9 rays x 10 prims + seabed", lambda: ws.raycast(o, d9, 30.0)),
        ("World.signed_distance 1 point, 10 prims", lambda: w.signed_distance(o)),
        ("World.collides 1 point, 10 prims + seabed", lambda: ws.collides(o, 0.5)),
        ("BeamSensor (paper) 10 prims + seabed", lambda: BeamSensor().sense(ws, state(3))),
        (
            "BeamSensor noisy 10 prims + seabed",
            lambda: BeamSensor(noise_std=0.1, dropout=0.1, false_rate=0.01).sense(
                ws, state(3), rng
            ),
        ),
        ("OmniSensor 2D 64 rays, 3 shapes", lambda: OmniSensor().sense(w2, state(2))),
        ("LidarSensor 720 rays, 3 shapes", lambda: LidarSensor().sense(w2, state(2))),
    ]
    print(
        f"# apfnav ray casting, python {sys.version.split()[0]}, numpy {np.__version__}, "
        f"{platform.machine()}"
    )
    for name, fn in cases:
        k = n if "720" not in name else max(1, n // 10)
        print(f"{name:45s} {best_us(fn, k):9.1f} us")
    print(f"# 200x real time at 0.1 s per scan leaves {0.1 / 200 * 1e6:.0f} us per step in total")
    jit_raycast.set_enabled(None)
    if not jit_raycast.warm_up(lidar=True):
        print("# numba not installed (or APFNAV_JIT=0): no compiled ray casts to compare")
        return 0
    compare(n, not args.no_sim)
    jit_raycast.set_enabled(None)
    return 0


def kind_worlds() -> list[tuple[str, World]]:
    """A world of 10 obstacles of each primitive kind (the height field: one 201 x 201
    seabed), seeded."""
    rng = np.random.default_rng(1)
    c3 = rng.uniform(-12, 12, size=(10, 3))
    c2 = c3[:, :2]
    seabed = seabed_world()[-1]
    return [
        ("sphere", World([Sphere(c, 1.0) for c in c3], 3)),
        ("box", World([Box(c - 1.0, c + 1.0) for c in c3], 3)),
        ("obox", World([OBox(c, [2, 1, 1], 0.3 * k) for k, c in enumerate(c3)], 3)),
        ("cylinder", World([Cylinder(c, 1.0, -2, 2) for c in c2], 3)),
        ("prism", World([Prism(c + [[0, 0], [2, 0], [2, 2], [1, 1], [0, 2]], -1, 1)
                         for c in c2], 3)),
        ("heightfield", World([seabed], 3)),
        ("point 3D", World([Point(c, 0.5) for c in c3], 3)),
        ("circle", World([Circle(c, 1.0) for c in c2], 2)),
        ("polygon", World([Polygon(c + [[0, 0], [2, 0], [2, 2], [1, 1], [0, 2]])
                           for c in c2], 2)),
        ("point 2D", World([Point(c, 0.5) for c in c2], 2)),
    ]


def timed_pair(fn, number: int) -> tuple[float, float]:
    """(numpy us, compiled us) of fn per call: the best of 5 repeats each, the two
    alternating (the machine's speed drifts)."""
    best = [np.inf, np.inf]
    for on in (False, True):
        jit_raycast.set_enabled(on)
        fn()  # the world packs itself on its first compiled cast
    for _ in range(5):
        for k, on in enumerate((False, True)):
            jit_raycast.set_enabled(on)
            best[k] = min(best[k], timeit.timeit(fn, number=number) / number * 1e6)
    jit_raycast.set_enabled(None)
    return best[0], best[1]


def compare(n: int, sim: bool) -> None:
    """The numpy and compiled ray casts side by side."""
    print()
    print("# numpy vs compiled ray casts (apfnav.sim.jit_raycast), us per call")
    print(f"{'case':47s} {'numpy':>9s} {'compiled':>9s} {'ratio':>7s}")

    def row(name: str, fn, number: int) -> None:
        a, b = timed_pair(fn, number)
        print(f"{name:47s} {a:9.1f} {b:9.1f} {a / b:6.1f}x")

    rng = np.random.default_rng(2)
    for rays in (9, 77):
        for kind, w in kind_worlds():
            D = w.dimension
            o = np.zeros(D)
            d = rng.normal(size=(rays, D))
            if kind == "heightfield":
                o = np.array([0.0, 0.0, -10.0])
                d[:, 2] = -np.abs(d[:, 2])
            row(f"World.raycast {kind}, {rays} rays", lambda w=w, o=o, d=d: w.raycast(o, d, 30.0),
                n if rays < 50 else max(1, n // 4))
    forest = generate("sphere_forest", seed=1, density=0.002, free_radius=21.0)
    fls = generate("sphere_forest", seed=1, density=0.002, free_radius=21.0, sensor="fls")
    clutter = generate("random_circles", seed=1, sensor="lidar")
    clutter_p = generate("random_polygons", seed=2, sensor="lidar")
    for label, scn in (("3 beams, forest-3d-beams world", forest),
                       ("77-beam fan, forest-3d-beams world", fls),
                       ("lidar 720 rays, 2D circles", clutter),
                       ("lidar 720 rays, 2D polygons", clutter_p)):
        world = scn.build_world()
        sensor = make_sensor(scn)
        D = world.dimension
        start = np.asarray(scn.start_position, dtype=float)
        goal = np.asarray(scn.goal_position, dtype=float)
        # a point along the route in free water (>= 1 m from every obstacle)
        where = next(p for p in (start + f * (goal - start) for f in (0.3, 0.4, 0.5, 0.2, 0.0))
                     if world.signed_distance(p)[0] >= 1.0)
        st = VehicleState(0.0, where, np.zeros(D), np.array([0.0, 0.05, 0.3]), 1.0,
                          np.zeros(0))
        row(f"sense: {label} ({len(world)} obst.)",
            lambda s=sensor, w=world, st=st: s.sense(w, st), max(1, n // 4))
    if not sim:
        return
    print()
    print("# whole runs, apfnav.simulate(..., 'potential'), wall s (ray casts switched only)")
    print(f"{'run':47s} {'numpy':>9s} {'compiled':>9s} {'ratio':>7s}")
    for label, scn in (("vertical-3d", load_scenario("vertical-3d")),
                       ("forest-3d-beams world (sphere_forest 1)", forest)):
        walls = [np.inf, np.inf]
        for _ in range(3):  # alternating, best of 3 each
            for k, on in enumerate((False, True)):
                jit_raycast.set_enabled(on)
                t0 = timeit.default_timer()
                r = apfnav.simulate(scn, "potential", record_hits=False)
                walls[k] = min(walls[k], timeit.default_timer() - t0)
        sim_s = float(r.trajectory.t[-1])
        print(f"{label:47s} {walls[0]:9.3f} {walls[1]:9.3f} {walls[0] / walls[1]:6.1f}x"
              f"   ({sim_s:.0f} s simulated, {r.outcome})")
    jit_raycast.set_enabled(None)


if __name__ == "__main__":
    raise SystemExit(main())
