"""Shared look of the apfnav figures, and the lazy matplotlib entry point.

Figures are built on :class:`matplotlib.figure.Figure` with the Agg canvas directly, never
through ``pyplot``: no global backend is switched, nothing opens a window, and the
figures work the same in scripts, tests and notebooks. matplotlib is imported only
when a figure is made (:func:`new_figure`), so ``import apfnav`` and ``apfnav --help``
stay light; without it a :class:`~apfnav.errors.MissingExtraError` names the ``plot``
extra.

Colours follow the paper: sequential operation in red, the potential method in blue.
Each controller's colour and legend label come from its registry entry
(:mod:`apfnav.control.registry`), a user's controller's too.
"""

from __future__ import annotations

from typing import Any

from apfnav.errors import ConfigError, require
from apfnav.io import save_figure
from apfnav.sim.controllers import RegistryView, resolve

__all__ = [
    "COLORS",
    "LABELS",
    "OBSTACLE",
    "SEABED",
    "SURFACE",
    "GOAL",
    "ESCAPE",
    "HITS",
    "color",
    "counts_escapes",
    "label",
    "new_figure",
]

COLORS = RegistryView("color")
"""Line colour per registered controller name (None: the fallback palette)."""

LABELS = RegistryView("label")
"""Legend label per registered controller name."""

OBSTACLE = {"facecolor": "#9a9a9a", "edgecolor": "#3c3c3c", "alpha": 0.55, "linewidth": 1.0}
"""Patch style of an obstacle (its true shape, footprint or profile)."""

SEABED = {"facecolor": "#d8c39a", "edgecolor": "#8a6d3b", "alpha": 0.8, "linewidth": 1.2}
"""Style of the seabed (a heightfield) in side views."""

SURFACE = "#3a8fd9"
"""Colour of the sea surface (z = 0) in side views."""

GOAL = "#2a9d3a"
"""Colour of the goal marker and its arrival circle."""

ESCAPE = "#b07cd8"
"""Highlight colour of the potential controller's deadlock-escape segments."""

HITS = "#505050"
"""Colour of the sensor's detection points."""

_FALLBACK = ["#6a3d9a", "#1b9e77", "#7f7f7f", "#a6761d", "#e7298a"]


def _entry(controller: str) -> Any:
    """The registry entry of ``controller`` (a name or ``"package.module:factory"``), or
    None."""
    if not controller:
        return None
    try:
        return resolve(controller)
    except ConfigError:
        return None


def color(controller: str, index: int = 0) -> str:
    """The colour of ``controller`` (a fixed palette for others, by ``index``)."""
    entry = _entry(controller)
    if entry is not None and entry.color:
        return entry.color
    return _FALLBACK[index % len(_FALLBACK)]


def counts_escapes(controller: str) -> bool:
    """Whether ``controller`` reports deadlock escapes (its figures highlight them)."""
    entry = _entry(controller)
    return bool(entry is not None and entry.escapes)


def label(controller: str) -> str:
    """The legend label of ``controller`` (the name itself when it has no entry)."""
    entry = _entry(controller)
    return entry.label if entry is not None else controller


def new_figure(figsize: tuple[float, float], **kwargs: Any):
    """A new Agg-backed :class:`~matplotlib.figure.Figure` with constrained layout."""
    require("matplotlib", "plot")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    kwargs.setdefault("layout", "constrained")
    fig = Figure(figsize=figsize, **kwargs)
    FigureCanvasAgg(fig)
    return fig


def finish(fig: Any, path: Any, dpi: float) -> Any:
    """Save ``fig`` atomically to ``path`` (if given) and return it."""
    if path is not None:
        save_figure(fig, path, dpi=dpi)
    return fig
