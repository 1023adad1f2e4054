"""The outputs of ``apfnav tune``: the tuned ``[controller]`` table(s), the held-out
table, the trials, and the figures.

Files written into ``--out`` (atomically, :mod:`apfnav.io`):

- ``best.toml``: the best set as a scenario's ``[controller]`` table (metres, seconds),
  for the vehicle and sensor of the training worlds (one ``best-<k>.toml`` per setup
  when the training worlds have several); with ``--multi``, ``pareto/trial-<n>.toml``
  for each set on the Pareto front;
- ``report.md``: the study, the best parameters, the held-out table (the tuned set next
  to the suite's default configuration and the paper's literal logic: runs, success with
  its Wilson 95 % interval, collisions, mean time and energy index of the successes) and
  a verdict in plain words;
- ``holdout.csv`` (the table), ``trials.csv`` (every trial: state, value(s), parameters);
- ``history.png`` (objective per trial and best so far; success against time on the
  front with ``--multi``) and ``importance.png`` (parameter importance, when the study
  has at least two finished trials with different values; else the report says why).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from apfnav.control.config import nested_table
from apfnav.experiments.tune import objective as obj
from apfnav.experiments.tune.mapping import paper_overrides, setup_key, trial_overrides
from apfnav.experiments.tune.space import Space
from apfnav.experiments.tune.worlds import World
from apfnav.io import save_figure, write_rows_csv, write_text

__all__ = ["HoldoutRow", "controller_toml", "evaluate_holdout", "write_outputs"]


@dataclass
class HoldoutRow:
    """One configuration on the held-out worlds."""

    label: str
    tally: obj.Tally

    def cells(self) -> list[str]:
        t = self.tally
        lo, hi = t.interval

        def f(x: float, d: int = 1) -> str:
            return "-" if x is None or not math.isfinite(x) else f"{x:.{d}f}"

        return [self.label, str(t.runs), f"{t.successes} ({f(100 * t.success_rate)} %)",
                f"{f(100 * lo)} - {f(100 * hi)} %", str(t.collisions), f(t.mean_time_s),
                f(t.mean_energy, 2)]

    def record(self) -> dict[str, Any]:
        """The row for ``holdout.csv`` (numbers; NaN as an empty cell)."""
        t = self.tally
        lo, hi = t.interval
        return dict(zip(RECORD, [self.label, t.runs, t.successes, t.success_rate, lo, hi,
                                 t.collisions, t.mean_time_s, t.mean_energy], strict=True))


RECORD = ["configuration", "runs", "arrived", "success_rate", "ci_low", "ci_high",
          "collisions", "mean_time_s", "mean_energy"]

HEADS = ["configuration", "runs", "arrived", "95 % interval", "collisions",
         "mean time s", "mean energy"]


def evaluate_holdout(evaluator: Any, worlds: Sequence[World],
                     configs: Sequence[tuple[str, Callable[[Any], Mapping[str, Any]]]]
                     ) -> list[HoldoutRow]:
    """Each ``(label, overrides(scenario))`` of ``configs`` run on ``worlds``."""
    return [HoldoutRow(label, obj.Tally.of(evaluator.scores(worlds, fn)))
            for label, fn in configs]


def holdout_configs(space: Space, best: Sequence[tuple[str, Mapping[str, float]]],
                    base: Mapping[str, Any]) -> list[tuple[str, Callable[[Any], Any]]]:
    """The configurations of the held-out table: each tuned set, the suite's default
    (its ``potential`` overrides, usually none) and the paper's literal logic."""
    out: list[tuple[str, Callable[[Any], Any]]] = []
    for label, values in best:
        out.append((label, lambda sc, v=dict(values): trial_overrides(sc, v, space, base)))
    out.append(("default", lambda sc: dict(base)))
    out.append(("paper", paper_overrides))
    return out


def _round(value: Any) -> Any:
    if isinstance(value, float) and not isinstance(value, bool) and value != 0.0:
        return float(f"{value:.4g}")
    return value


def controller_toml(overrides: Mapping[str, Any], comments: Sequence[str] = ()) -> str:
    """A ``[controller]`` table (the file form, :func:`~apfnav.control.config.nested_table`)
    of flat overrides, numbers to 4 significant digits, ``None`` values left out."""
    from apfnav.scenarios.toml_writer import dump_toml

    flat = {k: _round(v) for k, v in overrides.items() if v is not None}
    head = "".join(f"# {c}\n" for c in comments)
    return head + dump_toml({"controller": nested_table(flat)})


def _setups(worlds: Sequence[World]) -> list[World]:
    seen: dict[str, World] = {}
    for w in worlds:
        seen.setdefault(setup_key(w.scenario), w)
    return list(seen.values())


def _fmt_params(values: Mapping[str, float], space: Space) -> list[str]:
    out = []
    for p in space:
        if p.name in values:
            unit = " x S" if p.unit == "S" else ""
            out.append(f"{p.name} = {values[p.name]:.4g}{unit}")
    return out


