r"""Herding with barrier functions: evaders that flee herders, and one QP over all herders.

*Evaders* (sheep) are not controlled: each moves with the velocity field

.. math::

    \dot x_i = f_i(X, D) = k_r \sum_{k} \phi(x_i - d_k) + k_s \sum_{j \ne i} \phi(x_i - x_j)
    + s_g \frac{g_i - x_i}{\sqrt{\|g_i - x_i\|^2 + \ell^2}},
    \qquad \phi(z) = \frac{z}{\|z\|^3},

an inverse-square repulsion from every herder :math:`d_k` (strength :math:`k_r`, m³/s), a
weaker one from the other evaders (:math:`k_s`) and a pull of speed at most :math:`s_g`
towards the evader's own goal :math:`g_i` (smoothly saturated over the length :math:`\ell`).
The repulsion is the *inverse model* of Sebastian, Montijano and Sagüés (T-RO 2022) and the
sheep model of Grover et al. (CDC 2022); the goal pull in this smooth form is ours
(:class:`EvaderModel`).

*Herders* (dogs) are single integrators :math:`\dot d_k = u_k` with the box
:math:`\|u_k\|_\infty \le u_{\max}`. A herder's input reaches an evader's position only through
the evader's velocity, so the protected-zone barrier

.. math::

    h_i = \|x_i - x_P\|^2 - R_P^2

has relative degree 2 in :math:`u`. Its HOCBF row is the row of the double integrator of demo 2
(:func:`cbfdocs.filters.hocbf_constraints`, with the evader's velocity :math:`f_i` in place of
:math:`v`) in which the evader's acceleration

.. math::

    \ddot x_i = \sum_j \frac{\partial f_i}{\partial x_j} f_j
    + \sum_k \frac{\partial f_i}{\partial d_k} u_k

is substituted (:func:`zone_rows`). Herders also keep a distance :math:`d_{\min}` from every
evader (first-order rows, :func:`herder_evader_rows`) and :math:`d_{\mathrm{safe}}` from each
other (the pairwise rows of :mod:`cbfdocs.multiagent`). All rows go into one QP over the
stacked input of every herder (:func:`herding_filter`), solved exactly by
:func:`cbfdocs.qp.project`; if it has no solution every herder stops (the emergency stop).
See :doc:`/theory/herding`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .barriers import CircleObstacles
from .errors import InvalidParameterError, check_positive
from .filters import hocbf_constraints
from .multiagent import neighbour_pairs, pairwise_rows
from .qp import project

__all__ = [
    "ALL_PAIRS",
    "EvaderModel",
    "HerdingFilterResult",
    "HerdingRows",
    "HoldingRegion",
    "evader_acceleration",
    "evader_jacobians",
    "evader_velocity",
    "herder_evader_rows",
    "herder_pair_rows",
    "herding_filter",
    "step_evaders",
    "zone_barrier",
    "zone_rows",
]


#: Sensing radius that gives every herder pair a row (m).
ALL_PAIRS = 1e9


@dataclass(frozen=True)
class EvaderModel:
    r"""Parameters of the evaders' velocity field (see the module notes).

    Parameters
    ----------
    repulsion : float
        :math:`k_r > 0`, strength of the inverse-square repulsion from each herder (m³/s):
        at distance :math:`r` a herder pushes at :math:`k_r / r^2` m/s.
    separation : float
        :math:`k_s \ge 0`, the same between evaders (m³/s).
    speed : float
        :math:`s_g \ge 0`, largest speed of the pull towards the evader's goal (m/s).
    length : float
        :math:`\ell > 0`, the distance over which the pull saturates (m).
    """

    repulsion: float = 0.5
    separation: float = 0.02
    speed: float = 0.3
    length: float = 1.0

    def __post_init__(self) -> None:
        check_positive("repulsion", self.repulsion)
        check_positive("separation", self.separation, allow_zero=True)
        check_positive("speed", self.speed, allow_zero=True)
        check_positive("length", self.length)


def _phi(z: np.ndarray) -> np.ndarray:
    """:math:`z / \\|z\\|^3` row by row (the last axis is the plane)."""
    r = np.linalg.norm(z, axis=-1, keepdims=True)
    return np.asarray(z / r**3)


def _phi_jacobian(z: np.ndarray) -> np.ndarray:
    r""":math:`\partial\phi/\partial z = (I - 3\hat z\hat z^\top) / \|z\|^3`, shape (..., 2, 2)."""
    r = np.linalg.norm(z, axis=-1)[..., None, None]
    outer = np.einsum("...i,...j->...ij", z, z)
    return np.asarray((np.eye(2) - 3.0 * outer / r**2) / r**3)


def evader_velocity(
    sheep: np.ndarray, dogs: np.ndarray, goals: np.ndarray, model: EvaderModel
) -> np.ndarray:
    """The evaders' velocities :math:`f_i(X, D)`.

    Parameters
    ----------
    sheep : numpy.ndarray, shape (M, 2)
        Evader positions (m).
    dogs : numpy.ndarray, shape (N, 2)
        Herder positions (m).
    goals : numpy.ndarray, shape (M, 2)
        The evaders' own goals (m).
    model : EvaderModel
        The field's parameters.

    Returns
    -------
    numpy.ndarray, shape (M, 2)
        Velocities (m/s).

    Examples
    --------
    One evader 1 m to the right of a herder, its goal on itself: it flees at :math:`k_r`.

    >>> import numpy as np
    >>> from cbfdocs.herding import EvaderModel, evader_velocity
    >>> x = np.array([[1.0, 0.0]])
    >>> evader_velocity(x, np.zeros((1, 2)), x, EvaderModel(repulsion=0.5))
    array([[0.5, 0. ]])
    """
    away = _phi(sheep[:, None, :] - dogs[None, :, :]).sum(axis=1)
    apart = sheep[:, None, :] - sheep[None, :, :]
    m = sheep.shape[0]
    off = ~np.eye(m, dtype=bool)
    spread = np.zeros_like(sheep)
    if m > 1:
        spread = np.where(off[:, :, None], _phi(np.where(off[:, :, None], apart, 1.0)), 0.0)
        spread = spread.sum(axis=1)
    e = goals - sheep
    pull = e / np.sqrt(np.einsum("md,md->m", e, e) + model.length**2)[:, None]
    return np.asarray(model.repulsion * away + model.separation * spread + model.speed * pull)


def evader_jacobians(
    sheep: np.ndarray, dogs: np.ndarray, goals: np.ndarray, model: EvaderModel
) -> tuple[np.ndarray, np.ndarray]:
    r"""The Jacobians of :func:`evader_velocity` with respect to evaders and herders.

    Parameters
    ----------
    sheep : numpy.ndarray, shape (M, 2)
        Evader positions (m).
    dogs : numpy.ndarray, shape (N, 2)
        Herder positions (m).
    goals : numpy.ndarray, shape (M, 2)
        The evaders' goals (m).
    model : EvaderModel
        The field's parameters.

    Returns
    -------
    jac_x : numpy.ndarray, shape (M, 2, M, 2)
        :math:`\partial f_i / \partial x_j` (1/s).
    jac_d : numpy.ndarray, shape (M, 2, N, 2)
        :math:`\partial f_i / \partial d_k = -k_r\,\phi'(x_i - d_k)` (1/s).
    """
    m = sheep.shape[0]
    dog_blocks = model.repulsion * _phi_jacobian(sheep[:, None, :] - dogs[None, :, :])
    jac_d = -np.transpose(dog_blocks, (0, 2, 1, 3))  # (M, 2, N, 2)
    jac_x = np.zeros((m, 2, m, 2))
    idx = np.arange(m)
    jac_x[idx, :, idx, :] = dog_blocks.sum(axis=1)
    if m > 1:
        off = ~np.eye(m, dtype=bool)
        apart = np.where(off[:, :, None], sheep[:, None, :] - sheep[None, :, :], 1.0)
        blocks = np.where(off[:, :, None, None], model.separation * _phi_jacobian(apart), 0.0)
        jac_x[idx, :, idx, :] += blocks.sum(axis=1)
        jac_x -= np.transpose(blocks, (0, 2, 1, 3))
    e = goals - sheep
    norm = np.sqrt(np.einsum("md,md->m", e, e) + model.length**2)
    outer = np.einsum("mi,mj->mij", e, e)
    pull = -model.speed * (np.eye(2) / norm[:, None, None] - outer / norm[:, None, None] ** 3)
    jac_x[idx, :, idx, :] += pull
    return jac_x, jac_d


def evader_acceleration(
    sheep: np.ndarray,
    dogs: np.ndarray,
    goals: np.ndarray,
    model: EvaderModel,
) -> tuple[np.ndarray, np.ndarray]:
    r"""The evaders' acceleration, affine in the herders' input: :math:`\ddot x = a_0 + B u`.

    Parameters
    ----------
    sheep : numpy.ndarray, shape (M, 2)
        Evader positions (m).
    dogs : numpy.ndarray, shape (N, 2)
        Herder positions (m).
    goals : numpy.ndarray, shape (M, 2)
        The evaders' goals (m).
    model : EvaderModel
        The field's parameters.

    Returns
    -------
    drift : numpy.ndarray, shape (M, 2)
        :math:`a_{0,i} = \sum_j (\partial f_i/\partial x_j) f_j` (m/s²).
    gain : numpy.ndarray, shape (M, 2, 2N)
        :math:`B_i = [\partial f_i/\partial d_1, \dots, \partial f_i/\partial d_N]` (1/s),
        acting on the stacked input :math:`u = (u_1, \dots, u_N)`.
    """
    f = evader_velocity(sheep, dogs, goals, model)
    jac_x, jac_d = evader_jacobians(sheep, dogs, goals, model)
    drift = np.einsum("iajb,jb->ia", jac_x, f)
    return drift, jac_d.reshape(sheep.shape[0], 2, 2 * dogs.shape[0])


def zone_barrier(center: np.ndarray, radius: float, margin: float = 0.0) -> CircleObstacles:
    """The protected zone as a circle barrier :math:`h = \\|x - x_P\\|^2 - (R_P + \\delta)^2`.

    Parameters
    ----------
    center : numpy.ndarray, shape (2,)
        :math:`x_P` (m).
    radius : float
        :math:`R_P > 0` (m).
    margin : float, optional
        :math:`\\delta \\ge 0`, kept by the QP beyond :math:`R_P` to absorb the sampling
        error of a fixed-step run (m).

    Returns
    -------
    CircleObstacles
        One circle of radius :math:`R_P` and margin :math:`\\delta`.
    """
    centre = np.asarray(center, dtype=float)[None]
    return CircleObstacles(centre, np.array([radius]), margin)


@dataclass(frozen=True)
class HerdingRows:
    r"""Rows :math:`A u \ge b` over the stacked input of all herders, with their barrier values.

    Attributes
    ----------
    A : numpy.ndarray, shape (R, 2N)
        Row normals.
    b : numpy.ndarray, shape (R,)
        Right-hand sides.
    h : numpy.ndarray, shape (R,)
        The barrier value behind each row (m²).
    """

    A: np.ndarray
    b: np.ndarray
    h: np.ndarray


def zone_rows(
    sheep: np.ndarray,
    dogs: np.ndarray,
    goals: np.ndarray,
    model: EvaderModel,
    zone: CircleObstacles,
    alpha1: float,
    alpha2: float,
) -> tuple[HerdingRows, np.ndarray]:
    r"""The HOCBF rows that keep every evader out of the protected zone.

    For evader :math:`i`, :func:`cbfdocs.filters.hocbf_constraints` gives the row
    :math:`\nabla h_i^\top \ddot x_i \ge \beta_i` of a double integrator with velocity
    :math:`f_i`; substituting :math:`\ddot x_i = a_{0,i} + B_i u`
    (:func:`evader_acceleration`) gives

    .. math::

        \underbrace{\nabla h_i^\top B_i}_{A_i} u \;\ge\;
        \underbrace{\beta_i - \nabla h_i^\top a_{0,i}}_{b_i},
        \qquad A_i u - b_i = \ddot h_i + (\alpha_1 + \alpha_2)\dot h_i
        + \alpha_1\alpha_2 h_i .

    Parameters
    ----------
    sheep, dogs, goals : numpy.ndarray
        Evader positions (M, 2), herder positions (N, 2), evader goals (M, 2) (m).
    model : EvaderModel
        The evaders' field.
    zone : CircleObstacles
        The protected zone (:func:`zone_barrier`).
    alpha1, alpha2 : float
        HOCBF gains (1/s).

    Returns
    -------
    rows : HerdingRows
        One row per evader, ``h`` the values :math:`h_i`.
    h1 : numpy.ndarray, shape (M,)
        :math:`\psi_{1,i} = \dot h_i + \alpha_1 h_i` (m²/s).
    """
    f = evader_velocity(sheep, dogs, goals, model)
    drift, gain = evader_acceleration(sheep, dogs, goals, model)
    m = sheep.shape[0]
    A = np.zeros((m, 2 * dogs.shape[0]))
    b, h, h1 = np.zeros(m), np.zeros(m), np.zeros(m)
    for i in range(m):
        x = sheep[i]
        value, grad, hess = zone.value(x), zone.gradient(x), zone.hessian(x)
        a_row, beta, psi1 = hocbf_constraints(value, grad, hess, f[i], alpha1, alpha2)
        A[i] = a_row[0] @ gain[i]
        b[i] = beta[0] - a_row[0] @ drift[i]
        h[i], h1[i] = value[0], psi1[0]
    return HerdingRows(A, b, h), h1


def herder_evader_rows(
    sheep: np.ndarray,
    dogs: np.ndarray,
    velocity: np.ndarray,
    d_min: float,
    alpha: float,
) -> HerdingRows:
    r"""Rows that keep every herder at least :math:`d_{\min}` from every evader.

    With :math:`h_{ik} = \|x_i - d_k\|^2 - d_{\min}^2` and the evader's velocity :math:`f_i`,
    :math:`\dot h_{ik} = 2(x_i - d_k)^\top (f_i - u_k) \ge -\alpha h_{ik}`, i.e.

    .. math::

        -2 (x_i - d_k)^\top u_k \ge -\alpha h_{ik} - 2 (x_i - d_k)^\top f_i .

    Parameters
    ----------
    sheep, dogs : numpy.ndarray
        Evader (M, 2) and herder (N, 2) positions (m).
    velocity : numpy.ndarray, shape (M, 2)
        The evaders' velocities :math:`f_i` (m/s).
    d_min : float
        Smallest herder-evader distance (m).
    alpha : float
        Class-K gain (1/s).

    Returns
    -------
    HerdingRows
        ``M * N`` rows, evader-major (row ``i * N + k``).
    """
    m, n = sheep.shape[0], dogs.shape[0]
    z = sheep[:, None, :] - dogs[None, :, :]  # (M, N, 2)
    h = np.einsum("mnd,mnd->mn", z, z) - d_min**2
    A = np.zeros((m, n, 2 * n))
    k = np.arange(n)
    A[:, k, 2 * k] = -2.0 * z[:, :, 0]
    A[:, k, 2 * k + 1] = -2.0 * z[:, :, 1]
    b = -alpha * h - 2.0 * np.einsum("mnd,md->mn", z, velocity)
    return HerdingRows(A.reshape(m * n, 2 * n), b.ravel(), h.ravel())


def herder_pair_rows(dogs: np.ndarray, d_safe: float, alpha: float, radius: float) -> HerdingRows:
    r"""The pairwise rows of :mod:`cbfdocs.multiagent` between herders, over the stacked input.

    Parameters
    ----------
    dogs : numpy.ndarray, shape (N, 2)
        Herder positions (m).
    d_safe : float
        Smallest herder-herder distance (m).
    alpha : float
        Class-K gain (1/s).
    radius : float
        Sensing radius (m): pairs farther apart get no row
        (:func:`cbfdocs.multiagent.neighbour_pairs`).

    Returns
    -------
    HerdingRows
        One row :math:`a_{kl}^\top (u_k - u_l) \ge -\alpha h_{kl}` per pair in range.
    """
    rows = pairwise_rows(dogs, neighbour_pairs(dogs, radius), d_safe, alpha)
    n, p = dogs.shape[0], len(rows)
    A = np.zeros((p, n, 2))
    index = np.arange(p)
    A[index, rows.pairs[:, 0]] = rows.a
    A[index, rows.pairs[:, 1]] = -rows.a
    return HerdingRows(A.reshape(p, 2 * n), rows.b.copy(), rows.h.copy())


@dataclass(frozen=True)
class HerdingFilterResult:
    """What the herders' QP did in one step.

    Attributes
    ----------
    u : numpy.ndarray, shape (N, 2)
        Herder inputs (zero, the emergency stop, when infeasible).
    feasible : bool
        Whether the QP had a solution.
    zone : HerdingRows
        Protected-zone rows (none when the zone is off).
    h1 : numpy.ndarray, shape (M,)
        :math:`\\psi_1` of each zone row (empty when the zone is off).
    distance : HerdingRows
        Herder-evader rows.
    pairs : HerdingRows
        Herder-herder rows.
    active : numpy.ndarray of bool, shape (R,)
        Active rows, zone rows first, then herder-evader, then herder-herder.
    """

    u: np.ndarray
    feasible: bool
    zone: HerdingRows
    h1: np.ndarray
    distance: HerdingRows
    pairs: HerdingRows
    active: np.ndarray

    @property
    def n_zone_active(self) -> int:
        """Number of active zone rows."""
        return int(self.active[: self.zone.b.size].sum())

    @property
    def n_distance_active(self) -> int:
        """Number of active herder-evader rows."""
        start = self.zone.b.size
        return int(self.active[start : start + self.distance.b.size].sum())


def herding_filter(
    sheep: np.ndarray,
    dogs: np.ndarray,
    u_nom: np.ndarray,
    goals: np.ndarray,
    model: EvaderModel,
    *,
    zone: CircleObstacles | None,
    alpha1: float,
    alpha2: float,
    alpha: float,
    d_min: float,
    d_safe: float,
    u_max: float,
    radius: float | None = None,
) -> HerdingFilterResult:
    r"""One QP over every herder's input: zone, herder-evader and herder-herder rows, the box.

    .. math::

        \min_u \sum_k \|u_k - u_k^{\mathrm{nom}}\|^2 \ \text{s.t.}\
        A_{\mathrm{zone}} u \ge b_{\mathrm{zone}},\
        A_{\mathrm{dist}} u \ge b_{\mathrm{dist}},\
        A_{\mathrm{pair}} u \ge b_{\mathrm{pair}},\ \|u\|_\infty \le u_{\max},

    solved exactly by :func:`cbfdocs.qp.project`. When it has no solution every herder stops.

    Parameters
    ----------
    sheep, dogs, u_nom, goals : numpy.ndarray
        Evader positions (M, 2), herder positions (N, 2), nominal herder inputs (N, 2) and
        evader goals (M, 2).
    model : EvaderModel
        The evaders' field.
    zone : CircleObstacles or None
        The protected zone, or None for no zone rows.
    alpha1, alpha2 : float
        HOCBF gains of the zone rows (1/s).
    alpha : float
        Gain of the distance rows (1/s).
    d_min : float
        Smallest herder-evader distance (m).
    d_safe : float
        Smallest herder-herder distance (m).
    u_max : float
        Speed box per input component (m/s).
    radius : float, optional
        Sensing radius of the herder-herder rows (m); default: every pair (a team of herders
        is small).

    Returns
    -------
    HerdingFilterResult
        Inputs, feasibility, rows and active rows.
    """
    n = dogs.shape[0]
    if zone is None:
        zone_part = HerdingRows(np.zeros((0, 2 * n)), np.zeros(0), np.zeros(0))
        h1 = np.zeros(0)
    else:
        zone_part, h1 = zone_rows(sheep, dogs, goals, model, zone, alpha1, alpha2)
    f = evader_velocity(sheep, dogs, goals, model)
    distance = herder_evader_rows(sheep, dogs, f, d_min, alpha)
    pairs = herder_pair_rows(dogs, d_safe, alpha, ALL_PAIRS if radius is None else radius)
    A = np.vstack([zone_part.A, distance.A, pairs.A])
    b = np.concatenate([zone_part.b, distance.b, pairs.b])
    res = project(u_nom.ravel(), A, b, lower=-u_max, upper=u_max)
    feasible = bool(res.feasible)
    u = np.asarray(res.u).reshape(n, 2) if feasible else np.zeros((n, 2))
    active = res.active_mask if feasible else np.zeros(b.size, dtype=bool)
    return HerdingFilterResult(u, feasible, zone_part, h1, distance, pairs, active)


def _polar(
    sheep: np.ndarray, dogs: np.ndarray, centre: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sheep's distance ``r`` to the centre, dog-sheep distance ``rho`` and cos(theta)."""
    out = np.atleast_2d(np.asarray(sheep, dtype=float)) - np.asarray(centre, dtype=float)
    z = np.atleast_2d(np.asarray(sheep, dtype=float)) - np.atleast_2d(np.asarray(dogs, float))
    r, rho = np.linalg.norm(out, axis=-1), np.linalg.norm(z, axis=-1)
    cos = np.einsum("kd,kd->k", out, z) / np.maximum(r * rho, 1e-300)
    return r, rho, cos


