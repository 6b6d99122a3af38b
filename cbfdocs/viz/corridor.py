r"""Drawings for the OR corridor (demo 6): the wall and its gates, components, safe-set maps.

:class:`CorridorOverlay` draws on the axes of a :class:`~cbfdocs.viz.SceneRenderer` (it does
not replace it): the wall as an obstacle, the boundary of the safe set dashed, and, in gold,
the largest component of :math:`H`, the branch of the OR that currently holds.
:func:`animate_corridor` is :func:`cbfdocs.viz.animate` with that overlay;
:func:`plot_components`, :func:`plot_input_jumps` and :func:`plot_safe_set_map` are the
page's panels.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from matplotlib.animation import FuncAnimation
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle

from ..barriers import WallWithGates, softmax_union_value
from ..scenarios.or_corridor import input_jumps, multiplicity_instants
from ..sim import Trajectory
from ..status import SafetyStatus
from .animation import animate
from .explorer import RegionLayer
from .scene import OBSTACLE_COLOR, Scene, scene_from_trajectory
from .style import SCENE_STYLE, side_legend

__all__ = [
    "BRANCH_COLOR",
    "WORLD",
    "CorridorOverlay",
    "animate_corridor",
    "corridor_regions",
    "plot_components",
    "plot_input_jumps",
    "plot_safe_set_map",
]

#: Colour of the largest component (the OR branch that holds); not a status colour.
BRANCH_COLOR = SCENE_STYLE["gate"].color
#: The corridor's world box ``((x_min, x_max), (y_min, y_max))`` (m), always in view.
WORLD = ((-5.0, 5.0), (-3.0, 3.0))
WALL_EDGE = SCENE_STYLE["wall"].edge or "#8b0000"
SOFT_COLOR = "#c51b7d"  # magenta: not a status colour


class CorridorOverlay:
    """The wall, its keep-out band and gates, and the largest component, over a scene.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes of a scene renderer.
    xlim, ylim : tuple of float
        View limits (m); widened to contain :data:`WORLD`.
    legend : bool, optional
        Add the overlay's entries to the axes' legend (the renderer's, if any).
    """

    def __init__(
        self,
        ax: Axes,
        xlim: tuple[float, float],
        ylim: tuple[float, float],
        *,
        legend: bool = True,
    ) -> None:
        self.ax = ax
        self.xlim = (min(xlim[0], WORLD[0][0]), max(xlim[1], WORLD[0][1]))
        self.ylim = (min(ylim[0], WORLD[1][0]), max(ylim[1], WORLD[1][1]))
        ax.set_xlim(*self.xlim)
        ax.set_ylim(*self.ylim)
        self._wall = PatchCollection(
            [], facecolor=OBSTACLE_COLOR, edgecolor=WALL_EDGE, alpha=0.85, zorder=2
        )
        self._boundary = LineCollection(
            [], colors=OBSTACLE_COLOR, linestyles="--", linewidths=1.2, zorder=2
        )
        self._branch = PatchCollection(
            [], facecolor=BRANCH_COLOR, edgecolor=BRANCH_COLOR, alpha=0.45, zorder=1
        )
        self._branch_lines = LineCollection([], colors=BRANCH_COLOR, linewidths=3.0, zorder=1)
        for artist in (self._wall, self._boundary, self._branch, self._branch_lines):
            ax.add_collection(artist)
        if legend:
            self.add_legend()

    @property
    def artists(self) -> list[Artist]:
        """The artists :meth:`update` changes (for blitting)."""
        return [self._branch, self._branch_lines, self._wall, self._boundary]

    def add_legend(self) -> None:
        """Add the wall and the largest component to the axes' legend (the renderer's, if any)."""
        handles: list[Any] = [
            Patch(facecolor=OBSTACLE_COLOR, edgecolor=WALL_EDGE, label="wall (obstacle)"),
            Patch(facecolor=BRANCH_COLOR, alpha=0.6, label="largest component of H"),
        ]
        labels = [h.get_label() for h in handles]
        first = self.ax.get_legend()
        if first is not None:  # the renderer's; its obstacle entry is the wall here
            kept = [
                (h, t.get_text())
                for h, t in zip(first.legend_handles, first.get_texts(), strict=True)
                if t.get_text() != "obstacle"
            ]
            handles = [h for h, _ in kept] + handles
            labels = [text for _, text in kept] + labels
        side_legend(self.ax, handles, labels)

    def update(self, wall: np.ndarray, gates: np.ndarray, largest: int | None) -> list[Artist]:
        """Show a wall ``(x_wall, eps)``, its gates ``(y_i, w_i)`` and the largest component.

        Parameters
        ----------
        wall : numpy.ndarray, shape (2,)
            Position of the wall and half-width of its keep-out band (m).
        gates : numpy.ndarray, shape (k, 2)
            Gate centres and widths (m).
        largest : int or None
            0: the wall component is largest (its band edges turn gold); :math:`i \\ge 1`: gate
            :math:`i` (its passage turns gold); None: no highlight.

        Returns
        -------
        list of matplotlib.artist.Artist
            The changed artists.
        """
        x_w, eps = float(wall[0]), float(wall[1])
        gates = np.asarray(gates, dtype=float).reshape(-1, 2)
        spans = _solid_spans(gates, self.ylim)
        thickness = min(eps, 0.12)
        self._wall.set_paths(
            [Rectangle((x_w - thickness / 2, y0), thickness, y1 - y0) for y0, y1 in spans]
        )
        segments = []
        for y0, y1 in spans:
            segments += [[(x_w - eps, y0), (x_w - eps, y1)], [(x_w + eps, y0), (x_w + eps, y1)]]
            segments += [[(x_w - eps, y), (x_w + eps, y)] for y in (y0, y1) if self._inner(y)]
        self._boundary.set_segments(segments)
        patches, lines = [], []
        if largest == 0:
            lines = [
                [(x_w + s * eps, self.ylim[0]), (x_w + s * eps, self.ylim[1])] for s in (-1, 1)
            ]
        elif largest is not None and 1 <= largest <= len(gates):
            y_i, w_i = gates[largest - 1]
            patches = [Rectangle((x_w - eps, y_i - w_i / 2), 2 * eps, w_i)]
        self._branch.set_paths(patches)
        self._branch_lines.set_segments(lines)
        return self.artists

    def _inner(self, y: float) -> bool:
        return bool(self.ylim[0] < y < self.ylim[1])

    def show_scene(self, scene: Scene) -> list[Artist]:
        """Show the corridor fields of a scene (nothing if it has no wall).

        Parameters
        ----------
        scene : Scene
            With ``wall``, ``gates`` and ``largest_component`` set.

        Returns
        -------
        list of matplotlib.artist.Artist
            The changed artists.
        """
        if scene.wall is None:
            return []
        gates = np.zeros((0, 2)) if scene.gates is None else scene.gates
        return self.update(scene.wall, gates, scene.largest_component)

    def show_scenario(self, scenario: Any) -> list[Artist]:
        """Show a running corridor scenario (for the interactive window).

        Parameters
        ----------
        scenario : OrCorridor
            Anything with a ``scene()`` that carries the corridor fields.

        Returns
        -------
        list of matplotlib.artist.Artist
            The changed artists.
        """
        return self.show_scene(scenario.scene())


def _solid_spans(gates: np.ndarray, ylim: tuple[float, float]) -> list[tuple[float, float]]:
    """The intervals of the wall's height that are not gate openings, within ``ylim``."""
    spans, y = [], ylim[0]
    for y_i, w_i in sorted((float(a), float(b)) for a, b in gates):
        low, high = y_i - w_i / 2, y_i + w_i / 2
        if low > y:
            spans.append((y, min(low, ylim[1])))
        y = max(y, high)
    if y < ylim[1]:
        spans.append((y, ylim[1]))
    return [(a, b) for a, b in spans if b > a]


