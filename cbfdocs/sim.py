"""One fixed-step simulation loop and the columnar trajectory it records.

Every demo, the gallery, the CLI and the tests run scenarios through :func:`simulate`, so a
number on a page and the number a test checks come from the same loop.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from .errors import InvalidParameterError, shown
from .status import SafetyStatus

__all__ = [
    "ProgressLine",
    "Scenario",
    "StepRecord",
    "Trajectory",
    "common_metrics",
    "simulate",
    "surface_distances",
]


@dataclass(frozen=True)
class StepRecord:
    """What happened in one step, evaluated at the state *before* the step.

    Attributes
    ----------
    t : float
        Time at the start of the step.
    x : numpy.ndarray
        State.
    u_nom, u : numpy.ndarray
        Nominal and applied input.
    h : numpy.ndarray
        Barrier values at ``x`` (``>= 0`` is safe).
    h_tol : numpy.ndarray
        Per-barrier rounding tolerance: ``h < -h_tol`` is a violation.
    status : SafetyStatus
        Status of the step.
    goal : numpy.ndarray
        Goal position.
    obstacles : numpy.ndarray, shape (m, 4)
        Rows ``(cx, cy, radius, safe_radius)``.
    deadlock_event : bool
        Whether a deadlock perturbation was applied in this step.
    delta : float
        QP slack used.
    n_active : int
        Number of active constraints of the safety QP.
    qp_feasible : bool
        Whether the safety QP had a solution (False also when the state was already unsafe,
        which the status shows as violated rather than infeasible).
    extras : dict
        Demo-specific values (arrays or floats), stacked into the trajectory's ``extras``.
    agent_status : numpy.ndarray or None
        For ``N`` agents (then ``x``, ``u_nom``, ``u`` and ``goal`` have shape ``(N, 2)``):
        each agent's :class:`~cbfdocs.status.SafetyStatus` value, shape ``(N,)``; ``status``
        is the worst.
    """

    t: float
    x: np.ndarray
    u_nom: np.ndarray
    u: np.ndarray
    h: np.ndarray
    h_tol: np.ndarray
    status: SafetyStatus
    goal: np.ndarray
    obstacles: np.ndarray
    deadlock_event: bool = False
    delta: float = 0.0
    n_active: int = 0
    qp_feasible: bool = True
    extras: dict[str, Any] = field(default_factory=dict)
    agent_status: np.ndarray | None = None


class Scenario(Protocol):
    """What :func:`simulate` needs from a demo."""

    @property
    def dt(self) -> float:
        """Step length in seconds."""
        ...

    def reset(self) -> None:
        """Return to the initial state."""
        ...

    def step(self) -> StepRecord:
        """Advance one step and describe it."""
        ...

    def final_record(self) -> StepRecord:
        """Describe the current state without advancing (its inputs are zero)."""
        ...


@dataclass(frozen=True)
class Trajectory:
    """A recorded run, one row per step plus the final state (columnar arrays).

    Barrier arrays are padded with NaN if the number of obstacles changed during the run.

    Attributes
    ----------
    t, x, u_nom, u, h, h_tol, status, goal, obstacles, deadlock_event, delta, n_active
    qp_feasible
        Stacked :class:`StepRecord` fields; ``t`` has shape ``(T + 1,)``.
    dt : float
        Step length.
    extras : dict of numpy.ndarray
        Stacked demo-specific values.
    stopped : str
        Why the run ended: ``"steps"`` (it used every step it was given) or ``"goal"``
        (the stopping condition of :func:`simulate` held).
    agent_status : numpy.ndarray or None
        For ``N`` agents: per-agent status, shape ``(T + 1, N)`` (``x`` is then
        ``(T + 1, N, 2)``); None for one robot.
    """

    t: np.ndarray
    x: np.ndarray
    u_nom: np.ndarray
    u: np.ndarray
    h: np.ndarray
    h_tol: np.ndarray
    status: np.ndarray
    goal: np.ndarray
    obstacles: np.ndarray
    deadlock_event: np.ndarray
    delta: np.ndarray
    n_active: np.ndarray
    qp_feasible: np.ndarray
    dt: float
    extras: dict[str, np.ndarray]
    stopped: str = "steps"
    agent_status: np.ndarray | None = None

    @classmethod
    def from_records(
        cls, records: list[StepRecord], dt: float, stopped: str = "steps"
    ) -> Trajectory:
        """Stack step records into columns."""
        width = max((r.h.shape[0] for r in records), default=0)

        def padded(values: list[np.ndarray], fill: float) -> np.ndarray:
            out = np.full((len(values), width, *values[0].shape[1:]), fill)
            for k, v in enumerate(values):
                out[k, : v.shape[0]] = v
            return out

        extras = {key: np.asarray([r.extras[key] for r in records]) for key in records[0].extras}
        return cls(
            # times to the nanosecond: a clock summed step by step gathers float noise
            # (10.250000000000002 s), which reports and pages would print
            t=np.round(np.array([r.t for r in records]), 9),
            x=np.array([r.x for r in records]),
            u_nom=np.array([r.u_nom for r in records]),
            u=np.array([r.u for r in records]),
            h=padded([r.h for r in records], np.nan),
            h_tol=padded([r.h_tol for r in records], 0.0),
            status=np.array([int(r.status) for r in records], dtype=int),
            goal=np.array([r.goal for r in records]),
            obstacles=padded([r.obstacles for r in records], np.nan),
            deadlock_event=np.array([r.deadlock_event for r in records], dtype=bool),
            delta=np.array([r.delta for r in records]),
            n_active=np.array([r.n_active for r in records], dtype=int),
            qp_feasible=np.array([r.qp_feasible for r in records], dtype=bool),
            dt=dt,
            extras=extras,
            stopped=stopped,
            agent_status=_stack_agent_status(records),
        )

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def min_h(self) -> np.ndarray:
        """Smallest barrier value at each recorded state, shape ``(T + 1,)``."""
        return np.nanmin(self.h, axis=1, initial=np.inf)

    @property
    def modification(self) -> np.ndarray:
        """Control modification :math:`\\|u - u_{nom}\\|` per step."""
        if self.u.ndim == 3:  # N agents: the norm of the stacked input
            return np.sqrt(np.sum((self.u - self.u_nom) ** 2, axis=(1, 2)))
        return np.linalg.norm(self.u - self.u_nom, axis=1)

    @property
    def n_agents(self) -> int:
        """Number of agents (1 for a single robot)."""
        return int(self.x.shape[1]) if self.x.ndim == 3 else 1

    @property
    def agent_modification(self) -> np.ndarray:
        """Per-agent modification :math:`\\|u_i - u_i^{nom}\\|`, shape ``(T + 1, N)``."""
        if self.u.ndim != 3:
            return self.modification[:, None]
        return np.linalg.norm(self.u - self.u_nom, axis=2)


def _stack_agent_status(records: list[StepRecord]) -> np.ndarray | None:
    """Per-agent statuses of N-agent records, stacked; None for one robot."""
    if records[0].agent_status is None:
        return None
    return np.array([r.agent_status for r in records], dtype=int)


def simulate(
    scenario: Scenario,
    steps: int,
    *,
    reset: bool = True,
    until: Callable[[], bool] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Trajectory:
    """Run up to ``steps`` steps of ``scenario`` and record them, plus the final state.

    Parameters
    ----------
    scenario : Scenario
        The demo to run.
    steps : int
        Largest number of steps (>= 1).
    reset : bool, optional
        Reset the scenario first.
    until : callable, optional
        Checked after every step; the run stops as soon as it returns True (for example
        ``scenario.at_goal``), and the trajectory's ``stopped`` says ``"goal"``.
    progress : callable, optional
        Called after every step with the steps done and ``steps`` (the CLI's progress line,
        :class:`ProgressLine`).

    Returns
    -------
    Trajectory
        One row per step taken and one for the final state.

    Examples
    --------
    >>> from cbfdocs.scenarios.point_robot import PointRobot
    >>> from cbfdocs.sim import simulate
    >>> robot = PointRobot()
    >>> traj = simulate(robot, 3000, until=robot.at_goal)
    >>> traj.stopped, len(traj) < 3001, bool(traj.min_h.min() >= 0)
    ('goal', True, True)
    """
    if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 1:
        raise InvalidParameterError(
            f"steps={shown(steps)} is out of range: must be an integer >= 1"
        )
    if reset:
        scenario.reset()
    records = []
    stopped = "steps"
    for done in range(1, int(steps) + 1):
        records.append(scenario.step())
        if progress is not None:
            progress(done, int(steps))
        if until is not None and until():
            stopped = "goal"
            break
    records.append(scenario.final_record())
    return Trajectory.from_records(records, scenario.dt, stopped)


class ProgressLine:
    """Progress of a long run on standard error: silent for ``after`` seconds, then a line
    every ``every`` seconds with the step, the time so far and an estimate of the rest.

    Parameters
    ----------
    after : float, optional
        Seconds of silence first (a short run prints nothing).
    every : float, optional
        Seconds between lines.
    clock : callable, optional
        Seconds, monotonic (default ``time.monotonic``; tests pass their own).
    write : callable, optional
        Where a line goes (default: standard error).

    Examples
    --------
    >>> ticks = iter(range(0, 100, 3))
    >>> lines = []
    >>> line = ProgressLine(after=5.0, every=5.0, clock=lambda: next(ticks), write=lines.append)
    >>> for k in range(1, 6):
    ...     line(k, 20)
    >>> for text in lines:
    ...     print(text)
    cbfdocs: step 2 of at most 20, 6 s so far, about 54 s to the limit
    cbfdocs: step 4 of at most 20, 12 s so far, about 48 s to the limit
    """

    def __init__(
        self,
        after: float = 5.0,
        every: float = 10.0,
        clock: Callable[[], float] | None = None,
        write: Callable[[str], Any] | None = None,
    ) -> None:
        import time

        self._clock = clock or time.monotonic
        self._write = write or _to_stderr
        self._start = self._clock()
        self._next = self._start + after
        self._every = every

    def __call__(self, done: int, total: int) -> None:
        """Report step ``done`` of at most ``total`` if a line is due."""
        now = self._clock()
        if now < self._next:
            return
        self._next = now + self._every
        spent = now - self._start
        left = spent * (total - done) / max(done, 1)
        self._write(
            f"cbfdocs: step {done} of at most {total}, {spent:.0f} s so far, "
            f"about {left:.0f} s to the limit"
        )


def _to_stderr(line: str) -> None:
    import sys

    print(line, file=sys.stderr, flush=True)


def common_metrics(traj: Trajectory, goal_tol: float) -> dict[str, Any]:
    """The metrics every single-robot demo reports (the CLI's ``--json`` fields).

    Parameters
    ----------
    traj : Trajectory
        A recorded run.
    goal_tol : float
        Distance to the goal that counts as reached.

    Returns
    -------
    dict
        ``min_h`` (None without obstacles), ``violations`` (steps with a barrier below its
        rounding tolerance), ``infeasible_steps`` (steps with the infeasible status),
        ``qp_infeasible_steps`` (every step whose safety QP had no solution, including those
        whose status is violated), ``reached_goal``, ``time_to_goal`` (None if not reached),
        ``stopped`` (``"goal"`` or ``"steps"``), ``max_modification``, ``mean_modification``,
        ``deadlocks_resolved``, ``path_length``, ``min_surface_distance`` (closest approach of
        the robot's centre to an obstacle's surface, m; None without obstacles),
        ``surface_distance_per_obstacle`` (the same per obstacle that existed, in order),
        ``max_active_constraints``, ``mean_active_constraints`` and ``status_counts`` (steps
        per safety status).

    Examples
    --------
    >>> from cbfdocs.scenarios.point_robot import PointRobot
    >>> from cbfdocs.sim import common_metrics, simulate
    >>> metrics = common_metrics(simulate(PointRobot(), 400), goal_tol=0.05)
    >>> metrics["violations"], metrics["reached_goal"], metrics["stopped"]
    (0, True, 'steps')
    """
    violated = np.any(traj.h < -traj.h_tol, axis=1)
    dist = np.linalg.norm(traj.x[:, :2] - traj.goal, axis=1)
    reached = np.flatnonzero(dist < goal_tol)
    steps = traj.modification[:-1]
    surface = surface_distances(traj)
    seen = np.isfinite(surface).any(axis=0)  # obstacles that existed at some recorded state
    per_obstacle = np.nanmin(surface[:, seen], axis=0) if seen.any() else np.zeros(0)
    active = traj.n_active[:-1]
    return {
        "min_h": float(np.nanmin(traj.h)) if traj.h.size else None,
        "violations": int(violated.sum()),
        "infeasible_steps": int(np.sum(traj.status == SafetyStatus.INFEASIBLE)),
        "qp_infeasible_steps": int(np.sum(~traj.qp_feasible[:-1])),
        "reached_goal": bool(reached.size),
        "time_to_goal": float(traj.t[reached[0]]) if reached.size else None,
        "stopped": traj.stopped,
        "max_modification": float(steps.max()) if steps.size else 0.0,
        "mean_modification": float(steps.mean()) if steps.size else 0.0,
        "deadlocks_resolved": int(traj.deadlock_event.sum()),
        "path_length": float(np.linalg.norm(np.diff(traj.x[:, :2], axis=0), axis=1).sum()),
        "min_surface_distance": float(per_obstacle.min()) if per_obstacle.size else None,
        "surface_distance_per_obstacle": [float(d) for d in per_obstacle],
        "max_active_constraints": int(active.max()) if active.size else 0,
        "mean_active_constraints": float(active.mean()) if active.size else 0.0,
        "status_counts": {s.name.lower(): int(np.sum(traj.status == s)) for s in SafetyStatus},
    }


def surface_distances(traj: Trajectory) -> np.ndarray:
    r"""Distance from the robot's centre to each obstacle's surface, at every recorded state.

    Unlike :math:`h = \|p - c\|^2 - (r + r_{safe})^2`, whose meaning changes with the
    margin, this is a length: negative inside the obstacle itself.

    Parameters
    ----------
    traj : Trajectory
        A recorded run (obstacle rows ``(cx, cy, r, r_safe)``).

    Returns
    -------
    numpy.ndarray, shape (T + 1, m)
        :math:`\|p - c\| - r` (m); NaN where an obstacle did not exist.

    Examples
    --------
    >>> from cbfdocs.scenarios.point_robot import PointRobot, PointRobotConfig
    >>> from cbfdocs.sim import simulate, surface_distances
    >>> config = PointRobotConfig(obstacles=((0, 0, 1.0),), start=(-3, 0), goal=(3, 0))
    >>> gaps = surface_distances(simulate(PointRobot(config), 200))
    >>> gaps.shape, float(gaps[0, 0])  # starts 2 m from the surface
    ((201, 1), 2.0)
    """
    if traj.obstacles.size == 0:
        return np.zeros((len(traj), 0))
    centres, radii = traj.obstacles[:, :, :2], traj.obstacles[:, :, 2]
    return np.linalg.norm(traj.x[:, None, :2] - centres, axis=2) - radii
