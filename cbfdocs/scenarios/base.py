"""What every single-robot obstacle scenario shares: live edits and the start check.

The three scenarios of demos 1-3 differ in dynamics and filter, not in how a reader edits
them: click a goal, drag or add an obstacle, move a slider. :class:`ObstacleCourse` holds that
behaviour once; :func:`check_start_clear` is the configuration check they all make, and
:func:`start_setting`, :func:`goal_setting` and :func:`obstacles_setting` declare the layout
fields of their configurations.
"""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

import numpy as np

from ..barriers import CircleObstacles
from ..errors import (
    DefectError,
    InvalidParameterError,
    check_finite_array,
    check_positive,
    shown,
)
from ..params import changed_settings, setting
from ..sim import StepRecord, Trajectory
from ..status import SafetyStatus, classify, classify_each
from ..viz.scene import Scene

__all__ = [
    "AgentGroup",
    "ObstacleCourse",
    "check_agents_apart",
    "check_start_clear",
    "goal_setting",
    "obstacles_setting",
    "start_setting",
]


def start_setting(default: tuple[float, float]) -> Any:
    """The ``start`` field of a scenario configuration (``x,y`` on the command line).

    Parameters
    ----------
    default : tuple of float
        The page's start position (m).

    Returns
    -------
    dataclasses.Field
        The field.
    """
    return setting(default, "point", "initial position x,y (m)")


def goal_setting(default: tuple[float, float]) -> Any:
    """The ``goal`` field of a scenario configuration (``x,y`` on the command line).

    Parameters
    ----------
    default : tuple of float
        The page's goal position (m).

    Returns
    -------
    dataclasses.Field
        The field.
    """
    return setting(default, "point", "goal position x,y (m)")


def obstacles_setting(default: tuple[tuple[float, float, float], ...]) -> Any:
    """The ``obstacles`` field of a scenario configuration (``x,y,r;...`` on the command line).

    Parameters
    ----------
    default : tuple of tuple of float
        The page's obstacles ``(x, y, r)`` (m).

    Returns
    -------
    dataclasses.Field
        The field.
    """
    return setting(default, "obstacles", "obstacles x,y,r;... (m)")


def check_start_clear(start: Any, obstacles: CircleObstacles) -> None:
    """Raise if ``start`` lies inside an obstacle or its safety margin.

    Parameters
    ----------
    start : array_like, shape (2,)
        Initial position (m).
    obstacles : CircleObstacles
        The obstacles, with their margin.

    Raises
    ------
    InvalidParameterError
        Naming the obstacle, the distance and the safe radius.
    InvalidShapeError
        If ``start`` is not two finite numbers.
    """
    point = check_finite_array("start", start, (2,))
    distance = np.linalg.norm(point - obstacles.centers, axis=1)
    inside = np.flatnonzero(distance < obstacles.safe_radii)
    if inside.size:
        i = int(inside[0])
        raise InvalidParameterError(
            f"start={shown(tuple(start))} lies inside obstacle {i} or its safety margin: "
            f"distance {distance[i]:.3g} m < radius + r_safe = {obstacles.safe_radii[i]:.3g} m"
        )


