"""The study: Optuna on SQLite, seeded per trial, resumable, shared by processes.

- **Storage**: Optuna's RDB storage on one SQLite file (``--study``); every trial, its
  parameters, intermediate values and result are committed as they happen.
- **Seeding**: the sampler is made afresh for each trial, seeded from the study's seed
  and the trial's *ordinal* (its number among the study's trials that did not fail), so
  the parameters a trial gets depend only on the seed and the finished trials before it.
  A study resumed after Ctrl-C or SIGKILL therefore goes on exactly as the uninterrupted
  one would (with one process; several processes sharing a study interleave their trials).
- **Recovery**: each trial records its owner (host, pid, process start time). A trial left
  RUNNING by a process that is gone (Ctrl-C handles its own trial the same way) is marked
  FAIL and its parameters are enqueued, so the next trial re-runs it with the same
  parameters; failed trials do not count towards ``--trials`` nor towards the ordinal. A
  trial RUNNING in a live process, or on another host, is left alone.
- **Evaluation**: a trial's runs (its training worlds x the suite's seeds) go to an
  executor of :mod:`apfnav.experiments.batch.runner` (inline, a process pool, or Dask:
  the driver keeps the study, the cluster runs the worlds), in chunks; after each chunk the
  default objective reports its value so far and the median pruner may stop the trial
  (not after the first chunk, nor after the last). Results are gathered by index, so the
  order the workers finish in changes nothing.
- **Trial 0** of a new study is the design method's own constants
  (:func:`seeded_values`), the other parameters sampled: the study starts from the
  default.
- ``--trials N`` is the number of COMPLETE + PRUNED trials the study should hold: a
  second run with a larger N continues it, with the same N does nothing.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import socket
import sqlite3
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from apfnav.errors import ApfnavError, ConfigError, require
from apfnav.experiments.tune import objective as obj
from apfnav.experiments.tune.mapping import CONTROLLER, trial_overrides
from apfnav.experiments.tune.space import Space
from apfnav.experiments.tune.worlds import World

__all__ = ["STUDY_NAME", "Evaluator", "StudyMismatchError", "TuneSettings", "TuneSummary",
           "open_study", "recover_stale_trials", "run_trials", "trial_seed"]

STUDY_NAME = "apfnav-tune"
"""The study's name in the storage (one study per file)."""

ATTR = "apfnav_tune"
"""The study's user attribute holding its settings (JSON)."""

OWNER = "apfnav_owner"
"""A trial's user attribute: ``host|pid|process start``."""

RETRY_OF = "apfnav_retry_of"
"""User attribute of a trial enqueued to re-run a failed one (its number)."""

UNOWNED_GRACE_S = 60.0
"""A RUNNING trial with no owner yet (its process died between creating it and recording
itself) is stale after this long, s."""

NSGA_POPULATION = 16
"""NSGA-II population size (``--multi``)."""

TPE_STARTUP = 10
"""Trials TPE samples at random before it models the finished ones (Optuna's default)."""


class StudyMismatchError(ConfigError):
    """``--study`` holds a study of other settings (suite, split, space, seed, objective)."""


@dataclass(frozen=True)
class TuneSettings:
    """What defines a study (stored in it; a study is continued only with the same).

    Attributes:
        suite: suite name.
        worlds: fingerprint of the training worlds (scenario hashes and seeds).
        space: :meth:`Space.fingerprint`.
        seed: the study's seed.
        multi: NSGA-II over success, time, energy (else TPE on the scalar).
        chunks: chunks of training worlds per trial (pruning steps).
    """

    suite: str
    worlds: str
    space: str
    seed: int
    multi: bool
    chunks: int

    def as_json(self) -> str:
        return json.dumps(self.__dict__, sort_keys=True)


def worlds_fingerprint(worlds: Sequence[World]) -> str:
    """sha256 of the worlds' scenario hashes and seeds, in order."""
    import hashlib

    text = json.dumps([[w.scenario.scenario_hash(), list(w.seeds)] for w in worlds])
    return hashlib.sha256(text.encode()).hexdigest()


