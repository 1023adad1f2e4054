"""The search space: catalogue, default space per vehicle, and space files."""

from __future__ import annotations

import pytest

from apfnav.control.design import FREE_CONSTANTS
from apfnav.errors import ConfigError
from apfnav.experiments.tune.space import (
    CATALOGUE,
    default_space,
    describe,
    load_space,
    parse_space,
)


def test_every_design_constant_has_a_range_holding_its_seeded_value():
    for name, value in FREE_CONSTANTS.items():
        p = CATALOGUE[name]
        assert p.kind == "constant" and p.low < value < p.high, name
        assert p.bound_low <= p.low < p.high <= p.bound_high
    for p in CATALOGUE.values():
        assert not p.log or p.low > 0, p.name


def test_a_space_file_narrows_adds_and_keeps_catalogue_order():
    sp = parse_space({"params": {"w_o": {}, "balance_fraction": {"low": 0.3, "high": 0.8,
                                                                 "log": False}}}, "f")
    assert sp.names == ["balance_fraction", "w_o"]
    assert (sp["balance_fraction"].low, sp["balance_fraction"].high,
            sp["balance_fraction"].log) == (0.3, 0.8, False)
    assert sp["w_o"] == CATALOGUE["w_o"]
    both = parse_space({"defaults": True, "params": {"w_o": {"high": 1.0}}}, "f",
                       default=default_space(["path_fraction"]))
    assert both.names == ["path_fraction", "w_o"] and both["w_o"].high == 1.0
    assert "x S" in describe(parse_space({"params": {"path_halfwidth": {}}}, "f"))


@pytest.mark.parametrize("data, match", [
    ({"params": {"w_oo": {}}}, r"f: params.w_oo: unknown tunable parameter \(did you mean "
                               r"'params.w_o'\?\)"),
    ({"params": {"w_o": {"low": 2.0, "high": 1.0}}}, "f: params.w_o: expected low < high"),
    ({"params": {"w_o": {"lo": 2.0}}}, "f: params.w_o: lo: unknown key"),
    ({"params": {"braking_factor": {"high": 1.5}}}, r"params.braking_factor.high: "
                                                    r"expected <= 1, got 1.5"),
    ({"params": {"braking_factor": {"low": 0.0, "log": True}}}, "a log scale needs low > 0"),
    ({"params": {"escape_growth_spot": {"low": 0.5}}}, "escape_growth_spot.low: expected >= 1"),
    ({"params": {"w_o": {"low": "x"}}}, "params.w_o.low: expected a finite number"),
    ({"params": {}}, "no parameter to search"),
    ({"parms": {}}, "parms: unknown top-level key"),
    ({"defaults": 1}, "defaults: expected true or false"),
])
def test_bad_space_files_name_the_key(data, match):
    with pytest.raises(ConfigError, match=match):
        parse_space(data, "f")


def test_load_space_names_the_option_and_the_file(tmp_path):
    with pytest.raises(ConfigError, match=r"--space: .*nope.toml: no such file"):
        load_space(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[params\n")
    with pytest.raises(ConfigError, match=r"--space: .*bad.toml: not a TOML file"):
        load_space(bad)


def test_the_default_space_holds_the_constants_that_bear_on_the_vehicle():
    from apfnav.experiments.suites import parse_suite
    from apfnav.experiments.tune.mapping import relevant_constants

    def world(text: str):
        return parse_suite(f'name = "x"\n[[scenarios]]\n{text}\ncount = 1\n'
                           '[[controllers]]\nname = "potential"\n').scenarios()[0][1]

    point = relevant_constants([world('generator = "random_circles"')])
    auv = relevant_constants([world('generator = "sphere_forest"')])
    # a point robot stops and turns at once: no braking, turning or speed constants
    assert "escape_growth_spot" in point and "braking_no_stop" not in point
    assert "near_goal_turns" not in point and "balance_fraction" not in point
    # the AUV cannot stop: no constants of a vehicle that stops
    assert {"balance_fraction", "braking_no_stop", "path_fraction"} <= set(auv)
    assert "escape_growth_spot" not in auv and "min_speed_stop" not in auv
    assert default_space(auv).names == [n for n in FREE_CONSTANTS if n in auv]
    with pytest.raises(ConfigError, match="no design constant"):
        default_space([])
