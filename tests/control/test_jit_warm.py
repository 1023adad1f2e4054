"""Start-up of the compiled controller (apfnav.control.jit): a controller loads only the
kernels its step calls, at construction, and numba's cache loads skip the registry refresh
that only a compilation needs."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from apfnav import AvoidanceController, ControllerConfig
from apfnav.control import jit
from apfnav.control.memory import ObstacleMemory

numba = pytest.importorskip("numba")

_FRESH = r"""
import json, sys
import numpy as np
from apfnav import AvoidanceController, ControllerConfig
from apfnav.control import jit
from apfnav.control.memory import ObstacleMemory

out = {}
with jit.deferred_warm_up():
    ObstacleMemory(2, 8, 0.5, 10.0)
out["deferred"] = sorted(jit._state.get("warmed", ()))
descent = sys.argv[1]
cfg = ControllerConfig(sensor_range=15.0, capacity=6, descent=descent)
ctrl = AvoidanceController(cfg, np.array([60.0, 0.0]))
out["fast"] = ctrl._fast is not None
out["warmed"] = sorted(jit._state.get("warmed", ()))
names = ("merge", "field_pass", "insert_full", "closest_approach", "track")
before = [len(k.signatures) for k in jit._compiled()[:5]]
rng = np.random.default_rng(3)
for k in range(60):  # merges, a full memory, forgetting
    x = np.array([0.5 * k, 0.0])
    ctrl.step(x, x + rng.uniform([-3, -4], [8, 4], (4, 2)), 0.1 * k)
after = [len(k.signatures) for k in jit._compiled()[:5]]
out["signatures"] = dict(zip(names, before))
out["compiled_in_steps"] = after != before
out["registries"] = "numba.np.linalg" in sys.modules  # loaded by numba's refresh
print(json.dumps(out))
"""


def _fresh(descent: str, lean: str = "1") -> dict:
    env = {**os.environ, "APFNAV_JIT": "1", "APFNAV_JIT_LEAN": lean}
    run = subprocess.run([sys.executable, "-c", _FRESH, descent], env=env,
                         capture_output=True, text=True, check=True)
    return json.loads(run.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def fresh() -> dict:
    _fresh("gradient")  # fill numba's disk cache (a no-op once it is warm)
    _fresh("reachable")
    return {d: _fresh(d) for d in ("gradient", "reachable")}


def test_paper_controller_loads_only_the_one_call_kernel(fresh):
    out = fresh["gradient"]
    assert out["deferred"] == []  # a memory built in deferred_warm_up loads nothing
    assert out["fast"] is True
    assert out["warmed"] == ["track"]
    assert out["signatures"] == {"merge": 0, "field_pass": 0, "insert_full": 0,
                                 "closest_approach": 0, "track": 1}
    assert out["compiled_in_steps"] is False


def test_stage_by_stage_controller_loads_the_stage_kernels_only(fresh):
    out = fresh["reachable"]
    assert out["fast"] is False
    assert out["warmed"] == ["closest_approach", "field_pass", "insert_full", "merge",
                             "reachable"]
    assert out["signatures"]["track"] == 0
    assert all(out["signatures"][k] == 1 for k in ("merge", "field_pass", "insert_full",
                                                   "closest_approach"))
    assert out["compiled_in_steps"] is False


def test_cache_loads_skip_the_registry_refresh(fresh):
    # with a warm cache, nothing compiles, so numba's implementation registries (its
    # linalg among them) are never imported
    assert jit.lean_cache_loads() is True
    from numba.core import caching

    assert getattr(caching.Cache.load_overload, "_apfnav_lean", False)
    assert fresh["gradient"]["registries"] is False
    # numba's own loading (APFNAV_JIT_LEAN=0) refreshes them at the first load
    numba_way = _fresh("gradient", lean="0")
    assert numba_way["registries"] is True
    assert numba_way["warmed"] == ["track"] and numba_way["compiled_in_steps"] is False


def test_a_standalone_memory_still_warms_everything_it_calls():
    m = ObstacleMemory(2, 8, 0.5, 10.0)
    assert m.uses_jit
    assert {"merge", "insert_full"} <= jit._state["warmed"]


def test_insert_full_has_one_signature_for_read_only_inputs():
    jit.warm_up(("insert_full",))
    kernel = jit._compiled()[2]
    n_sig = len(kernel.signatures)
    rng = np.random.default_rng(5)
    rec = np.zeros((4, 7))
    rec[:, :2] = rng.normal(size=(4, 2)) * 5.0
    rec[:, 2] = 1.0
    new = np.zeros((2, 7))
    new[:, :2] = rng.normal(size=(2, 2)) * 5.0
    new[:, 2] = 1.0
    x, dest = np.zeros(2), np.array([30.0, 1.0])
    fixed_x, fixed_dest = x.copy(), dest.copy()
    fixed_x.flags.writeable = fixed_dest.flags.writeable = False
    a, b = rec.copy(), rec.copy()
    na = jit.insert_full(a, 4, new, x, dest, True)
    nb = jit.insert_full(b, 4, new, fixed_x, fixed_dest, True)
    assert na == nb == 4
    np.testing.assert_array_equal(a, b)
    assert len(kernel.signatures) == n_sig


def test_warm_up_names_are_checked():
    with pytest.raises(ValueError, match="kernels: expected names from"):
        jit.warm_up(("merge", "nope"))


def test_warm_up_outside_a_deferral_loads_all():
    with jit.deferred_warm_up():
        assert jit.warm_up() is True
        assert jit._state["defer"] >= 1
    assert jit._state["defer"] == 0
    assert jit.warm_up() is True
    assert set(jit.KERNELS) <= jit._state["warmed"]
    ctrl = AvoidanceController(ControllerConfig(sensor_range=15.0), np.array([9.0, 0.0]))
    assert ctrl._fast is not None