@dataclass
class Outputs:
    files: list[Path] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def write_outputs(out: Path, study: Any, space: Space, train: Sequence[World],
                  holdout_rows: list[HoldoutRow] | None, best: Sequence[tuple[str, Any]],
                  base: Mapping[str, Any], *, multi: bool, meta: Mapping[str, Any]) -> Outputs:
    """Write every output file (module docstring) into ``out``; the files and notes."""
    res = Outputs()
    setups = _setups(train)
    # the tuned tables
    for label, values in best:
        number = label.split("-")[-1]
        comments = [f"apfnav tune: {meta.get('suite')}, study {meta.get('study')}, "
                    f"trial {number}", *(f"  {x}" for x in _fmt_params(values, space))]
        for k, w in enumerate(setups):
            table = trial_overrides(w.scenario, values, space, base)
            extra = [f"for the vehicle and sensor of {w.name}"]
            name = ("best.toml" if len(setups) == 1 else f"best-{k + 1}.toml") if not multi \
                else (f"pareto/trial-{number}.toml" if len(setups) == 1
                      else f"pareto/trial-{number}-{k + 1}.toml")
            res.files.append(write_text(out / name, controller_toml(table, comments + extra)))
    # trials
    trials = study.get_trials(deepcopy=False)
    names = space.names
    rows = []
    for t in trials:
        vals = list(t.values) if t.values is not None else []
        if multi:
            vcols = (vals + [None] * 3)[:3]
        else:
            last = (t.intermediate_values[max(t.intermediate_values)]
                    if t.intermediate_values else None)
            vcols = [vals[0] if vals else last]
        rows.append([t.number, t.state.name, *vcols, t.user_attrs.get("runs"),
                     t.user_attrs.get("successes"), t.user_attrs.get("collisions"),
                     *(t.params.get(n) for n in names)])
    vheads = ["success", "time_ratio", "energy"] if multi else ["value"]
    theads = ["number", "state", *vheads, "runs", "arrived", "collisions", *names]
    res.files.append(write_rows_csv(out / "trials.csv",
                                    [dict(zip(theads, r, strict=True)) for r in rows],
                                    theads))
    # held-out table
    table_md = ""
    verdict = ""
    if holdout_rows:
        res.files.append(write_rows_csv(
            out / "holdout.csv", [r.record() for r in holdout_rows], RECORD))
        table_md = _md_table(HEADS, [r.cells() for r in holdout_rows])
        verdict = _verdict(holdout_rows)
    # a best set that is the design's own constants: say so
    from apfnav.control.design import FREE_CONSTANTS

    for label, values in best:
        consts = space.constants(values)
        if consts and len(consts) == len(values) and all(
                v == FREE_CONSTANTS[k] for k, v in consts.items()):
            res.notes.append(f"{label} is the design method's own constants (the study's "
                             "first trial): no trial did better on the training worlds")
    # figures
    res.files += _figures(out, study, multi, res.notes)
    # report
    done = [t for t in trials if t.state.name == "COMPLETE"]
    pruned = [t for t in trials if t.state.name == "PRUNED"]
    failed = [t for t in trials if t.state.name == "FAIL"]
    lines = [f"# apfnav tune: {meta.get('suite')}", "",
             f"- study: `{meta.get('study')}` (seed {meta.get('seed')}); "
             f"{len(done)} complete, {len(pruned)} pruned, {len(failed)} failed "
             "(interrupted, re-run) trials",
             f"- objective: {_MULTI if multi else _SCALAR}",
             f"- worlds: {meta.get('split')}: {len(train)} training worlds, "
             f"{meta.get('holdout_worlds', 0)} held-out worlds, seeds "
             f"{meta.get('seeds')}",
             f"- search space: {', '.join(names)}", ""]
    for label, values in best:
        lines.append(f"## {label}")
        lines.append("")
        lines += [f"- {x}" for x in _fmt_params(values, space)]
        lines.append("")
    if table_md:
        lines += ["## Held-out worlds", "",
                  "No trial saw these worlds; the table is the evidence that the tuned set is "
                  "not fitted to its own test.", "", table_md, "", _ROWS, "", verdict, ""]
    else:
        lines += ["## Held-out worlds", "", "Not evaluated (no held-out world, or "
                  "--no-holdout).", ""]
    if res.notes:
        lines += ["## Notes", "", *(f"- {n}" for n in res.notes), ""]
    res.files.append(write_text(out / "report.md", "\n".join(lines)))
    return res


_ROWS = ("`tuned-N`: the set of trial N; `default`: each world's own configuration "
         "(the scenario's designed parameter set and its `[controller]` table, with the "
         "suite's overrides of `potential`); `paper`: the paper's literal logic (preset "
         "`paper`: the ControllerConfig defaults with the vehicle's and sensor's facts). "
         "Success: arrivals over runs, with the Wilson 95 % interval; time and energy: "
         "means over the arrivals.")

_MULTI = ("NSGA-II over success, time ratio and energy, collisions as a constraint "
          "(Optuna does not prune multi-objective studies)")
