"""The BARN table: success, collision, timeout and score per controller, beside DWA.

Reads the runs of a results store (``apfnav barn`` writes them; the scenario names
``barn-NNN`` identify the worlds) and the published DWA results shipped in
``apfnav/benchmarks/data`` (see its ``SOURCE.md``):

- ``DWA (published)``: the ROS move_base DWA planner, all 300 worlds x 20 runs (93.5 %
  success over all 300), restricted to the worlds of the table; collision and timeout
  rates are not in that file;
- ``DWA (challenge)``: the 50 test worlds of the BARN challenge (0, 6, ..., 294) x 10 runs,
  with collision and timeout rates; shown in the test-world table.

Score of a run: ``success * t_opt / clip(t, 2 t_opt, 8 t_opt)``
(:func:`~apfnav.experiments.benchmarks.barn.score`), and the pre-2024 variant with the
lower clip at ``4 t_opt``; DWA's scores
are recomputed from its times the same way. Our results come from a kinematic simulation
with a 2D LiDAR, the published ones from Gazebo: the table says so ("BARN geometry,
kinematic protocol").
"""

from __future__ import annotations

import math
import os
import statistics
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from apfnav.errors import ApfnavError
from apfnav.experiments.batch.store import ResultStore
from apfnav.experiments.benchmarks.barn import (
    N_WORLDS,
    barn_rows,
    load_world,
    reference_results,
    score,
)
from apfnav.experiments.benchmarks.gallery import gallery_markdown, write_gallery
from apfnav.experiments.stats import wilson_interval
from apfnav.io import write_text

__all__ = [
    "PROTOCOL",
    "TEST_WORLDS",
    "BarnReport",
    "BarnStats",
    "BarnReportError",
    "barn_markdown",
    "barn_rows",
    "check_barn_labels",
    "barn_section",
    "barn_table",
    "reference_stats",
    "summarize_barn",
    "write_barn_report",
]

PROTOCOL = "BARN geometry, kinematic protocol"
"""The label every BARN table carries."""

TEST_WORLDS: tuple[int, ...] = tuple(range(0, N_WORLDS, 6))
"""The 50 test worlds of the BARN challenge (those of the shipped ``dwa_out.txt``)."""


class BarnReportError(ApfnavError, ValueError):
    """No BARN runs in the results file."""


@dataclass(frozen=True)
class BarnStats:
    """One row of the BARN table; rates in [0, 1], NaN where unknown.

    Attributes:
        label: controller label (or the reference's name).
        runs: runs counted.
        worlds: distinct worlds.
        seeds: distinct seeds (runs per world for the references).
        success_rate, success_lo, success_hi: success and its 95 % Wilson interval.
        collision_rate, timeout_rate: NaN when the source does not give them.
        score: mean score with the lower clip at 2 t_opt (since 2024).
        score4: mean score with the lower clip at 4 t_opt (before 2024).
        time_median: median time of the successful runs, s.
        reference: True for published results.
        failed_worlds: worlds with at least one failed run (ours only).
    """

    label: str
    runs: int
    worlds: int
    seeds: int
    success_rate: float
    success_lo: float
    success_hi: float
    collision_rate: float
    timeout_rate: float
    score: float
    score4: float
    time_median: float
    reference: bool = False
    failed_worlds: tuple[int, ...] = field(default=(), repr=False)


def summarize_barn(rows: Sequence[dict[str, Any]],
                   worlds: Iterable[int] | None = None) -> list[BarnStats]:
    """Per controller label (in order of first appearance), over ``worlds`` (default:
    all the runs)."""
    keep = None if worlds is None else set(worlds)
    groups: dict[str, list[dict[str, Any]]] = {}
    for r in barn_rows(rows):
        if keep is None or r["world"] in keep:
            groups.setdefault(r["label"], []).append(r)
    out = []
    for label, rs in groups.items():
        n = len(rs)
        ok = [r for r in rs if r["success"]]
        lo, hi = wilson_interval(len(ok), n)
        scores2, scores4 = [], []
        for r in rs:
            t_opt = load_world(r["world"]).t_opt
            scores2.append(score(bool(r["success"]), r["time_s"], t_opt, 2.0))
            scores4.append(score(bool(r["success"]), r["time_s"], t_opt, 4.0))
        times = [float(r["time_s"]) for r in ok if r["time_s"] is not None]
        failed = sorted({r["world"] for r in rs if not r["success"]})
        out.append(BarnStats(
            label=label, runs=n, worlds=len({r["world"] for r in rs}),
            seeds=len({r["seed"] for r in rs}),
            success_rate=len(ok) / n, success_lo=lo, success_hi=hi,
            collision_rate=sum(bool(r["collided"]) for r in rs) / n,
            timeout_rate=sum(r["outcome"] == "timeout" for r in rs) / n,
            score=statistics.fmean(scores2), score4=statistics.fmean(scores4),
            time_median=statistics.median(times) if times else math.nan,
            failed_worlds=tuple(failed),
        ))
    return out


