"""What scenario and suite files share (apfnav.scenarios.common), written once."""

from __future__ import annotations

import pytest

from apfnav.baselines.sequential import SequentialConfig
from apfnav.control.config import ControllerConfig
from apfnav.errors import ScenarioError, SuiteError
from apfnav.experiments.suites import builtin_suites
from apfnav.scenarios import builtin_scenarios
from apfnav.scenarios.common import (
    builtin_index,
    got,
    join_path,
    override_problems,
    problems_error,
    table_kwargs,
    unknown_key_text,
)


@pytest.mark.parametrize("value, text", [
    (True, "got boolean true"),
    (3, "got integer 3"),
    (1.5, "got float 1.5"),
    ("x" * 50, "got string '" + "x" * 37 + "...'"),
    ([1], "got array"),
    ({"a": 1}, "got table"),
])
def test_got_speaks_toml(value, text):
    assert got(value) == text


def test_paths_and_unknown_keys():
    assert join_path("", "a") == "a"
    assert join_path("a", 2) == "a[2]"
    assert join_path("a", "[2]") == "a[2]"
    assert join_path("a", "") == "a"
    assert unknown_key_text("radus", ["radius", "center"]) == (
        "unknown key 'radus'; did you mean 'radius'? (valid: radius, center)")


def test_one_builtin_index_for_scenarios_and_suites():
    assert dict(builtin_index("apfnav.scenarios")) == builtin_scenarios()
    assert dict(builtin_index("apfnav.experiments.suites")) == builtin_suites()


def test_override_problems_name_the_key():
    assert override_problems(ControllerConfig, {}) == []
    [(key, msg)] = override_problems(ControllerConfig, {"w_oo": 1.0})
    assert key == "w_oo" and "did you mean 'w_o'" in msg
    [(key, msg)] = override_problems(SequentialConfig, {"turn_angle": 1.0})
    assert key == "turn_angle" and not msg.startswith("turn_angle:")


def test_table_kwargs_convert_degrees():
    kwargs = table_kwargs(SequentialConfig, {"turn_angle_deg": 90.0})
    assert kwargs == {"turn_angle": pytest.approx(1.5707963267948966)}
    assert table_kwargs(ControllerConfig, {"w_o": 2.0}) == {"w_o": 2.0}


@pytest.mark.parametrize("cls, noun", [(ScenarioError, "scenario"), (SuiteError, "suite")])
def test_one_error_format(cls, noun):
    err = problems_error(cls, "f.toml", [("a", "bad"), ("", "worse")], noun)
    assert isinstance(err, cls) and err.source == "f.toml"
    assert str(err) == (f"f.toml: 2 problems in the {noun}:\n  f.toml: a: bad\n"
                        "  f.toml: worse")
