"""Where an environment's episodes take place: one scenario, or a generator over seeds.

:func:`world_source` checks the arguments of :class:`~apfnav.envs.avoid.AvoidEnv` (a
scenario, or a generator with its parameters and world seeds) and returns a
:class:`WorldSource` that gives the :class:`~apfnav.scenarios.Scenario` of a world seed,
generating each world once (a generated world is a pure function of its seed and
parameters, so the worlds are those ``apfnav batch`` runs for the same seeds).
:func:`suite_seeds` gives the world seeds of a suite's generator block.
"""

from __future__ import annotations

import os
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from apfnav.errors import ConfigError
from apfnav.experiments.suites.schema import GENERATOR_SEED_STRIDE
from apfnav.scenarios import bounds as lim
from apfnav.scenarios.generators import GENERATORS, Generator, generate
from apfnav.scenarios.loader import load_scenario
from apfnav.scenarios.schema import Scenario

__all__ = ["DEFAULT_SCENARIO", "DEFAULT_SEEDS", "WorldSource", "suite_seeds", "world_source"]

DEFAULT_SCENARIO = "deadlock-2d"
"""The scenario of an environment made with no ``scenario`` and no ``generator``."""

DEFAULT_SEEDS = range(1000)
"""World seeds of a generator environment made without ``seeds``."""

_CACHE = 256  # generated scenarios kept per source (each is small: a few kB of tables)


def suite_seeds(seed: int, count: int) -> range:
    """The world seeds of a suite's generator block ``seed = seed, count = count``
    (``seed * GENERATOR_SEED_STRIDE + i`` for ``i < count``, as ``apfnav batch``
    generates them)."""
    s = _seed(seed, "seed")
    if isinstance(count, bool) or not isinstance(count, int | np.integer) or not (
            1 <= count <= GENERATOR_SEED_STRIDE):
        raise ConfigError(f"count: expected an integer in [1, {GENERATOR_SEED_STRIDE}], "
                          f"got {count!r}")
    start = s * GENERATOR_SEED_STRIDE
    if start + int(count) - 1 > lim.MAX_SEED:
        raise ConfigError(f"seed: block {s} has world seeds beyond {lim.MAX_SEED}")
    return range(start, start + int(count))


