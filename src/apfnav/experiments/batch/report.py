"""Reports of a results store: a markdown table, figures, Parquet and CSV exports.

For each suite and controller (its label):

- runs; success rate with its 95 % Wilson score interval; collision and timeout rates;
- median and mean time to the goal, s, and mean energy index, over the successful runs;
- mean path length ratio (path length / straight start–goal distance, the ``straight_m``
  column stored with each run), over the successful runs;
- paired with a reference controller (same ``scenario_hash`` and ``seed``, both
  successful), the number of pairs and, for time and for energy index, the ratio of
  totals over the pairs (:func:`ratio_of_totals`: the controller's sum over the pairs /
  the reference's sum over the same pairs) and the median of the per-pair ratios
  (:func:`median_of_ratios`; pairs whose reference value is 0 are left out of it). The
  median explodes when the reference spends almost nothing in most pairs (a sequential
  run on an almost straight track); the ratio of totals does not. The reference is
  ``--reference`` if given, else the suite's controller of highest ``reference`` rank in
  the controller registry (``sequential``, then ``plain``);
- over its collided runs (:func:`collision_summary`), how many had the part hit seen
  before the impact, never seen, or not measured, and the median first-detection
  distance of the part hit (the ``hit_*`` metrics of :mod:`apfnav.sim.metrics`).

When the results hold fault variants (runs of :data:`FAULTS_ENTRY`, e.g. the ``faults-3d``
suite), a section pairs each with the suite's fault-free variant (:func:`fault_pairs`):
success and collisions of each over the same worlds and seeds, how many pairs changed
outcome each way, and the worlds where the fault added a collision, with why.

Files written to the output directory (each atomically: written to a temporary file in
the same directory, then renamed): ``report.md``, ``runs.parquet``, ``runs.csv``,
``<suite>-time.png``, ``<suite>-energy.png``, ``<suite>-success.png``.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import re
import statistics
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from apfnav.errors import ApfnavError, require
from apfnav.experiments.batch.store import ResultStore
from apfnav.experiments.benchmarks.barn_report import barn_section
from apfnav.experiments.stats import Z95, wilson_interval
from apfnav.io import atomic_path, write_text
from apfnav.sim.metrics import HIT_NEAR_M

__all__ = [
    "Z95",
    "CollisionStats",
    "FAULTS_ENTRY",
    "FaultPairStats",
    "GroupStats",
    "Report",
    "ReportError",
    "collision_summary",
    "collision_table",
    "default_reference",
    "fault_pairs",
    "fault_table",
    "markdown_table",
    "median_of_ratios",
    "provenance_table",
    "ratio_of_totals",
    "summarize",
    "wilson_interval",
    "write_report",
]

class ReportError(ApfnavError, ValueError):
    """A report cannot be made (no runs, unknown reference controller)."""


@dataclass(frozen=True)
class GroupStats:
    """The report's numbers for one (suite, controller label); rates in [0, 1], NaN
    where there is no data."""

    suite: str
    label: str
    controller: str
    runs: int
    successes: int
    success_rate: float
    success_lo: float
    success_hi: float
    collision_rate: float
    timeout_rate: float
    time_median: float
    time_mean: float
    energy_mean: float
    path_ratio_mean: float
    reference: str | None = None
    time_ratio_median: float = math.nan
    energy_ratio_median: float = math.nan
    pairs: int = 0
    time_ratio_total: float = math.nan
    energy_ratio_total: float = math.nan
    times: tuple[float, ...] = field(default=(), repr=False)
    energies: tuple[float, ...] = field(default=(), repr=False)


def _mean(xs: Sequence[float]) -> float:
    return statistics.fmean(xs) if xs else math.nan


def _median(xs: Sequence[float]) -> float:
    return statistics.median(xs) if xs else math.nan


Pair = tuple[float | None, float | None]
"""A paired run's metric: (controller's value, reference's value); None when unknown."""


