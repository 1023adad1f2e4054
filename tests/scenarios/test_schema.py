"""The scenario schema: every obstacle type builds, every rule names its field."""

from __future__ import annotations

import contextlib
import copy
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from apfnav.errors import ApfnavError, ScenarioError
from apfnav.scenarios import Scenario, parse_scenario
from apfnav.scenarios.schema import DEFAULT_BEAMS, OBSTACLE_TYPES

world = pytest.importorskip("apfnav.sim.world")

SOURCE = "test.toml"
DOCS = Path(__file__).resolve().parents[2] / "docs" / "scenario-format.md"


def base(dimension: int = 3) -> dict:
    """A valid scenario without obstacles."""
    if dimension == 3:
        return {
            "name": "t3",
            "dimension": 3,
            "dt": 0.05,
            "duration": 60,
            "start": {"position": [0, 0, -40]},
            "goal": {"position": [100, 0, -40], "radius": 3},
            "vehicle": {"model": "auv", "speed": 1.5, "radius": 0.5},
            "sensor": {"model": "beams", "range": 30},
        }
    return {
        "name": "t2",
        "dimension": 2,
        "dt": 0.1,
        "duration": 60,
        "start": {"position": [0, 0]},
        "goal": {"position": [40, 0], "radius": 1},
        "vehicle": {"model": "point", "speed": 1.0, "radius": 0.3},
        "sensor": {"model": "omni", "range": 8, "rays": 72},
    }


_STEP = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


def updated(data: dict, changes: dict) -> dict:
    """A deep copy of ``data`` with ``{"a.b[0].c": value}`` set (value ``...`` deletes)."""
    out = copy.deepcopy(data)
    for path, value in changes.items():
        steps = [int(i) if i else k for k, i in _STEP.findall(path)]
        node = out
        for step in steps[:-1]:
            node = node[step]
        if value is ...:
            del node[steps[-1]]
        else:
            node[steps[-1]] = value
    return out


def problems_of(data: dict) -> tuple[ScenarioError, dict[str, str]]:
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(data, SOURCE)
    err = info.value
    return err, dict(err.problems)


# ---------------------------------------------------------------------------- obstacles

OBSTACLES = [
    (3, {"type": "sphere", "center": [50, 0, -40], "radius": 6}, "Sphere"),
    (3, {"type": "box", "min": [45, -5, -60], "max": [55, 5, -30]}, "Box"),
    (3, {"type": "obox", "center": [50, 0, -40], "size": [4, 20, 10], "yaw_deg": 30}, "OBox"),
    (
        3,
        {"type": "cylinder", "center": [50, -3], "radius": 8, "z_min": -60, "z_max": 0},
        "Cylinder",
    ),
    (
        3,
        {
            "type": "prism",
            "vertices": [[45, -5], [55, -5], [55, 5], [50, 8], [45, 5]],
            "z_min": -60,
            "z_max": -35,
        },
        "Prism",
    ),
    (
        3,
        {
            "type": "heightfield",
            "origin": [-10, -20],
            "spacing": 10,
            "heights": [[-60, -61, -60], [-59, -60, -58], [-60, -60, -60]],
        },
        "Heightfield",
    ),
    (3, {"type": "point", "position": [50, 0, -40]}, "Point"),
    (2, {"type": "point", "position": [20, 0], "radius": 0.5}, "Point"),
    (2, {"type": "circle", "center": [20, 0], "radius": 3}, "Circle"),
    (2, {"type": "polygon", "vertices": [[18, -2], [22, -2], [22, 2], [18, 2]]}, "Polygon"),
]


@pytest.mark.parametrize(
    ("dimension", "obstacle", "cls_name"), OBSTACLES, ids=[o[1]["type"] for o in OBSTACLES]
)
def test_every_obstacle_type_parses_and_builds(dimension, obstacle, cls_name):
    scenario = Scenario.from_dict(updated(base(dimension), {"obstacles": [obstacle]}), SOURCE)
    built = scenario.build_world()
    assert isinstance(built, world.World)
    assert built.dimension == dimension
    assert len(built.obstacles) == 1
    assert type(built.obstacles[0]).__name__ == cls_name
    d = built.signed_distance(scenario.start_position[None, :])
    assert d.shape == (1,)
    assert d[0] >= scenario.vehicle.radius


