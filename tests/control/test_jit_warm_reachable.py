"""jit.warm_up(("reachable",)) loads the reachable descent's kernels
(apfnav.control.jit_reachable) with the argument types its steps pass, so the first
reachable step loads or compiles nothing."""

import json
import os
import subprocess
import sys

import pytest

from apfnav.control import jit

numba = pytest.importorskip("numba")

_FRESH = r"""
import json, sys
import numpy as np
from apfnav import AvoidanceController, ControllerConfig
from apfnav.control import jit, jit_reachable as jr

out = {}
jit.warm_up()
out["default"] = sorted(k for k in jr._state if k != "ok")
dim = int(sys.argv[1])
goal = np.zeros(dim)
goal[0] = 60.0
ctrl = AvoidanceController(ControllerConfig(sensor_range=15.0, capacity=30,
                                            descent="reachable"), goal)
jit.warm_up(("reachable",))
out["warmed"] = "reachable" in jit._state["warmed"]
out["before"] = {k: len(v.signatures) for k, v in jr._state.items() if k != "ok"}
rng = np.random.default_rng(3)
lo = np.full(dim, -4.0)
hi = np.full(dim, 4.0)
lo[0], hi[0] = 3.0, 8.0
for k in range(40):
    x = np.zeros(dim)
    x[0] = 0.5 * k
    ctrl.step(x, x + rng.uniform(lo, hi, (6, dim)), 0.1 * k)
out["after"] = {k: len(v.signatures) for k, v in jr._state.items() if k != "ok"}
print(json.dumps(out))
"""


@pytest.mark.parametrize("dim", [2, 3])
def test_reachable_warm_up_serves_every_step(dim):
    env = {**os.environ, "APFNAV_JIT": "1"}
    run = subprocess.run([sys.executable, "-c", _FRESH, str(dim)], env=env,
                         capture_output=True, text=True, check=True)
    out = json.loads(run.stdout.strip().splitlines()[-1])
    assert out["default"] == []  # not part of the default warm-up
    assert out["warmed"] is True
    assert out["before"] == {"geometry": 1, "bounds": 1, "score": 1}
    assert out["after"] == out["before"]  # the steps called them, and compiled nothing new


def test_unknown_names_list_the_optional_ones():
    if not jit.enabled():
        pytest.skip("kernels off")
    with pytest.raises(ValueError, match="reachable"):
        jit.warm_up(("nope",))