def trial_seed(seed: int, ordinal: int) -> int:
    """The sampler seed of the trial with ``ordinal`` in a study seeded ``seed``."""
    return int(np.random.SeedSequence([int(seed), int(ordinal)]).generate_state(1)[0])


def _optuna():
    return require("optuna", "tune")


def _inner_sampler(multi: bool, seed: int):
    optuna = _optuna()
    if multi:
        # the collisions are a constraint: Trial.set_constraint (Optuna >= 5, see
        # _evaluate), else the sampler's constraints_func on the trial's user attribute
        kw: dict[str, Any] = {} if _HAS_SET_CONSTRAINT else {
            "constraints_func": lambda t: [float(t.user_attrs.get("collisions", 0))]}
        return optuna.samplers.NSGAIISampler(population_size=NSGA_POPULATION, seed=seed,
                                             **kw)
    return optuna.samplers.TPESampler(seed=seed, n_startup_trials=TPE_STARTUP,
                                      constant_liar=True)


def _has_set_constraint() -> bool:
    try:
        from optuna.trial import Trial
    except ImportError:  # pragma: no cover - the tune extra installs it
        return False
    return hasattr(Trial, "set_constraint")


_HAS_SET_CONSTRAINT = _has_set_constraint()


def _make_sampler(multi: bool, seed: int):
    """A sampler that re-creates its inner sampler (TPE or NSGA-II) before each trial,
    seeded by :func:`trial_seed` of the trial's ordinal."""
    optuna = _optuna()
    from optuna.trial import TrialState

    class PerTrialSeeded(optuna.samplers.BaseSampler):
        def __init__(self) -> None:
            self._inner = _inner_sampler(multi, seed)

        def before_trial(self, study: Any, trial: Any) -> None:
            ordinal = sum(1 for t in study.get_trials(deepcopy=False)
                          if t.number < trial.number and t.state != TrialState.FAIL)
            self._inner = _inner_sampler(multi, trial_seed(seed, ordinal))
            self._inner.before_trial(study, trial)

        def infer_relative_search_space(self, study: Any, trial: Any) -> Any:
            return self._inner.infer_relative_search_space(study, trial)

        def sample_relative(self, study: Any, trial: Any, search_space: Any) -> Any:
            return self._inner.sample_relative(study, trial, search_space)

        def sample_independent(self, study: Any, trial: Any, name: str, dist: Any) -> Any:
            return self._inner.sample_independent(study, trial, name, dist)

        def after_trial(self, study: Any, trial: Any, state: Any, values: Any) -> None:
            self._inner.after_trial(study, trial, state, values)

        def reseed_rng(self) -> None:  # the seed is the trial's: nothing to reseed
            pass

    return PerTrialSeeded()


def check_study_file(path: str | os.PathLike[str]) -> None:
    """``path`` is missing, empty, or an Optuna SQLite storage; else ConfigError."""
    path = Path(path)
    if path.is_dir():
        raise ConfigError(f"--study: {path}: is a directory, expected a study file")
    if not path.exists() or path.stat().st_size == 0:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError(f"--study: {path}: cannot create it ({exc.strerror})") from None
        return
    try:
        con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
        try:
            tables = {r[0] for r in con.execute("SELECT name FROM sqlite_master "
                                                "WHERE type='table'")}
        finally:
            con.close()
    except sqlite3.DatabaseError:
        raise ConfigError(f"--study: {path}: not an SQLite file (give a new file name or "
                          "a study written by apfnav tune)") from None
    if tables and not {"studies", "trials"} <= tables:
        raise ConfigError(f"--study: {path}: an SQLite file but not an Optuna study (a "
                          "batch results file?); give another file name")


def _connect(path: Path) -> sqlite3.Connection:
    """A connection to the study file: write-ahead log (readers and one writer at a time
    from several processes; a commit survives the process being killed, SIGKILL
    included: only a power cut may lose the last ones), 60 s busy timeout."""
    con = sqlite3.connect(str(path), timeout=60.0, check_same_thread=False)
    con.execute("PRAGMA journal_mode=WAL")
    con.execute("PRAGMA synchronous=NORMAL")
    return con


