r"""Demo 8: herders (dogs) that keep evaders (sheep) out of a zone, or drive them to targets.

Two presets share one model (:mod:`cbfdocs.herding`) and one QP over all herders' velocities:

- ``protect`` (alias ``zone``): the sheep are pulled towards the centre of a protected disc
  :math:`P`; relative-degree-2 HOCBF rows on :math:`h_i = \|x_i - x_P\|^2 - R_P^2` make the
  dogs repel them. The dogs' nominal input takes them to guard points between the zone and
  the sheep; the QP adds the zone rows, a minimum dog-sheep distance and the dogs' pairwise
  rows.
- ``drive`` (alias ``targets``): the sheep have no goal of their own; the dogs' nominal input
  is an implicit-control law in the spirit of Sebastian et al. that makes the sheep's velocity
  track :math:`k_t (T_i - x_i)` towards their targets :math:`T_i`, filtered by the same QP
  without zone rows.

The agents are stored dogs first: ``x[:n_dogs]`` are the herders (role 1), the rest the
evaders. See :doc:`/theory/herding`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..errors import InvalidParameterError, check_finite_array
from ..herding import (
    EvaderModel,
    HerdingFilterResult,
    HoldingRegion,
    evader_jacobians,
    evader_velocity,
    herding_filter,
    step_evaders,
    zone_barrier,
)
from ..multiagent import go_to_goals, min_pair_distance
from ..params import NON_NEGATIVE, POSITIVE, Interval, check_settings, document_fields, setting
from ..sim import StepRecord, Trajectory
from ..status import SafetyStatus
from .base import AgentGroup

__all__ = [
    "PRESETS",
    "HerdingConfig",
    "HerdingScenario",
    "drive_nominal",
    "guard_points",
    "shadow_nominal",
    "success_rate",
]

#: Preset words of ``--set preset=...``: the names of the page and the issue's aliases.
PRESETS = ("protect", "drive", "zone", "targets")
_CANONICAL = {"protect": "protect", "zone": "protect", "drive": "drive", "targets": "drive"}
#: Distance of the sheep's start cluster from the zone's edge (m).
START_GAP = 2.5
#: Smallest distance between two sheep of a random start (m).
SHEEP_SPACING = 0.35
#: Distance of the guard points and of the dogs' start from the zone's edge (m).
GUARD_GAP = 0.6


@document_fields
@dataclass(frozen=True)
class HerdingConfig:
    """Parameters of demo 8; the defaults are the gallery page's defaults.

    Every field can be set from the command line with ``--set KEY=VALUE``.
    """

    preset: str = setting(
        "protect",
        "choice",
        "protect a zone (alias zone) or drive the sheep to targets (alias targets)",
        choices=PRESETS,
    )
    n_dogs: int = setting(2, "int", "number of herders (dogs), 1 <= n_dogs <= 10", valid=(1, 10))
    n_sheep: int = setting(
        4, "int", "number of evaders (sheep), 1 <= n_sheep <= 20", valid=(1, 20)
    )
    R_P: float = setting(1.0, "float", "radius of the protected zone R_P > 0 (m)", valid=POSITIVE)
    zone: tuple[float, float] = setting(
        (0.0, 0.0), "point", "centre of the protected zone x,y (m)"
    )
    u_max: float = setting(
        1.0, "float", "dogs' speed box per component, u_max > 0 (m/s)", valid=POSITIVE
    )
    alpha1: float = setting(1.0, "float", "first HOCBF gain alpha1 > 0 (1/s)", valid=POSITIVE)
    alpha2: float = setting(2.0, "float", "second HOCBF gain alpha2 > 0 (1/s)", valid=POSITIVE)
    alpha: float = setting(
        2.0, "float", "gain of the distance rows alpha > 0 (1/s)", valid=POSITIVE
    )
    repulsion: float = setting(
        0.5,
        "float",
        "repulsion strength k_r > 0: a dog r metres away pushes at k_r/r^2 (m^3/s)",
        valid=POSITIVE,
    )
    separation: float = setting(
        0.02, "float", "repulsion between sheep k_s >= 0 (m^3/s)", valid=NON_NEGATIVE
    )
    sheep_speed: float = setting(
        0.8,
        "float",
        "protect: sheep's pull towards the zone's centre, top speed s_g >= 0 (m/s)",
        valid=NON_NEGATIVE,
    )
    home_speed: float = setting(
        0.4,
        "float",
        "drive: sheep's pull back to their start (home), top speed >= 0 (m/s)",
        valid=NON_NEGATIVE,
    )
    margin: float = setting(
        0.05,
        "float",
        "margin delta >= 0 the QP keeps beyond R_P and d_min against sampling error (m)",
        valid=NON_NEGATIVE,
    )
    d_min: float = setting(
        0.3, "float", "smallest dog-sheep distance d_min > 0 (m)", valid=POSITIVE
    )
    d_safe: float = setting(
        0.3, "float", "smallest dog-dog distance d_safe > 0 (m)", valid=POSITIVE
    )
    nominal: str = setting(
        "idle",
        "choice",
        "protect: dogs' nominal input, zero (idle: the QP alone herds), to guard points, or "
        "shadow (each dog moves with its nearest sheep's velocity)",
        choices=("idle", "guard", "shadow"),
    )
    k: float = setting(2.0, "float", "nominal gain of the dogs k > 0 (1/s)", valid=POSITIVE)
    k_t: float = setting(
        1.0, "float", "drive: sheep's desired velocity gain k_t > 0 (1/s)", valid=POSITIVE
    )
    lam: float = setting(
        4.0, "float", "drive: decay rate of the velocity error lambda > 0 (1/s)", valid=POSITIVE
    )
    dt: float = setting(0.05, "float", "time step in (0, 0.2] (s)", valid=Interval(0, 0.2, True))
    seed: int = setting(0, "int", "random seed of the start layout", valid=(0, None))
    sheep: tuple[tuple[float, float], ...] = setting(
        (), "points", "sheep start positions x,y;... (m); empty: a seeded random cluster"
    )
    dogs: tuple[tuple[float, float], ...] = setting(
        (), "points", "dog start positions x,y;... (m); empty: the preset's"
    )
    targets: tuple[tuple[float, float], ...] = setting(
        (), "points", "drive: sheep targets x,y;... (m); empty: a line of targets"
    )

    def __post_init__(self) -> None:
        check_settings(self)
        for name, count in (("sheep", self.n_sheep), ("dogs", self.n_dogs)):
            given = getattr(self, name)
            if given and len(given) != count:
                raise InvalidParameterError(
                    f"{name} has {len(given)} points but n_{name}={count}: give one per agent"
                )
        if len(self.dogs) >= 2:
            points = np.asarray(self.dogs, dtype=float)
            gaps = np.linalg.norm(points[:, None] - points[None], axis=2)
            gaps[np.diag_indices_from(gaps)] = np.inf
            first, second = (int(k) for k in np.unravel_index(int(np.argmin(gaps)), gaps.shape))
            if gaps[first, second] < self.d_safe:
                i, j = sorted((first, second))
                raise InvalidParameterError(
                    f"dogs: dogs {i} and {j} start {gaps[i, j]:.3g} m apart, "
                    f"closer than d_safe = {self.d_safe:g} m"
                )
        if self.targets and len(self.targets) != self.n_sheep:
            raise InvalidParameterError(
                f"targets has {len(self.targets)} points but n_sheep={self.n_sheep}: "
                "give one per sheep"
            )
        if self.sheep and self.mode == "protect":
            points = np.asarray(self.sheep, dtype=float)
            distance = np.linalg.norm(points - np.asarray(self.zone), axis=1)
            inside = np.flatnonzero(distance <= self.R_P)
            if inside.size:
                i = int(inside[0])
                raise InvalidParameterError(
                    f"sheep: sheep {i} starts inside the protected zone ({distance[i]:.3g} m "
                    f"from its centre, R_P = {self.R_P:g} m): every sheep must start at a "
                    "distance > R_P"
                )

    @property
    def mode(self) -> str:
        """``"protect"`` or ``"drive"`` (the preset with its alias resolved)."""
        return _CANONICAL[self.preset]

    @property
    def model(self) -> EvaderModel:
        """The sheep's velocity field."""
        speed = self.sheep_speed if self.mode == "protect" else self.home_speed
        return EvaderModel(self.repulsion, self.separation, speed)

    def holding_region(self) -> HoldingRegion:
        """The region where one dog provably holds one sheep, at these settings.

        Returns
        -------
        HoldingRegion
            Built from ``model``, the zone (``zone``, ``R_P``) and the filter's
            ``d_min``, ``u_max``, ``alpha1``, ``alpha2`` and ``margin``.
        """
        return HoldingRegion(
            self.model, self.zone, R_P=self.R_P, d_min=self.d_min, u_max=self.u_max,
            alpha1=self.alpha1, alpha2=self.alpha2, margin=self.margin,
        )  # fmt: skip