def test_all_obstacle_types_are_covered():
    assert {o[1]["type"] for o in OBSTACLES} == set(OBSTACLE_TYPES)


def test_obox_yaw_is_degrees_in_file_radians_in_world():
    ob = {"type": "obox", "center": [50, 0, -40], "size": [4, 20, 10], "yaw_deg": 90}
    scenario = Scenario.from_dict(updated(base(), {"obstacles": [ob]}))
    assert scenario.obstacles[0].yaw == pytest.approx(math.pi / 2)
    assert scenario.build_world().obstacles[0].yaw == pytest.approx(math.pi / 2)


def test_built_values_are_numpy_and_match_the_file():
    hf = OBSTACLES[5][1]
    scenario = Scenario.from_dict(updated(base(), {"obstacles": [hf]}))
    built = scenario.build_world().obstacles[0]
    assert isinstance(built.heights, np.ndarray)
    np.testing.assert_array_equal(built.heights, np.array(hf["heights"], dtype=float))
    np.testing.assert_array_equal(built.origin, [-10.0, -20.0])
    assert built.spacing == 10.0


def test_empty_world_builds():
    scenario = Scenario.from_dict(base())
    assert len(scenario.build_world().obstacles) == 0


# ---------------------------------------------------------------------------- rules

WALL = {"type": "box", "min": [45, -5, -60], "max": [55, 5, -30]}
HF = {"type": "heightfield", "origin": [0, 0], "spacing": 10, "heights": [[-60, -60], [-60, -60]]}

