"""Scenario generators: deterministic, valid, start/goal clear, a free route; the route
checker on hand-made worlds."""

from __future__ import annotations

import numpy as np
import pytest

from apfnav.errors import ConfigError
from apfnav.scenarios import Scenario, load_scenario, parse_scenario
from apfnav.scenarios.generators import (
    GENERATORS,
    Generator,
    generate,
    generator_descriptions,
    has_route,
)
from apfnav.sim.world import Box, Circle, Heightfield, Polygon, Sphere, World

NAMES = sorted(GENERATORS)
SEEDS = (0, 1, 2)


@pytest.fixture(scope="module")
def generated() -> dict[tuple[str, int], Scenario]:
    return {(name, seed): GENERATORS[name](seed) for name in NAMES for seed in SEEDS}


def test_registry_has_every_family_with_descriptions():
    assert len(GENERATORS) >= 12
    descriptions = generator_descriptions()
    assert set(descriptions) == set(GENERATORS)
    for name, text in descriptions.items():
        assert text and "\n" not in text, name
        assert isinstance(GENERATORS[name], Generator)
        assert callable(GENERATORS[name])
    dims = {g.dimension for g in GENERATORS.values()}
    assert dims == {2, 3}


@pytest.mark.parametrize("name", NAMES)
def test_deterministic_per_seed(name, generated):
    again = GENERATORS[name](1)
    assert again == generated[(name, 1)]
    assert again.scenario_hash() == generated[(name, 1)].scenario_hash()
    hashes = {generated[(name, s)].scenario_hash() for s in SEEDS}
    assert len(hashes) == len(SEEDS)  # different seeds, different worlds


@pytest.mark.parametrize("name", NAMES)
def test_start_and_goal_clear_and_route_exists(name, generated):
    gen = GENERATORS[name]
    margin = gen.params["margin"].default
    for seed in SEEDS:
        s = generated[(name, seed)]
        assert s.dimension == gen.dimension
        world = s.build_world()
        r = s.vehicle.radius
        sd = world.signed_distance(np.stack([s.start_position, s.goal_position]))
        assert np.all(sd >= r + margin - 1e-9), (name, seed, sd)
        # An independent check with a finer grid than the generator's.
        d = s.dimension
        lo = np.minimum(s.start_position, s.goal_position) - 25.0
        hi = np.maximum(s.start_position, s.goal_position) + 25.0
        if d == 3:
            lo[2], hi[2] = s.start_position[2] - 0.5, s.start_position[2] + 0.5
            cell = 1.0
        else:
            lo[1], hi[1] = -20.0, 20.0
            cell = 0.2
        ok = has_route(world, s.start_position, s.goal_position, r, lo=lo, hi=hi, cell=cell)
        if not ok and d == 3:  # not at constant depth: over something, in the water column
            lo[2], hi[2] = -s.start_position[2] * 0 - 61.0, -1.0
            ok = has_route(world, s.start_position, s.goal_position, r, lo=lo, hi=hi, cell=2.0)
        assert ok, (name, seed)


@pytest.mark.parametrize("name", NAMES)
def test_vehicle_and_sensor_from_the_paper_scenarios(name, generated):
    s = generated[(name, 0)]
    base = load_scenario("vertical-3d" if s.dimension == 3 else "deadlock-2d")
    assert s.vehicle == base.vehicle
    assert s.sensor == base.sensor
    assert s.dt == base.dt
    assert s.controller_rate == base.controller_rate
    assert s.goal.radius == base.goal.radius
    cap = GENERATORS[name].params["max_duration"].default
    assert 0 < s.duration <= cap
    # a generated scenario writes back to an equal TOML scenario with the same hash
    back = parse_scenario(s.to_toml(), "roundtrip")
    assert back.scenario_hash() == s.scenario_hash()


def test_duration_scales_with_distance_and_is_capped():
    short = generate("random_circles", 0, distance=10.0)
    long = generate("random_circles", 0, distance=30.0)
    assert short.duration == pytest.approx(3.0 * 10.0 / 1.0)
    assert long.duration == pytest.approx(3.0 * 30.0)
    capped = generate("random_circles", 0, distance=100.0)
    assert capped.duration == pytest.approx(150.0)
    assert generate("symmetric_3d", 0, distance=60.0, max_duration=50.0).duration == 50.0


