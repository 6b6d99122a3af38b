r"""Demo 5: N agents that reach their goals without colliding, from ten to a thousand.

Single integrators :math:`\dot x_i = u_i`, nominal inputs :math:`u_i^{nom} = k(g_i - x_i)`
saturated to norm :math:`u_{\max}`, pairwise barriers :math:`h_{ij} = \|x_i - x_j\|^2 -
d_{\mathrm{safe}}^2` and one of the filters of :mod:`cbfdocs.multiagent` (centralised,
decentralised with the reciprocal split, CBF Lab's decentralised form, or the Robotarium
certificate as a reference), with the speed box :math:`\|u_i\|_\infty \le u_{\max}` inside
every QP of ours. Six layouts, each sized with ``n`` so that the same scenario runs with 10
agents and with 1,000: an antipodal circle swap, two lines crossing, a grid that becomes a
circle, random goals in a box, shepherding (shepherds drive a flock into a pen; the flock flees
them) and the Robotarium's ellipse swap. See :doc:`/theory/multi_agent`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..deadlock import GroupDeadlockMonitor, right_hand_push
from ..errors import InvalidParameterError
from ..multiagent import (
    FILTERS,
    GroupFilterResult,
    PairRows,
    ShareForm,
    centralized_filter,
    decentralized_filter,
    go_to_goals,
    min_pair_distance,
    min_sensing_radius,
    neighbour_pairs,
    pairwise_rows,
    robotarium_certificate,
)
from ..params import POSITIVE, Interval, check_settings, document_fields, setting
from ..sim import StepRecord, Trajectory
from ..status import SafetyStatus
from .base import AgentGroup, check_agents_apart

__all__ = [
    "BACKENDS",
    "DEADLOCK_RULES",
    "FLEE_RADIUS",
    "LIMIT_MODES",
    "ROBOTARIUM_PRESET",
    "SCENARIOS",
    "SPACING",
    "Layout",
    "MultiAgentConfig",
    "MultiAgentScenario",
    "around_flock",
    "behind",
    "broken_rows",
    "flee_nominal",
    "gathering_radius",
    "local_centres",
    "make_layout",
    "multi_agent_steps",
    "separation",
    "shepherd_jobs",
    "shepherd_targets",
]

#: The layouts of CBF Lab's dropdown, plus the Robotarium's ellipse swap.
#: Largest team the Robotarium reference takes: its dense all-pairs QP grows like n^3.
ROBOTARIUM_MAX_AGENTS = 100

SCENARIOS = ("circle-swap", "crossing", "formation", "random-goals", "shepherding", "robotarium")
DEADLOCK_RULES = ("right-hand", "random", "off")
BACKENDS = ("clarabel", "osqp", "daqp", "quadprog", "cvxopt")
#: Where the speed box goes: inside the QP (exact), or a clip of the QP's answer.
LIMIT_MODES = ("qp", "clip")
#: Start spacing of every layout, as a multiple of d_safe.
SPACING = 2.5
#: The Robotarium's setting: 10 robots, safety radius 0.17 m, 0.2 m/s, 0.033 s steps.
ROBOTARIUM_PRESET: dict[str, Any] = {
    "scenario": "robotarium",
    "n": 10,
    "d_safe": 0.17,
    "u_max": 0.2,
    "dt": 0.033,
    "k": 0.8,
    "goal_tol": 0.03,
}


@document_fields
@dataclass(frozen=True)
class MultiAgentConfig:
    """Parameters of demo 5; the defaults are the gallery page's defaults.

    Every field can be set from the command line with ``--set KEY=VALUE``.
    """

    #: ``--set scenario=robotarium`` brings the Robotarium's settings (an explicit ``--set``
    #: wins).
    PRESETS: ClassVar[dict[tuple[str, Any], dict[str, Any]]] = {
        ("scenario", "robotarium"): {k: v for k, v in ROBOTARIUM_PRESET.items() if k != "scenario"}
    }
    scenario: str = setting(
        "circle-swap", "choice", "layout (CBF Lab's dropdown)", choices=SCENARIOS
    )
    n: int = setting(10, "int", "number of agents N >= 2", valid=(2, 10_000))
    d_safe: float = setting(
        0.4, "float", "safety distance between agents d_safe > 0 (m)", valid=POSITIVE
    )
    alpha: float = setting(2.0, "float", "CBF gain alpha > 0 (1/s)", valid=POSITIVE)
    u_max: float = setting(
        1.0, "float", "speed limit per input component, u_max > 0 (m/s)", valid=POSITIVE
    )
    dt: float = setting(0.05, "float", "time step in (0, 1] (s)", valid=Interval(0, 1, True))
    filter: str = setting(
        "decentralized",
        "choice",
        "safety filter: one QP, one QP per agent (split), the naive split, or the Robotarium's",
        choices=FILTERS,
    )
    seed: int = setting(0, "int", "random seed (layout jitter, push directions)", valid=(0, None))
    limits: str = setting(
        "qp",
        "choice",
        "speed box inside the QP, or clipped after it (breaks rows: kept to show it)",
        choices=LIMIT_MODES,
    )
    sensing_radius: float | None = setting(
        None,
        "float_or_off",
        "sensing radius R > d_safe + 2√2 u_max dt (m), or off: max(3 d_safe, "
        "d_safe + 4√2 u_max dt)",
        valid=POSITIVE,
    )
    k: float = setting(1.0, "float", "nominal gain k > 0 (1/s)", valid=POSITIVE)
    goal_tol: float = setting(0.05, "float", "goal reached radius > 0 (m)", valid=POSITIVE)
    deadlock: str = setting(
        "right-hand",
        "choice",
        "deadlock resolution: keep right, random side, or off",
        choices=DEADLOCK_RULES,
    )
    deadlock_window: float = setting(
        1.0, "float", "deadlock detection window > 0 (s)", valid=POSITIVE
    )
    push: float = setting(
        1.0, "float", "deadlock push, fraction of u_max in (0, 1]", valid=Interval(0, 1, True)
    )
    non_cooperative: int = setting(
        0, "int", "agents 0..k-1 ignore the filter, 0 <= k < N", valid=(0, None)
    )
    backend: str = setting(
        "clarabel", "choice", "qpsolvers backend of the centralised filter", choices=BACKENDS
    )
    gamma: float = setting(
        100.0, "float", "gain of gamma h^3 in the Robotarium certificate > 0", valid=POSITIVE
    )
    starts: tuple[tuple[float, float], ...] = setting(
        (), "points", "start positions x,y;... (m); empty: the layout's"
    )
    goals: tuple[tuple[float, float], ...] = setting(
        (), "points", "goal positions x,y;... (m); empty: the layout's"
    )

    def __post_init__(self) -> None:
        check_settings(self)
        bound = min_sensing_radius(self.d_safe, self.u_max, self.dt)
        if self.sensing_radius is not None and self.sensing_radius <= bound:
            raise InvalidParameterError(
                f"sensing_radius={self.sensing_radius!r} is out of range: must be > d_safe + "
                f"2√2 u_max dt = {bound:.4g} m (or off)"
            )
        if self.non_cooperative >= self.n:
            raise InvalidParameterError(
                f"non_cooperative={self.non_cooperative} is out of range: must be < n={self.n}"
            )
        for name in ("starts", "goals"):
            given = getattr(self, name)
            if given and len(given) != self.n:
                raise InvalidParameterError(
                    f"{name} has {len(given)} points but n={self.n}: give one per agent"
                )
        if self.starts:
            check_agents_apart(self.starts, self.d_safe)
        if self.filter == "robotarium" and self.n > ROBOTARIUM_MAX_AGENTS:
            raise InvalidParameterError(
                f"n={self.n} is out of range with filter='robotarium': its certificate is one "
                f"dense QP over all n(n-1)/2 pairs, as in the Robotarium; n must be <= "
                f"{ROBOTARIUM_MAX_AGENTS} (use filter=decentralized or centralized for more)"
            )

    @property
    def radius(self) -> float:
        """The sensing radius in use (m)."""
        if self.sensing_radius is not None:
            return self.sensing_radius
        return max(3.0 * self.d_safe, self.d_safe + 4.0 * math.sqrt(2.0) * self.u_max * self.dt)


# --------------------------------------------------------------------------- layouts


@dataclass(frozen=True)
class Layout:
    """Where a scenario starts.

    Attributes
    ----------
    starts, goals : numpy.ndarray, shape (N, 2)
        Start positions and goals (m); a shepherd's goal is unused.
    roles : numpy.ndarray, shape (N,)
        0 for an agent with a goal, 1 for a shepherd.
    pen : numpy.ndarray, shape (r, 4)
        Pen rectangles ``(x0, y0, x1, y1)`` (shepherding only).
    """

    starts: np.ndarray
    goals: np.ndarray
    roles: np.ndarray
    pen: np.ndarray


def _jittered_grid(
    count: int, columns: int, spacing: float, jitter: float, rng: np.random.Generator
) -> np.ndarray:
    """``count`` points of a centred grid, each moved by at most ``jitter`` per coordinate."""
    index = np.arange(count)
    rows = math.ceil(count / columns)
    grid = np.column_stack(
        [index % columns - (columns - 1) / 2, index // columns - (rows - 1) / 2]
    )
    return spacing * grid + rng.uniform(-jitter, jitter, (count, 2))


def _circle_swap(n: int, d: float, rng: np.random.Generator) -> Layout:
    radius = max(7.5 * d, n * SPACING * d / (2 * math.pi))
    theta = 2 * math.pi * (np.arange(n) + rng.uniform(-0.15, 0.15, n)) / n
    starts = radius * np.column_stack([np.cos(theta), np.sin(theta)])
    return Layout(starts, -starts, np.zeros(n, dtype=int), np.zeros((0, 4)))


def _crossing(n: int, d: float, rng: np.random.Generator) -> Layout:
    s = SPACING * d
    sizes = (n // 2, n - n // 2)
    ranks = [max(1, round(math.sqrt(size / 5))) for size in sizes]
    files = [math.ceil(size / r) for size, r in zip(sizes, ranks, strict=True)]
    reach = (max(files) - 1) / 2 * s + 2 * s + max(ranks) * s
    starts, goals = [], []
    for group, (size, r, f) in enumerate(zip(sizes, ranks, files, strict=True)):
        k = np.arange(size)
        across = (k % f - (f - 1) / 2) * s + rng.uniform(-0.1, 0.1, size) * d
        behind = (k // f) * s
        start = np.column_stack([-reach - behind, across])
        goal = np.column_stack([reach + (r - 1) * s - behind, across])
        if group == 1:  # the second line runs along +y
            start, goal = start[:, ::-1].copy(), goal[:, ::-1].copy()
        starts.append(start)
        goals.append(goal)
    return Layout(
        np.concatenate(starts), np.concatenate(goals), np.zeros(n, int), np.zeros((0, 4))
    )


def _formation(n: int, d: float, rng: np.random.Generator) -> Layout:
    from scipy.optimize import linear_sum_assignment

    s = SPACING * d
    columns = math.ceil(math.sqrt(n))
    starts = _jittered_grid(n, columns, s, 0.1 * d, rng)
    radius = max(n * s / (2 * math.pi), 0.75 * columns * s, 4 * d)
    theta = 2 * math.pi * np.arange(n) / n
    slots = radius * np.column_stack([np.cos(theta), np.sin(theta)])
    cost = ((starts[:, None, :] - slots[None, :, :]) ** 2).sum(axis=2)
    rows, cols = linear_sum_assignment(cost)
    goals = np.empty_like(starts)
    goals[rows] = slots[cols]
    return Layout(starts, goals, np.zeros(n, dtype=int), np.zeros((0, 4)))


def _random_goals(n: int, d: float, rng: np.random.Generator) -> Layout:
    s = SPACING * d
    columns = math.ceil(math.sqrt(2 * n))
    cells = _jittered_grid(columns * columns, columns, s, 0.0, rng)
    starts = cells[rng.permutation(cells.shape[0])[:n]] + rng.uniform(-0.5, 0.5, (n, 2)) * d
    goals = cells[rng.permutation(cells.shape[0])[:n]] + rng.uniform(-0.5, 0.5, (n, 2)) * d
    return Layout(starts, goals, np.zeros(n, dtype=int), np.zeros((0, 4)))


def _shepherding(n: int, d: float, rng: np.random.Generator) -> Layout:
    s = SPACING * d
    shepherds = max(1, n // 10)
    flock = n - shepherds
    columns = math.ceil(math.sqrt(flock))
    herd = _jittered_grid(flock, columns, s, 0.1 * d, rng)
    half = columns * s / 2
    side = max(4.0 * d, 1.6 * columns * s)
    centre = half + 3 * s + side / 2 + FLEE_RADIUS * d
    pen = np.array([[centre - side / 2, -side / 2, centre + side / 2, side / 2]])
    across = (np.arange(shepherds) - (shepherds - 1) / 2) * s
    drivers = np.column_stack([np.full(shepherds, -half - 0.5 * FLEE_RADIUS * d), across])
    starts = np.concatenate([drivers, herd])
    goals = np.tile([centre, 0.0], (n, 1))
    roles = np.concatenate([np.ones(shepherds, dtype=int), np.zeros(flock, dtype=int)])
    return Layout(starts, goals, roles, pen)


def _robotarium(n: int, d: float, rng: np.random.Generator) -> Layout:
    a = max(1.0, n * SPACING * d / (2 * math.pi * 0.9))
    theta = 2 * math.pi * np.arange(1, 2 * n, 2) / (2 * n)
    goals = np.column_stack([a * np.cos(theta), 0.8 * a * np.sin(theta)])
    return Layout(-goals, goals, np.zeros(n, dtype=int), np.zeros((0, 4)))


_LAYOUTS = {
    "circle-swap": _circle_swap,
    "crossing": _crossing,
    "formation": _formation,
    "random-goals": _random_goals,
    "shepherding": _shepherding,
    "robotarium": _robotarium,
}


def make_layout(config: MultiAgentConfig) -> Layout:
    """The start positions, goals and roles of a configuration, sized with ``n``.

    Every layout spaces its agents at least ``d_safe`` apart (on grids, ``2.5 d_safe`` with a
    seeded jitter), so any ``n``, ``d_safe`` and ``seed`` give a valid start. Given ``starts``
    or ``goals`` replace the layout's.

    Parameters
    ----------
    config : MultiAgentConfig
        The configuration.

    Returns
    -------
    Layout
        The layout.
    """
    rng = np.random.default_rng([config.seed, SCENARIOS.index(config.scenario)])
    layout = _LAYOUTS[config.scenario](config.n, config.d_safe, rng)
    starts = np.asarray(config.starts, dtype=float) if config.starts else layout.starts
    goals = np.asarray(config.goals, dtype=float) if config.goals else layout.goals
    return dataclasses.replace(layout, starts=starts, goals=goals)


# ------------------------------------------------------------------------ shepherding

#: Default step limit of ``cbfdocs run multi-agent`` on every layout but shepherding.
RUN_STEPS = 600
#: Simulated time the default step limit gives shepherding (s): the flock of 50 takes longest.
SHEPHERDING_TIME = 180.0
#: Shepherding time per agent of a large flock (s): 100 agents get 360 s.
SHEPHERDING_TIME_PER_AGENT = 3.6


def multi_agent_steps(config: MultiAgentConfig) -> int:
    """The default step limit of ``cbfdocs run multi-agent`` for a configuration.

    ``RUN_STEPS`` (30 s at the default step), except shepherding, which gets
    ``SHEPHERDING_TIME`` of simulated time, or ``SHEPHERDING_TIME_PER_AGENT`` per agent for
    large flocks (measured: 50 agents pen in about 135 s, 100 in about 294 s), so the flock
    is penned before the run stops.

    Parameters
    ----------
    config : MultiAgentConfig
        The configuration.

    Returns
    -------
    int
        The number of steps.

    Examples
    --------
    >>> multi_agent_steps(MultiAgentConfig()), multi_agent_steps(
    ...     MultiAgentConfig(scenario="shepherding"))
    (600, 3600)
    """
    if config.scenario != "shepherding":
        return RUN_STEPS
    seconds = max(SHEPHERDING_TIME, SHEPHERDING_TIME_PER_AGENT * config.n)
    return max(RUN_STEPS, math.ceil(seconds / config.dt))


#: Flock agents flee shepherds closer than this many d_safe.
FLEE_RADIUS = 6.0
#: A driver stands this fraction of the flight radius behind the flock's edge.
DRIVE_STANDOFF = 0.2
#: A collector stands this fraction of the flight radius behind its straggler.
COLLECT_STANDOFF = 0.3
#: A shepherd on its way keeps the flock's edge plus this fraction of the flight radius.
DETOUR = 0.6
#: Flock mates push each other apart closer than this many d_safe.
SEPARATION = SPACING
#: Flock agents are pulled towards the mates closer than this many d_safe.
COHESION_RANGE = 7.5
#: The flock flees at most this fraction of ``u_max``: shepherds are faster (Strömbom's 1.5).
FLOCK_SPEED = 2.0 / 3.0


def gathering_radius(count: int, d_safe: float) -> float:
    r"""Strömbom's :math:`f(N) = r\,N^{2/3}`: how far from the centre a loose agent may be.

    While every loose agent is within :math:`f(N)` of the loose agents' centre the shepherds
    drive the flock; otherwise they collect the stragglers first. The interaction distance
    :math:`r` is :math:`d_{\mathrm{safe}}` here.

    Parameters
    ----------
    count : int
        Number of loose flock agents :math:`N`.
    d_safe : float
        Safety distance (m), the interaction distance :math:`r`.

    Returns
    -------
    float
        :math:`f(N)` (m).

    Examples
    --------
    >>> round(gathering_radius(27, 0.4), 6)
    3.6
    """
    return d_safe * max(count, 1) ** (2.0 / 3.0)


def shepherd_jobs(count: int, stragglers: int) -> np.ndarray:
    """Which shepherds collect (True) and which drive (False).

    A lone shepherd collects whenever there is a straggler (Strömbom's rule). With several
    shepherds the first always drives, so the flock keeps moving to the pen, and the others
    collect, at most one per straggler; the ones left over drive too.

    Parameters
    ----------
    count : int
        Number of shepherds.
    stragglers : int
        Number of loose agents farther than :math:`f(N)` from the centre.

    Returns
    -------
    numpy.ndarray of bool, shape (count,)
        True for a collector.

    Examples
    --------
    >>> shepherd_jobs(1, 2).tolist(), shepherd_jobs(3, 1).tolist(), shepherd_jobs(2, 0).tolist()
    ([True], [False, True, False], [False, False])
    """
    jobs = np.zeros(count, dtype=bool)
    if count == 1:
        jobs[0] = stragglers > 0
    else:
        jobs[1 : 1 + stragglers] = True
    return jobs


def behind(points: np.ndarray, away_from: np.ndarray, distance: float) -> np.ndarray:
    """Points ``distance`` beyond each of ``points``, on the far side from ``away_from``.

    Parameters
    ----------
    points : numpy.ndarray, shape (K, 2)
        The points to stand behind (m).
    away_from : numpy.ndarray, shape (2,) or (K, 2)
        Where the pushes should go (m): the pen for the drive, the centre to collect.
    distance : float
        How far behind (m).

    Returns
    -------
    numpy.ndarray, shape (K, 2)
        The positions (m).

    Examples
    --------
    >>> import numpy as np
    >>> behind(np.array([[1.0, 0.0]]), np.zeros(2), 0.5).tolist()
    [[1.5, 0.0]]
    """
    back = points - away_from
    norm = np.maximum(np.linalg.norm(back, axis=1, keepdims=True), 1e-9)
    result: np.ndarray = points + distance * back / norm
    return result


def around_flock(
    shepherds: np.ndarray, targets: np.ndarray, centre: np.ndarray, ring: float
) -> np.ndarray:
    r"""Way points that take the shepherds round the flock instead of through it.

    A shepherd whose straight path to its target passes closer than ``ring`` to the flock's
    centre heads instead for the point of the circle of radius ``ring`` a sixth of a turn
    further round, on the side of its target; the others go straight.

    Parameters
    ----------
    shepherds, targets : numpy.ndarray, shape (S, 2)
        Shepherd positions and where each should go (m).
    centre : numpy.ndarray, shape (2,)
        The flock's centre (m).
    ring : float
        Radius to keep from the centre on the way (m).

    Returns
    -------
    numpy.ndarray, shape (S, 2)
        The way points (m).

    Examples
    --------
    >>> import numpy as np
    >>> way = around_flock(np.array([[2.0, 0.0]]), np.array([[-2.0, 0.1]]), np.zeros(2), 1.0)
    >>> bool(way[0, 1] > 0.0)  # round by the side of the target
    True
    """
    path = targets - shepherds
    along = np.einsum("sd,sd->s", centre - shepherds, path) / np.maximum(
        np.einsum("sd,sd->s", path, path), 1e-12
    )
    nearest = shepherds + np.clip(along, 0.0, 1.0)[:, None] * path
    offset = shepherds - centre
    goal = targets - centre
    keep = np.minimum(ring, 0.9 * np.linalg.norm(goal, axis=1))
    blocked = np.linalg.norm(nearest - centre, axis=1) < keep
    inside = np.linalg.norm(offset, axis=1) < keep
    cross = offset[:, 0] * goal[:, 1] - offset[:, 1] * goal[:, 0]
    angle = np.arctan2(offset[:, 1], offset[:, 0]) + np.where(cross >= 0, 1.0, -1.0) * math.pi / 3
    radius = 1.1 * keep[:, None]
    detour = centre + radius * np.column_stack([np.cos(angle), np.sin(angle)])
    out = centre + 1.2 * keep[:, None] * offset / np.maximum(
        np.linalg.norm(offset, axis=1, keepdims=True), 1e-9
    )
    way = np.where(inside[:, None], out, detour)
    result: np.ndarray = np.where(blocked[:, None], way, targets)
    return result


def shepherd_targets(
    shepherds: np.ndarray, loose: np.ndarray, pen: np.ndarray, d_safe: float
) -> np.ndarray:
    r"""Where each shepherd goes: drive and collect (after Strömbom et al., 2014).

    Let :math:`\bar x` be the centre of the loose agents and :math:`f(N)` the
    :func:`gathering_radius`. Agents farther than :math:`f(N)` from :math:`\bar x` are
    stragglers. A *collector* (see :func:`shepherd_jobs`) stands behind its straggler,
    opposite the centre, so the straggler flees back to the flock; the stragglers go to the
    collectors farthest first, each to the nearest free collector. A *driver* stands
    behind the flock, opposite the pen, side by side with the other drivers, so the flock
    flees towards the pen. Every shepherd goes round the flock (:func:`around_flock`).

    Parameters
    ----------
    shepherds : numpy.ndarray, shape (S, 2)
        Shepherd positions (m).
    loose : numpy.ndarray, shape (F, 2)
        Flock agents not yet in the pen, F >= 1 (m).
    pen : numpy.ndarray, shape (2,)
        The pen's centre (m).
    d_safe : float
        Safety distance (m); the flight radius is ``FLEE_RADIUS * d_safe``.

    Returns
    -------
    numpy.ndarray, shape (S, 2)
        Way points (m).

    Examples
    --------
    >>> import numpy as np
    >>> flock = np.array([[0.0, 0.0], [0.5, 0.0], [6.0, 0.0]])  # one straggler at x = 6
    >>> way = shepherd_targets(np.array([[-3.0, 0.0]]), flock, np.array([0.0, 10.0]), 0.4)
    >>> bool(way[0, 1] < 0.0)  # round the flock, towards the straggler's far side
    True
    """
    flight = FLEE_RADIUS * d_safe
    centre = loose.mean(axis=0)
    distance = np.linalg.norm(loose - centre, axis=1)
    far = np.argsort(-distance)
    far = far[distance[far] > gathering_radius(loose.shape[0], d_safe)]
    jobs = shepherd_jobs(shepherds.shape[0], far.size)
    core = distance[distance <= gathering_radius(loose.shape[0], d_safe)]
    spread = max(float(core.max()) if core.size else 0.0, d_safe)
    drivers = np.flatnonzero(~jobs)
    way = np.empty_like(shepherds)
    way[drivers] = _drive_targets(
        drivers.size, centre, spread + DRIVE_STANDOFF * flight, pen, d_safe
    )
    free = list(np.flatnonzero(jobs))
    for agent in far[: len(free)]:
        spot = behind(loose[agent][None, :], centre, COLLECT_STANDOFF * flight)[0]
        pick = min(free, key=lambda s: float(np.linalg.norm(shepherds[s] - spot)))
        way[pick] = spot
        free.remove(pick)
    return around_flock(shepherds, way, centre, spread + DETOUR * flight)


def _drive_targets(
    count: int, centre: np.ndarray, standoff: float, pen: np.ndarray, d_safe: float
) -> np.ndarray:
    """``count`` points side by side behind ``centre``, opposite ``pen``, ``SPACING d_safe``
    apart (the first in the middle)."""
    ahead = pen - centre
    ahead = ahead / max(float(np.linalg.norm(ahead)), 1e-9)
    side = np.array([-ahead[1], ahead[0]])
    rank = np.arange(max(count, 1))
    lateral = np.where(rank % 2, 1.0, -1.0) * ((rank + 1) // 2) * SPACING * d_safe
    result: np.ndarray = centre - standoff * ahead + lateral[:, None] * side
    return result


def separation(flock: np.ndarray, spacing: float) -> np.ndarray:
    r"""Each agent's push away from flock mates closer than ``spacing``.

    :math:`\sum_{j:\ \|x_i - x_j\| < r} \frac{x_i - x_j}{\|x_i - x_j\|}
    (1 - \|x_i - x_j\| / r)`, the repulsion of Strömbom's sheep: a pushed agent pushes the
    next one, so a crowded flock moves as a whole instead of jamming against its barriers.

    Parameters
    ----------
    flock : numpy.ndarray, shape (F, 2)
        Flock positions (m).
    spacing : float
        Repulsion range :math:`r` (m).

    Returns
    -------
    numpy.ndarray, shape (F, 2)
        The pushes (dimensionless, at most the number of close mates).

    Examples
    --------
    >>> import numpy as np
    >>> separation(np.array([[0.0, 0.0], [0.5, 0.0]]), 1.0).tolist()
    [[-0.5, 0.0], [0.5, 0.0]]
    """
    push = np.zeros_like(flock)
    pairs = neighbour_pairs(flock, spacing)
    if pairs.shape[0] == 0:
        return push
    i, j = pairs.T
    apart = flock[i] - flock[j]
    distance = np.maximum(np.linalg.norm(apart, axis=1, keepdims=True), 1e-9)
    along = apart / distance * (1.0 - distance / spacing)
    np.add.at(push, i, along)
    np.add.at(push, j, -along)
    return push


def local_centres(flock: np.ndarray, radius: float) -> np.ndarray:
    """Each agent's local centre: the mean of itself and its flock mates within ``radius``.

    Parameters
    ----------
    flock : numpy.ndarray, shape (F, 2)
        Flock positions (m).
    radius : float
        Neighbourhood radius (m).

    Returns
    -------
    numpy.ndarray, shape (F, 2)
        The local centres (m); an agent with no mate in range is its own centre.

    Examples
    --------
    >>> import numpy as np
    >>> local_centres(np.array([[0.0, 0.0], [1.0, 0.0], [9.0, 0.0]]), 2.0).tolist()
    [[0.5, 0.0], [0.5, 0.0], [9.0, 0.0]]
    """
    total = flock.copy()
    count = np.ones(flock.shape[0])
    pairs = neighbour_pairs(flock, radius)
    if pairs.shape[0]:
        i, j = pairs.T
        np.add.at(total, i, flock[j])
        np.add.at(total, j, flock[i])
        np.add.at(count, i, 1.0)
        np.add.at(count, j, 1.0)
    result: np.ndarray = total / count[:, None]
    return result


def flee_nominal(
    flock: np.ndarray,
    shepherds: np.ndarray,
    radius: float,
    u_max: float,
    cohesion: float,
    spacing: float = 0.0,
    cohesion_range: float | None = None,
) -> np.ndarray:
    r"""The flock's nominal inputs: flee the shepherds, stay together.

    .. math::

        u_i = 3 u_{\max} \sum_{s:\ \|x_i - x_s\| < R} \frac{x_i - x_s}{\|x_i - x_s\|}
        \Big(1 - \frac{\|x_i - x_s\|}{R}\Big) + c\,(\bar x - x_i),

    plus (if ``spacing`` is given) :math:`u_{\max}` times the :func:`separation` from close
    flock mates, saturated to norm :math:`u_{\max}`, where :math:`\bar x` is the flock's
    centroid (or, with ``cohesion_range``, the agent's :func:`local_centres`): a repulsion
    that grows linearly as a shepherd comes closer than :math:`R`, and a weak cohesion
    (after the flight, attraction and repulsion rules of Strömbom et al., 2014).

    Parameters
    ----------
    flock : numpy.ndarray, shape (F, 2)
        Flock positions (m).
    shepherds : numpy.ndarray, shape (S, 2)
        Shepherd positions (m).
    radius : float
        Flight radius :math:`R` (m).
    u_max : float
        Largest speed (m/s).
    cohesion : float
        Cohesion gain :math:`c` (1/s).
    spacing : float, optional
        Range of the flock mates' mutual repulsion (m), :func:`separation` times
        :math:`u_{\max}`; 0 (the default) turns it off.
    cohesion_range : float, optional
        Pull towards each agent's :func:`local_centres` within this radius (m), as
        Strömbom's sheep do, so a straggler far from the others stays where it is until a
        shepherd collects it; None (the default): towards the whole flock's centroid.

    Returns
    -------
    numpy.ndarray, shape (F, 2)
        The inputs.
    """
    away = flock[:, None, :] - shepherds[None, :, :]
    distance = np.linalg.norm(away, axis=2, keepdims=True)
    weight = np.clip(1.0 - distance / radius, 0.0, None) / np.maximum(distance, 1e-9)
    u = 3.0 * u_max * (away * weight).sum(axis=1)
    if flock.shape[0]:
        centre = (
            flock.mean(axis=0) if cohesion_range is None else local_centres(flock, cohesion_range)
        )
        u += cohesion * (centre - flock)
    if spacing > 0.0:
        u += u_max * separation(flock, spacing)
    speed = np.linalg.norm(u, axis=1)
    fast = speed > u_max
    u[fast] *= (u_max / speed[fast])[:, None]
    return u


def broken_rows(rows: PairRows, u: np.ndarray) -> int:
    r"""How many pairwise CBF rows the inputs ``u`` break.

    Parameters
    ----------
    rows : PairRows
        The rows :math:`a_{ij}^\top (u_i - u_j) \ge b_{ij}` of the pairs in range.
    u : numpy.ndarray, shape (N, 2)
        The inputs applied (m/s).

    Returns
    -------
    int
        Rows with :math:`a_{ij}^\top (u_i - u_j) < b_{ij}` beyond a rounding tolerance of
        :math:`10^{-9}` relative to the row's size.

    Examples
    --------
    >>> import numpy as np
    >>> from cbfdocs.multiagent import neighbour_pairs, pairwise_rows
    >>> x = np.array([[0.0, 0.0], [0.5, 0.0]])
    >>> rows = pairwise_rows(x, neighbour_pairs(x, 2.0), d_safe=0.4, alpha=1.0)
    >>> broken_rows(rows, np.array([[1.0, 0.0], [-1.0, 0.0]]))  # head-on at 1 m/s each
    1
    >>> broken_rows(rows, np.zeros((2, 2)))
    0
    """
    if len(rows) == 0:
        return 0
    i, j = rows.pairs.T
    lhs = np.einsum("pd,pd->p", rows.a, u[i] - u[j])
    scale = 1.0 + np.abs(rows.b) + np.linalg.norm(rows.a, axis=1) * np.abs(u[i] - u[j]).sum(1)
    return int(np.sum(lhs - rows.b < -1e-9 * scale))


def _inside(points: np.ndarray, box: np.ndarray) -> np.ndarray:
    x0, y0, x1, y1 = box
    return (
        (points[:, 0] >= x0) & (points[:, 0] <= x1) & (points[:, 1] >= y0) & (points[:, 1] <= y1)
    )


# -------------------------------------------------------------------------- scenario


class MultiAgentScenario(AgentGroup):
    """The stepping object of demo 5 (used by the gallery, CLI, window and tests).

    Parameters
    ----------
    config : MultiAgentConfig, optional
        Parameters; defaults are the page's.

    Examples
    --------
    >>> from cbfdocs.scenarios.multi_agent import MultiAgentScenario
    >>> from cbfdocs.sim import simulate
    >>> swap = MultiAgentScenario()
    >>> traj = simulate(swap, steps=300)
    >>> m = swap.metrics(traj)
    >>> m["violations"], m["min_distance"] >= swap.config.d_safe
    (0, True)
    """

    name = "multi-agent"
    class_k_gains = ("alpha",)
    window_hint = "click: move the group goal (pen) · drag: move an agent"
    report_units: ClassVar[dict[str, str]] = {
        "violations": "pair-steps: a pair closer than d_safe at a step",
        "infeasible_steps": "agent-steps whose QP had no solution",
        "qp_infeasible_steps": "steps at which some QP had no solution",
        "status_counts": "agent-steps per status",
        "broken_row_steps": "pair-steps whose row the applied inputs break",
    }

    def __init__(self, config: MultiAgentConfig | None = None) -> None:
        self.config = config or MultiAgentConfig()
        self.reset()

    @property
    def dt(self) -> float:
        """Step length (s)."""
        return self.config.dt

    # ------------------------------------------------------------------ state and set-up

    def reset(self) -> None:
        """Back to the layout's start."""
        cfg = self.config
        layout = make_layout(cfg)
        self.layout = layout
        self.x = layout.starts.copy()
        self.goals = layout.goals.copy()
        self.roles = layout.roles.copy() if layout.roles.any() else None
        self.regions = layout.pen.copy() if layout.pen.size else None
        self.goal = self._group_goal()
        self.obstacles = self._no_obstacles()
        self.t = 0.0
        self.trail = [self.x.copy()]
        self.last: StepRecord | None = None
        self.deadlocks_resolved = 0
        self._rng = np.random.default_rng([cfg.seed, 5])
        window = max(2, round(cfg.deadlock_window / cfg.dt))
        self._monitor = GroupDeadlockMonitor(
            cfg.n,
            window=window,
            progress_tol=0.02 * cfg.u_max * cfg.deadlock_window,
            modification_ratio=0.5,
            goal_tol=cfg.goal_tol,
            cooldown=4 * window,
        )
        self._escape = np.zeros(cfg.n, dtype=int)
        self._side = np.ones(cfg.n)
        if cfg.deadlock == "random":
            self._side = self._rng.choice([-1.0, 1.0], size=cfg.n)

    @staticmethod
    def _no_obstacles() -> Any:
        from ..barriers import CircleObstacles

        return CircleObstacles(np.zeros((0, 2)), np.zeros(0))

    def _group_goal(self) -> np.ndarray:
        if self.regions is not None:
            box = self.regions[0]
            return np.array([(box[0] + box[2]) / 2, (box[1] + box[3]) / 2])
        return self.goals.mean(axis=0)

    @property
    def cooperative(self) -> np.ndarray:
        """Agents that run the filter (all but the first ``non_cooperative``)."""
        return np.arange(self.n_agents) >= self.config.non_cooperative

    @property
    def goal_agents(self) -> np.ndarray:
        """Agents with a goal (all but the shepherds)."""
        return np.ones(self.n_agents, bool) if self.roles is None else self.roles == 0

    def set_goal(self, goal: Any) -> None:
        """Move the group goal: the goals' centroid (or the pen) goes to ``goal``.

        Parameters
        ----------
        goal : array_like, shape (2,)
            New group goal (m).
        """
        from ..errors import check_finite_array

        point = check_finite_array("goal", goal, (2,))
        shift = point - self.goal
        self.goals = self.goals + shift
        if self.regions is not None:
            self.regions = self.regions + np.tile(shift, 2)
        self.goal = point.copy()
        self._monitor.reset()

    def set_params(self, **changes: Any) -> None:
        """Change parameters while running, validated like the configuration.

        A new ``scenario``, ``n``, ``seed``, ``starts`` or ``goals`` starts the new layout;
        other changes keep the agents where they are.

        Parameters
        ----------
        **changes
            Field names of the configuration and their new values.
        """
        self.config = dataclasses.replace(self.config, **changes)
        layout_keys = {"scenario", "n", "seed", "starts", "goals", "dt", "deadlock_window"}
        if layout_keys & changes.keys():
            self.reset()

    # --------------------------------------------------------------------------- control

    def nominal(self, x: np.ndarray) -> np.ndarray:
        """Nominal inputs: go to the goals, or (shepherding) drive and flee."""
        cfg = self.config
        if self.roles is None:
            return go_to_goals(x, self.goals, cfg.k, cfg.u_max)
        return self._herding_nominal(x)

    def _herding_nominal(self, x: np.ndarray) -> np.ndarray:
        cfg = self.config
        assert self.regions is not None and self.roles is not None
        shepherd = self.roles == 1
        pen = self.regions[0]
        flock = x[~shepherd]
        penned = _inside(flock, pen)
        u = np.zeros_like(x)
        flee = flee_nominal(
            flock,
            x[shepherd],
            FLEE_RADIUS * cfg.d_safe,
            FLOCK_SPEED * cfg.u_max,
            0.2,
            SEPARATION * cfg.d_safe,
            COHESION_RANGE * cfg.d_safe,
        )
        settle = go_to_goals(flock, self.goals[~shepherd], cfg.k, 0.5 * cfg.u_max)
        u[~shepherd] = np.where(penned[:, None], settle, flee)  # penned: move in, make room
        loose = flock[~penned]
        if loose.shape[0]:
            targets = shepherd_targets(x[shepherd], loose, self.goal, cfg.d_safe)
            u[shepherd] = go_to_goals(x[shepherd], targets, 2.0 * cfg.k, cfg.u_max)
        return u

    def _filter(self, x: np.ndarray, u_nom: np.ndarray) -> GroupFilterResult:
        """The configured filter, with the speed box inside it or clipped after it."""
        cfg = self.config
        if cfg.limits == "qp":
            return self._filter_with_box(x, u_nom, cfg.u_max)
        result = self._filter_with_box(x, u_nom, math.inf)
        return dataclasses.replace(result, u=np.clip(result.u, -cfg.u_max, cfg.u_max))

    def _filter_with_box(
        self, x: np.ndarray, u_nom: np.ndarray, u_max: float
    ) -> GroupFilterResult:
        cfg = self.config
        common: dict[str, Any] = dict(
            d_safe=cfg.d_safe, alpha=cfg.alpha, u_max=u_max, radius=cfg.radius
        )
        coop = self.cooperative
        if cfg.filter == "centralized":
            return centralized_filter(
                x, u_nom, cooperative=coop, velocity=u_nom, backend=cfg.backend, **common
            )
        if cfg.filter == "robotarium":
            u, solved = robotarium_certificate(
                x, u_nom, safety_radius=cfg.d_safe, gamma=cfg.gamma, magnitude_limit=cfg.u_max
            )
            u[~coop] = u_nom[~coop]
            rows = pairwise_rows(x, neighbour_pairs(x, cfg.radius), cfg.d_safe, cfg.alpha)
            feasible = np.full(self.n_agents, solved) | ~coop
            return GroupFilterResult(u, feasible, rows, np.zeros(len(rows), bool), "cvxopt")
        form: ShareForm = "naive-split" if cfg.filter == "naive-split" else "split"
        return decentralized_filter(
            x, u_nom, form=form, cooperative=coop, velocity=u_nom, **common
        )

    def _pushes(
        self, x: np.ndarray, u_nom: np.ndarray, result: GroupFilterResult
    ) -> tuple[np.ndarray, int]:
        """Deadlock pushes (zero rows for agents that are neither blocked nor escaping) and
        the number of new detections.

        Two parts, both sent through the same filter with the nominal input. A *bias*: while
        the filter changes an agent's input by more than a tenth of its nominal input, the
        agent adds ``push * u_max / 2`` to its side (its right, or a seeded random side), so
        symmetric encounters turn into roundabouts before they jam. An *escape*: an agent the
        monitor finds stalled steps to its side at ``push * u_max`` for one detection window
        (in a jam of many agents a single push is undone by the next step's nominal input).
        """
        cfg = self.config
        push = np.zeros_like(u_nom)
        if cfg.deadlock == "off" or self.roles is not None:
            return push, 0  # a flock has no goals of its own to keep right of: it flees
        distance = np.linalg.norm(self.goals - x, axis=1)
        stuck = self._monitor.update(distance, u_nom, result.u) & self.goal_agents
        stuck &= self.cooperative
        self._escape[stuck] = self._monitor.window
        escaping = self._escape > 0
        self._escape[escaping] -= 1
        change = np.linalg.norm(result.u - u_nom, axis=1)
        blocked = (change > 0.1 * np.linalg.norm(u_nom, axis=1)) & self.goal_agents
        blocked &= self.cooperative & ~escaping
        side = right_hand_push(self.goals - x, cfg.push * cfg.u_max) * self._side[:, None]
        push[escaping] = side[escaping]
        push[blocked] = 0.5 * side[blocked]
        return push, int(stuck.sum())

    def step(self) -> StepRecord:
        """Filter the nominal inputs, apply them for one step and describe the step."""
        cfg = self.config
        x = self.x
        u_nom = self.nominal(x)
        result = self._filter(x, u_nom)
        push, detected = self._pushes(x, u_nom, result)
        if np.any(push != 0.0):
            result = self._filter(x, u_nom + push)
        self.deadlocks_resolved += detected
        record = self._describe(x, u_nom, result, detected)
        self.x = x + cfg.dt * result.u
        self.t += cfg.dt
        self.trail.append(self.x.copy())
        if len(self.trail) > 2 * self.trail_length:
            del self.trail[: self.trail_length]
        self.last = record
        return record

    def final_record(self) -> StepRecord:
        """The current state, with zero inputs (closes a trajectory)."""
        cfg = self.config
        rows = pairwise_rows(self.x, neighbour_pairs(self.x, cfg.radius), cfg.d_safe, cfg.alpha)
        n = self.n_agents
        idle = GroupFilterResult(
            np.zeros((n, 2)), np.ones(n, bool), rows, np.zeros(len(rows), bool), "none"
        )
        return self._describe(self.x, np.zeros((n, 2)), idle, 0)

    def _describe(
        self, x: np.ndarray, u_nom: np.ndarray, result: GroupFilterResult, pushes: int
    ) -> StepRecord:
        cfg = self.config
        rows = result.rows
        tol = 1e-9 * cfg.d_safe**2
        h_agent = np.full(self.n_agents, np.inf)
        np.minimum.at(h_agent, rows.pairs[:, 0], rows.h)
        np.minimum.at(h_agent, rows.pairs[:, 1], rows.h)
        bad = rows.pairs[rows.h < -tol]
        violated = np.zeros(self.n_agents, dtype=bool)
        violated[bad.ravel()] = True
        h_min = float(rows.h.min()) if len(rows) else math.inf
        distance = math.sqrt(h_min + cfg.d_safe**2) if len(rows) else min_pair_distance(x)
        extras: dict[str, Any] = {
            "min_distance": distance,
            "n_violated_pairs": int(bad.shape[0]),
            "n_broken_rows": broken_rows(rows, result.u),
            "n_at_goal": self._count_at_goal(x),
            "n_pushed": pushes,
            "agent_radius": 0.5 * cfg.d_safe,
        }
        if self.roles is not None:
            extras["roles"] = self.roles.copy()
        if self.regions is not None:
            extras["regions"] = self.regions.copy()
        return self.make_group_record(
            x,
            u_nom,
            result.u,
            np.where(np.isfinite(h_agent), h_agent, np.nan),
            violated,
            result.feasible,
            n_active=int(result.active_pairs.sum()),
            deadlock_event=pushes > 0,
            extras=extras,
        )

    def at_goal(self) -> bool:
        """Has every agent with a goal reached it (every flock agent in the pen, shepherding)?"""
        return self._count_at_goal(self.x) >= int(self.goal_agents.sum())

    def _count_at_goal(self, x: np.ndarray) -> int:
        if self.regions is not None and self.roles is not None:
            return int(_inside(x[self.roles == 0], self.regions[0]).sum())
        return int(np.sum(np.linalg.norm(x - self.goals, axis=1) < self.config.goal_tol))

    def readouts(self) -> dict[str, str]:
        """Live values for the window: CBF Lab's Min Distance, statuses, goals reached."""
        last = self.last or self.final_record()
        counts = last.agent_status if last.agent_status is not None else np.zeros(0, int)
        names = {SafetyStatus.NOMINAL: "green", SafetyStatus.MODIFIED: "orange"}
        names |= {SafetyStatus.INFEASIBLE: "purple", SafetyStatus.VIOLATED: "red"}
        shown = " ".join(f"{int(np.sum(counts == s))} {names[s]}" for s in SafetyStatus)
        goal_agents = int(self.goal_agents.sum())
        return {
            "Min Distance": f"{min_pair_distance(self.x):.3f} m (d_safe {self.config.d_safe:g})",
            "agents": f"{self.n_agents} ({self.config.filter})",
            "status": shown,
            # One name in every layout (the explorer shows one readout per name).
            "at goal": f"{self._count_at_goal(self.x)}/{goal_agents}"
            + ("" if self.regions is None else " in the pen"),
            "active pairs": str(last.n_active),
            "deadlock pushes": str(self.deadlocks_resolved),
        }

    # --------------------------------------------------------------------------- metrics

    def warnings(self) -> list[str]:
        """Settings that are valid but undo part of a guarantee, one sentence each.

        Returns
        -------
        list of str
            The class-K gain against the step, a speed cap after the QP, the split that
            assumes nominal neighbours, and several non-cooperative agents.
        """
        cfg = self.config
        out = super().warnings()
        if cfg.limits == "clip":
            out.append(
                "limits=clip caps each input after the QP: the capped inputs may break the "
                "pairwise rows, so no pair is guaranteed to stay safe (kept to show it)"
            )
        if cfg.filter == "naive-split":
            out.append(
                f"filter={cfg.filter}: each agent assumes its neighbours follow their nominal "
                "inputs, so the two halves need not add up to the pairwise condition "
                "(collisions are possible)"
            )
        if cfg.non_cooperative >= 2:
            out.append(
                f"non_cooperative={cfg.non_cooperative}: an agent between two non-cooperative "
                "agents may find its rows conflicting (the guarantee covers one such "
                "neighbour at a time); it then stops and may be hit"
            )
        return out

    def metrics(self, traj: Trajectory) -> dict[str, Any]:
        """The demo's metrics of a run (the CLI's ``--json`` fields).

        Parameters
        ----------
        traj : Trajectory
            A run of this scenario.

        Returns
        -------
        dict
            ``min_distance`` (m), ``violations`` (pair-steps with :math:`h_{ij}` below the
            rounding tolerance), ``infeasible_steps`` (agent-steps), ``qp_infeasible_steps``
            (steps where some agent's QP had no solution, whatever the statuses say),
            ``stopped`` (``"goal"`` or ``"steps"``), ``all_reached``,
            ``time_to_all_goals`` (None if not reached), ``fraction_reached``,
            ``deadlocks_resolved`` (pushes), ``broken_row_steps`` (pair-steps whose CBF row
            the applied inputs break: zero with the box inside the QP, not with
            ``limits="clip"``), ``limits``, ``mean_modification`` and
            ``max_modification`` (per agent-step, m/s), ``max_speed`` (largest input
            component, m/s), ``mean_active_pairs``, ``min_h`` and ``status_counts``
            (agent-steps per status), with ``filter``, ``scenario``, ``n`` and ``d_safe``.
        """
        cfg = self.config
        extras = traj.extras
        status = traj.agent_status if traj.agent_status is not None else np.zeros((1, 1), int)
        goal_agents = int(self.goal_agents.sum())
        done = np.flatnonzero(extras["n_at_goal"] >= goal_agents)
        per_agent = traj.agent_modification[:-1]
        h = traj.h[np.isfinite(traj.h)]
        return {
            "filter": cfg.filter,
            "scenario": cfg.scenario,
            "n": cfg.n,
            "d_safe": cfg.d_safe,
            "min_distance": float(np.min(extras["min_distance"])),
            "violations": int(np.sum(extras["n_violated_pairs"])),
            "infeasible_steps": int(np.sum(status[:-1] == SafetyStatus.INFEASIBLE)),
            "qp_infeasible_steps": int(np.sum(~traj.qp_feasible[:-1])),
            "stopped": traj.stopped,
            "all_reached": bool(done.size),
            "time_to_all_goals": float(traj.t[done[0]]) if done.size else None,
            "fraction_reached": float(extras["n_at_goal"][-1] / max(goal_agents, 1)),
            "deadlocks_resolved": int(np.sum(extras["n_pushed"])),
            "broken_row_steps": int(np.sum(extras["n_broken_rows"][:-1])),
            "limits": cfg.limits,
            "mean_modification": float(per_agent.mean()) if per_agent.size else 0.0,
            "max_modification": float(per_agent.max()) if per_agent.size else 0.0,
            "max_speed": float(np.abs(traj.u[:-1]).max()) if len(traj) > 1 else 0.0,
            "mean_active_pairs": float(np.mean(traj.n_active[:-1])) if len(traj) > 1 else 0.0,
            "min_h": float(h.min()) if h.size else None,
            "status_counts": {s.name.lower(): int(np.sum(status[:-1] == s)) for s in SafetyStatus},
        }
