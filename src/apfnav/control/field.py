"""Potential functions (paper eq. 1-3) and their gradient (eq. 4).

Pure functions on numpy arrays, valid in any dimension D (2 or 3 in practice).

    P_o(x) = 1 / |x - x_o|                      (eq. 1, one per obstacle coordinate)
    P_d(x) = -1 / |x - x_d|                     (eq. 2, the destination)
    P(x)   = sum_o w_o P_o(x) + w_d P_d(x)      (eq. 3)
    grad P = sum_o -w_o (x - x_o) / r_o^3 + w_d (x - x_d) / r_d^3

The moving direction of eq. 4 is ``-gradient(...)``, normalised.

Singularities: ``1/r`` diverges at an obstacle coordinate and at the destination. Inside
a ball of radius ``min_distance`` (default :data:`DEFAULT_MIN_DISTANCE`) each term is
replaced by the potential of a uniform ball of that radius,
``(3 r_min^2 - r^2) / (2 r_min^3)``, which equals ``1/r`` at ``r = r_min``, has a
continuous gradient ``-(x - x_o) / r_min^3`` and is finite everywhere. Exactly at an
obstacle coordinate (or at the destination) that term's gradient is zero.

Units: metres; weights are dimensionless multipliers as in the paper, so a potential has
units of 1/m and a gradient of 1/m^2.

The clearance law (:func:`clearance_potential`, :func:`clearance_repulsion`) is an
alternative to eq. 1 for a vehicle of finite size among dense obstacles (the controller's
``repulsion_law = "clearance"``): ``P_c = (1/s - 1/s_0)^2 / 2`` on the hull clearance ``s``,
zero beyond ``s_0``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from apfnav.control import jit
from apfnav.errors import InputError

__all__ = ["DEFAULT_MIN_DISTANCE", "potential", "gradient", "direction", "attraction",
           "repulsion", "repulsion_inverse", "clearance_potential", "clearance_repulsion",
           "clamped_potential"]

DEFAULT_MIN_DISTANCE = 1e-3
"""Radius (m) inside which 1/r is softened; see the module docstring."""


def _prepare(
    x: ArrayLike,
    obstacles: ArrayLike,
    destination: ArrayLike,
    w_o: ArrayLike,
    w_d: float,
    min_distance: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    x = np.asarray(x, dtype=float)
    if x.ndim < 1:
        raise InputError("x: expected shape (D,) or (..., D), got a scalar")
    D = x.shape[-1]
    obstacles = np.asarray(obstacles, dtype=float)
    if obstacles.size == 0:
        obstacles = obstacles.reshape(0, D)
    if obstacles.ndim != 2 or obstacles.shape[1] != D:
        raise InputError(f"obstacles: expected shape (M, {D}), got {obstacles.shape}")
    destination = np.asarray(destination, dtype=float)
    if destination.shape != (D,):
        raise InputError(f"destination: expected shape ({D},), got {destination.shape}")
    w = np.asarray(w_o, dtype=float)
    if w.ndim == 0:
        w = np.full(obstacles.shape[0], float(w))
    elif w.shape != (obstacles.shape[0],):
        raise InputError(
            f"w_o: expected a scalar or shape ({obstacles.shape[0]},), got {w.shape}"
        )
    if not min_distance > 0:
        raise InputError(f"min_distance: expected > 0, got {min_distance!r}")
    return x, obstacles, destination, w, float(w_d)


def _inverse_distance(r: np.ndarray, r_min: float) -> np.ndarray:
    """1/r outside the softening ball, the uniform-ball potential inside."""
    inside = r < r_min
    out = np.empty_like(r)
    np.divide(1.0, r, out=out, where=~inside)
    out[inside] = (3.0 * r_min**2 - r[inside] ** 2) / (2.0 * r_min**3)
    return out


def _inverse_cube(r: np.ndarray, r_min: float) -> np.ndarray:
    """1/max(r, r_min)^3: the factor of (x - x_o) in the softened gradient."""
    rc = np.maximum(r, r_min)
    return 1.0 / (rc * rc * rc)


def potential(
    x: ArrayLike,
    obstacles: ArrayLike,
    destination: ArrayLike,
    w_o: ArrayLike,
    w_d: float,
    *,
    min_distance: float = DEFAULT_MIN_DISTANCE,
) -> np.ndarray | float:
    """Potential field P of eq. 3 at ``x``.

    Args:
        x: query point(s), shape (D,) or (..., D), m.
        obstacles: obstacle coordinates, shape (M, D), m; M may be 0.
        destination: destination coordinate, shape (D,), m.
        w_o: obstacle weighting coefficient(s), scalar or shape (M,).
        w_d: destination weighting coefficient.
        min_distance: softening radius, m (see the module docstring).

    Returns:
        P, shape ``x.shape[:-1]`` (a float for a single point), 1/m.
    """
    x, obs, dest, w, w_d = _prepare(x, obstacles, destination, w_o, w_d, min_distance)
    r_o = np.linalg.norm(x[..., None, :] - obs, axis=-1)  # (..., M)
    r_d = np.linalg.norm(x - dest, axis=-1)
    p = (_inverse_distance(r_o, min_distance) * w).sum(axis=-1)
    p = p - w_d * _inverse_distance(r_d, min_distance)
    return float(p) if np.ndim(p) == 0 else p


def gradient(
    x: ArrayLike,
    obstacles: ArrayLike,
    destination: ArrayLike,
    w_o: ArrayLike,
    w_d: float,
    *,
    min_distance: float = DEFAULT_MIN_DISTANCE,
) -> np.ndarray:
    """Analytic gradient grad P of eq. 3 (the bracket of eq. 4), shape of ``x``, 1/m^2.

    Same arguments as :func:`potential`. The moving direction is ``-gradient``.

    One point ``x`` (D,) with C-contiguous, writable float64 arrays (``w_o`` such an array
    or a float, ``w_d`` and ``min_distance`` floats) is one compiled call when the kernels
    of :mod:`apfnav.control.jit` are on and give numpy's bits on this machine (checked once,
    at the first call); the result is the same either way, and so are the errors.
    """
    if (type(x) is np.ndarray and type(obstacles) is np.ndarray
            and type(destination) is np.ndarray and type(w_d) is float
            and type(min_distance) is float and min_distance > 0.0
            and x.flags.num & obstacles.flags.num & destination.flags.num & _BEHAVED == _BEHAVED
            and x.dtype is _F8 and obstacles.dtype is _F8 and destination.dtype is _F8
            and x.ndim == 1 and obstacles.ndim == 2 and destination.ndim == 1
            and jit.enabled()):
        kernel = _fast_state.get("kernel")
        if kernel is None:
            kernel = _compiled_gradient()
        if type(w_o) is np.ndarray:
            ok = (w_o.dtype is _F8 and w_o.ndim == 1
                  and w_o.flags.num & _BEHAVED == _BEHAVED)
            w, w_all = (w_o if ok else None), 0.0
        elif type(w_o) is float:
            w, w_all = _NO_WEIGHTS, w_o
        else:
            w = None
        if kernel and w is not None:  # the kernel's one type: float64, C order, writable
            out = np.empty(x.shape[0])
            try:  # (the dispatcher compiles nothing: another type would be a TypeError)
                done = kernel(x, obstacles, destination, w, w is _NO_WEIGHTS, w_all, w_d,
                              min_distance, out)
            except TypeError:
                done = False
            if done:
                return out
    return _gradient_numpy(x, obstacles, destination, w_o, w_d, min_distance)


_fast_state: dict[str, object] = {}
_NO_WEIGHTS = np.zeros(1)  # the weights argument when one float weighs every obstacle
_F8 = np.dtype(np.float64)
_BEHAVED = 0x0001 | 0x0100 | 0x0400  # numpy's C_CONTIGUOUS | ALIGNED | WRITEABLE flag bits


def _compiled_gradient():
    """The compiled gradient kernel (:func:`apfnav.control.jit.gradient_kernel`) when the
    kernels are on and it reproduces :func:`_gradient_numpy` bit for bit here (checked at
    the first call on a fixed set of inputs: numpy's ``einsum`` sums in an order of its
    own), False when it does not, None when the kernels are off."""
    if not jit.enabled():
        return None
    kernel = _fast_state.get("kernel")
    if kernel is None:
        kernel = jit.gradient_kernel()
        rng = np.random.default_rng(7)
        for dim in (2, 3):
            for m in (1, 2, 3, 4, 5, 7, 8, 9, 16, 17, 33, 100, 257):
                x = rng.normal(size=dim)
                obs = rng.normal(size=(m, dim)) * 10.0 ** rng.uniform(-4, 2)
                obs[0] = x + 1e-4  # inside the softening radius
                dest = rng.normal(size=dim) * 30.0
                w = rng.uniform(0.1, 3.0, m)
                for w_o in (w, 0.7):
                    ref = _gradient_numpy(x, obs, dest, w_o, 1.3, 1e-3)
                    got = np.empty(dim)
                    scalar = not isinstance(w_o, np.ndarray)
                    done = kernel(x, obs, dest, _NO_WEIGHTS if scalar else w_o, scalar,
                                  w_o if scalar else 0.0, 1.3, 1e-3, got)
                    if not (done and np.array_equal(got, ref)):
                        kernel = False
                        break
                if kernel is False:
                    break
            if kernel is False:
                break
        if kernel is not False:
            kernel.disable_compile()  # its one signature; other types go to numpy
        _fast_state["kernel"] = kernel
    return kernel


def _gradient_numpy(x: ArrayLike, obstacles: ArrayLike, destination: ArrayLike,
                    w_o: ArrayLike, w_d: float, min_distance: float) -> np.ndarray:
    """:func:`gradient` on numpy arrays (the reference, every input)."""
    x, obs, dest, w, w_d = _prepare(x, obstacles, destination, w_o, w_d, min_distance)
    rel_o = x[..., None, :] - obs  # (..., M, D)
    r_o = np.sqrt(np.einsum("...i,...i->...", rel_o, rel_o))
    coef_o = w * _inverse_cube(r_o, min_distance)  # (..., M)
    g = -np.einsum("...m,...md->...d", coef_o, rel_o)
    rel_d = x - dest
    r_d = np.sqrt(np.einsum("...i,...i->...", rel_d, rel_d))
    g = g + (w_d * _inverse_cube(r_d, min_distance))[..., None] * rel_d
    return g


def attraction(offset: np.ndarray, distance: float, w_d: float, min_distance: float) -> np.ndarray:
    """The destination's term of ``-grad P`` (eq. 2) from precomputed geometry (hot path).

    Args:
        offset: (D,) destination minus vehicle position, m.
        distance: its norm, m.
        w_d: destination weight (already adapted, see :mod:`apfnav.control.weights`).
        min_distance: the distance is clamped here, m.

    Returns:
        (D,) ``w_d (x_d - x) / max(r_d, min_distance)^3``: towards the destination, 1/m^2.
    """
    rc = max(distance, min_distance)
    return (w_d / (rc * rc * rc)) * offset


def repulsion(
    offsets: np.ndarray, distances: np.ndarray, w_o: np.ndarray, min_distance: float
) -> np.ndarray:
    """Sum of the obstacle terms of ``-grad P`` from precomputed geometry (hot path).

    Args:
        offsets: (M, D) obstacle coordinate minus vehicle position, m.
        distances: (M,) their norms, m.
        w_o: (M,) weights.
        min_distance: softening radius, m.

    Returns:
        (D,) ``-sum_o w_o grad P_o``: points away from the obstacles, 1/m^2.
    """
    return repulsion_inverse(offsets, 1.0 / np.maximum(distances, min_distance), w_o)


def repulsion_inverse(offsets: np.ndarray, inverse: np.ndarray, w_o: np.ndarray) -> np.ndarray:
    """:func:`repulsion` from the inverse clamped distances ``1 / max(r, min_distance)``
    (M,), 1/m, when the caller has them (the controller's hot path)."""
    c = inverse * inverse
    c *= inverse
    c *= w_o
    # a row-by-row sum (not BLAS): mirror-image coordinates stored next to each other
    # cancel exactly, so an exactly symmetric obstacle set gives an exactly symmetric push
    return -np.add.reduce(c[:, None] * offsets, axis=0)


def clearance_potential(
    distances: np.ndarray, body_radius: float, reach: float, min_clearance: float
) -> np.ndarray:
    """Unit-weight potential of the clearance law at centre distances ``distances``.

    With the hull clearance ``s = max(r - body_radius, min_clearance)`` and ``s_0 =
    reach``::

        P_c(r) = (1/s - 1/s_0)^2 / 2   for s < s_0,   0 beyond.

    Unlike eq. 1 it diverges where the vehicle's hull (a disc or ball of ``body_radius``)
    touches the coordinate, not where its centre does, and it falls smoothly to 0 (with
    its gradient) at the clearance ``s_0``: far coordinates add nothing, however many
    there are. Same shape as ``distances``, 1/m^2.
    """
    s = np.maximum(np.asarray(distances, dtype=float) - body_radius, min_clearance)
    q = np.maximum(1.0 / s - 1.0 / reach, 0.0)
    return 0.5 * q * q


def clearance_repulsion(
    offsets: np.ndarray,
    distances: np.ndarray,
    w_o: np.ndarray,
    body_radius: float,
    reach: float,
    min_clearance: float,
) -> np.ndarray:
    """Obstacle terms of ``-grad P`` for the clearance law (hot path).

    Each coordinate contributes ``w_i P_c(r_i)`` (:func:`clearance_potential`), whose
    ``-grad`` at the vehicle is ``-w_i (1/s_i - 1/s_0) / s_i^2 * u_i`` (``u_i`` the unit
    offset towards the coordinate; 0 where ``s_i >= s_0``; inside ``min_clearance`` the
    magnitude is held at its value there).

    Args:
        offsets: (M, D) obstacle coordinate minus vehicle position, m.
        distances: (M,) their norms, m.
        w_o: (M,) weights, m^2.
        body_radius: hull radius, m (>= 0).
        reach: ``s_0``, m (> 0).
        min_clearance: clearances are clamped here, m (> 0).

    Returns:
        (D,) push away from the obstacles.
    """
    r = np.maximum(distances, 1e-12)
    s = np.maximum(distances - body_radius, min_clearance)
    inv = 1.0 / s
    mag = w_o * np.maximum(inv - 1.0 / reach, 0.0) * inv * inv
    return -((mag / r)[:, None] * offsets).sum(axis=0)


def clamped_potential(
    points: np.ndarray,
    obstacles: np.ndarray,
    weights: np.ndarray,
    destination: np.ndarray,
    w_d: float,
    min_distance: float,
    law: str = "inverse",
    body_radius: float = 0.0,
    reach: float = np.inf,
) -> np.ndarray:
    """Eq. 3 at each of ``points`` (K, D) with ``1/r`` clamped as ``1/max(r, min_distance)``
    (the form the descents score candidate end points with), 1/m.

    ``obstacles`` (M, D) with ``weights`` (M,); ``law = "clearance"`` uses
    :func:`clearance_potential` (``body_radius``, ``reach``) for the obstacle terms.
    """
    rel = points - destination
    P = -w_d / np.maximum(np.sqrt(np.einsum("kd,kd->k", rel, rel)), min_distance)
    if obstacles.shape[0]:
        dy = points[:, None, :] - obstacles[None, :, :]  # (K, M, D)
        r = np.sqrt(np.einsum("kmd,kmd->km", dy, dy))
        if law == "clearance":
            P = P + clearance_potential(r, body_radius, reach, min_distance) @ weights
        else:
            P = P + (1.0 / np.maximum(r, min_distance)) @ weights
    return P


def direction(vector: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """``vector`` normalised, or ``fallback`` (assumed unit) where its norm is ~0 or not finite."""
    n = float(np.sqrt(vector @ vector))
    if n > 1e-12 and np.isfinite(n):
        return vector / n
    return fallback