def reference_stats(worlds: Iterable[int] | None = None, *,
                    test_set: bool = False) -> BarnStats | None:
    """The published DWA results as a table row: the 300-world file restricted to
    ``worlds`` (default all), or with ``test_set`` the 50-world challenge file (restricted
    to ``worlds`` too). None if no published run is on those worlds."""
    ref = reference_results()["dwa-50" if test_set else "dwa-300"]
    if worlds is not None:
        ref = ref.subset(worlds)
    n = int(ref.worlds.shape[0])
    if n == 0:
        return None
    k = int(ref.success.sum())
    lo, hi = wilson_interval(k, n)
    ok_times = ref.time_s[ref.success]
    return BarnStats(
        label="DWA (challenge, published)" if test_set else "DWA (published)",
        runs=n, worlds=int(np.unique(ref.worlds).shape[0]),
        seeds=int(round(n / max(1, np.unique(ref.worlds).shape[0]))),
        success_rate=k / n, success_lo=lo, success_hi=hi,
        collision_rate=float(ref.collision.mean()) if ref.collision is not None else math.nan,
        timeout_rate=float(ref.timeout.mean()) if ref.timeout is not None else math.nan,
        score=float(ref.scores(2.0).mean()), score4=float(ref.scores(4.0).mean()),
        time_median=float(np.median(ok_times)) if ok_times.size else math.nan,
        reference=True,
    )


def _pct(x: float, digits: int = 1) -> str:
    return "—" if x is None or math.isnan(x) else f"{100 * x:.{digits}f} %"


def _num(x: float, digits: int = 3) -> str:
    return "—" if x is None or math.isnan(x) else f"{x:.{digits}f}"


_HEADER = ("| Controller | Worlds x runs | Success [95 % CI] | Collision | Timeout "
           "| Score | Score (4x clip) | Median time (s) |")


def barn_table(stats: Sequence[BarnStats]) -> str:
    """A markdown table of BARN rows (ours first, then references)."""
    lines = [_HEADER, "|---|---|---|---|---|---|---|---|"]
    for s in stats:
        name = f"{s.label} ¹" if s.reference else s.label
        ci = f"{_pct(s.success_rate)} [{_pct(s.success_lo, 0)}, {_pct(s.success_hi, 0)}]"
        lines.append(
            f"| {name} | {s.worlds} x {s.seeds} | {ci} | {_pct(s.collision_rate)} "
            f"| {_pct(s.timeout_rate)} | {_num(s.score)} | {_num(s.score4)} "
            f"| {_num(s.time_median, 1)} |"
        )
    return "\n".join(lines) + "\n"


_NOTES = f"""\
{PROTOCOL}: the BARN worlds, start, goal (1 m tolerance) and 100 s limit, with a
kinematic unicycle (disc of 0.22 m, 2 m/s, 2 rad/s) and a 2D LiDAR (270 deg, 720 rays,
30 m, 0.01 m noise) in apfnav's simulator, not the Gazebo protocol of the published
figures. Score: mean of success x t_opt / clip(t, 2 t_opt, 8 t_opt), t_opt = reference
path length / 2 m/s (ceiling 0.5); "4x clip": the pre-2024 lower clip 4 t_opt (ceiling
0.25). ¹ Published DWA results (Gazebo, ROS move_base), scores recomputed from their times;
the 300-world file gives no collision/timeout split. The best self-reported challenge
entry (2023) claims 99 % success and 0.6 % collisions on the 50 test worlds.
"""