@pytest.mark.parametrize("name", ["symmetric_2d", "symmetric_3d"])
def test_symmetric_obstacle_exactly_on_the_line(name):
    for seed in range(6):
        s = GENERATORS[name](seed)
        assert s.start_position[1] == 0.0 and s.goal_position[1] == 0.0
        ob = s.obstacles[-1]
        if ob.type in ("circle", "sphere", "cylinder"):
            assert ob.center[1] == 0.0
            if ob.type == "sphere":
                assert ob.center[2] == s.start_position[2]
        elif ob.type == "box":
            assert ob.min[1] == -ob.max[1]
        else:  # a polygon symmetric about y = 0
            ys = sorted(v[1] for v in ob.vertices)
            assert ys == sorted(-y for y in ys)
        x = s.obstacles[-1].build().bounds()
        assert x[0][0] > 0 and x[1][0] < s.goal_position[0]


def test_shapes_can_be_chosen():
    assert generate("symmetric_3d", 0, shape="sphere").obstacles[-1].type == "sphere"
    assert generate("symmetric_3d", 0, shape="cylinder").obstacles[-1].type == "cylinder"
    assert generate("symmetric_2d", 0, shape="circle").obstacles[-1].type == "circle"


def test_parameters_change_the_world():
    sparse = generate("random_circles", 4, density=0.005)
    dense = generate("random_circles", 4, density=0.04)
    assert len(dense.obstacles) > len(sparse.obstacles)
    assert generate("random_circles", 4, density=0.0).obstacles == ()


def test_bad_parameters_raise_naming_them():
    with pytest.raises(ConfigError, match=r"sphere_forest\.densty: unknown parameter.*'density'"):
        generate("sphere_forest", 0, densty=0.1)
    with pytest.raises(
        ConfigError,
        match=r"random_circles\.density: expected a number, got "
        r"string",
    ):
        generate("random_circles", 0, density="high")
    with pytest.raises(ConfigError, match=r"n_ridges: expected an integer"):
        generate("seabed_ridges", 0, n_ridges=2.0)
    with pytest.raises(ConfigError, match=r"radius_max.*must be >= radius_min"):
        generate("random_circles", 0, radius_min=3.0, radius_max=1.0)
    with pytest.raises(ConfigError, match=r"shape: expected one of"):
        generate("symmetric_2d", 0, shape="torus")
    with pytest.raises(ConfigError, match=r"seabed_depth"):
        generate("sphere_forest", 0, depth=50.0, seabed_depth=52.0)
    with pytest.raises(
        ConfigError,
        match=r"unknown generator 'sphere_forrest'; did you mean "
        r"'sphere_forest'",
    ):
        generate("sphere_forrest", 0)
    with pytest.raises(ConfigError, match="seed"):
        generate("random_circles", -1)


def test_rejected_draws_are_redrawn_from_derived_seeds_then_give_up(monkeypatch):
    import apfnav.scenarios.generators as g

    seen = []

    def never(world, start, goal, radius, **kw):
        seen.append(float(world.signed_distance(np.array([[20.0, 1.0]]))[0]))
        return False

    monkeypatch.setattr(g, "has_route", never)
    with pytest.raises(ConfigError, match="no world with clear start and goal and a free route"):
        generate("random_circles", 5)
    # every draw tried once (2D: one grid check per draw), each a different world
    assert len(seen) == g.MAX_ATTEMPTS
    assert len(set(seen)) > 1

    calls = []

    def second(world, start, goal, radius, **kw):
        calls.append(1)
        return len(calls) >= 2

    monkeypatch.setattr(g, "has_route", second)
    redrawn = generate("random_circles", 5)
    calls.clear()
    assert generate("random_circles", 5) == redrawn  # the redraw is deterministic too
    monkeypatch.undo()
    assert generate("random_circles", 5) != redrawn  # and differs from the first draw


def test_regeneration_is_deterministic_and_always_leaves_a_route():
    # Dense clutter: many draws are rejected, the accepted ones must still be reproducible.
    a = [generate("random_circles", s, distance=12.0, width=3.0, density=0.25) for s in range(4)]
    b = [generate("random_circles", s, distance=12.0, width=3.0, density=0.25) for s in range(4)]
    assert [x.scenario_hash() for x in a] == [x.scenario_hash() for x in b]
    for s in a:
        w = s.build_world()
        assert has_route(
            w,
            s.start_position,
            s.goal_position,
            s.vehicle.radius,
            lo=[-4, -7],
            hi=[16, 7],
            cell=0.25,
        )


