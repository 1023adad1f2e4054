"""The controller registry (apfnav.control.registry): entries, lookup, specs, the check."""

from __future__ import annotations

import sys
import textwrap
from types import SimpleNamespace

import numpy as np
import pytest

from apfnav.control import registry
from apfnav.control.registry import (
    Controller,
    ControllerCheckError,
    ControllerEntry,
    check_controller,
)
from apfnav.errors import ApfnavError, ConfigError


class Straight:
    """Heads for the goal; ``bad`` breaks the contract in a chosen way."""

    def __init__(self, goal, bad=None):
        self.goal = np.asarray(goal, dtype=float)
        self.bad = bad
        self.calls = 0
        self.total = 0  # never reset: what "memory" leaks

    def reset(self):
        self.calls = 0

    def step(self, position, detections, t, state=None):
        self.calls += 1
        self.total += 1
        d = self.goal - np.asarray(position, dtype=float)
        d = d / np.linalg.norm(d)
        if self.bad == "norm":
            d = 2.0 * d
        elif self.bad == "nan" and self.calls > 5:
            d = d * np.nan
        elif self.bad == "memory" and self.total > 80:  # its second run differs
            d = -d
        elif self.bad == "speed":
            return SimpleNamespace(direction=d, speed=1.5)
        return SimpleNamespace(direction=d)


def straight(scenario, bad=None):
    """Straight to the goal."""
    return Straight(scenario.goal_position, bad)


SCENARIO_2D = SimpleNamespace(dimension=2, start_position=np.zeros(2),
                              goal_position=np.array([20.0, 0.0]))


@pytest.fixture()
def user_module(tmp_path, monkeypatch):
    """A module ``user_ctrl`` on the path with a factory, a non-callable and an entry."""
    (tmp_path / "user_ctrl.py").write_text(textwrap.dedent('''
        import numpy as np
        from types import SimpleNamespace
        from apfnav.control.registry import ControllerEntry

        class C:
            def __init__(self, goal, gain=1.0):
                self.goal = np.asarray(goal, float)
            def reset(self):
                pass
            def step(self, position, detections, t, state=None):
                d = self.goal - position
                return SimpleNamespace(direction=d / np.linalg.norm(d))

        def make(scenario, gain=1.0):
            """Goes straight.

            More text."""
            return C(scenario.goal_position, gain)
        make.color = "#123456"
        make.dimensions = (2,)

        NOT_CALLABLE = 3
        ENTRY = ControllerEntry("user-entry", make, label="user's", escapes=True)
    '''))
    monkeypatch.syspath_prepend(str(tmp_path))
    yield "user_ctrl"
    sys.modules.pop("user_ctrl", None)


def test_entry_defaults_and_validation():
    e = ControllerEntry("mine", straight)
    assert e.label == "mine" and e.dimensions == (2, 3) and e.reference == 0
    assert e.supports(2) and e.supports(3)
    assert ControllerEntry("m", straight, dimensions=[3, 3]).dimensions == (3,)
    with pytest.raises(ConfigError, match="name"):
        ControllerEntry("has space", straight)
    with pytest.raises(ConfigError, match="factory"):
        ControllerEntry("x", 3)
    with pytest.raises(ConfigError, match="dimensions"):
        ControllerEntry("x", straight, dimensions=(4,))
    with pytest.raises(ConfigError, match="reference"):
        ControllerEntry("x", straight, reference=-1)


def test_build_checks_dimension_and_passes_params():
    e = ControllerEntry("mine3d", straight, dimensions=(3,))
    with pytest.raises(ConfigError, match="needs a 3D scenario, got a 2D one"):
        e.build(SCENARIO_2D)
    ctrl = ControllerEntry("mine", straight).build(SCENARIO_2D, {"bad": "norm"})
    assert ctrl.bad == "norm"
    assert ControllerEntry("mine", straight).param_problems({"gain": 1})
    assert not ControllerEntry("mine", straight).param_problems({"bad": None})