def ratio_of_totals(pairs: Iterable[Pair]) -> float:
    """Sum of the controller's values / sum of the reference's values, over the pairs
    where both are known (a reference value of 0 counts); NaN when that sum is 0."""
    known = [(float(x), float(r)) for x, r in pairs if x is not None and r is not None]
    den = math.fsum(r for _, r in known)
    return math.fsum(x for x, _ in known) / den if den else math.nan


def median_of_ratios(pairs: Iterable[Pair]) -> float:
    """Median of value / reference value over the pairs where both are known and the
    reference's is not 0; NaN when there is none."""
    return _median([float(x) / float(r) for x, r in pairs if x is not None and r])


def default_reference(labels: Iterable[str]) -> str | None:
    """The label among ``labels`` that names the registered controller of highest
    ``reference`` rank (``sequential``, then ``plain``), else None."""
    from apfnav.sim.controllers import reference_order

    labels = set(labels)
    for name in reference_order():
        if name in labels:
            return name
    return None


def summarize(rows: Sequence[dict[str, Any]], reference: str | None = None) -> list[GroupStats]:
    """Per (suite, label) statistics of stored run rows (dicts with the ``runs`` columns),
    in order of first appearance.

    Raises:
        ReportError: ``reference`` is given but no suite has a controller of that label.
    """
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["suite"], r["label"]), []).append(r)
    labels_by_suite: dict[str, list[str]] = {}
    for suite, label in groups:
        labels_by_suite.setdefault(suite, []).append(label)
    if reference is not None and not any(reference in v for v in labels_by_suite.values()):
        have = sorted({lab for v in labels_by_suite.values() for lab in v})
        raise ReportError(
            f"--reference: no controller labelled {reference!r} in the results "
            f"(have: {', '.join(have) or 'none'})"
        )
    out = []
    for (suite, label), rs in groups.items():
        ref = reference if reference is not None else default_reference(labels_by_suite[suite])
        if ref not in labels_by_suite[suite]:
            ref = None
        ok = [r for r in rs if r["success"]]
        times = [float(r["time_s"]) for r in ok if r["time_s"] is not None]
        energies = [float(r["energy_index"]) for r in ok if r["energy_index"] is not None]
        ratios = [
            float(r["path_length_m"]) / float(r["straight_m"])
            for r in ok
            if r["path_length_m"] is not None and r["straight_m"]
        ]
        n = len(rs)
        k = len(ok)
        lo, hi = wilson_interval(k, n)
        tp: list[Pair] = []
        ep: list[Pair] = []
        if ref is not None:
            base = {
                (r["scenario_hash"], r["seed"]): r for r in groups[(suite, ref)] if r["success"]
            }
            for r in ok:
                b = base.get((r["scenario_hash"], r["seed"]))
                if b is not None:
                    tp.append((r["time_s"], b["time_s"]))
                    ep.append((r["energy_index"], b["energy_index"]))
        out.append(
            GroupStats(
                suite=suite,
                label=label,
                controller=str(rs[0]["controller"]),
                runs=n,
                successes=k,
                success_rate=k / n if n else math.nan,
                success_lo=lo,
                success_hi=hi,
                collision_rate=sum(bool(r["collided"]) for r in rs) / n if n else math.nan,
                timeout_rate=sum(r["outcome"] == "timeout" for r in rs) / n if n else math.nan,
                time_median=_median(times),
                time_mean=_mean(times),
                energy_mean=_mean(energies),
                path_ratio_mean=_mean(ratios),
                reference=ref,
                time_ratio_median=median_of_ratios(tp),
                energy_ratio_median=median_of_ratios(ep),
                pairs=len(tp),
                time_ratio_total=ratio_of_totals(tp),
                energy_ratio_total=ratio_of_totals(ep),
                times=tuple(times),
                energies=tuple(energies),
            )
        )
    return out


# --------------------------------------------------------------------------------------
# markdown
# --------------------------------------------------------------------------------------