RULES = [
    # (dimension, changes, field, fragment of the message)
    (
        3,
        {"obstacles": [{"type": "sphere", "center": [50, 0, -40], "radius": 0}]},
        "obstacles[0].radius",
        "> 0",
    ),
    (
        2,
        {"obstacles": [{"type": "circle", "center": [20, 0], "radius": -1}]},
        "obstacles[0].radius",
        "> 0",
    ),
    (3, {"obstacles": [updated(HF, {"spacing": 0})]}, "obstacles[0].spacing", "> 0"),
    (3, {"sensor.range": 0}, "sensor.range", "> 0"),
    (3, {"vehicle.speed": -1.5}, "vehicle.speed", "> 0"),
    (3, {"vehicle.radius": 0}, "vehicle.radius", "> 0"),
    (3, {"goal.radius": 0}, "goal.radius", "> 0"),
    (3, {"dt": 0}, "dt", "> 0"),
    (3, {"dt": -0.1}, "dt", "> 0"),
    (3, {"duration": 0}, "duration", "> 0"),
    (3, {"dt": 1.0, "duration": 0.5, "controller_rate": 1}, "duration", ">= dt"),
    (3, {"controller_rate": 0}, "controller_rate", "> 0"),
    (3, {"controller_rate": 100}, "controller_rate", ">= dt"),
    (3, {"dimension": 4}, "dimension", "2 or 3"),
    (3, {"name": ""}, "name", "empty"),
    (3, {"description": "two\nlines"}, "description", "single line"),
    (
        3,
        {"obstacles": [{"type": "box", "min": [45, -5, -60], "max": [55, -5, -30]}]},
        "obstacles[0].max",
        "max.y",
    ),
    (
        3,
        {"obstacles": [{"type": "box", "min": [45, -5, -60], "max": [44, 5, -30]}]},
        "obstacles[0].max",
        "max.x",
    ),
    (
        3,
        {
            "obstacles": [
                {"type": "cylinder", "center": [50, 0], "radius": 2, "z_min": 0, "z_max": 0}
            ]
        },
        "obstacles[0].z_max",
        "z_min",
    ),
    (
        3,
        {
            "obstacles": [
                {
                    "type": "prism",
                    "vertices": [[0, 50], [1, 50], [0, 51]],
                    "z_min": -10,
                    "z_max": -20,
                }
            ]
        },
        "obstacles[0].z_max",
        "z_min",
    ),
    (
        3,
        {"obstacles": [{"type": "obox", "center": [50, 0, -40], "size": [4, -1, 10]}]},
        "obstacles[0].size[1]",
        "> 0",
    ),
    (
        2,
        {"obstacles": [{"type": "polygon", "vertices": [[10, 5], [12, 5]]}]},
        "obstacles[0].vertices",
        "at least 3",
    ),
    (
        2,
        {"obstacles": [{"type": "polygon", "vertices": [[10, 5], [14, 7], [14, 5], [10, 8]]}]},
        "obstacles[0].vertices",
        "self-intersecting",
    ),
    (
        2,
        {"obstacles": [{"type": "polygon", "vertices": [[10, 5], [11, 5], [12, 5]]}]},
        "obstacles[0].vertices",
        "zero area",
    ),
    (
        2,
        {"obstacles": [{"type": "polygon", "vertices": [[10, 5], [12, 5, 0], [12, 7]]}]},
        "obstacles[0].vertices[1]",
        "2 numbers",
    ),
    (
        3,
        {"obstacles": [updated(HF, {"heights": [[-60, -60], [-60]]})]},
        "obstacles[0].heights[1]",
        "ragged",
    ),
    (
        3,
        {"obstacles": [updated(HF, {"heights": [[-60, -60]]})]},
        "obstacles[0].heights",
        "at least 2 rows",
    ),
    (3, {"start.position": [0, 0]}, "start.position", "expected 3 numbers"),
    (3, {"goal.position": [100, 0, -40, 1]}, "goal.position", "expected 3 numbers"),
    (2, {"start.position": [0, 0, 0]}, "start.position", "expected 2 numbers"),
    (
        2,
        {"obstacles": [{"type": "point", "position": [20, 0, 0]}]},
        "obstacles[0].position",
        "expected 2 numbers",
    ),
    (
        3,
        {"obstacles": [{"type": "sphere", "center": [50, 0], "radius": 1}]},
        "obstacles[0].center",
        "expected 3 numbers",
    ),
    (
        3,
        {
            "obstacles": [
                {"type": "cylinder", "center": [50, 0, 0], "radius": 1, "z_min": -1, "z_max": 1}
            ]
        },
        "obstacles[0].center",
        "expected 2 numbers",
    ),
    (
        3,
        {"obstacles": [{"type": "circle", "center": [20, 0], "radius": 3}]},
        "obstacles[0].type",
        "2D only",
    ),
    (
        3,
        {"obstacles": [{"type": "polygon", "vertices": [[0, 9], [1, 9], [1, 10]]}]},
        "obstacles[0].type",
        "2D only",
    ),
    (
        2,
        {"obstacles": [{"type": "sphere", "center": [20, 0, 0], "radius": 3}]},
        "obstacles[0].type",
        "3D only",
    ),
    (
        2,
        {"obstacles": [{"type": "box", "min": [0, 5, 0], "max": [1, 6, 1]}]},
        "obstacles[0].type",
        "3D only",
    ),
    (2, {"obstacles": [HF]}, "obstacles[0].type", "3D only"),
    (2, {"vehicle.model": "auv"}, "vehicle.model", "3D only"),
    (3, {"vehicle.model": "unicycle"}, "vehicle.model", "2D only"),
    (2, {"sensor": {"model": "beams", "range": 8}}, "sensor.model", "3D only"),
    (3, {"sensor": {"model": "lidar", "range": 8}}, "sensor.model", "2D only"),
    (3, {"vehicle.model": "car"}, "vehicle.model", '"auv", "point", "unicycle"'),
    (3, {"sensor.dropout": 1.5}, "sensor.dropout", "<= 1"),
    (3, {"sensor.false_rate": -0.1}, "sensor.false_rate", ">= 0"),
    (3, {"sensor.noise_std": -1}, "sensor.noise_std", ">= 0"),
    (2, {"sensor": {"model": "lidar", "range": 8, "fov_deg": 400}}, "sensor.fov_deg", "<= 360"),
    (2, {"sensor.fov_deg": 180}, "sensor.fov_deg", "only a lidar"),
    (2, {"sensor.rays": 0}, "sensor.rays", ">= 1"),
    (3, {"sensor.rays": 16}, "sensor.rays", "only omni and lidar"),
    (3, {"sensor.beams": []}, "sensor.beams", "at least one beam"),
    (
        3,
        {"sensor.beams": [{"azimuth_deg": 0, "elevation_deg": 100}]},
        "sensor.beams[0].elevation_deg",
        "<= 90",
    ),
    (
        3,
        {"sensor.beams": [{"azimuth_deg": 0}, {"azimuth_deg": 10, "cone_width_deg": -5}]},
        "sensor.beams[1].cone_width_deg",
        ">= 0",
    ),
    (3, {"sensor.beams": [{"azimuth_deg": 0, "rays": 0}]}, "sensor.beams[0].rays", ">= 1"),
    (3, {"sensor.beams": [{"elevation_deg": 0}]}, "sensor.beams[0].azimuth_deg", "missing"),
    (2, {"sensor.beams": [{"azimuth_deg": 0}]}, "sensor.beams", "only a beams sensor"),
    (2, {"vehicle.current": [0.1, 0, 0]}, "vehicle.current", "only the auv"),
    (3, {"vehicle.current": [0.1, 0]}, "vehicle.current", "expected 3 numbers"),
    (3, {"vehicle.fin_max_deg": 120}, "vehicle.fin_max_deg", "<= 90"),
    (2, {"vehicle.fin_max_deg": 20}, "vehicle.fin_max_deg", "only the auv"),
    (3, {"goal.position": [1, 0, -40]}, "goal.position", "already within goal.radius"),
    (
        3,
        {"obstacles": [{"type": "sphere", "center": [0, 0, -40], "radius": 6}]},
        "start.position",
        "inside obstacles[0]",
    ),
    (
        3,
        {"obstacles": [{"type": "sphere", "center": [0, 0, -46.2], "radius": 6}]},
        "start.position",
        "too close to obstacles[0]",
    ),
    (
        3,
        {"obstacles": [WALL, {"type": "sphere", "center": [100, 0, -40], "radius": 1}]},
        "goal.position",
        "inside obstacles[1]",
    ),
    (
        3,
        {
            "obstacles": [
                {
                    "type": "heightfield",
                    "origin": [-10, -10],
                    "spacing": 10,
                    "heights": [[-30, -30], [-30, -30]],
                }
            ]
        },
        "start.position",
        "inside",
    ),
    (
        3,
        {"obstacles": [{"type": "spehre", "center": [0, 0, 0], "radius": 1}]},
        "obstacles[0].type",
        "unknown obstacle type 'spehre'",
    ),
    (3, {"obstacles": [{"center": [0, 0, 0], "radius": 1}]}, "obstacles[0].type", "missing"),
    (3, {"obstacles": [5]}, "obstacles[0]", "expected a table"),
    (3, {"start": ...}, "start", "required table [start] is missing"),
    (3, {"vehicle.speed": ...}, "vehicle.speed", "missing"),
]


