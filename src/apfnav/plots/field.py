"""The potential field of a scenario with its moving directions: the paper's Figure 1.

What is drawn (a documented choice, the field is not unique: it depends on what the
robot has stored):

- The obstacle coordinates are the **true obstacle outlines** in the plane, sampled
  every ``merge_distance`` (the controller memory's resolution): the field a robot that
  had seen every obstacle completely would compute. In a 3D scenario the plane is the
  horizontal slice ``z = start z`` and the outlines are the obstacles' cross-sections
  there (a seabed below the slice does not appear).
- Constant weights, eq. 3 exactly: the controller's nominal weight of one stored
  coordinate (``W`` of :mod:`apfnav.control.weights`, before its position-dependent factors) and
  the destination weight ``w_d * r_d0^2`` at the start distance ``r_d0`` (see
  :func:`apfnav.control.weights.goal_weight`), from the scenario's ``ControllerConfig``; the
  plain potential uses these same weights.
- Colours: P of eq. 3 on a symmetric-log scale (it diverges at every coordinate and at
  the goal), with contour lines; arrows: ``-grad P`` of eq. 4, normalised (the moving
  direction); the equilibrium point on the start-goal line, if any (where the goal-ward
  component of ``-grad P`` changes sign: the deadlock of the plain method); and one
  potential-method path on top, with its escape segments.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from apfnav.control.field import gradient, potential
from apfnav.control.weights import goal_weight
from apfnav.errors import InputError
from apfnav.plots import style
from apfnav.plots.paths import draw_endpoints, draw_run
from apfnav.plots.shapes import draw_top, view_limits
from apfnav.sim.simulate import make_controller, simulate
from apfnav.sim.world import Heightfield

__all__ = ["plot_field", "field_setup", "outline_points", "slice_range", "check_slice_z"]


def outline_points(world: Any, xlim: tuple[float, float], ylim: tuple[float, float],
                   spacing: float, z: float | None = None, cells: int = 500) -> np.ndarray:
    """Points every ``spacing`` m on the obstacle outlines in the plane, (M, 2).

    The outlines are the zero level of the world's signed distance on a grid of
    ``cells`` cells along the longer side of the box ``xlim`` x ``ylim`` (in 3D on the
    plane at height ``z``), so every obstacle type is handled the same way.
    """
    import contourpy

    w = xlim[1] - xlim[0]
    h = ylim[1] - ylim[0]
    step = max(w, h) / cells
    xs = np.arange(xlim[0], xlim[1] + step / 2, step)
    ys = np.arange(ylim[0], ylim[1] + step / 2, step)
    X, Y = np.meshgrid(xs, ys)
    pts = np.column_stack([X.ravel(), Y.ravel()])
    if z is not None:
        pts = np.column_stack([pts, np.full(pts.shape[0], float(z))])
    sd = world.signed_distance(pts).reshape(X.shape) if len(world) else np.full(X.shape, 1.0)
    lines = contourpy.contour_generator(xs, ys, sd).lines(0.0)
    out = []
    for line in lines:
        line = np.asarray(line, dtype=float)
        if line.shape[0] < 2:
            continue
        seg = np.linalg.norm(np.diff(line, axis=0), axis=1)
        s = np.concatenate([[0.0], np.cumsum(seg)])
        n = max(int(np.floor(s[-1] / spacing)), 1)
        t = np.linspace(0.0, s[-1], n, endpoint=False) if s[-1] > 0 else np.zeros(1)
        out.append(np.column_stack([np.interp(t, s, line[:, 0]), np.interp(t, s, line[:, 1])]))
    return np.concatenate(out) if out else np.empty((0, 2))


def slice_range(scenario: Any) -> tuple[float, float]:
    """Heights (m) a horizontal slice of the 3D ``scenario`` may be drawn at.

    The scenario's vertical extent (the start, the goal and the obstacles' bounding
    boxes) widened by the sensor range on either side: farther from everything than the
    sensor reaches, a slice shows nothing of the scenario.
    """
    zs = [float(scenario.start_position[2]), float(scenario.goal_position[2])]
    if len(scenario.obstacles):
        lo, hi = scenario.build_world().bounds()
        zs += [float(v) for v in (lo[2], hi[2]) if math.isfinite(float(v))]
    reach = float(scenario.sensor.range)
    return min(zs) - reach, max(zs) + reach


def check_slice_z(scenario: Any, z: Any, name: str = "z") -> float | None:
    """``z`` as a float after checking it suits ``scenario`` (``None`` stays ``None``).

    Raises:
        InputError: naming ``name``: a ``z`` for a 2D scenario (it is drawn in its own
            plane), a ``z`` that is not a finite number, or one outside
            :func:`slice_range`.
    """
    if z is None:
        return None
    if scenario.dimension != 3:
        raise InputError(f"{name}: not applicable to the 2D scenario {scenario.name!r} (its "
                         f"field is drawn in its own plane); leave {name} out")
    try:
        zf = float(z)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected a height in m, got {z!r}") from None
    if not math.isfinite(zf):
        raise InputError(f"{name}: expected a finite height in m, got {z!r}")
    lo, hi = slice_range(scenario)
    if not lo <= zf <= hi:
        raise InputError(
            f"{name}: expected a height in [{lo:g}, {hi:g}] m for {scenario.name!r} (its "
            f"start, goal and obstacles, widened by the sensor range "
            f"{float(scenario.sensor.range):g} m), got z = {zf:g} m")
    return zf


def _lift(xy: np.ndarray, z: float | None) -> np.ndarray:
    """(..., 2) plane points as (..., 3) points at height ``z`` (unchanged if None)."""
    if z is None:
        return xy
    return np.concatenate([xy, np.full(xy.shape[:-1] + (1,), float(z))], axis=-1)


def field_setup(scenario: Any) -> dict[str, float]:
    """Weights and lengths of the figure for ``scenario`` (see the module docstring).

    ``w_o`` is the nominal weight of one stored coordinate of the scenario's
    :class:`~apfnav.AvoidanceController` (before its position-dependent factors), ``w_d``
    the destination weight at the start distance.
    """
    ctrl = make_controller("potential", scenario)
    cfg = ctrl.config.resolved()
    base = cfg.w_o * cfg.reaction_distance**2  # W of apfnav.control.weights
    r0 = float(np.linalg.norm(scenario.goal_position - scenario.start_position))
    return {
        "w_o": float(base),
        "w_d": float(goal_weight(r0, cfg.w_d, cfg.near_goal_distance)),
        "spacing": float(cfg.merge_distance),
        "min_distance": float(cfg.min_distance),
        "sensor_range": float(cfg.sensor_range),
    }


def _equilibrium(start: np.ndarray, goal: np.ndarray, obs: np.ndarray, setup: dict,
                 world: Any, z: float | None) -> np.ndarray | None:
    """First point on the start-goal segment where -grad P stops pointing goal-ward."""
    s, g = start[:2], goal[:2]
    u = g - s
    L = float(np.linalg.norm(u))
    if L <= 0 or obs.shape[0] == 0:
        return None
    u = u / L
    t = np.linspace(0.0, L, 2001)
    line = s + t[:, None] * u
    q = _lift(line, z)
    v = -gradient(q, _lift(obs, z), _lift(g, z), setup["w_o"], setup["w_d"],
                  min_distance=setup["min_distance"])
    along = v[:, :2] @ u
    free = world.signed_distance(q) > 0 if len(world) else np.ones(line.shape[0], bool)
    flip = np.flatnonzero((along[:-1] > 0) & (along[1:] <= 0) & free[:-1] & free[1:])
    return line[flip[0]] if flip.size else None


def plot_field(scenario: Any, path: Any = None, *, result: Any = None,
               z: float | None = None, resolution: int = 220, arrows: int = 30,
               seed: int = 0, title: str | None = None, width: float = 10.0,
               dpi: float = 150):
    """Figure 1: the potential field of ``scenario`` with ``-grad P`` arrows and a path.

    Args:
        scenario: a :class:`~apfnav.scenarios.Scenario`, built-in name or TOML path.
        path: save the figure there (written atomically) if given.
        result: the potential-method run to draw on top; default: simulate one (seed
            ``seed``). ``None`` results are simulated, other controllers are drawn too.
        z: height of the horizontal slice of a 3D scenario, m (default: the start's z;
            checked with :func:`check_slice_z`: finite, within :func:`slice_range`, and
            only for a 3D scenario).
        resolution: grid cells of the colour map along the longer side.
        arrows: arrows along the longer side.
        title: figure title.
        width: figure width, inches.
        dpi: resolution of the saved file.

    Returns:
        the :class:`matplotlib.figure.Figure`.
    """
    from matplotlib import colors

    from apfnav.scenarios import Scenario, load_scenario  # pydantic: the sim extra

    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    z = check_slice_z(scenario, z)
    if result is None:
        result = simulate(scenario, "potential", seed)
    world = result.world
    dim = scenario.dimension
    if dim == 3 and z is None:
        z = float(scenario.start_position[2])
    zq = z if dim == 3 else None
    setup = field_setup(scenario)

    pts = [result.trajectory.position[:, :2], scenario.start_position[None, :2],
           scenario.goal_position[None, :2]]
    g2 = scenario.goal_position[:2]
    pts.append(np.vstack([g2 - scenario.goal.radius, g2 + scenario.goal.radius]))
    flat = _FlatWorld(world, zq)
    xl, yl = view_limits(pts, flat, (0, 1), reach=0.15)
    xr = xl[1] - xl[0]
    xl, yl = view_limits(pts, flat, (0, 1), reach=0.15, min_extent=0.45 * xr)
    R = setup["sensor_range"]
    obs = outline_points(world, (xl[0] - R, xl[1] + R), (yl[0] - R, yl[1] + R),
                         setup["spacing"], zq)

    # colour map and contour lines of P on a regular grid
    longer = max(xl[1] - xl[0], yl[1] - yl[0])
    h = longer / resolution
    xs = np.arange(xl[0], xl[1] + h / 2, h)
    ys = np.arange(yl[0], yl[1] + h / 2, h)
    X, Y = np.meshgrid(xs, ys)
    Q = _lift(np.stack([X, Y], axis=-1), zq)
    obs_q, dest_q = _lift(obs, zq), _lift(g2, zq)
    P = potential(Q, obs_q, dest_q, setup["w_o"], setup["w_d"],
                  min_distance=setup["min_distance"])
    inside = world.signed_distance(Q.reshape(-1, Q.shape[-1])).reshape(X.shape) < 0 \
        if len(world) else np.zeros(X.shape, bool)
    valid = P[~inside]
    if valid.size == 0:
        where = f"the slice z = {zq:g} m" if zq is not None else "the plotted region"
        raise InputError(f"z: {where} lies inside the obstacles everywhere; choose a height "
                         f"in the water")
    # colour bands at quantiles of P: P spans orders of magnitude (it diverges at the
    # goal and at every coordinate), equal-area bands show the shape of the whole field
    levels = np.unique(np.quantile(valid, np.linspace(0.01, 0.99, 21)))
    if levels.size < 2:
        levels = np.array([valid.min(), valid.max() + 1e-12])
    norm = colors.BoundaryNorm(levels, 256, extend="both")

    yr = yl[1] - yl[0]
    height = float(np.clip(width * 0.86 * yr / xr + 1.9, 3.5, 11.0))
    fig = style.new_figure((width, height))
    ax = fig.add_subplot()
    Pm = np.ma.masked_where(inside, P)
    bands = ax.contourf(X, Y, Pm, levels=levels, norm=norm, cmap="viridis", extend="both",
                        zorder=0)
    ax.contour(X, Y, Pm, levels=levels, colors="white", linewidths=0.4, alpha=0.5,
               linestyles="solid",
               zorder=1)
    cb = fig.colorbar(bands, ax=ax, shrink=0.9, pad=0.01)
    cb.set_ticks(levels[::4])
    cb.set_ticklabels([f"{v:.3g}" for v in levels[::4]])
    cb.set_label("potential P of eq. 3 (bands at quantiles)")

    # -grad P arrows, normalised
    step = longer / arrows
    ax_ = np.arange(xl[0] + step / 2, xl[1], step)
    ay_ = np.arange(yl[0] + step / 2, yl[1], step)
    AX, AY = np.meshgrid(ax_, ay_)
    A = _lift(np.stack([AX, AY], axis=-1), zq)
    V = -gradient(A, obs_q, dest_q, setup["w_o"], setup["w_d"],
                  min_distance=setup["min_distance"])
    V = V[..., :2]
    n = np.linalg.norm(V, axis=-1)
    a_in = world.signed_distance(A.reshape(-1, A.shape[-1])).reshape(AX.shape) < 0 \
        if len(world) else np.zeros(AX.shape, bool)
    keep = (n > 0) & ~a_in
    U = np.where(keep, V[..., 0] / np.where(n > 0, n, 1.0), np.nan)
    W = np.where(keep, V[..., 1] / np.where(n > 0, n, 1.0), np.nan)
    ax.quiver(AX, AY, U, W, color="white", alpha=0.85, pivot="mid", angles="xy",
              scale_units="xy", scale=1.0 / (0.6 * step), width=0.0022, headwidth=4,
              zorder=2)

    # obstacles (true shapes in 2D, the cross-section in a 3D slice) and their samples
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles: dict[str, Any] = {}
    if dim == 2:
        draw_top(ax, world, zorder=3)
    elif inside.any():
        ax.contourf(X, Y, inside.astype(float), levels=[0.5, 1.5],
                    colors=[style.OBSTACLE["facecolor"]], alpha=0.9, zorder=3)
        ax.contour(X, Y, inside.astype(float), levels=[0.5],
                   colors=[style.OBSTACLE["edgecolor"]], linewidths=1.0, zorder=3)
    if len(world) and (dim == 2 or inside.any()):
        handles["obstacle"] = Patch(**style.OBSTACLE, label="obstacle" if dim == 2 else
                                    f"obstacle cross-section at z = {zq:g} m")
    vis = obs[(obs[:, 0] >= xl[0]) & (obs[:, 0] <= xl[1]) & (obs[:, 1] >= yl[0])
              & (obs[:, 1] <= yl[1])]
    if vis.shape[0]:
        ax.scatter(vis[:, 0], vis[:, 1], s=5, color="black", zorder=4, linewidths=0)
        handles["samples"] = Line2D([], [], marker="o", linestyle="none", markersize=3,
                                    color="black",
                                    label=f"obstacle coordinates (every {setup['spacing']:.2g} m)")
    eq = _equilibrium(scenario.start_position, scenario.goal_position, obs, setup, world, zq)
    if eq is not None:
        ax.plot(eq[0], eq[1], marker="o", markersize=11, markerfacecolor="none",
                markeredgecolor="red", markeredgewidth=2.2, zorder=8)
        handles["equilibrium"] = Line2D([], [], marker="o", linestyle="none", markersize=10,
                                        markerfacecolor="none", markeredgecolor="red",
                                        markeredgewidth=2.2,
                                        label="equilibrium on the start-goal line (deadlock)")
    draw_run([(ax, (0, 1))], result, style.color(result.controller),
              style.label(result.controller), show_hits=False,
              show_escape=style.counts_escapes(result.controller), handles=handles,
              outline=True)
    draw_endpoints(ax, scenario, 0, 1, handles)
    handles["arrows"] = Line2D([], [], marker=r"$\rightarrow$", linestyle="none",
                               markersize=12, color="black",
                               label="moving direction -grad P (eq. 4), normalised")

    ax.set_xlim(*xl)
    ax.set_ylim(*yl)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if title is None:
        where = "" if dim == 2 else f", horizontal slice z = {zq:g} m"
        title = f"{scenario.name}: potential field and moving direction{where}"
    ax.set_title(f"{title}\nweights: w_o = {setup['w_o']:.3g} per coordinate, "
                 f"w_d = {setup['w_d']:.3g} (eq. 3)", fontsize=10)
    order = [k for k in handles if k.startswith("run:")] + [
        k for k in ("start", "goal", "obstacle", "samples", "arrows", "equilibrium",
                    "escape", "collided", "timeout") if k in handles]
    fig.legend(handles=[handles[k] for k in order], loc="outside lower center", ncols=2,
               fontsize=8, frameon=False)
    return style.finish(fig, path, dpi)


class _FlatWorld:
    """The obstacles of ``world`` that reach the plane, with 2D bounds (for limits)."""

    def __init__(self, world: Any, z: float | None) -> None:
        self._items = []
        for ob in world:
            if z is None:
                self._items.append(ob.bounds())
                continue
            if isinstance(ob, Heightfield):
                continue
            lo, hi = ob.bounds()
            if lo[2] <= z <= hi[2]:
                self._items.append((lo[:2], hi[:2]))

    def __iter__(self):
        return iter(_Bounds(lo, hi) for lo, hi in self._items)


class _Bounds:
    def __init__(self, lo: np.ndarray, hi: np.ndarray) -> None:
        self._b = (np.asarray(lo)[:2], np.asarray(hi)[:2])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self._b
