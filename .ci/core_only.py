"""CI: the controller core works with numpy alone (no sim, plots, numba, pydantic).

Run in an environment where only ``pip install .`` was done: imports the package, steps the
controller in 2D and 3D (every descent), and checks that no optional dependency and no upper
layer was imported.
"""

from __future__ import annotations

import sys

import numpy as np

import apfnav
from apfnav import AvoidanceController, ControllerConfig, PlainPotential

for dimension in (2, 3):
    goal = np.zeros(dimension)
    goal[0] = 40.0
    wall = np.array([[10.0, y] + [0.0] * (dimension - 2) for y in np.linspace(-2, 2, 9)])
    descents = ["gradient", "reachable"] + (["lookahead"] if dimension == 2 else [])
    for descent in descents:
        for ctrl in (AvoidanceController(ControllerConfig(descent=descent), goal),
                     PlainPotential(ControllerConfig(), goal)):
            x = np.zeros(dimension)
            for k in range(200):
                cmd = ctrl.step(x, wall, 0.1 * k)
                assert np.all(np.isfinite(cmd.direction))
                assert abs(float(cmd.direction @ cmd.direction) - 1.0) < 1e-9
                x = x + 0.1 * cmd.direction

for module in ("numba", "matplotlib", "pydantic", "typer", "dask", "apfnav.sim",
               "apfnav.scenarios", "apfnav.experiments", "apfnav.plots", "apfnav.cli"):
    assert module not in sys.modules, f"the core imported {module}"
print(f"core only: apfnav {apfnav.__version__} steps in 2D and 3D with numpy alone "
      f"(numpy {np.__version__})")