def _rule_id(rule) -> str:
    return f"{rule[2]}:{rule[3]}"


@pytest.mark.parametrize(
    ("dimension", "changes", "field", "fragment"), RULES, ids=[_rule_id(r) for r in RULES]
)
def test_each_rule_names_the_field(dimension, changes, field, fragment):
    err, problems = problems_of(updated(base(dimension), changes))
    assert field in problems, err.problems
    assert fragment in problems[field]
    text = str(err)
    assert SOURCE in text
    assert f"{field}: " in text


def test_unknown_key_is_named_with_a_suggestion():
    data = updated(
        base(), {"obstacles": [{"type": "sphere", "center": [50, 0, -40], "radious": 6}]}
    )
    err, problems = problems_of(data)
    assert "obstacles[0].radious" in problems
    msg = problems["obstacles[0].radious"]
    assert "did you mean 'radius'" in msg
    assert "radius" in msg and "center" in msg  # the valid keys
    assert "obstacles[0].radius" in problems  # and the real key is missing


def test_unknown_top_level_key_is_named():
    data = base()
    data["vehiclee"] = data.pop("vehicle")
    _, problems = problems_of(data)
    assert "did you mean 'vehicle'" in problems["vehiclee"]
    assert "vehicle" in problems  # missing


def test_unknown_key_in_a_table_is_named():
    _, problems = problems_of(updated(base(), {"sensor.nosie_std": 0.1}))
    assert "did you mean 'noise_std'" in problems["sensor.nosie_std"]
    assert "[sensor]" in problems["sensor.nosie_std"]