@dataclass(frozen=True)
class HoldingRegion:
    r"""The region :math:`\mathcal R` where one dog provably holds one sheep out of the zone.

    With :math:`r = \|x - x_P\|`, :math:`\rho = \|x - d\|`, :math:`\cos\theta = (x -
    x_P)^\top (x - d) / (r \rho)` and the pull :math:`p(r) = s_g r / \sqrt{r^2 + \ell^2}`, a
    start (sheep :math:`x`, dog :math:`d`) is in the region when

    .. math::

        r \ge R_P + \delta,\quad \rho > d_{\min} + \delta,\quad
        \frac{k_r}{\rho^2} \le u_{\max},\quad \frac{k_r \cos\theta}{\rho^2} > p(r),

    and the gains satisfy :math:`\alpha_1 + \alpha_2 \ge s_g / \ell` (otherwise the region is
    empty). The theorem *one dog holds one sheep* of :doc:`/theory/herding` proves what the
    herding filter does from these starts.

    Parameters
    ----------
    model : EvaderModel
        The sheep's field (:math:`k_r, s_g, \ell`; :math:`k_s` plays no part with one sheep).
    centre : array_like, shape (2,)
        :math:`x_P`, the zone's centre and the sheep's goal (m).
    R_P : float
        Zone radius (m).
    d_min : float
        Smallest dog-sheep distance (m).
    u_max : float
        The dog's speed box per component (m/s).
    alpha1, alpha2 : float
        HOCBF gains of the zone row (1/s).
    margin : float, optional
        :math:`\delta \ge 0`, the margin the filter keeps beyond :math:`R_P` and
        :math:`d_{\min}` (m).

    Examples
    --------
    A dog 0.75 m from a sheep, between it and the zone, pushes at 0.89 m/s against a pull of
    0.75 m/s: in the region. Turned 60 degrees away it pushes outwards at only 0.44 m/s.

    >>> import numpy as np
    >>> from cbfdocs.herding import EvaderModel, HoldingRegion
    >>> region = HoldingRegion(EvaderModel(repulsion=0.5, speed=0.8), (0.0, 0.0), R_P=1.0,
    ...                        d_min=0.3, u_max=1.0, alpha1=1.0, alpha2=2.0, margin=0.05)
    >>> sheep = np.array([[2.5, 0.0], [2.5, 0.0]])
    >>> region.contains(sheep, sheep - 0.75 * np.array([[1.0, 0.0], [0.5, np.sqrt(3) / 2]]))
    array([ True, False])
    >>> [round(rho, 3) for rho in region.dog_distance_range()]
    [0.707, 0.929]
    """

    model: EvaderModel
    centre: tuple[float, float]
    R_P: float
    d_min: float
    u_max: float
    alpha1: float
    alpha2: float
    margin: float = 0.0

    def __post_init__(self) -> None:
        x, y = np.asarray(self.centre, dtype=float).reshape(2)
        object.__setattr__(self, "centre", (float(x), float(y)))

    @property
    def edge_pull(self) -> float:
        """The pull :math:`p(R_P + \\delta)` at the edge of the guarded zone (m/s)."""
        return _pull(self.model, self.R_P + self.margin)

    @property
    def gains_suffice(self) -> bool:
        """Hypothesis 2 of the theorem: :math:`\\alpha_1 + \\alpha_2 \\ge s_g / \\ell`."""
        return self.alpha1 + self.alpha2 >= self.model.speed / self.model.length

    def dog_distance_range(self) -> tuple[float, float]:
        r"""The dog-sheep distances :math:`\rho` the region allows at the zone's edge (m).

        :math:`\rho` must exceed :math:`\max(d_{\min} + \delta, \sqrt{k_r / u_{\max}})` and
        stay below :math:`\sqrt{k_r / p(R_P + \delta)}`; farther out the pull is stronger, so
        the upper end only shrinks.

        Returns
        -------
        tuple of float
            ``(low, high)``; the region is empty if ``high <= low``.
        """
        low = max(self.d_min + self.margin, math.sqrt(self.model.repulsion / self.u_max))
        high = math.sqrt(self.model.repulsion / max(self.edge_pull, 1e-300))
        return low, high

    @property
    def is_empty(self) -> bool:
        """True when no start satisfies the conditions (see :meth:`dog_distance_range`)."""
        low, high = self.dog_distance_range()
        return high <= low or not self.gains_suffice

    def contains(self, sheep: np.ndarray, dogs: np.ndarray) -> np.ndarray:
        """Which one-dog, one-sheep starts lie in the region.

        Parameters
        ----------
        sheep, dogs : numpy.ndarray, shape (K, 2) or (2,)
            ``K`` candidate starts: the sheep's and the dog's position (m).

        Returns
        -------
        numpy.ndarray of bool, shape (K,)
            True where the start is in the region.
        """
        model = self.model
        r, rho, cos = _polar(sheep, dogs, np.asarray(self.centre))
        pull = model.speed * r / np.sqrt(r**2 + model.length**2)
        push = model.repulsion / np.maximum(rho, 1e-300) ** 2
        inside = (
            (r >= self.R_P + self.margin)
            & (rho > self.d_min + self.margin)
            & (push <= self.u_max)
            & (push * cos > pull)
        )
        return np.asarray(inside & self.gains_suffice)

    def sample(self, count: int, seed: int, reach: float = 3.0) -> tuple[np.ndarray, np.ndarray]:
        r"""Seeded starts drawn uniformly from the region (by rejection).

        The sheep is drawn at a uniform angle around :math:`x_P` and a uniform distance
        :math:`r \in [R_P, R_P + \delta + \textit{reach}]`; the dog at a uniform distance
        :math:`\rho` between :math:`d_{\min}` and the top of :meth:`dog_distance_range` from
        the sheep and a uniform angle :math:`|\theta| < \pi/2` from the ray
        :math:`x_P \to x`. This box contains the region; :meth:`contains` rejects the draws
        outside it.

        Parameters
        ----------
        count : int
            Number of starts (at least 1).
        seed : int
            Random seed.
        reach : float, optional
            Width of the band of sheep distances beyond :math:`R_P + \delta` (m).

        Returns
        -------
        sheep, dogs : numpy.ndarray, shape (count, 2)
            Start positions (m).

        Raises
        ------
        InvalidParameterError
            If ``count < 1`` or the region is empty (or too thin to sample).

        Examples
        --------
        >>> import numpy as np
        >>> from cbfdocs.herding import EvaderModel, HoldingRegion
        >>> region = HoldingRegion(EvaderModel(repulsion=0.5, speed=0.8), (0.0, 0.0),
        ...     R_P=1.0, d_min=0.3, u_max=1.0, alpha1=1.0, alpha2=2.0, margin=0.05)
        >>> sheep, dogs = region.sample(50, 0)
        >>> sheep.shape, bool(region.contains(sheep, dogs).all())
        ((50, 2), True)
        """
        if count < 1:
            raise InvalidParameterError(f"count={count} is out of range: must be >= 1")
        low, high = self.dog_distance_range()
        if self.is_empty:
            raise InvalidParameterError(
                "the holding region is empty for these parameters: it needs "
                "max(d_min + margin, sqrt(repulsion/u_max)) < sqrt(repulsion/p(R_P + margin)) "
                f"(here {low:.3g} m and {high:.3g} m) and alpha1 + alpha2 >= "
                "sheep speed / length"
            )
        rng = np.random.default_rng([seed, 81])
        found_sheep: list[np.ndarray] = []
        found_dogs: list[np.ndarray] = []
        for _ in range(1000):
            sheep, dogs = self._draw_box(rng, 20 * count, min(high, low + reach), reach)
            keep = self.contains(sheep, dogs)
            found_sheep.extend(sheep[keep])
            found_dogs.extend(dogs[keep])
            if len(found_sheep) >= count:
                break
        if len(found_sheep) < count:
            raise InvalidParameterError(
                f"the holding region is too thin to draw {count} starts: widen reach or u_max"
            )
        return np.array(found_sheep[:count]), np.array(found_dogs[:count])

    def _draw_box(
        self, rng: np.random.Generator, k: int, rho_top: float, reach: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """``k`` draws from a box in (r, rho, theta) wider than the region."""
        r = self.R_P + (self.margin + reach) * rng.random(k)
        rho = self.d_min + (rho_top - self.d_min) * rng.random(k)
        theta = 0.5 * math.pi * rng.uniform(-1.0, 1.0, k)
        phi = 2 * math.pi * rng.random(k)
        e = np.column_stack([np.cos(phi), np.sin(phi)])
        t = np.column_stack([-e[:, 1], e[:, 0]])
        sheep = np.asarray(self.centre) + r[:, None] * e
        dogs = sheep - rho[:, None] * (np.cos(theta)[:, None] * e + np.sin(theta)[:, None] * t)
        return sheep, dogs


def _pull(model: EvaderModel, r: float) -> float:
    """Size of the goal pull at distance ``r`` from the goal (m/s)."""
    return float(model.speed * r / math.sqrt(r * r + model.length**2))


def step_evaders(
    sheep: np.ndarray,
    dogs: np.ndarray,
    u: np.ndarray,
    goals: np.ndarray,
    model: EvaderModel,
    dt: float,
) -> np.ndarray:
    """Advance the evaders by one RK4 step while the herders move at constant ``u``.

    Parameters
    ----------
    sheep, dogs, u, goals : numpy.ndarray
        Evader positions (M, 2), herder positions (N, 2) and inputs (N, 2), evader goals.
    model : EvaderModel
        The evaders' field.
    dt : float
        Step (s).

    Returns
    -------
    numpy.ndarray, shape (M, 2)
        The evaders' positions after the step.
    """

    def rate(x: np.ndarray, t: float) -> np.ndarray:
        return evader_velocity(x, dogs + t * u, goals, model)

    k1 = rate(sheep, 0.0)
    k2 = rate(sheep + 0.5 * dt * k1, 0.5 * dt)
    k3 = rate(sheep + 0.5 * dt * k2, 0.5 * dt)
    k4 = rate(sheep + dt * k3, dt)
    return np.asarray(sheep + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4))
