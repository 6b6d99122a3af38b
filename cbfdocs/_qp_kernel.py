"""Compiled kernel of the exact active-set enumeration behind :func:`cbfdocs.qp.project`.

The mathematics is in the :mod:`cbfdocs.qp` module notes. This module only makes it fast: one
instance at a time in compiled loops (numba), so a single call costs a few microseconds and a
batch costs well under a microsecond per instance. Every constraint is a row ``g^T w >= h`` of
a pure projection of ``w0``: the rows of ``A``, the finite box bounds, and with a slack weight
``rho`` the lifted variable ``w = (u, sqrt(rho) * delta)`` (see ``_lift_instance``).

Lifted problems of dimension 2 (the common case: a planar robot without slack) take their own
path, ``_solve_planar``: dual active-set steps guess the active set, the guess is verified
exactly, and ``_enumerate_planar`` (the same enumeration written for two coordinates) decides
when it fails. Dimensions 3 and 4 go through the general ``_solve_instance``. The planar
helpers are inlined (``inline="always"``): called with a dozen array arguments each, they
cost more in call overhead than in arithmetic otherwise.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from numba import njit

__all__ = ["compiled_cache_present", "first_non_finite", "rows_hold", "solve_batch"]


def compiled_cache_present() -> bool:
    """Has numba cached this kernel's machine code (so no compilation is ahead)?

    numba writes its cache next to this file (``__pycache__``), or under
    ``NUMBA_CACHE_DIR`` where that is set; the first run after an install compiles for
    a while, and the command line says so once.

    Returns
    -------
    bool
        True when an index file of this module's cache is found.
    """
    places = [Path(__file__).parent / "__pycache__"]
    if os.environ.get("NUMBA_CACHE_DIR"):
        places.append(Path(os.environ["NUMBA_CACHE_DIR"]))
    return any(any(place.rglob("_qp_kernel.*.nbi")) for place in places if place.is_dir())


# Length below which a unit row's part orthogonal to the other active rows counts as zero.
_SINGULAR = 1e-10
# Relative rounding of a computed multiplier, as a multiple of the magnitude of its terms.
_ROUNDING = 1e-12


@njit(cache=True)
def first_non_finite(U0, A, B):  # type: ignore[no-untyped-def]
    """0 if every entry of the three arrays is finite, else 1, 2 or 3: the first that is not.

    The same test as ``np.isfinite(x).all()`` on each, in one compiled call: for a single small
    problem that check costs more in NumPy than the solve itself.
    """
    for code, flat in ((1, U0.ravel()), (2, A.ravel()), (3, B.ravel())):
        for value in flat:
            if not np.isfinite(value):
                return code
    return 0


@njit(cache=True)
def rows_hold(A, B, U, slack, rtol):  # type: ignore[no-untyped-def]
    """Per instance: does ``A u + slack >= b`` hold to ``rtol`` times the instance's scale?

    The acceptance test of a backend's answer. The scale is ``1 + max|b| + sum|A| max|u|``;
    an instance whose ``u`` is NaN (no answer) fails.
    """
    N, m, n = A.shape
    out = np.zeros(N, dtype=np.bool_)
    for k in range(N):
        b_max = 0.0
        a_sum = 0.0
        u_max = 0.0
        for i in range(m):
            b_max = max(b_max, abs(B[k, i]))
            for c in range(n):
                a_sum += abs(A[k, i, c])
        for c in range(n):
            u_max = max(u_max, abs(U[k, c]))
        if not np.isfinite(u_max):
            continue
        limit = rtol * (1.0 + b_max + a_sum * u_max)
        holds = True
        for i in range(m):
            total = slack[k]
            for c in range(n):
                total += A[k, i, c] * U[k, c]
            holds = holds and total >= B[k, i] - limit
        out[k] = holds
    return out


@njit(cache=True, error_model="numpy", inline="always")
def _instance_rows(U0, A, B, LO, HI, k, slack, G, h, e, u0):  # type: ignore[no-untyped-def]
    """Fill ``G`` (rows x n), ``h``, ``e`` and ``u0`` for instance ``k``; return the row count.

    The rows are those of ``A`` (``e = 1`` when there is a slack, else 0) and the finite box
    bounds (``e = 0``: the slack never relaxes the box). Reads the batch arrays by index rather
    than through per-instance views, which cost more than the rest of an easy instance. A bound
    array with one row serves every instance.
    """
    _, m, n = A.shape
    k_lo = k if LO.shape[0] > 1 else 0
    k_hi = k if HI.shape[0] > 1 else 0
    for c in range(n):
        u0[c] = U0[k, c]
    for i in range(m):
        for c in range(n):
            G[i, c] = A[k, i, c]
        h[i] = B[k, i]
        e[i] = 1.0 if slack else 0.0
    rows = m
    for c in range(n):
        if np.isfinite(LO[k_lo, c]):
            rows = _axis_row(G, h, e, rows, c, 1.0, LO[k_lo, c])
        if np.isfinite(HI[k_hi, c]):
            rows = _axis_row(G, h, e, rows, c, -1.0, -HI[k_hi, c])
    return rows


@njit(cache=True, error_model="numpy", inline="always")
def _axis_row(G, h, e, rows, c, sign, value):  # type: ignore[no-untyped-def]
    """Append the box row ``sign * u[c] >= value``; return the new row count."""
    for d in range(G.shape[1]):
        G[rows, d] = 0.0
    G[rows, c] = sign
    h[rows] = value
    e[rows] = 0.0
    return rows + 1


@njit(cache=True, error_model="numpy")
def _lifted_dot(G, e, inv_rho, i, j):  # type: ignore[no-untyped-def]
    """Inner product of rows ``i`` and ``j`` in the lifted space ``w = (u, sqrt(rho) delta)``.

    The row ``a^T u + e delta >= h`` reads ``(a, e / sqrt(rho))^T w >= h`` there, so the
    product is ``a_i^T a_j + e_i e_j / rho``; no square root of ``rho`` is formed.
    """
    total = e[i] * e[j] * inv_rho
    for c in range(G.shape[1]):
        total += G[i, c] * G[j, c]
    return total


@njit(cache=True, error_model="numpy")
def _rows_hold(G, h, e, rows, u, delta, rtol):  # type: ignore[no-untyped-def]
    """Does ``(u, delta)`` satisfy every row ``a^T u + e delta >= h`` to its tolerance?"""
    for r in range(rows):
        total = e[r] * delta
        for c in range(u.shape[0]):
            total += G[r, c] * u[c]
        if total < h[r] - rtol[r]:
            return False
    return True


@njit(cache=True, error_model="numpy")
def _row_tolerances(G, h, rows, u0, tol, rtol):  # type: ignore[no-untyped-def]
    """Per-row feasibility tolerance ``tol (|h_r| + |a_r| (1 + |u0|))``, into ``rtol``.

    Relative to each row's own size, so that scaling a row (both sides) scales its tolerance
    with it: a row of norm ``1e-3`` is held as tightly, in distance, as a unit row.
    """
    unorm = 0.0
    for c in range(u0.shape[0]):
        unorm += u0[c] * u0[c]
    unorm = np.sqrt(unorm)
    for r in range(rows):
        norm2 = 0.0
        for c in range(G.shape[1]):
            norm2 += G[r, c] * G[r, c]
        rtol[r] = tol * (abs(h[r]) + np.sqrt(norm2) * (1.0 + unorm))
    return tol * (1.0 + unorm)


@njit(cache=True, error_model="numpy")
def _clip_to_box(G, h, e, rows, u0, u):  # type: ignore[no-untyped-def]
    """Write into ``u`` the projection of ``u0`` onto the box rows alone (a clip)."""
    for c in range(u0.shape[0]):
        u[c] = u0[c]
    for r in range(rows):
        if e[r] != 0.0:
            continue
        for c in range(u0.shape[0]):
            if G[r, c] == 1.0:
                u[c] = max(u[c], h[r])
            elif G[r, c] == -1.0:
                u[c] = min(u[c], -h[r])


@njit(cache=True, error_model="numpy")
def _pivoted_qr(C, n, k, Q, R, perm):  # type: ignore[no-untyped-def]
    """Gram-Schmidt with column pivoting of the n x k matrix ``C`` (unit or zero columns).

    Writes ``C[:, perm] = Q R`` with orthonormal columns ``Q[:, :rank]`` and ``R`` upper
    trapezoidal, and returns the rank: the number of columns whose part orthogonal to the
    previous ones is longer than ``_SINGULAR``. Each projection is applied twice, which keeps
    ``Q`` orthogonal to rounding. ``C`` is overwritten.
    """
    for a in range(k):
        perm[a] = a
        for c in range(k):
            R[a, c] = 0.0
    for p in range(min(n, k)):
        best, pick = -1.0, p
        for a in range(p, k):
            norm2 = 0.0
            for d in range(n):
                norm2 += C[d, a] * C[d, a]
            if norm2 > best:
                best, pick = norm2, a
        if np.sqrt(best) <= _SINGULAR:
            return p
        if pick != p:
            for d in range(n):
                C[d, p], C[d, pick] = C[d, pick], C[d, p]
            for a in range(p):
                R[a, p], R[a, pick] = R[a, pick], R[a, p]
            perm[p], perm[pick] = perm[pick], perm[p]
        norm = np.sqrt(best)
        R[p, p] = norm
        for d in range(n):
            Q[d, p] = C[d, p] / norm
        for a in range(p + 1, k):
            for _ in range(2):
                proj = 0.0
                for d in range(n):
                    proj += Q[d, p] * C[d, a]
                R[p, a] += proj
                for d in range(n):
                    C[d, a] -= proj * Q[d, p]
    return min(n, k)


@njit(cache=True, error_model="numpy")
def _forward(R, rhs, size, out, mag):  # type: ignore[no-untyped-def]
    """Solve ``R[:size, :size]^T out = rhs`` (lower triangular, forward substitution).

    ``mag`` holds the magnitudes of the right-hand side on entry and receives those of the
    solution: the same substitution with every term taken in absolute value, so
    ``eps * mag`` bounds the rounding error of each entry (up to a small factor).
    """
    for a in range(size):
        total = rhs[a]
        size_a = mag[a]
        for c in range(a):
            total -= R[c, a] * out[c]
            size_a += abs(R[c, a]) * mag[c]
        out[a] = total / R[a, a]
        mag[a] = size_a / abs(R[a, a])


@njit(cache=True, error_model="numpy")
def _backward(R, rhs, size, out, mag):  # type: ignore[no-untyped-def]
    """Solve ``R[:size, :size] out = rhs`` (upper triangular, back substitution).

    ``mag`` works as in :func:`_forward`.
    """
    for a in range(size - 1, -1, -1):
        total = rhs[a]
        size_a = mag[a]
        for c in range(a + 1, size):
            total -= R[a, c] * out[c]
            size_a += abs(R[a, c]) * mag[c]
        out[a] = total / R[a, a]
        mag[a] = size_a / abs(R[a, a])


@njit(cache=True, error_model="numpy")
def _kkt_point(G, h, e, inv_rho, u0, subset, k, u, mu, mag, work):  # type: ignore[no-untyped-def]
    """KKT point of one active set, in a form whose conditioning does not depend on ``rho``.

    With the rows ``S`` of ``subset`` active: ``u = u0 + A_S^T mu``, every active row holds
    with equality, ``A_S u + delta e_S = h_S``, and ``rho delta = e_S^T mu`` (``e = 0`` for
    box rows and for problems without slack, where ``delta = 0``). The rows are scaled to unit
    length and factored as ``A_S^T P = Q R`` (pivoted QR), so the rank test does not depend on
    their scale and the condition number is that of ``A_S``, not of its Gram matrix. With
    ``r = h_S - A_S u0`` (permuted by ``P``):

    * ``A_S`` of full row rank: ``p = R^{-T} e``, ``q = R^{-T} r``,
      ``delta = p^T q / (rho + p^T p)``, ``u = u0 + Q (q - delta p)``;
    * ``A_S`` of rank ``k - 1`` with ``z^T A_S = 0`` and ``z^T e != 0`` (a slack problem whose
      active rows meet for one slack only): ``delta = z^T r / z^T e``, ``u`` from the
      ``k - 1`` independent rows, and ``mu`` gets the multiple of ``z`` that makes
      ``e^T mu = rho delta``.

    Neither forms anything of the size of ``rho``. In the lifted coordinates
    ``w = (u, sqrt(rho) delta)`` the same set has a Gram matrix whose condition number grows
    with ``rho``, which is why the lifted search failed for large slack weights. Returns
    ``(ok, delta)``; ``ok`` is False when the rows are dependent even with the slack. ``mu``
    receives the multipliers of the unit rows in ``subset`` order (divide by a row's norm for
    its own) and ``mag`` the magnitudes of the terms that formed each (see :func:`_forward`),
    from which their rounding follows.
    """
    C, Q, R, r_s, e_s, pv, qv, yv, zv, scale, perm, p_mag, q_mag, z_mag = work
    n = u0.shape[0]
    for a in range(k):
        ra = subset[a]
        norm2 = 0.0
        residual = h[ra]
        for c in range(n):
            norm2 += G[ra, c] * G[ra, c]
            residual -= G[ra, c] * u0[c]
        scale[a] = 1.0 / np.sqrt(norm2) if norm2 > 0.0 else 1.0
        for c in range(n):
            C[c, a] = scale[a] * G[ra, c]
        r_s[a] = scale[a] * residual
        e_s[a] = scale[a] * e[ra]
    rank = _pivoted_qr(C, n, k, Q, R, perm)
    for a in range(k):  # r and e in pivot order
        pv[a], qv[a] = e_s[perm[a]], r_s[perm[a]]
        p_mag[a], q_mag[a], z_mag[a] = abs(pv[a]), abs(qv[a]), 0.0
    t = 0.0
    if rank == k:
        _forward(R, pv, k, pv, p_mag)
        _forward(R, qv, k, qv, q_mag)
        pp = pq = 0.0
        for a in range(k):
            pp += pv[a] * pv[a]
            pq += pv[a] * qv[a]
        delta = inv_rho * pq / (1.0 + inv_rho * pp)
        for a in range(k):
            yv[a] = qv[a] - delta * pv[a]
            q_mag[a] += abs(delta) * p_mag[a]
            zv[a] = 0.0
        _backward(R, yv, k, mu, q_mag)  # multipliers (scaled, in pivot order)
        size = k
    elif rank == k - 1 and inv_rho > 0.0:
        for a in range(k - 1):
            zv[a] = -R[a, k - 1]
            z_mag[a] = abs(zv[a])
        _backward(R, zv, k - 1, zv, z_mag)
        zv[k - 1], z_mag[k - 1] = 1.0, 1.0
        z_e = z_r = z_abs = 0.0
        for a in range(k):
            z_e += zv[a] * pv[a]
            z_r += zv[a] * qv[a]
            z_abs += abs(zv[a] * pv[a])
        if abs(z_e) <= 1e-9 * z_abs or z_abs == 0.0:
            return False, 0.0
        delta = z_r / z_e
        for a in range(k - 1):
            qv[a] -= delta * pv[a]
            q_mag[a] += abs(delta) * p_mag[a]
        _forward(R, qv, k - 1, yv, q_mag)
        _backward(R, yv, k - 1, mu, q_mag)
        mu[k - 1], q_mag[k - 1] = 0.0, 0.0
        p_e = 0.0
        for a in range(k):
            p_e += mu[a] * pv[a]
        t = (delta / inv_rho - p_e) / z_e
        size = k - 1
    else:
        return False, 0.0
    for c in range(n):
        total = u0[c]
        for a in range(size):
            total += Q[c, a] * yv[a]
        u[c] = total
    for a in range(k):  # back to subset order and unit scale
        yv[perm[a]] = mu[a] + t * zv[a]
        p_mag[perm[a]] = q_mag[a] + abs(t) * z_mag[a]
    for a in range(k):
        mu[a] = yv[a]
        mag[a] = p_mag[a]
    return True, delta


@njit(cache=True, error_model="numpy")
def _multipliers_ok(mu, mag, k, utol):  # type: ignore[no-untyped-def]
    """Are the ``k`` multipliers of unit rows non-negative, to ``utol`` plus their rounding?

    A unit row's multiplier has the units of ``u`` (``u - u0 = sum mu_a a_a``), so ``utol``
    is a tolerance in ``u``.

    The rounding of each is ``_ROUNDING`` times the magnitude of the terms that formed it:
    with a large slack weight some multipliers are of the size of ``rho``, and a tolerance
    relative to the largest would let through a wrong sign on the others.
    """
    for a in range(k):
        if mu[a] < -(utol + _ROUNDING * mag[a]):
            return False
    return True


@njit(cache=True, error_model="numpy")
def _try_set(G, h, e, inv_rho, rows, u0, rtol, utol, subset, k, u, lam, mu, mag, work):  # type: ignore[no-untyped-def]
    """Is the set ``subset[:k]`` optimal (KKT point with mu >= 0 holding every row)?

    On success ``u`` and the multipliers in ``lam`` are set; returns ``(ok, delta)``.
    """
    ok, delta = _kkt_point(G, h, e, inv_rho, u0, subset, k, u, mu, mag, work)
    if not ok or not _multipliers_ok(mu, mag, k, utol):
        return False, 0.0
    if not _rows_hold(G, h, e, rows, u, delta, rtol):
        return False, 0.0
    scale = work[9]
    for a in range(k):
        lam[subset[a]] = max(mu[a] * scale[a], 0.0)
    return True, delta


@njit(cache=True, error_model="numpy")
def _mutually_violating(residual, step, rtol, dot, i, j):  # type: ignore[no-untyped-def]
    """The pair rule: does each row's one-row candidate violate the other row?

    The candidate of a violated row ``j`` is ``w0 + step_j g_j``; row ``i`` at it falls short
    by ``residual_i - step_j g_i^T g_j``. A row that ``w0`` satisfies has ``w0`` itself as its
    candidate (``step = 0``).
    """
    return residual[i] - step[j] * dot > rtol[i] and residual[j] - step[i] * dot > rtol[j]


@njit(cache=True, error_model="numpy")
def _solve_general(G, h, e, inv_rho, rows, u0, rtol, utol, subsets3, subsets4, u, lam, scratch):  # type: ignore[no-untyped-def]
    """Exact projection for any input dimension up to 3, with or without a slack.

    Searches active sets by size in the lifted space ``w = (u, sqrt(rho) delta)`` (the slack
    adds one dimension): single rows among the farthest violated, pairs that pass the pair
    rule (with the farthest row first), then triples and quadruples. Every candidate comes
    from :func:`_kkt_point` and must pass the same exact test. For a slack problem the caller
    has checked that ``delta > 0`` at the optimum, so the row ``delta >= 0`` is left out.
    Returns ``(feasible, delta)``.
    """
    residual, step, distance, subset, mu, mag, work = scratch
    n = u0.shape[0]
    max_size = n + 1 if inv_rho > 0.0 else n
    any_violated = False
    farthest = 0.0
    first = -1
    for r in range(rows):
        lam[r] = 0.0
        total = h[r]
        for c in range(n):
            total -= G[r, c] * u0[c]
        residual[r] = total
        step[r] = 0.0
        distance[r] = -1.0
        if total <= rtol[r]:
            continue
        any_violated = True
        norm2 = _lifted_dot(G, e, inv_rho, r, r)
        if norm2 == 0.0:  # a violated row that no input can change
            return False, 0.0
        step[r] = total / norm2
        distance[r] = total * step[r]  # squared distance from w0 to the row
        if distance[r] > farthest:
            farthest, first = distance[r], r
    for c in range(n):
        u[c] = u0[c]
    if not any_violated:
        return True, 0.0
    # one active row: if the projection onto row j is the optimum, every other half-space
    # contains it, so none is farther from w0: only the farthest rows qualify.
    for j in range(rows):
        if distance[j] < farthest * (1.0 - 1e-9):
            continue
        for c in range(n):
            u[c] = u0[c] + step[j] * G[j, c]
        delta = step[j] * e[j] * inv_rho
        if _rows_hold(G, h, e, rows, u, delta, rtol):
            lam[j] = step[j]
            return True, delta
    # two active rows that pass the pair rule, those with the farthest row first
    for stage in range(2):
        for i in range(rows):
            for j in range(i + 1, rows):
                if (i == first or j == first) != (stage == 0):
                    continue
                if residual[i] <= rtol[i] and residual[j] <= rtol[j]:
                    continue
                dot = _lifted_dot(G, e, inv_rho, i, j)
                if not _mutually_violating(residual, step, rtol, dot, i, j):
                    continue
                subset[0], subset[1] = i, j
                ok, delta = _try_set(
                    G, h, e, inv_rho, rows, u0, rtol, utol, subset, 2, u, lam, mu, mag, work
                )
                if ok:
                    return True, delta
    # three and four active rows (inputs of dimension 3, or 2 and 3 with a slack)
    for subsets in (subsets3, subsets4):
        size = subsets.shape[1]
        if size > max_size:
            break
        for s in range(subsets.shape[0]):
            if subsets[s, size - 1] >= rows:
                continue
            ok, delta = _try_set(
                G, h, e, inv_rho, rows, u0, rtol, utol, subsets[s], size, u, lam, mu, mag, work
            )
            if ok:
                return True, delta
    return False, 0.0


@njit(cache=True, error_model="numpy", inline="always")
def _planar_violation(G, h, rows, w0, atol, lam, residual, step, norm2):  # type: ignore[no-untyped-def]
    """Residuals, one-row steps and norms of a 2-D problem; the farthest violated row.

    Returns ``-1`` when ``w0`` is feasible, ``-2`` when a violated row has a zero gradient
    (so no point satisfies it), else the index of the violated row farthest from ``w0``.
    A row that ``w0`` satisfies gets ``step = 0``: its one-row candidate is ``w0`` itself.
    """
    x0, y0 = w0[0], w0[1]
    farthest = -1.0
    first = -1
    for r in range(rows):
        lam[r] = 0.0
        gx, gy = G[r, 0], G[r, 1]
        res = h[r] - (gx * x0 + gy * y0)
        n2 = gx * gx + gy * gy
        residual[r] = res
        norm2[r] = n2
        step[r] = 0.0
        if res <= atol:
            continue
        if n2 == 0.0:
            return -2
        step[r] = res / n2
        if res * step[r] > farthest:
            farthest = res * step[r]
            first = r
    return first


@njit(cache=True, error_model="numpy", inline="always")
def _planar_feasible(G, h, rows, x, y, atol):  # type: ignore[no-untyped-def]
    for r in range(rows):
        if G[r, 0] * x + G[r, 1] * y < h[r] - atol:
            return False
    return True


@njit(cache=True, error_model="numpy", inline="always")
def _planar_most_violated(G, h, rows, x, y, atol, norm2):  # type: ignore[no-untyped-def]
    """The row farthest from ``(x, y)`` among those it violates, or ``-1`` if it is feasible."""
    worst = -1
    worst_distance = 0.0
    for r in range(rows):
        gap = h[r] - (G[r, 0] * x + G[r, 1] * y)
        if gap > atol and gap * gap > worst_distance * norm2[r]:
            worst = r
            worst_distance = gap * gap / norm2[r]
    return worst


@njit(cache=True, error_model="numpy", inline="always")
def _planar_single(G, h, rows, w0, atol, j, w, lam, step, norm2):  # type: ignore[no-untyped-def]
    """Try row ``j`` alone (which ``w0`` violates) as the active set of a 2-D problem."""
    if step[j] == 0.0:
        return False
    x, y = w0[0] + step[j] * G[j, 0], w0[1] + step[j] * G[j, 1]
    if not _planar_feasible(G, h, rows, x, y, atol):
        return False
    w[0], w[1] = x, y
    lam[j] = step[j]
    return True


@njit(cache=True, error_model="numpy", inline="always")
def _planar_pair(G, h, rows, w0, atol, i, j, w, lam, residual, step, norm2):  # type: ignore[no-untyped-def]
    """Try rows ``i`` and ``j`` as the active set of a 2-D problem; True if optimal.

    The pruning rule of the module notes reads, with ``step = 0`` for a satisfied row: each
    row's one-row candidate ``w0 + step g`` violates the other row.
    """
    gij = G[i, 0] * G[j, 0] + G[i, 1] * G[j, 1]
    if step[i] * gij >= residual[j] - atol or step[j] * gij >= residual[i] - atol:
        return False
    det = norm2[i] * norm2[j] - gij * gij
    if det <= _SINGULAR * norm2[i] * norm2[j]:
        return False
    lam_i = (norm2[j] * residual[i] - gij * residual[j]) / det
    lam_j = (norm2[i] * residual[j] - gij * residual[i]) / det
    if lam_i < -atol or lam_j < -atol:
        return False
    x = w0[0] + lam_i * G[i, 0] + lam_j * G[j, 0]
    y = w0[1] + lam_i * G[i, 1] + lam_j * G[j, 1]
    if not _planar_feasible(G, h, rows, x, y, atol):
        return False
    w[0], w[1] = x, y
    lam[i], lam[j] = max(lam_i, 0.0), max(lam_j, 0.0)
    return True


@njit(cache=True, error_model="numpy", inline="always")
def _planar_dual_guess(G, h, rows, w0, atol, first, step, norm2, active):  # type: ignore[no-untyped-def]
    """Guess the active set of a 2-D problem by dual active-set steps.

    The dual method of Goldfarb and Idnani: start from the projection onto the farthest violated
    row ``first``, then repeatedly add the row the current point violates most, dropping an
    active row whenever its multiplier reaches zero first, until the point is feasible. Writes
    the rows into ``active`` and returns how many (1 or 2); returns ``-1`` when a step finds
    the rows have no common point, or the steps do not settle. The caller verifies the guess
    exactly: this only spares it the enumeration.
    """
    x, y = w0[0] + step[first] * G[first, 0], w0[1] + step[first] * G[first, 1]
    active[0], n_active = first, 1
    lam_a, lam_b = step[first], 0.0
    for _ in range(4 * rows + 8):
        p = _planar_most_violated(G, h, rows, x, y, atol, norm2)
        if p < 0:
            return n_active
        lam_p = 0.0
        if n_active == 2:
            lam_a, lam_p = _planar_drop_for(G, p, active, lam_a, lam_b)
            if lam_p < 0.0:
                return -1
        x, y, lam_a, lam_b, n_active = _planar_add(G, h, p, active, x, y, lam_a, lam_p, norm2)
        if n_active < 0:
            return -1
    return -1


@njit(cache=True, error_model="numpy", inline="always")
def _planar_drop_for(G, p, active, lam_a, lam_b):  # type: ignore[no-untyped-def]
    """Pure dual step towards row ``p`` with two rows active; one of them leaves.

    With two independent active rows the point cannot move: raise row ``p``'s multiplier along
    ``g_p = r_a g_a + r_b g_b`` until an active multiplier reaches zero, and drop that row (the
    other stays in ``active[0]``). Returns its multiplier and row ``p``'s, or ``(0, -1)`` when
    no multiplier falls: then no point satisfies the three rows.
    """
    a, b = active[0], active[1]
    det = G[a, 0] * G[b, 1] - G[a, 1] * G[b, 0]
    r_a = (G[p, 0] * G[b, 1] - G[p, 1] * G[b, 0]) / det
    r_b = (G[a, 0] * G[p, 1] - G[a, 1] * G[p, 0]) / det
    t_a = max(lam_a, 0.0) / r_a if r_a > 0.0 else np.inf
    t_b = max(lam_b, 0.0) / r_b if r_b > 0.0 else np.inf
    if t_a == np.inf and t_b == np.inf:
        return 0.0, -1.0
    if t_a <= t_b:
        active[0] = b
        return lam_b - t_a * r_b, t_a
    return lam_a - t_b * r_a, t_b


@njit(cache=True, error_model="numpy", inline="always")
def _planar_add(G, h, p, active, x, y, lam_a, lam_p, norm2):  # type: ignore[no-untyped-def]
    """Dual step adding row ``p`` to the one active row ``active[0]``.

    Moves ``(x, y)`` along ``g_p`` projected off the active row until row ``p`` holds (then two
    rows are active) or the active multiplier reaches zero first (then it leaves and the point
    steps onto row ``p`` alone). Returns ``(x, y, lam_a, lam_b, n_active)``; ``n_active = -1``
    when row ``p`` is parallel to and opposes the active row (no common point).
    """
    a = active[0]
    gx, gy = G[p, 0], G[p, 1]
    r_a = (G[a, 0] * gx + G[a, 1] * gy) / norm2[a]
    zx, zy = gx - r_a * G[a, 0], gy - r_a * G[a, 1]
    zg = zx * gx + zy * gy
    t_drop = max(lam_a, 0.0) / r_a if r_a > 0.0 else np.inf
    parallel = zg <= _SINGULAR * norm2[p]
    if parallel and t_drop == np.inf:
        return x, y, lam_a, 0.0, -1
    t_full = np.inf if parallel else (h[p] - (gx * x + gy * y)) / zg
    if t_full <= t_drop:
        active[1] = p
        return x + t_full * zx, y + t_full * zy, lam_a - t_full * r_a, lam_p + t_full, 2
    if not parallel:
        x, y = x + t_drop * zx, y + t_drop * zy
    active[0] = p  # row a leaves; step onto row p alone
    gap = max(h[p] - (gx * x + gy * y), 0.0) / norm2[p]
    return x + gap * gx, y + gap * gy, lam_p + t_drop + gap, 0.0, 1


@njit(cache=True, error_model="numpy", inline="always")
def _solve_planar(G, h, rows, w0, atol, w, lam, residual, step, norm2, active):  # type: ignore[no-untyped-def]
    """Exact projection of a 2-D ``w0`` onto ``G w >= h`` (first ``rows`` rows). True if feasible.

    Dual active-set steps guess the active set; the guess is kept only if it passes the exact
    test every enumerated set must pass (multipliers >= 0, every row held), otherwise
    :func:`_enumerate_planar` decides. The guess almost always holds, so a typical instance
    costs a few passes over its rows instead of a search over pairs.
    """
    w[0], w[1] = w0[0], w0[1]
    first = _planar_violation(G, h, rows, w0, atol, lam, residual, step, norm2)
    if first < 0:
        return first == -1
    guessed = _planar_dual_guess(G, h, rows, w0, atol, first, step, norm2, active)
    if guessed == 1 and _planar_single(G, h, rows, w0, atol, active[0], w, lam, step, norm2):
        return True
    if guessed == 2 and _planar_pair(
        G, h, rows, w0, atol, active[0], active[1], w, lam, residual, step, norm2
    ):
        return True
    return _enumerate_planar(G, h, rows, w0, atol, first, w, lam, residual, step, norm2)


@njit(cache=True, error_model="numpy")
def _enumerate_planar(G, h, rows, w0, atol, first, w, lam, residual, step, norm2):  # type: ignore[no-untyped-def]
    """The enumeration of ``_solve_instance`` written out for two coordinates.

    Expects the arrays filled by :func:`_planar_violation`, whose farthest violated row is
    ``first``: single rows among the farthest, then pairs with ``first``, then the other pairs.
    """
    farthest = residual[first] * step[first]
    for j in range(rows):
        if residual[j] * step[j] >= farthest * (1.0 - 1e-9) - atol * atol and _planar_single(
            G, h, rows, w0, atol, j, w, lam, step, norm2
        ):
            return True
    for j in range(rows):
        if j != first and _planar_pair(
            G, h, rows, w0, atol, first, j, w, lam, residual, step, norm2
        ):
            return True
    for i in range(rows):
        for j in range(i + 1, rows):
            if (
                i != first
                and j != first
                and _planar_pair(G, h, rows, w0, atol, i, j, w, lam, residual, step, norm2)
            ):
                return True
    return False


@njit(cache=True, error_model="numpy")
def _scratch(max_rows, n):  # type: ignore[no-untyped-def]
    """Working arrays of :func:`_solve_general` for up to ``max_rows`` rows."""
    work = (
        np.empty((n, 4)),
        np.empty((n, 4)),
        np.empty((4, 4)),
        np.empty(4),
        np.empty(4),
        np.empty(4),
        np.empty(4),
        np.empty(4),
        np.empty(4),
        np.empty(4),
        np.empty(4, dtype=np.int64),
        np.empty(4),
        np.empty(4),
        np.empty(4),
    )
    return (
        np.empty(max_rows),
        np.empty(max_rows),
        np.empty(max_rows),
        np.empty(2, dtype=np.int64),
        np.empty(4),
        np.empty(4),
        work,
    )


@njit(cache=True, error_model="numpy")
def _tolerance(G, h, rows, u0, tol):  # type: ignore[no-untyped-def]
    """Absolute feasibility tolerance of an instance: ``tol`` times its scale."""
    scale = 1.0
    gnorm = 0.0
    for r in range(rows):
        scale = max(scale, 1.0 + abs(h[r]))
        for c in range(G.shape[1]):
            gnorm += G[r, c] * G[r, c]
    unorm = 0.0
    for c in range(u0.shape[0]):
        unorm += u0[c] * u0[c]
    return tol * (scale + np.sqrt(gnorm) * np.sqrt(unorm))


@njit(cache=True, error_model="numpy")
def solve_batch(U0, A, b, lo, hi, rho, tol, subsets3, subsets4, U, LAM, DELTA, FEASIBLE):  # type: ignore[no-untyped-def]
    """Solve every instance of a batch; results are written into ``U``, ``LAM``, ``DELTA``.

    ``rho = 0`` means no slack. With a slack, the box-clipped nominal input answers (with
    ``delta = 0``) when it satisfies every row; otherwise the slack is positive at the optimum
    and :func:`_solve_general` finds it. Planar problems without slack take
    :func:`_solve_planar`.
    """
    N, m, n = A.shape
    slack = rho > 0.0
    inv_rho = 1.0 / rho if slack else 0.0
    max_rows = m + 2 * n
    G = np.empty((max_rows, n))
    h = np.empty(max_rows)
    e = np.empty(max_rows)
    u0 = np.empty(n)
    u = np.empty(n)
    lam = np.empty(max_rows)
    residual, step, norm2 = np.empty(max_rows), np.empty(max_rows), np.empty(max_rows)
    rtol = np.empty(max_rows)
    active = np.empty(2, dtype=np.int64)
    scratch = _scratch(max_rows, n)
    for k in range(N):
        rows = _instance_rows(U0, A, b, lo, hi, k, slack, G, h, e, u0)
        delta = 0.0
        if not slack and n == 2:
            atol = _tolerance(G, h, rows, u0, tol)
            feasible = _solve_planar(G, h, rows, u0, atol, u, lam, residual, step, norm2, active)
        else:
            utol = _row_tolerances(G, h, rows, u0, tol, rtol)
            feasible = False
            if slack:
                _clip_to_box(G, h, e, rows, u0, u)
                for r in range(rows):
                    lam[r] = 0.0
                feasible = _rows_hold(G, h, e, rows, u, 0.0, rtol)
            if not feasible:
                feasible, delta = _solve_general(
                    G, h, e, inv_rho, rows, u0, rtol, utol, subsets3, subsets4, u, lam, scratch
                )
        FEASIBLE[k] = feasible
        for i in range(m):
            LAM[k, i] = lam[i] if feasible else np.nan
        k_lo = k if lo.shape[0] > 1 else 0
        k_hi = k if hi.shape[0] > 1 else 0
        for d in range(n):  # an active bound holds exactly, not to rounding
            U[k, d] = min(max(u[d], lo[k_lo, d]), hi[k_hi, d]) if feasible else np.nan
        DELTA[k] = max(delta, 0.0) if feasible else np.nan