@pytest.mark.parametrize(
    ("changes", "field", "expected"),
    [
        (
            {"obstacles": [{"type": "sphere", "center": [50, 0, -40], "radius": "big"}]},
            "obstacles[0].radius",
            "expected a number, got string 'big'",
        ),
        ({"dt": True}, "dt", "expected a number, got boolean true"),
        ({"dimension": 3.0}, "dimension", "expected an integer, got float 3.0"),
        ({"start.position": [0, "a", -40]}, "start.position[1]", "expected a number"),
        ({"start.position": 5}, "start.position", "expected an array of numbers"),
        ({"vehicle": "auv"}, "vehicle", "expected a table"),
        ({"sensor.model": 3}, "sensor.model", "expected one of"),
        ({"name": 7}, "name", "expected a string, got integer 7"),
        ({"dt": float("nan")}, "dt", "finite"),
    ],
    ids=lambda v: v if isinstance(v, str) else None,
)
def test_wrong_type_names_field_and_expected_type(changes, field, expected):
    err, problems = problems_of(updated(base(), changes))
    assert field in problems, err.problems
    assert expected in problems[field]


def test_ints_are_accepted_for_floats():
    scenario = Scenario.from_dict(updated(base(), {"dt": 1, "duration": 600, "controller_rate": 1}))
    assert isinstance(scenario.dt, float) and scenario.dt == 1.0
    assert all(isinstance(x, float) for x in scenario.start.position)


def test_several_problems_make_one_message_with_one_line_each():
    data = updated(
        base(),
        {
            "dt": -1,
            "sensor.range": 0,
            "obstacles": [
                {"type": "sphere", "center": [50, 0, -40], "radius": "big"},
                {"type": "box", "min": [0, 0, 0], "max": [0, 1, 1]},
            ],
        },
    )
    err, problems = problems_of(data)
    assert set(problems) >= {"dt", "sensor.range", "obstacles[0].radius", "obstacles[1].max"}
    lines = str(err).splitlines()
    assert len(lines) == 1 + len(err.problems)
    assert all(SOURCE in line for line in lines)
    assert all(isinstance(p, tuple) and len(p) == 2 for p in err.problems)
    assert err.source == SOURCE


def test_scenario_error_is_a_value_error():
    with pytest.raises(ValueError):
        Scenario.from_dict(updated(base(), {"dt": 0}))
    assert issubclass(ScenarioError, ApfnavError)


def test_non_table_input():
    with pytest.raises(ScenarioError, match="expected a table"):
        Scenario.from_dict([1, 2], SOURCE)


def test_start_clearance_uses_the_vehicle_radius():
    sphere = {"type": "sphere", "center": [0, 0, -47], "radius": 6}  # 1 m from the start
    ok = updated(base(), {"obstacles": [sphere], "vehicle.radius": 0.9})
    Scenario.from_dict(ok)
    _, problems = problems_of(updated(ok, {"vehicle.radius": 1.1}))
    assert "clearance 1 m" in problems["start.position"]


def test_polygon_may_repeat_its_first_vertex():
    square = [[18, -2], [22, -2], [22, 2], [18, 2], [18, -2]]
    s = Scenario.from_dict(
        updated(base(2), {"obstacles": [{"type": "polygon", "vertices": square}]})
    )
    assert len(s.build_world().obstacles[0].vertices) == 4


# ---------------------------------------------------------------------------- overrides


