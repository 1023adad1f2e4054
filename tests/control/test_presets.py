"""Named parameter sets (apfnav.presets) and the feature groups of ControllerConfig."""

from __future__ import annotations

import pathlib

import pytest

import apfnav.presets as presets
from apfnav import ControllerConfig
from apfnav.control.config import CHOICES, FEATURES, flatten_table, merge_tables, nested_table
from apfnav.errors import ConfigError

SRC = pathlib.Path(__file__).resolve().parents[2] / "src" / "apfnav"


@pytest.mark.parametrize("name", sorted(presets.PRESETS))
def test_every_preset_builds_a_valid_config_and_round_trips_the_file_form(name):
    values = presets.preset(name)
    config = presets.preset_config(name, sensor_range=30.0)
    for key, value in values.items():
        assert key == "sensor_range" or getattr(config, key) == value
    assert flatten_table(nested_table(values)) == values
    assert ControllerConfig.from_table(nested_table(values)) == ControllerConfig(**values)


def test_paper_preset_is_the_literal_logic_and_presets_are_read_only():
    assert presets.preset_config("paper") == ControllerConfig()
    with pytest.raises(TypeError):
        presets.PRESETS["auv"]["w_o"] = 1.0  # type: ignore[index]
    with pytest.raises(ConfigError, match="controller preset"):
        presets.preset("remus")
    with pytest.raises(ConfigError, match="hand-picked clutter set"):
        presets.preset("barn-clutter")


@pytest.mark.parametrize("name", sorted(presets.DESIGNED_FROM))
def test_named_presets_are_the_design_of_a_named_vehicle(name):
    """Computed, not stored: a preset is design(named profile, sensor).values."""
    from apfnav.control.design import design
    from apfnav.control.profiles import NAMED_VEHICLES

    vehicle, sensor = presets.DESIGNED_FROM[name]
    assert presets.preset(name) == dict(design(NAMED_VEHICLES[vehicle], sensor).values)


def test_a_table_naming_a_preset_keeps_the_name_and_from_table_refuses_it():
    kwargs = ControllerConfig.table_kwargs({"preset": "paper", "w_o": 0.5})
    assert kwargs == {"preset": "paper", "w_o": 0.5}
    with pytest.raises(ConfigError, match="preset_config"):
        ControllerConfig.from_table({"preset": "paper"})
    assert presets.split_preset({"preset": "auv", "w_o": 1.0}) == ("auv", {"w_o": 1.0})
    with pytest.raises(ConfigError, match="controller preset"):
        presets.split_preset({"preset": "nope"})


def test_no_module_keeps_a_hand_picked_parameter_set():
    """The hand-picked sets of apfnav 0.1 appear nowhere in the package (the design is
    the default; named presets are computed)."""
    needles = ("braking_factor = 0.6", '"braking_factor": 0.6', "escape_growth = 2.0",
               '"lookahead_inertia": 0.1', '"reach_horizon": 65.0', '"w_o": 0.3,',
               "w_o = 0.3", '"w_o": 0.02')
    for path in SRC.rglob("*"):
        if path.suffix not in (".py", ".toml"):
            continue
        text = path.read_text()
        for needle in needles:
            assert needle not in text, f"{path}: holds a hand-picked set ({needle})"


def test_a_feature_setting_with_its_feature_off_is_an_error():
    for feature, names in FEATURES.items():
        for name in names:
            default = getattr(ControllerConfig(), name)
            if isinstance(default, str):  # a choice: another of its values
                value = next(c for c in CHOICES[name] if c != default)
            else:
                value = (not default) if isinstance(default, bool) else (
                    7 if isinstance(default, int) else 0.37)
            with pytest.raises(ConfigError, match=name):
                ControllerConfig(**{name: value})
            on = {"speed_clearance": 1.0} if feature == "speed" else {"descent": feature}
            assert getattr(ControllerConfig(**on, **{name: value}), name) == value
    with pytest.raises(ConfigError, match="speed_margin"):
        ControllerConfig(speed_margin=0.2)
    with pytest.raises(ConfigError, match="approach_distance: read only with approach_gain"):
        ControllerConfig(approach_gain=0.0, approach_distance=30.0)
    assert ControllerConfig(approach_gain=0.0).approach_distance is None


def test_switching_the_descent_drops_the_old_descents_settings():
    fls = presets.preset_config("auv-fls")
    grad = fls.with_overrides(descent="gradient")
    assert grad.reach_horizon is None and grad.reach_carry_turn is False
    merged = merge_tables(presets.preset("auv-fls"), {"descent": "gradient"})
    assert "reach_horizon" not in merged and merged["w_o"] == presets.preset("auv-fls")["w_o"]
    same = merge_tables(presets.preset("auv-fls"), {"descent": "reachable", "reach_horizon": 30.0})
    assert same["reach_horizon"] == 30.0 and same["reach_carry_turn"] is True


@pytest.mark.parametrize(("table", "message"), [
    ({"reach_horizon": 30.0}, "descent table"),
    ({"slow_clearance": 1.0}, "speed table"),
    ({"descent": {"kind": "gradient", "horizon": 30.0}}, "descent.horizon: a setting of the "
                                                         "'reachable' descent"),
    ({"descent": {"horizon": 30.0}}, "descent.kind"),
    ({"descent": {"kind": "reachable", "horizn": 3.0}}, "did you mean 'descent.horizon'"),
    ({"speed": {"clearnce": 1.0}}, "did you mean 'speed.clearance'"),
    ({"descent": {"kind": "lookahead", "margin": 0.1}, "speed": {"clearance": 1.0,
                                                                 "margin": 0.2}}, "margin"),
])
def test_file_tables_name_the_misplaced_key(table, message):
    with pytest.raises(ConfigError, match=message):
        ControllerConfig.from_table(table)


def test_a_scenario_file_uses_a_preset_and_overrides_it_key_by_key():
    import tomllib

    from apfnav.scenarios import load_scenario
    from apfnav.scenarios.loader import parse_scenario
    from apfnav.scenarios.toml_writer import dump_toml
    from apfnav.sim.controllers import potential_config
    from apfnav.sim.designed import scenario_design

    base = load_scenario("vertical-3d")
    assert base.controller_overrides() == {}  # no table: the design
    assert potential_config(base) == scenario_design(base).config
    data = tomllib.loads(base.to_toml())
    data["controller"] = {"preset": "auv-fls", "w_o": 0.5,
                          "descent": {"kind": "reachable", "horizon": 30.0}}
    s = parse_scenario(dump_toml(data), "mine.toml")
    assert s.controller_overrides() == {"preset": "auv-fls", "w_o": 0.5,
                                        "descent": "reachable", "reach_horizon": 30.0}
    c = potential_config(s)
    assert c.w_o == 0.5 and c.reach_horizon == 30.0
    assert c.reach_carry_turn is presets.preset("auv-fls")["reach_carry_turn"]
    assert potential_config(s, {"preset": "paper"}).reach_carry_turn is False  # overrides win
    data["controller"] = {"preset": "nosuch"}
    with pytest.raises(Exception, match="controller preset"):
        parse_scenario(dump_toml(data), "mine.toml")
