"""Compare two apfnav results files (SQLite stores of ``apfnav batch`` / ``apfnav barn``).

Runs are matched by (suite, scenario name, controller label, seed), not by the scenario
or config hashes, so files written by different apfnav versions can be compared. For
each matched pair the outcome must be the same and the metrics (default ``time_s`` and
``energy_index``) equal to a relative tolerance. The files are read with the stdlib
``sqlite3`` only (apfnav is not imported).

Usage::

    python benchmarks/compare_results.py BEFORE.sqlite AFTER.sqlite [--rtol 1e-9]
        [--metrics time_s,energy_index] [--suite NAME ...] [--strict]

Exit status: 0 when every suite has the same runs and the same success and collision
counts; 1 when runs are missing from one file, a key is duplicated in a file, or a
suite's success or collision counts differ (with ``--strict``: also when any matched run
differs in outcome or metrics); 2 on a usage error or a file that is not a results store.
"""

from __future__ import annotations

import argparse
import math
import sqlite3
import sys
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

Key = tuple[str, str, str, int]  # (suite, scenario, label, seed)

DEFAULT_METRICS = ("time_s", "energy_index")


class CompareError(Exception):
    """A file cannot be compared (missing, not a results store, missing columns)."""


@dataclass
class Run:
    """One stored run: its outcome, counted flags and compared metric values."""

    outcome: str
    success: bool
    collided: bool
    metrics: dict[str, float | None]


@dataclass
class SuiteStats:
    """Per-suite summary of the comparison."""

    before: int = 0
    after: int = 0
    matched: int = 0
    outcomes_equal: int = 0
    runs_equal: int = 0
    max_rel: dict[str, float] = field(default_factory=dict)
    success: list[int] = field(default_factory=lambda: [0, 0])  # before, after
    collided: list[int] = field(default_factory=lambda: [0, 0])
    only_before: int = 0
    only_after: int = 0
    duplicates: int = 0


def load_runs(
    path: Path, metrics: Sequence[str], suites: Sequence[str] | None = None
) -> tuple[dict[Key, list[Run]], dict[str, int]]:
    """Runs of a results file grouped by key, and the number of error rows per suite."""
    if not path.is_file():
        raise CompareError(f"{path}: file not found")
    try:
        conn = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
    except sqlite3.Error as exc:
        raise CompareError(f"{path}: cannot open ({exc})") from None
    try:
        tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        if "runs" not in tables:
            raise CompareError(f"{path}: not an apfnav results file (no 'runs' table)")
        cols = {r[1] for r in conn.execute("PRAGMA table_info(runs)")}
        label = "label" if "label" in cols else "controller"
        needed = {"suite", "scenario", label, "seed", "outcome", "success", "collided"}
        missing = sorted((needed | set(metrics)) - cols)
        if missing:
            raise CompareError(f"{path}: 'runs' has no column(s) {', '.join(missing)}")
        sel = ", ".join(f'"{c}"' for c in ("suite", "scenario", label, "seed", "outcome",
                                            "success", "collided", *metrics))
        where, params = "", ()
        if suites:
            where = f" WHERE suite IN ({', '.join('?' for _ in suites)})"
            params = tuple(suites)
        runs: dict[Key, list[Run]] = defaultdict(list)
        for row in conn.execute(f"SELECT {sel} FROM runs{where} ORDER BY id", params):
            suite, scen, lab, seed, outcome, succ, coll, *vals = row
            key = (str(suite), str(scen), str(lab), int(seed))
            runs[key].append(Run(str(outcome), bool(succ), bool(coll),
                                 dict(zip(metrics, vals, strict=True))))
        errors: dict[str, int] = {}
        if "errors" in tables:
            q = f"SELECT suite, COUNT(*) FROM errors{where} GROUP BY suite"
            errors = {str(s): int(n) for s, n in conn.execute(q, params)}
        return dict(runs), errors
    except sqlite3.DatabaseError as exc:
        raise CompareError(f"{path}: not an apfnav results file ({exc})") from None
    finally:
        conn.close()