def test_controller_overrides_are_validated_against_controller_config():
    config = pytest.importorskip("apfnav.control.controller").ControllerConfig
    scenario = Scenario.from_dict(updated(base(), {"controller": {"w_o": 0.1, "capacity": 32}}))
    assert scenario.controller_overrides() == {"w_o": 0.1, "capacity": 32}
    built = scenario.controller_config()
    assert isinstance(built, config)
    assert built.w_o == 0.1


@pytest.mark.parametrize("name", ["vertical-3d", "horizontal-3d", "deadlock-2d"])
def test_controller_config_is_the_one_the_simulator_uses(name):
    from apfnav.scenarios import load_scenario
    from apfnav.sim.simulate import make_controller

    scenario = load_scenario(name)
    built = scenario.controller_config()
    assert built == make_controller("potential", scenario).config
    assert built.sensor_range == scenario.sensor.range
    if scenario.vehicle.model == "auv":  # designed from the vehicle, not the defaults
        assert built.sensor_range == 30.0
        # R + L of the identified REMUS (20.8 m turning radius, 2.5 m lag run)
        assert built.reaction_distance == pytest.approx(23.3, abs=0.1)
    assert scenario.controller_config({"w_o": 0.7}).w_o == 0.7


def test_unknown_controller_key_lists_the_valid_ones():
    config = pytest.importorskip("apfnav.control.controller").ControllerConfig
    _, problems = problems_of(updated(base(), {"controller": {"w_oo": 0.1}}))
    msg = problems["controller.w_oo"]
    assert "did you mean 'w_o'" in msg
    for key in config.file_keys():
        assert key in msg


def test_bad_controller_value_carries_the_config_error():
    pytest.importorskip("apfnav.control.controller")
    err, problems = problems_of(updated(base(), {"controller": {"w_o": -1, "capacity": 0}}))
    assert "controller.w_o" in problems and "controller.capacity" in problems
    assert "expected" in problems["controller.w_o"]
    assert f"{SOURCE}: controller.w_o: " in str(err)


def test_unknown_sequential_key_lists_the_file_keys():
    module = pytest.importorskip("apfnav.baselines.sequential")
    _, problems = problems_of(updated(base(), {"sequential": {"bogus_key": 1}}))
    msg = problems["sequential.bogus_key"]
    for name in module.SequentialConfig.file_keys():
        assert name in msg
    # angles are degrees in files: the radian name is unknown and the _deg one suggested
    _, problems = problems_of(updated(base(), {"sequential": {"turn_angle": 0.5}}))
    assert "did you mean 'turn_angle_deg'" in problems["sequential.turn_angle"]


def test_bad_sequential_value_carries_the_config_error():
    pytest.importorskip("apfnav.baselines.sequential")
    err, problems = problems_of(updated(base(), {"sequential": {"up_time": -1}}))
    assert "expected" in problems["sequential.up_time"]
    assert f"{SOURCE}: sequential.up_time: " in str(err)


def test_sequential_overrides_are_radians():
    module = pytest.importorskip("apfnav.baselines.sequential")
    table = {"turn_angle_deg": 20, "up_time": 30}
    scenario = Scenario.from_dict(updated(base(), {"sequential": table}))
    assert scenario.sequential == table  # the file's table, as written
    kwargs = scenario.sequential_overrides()
    assert kwargs == {"turn_angle": pytest.approx(math.radians(20)), "up_time": 30}
    config = scenario.sequential_config()
    assert isinstance(config, module.SequentialConfig)
    assert config == module.SequentialConfig(**kwargs)
    assert Scenario.from_dict(base()).sequential_config() == module.SequentialConfig()


def test_empty_overrides_need_no_config_module():
    scenario = Scenario.from_dict(base())
    assert scenario.controller_overrides() == {}
    assert scenario.sequential_overrides() == {}


def test_override_arrays_become_tuples():
    # schema level only: a free-form table keeps its values, arrays frozen as tuples
    from apfnav.scenarios.schema import _freeze

    assert _freeze({"a": [1, [2, 3]]}) == {"a": (1, (2, 3))}


# ---------------------------------------------------------------------------- model


def test_model_is_frozen():
    scenario = Scenario.from_dict(base())
    with pytest.raises(ValidationError):
        scenario.dt = 1.0  # type: ignore[misc]
    with pytest.raises(ValidationError):
        scenario.vehicle.speed = 2.0  # type: ignore[misc]


