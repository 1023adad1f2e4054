"""Wall time of one built-in scenario run per controller, and simulated seconds per wall second.

Run: python benchmarks/bench_sim.py [--scenario vertical-3d] [--repeat 3]
Target: a 3D AUV run at least 200x faster than real time on one core.
Each run records the full trajectory (every dynamics step) but not the detection points.
The backend (compiled kernels or numpy, ``APFNAV_JIT=0``) is printed; for both side by
side see ``benchmarks/bench_engine.py``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import apfnav
from apfnav.scenarios import load_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", action="append", default=None,
                    help="built-in name or TOML path (repeatable; default: the three built-ins)")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    names = args.scenario or ["vertical-3d", "horizontal-3d", "deadlock-2d"]
    from apfnav.control import jit

    print(f"backend: {'numba (compiled kernels)' if jit.enabled() else 'numpy'}")
    print(f"{'scenario':<15} {'controller':<11} {'outcome':<9} {'sim s':>7} "
          f"{'wall s (median)':>16} {'x real time':>12}")
    for name in names:
        scn = load_scenario(name)
        ctrls = ["potential", "sequential", "plain"] if scn.dimension == 3 else [
            "potential", "plain"]
        for ctrl in ctrls:
            walls = []
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                r = apfnav.simulate(scn, ctrl, record_hits=False)
                walls.append(time.perf_counter() - t0)
            wall = statistics.median(walls)
            sim_s = float(r.trajectory.t[-1])
            print(f"{name:<15} {ctrl:<11} {r.outcome:<9} {sim_s:>7.1f} {wall:>16.3f} "
                  f"{sim_s / wall:>12.0f}")


if __name__ == "__main__":
    main()
