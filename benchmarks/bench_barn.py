"""Benchmark: the cost of one BARN run and of its parts.

Run: ``python benchmarks/bench_barn.py [--world 150] [--number N]``. Prints the best of 5
``timeit`` repeats for: building the scenario and its world, one LiDAR scan (720 rays against the
world's ~260 cylinders, sparse disc path and the general ray cast), one control step of
the paper's logic and of the clutter extensions (memory and lookahead included), and the
wall time of one whole run per controller. A 300-world run of one controller on 2
workers takes minutes when one run takes a second or two.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
import timeit

import numpy as np

import apfnav
from apfnav.experiments.benchmarks import barn
from apfnav.experiments.benchmarks.barn import CONTROLLER_PRESETS, barn_scenario
from apfnav.sim.simulate import make_controller, make_sensor, make_vehicle


def _best(stmt, number: int) -> float:
    return min(timeit.repeat(stmt, number=number, repeat=5)) / number


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world", type=int, default=150)
    ap.add_argument("--number", type=int, default=50)
    args = ap.parse_args(argv)
    n = args.number
    print(f"python {sys.version.split()[0]}, numpy {np.__version__}, {platform.machine()}")
    barn_scenario(0)  # imports
    sc = barn_scenario(args.world)
    print(f"world {args.world}: {len(sc.obstacles)} cylinders")
    def build():
        barn._scenario.cache_clear()
        barn_scenario(args.world)

    print(f"  scenario (uncached)     {1e3 * _best(build, 3):8.2f} ms")
    # what every run pays once: its world (each batch run gets a new scenario object)
    print(f"  world build             {1e3 * _best(sc.build_world, 10):8.2f} ms")
    world = sc.build_world()
    vehicle = make_vehicle(sc)
    vehicle.reset([-2.25, 5.0], yaw=np.pi / 2)
    state = vehicle.state
    lidar = make_sensor(sc)
    rng = np.random.default_rng(0)
    dirs, _ = lidar.ray_directions(state)
    scan = _best(lambda: lidar.sense(world, state, rng), n)
    cast = _best(lambda: world.raycast(state.position, dirs, 30.0), max(1, n // 10))
    print(f"  lidar scan (disc path)  {1e3 * scan:8.3f} ms")
    print(f"  general ray cast        {1e3 * cast:8.3f} ms")
    det = lidar.sense(world, state, rng).points
    for label, (name, overrides) in CONTROLLER_PRESETS.items():
        ctrl = make_controller(name, sc, overrides, vehicle)
        for k in range(20):  # fill the memory
            ctrl.step(state.position, det, 0.05 * k, state)
        t = [1.0]

        def step(ctrl=ctrl, t=t):
            t[0] += 0.05
            ctrl.step(state.position, det, t[0], state)

        print(f"  control step {label:18s} {1e3 * _best(step, n):8.3f} ms")
    for label, (name, overrides) in CONTROLLER_PRESETS.items():
        t0 = time.perf_counter()
        res = apfnav.simulate(sc, name, overrides=overrides, record_hits=False)
        print(f"  whole run {label:18s} {time.perf_counter() - t0:8.2f} s  ({res.outcome}, "
              f"{res.trajectory.t[-1]:.1f} s simulated)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