def _f(x: float, digits: int = 1) -> str:
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def _pct(x: float) -> str:
    return "—" if math.isnan(x) else f"{100 * x:.0f} %"


_HEADER = (
    "| Suite | Controller | Runs | Success [95 % CI] | Collision | Timeout "
    "| Time median (s) | Time mean (s) | Energy mean | Path ratio "
    "| Time / ref (totals) | Energy / ref (totals) "
    "| Time / ref (median) | Energy / ref (median) | Pairs |"
)


def markdown_table(stats: Sequence[GroupStats]) -> str:
    """The statistics as a GitHub markdown table (one row per suite and controller)."""
    lines = [_HEADER, "|" + "---|" * _HEADER.count(" |")]
    for s in stats:
        if s.reference is None:
            ratios, pairs = ["—"] * 4, "—"
        elif s.label == s.reference:
            ratios, pairs = ["1 (ref)"] * 4, str(s.pairs)
        else:
            ratios = [
                _f(x, 2)
                for x in (
                    s.time_ratio_total,
                    s.energy_ratio_total,
                    s.time_ratio_median,
                    s.energy_ratio_median,
                )
            ]
            pairs = str(s.pairs)
        ci = f"{_pct(s.success_rate)} [{_pct(s.success_lo)}, {_pct(s.success_hi)}]"
        lines.append(
            f"| {s.suite} | {s.label} | {s.runs} | {ci} | {_pct(s.collision_rate)} "
            f"| {_pct(s.timeout_rate)} | {_f(s.time_median)} | {_f(s.time_mean)} "
            f"| {_f(s.energy_mean, 2)} | {_f(s.path_ratio_mean, 2)} | {' | '.join(ratios)} "
            f"| {pairs} |"
        )
    return "\n".join(lines) + "\n"


_NOTES = """\
Success: reached the goal radius without a collision; 95 % Wilson score interval.
Time, energy index and path ratio (path length / straight start-goal distance) are over
the successful runs. Ratios "/ ref" are over paired runs: the controller's run and the
reference's ({ref}) on the same scenario and seed, both successful ("Pairs" counts them).
"(totals)": the controller's total time (energy index) over the pairs / the reference's
total over the same pairs. "(median)": median over the pairs of the per-pair ratio (pairs
with a reference value of 0 left out); it explodes when the reference spends almost no
energy in most pairs (an almost straight run), the ratio of totals does not.
"""


# --------------------------------------------------------------------------------------
# files
# --------------------------------------------------------------------------------------


def _write_csv(path: Path, columns: Sequence[str], rows: Sequence[dict[str, Any]]) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow(["" if r[c] is None else r[c] for c in columns])
    write_text(path, buf.getvalue())


def _arrow_type(pa: Any, column: str, rows: Sequence[dict[str, Any]]) -> Any:
    if column in ("success", "collided"):
        return pa.bool_()
    values = [r[column] for r in rows if r[column] is not None]
    if values and all(isinstance(v, str) for v in values):
        return pa.string()
    if column in ("id", "seed", "escapes", "dimension"):
        return pa.int64()
    if values and all(isinstance(v, int) for v in values):
        return pa.int64()
    if not values and column in ("suite", "scenario", "outcome"):
        return pa.string()
    return pa.float64()


def _write_parquet(path: Path, columns: Sequence[str], rows: Sequence[dict[str, Any]]) -> None:
    pa = require("pyarrow", "cli")
    pq = require("pyarrow.parquet", "cli")
    arrays = {}
    for c in columns:
        t = _arrow_type(pa, c, rows)
        values = [r[c] for r in rows]
        if c in ("success", "collided"):
            values = [None if v is None else bool(v) for v in values]
        arrays[c] = pa.array(values, type=t)
    table = pa.table(arrays)
    with atomic_path(path) as tmp:
        pq.write_table(table, str(tmp))