def test_resolved_config_default_is_the_spec_and_params():
    e = ControllerEntry("mine", straight)
    assert e.resolved_config(SCENARIO_2D, {"bad": None}) == {"entry": "mine",
                                                              "params": {"bad": None}}
    f = ControllerEntry("mine", straight, configuration=lambda sc, p: {"k": len(p)})
    assert f.resolved_config(SCENARIO_2D, {"a": 1}) == {"k": 1}


def test_register_get_names_and_errors():
    e = ControllerEntry("test-registry-entry", straight)
    try:
        assert registry.register(e) is e
        assert registry.register(e) is e  # the same entry again: a no-op
        assert registry.get("test-registry-entry") is e
        assert "test-registry-entry" in registry.names()
        assert registry.resolve("test-registry-entry") is e and registry.resolve(e) is e
        with pytest.raises(ConfigError, match="already registered"):
            registry.register(ControllerEntry("test-registry-entry", straight, label="other"))
        other = ControllerEntry("test-registry-entry", straight, label="other")
        assert registry.register(other, replace=True) is other
        with pytest.raises(ConfigError, match="did you mean 'test-registry-entry'"):
            registry.get("test-registry-entyr")
        with pytest.raises(ConfigError, match="cannot contain ':'"):
            registry.register(ControllerEntry("a.b:c", straight))
    finally:
        registry.unregister("test-registry-entry")
    assert "test-registry-entry" not in registry.names()


def test_resolve_a_module_factory_string(user_module):
    e = registry.resolve(f"{user_module}:make")
    assert e.name == f"{user_module}:make"  # a worker process resolves it the same way
    assert e.label == "make" and e.color == "#123456" and e.dimensions == (2,)
    assert e.description == "Goes straight."
    assert isinstance(e.build(SCENARIO_2D), Controller)
    entry = registry.resolve(f"{user_module}:ENTRY")
    assert entry.name == f"{user_module}:ENTRY" and entry.label == "user's" and entry.escapes


@pytest.mark.parametrize("spec, words", [
    ("no_such_module_xyz:make", "cannot import module 'no_such_module_xyz'"),
    ("{mod}:missing", "has no attribute 'missing'"),
    ("{mod}:NOT_CALLABLE", "'NOT_CALLABLE' is not callable"),
    ("{mod}:", "expected 'package.module:factory'"),
])
def test_resolve_errors_name_the_spec(user_module, spec, words):
    spec = spec.format(mod=user_module)
    with pytest.raises(ConfigError) as info:
        registry.resolve(spec)
    assert isinstance(info.value, ApfnavError) and isinstance(info.value, ValueError)
    assert repr(spec) in str(info.value) and words in str(info.value)


def test_check_accepts_a_good_controller_and_entry():
    check_controller(Straight([20.0, 0.0]), destination=[20.0, 0.0])
    check_controller(Straight([5.0, 5.0, -5.0]), start=[0.0, 0.0, -5.0],
                     destination=[5.0, 5.0, -5.0])
    check_controller(ControllerEntry("mine", straight), SCENARIO_2D)


@pytest.mark.parametrize("bad, words", [
    ("norm", "has norm 2.0, expected 1"),
    ("nan", "is not finite"),
    ("speed", "speed 1.5"),
    ("memory", "after reset() the same inputs gave other commands"),
])
def test_check_says_how_a_controller_breaks_the_contract(bad, words):
    with pytest.raises(ControllerCheckError) as info:
        check_controller(ControllerEntry("mine", straight), SCENARIO_2D, params={"bad": bad})
    assert words in str(info.value) and "'mine'" in str(info.value)


def test_check_rejects_objects_without_the_protocol():
    with pytest.raises(ControllerCheckError, match="no reset"):
        check_controller(SimpleNamespace(step=lambda *a: None), dimension=2,
                         destination=[1.0, 0.0])
    with pytest.raises(ControllerCheckError, match="scenario"):
        check_controller(ControllerEntry("mine", straight))
