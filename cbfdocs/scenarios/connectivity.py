r"""Demo 7: a team that stays connected while its members are pulled apart.

Single integrators :math:`\dot x_i = u_i` with nominal inputs :math:`u_i^{nom} = k(g_i -
x_i)` (optionally saturated to norm :math:`u_{\max}`), a communication range :math:`R`,
the smooth weighted Laplacian of :mod:`cbfdocs.connectivity`, and one of its three filters:
the exact matrix CBF (``mcbf``), the scalar :math:`\lambda_2` CBF (``scalar-lambda2``) or
CBF Lab's one-step eigen-gradient correction (``eigen-step``). Every filter also keeps
the pairwise collision barriers :math:`h_{ij} = \|x_i - x_j\|^2 - (2r)^2`.

Two layouts. ``ong2025`` is the example of the matrix CBF authors' public code: five
agents, :math:`R = 1.3` m, a leader (agent 0) pinned to a nominal input that tracks
:math:`g_0(t) = \tfrac12 (1 - \cos(2\pi t / 10))\,(1, -1)` m with its feed-forward term, the
others holding their start positions, :math:`c_\alpha = 3`, :math:`\varepsilon = 0.1`,
:math:`k = 2`, :math:`\Delta t = 0.01` s for 10 s. ``waypoints`` is the free play: ``n``
agents start in a seeded hexagonal cluster and head for seeded waypoints spread far apart,
so that only the filter holds the team together. See :doc:`/theory/connectivity_mcbf`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..connectivity import FILTER_FUNCTIONS, FILTERS, ConnectivityResult, laplacian, state_rows
from ..errors import InvalidParameterError, check_finite_array
from ..multiagent import go_to_goals, min_pair_distance
from ..params import POSITIVE, Interval, check_settings, document_fields, setting
from ..sim import StepRecord, Trajectory
from ..status import SafetyStatus
from .base import AgentGroup, check_agents_apart

__all__ = [
    "ONG2025_PRESET",
    "ONG2025_STARTS",
    "SCENARIOS",
    "ConnectivityConfig",
    "ConnectivityScenario",
    "hexagonal_cluster",
    "input_jumps",
    "multiplicity_instants",
]

SCENARIOS = ("waypoints", "ong2025")
LEADER_RULES = ("pinned", "free")
#: Start positions of the authors' example (m).
ONG2025_STARTS = ((0.0, 0.0), (-0.707, 0.707), (0.707, 0.707), (-0.707, -0.707), (0.607, -0.707))
#: The authors' example, with their gains: the collision row of their code,
#: :math:`(x_i - x_j)^\top(u_i - u_j) + h_{ij} \ge 0`, is :math:`\dot h + 2 h \ge 0`.
ONG2025_PRESET: dict[str, Any] = {
    "scenario": "ong2025",
    "n": 5,
    "R": 1.3,
    "r_collision": 0.25,
    "eps": 0.1,
    "c_alpha": 3.0,
    "alpha_collision": 2.0,
    "delta": 0.0,
    "k": 2.0,
    "dt": 0.01,
    "leader": "pinned",
    "u_max": None,
}
#: Spacing of the start cluster, as a multiple of 2r.
CLUSTER_SPACING = 1.15
#: Gap :math:`\lambda_3 - \lambda_2` below which the two count as met.
MEETING_GAP = 1e-3
#: Largest input component of a settled team (m/s): a free-play run stops there.
SETTLED_SPEED = 1e-3
#: Rounding tolerance on :math:`\lambda_2 - \varepsilon`.
LAMBDA_TOL = 1e-9


@document_fields
@dataclass(frozen=True)
class ConnectivityConfig:
    """Parameters of demo 7; the defaults are the gallery page's free-play defaults.

    Every field can be set from the command line with ``--set KEY=VALUE``;
    :data:`ONG2025_PRESET` is the authors' example.
    """

    scenario: str = setting(
        "waypoints",
        "choice",
        "layout: spread waypoints, or the authors' example",
        choices=SCENARIOS,
    )
    #: ``--set scenario=ong2025`` brings the authors' settings (an explicit ``--set`` wins).
    PRESETS: ClassVar[dict[tuple[str, Any], dict[str, Any]]] = {
        ("scenario", "ong2025"): {k: v for k, v in ONG2025_PRESET.items() if k != "scenario"}
    }
    n: int = setting(6, "int", "number of agents N >= 2 (ong2025: 5)", valid=(2, 50))
    R: float = setting(1.3, "float", "communication range R > 0 (m)", valid=POSITIVE)
    eps: float = setting(
        0.1, "float", "connectivity margin eps > 0: keep lambda_2 >= eps", valid=POSITIVE
    )
    c_alpha: float = setting(
        3.0, "float", "class-K gain c_alpha > 0 of the matrix barrier (1/s)", valid=POSITIVE
    )
    delta: float = setting(
        0.01,
        "float",
        "LMI margin delta >= 0 (dH/dt + c_alpha H >= delta I; the authors' code: 0)",
        valid=Interval(0.0),
    )
    r_collision: float = setting(
        0.25, "float", "collision radius r > 0: agents keep 2r apart (m)", valid=POSITIVE
    )
    alpha_collision: float = setting(
        2.0, "float", "class-K gain of the collision barriers > 0 (1/s)", valid=POSITIVE
    )
    k: float = setting(2.0, "float", "nominal gain k > 0 (1/s)", valid=POSITIVE)
    u_max: float | None = setting(
        1.0, "float_or_off", "nominal speed limit > 0, or off (m/s)", valid=POSITIVE
    )
    dt: float = setting(0.01, "float", "time step in (0, 0.1] (s)", valid=Interval(0, 0.1, True))
    duration: float | None = setting(
        None,
        "float_or_off",
        "run length > 0 (s), or off: the layout's (ong2025 10 s, waypoints 3 s)",
        valid=POSITIVE,
    )
    filter: str = setting(
        "mcbf",
        "choice",
        "filter: exact matrix CBF, scalar lambda_2 CBF, or CBF Lab's eigen-step",
        choices=FILTERS,
    )
    leader: str = setting(
        "pinned",
        "choice",
        "agent 0 keeps its nominal input (pinned) or is filtered",
        choices=LEADER_RULES,
    )
    seed: int = setting(0, "int", "random seed (start jitter, waypoints)", valid=(0, None))
    starts: tuple[tuple[float, float], ...] = setting(
        (), "points", "start positions x,y;... (m); empty: the layout's"
    )

    def __post_init__(self) -> None:
        check_settings(self)
        if self.scenario == "ong2025" and self.n != len(ONG2025_STARTS):
            raise InvalidParameterError(
                f"n={self.n} is out of range with scenario='ong2025': the authors' example "
                f"has {len(ONG2025_STARTS)} agents"
            )
        if self.eps >= self.n:
            raise InvalidParameterError(
                f"eps={self.eps:g} is out of range: must be < n={self.n} (lambda_2 of "
                f"{self.n} agents this far apart cannot reach it)"
            )
        if self.d_safe >= self.R:
            raise InvalidParameterError(
                f"r_collision={self.r_collision:g} is out of range: 2r must be < R={self.R:g} m"
            )
        if self.starts:
            if len(self.starts) != self.n:
                raise InvalidParameterError(
                    f"starts has {len(self.starts)} points but n={self.n}: give one per agent"
                )
            check_agents_apart(self.starts, self.d_safe)
            check_connected(np.asarray(self.starts, dtype=float), self.R, self.eps, "starts")

    @property
    def d_safe(self) -> float:
        """Distance the agents keep, :math:`2r` (m)."""
        return 2.0 * self.r_collision

    @property
    def goal_tol(self) -> float:
        """0: no agent ever counts as arrived, so videos and the explorer keep every row
        while agents move (the authors' followers start at their waypoints)."""
        return 0.0

    @property
    def run_length(self) -> float:
        """The run's length (s): ``duration``, or the layout's."""
        if self.duration is not None:
            return self.duration
        return 10.0 if self.scenario == "ong2025" else 3.0


def check_connected(x: np.ndarray, R: float, eps: float, name: str) -> float:
    """Raise unless the team at ``x`` is connected with margin: :math:`\\lambda_2 \\ge
    \\varepsilon`.

    Parameters
    ----------
    x : numpy.ndarray, shape (N, 2)
        Positions (m).
    R : float
        Communication range (m).
    eps : float
        Margin.
    name : str
        Setting named in the message.

    Returns
    -------
    float
        :math:`\\lambda_2(L(x))`.

    Raises
    ------
    InvalidParameterError
        With the value of :math:`\\lambda_2`.
    """
    lam2 = float(np.linalg.eigvalsh(laplacian(x, R))[1])
    if lam2 < eps:
        word = "disconnected" if lam2 <= 1e-12 else "connected with too small a margin"
        raise InvalidParameterError(
            f"{name}: the team starts {word}: lambda_2 = {lam2:.4g} < eps = {eps:g} "
            f"(move the agents closer, raise R or lower eps)"
        )
    return lam2


def hexagonal_cluster(n: int, spacing: float) -> np.ndarray:
    """The ``n`` points of a triangular lattice nearest its origin (the first at the origin).

    Parameters
    ----------
    n : int
        Number of points.
    spacing : float
        Lattice spacing (m).

    Returns
    -------
    numpy.ndarray, shape (n, 2)
        The points, nearest first.
    """
    reach = math.ceil(math.sqrt(n)) + 2
    i, j = np.meshgrid(np.arange(-reach, reach + 1), np.arange(-reach, reach + 1))
    pts = spacing * np.column_stack([(i + 0.5 * j).ravel(), (j * math.sqrt(3) / 2).ravel()])
    distance = np.round(np.linalg.norm(pts, axis=1), 9)
    order = np.lexsort((np.arctan2(pts[:, 1], pts[:, 0]), distance))
    return pts[order[:n]]


def input_jumps(traj: Trajectory) -> np.ndarray:
    """:math:`\\|u(t + \\Delta t) - u(t)\\|` of the stacked input, one per pair of steps.

    Parameters
    ----------
    traj : Trajectory
        A run of this scenario.

    Returns
    -------
    numpy.ndarray, shape (T - 1,)
        Norms of the input's changes (m/s); the final row (no input) is left out.
    """
    u = traj.u[:-1].reshape(len(traj) - 1, -1)
    return np.linalg.norm(np.diff(u, axis=0), axis=1)


def multiplicity_instants(t: np.ndarray, gap: np.ndarray, tol: float = MEETING_GAP) -> np.ndarray:
    """Times where :math:`\\lambda_3 - \\lambda_2` has a local minimum below ``tol``.

    Parameters
    ----------
    t : numpy.ndarray, shape (T,)
        Times (s).
    gap : numpy.ndarray, shape (T,)
        :math:`\\lambda_3 - \\lambda_2` at those times.
    tol : float, optional
        Largest gap that counts as a meeting.

    Returns
    -------
    numpy.ndarray
        The times, one per meeting (a run of equal minima counts once, at its start).
    """
    g = np.asarray(gap, dtype=float)
    if g.size < 2:
        return np.asarray(t)[g < tol] if g.size else np.zeros(0)
    left = np.concatenate([[np.inf], g[:-1]])
    right = np.concatenate([g[1:], [np.inf]])
    minimum = (g < tol) & (g < left) & (g <= right)
    return np.asarray(t)[minimum]


class ConnectivityScenario(AgentGroup):
    """N agents that keep their network connected and apart while heading for waypoints.

    Parameters
    ----------
    config : ConnectivityConfig, optional
        Parameters (default: the page's defaults).
    """

    name = "connectivity"
    class_k_gains = ("c_alpha", "alpha_collision")
    window_hint = "click: move the leader's waypoint · drag: move an agent"

    def __init__(self, config: ConnectivityConfig | None = None) -> None:
        self.config = config or ConnectivityConfig()
        self.reset()

    @property
    def dt(self) -> float:
        """Step length (s)."""
        return float(self.config.dt)

    # ---------------------------------------------------------------------- layout

    def _layout(self) -> tuple[np.ndarray, np.ndarray]:
        cfg = self.config
        if cfg.starts:
            starts = np.asarray(cfg.starts, dtype=float)
        elif cfg.scenario == "ong2025":
            starts = np.asarray(ONG2025_STARTS, dtype=float)
        else:
            rng = np.random.default_rng([cfg.seed, 7])
            spacing = CLUSTER_SPACING * cfg.d_safe
            jitter = 0.06 * cfg.d_safe
            starts = hexagonal_cluster(cfg.n, spacing) + rng.uniform(-jitter, jitter, (cfg.n, 2))
        if cfg.scenario == "ong2025":
            return starts, starts.copy()
        rng = np.random.default_rng([cfg.seed, 8])
        reach = cfg.R * (1.0 + math.sqrt(cfg.n))
        angle = rng.uniform(0.0, 2 * math.pi, cfg.n)
        radius = reach * np.sqrt(rng.uniform(0.25, 1.0, cfg.n))
        goals = starts.mean(axis=0) + radius[:, None] * np.column_stack(
            [np.cos(angle), np.sin(angle)]
        )
        return starts, goals

    def reset(self) -> None:
        """Back to the layout's start; the start is checked for connectivity."""
        cfg = self.config
        starts, goals = self._layout()
        check_agents_apart(starts, cfg.d_safe)
        check_connected(starts, cfg.R, cfg.eps, "starts" if cfg.starts else "the start layout")
        self.x = starts
        self.goals = goals
        self.goal = goals[0].copy()
        self.obstacles = self._no_obstacles()
        self.t = 0.0
        self.trail = [self.x.copy()]
        self.last: StepRecord | None = None
        self.scripted = cfg.scenario == "ong2025"
        self.step_seconds: list[float] = []

    @staticmethod
    def _no_obstacles() -> Any:
        from ..barriers import CircleObstacles

        return CircleObstacles(np.zeros((0, 2)), np.zeros(0))

    @property
    def pinned(self) -> list[int]:
        """Agents whose input stays nominal (the leader, agent 0, when pinned)."""
        return [0] if self.config.leader == "pinned" else []

    def set_goal(self, goal: Any) -> None:
        """Move the leader's waypoint (agent 0); in ``ong2025`` it stops the scripted path.

        Parameters
        ----------
        goal : array_like, shape (2,)
            New waypoint (m).
        """
        point = check_finite_array("goal", goal, (2,))
        self.goals = self.goals.copy()
        self.goals[0] = point
        self.goal = point.copy()
        self.scripted = False

    def set_params(self, **changes: Any) -> None:
        """Change parameters while running, validated like the configuration.

        A new ``scenario``, ``n``, ``seed`` or ``starts`` starts the new layout; other
        changes keep the agents where they are (a state that breaks the new margin is a
        status, not an error).

        Parameters
        ----------
        **changes
            Field names of the configuration and their new values.
        """
        previous = self.config
        self.config = dataclasses.replace(previous, **changes)
        if {"scenario", "n", "seed", "starts"} & changes.keys():
            try:
                self.reset()
            except InvalidParameterError:
                self.config = previous  # a refused layout leaves the running one as it was
                raise

    # ---------------------------------------------------------------------- control

    def leader_path(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The authors' leader waypoint :math:`g_0(t)` and its velocity.

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        tuple of numpy.ndarray
            Waypoint (m) and its derivative (m/s).
        """
        period = 10.0
        direction = np.array([1.0, -1.0])
        phase = 2 * math.pi * t / period
        point = 0.5 * (1 - math.cos(phase)) * direction
        velocity = 0.5 * (2 * math.pi / period) * math.sin(phase) * direction
        return point, velocity

    def nominal(self, x: np.ndarray) -> np.ndarray:
        """Nominal inputs :math:`k(g_i - x_i)`; the scripted leader adds its feed-forward.

        Parameters
        ----------
        x : numpy.ndarray, shape (N, 2)
            Positions (m).

        Returns
        -------
        numpy.ndarray, shape (N, 2)
            Nominal inputs (m/s).
        """
        cfg = self.config
        feed = np.zeros(2)
        if self.scripted:
            # as in the authors' code, the waypoint of the step's end time
            self.goals[0], feed = self.leader_path(self.t + cfg.dt)
            self.goal = self.goals[0].copy()
        limit = math.inf if cfg.u_max is None else cfg.u_max
        u = go_to_goals(x, self.goals, cfg.k, limit)
        u[0] += feed
        return u

    def filter_inputs(self, x: np.ndarray, u_nom: np.ndarray) -> ConnectivityResult:
        """The configured filter at ``x``.

        Parameters
        ----------
        x, u_nom : numpy.ndarray, shape (N, 2)
            Positions (m) and nominal inputs (m/s).

        Returns
        -------
        ConnectivityResult
            Its inputs and diagnostics.
        """
        cfg = self.config
        return FILTER_FUNCTIONS[cfg.filter](
            x,
            u_nom,
            R=cfg.R,
            eps=cfg.eps,
            c_alpha=cfg.c_alpha,
            d_safe=cfg.d_safe,
            alpha=cfg.alpha_collision,
            delta=cfg.delta,
            pinned=self.pinned,
        )

    def step(self) -> StepRecord:
        """Filter the nominal inputs, apply them for one step and describe the step."""
        cfg = self.config
        x = self.x
        u_nom = self.nominal(x)
        start = time.perf_counter()
        result = self.filter_inputs(x, u_nom)
        self.step_seconds.append(time.perf_counter() - start)
        record = self._describe(x, u_nom, result)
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
        rows = state_rows(self.x, R=cfg.R, eps=cfg.eps, d_safe=cfg.d_safe, alpha=1.0)
        n = self.n_agents
        idle = ConnectivityResult(np.zeros((n, 2)), True, math.nan, math.nan, rows, "none")
        return self._describe(self.x, np.zeros((n, 2)), idle)

    def _describe(
        self, x: np.ndarray, u_nom: np.ndarray, result: ConnectivityResult
    ) -> StepRecord:
        cfg = self.config
        rows = result.rows
        n = self.n_agents
        pairs = rows.pairs
        tol = 1e-9 * cfg.d_safe**2
        h_agent = np.full(n, np.inf)
        np.minimum.at(h_agent, pairs.pairs[:, 0], pairs.h)
        np.minimum.at(h_agent, pairs.pairs[:, 1], pairs.h)
        bad = pairs.pairs[pairs.h < -tol]
        disconnected = rows.lambda2 < cfg.eps - LAMBDA_TOL
        violated = np.full(n, disconnected)
        violated[bad.ravel()] = True
        spectrum = np.full(3, np.nan)
        shown = rows.eigenvalues[1:4]
        spectrum[: shown.size] = shown
        extras: dict[str, Any] = {
            "lambda": spectrum,
            "min_distance": min_pair_distance(x),
            "n_collisions": int(bad.shape[0]),
            "disconnected": bool(disconnected),
            "n_edges": int(np.count_nonzero(np.triu(rows.L, k=1))),
            "lmi_min_eigenvalue": float(result.lmi_min_eigenvalue),
            "collision_slack": float(result.collision_slack),
            "agent_radius": cfg.r_collision,
            "R": cfg.R,
            "eps": cfg.eps,
        }
        return self.make_group_record(
            x,
            u_nom,
            result.u,
            np.where(np.isfinite(h_agent), h_agent, np.nan),
            violated,
            np.full(n, result.feasible),
            n_active=0,
            extras=extras,
        )

    def at_goal(self) -> bool:
        """Has the run reached its length, or (waypoints) has the team settled?

        A team pulled apart settles where the filter balances the waypoints' pull: every
        input below 1e-3 m/s. The authors' example runs its full length.
        """
        cfg = self.config
        if self.t >= cfg.run_length - 0.5 * cfg.dt:
            return True
        if cfg.scenario == "ong2025" or self.last is None:
            return False
        return bool(np.abs(self.last.u).max() < SETTLED_SPEED)

    def readouts(self) -> dict[str, str]:
        """Live values for the window: lambda_2, edges, distance, statuses."""
        cfg = self.config
        last = self.last or self.final_record()
        lam = np.linalg.eigvalsh(laplacian(self.x, cfg.R))
        counts = last.agent_status if last.agent_status is not None else np.zeros(0, int)
        names = {SafetyStatus.NOMINAL: "green", SafetyStatus.MODIFIED: "orange"}
        names |= {SafetyStatus.INFEASIBLE: "purple", SafetyStatus.VIOLATED: "red"}
        shown = " ".join(f"{int(np.sum(counts == s))} {names[s]}" for s in SafetyStatus)
        edges = int(np.count_nonzero(np.triu(laplacian(self.x, cfg.R), k=1)))
        return {
            "lambda_2": f"{lam[1]:.4f} (eps {cfg.eps:g})",
            "lambda_3": f"{lam[2]:.4f}" if lam.size > 2 else "-",
            "edges": str(edges),
            "Min Distance": f"{min_pair_distance(self.x):.3f} m (2r {cfg.d_safe:g})",
            "filter": cfg.filter,
            "status": shown,
        }

    def window_overlay(self, ax: Any, xlim: tuple[float, float], ylim: tuple[float, float]) -> Any:
        """The graph drawn over the window's scene: edges by weight, the range disc, lambda_2.

        Parameters
        ----------
        ax : matplotlib.axes.Axes
            The scene's axes.
        xlim, ylim : tuple of float
            View limits (m).

        Returns
        -------
        NetworkOverlay
            Updated by the window with ``show_scenario(self)``.
        """
        from ..viz.network import NetworkOverlay

        return NetworkOverlay(ax)

    def animation(self, traj: Trajectory, **options: Any) -> Any:
        """The run as an mp4-ready animation with the graph drawn (as in the window).

        Parameters
        ----------
        traj : Trajectory
            A run of this scenario.
        **options
            Passed to :func:`cbfdocs.viz.animate` (``title``, ``max_frames``, ...).

        Returns
        -------
        matplotlib.animation.FuncAnimation
            The animation.
        """
        from ..viz import animate
        from ..viz.network import network_overlay

        options.setdefault("goal_tol", self.config.goal_tol)
        return animate(traj, overlay=network_overlay(traj), **options)

    # ---------------------------------------------------------------------- metrics

    def warnings(self) -> list[str]:
        """Settings that are valid but undo part of a guarantee, one sentence each.

        Returns
        -------
        list of str
            The class-K gains against the step, and an LMI without margin.
        """
        cfg = self.config
        out = super().warnings()
        if cfg.delta == 0.0:
            out.append(
                "delta=0: the LMI dH/dt + c_alpha H >= 0 keeps no margin for stepping a "
                "continuous-time condition, so lambda_2 may dip below eps between samples "
                "(about 1e-4 here; delta > 0 removes it)"
            )
        return out

    def _stop_reason(self, traj: Trajectory) -> str:
        """``"duration"`` (the run's length), ``"settled"`` (a team at rest) or ``"steps"``."""
        if traj.stopped != "goal":
            return traj.stopped
        cfg = self.config
        return "duration" if traj.t[-1] >= cfg.run_length - 0.5 * cfg.dt else "settled"

    def metrics(self, traj: Trajectory) -> dict[str, Any]:
        """The demo's metrics of a run (the CLI's ``--json`` fields).

        Parameters
        ----------
        traj : Trajectory
            A run of this scenario.

        Returns
        -------
        dict
            ``min_lambda2``; ``connectivity_violations`` (states with :math:`\\lambda_2 <
            \\varepsilon` beyond the rounding tolerance 1e-9); ``min_distance`` (m) and
            ``collision_violations`` (pair-states with :math:`h_{ij}` below its
            tolerance); ``max_input_jump`` and ``input_total_variation``
            (:math:`\\max` and sum of :math:`\\|u(t+\\Delta t) - u(t)\\|`, m/s);
            ``infeasible_steps``; ``lmi_violated_steps`` (applied inputs that break the
            matrix CBF condition by more than 1e-7 of its scale, the eigen-step's failure);
            ``lambda_meetings`` (times where :math:`\\lambda_3 - \\lambda_2 <` 1e-3, s);
            ``min_edges``; ``stopped``; with ``filter``, ``scenario``, ``n``, ``R``,
            ``eps`` and ``c_alpha``.
        """
        cfg = self.config
        extras = traj.extras
        lam = np.asarray(extras["lambda"], dtype=float)
        lam2 = lam[:, 0]
        jumps = input_jumps(traj) if len(traj) > 2 else np.zeros(0)
        lmi = np.asarray(extras["lmi_min_eigenvalue"], dtype=float)[:-1]
        scale = cfg.c_alpha * (np.abs(lam).max() + cfg.n + cfg.eps)
        gap = lam[:, 1] - lam[:, 0] if lam.shape[1] > 1 else np.full(len(traj), np.inf)
        meetings = multiplicity_instants(traj.t, gap)
        return {
            "filter": cfg.filter,
            "scenario": cfg.scenario,
            "n": cfg.n,
            "R": cfg.R,
            "eps": cfg.eps,
            "c_alpha": cfg.c_alpha,
            "min_lambda2": float(lam2.min()),
            "connectivity_violations": int(np.sum(lam2 < cfg.eps - LAMBDA_TOL)),
            "min_distance": float(np.min(extras["min_distance"])),
            "collision_violations": int(np.sum(extras["n_collisions"])),
            "max_input_jump": float(jumps.max()) if jumps.size else 0.0,
            "input_total_variation": float(jumps.sum()),
            "infeasible_steps": int(np.sum(~traj.qp_feasible[:-1])),
            "lmi_violated_steps": int(np.sum(lmi < -1e-7 * scale)),
            "lambda_meetings": [round(float(v), 6) for v in meetings],
            "min_edges": int(np.min(extras["n_edges"])),
            "stopped": self._stop_reason(traj),
        }
