"""The engine figures of issue 14, each next to the numpy path, in one run.

Run: python benchmarks/bench_engine.py [--quick] [--workers 2] [--repeat 5] [--no-batch]

Figures (compiled = the environment as it is, numba installed; numpy = the same in a
subprocess with ``APFNAV_JIT=0``; the two are measured alternately, so both see the same
machine load; compare them only within one run: a shared machine drifts 2-3x):

- real-time factor (simulated s per wall s, one core, median of ``--repeat`` runs after
  one warm-up run) of ``vertical-3d`` with the potential controller (target >= 3,000x)
  and of ``deadlock-2d`` (target >= 10,000x);
- ``apfnav batch forest-3d-beams --workers W`` (300 runs; target < 8 s on 2 workers), on
  a copy of the suite into a temporary results file, and a 300-run slice of
  ``scale-3d`` (its first 34 sphere forests, 33 pillar fields and 33 ridged seabeds:
  the same worlds, as a prefix of each generator block) with the time of the whole
  suite (10,002 runs) extrapolated from it (target < 10 min on 2 workers); the
  outcomes of the two backends are compared run by run;
- the extra start-up of a single ``apfnav run deadlock-2d`` and ``apfnav run vertical-3d``
  (``--json``: no figures) with the compiled code cached on disk (median wall time of the
  process, compiled minus numpy; target <= 0.3 s).

``--quick``: 30 runs of forest-3d-beams and 15 of scale-3d, 3 repeats (a few minutes on
a loaded machine).
Results files and suite copies go to a temporary directory, removed at the end.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sqlite3
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve()
BUILTIN = HERE.parents[1] / "src" / "apfnav" / "experiments" / "suites" / "builtin"


def _env(jit: bool) -> dict[str, str]:
    env = dict(os.environ)
    env["APFNAV_JIT"] = "1" if jit else "0"
    return env


def _child_rtf(name: str, controller: str) -> None:
    """In a subprocess: one warm-up run, then one timed run; prints JSON."""
    import apfnav
    from apfnav.scenarios import load_scenario

    scn = load_scenario(name)
    apfnav.simulate(scn, controller, record_hits=False)  # compile / load caches
    t0 = time.perf_counter()
    r = apfnav.simulate(scn, controller, record_hits=False)
    wall = time.perf_counter() - t0
    print(json.dumps({"sim_s": float(r.trajectory.t[-1]), "wall_s": wall,
                      "outcome": r.outcome}))


def _rtf(name: str, controller: str, repeat: int) -> dict[bool, list[float]]:
    """Real-time factors per backend, alternating numpy / compiled processes."""
    out: dict[bool, list[float]] = {False: [], True: []}
    for _ in range(repeat):
        for jit in (False, True):
            p = subprocess.run([sys.executable, str(HERE), "--child-rtf", name, controller],
                               env=_env(jit), check=True, capture_output=True, text=True)
            d = json.loads(p.stdout.strip().splitlines()[-1])
            out[jit].append(d["sim_s"] / d["wall_s"])
    return out


def _suite_copy(src: str, counts: list[int], name: str, path: Path) -> Path:
    """The builtin suite ``src`` with its generator blocks cut to ``counts`` (a prefix of
    each block: the same worlds) and renamed ``name``."""
    text = (BUILTIN / f"{src}.toml").read_text()
    text = re.sub(r'(?m)^name = ".*"$', f'name = "{name}"', text, count=1)
    blocks = iter(counts)
    text = re.sub(r"(?m)^count = \d+$", lambda m: f"count = {next(blocks)}", text)
    path.write_text(text)
    return path


def _batch(suite: Path, db: Path, workers: int, jit: bool) -> float:
    t0 = time.perf_counter()
    subprocess.run(["apfnav", "batch", str(suite), "--db", str(db), "--workers", str(workers),
                    "--quiet"], env=_env(jit), check=True, capture_output=True, text=True)
    return time.perf_counter() - t0


def _outcomes(db: Path) -> dict[tuple, str]:
    con = sqlite3.connect(db)
    rows = con.execute("SELECT scenario_hash, controller, seed, outcome FROM runs").fetchall()
    con.close()
    return {r[:3]: r[3] for r in rows}


def _startup(repeat: int, scenario: str = "deadlock-2d") -> dict[bool, list[float]]:
    """Wall times (s) of ``apfnav run <scenario> --json`` processes (no figures), compiled
    (True) and numpy (False), alternated, after one run of each fills the disk caches."""
    out: dict[bool, list[float]] = {False: [], True: []}
    for jit in (True, False):  # fill the disk cache first
        subprocess.run(["apfnav", "run", scenario, "--json"], env=_env(jit), check=True,
                       capture_output=True)
    for _ in range(repeat):
        for jit in (False, True):
            t0 = time.perf_counter()
            subprocess.run(["apfnav", "run", scenario, "--json"], env=_env(jit),
                           check=True, capture_output=True)
            out[jit].append(time.perf_counter() - t0)
    return out


def _row(figure: str, numpy: float, fast: float, unit: str, target: str, fmt: str) -> None:
    ratio = fast / numpy if unit == "x real time" else numpy / fast if fast else float("nan")
    print(f"{figure:<44} {numpy:>10{fmt}} {fast:>10{fmt}} {ratio:>7.2f}x  {unit:<12} {target}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer runs (a few minutes)")
    ap.add_argument("--workers", type=int, default=2, help="batch workers (default 2)")
    ap.add_argument("--repeat", type=int, default=None, help="runs per real-time factor")
    ap.add_argument("--no-batch", action="store_true", help="skip the batch figures")
    ap.add_argument("--child-rtf", nargs=2, metavar=("SCENARIO", "CONTROLLER"),
                    help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child_rtf:
        _child_rtf(*args.child_rtf)
        return
    if args.workers < 1:
        ap.error(f"--workers: expected >= 1, got {args.workers}")
    repeat = args.repeat or (3 if args.quick else 5)
    print(f"apfnav engine benchmark ({'quick' if args.quick else 'full'}; numpy = "
          f"APFNAV_JIT=0 subprocess; speed-up = numpy / compiled time)")
    print(f"{'figure':<44} {'numpy':>10} {'compiled':>10} {'speed-up':>8}  {'unit':<12} "
          "target")
    for name, target in (("vertical-3d", ">= 3000"), ("deadlock-2d", ">= 10000")):
        r = _rtf(name, "potential", repeat)
        _row(f"{name} potential, 1 core", statistics.median(r[False]),
             statistics.median(r[True]), "x real time", target, ".0f")
    if not args.no_batch:
        with tempfile.TemporaryDirectory(prefix="apfnav-bench-engine-") as tmp:
            tmp_p = Path(tmp)
            cases = [
                ("forest-3d-beams", [5, 5] if args.quick else [60, 40], "< 8 s (2 workers)"),
                ("scale-3d", [2, 2, 1] if args.quick else [34, 33, 33], ""),
            ]
            for src, counts, target in cases:
                suite = _suite_copy(src, counts, f"bench-{src}", tmp_p / f"{src}.toml")
                walls, dbs = {}, {}
                for jit in (False, True):
                    dbs[jit] = tmp_p / f"{src}-{'numba' if jit else 'numpy'}.sqlite"
                    walls[jit] = _batch(suite, dbs[jit], args.workers, jit)
                o = {jit: _outcomes(dbs[jit]) for jit in dbs}
                n = len(o[True])
                same = sum(o[False].get(k) == v for k, v in o[True].items())
                label = f"batch {src} ({n} runs, {args.workers} worker(s))"
                _row(label, walls[False], walls[True], "s", target, ".1f")
                if src == "scale-3d":
                    per = {jit: walls[jit] / n for jit in walls}
                    _row("scale-3d, 10,002 runs (extrapolated)", per[False] * 10002 / 60,
                         per[True] * 10002 / 60, "min", "< 10 min (2 workers)", ".1f")
                print(f"{'':<44} same outcome in {same} of {n} runs")
    for scenario in ("deadlock-2d", "vertical-3d"):
        s = _startup(repeat, scenario)
        num, fast = statistics.median(s[False]), statistics.median(s[True])
        print(f"{'apfnav run ' + scenario + ', warm cache':<44} {num:>10.2f} {fast:>10.2f} "
              f"{format(fast - num, '+.2f') + ' s':>8}  {'s':<12} <= +0.3 s")


if __name__ == "__main__":
    main()
