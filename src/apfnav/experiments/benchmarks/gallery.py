"""Failure gallery: for each failed BARN run of a results store, a PNG of the path over
the obstacles, and what kind of failure it was.

A run is a pure function of (scenario, controller, overrides, seed), so the gallery
re-simulates each failed run (the store keeps metrics, not trajectories), checks that it
ends the same way, and draws it with :func:`apfnav.plots.paths.plot_result`. The failure
mode (:func:`classify`) is read from the recorded trajectory:

- ``collision``: the run ended touching a cylinder (the red X marks where);
- ``stall``: a timeout in which the robot moved less than 0.5 m over the second half of
  the run (e.g. turning in place);
- ``trap``: a timeout in which the robot stayed within 2 m of one spot over the second
  half and started at least 2 deadlock escapes there (a pocket the escapes do not leave);
- ``oscillation``: a timeout within 2 m of one spot without repeated escapes (back and
  forth at a local minimum the deadlock detector does not catch);
- ``wandering``: any other timeout (it kept moving over a wider area).
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from apfnav.experiments.batch.runner import make_executor
from apfnav.experiments.benchmarks.barn import barn_rows, barn_scenario, scenario_name
from apfnav.experiments.suites.schema import override_kwargs
from apfnav.io import save_figure
from apfnav.sim.simulate import simulate

__all__ = ["FAILURE_MODES", "GalleryItem", "classify", "gallery_markdown", "write_gallery"]

FAILURE_MODES = ("collision", "stall", "trap", "oscillation", "wandering")
"""The failure modes :func:`classify` reports."""

STALL_PATH = 0.5
"""m: less travel than this over the second half of a timeout is a stall."""
TRAP_SPREAD = 2.0
"""m: a timeout whose second half stays within this of its centroid is a trap or an
oscillation."""


@dataclass(frozen=True)
class GalleryItem:
    """One failed run in the gallery.

    Attributes:
        world, label, controller, seed: which run.
        outcome: ``"collided"`` or ``"timeout"`` (as stored).
        mode: failure mode (:data:`FAILURE_MODES`).
        detail: one line on what happened.
        png: the figure.
        reproduced: the re-simulation ended as the stored run did.
    """

    world: int
    label: str
    controller: str
    seed: int
    outcome: str
    mode: str
    detail: str
    png: Path
    reproduced: bool


def classify(result: Any) -> tuple[str, str]:
    """(failure mode, one-line detail) of a failed :class:`~apfnav.sim.simulate.SimResult`
    (see the module docstring)."""
    traj = result.trajectory
    P = traj.position
    t = traj.t
    end = P[-1]
    goal = result.scenario.goal_position
    gap = float(np.linalg.norm(end - goal))
    if result.outcome == "collided":
        return "collision", (f"touched a cylinder at ({end[0]:.2f}, {end[1]:.2f}) m, "
                             f"t = {t[-1]:.1f} s, {gap:.1f} m from the goal")
    if result.outcome == "arrived":  # pragma: no cover - not a failure
        return "arrived", "reached the goal"
    half = t >= 0.5 * t[-1]
    Q = P[half]
    travel = float(np.linalg.norm(np.diff(Q, axis=0), axis=1).sum()) if Q.shape[0] > 1 else 0.0
    spread = float(np.linalg.norm(Q - Q.mean(axis=0), axis=1).max()) if Q.shape[0] else 0.0
    esc = traj.escapes
    late_escapes = int(esc[-1] - esc[half][0]) if esc.shape[0] else 0
    where = f"around ({Q.mean(axis=0)[0]:.2f}, {Q.mean(axis=0)[1]:.2f}) m"
    if travel < STALL_PATH:
        last = float(t[-1] - t[half][0]) if half.any() else 0.0
        return "stall", (f"moved {travel:.2f} m in the last {last:.0f} s, "
                         f"{where}, {gap:.1f} m from the goal")
    if spread < TRAP_SPREAD:
        if late_escapes >= 2:
            return "trap", (f"{late_escapes} escapes in the last half, all {where} "
                            f"(within {spread:.1f} m), {gap:.1f} m from the goal")
        return "oscillation", (f"{travel:.1f} m of back and forth within {spread:.1f} m "
                               f"{where}, {late_escapes} escape(s), {gap:.1f} m from the goal")
    return "wandering", (f"{travel:.1f} m travelled over {spread:.1f} m in the last half, "
                         f"{int(esc[-1]) if esc.shape[0] else 0} escapes, ended {gap:.1f} m "
                         f"from the goal")


def _failed_runs(rows: Sequence[dict[str, Any]], labels: Sequence[str] | None,
                 limit: int | None) -> list[dict[str, Any]]:
    out = []
    per_label: dict[str, int] = {}
    for r in sorted(barn_rows(rows), key=lambda r: (r["label"], r["world"], r["seed"])):
        if r["success"] or (labels is not None and r["label"] not in labels):
            continue
        k = per_label.get(r["label"], 0)
        if limit is not None and k >= limit:
            continue
        per_label[r["label"]] = k + 1
        out.append(r)
    return out


def _safe(text: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in text)


def _render(task: tuple[dict[str, Any], str]) -> dict[str, Any]:
    """Re-simulate one failed run and draw it (runs in a worker process)."""
    row, out_dir = task
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib import patches

    world = int(row["world"])
    scenario = barn_scenario(world)
    overrides = override_kwargs(row["controller"], json.loads(row["overrides"] or "{}"))
    res = simulate(scenario, row["controller"], seed=int(row["seed"]),
                   overrides=overrides or None, record_hits=False)
    mode, detail = classify(res) if res.outcome != "arrived" else ("arrived", "reached the goal")
    same = res.outcome == row["outcome"] and scenario.scenario_hash() == row["scenario_hash"]
    png = Path(out_dir) / f"{scenario_name(world)}-{_safe(row['label'])}-seed{row['seed']}.png"
    title = (f"{scenario_name(world)} · {row['label']} · seed {row['seed']}\n"
             f"{row['outcome']}: {mode}")
    fig = res.plot(None, title=title, show_hits=False, width=5.0)
    ax = fig.axes[0]
    end = res.trajectory.position[-1]
    ax.add_patch(patches.Circle((end[0], end[1]), scenario.vehicle.radius,
                                fill=False, edgecolor="red", linewidth=1.2, zorder=8))
    ax.text(0.02, 0.01, detail, transform=ax.transAxes, fontsize=6, va="bottom",
            wrap=True, zorder=9)
    save_figure(fig, png, dpi=110)
    plt.close(fig)
    return {"mode": mode, "detail": detail, "png": str(png), "reproduced": bool(same)}


def write_gallery(
    rows: Sequence[dict[str, Any]],
    out: str | os.PathLike[str],
    *,
    labels: Sequence[str] | None = None,
    limit: int | None = None,
    workers: int | None = 0,
) -> list[GalleryItem]:
    """Draw every failed BARN run of ``rows`` (store rows) into ``out`` (created).

    Args:
        rows: runs as :meth:`apfnav.experiments.batch.ResultStore.rows` gives them.
        out: directory of the PNGs.
        labels: only these controller labels (default all).
        limit: at most this many failures per label (default all).
        workers: process pool size (0: in this process).

    Runs of a scenario that is not the default BARN protocol (another hash) are drawn
    from the default protocol and flagged ``reproduced = False``.
    """
    todo = _failed_runs(rows, labels, limit)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if not todo:
        return []
    items: list[GalleryItem | None] = [None] * len(todo)
    with make_executor(workers) as ex:
        for i, res in ex.imap_unordered(_render, [(r, str(out)) for r in todo]):
            r = todo[i]
            items[i] = GalleryItem(int(r["world"]), str(r["label"]), str(r["controller"]),
                                   int(r["seed"]), str(r["outcome"]), res["mode"],
                                   res["detail"], Path(res["png"]), res["reproduced"])
    return [it for it in items if it is not None]


def gallery_markdown(items: Sequence[GalleryItem], rel_dir: str = "gallery") -> str:
    """A markdown section: failure modes counted per label, then one line per figure."""
    if not items:
        return "## Failure gallery\n\nNo failed run.\n"
    lines = ["## Failure gallery\n", "| Controller | " + " | ".join(FAILURE_MODES) + " |",
             "|---|" + "---|" * len(FAILURE_MODES)]
    for label in dict.fromkeys(it.label for it in items):
        counts = [sum(1 for it in items if it.label == label and it.mode == m)
                  for m in FAILURE_MODES]
        lines.append(f"| {label} | " + " | ".join(str(c) for c in counts) + " |")
    lines.append("")
    for it in items:
        flag = "" if it.reproduced else " (re-run differs from the stored run)"
        lines.append(f"- [{scenario_name(it.world)} {it.label} seed {it.seed}]"
                     f"({rel_dir}/{it.png.name}): {it.outcome}, **{it.mode}**: "
                     f"{it.detail}{flag}")
    return "\n".join(lines) + "\n"
