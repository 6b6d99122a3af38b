r"""N agents: pairwise barriers, neighbour search, and the centralised and decentralised filters.

Agents are single integrators :math:`\dot x_i = u_i` in the plane. Each pair keeps the barrier

.. math::

    h_{ij}(x) = \|x_i - x_j\|^2 - d_{\mathrm{safe}}^2, \qquad
    \dot h_{ij} = a_{ij}^\top (u_i - u_j), \quad a_{ij} = 2 (x_i - x_j),

and the pairwise CBF condition :math:`a_{ij}^\top (u_i - u_j) \ge b_{ij} = -\alpha h_{ij}` is
linear in the stacked input. Every filter here ends in an exact projection with the speed box
:math:`\|u_i\|_\infty \le u_{\max}` inside the QP:

- :func:`centralized_filter`: one QP over all :math:`2N` inputs with one row per pair within
  the sensing radius, through a :mod:`qpsolvers` backend with sparse matrices
  (:func:`cbfdocs.qp.project_sparse`);
- :func:`decentralized_filter`: every agent solves its own 2-D QP with its share of each
  pair's row. All agents go to the exact kernel in ONE batched :func:`cbfdocs.qp.project`
  call; agents with fewer neighbours are padded with the row :math:`0^\top u \ge -1`, which
  every input satisfies, so the batch is rectangular and each instance's solution is that of
  its own rows.

The shares (:func:`agent_rows`): the *reciprocal split* gives agent :math:`i` the row
:math:`a_{ij}^\top u_i \ge \tfrac12 b_{ij}` and agent :math:`j` the row
:math:`-a_{ij}^\top u_j \ge \tfrac12 b_{ij}`; adding them gives the pairwise condition, so both
agents keeping their share keeps the pair safe. The form ``"naive-split"`` adds the other agent's
nominal input to each share, :math:`a_{ij}^\top u_i \ge \tfrac12 b_{ij} + a_{ij}^\top
u_j^{\mathrm{nom}}`; the two rows then add up to :math:`\dot h_{ij} \ge -\alpha h_{ij} -
\dot h_{ij}^{\mathrm{nom}}`, which is not a CBF condition. It is kept to show where it fails.
An agent facing a *non-cooperative* neighbour (one that ignores the filter) takes the whole
row, with the neighbour's measured velocity :math:`v_j`:
:math:`a_{ij}^\top u_i \ge b_{ij} + a_{ij}^\top v_j`.

Neighbours come from a KD-tree (:class:`scipy.spatial.cKDTree`), not from all pairs: a pair
farther apart than the sensing radius :math:`R` gets no row. With :math:`R > d_{\mathrm{safe}}
+ 2\sqrt2\,u_{\max}\Delta t` (:func:`min_sensing_radius`) no pair can close from beyond
:math:`R` to below :math:`d_{\mathrm{safe}}` in one step, so leaving them out costs no safety.
See :doc:`/theory/multi_agent`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from scipy.spatial import cKDTree

from .errors import InvalidParameterError, InvalidShapeError, check_positive
from .qp import project, project_sparse

__all__ = [
    "FILTERS",
    "AgentRows",
    "FilterName",
    "GroupFilterResult",
    "PairRows",
    "ShareForm",
    "agent_rows",
    "centralized_filter",
    "decentralized_filter",
    "go_to_goals",
    "min_pair_distance",
    "min_sensing_radius",
    "neighbour_pairs",
    "pack_rows",
    "pairwise_rows",
    "robotarium_certificate",
    "violated_pairs",
]

FilterName = Literal["centralized", "decentralized", "naive-split", "robotarium"]
ShareForm = Literal["split", "naive-split"]
#: The filters of the demo: ours (exact), CBF Lab's decentralised form, and the reference.
FILTERS: tuple[str, ...] = ("centralized", "decentralized", "naive-split", "robotarium")
#: Right-hand side of a padding row ``0 u >= PAD_RHS``: every input satisfies it.
PAD_RHS = -1.0
#: Feasibility tolerance of the agents' QPs, relative to each row's scale (see notes below).
SHARE_TOL = 1e-12


# ------------------------------------------------------------------------ neighbours


def neighbour_pairs(x: np.ndarray, radius: float) -> np.ndarray:
    """Every pair of agents closer than ``radius``, from a KD-tree.

    Parameters
    ----------
    x : numpy.ndarray, shape (N, 2)
        Positions.
    radius : float
        Sensing radius (m).

    Returns
    -------
    numpy.ndarray, shape (P, 2)
        Index pairs ``(i, j)`` with ``i < j``, sorted, so that runs are reproducible.
    """
    if x.shape[0] < 2:
        return np.zeros((0, 2), dtype=np.intp)
    pairs = cKDTree(x).query_pairs(radius, output_type="ndarray").astype(np.intp)
    if pairs.shape[0] == 0:
        return pairs.reshape(0, 2)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


def min_pair_distance(x: np.ndarray) -> float:
    """Smallest distance between two agents (m), from a KD-tree (``inf`` for one agent).

    Parameters
    ----------
    x : numpy.ndarray, shape (N, 2)
        Positions.

    Returns
    -------
    float
        :math:`\\min_{i \\ne j} \\|x_i - x_j\\|`.
    """
    if x.shape[0] < 2:
        return math.inf
    distance, _ = cKDTree(x).query(x, k=2)
    return float(distance[:, 1].min())


def violated_pairs(x: np.ndarray, d_safe: float, tol: float) -> np.ndarray:
    """Pairs with :math:`h_{ij} < -\\mathrm{tol}`, the pair-steps the metrics count.

    Parameters
    ----------
    x : numpy.ndarray, shape (N, 2)
        Positions.
    d_safe : float
        Safety distance (m).
    tol : float
        Rounding tolerance on :math:`h` (m²).

    Returns
    -------
    numpy.ndarray, shape (V, 2)
        The violated pairs.
    """
    pairs = neighbour_pairs(x, d_safe)
    diff = x[pairs[:, 0]] - x[pairs[:, 1]]
    h = np.einsum("pd,pd->p", diff, diff) - d_safe**2
    return pairs[h < -tol]


def min_sensing_radius(d_safe: float, u_max: float, dt: float) -> float:
    r"""Smallest sensing radius that keeps the truncated filter safe.

    Inside the box each agent moves at most :math:`\sqrt2\,u_{\max}\Delta t` per step, so a
    pair closes by at most :math:`2\sqrt2\,u_{\max}\Delta t`: a pair beyond
    :math:`d_{\mathrm{safe}} + 2\sqrt2\,u_{\max}\Delta t` cannot reach :math:`h < 0` within
    one step, and it is in range (with a row) before it can.

    Parameters
    ----------
    d_safe : float
        Safety distance (m).
    u_max : float
        Speed box (m/s per component).
    dt : float
        Step (s).

    Returns
    -------
    float
        :math:`d_{\mathrm{safe}} + 2\sqrt2\,u_{\max}\Delta t` (m); the radius must exceed it.
    """
    return d_safe + 2.0 * math.sqrt(2.0) * u_max * dt


# -------------------------------------------------------------------------- the rows


@dataclass(frozen=True)
class PairRows:
    r"""The pairwise CBF rows :math:`a_{ij}^\top (u_i - u_j) \ge b_{ij}` of the pairs in range.

    Attributes
    ----------
    pairs : numpy.ndarray, shape (P, 2)
        Index pairs ``(i, j)``, ``i < j``.
    h : numpy.ndarray, shape (P,)
        :math:`h_{ij} = \|x_i - x_j\|^2 - d_{\mathrm{safe}}^2`.
    a : numpy.ndarray, shape (P, 2)
        :math:`a_{ij} = \nabla_{x_i} h_{ij} = 2 (x_i - x_j)` (the row acts on :math:`u_i` with
        :math:`a_{ij}` and on :math:`u_j` with :math:`-a_{ij}`).
    b : numpy.ndarray, shape (P,)
        :math:`-\alpha h_{ij}`.
    """

    pairs: np.ndarray
    h: np.ndarray
    a: np.ndarray
    b: np.ndarray

    def __len__(self) -> int:
        return int(self.pairs.shape[0])


def pairwise_rows(x: np.ndarray, pairs: np.ndarray, d_safe: float, alpha: float) -> PairRows:
    """The pairwise barrier values and CBF rows of the given pairs.

    Parameters
    ----------
    x : numpy.ndarray, shape (N, 2)
        Positions.
    pairs : numpy.ndarray, shape (P, 2)
        Index pairs (e.g. from :func:`neighbour_pairs`).
    d_safe : float
        Safety distance (m).
    alpha : float
        Linear class-K gain (1/s).

    Returns
    -------
    PairRows
        Values and rows.
    """
    diff = x[pairs[:, 0]] - x[pairs[:, 1]]
    h = np.einsum("pd,pd->p", diff, diff) - d_safe**2
    return PairRows(pairs, h, 2.0 * diff, -alpha * h)


@dataclass(frozen=True)
class AgentRows:
    r"""Rows of the agents' own QPs, :math:`g_r^\top u_{\mathrm{agent}(r)} \ge c_r`.

    Attributes
    ----------
    agent : numpy.ndarray, shape (R,)
        The agent whose QP holds the row.
    pair : numpy.ndarray, shape (R,)
        The pair (index into ``PairRows.pairs``) the row is a share of.
    g : numpy.ndarray, shape (R, 2)
        Row normals.
    c : numpy.ndarray, shape (R,)
        Right-hand sides.
    """

    agent: np.ndarray
    pair: np.ndarray
    g: np.ndarray
    c: np.ndarray


def agent_rows(
    rows: PairRows,
    *,
    form: ShareForm = "split",
    cooperative: np.ndarray | None = None,
    velocity: np.ndarray | None = None,
    u_nom: np.ndarray | None = None,
) -> AgentRows:
    r"""Each agent's share of each pair's row.

    For a pair of cooperative agents, ``form="split"`` gives each the half
    :math:`\pm a_{ij}^\top u \ge \tfrac12 b_{ij}`; ``form="naive-split"`` adds the other's nominal
    input, :math:`a_{ij}^\top u_i \ge \tfrac12 b_{ij} + a_{ij}^\top u_j^{\mathrm{nom}}` (and
    symmetrically for :math:`j`). A cooperative agent whose neighbour is not cooperative takes
    the whole row with the neighbour's measured velocity, :math:`a_{ij}^\top u_i \ge b_{ij} +
    a_{ij}^\top v_j`; two non-cooperative agents get no rows.

    Parameters
    ----------
    rows : PairRows
        The pairwise rows.
    form : {"split", "naive-split"}, optional
        The reciprocal split, or the naive split (each agent assumes that its neighbour
        keeps its nominal input).
    cooperative : numpy.ndarray of bool, shape (N,), optional
        Which agents run the filter (default: all).
    velocity : numpy.ndarray, shape (N, 2), optional
        Measured velocities (needed for the rows against non-cooperative agents).
    u_nom : numpy.ndarray, shape (N, 2), optional
        Nominal inputs (needed by ``form="naive-split"``).

    Returns
    -------
    AgentRows
        The rows, agent ``i``'s shares first, then agent ``j``'s.
    """
    i, j = rows.pairs[:, 0], rows.pairs[:, 1]
    coop_i = np.ones(len(rows), dtype=bool) if cooperative is None else cooperative[i]
    coop_j = np.ones(len(rows), dtype=bool) if cooperative is None else cooperative[j]
    both = coop_i & coop_j
    half = np.where(both, 0.5, 1.0) * rows.b
    c_i, c_j = half.copy(), half.copy()
    if form == "naive-split":
        if u_nom is None:
            raise InvalidParameterError("form='naive-split' needs the nominal inputs u_nom")
        c_i += np.where(both, np.einsum("pd,pd->p", rows.a, u_nom[j]), 0.0)
        c_j -= np.where(both, np.einsum("pd,pd->p", rows.a, u_nom[i]), 0.0)
    if not both.all():
        if velocity is None:
            raise InvalidParameterError("rows against non-cooperative agents need velocity")
        c_i += np.where(coop_i & ~coop_j, np.einsum("pd,pd->p", rows.a, velocity[j]), 0.0)
        c_j -= np.where(coop_j & ~coop_i, np.einsum("pd,pd->p", rows.a, velocity[i]), 0.0)
    index = np.arange(len(rows))
    return AgentRows(
        agent=np.concatenate([i[coop_i], j[coop_j]]),
        pair=np.concatenate([index[coop_i], index[coop_j]]),
        g=np.concatenate([rows.a[coop_i], -rows.a[coop_j]]),
        c=np.concatenate([c_i[coop_i], c_j[coop_j]]),
    )


def pack_rows(n_agents: int, shares: AgentRows) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stack each agent's rows into a rectangular batch, padded with rows every input satisfies.

    Parameters
    ----------
    n_agents : int
        Number of agents ``N``.
    shares : AgentRows
        The rows.

    Returns
    -------
    A : numpy.ndarray, shape (N, K, 2)
        Row normals, ``K`` the largest row count of an agent (at least 1); padding rows are 0.
    b : numpy.ndarray, shape (N, K)
        Right-hand sides; padding rows have ``PAD_RHS`` (< 0).
    slot : numpy.ndarray, shape (R,)
        Where each row of ``shares`` went: row ``r`` is ``A[shares.agent[r], slot[r]]``.
    """
    order = np.argsort(shares.agent, kind="stable")
    agent = shares.agent[order]
    counts = np.bincount(agent, minlength=n_agents)
    width = max(1, int(counts.max(initial=0)))
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    slot_sorted = np.arange(agent.size) - starts[agent]
    A = np.zeros((n_agents, width, 2))
    b = np.full((n_agents, width), PAD_RHS)
    A[agent, slot_sorted] = shares.g[order]
    b[agent, slot_sorted] = shares.c[order]
    slot = np.empty_like(slot_sorted)
    slot[order] = slot_sorted
    return A, b, slot


# ----------------------------------------------------------------------- the filters


@dataclass(frozen=True)
class GroupFilterResult:
    """What a multi-agent filter did in one step.

    Attributes
    ----------
    u : numpy.ndarray, shape (N, 2)
        Inputs to apply (the emergency stop ``0`` for an agent whose QP is infeasible; the
        nominal input for a non-cooperative agent).
    feasible : numpy.ndarray of bool, shape (N,)
        Whether the agent's constraints (centralised: all constraints) had a solution.
    rows : PairRows
        The pairwise rows of the pairs in range.
    active_pairs : numpy.ndarray of bool, shape (P,)
        Pairs with an active row (decentralised: an active share).
    solver : str
        ``"exact"`` (batched kernel), a backend name, or ``"cvxopt"`` for the reference.
    """

    u: np.ndarray
    feasible: np.ndarray
    rows: PairRows
    active_pairs: np.ndarray
    solver: str


def _check_group(x: Any, u_nom: Any) -> tuple[np.ndarray, np.ndarray]:
    x_ = np.asarray(x, dtype=float)
    u_ = np.asarray(u_nom, dtype=float)
    if x_.ndim != 2 or x_.shape[1] != 2 or u_.shape != x_.shape:
        raise InvalidShapeError(
            f"x and u_nom must both have shape (N, 2), got {x_.shape} and {u_.shape}"
        )
    if not (np.isfinite(x_).all() and np.isfinite(u_).all()):
        raise InvalidShapeError("x and u_nom must be finite (no NaN or inf)")
    return x_, u_


def decentralized_filter(
    x: Any,
    u_nom: Any,
    *,
    d_safe: float,
    alpha: float,
    u_max: float,
    radius: float,
    form: ShareForm = "split",
    cooperative: np.ndarray | None = None,
    velocity: np.ndarray | None = None,
) -> GroupFilterResult:
    r"""Every agent's own QP with its share of each pair's row, in one batched exact call.

    Agent :math:`i` solves :math:`\min \|u_i - u_i^{\mathrm{nom}}\|^2` subject to its rows
    (:func:`agent_rows`) and the box :math:`\|u_i\|_\infty \le u_{\max}`. The rows of all
    agents are padded to one width (:func:`pack_rows`) and solved by one call of
    :func:`cbfdocs.qp.project`.

    Parameters
    ----------
    x, u_nom : array_like, shape (N, 2)
        Positions and nominal inputs.
    d_safe : float
        Safety distance (m).
    alpha : float
        Class-K gain (1/s).
    u_max : float
        Speed box (m/s).
    radius : float
        Sensing radius (m): pairs farther apart get no rows.
    form : {"split", "naive-split"}, optional
        The reciprocal split or the naive split (see :func:`agent_rows`).
    cooperative : numpy.ndarray of bool, shape (N,), optional
        Agents that run the filter; the others apply their nominal input.
    velocity : numpy.ndarray, shape (N, 2), optional
        Measured velocities of the non-cooperative agents (default: their nominal inputs).

    Returns
    -------
    GroupFilterResult
        Inputs, feasibility per agent, rows and active pairs.
    """
    x_, u0 = _check_group(x, u_nom)
    n = x_.shape[0]
    rows = pairwise_rows(x_, neighbour_pairs(x_, radius), d_safe, alpha)
    coop = np.ones(n, dtype=bool) if cooperative is None else np.asarray(cooperative, bool)
    measured = u0 if velocity is None else velocity
    shares = agent_rows(rows, form=form, cooperative=coop, velocity=measured, u_nom=u0)
    A, b, slot = pack_rows(n, shares)
    res = project(u0, A, b, lower=-u_max, upper=u_max, tol=SHARE_TOL)
    feasible = np.asarray(res.feasible, dtype=bool).copy()
    u = np.where(feasible[:, None], res.u, 0.0)
    u[~coop] = u0[~coop]
    feasible[~coop] = True
    share_active = res.active_mask[shares.agent, slot]
    active_pairs = np.zeros(len(rows), dtype=bool)
    active_pairs[shares.pair[share_active]] = True
    return GroupFilterResult(u, feasible, rows, active_pairs, res.solver)


def centralized_filter(
    x: Any,
    u_nom: Any,
    *,
    d_safe: float,
    alpha: float,
    u_max: float,
    radius: float,
    cooperative: np.ndarray | None = None,
    velocity: np.ndarray | None = None,
    backend: str = "clarabel",
) -> GroupFilterResult:
    r"""One QP over the inputs of all cooperative agents, with one row per pair in range.

    .. math::

        \min_{u}\ \sum_i \|u_i - u_i^{\mathrm{nom}}\|^2 \quad \text{s.t.}\quad
        a_{ij}^\top (u_i - u_j) \ge -\alpha h_{ij},\quad \|u_i\|_\infty \le u_{\max},

    with the input of a non-cooperative agent fixed to its measured velocity. The rows are a
    :mod:`scipy.sparse` matrix with four nonzeros per pair, solved by
    :func:`cbfdocs.qp.project_sparse`. If it has no solution every cooperative agent stops.

    Parameters
    ----------
    x, u_nom : array_like, shape (N, 2)
        Positions and nominal inputs.
    d_safe : float
        Safety distance (m).
    alpha : float
        Class-K gain (1/s).
    u_max : float
        Speed box (m/s).
    radius : float
        Sensing radius (m): pairs farther apart get no row.
    cooperative : numpy.ndarray of bool, shape (N,), optional
        Agents whose inputs the QP chooses (default: all).
    velocity : numpy.ndarray, shape (N, 2), optional
        Measured velocities of the non-cooperative agents (default: their nominal inputs).
    backend : str, optional
        :mod:`qpsolvers` backend (default clarabel).

    Returns
    -------
    GroupFilterResult
        Inputs, feasibility (the same for every cooperative agent), rows and active pairs.
    """
    import scipy.sparse as sp

    x_, u0 = _check_group(x, u_nom)
    n = x_.shape[0]
    rows = pairwise_rows(x_, neighbour_pairs(x_, radius), d_safe, alpha)
    coop = np.ones(n, dtype=bool) if cooperative is None else np.asarray(cooperative, bool)
    fixed = u0 if velocity is None else np.asarray(velocity, dtype=float)
    p = len(rows)
    i, j = rows.pairs[:, 0], rows.pairs[:, 1]
    cols = np.concatenate([2 * i, 2 * i + 1, 2 * j, 2 * j + 1])
    vals = np.concatenate([rows.a[:, 0], rows.a[:, 1], -rows.a[:, 0], -rows.a[:, 1]])
    G = sp.csr_matrix((vals, (np.tile(np.arange(p), 4), cols)), shape=(p, 2 * n))
    free = np.repeat(coop, 2)
    rhs = rows.b - G[:, ~free] @ fixed[~coop].ravel()
    keep = (coop[i] | coop[j]) if p else np.zeros(0, dtype=bool)
    res = project_sparse(
        u0[coop].ravel(),
        G[keep][:, free],
        rhs[keep],
        lower=-u_max,
        upper=u_max,
        solver=backend,
    )
    feasible = np.full(n, bool(res.feasible))
    u = fixed.copy()
    u[coop] = res.u.reshape(-1, 2) if bool(res.feasible) else 0.0
    feasible[~coop] = True
    active_pairs = np.zeros(p, dtype=bool)
    if bool(res.feasible):
        scale = 1.0 + np.abs(rows.b[keep])
        active_pairs[np.flatnonzero(keep)] = res.multipliers > 1e-9 * scale
    return GroupFilterResult(u, feasible, rows, active_pairs, res.solver)


#: CVXOPT options of the reference certificate (loose tolerances, few iterations).
ROBOTARIUM_SOLVER_OPTIONS: dict[str, Any] = {
    "show_progress": False,
    "reltol": 1e-2,
    "feastol": 1e-2,
    "maxiters": 50,
}


def robotarium_certificate(
    x: Any,
    u_nom: Any,
    *,
    safety_radius: float = 0.17,
    gamma: float = 100.0,
    magnitude_limit: float = 0.2,
) -> tuple[np.ndarray, bool]:
    r"""The Robotarium's single-integrator barrier certificate, as a reference to measure against.

    A centralised QP over every pair,
    :math:`\min \sum_i \|u_i - \hat u_i\|^2` s.t. :math:`2(x_i - x_j)^\top (u_i - u_j) \ge
    -\gamma h_{ij}^3`, where :math:`\hat u_i` is the nominal input scaled down to norm
    ``magnitude_limit`` *before* the QP (no limit inside it), solved by CVXOPT with relative
    and feasibility tolerances :math:`10^{-2}` and at most 50 iterations. Whatever iterate
    CVXOPT returns is applied; when the solver fails, the inputs are all zero.

    Parameters
    ----------
    x, u_nom : array_like, shape (N, 2)
        Positions and nominal inputs.
    safety_radius : float, optional
        Safety distance (m).
    gamma : float, optional
        Gain of the cubic class-K function.
    magnitude_limit : float, optional
        Norm the nominal inputs are scaled down to (m/s).

    Returns
    -------
    u : numpy.ndarray, shape (N, 2)
        The certificate's inputs.
    solved : bool
        False when the solver failed (and the inputs are zero).
    """
    from cvxopt import matrix, solvers, sparse

    x_, u0 = _check_group(x, u_nom)
    n = x_.shape[0]
    norms = np.linalg.norm(u0, axis=1)
    scale = np.where(norms > magnitude_limit, magnitude_limit / np.maximum(norms, 1e-300), 1.0)
    u_hat = u0 * scale[:, None]
    i, j = np.triu_indices(n, k=1)
    error = x_[i] - x_[j]
    h = np.einsum("pd,pd->p", error, error) - safety_radius**2
    p = i.size
    G = np.zeros((p, 2 * n))
    rows = np.arange(p)
    G[rows, 2 * i], G[rows, 2 * i + 1] = -2.0 * error[:, 0], -2.0 * error[:, 1]
    G[rows, 2 * j], G[rows, 2 * j + 1] = 2.0 * error[:, 0], 2.0 * error[:, 1]
    P = sparse(matrix(2.0 * np.eye(2 * n)))
    try:
        result = solvers.qp(
            P,
            matrix(-2.0 * u_hat.ravel()),
            matrix(G),
            matrix(gamma * h**3),
            options=dict(ROBOTARIUM_SOLVER_OPTIONS),
        )
    except (ValueError, ArithmeticError):
        return np.zeros((n, 2)), False
    u = np.asarray(result["x"], dtype=float).reshape(n, 2)
    if not np.isfinite(u).all():
        return np.zeros((n, 2)), False
    return u, True


def go_to_goals(x: np.ndarray, goals: np.ndarray, k: float, u_max: float) -> np.ndarray:
    """Nominal inputs :math:`k(g_i - x_i)`, each saturated to norm ``u_max``.

    Parameters
    ----------
    x, goals : numpy.ndarray, shape (N, 2)
        Positions and goals (m).
    k : float
        Gain (1/s).
    u_max : float
        Largest norm (m/s).

    Returns
    -------
    numpy.ndarray, shape (N, 2)
        The nominal inputs.
    """
    check_positive("k", k)
    u = k * (goals - x)
    speed = np.linalg.norm(u, axis=1)
    too_fast = speed > u_max
    u[too_fast] *= (u_max / speed[too_fast])[:, None]
    return u
