"""Fuzzing of scenario and suite files: seeded mutations of every shipped file (and of
generated scenarios) either load or raise apfnav's own error naming the file; a mutated
scenario that loads simulates (a short run) to the end with finite metrics. The longer
run with a table of outcomes: ``python benchmarks/fuzz_files.py --cases N --seed S``."""

from __future__ import annotations

import random

import pytest

from file_mutations import (  # isort: skip
    check_scenario,
    check_suite,
    mutate,
    scenario_sources,
    suite_sources,
)

SCENARIO_CASES = 120  # per source file (5 sources)
SUITE_CASES = 60  # per shipped suite (6 suites)

_SCENARIOS = scenario_sources()
_SUITES = suite_sources()


def _link_suite_folder(tmp_path, folder):
    """Relative ``file`` entries of a shipped suite resolve next to the mutated copy."""
    for sub in folder.iterdir():
        if sub.is_dir() and not sub.name.startswith("_"):
            (tmp_path / sub.name).symlink_to(sub, target_is_directory=True)


@pytest.mark.parametrize("name", sorted(_SCENARIOS))
def test_mutated_scenarios_load_or_fail_cleanly(name, tmp_path):
    rng = random.Random(f"scenario-{name}")
    failures = []
    for i in range(SCENARIO_CASES):
        what, data = mutate(_SCENARIOS[name], rng)
        path = tmp_path / f"case{i}.toml"
        path.write_bytes(data)
        outcome = check_scenario(path, max_steps=150)
        if outcome.startswith("FAIL"):
            failures.append(f"{name} case {i} ({what}): {outcome}")
    assert not failures, "\n".join(failures)


@pytest.mark.parametrize("name", sorted(_SUITES))
def test_mutated_suites_load_or_fail_cleanly(name, tmp_path):
    text, folder = _SUITES[name]
    _link_suite_folder(tmp_path, folder)
    rng = random.Random(f"suite-{name}")
    failures = []
    for i in range(SUITE_CASES):
        what, data = mutate(text, rng)
        path = tmp_path / f"case{i}.toml"
        path.write_bytes(data)
        outcome = check_suite(path)
        if outcome.startswith("FAIL"):
            failures.append(f"{name} case {i} ({what}): {outcome}")
    assert not failures, "\n".join(failures)


@pytest.mark.parametrize(
    ("field", "value"),
    [("duration", "1e308"), ("dt", "1e-320"), ("controller_rate", "1e-320")],
)
def test_reported_extremes_are_bounded(field, value, tmp_path):
    text = _SCENARIOS["deadlock-2d"]
    import re

    path = tmp_path / "s.toml"
    path.write_text(re.sub(rf"^{field} = .*$", f"{field} = {value}", text, flags=re.M))
    assert check_scenario(path) == "rejected"
