"""Fit a controller parameter set on a suite's training worlds, prove it on held-out ones
(``apfnav tune``, ``docs/tune.md``).

>>> from apfnav.experiments.tune import tune
>>> res = tune("forest-3d-beams", trials=100, study="tune.sqlite", out="tune",
...            train="0:20", holdout="20:60", workers=2)            # doctest: +SKIP

Modules: :mod:`~apfnav.experiments.tune.space` (what is searched),
:mod:`~apfnav.experiments.tune.worlds` (the split), :mod:`~apfnav.experiments.tune.mapping`
(a trial's values -> each world's overrides), :mod:`~apfnav.experiments.tune.objective`
(the score), :mod:`~apfnav.experiments.tune.study` (Optuna storage, seeding, resume),
:mod:`~apfnav.experiments.tune.report` (outputs), :mod:`~apfnav.experiments.tune.run`
(:func:`tune`). Optuna is imported only when a study is opened (the ``tune`` extra).
"""

from __future__ import annotations

from typing import Any

__all__ = ["CATALOGUE", "Space", "TuneResult", "default_space", "load_space", "tune"]

_LAZY = {
    "CATALOGUE": "space",
    "Space": "space",
    "default_space": "space",
    "load_space": "space",
    "TuneResult": "run",
    "tune": "run",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