def _figures(out: Path, suite: str, stats: Sequence[GroupStats]) -> list[Path]:
    require("matplotlib", "plot")
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    labels = [s.label for s in stats]
    files = []
    safe = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in suite)
    for what, attr, ylabel in (
        ("time", "times", "time to goal, s (successful runs)"),
        ("energy", "energies", "energy index (successful runs)"),
    ):
        fig, ax = plt.subplots(figsize=(1.6 + 1.2 * len(stats), 4.0))
        data = [list(getattr(s, attr)) or [math.nan] for s in stats]
        box = ax.boxplot(data, showmeans=True)
        ax.legend(  # below the axes, clear of the data
            [box["medians"][0], box["means"][0], box["fliers"][0]],
            ["median", "mean", "beyond 1.5 IQR"],
            loc="upper center",
            bbox_to_anchor=(0.5, -0.09),
            ncol=min(3, len(stats) + 1),
            frameon=False,
            fontsize="small",
            handlelength=1.5,
            columnspacing=1.0,
        )
        ax.set_xticks(range(1, len(labels) + 1), labels)
        ax.set_ylabel(ylabel)
        ax.set_title(f"{suite}: {what}")
        ax.grid(axis="y", alpha=0.3)
        fig.tight_layout()
        path = out / f"{safe}-{what}.png"
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format="png", dpi=110)
        plt.close(fig)
        files.append(path)
    fig, ax = plt.subplots(figsize=(1.6 + 1.2 * len(stats), 4.0))
    rate = [s.success_rate for s in stats]
    err = [
        [max(0.0, s.success_rate - s.success_lo) for s in stats],
        [max(0.0, s.success_hi - s.success_rate) for s in stats],
    ]
    ax.bar(labels, rate, yerr=err, capsize=4, color="tab:blue", alpha=0.8)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success rate (95 % Wilson interval)")
    ax.set_title(f"{suite}: success")
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    path = out / f"{safe}-success.png"
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)
    files.append(path)
    return files


@dataclass(frozen=True)
class CollisionStats:
    """The collided runs of one (suite, controller label) by first detection of the part
    hit (the ``hit_*`` metrics, :mod:`apfnav.sim.metrics`)."""

    suite: str
    label: str
    collisions: int
    seen: int
    never_seen: int
    not_measured: int
    seen_m_median: float
    seen_m_min: float
    seen_m_max: float
    seen_s_median: float
    first_seen_m: tuple[float, ...] = field(default=(), repr=False)
    control_failures: int = 0
    """Collisions whose part hit was first seen at or beyond the vehicle's avoidance
    distance (``control_failure`` = 1): the vehicle had room to avoid it."""
    avoidance_m: float = math.nan
    """Median avoidance distance of the collided runs, m (NaN: not measured)."""