def describe(path: Path) -> str:
    """Schema version, apfnav version(s) and backend(s) recorded in a results file."""
    conn = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
    try:
        cols = {r[1] for r in conn.execute("PRAGMA table_info(runs)")}
        row = conn.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
        parts = [f"schema {row[0] if row else '?'}"]
        for col in ("apfnav_version", "version", "backend"):
            if col in cols:
                vals = [str(r[0]) for r in conn.execute(f'SELECT DISTINCT "{col}" FROM runs')]
                parts.append(f"{col} {','.join(sorted(vals)) or '-'}")
        return "; ".join(parts)
    except sqlite3.Error:
        return "schema ?"
    finally:
        conn.close()


def rel_diff(a: float | None, b: float | None) -> float:
    """``|a - b| / max(|a|, |b|)``; 0 for equal values (None and NaN included), inf if
    only one is None or NaN."""
    if a is None or b is None:
        return 0.0 if a is None and b is None else math.inf
    a, b = float(a), float(b)
    if math.isnan(a) or math.isnan(b):
        return 0.0 if math.isnan(a) and math.isnan(b) else math.inf
    if a == b:
        return 0.0
    return abs(a - b) / max(abs(a), abs(b))


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.12g}"
    return str(v)


def _table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    cells = [[str(c) for c in header], *[[str(c) for c in r] for r in rows]]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    lines = ["| " + " | ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) + " |"
             for r in cells]
    lines.insert(1, "|" + "|".join("-" * (w + 2) for w in widths) + "|")
    return "\n".join(lines)