_SCALAR = "the scalar J (TPE, median pruning across chunks of training worlds)"


def _md_table(heads: list[str], rows: list[list[str]]) -> str:
    out = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(out)


def _verdict(rows: list[HoldoutRow]) -> str:
    by = {r.label: r.tally for r in rows}
    default = by.get("default")
    tuned = [r for r in rows if r.label not in ("default", "paper")]
    if default is None or not tuned:
        return ""
    parts = []
    for r in tuned:
        t = r.tally
        ok_s = t.successes >= default.successes
        ok_c = t.collisions <= default.collisions
        if ok_s and ok_c:
            parts.append(f"**{r.label} meets the target**: {t.successes}/{t.runs} arrived "
                         f"against the default's {default.successes}/{default.runs}, "
                         f"{t.collisions} collisions against {default.collisions}.")
        else:
            why = []
            if not ok_s:
                why.append(f"fewer arrivals ({t.successes} against {default.successes})")
            if not ok_c:
                why.append(f"more collisions ({t.collisions} against "
                           f"{default.collisions})")
            parts.append(f"**{r.label} does NOT meet the target** on the held-out worlds: "
                         + " and ".join(why) + "; it is not better than the default "
                         "configuration there.")
    return "\n\n".join(parts)


# --------------------------------------------------------------------------------------
# figures (matplotlib, Agg, no pyplot)
# --------------------------------------------------------------------------------------


def _figure(size: tuple[float, float]) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _figures(out: Path, study: Any, multi: bool, notes: list[str]) -> list[Path]:
    try:
        import matplotlib  # noqa: F401
    except ImportError:  # pragma: no cover - the cli extra installs it
        notes.append("no figures: matplotlib is not installed")
        return []
    files = [_history(out / "history.png", study, multi)]
    imp = _importance(study, multi, notes)
    if imp:
        fig = _figure((6.0, 0.4 * len(imp) + 1.2))
        ax = fig.add_subplot()
        names = list(imp)[::-1]
        ax.barh(names, [imp[n] for n in names], color="#1f4fbf")
        ax.set_xlabel("importance (fraction)")
        ax.set_title("parameter importance" + (" (success rate)" if multi else " (J)"))
        files.append(save_figure(fig, out / "importance.png", dpi=120))
    return files


def _history(path: Path, study: Any, multi: bool) -> Path:
    trials = study.get_trials(deepcopy=False)
    fig = _figure((7.0, 4.0))
    ax = fig.add_subplot()
    if multi:
        done = [t for t in trials if t.state.name == "COMPLETE"]
        front = {t.number for t in study.best_trials} if done else set()
        for t in done:
            on = t.number in front
            ax.scatter(t.values[1], t.values[0], color="#1f4fbf" if on else "#bbbbbb",
                       zorder=3 if on else 2)
        ax.set_xlabel("mean time / straight-run time (successes)")
        ax.set_ylabel("success rate (training)")
        ax.set_title("trials (blue: Pareto front)")
    else:
        best = math.inf
        xs, ys = [], []
        for t in trials:
            if t.state.name == "COMPLETE":
                ax.scatter(t.number, t.value, color="#1f4fbf", s=14, zorder=3)
                best = min(best, t.value)
            elif t.state.name == "PRUNED" and t.intermediate_values:
                v = t.intermediate_values[max(t.intermediate_values)]
                ax.scatter(t.number, v, color="#bbbbbb", s=14, marker="x", zorder=2)
            if math.isfinite(best):
                xs.append(t.number)
                ys.append(best)
        if xs:
            ax.step(xs, ys, where="post", color="#d62728", label="best so far")
            ax.legend()
        ax.set_xlabel("trial")
        ax.set_ylabel("J (lower is better; x: pruned, value so far)")
        ax.set_title("optimisation history")
    return save_figure(fig, path, dpi=120)


def _importance(study: Any, multi: bool, notes: list[str]) -> dict[str, float]:
    done = [t for t in study.get_trials(deepcopy=False) if t.state.name == "COMPLETE"]
    values = {t.values[0] for t in done}
    if len(done) < 2 or len(values) < 2:
        notes.append(f"no importance figure: it needs at least 2 complete trials with "
                     f"different values; the study has {len(done)} with {len(values)} "
                     "distinct value(s)")
        return {}
    import optuna

    evaluators: list[Any] = [None]  # Optuna's default (fANOVA)
    with contextlib.suppress(ImportError):  # Optuna >= 3.6
        from optuna.importance import PedAnovaImportanceEvaluator

        evaluators.append(PedAnovaImportanceEvaluator())
    target = (lambda t: t.values[0]) if multi else None
    last: Exception | None = None
    for evaluator in evaluators:
        try:
            return dict(optuna.importance.get_param_importances(
                study, evaluator=evaluator, target=target))
        except Exception as exc:  # noqa: BLE001 - an evaluator that cannot: try the next
            last = exc
    notes.append(f"no importance figure: {type(last).__name__}: {last}")
    return {}
