"""The shipped large suite ``scale-3d``: 3D AUV runs with the paper's three beams through
sphere forests, pillar fields and ridged seabeds, three controllers."""

from __future__ import annotations

from apfnav.experiments.suites import GENERATOR_SEED_STRIDE, builtin_suites, load_suite
from apfnav.scenarios.generators import GENERATORS


def test_scale_3d_is_shipped_with_its_count():
    assert "scale-3d" in builtin_suites()
    suite = load_suite("scale-3d")
    assert suite.name == "scale-3d"
    assert suite.planned_runs() == 10_002  # 3 controllers x 3,334 worlds (>= 10,000)
    assert "10,002 runs" in suite.description


def test_scale_3d_blocks_extend_the_acceptance_suites():
    """The same generators, parameters and seeds as forest-3d-beams and ridges-3d, so their
    worlds are the first ones of each block here."""
    spec = load_suite("scale-3d").spec
    assert [c.name for c in spec.controllers] == ["potential", "plain", "sequential"]
    assert all(not c.overrides for c in spec.controllers)
    assert [(e.generator, e.seed, e.count) for e in spec.scenarios] == [
        ("sphere_forest", 1, 1112), ("pillar_field", 2, 1111), ("seabed_ridges", 1, 1111)]
    beams = {e.generator: e for e in load_suite("forest-3d-beams").spec.scenarios}
    ridges = {e.generator: e for e in load_suite("ridges-3d").spec.scenarios}
    for e in spec.scenarios:
        ref = beams.get(e.generator) or ridges[e.generator]
        assert (e.seed, e.params) == (ref.seed, ref.params)
        assert e.count >= ref.count
        assert e.params.get("sensor", "beams") == "beams"


def test_scale_3d_worlds_are_3d_auv_with_three_beams():
    """One world of each block (the suite is not expanded: 3,334 worlds)."""
    for e in load_suite("scale-3d").spec.scenarios:
        gen = GENERATORS[e.generator]
        for k in (0, e.count - 1):
            s = gen(e.seed * GENERATOR_SEED_STRIDE + k, **e.params)
            assert s.dimension == 3 and s.vehicle.model == "auv"
            assert s.sensor.model == "beams", s.sensor.model
            assert len(s.sensor.beams) == 3