def corridor_regions(scenario: Any, traj: Trajectory) -> list[RegionLayer]:
    """The wall's keep-out band and its gate passages, for the in-page explorer.

    The ``overlay`` of
    :meth:`~cbfdocs.viz.explorer.Explorer.from_grid`: the layout of the run's first row
    (gates do not move during a recorded run).

    Parameters
    ----------
    scenario : object
        The scenario after the run (unused: the layout is read from the trajectory).
    traj : Trajectory
        A run of :class:`~cbfdocs.scenarios.or_corridor.OrCorridor`.

    Returns
    -------
    list of RegionLayer
        ``"wall"``: the solid parts of the band :math:`|x - x_w| < \\varepsilon`;
        ``"gate"``: the passages through it.
    """
    x_w, eps = (float(v) for v in traj.extras["wall"][0])
    gates = np.asarray(traj.extras["gates"][0], dtype=float).reshape(-1, 2)
    solid = [(x_w - eps, a, x_w + eps, b) for a, b in _solid_spans(gates, WORLD[1])]
    passages = [(x_w - eps, y - w / 2, x_w + eps, y + w / 2) for y, w in gates]
    return [
        RegionLayer("wall", np.array(solid, dtype=float).reshape(-1, 4)),
        RegionLayer("gate", np.array(passages, dtype=float).reshape(-1, 4)),
    ]


