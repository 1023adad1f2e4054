"""The fault fields of scenario files: ``[sensor] dead_beams`` and ``[navigation]``
(``drift``, ``drift_heading_deg``): bounds and clear errors naming the field, hashes of
files without them unchanged, round trip through TOML."""

from __future__ import annotations

import pytest

from apfnav.errors import ScenarioError
from apfnav.scenarios import load_scenario, parse_scenario

BASE = load_scenario("vertical-3d").to_toml()  # a beams sensor with the paper's 3 beams


def with_fields(sensor: str = "", navigation: str = "") -> str:
    text = BASE.replace("[sensor]\n", f"[sensor]\n{sensor}\n", 1)
    return text + (f"\n[navigation]\n{navigation}\n" if navigation else "")


def problems(text: str) -> list[tuple[str, str]]:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, "f.toml")
    assert str(info.value).startswith("f.toml: ")
    return list(info.value.problems)


def test_the_fields_load_and_round_trip():
    s = parse_scenario(with_fields("dead_beams = [2, 0]", "drift = 0.01\n"
                                                          "drift_heading_deg = -45.0"))
    assert s.sensor.dead_beams == (2, 0) and s.navigation.drift == 0.01
    assert s.navigation.drift_heading == pytest.approx(-0.7853981633974483)
    back = parse_scenario(s.to_toml())
    assert back == s and back.scenario_hash() == s.scenario_hash()


def test_defaults_leave_the_hash_and_the_file_unchanged():
    plain = parse_scenario(BASE)
    for text in (with_fields("dead_beams = []"), with_fields(navigation="drift = 0")):
        s = parse_scenario(text)
        assert s.scenario_hash() == plain.scenario_hash()
        assert "navigation" not in s.to_toml() and "dead_beams" not in s.to_toml()
    assert "dead_beams" not in plain.canonical_json()
    assert "navigation" not in plain.canonical_json()
    for text in (with_fields("dead_beams = [1]"), with_fields(navigation="drift = 0.001")):
        assert parse_scenario(text).scenario_hash() != plain.scenario_hash()


@pytest.mark.parametrize(
    "sensor, navigation, field, text",
    [
        ("dead_beams = [3]", "", "sensor.dead_beams[0]",
         "the 'beams' sensor has 3 beams (indices 0 to 2), got 3"),
        ("dead_beams = [1, 1]", "", "sensor.dead_beams", "indices must be distinct"),
        ("dead_beams = [-1]", "", "sensor.dead_beams[0]", "must be in [0, 99999]"),
        ("dead_beams = [1.0]", "", "sensor.dead_beams[0]", "expected an integer"),
        ("dead_beams = 1", "", "sensor.dead_beams", "expected an array of integers"),
        ("", "drift = 1.5", "navigation.drift", "must be <= 1"),
        ("", "drift = -0.1", "navigation.drift", "must be >= 0"),
        ("", "drift = nan", "navigation.drift", "finite number"),
        ("", "drift = 0.01\ndrift_heading_deg = 1e9", "navigation.drift_heading_deg",
         "must be in [-360, 360] deg"),
        ("", "drift_heading_deg = 10.0", "navigation.drift_heading_deg",
         "set navigation.drift > 0 too"),
        ("", "drif = 0.01", "navigation.drif", "did you mean 'drift'?"),
        ("", "drift = 0.01\ndrift_correlation_m = 0.5", "navigation.drift_correlation_m",
         "must be in [1, 1e6] m"),
        ("", "drift_correlation_m = 100.0", "navigation.drift_correlation_m",
         "set navigation.drift > 0 too"),
    ],
)
def test_bad_values_name_the_field(sensor, navigation, field, text):
    found = problems(with_fields(sensor, navigation))
    assert any(f == field and text in m for f, m in found), found


def test_the_correlation_length_reaches_the_drift_model():
    from apfnav.sim.navigation import DRIFT_CORRELATION

    s = parse_scenario(with_fields("", "drift = 0.01\ndrift_correlation_m = 250.0"))
    assert s.navigation.drift_correlation_m == 250.0
    back = parse_scenario(s.to_toml())
    assert back == s
    assert parse_scenario(with_fields("", "drift = 0.01")).navigation.drift_correlation_m is None
    assert DRIFT_CORRELATION == 1000.0  # the documented default


def test_dead_rays_of_an_omni_sensor_are_counted_in_rays():
    text = load_scenario("deadlock-2d").to_toml()  # omni, 72 rays
    s = parse_scenario(text.replace("[sensor]\n", "[sensor]\ndead_beams = [0, 71]\n", 1))
    assert s.sensor.dead_beams == (0, 71)
    bad = text.replace("[sensor]\n", "[sensor]\ndead_beams = [72]\n", 1)
    assert ("sensor.dead_beams[0]", "the 'omni' sensor has 72 rays (indices 0 to 71), got 72"
            ) in problems(bad)
