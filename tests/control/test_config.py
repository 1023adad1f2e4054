"""Tests of apfnav.control.config.ControllerConfig validation."""

import math

import pytest

from apfnav import ControllerConfig
from apfnav.errors import ConfigError


@pytest.mark.parametrize(
    "name, value",
    [("w_o", -1.0), ("w_d", 0.0), ("capacity", 0), ("capacity", 2.5), ("sensor_range", math.nan),
     ("merge_distance", -0.1), ("behind_factor", 1.5), ("escape_goal_factor", 1.0),
     ("deadlock_window", math.inf), ("alternation_steps", -1), ("adapt_goal_weight", 1),
     ("w_o", "big"), ("min_distance", 0.0), ("confirm_hits", 0), ("confirm_hits", 17),
     ("confirm_hits", 2.0)],
)
def test_bad_value_raises_naming_parameter(name, value):
    with pytest.raises(ConfigError, match=name) as err:
        ControllerConfig(**{name: value})
    assert isinstance(err.value, ValueError)


def test_derived_lengths_scale_with_sensor_range():
    r = ControllerConfig(sensor_range=30.0).resolved()
    assert r.influence_distance == pytest.approx(45.0)
    assert r.merge_distance == pytest.approx(1.5)
    explicit = ControllerConfig(sensor_range=30.0, merge_distance=0.2).resolved()
    assert explicit.merge_distance == 0.2


def test_with_overrides_rejects_unknown_names():
    assert ControllerConfig().with_overrides(w_o=0.2).w_o == 0.2
    with pytest.raises(ConfigError, match="w_oo"):
        ControllerConfig().with_overrides(w_oo=0.2)


def test_with_overrides_names_the_unknown_field_and_the_closest_valid_one():
    with pytest.raises(ConfigError) as err:
        ControllerConfig().with_overrides(w_oo=1)
    text = str(err.value)
    assert text.startswith("w_oo: unknown controller parameter (did you mean 'w_o'?)")
    assert isinstance(err.value, ValueError) and "valid: sensor_range, " in text
    with pytest.raises(ConfigError) as err:  # every unknown name, each with its own hint
        ControllerConfig().with_overrides(w_o=0.5, capcity=3, zzz=1)
    text = str(err.value)
    assert "capcity: unknown controller parameter (did you mean 'capacity'?)" in text
    assert "zzz: unknown controller parameter;" in text


def test_direct_constructor_keeps_the_standard_type_error():
    with pytest.raises(TypeError, match="w_oo"):
        ControllerConfig(w_oo=1)


def test_controller_table_of_a_scenario_file_suggests_the_closest_name():
    from apfnav.errors import ScenarioError
    from apfnav.scenarios import load_scenario, parse_scenario

    text = load_scenario("deadlock-2d").to_toml()
    assert "[controller]" not in text  # the design is the default
    text += "\n[controller]\nw_oo = 1\n"
    with pytest.raises(ScenarioError) as err:
        parse_scenario(text, "mine.toml")
    assert "mine.toml: controller.w_oo: unknown ControllerConfig parameter 'w_oo'; " \
           "did you mean 'w_o'?" in str(err.value)


def test_sequential_with_overrides_suggests_too():
    from apfnav.baselines.sequential import SequentialConfig

    with pytest.raises(ConfigError, match=r"turn_angl: unknown sequential parameter "
                                          r"\(did you mean 'turn_angle'\?\)"):
        SequentialConfig().with_overrides(turn_angl=1)


def test_confirm_hits_cap_is_the_memory_merge_cap():
    from apfnav.control.config import _INTEGER_HIGH
    from apfnav.control.memory import MAX_MERGE_COUNT

    assert _INTEGER_HIGH["confirm_hits"] == MAX_MERGE_COUNT
    assert ControllerConfig(confirm_hits=MAX_MERGE_COUNT).confirm_hits == MAX_MERGE_COUNT
