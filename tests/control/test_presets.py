"""Named parameter sets (apfnav.presets) and the feature groups of ControllerConfig."""

from __future__ import annotations

import pathlib

import pytest

import apfnav.presets as presets
from apfnav import ControllerConfig
from apfnav.control.config import FEATURES, flatten_table, merge_tables, nested_table
from apfnav.errors import ConfigError

SRC = pathlib.Path(__file__).resolve().parents[2] / "src" / "apfnav"


@pytest.mark.parametrize("name", sorted(presets.PRESETS))
def test_every_preset_builds_a_valid_config_and_round_trips_the_file_form(name):
    values = presets.preset(name)
    config = presets.preset_config(name, sensor_range=30.0)
    for key, value in values.items():
        assert getattr(config, key) == value
    assert flatten_table(nested_table(values)) == values
    assert ControllerConfig.from_table(nested_table(values)) == ControllerConfig(**values)


def test_paper_preset_is_the_literal_logic_and_presets_are_read_only():
    assert presets.preset_config("paper") == ControllerConfig()
    with pytest.raises(TypeError):
        presets.PRESETS["auv"]["w_o"] = 1.0  # type: ignore[index]
    with pytest.raises(ConfigError, match="controller preset"):
        presets.preset("remus")


def test_no_module_keeps_a_copy_of_a_preset():
    """The AUV set's signature values appear in presets.py only (not in TOML or code)."""
    needles = ("braking_factor = 0.6", '"braking_factor": 0.6', "escape_growth = 2.0",
               '"lookahead_inertia": 0.1', '"reach_horizon": 65.0')
    for path in SRC.rglob("*"):
        if path.suffix not in (".py", ".toml") or path.name == "presets.py":
            continue
        text = path.read_text()
        for needle in needles:
            assert needle not in text, f"{path}: holds a copy of a preset ({needle})"


def test_a_feature_setting_with_its_feature_off_is_an_error():
    for feature, names in FEATURES.items():
        for name in names:
            default = getattr(ControllerConfig(), name)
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
    assert "reach_horizon" not in merged and merged["w_o"] == 0.3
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
    from apfnav.scenarios import load_scenario
    from apfnav.scenarios.loader import parse_scenario

    base = load_scenario("vertical-3d")
    assert base.controller_overrides() == presets.preset("auv")
    text = base.to_toml() if hasattr(base, "to_toml") else None
    if text is None:
        pytest.skip("no TOML writer on Scenario")
    import tomllib

    data = tomllib.loads(text)
    data["controller"] = {"preset": "auv-fls", "w_o": 0.5,
                          "descent": {"kind": "reachable", "horizon": 30.0}}
    from apfnav.scenarios.toml_writer import dump_toml

    s = parse_scenario(dump_toml(data), "mine.toml")
    kw = s.controller_overrides()
    assert kw["w_o"] == 0.5 and kw["reach_horizon"] == 30.0 and kw["reach_carry_turn"] is True
    data["controller"] = {"preset": "nosuch"}
    with pytest.raises(Exception, match="controller preset"):
        parse_scenario(dump_toml(data), "mine.toml")
