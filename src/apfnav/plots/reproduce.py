"""The ``apfnav reproduce`` job: the paper's three simulations, their figures and results.

:func:`reproduce` runs every (scenario, controller) of
:data:`~apfnav.experiments.reproduce.RUNS` and writes into ``out_dir`` the figures of
:data:`~apfnav.experiments.reproduce.FIGURES` (Figure 1, the potential field; Figures 4
to 6, the paths, sequential red, potential blue; Figures 7 and 8, bar charts),
``results.csv`` (one row per run) and ``results.md`` (the table and a verdict per claim,
see :mod:`apfnav.experiments.reproduce`). It lives in the figures layer because it draws;
the numbers and the verdicts are the experiments layer's. Every file is written
atomically, so an interrupted run leaves complete files only (the new ones it got to, the
old ones otherwise).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from apfnav.experiments.reproduce import (
    FIGURES,
    ROW_KEYS,
    RUNS,
    SCENARIOS_3D,
    ReproduceReport,
    result_row,
    results_markdown,
    verdicts,
)
from apfnav.io import write_rows_csv, write_text
from apfnav.plots.bars import plot_bars
from apfnav.plots.field import plot_field
from apfnav.plots.paths import plot_paths
from apfnav.scenarios import load_scenario
from apfnav.sim.simulate import simulate

__all__ = ["ProgressFn", "reproduce"]

ProgressFn = Callable[[int, int, str], None]
"""``progress(done, total, label)``."""


def reproduce(out_dir: str | Path = "apfnav-results", progress: ProgressFn | None = None,
              *, seed: int = 0, dpi: float = 150) -> ReproduceReport:
    """Run the paper's three simulations and write figures and results to ``out_dir``.

    Args:
        out_dir: output directory (created if needed); existing files of the same names
            are replaced atomically, others are left alone.
        progress: called as ``progress(done, total, label)`` before each step and once
            at the end (``done == total``).
        seed: the simulations' seed.
        dpi: resolution of the figures.

    Returns:
        a :class:`ReproduceReport`.
    """
    t0 = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    steps = len(RUNS) + len(FIGURES) + 1
    done = 0

    def tick(label: str) -> None:
        if progress is not None:
            progress(done, steps, label)

    results: dict[tuple[str, str], Any] = {}
    scenarios = {}
    for sc, ctrl in RUNS:
        tick(f"simulating {sc} with {ctrl}")
        if sc not in scenarios:
            scenarios[sc] = load_scenario(sc)
        results[(sc, ctrl)] = simulate(scenarios[sc], ctrl, seed)
        done += 1
    rows = [result_row(results[k]) for k in RUNS]
    files: list[Path] = []

    def fig(key: str, label: str, make: Callable[[Path], Any]) -> None:
        nonlocal done
        tick(label)
        path = out / FIGURES[key]
        make(path)
        files.append(path)
        done += 1

    fig("fig1", "Figure 1: potential field",
        lambda p: plot_field(scenarios["deadlock-2d"], p,
                             result=results[("deadlock-2d", "potential")], dpi=dpi,
                             title="Figure 1 (deadlock-2d): potential field and moving "
                                   "direction"))
    fig("fig4", "Figure 4: deadlock-2d paths",
        lambda p: plot_paths([results[("deadlock-2d", "plain")],
                              results[("deadlock-2d", "potential")]], p, dpi=dpi,
                             title="Figure 4 (deadlock-2d): plain potential vs potential "
                                   "method"))
    fig("fig5", "Figure 5: vertical-3d paths",
        lambda p: plot_paths([results[("vertical-3d", "sequential")],
                              results[("vertical-3d", "potential")]], p, dpi=dpi,
                             title="Figure 5 (vertical-3d): sequential operation (red) vs "
                                   "potential method (blue)"))
    fig("fig6", "Figure 6: horizontal-3d paths",
        lambda p: plot_paths([results[("horizontal-3d", "sequential")],
                              results[("horizontal-3d", "potential")]], p, dpi=dpi,
                             title="Figure 6 (horizontal-3d): sequential operation (red) vs "
                                   "potential method (blue)"))
    rows3d = [r for r in rows if r["scenario"] in SCENARIOS_3D]
    fig("fig7", "Figure 7: time bars",
        lambda p: plot_bars(rows3d, "time_s", p, scenarios=list(SCENARIOS_3D),
                            controllers=["sequential", "potential"], dpi=dpi,
                            title="Figure 7: time required to reach the goal"))
    fig("fig8", "Figure 8: energy bars",
        lambda p: plot_bars(rows3d, "energy_index", p, scenarios=list(SCENARIOS_3D),
                            controllers=["sequential", "potential"], dpi=dpi,
                            title="Figure 8: energy consumption index (actuator travel)"))

    tick("writing results.csv and results.md")
    claims = verdicts(rows)
    files.append(write_rows_csv(out / "results.csv", rows, ROW_KEYS))
    files.append(write_text(out / "results.md", results_markdown(rows, claims)))
    done += 1
    tick("done")
    return ReproduceReport(out, tuple(files), tuple(rows), claims,
                           time.perf_counter() - t0, results)