def test_positions_are_numpy_arrays():
    scenario = Scenario.from_dict(base())
    assert isinstance(scenario.start_position, np.ndarray)
    np.testing.assert_array_equal(scenario.start_position, [0.0, 0.0, -40.0])
    np.testing.assert_array_equal(scenario.goal_position, [100.0, 0.0, -40.0])
    scenario.start_position[0] = 99.0  # a copy: the model is untouched
    assert scenario.start.position[0] == 0.0


def test_degrees_become_radians():
    data = updated(base(), {"start.heading_deg": 90, "vehicle.fin_max_deg": 30})
    scenario = Scenario.from_dict(data)
    assert scenario.heading == pytest.approx(math.pi / 2)
    assert scenario.vehicle.fin_max == pytest.approx(math.pi / 6)
    assert scenario.sensor.beams[1].elevation == pytest.approx(math.radians(-30))
    lidar = Scenario.from_dict(updated(base(2), {"sensor": {"model": "lidar", "range": 8}}))
    assert lidar.sensor.fov == pytest.approx(math.radians(270))


def test_defaults():
    scenario = Scenario.from_dict(base())
    assert scenario.sensor.beams == DEFAULT_BEAMS
    assert len(DEFAULT_BEAMS) == 3
    front, left, right = DEFAULT_BEAMS
    assert (front.azimuth_deg, front.elevation_deg) == (0.0, 0.0)
    assert left.azimuth_deg == -right.azimuth_deg > 0
    assert left.elevation_deg == right.elevation_deg < 0
    # one definition of the paper's three beams: the simulator's and the design's
    from apfnav.control.profiles import PAPER_BEAMS_DEG
    assert tuple((b.azimuth_deg, b.elevation_deg) for b in DEFAULT_BEAMS) == PAPER_BEAMS_DEG
    assert scenario.controller_rate == 10.0
    assert scenario.sensor.fov_deg == 270.0
    assert scenario.description == ""
    np.testing.assert_array_equal(scenario.vehicle.current_vector, np.zeros(3))


def test_hash_is_stable_and_canonical():
    a = Scenario.from_dict(base())
    explicit = updated(
        base(),
        {
            "dt": 0.05,
            "duration": 60.0,
            "start.heading_deg": 0,
            "sensor.beams": [b.model_dump() for b in DEFAULT_BEAMS],
        },
    )
    assert Scenario.from_dict(explicit).scenario_hash() == a.scenario_hash()
    assert Scenario.from_dict(base()).scenario_hash() == a.scenario_hash()
    assert re.fullmatch(r"[0-9a-f]{64}", a.scenario_hash())
    described = updated(base(), {"description": "another text"})
    assert Scenario.from_dict(described).scenario_hash() == a.scenario_hash()
    assert hash(a) == hash(Scenario.from_dict(base()))


@pytest.mark.parametrize(
    "changes",
    [
        {"dt": 0.04},
        {"goal.radius": 2.5},
        {"name": "other"},
        {"sensor.noise_std": 0.01},
        {"obstacles": [WALL]},
        {"start.heading_deg": 1},
    ],
    ids=str,
)
def test_hash_changes_when_a_value_changes(changes):
    a = Scenario.from_dict(base())
    assert Scenario.from_dict(updated(base(), changes)).scenario_hash() != a.scenario_hash()


def test_hash_is_the_same_in_another_process():
    text = Scenario.from_dict(updated(base(), {"obstacles": [WALL]})).to_toml()
    here = parse_scenario(text).scenario_hash()
    code = (
        "import sys; from apfnav.scenarios import parse_scenario; "
        "print(parse_scenario(sys.stdin.read()).scenario_hash())"
    )
    for seed in ("0", "12345"):
        out = subprocess.run(
            [sys.executable, "-c", code],
            input=text,
            capture_output=True,
            text=True,
            check=True,
            env={"PYTHONHASHSEED": seed, "PATH": ""},
        )
        assert out.stdout.strip() == here