def collision_summary(rows: Sequence[dict[str, Any]]) -> list[CollisionStats]:
    """Per (suite, label) with at least one collided run, in order of first appearance:
    how many were seen before the impact (``hit_seen`` = 1), never seen (0) or not
    measured (NULL: stored before the metric existed), and over the seen ones the median
    (min, max) first-detection distance, m, and the median time from it to the impact, s."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in rows:
        if r.get("collided"):
            groups.setdefault((r["suite"], r["label"]), []).append(r)
    out = []
    for (suite, label), rs in groups.items():
        seen = [r for r in rs if r.get("hit_seen") == 1]
        dist = [float(r["hit_first_seen_m"]) for r in seen if r.get("hit_first_seen_m") is not None]
        secs = [float(r["hit_first_seen_s"]) for r in seen if r.get("hit_first_seen_s") is not None]
        out.append(CollisionStats(
            suite=suite, label=label, collisions=len(rs), seen=len(seen),
            never_seen=sum(r.get("hit_seen") == 0 for r in rs),
            not_measured=sum(r.get("hit_seen") is None for r in rs),
            seen_m_median=_median(dist), seen_m_min=min(dist, default=math.nan),
            seen_m_max=max(dist, default=math.nan), seen_s_median=_median(secs),
            first_seen_m=tuple(dist),
            control_failures=sum(r.get("control_failure") == 1 for r in rs),
            avoidance_m=_median([float(r["avoidance_distance_m"]) for r in rs
                                 if r.get("avoidance_distance_m") is not None]),
        ))
    return out


_COLLISION_HEADER = (
    "| Suite | Controller | Collisions | Control failures | Seen | Never seen | Not measured "
    "| Avoidance distance (m) | First seen median (m) | First seen min–max (m) "
    "| Seen before impact median (s) |"
)


def collision_table(stats: Sequence[CollisionStats]) -> str:
    """The collided runs by first detection (:func:`collision_summary`) as a markdown
    table; "" when no run collided."""
    if not stats:
        return ""
    lines = [_COLLISION_HEADER, "|" + "---|" * _COLLISION_HEADER.count(" |")]
    for s in stats:
        span = "—" if math.isnan(s.seen_m_min) else f"{s.seen_m_min:.1f}–{s.seen_m_max:.1f}"
        lines.append(
            f"| {s.suite} | {s.label} | {s.collisions} | {s.control_failures} | {s.seen} "
            f"| {s.never_seen} | {s.not_measured} | {_f(s.avoidance_m)} "
            f"| {_f(s.seen_m_median)} | {span} | {_f(s.seen_s_median)} |"
        )
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------
# fault variants, paired against the fault-free variant
# --------------------------------------------------------------------------------------

#: The controller name the runs of a fault variant are stored under.
FAULTS_ENTRY = "apfnav.sim.navigation:with_faults"


@dataclass(frozen=True)
class FaultPairStats:
    """One fault variant paired with the fault-free variant of the same suite, controller
    and controller overrides: runs on the same world (``scenario_hash``) and seed.
    Rates in [0, 1] over the pairs; ``lost``: pairs the reference succeeded in and the
    fault did not, ``gained``: the reverse; ``new_collisions``: the fault collided and the
    reference did not (``cleared``: the reverse); ``new_collision_worlds``: (scenario
    name, seed, why) of those, ``why`` from the collision-cause metrics."""

    suite: str
    controller: str
    label: str
    reference: str
    faults: str
    pairs: int
    success_ref: float
    success: float
    collision_ref: float
    collision: float
    lost: int
    gained: int
    new_collisions: int
    cleared: int
    new_collision_worlds: tuple[tuple[str, int, str], ...] = ()

    @property
    def success_delta_pts(self) -> float:
        """Success rate of the fault minus the reference's, percentage points."""
        return 100.0 * (self.success - self.success_ref)

    @property
    def collision_delta_pts(self) -> float:
        """Collision rate of the fault minus the reference's, percentage points."""
        return 100.0 * (self.collision - self.collision_ref)


def _fault_params(row: dict[str, Any]) -> dict[str, Any]:
    try:
        params = json.loads(row.get("overrides") or "{}")
    except (TypeError, ValueError):
        return {}
    return params if isinstance(params, dict) else {}


def _fault_text(params: dict[str, Any]) -> str:
    from apfnav.sim.navigation import FAULT_KEYS

    parts = [f"{k} = {json.dumps(params[k])}" for k in FAULT_KEYS if params.get(k) is not None]
    return ", ".join(parts) or "none"


def _fault_order(params: dict[str, Any]) -> list[tuple[int, tuple[float, ...]]]:
    """Sort key of a variant: (index in FAULT_KEYS, value) of each fault it sets."""
    from apfnav.sim.navigation import FAULT_KEYS

    out = []
    for i, k in enumerate(FAULT_KEYS):
        v = params.get(k)
        if v is None:
            continue
        try:
            value = tuple(float(x) for x in v) if isinstance(v, list) else (float(v),)
        except (TypeError, ValueError):
            value = ()
        out.append((i, value))
    return out


