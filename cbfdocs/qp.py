r"""The minimum-norm safety filter: an exact quadratic program.

Every CBF safety filter in this package ends in the same problem,

.. math::

    u^\star = \arg\min_{u,\ \delta \ge 0}\ \tfrac12 \|u - u_{\mathrm{nom}}\|_2^2
              + \tfrac{\rho}{2}\,\delta^2
    \quad \text{s.t.}\quad A u + \delta \mathbf{1} \ge b,\qquad
    \ell \le u \le \upsilon,

where the slack :math:`\delta` is present only when a weight :math:`\rho` is given.
:func:`project` solves it exactly. For inputs of dimension 2 and 3 it enumerates active sets:
the problem is strictly convex, so its solution is the unique point that satisfies the KKT
conditions, and (by Carathéodory's theorem applied to the multipliers) some optimal active
set has at most as many linearly independent rows as the problem has variables. Trying every
such set, smallest first, and keeping the first candidate that is primal feasible with
non-negative multipliers gives the solution to rounding error; when no candidate survives the
constraints have no common point and the status is :attr:`QPStatus.INFEASIBLE`. Two rules
keep the search short: a single active row must be one of the violated rows farthest from
:math:`u_{\mathrm{nom}}` (the optimum lies in every half-space, so no half-space is farther
away than it), and a pair can only be optimal if each row's one-row projection violates the
other. For planar problems (a 2-D input without slack, or a 1-D input with one) the kernel
first guesses the active set with the dual active-set steps of Goldfarb and Idnani and keeps
the guess only if it passes the same exact test; the enumeration runs only when it does not.
The search runs in a compiled kernel, one problem after another along a leading batch axis.
Larger inputs go through a :mod:`qpsolvers` backend chosen by name.

CBF Lab's shortcuts, :func:`closed_form_projection` (exact for one constraint) and
:func:`sequential_projection` (an approximation for several), are kept to show where they fail.
"""

from __future__ import annotations

import contextlib
import itertools
import math
import os
import sys
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from enum import Enum
from functools import cache
from typing import Any

import numpy as np

from .errors import (
    DefectError,
    InvalidParameterError,
    InvalidShapeError,
    UnknownNameError,
    check_positive,
    shown,
)

__all__ = [
    "EXACT_MAX_DIM",
    "Projection",
    "QPStatus",
    "closed_form_projection",
    "project",
    "project_sparse",
    "qpsolvers_backends",
    "sequential_projection",
]

#: Largest input dimension :func:`project` solves by active-set enumeration.
EXACT_MAX_DIM = 3
_DEFAULT_TOL = 1e-9


class QPStatus(str, Enum):
    """Outcome of a projection."""

    SOLVED = "solved"
    INFEASIBLE = "infeasible"


@dataclass(frozen=True)
class Projection:
    """Result of :func:`project`.

    Attributes
    ----------
    u : numpy.ndarray
        The filtered input, shape ``(n,)`` or ``(N, n)``; NaN where infeasible (the caller
        owns the fallback, e.g. an emergency stop).
    feasible : numpy.ndarray
        Boolean, shape ``()`` or ``(N,)``.
    multipliers : numpy.ndarray
        KKT multipliers of the rows of ``A``, shape ``(m,)`` or ``(N, m)``; zero for
        inactive rows, NaN where infeasible.
    delta : numpy.ndarray or None
        The slack, shape ``()`` or ``(N,)``, when a slack weight ``rho`` was given.
    solver : str
        ``"exact"`` or the name of the :mod:`qpsolvers` backend used.
    """

    u: np.ndarray
    feasible: np.ndarray
    multipliers: np.ndarray
    delta: np.ndarray | None
    solver: str

    @property
    def status(self) -> QPStatus | np.ndarray:
        """:class:`QPStatus` of a single problem, or an object array of them for a batch."""
        if self.feasible.ndim == 0:
            return QPStatus.SOLVED if bool(self.feasible) else QPStatus.INFEASIBLE
        out = np.empty(self.feasible.shape, dtype=object)
        out[self.feasible] = QPStatus.SOLVED
        out[~self.feasible] = QPStatus.INFEASIBLE
        return out

    @property
    def active_mask(self) -> np.ndarray:
        """Boolean mask of the rows of ``A`` with a positive multiplier."""
        return np.nan_to_num(self.multipliers, nan=0.0) > 0.0

    @property
    def active(self) -> tuple[int, ...] | list[tuple[int, ...]]:
        """Indices of the active rows of ``A`` (a list of tuples for a batch)."""
        mask = self.active_mask
        if mask.ndim == 1:
            return tuple(int(i) for i in np.flatnonzero(mask))
        return [tuple(int(i) for i in np.flatnonzero(row)) for row in mask]