def open_study(path: str | os.PathLike[str], settings: TuneSettings,
               first: Mapping[str, float] | None = None) -> Any:
    """The study in ``path`` (created with ``settings`` if missing; a new study's first
    trial is enqueued with the parameters ``first``, when given: the design's own
    constants, see :func:`seeded_values`).

    Raises:
        ConfigError: the file is not a study. StudyMismatchError: it holds a study of other
        settings (the message names them).
    """
    optuna = _optuna()
    p = Path(path)
    check_study_file(p)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = optuna.storages.RDBStorage(f"sqlite:///{p}",
                                         engine_kwargs={"creator": lambda: _connect(p)})
    directions = ["maximize", "minimize", "minimize"] if settings.multi else ["minimize"]
    pruner = (optuna.pruners.NopPruner() if settings.multi else
              optuna.pruners.MedianPruner(n_startup_trials=5, n_warmup_steps=1))
    study = optuna.create_study(storage=storage, study_name=STUDY_NAME,
                                sampler=_make_sampler(settings.multi, settings.seed),
                                pruner=pruner, directions=directions, load_if_exists=True)
    stored = study.user_attrs.get(ATTR)
    if stored is None:
        if first and not study.get_trials(deepcopy=False):
            study.enqueue_trial(dict(first))
        study.set_user_attr(ATTR, settings.as_json())
    else:
        old = json.loads(stored)
        new = json.loads(settings.as_json())
        diff = [k for k in sorted(new) if old.get(k) != new[k]]
        if diff:
            what = ", ".join(f"{k} ({old.get(k)!r} there, {new[k]!r} now)"
                             if k not in ("worlds", "space") else k for k in diff)
            raise StudyMismatchError(f"--study: {p}: holds a study of other settings: {what}; "
                                "continue it with the same suite, split, space, --seed and "
                                "--multi, or give another --study file")
    return study


def seeded_values(space: Space) -> dict[str, float]:
    """The design method's seeded constants (:data:`~apfnav.control.design.FREE_CONSTANTS`)
    among the space's constants, where they lie in the searched range: a new study's
    first trial, so the study starts from the default design (each world's default
    configuration, when its scenario has no ``[controller]`` table of its own and the
    space holds only constants) and its best set is no worse than that on the training
    worlds."""
    from apfnav.control.design import FREE_CONSTANTS

    return {p.name: float(FREE_CONSTANTS[p.name]) for p in space
            if p.kind == "constant" and p.low <= FREE_CONSTANTS[p.name] <= p.high}


def owner_token() -> str:
    """``host|pid|start`` of this process (start: its start time in clock ticks on
    Linux, else empty)."""
    return f"{socket.gethostname()}|{os.getpid()}|{_start_time(os.getpid())}"


