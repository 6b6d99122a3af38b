"""What a scene shows, written down once: its layers, their colours, sizes and legend labels.

The matplotlib :class:`~cbfdocs.viz.SceneRenderer` (mp4 videos and the ``cbfdocs play``
window) and the in-page explorer (:mod:`cbfdocs.viz.explorer`, drawn by Bokeh in the
browser) both read :data:`SCENE_STYLE`, so the three cannot drift apart: change a colour or a
label here and every picture of a scene follows.

Obstacles are drawn in a neutral gray so that a robot coloured by its safety status (green,
orange, purple, red: :class:`~cbfdocs.status.SafetyStatus`) stands out against them, a red
(violated) robot included. Colours that compare runs, filters or parameter values in figures
are :data:`COMPARISON_COLORS`: none of them is a status colour.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..status import SafetyStatus

__all__ = ["COMPARISON_COLORS", "SCENE_STYLE", "Layer", "SceneStyle", "side_legend"]


@dataclass(frozen=True)
class Layer:
    """One kind of thing a scene draws.

    Attributes
    ----------
    name : str
        Key of the layer (``"obstacle"``, ``"margin"``, ``"trail"``, ...).
    label : str
        Legend text.
    color : str
        Main colour (fill of discs, colour of lines and arrows), as ``#rrggbb``.
    edge : str or None
        Outline colour of discs.
    width : float
        Line width in points (arrows: shaft width as a fraction of the axes width, as
        matplotlib's ``quiver`` takes it).
    dash : bool
        Dashed line.
    alpha : float
        Opacity.
    zorder : int
        Drawing order (larger on top).
    """

    name: str
    label: str
    color: str
    edge: str | None = None
    width: float = 1.5
    dash: bool = False
    alpha: float = 1.0
    zorder: int = 2

    def as_dict(self) -> dict[str, Any]:
        """The layer as plain JSON-able values (for the explorer's data file)."""
        return {
            "label": self.label,
            "color": self.color,
            "edge": self.edge,
            "width": self.width,
            "dash": self.dash,
            "alpha": self.alpha,
            "zorder": self.zorder,
        }


@dataclass(frozen=True)
class SceneStyle:
    """The visual vocabulary of a scene.

    Attributes
    ----------
    robot_radius : float
        Drawn radius of a robot (m); for the dynamics a robot is a point.
    arrow_scale : float
        Metres drawn per unit of input (m/s or m/s²) for the input and velocity arrows.
    layers : tuple of Layer
        Every layer, in legend order.
    legend_fontsize : float
        Legend text size (points); 9 or more stays readable at the page's width.
    """

    robot_radius: float
    arrow_scale: float
    layers: tuple[Layer, ...]
    legend_fontsize: float = 9.0

    def __getitem__(self, name: str) -> Layer:
        for layer in self.layers:
            if layer.name == name:
                return layer
        raise KeyError(f"no scene layer {name!r}: one of {', '.join(self.names)}")

    @property
    def names(self) -> tuple[str, ...]:
        """Names of the layers, in legend order."""
        return tuple(layer.name for layer in self.layers)

    def input_label(self, name: str, acceleration: bool) -> str:
        """Legend label of an input arrow, naming it an acceleration for second-order robots.

        Parameters
        ----------
        name : str
            ``"nominal"`` or ``"filtered"``.
        acceleration : bool
            The input is an acceleration (double integrator).

        Returns
        -------
        str
            For example ``"nominal input"`` or ``"filtered (safe) acceleration"``.
        """
        label = self[name].label
        return label.replace("input", "acceleration") if acceleration else label

    def as_dict(self) -> dict[str, Any]:
        """The style as plain JSON-able values, status colours included (for the explorer)."""
        return {
            "robot_radius": self.robot_radius,
            "arrow_scale": self.arrow_scale,
            "layers": {layer.name: layer.as_dict() for layer in self.layers},
            "status": [{"label": s.label, "color": s.color} for s in SafetyStatus],
        }


#: The one description of a scene, read by the matplotlib renderer and by the explorer.
SCENE_STYLE = SceneStyle(
    robot_radius=0.12,
    arrow_scale=0.8,
    layers=(
        Layer("obstacle", "obstacle", "#a6a6a6", edge="#595959", width=1.0, alpha=0.9, zorder=2),
        Layer("margin", "safe-set boundary", "#404040", width=1.2, dash=True, zorder=2),
        Layer("trail", "trail", "#1f77b4", width=1.8, zorder=3),
        Layer("goal", "goal", "#111111", width=1.0, zorder=4),
        Layer("nominal", "nominal input", "#7f7f7f", width=0.006, zorder=5),
        Layer("filtered", "filtered (safe) input", "#ff7f0e", width=0.006, zorder=5),
        Layer("velocity", "velocity", "#17becf", width=0.006, zorder=5),
        Layer("robot", "robot", "#2ca02c", edge="#000000", width=1.0, zorder=6),
        Layer("field", "disturbance $d(x, t)$", "#4292c6", width=0.003, alpha=0.45, zorder=1),
        Layer("estimate", r"estimate $\hat d$ (RISE)", "#e377c2", width=0.008, zorder=7),
        Layer("drift", "unknown drift $f(x)$", "#4292c6", width=0.003, alpha=0.45, zorder=1),
        Layer(
            "learned", "learned drift $\\Phi(x, \\hat\\theta)$", "#e377c2", width=0.003, zorder=1
        ),
        Layer("pen", "pen", "#bdbdbd", edge="#616161", alpha=0.5, zorder=1),
        Layer("wall", "wall (keep-out band)", "#a6a6a6", edge="#8b0000", alpha=0.85, zorder=2),
        Layer("gate", "gate passage", "#e6ab02", edge="#e6ab02", alpha=0.3, zorder=1),
        Layer("road", "lane", "#f2f2f2", edge="#595959", width=1.2, zorder=0),
    ),
)

#: Colours for comparing runs (filters, gains, obstacles) in figures: no status colour
#: (green, orange, purple, red) among them.
COMPARISON_COLORS: tuple[str, ...] = (
    "#0072b2",  # blue
    "#8c564b",  # brown
    "#222222",  # near black
    "#bcbd22",  # olive
    "#56b4e9",  # sky blue
    "#c51b7d",  # magenta
)


def side_legend(ax: Any, handles: list[Any], labels: list[str], room: float = 0.25) -> Any:
    """A legend beside the axes, on the right, that stays inside the figure.

    An animation's scene fills the frame's width, so a legend anchored just outside it
    was cut off by the frame (demo 4's true and learned drift could not be told apart).
    When the axes reach into the right ``room`` of the figure, they give it up first.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The scene.
    handles : list of matplotlib artists
        Legend handles.
    labels : list of str
        Their labels.
    room : float, optional
        Share of the figure's width the legend needs.

    Returns
    -------
    matplotlib.legend.Legend
        The legend.
    """
    legend = ax.legend(
        handles=handles,
        labels=labels,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        fontsize=SCENE_STYLE.legend_fontsize,
        frameon=False,
    )
    fig = ax.figure
    renderer = fig.canvas.get_renderer()
    need = legend.get_window_extent(renderer).width / fig.bbox.width + 0.02
    box = ax.get_position(original=True)
    if box.x1 > 1.0 - max(need, room):
        right = 1.0 - max(need, room)
        width = max(right - box.x0, 0.3 * box.width)
        ax.set_position((box.x0, box.y0, width, box.height))
    return legend