def _seed(value: Any, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or not (
            0 <= value <= lim.MAX_SEED):
        raise ConfigError(f"{name}: expected an integer in [0, {lim.MAX_SEED}], got {value!r}")
    return int(value)


def _seeds(value: Any) -> range | tuple[int, ...]:
    """``seeds`` as a non-empty range or tuple of distinct valid seeds."""
    if isinstance(value, range):
        if len(value) == 0:
            raise ConfigError(f"seeds: expected at least one world seed, got an empty {value!r}")
        lo, hi = min(value[0], value[-1]), max(value[0], value[-1])
        if lo < 0 or hi > lim.MAX_SEED:
            raise ConfigError(f"seeds: expected world seeds in [0, {lim.MAX_SEED}], got "
                              f"{value!r}")
        return value
    if isinstance(value, int | np.integer) and not isinstance(value, bool):
        return (_seed(value, "seeds"),)
    if isinstance(value, str | bytes) or not isinstance(value, Sequence | np.ndarray):
        raise ConfigError(f"seeds: expected a range, a sequence of integers or one integer, "
                          f"got {value!r}")
    out = tuple(_seed(s, f"seeds[{i}]") for i, s in enumerate(value))
    if not out:
        raise ConfigError("seeds: expected at least one world seed, got an empty sequence")
    if len(set(out)) != len(out):
        raise ConfigError(f"seeds: expected distinct world seeds, got {list(out)}")
    return out


@dataclass(eq=False)
class WorldSource:
    """The scenarios an environment draws its episodes from.

    Attributes:
        fixed: the one scenario, or None for a generator source.
        generator: the generator, or None.
        params: the generator's parameters (validated, as given).
        seeds: the world seeds (a range or a tuple), or None for a fixed scenario.
    """

    fixed: Scenario | None
    generator: Generator | None = None
    params: Mapping[str, Any] = field(default_factory=dict)
    seeds: range | tuple[int, ...] | None = None
    _cache: OrderedDict[int, Scenario] = field(default_factory=OrderedDict, repr=False)

    @property
    def label(self) -> str:
        """The scenario's name, or ``generator[first..last]``."""
        if self.fixed is not None:
            return str(self.fixed.name)
        assert self.generator is not None and self.seeds is not None
        return f"{self.generator.name}[{self.seeds[0]}..{self.seeds[-1]}]"

    def pick(self, rng: np.random.Generator) -> int | None:
        """A world seed drawn uniformly from :attr:`seeds` with ``rng`` (None when fixed;
        ``rng`` is drawn from either way, so the draws that follow do not depend on it)."""
        n = 1 if self.seeds is None else len(self.seeds)
        k = int(rng.integers(n))
        return None if self.seeds is None else int(self.seeds[k])

    def scenario(self, world_seed: int | None) -> Scenario:
        """The scenario of ``world_seed`` (None for a fixed scenario).

        Raises:
            ConfigError: a world seed with a fixed scenario, or one not in :attr:`seeds`.
        """
        if self.fixed is not None:
            if world_seed is not None:
                raise ConfigError(f"world_seed: this environment runs the one scenario "
                                  f"{self.fixed.name!r}, got world_seed={world_seed!r}")
            return self.fixed
        assert self.generator is not None and self.seeds is not None
        seed = _seed(world_seed, "world_seed")
        if seed not in self.seeds:
            raise ConfigError(f"world_seed: {seed} is not one of this environment's seeds "
                              f"({_describe(self.seeds)})")
        hit = self._cache.get(seed)
        if hit is None:
            hit = self.generator(seed, **self.params)
            self._cache[seed] = hit
            if len(self._cache) > _CACHE:
                self._cache.popitem(last=False)
        else:
            self._cache.move_to_end(seed)
        return hit


def _describe(seeds: range | tuple[int, ...]) -> str:
    if isinstance(seeds, range):
        return repr(seeds)
    shown = ", ".join(map(str, seeds[:8]))
    return f"[{shown}{', ...' if len(seeds) > 8 else ''}]"


def world_source(scenario: Any = None, generator: str | None = None,
                 seeds: Any = None, params: Mapping[str, Any] | None = None) -> WorldSource:
    """The :class:`WorldSource` of an environment's arguments.

    Args:
        scenario: a :class:`~apfnav.scenarios.Scenario`, a built-in name or a TOML path
            (default :data:`DEFAULT_SCENARIO` when no ``generator`` is given).
        generator: a name of :data:`~apfnav.scenarios.generators.GENERATORS`.
        seeds: the generator's world seeds: a ``range``, a sequence of distinct integers
            or one integer (default :data:`DEFAULT_SEEDS`; see :func:`suite_seeds`).
        params: the generator's parameters (as in a suite's generator block).

    Raises:
        ScenarioError: an unknown scenario name or a file that does not load.
        ConfigError: both or neither of ``scenario`` and ``generator`` meaningfully given,
            an unknown generator or parameter, bad seeds.
    """
    if generator is None:
        if seeds is not None:
            raise ConfigError("seeds: world seeds are for a generator; give generator=NAME "
                              "(or leave seeds out with a scenario)")
        if params:
            raise ConfigError("params: generator parameters need generator=NAME")
        if scenario is None:
            scenario = DEFAULT_SCENARIO
        if not isinstance(scenario, Scenario):
            if not isinstance(scenario, str | os.PathLike):
                raise ConfigError(f"scenario: expected a Scenario, a built-in name or a TOML "
                                  f"path, got {scenario!r}")
            scenario = load_scenario(scenario)
        return WorldSource(scenario)
    if scenario is not None:
        raise ConfigError(f"scenario: give either scenario or generator, not both (got "
                          f"scenario={scenario!r}, generator={generator!r})")
    if not isinstance(generator, str):
        raise ConfigError(f"generator: expected a generator name, got {generator!r}")
    if params is not None and not isinstance(params, Mapping):
        raise ConfigError(f"params: expected a table of generator parameters, got {params!r}")
    p = dict(params or {})
    if generator not in GENERATORS:
        generate(generator)  # raises the ConfigError with the suggestion
    gen = GENERATORS[generator]
    gen.resolve(p)  # raises a ConfigError naming the first bad parameter
    return WorldSource(None, gen, p, _seeds(DEFAULT_SEEDS if seeds is None else seeds))