def _start_time(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as fh:
            return fh.read().rsplit(")", 1)[1].split()[19]
    except (OSError, IndexError):
        return ""


def _owner_alive(token: str) -> bool:
    """Whether the process of ``token`` may still run its trial (another host: assume
    so)."""
    try:
        host, pid_s, start = token.split("|")
        pid = int(pid_s)
    except ValueError:
        return False
    if host != socket.gethostname():
        return True
    if pid == os.getpid():
        return False  # this process is not running it: an earlier loop of ours left it
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return not start or _start_time(pid) == start  # a reused pid is another process


def fail_and_requeue(study: Any, trial: Any) -> bool:
    """Mark the RUNNING ``trial`` (a FrozenTrial) FAIL and enqueue its parameters (True),
    or do nothing if another process finished it first (False)."""
    from optuna.exceptions import UpdateFinishedTrialError
    from optuna.trial import TrialState

    try:
        ok = study._storage.set_trial_state_values(trial._trial_id, TrialState.FAIL)
    except UpdateFinishedTrialError:
        return False
    if ok is False:
        return False
    study.enqueue_trial(dict(trial.params), user_attrs={RETRY_OF: trial.number})
    return True


def recover_stale_trials(study: Any) -> list[int]:
    """Fail and re-enqueue the RUNNING trials whose process is gone; their numbers."""
    from optuna.trial import TrialState

    out = []
    now = time.time()
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        token = t.user_attrs.get(OWNER)
        if token is None:
            started = t.datetime_start.timestamp() if t.datetime_start else now
            if now - started < UNOWNED_GRACE_S:
                continue
        elif _owner_alive(str(token)):
            continue
        if fail_and_requeue(study, t):
            out.append(t.number)
    return out


# --------------------------------------------------------------------------------------
# evaluation
# --------------------------------------------------------------------------------------


class Evaluator:
    """Runs a configuration on worlds through an executor
    (:func:`apfnav.experiments.batch.runner.make_executor`)."""

    def __init__(self, executor: Any) -> None:
        from apfnav.experiments.suites.identity import backend

        self.executor = executor
        self.backend = backend()
        self.runs = 0

    def scores(self, worlds: Sequence[World],
               overrides: Callable[[Any], Mapping[str, Any]]) -> list[obj.RunScore]:
        """Each world run with each of its seeds and ``overrides(scenario)``: the scores in
        (world, seed) order."""
        from apfnav.experiments.batch.runner import run_one

        tasks, owners = [], []
        for w in worlds:
            ov = dict(overrides(w.scenario))
            for seed in w.seeds:
                tasks.append((w.scenario, CONTROLLER, ov, int(seed), self.backend))
                owners.append(w)
        results: list[Any] = [None] * len(tasks)
        for i, res in self.executor.imap_unordered(run_one, tasks):
            results[i] = res
        self.runs += len(tasks)
        return [obj.run_score(w, r) for w, r in zip(owners, results, strict=True)]


def chunked(worlds: Sequence[World], chunks: int) -> list[list[World]]:
    """``worlds`` interleaved across their entries (world 0 of each block, world 1 of
    each, ...) and cut into at most ``chunks`` nearly equal, non-empty parts."""
    order = sorted(worlds, key=lambda w: (w.index, w.entry))
    n = max(1, min(int(chunks), len(order)))
    bounds = [round(i * len(order) / n) for i in range(n + 1)]
    return [list(order[bounds[i]:bounds[i + 1]]) for i in range(n)]


@dataclass
class TuneSummary:
    """What :func:`run_trials` did.

    Attributes:
        ran: trials this process finished (COMPLETE or PRUNED).
        pruned: of which pruned.
        recovered: numbers of stale trials failed and re-enqueued.
        finished: COMPLETE + PRUNED trials in the study at the end.
        runs: simulations run.
        wall_s: wall-clock time, s.
    """

    ran: int = 0
    pruned: int = 0
    recovered: list[int] = field(default_factory=list)
    finished: int = 0
    runs: int = 0
    wall_s: float = 0.0


def finished_count(study: Any) -> int:
    from optuna.trial import TrialState

    return len(study.get_trials(deepcopy=False,
                                states=(TrialState.COMPLETE, TrialState.PRUNED)))


def _suggest(trial: Any, space: Space) -> dict[str, float]:
    return {p.name: trial.suggest_float(p.name, p.low, p.high, log=p.log) for p in space}


def run_trials(study: Any, space: Space, train: Sequence[World], trials: int,
               evaluator: Evaluator, *, multi: bool = False, chunks: int = 4,
               base: Mapping[str, Any] | None = None,
               on_trial: Callable[[Any], None] | None = None,
               after_trial: Callable[[int], None] | None = None) -> TuneSummary:
    """Run trials until the study holds ``trials`` COMPLETE + PRUNED ones.

    ``on_trial(frozen_trial)`` is called after each trial is told; ``after_trial(n)`` with
    the number of trials this call finished (a test's hook to stop at a given moment).
    Ctrl-C (KeyboardInterrupt) fails the trial in flight, enqueues its parameters again
    and re-raises.
    """
    from optuna.trial import TrialState

    t0 = time.perf_counter()
    summary = TuneSummary()
    parts = chunked(train, chunks)
    token = owner_token()
    while True:
        summary.recovered += recover_stale_trials(study)
        running = len(study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)))
        if finished_count(study) + running >= trials:
            break
        trial = study.ask()
        try:
            trial.set_user_attr(OWNER, token)
            values = _suggest(trial, space)
            state, told = _evaluate(trial, values, space, parts, evaluator, multi, base)
        except BaseException:
            with contextlib.suppress(Exception):
                fail_and_requeue(study, study._storage.get_trial(trial._trial_id))
            raise
        frozen = study.tell(trial, told, state=state)
        summary.ran += 1
        summary.pruned += state == TrialState.PRUNED
        if on_trial is not None:
            on_trial(frozen)
        if after_trial is not None:
            after_trial(summary.ran)
    summary.finished = finished_count(study)
    summary.runs = evaluator.runs
    summary.wall_s = time.perf_counter() - t0
    return summary


