"""The worlds of a tuning run: the suite, its ``[tune]`` table, and the split into
training and held-out worlds by generator world index.

The **world index** of a scenario is its index ``k`` in its generator block (the world
generated with seed ``block_seed * GENERATOR_SEED_STRIDE + k``); a ``builtin`` or
``file`` entry is world 0 of its own entry. So ``--train 0:20`` takes the first 20
worlds of *every* block (20 sphere forests and 20 pillar fields of ``forest-3d-beams``),
and a world keeps its index, and its split, when a block's ``count`` grows. The suite's
``seeds`` (the sensor-noise seeds) are not what is split: every world is run with every
seed of the suite, in training as in the held-out evaluation.

A suite file may state the split in a ``[tune]`` table (the rest of the file is an
ordinary suite)::

    [tune]
    train = "0:40"      # world indices 0..39 of each block
    holdout = "40:100"  # world indices 40..99 (default: every other world)

``--train`` / ``--holdout`` on the command line replace it. Ranges are half-open
``A:B`` (``A < B``, integers >= 0); the two sets must not overlap.
"""

from __future__ import annotations

import os
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from apfnav.errors import ConfigError, unknown_names

__all__ = ["World", "WorldRange", "WorldSplit", "load_tune_suite", "parse_range",
           "split_worlds", "suite_worlds"]

_TUNE_KEYS = ("train", "holdout")


@dataclass(frozen=True)
class WorldRange:
    """Half-open range of world indices ``start <= k < stop``."""

    start: int
    stop: int

    def __contains__(self, k: int) -> bool:
        return self.start <= k < self.stop

    def __str__(self) -> str:
        return f"{self.start}:{self.stop}"

    def overlaps(self, other: WorldRange) -> bool:
        return self.start < other.stop and other.start < self.stop


def parse_range(text: Any, option: str) -> WorldRange:
    """``"A:B"`` (or ``[A, B]``) as a :class:`WorldRange`.

    Raises:
        ConfigError: ``option: expected A:B ...``.
    """
    if isinstance(text, list | tuple) and len(text) == 2:
        parts = list(text)
    elif isinstance(text, str) and text.count(":") == 1:
        parts = text.split(":")
    else:
        raise ConfigError(f"{option}: expected world indices as A:B (half-open, e.g. 0:40), "
                          f"got {text!r}")
    try:
        start, stop = (int(str(p).strip()) for p in parts)
    except ValueError:
        raise ConfigError(f"{option}: expected integers A:B, got {text!r}") from None
    if start < 0 or stop <= start:
        raise ConfigError(f"{option}: expected 0 <= A < B, got {start}:{stop}")
    return WorldRange(start, stop)


@dataclass(frozen=True)
class WorldSplit:
    """Training and held-out world indices (``holdout`` None: every world not in
    ``train``)."""

    train: WorldRange
    holdout: WorldRange | None = None

    def __post_init__(self) -> None:
        if self.holdout is not None and self.train.overlaps(self.holdout):
            raise ConfigError(f"--holdout: {self.holdout} overlaps the training worlds "
                              f"{self.train}; held-out worlds must be worlds no trial sees")

    def is_train(self, k: int) -> bool:
        return k in self.train

    def is_holdout(self, k: int) -> bool:
        return k not in self.train and (self.holdout is None or k in self.holdout)

    def describe(self) -> str:
        hold = str(self.holdout) if self.holdout is not None else "every other index"
        return f"train {self.train}, held-out {hold}"


@dataclass(frozen=True)
class World:
    """One world of the suite.

    Attributes:
        entry: index of its ``[[scenarios]]`` entry.
        index: its world index in the entry (generator block).
        scenario: the :class:`~apfnav.scenarios.Scenario`.
        seeds: the run seeds (the suite's sensor-noise seeds).
    """

    entry: int
    index: int
    scenario: Any
    seeds: tuple[int, ...]

    @property
    def name(self) -> str:
        return str(self.scenario.name)


def suite_worlds(suite: Any) -> list[World]:
    """Every world of ``suite`` with its entry and world index, in expansion order."""
    out: list[World] = []
    counts: dict[int, int] = {}
    for entry, scenario, seeds in suite.scenarios():
        k = counts.get(entry, 0)
        counts[entry] = k + 1
        out.append(World(int(entry), k, scenario, tuple(int(s) for s in seeds)))
    return out


def split_worlds(worlds: list[World], split: WorldSplit) -> tuple[list[World], list[World]]:
    """``(training, held-out)`` worlds.

    Raises:
        ConfigError: no training world, or (with an explicit holdout) no held-out world.
    """
    train = [w for w in worlds if split.is_train(w.index)]
    hold = [w for w in worlds if split.is_holdout(w.index)]
    most = max((w.index for w in worlds), default=-1)
    if not train:
        raise ConfigError(f"--train: no world has an index in {split.train} (the suite's "
                          f"world indices are 0..{most})")
    if split.holdout is not None and not hold:
        raise ConfigError(f"--holdout: no world has an index in {split.holdout} (the "
                          f"suite's world indices are 0..{most})")
    return train, hold


def _tune_table(data: Mapping[str, Any], source: str) -> dict[str, Any]:
    table = data.get("tune", {})
    if not isinstance(table, Mapping):
        raise ConfigError(f"{source}: tune: expected a table (train, holdout), got {table!r}")
    for key in table:
        if key not in _TUNE_KEYS:
            raise ConfigError(f"{source}: tune." + unknown_names([str(key)], list(_TUNE_KEYS),
                                                                 "key"))
    return dict(table)


def load_tune_suite(name_or_path: str | os.PathLike[str]) -> tuple[Any, dict[str, Any]]:
    """``(suite, tune table)``: a shipped suite by name (no ``[tune]`` table) or a suite
    file whose optional ``[tune]`` table is taken out before the rest is loaded as a
    suite (:func:`apfnav.experiments.suites.parse_suite`).

    Raises:
        SuiteError: as :func:`~apfnav.experiments.suites.load_suite`.
        ConfigError: a malformed ``[tune]`` table.
    """
    from apfnav.experiments.suites import builtin_suites, load_suite, parse_suite

    if isinstance(name_or_path, str) and name_or_path in builtin_suites():
        return load_suite(name_or_path), {}
    path = Path(name_or_path)
    if not path.is_file():
        return load_suite(name_or_path), {}  # its error: unknown name, missing file
    try:
        data = tomllib.loads(path.read_bytes().decode("utf-8-sig"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError, OSError):
        return load_suite(name_or_path), {}  # the suite loader's error names the file
    if "tune" not in data:
        return load_suite(path), {}
    from apfnav.scenarios.toml_writer import dump_toml

    table = _tune_table(data, str(path))
    rest = {k: v for k, v in data.items() if k != "tune"}
    return parse_suite(dump_toml(rest), str(path), path.parent), table


def resolve_split(table: Mapping[str, Any], train: str | None,
                  holdout: str | None) -> WorldSplit:
    """The split from ``--train`` / ``--holdout`` (when given) or the suite's ``[tune]``
    table.

    Raises:
        ConfigError: no training range anywhere, or a malformed range.
    """
    t = train if train is not None else table.get("train")
    h = holdout if holdout is not None else table.get("holdout")
    t_opt = "--train" if train is not None else "tune.train"
    h_opt = "--holdout" if holdout is not None else "tune.holdout"
    if t is None:
        raise ConfigError("--train: the suite states no split: give --train A:B (world "
                          "indices the trials see) and optionally --holdout C:D, or a "
                          "[tune] table in the suite file")
    return WorldSplit(parse_range(t, t_opt), None if h is None else parse_range(h, h_opt))
