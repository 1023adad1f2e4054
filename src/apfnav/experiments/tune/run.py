""":func:`tune`: the whole of ``apfnav tune`` as one call (the command is a thin layer on
it)."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from apfnav.errors import ConfigError
from apfnav.experiments.tune import study as st
from apfnav.experiments.tune.mapping import base_overrides, relevant_constants
from apfnav.experiments.tune.report import (
    HoldoutRow,
    evaluate_holdout,
    holdout_configs,
    write_outputs,
)
from apfnav.experiments.tune.space import Space, default_space, load_space
from apfnav.experiments.tune.worlds import (
    load_tune_suite,
    resolve_split,
    split_worlds,
    suite_worlds,
)

__all__ = ["MAX_FRONT", "TuneResult", "tune"]

MAX_FRONT = 5
"""Most Pareto-front sets evaluated on the held-out worlds (``--multi``): the ones of
highest training success, then shortest time."""


@dataclass
class TuneResult:
    """What :func:`tune` did.

    Attributes:
        summary: the :class:`~apfnav.experiments.tune.study.TuneSummary` of the trials.
        space: the searched :class:`~apfnav.experiments.tune.space.Space`.
        best: ``(label, parameter values)`` of the best trial, or of the Pareto front's
            sets (``--multi``); empty if no trial completed.
        holdout: the held-out table's rows (tuned sets, ``default``, ``paper``), or None.
        files: the files written into ``out``.
        train_worlds: number of training worlds.
        holdout_worlds: number of held-out worlds.
        study: the Optuna study.
    """

    summary: st.TuneSummary
    space: Space
    best: list[tuple[str, dict[str, float]]] = field(default_factory=list)
    holdout: list[HoldoutRow] | None = None
    files: list[Path] = field(default_factory=list)
    train_worlds: int = 0
    holdout_worlds: int = 0
    study: Any = None


def _best(study: Any, multi: bool) -> list[tuple[str, dict[str, float]]]:
    done = [t for t in study.get_trials(deepcopy=False) if t.state.name == "COMPLETE"]
    if not done:
        return []
    if not multi:
        t = study.best_trial
        return [(f"tuned-{t.number}", dict(t.params))]
    front = sorted(study.best_trials, key=lambda t: (-t.values[0], t.values[1], t.number))
    return [(f"tuned-{t.number}", dict(t.params)) for t in front[:MAX_FRONT]]


def tune(suite: Any, *, trials: int, study: str | os.PathLike[str],
         out: str | os.PathLike[str] | None = None,
         space: Space | str | os.PathLike[str] | None = None, multi: bool = False,
         workers: int | None = None, dask: str | None = None, executor: Any = None,
         train: str | None = None, holdout: str | None = None, seed: int = 0,
         chunks: int = 4, evaluate_held_out: bool = True,
         on_trial: Callable[[Any], None] | None = None,
         after_trial: Callable[[int], None] | None = None,
         meta: Mapping[str, Any] | None = None,
         before_work: Callable[[dict[str, Any]], None] | None = None) -> TuneResult:
    """Tune the ``potential`` controller on a suite's training worlds, then evaluate the
    best set on its held-out worlds and write the outputs.

    Args:
        suite: a shipped suite name or a suite file (its optional ``[tune]`` table states
            the split).
        trials: the number of COMPLETE + PRUNED trials the study should hold (>= 1).
        study: the study file (SQLite; created if missing, continued if not).
        out: output directory (None: write nothing).
        space: a :class:`Space`, a space file, or None for the default space.
        multi: NSGA-II over success, time and energy instead of TPE on the scalar J.
        workers: process-pool size for the runs (0: in this process; default: CPUs).
        dask: ``"local"`` or a Dask scheduler address: the cluster runs the worlds.
        executor: an executor object instead of ``workers`` / ``dask`` (not closed).
        train: ``"A:B"``, the training world indices (default: the suite's ``[tune]``).
        holdout: ``"C:D"``, the held-out indices (default: the suite's, else the rest).
        seed: the study's seed.
        chunks: chunks of training worlds per trial (pruning steps).
        evaluate_held_out: run the held-out table.
        on_trial: called with each finished trial (a FrozenTrial).
        after_trial: called with the count of trials this call finished.
        meta: extra fields for the report (``study`` name shown, say).
        before_work: called once everything is checked, before any run, with
            ``{"space", "train", "holdout", "split"}`` (the space, the world counts, the
            split's text); the command checks its ``--out`` there, so a mistyped option
            leaves nothing behind.

    Raises:
        ConfigError, SuiteError, BatchError: naming the option or file.
        KeyboardInterrupt: Ctrl-C / SIGTERM, after failing and re-enqueueing the trial in
        flight (the study resumes with the same command).
    """
    from apfnav.experiments.batch.runner import make_executor, sigterm_interrupts

    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise ConfigError(f"--trials: expected an integer >= 1, got {trials!r}")
    if isinstance(chunks, bool) or not isinstance(chunks, int) or chunks < 1:
        raise ConfigError(f"--chunks: expected an integer >= 1, got {chunks!r}")
    if workers is not None and dask is not None:
        raise ConfigError("--dask: give either --workers (a local process pool) or --dask "
                          "(a cluster), not both")
    if hasattr(suite, "scenarios") and hasattr(suite, "spec"):
        suite_obj, table = suite, {}
    else:
        suite_obj, table = load_tune_suite(suite)
    split = resolve_split(table, train, holdout)
    train_w, hold_w = split_worlds(suite_worlds(suite_obj), split)
    if isinstance(space, Space):
        sp = space
    else:
        default = None
        if space is None or _mentions_defaults(space):
            default = default_space(relevant_constants([w.scenario for w in train_w]))
        sp = default if space is None else load_space(space, default)
    settings = st.TuneSettings(suite_obj.name, st.worlds_fingerprint(train_w),
                               sp.fingerprint(), int(seed), bool(multi), int(chunks))
    st.check_study_file(study)
    if before_work is not None:
        before_work({"space": sp, "train": len(train_w), "holdout": len(hold_w),
                     "split": split.describe()})
    the_study = st.open_study(study, settings, st.seeded_values(sp))
    base = base_overrides(suite_obj)
    own = executor is None
    with sigterm_interrupts():
        ex = make_executor(workers, dask) if own else executor
        try:
            evaluator = st.Evaluator(ex)
            summary = st.run_trials(the_study, sp, train_w, trials, evaluator, multi=multi,
                                    chunks=chunks, base=base, on_trial=on_trial,
                                    after_trial=after_trial)
            best = _best(the_study, multi)
            rows = None
            if evaluate_held_out and hold_w and best:
                rows = evaluate_holdout(evaluator, hold_w, holdout_configs(sp, best, base))
        except BaseException:
            if own:
                with contextlib.suppress(Exception):
                    ex.terminate()
            raise
        else:
            if own:
                ex.close()
    result = TuneResult(summary, sp, best, rows, [], len(train_w), len(hold_w), the_study)
    if out is not None:
        info = {"suite": suite_obj.name, "study": str(study), "seed": seed,
                "split": split.describe(), "holdout_worlds": len(hold_w),
                "seeds": sorted({s for w in train_w for s in w.seeds}), **(meta or {})}
        written = write_outputs(Path(out), the_study, sp, train_w, rows, best, base,
                                multi=multi, meta=info)
        result.files = written.files
        result.notes = written.notes  # type: ignore[attr-defined]
    return result




def _mentions_defaults(path: str | os.PathLike[str]) -> bool:
    """Whether a space file asks for the default space (read again by load_space, which
    reports its errors)."""
    import tomllib

    try:
        return bool(tomllib.loads(Path(path).read_text(encoding="utf-8")).get("defaults"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False


def front_labels(result: TuneResult) -> Sequence[str]:
    """Labels of the tuned sets in ``result``."""
    return [label for label, _ in result.best]
