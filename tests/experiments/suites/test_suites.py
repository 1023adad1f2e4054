"""Suite files: validation (every error a SuiteError naming the file and the field),
shipped suites, deterministic expansion."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from apfnav.errors import SuiteError
from apfnav.experiments.suites import (
    GENERATOR_SEED_STRIDE,
    builtin_suites,
    config_hash,
    load_suite,
    parse_suite,
)
from apfnav.scenarios import load_scenario

TINY = """\
name = "tiny"
description = "two small 2D worlds and one 3D world"
seeds = [0, 3]

[[scenarios]]
generator = "random_circles"
count = 2
seed = 1
distance = 10.0

[[scenarios]]
builtin = "vertical-3d"
seeds = 1

[[controllers]]
name = "potential"

[[controllers]]
name = "plain"
label = "plain-strong"
[controllers.overrides]
w_o = 0.02

[[controllers]]
name = "sequential"
[controllers.overrides]
turn_angle_deg = 40
"""


def _error(text: str, tmp_path, name: str = "bad.toml") -> SuiteError:
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(SuiteError) as info:
        load_suite(path).runs()
    err = info.value
    assert isinstance(err, ValueError)
    assert str(path) in str(err)
    return err


def _fields(err: SuiteError) -> list[str]:
    return [f for f, _ in err.problems]


# --------------------------------------------------------------------------------------
# shipped suites
# --------------------------------------------------------------------------------------


def test_shipped_suites_exist_and_validate():
    names = builtin_suites()
    assert {"paper", "forest-3d", "forest-3d-beams", "ridges-3d", "clutter-2d", "traps",
            "faults-3d", "faults-2d", "transfer", "scale-3d"} <= set(names)
    # >= 50 worlds for each transfer variant; 300 pairs per fault level; the large study
    large = {"transfer": 3000, "faults-3d": 3300, "faults-2d": 1600, "scale-3d": 10002}
    for name, description in names.items():
        suite = load_suite(name)
        assert suite.name == name
        assert description and "\n" not in description
        n = suite.planned_runs()
        assert 100 <= n <= large.get(name, 500), (name, n)


def test_paper_suite_runs_sequential_only_in_3d():
    runs = load_suite("paper").runs()
    assert len(runs) == load_suite("paper").planned_runs()
    by, seeds = {}, {}
    for r in runs:
        by.setdefault(r.scenario_name, set()).add(r.controller)
        seeds.setdefault(r.scenario_name, set()).add(r.seed)
    for name in ("", "-noisy"):
        assert by[f"deadlock-2d{name}"] == {"potential", "plain"}
        both = by[f"vertical-3d{name}"], by[f"horizontal-3d{name}"]
        assert both[0] == both[1] == {"potential", "plain", "sequential"}
    # a noise-free sensor repeats the run whatever the seed: one seed each; the noisy
    # copies are what the seeds vary
    for name in ("deadlock-2d", "vertical-3d", "horizontal-3d"):
        assert seeds[name] == {0}
        assert len(seeds[f"{name}-noisy"]) >= 10


_NOISE_KEYS = ("noise_std", "dropout", "false_rate")


def test_paper_suite_noisy_scenarios_are_the_builtins_with_sensor_noise(tmp_path, monkeypatch):
    from apfnav.scenarios import load_scenario

    monkeypatch.chdir(tmp_path)  # the suite's files are found beside it, not in the cwd
    suite = load_suite("paper")
    noisy = [s for _, s, _ in suite.scenarios() if s.name.endswith("-noisy")]
    assert len(noisy) == 3
    for s in noisy:
        base = load_scenario(s.name.removesuffix("-noisy"))
        assert all(getattr(base.sensor, k) == 0 for k in _NOISE_KEYS)
        assert s.sensor.noise_std > 0 and s.sensor.dropout > 0
        # everything else as the built-in, so the copy cannot drift from it
        clean = s.model_copy(
            update={
                "name": base.name,
                "description": base.description,
                "sensor": s.sensor.model_copy(update={k: 0.0 for k in _NOISE_KEYS}),
            }
        )
        assert clean.canonical_json() == base.canonical_json(), s.name
        assert clean.scenario_hash() == base.scenario_hash()


def test_forest_3d_is_forest_3d_beams_seen_by_the_forward_looking_sonar():
    fls, beams = load_suite("forest-3d").spec, load_suite("forest-3d-beams").spec
    assert [c.name for c in fls.controllers] == [c.name for c in beams.controllers]
    assert all(not c.overrides for c in fls.controllers)  # default parameters
    assert fls.seeds == beams.seeds and len(fls.scenarios) == len(beams.scenarios) == 2
    for a, b in zip(fls.scenarios, beams.scenarios, strict=True):
        assert (a.generator, a.count, a.seed) == (b.generator, b.count, b.seed)
        assert a.params == {**b.params, "sensor": "fls"}
        assert b.params.get("sensor", "beams") == "beams"


def test_generated_suites_keep_runs_short():
    for name in ("forest-3d", "forest-3d-beams", "ridges-3d", "clutter-2d", "traps"):
        suite = load_suite(name)
        for entry in suite.spec.scenarios:
            assert entry.generator is not None
        # one scenario of each block (cheap), durations within the brief's limits
        for entry in suite.spec.scenarios:
            from apfnav.scenarios.generators import GENERATORS

            gen = GENERATORS[entry.generator]
            s = gen(entry.seed * GENERATOR_SEED_STRIDE, **entry.params)
            assert s.duration <= (400.0 if s.dimension == 3 else 150.0)


# --------------------------------------------------------------------------------------
# expansion
# --------------------------------------------------------------------------------------


def test_expansion_is_deterministic_and_ordered(tmp_path):
    a = parse_suite(TINY, "tiny.toml").runs()
    b = parse_suite(TINY, "tiny.toml").runs()
    assert [r.key for r in a] == [r.key for r in b]
    # 2 generated 2D worlds x (potential, plain) x seeds [0, 3] + vertical-3d x 3 x seed 0
    assert len(a) == 2 * 2 * 2 + 3 == parse_suite(TINY, "t").planned_runs()
    assert [r.scenario_name for r in a[:4]] == [f"random_circles-{GENERATOR_SEED_STRIDE}"] * 4
    assert [(r.label, r.seed) for r in a[:4]] == [
        ("potential", 0),
        ("potential", 3),
        ("plain-strong", 0),
        ("plain-strong", 3),
    ]
    assert a[4].scenario_name == f"random_circles-{GENERATOR_SEED_STRIDE + 1}"
    tail = a[-3:]
    assert [r.controller for r in tail] == ["potential", "plain", "sequential"]
    assert all(r.seed == 0 for r in tail)
    seq = tail[-1]
    assert seq.overrides == {"turn_angle": pytest.approx(math.radians(40))}
    assert seq.overrides_table == {"turn_angle_deg": 40}
    assert all(r.straight_m == pytest.approx(10.0) for r in a[:8])
    assert tail[0].straight_m == pytest.approx(200.0)
    assert len({r.key for r in a}) == len(a)


def test_config_hash_is_canonical():
    assert config_hash("plain", {"w_o": 1}) == config_hash("plain", {"w_o": 1.0})
    assert config_hash("plain", {"a": 1, "b": 2}) == config_hash("plain", {"b": 2, "a": 1})
    assert config_hash("plain", {}) != config_hash("potential", {})
    assert config_hash("plain", {"w_o": 0.02}) != config_hash("plain", {})
    assert len(config_hash("plain")) == 64


def test_scenario_files_are_relative_to_the_suite(tmp_path):
    from apfnav.scenarios import load_scenario

    (tmp_path / "worlds").mkdir()
    (tmp_path / "worlds" / "mine.toml").write_text(load_scenario("deadlock-2d").to_toml())
    (tmp_path / "s.toml").write_text(
        'name = "s"\n[[scenarios]]\nfile = "worlds/mine.toml"\n[[controllers]]\nname = "plain"\n'
    )
    runs = load_suite(tmp_path / "s.toml").runs()
    assert [r.scenario_name for r in runs] == ["deadlock-2d"]
    assert runs[0].scenario_hash == load_scenario("deadlock-2d").scenario_hash()


def test_each_scenario_is_loaded_once_per_suite(tmp_path, monkeypatch):
    """Loading checks, planned_runs() and runs() share one load of each built-in or file
    (a file listed twice, in two spellings, included)."""
    import apfnav.experiments.suites.schema as suite_schema
    from apfnav.scenarios import load_scenario

    (tmp_path / "worlds").mkdir()
    (tmp_path / "worlds" / "mine.toml").write_text(load_scenario("deadlock-2d").to_toml())
    (tmp_path / "s.toml").write_text(
        'name = "s"\n[[scenarios]]\nbuiltin = "vertical-3d"\n'
        '[[scenarios]]\nfile = "worlds/mine.toml"\n[[scenarios]]\nfile = "./worlds/mine.toml"\n'
        '[[controllers]]\nname = "plain"\n[[controllers]]\nname = "sequential"\n'
    )
    calls: list[str] = []

    def counting(name_or_path):
        calls.append(str(name_or_path))
        return load_scenario(name_or_path)

    monkeypatch.setattr(suite_schema, "load_scenario", counting)
    suite = load_suite(tmp_path / "s.toml")
    assert suite.planned_runs() == 4 and len(suite.runs()) == 3  # the file twice, run once
    assert sorted(calls) == sorted(["vertical-3d", str(tmp_path / "worlds" / "mine.toml")])


# --------------------------------------------------------------------------------------
# malformed suites
# --------------------------------------------------------------------------------------

HEAD = 'name = "bad"\n'
SCEN = '[[scenarios]]\nbuiltin = "deadlock-2d"\n'
CTRL = '[[controllers]]\nname = "plain"\n'


def test_typo_top_level_key(tmp_path):
    err = _error(HEAD + "seedz = [0]\n" + SCEN + CTRL, tmp_path)
    assert _fields(err) == ["seedz"]
    assert "did you mean 'seeds'" in str(err)


def test_typo_key_in_a_controller(tmp_path):
    err = _error(HEAD + SCEN + '[[controllers]]\nname = "plain"\noverides = {}\n', tmp_path)
    assert _fields(err) == ["controllers[0].overides"]
    assert "did you mean 'overrides'" in str(err)


def test_typo_generator_parameter(tmp_path):
    err = _error(
        HEAD + '[[scenarios]]\ngenerator = "sphere_forest"\ndensty = 0.1\n' + CTRL, tmp_path
    )
    assert _fields(err) == ["scenarios[0].densty"]
    assert "did you mean 'density'" in str(err)


def test_parameter_on_a_builtin_entry(tmp_path):
    err = _error(HEAD + '[[scenarios]]\nbuiltin = "deadlock-2d"\ncount = 3\n' + CTRL, tmp_path)
    assert _fields(err) == ["scenarios[0].count"]


@pytest.mark.parametrize(
    "text, field, words",
    [
        (HEAD + 'seeds = "3"\n' + SCEN + CTRL, "seeds", "got string '3'"),
        (HEAD + "seeds = [0, -1]\n" + SCEN + CTRL, "seeds[1]", ">= 0"),
        (HEAD + "seeds = [1, 1]\n" + SCEN + CTRL, "seeds", "distinct"),
        (HEAD + "seeds = 0\n" + SCEN + CTRL, "seeds", ">= 1"),
        ("name = 3\n" + SCEN + CTRL, "name", "expected a string, got integer 3"),
        (
            HEAD + '[[scenarios]]\ngenerator = "random_circles"\ncount = "3"\n' + CTRL,
            "scenarios[0].count",
            "expected an integer",
        ),
        (
            HEAD + '[[scenarios]]\ngenerator = "random_circles"\ndensity = "x"\n' + CTRL,
            "scenarios[0].density",
            "expected a number",
        ),
        (
            HEAD + '[[scenarios]]\ngenerator = "random_circles"\ncount = 0\n' + CTRL,
            "scenarios[0].count",
            ">= 1",
        ),
        (
            HEAD + SCEN + '[[controllers]]\nname = "plain"\noverrides = 3\n',
            "controllers[0].overrides",
            "expected a table",
        ),
        (HEAD + 'scenarios = {builtin = "deadlock-2d"}\n' + CTRL, "scenarios", "[[scenarios]]"),
    ],
)
def test_wrong_types(tmp_path, text, field, words):
    err = _error(text, tmp_path)
    assert field in _fields(err), err.problems
    assert words in str(err)


def test_unknown_generator(tmp_path):
    err = _error(HEAD + '[[scenarios]]\ngenerator = "sphere_forrest"\n' + CTRL, tmp_path)
    assert _fields(err) == ["scenarios[0].generator"]
    assert "did you mean 'sphere_forest'" in str(err)


def test_unknown_controller(tmp_path):
    err = _error(HEAD + SCEN + '[[controllers]]\nname = "potentail"\n', tmp_path)
    assert _fields(err) == ["controllers[0].name"]
    assert "did you mean 'potential'" in str(err)


def test_bad_overrides(tmp_path):
    err = _error(
        HEAD + SCEN + '[[controllers]]\nname = "plain"\noverrides = {w_oo = 1}\n', tmp_path
    )
    assert _fields(err) == ["controllers[0].overrides.w_oo"]
    assert "did you mean 'w_o'" in str(err)
    err = _error(
        HEAD + SCEN + '[[controllers]]\nname = "plain"\noverrides = {w_o = -1}\n', tmp_path
    )
    assert _fields(err) == ["controllers[0].overrides.w_o"]
    err = _error(
        HEAD + '[[scenarios]]\nbuiltin = "vertical-3d"\n'
        '[[controllers]]\nname = "sequential"\noverrides = {turn_angle = 0.5}\n',
        tmp_path,
    )
    assert _fields(err) == ["controllers[0].overrides.turn_angle"]
    assert "turn_angle_deg" in str(err)


def test_missing_and_ambiguous_entries(tmp_path):
    err = _error(HEAD + CTRL, tmp_path)
    assert _fields(err) == ["scenarios"]
    err = _error(
        HEAD + '[[scenarios]]\nbuiltin = "deadlock-2d"\ngenerator = "random_circles"\n' + CTRL,
        tmp_path,
    )
    assert _fields(err) == ["scenarios[0]"]
    assert "exactly one of" in str(err)
    err = _error(HEAD + SCEN + CTRL + CTRL, tmp_path)
    assert "controllers[1]" in " ".join(_fields(err))


def test_unknown_builtin_and_missing_file(tmp_path):
    err = _error(HEAD + '[[scenarios]]\nbuiltin = "vertical-3dd"\n' + CTRL, tmp_path)
    assert _fields(err) == ["scenarios[0].builtin"]
    assert "did you mean 'vertical-3d'" in str(err)
    err = _error(HEAD + '[[scenarios]]\nfile = "nope.toml"\n' + CTRL, tmp_path)
    assert _fields(err) == ["scenarios[0].file"]
    assert "not found" in str(err)


def test_invalid_scenario_file_is_named(tmp_path):
    (tmp_path / "w.toml").write_text('name = "w"\ndimension = 4\n')
    err = _error(HEAD + '[[scenarios]]\nfile = "w.toml"\n' + CTRL, tmp_path)
    assert _fields(err) == ["scenarios[0].file"]
    assert "w.toml" in str(err) and "dimension" in str(err)


def test_sequential_needs_a_3d_scenario(tmp_path):
    err = _error(HEAD + SCEN + '[[controllers]]\nname = "sequential"\n', tmp_path)
    assert _fields(err) == ["controllers[0].name"]
    assert "3D" in str(err)


def test_invalid_toml_and_unknown_suite(tmp_path):
    err = _error("name = \n", tmp_path)
    assert "invalid TOML" in str(err)
    with pytest.raises(SuiteError, match="did you mean 'forest-3d'"):
        load_suite("forest-3dd")
    with pytest.raises(SuiteError, match="not found"):
        load_suite(tmp_path / "missing.toml")


def test_all_problems_reported_together(tmp_path):
    err = _error(
        'name = "bad"\nseedz = 1\n[[scenarios]]\ngenerator = "nope"\n'
        '[[controllers]]\nname = "nope"\n',
        tmp_path,
    )
    assert set(_fields(err)) == {"seedz", "scenarios[0].generator", "controllers[0].name"}
    assert str(err).count("bad.toml") == 4  # a header line and one line per problem


def test_every_stage_reported_in_one_error_at_load(tmp_path):
    """The suite's own keys, malformed entries, built-in names and scenario files: one
    error from load_suite (before runs()), one line per problem, each naming the file."""
    (tmp_path / "w.toml").write_text('name = "w"\ndimension = 4\n')
    path = tmp_path / "bad.toml"
    path.write_text(
        'name = "bad name"\ndescription = "two\\nlines"\nseeds = [0, -1]\n'
        '[[scenarios]]\nbuiltin = "vertical-3dd"\n'
        '[[scenarios]]\nfile = "nope.toml"\n'
        '[[scenarios]]\nfile = "w.toml"\n'
        '[[scenarios]]\ngenerator = "random_circles"\ncount = 0\n'
        '[[controllers]]\nname = "potentail"\n'
        '[[controllers]]\nname = "plain"\n'
        '[[controllers]]\nname = "plain"\n'
    )
    with pytest.raises(SuiteError) as info:
        load_suite(path)
    err = info.value
    assert set(_fields(err)) == {
        "name", "description", "seeds[1]", "scenarios[0].builtin", "scenarios[1].file",
        "scenarios[2].file", "scenarios[3].count", "controllers[0].name",
        "controllers[2].label", "controllers[2]",
    }, err.problems
    assert len(_fields(err)) == len(set(_fields(err)))  # each problem once
    lines = str(err).splitlines()
    assert lines[0] == f"{path}: {len(err.problems)} problems in the suite:"
    assert all(ln.strip().startswith(f"{path}: ") for ln in lines[1:])
    assert "did you mean 'vertical-3d'" in str(err) and "dimension" in str(err)


def test_suite_keys_are_checked_even_when_an_entry_is_malformed(tmp_path):
    err = _error('name = "a b"\nseeds = 0\n' + SCEN + '[[controllers]]\nname = "nope"\n',
                 tmp_path)
    assert set(_fields(err)) == {"name", "seeds", "controllers[0].name"}


def test_sequential_without_a_3d_scenario_is_found_at_load(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(HEAD + SCEN + '[[controllers]]\nname = "sequential"\n'
                    '[[controllers]]\nname = "plain"\noverrides = {w_o = -1}\n')
    with pytest.raises(SuiteError) as info:
        load_suite(path)
    assert set(_fields(info.value)) == {"controllers[0].name", "controllers[1].overrides.w_o"}
    assert "needs a 3D scenario" in str(info.value)


def test_expansion_reports_every_bad_entry(tmp_path):
    """A Suite built from a spec directly (no load-time checks): runs() still names
    every entry that does not give a scenario, not only the first."""
    from apfnav.experiments.suites.schema import Suite, SuiteSpec

    spec = SuiteSpec.model_validate({
        "name": "x", "scenarios": [{"builtin": "nope-1"}, {"builtin": "deadlock-2d"},
                                   {"file": str(tmp_path / "missing.toml")}],
        "controllers": [{"name": "plain"}],
    })
    with pytest.raises(SuiteError) as info:
        Suite(spec, "x.toml").runs()
    assert _fields(info.value) == ["scenarios[0].builtin", "scenarios[2].file"]


# --------------------------------------------------------------------------------------
# experiment suites (benchmarks/suites) on forward-looking-sonar worlds
# --------------------------------------------------------------------------------------

_EXPERIMENTS = Path(__file__).resolve().parents[3] / "benchmarks" / "suites"
_REACH_FLAGS = ("reach_horizon", "reach_carry_turn", "reach_truncate")  # unused by gradient


# --------------------------------------------------------------------------------------
# a user's controller: entry = "package.module:factory"
# --------------------------------------------------------------------------------------

USER_MODULE = '''
import numpy as np
from types import SimpleNamespace

class Straight:
    def __init__(self, goal, gain):
        self.goal, self.gain = np.asarray(goal, float), gain
    def reset(self):
        pass
    def step(self, position, detections, t, state=None):
        d = self.goal - position
        return SimpleNamespace(direction=d / np.linalg.norm(d))

def straight(scenario, gain=1.0):
    return Straight(scenario.goal_position, gain)

def flat(scenario):
    return Straight(scenario.goal_position, 0.0)
flat.dimensions = (2,)

NOT_A_FACTORY = 3
'''


@pytest.fixture()
def user_module(tmp_path, monkeypatch):
    import sys

    (tmp_path / "suite_user_ctrl.py").write_text(USER_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    yield "suite_user_ctrl"
    sys.modules.pop("suite_user_ctrl", None)


def test_an_entry_runs_a_users_factory_with_its_params(tmp_path, user_module):
    path = tmp_path / "u.toml"
    path.write_text(HEAD + SCEN + CTRL + f'[[controllers]]\nentry = "{user_module}:straight"\n'
                    'params = { gain = 2.0 }\n'
                    f'[[controllers]]\nentry = "{user_module}:straight"\nlabel = "weak"\n')
    suite = load_suite(path)
    plain, mine, weak = suite.runs()
    assert mine.controller == f"{user_module}:straight" and mine.label == "straight"
    assert mine.overrides == {"gain": 2.0} and mine.overrides_table == {"gain": 2.0}
    assert weak.label == "weak" and weak.overrides == {}
    assert len({plain.config_hash, mine.config_hash, weak.config_hash}) == 3
    import json

    assert json.loads(mine.config_json) == {"entry": f"{user_module}:straight",
                                            "params": {"gain": 2.0}}


@pytest.mark.parametrize("table, field, words", [
    ('entry = "no_such_module_q:f"\n', "controllers[1].entry",
     "cannot import module 'no_such_module_q'"),
    ('entry = "{mod}:missing"\n', "controllers[1].entry", "has no attribute 'missing'"),
    ('entry = "{mod}:NOT_A_FACTORY"\n', "controllers[1].entry", "is not callable"),
    ('entry = "{mod}:straight"\nparams = {{ gian = 1 }}\n', "controllers[1].params",
     "unexpected keyword argument 'gian'"),
    ('entry = "{mod}:straight"\noverrides = {{ w_o = 1 }}\n', "controllers[1].overrides",
     "give an entry's factory its params"),
    ('name = "potential"\nparams = {{ w_o = 1 }}\n', "controllers[1].params",
     "takes overrides"),
    ('name = "{mod}:straight"\n', "controllers[1].name", "write entry ="),
    ('name = "plain"\nentry = "{mod}:straight"\n', "controllers[1]", "got both"),
    ('label = "x"\n', "controllers[1].name", "required key is missing"),
])
def test_a_bad_entry_is_reported_at_load_naming_file_and_field(tmp_path, user_module, table,
                                                                 field, words):
    path = tmp_path / "bad.toml"
    path.write_text(HEAD + SCEN + CTRL + "[[controllers]]\n" + table.format(mod=user_module))
    with pytest.raises(SuiteError) as info:
        load_suite(path)  # at load, before runs()
    assert _fields(info.value) == [field], info.value.problems
    assert str(path) in str(info.value) and words in str(info.value)


def test_an_entry_for_other_dimensions_is_found_at_load(tmp_path, user_module):
    path = tmp_path / "dims.toml"
    path.write_text(HEAD + '[[scenarios]]\nbuiltin = "vertical-3d"\n'
                    + f'[[controllers]]\nentry = "{user_module}:flat"\n')
    with pytest.raises(SuiteError) as info:
        load_suite(path)
    assert _fields(info.value) == ["controllers[0].entry"]
    assert "needs a 2D scenario" in str(info.value)


# --------------------------------------------------------------------------------------
# runs are keyed by what made them
# --------------------------------------------------------------------------------------


def test_runs_carry_their_resolved_configuration_backend_and_version():
    import json

    import apfnav
    from apfnav.experiments.suites.identity import backend

    runs = parse_suite(TINY, "tiny.toml").runs()
    pot = next(r for r in runs if r.controller == "potential" and r.scenario.dimension == 3)
    config = json.loads(pot.config_json)
    from apfnav.sim.designed import scenario_design

    # the design for the AUV (R + L with the gradient descent)
    assert config["reaction_distance"] == pytest.approx(
        scenario_design(pot.scenario).values["reaction_distance"])
    assert config["reaction_distance"] > 20.8
    assert config["sensor_range"] == pytest.approx(30.0)
    assert config["merge_distance"] is not None  # derived lengths resolved
    assert pot.backend == backend() and pot.apfnav_version == apfnav.__version__
    seq = next(r for r in runs if r.controller == "sequential")
    assert json.loads(seq.config_json)["turn_angle"] == pytest.approx(math.radians(40))


def test_config_hash_covers_backend_version_and_defaults(monkeypatch):
    import dataclasses

    import apfnav
    from apfnav.control.config import ControllerConfig
    from apfnav.experiments.suites.identity import run_identity
    from apfnav.sim import controllers

    sc = load_scenario("deadlock-2d")
    base = run_identity(sc, "potential", {}, backend_name="numba")
    assert run_identity(sc, "potential", {}, backend_name="numba") == base
    assert run_identity(sc, "potential", {}, backend_name="numpy").config_hash != \
        base.config_hash
    assert run_identity(sc, "plain", {}, backend_name="numba").config_hash != base.config_hash
    monkeypatch.setattr(apfnav, "__version__", "9.9.9")
    assert run_identity(sc, "potential", {}, backend_name="numba").config_hash != \
        base.config_hash
    monkeypatch.undo()

    @dataclasses.dataclass(frozen=True)
    class Changed(ControllerConfig):
        behind_factor: float = 2 * ControllerConfig.behind_factor  # another default

    monkeypatch.setattr(controllers, "ControllerConfig", Changed)
    changed = run_identity(sc, "potential", {}, backend_name="numba")
    assert changed.config_hash != base.config_hash and changed.config_json != base.config_json
