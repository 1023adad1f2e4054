"""Suites: TOML files listing the scenarios, controllers and seeds of a batch.

>>> from apfnav.experiments.suites import load_suite
>>> suite = load_suite("forest-3d")        # a shipped suite, or the path of a .toml file
>>> runs = suite.runs()                    # doctest: +SKIP  (generates the scenarios)

See ``docs/batch.md`` for the file format. Errors are :class:`apfnav.errors.SuiteError`
naming the file and the field.
"""

from __future__ import annotations

from apfnav.experiments.suites.schema import (
    GENERATOR_SEED_STRIDE,
    RunSpec,
    Suite,
    builtin_suites,
    config_hash,
    load_suite,
    parse_suite,
)

__all__ = [
    "GENERATOR_SEED_STRIDE",
    "RunSpec",
    "Suite",
    "builtin_suites",
    "config_hash",
    "load_suite",
    "parse_suite",
]