def _why(row: dict[str, Any]) -> str:
    """Why a run collided, from its collision-cause metrics."""
    if row.get("hit_seen") == 0:
        return "part hit never seen"
    if row.get("control_failure") == 1:
        return "seen in time: a control failure"
    if row.get("hit_seen") == 1:
        m = row.get("hit_first_seen_m")
        return "seen too late" + (f" ({float(m):.1f} m)" if m is not None else "")
    return "not measured"


def fault_pairs(rows: Sequence[dict[str, Any]]) -> list[FaultPairStats]:
    """Each fault variant (runs of :data:`FAULTS_ENTRY`, told apart by label) paired with
    the fault-free variant (the one whose ``params`` set no fault, :data:`FAULT_KEYS
    <apfnav.sim.navigation.FAULT_KEYS>`) of the same suite, controller and overrides, in
    order of first appearance; variants without such a reference are left out."""
    from apfnav.sim.navigation import FAULT_KEYS

    groups: dict[tuple[str, str, str], dict[str, list[dict[str, Any]]]] = {}
    params_of: dict[tuple[str, str, str, str], dict[str, Any]] = {}
    for r in rows:
        if r.get("controller") != FAULTS_ENTRY:
            continue
        params = _fault_params(r)
        inner = str(params.get("controller", "potential"))
        inner_overrides = json.dumps(params.get("overrides") or {}, sort_keys=True)
        key = (r["suite"], inner, inner_overrides)
        groups.setdefault(key, {}).setdefault(r["label"], []).append(r)
        params_of.setdefault((*key, r["label"]), params)
    out: list[FaultPairStats] = []
    for key, variants in groups.items():
        refs = [lab for lab in variants
                if not any(params_of[(*key, lab)].get(k) is not None for k in FAULT_KEYS)]
        if not refs:
            continue
        ref = refs[0]
        base = {(r["scenario_hash"], r["seed"]): r for r in variants[ref]}
        # in the order of the fault keys, then of their values (not of completion)
        order = sorted(variants, key=lambda lab: _fault_order(params_of[(*key, lab)]))
        for label in order:
            rs = variants[label]
            if label == ref:
                continue
            pairs = [(r, base[(r["scenario_hash"], r["seed"])]) for r in rs
                     if (r["scenario_hash"], r["seed"]) in base]
            n = len(pairs)
            if not n:
                continue
            new = [(str(r["scenario"]), int(r["seed"]), _why(r)) for r, b in pairs
                   if r["collided"] and not b["collided"]]
            out.append(FaultPairStats(
                suite=key[0], controller=key[1], label=label, reference=ref,
                faults=_fault_text(params_of[(*key, label)]), pairs=n,
                success_ref=sum(bool(b["success"]) for _, b in pairs) / n,
                success=sum(bool(r["success"]) for r, _ in pairs) / n,
                collision_ref=sum(bool(b["collided"]) for _, b in pairs) / n,
                collision=sum(bool(r["collided"]) for r, _ in pairs) / n,
                lost=sum(bool(b["success"]) and not r["success"] for r, b in pairs),
                gained=sum(bool(r["success"]) and not b["success"] for r, b in pairs),
                new_collisions=len(new),
                cleared=sum(bool(b["collided"]) and not r["collided"] for r, b in pairs),
                new_collision_worlds=tuple(new),
            ))
    return out


def _signed(x: float) -> str:
    return "—" if math.isnan(x) else f"{x:+.1f}"


def _pct1(x: float) -> str:
    return "—" if math.isnan(x) else f"{100 * x:.1f} %"


