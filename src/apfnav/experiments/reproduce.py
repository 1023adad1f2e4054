"""The paper's three simulations: the runs, their numbers and the verdicts.

The job that runs them and writes the files (``apfnav reproduce``) is
:func:`apfnav.plots.reproduce.reproduce`, in the figures layer since it draws them; it runs

- ``deadlock-2d`` with the plain potential and the potential method (Figure 4),
- ``vertical-3d`` and ``horizontal-3d`` with sequential operation and the potential
  method (Figures 5 and 6),

and writes into ``out_dir``: ``fig1_field.png`` (the potential field, Figure 1),
``fig4_deadlock_2d.png``, ``fig5_vertical_3d.png``, ``fig6_horizontal_3d.png`` (paths;
sequential red, potential blue), ``fig7_time.png`` and ``fig8_energy.png`` (bar charts),
``results.csv`` (one row per scenario and controller) and ``results.md`` (the table and a
verdict per claim of the paper). Every file is written atomically, so an interrupted run
leaves complete files only (the new ones it got to, the old ones otherwise).

The verdicts are computed from the numbers (:func:`verdicts`), never written in advance:

(a) the potential method reaches the goal of ``deadlock-2d`` where the plain potential
    stalls (does not arrive, without colliding);
(b) the potential method needs less time than sequential operation in both 3D scenarios
    (both must arrive for a time to compare);
(c) it has a lower energy index in both (both must arrive: the index of a run that
    stopped early is not comparable).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from apfnav import __version__

__all__ = [
    "FIGURES",
    "RUNS",
    "ROW_KEYS",
    "SCENARIOS_3D",
    "Claim",
    "ReproduceReport",
    "result_row",
    "verdicts",
    "results_markdown",
    "results_table_markdown",
]

RUNS: tuple[tuple[str, str], ...] = (
    ("deadlock-2d", "plain"),
    ("deadlock-2d", "potential"),
    ("vertical-3d", "sequential"),
    ("vertical-3d", "potential"),
    ("horizontal-3d", "sequential"),
    ("horizontal-3d", "potential"),
)
"""(scenario, controller) of every run, in order."""

SCENARIOS_3D = ("vertical-3d", "horizontal-3d")
"""The 3D scenarios of claims (b) and (c) (Figures 5 to 8)."""

ROW_KEYS = (
    "scenario", "controller", "seed", "outcome", "success", "collided", "time_s",
    "path_length_m", "energy_index", "min_clearance_m", "escapes", "end_time_s",
    "final_distance_m",
)
"""Columns of ``results.csv`` (and keys of :func:`result_row`)."""

FIGURES = {
    "fig1": "fig1_field.png",
    "fig4": "fig4_deadlock_2d.png",
    "fig5": "fig5_vertical_3d.png",
    "fig6": "fig6_horizontal_3d.png",
    "fig7": "fig7_time.png",
    "fig8": "fig8_energy.png",
}
"""File name of each figure."""

@dataclass(frozen=True)
class Claim:
    """One claim of the paper and whether the numbers reproduce it.

    Attributes:
        key: ``"a"``, ``"b"`` or ``"c"``.
        title: the claim, one line.
        reproduced: True if the numbers support it.
        text: one paragraph with the numbers (Markdown).
    """

    key: str
    title: str
    reproduced: bool
    text: str

    @property
    def verdict(self) -> str:
        """``"reproduced"`` or ``"NOT reproduced"``."""
        return "reproduced" if self.reproduced else "NOT reproduced"


@dataclass(frozen=True)
class ReproduceReport:
    """What :func:`apfnav.plots.reproduce.reproduce` did.

    Attributes:
        out_dir: the output directory.
        files: every file written, in order.
        rows: one :func:`result_row` per run.
        claims: the three :class:`Claim` verdicts.
        wall_s: wall-clock seconds of the whole job.
        results: the :class:`~apfnav.sim.simulate.SimResult` of each (scenario, controller).
    """

    out_dir: Path
    files: tuple[Path, ...]
    rows: tuple[dict[str, Any], ...]
    claims: tuple[Claim, ...]
    wall_s: float
    results: dict[tuple[str, str], Any] = field(repr=False, default_factory=dict)


def result_row(result: Any) -> dict[str, Any]:
    """The summary row of one run (keys :data:`ROW_KEYS`)."""
    traj = result.trajectory
    m = result.metrics
    last = traj.position[-1] if len(traj) else result.scenario.start_position
    row = {
        "scenario": result.scenario.name,
        "controller": result.controller,
        "seed": int(result.seed),
        "outcome": result.outcome,
    }
    for key in ("success", "collided", "time_s", "path_length_m", "energy_index",
                "min_clearance_m", "escapes"):
        row[key] = m.get(key)
    row["end_time_s"] = float(traj.t[-1]) if len(traj) else 0.0
    row["final_distance_m"] = float(np.linalg.norm(last - result.scenario.goal_position))
    for key, value in row.items():  # results.csv holds exactly these numbers
        if isinstance(value, float):
            row[key] = round(value, 6)
    return row


# --------------------------------------------------------------------------- verdicts


def _truth(v: Any) -> bool:
    return v is True or str(v).strip().lower() == "true"


def _num(v: Any) -> float | None:
    if v is None or v == "":
        return None
    return float(v)


def _index(rows: Sequence[Mapping[str, Any]]) -> dict[tuple[str, str], Mapping[str, Any]]:
    return {(str(r["scenario"]), str(r["controller"])): r for r in rows}


_FAIL = {"collided": "collided", "timeout": "did not arrive (timeout)"}


def _failure(row: Mapping[str, Any]) -> str:
    outcome = str(row.get("outcome"))
    end = _num(row.get("end_time_s"))
    at = f" at t = {end:.1f} s" if end is not None else ""
    return f"{_FAIL.get(outcome, outcome)}{at}"


def _claim_a(idx: dict) -> Claim:
    title = "Deadlock avoided in 2D where the plain potential stalls"
    pot, plain = idx.get(("deadlock-2d", "potential")), idx.get(("deadlock-2d", "plain"))
    if pot is None or plain is None:
        return Claim("a", title, False, "The deadlock-2d runs are missing.")
    pot_ok = _truth(pot["success"])
    plain_stalls = (not _truth(plain["success"])) and not _truth(plain["collided"])
    if pot_ok:
        esc = pot.get("escapes")
        esc_txt = f", {int(float(esc))} deadlock escape(s)" if esc not in (None, "") else ""
        p_txt = (f"the potential method reached the goal in {_num(pot['time_s']):.1f} s "
                 f"(path {_num(pot['path_length_m']):.1f} m{esc_txt})")
    else:
        p_txt = (f"the potential method {_failure(pot)}, "
                 f"{_num(pot['final_distance_m']):.1f} m from the goal")
    if _truth(plain["success"]):
        q_txt = (f"the plain potential also arrived ({_num(plain['time_s']):.1f} s), so there "
                 f"was no deadlock to avoid")
    elif _truth(plain["collided"]):
        q_txt = f"the plain potential {_failure(plain)} rather than stalling"
    else:
        q_txt = (f"the plain potential stalled: after {_num(plain['end_time_s']):.1f} s it "
                 f"was still {_num(plain['final_distance_m']):.1f} m from the goal")
    ok = pot_ok and plain_stalls
    text = f"On `deadlock-2d` {p_txt}; {q_txt}."
    return Claim("a", title, ok, text)


def _compare(idx: dict, metric: str, what: str, unit: str, fmt: str) -> tuple[bool, list[str]]:
    ok = True
    parts = []
    for sc in SCENARIOS_3D:
        pot, seq = idx.get((sc, "potential")), idx.get((sc, "sequential"))
        if pot is None or seq is None:
            ok = False
            parts.append(f"`{sc}`: runs missing")
            continue
        failed = [(name, r) for name, r in (("potential method", pot),
                                            ("sequential operation", seq))
                  if not _truth(r["success"])]
        if failed:
            ok = False
            why = "; ".join(f"the {name} {_failure(r)}" for name, r in failed)
            parts.append(f"`{sc}`: {why}, so there is no {what} to compare")
            continue
        vp, vs = _num(pot[metric]), _num(seq[metric])
        rel = 100.0 * (vp / vs - 1.0) if vs else float("nan")
        better = vp < vs
        ok = ok and better
        parts.append(f"`{sc}`: potential {format(vp, fmt)}{unit} vs sequential "
                     f"{format(vs, fmt)}{unit} ({rel:+.1f} %, "
                     f"{'less' if better else 'not less'})")
    return ok, parts


def _claim_b(idx: dict) -> Claim:
    title = "The potential method needs less time than sequential operation in both 3D scenarios"
    ok, parts = _compare(idx, "time_s", "arrival time", " s", ".1f")
    return Claim("b", title, ok, "Time to reach the goal: " + "; ".join(parts) + ".")


def _claim_c(idx: dict) -> Claim:
    title = "The potential method has a lower energy index in both 3D scenarios"
    ok, parts = _compare(idx, "energy_index", "energy index", "", ".2f")
    return Claim("c", title, ok,
                 "Energy index (weighted actuator travel up to arrival): "
                 + "; ".join(parts) + ".")


def verdicts(rows: Sequence[Mapping[str, Any]]) -> tuple[Claim, Claim, Claim]:
    """The three claims judged from ``rows`` (:func:`result_row` dicts or CSV rows)."""
    idx = _index(rows)
    return _claim_a(idx), _claim_b(idx), _claim_c(idx)


# --------------------------------------------------------------------------- markdown


def _cell(v: Any, fmt: str) -> str:
    x = _num(v)
    return "n/a" if x is None else format(x, fmt)


def results_table_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """The results as a Markdown table (one row per run)."""
    lines = [
        "| scenario | controller | outcome | time [s] | energy index | path length [m] "
        "| min clearance [m] | escapes |",
        "|---|---|---|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        esc = r.get("escapes")
        lines.append(
            f"| {r['scenario']} | {r['controller']} | {r['outcome']} "
            f"| {_cell(r.get('time_s'), '.1f')} | {_cell(r.get('energy_index'), '.2f')} "
            f"| {_cell(r.get('path_length_m'), '.1f')} "
            f"| {_cell(r.get('min_clearance_m'), '.2f')} "
            f"| {'n/a' if esc in (None, '') else int(float(esc))} |"
        )
    return "\n".join(lines) + "\n"


def results_markdown(rows: Sequence[Mapping[str, Any]], claims: Sequence[Claim]) -> str:
    """The whole ``results.md``: table, verdicts and figures."""
    n_ok = sum(c.reproduced for c in claims)
    out = [
        "# apfnav: the paper's simulations, reproduced",
        "",
        f"Written by `apfnav reproduce` (apfnav {__version__}, seed "
        f"{rows[0]['seed'] if rows else 0}). {n_ok} of {len(claims)} claims reproduced.",
        "",
        "Time is until the vehicle is within the goal radius; the energy index is the",
        "weighted actuator travel up to then (the paper's \"energy consumption index",
        "determined from the actuator travel\"); n/a where the run did not arrive.",
        "",
        results_table_markdown(rows),
        "## Verdicts",
        "",
    ]
    for c in claims:
        out += [f"**({c.key}) {c.title}: {c.verdict}.** {c.text}", ""]
    out += ["## Figures", ""]
    captions = {
        "fig1": "Figure 1: potential field and moving direction (deadlock-2d)",
        "fig4": "Figure 4: deadlock-2d, plain potential vs potential method",
        "fig5": "Figure 5: vertical-3d (red: sequential operation, blue: potential method)",
        "fig6": "Figure 6: horizontal-3d (red: sequential operation, blue: potential method)",
        "fig7": "Figure 7: time to reach the goal",
        "fig8": "Figure 8: energy index",
    }
    for key, name in FIGURES.items():
        out += [f"![{captions[key]}]({name})", "", f"*{captions[key]}*", ""]
    return "\n".join(out)
