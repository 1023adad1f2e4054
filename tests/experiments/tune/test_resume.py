"""A study killed (SIGKILL) or interrupted (Ctrl-C) and resumed equals an uninterrupted
one: same trials, same parameters, same values; and a larger --trials continues it."""

from __future__ import annotations

import random
import subprocess
import sys
from pathlib import Path

import pytest

from apfnav.control.design import FREE_CONSTANTS
from apfnav.experiments.tune import study as st
from apfnav.experiments.tune.run import tune

from conftest import trial_rows  # isort: skip

TRIALS = 6
CHILD = Path(__file__).with_name("kill_child.py")


def _run(suite, space, db, trials=TRIALS, **kw):
    return tune(str(suite), trials=trials, study=db, space=space, workers=0, chunks=3,
                evaluate_held_out=False, **kw)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted study of TRIALS trials: (suite, space, rows, chunk evaluations)."""
    from conftest import TINY_SPACE, TINY_SUITE

    root = tmp_path_factory.mktemp("reference")
    suite, space = root / "tiny.toml", root / "space.toml"
    suite.write_text(TINY_SUITE)
    space.write_text(TINY_SPACE)
    calls = [0]
    original = st.Evaluator.scores

    def scores(self, worlds, overrides):
        calls[0] += 1
        return original(self, worlds, overrides)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(st, "TPE_STARTUP", 2)
        mp.setattr(st.Evaluator, "scores", scores)
        _run(suite, space, root / "a.sqlite")
    return suite, space, trial_rows(root / "a.sqlite"), calls[0]


def test_sigkill_and_resume_gives_the_uninterrupted_study(reference, tmp_path, fast_tpe):
    suite, space, rows, calls = reference
    assert len(rows) == TRIALS
    assert rows[0][1]["window_ranges"] == FREE_CONSTANTS["window_ranges"]  # trial 0: seeded
    # the trials differ (the sampler moves), so equality below means something
    assert len({tuple(sorted(p.items())) for _, p, _, _ in rows}) == TRIALS
    # kill at a random (seeded) chunk evaluation, not the first trial's first
    kill_at = random.Random(17).randint(2, calls)
    db = tmp_path / "b.sqlite"
    proc = subprocess.run([sys.executable, str(CHILD), str(suite), str(space), str(db),
                           str(TRIALS), str(kill_at), str(fast_tpe)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == -9, proc.stderr
    before = trial_rows(db)
    assert any(state == "RUNNING" for state, *_ in before)
    res = _run(suite, space, db)
    assert len(res.summary.recovered) == 1
    assert trial_rows(db) == rows
    import optuna

    s = optuna.load_study(study_name="apfnav-tune", storage=f"sqlite:///{db}")
    failed = [t for t in s.get_trials() if t.state.name == "FAIL"]
    assert len(failed) == 1  # the killed trial, run again with its parameters
    retry = [t for t in s.get_trials() if t.user_attrs.get(st.RETRY_OF) == failed[0].number]
    assert len(retry) == 1 and retry[0].params == failed[0].params


def test_ctrl_c_fails_the_trial_in_flight_and_the_resume_equals(reference, tmp_path,
                                                                fast_tpe, monkeypatch):
    suite, space, rows, _ = reference
    original = st.Evaluator.scores
    calls = [0]

    def interrupted(self, worlds, overrides):
        calls[0] += 1
        if calls[0] == 5:  # the second chunk of trial 1
            raise KeyboardInterrupt
        return original(self, worlds, overrides)

    monkeypatch.setattr(st.Evaluator, "scores", interrupted)
    db = tmp_path / "b.sqlite"
    with pytest.raises(KeyboardInterrupt):
        _run(suite, space, db)
    monkeypatch.setattr(st.Evaluator, "scores", original)
    res = _run(suite, space, db)
    assert res.summary.recovered == []  # Ctrl-C re-enqueued it itself
    assert trial_rows(db) == rows


def test_a_larger_trials_continues_and_the_same_does_nothing(reference, tmp_path, fast_tpe):
    suite, space, rows, _ = reference
    db = tmp_path / "b.sqlite"
    _run(suite, space, db, trials=3)
    again = _run(suite, space, db, trials=3)
    assert again.summary.ran == 0 and again.summary.finished == 3
    _run(suite, space, db)
    assert trial_rows(db) == rows


def test_a_study_of_other_settings_is_refused(tiny, tmp_path, fast_tpe):
    suite, space = tiny
    db = tmp_path / "a.sqlite"
    _run(suite, space, db, trials=1)
    with pytest.raises(st.StudyMismatchError, match="seed"):
        _run(suite, space, db, trials=2, seed=3)
    with pytest.raises(st.StudyMismatchError, match="worlds"):
        tune(str(suite), trials=2, study=db, space=space, workers=0, chunks=3,
             train="0:2", evaluate_held_out=False)


def test_a_running_trial_of_a_live_process_is_left_alone(tiny, tmp_path):
    suite, space = tiny
    db = tmp_path / "a.sqlite"
    _run(suite, space, db, trials=1)
    import optuna

    s = optuna.load_study(study_name="apfnav-tune", storage=f"sqlite:///{db}")
    live = s.ask()
    live.set_user_attr(st.OWNER, f"{st.socket.gethostname()}|1|")  # pid 1 is alive
    dead = s.ask()
    dead.set_user_attr(st.OWNER, f"{st.socket.gethostname()}|999999999|")
    assert st.recover_stale_trials(s) == [dead.number]
    states = {t.number: t.state.name for t in s.get_trials()}
    assert states[live.number] == "RUNNING" and states[dead.number] == "FAIL"