def animate_corridor(traj: Trajectory, **options: Any) -> FuncAnimation:
    """Animate a corridor run: :func:`cbfdocs.viz.animate` with the wall-and-gates overlay.

    Parameters
    ----------
    traj : Trajectory
        A run of :class:`~cbfdocs.scenarios.or_corridor.OrCorridor` (its ``extras`` hold the
        wall, the gates and the largest component of every row).
    **options
        Passed to :func:`cbfdocs.viz.animate` (``max_frames``, ``fps``, ``title``, ...).

    Returns
    -------
    matplotlib.animation.FuncAnimation
        Save it with ``anim.save("run.mp4")`` or let sphinx-gallery embed it.
    """

    def make_overlay(
        ax: Axes, xlim: tuple[float, float], ylim: tuple[float, float]
    ) -> Callable[[int], list[Any]]:
        drawing = CorridorOverlay(ax, xlim, ylim)

        def draw(k: int) -> list[Any]:
            return drawing.show_scene(scene_from_trajectory(traj, k))

        return draw

    options.setdefault("figsize", (8.0, 4.0))
    return animate(traj, overlay=make_overlay, **options)


def plot_components(ax: Axes, traj: Trajectory, *, log: bool = True) -> None:
    r""":math:`\lambda_{\max}(H)` and every component :math:`h_i` over time, instants marked.

    The dotted verticals are the multiplicity instants, where the largest component changes
    (:func:`~cbfdocs.scenarios.or_corridor.multiplicity_instants`).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    traj : Trajectory
        A run of the corridor.
    log : bool, optional
        Symmetric-log vertical axis (small values near the wall stay visible).
    """
    comps = traj.extras["components"]
    for i in range(comps.shape[1]):
        label = "$h_0$ (away from the wall)" if i == 0 else f"$h_{i}$ (gate {i})"
        ax.plot(traj.t, comps[:, i], lw=1.0, label=label)
    ax.plot(traj.t, traj.h[:, 0], color="k", lw=2.2, alpha=0.6, label=r"$\lambda_{\max}(H)$")
    ax.axhline(0.0, color=SafetyStatus.VIOLATED.color, lw=1.0, ls=":")
    for k, t in enumerate(multiplicity_instants(traj)):
        ax.axvline(
            t, color="0.4", lw=0.8, ls="--", label="multiplicity instant" if k == 0 else None
        )
    if log:
        ax.set_yscale("symlog", linthresh=0.1)
        ticks = [-10.0, -1.0, -0.1, 0.0, 0.1, 1.0, 10.0]
        ax.set_yticks(ticks, [f"{t:g}" for t in ticks])
    ax.set_ylabel("component (m²)")
    ax.legend(
        fontsize=SCENE_STYLE.legend_fontsize,
        ncol=3,
        loc="lower center",
        bbox_to_anchor=(0.5, 1.0),
        frameon=False,
    )


