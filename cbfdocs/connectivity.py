r"""Network connectivity of N agents: smooth Laplacian, the matrix barrier, three filters.

Agents are single integrators :math:`\dot x_i = u_i` in the plane. Agents closer than the
communication range :math:`R` share an edge of weight (:func:`edge_weights`)

.. math::

    a_{ij}(x) = \exp\big((1 - d_{ij}^2/R^2)^2\big) - 1 \quad (d_{ij} \le R), \qquad
    a_{ij} = 0 \quad (d_{ij} > R),

which reaches zero at :math:`d_{ij} = R` with zero slope, so the weighted Laplacian
:math:`L(x) = D(x) - A(x)` (:func:`laplacian`) is :math:`C^1` and its Jacobian
:math:`\partial L / \partial x_k` (:func:`laplacian_jacobian`) is continuous. The team is
connected when the algebraic connectivity :math:`\lambda_2(L)` is positive; it keeps the
margin :math:`\lambda_2 \ge \varepsilon` exactly when the matrix barrier
(:func:`connectivity_barrier`)

.. math::

    H(x) = L(x) + \beta\,\mathbf 1 \mathbf 1^\top - \varepsilon I, \qquad
    \beta N > \varepsilon,

is positive semidefinite (see :doc:`/theory/connectivity_mcbf`; with :math:`\beta =
\varepsilon / N` instead, :math:`H` is singular along :math:`\mathbf 1` at every state).

The filters, each returning a :class:`ConnectivityResult`:

- :func:`mcbf_filter`: the exact matrix CBF filter, :math:`\min \sum_i \|u_i -
  u_i^{\mathrm{nom}}\|^2` subject to the LMI :math:`\dot H + c_\alpha H \succeq \delta I`
  and the pairwise collision rows of :mod:`cbfdocs.multiagent`, one small SDP through
  :func:`cbfdocs.matrix.lmi_filter`;
- :func:`scalar_lambda2_filter`: the scalar CBF :math:`\nabla\lambda_2^\top u \ge
  -c_\alpha(\lambda_2 - \varepsilon)` with :math:`\nabla_k \lambda_2 = v_2^\top
  (\partial L/\partial x_k) v_2` (Capelli and Sabattini) and the same collision rows, a QP;
- :func:`eigenstep_filter`: one step along the gradient of the smallest eigenvalue of the
  block-diagonal LMI (connectivity and collision), the approximation of CBF Lab, kept to
  count how often it leaves the LMI violated.

Agents listed in ``pinned`` (a leader) keep their nominal input; when no input of the
others satisfies the constraints, every agent stops (the emergency stop, which keeps
:math:`L` and every distance where they are).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import Any, Literal

import numpy as np

from .errors import InvalidParameterError, InvalidShapeError, check_positive
from .matrix import AffineMatrix
from .matrix import eigenstep_filter as _eigenstep
from .multiagent import PairRows, pairwise_rows
from .qp import project

__all__ = [
    "FILTERS",
    "ConnectivityResult",
    "ConnectivityRows",
    "FilterName",
    "algebraic_connectivity",
    "collision_rows",
    "connectivity_barrier",
    "connectivity_lmi",
    "edge_weights",
    "eigenstep_filter",
    "fiedler_gradient",
    "laplacian",
    "laplacian_jacobian",
    "mcbf_filter",
    "on_complement",
    "scalar_lambda2_filter",
    "state_rows",
]

FilterName = Literal["mcbf", "scalar-lambda2", "eigen-step"]
#: The filters of the demo: the exact MCBF, the scalar lambda_2 CBF, CBF Lab's eigen-step.
FILTERS: tuple[str, ...] = ("mcbf", "scalar-lambda2", "eigen-step")
#: Feasibility tolerance of the filters' answers, relative to each constraint's scale.
FILTER_TOL = 1e-9
#: Tolerance of the SDP's answers, relative to the LMI's scale: when the LMI is active,
#: Clarabel sometimes stops ("AlmostSolved") with the LMI broken by about 1e-10 of it.
SDP_TOL = 1e-8
#: Clarabel's tolerances for the connectivity SDP: at the default 1e-12 it stalls
#: ("AlmostSolved") on states just outside the safe set; at 1e-10 it solves them.
SDP_SETTINGS: dict[str, float] = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10}


def _check_positions(x: Any) -> np.ndarray:
    array = np.asarray(x, dtype=float)
    if array.ndim != 2 or array.shape[1] != 2 or array.shape[0] < 2:
        raise InvalidShapeError(f"x must have shape (N, 2) with N >= 2, got {array.shape}")
    if not np.isfinite(array).all():
        raise InvalidShapeError("x must be finite (no NaN or inf)")
    return array


# ------------------------------------------------------------------------ the graph


def edge_weights(x: Any, R: float) -> tuple[np.ndarray, np.ndarray]:
    r"""Edge weights :math:`a_{ij}` and their derivatives :math:`\partial a_{ij}/\partial
    (d_{ij}^2)`.

    .. math::

        a_{ij} = e^{q^2} - 1,\quad
        \frac{\partial a_{ij}}{\partial (d^2)} = -\frac{2 q}{R^2} e^{q^2},\qquad
        q = 1 - d_{ij}^2 / R^2 \quad (d_{ij} < R),

    both zero for :math:`d_{ij} \ge R` (so both are continuous at :math:`d = R`).

    Parameters
    ----------
    x : array_like, shape (N, 2)
        Positions (m).
    R : float
        Communication range :math:`R > 0` (m).

    Returns
    -------
    weights : numpy.ndarray, shape (N, N)
        Symmetric, zero diagonal, in :math:`[0, e - 1]`.
    slopes : numpy.ndarray, shape (N, N)
        :math:`\partial a_{ij} / \partial (d_{ij}^2)` (1/m²), zero on the diagonal.
    """
    pos = _check_positions(x)
    R = check_positive("R", R)
    diff = pos[:, None, :] - pos[None, :, :]
    d2 = np.einsum("ijk,ijk->ij", diff, diff)
    q = 1.0 - d2 / R**2
    inside = q > 0.0
    np.fill_diagonal(inside, False)
    grow = np.exp(np.where(inside, q, 0.0) ** 2)
    weights = np.where(inside, grow - 1.0, 0.0)
    slopes = np.where(inside, -2.0 * q / R**2 * grow, 0.0)
    return weights, slopes


def laplacian(x: Any, R: float) -> np.ndarray:
    r"""The weighted graph Laplacian :math:`L(x) = D(x) - A(x)`.

    Parameters
    ----------
    x : array_like, shape (N, 2)
        Positions (m).
    R : float
        Communication range (m).

    Returns
    -------
    numpy.ndarray, shape (N, N)
        Symmetric, positive semidefinite, :math:`L \mathbf 1 = 0`.
    """
    weights, _ = edge_weights(x, R)
    return np.diag(weights.sum(axis=1)) - weights


def laplacian_jacobian(x: Any, R: float) -> np.ndarray:
    r"""The derivatives :math:`\partial L / \partial x_k` for the stacked state
    :math:`(x_{1,x}, x_{1,y}, x_{2,x}, \dots)`.

    With :math:`E_{ij} = (e_i - e_j)(e_i - e_j)^\top`, :math:`L = \sum_{i<j} a_{ij} E_{ij}`,
    so

    .. math::

        \frac{\partial L}{\partial x_i} = \sum_{j \ne i} 2\,a'_{ij}\,(x_i - x_j)\,E_{ij},
        \qquad a'_{ij} = \partial a_{ij} / \partial (d_{ij}^2).

    Parameters
    ----------
    x : array_like, shape (N, 2)
        Positions (m).
    R : float
        Communication range (m).

    Returns
    -------
    numpy.ndarray, shape (2N, N, N)
        Entry ``2 i + c`` is :math:`\partial L / \partial x_{i,c}`; each is symmetric with
        :math:`\mathbf 1` in its kernel.
    """
    pos = _check_positions(x)
    n = pos.shape[0]
    _, slopes = edge_weights(pos, R)
    i, j = np.nonzero(np.triu(slopes != 0.0, k=1))
    grad = 2.0 * slopes[i, j, None] * (pos[i] - pos[j])  # d a_ij / d x_i, shape (P, 2)
    out = np.zeros((2 * n, n, n))
    for c in range(2):
        for rows, sign in ((i, 1.0), (j, -1.0)):
            k = 2 * rows + c
            g = sign * grad[:, c]
            np.add.at(out, (k, i, i), g)
            np.add.at(out, (k, j, j), g)
            np.add.at(out, (k, i, j), -g)
            np.add.at(out, (k, j, i), -g)
    return out


def algebraic_connectivity(L: Any) -> np.ndarray:
    r"""The eigenvalues :math:`\lambda_1 = 0 \le \lambda_2 \le \dots \le \lambda_N` of a
    Laplacian.

    Parameters
    ----------
    L : array_like, shape (N, N)
        A Laplacian.

    Returns
    -------
    numpy.ndarray, shape (N,)
        Ascending; ``[1]`` is the algebraic connectivity :math:`\lambda_2`.
    """
    return np.linalg.eigvalsh(np.asarray(L, dtype=float))


def connectivity_barrier(L: Any, eps: float, beta: float = 1.0) -> np.ndarray:
    r"""The matrix barrier :math:`H = L + \beta \mathbf 1\mathbf 1^\top - \varepsilon I`.

    For a Laplacian :math:`L` and :math:`\beta N > \varepsilon`, :math:`H \succeq 0` exactly
    when :math:`\lambda_2(L) \ge \varepsilon`: :math:`H` has the eigenvalue
    :math:`\beta N - \varepsilon > 0` along :math:`\mathbf 1` and :math:`\lambda_k -
    \varepsilon` on the eigenvectors of :math:`L` orthogonal to it.

    Parameters
    ----------
    L : array_like, shape (N, N)
        A Laplacian.
    eps : float
        Margin :math:`\varepsilon > 0`.
    beta : float, optional
        Weight :math:`\beta > \varepsilon / N` of :math:`\mathbf 1 \mathbf 1^\top`.

    Returns
    -------
    numpy.ndarray, shape (N, N)
        :math:`H`.

    Raises
    ------
    InvalidParameterError
        If :math:`\beta N \le \varepsilon` (then :math:`H` is singular or indefinite along
        :math:`\mathbf 1` whatever the state).
    """
    L_ = np.asarray(L, dtype=float)
    n = L_.shape[0]
    eps = check_positive("eps", eps)
    beta = check_positive("beta", beta)
    if beta * n <= eps:
        raise InvalidParameterError(
            f"beta={beta:g} is out of range: must be > eps / N = {eps / n:.4g}, or H is "
            f"singular along the vector of ones at every state"
        )
    return L_ + beta * np.ones((n, n)) - eps * np.eye(n)


# ------------------------------------------------------------------------ the constraints


@dataclass(frozen=True)
class ConnectivityRows:
    """Everything the filters need at one state.

    Attributes
    ----------
    L : numpy.ndarray, shape (N, N)
        Laplacian.
    dL : numpy.ndarray, shape (2N, N, N)
        Its Jacobian.
    eigenvalues : numpy.ndarray, shape (N,)
        Of ``L``, ascending.
    eigenvectors : numpy.ndarray, shape (N, N)
        Of ``L``, as columns.
    H : numpy.ndarray, shape (N, N)
        The matrix barrier.
    pairs : PairRows
        The pairwise collision rows (every pair).
    """

    L: np.ndarray
    dL: np.ndarray
    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    H: np.ndarray
    pairs: PairRows

    @property
    def lambda2(self) -> float:
        r""":math:`\lambda_2(L)`."""
        return float(self.eigenvalues[1])


def collision_rows(x: Any, d_safe: float, alpha: float) -> PairRows:
    r"""Pairwise collision rows :math:`2(x_i - x_j)^\top(u_i - u_j) \ge -\alpha h_{ij}` of
    every pair (:func:`cbfdocs.multiagent.pairwise_rows`).

    Parameters
    ----------
    x : array_like, shape (N, 2)
        Positions (m).
    d_safe : float
        Distance kept between agents, :math:`2r` (m).
    alpha : float
        Class-K gain of the collision barrier (1/s).

    Returns
    -------
    PairRows
        Barrier values and rows.
    """
    pos = _check_positions(x)
    i, j = np.triu_indices(pos.shape[0], k=1)
    return pairwise_rows(pos, np.column_stack([i, j]).astype(np.intp), d_safe, alpha)


def state_rows(x: Any, *, R: float, eps: float, d_safe: float, alpha: float) -> ConnectivityRows:
    """Laplacian, Jacobian, spectrum, barrier and collision rows at a state.

    Parameters
    ----------
    x : array_like, shape (N, 2)
        Positions (m).
    R : float
        Communication range (m).
    eps : float
        Connectivity margin.
    d_safe : float
        Distance kept between agents (m).
    alpha : float
        Class-K gain of the collision rows (1/s).

    Returns
    -------
    ConnectivityRows
        At ``x``.
    """
    pos = _check_positions(x)
    L = laplacian(pos, R)
    values, vectors = np.linalg.eigh(L)
    return ConnectivityRows(
        L=L,
        dL=laplacian_jacobian(pos, R),
        eigenvalues=values,
        eigenvectors=vectors,
        H=connectivity_barrier(L, eps),
        pairs=collision_rows(pos, d_safe, alpha),
    )


def _pair_matrix(pairs: PairRows, n: int) -> np.ndarray:
    """The collision rows as a dense ``(P, 2N)`` matrix acting on the stacked input."""
    G = np.zeros((len(pairs), 2 * n))
    index = np.arange(len(pairs))
    i, j = pairs.pairs[:, 0], pairs.pairs[:, 1]
    for c in range(2):
        G[index, 2 * i + c] = pairs.a[:, c]
        G[index, 2 * j + c] = -pairs.a[:, c]
    return G


def connectivity_lmi(rows: ConnectivityRows, c_alpha: float, delta: float = 0.0) -> AffineMatrix:
    r"""The LMI :math:`\dot H(x, u) + c_\alpha H(x) - \delta I \succeq 0` in the stacked
    input :math:`u \in \mathbb R^{2N}`.

    For single integrators :math:`\dot H = \sum_k u_k\,\partial L/\partial x_k` (the terms
    :math:`\beta\mathbf 1\mathbf 1^\top - \varepsilon I` are constant).

    Parameters
    ----------
    rows : ConnectivityRows
        The state's constraints (:func:`state_rows`).
    c_alpha : float
        Class-K gain :math:`c_\alpha > 0` (1/s).
    delta : float, optional
        Margin :math:`\delta \ge 0`.

    Returns
    -------
    AffineMatrix
        :math:`M(u) = c_\alpha H - \delta I + \sum_k u_k \partial L / \partial x_k`.
    """
    c_alpha = check_positive("c_alpha", c_alpha)
    delta = check_positive("delta", delta, allow_zero=True)
    n = rows.H.shape[0]
    return AffineMatrix(c_alpha * rows.H - delta * np.eye(n), rows.dL)


def fiedler_gradient(rows: ConnectivityRows) -> np.ndarray:
    r"""The gradient :math:`v_2^\top (\partial L/\partial x_k) v_2` of :math:`\lambda_2`, for
    the unit eigenvector :math:`v_2` that ``numpy.linalg.eigh`` returns.

    It is the gradient of :math:`\lambda_2` only where :math:`\lambda_2` is simple; at
    :math:`\lambda_2 = \lambda_3` the eigenvector, and with it this vector, is one choice
    among many.

    Parameters
    ----------
    rows : ConnectivityRows
        The state's constraints.

    Returns
    -------
    numpy.ndarray, shape (2N,)
        The row of the scalar CBF.
    """
    v = rows.eigenvectors[:, 1]
    return np.einsum("a,kab,b->k", v, rows.dL, v)


# ------------------------------------------------------------------------ the filters


@dataclass(frozen=True)
class ConnectivityResult:
    """What a connectivity filter did in one step.

    Attributes
    ----------
    u : numpy.ndarray, shape (N, 2)
        Inputs to apply (all zero, the emergency stop, when infeasible).
    feasible : bool
        Whether the filter's constraints had a solution.
    lmi_min_eigenvalue : float
        :math:`\\lambda_{\\min}(\\dot H + c_\\alpha H - \\delta I)` at the applied input
        (negative: the matrix CBF condition is broken).
    collision_slack : float
        Smallest :math:`\\dot h_{ij} + \\alpha h_{ij}` at the applied input (negative: a
        collision row is broken; ``inf`` without pairs).
    rows : ConnectivityRows
        The constraints at the state.
    solver : str
        ``"clarabel"`` (SDP), the QP backend, or ``"eigenstep"``.
    """

    u: np.ndarray
    feasible: bool
    lmi_min_eigenvalue: float
    collision_slack: float
    rows: ConnectivityRows
    solver: str


def _check_inputs(x: Any, u_nom: Any) -> tuple[np.ndarray, np.ndarray]:
    pos = _check_positions(x)
    u0 = np.asarray(u_nom, dtype=float)
    if u0.shape != pos.shape or not np.isfinite(u0).all():
        raise InvalidShapeError(f"u_nom must be finite with shape {pos.shape}, got {u0.shape}")
    return pos, u0


@cache
def _complement_basis(n: int) -> np.ndarray:
    """An orthonormal basis ``Q``, shape (n, n - 1), of the vectors orthogonal to ones."""
    q, _ = np.linalg.qr(np.column_stack([np.ones(n), np.eye(n)[:, : n - 1]]))
    basis = np.ascontiguousarray(q[:, 1:])
    basis.flags.writeable = False
    return basis


def on_complement(lmi: AffineMatrix) -> AffineMatrix:
    r"""The LMI restricted to the complement of :math:`\mathbf 1`: :math:`Q^\top M(u) Q`.

    Every slope :math:`\partial L/\partial x_k` has :math:`\mathbf 1` in its kernel and
    :math:`H \mathbf 1 = (\beta N - \varepsilon)\mathbf 1`, so :math:`\mathbf 1` is an
    eigenvector of :math:`M(u)` with the same positive eigenvalue :math:`c_\alpha(\beta N -
    \varepsilon) - \delta` for every input: :math:`M(u) \succeq 0` exactly when
    :math:`Q^\top M(u) Q \succeq 0` (one size smaller, and better conditioned for the SDP
    solver), as long as that eigenvalue is not negative.

    Parameters
    ----------
    lmi : AffineMatrix
        A connectivity LMI (:func:`connectivity_lmi`), size ``N``.

    Returns
    -------
    AffineMatrix
        Size ``N - 1``.
    """
    Q = _complement_basis(lmi.size)
    return AffineMatrix(
        Q.T @ lmi.constant @ Q, np.einsum("ai,kab,bj->kij", Q, lmi.slopes, Q, optimize=True)
    )


def _free_mask(n: int, pinned: Any) -> np.ndarray:
    free = np.ones(n, dtype=bool)
    if pinned is not None:
        index = np.asarray(pinned, dtype=int).reshape(-1)
        if index.size and (index.min() < 0 or index.max() >= n):
            raise InvalidParameterError(f"pinned agents must be in [0, {n - 1}], got {pinned!r}")
        free[index] = False
    return np.repeat(free, 2)


def _reduce(
    lmi: AffineMatrix, G: np.ndarray, c: np.ndarray, u0: np.ndarray, free: np.ndarray
) -> tuple[AffineMatrix, np.ndarray, np.ndarray]:
    """The constraints on the free inputs, with the pinned inputs at their nominal values."""
    fixed = u0[~free]
    constant = lmi.constant + np.einsum("j,jab->ab", fixed, lmi.slopes[~free])
    return AffineMatrix(constant, lmi.slopes[free]), G[:, free], c - G[:, ~free] @ fixed


def _result(
    u: np.ndarray, feasible: bool, rows: ConnectivityRows, lmi: AffineMatrix, solver: str
) -> ConnectivityResult:
    n = rows.H.shape[0]
    G = _pair_matrix(rows.pairs, n)
    slack = G @ u - rows.pairs.b
    return ConnectivityResult(
        u=u.reshape(n, 2),
        feasible=feasible,
        lmi_min_eigenvalue=lmi.min_eigenvalue(u),
        collision_slack=float(slack.min()) if slack.size else math.inf,
        rows=rows,
        solver=solver,
    )


def mcbf_filter(
    x: Any,
    u_nom: Any,
    *,
    R: float,
    eps: float,
    c_alpha: float,
    d_safe: float,
    alpha: float,
    delta: float = 0.0,
    pinned: Any = None,
    u_max: float | None = None,
) -> ConnectivityResult:
    r"""The exact matrix CBF filter with collision rows, one SDP.

    .. math::

        \min_u \sum_i \|u_i - u_i^{\mathrm{nom}}\|^2 \quad\text{s.t.}\quad
        \sum_k u_k \frac{\partial L}{\partial x_k} + c_\alpha H(x) \succeq \delta I,\quad
        2 (x_i - x_j)^\top (u_i - u_j) \ge -\alpha h_{ij},

    with the inputs of ``pinned`` agents fixed to their nominal values and, if given, the box
    :math:`|u_{i,c}| \le u_{\max}` on the others; solved by
    :func:`cbfdocs.matrix.lmi_filter` (Clarabel's PSD cone). No solution: every agent stops.

    Parameters
    ----------
    x, u_nom : array_like, shape (N, 2)
        Positions (m) and nominal inputs (m/s).
    R : float
        Communication range (m).
    eps : float
        Connectivity margin :math:`\varepsilon` (on :math:`\lambda_2`).
    c_alpha : float
        Class-K gain of the matrix barrier (1/s).
    d_safe : float
        Distance kept between agents (m).
    alpha : float
        Class-K gain of the collision rows (1/s).
    delta : float, optional
        Margin :math:`\delta \ge 0` of the LMI.
    pinned : array_like of int, optional
        Agents whose input stays nominal (a leader).
    u_max : float, optional
        Speed box of the other agents (m/s per component); None: no box.

    Returns
    -------
    ConnectivityResult
        Inputs, status and what the constraints are at the applied input.
    """
    from .matrix import lmi_filter

    pos, u0 = _check_inputs(x, u_nom)
    n = pos.shape[0]
    rows = state_rows(pos, R=R, eps=eps, d_safe=d_safe, alpha=alpha)
    lmi = connectivity_lmi(rows, c_alpha, delta)
    G, c = _pair_matrix(rows.pairs, n), rows.pairs.b
    free = _free_mask(n, pinned)
    u_flat = u0.ravel()
    reduced, G_free, c_free = _reduce(lmi, G, c, u_flat, free)
    box = None if u_max is None else check_positive("u_max", u_max)
    res = lmi_filter(
        u_flat[free],
        on_complement(reduced),
        lower=None if box is None else -box,
        upper=box,
        solver="sdp",
        tol=SDP_TOL,
        rows=(G_free, c_free),
        sdp_settings=SDP_SETTINGS,
    )
    if not res.feasible:
        return _result(np.zeros(2 * n), False, rows, lmi, res.solver)
    u = u_flat.copy()
    u[free] = res.u
    return _result(u, True, rows, lmi, res.solver)


def scalar_lambda2_filter(
    x: Any,
    u_nom: Any,
    *,
    R: float,
    eps: float,
    c_alpha: float,
    d_safe: float,
    alpha: float,
    delta: float = 0.0,
    pinned: Any = None,
    u_max: float | None = None,
) -> ConnectivityResult:
    r"""The scalar :math:`\lambda_2` CBF with the same collision rows, one QP.

    .. math::

        \min_u \sum_i \|u_i - u_i^{\mathrm{nom}}\|^2 \quad\text{s.t.}\quad
        \sum_k u_k\, v_2^\top \frac{\partial L}{\partial x_k} v_2 \ge
        -c_\alpha(\lambda_2 - \varepsilon) + \delta,\quad
        2 (x_i - x_j)^\top (u_i - u_j) \ge -\alpha h_{ij},

    solved by :func:`cbfdocs.qp.project`. Where :math:`\lambda_2 = \lambda_3` the row
    depends on which eigenvector :math:`v_2` the eigensolver returns, and does not bound the
    derivative of :math:`\lambda_2` (see :func:`fiedler_gradient`).

    Parameters
    ----------
    x, u_nom : array_like, shape (N, 2)
        Positions (m) and nominal inputs (m/s).
    R : float
        Communication range (m).
    eps : float
        Connectivity margin.
    c_alpha : float
        Class-K gain (1/s).
    d_safe : float
        Distance kept between agents (m).
    alpha : float
        Class-K gain of the collision rows (1/s).
    delta : float, optional
        Margin of the row.
    pinned : array_like of int, optional
        Agents whose input stays nominal.
    u_max : float, optional
        Speed box of the other agents (m/s); None: no box.

    Returns
    -------
    ConnectivityResult
        As :func:`mcbf_filter`.
    """
    pos, u0 = _check_inputs(x, u_nom)
    n = pos.shape[0]
    rows = state_rows(pos, R=R, eps=eps, d_safe=d_safe, alpha=alpha)
    lmi = connectivity_lmi(rows, c_alpha, delta)
    A = np.vstack([fiedler_gradient(rows)[None], _pair_matrix(rows.pairs, n)])
    b = np.concatenate([[-c_alpha * (rows.lambda2 - eps) + delta], rows.pairs.b])
    free = _free_mask(n, pinned)
    u_flat = u0.ravel()
    rhs = b - A[:, ~free] @ u_flat[~free]
    box = None if u_max is None else check_positive("u_max", u_max)
    res = project(
        u_flat[free],
        A[:, free],
        rhs,
        lower=None if box is None else -box,
        upper=box,
        tol=FILTER_TOL,
    )
    if not bool(res.feasible):
        return _result(np.zeros(2 * n), False, rows, lmi, str(res.solver))
    u = u_flat.copy()
    u[free] = np.asarray(res.u, dtype=float)
    return _result(u, True, rows, lmi, str(res.solver))


def eigenstep_filter(
    x: Any,
    u_nom: Any,
    *,
    R: float,
    eps: float,
    c_alpha: float,
    d_safe: float,
    alpha: float,
    delta: float = 0.0,
    pinned: Any = None,
    u_max: float | None = None,
) -> ConnectivityResult:
    r"""CBF Lab's one-step correction along :math:`\nabla_u \lambda_{\min}`, an approximation.

    The connectivity LMI and the collision rows are put in one block-diagonal LMI
    :math:`\mathrm{diag}(\dot H + c_\alpha H - \delta I,\ \dot h_{ij} + \alpha h_{ij})`,
    and :func:`cbfdocs.matrix.eigenstep_filter` takes one step from the nominal input along
    the gradient of its smallest eigenvalue. Nothing checks the result: the returned
    ``lmi_min_eigenvalue`` and ``collision_slack`` say whether it holds.

    Parameters
    ----------
    x, u_nom : array_like, shape (N, 2)
        Positions (m) and nominal inputs (m/s).
    R : float
        Communication range (m).
    eps : float
        Connectivity margin.
    c_alpha : float
        Class-K gain (1/s).
    d_safe : float
        Distance kept between agents (m).
    alpha : float
        Class-K gain of the collision rows (1/s).
    delta : float, optional
        Margin of the LMI.
    pinned : array_like of int, optional
        Agents whose input stays nominal.
    u_max : float, optional
        Speed box of the other agents (m/s), applied by clipping; None: no box.

    Returns
    -------
    ConnectivityResult
        As :func:`mcbf_filter` (``feasible`` is always True: the step never reports).
    """
    pos, u0 = _check_inputs(x, u_nom)
    n = pos.shape[0]
    rows = state_rows(pos, R=R, eps=eps, d_safe=d_safe, alpha=alpha)
    lmi = connectivity_lmi(rows, c_alpha, delta)
    G, c = _pair_matrix(rows.pairs, n), rows.pairs.b
    free = _free_mask(n, pinned)
    u_flat = u0.ravel()
    reduced, G_free, c_free = _reduce(lmi, G, c, u_flat, free)
    p, q = reduced.size, G_free.shape[0]
    constant = np.zeros((p + q, p + q))
    constant[:p, :p] = reduced.constant
    constant[np.arange(p, p + q), np.arange(p, p + q)] = -c_free
    slopes = np.zeros((reduced.input_dim, p + q, p + q))
    slopes[:, :p, :p] = reduced.slopes
    slopes[:, np.arange(p, p + q), np.arange(p, p + q)] = G_free.T
    block = AffineMatrix(constant, slopes)
    box = None if u_max is None else check_positive("u_max", u_max)
    step = _eigenstep(u_flat[free], block, lower=None if box is None else -box, upper=box)
    u = u_flat.copy()
    u[free] = step
    return _result(u, True, rows, lmi, "eigenstep")


#: Filter name to its function.
FILTER_FUNCTIONS = {
    "mcbf": mcbf_filter,
    "scalar-lambda2": scalar_lambda2_filter,
    "eigen-step": eigenstep_filter,
}