def fault_table(stats: Sequence[FaultPairStats], worlds: int = 5) -> str:
    """The markdown table of :func:`fault_pairs` (empty string when there is none), then
    the worlds where each fault added a collision (at most ``worlds`` per variant)."""
    if not stats:
        return ""
    lines = [
        "| Suite | Controller | Variant | Faults | Pairs | Success (ref → fault) "
        "| Δ success, pts | Collisions (ref → fault) | Δ collisions, pts "
        "| Lost / gained | New / cleared collisions |",
        "|---|---|---|---|---:|---|---:|---|---:|---|---|",
    ]
    for s in stats:
        lines.append(
            f"| {s.suite} | {s.controller} | {s.label} | {s.faults} | {s.pairs} "
            f"| {_pct1(s.success_ref)} → {_pct1(s.success)} "
            f"| {_signed(s.success_delta_pts)} "
            f"| {_pct1(s.collision_ref)} → {_pct1(s.collision)} "
            f"| {_signed(s.collision_delta_pts)} | {s.lost} / {s.gained} "
            f"| {s.new_collisions} / {s.cleared} |"
        )
    notes = []
    for s in stats:
        if s.new_collision_worlds:
            shown = ", ".join(f"{name} (seed {seed}: {why})"
                              for name, seed, why in s.new_collision_worlds[:worlds])
            more = len(s.new_collision_worlds) - worlds
            notes.append(f"- {s.suite} / {s.label}: {shown}"
                         + (f", and {more} more" if more > 0 else ""))
    text = "\n".join(lines) + "\n"
    if notes:
        text += "\nWorlds where the fault added a collision:\n\n" + "\n".join(notes) + "\n"
    return text


_FAULT_NOTES = """\
Each fault variant (`entry = "apfnav.sim.navigation:with_faults"`, its faults in `params`)
is paired with the variant of the same suite, controller and overrides that sets no
fault (its label under "ref"), run for run: same world (`scenario_hash`) and seed, so the
worlds and the sensor's random numbers are the same and only the fault differs. "Lost /
gained": pairs the fault-free run succeeded in and the faulty one did not, and the
reverse; "new / cleared collisions" likewise for collisions. Δ: the fault's rate minus
the reference's, percentage points.
"""


_COLLISION_NOTES = """\
The part of the obstacle hit: the sensor returns within {near:g} m of the impact point
(the surface point nearest the vehicle when it collided). "Seen": some return of the run
fell there before the impact; "First seen": the distance from the vehicle to it at the
first control step it did, and how long before the impact that was. "Never seen": no
return ever fell there. "Not measured": stored before these metrics existed.
"Avoidance distance": what this vehicle needs to turn away from a wall across its track
once it sees it (lag run, a quarter turn, the hull; from its profile identified in the
simulator before the run, `apfnav.control.feasibility`). "Control failures": collisions
whose part hit was first seen at or beyond it: the vehicle had room to avoid it. The
others were seen too late or never: the sensor's limit.
"""


@dataclass
class Report:
    """What :func:`write_report` produced."""

    stats: list[GroupStats]
    markdown: str
    table: str
    files: list[Path]
    errors: int