def _evaluate(trial: Any, values: Mapping[str, float], space: Space,
              parts: list[list[World]], evaluator: Evaluator, multi: bool,
              base: Mapping[str, Any] | None) -> tuple[Any, Any]:
    """``(state, values to tell)`` of one trial."""
    from optuna.trial import TrialState

    cache: dict[int, dict[str, Any]] = {}

    def overrides(scenario: Any) -> dict[str, Any]:
        key = id(scenario)
        if key not in cache:
            cache[key] = trial_overrides(scenario, values, space, base)
        return cache[key]

    try:  # a set the controller rejects on the first world is scored the worst
        from apfnav.sim.controllers import potential_config

        potential_config(parts[0][0].scenario, overrides(parts[0][0].scenario))
    except ApfnavError as exc:
        trial.set_user_attr("invalid", " ".join(str(exc).split()))
        _set_tally(trial, obj.Tally(0, 0, 0, 0, math.nan, math.nan, math.nan))
        if multi:
            trial.set_user_attr("collisions", 1)
            _constrain(trial, 1.0)
            return TrialState.COMPLETE, [0.0, 1e6, obj.NO_SUCCESS_ENERGY]
        return TrialState.COMPLETE, obj.WORST
    scores: list[obj.RunScore] = []
    for step, part in enumerate(parts):
        scores += evaluator.scores(part, overrides)
        if multi:
            continue
        value = obj.scalar(scores)
        trial.report(value, step)
        if step < len(parts) - 1 and trial.should_prune():
            _set_tally(trial, obj.Tally.of(scores))
            return TrialState.PRUNED, None
    tally = obj.Tally.of(scores)
    _set_tally(trial, tally)
    if multi:
        _constrain(trial, float(tally.collisions))
        return TrialState.COMPLETE, list(obj.multi(scores))
    return TrialState.COMPLETE, obj.scalar(scores)


def _constrain(trial: Any, collisions: float) -> None:
    if _HAS_SET_CONSTRAINT:
        trial.set_constraint("collisions", collisions)


def _set_tally(trial: Any, t: obj.Tally) -> None:
    trial.set_user_attr("runs", t.runs)
    trial.set_user_attr("successes", t.successes)
    trial.set_user_attr("collisions", t.collisions)


def trial_line(t: Any, multi: bool) -> str:
    """One progress line for a finished trial."""
    ua = t.user_attrs
    counts = (f"{ua.get('successes', 0)}/{ua.get('runs', 0)} arrived, "
              f"{ua.get('collisions', 0)} collided")
    if "invalid" in ua:
        return f"trial {t.number}: invalid set ({ua['invalid']})"
    if t.state.name == "PRUNED":
        last = max(t.intermediate_values) if t.intermediate_values else -1
        return f"trial {t.number}: pruned after chunk {last + 1} ({counts})"
    if multi:
        s, r, e = t.values
        return (f"trial {t.number}: success {s:.3f}, time ratio {r:.3f}, energy {e:.3g} "
                f"({counts})")
    return f"trial {t.number}: J = {t.value:.5f} ({counts})"


def echo(line: str) -> None:
    print(line, file=sys.stderr, flush=True)