class ObstacleCourse:
    """Live edits of a robot among circular obstacles, shared by the scenarios of demos 1-3.

    Subclasses own ``config`` (a frozen dataclass with an ``r_safe`` field), the state ``x``
    (position first), ``t``, ``goal``, ``obstacles``, the ``trail`` of positions and the
    ``last`` step record, and implement ``final_record``; they may extend :meth:`set_goal` or
    :meth:`set_params`. :meth:`make_record` and :meth:`scene` describe a step and the current
    picture the same way for every demo.
    """

    #: Command-line name of the demo, used in messages.
    name: str = "scenario"
    #: Configuration fields that are class-K gains of a discrete-time barrier condition:
    #: with ``gain * dt > 1`` the sampled guarantee no longer holds (see ``warnings()``).
    class_k_gains: tuple[str, ...] = ()
    #: Whether the window offers to add and drag obstacles.
    obstacles_editable: bool = True
    #: What the counts of the ``cbfdocs run`` report count, where it is not plain steps
    #: (``cbfdocs list DEMO`` prints it): report key -> unit.
    report_units: ClassVar[dict[str, str]] = {}
    # --- what the window (cbfdocs play) reads; every demo has these, most the defaults
    #: :class:`~cbfdocs.viz.SceneRenderer` options of the window (the cruise's cars).
    scene_options: ClassVar[dict[str, Any]] = {}
    #: What a drag does, shown in the window's title.
    drag_hint: str = "drag: move obstacle"
    #: The whole hint line of the window's title; None: "click: set goal · <drag_hint>".
    window_hint: str | None = None
    #: Top of the window's readouts (figure fraction); None: the window's default.
    readout_top: float | None = None
    #: Disturbances the window offers buttons for (demo 3).
    disturbance_names: tuple[str, ...] = ()
    #: Whether a press on the robot drags it (``set_position``; demo 3).
    robot_draggable: bool = False
    config: Any
    t: float
    goal: np.ndarray
    obstacles: CircleObstacles
    trail: list[np.ndarray]
    last: StepRecord | None

    def view_limits(self) -> tuple[tuple[float, float], tuple[float, float]] | None:
        """The window's view ``((x0, x1), (y0, y1))`` (m); None: the window's default.

        Returns
        -------
        tuple or None
            Limits a demo with its own arena gives (N agents, the road).
        """
        return None

    def window_overlay(self, ax: Any, xlim: tuple[float, float], ylim: tuple[float, float]) -> Any:
        """The demo's extra layers in the window (demo 3's field arrows); None: none.

        Parameters
        ----------
        ax : matplotlib.axes.Axes
            The scene's axes.
        xlim, ylim : tuple of float
            View limits (m).

        Returns
        -------
        object or None
            An overlay with ``artists`` and ``show_scenario(scenario)``.
        """
        return None

    def window_buttons(self) -> dict[str, Any]:
        """The demo's own buttons in the window: label -> action returning a new label.

        Returns
        -------
        dict
            Empty for most demos (demo 4: feedback, network shape, rebuild).
        """
        return {}

    def handle_at(self, x: float, y: float) -> int | None:
        """What a press at ``(x, y)`` grabs for :meth:`move_obstacle`: the obstacle whose safe
        disc holds the point (demo 6: a gate; the cruise: the lead car), or None.

        Parameters
        ----------
        x, y : float
            The point (m).

        Returns
        -------
        int or None
            The handle.
        """
        if len(self.obstacles) == 0:
            return None
        distance = np.linalg.norm(self.obstacles.centers - np.array([x, y]), axis=1)
        hits = np.flatnonzero(distance <= self.obstacles.safe_radii)
        return int(hits[np.argmin(distance[hits])]) if hits.size else None

    def agent_at(self, x: float, y: float) -> int | None:
        """The agent under a press (N-agent demos), or None.

        Parameters
        ----------
        x, y : float
            The point (m).

        Returns
        -------
        int or None
            The agent's index.
        """
        return None

    def animation(self, traj: Trajectory, **options: Any) -> Any:
        """The run as an animation (``cbfdocs run DEMO --save``, the gallery videos); demos
        with layers of their own (a field, a wall, a flock) draw them too.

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
        from ..viz.animation import animate

        return animate(traj, **options)

    def final_record(self) -> StepRecord:
        """The current state with zero inputs (each scenario implements it)."""
        raise NotImplementedError

    @property
    def velocity(self) -> np.ndarray | None:
        """Velocity to draw (None for first-order robots)."""
        return None

    def make_record(
        self,
        x: np.ndarray,
        u_nom: np.ndarray,
        u: np.ndarray,
        h: np.ndarray,
        feasible: bool,
        **fields: Any,
    ) -> StepRecord:
        """Describe a step at state ``x``: status from the barrier values and the QP outcome.

        Parameters
        ----------
        x : numpy.ndarray
            State before the step.
        u_nom, u : numpy.ndarray
            Nominal and applied input.
        h : numpy.ndarray
            Barrier values at ``x`` (``>= 0`` safe).
        feasible : bool
            Whether the safety QP had a solution.
        **fields
            Further :class:`~cbfdocs.sim.StepRecord` fields (``delta``, ``n_active``,
            ``deadlock_event``, ``extras``).

        Returns
        -------
        StepRecord
            The record, with the rounding tolerance ``1e-9 r^2`` per obstacle.

        Raises
        ------
        DefectError
            If an input or a barrier value is not finite (see :meth:`check_finite`).
        """
        self.check_finite(u_nom=u_nom, u=u, h=h)
        tol = self.obstacles.violation_tolerance()
        fields.setdefault("qp_feasible", feasible)
        return StepRecord(
            t=self.t,
            x=x.copy(),
            u_nom=u_nom,
            u=u,
            h=h,
            h_tol=tol,
            status=classify(bool(np.any(h < -tol)), feasible, u_nom, u),
            goal=self.goal.copy(),
            obstacles=self.obstacles.as_array(),
            **fields,
        )

    @property
    def x(self) -> np.ndarray:
        """The state, position first. Every assignment is checked: see :meth:`check_finite`."""
        return self._x

    @x.setter
    def x(self, value: np.ndarray) -> None:
        self.check_finite(x=value)
        self._x = value

    def at_goal(self) -> bool:
        """Is the robot within ``goal_tol`` of the goal? (A stopping rule for ``simulate``.)"""
        return bool(np.linalg.norm(self.x[:2] - self.goal) < self.config.goal_tol)

    def warnings(self) -> list[str]:
        """Settings that are valid but undo part of a guarantee, one sentence each.

        The command line prints them before a run; the run still happens. The base checks
        every class-K gain against the step (``gain * dt > 1`` breaks the discrete-time
        barrier condition) and the goal against the obstacles' margins; demos add their own.

        Returns
        -------
        list of str
            One line per warning (empty when there is nothing to say).
        """
        cfg = self.config
        out = []
        for gain in self.class_k_gains:
            value = float(getattr(cfg, gain))
            if value * cfg.dt > 1.0:
                out.append(
                    f"{gain} * dt = {value * cfg.dt:.3g} > 1: the sampled guarantee "
                    f"h(x+) >= (1 - {gain} dt) h(x) >= 0 is lost, h may go negative at the next "
                    f"sample; "
                    f"use {gain} <= {1.0 / cfg.dt:.3g} or a smaller dt"
                )
        if len(self.obstacles):
            distance = np.linalg.norm(self.goal - self.obstacles.centers, axis=1)
            inside = np.flatnonzero(distance < self.obstacles.safe_radii)
            if inside.size:
                i = int(inside[0])
                out.append(
                    f"the goal {shown(tuple(self.goal))} lies inside obstacle {i}'s safety "
                    f"margin ({distance[i]:.3g} m from its centre, radius + r_safe = "
                    f"{self.obstacles.safe_radii[i]:.3g} m): the robot cannot reach it"
                )
        return out

    def check_finite(self, **values: np.ndarray) -> None:
        """Raise :class:`~cbfdocs.errors.DefectError` if any of ``values`` is not finite.

        A non-finite state or input is never the user's doing (every setting is checked when
        it is made), so no run continues from one: it is reported as a defect, with the demo,
        the step (the k-th step starts at ``t = (k - 1) dt``) and the ``cbfdocs run`` command
        that reproduces it, instead of surfacing later as an error about an internal argument.

        Parameters
        ----------
        **values
            Named arrays of the step (state, inputs, barrier values).
        """
        for label, value in values.items():
            if np.all(np.isfinite(value)):
                continue
            t = getattr(self, "t", 0.0)
            step = round(t / self.config.dt) + 1
            options = " ".join(f"--set {pair}" for pair in changed_settings(self.config))
            shown = np.array2string(np.asarray(value, dtype=float), precision=4)
            raise DefectError(
                f"{self.name}: step {step} (from t = {t:.3f} s) gave a non-finite {label} "
                f"{shown}; this is a bug in cbfdocs, please report it with the command "
                f"cbfdocs run {self.name} {options}".rstrip()
            )

    def scene(self) -> Scene:
        """What the renderer draws now: position, last inputs and status, trail, velocity.

        Returns
        -------
        Scene
            For :class:`~cbfdocs.viz.SceneRenderer`.
        """
        last = self.last or self.final_record()
        return Scene(
            position=self.x[:2].copy(),
            status=last.status,
            goal=self.goal.copy(),
            obstacles=self.obstacles.as_array(),
            trail=np.asarray(self.trail[-2000:]),
            u_nom=last.u_nom,
            u=last.u,
            velocity=self.velocity,
        )

    def set_goal(self, goal: Any) -> None:
        """Move the goal (takes effect at the next step).

        Parameters
        ----------
        goal : array_like, shape (2,)
            New goal (m).
        """
        self.goal = check_finite_array("goal", goal, (2,)).copy()

    def move_obstacle(self, index: int, center: Any) -> None:
        """Move obstacle ``index`` to ``center`` (it may land on the robot: that is a status).

        Parameters
        ----------
        index : int
            Obstacle index.
        center : array_like, shape (2,)
            New centre (m).
        """
        if not 0 <= index < len(self.obstacles):
            raise InvalidParameterError(
                f"obstacle index {index} is out of range: "
                f"must be in [0, {len(self.obstacles) - 1}]"
            )
        self.obstacles = self.obstacles.moved(index, center)

    def add_obstacle(self, center: Any, radius: float) -> None:
        """Add an obstacle.

        Parameters
        ----------
        center : array_like, shape (2,)
            Centre (m).
        radius : float
            Radius (> 0, m).
        """
        check_positive("radius", radius)
        self.obstacles = self.obstacles.added(center, radius)

    def set_params(self, **changes: Any) -> None:
        """Change parameters while running, validated like the configuration.

        The state, goal and obstacle positions are kept; a new ``r_safe`` applies to the
        current obstacles.

        Parameters
        ----------
        **changes
            Field names of the configuration and their new values.
        """
        self.config = dataclasses.replace(self.config, **changes)
        if "r_safe" in changes:
            self.obstacles = self.obstacles.with_margin(self.config.r_safe)


def check_agents_apart(starts: Any, d_safe: float, name: str = "starts") -> None:
    """Raise if two of the agents' start positions are closer than ``d_safe``.

    Parameters
    ----------
    starts : array_like, shape (N, 2)
        Start positions (m).
    d_safe : float
        Safety distance (m).
    name : str, optional
        Setting named in the message.

    Raises
    ------
    InvalidParameterError
        Naming the two agents, their distance and ``d_safe``.
    """
    from ..multiagent import neighbour_pairs

    points = check_finite_array(name, starts, (None, 2))
    pairs = neighbour_pairs(points, d_safe)
    if pairs.size:
        distance = np.linalg.norm(points[pairs[:, 0]] - points[pairs[:, 1]], axis=1)
        k = int(np.argmin(distance))
        i, j = (int(v) for v in pairs[k])
        raise InvalidParameterError(
            f"{name}: agents {i} and {j} start {distance[k]:.3g} m apart, closer than "
            f"d_safe = {d_safe:g} m"
        )


class AgentGroup(ObstacleCourse):
    """The N-agent branch of the scenario base: live edits, records and scenes of many agents.

    Subclasses own ``config`` (with ``dt`` and ``d_safe`` fields), the positions ``x`` of shape
    ``(N, 2)``, the goals ``goals`` of shape ``(N, 2)`` and the group goal ``goal`` (the point
    a click moves), ``t``, ``trail`` (a list of ``(N, 2)`` arrays) and ``last``; they
    implement ``final_record`` and may set ``roles`` (shepherds) and ``regions`` (a pen).
    :meth:`make_group_record` and :meth:`scene` describe a step and the current picture the
    same way for every multi-agent demo.
    """

    obstacles_editable = False
    goals: np.ndarray
    roles: np.ndarray | None = None
    regions: np.ndarray | None = None
    #: Past positions kept for the drawn trails.
    trail_length = 200

    @property
    def n_agents(self) -> int:
        """Number of agents."""
        return int(self.x.shape[0])

    def make_group_record(
        self,
        x: np.ndarray,
        u_nom: np.ndarray,
        u: np.ndarray,
        h: np.ndarray,
        violated: np.ndarray,
        feasible: np.ndarray,
        **fields: Any,
    ) -> StepRecord:
        """Describe a step of ``N`` agents at positions ``x``: one status per agent.

        Parameters
        ----------
        x : numpy.ndarray, shape (N, 2)
            Positions before the step.
        u_nom, u : numpy.ndarray, shape (N, 2)
            Nominal and applied inputs.
        h : numpy.ndarray, shape (N,)
            Each agent's smallest barrier value (NaN: no neighbour in range).
        violated : numpy.ndarray of bool, shape (N,)
            Agents in a pair below the rounding tolerance.
        feasible : numpy.ndarray of bool, shape (N,)
            Agents whose QP had a solution.
        **fields
            Further :class:`~cbfdocs.sim.StepRecord` fields (``n_active``,
            ``deadlock_event``, ``extras``).

        Returns
        -------
        StepRecord
            With ``agent_status``, ``status`` the worst of them and the tolerance
            ``1e-9 d_safe^2`` per agent.

        Raises
        ------
        DefectError
            If an input is not finite.
        """
        self.check_finite(u_nom=u_nom, u=u)
        agent_status = classify_each(violated, feasible, u_nom, u)
        return StepRecord(
            t=self.t,
            x=x.copy(),
            u_nom=u_nom,
            u=u,
            h=h,
            h_tol=np.full(h.shape, 1e-9 * self.config.d_safe**2),
            status=SafetyStatus(int(agent_status.max(initial=0))),
            goal=self.goals.copy(),
            obstacles=self.obstacles.as_array(),
            agent_status=agent_status,
            qp_feasible=bool(np.all(feasible)),
            **fields,
        )

    def scene(self) -> Scene:
        """What the renderer draws now: every agent with its status, disc, trail and goal.

        Returns
        -------
        Scene
            For :class:`~cbfdocs.viz.SceneRenderer` (built with ``agents=True``).
        """
        last = self.last or self.final_record()
        n = self.n_agents
        same = last.u.shape == (n, 2)
        trail = [p for p in self.trail[-self.trail_length :] if p.shape == (n, 2)]
        status = last.agent_status if same and last.agent_status is not None else np.zeros(n)
        return Scene(
            position=self.x.copy(),
            status=SafetyStatus(int(np.max(status, initial=0))),
            goal=self.goals.copy(),
            obstacles=self.obstacles.as_array(),
            trail=np.asarray(trail) if trail else self.x[None].copy(),
            u_nom=last.u_nom if same else np.zeros((n, 2)),
            u=last.u if same else np.zeros((n, 2)),
            agent_status=np.asarray(status, dtype=int),
            agent_radius=0.5 * self.config.d_safe,
            roles=self.roles,
            regions=self.regions,
        )

    def view_limits(self, pad: float = 0.6) -> tuple[tuple[float, float], tuple[float, float]]:
        """View limits holding every agent, goal and region, with equal margins (m).

        Parameters
        ----------
        pad : float, optional
            Margin (m).

        Returns
        -------
        tuple
            ``((x_min, x_max), (y_min, y_max))``.
        """
        points = [self.x, self.goals]
        if self.regions is not None and len(self.regions):
            points += [self.regions[:, :2], self.regions[:, 2:]]
        every = np.concatenate(points)
        margin = pad + self.config.d_safe
        low, high = every.min(axis=0) - margin, every.max(axis=0) + margin
        return (float(low[0]), float(high[0])), (float(low[1]), float(high[1]))

    def agent_at(self, x: float, y: float) -> int | None:
        """Index of the agent whose safety disc holds the point, or None.

        Parameters
        ----------
        x, y : float
            The point (m).

        Returns
        -------
        int or None
            The nearest agent whose disc holds the point.
        """
        distance = np.hypot(self.x[:, 0] - x, self.x[:, 1] - y)
        k = int(np.argmin(distance))
        return k if distance[k] <= max(0.5 * self.config.d_safe, 0.05) else None

    def move_agent(self, index: int, position: Any) -> None:
        """Put agent ``index`` at ``position`` (it may land next to another: that is a status).

        Parameters
        ----------
        index : int
            Agent index.
        position : array_like, shape (2,)
            New position (m).
        """
        if not 0 <= index < self.n_agents:
            raise InvalidParameterError(
                f"agent index {index} is out of range: must be in [0, {self.n_agents - 1}]"
            )
        moved = self.x.copy()
        moved[index] = check_finite_array("position", position, (2,))
        self.x = moved
