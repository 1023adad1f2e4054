"""Median latency of AvoidanceController.step() for several memory sizes, 2D and 3D.

Run: python benchmarks/bench_controller.py [--repeat N]
Target: <= 30 us per step at 64 stored points on a 2-core machine.
The memory is pre-filled to the size asked (capacity = size); each step brings 3
detections (the paper's three beams). The vehicle is held still; in the first two regimes
the deadlock detector runs every step but its thresholds are out of reach
(``deadlock_window`` 1e8 s, no alternation check), so the controller stays in ``track``
mode as a moving vehicle would:

- ``steady``: the detections re-observe stored coordinates (with 5 cm noise) and merge,
  as when a sonar keeps seeing the same obstacle: the usual case on a vehicle;
- ``insert``: fresh random detections with the memory full, so each step thins, ranks
  and evicts: the worst case (in 3D none merges; in 2D at 512 stored points about a
  quarter land within ``merge_distance`` of a stored one and merge instead);
- ``escape``: ``steady`` with the default detector: the still vehicle is (rightly) found
  in a deadlock (by the 10 s progress window at 8 and 512 points, by the sign-alternation
  check within a few steps at 64) and most steps run in Figure 3's escape, the stored
  coordinates pinned;
- ``reach``: ``steady`` with ``descent = "reachable"`` (``apfnav.control.descent.reachable``: 36 x 5
  predicted paths in 3D, 36 in 2D, scored against the stored coordinates within 34 m,
  here most of them);
- ``reach65``: ``reach`` with the forward-looking-sonar set of the README
  (``reach_horizon = 65``, ``reach_truncate``, ``reach_carry_turn``: 65 samples per path;
  the vehicle holds still here, so the present turn, a few vector operations, is not
  measured).

Merge, forget, weights, gradient and the deadlock monitor run in all of them. The last
column is the share of steps in ``track`` mode. Each row is measured with the numpy code
and, when numba is installed (``pip install "apfnav[fast]"``), with the compiled kernels
of ``apfnav.control.jit``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from apfnav import AvoidanceController, ControllerConfig, PlainPotential
from apfnav.control import jit


def bench(dim: int, size: int, repeat: int, cls=AvoidanceController,
          regime: str = "steady") -> tuple[float, float]:
    """(median us per step, share of steps in track mode)."""
    rng = np.random.default_rng(0)
    quiet = {} if regime == "escape" else {"deadlock_window": 1e8, "alternation_steps": 0}
    if regime == "reach":
        quiet.update(descent="reachable", body_radius=0.5, reaction_distance=20.0)
    if regime == "reach65":
        quiet.update(descent="reachable", body_radius=0.5, reaction_distance=20.0,
                     reach_horizon=65.0, reach_truncate=True, reach_carry_turn=True)
    cfg = ControllerConfig(sensor_range=30.0, capacity=size, merge_distance=0.5, **quiet)
    goal = np.zeros(dim)
    goal[0] = 1000.0
    ctrl = cls(cfg, goal)
    fill = rng.uniform([5] + [-20] * (dim - 1), [40] + [20] * (dim - 1), (size * 3, dim))
    ctrl.step(np.zeros(dim), fill, 0.0)
    if regime == "insert":
        batches = rng.uniform([5] + [-20] * (dim - 1), [40] + [20] * (dim - 1),
                              (repeat, 3, dim))
    else:
        stored = np.array(ctrl.memory.points) if cls is AvoidanceController else fill[:size]
        pick = rng.integers(0, len(stored), (repeat, 3))
        batches = stored[pick] + rng.normal(0, 0.05, (repeat, 3, dim))
    x = np.zeros(dim)
    samples = []
    tracking = 0
    for k in range(repeat):
        t0 = time.perf_counter_ns()
        cmd = ctrl.step(x, batches[k], 0.1 * (k + 1))
        samples.append(time.perf_counter_ns() - t0)
        tracking += cmd.mode == "track"
    if cls is AvoidanceController:
        assert len(ctrl.memory) == size, len(ctrl.memory)
    return statistics.median(samples) / 1e3, tracking / repeat


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3000)
    args = ap.parse_args()
    jit.set_enabled(None)  # as the environment says (APFNAV_JIT, numba installed)
    backends = ["numpy", "jit"] if jit.enabled() else ["numpy"]
    print(f"{'controller':<20} {'backend':<7} {'regime':<7} {'dim':>3} {'memory':>6} "
          f"{'median us/step':>15} {'track':>6}")
    for backend in backends:
        jit.set_enabled(backend == "jit")
        for regime in ("steady", "insert", "escape", "reach", "reach65"):
            for dim in (2, 3):
                for size in (8, 64, 512):
                    us, share = bench(dim, size, args.repeat, AvoidanceController, regime)
                    print(f"{'AvoidanceController':<20} {backend:<7} {regime:<7} {dim:>3} "
                          f"{size:>6} {us:>15.1f} {share:>6.0%}")
    jit.set_enabled(False)
    for dim in (2, 3):  # reference: eq. 1-4 on the 3 detections alone
        us, share = bench(dim, 8, args.repeat, PlainPotential)
        print(f"{'PlainPotential':<20} {'numpy':<7} {'-':<7} {dim:>3} {'-':>6} {us:>15.1f} "
              f"{share:>6.0%}")


if __name__ == "__main__":
    main()