def qpsolvers_backends() -> list[str]:
    """Names of the :mod:`qpsolvers` backends installed here.

    Returns
    -------
    list of str
        Sorted names, any of which :func:`project` accepts as ``solver``.

    Examples
    --------
    >>> from cbfdocs.qp import qpsolvers_backends
    >>> {"daqp", "quadprog"} <= set(qpsolvers_backends())
    True
    """
    import qpsolvers

    return sorted(qpsolvers.available_solvers)


def project(
    u_nom: Any,
    A: Any,
    b: Any,
    *,
    lower: Any = None,
    upper: Any = None,
    rho: float | None = None,
    solver: str = "auto",
    tol: float = _DEFAULT_TOL,
) -> Projection:
    r"""Project ``u_nom`` onto :math:`\{u : A u \ge b,\ \ell \le u \le \upsilon\}`.

    Solves :math:`\min \tfrac12\|u-u_{\mathrm{nom}}\|^2 + \tfrac{\rho}{2}\delta^2` subject to
    :math:`A u + \delta \ge b`, :math:`\delta \ge 0` and the box, exactly (see the module
    notes). Without ``rho`` there is no slack.

    Parameters
    ----------
    u_nom : array_like, shape (n,) or (N, n)
        Nominal input(s). A leading axis ``N`` solves a batch of independent problems.
    A : array_like, shape (m, n) or (N, m, n)
        Constraint rows (``m`` may be 0).
    b : array_like, shape (m,) or (N, m)
        Right-hand sides.
    lower, upper : float or array_like, optional
        Box bounds on ``u`` (scalar, ``(n,)`` or ``(N, n)``); ``-inf``/``inf`` entries are
        unbounded. They are constraints of the QP, not a clip applied afterwards.
    rho : float, optional
        Slack weight :math:`\rho > 0` of the relaxed QP (the slack relaxes the rows of ``A``,
        never the box).
    solver : str, optional
        ``"auto"`` (exact enumeration for ``n <= 3``, else the first installed of daqp,
        quadprog, clarabel, osqp), ``"exact"``, or a :mod:`qpsolvers` backend name.
    tol : float, optional
        Feasibility and multiplier tolerance, relative to the problem's scale.

    Returns
    -------
    Projection
        The input, status, multipliers and slack.

    Raises
    ------
    InvalidShapeError
        On inconsistent shapes or non-finite entries.
    InvalidParameterError
        On ``rho <= 0``, ``lower > upper``, a lower bound of ``inf`` or an upper bound of
        ``-inf``.
    UnknownNameError
        On an unknown solver name.

    Examples
    --------
    >>> import numpy as np
    >>> from cbfdocs.qp import project
    >>> res = project([1.0, 0.0], A=[[-1.0, 0.0]], b=[-0.5])
    >>> res.u, res.status.value, res.active
    (array([0.5, 0. ]), 'solved', (0,))
    """
    u0, A_, b_, single = _check_problem(u_nom, A, b)
    n_batch, n = u0.shape
    lo, hi = _check_bounds(lower, upper, n_batch, n)
    if rho is not None:
        rho = check_positive("rho", rho)
    name = _resolve_solver(solver, n)
    if name == "exact":
        u, feasible, lam, delta, name = _solve_exact(u0, A_, b_, lo, hi, rho, tol)
    else:
        u, feasible, lam, delta = _solve_qpsolvers(u0, A_, b_, lo, hi, rho, name, tol)
    if single:
        return Projection(u[0], feasible[0], lam[0], None if delta is None else delta[0], name)
    return Projection(u, feasible, lam, delta, name)


