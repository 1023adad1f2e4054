"""Batch throughput: runs per second of a subset of the ``forest-3d`` suite on a process
pool of 1 and 2 workers and on a Dask LocalCluster (loopback, 2 single-threaded workers).

Run: python benchmarks/bench_batch.py [--runs N] [--workers 2] [--suite forest-3d]

Each executor runs the same first N runs of ``forest-3d`` (sphere forests seen by the
forward-looking sonar, three controllers; ``--suite forest-3d-beams``: the same worlds
with the paper's three beams, the suite that was ``forest-3d`` before) into a fresh
results file; the wall time counts the executor's start-up
(process spawn, cluster start), the runs and the SQLite commits, not the suite expansion
(the scenarios are generated once, before). "busy" is the time spent inside the runs
over wall time x workers (the rest: start-up, dispatch, commits, and other processes on
the machine). The metrics of every executor are checked to be identical.
"""

from __future__ import annotations

import argparse
import sqlite3
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

from apfnav.errors import SuiteError
from apfnav.experiments.batch import run_batch
from apfnav.experiments.suites import load_suite
from apfnav.sim.metrics import METRIC_KEYS


def _metrics(db: Path) -> list[tuple]:
    con = sqlite3.connect(db)
    cols = ", ".join(f'"{k}"' for k in METRIC_KEYS)
    rows = con.execute(
        f"SELECT scenario_hash, controller, seed, outcome, {cols} FROM runs ORDER BY 1, 2, 3"
    ).fetchall()
    con.close()
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=30, help="runs of the suite to time")
    ap.add_argument("--suite", default="forest-3d", help="a shipped suite or a suite file")
    ap.add_argument("--workers", type=int, default=2, help="workers of the parallel cases")
    args = ap.parse_args()

    t0 = time.perf_counter()
    try:
        suite = load_suite(args.suite)
    except SuiteError as exc:
        ap.error(f"--suite: {exc}")
    runs = suite.runs()[: args.runs]
    expand_s = time.perf_counter() - t0
    subset = SimpleNamespace(name=f"{suite.name}-bench", runs=lambda: runs)
    cases = [
        ("process pool", 1, None),
        ("process pool", args.workers, None),
        ("dask LocalCluster", args.workers, "local"),
    ]
    results = []
    reference = None
    with tempfile.TemporaryDirectory() as tmp:
        for i, (name, workers, dask) in enumerate(cases):
            db = Path(tmp) / f"bench{i}.sqlite"
            t = time.perf_counter()
            summary = run_batch(subset, db, workers=workers, dask=dask, progress=False)
            wall = time.perf_counter() - t
            assert summary.completed == len(runs), summary
            rows = _metrics(db)
            reference = rows if reference is None else reference
            same = rows == reference
            con = sqlite3.connect(db)
            busy = con.execute("SELECT SUM(wall_s) FROM runs").fetchone()[0] / (wall * workers)
            con.close()
            results.append((name, workers, len(runs), wall, len(runs) / wall, busy, same))
    base = results[0][3]
    print(f"{suite.name} subset: {len(runs)} runs (suite expansion {expand_s:.1f} s, not timed)")
    print(
        f"{'executor':<20} {'workers':>7} {'runs':>5} {'wall s':>8} {'runs/s':>7} "
        f"{'speed-up':>8} {'busy':>5} {'same metrics':>12}"
    )
    for name, workers, n, wall, rate, busy, same in results:
        print(
            f"{name:<20} {workers:>7} {n:>5} {wall:>8.2f} {rate:>7.2f} {base / wall:>8.2f} "
            f"{100 * busy:>4.0f}% {'yes' if same else 'NO':>12}"
        )


if __name__ == "__main__":
    main()