def plot_input_jumps(
    axes: Sequence[Axes],
    runs: dict[str, Trajectory],
    colors: dict[str, str] | None = None,
    linestyles: dict[str, str] | None = None,
) -> None:
    r"""Input components and their jumps :math:`\|u_{k+1} - u_k\|` for several runs.

    Parameters
    ----------
    axes : sequence of matplotlib.axes.Axes
        Three panels: :math:`u_x`, :math:`u_y` and the jumps (log scale).
    runs : dict of str to Trajectory
        Label to run; multiplicity instants of the first run are marked.
    colors : dict of str to str, optional
        Label to colour.
    linestyles : dict of str to str, optional
        Label to line style (e.g. dashed for a run that coincides with another).
    """
    colors, linestyles = colors or {}, linestyles or {}
    for label, traj in runs.items():
        style: dict[str, Any] = {
            "color": colors.get(label),
            "ls": linestyles.get(label, "-"),
            "lw": 1.1,
            "label": label,
        }
        axes[0].plot(traj.t[:-1], traj.u[:-1, 0], **style)
        axes[1].plot(traj.t[:-1], traj.u[:-1, 1], **style)
        jumps = input_jumps(traj)
        axes[2].semilogy(traj.t[1:-1], np.maximum(jumps, 1e-6), **style)
    first = next(iter(runs.values()))
    for ax in axes:
        for t in multiplicity_instants(first):
            ax.axvline(t, color="0.4", lw=0.8, ls="--")
    axes[0].set_ylabel("$u_x$ (m/s)")
    axes[1].set_ylabel("$u_y$ (m/s)")
    axes[2].set_ylabel("jump\n‖u$_{k+1}$ − u$_k$‖ (m/s)")
    axes[2].set_ylim(1e-6, None)
    axes[0].legend(fontsize=SCENE_STYLE.legend_fontsize, ncol=2, loc="lower right")


def plot_safe_set_map(
    ax: Axes,
    corridor: WallWithGates,
    kappa: float,
    *,
    xlim: tuple[float, float] = (-1.5, 1.5),
    ylim: tuple[float, float] = WORLD[1],
    resolution: int = 300,
) -> dict[str, float]:
    r"""The exact OR set :math:`\max_i h_i \ge 0` against the soft-max set :math:`h_\kappa \ge 0`.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    corridor : WallWithGates
        The wall and its gates.
    kappa : float
        Soft-max sharpness (1/m²).
    xlim, ylim : tuple of float, optional
        Region drawn (m).
    resolution : int, optional
        Grid points per axis.

    Returns
    -------
    dict
        ``lost_area`` (m², the part of the exact set the soft-max set leaves out, in the region)
        and ``unsafe_area`` (m², outside the exact set).
    """
    xs = np.linspace(*xlim, resolution)
    ys = np.linspace(*ylim, resolution)
    X, Y = np.meshgrid(xs, ys)
    h = corridor.value(np.stack([X, Y], axis=-1))
    exact = h.max(axis=-1)
    soft = softmax_union_value(h, kappa)
    cell = (xs[1] - xs[0]) * (ys[1] - ys[0])
    lost = (exact >= 0) & (soft < 0)
    ax.contourf(
        X, Y, (exact < 0).astype(float), levels=[0.5, 1.5], colors=[OBSTACLE_COLOR], alpha=0.8
    )
    ax.contourf(X, Y, lost.astype(float), levels=[0.5, 1.5], colors=[SOFT_COLOR], alpha=0.5)
    ax.contour(X, Y, exact, levels=[0.0], colors="k", linewidths=1.0)
    ax.contour(X, Y, soft, levels=[0.0], colors=SOFT_COLOR, linewidths=1.0, linestyles="--")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(
        handles=[
            Patch(color=OBSTACLE_COLOR, alpha=0.8, label=r"unsafe: $\max_i h_i < 0$"),
            Patch(color=SOFT_COLOR, alpha=0.5, label=rf"lost by soft-max, $\kappa$ = {kappa:g}"),
            Line2D([], [], color="k", label="exact boundary"),
            Line2D([], [], color=SOFT_COLOR, ls="--", label=r"boundary of $h_\kappa \geq 0$"),
        ],
        fontsize=SCENE_STYLE.legend_fontsize,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        frameon=False,
    )
    return {"lost_area": float(lost.sum() * cell), "unsafe_area": float((exact < 0).sum() * cell)}
