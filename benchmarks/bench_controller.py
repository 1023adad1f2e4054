"""Median latency of AvoidanceController.step() for several memory sizes, 2D and 3D.

Run: python benchmarks/bench_controller.py [--repeat N] [--targets]
Targets (issue 14): ``step()`` at 100 stored points at most 10 us with the compiled kernels;
``apfnav.control.field.gradient`` at 10 points at most 4 us. The first table printed
(``--targets``: only it) measures them, as the minimum over several repeats of the mean of
a block of calls (the machine is shared and noisy: compare rows of one run only): 2D, the
``steady`` regime below, N = 10, 100 and 1000 stored points, numpy and compiled; ``staged``
is the compiled step without the one-call tracking kernel (``apfnav.control.jit.track_kernel``),
stage by stage as before it, for comparison.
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

``--reach``: only ``reach65`` in 3D, with the branch and bound of
``apfnav.control.descent.reachable.best_path`` (the default) and with every path scored
(``path_costs`` and the numpy ``predicted_paths``, as before it), interleaved.

Merge, forget, weights, gradient and the deadlock monitor run in all of them. The last
column is the share of steps in ``track`` mode. Each row is measured with the numpy code
and, when numba is installed (``pip install "apfnav[fast]"``), with the compiled kernels
of ``apfnav.control.jit``.
"""

from __future__ import annotations

import argparse
import contextlib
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


def _steady(dim: int, size: int, steps: int) -> tuple[AvoidanceController, np.ndarray]:
    """A controller holding ``size`` stored points and ``steps`` batches of 3 detections
    that re-observe them (the ``steady`` regime)."""
    rng = np.random.default_rng(0)
    cfg = ControllerConfig(sensor_range=30.0, capacity=size, merge_distance=0.5,
                           deadlock_window=1e8, alternation_steps=0)
    goal = np.zeros(dim)
    goal[0] = 1000.0
    ctrl = AvoidanceController(cfg, goal)
    fill = rng.uniform([5] + [-20] * (dim - 1), [40] + [20] * (dim - 1), (size * 3, dim))
    ctrl.step(np.zeros(dim), fill, 0.0)
    assert len(ctrl.memory) == size, len(ctrl.memory)
    stored = np.array(ctrl.memory.points)
    pick = rng.integers(0, size, (steps, 3))
    return ctrl, stored[pick] + rng.normal(0, 0.05, (steps, 3, dim))


def step_min_us(dim: int, size: int, block: int = 200, repeats: int = 15,
                staged: bool = False) -> float:
    """Minimum over ``repeats`` of the mean time of ``block`` steady steps, us.
    ``staged``: without the one-call tracking step (the compiled kernels stage by stage,
    as before it: the reference for its gain)."""
    ctrl, batches = _steady(dim, size, block * (repeats + 1))
    if staged:
        ctrl._fast = None
    x = np.zeros(dim)
    k = 0
    best = float("inf")
    for r in range(repeats + 1):
        t0 = time.perf_counter_ns()
        for _ in range(block):
            k += 1
            ctrl.step(x, batches[k - 1], 0.1 * k)
        dt = (time.perf_counter_ns() - t0) / block / 1e3
        if r:  # the first block warms up
            best = min(best, dt)
    assert len(ctrl.memory) == size and ctrl.mode == "track"
    return best


def gradient_min_us(size: int, dim: int = 2, block: int = 2000, repeats: int = 15) -> float:
    """Minimum over ``repeats`` of the mean time of ``block`` calls of
    ``field.gradient`` on float64 arrays (``size`` obstacles, one weight each), us."""
    from apfnav.control.field import gradient

    rng = np.random.default_rng(1)
    x, dest = rng.normal(size=dim), rng.normal(size=dim) * 50.0
    obs, w = rng.normal(size=(size, dim)) * 5.0, rng.uniform(0.5, 2.0, size)
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter_ns()
        for _ in range(block):
            gradient(x, obs, dest, w, 1.0)
        best = min(best, (time.perf_counter_ns() - t0) / block / 1e3)
    return best


def targets_table() -> None:
    """The issue-14 targets next to the measured numbers (one run, side by side)."""
    jit.set_enabled(None)
    backends = ["numpy", "jit"] if jit.enabled() else ["numpy"]
    print(f"{'what':<28} {'backend':<7} {'N':>5} {'min us':>8} {'target us':>10}")
    for backend in backends + (["staged"] if "jit" in backends else []):
        jit.set_enabled(backend != "numpy")
        for size in (10, 100, 1000):
            us = step_min_us(2, size, staged=backend == "staged")
            target = "10" if (backend == "jit" and size == 100) else "-"
            print(f"{'step() 2D steady':<28} {backend:<7} {size:>5} {us:>8.1f} {target:>10}")
    for backend in backends:
        jit.set_enabled(backend == "jit")
        for size in (10, 100):
            us = gradient_min_us(size)
            target = "4" if size == 10 and backend == "jit" else "-"
            print(f"{'field.gradient 2D':<28} {backend:<7} {size:>5} {us:>8.2f} {target:>10}")
    jit.set_enabled(None)
    print()


@contextlib.contextmanager
def every_path_scored():
    """The reachable descent as before its branch and bound (issue 14): every path
    scored by ``path_costs`` and the numpy ``predicted_paths`` (the same choices)."""
    from apfnav.control.descent import reachable

    def score_all(paths, U, off, x, dest, norms=None, **kw):
        cost = reachable.path_costs(paths, U, off, x, dest, **kw)
        return int(np.argmin(cost)), cost, np.ones(len(cost), dtype=bool)

    saved = reachable._branch_and_bound, reachable.jit_reachable.matches_numpy
    reachable._branch_and_bound = score_all
    reachable.jit_reachable.matches_numpy = lambda: False
    try:
        yield
    finally:
        reachable._branch_and_bound, reachable.jit_reachable.matches_numpy = saved


def reach_table(repeat: int, rounds: int = 3) -> None:
    """``reach65`` steps (the forward-looking-sonar set, 181 paths of 65 samples) with the
    branch and bound of ``reachable.best_path`` and with every path scored, interleaved
    (``rounds`` times; the median of the rounds' medians), numpy and compiled."""
    jit.set_enabled(None)
    backends = ["numpy", "jit"] if jit.enabled() else ["numpy"]
    print(f"{'reach65 step, 3D':<18} {'backend':<7} {'memory':>6} {'all paths us':>13} "
          f"{'pruned us':>10} {'gain':>6}")
    for backend in backends:
        jit.set_enabled(backend == "jit")
        for size in (64, 512):
            full, pruned = [], []
            for _ in range(rounds):
                with every_path_scored():
                    full.append(bench(3, size, repeat, AvoidanceController, "reach65")[0])
                pruned.append(bench(3, size, repeat, AvoidanceController, "reach65")[0])
            a, b = statistics.median(full), statistics.median(pruned)
            print(f"{'':<18} {backend:<7} {size:>6} {a:>13.1f} {b:>10.1f} {a / b:>5.1f}x")
    jit.set_enabled(None)
    print()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3000)
    ap.add_argument("--targets", action="store_true", help="only the targets table")
    ap.add_argument("--reach", action="store_true",
                    help="only the reachable descent's table (pruned and all paths scored)")
    args = ap.parse_args()
    if args.reach:
        reach_table(min(args.repeat, 400))
        return
    targets_table()
    if args.targets:
        return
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
