"""Compiled kernels of the reachable descent (numba, the ``fast`` extra): its predicted
paths (:func:`path_geometry`), the second lower bound of its branch and bound
(:func:`bound_terms`) and the costs of the paths it scores (:func:`score_rows`), for
:func:`apfnav.control.descent.reachable.best_path`.

:func:`path_geometry` forms the (K, S, D) samples of
:func:`apfnav.control.descent.reachable.predicted_paths` from its (K,)- and (S,)-sized
factors (``_path_factors``, computed by numpy), with their squared distances to the
destination and to the vehicle, in one pass instead of about 25 numpy calls over
(K, S) planes. Each number is formed by the same IEEE operations, in the same order, as
the numpy code (no fused multiply-adds: numba does not contract without ``fastmath``),
so the results are its bits; the squared norms are summed as ``numpy.einsum`` (numpy
2.4, x86-64) sums three products, ``(x0^2 + x2^2) + x1^2``, and two, ``x0^2 + x1^2``
(:func:`matches_numpy` checks it once a process on a probe; the descent keeps the numpy
code where it does not hold).

Each kernel is compiled at its first call (or loaded from numba's disk cache: the first
reachable step of a process pays it); callers check :func:`apfnav.control.jit.enabled`
first. Only ``score_rows`` sums in an order of its own, and says by how much its costs may
differ from numpy's.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from apfnav.control.jit import fma, register_fma, register_warm_up

__all__ = ["path_geometry", "bound_terms", "score_rows", "matches_numpy", "warm_up", "SAFETY"]

_state: dict[str, Any] = {}


def _kernel(name: str = "geometry") -> Any:
    """The compiled :func:`_path_geometry_py` ("geometry"), :func:`_bound_terms_py`
    ("bounds") or :func:`_score_rows_py` ("score"), once a process."""
    if name not in _state:
        from numba import njit

        register_fma()
        fn = {"geometry": _path_geometry_py, "bounds": _bound_terms_py,
              "score": _score_rows_py}[name]
        _state[name] = njit(cache=True, nogil=True)(fn)
    return _state[name]


SAFETY = 4.0 * 2.0 ** -53
"""Relative amount, per summed term (plus two), by which :func:`bound_terms` lowers its
sums: more than the rounding of any order of summing that many terms >= 0 (at most
``(n - 1) 2^-53`` of the sum each way), so the lowered sum never exceeds the one
numpy's reductions form from the same or larger terms."""