def provenance_table(rows: Sequence[dict[str, Any]]) -> str:
    """What made the runs, per suite and label: the controller, the backends
    (``numba``: compiled kernels, or ``numpy``), the apfnav versions and the number of
    distinct resolved configurations (one per scenario table and vehicle, at most), from
    the ``backend``, ``apfnav_version`` and ``config_json`` columns."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["suite"], r["label"]), []).append(r)
    lines = ["| Suite | Controller | Runs | Entry | Backend | apfnav | Configurations |",
             "|---|---|---|---|---|---|---|"]
    for (suite, label), rs in groups.items():
        def values(key: str, rs: list[dict[str, Any]] = rs) -> str:
            return ", ".join(sorted({str(r.get(key) or "?") for r in rs}))
        configs = len({r.get("config_json") for r in rs})
        lines.append(f"| {suite} | {label} | {len(rs)} | {values('controller')} "
                     f"| {values('backend')} | {values('apfnav_version')} | {configs} |")
    return "\n".join(lines) + "\n"


_VARIANT_NAME = re.compile(r"^[a-z0-9_]+-(?P<variant>[A-Za-z0-9_.-]+)-\d+$")


def _variant_of(row: dict[str, Any]) -> str:
    """The variant of a generated world (the ``variant`` generator parameter, which names
    it ``<generator>-<variant>-<seed>``), or ""."""
    m = _VARIANT_NAME.match(str(row.get("scenario", "")))
    return m.group("variant") if m else ""


def by_variant(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """``rows`` with the ``suite`` of each run renamed ``suite [variant, 3D]`` in a suite
    whose runs have more than one (variant, dimension): the report's rows never pool 2D
    with 3D runs, or one vehicle and sensor variant with another (copies; others as is)."""
    groups: dict[str, set[tuple[str, int]]] = {}
    for r in rows:
        groups.setdefault(r["suite"], set()).add((_variant_of(r), int(r["dimension"])))
    out = []
    for r in rows:
        if len(groups[r["suite"]]) > 1:
            variant = _variant_of(r)
            tag = f"{variant}, {int(r['dimension'])}D" if variant else f"{int(r['dimension'])}D"
            r = {**r, "suite": f"{r['suite']} [{tag}]"}
        out.append(r)
    return out


def write_report(
    db: str | os.PathLike[str],
    out: str | os.PathLike[str] = "report",
    *,
    reference: str | None = None,
    figures: bool = True,
    exports: bool = True,
) -> Report:
    """Summarise the results file ``db`` into the directory ``out`` (created).

    Raises:
        StoreError: ``db`` is missing or not a results file. ReportError: no runs, or an
        unknown ``reference``.
    """
    # one read transaction: the runs, columns and errors of one instant, whatever a batch
    # writing to the file commits meanwhile
    with ResultStore(db, create=False) as store, store.snapshot():
        rows = store.rows()
        columns = store.columns()
        errors = store.errors()
    if not rows:
        raise ReportError(f"{db}: no runs stored yet")
    rows = by_variant(rows)
    stats = summarize(rows, reference)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    table = markdown_table(stats)
    refs = sorted({s.reference for s in stats if s.reference})
    ref_text = " / ".join(refs) if refs else "none (no reference controller in the results)"
    parts = [f"# apfnav batch report: {Path(db).name}\n", table, _NOTES.format(ref=ref_text)]
    collisions = collision_table(collision_summary(rows))
    if collisions:
        parts.append("\n## Collisions by first detection of the part hit\n\n" + collisions
                     + "\n" + _COLLISION_NOTES.format(near=HIT_NEAR_M))
    if errors:
        parts.append(f"\n{len(errors)} run(s) raised an error (see the `errors` table):\n")
        for e in errors[:20]:
            parts.append(
                f"- {e['suite']} / {e['scenario']} / {e['label']} / seed {e['seed']}: "
                f"{e['message'].splitlines()[0] if e['message'] else ''}\n"
            )
    barn = barn_section(rows)  # the BARN table (score, DWA beside) when there are BARN runs
    if barn:
        parts.append("\n" + barn)
    faults = fault_table(fault_pairs(rows))  # when the results hold fault variants
    if faults:
        parts.append("\n## Paired against the fault-free variant\n\n" + faults + "\n"
                     + _FAULT_NOTES)
    parts.append("\n## What made the runs\n\n" + provenance_table(rows)
                 + "\nEach run's resolved configuration (every controller parameter after "
                 "defaults and vehicle hints) is in the `config_json` column of the exports.\n")
    markdown = "".join(p if p.endswith("\n") else p + "\n" for p in parts)
    files: list[Path] = []
    path = out / "report.md"
    write_text(path, markdown)
    files.append(path)
    if exports:
        _write_parquet(out / "runs.parquet", columns, rows)
        _write_csv(out / "runs.csv", columns, rows)
        files += [out / "runs.parquet", out / "runs.csv"]
    if figures:
        for suite in dict.fromkeys(s.suite for s in stats):
            files += _figures(out, suite, [s for s in stats if s.suite == suite])
    return Report(stats, markdown, table, files, len(errors))