# --------------------------------------------------------------------------------------
# the route checker on hand-made worlds
# --------------------------------------------------------------------------------------


def _wall_2d(gap_centre: float | None, gap: float) -> World:
    """A wall at x in [4, 5] across y in [-10, 10], with a gap if ``gap_centre`` is given."""
    if gap_centre is None:
        return World([Polygon(np.array([[4, -10], [5, -10], [5, 10], [4, 10]], float))], 2)
    lo, hi = gap_centre - gap / 2, gap_centre + gap / 2
    return World(
        [
            Polygon(np.array([[4, -10], [5, -10], [5, lo], [4, lo]], float)),
            Polygon(np.array([[4, hi], [5, hi], [5, 10], [4, 10]], float)),
        ],
        2,
    )


BOX2 = {"lo": [-2.0, -10.0], "hi": [12.0, 10.0]}


def test_route_checker_2d_blocked_and_open():
    start, goal = np.array([0.0, 0.0]), np.array([10.0, 0.0])
    assert has_route(World([], 2), start, goal, 0.3, cell=0.25, **BOX2)
    assert not has_route(_wall_2d(None, 0), start, goal, 0.3, cell=0.25, **BOX2)
    # a gap off the line, wide enough: a route (around the bend)
    assert has_route(_wall_2d(6.0, 2.0), start, goal, 0.3, cell=0.25, **BOX2)
    # a gap narrower than the vehicle: no route
    assert not has_route(_wall_2d(6.0, 0.5), start, goal, 0.3, cell=0.25, **BOX2)
    # start inside an obstacle: no route
    blob = World([Circle(np.array([0.0, 0.0]), 1.0)], 2)
    assert not has_route(blob, start, goal, 0.3, cell=0.25, **BOX2)


def test_route_checker_2d_maze_needs_turns():
    # Two staggered walls: the route must zig-zag (several turns of the scan-line flood).
    world = World(
        [
            Polygon(np.array([[3, -10], [3.5, -10], [3.5, 8], [3, 8]], float)),
            Polygon(np.array([[6, -8], [6.5, -8], [6.5, 10], [6, 10]], float)),
        ],
        2,
    )
    assert has_route(world, [0, 0], [10, 0], 0.3, cell=0.25, **BOX2)
    closed = World([*world, Polygon(np.array([[3, 8], [3.5, 8], [3.5, 10], [3, 10]], float))], 2)
    assert not has_route(closed, [0, 0], [10, 0], 0.3, cell=0.25, **BOX2)


def test_route_checker_3d_wall_hole_and_over_the_top():
    start, goal = np.array([0.0, 0.0, -40.0]), np.array([60.0, 0.0, -40.0])
    lo, hi = [-10.0, -30.0, -60.0], [70.0, 30.0, -1.0]
    seabed = Heightfield(np.array([-50.0, -50.0]), 200.0, np.full((2, 2), -60.0))
    full = Box(np.array([28.0, -40.0, -70.0]), np.array([32.0, 40.0, 5.0]))  # to above water
    assert not has_route(World([seabed, full], 3), start, goal, 0.5, lo=lo, hi=hi, cell=2.0)
    # the same wall ending 10 m below the surface: a route over it
    low = Box(np.array([28.0, -40.0, -70.0]), np.array([32.0, 40.0, -12.0]))
    assert has_route(World([seabed, low], 3), start, goal, 0.5, lo=lo, hi=hi, cell=2.0)
    # a full wall with a 6 m hole (two boxes either side, one below, one above)
    parts = [
        Box(np.array([28.0, -40.0, -70.0]), np.array([32.0, -3.0, 5.0])),
        Box(np.array([28.0, 3.0, -70.0]), np.array([32.0, 40.0, 5.0])),
        Box(np.array([28.0, -3.0, -70.0]), np.array([32.0, 3.0, -43.0])),
        Box(np.array([28.0, -3.0, -37.0]), np.array([32.0, 3.0, 5.0])),
    ]
    assert has_route(World([seabed, *parts], 3), start, goal, 0.5, lo=lo, hi=hi, cell=1.0)
    # a sphere on the line: around it
    ball = Sphere(np.array([30.0, 0.0, -40.0]), 8.0)
    assert has_route(World([seabed, ball], 3), start, goal, 0.5, lo=lo, hi=hi, cell=2.0)