def barn_markdown(rows: Sequence[dict[str, Any]]) -> str:
    """The BARN section of a report: the table over the worlds run, beside DWA on the same
    worlds, and the same on the 50 challenge test worlds when any were run."""
    brows = barn_rows(rows)
    if not brows:
        raise BarnReportError("no BARN runs (scenarios named barn-NNN) in the results")
    worlds = sorted({r["world"] for r in brows})
    ours = summarize_barn(brows)
    ref = reference_stats(worlds)
    parts = [f"## BARN ({PROTOCOL})\n\n",
             f"All worlds run ({len(worlds)} of {N_WORLDS}):\n\n",
             barn_table(ours + ([ref] if ref else []))]
    test = [w for w in worlds if w in set(TEST_WORLDS)]
    if test:
        ours_t = summarize_barn(brows, test)
        refs = [r for r in (reference_stats(test), reference_stats(test, test_set=True)) if r]
        parts += [f"\nThe challenge's test worlds ({len(test)} of {len(TEST_WORLDS)}: "
                  "0, 6, ..., 294):\n\n", barn_table(ours_t + refs)]
    parts += ["\n", _NOTES]
    for s in ours:
        if s.failed_worlds:
            shown = ", ".join(str(w) for w in s.failed_worlds[:60])
            more = f" ... ({len(s.failed_worlds)} in all)" if len(s.failed_worlds) > 60 else ""
            parts.append(f"\nFailed worlds, {s.label}: {shown}{more}\n")
    return "".join(parts)


def barn_section(rows: Sequence[dict[str, Any]]) -> str | None:
    """The BARN markdown section for a generic report, or None when ``rows`` hold no BARN
    run (the hook :func:`apfnav.experiments.batch.report.write_report` may call)."""
    if not barn_rows(rows):
        return None
    return barn_markdown(rows)


def _check_labels(labels: Sequence[str], brows: Sequence[dict[str, Any]],
                  db: str | os.PathLike[str]) -> None:
    """Raise BarnReportError unless ``labels`` is a non-empty list of labels of ``brows``."""
    have = sorted({str(r["label"]) for r in brows})
    unknown = [lab for lab in labels if lab not in have]
    if unknown or not labels:
        got = ", ".join(map(repr, unknown)) if unknown else "none"
        raise BarnReportError(f"--controllers: expected labels of BARN runs in {db} "
                              f"(have: {', '.join(have) or 'none'}), got {got}")


def check_barn_labels(db: str | os.PathLike[str], labels: Sequence[str] | None) -> None:
    """The ``labels`` check of :func:`write_barn_report`, for a command to make before it
    creates the output directory (a mistyped ``--controllers`` leaves nothing behind).

    Raises:
        StoreError: ``db`` is missing or not a results file. BarnReportError: ``labels``
        names a label no BARN run has.
    """
    if labels is None:
        return
    with ResultStore(db, create=False) as store:
        brows = barn_rows(store.rows())
    if brows:
        _check_labels(labels, brows, db)


@dataclass
class BarnReport:
    """What :func:`write_barn_report` produced."""

    stats: list[BarnStats]
    markdown: str
    files: list[Path]
    gallery: list[Any] = field(default_factory=list)


def write_barn_report(
    db: str | os.PathLike[str],
    out: str | os.PathLike[str] = "barn-report",
    *,
    gallery: bool = True,
    labels: Sequence[str] | None = None,
    limit: int | None = None,
    workers: int | None = 0,
) -> BarnReport:
    """Write ``barn.md`` (the tables) and, with ``gallery``, the failure gallery
    (:func:`apfnav.experiments.benchmarks.gallery.write_gallery`) into ``out``.

    Raises:
        StoreError: ``db`` is missing or not a results file. BarnReportError: no BARN
        runs in it, or ``labels`` names a label none of them has.
    """
    with ResultStore(db, create=False) as store:
        rows = store.rows()
    brows = barn_rows(rows)
    if labels is not None and brows:  # with no BARN run at all, barn_markdown says so
        _check_labels(labels, brows, db)
    md = barn_markdown(rows)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    items: list[Any] = []
    if gallery:
        items = write_gallery(rows, out / "gallery", labels=labels, limit=limit,
                              workers=workers)
        md += "\n" + gallery_markdown(items, "gallery")
        files += [it.png for it in items]
    path = out / "barn.md"
    write_text(path, f"# apfnav on BARN: {Path(db).name}\n\n{md}")
    files.insert(0, path)
    return BarnReport(summarize_barn(rows), md, files, items)