@pytest.mark.parametrize("dimension", [2, 3])
def test_toml_round_trip(dimension):
    extra = (
        {"obstacles": [OBSTACLES[i][1] for i in range(6)], "vehicle.current": [0.1, 0, 0]}
        if dimension == 3
        else {"obstacles": [OBSTACLES[i][1] for i in (7, 8, 9)]}
    )
    scenario = Scenario.from_dict(updated(base(dimension), extra))
    again = parse_scenario(scenario.to_toml())
    assert again == scenario
    assert again.scenario_hash() == scenario.scenario_hash()
    d = scenario.to_toml_dict()
    assert isinstance(d["obstacles"], list)
    assert "fin_max_deg" not in d["vehicle"]  # None is left out (TOML has no null)
    assert scenario.model_dump()["dimension"] == dimension


def test_docs_cover_every_field():
    if not DOCS.exists():
        pytest.skip("docs not found (installed package)")
    text = DOCS.read_text(encoding="utf-8")
    from apfnav.scenarios import schema

    models = [
        schema.Scenario,
        schema.StartSpec,
        schema.GoalSpec,
        schema.VehicleSpec,
        schema.SensorSpec,
        schema.BeamSpec,
        *OBSTACLE_TYPES.values(),
    ]
    for model in models:
        for name in model.model_fields:
            assert f"`{name}`" in text, f"{model.__name__}.{name} is not documented"
    for tag in OBSTACLE_TYPES:
        assert f'"{tag}"' in text


# ---------------------------------------------------------------------------- fuzz

_FIELDS = [
    "name",
    "dimension",
    "dt",
    "duration",
    "controller_rate",
    "start",
    "start.position",
    "start.position[0]",
    "start.heading_deg",
    "goal.radius",
    "vehicle",
    "vehicle.model",
    "vehicle.speed",
    "vehicle.current",
    "sensor.model",
    "sensor.range",
    "sensor.rays",
    "sensor.beams",
    "obstacles",
    "obstacles[0]",
    "obstacles[0].type",
    "obstacles[0].radius",
    "obstacles[0].center",
    "obstacles[1].heights",
    "obstacles[1].heights[0]",
    "controller",
]
_VALUES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-5, 5),
    st.floats(-1e6, 1e6),
    st.sampled_from([math.nan, math.inf, -math.inf]),
    st.text(max_size=5),
    st.lists(st.integers(-3, 3), max_size=4),
    st.lists(st.lists(st.floats(-100, 0), max_size=3), max_size=3),
    st.dictionaries(st.sampled_from(["type", "radius", "x", "w_o"]), st.integers(), max_size=2),
)


@settings(max_examples=300, deadline=None)
@given(changes=st.dictionaries(st.sampled_from(_FIELDS), _VALUES, max_size=3))
def test_any_bad_input_gives_a_scenario_error_naming_fields(changes):
    data = updated(
        base(),
        {
            "obstacles": [
                {"type": "sphere", "center": [50, 0, -40], "radius": 6},
                updated(HF, {"origin": [-10, -10]}),
            ]
        },
    )
    for path, value in changes.items():
        # the path may no longer exist after an earlier change
        with contextlib.suppress(KeyError, IndexError, TypeError):
            data = updated(data, {path: ... if value is None else value})
    try:
        Scenario.from_dict(data, SOURCE)
    except ScenarioError as err:
        assert err.problems
        for field, message in err.problems:
            assert message
            assert f"{SOURCE}: {field}: {message}" in str(err) or not field


def test_auv_speed_outside_its_envelope_names_vehicle_speed():
    from apfnav.errors import ScenarioError
    from apfnav.scenarios import parse_scenario

    text = """
name = "fast"
dimension = 3
dt = 0.05
duration = 100
[start]
position = [0.0, 0.0, -40.0]
[goal]
position = [150.0, 0.0, -40.0]
[vehicle]
model = "auv"
speed = 50
[sensor]
model = "beams"
range = 30.0
"""
    with pytest.raises(ScenarioError, match=r"vehicle\.speed: speed must be within"):
        parse_scenario(text, "fast.toml")