def compare(
    before: Path,
    after: Path,
    *,
    rtol: float = 1e-9,
    metrics: Sequence[str] = DEFAULT_METRICS,
    suites: Sequence[str] | None = None,
    strict: bool = False,
    out: Any = None,
) -> int:
    """Compare two results files, print the report to ``out`` (stdout), return the exit
    status (0 same, 1 different; see the module docstring)."""
    out = out if out is not None else sys.stdout
    runs_b, err_b = load_runs(before, metrics, suites)
    runs_a, err_a = load_runs(after, metrics, suites)
    stats: dict[str, SuiteStats] = defaultdict(SuiteStats)
    differing: list[tuple[Key, Run, Run, dict[str, float]]] = []
    only: list[tuple[str, Key, Run]] = []
    dups: list[tuple[str, Key, int]] = []

    for i, (which, runs) in enumerate((("before", runs_b), ("after", runs_a))):
        for key, group in runs.items():
            st = stats[key[0]]
            n = len(group)
            if i == 0:
                st.before += n
            else:
                st.after += n
            st.success[i] += sum(r.success for r in group)
            st.collided[i] += sum(r.collided for r in group)
            if n > 1:
                dups.append((which, key, n))
                st.duplicates += n - 1

    for key in sorted(set(runs_b) | set(runs_a)):
        gb, ga = runs_b.get(key, []), runs_a.get(key, [])
        st = stats[key[0]]
        for rb, ra in zip(gb, ga, strict=False):  # duplicates paired in file order
            st.matched += 1
            diffs = {m: rel_diff(rb.metrics[m], ra.metrics[m]) for m in metrics}
            for m, d in diffs.items():
                st.max_rel[m] = max(st.max_rel.get(m, 0.0), d)
            same_outcome = rb.outcome == ra.outcome
            st.outcomes_equal += same_outcome
            if same_outcome and all(d <= rtol for d in diffs.values()):
                st.runs_equal += 1
            else:
                differing.append((key, rb, ra, diffs))
        for r in gb[len(ga):]:
            st.only_before += 1
            only.append(("before", key, r))
        for r in ga[len(gb):]:
            st.only_after += 1
            only.append(("after", key, r))

    print(f"before: {before} ({describe(before)})\nafter:  {after} ({describe(after)})\n"
          f"rtol: {rtol:g}; metrics: {', '.join(metrics)}", file=out)
    header = ["suite", "before", "after", "matched", "outcomes equal", "runs equal",
              *[f"max rel {m}" for m in metrics], "success b/a", "collided b/a",
              "only before", "only after"]
    rows = []
    for name in sorted(stats):
        st = stats[name]
        rows.append([name, st.before, st.after, st.matched, st.outcomes_equal, st.runs_equal,
                     *[f"{st.max_rel.get(m, 0.0):.3g}" for m in metrics],
                     f"{st.success[0]}/{st.success[1]}", f"{st.collided[0]}/{st.collided[1]}",
                     st.only_before, st.only_after])
    print("\n" + _table(header, rows), file=out)

    if differing:
        print(f"\nDiffering runs ({len(differing)}):", file=out)
        drows = []
        for (suite, scen, lab, seed), rb, ra, _ in differing:
            mb = ", ".join(f"{m}={_fmt(rb.metrics[m])}" for m in metrics)
            ma = ", ".join(f"{m}={_fmt(ra.metrics[m])}" for m in metrics)
            drows.append([suite, scen, lab, seed, rb.outcome, ra.outcome, mb, ma])
        print(_table(["suite", "scenario", "controller", "seed", "outcome before",
                      "outcome after", "metrics before", "metrics after"], drows), file=out)
    if only:
        print(f"\nRuns in one file only ({len(only)}):", file=out)
        orows = [[which, *key, r.outcome] for which, key, r in only]
        print(_table(["file", "suite", "scenario", "controller", "seed", "outcome"], orows),
              file=out)
    if dups:
        print(f"\nDuplicate keys (paired in file order; {len(dups)}):", file=out)
        print(_table(["file", "suite", "scenario", "controller", "seed", "rows"],
                     [[w, *k, n] for w, k, n in dups]), file=out)
    for which, errs in (("before", err_b), ("after", err_a)):
        if errs:
            text = ", ".join(f"{s}: {n}" for s, n in sorted(errs.items()))
            print(f"\nnote: {which} has runs that raised (errors table): {text}", file=out)

    problems = []
    if any(st.success[0] != st.success[1] or st.collided[0] != st.collided[1]
           for st in stats.values()):
        problems.append("success or collision counts differ")
    if only:
        problems.append("runs missing from one file")
    if dups:
        problems.append("duplicate keys")
    if strict and differing:
        problems.append("runs differ (--strict)")
    if problems:
        print(f"\nRESULT: DIFFERENT ({'; '.join(problems)})", file=out)
        return 1
    suffix = f" ({len(differing)} run(s) differ; not fatal without --strict)" if differing else ""
    print(f"\nRESULT: SAME{suffix}", file=out)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; returns the exit status."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("before", type=Path, help="results file of the reference version")
    p.add_argument("after", type=Path, help="results file of the version under test")
    p.add_argument("--rtol", type=float, default=1e-9,
                   help="relative tolerance of the metrics (default 1e-9)")
    p.add_argument("--metrics", default=",".join(DEFAULT_METRICS),
                   help="comma-separated metric columns to compare (default %(default)s)")
    p.add_argument("--suite", action="append", dest="suites", metavar="NAME",
                   help="compare only this suite (repeatable; default all)")
    p.add_argument("--strict", action="store_true",
                   help="exit 1 also when any matched run differs in outcome or metrics")
    args = p.parse_args(argv)
    metrics = tuple(m.strip() for m in args.metrics.split(",") if m.strip())
    if args.rtol < 0 or math.isnan(args.rtol):
        p.error("--rtol must be >= 0")
    try:
        return compare(args.before, args.after, rtol=args.rtol, metrics=metrics,
                       suites=args.suites, strict=args.strict)
    except CompareError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
