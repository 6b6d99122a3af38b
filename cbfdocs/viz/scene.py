"""The one scene renderer: robot coloured by status, obstacles, safe boundary, trail, arrows.

:class:`SceneRenderer` draws a :class:`Scene` once and then only updates its artists, so the
same object serves the mp4 animation (:func:`cbfdocs.viz.animation.animate`) and the
interactive window (:mod:`cbfdocs.interactive`), and both can blit.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.collections import EllipseCollection, LineCollection, PatchCollection
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Rectangle

from ..sim import Trajectory
from ..status import SafetyStatus
from .style import SCENE_STYLE

__all__ = [
    "ROBOT_RADIUS",
    "Scene",
    "SceneRenderer",
    "input_legend_handles",
    "scene_from_trajectory",
    "status_legend_handles",
]

# Colours and sizes come from the one scene description, cbfdocs.viz.style.SCENE_STYLE,
# which the in-page explorer reads too.
#: Drawn radius of the robot (m); the robot is a point for the dynamics.
ROBOT_RADIUS = SCENE_STYLE.robot_radius
OBSTACLE_COLOR = SCENE_STYLE["obstacle"].color
OBSTACLE_EDGE = SCENE_STYLE["obstacle"].edge
MARGIN_COLOR = SCENE_STYLE["margin"].color
TRAIL_COLOR = SCENE_STYLE["trail"].color
NOMINAL_COLOR = SCENE_STYLE["nominal"].color
FILTERED_COLOR = SCENE_STYLE["filtered"].color
GOAL_COLOR = SCENE_STYLE["goal"].color
VELOCITY_COLOR = SCENE_STYLE["velocity"].color
# The N-agent drawing (demos 5, 7, 8).
SHEPHERD_EDGE = "#1f3a93"
REGION_COLOR = SCENE_STYLE["pen"].color
SAFETY_DISC_COLOR = "#555555"
#: Most agents whose input lines are drawn (beyond that they hide the agents).
MAX_ARROW_AGENTS = 60
#: Most goals drawn as markers (a thousand crosses would hide the agents).
MAX_GOAL_MARKERS = 200


@dataclass(frozen=True)
class Scene:
    """Everything the renderer draws at one instant.

    Attributes
    ----------
    position : numpy.ndarray, shape (2,)
        Robot position.
    status : SafetyStatus
        Colour of the robot.
    goal : numpy.ndarray, shape (2,)
        Goal position.
    obstacles : numpy.ndarray, shape (m, 4)
        Rows ``(cx, cy, radius, safe_radius)``.
    trail : numpy.ndarray, shape (k, 2)
        Past positions.
    u_nom, u : numpy.ndarray, shape (2,)
        Nominal and filtered input (drawn as arrows).
    velocity : numpy.ndarray or None
        Velocity arrow (double-integrator demos).
    agent_status : numpy.ndarray or None
        For ``N`` agents: each agent's :class:`~cbfdocs.status.SafetyStatus` value, shape
        ``(N,)``; then ``position``, ``u_nom`` and ``u`` have shape ``(N, 2)``, ``goal``
        shape ``(k, 2)`` and ``trail`` shape ``(k, N, 2)``, and ``status`` is the worst
        agent's.
    agent_radius : float
        Radius of each agent's safety disc (m): half the team's minimum distance
        (``d_safe / 2`` in demo 5, ``d_min / 2`` in demo 8, ``r_collision`` in demo 7), so
        two agents keep that distance exactly when their discs do not overlap.
    roles : numpy.ndarray or None
        Per agent, 0 for an ordinary agent and 1 for a shepherd (drawn with a dark rim).
    regions : numpy.ndarray or None
        Rectangles ``(x0, y0, x1, y1)`` drawn under the agents (e.g. a pen), shape ``(r, 4)``.
    wall : numpy.ndarray or None
        ``(x_wall, eps)``: a wall and the half-width of its keep-out band (demo 6), drawn by
        :class:`~cbfdocs.viz.corridor.CorridorOverlay`.
    gates : numpy.ndarray or None
        Rows ``(y_i, w_i)``: centre and width of the wall's gates (demo 6).
    largest_component : int or None
        Index of the largest component of the matrix barrier :math:`H` (0: away from the
        wall, :math:`i`: inside gate :math:`i`), the branch of the OR that holds (demo 6).
    """

    position: np.ndarray
    status: SafetyStatus
    goal: np.ndarray
    obstacles: np.ndarray
    trail: np.ndarray
    u_nom: np.ndarray
    u: np.ndarray
    velocity: np.ndarray | None = field(default=None)
    agent_status: np.ndarray | None = None
    agent_radius: float = 0.0
    roles: np.ndarray | None = None
    regions: np.ndarray | None = None
    wall: np.ndarray | None = field(default=None)
    gates: np.ndarray | None = field(default=None)
    largest_component: int | None = field(default=None)


def scene_from_trajectory(traj: Trajectory, k: int, trail_steps: int | None = None) -> Scene:
    """The scene at row ``k`` of a recorded trajectory.

    Parameters
    ----------
    traj : Trajectory
        A recorded run.
    k : int
        Row index.
    trail_steps : int, optional
        Keep only this many past positions (default: all).

    Returns
    -------
    Scene
        With the corridor fields (``wall``, ``gates``, ``largest_component``) when the run
        recorded them (demo 6).
    """
    first = 0 if trail_steps is None else max(0, k - trail_steps)
    if traj.agent_status is not None:
        return _group_scene_from_trajectory(traj, k, first)
    obstacles = traj.obstacles[k]
    velocity = traj.x[k, 2:4] if traj.x.shape[1] >= 4 else None  # (p, v) states
    return Scene(
        position=traj.x[k, :2],
        status=SafetyStatus(int(traj.status[k])),
        goal=traj.goal[k],
        obstacles=obstacles[~np.isnan(obstacles[:, 0])],
        trail=traj.x[first : k + 1, :2],
        u_nom=traj.u_nom[k],
        u=traj.u[k],
        velocity=velocity,
        **_corridor_fields(traj, k),
    )


def _group_scene_from_trajectory(traj: Trajectory, k: int, first: int) -> Scene:
    """The N-agent branch of :func:`scene_from_trajectory` (see the keys it reads there)."""
    assert traj.agent_status is not None
    agent_status = traj.agent_status[k]
    extras = traj.extras
    obstacles = traj.obstacles[k]
    return Scene(
        position=traj.x[k],
        status=SafetyStatus(int(agent_status.max(initial=0))),
        goal=traj.goal[k],
        obstacles=obstacles[~np.isnan(obstacles[:, 0])],
        trail=traj.x[first : k + 1],
        u_nom=traj.u_nom[k],
        u=traj.u[k],
        agent_status=agent_status,
        agent_radius=float(extras["agent_radius"][k]) if "agent_radius" in extras else 0.0,
        roles=extras["roles"][k] if "roles" in extras else None,
        regions=extras["regions"][k] if "regions" in extras else None,
    )


def _corridor_fields(traj: Trajectory, k: int) -> dict[str, Any]:
    """The optional corridor fields of row ``k`` (demo 6 records them in its extras)."""
    extras = traj.extras
    if "wall" not in extras:
        return {}
    return {
        "wall": extras["wall"][k],
        "gates": extras["gates"][k],
        "largest_component": int(extras["largest"][k]),
    }


def status_legend_handles(noun: str, markersize: float) -> list[Artist]:
    """One legend marker per safety status, in its colour, labelled ``"<noun>: <status>"``.

    Parameters
    ----------
    noun : str
        What wears the status colour ("robot", "agent", "ego car").
    markersize : float
        Marker size (points).

    Returns
    -------
    list of matplotlib.artist.Artist
        Handles for :meth:`matplotlib.axes.Axes.legend`, in the order of
        :class:`~cbfdocs.status.SafetyStatus`.
    """
    return [
        Line2D(
            [],
            [],
            marker="o",
            linestyle="none",
            markersize=markersize,
            markerfacecolor=status.color,
            markeredgecolor="black",
            label=f"{noun}: {status.label}",
        )
        for status in SafetyStatus
    ]


def input_legend_handles(acceleration: bool) -> list[Artist]:
    """Legend arrows of the nominal and the filtered input (velocities or accelerations).

    Parameters
    ----------
    acceleration : bool
        The inputs are accelerations (second-order robots, the cruise control).

    Returns
    -------
    list of matplotlib.artist.Artist
        The two handles, nominal first.
    """
    return [
        Line2D(
            [],
            [],
            color=SCENE_STYLE[name].color,
            marker=">",
            label=SCENE_STYLE.input_label(name, acceleration),
        )
        for name in ("nominal", "filtered")
    ]


class SceneRenderer:
    """Draws scenes on one axes and updates them in place.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    xlim, ylim : tuple of float
        View limits (m).
    arrow_scale : float, optional
        Metres drawn per m/s of input.
    legend : bool, optional
        Draw the legend of every colour CBF Lab names.
    velocity : bool, optional
        The scenes carry a velocity (double integrator): name its arrow in the legend, and
        call the input arrows accelerations.
    agents : bool, optional
        The scenes are of ``N`` agents (``Scene.agent_status`` set): draw every agent
        with its own status colour, safety disc, trail, goal and input lines.
    robot_radius : float, optional
        Drawn radius of the robot (m; default: the ``robot_radius`` of
        :data:`~cbfdocs.viz.style.SCENE_STYLE`): a scene of a larger
        extent draws a larger marker (the cruise control road, 150 m long, draws cars).

    Notes
    -----
    For N-agent scenes :func:`scene_from_trajectory` reads three optional keys of the
    trajectory's ``extras``: ``agent_radius`` (safety disc radius per step), ``roles`` and
    ``regions`` (see :class:`Scene`).
    """

    def __init__(
        self,
        ax: Axes,
        xlim: tuple[float, float],
        ylim: tuple[float, float],
        *,
        arrow_scale: float = 0.8,
        legend: bool = True,
        velocity: bool = False,
        agents: bool = False,
        robot_radius: float = ROBOT_RADIUS,
    ) -> None:
        self.ax = ax
        self.has_velocity = velocity
        self.has_agents = agents
        self.arrow_scale = arrow_scale
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_facecolor("white")
        self._obstacles = PatchCollection(
            [], facecolor=OBSTACLE_COLOR, edgecolor=OBSTACLE_EDGE, alpha=0.9, zorder=2
        )
        self._boundaries = PatchCollection(
            [], facecolor="none", edgecolor=MARGIN_COLOR, linestyle="--", linewidth=1.2, zorder=2
        )
        ax.add_collection(self._obstacles)
        ax.add_collection(self._boundaries)
        (self._trail,) = ax.plot([], [], color=TRAIL_COLOR, linewidth=1.8, zorder=3)
        (self._goal,) = ax.plot(
            [], [], marker="*", markersize=16, color=GOAL_COLOR, linestyle="none", zorder=4
        )
        self._robot = Circle(
            (0.0, 0.0),
            robot_radius,
            zorder=6,
            facecolor=SafetyStatus.NOMINAL.color,
            edgecolor="black",
        )
        ax.add_patch(self._robot)
        quiver_kw: dict[str, Any] = dict(
            angles="xy", scale_units="xy", scale=1.0 / arrow_scale, width=0.006, zorder=5
        )
        self._nominal = ax.quiver([0.0], [0.0], [0.0], [0.0], color=NOMINAL_COLOR, **quiver_kw)
        self._filtered = ax.quiver([0.0], [0.0], [0.0], [0.0], color=FILTERED_COLOR, **quiver_kw)
        self._velocity = ax.quiver([0.0], [0.0], [0.0], [0.0], color=VELOCITY_COLOR, **quiver_kw)
        self._velocity.set_visible(False)
        self._group: dict[str, Any] = {}
        if agents:
            self._make_group_artists()
            for single in (self._robot, self._nominal, self._filtered):
                single.set_visible(False)  # the one-robot artists: not part of a team's scene
        if legend:
            self.add_legend()

    @property
    def artists(self) -> list:
        """The artists :meth:`update` changes (for blitting)."""
        if self.has_agents:
            return [self._obstacles, self._boundaries, *self._group.values()]
        return [
            self._obstacles,
            self._boundaries,
            self._trail,
            self._goal,
            self._robot,
            self._nominal,
            self._filtered,
            self._velocity,
        ]

    def add_legend(self) -> None:
        """Legend of every element CBF Lab names, robot colours included."""
        if self.has_agents:
            self._add_group_legend()
            return
        style = SCENE_STYLE
        handles = status_legend_handles("robot", markersize=10)
        handles += [
            Patch(
                facecolor=OBSTACLE_COLOR, edgecolor=OBSTACLE_EDGE, label=style["obstacle"].label
            ),
            Line2D([], [], color=MARGIN_COLOR, linestyle="--", label=style["margin"].label),
            Line2D([], [], color=TRAIL_COLOR, label=style["trail"].label),
            *input_legend_handles(self.has_velocity),
            Line2D(
                [],
                [],
                marker="*",
                color=GOAL_COLOR,
                linestyle="none",
                markersize=12,
                label=style["goal"].label,
            ),
        ]
        if self.has_velocity:
            handles.append(
                Line2D([], [], color=VELOCITY_COLOR, marker=">", label=style["velocity"].label)
            )
        self.ax.legend(
            handles=handles,
            loc="upper left",
            bbox_to_anchor=(1.01, 1.0),
            fontsize=SCENE_STYLE.legend_fontsize,
            frameon=False,
        )

    def update(self, scene: Scene) -> list:
        """Show ``scene``; return the changed artists."""
        if scene.agent_status is not None:
            return self._update_group(scene)
        obstacles = np.asarray(scene.obstacles).reshape(-1, 4)
        self._obstacles.set_paths([Circle((cx, cy), r) for cx, cy, r, _ in obstacles])
        self._boundaries.set_paths([Circle((cx, cy), rs) for cx, cy, _, rs in obstacles])
        self._trail.set_data(scene.trail[:, 0], scene.trail[:, 1])
        self._goal.set_data([scene.goal[0]], [scene.goal[1]])
        self._robot.center = (float(scene.position[0]), float(scene.position[1]))
        self._robot.set_facecolor(scene.status.color)
        for quiver, vector in ((self._nominal, scene.u_nom), (self._filtered, scene.u)):
            quiver.set_offsets(scene.position[None])
            quiver.set_UVC([vector[0]], [vector[1]])
        if scene.velocity is not None:
            self._velocity.set_visible(True)
            self._velocity.set_offsets(scene.position[None])
            self._velocity.set_UVC([scene.velocity[0]], [scene.velocity[1]])
        return self.artists

    # ------------------------------------------------------------------ N agents

    def _make_group_artists(self) -> None:
        """Collections whose item count follows the scene (so ``N`` may change live)."""
        ax = self.ax
        origin = np.zeros((0, 2))
        disc_kw: dict[str, Any] = dict(
            units="xy", offsets=origin, offset_transform=ax.transData, angles=[]
        )
        group: dict[str, Any] = {}
        group["regions"] = PatchCollection(
            [], facecolor=REGION_COLOR, edgecolor=SCENE_STYLE["pen"].edge, alpha=0.35, zorder=1
        )
        group["trails"] = LineCollection([], colors=TRAIL_COLOR, linewidths=0.9, alpha=0.6)
        group["trails"].set_zorder(3)
        (group["goals"],) = ax.plot(
            [], [], marker="x", markersize=5, color=GOAL_COLOR, linestyle="none", zorder=4
        )
        group["discs"] = EllipseCollection(
            [],
            [],
            facecolors="none",
            edgecolors=SAFETY_DISC_COLOR,
            linestyles="--",
            linewidths=0.7,
            zorder=5,
            **disc_kw,
        )
        group["bodies"] = EllipseCollection(
            [], [], edgecolors="black", linewidths=0.5, zorder=6, **disc_kw
        )
        group["nominal"] = LineCollection([], colors=NOMINAL_COLOR, linewidths=1.4)
        group["filtered"] = LineCollection([], colors=FILTERED_COLOR, linewidths=1.6)
        for key in ("nominal", "filtered"):
            group[key].set_zorder(7)
        for artist in group.values():
            if not isinstance(artist, Line2D):
                ax.add_collection(artist)
        self._group = group

    def _add_group_legend(self) -> None:
        handles = status_legend_handles("agent", markersize=8)
        handles += [
            Line2D(
                [],
                [],
                marker="o",
                linestyle="none",
                markersize=11,
                markerfacecolor="none",
                markeredgecolor=SAFETY_DISC_COLOR,
                label="safety disc (radius: half the min distance)",
            ),
            Line2D(
                [],
                [],
                marker="o",
                linestyle="none",
                markersize=8,
                markerfacecolor="white",
                markeredgecolor=SHEPHERD_EDGE,
                markeredgewidth=2.5,
                label="shepherd (dark rim)",
            ),
            Patch(
                facecolor=REGION_COLOR, edgecolor=SCENE_STYLE["pen"].edge, alpha=0.5, label="pen"
            ),
            Line2D([], [], color=TRAIL_COLOR, label="trail"),
            Line2D([], [], color=NOMINAL_COLOR, label="nominal input"),
            Line2D([], [], color=FILTERED_COLOR, label="filtered (safe) input"),
            Line2D([], [], marker="x", color=GOAL_COLOR, linestyle="none", label="goal"),
        ]
        self.ax.legend(
            handles=handles,
            loc="upper left",
            bbox_to_anchor=(1.01, 1.0),
            fontsize=8,
            frameon=False,
        )

    def _update_group(self, scene: Scene) -> list:
        """The N-agent branch of :meth:`update`."""
        if not self._group:
            self._make_group_artists()
            self.has_agents = True
        group = self._group
        position = np.asarray(scene.position).reshape(-1, 2)
        n = position.shape[0]
        radius = scene.agent_radius if scene.agent_radius > 0 else ROBOT_RADIUS
        status = np.asarray(scene.agent_status, dtype=int)
        colors = [SafetyStatus(int(s)).color for s in status]
        roles = np.zeros(n, dtype=int) if scene.roles is None else np.asarray(scene.roles)
        for key, size in (("discs", 2.0 * radius), ("bodies", 1.0 * radius)):
            discs = group[key]
            discs.set_offsets(position)
            discs.set_widths(np.full(n, size))
            discs.set_heights(np.full(n, size))
            discs.set_angles(np.zeros(n))
        bodies = group["bodies"]
        bodies.set_facecolors(colors)
        bodies.set_edgecolors([SHEPHERD_EDGE if r else "black" for r in roles])
        bodies.set_linewidths(np.where(roles > 0, 2.5, 0.5))
        trail = np.asarray(scene.trail).reshape(-1, n, 2)
        group["trails"].set_segments(list(np.swapaxes(trail, 0, 1)) if trail.shape[0] > 1 else [])
        goal = np.asarray(scene.goal).reshape(-1, 2)
        shown = goal if goal.shape[0] <= MAX_GOAL_MARKERS else goal[:0]
        group["goals"].set_data(shown[:, 0], shown[:, 1])
        regions = np.zeros((0, 4)) if scene.regions is None else np.asarray(scene.regions)
        group["regions"].set_paths(
            [Rectangle((x0, y0), x1 - x0, y1 - y0) for x0, y0, x1, y1 in regions.reshape(-1, 4)]
        )
        show_arrows = n <= MAX_ARROW_AGENTS
        for key, vector in (("nominal", scene.u_nom), ("filtered", scene.u)):
            tips = position + self.arrow_scale * np.asarray(vector).reshape(-1, 2)
            segments = np.stack([position, tips], axis=1) if show_arrows else np.zeros((0, 2, 2))
            group[key].set_segments(list(segments))
        obstacles = np.asarray(scene.obstacles).reshape(-1, 4)
        self._obstacles.set_paths([Circle((cx, cy), r) for cx, cy, r, _ in obstacles])
        self._boundaries.set_paths([Circle((cx, cy), rs) for cx, cy, _, rs in obstacles])
        return self.artists
