"""Tuning throughput: trials per minute of ``apfnav tune`` on a shipped suite, and the
extrapolation to the issue's target (100 trials x 40 training worlds of
``forest-3d-beams`` in under 30 minutes on 2 cores).

Run: python benchmarks/bench_tune.py [--suite forest-3d-beams] [--trials 5] [--train 0:4]
     [--workers 2] [--chunks 4] [--target-trials 100] [--target-worlds 40]

``--train A:B`` takes world indices A..B-1 of *each* generator block (forest-3d-beams has
two, sphere forests and pillar fields: 0:4 is 8 worlds, 0:20 is the target's 40). The
study is fresh (a temporary file), seeded, with the default space and objective (TPE,
median pruning: pruned trials run fewer worlds, so the rate depends on how many are
pruned); the held-out evaluation is not timed. The wall time counts the pool's start-up,
the vehicle identification and every trial. The machine may be shared: the table says
how loaded it was (load average at the start and at the end).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from apfnav.experiments.tune.run import tune


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suite", default="forest-3d-beams", help="a shipped suite or a file")
    ap.add_argument("--trials", type=int, default=5, help="trials to run")
    ap.add_argument("--train", default="0:4", help="training world indices A:B per block")
    ap.add_argument("--workers", type=int, default=2, help="process-pool size")
    ap.add_argument("--chunks", type=int, default=4, help="chunks of worlds per trial")
    ap.add_argument("--seed", type=int, default=0, help="study seed")
    ap.add_argument("--target-trials", type=int, default=100)
    ap.add_argument("--target-worlds", type=int, default=40)
    args = ap.parse_args()

    load0 = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    stamps: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        res = tune(args.suite, trials=args.trials, study=Path(tmp) / "bench.sqlite",
                   workers=args.workers, train=args.train, seed=args.seed,
                   chunks=args.chunks, evaluate_held_out=False,
                   on_trial=lambda t: stamps.append(time.perf_counter()))
        wall = time.perf_counter() - t0
    load1 = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    s = res.summary
    worlds = res.train_worlds
    # start-up: until the first trial is told (suite, pool, identification, first trial)
    startup = stamps[0] - t0 if stamps else wall
    steady = (stamps[-1] - stamps[0]) / (len(stamps) - 1) if len(stamps) > 1 else startup
    runs_per_s = s.runs / wall if wall > 0 else float("nan")
    full_runs = max(1, worlds) * max(s.ran, 1)
    pruned_share = 1.0 - s.runs / full_runs  # runs saved by pruning
    heads = ["suite", "trials", "pruned", "worlds", "runs", "workers", "wall s",
             "first trial s", "s/trial after", "trials/min", "runs/s", "load avg"]
    row = [args.suite, str(s.ran), str(s.pruned), str(worlds), str(s.runs),
           str(args.workers), f"{wall:.1f}", f"{startup:.1f}", f"{steady:.1f}",
           f"{60.0 * s.ran / wall:.2f}", f"{runs_per_s:.2f}", f"{load0:.1f} -> {load1:.1f}"]
    widths = [max(len(h), len(c)) for h, c in zip(heads, row, strict=True)]
    print("  ".join(h.ljust(w) for h, w in zip(heads, widths, strict=True)))
    print("  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)))
    # the target: the same cost per world, the trials after the first at the steady rate
    scale = args.target_worlds / max(worlds, 1)
    target_s = startup + (args.target_trials - 1) * steady * scale
    print(f"\n{pruned_share:.0%} of the runs saved by pruning. Extrapolated: "
          f"{args.target_trials} trials x {args.target_worlds} worlds = start-up + "
          f"{args.target_trials - 1} x {steady * scale:.1f} s = about {target_s / 60:.0f} min "
          f"(target: 30 min; the pruned share of a long study is larger than a short one's, "
          f"TPE's first 10 trials are random and the median pruner starts after 5).")


if __name__ == "__main__":
    main()