def bound_terms(flat: np.ndarray, samples: int, stride: int, points_t: np.ndarray,
                p2: np.ndarray, r2: np.ndarray, weight: np.ndarray, need: np.ndarray,
                body_radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Lower bounds of the obstacle sums of
    :func:`apfnav.control.descent.reachable.path_costs`, compiled (D = 2 or 3, M >= 2).

    Each path's closest approach to each coordinate is taken over every ``stride``-th
    of its ``samples`` samples and its last (a subset: no nearer than over all), each
    squared distance formed as :func:`apfnav.control.jit.closest_approach` forms it
    (the same bits); each term is then formed as ``path_costs`` forms it, and each sum,
    in the kernel's order, lowered by :data:`SAFETY` per term.

    Args:
        flat: (K S, D) C-contiguous path samples, m; p2: (K S,) their ``|p|^2``, m^2.
        points_t: (D, M) coordinates, m; r2: (M,) their ``|q|^2``, m^2.
        weight: (M,) eq. 1 weights (>= 0); need: (M,) clearances, m; body_radius: m.

    Returns:
        (K,) lower bounds of ``sum_m w_m / max(s_m - body_radius, 0.1)`` and (K,) of
        ``sum_m max(need_m - s_m, 0)^2`` (m^2) as numpy sums them.
    """
    K = flat.shape[0] // samples
    a = np.empty(K)
    e = np.empty(K)
    _kernel("bounds")(flat, samples, stride, points_t, p2, r2, weight, need,
                      float(body_radius), float(SAFETY * (points_t.shape[1] + 2)), a, e)
    return a, e


def path_geometry(radius: float, h: np.ndarray, e2: np.ndarray, directions: np.ndarray,
                  theta: np.ndarray, s: np.ndarray, arc: np.ndarray,
                  lag0: np.ndarray | None, lag: tuple[tuple[np.ndarray, np.ndarray], ...],
                  offset: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Predicted path samples and their squared norms, compiled.

    Args:
        radius: turning radius, m.
        h: (D,) unit heading the turn starts from; e2: (K, D) unit turn directions;
            directions: (K, D) unit candidates; theta: (K,) turn angles, rad.
        s: (S,) arc length of each sample after the delay, m; arc: (S,) ``s / radius``.
        lag0: (S,) straight lag along ``h``, m, or None; lag: the lag on the present turn,
            ((S,) length m, (D,) unit vector) pairs (at most 2).
        offset: (D,) vehicle position minus destination, m (world frame).

    Returns:
        (K, S, D) sample offsets from the vehicle, m (the bits of ``predicted_paths``);
        (K, S) squared distances of the samples to the destination, m^2; (K S,) squared
        norms of the samples, m^2 (both in ``einsum``'s order).
    """
    K, D = directions.shape
    S = s.shape[0]
    f = np.float64
    c = np.ascontiguousarray
    # radius * sin / (1 - cos) of the S and K angles, as predicted_paths forms them
    a_s, a_k = radius * np.sin(arc), radius * np.sin(theta)
    c_s, c_k = radius * (1.0 - np.cos(arc)), radius * (1.0 - np.cos(theta))
    rth = radius * theta
    lags = np.zeros((2, S)) if not lag else np.vstack([length for length, _ in lag])
    vecs = np.zeros((2, D)) if not lag else np.vstack([v for _, v in lag])
    n_lag = len(lag)
    paths = np.empty((K, S, D))
    goal2 = np.empty((K, S))
    p2 = np.empty(K * S)
    _kernel()(c(a_s, f), c(a_k, f), c(c_s, f), c(c_k, f), c(rth, f), c(s, f), c(arc, f),
              c(theta, f), c(h, f), c(e2, f), c(directions, f),
              np.zeros(S) if lag0 is None else c(lag0, f), lag0 is not None,
              c(lags, f), c(vecs, f), n_lag, c(offset, f), paths, goal2, p2)
    return paths, goal2, p2


def score_rows(flat: np.ndarray, samples: int, rows: np.ndarray, points_t: np.ndarray,
               p2: np.ndarray, r2: np.ndarray, weight: np.ndarray, need: np.ndarray,
               body_radius: float, barrier_w: float, contact2: float | None, here: float,
               goal2: np.ndarray, goal_weight: float, min_distance: float,
               extra: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The costs of :func:`apfnav.control.descent.reachable.path_costs` of the paths
    ``rows``, compiled, each within a stated error of numpy's (D = 2 or 3, M >= 2).

    Every squared distance, contact, nearest approach to the destination and term is
    formed as ``path_costs`` forms it (the same bits); only the two sums over the
    coordinates run in the kernel's order, so the cost may differ from numpy's by
    rounding: the returned error exceeds ``SAFETY (M + 8)`` times the sum of the terms'
    magnitudes, more than any rounding of those sums and of the five additions.

    Args:
        flat: (K S, D) path samples, m; p2: (K S,) their ``|p|^2``, m^2; rows: (n,)
            the paths to score; points_t: (D, M) coordinates, m; r2: (M,) ``|q|^2``.
        weight, need: (M,) eq. 1 weights and clearances (m); body_radius: m;
        barrier_w: ``barrier x w_d``; contact2: squared contact distance (m^2) with
        ``truncate``, else None; here: the vehicle's distance to the destination, m;
        goal2: (K, S) squared distances of the samples to the destination, m^2;
        goal_weight, min_distance: eq. 2's; extra: (T, K) the per-candidate terms.

    Returns:
        (n,) costs and (n,) their error bounds (``w_d`` x m).
    """
    n = rows.shape[0]
    cost = np.empty(n)
    err = np.empty(n)
    _kernel("score")(flat, samples, np.ascontiguousarray(rows, dtype=np.int64), points_t,
                     p2, r2, weight, need, float(body_radius), float(barrier_w),
                     -np.inf if contact2 is None else float(contact2), contact2 is not None,
                     float(here), goal2, float(goal_weight), float(min_distance),
                     np.ascontiguousarray(extra, dtype=np.float64),
                     float(SAFETY * (points_t.shape[1] + 8)), cost, err)
    return cost, err


def matches_numpy() -> bool:
    """True when ``numpy.einsum`` sums the squared norms of 2- and 3-vectors as the
    kernel does (module docstring; probed once a process on random vectors)."""
    if "ok" not in _state:
        rng = np.random.default_rng(14)
        ok = True
        for D in (2, 3):
            v = rng.normal(size=(4096, D)) * 13.0
            ref = np.einsum("nd,nd->n", v, v)
            sq = v * v
            own = (sq[:, 0] + sq[:, 2]) + sq[:, 1] if D == 3 else sq[:, 0] + sq[:, 1]
            ok &= bool(np.array_equal(ref, own))
            ref3 = np.einsum("ksd,ksd->ks", v.reshape(64, 64, D), v.reshape(64, 64, D))
            ok &= bool(np.array_equal(ref3.ravel(), own))
        _state["ok"] = ok
    return _state["ok"]


def _path_geometry_py(a_s, a_k, c_s, c_k, rth, s, arc, theta, h, e2, u, lag0, has_lag0,
                      lags, vecs, n_lag, offset, paths, goal2,
                      p2):  # pragma: no cover - compiled
    """:func:`path_geometry`'s loop, as plain Python (numba compiles it)."""
    K, D = u.shape
    S = s.shape[0]
    L = D - 1  # the last coordinate (z in 3D; y again in 2D, unused)
    h0, h1, hl = h[0], h[1], h[L]
    for k in range(K):
        th, ak, ck, rk = theta[k], a_k[k], c_k[k], rth[k]
        e0, e1, el = e2[k, 0], e2[k, 1], e2[k, L]
        u0, u1, ul = u[k, 0], u[k, 1], u[k, L]
        for j in range(S):
            on_arc = arc[j] < th or arc[j] != arc[j]
            along = a_s[j] if on_arc else ak
            if has_lag0:
                along = lag0[j] + along
            across = c_s[j] if on_arc else ck
            t = s[j] - rk
            rest = t if (t >= 0.0 or t != t) else 0.0
            # along h + across e2 + rest u (+ the lag on the present turn), in that order
            x0 = (along * h0 + across * e0) + rest * u0
            x1 = (along * h1 + across * e1) + rest * u1
            xl = (along * hl + across * el) + rest * ul
            for i in range(n_lag):
                x0 = x0 + lags[i, j] * vecs[i, 0]
                x1 = x1 + lags[i, j] * vecs[i, 1]
                xl = xl + lags[i, j] * vecs[i, L]
            paths[k, j, 0] = x0
            paths[k, j, 1] = x1
            r0, r1 = x0 + offset[0], x1 + offset[1]
            if D == 3:  # einsum's order for three products: (0 + 2) + 1
                paths[k, j, 2] = xl
                rl = xl + offset[2]
                goal2[k, j] = (r0 * r0 + rl * rl) + r1 * r1
                p2[k * S + j] = (x0 * x0 + xl * xl) + x1 * x1
            else:
                goal2[k, j] = r0 * r0 + r1 * r1
                p2[k * S + j] = x0 * x0 + x1 * x1


def _bound_terms_py(flat, samples, stride, points_t, p2, r2, weight, need, body_radius,
                    lower, a_out, e_out):  # pragma: no cover - compiled
    """:func:`bound_terms`' loop, as plain Python (numba compiles it); ``lower``: the
    relative amount the sums are lowered by."""
    n, D = flat.shape
    M = points_t.shape[1]
    q0, q1, q2 = points_t[0], points_t[1], points_t[D - 1]
    c = np.empty(M)
    for k in range(n // samples):
        for m in range(M):
            c[m] = np.inf
        s = 0
        while s < samples:
            i = k * samples + s
            a0, a1, a2, p2_i = flat[i, 0], flat[i, 1], flat[i, D - 1], p2[i]
            for m in range(M):  # as closest_approach forms it
                dot = fma(a1, q1[m], a0 * q0[m])
                if D == 3:
                    dot = fma(a2, q2[m], dot)
                v = (dot * -2.0 + p2_i) + r2[m]
                if v < c[m]:
                    c[m] = v
            if s == samples - 1:
                break
            s = min(s + stride, samples - 1)
        a = 0.0
        e = 0.0
        for m in range(M):  # each term as path_costs forms it
            sm = np.sqrt(max(c[m], 0.0))
            a += weight[m] / max(sm - body_radius, 0.1)
            sh = max(need[m] - sm, 0.0)
            e += sh * sh
        a_out[k] = max(a * (1.0 - lower) - 1e-300, 0.0)
        e_out[k] = max(e * (1.0 - lower) - 1e-300, 0.0)


def _score_rows_py(flat, samples, rows, points_t, p2, r2, weight, need, body_radius,
                   barrier_w, contact2, truncate, here, goal2, goal_weight, min_distance,
                   extra, rel_err, cost_out, err_out):  # pragma: no cover - compiled
    """:func:`score_rows`' loop, as plain Python (numba compiles it); ``rel_err``: the
    relative error bound per unit of the terms' magnitudes."""
    D = flat.shape[1]
    M = points_t.shape[1]
    q0, q1, q2 = points_t[0], points_t[1], points_t[D - 1]
    c = np.empty(M)
    for r in range(rows.shape[0]):
        k = rows[r]
        for m in range(M):
            c[m] = np.inf
        first = samples  # the first sample in contact (truncate)
        for s in range(samples):
            i = k * samples + s
            a0, a1, a2, p2_i = flat[i, 0], flat[i, 1], flat[i, D - 1], p2[i]
            near = 0
            for m in range(M):  # as closest_approach forms it
                dot = fma(a1, q1[m], a0 * q0[m])
                if D == 3:
                    dot = fma(a2, q2[m], dot)
                v = (dot * -2.0 + p2_i) + r2[m]
                if v < c[m]:
                    c[m] = v
                near += v < contact2
            if truncate and first == samples and near > 0:
                first = s
        g = np.inf
        for s in range(first):
            if goal2[k, s] < g:
                g = goal2[k, s]
        nearest = np.sqrt(g) if first > 0 else here
        c0 = -goal_weight / max(nearest, min_distance)
        a = 0.0
        e = 0.0
        for m in range(M):  # each term as path_costs forms it
            sm = np.sqrt(max(c[m], 0.0))
            a += weight[m] / max(sm - body_radius, 0.1)
            sh = max(need[m] - sm, 0.0)
            e += sh * sh
        b = barrier_w * e
        total = (c0 + a) + b
        size = abs(c0) + a + b
        for t in range(extra.shape[0]):
            total = total + extra[t, k]
            size += abs(extra[t, k])
        cost_out[r] = total
        err_out[r] = rel_err * size + 1e-300


def warm_up() -> None:
    """Load (or compile) the three :mod:`apfnav.control.jit_reachable` kernels by calls of
    the argument types the reachable descent passes (C-contiguous, writable float64
    arrays; one signature serves 2D and 3D), and run its einsum probe."""
    matches_numpy()
    K, S, D, M = 2, 5, 3, 2
    e = np.zeros((K, D))
    e[:, 0] = 1.0
    s = np.linspace(0.0, 1.0, S)
    paths, goal2, p2 = path_geometry(
        1.0, e[0].copy(), e.copy(), e.copy(), np.ones(K), s, s.copy(), np.zeros(S),
        ((np.zeros(S), e[0].copy()),), np.ones(D))
    flat = np.ascontiguousarray(paths.reshape(K * S, D))
    points_t = np.ones((D, M))
    r2 = np.full(M, float(D))
    w, need = np.ones(M), np.ones(M)
    bound_terms(flat, S, 2, points_t, p2, r2, w, need, 0.5)
    score_rows(flat, S, np.arange(K), points_t, p2, r2, w, need, 0.5, 1.0, None, 1.0,
               goal2, 1.0, 0.01, np.zeros((1, K)))


register_warm_up("reachable", warm_up)
