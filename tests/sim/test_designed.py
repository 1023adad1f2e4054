"""The designed default of a scenario (apfnav.sim.designed)."""

from __future__ import annotations

import tomllib

import pytest

from apfnav.control.design import design
from apfnav.errors import ConfigError
from apfnav.scenarios import load_scenario
from apfnav.scenarios.loader import parse_scenario
from apfnav.scenarios.toml_writer import dump_toml
from apfnav.sim.controllers import potential_config
from apfnav.sim.designed import design_warnings, scenario_design, scenario_profiles


def _with(name: str, **sensor) -> object:
    data = tomllib.loads(load_scenario(name).to_toml())
    data["sensor"].update(sensor)
    return parse_scenario(dump_toml(data), "x.toml")


def test_a_scenario_without_a_table_runs_the_design_for_its_vehicle_and_sensor():
    sc = load_scenario("vertical-3d")
    vehicle, sensor = scenario_profiles(sc)
    assert vehicle.turn_radius == pytest.approx(20.79, abs=0.05) and not vehicle.can_stop
    assert sensor.range == 30.0 and len(sensor.beams_deg) == 3
    assert potential_config(sc) == design(vehicle, sensor).config
    assert scenario_design(sc) is scenario_design(load_scenario("horizontal-3d"))  # cached


def test_a_dead_forward_beam_is_designed_for_and_warned_about_before_the_run():
    sc = _with("vertical-3d", dead_beams=[0])
    _, sensor = scenario_profiles(sc)
    assert len(sensor.beams_deg) == 2 and not sensor.looks_ahead
    text = " ".join(w for _, w in design_warnings([sc]))
    assert "nothing looks ahead at cruise depth" in text
    assert design_warnings([load_scenario("deadlock-2d")]) == []  # the point robot: none
    with pytest.raises(ConfigError, match="every beam is dead"):
        scenario_profiles(_with("vertical-3d", dead_beams=[0, 1, 2]))
    where = design_warnings([_with("vertical-3d", dead_beams=[0, 1, 2])])
    assert len(where) == 1 and "no design" in where[0][1]


def test_warnings_name_the_first_scenario_of_each_vehicle_and_sensor_once():
    both = [load_scenario("vertical-3d"), load_scenario("horizontal-3d")]
    out = design_warnings(both)
    assert out and all(w.startswith("vertical-3d (and 1 more") for w, _ in out)


def test_the_design_reads_the_sensors_false_echoes_and_a_fault_variant_designs_for_them():
    from apfnav.sim.navigation import with_faults

    sc = _with("vertical-3d", false_rate=0.01)
    assert scenario_profiles(sc)[1].false_rate == pytest.approx(0.01)
    assert potential_config(sc).confirm_hits == 2
    clean = load_scenario("vertical-3d")
    assert potential_config(clean).confirm_hits == 1
    faulted = with_faults.build(clean, {"false_rate": 0.01})
    assert faulted.controller.config.confirm_hits == 2  # designed for the faulty sonar
    assert with_faults.build(clean, {"dropout": 0.3}).controller.config.confirm_hits == 1
