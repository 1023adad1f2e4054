"""Tiny 2D worlds for the tuner's tests (a study of a few trials runs in seconds)."""

from __future__ import annotations

import pytest

TINY_SUITE = """
name = "tiny-tune"
seeds = [0]

[tune]
train = "0:3"
holdout = "3:5"

[[scenarios]]
generator = "random_circles"
count = 5
seed = 1
distance = 12.0
width = 5.0

[[controllers]]
name = "potential"
"""

TINY_SPACE = """
[params.w_o]
low = 0.05
high = 3.0

[params.path_halfwidth]

[params.window_ranges]
"""


@pytest.fixture
def tiny(tmp_path):
    """``(suite file, space file)`` of three training and two held-out tiny worlds."""
    suite = tmp_path / "tiny.toml"
    suite.write_text(TINY_SUITE)
    space = tmp_path / "space.toml"
    space.write_text(TINY_SPACE)
    return suite, space


@pytest.fixture
def fast_tpe(monkeypatch):
    """TPE models the trials after 2 random ones (the default 10 exceeds a tiny study)."""
    from apfnav.experiments.tune import study

    monkeypatch.setattr(study, "TPE_STARTUP", 2)
    return 2


def trial_rows(db):
    """``(state, params, values, intermediate values)`` of the study's trials that did not
    fail, in number order."""
    import optuna

    s = optuna.load_study(study_name="apfnav-tune", storage=f"sqlite:///{db}")
    return [(t.state.name, t.params, t.values, dict(t.intermediate_values))
            for t in s.get_trials() if t.state.name != "FAIL"]
