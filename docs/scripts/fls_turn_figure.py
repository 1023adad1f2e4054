"""Draw docs/images/fls_turn_pillars.png: one forward-looking-sonar pillar world of the
forest-3d suite flown with the paper's gradient descent (the AUV set), the reachable
descent, and the reachable descent carrying the present turn (the FLS set the world
carries, its default; docs/experiments.md, "Carrying the present turn").

    python docs/scripts/fls_turn_figure.py [OUT.png]
"""

from __future__ import annotations

import sys
from pathlib import Path

from apfnav.plots.paths import plot_paths
from apfnav.scenarios.generators import generate
from apfnav.sim.simulate import simulate

# overrides on the FLS set (preset "auv-fls" of apfnav.presets) that the world carries
GRADIENT = {"descent": "gradient", "body_radius": 0.0}
REACHABLE = {"reach_carry_turn": False, "reach_truncate": False, "reach_horizon": 30.0}
VARIANTS = (("gradient (AUV set)", GRADIENT), ("reachable", REACHABLE),
            ("reachable, carrying the turn (default)", None))


def main(out: str = "docs/images/fls_turn_pillars.png") -> None:
    # pillar_field-2000028 of forest-3d's generator block (seed 2, index 28), seen by the
    # forward-looking sonar
    world = generate("pillar_field", seed=2000028, density=0.0015, free_radius=21.0,
                     sensor="fls")
    runs = [simulate(world, "potential", overrides=o, record_hits=False)
            for _, o in VARIANTS]
    for (name, _), r in zip(VARIANTS, runs, strict=True):
        print(f"{name}: {r.outcome}, {r.metrics.get('time_s')}")
    plot_paths(runs, Path(out), labels=[n for n, _ in VARIANTS],
               title=f"{world.name}, forward-looking sonar: three descents")


if __name__ == "__main__":
    main(*sys.argv[1:])
