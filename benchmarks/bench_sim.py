"""Wall time of one built-in scenario run per controller, and simulated seconds per wall second.

Run: python benchmarks/bench_sim.py [--scenario vertical-3d] [--repeat 3] [--long STEPS]
Target: a 3D AUV run at least 200x faster than real time on one core.
Each run records the full trajectory (every dynamics step) but not the detection points.
The backend (compiled kernels or numpy, ``APFNAV_JIT=0``) is printed; for both side by
side see ``benchmarks/bench_engine.py``.

``--long STEPS``: also a long 2D run (a point robot past one disc, then open water for
STEPS dynamics steps) recorded at every step and with ``record_every=100``: rows kept,
peak memory traced by ``tracemalloc`` (a second run of each: tracing slows it), wall time,
and whether the metrics are the same.
"""

from __future__ import annotations

import argparse
import statistics
import time
import tracemalloc

import apfnav
from apfnav.scenarios import load_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", action="append", default=None,
                    help="built-in name or TOML path (repeatable; default: the three built-ins)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--long", type=int, default=0, metavar="STEPS",
                    help="also a long 2D run of STEPS steps, with and without decimation")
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
    if args.long > 0:
        _long(args.long)


LONG = """
name = "long"
dimension = 2
dt = 0.1
duration = {duration}
[start]
position = [0.0, 0.0]
[goal]
position = [1e6, 0.0]
radius = 1.0
[vehicle]
model = "point"
speed = 1.0
radius = 0.3
[sensor]
model = "omni"
range = 8.0
rays = 36
[[obstacles]]
type = "circle"
center = [50.0, 0.5]
radius = 1.5
"""


def _long(steps: int) -> None:
    """The long run of ``--long``, at every step and every 100th control step."""
    from apfnav.scenarios import parse_scenario
    from apfnav.sim.simulate import simulate

    scn = parse_scenario(LONG.format(duration=0.1 * steps))
    print(f"\nlong 2D run, {steps} steps")
    print(f"{'record_every':>12} {'rows':>9} {'peak MB':>9} {'wall s':>8} {'metrics':>9}")
    ref = None
    for k in (1, 100):
        t0 = time.perf_counter()
        r = simulate(scn, "potential", record_hits=False, record_every=k)
        wall = time.perf_counter() - t0
        tracemalloc.start()
        simulate(scn, "potential", record_hits=False, record_every=k)
        peak = tracemalloc.get_traced_memory()[1] / 1e6
        tracemalloc.stop()
        ref = r.metrics if ref is None else ref
        same = "same" if r.metrics == ref else "DIFFER"
        print(f"{k:>12} {len(r.trajectory):>9} {peak:>9.1f} {wall:>8.2f} {same:>9}")


if __name__ == "__main__":
    main()