# --------------------------------------------------------------------------- layouts


def _cluster(
    count: int, centre: np.ndarray, spacing: float, rng: np.random.Generator
) -> np.ndarray:
    """``count`` points in a disc around ``centre``, at least ``spacing`` apart (seeded)."""
    radius = spacing * (0.6 * math.sqrt(count) + 0.3)
    points: list[np.ndarray] = []
    while len(points) < count:
        for _ in range(200):
            r, a = radius * math.sqrt(rng.random()), 2 * math.pi * rng.random()
            p = centre + r * np.array([math.cos(a), math.sin(a)])
            if all(np.linalg.norm(p - q) >= spacing for q in points):
                points.append(p)
                break
        else:
            radius *= 1.2
    return np.array(points)


def _ring(centre: np.ndarray, radius: float, angle: float, count: int, gap: float) -> np.ndarray:
    """``count`` points on a circle around ``centre``, ``gap`` metres apart, centred on angle."""
    step = gap / radius
    angles = angle + step * (np.arange(count) - (count - 1) / 2)
    return centre + radius * np.column_stack([np.cos(angles), np.sin(angles)])


def start_layout(config: HerdingConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Dog starts, sheep starts and sheep targets of a configuration (seeded).

    ``protect``: the sheep start in a cluster ``START_GAP`` beyond the zone's edge, in a seeded
    random direction; the dogs start on the ring ``GUARD_GAP`` outside the zone facing them.
    ``drive``: the sheep start in a cluster around the origin; their targets are a line 4 m to
    the right; each dog starts behind a sheep, seen from its target.

    Parameters
    ----------
    config : HerdingConfig
        The configuration.

    Returns
    -------
    dogs, sheep, targets : numpy.ndarray
        Shapes (N, 2), (M, 2) and (M, 2) (m); in ``protect`` the targets are the zone's
        centre, the sheep's goal.
    """
    rng = np.random.default_rng([config.seed, 8])
    centre = np.asarray(config.zone, dtype=float)
    spacing = SHEEP_SPACING
    if config.mode == "protect":
        angle = 2 * math.pi * rng.random()
        direction = np.array([math.cos(angle), math.sin(angle)])
        cluster = centre + (config.R_P + START_GAP) * direction
        sheep = _cluster(config.n_sheep, cluster, spacing, rng)
        sheep = _push_out(sheep, centre, config.R_P + GUARD_GAP + config.d_min + 0.5)
        dogs = _ring(centre, config.R_P + GUARD_GAP, angle, config.n_dogs, 2.0 * config.d_safe)
        targets = np.tile(centre, (config.n_sheep, 1))
    else:
        spread = max(1.5 * spacing, 2.0 * config.d_min + 0.5)
        sheep = _cluster(config.n_sheep, np.zeros(2), spread, rng)
        offsets = np.linspace(-1, 1, config.n_sheep) * 0.6 * config.n_sheep
        targets = np.column_stack([np.full(config.n_sheep, 4.0), offsets])
        targets = targets[np.argsort(np.argsort(sheep[:, 1]))]
        dogs = _behind(sheep, targets, config)
    if config.sheep:
        sheep = np.asarray(config.sheep, dtype=float)
    if config.targets:
        targets = np.asarray(config.targets, dtype=float)
    if config.dogs:
        dogs = np.asarray(config.dogs, dtype=float)
    return dogs, sheep, targets


def _push_out(points: np.ndarray, centre: np.ndarray, radius: float) -> np.ndarray:
    """Move points closer than ``radius`` to ``centre`` radially out to ``radius``."""
    offset = points - centre
    distance = np.linalg.norm(offset, axis=1)
    scale = np.where(distance < radius, radius / np.maximum(distance, 1e-9), 1.0)
    return np.asarray(centre + offset * scale[:, None])


def _behind(sheep: np.ndarray, targets: np.ndarray, config: HerdingConfig) -> np.ndarray:
    """One dog 0.6 m behind each of the first ``n_dogs`` sheep (seen from its target),
    the others spread on a ring around the flock."""
    away = sheep - targets
    away /= np.maximum(np.linalg.norm(away, axis=1, keepdims=True), 1e-9)
    dogs = sheep + max(0.6, config.d_min + 0.2) * away
    if config.n_dogs <= sheep.shape[0]:
        return np.asarray(dogs[: config.n_dogs])
    extra = config.n_dogs - sheep.shape[0]
    radius = float(np.linalg.norm(sheep - sheep.mean(axis=0), axis=1).max()) + 1.0
    ring = _ring(sheep.mean(axis=0), radius, math.pi, extra, 2.0 * config.d_safe)
    return np.concatenate([dogs, ring])


# --------------------------------------------------------------------------- nominal laws


def guard_points(
    dogs: np.ndarray, sheep: np.ndarray, centre: np.ndarray, R_P: float
) -> np.ndarray:
    r"""Where each dog would stand to guard the zone: between it and "its" sheep.

    The sheep are sorted by their angle around the zone's centre and split into ``N``
    contiguous groups; the dogs, sorted the same way, take one group each. A dog's guard point
    lies on the ray from :math:`x_P` to its group's mean, ``GUARD_GAP`` beyond the zone's edge
    (or at its nearest sheep's distance less 0.5 m, if that is farther out). A dog without a
    group stays where it is.

    Parameters
    ----------
    dogs, sheep : numpy.ndarray
        Positions (N, 2) and (M, 2) (m).
    centre : numpy.ndarray, shape (2,)
        :math:`x_P` (m).
    R_P : float
        Zone radius (m).

    Returns
    -------
    numpy.ndarray, shape (N, 2)
        Guard points (m).
    """
    n = dogs.shape[0]
    mean_dir = (sheep - centre).mean(axis=0)
    base = math.atan2(float(mean_dir[1]), float(mean_dir[0]))

    def order(points: np.ndarray) -> np.ndarray:
        rel = points - centre
        angle = np.arctan2(rel[:, 1], rel[:, 0]) - base
        return np.argsort((angle + math.pi) % (2 * math.pi), kind="stable")

    guards = dogs.copy()
    groups = np.array_split(order(sheep), n)
    for dog, group in zip(order(dogs), groups, strict=True):
        if group.size == 0:
            continue
        members = sheep[group]
        ray = members.mean(axis=0) - centre
        ray /= max(float(np.linalg.norm(ray)), 1e-9)
        nearest = float(np.linalg.norm(members - centre, axis=1).min())
        guards[dog] = centre + max(R_P + GUARD_GAP, nearest - 0.5) * ray
    return guards


def shadow_nominal(
    sheep: np.ndarray, dogs: np.ndarray, goals: np.ndarray, model: EvaderModel
) -> np.ndarray:
    r"""Each dog moves with the velocity of its nearest sheep: :math:`u_k = f_{i(k)}(X, D)`.

    With one dog and one sheep this freezes the dog-sheep vector :math:`x - d`, the strategy
    of the theorem *one dog holds one sheep* (:doc:`/theory/herding`): a dog that starts in
    :class:`cbfdocs.herding.HoldingRegion` and shadows its sheep keeps it out of the zone,
    and every row of the herding filter holds at its velocity.

    Parameters
    ----------
    sheep, dogs, goals : numpy.ndarray
        Sheep (M, 2), dog (N, 2) and sheep-goal (M, 2) positions (m).
    model : EvaderModel
        The sheep's field.

    Returns
    -------
    numpy.ndarray, shape (N, 2)
        Nominal dog velocities (m/s), before the QP and its box.
    """
    f = evader_velocity(sheep, dogs, goals, model)
    gaps = np.linalg.norm(dogs[:, None, :] - sheep[None, :, :], axis=2)
    return np.asarray(f[np.argmin(gaps, axis=1)])


def drive_nominal(
    sheep: np.ndarray,
    dogs: np.ndarray,
    targets: np.ndarray,
    homes: np.ndarray,
    model: EvaderModel,
    *,
    k_t: float,
    lam: float,
    v_max: float,
    damping: float = 1e-3,
) -> np.ndarray:
    r"""The implicit-control law of the ``drive`` preset: dog velocities that steer the sheep.

    The desired sheep velocity is :math:`v^*_i = k_t (T_i - x_i) / \sqrt{1 + (k_t\|T_i -
    x_i\| / v_{\max})^2}` (at most :math:`v_{\max}`). The residual :math:`e = f(X, D) - v^*(X)`
    should decay as :math:`\dot e = -\lambda e`; since :math:`\dot e = (J_x - V_x) f + J_d u`,

    .. math::

        u = J_d^{+} \big(-\lambda e - (J_x - V_x) f\big),

    with :math:`J_d^{+}` a damped least-squares inverse. The dogs' positions are the
    input of the sheep's dynamics; this law is its derivative, as in the implicit control of
    Sebastian et al.

    Parameters
    ----------
    sheep, dogs, targets, homes : numpy.ndarray
        Sheep (M, 2), dog (N, 2), target (M, 2) and home (M, 2) positions (m): the sheep
        are pulled towards their homes (their own goals) and must be pushed to the targets.
    model : EvaderModel
        The sheep's field.
    k_t : float
        Gain of the desired velocity (1/s).
    lam : float
        Decay rate of the residual (1/s).
    v_max : float
        Largest desired sheep speed (m/s).
    damping : float, optional
        :math:`\mu > 0` of the damped least-squares inverse
        :math:`J_d^{+} = (J_d^\top J_d + \mu I)^{-1} J_d^\top` (1/s²), which keeps the law
        bounded where :math:`J_d` is nearly singular.

    Returns
    -------
    numpy.ndarray, shape (N, 2)
        Nominal dog velocities (m/s), before the QP and its box.
    """
    m, n = sheep.shape[0], dogs.shape[0]
    goals = homes
    f = evader_velocity(sheep, dogs, goals, model)
    jac_x, jac_d = evader_jacobians(sheep, dogs, goals, model)
    e_t = targets - sheep
    scale = np.sqrt(1.0 + (k_t * np.linalg.norm(e_t, axis=1) / v_max) ** 2)
    v_star = k_t * e_t / scale[:, None]
    # dv*/dx_i = -k_t/s (I - (k_t/v_max)^2 e e^T / s^2), block diagonal
    outer = np.einsum("mi,mj->mij", e_t, e_t)
    blocks = -(k_t / scale[:, None, None]) * (
        np.eye(2) - (k_t / v_max) ** 2 * outer / scale[:, None, None] ** 2
    )
    V = np.zeros((m, 2, m, 2))
    V[np.arange(m), :, np.arange(m), :] = blocks
    residual = f - v_star
    rhs = -lam * residual.ravel() - ((jac_x - V).reshape(2 * m, 2 * m) @ f.ravel())
    J = jac_d.reshape(2 * m, 2 * n)
    u = np.linalg.solve(J.T @ J + damping * np.eye(2 * n), J.T @ rhs)
    return np.asarray(u.reshape(n, 2))


# -------------------------------------------------------------------------- scenario


class HerdingScenario(AgentGroup):
    """The stepping object of demo 8 (used by the gallery, CLI, window and tests).

    Parameters
    ----------
    config : HerdingConfig, optional
        Parameters; defaults are the page's.

    Examples
    --------
    >>> from cbfdocs.scenarios.herding import HerdingScenario
    >>> from cbfdocs.sim import simulate
    >>> herd = HerdingScenario()
    >>> m = herd.metrics(simulate(herd, steps=200))
    >>> m["breaches"], m["min_zone_distance"] > 0
    (0, True)
    """

    name = "herding"
    class_k_gains = ("alpha1", "alpha2", "alpha")
    window_hint = "click: move the zone (targets) · drag: move a dog or a sheep"
    report_units: ClassVar[dict[str, str]] = {
        "breaches": "sheep-steps inside the protected zone",
        "dog_status_counts": "dog-steps per status",
    }

    def __init__(self, config: HerdingConfig | None = None) -> None:
        self.config = config or HerdingConfig()
        self.reset()

    @property
    def dt(self) -> float:
        """Step length (s)."""
        return self.config.dt

    @property
    def n_dogs(self) -> int:
        """Number of herders (the first rows of ``x``)."""
        return int(self.roles.sum()) if self.roles is not None else 0

    @property
    def dogs(self) -> np.ndarray:
        """Herder positions, shape (N, 2)."""
        return self.x[: self.n_dogs]

    @property
    def sheep(self) -> np.ndarray:
        """Evader positions, shape (M, 2)."""
        return self.x[self.n_dogs :]

    def reset(self) -> None:
        """Back to the start layout."""
        cfg = self.config
        dogs, sheep, targets = start_layout(cfg)
        self.roles = np.concatenate([np.ones(len(dogs), int), np.zeros(len(sheep), int)])
        self.x = np.concatenate([dogs, sheep])
        self.targets = targets
        self.homes = sheep.copy()
        self.centre = np.asarray(cfg.zone, dtype=float)
        self.obstacles = zone_barrier(self.centre, cfg.R_P, cfg.margin)
        self.regions = None
        self.goal = self.centre.copy() if cfg.mode == "protect" else targets.mean(axis=0)
        self.goals = np.concatenate([dogs, targets])
        self.t = 0.0
        self.trail = [self.x.copy()]
        self.last: StepRecord | None = None

    def set_goal(self, goal: Any) -> None:
        """Move the zone (``protect``) or the targets' centroid (``drive``) to ``goal``.

        Parameters
        ----------
        goal : array_like, shape (2,)
            New centre (m).
        """
        point = check_finite_array("goal", goal, (2,))
        shift = point - self.goal
        self.targets = self.targets + shift
        if self.config.mode == "protect":
            self.centre = point.copy()
            self.obstacles = zone_barrier(self.centre, self.config.R_P, self.config.margin)
        self.goal = point.copy()
        self.goals = np.concatenate([self.dogs, self.targets])

    def set_params(self, **changes: Any) -> None:
        """Change parameters while running, validated like the configuration.

        A new ``preset``, ``n_dogs``, ``n_sheep``, ``seed``, ``sheep``, ``dogs`` or
        ``targets`` starts the new layout; other changes keep the agents where they are
        (a new ``R_P`` resizes the zone around its current centre).

        Parameters
        ----------
        **changes
            Field names of the configuration and their new values.
        """
        self.config = dataclasses.replace(self.config, **changes)
        layout = {"preset", "n_dogs", "n_sheep", "seed", "sheep", "dogs", "targets", "zone"}
        if layout & changes.keys():
            self.reset()
        elif {"R_P", "margin"} & changes.keys():
            self.obstacles = zone_barrier(self.centre, self.config.R_P, self.config.margin)

    def add_sheep(self, position: Any) -> None:
        """Add one sheep at ``position`` (its goal: the zone's centre, or its own position).

        Parameters
        ----------
        position : array_like, shape (2,)
            Where (m); inside the zone it is a breach from the first step, shown in red.
        """
        point = check_finite_array("position", position, (2,))
        self.x = np.concatenate([self.x, point[None]])
        self.roles = np.append(self.roles if self.roles is not None else [], 0).astype(int)
        target = self.centre if self.config.mode == "protect" else point
        self.targets = np.concatenate([self.targets, target[None]])
        self.homes = np.concatenate([self.homes, point[None]])
        self.goals = np.concatenate([self.dogs, self.targets])
        self.trail = [self.x.copy()]

    def window_buttons(self) -> dict[str, Any]:
        """The window's own button: add a sheep on the ring where sheep start.

        Returns
        -------
        dict
            ``{"Add sheep": action}``; each press puts one sheep ``START_GAP`` beyond the
            zone's edge, a golden angle further round than the last one.
        """

        def add() -> None:
            count = self.x.shape[0] - self.n_dogs
            angle = count * math.pi * (3.0 - math.sqrt(5.0))
            ring = self.config.R_P + START_GAP
            self.add_sheep(self.centre + ring * np.array([math.cos(angle), math.sin(angle)]))

        return {"Add sheep": add}

    # --------------------------------------------------------------------------- control

    def sheep_goals(self) -> np.ndarray:
        """Each sheep's own goal: the zone's centre (``protect``), its start (``drive``)."""
        return self.targets if self.config.mode == "protect" else self.homes

    def nominal(self) -> np.ndarray:
        """The dogs' nominal inputs: to the guard points, or the implicit-control law."""
        cfg = self.config
        if cfg.mode == "protect" and cfg.nominal == "idle":
            return np.zeros_like(self.dogs)
        if cfg.mode == "protect" and cfg.nominal == "shadow":
            return shadow_nominal(self.sheep, self.dogs, self.sheep_goals(), cfg.model)
        if cfg.mode == "protect":
            guards = guard_points(self.dogs, self.sheep, self.centre, cfg.R_P)
            return go_to_goals(self.dogs, guards, cfg.k, cfg.u_max)
        return drive_nominal(
            self.sheep,
            self.dogs,
            self.targets,
            self.homes,
            cfg.model,
            k_t=cfg.k_t,
            lam=cfg.lam,
            v_max=0.5,
        )

    def _filter(self, u_nom: np.ndarray) -> HerdingFilterResult:
        cfg = self.config
        return herding_filter(
            self.sheep,
            self.dogs,
            u_nom,
            self.sheep_goals(),
            cfg.model,
            zone=self.obstacles if cfg.mode == "protect" else None,
            alpha1=cfg.alpha1,
            alpha2=cfg.alpha2,
            alpha=cfg.alpha,
            d_min=cfg.d_min + cfg.margin,
            d_safe=cfg.d_safe,
            u_max=cfg.u_max,
        )

    def step(self) -> StepRecord:
        """Filter the dogs' nominal inputs, move dogs and sheep one step, describe the step."""
        cfg = self.config
        x = self.x
        u_nom = self.nominal()
        self.check_finite(u_nom=u_nom)
        result = self._filter(u_nom)
        record = self._describe(x, u_nom, result)
        sheep = step_evaders(
            self.sheep, self.dogs, result.u, self.sheep_goals(), cfg.model, cfg.dt
        )
        self.x = np.concatenate([self.dogs + cfg.dt * result.u, sheep])
        self.goals = np.concatenate([self.dogs, self.targets])
        self.t += cfg.dt
        self.trail.append(self.x.copy())
        if len(self.trail) > 2 * self.trail_length:
            del self.trail[: self.trail_length]
        self.last = record
        return record

    def final_record(self) -> StepRecord:
        """The current state, with zero inputs (closes a trajectory)."""
        n = self.n_dogs
        idle = self._filter(np.zeros((n, 2)))
        zero = HerdingFilterResult(
            np.zeros((n, 2)), True, idle.zone, idle.h1, idle.distance, idle.pairs,
            np.zeros_like(idle.active),
        )  # fmt: skip
        return self._describe(self.x, np.zeros((n, 2)), zero)

    def zone_distance(self, sheep: np.ndarray) -> np.ndarray:
        """Each sheep's distance to the zone, :math:`\\|x_i - x_P\\| - R_P` (m)."""
        return np.asarray(np.linalg.norm(sheep - self.centre, axis=1) - self.config.R_P)

    def _describe(
        self, x: np.ndarray, u_nom: np.ndarray, result: HerdingFilterResult
    ) -> StepRecord:
        cfg = self.config
        n, m = self.n_dogs, x.shape[0] - self.n_dogs
        dogs, sheep = x[:n], x[n:]
        h_zone = np.linalg.norm(sheep - self.centre, axis=1) ** 2 - cfg.R_P**2
        tol = 1e-9 * cfg.R_P**2
        breach = (h_zone < -tol) if cfg.mode == "protect" else np.zeros(m, bool)
        gap = np.linalg.norm(sheep[:, None, :] - dogs[None, :, :], axis=2)
        h_gap = gap**2 - cfg.d_min**2
        h_sheep = h_zone if cfg.mode == "protect" else h_gap.min(axis=1)
        h = np.concatenate([h_gap.min(axis=0), h_sheep])
        violated = np.concatenate([gap.min(axis=0) < cfg.d_min * (1 - 1e-9), breach])
        feasible = np.concatenate([np.full(n, result.feasible), np.ones(m, bool)])
        u_all = np.concatenate([result.u, np.zeros((m, 2))])
        nominal_all = np.concatenate([u_nom, np.zeros((m, 2))])
        error = np.linalg.norm(sheep - self.targets, axis=1)
        extras: dict[str, Any] = {
            "breaches": int(breach.sum()),
            "min_zone_distance": float(self.zone_distance(sheep).min()),
            "zone_distance": self.zone_distance(sheep),
            "min_herder_distance": float(gap.min()),
            "min_dog_distance": min_pair_distance(dogs) if n > 1 else math.inf,
            "target_error": float(error.max()),
            "n_zone_active": result.n_zone_active,
            "n_distance_active": result.n_distance_active,
            "dog_modification": float(np.linalg.norm(result.u - u_nom)),
            "roles": self.roles.copy() if self.roles is not None else np.zeros(0, int),
            "agent_radius": 0.5 * cfg.d_min,
        }
        return self.make_group_record(
            x,
            nominal_all,
            u_all,
            h,
            violated,
            feasible,
            n_active=int(result.active.sum()),
            extras=extras,
        )

    def reach(self) -> float:
        """A dog's reach :math:`\\sqrt{k_r/s}` (m): inside it, one dog pushes a sheep faster
        than the sheep's own speed (``sheep_speed``, or ``home_speed`` when driving)."""
        return float(np.sqrt(self.config.repulsion / self.config.model.speed))

    def animation(self, traj: Trajectory, **options: Any) -> Any:
        """The run with the sheep apart from the dogs and each dog's reach (as on the page).

        See :meth:`~cbfdocs.scenarios.base.ObstacleCourse.animation`.
        """
        from ..viz.animation import animate
        from ..viz.herding import herd_overlay

        overlay = herd_overlay(traj, self.config.n_dogs, self.reach())
        return animate(traj, overlay=overlay, **options)

    def warnings(self) -> list[str]:
        """The class-K gain warnings, and a drive with fewer dogs than sheep.

        (The base's goal check is left out: the sheep's goal lies in the zone on purpose.)

        Returns
        -------
        list of str
            One line per warning.
        """
        out = [line for line in super().warnings() if not line.startswith("the goal")]
        cfg = self.config
        if cfg.mode == "drive" and cfg.n_dogs < cfg.n_sheep:
            out.append(
                f"drive with n_dogs={cfg.n_dogs} < n_sheep={cfg.n_sheep}: the implicit-control "
                "law needs one dog per sheep to set every sheep's velocity; expect the sheep "
                "to miss their targets"
            )
        return out

    def at_goal(self) -> bool:
        """Never: a zone is guarded for the whole run, and a drive runs its full length."""
        return False

    def readouts(self) -> dict[str, str]:
        """Live values for the window: breaches now, the smallest distance of a sheep to the
        zone and of a dog to a sheep, the status (and, driving, the largest target error)."""
        last = self.last or self.final_record()
        extras = last.extras
        status = SafetyStatus(int(last.status))
        out = {
            "breaches": str(extras["breaches"]),
            "to P": f"{extras['min_zone_distance']:.3f} m",
            "dog-sheep": f"{extras['min_herder_distance']:.3f} m",
            "status": status.name.lower(),
        }
        if self.config.mode == "drive":
            out["target err"] = f"{extras['target_error']:.3f} m"
        return out

    # --------------------------------------------------------------------------- metrics

    def metrics(self, traj: Trajectory) -> dict[str, Any]:
        """The demo's metrics of a run (the CLI's ``--json`` fields).

        Parameters
        ----------
        traj : Trajectory
            A run of this scenario.

        Returns
        -------
        dict
            ``preset``, ``n_dogs``, ``n_sheep``, ``breaches`` (sheep-steps inside the zone
            beyond the rounding tolerance ``1e-9 R_P^2``; 0 in ``drive``),
            ``min_zone_distance`` (smallest :math:`\\|x_i - x_P\\| - R_P` over the run, m;
            None in ``drive``), ``infeasible_steps`` (steps whose QP had no solution: the dogs
            stopped), ``qp_infeasible_steps`` (the same count, the name every demo reports),
            ``min_herder_distance`` (smallest dog-sheep distance, m), ``min_dog_distance``
            (smallest dog-dog distance, m; None for one dog), ``final_target_error`` (largest
            distance of a sheep to its target at the end, m; None in ``protect``),
            ``mean_zone_active`` (active zone rows per step), ``max_modification`` (m/s),
            ``stopped`` and ``dog_status_counts`` (dog-steps per status: the dogs' filter;
            the sheep's breaches of the zone are ``breaches``).
        """
        cfg = self.config
        extras = traj.extras
        steps = slice(0, max(len(traj) - 1, 1))
        status = traj.agent_status if traj.agent_status is not None else np.zeros((1, 1), int)
        dogs_status = status[steps, : cfg.n_dogs]
        protect = cfg.mode == "protect"
        dog_gap = np.asarray(extras["min_dog_distance"], dtype=float)
        return {
            "preset": cfg.mode,
            "n_dogs": cfg.n_dogs,
            "n_sheep": int(traj.x.shape[1] - cfg.n_dogs),
            "breaches": int(np.sum(extras["breaches"])),
            "min_zone_distance": float(np.min(extras["min_zone_distance"])) if protect else None,
            "infeasible_steps": int(np.sum(~traj.qp_feasible[:-1])),
            "qp_infeasible_steps": int(np.sum(~traj.qp_feasible[:-1])),
            "min_herder_distance": float(np.min(extras["min_herder_distance"])),
            "min_dog_distance": float(dog_gap.min()) if np.isfinite(dog_gap).all() else None,
            "final_target_error": None if protect else float(extras["target_error"][-1]),
            "mean_zone_active": float(np.mean(extras["n_zone_active"][steps])),
            "max_modification": float(np.max(extras["dog_modification"][steps])),
            "stopped": traj.stopped,
            "dog_status_counts": {
                s.name.lower(): int(np.sum(dogs_status == s)) for s in SafetyStatus
            },
        }


def success_rate(
    n_dogs: int,
    n_sheep: int,
    seeds: int,
    *,
    steps: int = 300,
    first_seed: int = 0,
    **settings: Any,
) -> dict[str, Any]:
    """Fraction of seeded ``protect`` starts with no breach, over ``seeds`` runs.

    Parameters
    ----------
    n_dogs, n_sheep : int
        Team sizes.
    seeds : int
        Number of seeded starts (seeds ``first_seed, ..., first_seed + seeds - 1``).
    steps : int, optional
        Steps per run (300 steps of 0.05 s: 15 s).
    first_seed : int, optional
        First seed.
    **settings
        Further :class:`HerdingConfig` fields.

    Returns
    -------
    dict
        ``success_rate`` (runs with zero breaches / runs), ``successes``, ``runs``,
        ``infeasible_runs`` (runs with an infeasible step), ``min_zone_distance`` (smallest
        over all runs, m) and ``failed_seeds``.
    """
    from ..sim import simulate

    failed, infeasible, closest = [], 0, math.inf
    for seed in range(first_seed, first_seed + seeds):
        config = HerdingConfig(n_dogs=n_dogs, n_sheep=n_sheep, seed=seed, **settings)
        herd = HerdingScenario(config)
        m = herd.metrics(simulate(herd, steps))
        if m["breaches"]:
            failed.append(seed)
        infeasible += int(m["infeasible_steps"] > 0)
        closest = min(closest, float(m["min_zone_distance"]))
    return {
        "success_rate": (seeds - len(failed)) / seeds,
        "successes": seeds - len(failed),
        "runs": seeds,
        "infeasible_runs": infeasible,
        "min_zone_distance": closest,
        "failed_seeds": failed,
    }