def closed_form_projection(u_nom: Any, a: Any, b: float) -> np.ndarray:
    r"""Exact projection onto one half-space :math:`a^\top u \ge b` (CBF Lab's closed form).

    .. math::

        u^\star = u_{\mathrm{nom}} + \max\Big\{0,\ \frac{b - a^\top u_{\mathrm{nom}}}
        {\|a\|_2^2}\Big\}\, a

    With :math:`a = \nabla h` and :math:`b = -\alpha h` this is the single-obstacle CBF filter.
    It is exact for one constraint only; see :func:`sequential_projection`.

    Parameters
    ----------
    u_nom : array_like, shape (n,)
        Nominal input.
    a : array_like, shape (n,)
        Constraint normal (nonzero).
    b : float
        Right-hand side.

    Returns
    -------
    numpy.ndarray
        The projected input.

    Examples
    --------
    >>> from cbfdocs.qp import closed_form_projection
    >>> closed_form_projection([1.0, 0.0], a=[-1.0, 0.0], b=-0.5)  # u_x <= 0.5
    array([0.5, 0. ])
    """
    u0 = np.asarray(u_nom, dtype=float)
    a_ = np.asarray(a, dtype=float)
    norm2 = float(a_ @ a_)
    if norm2 == 0.0:
        return u0.copy()
    return u0 + max(0.0, (float(b) - float(a_ @ u0)) / norm2) * a_


def sequential_projection(u_nom: Any, A: Any, b: Any) -> np.ndarray:
    """Apply :func:`closed_form_projection` row after row: CBF Lab's fast *approximation*.

    Each projection can undo the previous ones, so the result may violate an earlier row
    (and is not the minimum-norm point even when it satisfies every row). It is kept to
    compare against :func:`project`, never as a safety filter.

    Parameters
    ----------
    u_nom : array_like, shape (n,)
        Nominal input.
    A : array_like, shape (m, n)
        Constraint rows, processed in order.
    b : array_like, shape (m,)
        Right-hand sides.

    Returns
    -------
    numpy.ndarray
        The input after one pass over the rows.

    Examples
    --------
    The second projection undoes the first: the result breaks row 0, which the exact QP
    keeps.

    >>> import numpy as np
    >>> from cbfdocs.qp import project, sequential_projection
    >>> A, b = np.array([[1.0, 0.0], [-1.0, 1.0]]), np.zeros(2)
    >>> u = sequential_projection([-1.0, -2.0], A, b)
    >>> bool(A[0] @ u >= 0), bool(np.all(A @ project([-1.0, -2.0], A, b).u >= -1e-12))
    (False, True)
    """
    u = np.asarray(u_nom, dtype=float).copy()
    for a_i, b_i in zip(np.asarray(A, dtype=float), np.asarray(b, dtype=float), strict=True):
        u = closed_form_projection(u, a_i, float(b_i))
    return u


# --------------------------------------------------------------------------- input checks


