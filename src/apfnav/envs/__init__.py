"""Gymnasium environments over apfnav's scenarios (the ``gym`` extra).

Importing this package registers :data:`ENV_ID` (``"apfnav/Avoid-v0"``)::

    import gymnasium
    import apfnav.envs
    env = gymnasium.make("apfnav/Avoid-v0", scenario="deadlock-2d")
    env = gymnasium.make("apfnav/Avoid-v0", generator="random_circles", seeds=range(100))

Gymnasium 1.x has no plugin entry points; without importing apfnav first, name the module
in the id: ``gymnasium.make("apfnav.envs:apfnav/Avoid-v0", ...)``. See ``docs/gym.md``.
"""

from __future__ import annotations

from apfnav.errors import require

require("gymnasium", "gym")

import gymnasium  # noqa: E402

from apfnav.envs.avoid import AvoidEnv, Reward, observation_layout  # noqa: E402
from apfnav.envs.baseline import PotentialPolicy, VectorPotentialPolicy  # noqa: E402
from apfnav.envs.worlds import suite_seeds  # noqa: E402

__all__ = ["ENV_ID", "AvoidEnv", "PotentialPolicy", "Reward", "VectorPotentialPolicy",
           "observation_layout", "register", "suite_seeds"]

ENV_ID = "apfnav/Avoid-v0"
"""The id of :class:`AvoidEnv` in Gymnasium's registry."""


def register() -> None:
    """Register :data:`ENV_ID` with Gymnasium (done on import; again is a no-op)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="apfnav.envs.avoid:AvoidEnv")


register()
