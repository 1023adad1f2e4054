"""``apfnav.simulate``: run a scenario given as an object, a built-in name or a TOML path.

The simulation loop (:func:`apfnav.sim.simulate.simulate`) takes a
:class:`~apfnav.scenarios.Scenario`; this layer resolves names and paths first, so the
simulator never imports the scenario files it is fed from.

>>> import apfnav
>>> apfnav.simulate("deadlock-2d", "potential").outcome          # doctest: +SKIP
"""

from __future__ import annotations

import os
from typing import Any

from apfnav.scenarios.loader import load_scenario
from apfnav.scenarios.schema import Scenario
from apfnav.sim import simulate as sim_loop  # the module: its simulate() is looked up per call

__all__ = ["simulate"]


def simulate(
    scenario: Scenario | str | os.PathLike[str],
    controller: Any = "potential",
    seed: int = 0,
    *,
    overrides: dict[str, Any] | None = None,
    record_hits: bool = True,
    record: bool = False,
    record_every: int = 1,
) -> sim_loop.SimResult:
    """Run ``scenario`` with ``controller`` until arrival, collision or timeout.

    Args:
        scenario: a :class:`~apfnav.scenarios.Scenario`, a built-in name or a TOML path
            (loaded with :func:`~apfnav.scenarios.load_scenario`, which raises
            :class:`~apfnav.errors.ScenarioError` naming what is wrong).
        controller, seed, overrides, record_hits, record, record_every: as
            :func:`apfnav.sim.simulate.simulate` (``record=True`` keeps what
            :meth:`~apfnav.sim.simulate.SimResult.to_html` shows; ``record_every=k``
            keeps one trajectory row every ``k`` control steps, for long runs).

    Returns:
        the :class:`~apfnav.sim.simulate.SimResult`.
    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    return sim_loop.simulate(scenario, controller, seed, overrides=overrides,
                          record_hits=record_hits, record=record, record_every=record_every)