@pytest.mark.parametrize("name", ["sphere_forest", "pillar_field", "seabed_ridges"])
def test_fls_sensor_option_same_world_wider_sonar(name):
    from apfnav.scenarios.generators import FLS_AZIMUTHS_DEG, FLS_ELEVATIONS_DEG

    paper = generate(name, 5)
    fls = generate(name, 5, sensor="fls")
    assert paper.sensor == load_scenario("vertical-3d").sensor  # the default is the paper's
    assert fls.to_toml_dict()["obstacles"] == paper.to_toml_dict()["obstacles"]
    assert fls.scenario_hash() != paper.scenario_hash()
    beams = fls.sensor.beams
    assert len(beams) == len(FLS_AZIMUTHS_DEG) * len(FLS_ELEVATIONS_DEG) + 2
    azimuths = [b.azimuth_deg for b in beams if b.elevation_deg == 0.0]
    assert min(azimuths) == -60.0 and max(azimuths) == 60.0
    # the paper's oblique (seabed-watching) beams are kept, the range is the paper's
    oblique = [b for b in paper.sensor.beams if b.elevation_deg != 0.0]
    assert all(b in beams for b in oblique)
    assert fls.sensor.range == paper.sensor.range
    assert parse_scenario(fls.to_toml(), "rt").scenario_hash() == fls.scenario_hash()


@pytest.mark.parametrize("name", ["sphere_forest", "pillar_field", "seabed_ridges"])
def test_generated_worlds_carry_no_parameter_set_and_get_the_design(name):
    """No hand-picked set: the design picks the reachable descent for the sonar fan and the
    gradient for the three beams; a suite's override still comes last."""
    from apfnav.sim.simulate import make_controller

    paper = generate(name, 5)
    fls = generate(name, 5, sensor="fls")
    assert paper.controller_overrides() == {} and fls.controller_overrides() == {}
    cfg = make_controller("potential", fls).config
    assert (cfg.descent, cfg.reach_carry_turn, cfg.reach_truncate) == ("reachable", True, True)
    back = make_controller("potential", fls, {"descent": "gradient", "body_radius": 0.0}).config
    assert back.descent == "gradient" and back.body_radius == 0.0
    assert make_controller("potential", paper).config.descent == "gradient"


def test_fls_sensor_sees_a_pillar_beside_the_track_that_the_paper_sonar_misses():
    """A pillar 20 m ahead and 40 deg to the side: outside the paper's three beams,
    inside the forward-looking sonar's fan."""
    from apfnav.sim.simulate import make_sensor, make_vehicle

    base = generate("pillar_field", 0, density=0.0)
    data = base.to_toml_dict()
    data["obstacles"].append({"type": "cylinder", "center": [15.3, 12.9], "radius": 2.0,
                              "z_min": -61.0, "z_max": -10.0})
    hits = {}
    for sensor in ("beams", "fls"):
        d = dict(data)
        if sensor == "fls":
            d["sensor"] = generate("pillar_field", 0, density=0.0, sensor="fls").to_toml_dict()[
                "sensor"]
        s = Scenario.from_dict(d, sensor)
        vehicle = make_vehicle(s)
        det = make_sensor(s).sense(s.build_world(), vehicle.state, np.random.default_rng(0))
        hits[sensor] = len(det)
    assert hits["beams"] == 0 and hits["fls"] > 0


def test_sensor_option_is_checked():
    with pytest.raises(ConfigError, match="sensor"):
        generate("sphere_forest", 0, sensor="lidar")


@pytest.mark.parametrize("name", ["sphere_forest", "pillar_field"])
def test_free_radius_keeps_water_around_start_and_goal(name):
    plain = generate(name, 3)
    assert plain.to_toml_dict() == generate(name, 3, free_radius=0.0).to_toml_dict()

    def nearest_in_plan(scenario):
        ends = np.array([scenario.start.position[:2], scenario.goal.position[:2]])
        gaps = [np.linalg.norm(ends - np.asarray(o.center)[:2], axis=1).min() - o.radius
                for o in scenario.obstacles if hasattr(o, "radius")]
        return min(gaps)

    free = generate(name, 3, free_radius=21.0, density=0.004)
    assert nearest_in_plan(free) >= 21.0
    assert nearest_in_plan(generate(name, 3, density=0.004)) < 21.0  # not so by default