def _check_problem(u_nom: Any, A: Any, b: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    u0 = np.asarray(u_nom, dtype=float)
    if u0.ndim not in (1, 2) or u0.shape[-1] == 0:
        raise InvalidShapeError(f"u_nom must have shape (n,) or (N, n), got {u0.shape}")
    single = u0.ndim == 1
    n = u0.shape[-1]
    A_ = np.asarray(A, dtype=float)
    b_ = np.asarray(b, dtype=float)
    if A_.size == 0:
        A_ = A_.reshape((*u0.shape[:-1], 0, n))
        b_ = b_.reshape((*u0.shape[:-1], 0))
    if A_.ndim != u0.ndim + 1 or A_.shape[-1] != n or A_.shape[:-2] != u0.shape[:-1]:
        raise InvalidShapeError(
            f"A must have shape {(*u0.shape[:-1], 'm', n)} to match u_nom, got {A_.shape}"
        )
    if b_.shape != A_.shape[:-1]:
        raise InvalidShapeError(f"b must have shape {A_.shape[:-1]} to match A, got {b_.shape}")
    bad = _kernel().first_non_finite(u0, A_, b_)
    if bad:
        raise InvalidShapeError(f"{('u_nom', 'A', 'b')[bad - 1]} must be finite (no NaN or inf)")
    if single:
        return u0[None], A_[None], b_[None], True
    return u0, A_, b_, False


def _check_bounds(lower: Any, upper: Any, n_batch: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    scalar_lo, scalar_hi = _scalar_bound(lower, -math.inf), _scalar_bound(upper, math.inf)
    if scalar_lo is not None and scalar_hi is not None:  # the usual box: one number a side
        if scalar_lo < math.inf and scalar_hi > -math.inf and scalar_lo <= scalar_hi:
            return _constant_row(scalar_lo, n), _constant_row(scalar_hi, n)
    lo = _bound_array(lower, -np.inf, n_batch, n)
    hi = _bound_array(upper, np.inf, n_batch, n)
    if lower is not None and np.any(lo == np.inf):
        raise InvalidParameterError(
            f"lower must be < inf (a finite bound or -inf), got {shown(lower)}"
        )
    if upper is not None and np.any(hi == -np.inf):
        raise InvalidParameterError(
            f"upper must be > -inf (a finite bound or inf), got {shown(upper)}"
        )
    if lower is not None and upper is not None and np.any(lo > hi):
        raise InvalidParameterError(
            f"lower must be <= upper componentwise, got lower={shown(lower)}, upper={shown(upper)}"
        )
    return lo, hi


def _scalar_bound(bound: Any, default: float) -> float | None:
    """``bound`` as a float when it is None (then ``default``) or one real number, not NaN;
    otherwise None (the general checks below handle it and name what is wrong)."""
    if bound is None:
        return default
    if isinstance(bound, int | float) and not isinstance(bound, bool) and bound == bound:
        return float(bound)
    return None


def _bound_array(bound: Any, default: float, n_batch: int, n: int) -> np.ndarray:
    """One side of the box as a contiguous float array of shape (N, n), or (1, n) when it is
    the same for every instance (the kernel broadcasts a single row). NaN is rejected."""
    if bound is None:
        return _constant_row(default, n)
    if isinstance(bound, int | float) and not isinstance(bound, bool):
        if bound != bound:
            raise InvalidParameterError("lower/upper must not be NaN")
        return _constant_row(float(bound), n)
    try:
        array = np.ascontiguousarray(np.broadcast_to(np.asarray(bound, dtype=float), (n_batch, n)))
    except ValueError as exc:
        raise InvalidShapeError(
            f"lower/upper must be a scalar or broadcast to {(n_batch, n)}, got {bound!r}"
        ) from exc
    if np.isnan(array).any():
        raise InvalidParameterError("lower/upper must not be NaN")
    return array


@cache
def _constant_row(value: float, n: int) -> np.ndarray:
    row = np.full((1, n), value)
    row.flags.writeable = False
    return row


def _resolve_solver(solver: str, n: int) -> str:
    if solver == "auto":
        if n <= EXACT_MAX_DIM:
            return "exact"
        for name in ("daqp", "quadprog", "clarabel", "osqp"):
            if name in qpsolvers_backends():
                return name
        raise UnknownNameError("no qpsolvers backend is installed for n > 3")
    if solver == "exact":
        if n > EXACT_MAX_DIM:
            raise InvalidParameterError(
                f"solver='exact' handles inputs of dimension <= {EXACT_MAX_DIM}, got n={n}; "
                "use solver='auto' or a qpsolvers backend"
            )
        return "exact"
    if solver not in qpsolvers_backends():
        choices = ["auto", "exact", *qpsolvers_backends()]
        raise UnknownNameError(f"unknown solver {solver!r}: choose one of {', '.join(choices)}")
    return solver


# ---------------------------------------------------------------- exact active-set solver


@cache
def _kernel() -> Any:
    """The compiled kernel module, imported on first use (importing numba takes a third of a
    second) and then looked up once, not through the import system on every call."""
    from . import _qp_kernel

    return _qp_kernel


@cache
def _subsets(n_rows: int, size: int) -> np.ndarray:
    """All index sets of the given size, as an int array of shape (K, size)."""
    combos = list(itertools.combinations(range(n_rows), size))
    return np.array(combos, dtype=np.int64).reshape(len(combos), size)


def _solve_exact(
    u0: np.ndarray,
    A: np.ndarray,
    b: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    rho: float | None,
    tol: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None, str]:
    """Active sets by size (none, one row, pruned pairs, then triples and quadruples).

    The search runs in the compiled kernel :mod:`cbfdocs._qp_kernel`, one instance at a time;
    triples and quadruples are only tried for lifted dimensions 3 and 4. A slack problem
    always has a solution, so should rounding ever leave the search without one, that
    instance is solved again by a :mod:`qpsolvers` backend (:func:`_rescue_slack`) and the
    solver name says so (``"exact+daqp"``).
    """
    n_batch, m, n = A.shape
    dim = n + (rho is not None)
    max_rows = m + 2 * n
    subsets3 = _subsets(max_rows if dim >= 3 else 0, 3)
    subsets4 = _subsets(max_rows if dim >= 4 else 0, 4)
    u = np.empty((n_batch, n))
    lam = np.empty((n_batch, m))
    delta = np.empty(n_batch)
    feasible = np.empty(n_batch, dtype=np.bool_)
    weight = 0.0 if rho is None else float(rho)
    _kernel().solve_batch(
        u0, A, b, lo, hi, weight, tol, subsets3, subsets4, u, lam, delta, feasible
    )
    if rho is None:
        return u, feasible, lam, None, "exact"
    name = "exact"
    if not feasible.all():
        name += "".join(
            f"+{b}" for b in _rescue_slack(u0, A, b, lo, hi, rho, tol, u, lam, delta, feasible)
        )
    return u, feasible, lam, delta, name


def _rescue_slack(
    u0: np.ndarray,
    A: np.ndarray,
    b: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    rho: float,
    tol: float,
    u: np.ndarray,
    lam: np.ndarray,
    delta: np.ndarray,
    feasible: np.ndarray,
) -> list[str]:
    """Fill in, from a backend, slack instances the exact search left without an answer.

    A slack problem is feasible whatever its rows (the box alone is), so "infeasible" is
    never a right answer for it. The tests check on many random problems that this path is
    not taken; it is a guard, so that rounding can never stop a run. Returns the names of the
    backends that answered.
    """
    missing = np.flatnonzero(~feasible)
    used: list[str] = []
    pick = lambda bound: bound if bound.shape[0] == 1 else bound[missing]  # noqa: E731
    for name in ("daqp", "quadprog", "clarabel"):
        if name not in qpsolvers_backends():
            continue
        u_k, ok, lam_k, delta_k = _solve_qpsolvers(
            u0[missing], A[missing], b[missing], pick(lo), pick(hi), rho, name, tol
        )
        assert delta_k is not None
        found = missing[ok]
        u[found], lam[found], delta[found], feasible[found] = u_k[ok], lam_k[ok], delta_k[ok], True
        missing = missing[~ok]
        used += [name] if found.size else []
        if not missing.size:
            return used
    raise DefectError(
        f"no solver found the solution of {missing.size} slack problem(s), which always have "
        "one; please report this with the problem's data"
    )


# ------------------------------------------------------------------------ qpsolvers path


def _solve_qpsolvers(
    u0: np.ndarray,
    A: np.ndarray,
    b: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    rho: float | None,
    name: str,
    tol: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """One backend call per instance; an answer that breaks a row of ``A`` counts as none.

    Everything around the calls (the objective, the acceptance test) is built or run once per
    batch, so the wrapper adds little to the backend's own time.
    """
    n_batch, m, n = A.shape
    u = np.full((n_batch, n), np.nan)
    lam = np.full((n_batch, m), np.nan)
    slack = np.zeros(n_batch)
    found = np.zeros(n_batch, dtype=bool)
    P = np.eye(n) if rho is None else np.diag(np.append(np.ones(n), rho))
    bounded = bool(np.isfinite(lo).any() or np.isfinite(hi).any() or rho is not None)
    for k in range(n_batch):
        lo_k, hi_k = lo[min(k, lo.shape[0] - 1)], hi[min(k, hi.shape[0] - 1)]
        sol = _qpsolvers_instance(P, u0[k], A[k], b[k], lo_k, hi_k, bounded, rho is not None, name)
        if sol is None:
            continue
        x, z = sol
        found[k] = True
        u[k] = x[:n]
        lam[k] = np.maximum(z[:m], 0.0)
        if rho is not None:
            slack[k] = max(float(x[n]), 0.0)
    feasible = _kernel().rows_hold(A, b, u, slack, _backend_tolerance(name, tol)) & found
    if not feasible.all():
        u[~feasible] = np.nan
        lam[~feasible] = np.nan
        slack[~feasible] = np.nan
    return u, feasible, lam, None if rho is None else slack


def project_sparse(
    u_nom: Any,
    A: Any,
    b: Any,
    *,
    lower: Any = None,
    upper: Any = None,
    solver: str = "clarabel",
    tol: float = _DEFAULT_TOL,
) -> Projection:
    r"""One large projection with sparse rows, through a :mod:`qpsolvers` backend.

    Solves :math:`\min \tfrac12\|u-u_{\mathrm{nom}}\|^2` subject to :math:`A u \ge b` and
    the box, like :func:`project` without slack, for one problem whose rows are sparse (the
    centralised multi-agent filter: ``2N`` inputs, two nonzero blocks per pair row). The
    objective and the rows go to the backend as :mod:`scipy.sparse` matrices (dense ones for
    a backend that only takes dense matrices), with the backend's tight tolerances; an answer
    that breaks a row by more than the backend's tolerance, relative to the row's size, counts
    as none.

    Parameters
    ----------
    u_nom : array_like, shape (n,)
        Nominal input.
    A : scipy.sparse matrix or array_like, shape (m, n)
        Constraint rows.
    b : array_like, shape (m,)
        Right-hand sides.
    lower, upper : float or array_like, optional
        Box bounds on ``u`` (scalar or ``(n,)``), constraints of the QP.
    solver : str, optional
        A :mod:`qpsolvers` backend name (default clarabel, an interior-point method run to
        a duality gap of 1e-12).
    tol : float, optional
        Feasibility tolerance, relative to each row's scale.

    Returns
    -------
    Projection
        With ``feasible`` of shape ``()``; ``u`` and the multipliers are NaN when the backend
        finds no solution.

    Raises
    ------
    InvalidShapeError
        On inconsistent shapes or non-finite entries.
    UnknownNameError
        On a solver name that is not an installed backend.

    Examples
    --------
    Two agents on a line, 0.5 apart, closing in at 1 m/s each, must keep
    :math:`u_2 - u_1 \ge -0.5` (one pair row with two nonzero entries):

    >>> import numpy as np
    >>> import scipy.sparse as sp
    >>> from cbfdocs.qp import project_sparse
    >>> row = sp.csr_matrix(np.array([[-1.0, 1.0]]))
    >>> res = project_sparse([1.0, -1.0], row, [-0.5])
    >>> np.round(res.u, 6), bool(res.feasible)
    (array([ 0.25, -0.25]), True)
    """
    import scipy.sparse as sp

    u0 = np.asarray(u_nom, dtype=float)
    if u0.ndim != 1 or u0.size == 0 or not np.isfinite(u0).all():
        raise InvalidShapeError(f"u_nom must be a finite vector of shape (n,), got {u0.shape}")
    n = u0.size
    rows = sp.csr_matrix(A, dtype=float) if sp.issparse(A) else sp.csr_matrix(np.atleast_2d(A))
    b_ = np.asarray(b, dtype=float).reshape(-1)
    m = b_.size
    if rows.shape != (m, n) and not (m == 0 and rows.shape[1] in (0, n)):
        raise InvalidShapeError(
            f"A must have shape {(m, n)} to match u_nom and b, got {rows.shape}"
        )
    if not (np.isfinite(rows.data).all() and np.isfinite(b_).all()):
        raise InvalidShapeError("A and b must be finite (no NaN or inf)")
    lo, hi = _check_bounds(lower, upper, 1, n)
    if solver not in qpsolvers_backends():
        choices = ", ".join(qpsolvers_backends())
        raise UnknownNameError(f"unknown solver {solver!r}: choose one of {choices}")
    bounded = bool(np.isfinite(lo).any() or np.isfinite(hi).any())
    for attempt, (name, options) in enumerate(_sparse_attempts(solver)):
        if attempt == 1 and not _box_and_rows_feasible(rows, b_, lo, hi):
            break  # certified: no input meets the rows and the box
        answer = _sparse_answer(u0, rows, b_, lo, hi, bounded, name, options, tol)
        if answer is not None:
            return Projection(answer[0], np.array(True), answer[1], None, name)
    return Projection(np.full(n, np.nan), np.array(False), np.full(m, np.nan), None, solver)


def _sparse_attempts(solver: str) -> list[tuple[str, dict[str, Any]]]:
    """The backends :func:`project_sparse` asks, in order, with their options.

    First the chosen backend with tight tolerances; if it gives no checked answer and a
    linear program (HiGHS) finds the rows and the box feasible, the same backend with its
    own default tolerances (an interior-point method asked for 1e-12 may stop with
    "insufficient progress" on a well-posed problem), then the dense active-set solver
    ``daqp``, which is exact. A problem is reported infeasible only when the LP says so or
    every attempt fails.
    """
    attempts = [(solver, _BACKEND_OPTIONS.get(solver, {})), (solver, {})]
    if solver != "daqp":
        attempts.append(("daqp", {}))
    return attempts


def _sparse_answer(
    u0: np.ndarray,
    rows: Any,
    b_: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    bounded: bool,
    solver: str,
    options: dict[str, Any],
    tol: float,
) -> tuple[np.ndarray, np.ndarray] | None:
    """One backend's answer to a :func:`project_sparse` problem, checked against the rows.

    Returns
    -------
    tuple of numpy.ndarray or None
        The input and the rows' multipliers; None when the backend finds no solution or its
        answer breaks a row by more than its tolerance, relative to the row's size.
    """
    import qpsolvers
    import scipy.sparse as sp

    n, m = u0.size, b_.size
    P: Any = sp.identity(n, format="csc")
    G: Any = -rows.tocsc() if m else None
    if solver not in qpsolvers.sparse_solvers:
        P, G = P.toarray(), None if G is None else G.toarray()
    problem = qpsolvers.Problem(
        P,
        -u0,
        G,
        -b_ if m else None,
        lb=lo[0] if bounded else None,
        ub=hi[0] if bounded else None,
    )
    try:
        solution = _solve_quietly(problem, solver, options)
    except Exception:  # a backend that raises on infeasibility reports "no solution"
        return None
    x = solution.x
    if not solution.found or x is None or not np.isfinite(x).all():
        return None
    x = np.asarray(x, dtype=float)
    if not m:
        return x, np.zeros(0)
    residual = rows @ x - b_
    scale = 1.0 + np.abs(b_) + abs(rows) @ np.full(n, np.abs(x).max())
    if np.any(residual < -_backend_tolerance(solver, tol) * scale):
        return None
    z = solution.z if solution.z is not None else np.zeros(m)
    return x, np.maximum(np.asarray(z, dtype=float)[:m], 0.0)


def _box_and_rows_feasible(rows: Any, b_: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Is there an input with ``rows @ u >= b_`` inside the box? (A linear program, HiGHS.)

    Parameters
    ----------
    rows : scipy.sparse matrix, shape (m, n)
        Constraint rows.
    b_ : numpy.ndarray, shape (m,)
        Right-hand sides.
    lo, hi : numpy.ndarray, shape (1, n)
        Box bounds (infinite where absent).

    Returns
    -------
    bool
        False only when HiGHS proves the set empty.
    """
    from scipy.optimize import linprog

    n = rows.shape[1]
    if not b_.size:
        return bool(np.all(lo[0] <= hi[0]))
    bounds = [(None if not np.isfinite(a) else a, None if not np.isfinite(b) else b)
              for a, b in zip(lo[0], hi[0], strict=True)]  # fmt: skip
    result = linprog(np.zeros(n), A_ub=-rows, b_ub=-b_, bounds=bounds, method="highs")
    return bool(result.status != 2)  # 2: infeasible


# First-order backends stop at a coarse accuracy by default; ask them for a tight one.
_BACKEND_OPTIONS: dict[str, dict[str, Any]] = {
    "clarabel": {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-12},
    "osqp": {
        "eps_abs": 1e-10,
        "eps_rel": 1e-10,
        "polishing": True,
        "max_iter": 200_000,
        "verbose": False,
    },
}


def _solve_quietly(problem: Any, name: str, options: dict[str, Any] | None = None) -> Any:
    """Solve with a backend, without its status warnings (e.g. Clarabel's "AlmostSolved").

    Every answer is checked against the rows by the caller, so a backend's own opinion of
    its accuracy adds nothing but noise on a page or in a terminal. ``options`` default to
    the backend's tight ones (``_BACKEND_OPTIONS``).
    """
    import qpsolvers

    chosen = _BACKEND_OPTIONS.get(name, {}) if options is None else options
    if name in _CHATTY_BACKENDS:
        chosen = {**chosen, "verbose": False}
    with warnings.catch_warnings(), _c_output_to_stderr(name in _CHATTY_BACKENDS):
        warnings.simplefilter("ignore", UserWarning)
        return qpsolvers.solve_problem(problem, solver=name, **chosen)


#: Backends whose compiled code prints to standard output even when told to be quiet (osqp:
#: "Polishing not needed ..."); their output goes to standard error, so that ``--json``
#: output stays one JSON object.
_CHATTY_BACKENDS = frozenset({"osqp", "scs"})


@contextlib.contextmanager
def _c_output_to_stderr(active: bool) -> Iterator[None]:
    """Send what a backend writes to standard output to standard error meanwhile: both
    what compiled code writes to file descriptor 1 and what goes through ``sys.stdout``."""
    if not active:
        yield
        return
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        with contextlib.redirect_stdout(sys.stderr):  # bindings that print through Python
            yield
    finally:
        _flush_c_streams()  # C's stdout buffer goes out now, to descriptor 2
        os.dup2(saved, 1)
        os.close(saved)


@cache
def _c_library() -> Any:
    """The C library of this process (for ``fflush``), or None where it cannot be loaded."""
    import ctypes

    try:
        return ctypes.CDLL(None)
    except OSError:  # pragma: no cover - every POSIX system has one
        return None


def _flush_c_streams() -> None:
    """``fflush(NULL)``: write out what compiled code left in C's stdio buffers."""
    library = _c_library()
    if library is not None:
        library.fflush(None)


def _backend_tolerance(name: str, tol: float) -> float:
    """Relative feasibility slack granted to a backend's answer (first-order ones are coarse)."""
    return 1e-4 if name in ("osqp", "scs", "proxqp", "piqp") else 1e3 * tol


def _qpsolvers_instance(
    P: np.ndarray,
    u0: np.ndarray,
    A: np.ndarray,
    b: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    bounded: bool,
    with_slack: bool,
    name: str,
) -> tuple[np.ndarray, np.ndarray] | None:
    """Solve one instance with a qpsolvers backend; ``None`` when it finds no solution.

    ``P`` is the objective's matrix, shared by every instance. The box goes to the backend as
    its own bounds ``lb <= x <= ub`` (each backend takes them natively or converts them), with a
    slack ``x = (u, delta)`` and ``delta >= 0``; ``bounded`` is False when there are none.
    """
    import qpsolvers

    m = A.shape[0]
    if with_slack:
        q = np.append(-u0, 0.0)
        G = -np.hstack([A, np.ones((m, 1))])
        lb, ub = np.append(lo, 0.0), np.append(hi, np.inf)
    else:
        q, G, lb, ub = -u0, -A, lo, hi
    problem = qpsolvers.Problem(
        P,
        q,
        G if m else None,
        -b if m else None,
        lb=lb if bounded else None,
        ub=ub if bounded else None,
    )
    try:
        solution = _solve_quietly(problem, name)
    except Exception:  # a backend that raises on infeasibility reports "no solution"
        return None
    x = solution.x
    if not solution.found or x is None or not np.isfinite(x).all():
        return None
    z = solution.z if solution.z is not None and m else np.zeros(m)
    return np.asarray(x, dtype=float), np.asarray(z, dtype=float)
