"""Loading scenarios: TOML text, files, built-in names; errors name the file."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from apfnav.errors import ScenarioError
from apfnav.scenarios import (
    Scenario,
    builtin_scenarios,
    load_scenario,
    parse_scenario,
    validate_files,
)

world = pytest.importorskip("apfnav.sim.world")

BUILTINS = ("deadlock-2d", "horizontal-3d", "vertical-3d")

GOOD = """\
name = "ridge"
description = "one line"
dimension = 3
dt = 0.05
duration = 600

[start]
position = [0.0, 0.0, -40.0]
heading_deg = 0.0

[goal]
position = [150.0, 0.0, -40.0]
radius = 3.0

[vehicle]
model = "auv"
speed = 1.5
radius = 0.5

[sensor]
model = "beams"
range = 30.0
noise_std = 0.0
dropout = 0.0

[[sensor.beams]]
azimuth_deg = 0.0
elevation_deg = 0.0

[[obstacles]]
type = "sphere"
center = [75.0, 0.0, -40.0]
radius = 6.0
"""


def write(tmp_path: Path, text: str, name: str = "ridge.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


# ---------------------------------------------------------------------------- text


def test_parse_the_schema_example():
    s = parse_scenario(GOOD, "ridge.toml")
    assert isinstance(s, Scenario)
    assert s.name == "ridge" and s.dimension == 3
    assert len(s.sensor.beams) == 1
    np.testing.assert_array_equal(s.goal_position, [150.0, 0.0, -40.0])
    assert s.build_world().signed_distance(s.start_position[None, :])[0] == pytest.approx(69.0)


def test_toml_syntax_error_names_file_and_line():
    bad = GOOD.replace('model = "auv"', 'model = "auv', 1)
    line = bad.splitlines().index('model = "auv') + 1
    with pytest.raises(ScenarioError) as info:
        parse_scenario(bad, "ridge.toml")
    err = info.value
    assert err.line == line
    assert str(err).startswith(f"ridge.toml: line {line}, column ")
    assert "invalid TOML syntax" in str(err)
    assert len(err.problems) == 1


def test_toml_syntax_error_at_end_of_document():
    with pytest.raises(ScenarioError, match=r"x\.toml: line 2, column .*invalid TOML") as info:
        parse_scenario('name = "a"\n[start', "x.toml")
    assert info.value.line == 2


def test_invalid_scenario_in_a_file_names_the_file(tmp_path):
    path = write(tmp_path, GOOD.replace("radius = 6.0", 'radius = "big"'))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value).startswith(f"{path}: obstacles[0].radius: expected a number")
    assert info.value.source == str(path)


def test_typo_in_a_key_is_named(tmp_path):
    path = write(tmp_path, GOOD.replace("radius = 6.0", "radious = 6.0"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(str(path))
    assert "obstacles[0].radious: unknown key 'radious'" in str(info.value)
    assert "did you mean 'radius'" in str(info.value)


def test_typo_in_a_table_name_is_named():
    with pytest.raises(ScenarioError) as info:
        parse_scenario(GOOD.replace("[vehicle]", "[vehiclee]"), "ridge.toml")
    fields = [f for f, _ in info.value.problems]
    assert "vehiclee" in fields and "vehicle" in fields
    assert "ridge.toml: vehiclee: unknown top-level key 'vehiclee'" in str(info.value)


def test_typo_in_a_beam_key_is_named():
    with pytest.raises(ScenarioError) as info:
        parse_scenario(GOOD.replace("elevation_deg = 0.0", "elevaton_deg = 0.0"), "r.toml")
    assert "sensor.beams[0].elevaton_deg" in dict(info.value.problems)


def test_start_inside_an_obstacle_fails(tmp_path):
    path = write(tmp_path, GOOD.replace("center = [75.0, 0.0, -40.0]", "center = [2, 0, -40]"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    problems = dict(info.value.problems)
    assert "inside obstacles[0] (sphere)" in problems["start.position"]


# ---------------------------------------------------------------------------- files


def test_load_by_path_str_and_path(tmp_path):
    path = write(tmp_path, GOOD)
    a = load_scenario(path)
    b = load_scenario(str(path))
    assert a == b
    assert a.scenario_hash() == parse_scenario(GOOD).scenario_hash()


def test_missing_file_is_named(tmp_path):
    path = tmp_path / "nope.toml"
    with pytest.raises(ScenarioError, match="nope.toml: scenario file not found"):
        load_scenario(path)
    with pytest.raises(ScenarioError, match="nope.toml: scenario file not found"):
        load_scenario(str(path))


def test_directory_is_rejected(tmp_path):
    with pytest.raises(ScenarioError, match="is a directory"):
        load_scenario(tmp_path)


def test_non_utf8_file(tmp_path):
    path = tmp_path / "latin.toml"
    path.write_bytes(b'name = "caf\xe9"\n')
    with pytest.raises(ScenarioError, match="latin.toml: not UTF-8"):
        load_scenario(path)


def test_utf8_bom_is_accepted(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + GOOD.encode())
    assert load_scenario(path).name == "ridge"


def test_unknown_name_lists_the_builtins():
    with pytest.raises(ScenarioError) as info:
        load_scenario("vertical3d")
    text = str(info.value)
    for name in BUILTINS:
        assert name in text
    assert "vertical3d" in text


def test_wrong_argument_type():
    with pytest.raises(TypeError):
        load_scenario(42)  # type: ignore[arg-type]


def test_validate_files(tmp_path):
    good = write(tmp_path, GOOD, "good.toml")
    bad = write(tmp_path, GOOD.replace("dt = 0.05", "dt = -1"), "bad.toml")
    missing = tmp_path / "missing.toml"
    out = validate_files([good, bad, missing, "deadlock-2d"])
    assert [name for name, _ in out] == [str(good), str(bad), str(missing), "deadlock-2d"]
    assert out[0][1] == [] and out[3][1] == []
    assert out[1][1] == [("dt", "must be > 0, got -1 — dynamics step, s, > 0")]
    assert "not found" in out[2][1][0][1]


# ---------------------------------------------------------------------------- builtins


def test_builtin_index():
    index = builtin_scenarios()
    assert tuple(index) == BUILTINS
    assert list(index) == sorted(index)
    for description in index.values():
        assert description and "\n" not in description


@pytest.mark.parametrize("name", BUILTINS)
def test_builtins_load_and_build(name):
    s = load_scenario(name)
    assert s.name == name
    assert s.description == builtin_scenarios()[name]
    built = s.build_world()
    assert built.dimension == s.dimension
    assert built.signed_distance(s.start_position[None, :])[0] >= s.vehicle.radius
    assert built.signed_distance(s.goal_position[None, :])[0] > 0
    # the straight line from start to goal is blocked (or, in 2D, squeezed through a gap
    # narrower than the vehicle's sensing scale): there is something to avoid
    line = np.linspace(s.start_position, s.goal_position, 2001)
    assert np.min(built.signed_distance(line)) < s.vehicle.radius * 2
    assert s.to_toml_dict()["name"] == name
    assert parse_scenario(s.to_toml()) == s


def test_builtin_files_are_package_data():
    folder = resources.files("apfnav.scenarios").joinpath("builtin")
    names = sorted(p.name for p in folder.iterdir() if p.name.endswith(".toml"))
    assert names == [f"{n}.toml" for n in BUILTINS]
    for n in BUILTINS:
        data = tomllib.loads(folder.joinpath(f"{n}.toml").read_text(encoding="utf-8"))
        assert data["name"] == n  # file stem == name field


def test_deadlock_2d_matches_the_brief():
    s = load_scenario("deadlock-2d")
    assert (s.dimension, s.dt, s.duration) == (2, 0.1, 200.0)
    assert (s.vehicle.model, s.vehicle.speed, s.vehicle.radius) == ("point", 1.0, 0.3)
    assert (s.sensor.model, s.sensor.range, s.sensor.rays) == ("omni", 8.0, 72)
    upper, lower = s.obstacles
    assert upper.type == lower.type == "circle" and upper.radius == lower.radius
    # placed exactly symmetrically about the start-goal line (y = 0)
    assert upper.center[0] == lower.center[0] and upper.center[1] == -lower.center[1] > 0
    assert s.start.position[1] == s.goal.position[1] == 0.0


@pytest.mark.parametrize("name", ["vertical-3d", "horizontal-3d"])
def test_3d_builtins_share_vehicle_sensor_and_seabed(name):
    s = load_scenario(name)
    assert (s.dimension, s.dt, s.duration) == (3, 0.05, 600.0)
    assert (s.vehicle.model, s.vehicle.speed, s.vehicle.radius) == ("auv", 1.5, 0.5)
    assert (s.sensor.model, s.sensor.range) == ("beams", 30.0)
    assert len(s.sensor.beams) == 3
    np.testing.assert_array_equal(s.start_position, [0, 0, -40])
    np.testing.assert_array_equal(s.goal_position, [200, 0, -40])
    seabed = s.obstacles[0]
    assert seabed.type == "heightfield"
    assert seabed.extent == ((-50.0, 250.0), (-100.0, 100.0))
    heights = {h for row in seabed.heights for h in row}
    assert min(heights) == -60.0
    if name == "vertical-3d":  # the ridge is part of the seabed, its crest above cruise
        assert max(heights) == -35.0 and len(s.obstacles) == 1
    else:  # flat seabed and a pillar to the surface
        assert heights == {-60.0} and s.obstacles[1].type == "cylinder"
    # both use the same controller parameter set
    assert s.controller == load_scenario("vertical-3d").controller


def test_builtin_hashes_differ_and_are_stable():
    hashes = {n: load_scenario(n).scenario_hash() for n in BUILTINS}
    assert len(set(hashes.values())) == len(BUILTINS)
    assert hashes == {n: load_scenario(n).scenario_hash() for n in BUILTINS}


def test_missing_pydantic_names_the_extra():
    code = (
        "import sys\n"
        "sys.modules['pydantic'] = None\n"
        "try:\n"
        "    import apfnav.scenarios\n"
        "except ImportError as e:\n"
        "    print(type(e).__name__, e)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.startswith("MissingExtraError")
    assert "'.[sim]'" in out.stdout
