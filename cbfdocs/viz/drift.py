r"""Drawings of the adaptive DNN-CBF demo: true and learned drift, the predictor, the metrics.

:class:`DriftOverlay` draws on the axes of a :class:`~cbfdocs.viz.SceneRenderer` (it does not
replace it): arrows of the true drift :math:`f(x)` and of the learned :math:`\Phi(x,
\hat\theta)` on a grid, in two colours, and, while feedback is lost, a shading of the view,
the predicted robot :math:`\hat X` and the disc of radius :math:`\bar x` that certainly
contains the true robot. :func:`animate_adaptive` is :func:`cbfdocs.viz.animate` with that
overlay; :func:`plot_learning_metrics` stacks the learning metrics over time, and
:func:`draw_field` draws one field as a map.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from matplotlib.animation import FuncAnimation
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Rectangle

from ..sim import Trajectory
from ..status import SafetyStatus
from .animation import animate
from .explorer import ArrowLayer
from .fields import ESTIMATE_COLOR, FIELD_COLOR
from .panels import plot_status_band, stacked_panels
from .scene import ROBOT_RADIUS
from .style import COMPARISON_COLORS, SCENE_STYLE, side_legend

__all__ = [
    "LEARNED_COLOR",
    "LOSS_COLOR",
    "TRUE_COLOR",
    "DriftOverlay",
    "animate_adaptive",
    "draw_field",
    "drift_layers",
    "plot_learning_metrics",
    "shade_loss",
]

#: Arrows of the true drift :math:`f` (the colour of demo 3's disturbance field).
TRUE_COLOR = FIELD_COLOR
#: Arrows of the learned drift :math:`\Phi` (the colour of demo 3's estimate).
LEARNED_COLOR = ESTIMATE_COLOR
#: Shading of the times without feedback, and the predicted robot.
LOSS_COLOR = "#7f7f7f"
BOUND_COLOR = "#7f7f7f"


class DriftOverlay:
    """Arrows of :math:`f` and :math:`\\Phi`, and the predictor while feedback is lost.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes of a scene renderer.
    xlim, ylim : tuple of float
        View limits (m).
    points : numpy.ndarray, shape (k, 2), optional
        Where the arrows start (default: the demo's workspace grid).
    field_scale : float, optional
        Metres drawn per m/s of drift.
    legend : bool, optional
        Add a legend of the overlay below the renderer's.
    """

    def __init__(
        self,
        ax: Axes,
        xlim: tuple[float, float],
        ylim: tuple[float, float],
        *,
        points: np.ndarray | None = None,
        field_scale: float = 0.6,
        legend: bool = True,
    ) -> None:
        from ..scenarios.adaptive_dnn import workspace_grid

        self.ax = ax
        self.points = workspace_grid() if points is None else np.asarray(points, dtype=float)
        zeros = np.zeros(len(self.points))
        style: dict[str, Any] = dict(
            angles="xy", scale_units="xy", scale=1.0 / field_scale, width=0.003, zorder=1
        )
        self._true = ax.quiver(*self.points.T, zeros, zeros, color=TRUE_COLOR, alpha=0.55, **style)
        self._learned = ax.quiver(
            *self.points.T, zeros, zeros, color=LEARNED_COLOR, alpha=0.8, **style
        )
        self._shade = Rectangle(
            (0.0, 0.0), 1.0, 1.0, transform=ax.transAxes, color=LOSS_COLOR, alpha=0.12, zorder=0
        )
        ax.add_patch(self._shade)
        self._predicted = Circle(
            (0.0, 0.0), ROBOT_RADIUS, facecolor="white", edgecolor="black", ls="--", zorder=6
        )
        self._ball = Circle((0.0, 0.0), 0.0, fill=False, edgecolor=BOUND_COLOR, ls=":", zorder=5)
        ax.add_patch(self._predicted)
        ax.add_patch(self._ball)
        self._label = ax.text(
            0.5,
            0.96,
            "feedback lost: predictor",
            transform=ax.transAxes,
            ha="center",
            va="top",
            fontsize=8,
            color="#333333",
            zorder=8,
        )
        for artist in (self._shade, self._predicted, self._ball, self._label):
            artist.set_visible(False)
        if legend:
            self.add_legend()

    @property
    def artists(self) -> list[Artist]:
        """The artists :meth:`update` changes (for blitting)."""
        return [self._shade, self._true, self._learned, self._predicted, self._ball, self._label]

    def add_legend(self) -> None:
        """Add the overlay's elements to the axes' legend (the renderer's, if any)."""
        handles: list[Any] = [
            Line2D([], [], color=TRUE_COLOR, marker=">", alpha=0.7, label="true drift $f(x)$"),
            Line2D([], [], color=LEARNED_COLOR, marker=">", label=r"learned $\Phi(x,\hat\theta)$"),
            Patch(color=LOSS_COLOR, alpha=0.3, label="feedback lost"),
            Line2D(
                [],
                [],
                marker="o",
                ls="none",
                mfc="white",
                mec="black",
                label=r"predicted $\hat X$",
            ),
            Line2D([], [], color=BOUND_COLOR, ls=":", label=r"error bound $\bar x$"),
        ]
        labels = [h.get_label() for h in handles]
        first = self.ax.get_legend()
        if first is not None:
            handles = list(first.legend_handles) + handles
            labels = [text.get_text() for text in first.get_texts()] + labels
        side_legend(self.ax, handles, labels)

    def update(
        self,
        true_field: np.ndarray,
        learned_field: np.ndarray,
        lost: bool = False,
        predicted: np.ndarray | None = None,
        x_bar: float = 0.0,
    ) -> list[Artist]:
        """Show the fields on the grid and, while feedback is lost, the predictor.

        Parameters
        ----------
        true_field, learned_field : numpy.ndarray, shape (k, 2)
            :math:`f` and :math:`\\Phi` at the overlay's ``points`` (m/s).
        lost : bool, optional
            Whether feedback is lost.
        predicted : numpy.ndarray, shape (2,), optional
            The predicted position :math:`\\hat X` (m).
        x_bar : float, optional
            The error bound (m).

        Returns
        -------
        list of matplotlib.artist.Artist
            The changed artists.
        """
        self._true.set_UVC(true_field[:, 0], true_field[:, 1])
        self._learned.set_UVC(learned_field[:, 0], learned_field[:, 1])
        show = bool(lost) and predicted is not None
        for artist in (self._shade, self._predicted, self._ball, self._label):
            artist.set_visible(show)
        if show:
            center = (float(predicted[0]), float(predicted[1]))  # type: ignore[index]
            self._predicted.center = center
            self._ball.center = center
            self._ball.set_radius(max(float(x_bar), 0.0))
        return self.artists

    def show_scenario(self, scenario: Any) -> list[Artist]:
        """Show a running adaptive DNN scenario (for the interactive window).

        Parameters
        ----------
        scenario : AdaptiveDNNScenario
            Anything with ``drift``, ``net`` and ``loss`` as the demo-4 scenario.

        Returns
        -------
        list of matplotlib.artist.Artist
            The changed artists.
        """
        loss = scenario.loss
        true = scenario.drift.value(self.points)
        learned = scenario.net.value(self.points)
        if loss is None:
            return self.update(true, learned)
        return self.update(true, learned, True, loss.x_pred, min(loss.gronwall, loss.linear))


def animate_adaptive(traj: Trajectory, **options: Any) -> FuncAnimation:
    """Animate a demo-4 run: :func:`cbfdocs.viz.animate` with :class:`DriftOverlay`.

    Parameters
    ----------
    traj : Trajectory
        A run of :class:`~cbfdocs.scenarios.adaptive_dnn.AdaptiveDNNScenario` (its
        ``extras`` hold both fields on the workspace grid, and the predictor).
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
        drawing = DriftOverlay(ax, xlim, ylim)
        ex = traj.extras

        def draw(k: int) -> list[Any]:
            return drawing.update(
                ex["f_grid"][k],
                ex["phi_grid"][k],
                bool(ex["lost"][k]),
                ex["x_pred"][k],
                float(ex["x_bar"][k]),
            )

        return draw

    options.setdefault("figsize", (8.0, 4.2))
    return animate(traj, overlay=make_overlay, **options)


def shade_loss(ax: Axes, traj: Trajectory, label: bool = False) -> None:
    """Shade the times without feedback on a time axis.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        A panel over time.
    traj : Trajectory
        A demo-4 run.
    label : bool, optional
        Label the shading for the legend.
    """
    lost = traj.extras["lost"].astype(bool)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], lost.astype(int), [0]])))
    for i, (a, b) in enumerate(zip(edges[::2], edges[1::2], strict=True)):
        t1 = traj.t[min(b, len(traj) - 1)] if b < len(traj) else traj.t[-1] + traj.dt
        ax.axvspan(
            traj.t[a],
            t1,
            color=LOSS_COLOR,
            alpha=0.2,
            lw=0,
            label="feedback lost" if label and i == 0 else None,
        )


def plot_learning_metrics(traj: Trajectory, title: str = "") -> Figure:
    r"""The learning and safety metrics of a run over time, loss windows shaded.

    Panels: :math:`\|f(x) - \Phi(x, \hat\theta)\|` at the robot with the bound :math:`\bar e`
    the filter used, and the RMS error of :math:`\Phi` over the workspace (log scale);
    :math:`\|\hat\theta\|`; :math:`\|\Gamma\|` (its bound :math:`\bar g`) and :math:`\beta`;
    :math:`\min_i B_i`; the status band.

    Parameters
    ----------
    traj : Trajectory
        A demo-4 run.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        Five panels sharing the time axis.
    """
    fig, axes = stacked_panels([2.4, 1.2, 1.4, 1.6, 0.7], figsize=(7.5, 9.0), hspace=0.5)
    ex, t = traj.extras, traj.t
    floor = 1e-4
    ax = axes[0]
    ax.semilogy(
        t,
        np.maximum(ex["approx_error"], floor),
        color="k",
        lw=1.2,
        label=r"$\|f - \Phi\|$ at the robot",
    )
    ax.semilogy(
        t,
        np.maximum(ex["e_bar"], floor),
        color=BOUND_COLOR,
        ls="--",
        label=r"bound $\bar e$ the filter used",
    )
    ax.semilogy(
        t,
        np.maximum(ex["rms_error"], floor),
        color=LEARNED_COLOR,
        label="RMS error over the workspace",
    )
    ax.set_ylabel("error (m/s)")
    ax.set_ylim(floor, None)
    ax.legend(fontsize=SCENE_STYLE.legend_fontsize, loc="lower left", ncol=2)
    axes[1].plot(t, ex["theta_norm"], color=COMPARISON_COLORS[0])
    axes[1].set_ylabel(r"$\|\hat\theta\|$")
    ax = axes[2]
    ax.plot(t, ex["gamma_norm"], color="#8c564b", label=r"$\|\Gamma\|$ (bound $\bar g$)")
    ax.set_ylabel(r"$\|\Gamma\|$")
    twin = ax.twinx()
    twin.plot(t, ex["beta"], color="#17becf", label=r"$\beta$ (1/s)")
    twin.set_ylabel(r"$\beta$ (1/s)")
    handles = ax.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
    ax.legend(handles=handles, fontsize=SCENE_STYLE.legend_fontsize, loc="center right")
    ax = axes[3]
    ax.plot(t, -traj.min_h, color=COMPARISON_COLORS[0], label=r"$\max_i B_i(x)$")
    ax.axhline(0.0, color=SafetyStatus.VIOLATED.color, lw=1.0, ls=":", label="safety limit")
    ax.set_ylabel(r"$\max_i B_i$ (m$^2$)")
    shade_loss(ax, traj, label=True)
    ax.legend(fontsize=SCENE_STYLE.legend_fontsize, loc="lower right")
    for panel in axes[:3]:
        shade_loss(panel, traj)
    plot_status_band(axes[4], traj)
    if title:
        fig.suptitle(title)
    fig.subplots_adjust(top=0.95, bottom=0.07)
    return fig


def draw_field(
    ax: Axes,
    points: np.ndarray,
    field: np.ndarray,
    color: str,
    title: str = "",
    scale: float = 0.6,
) -> None:
    """Draw one vector field as a map: its speed as colour, its direction as arrows.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    points : numpy.ndarray, shape (k, 2)
        Grid points (m), as from :func:`cbfdocs.scenarios.adaptive_dnn.workspace_grid`.
    field : numpy.ndarray, shape (k, 2)
        The field there (m/s).
    color : str
        Colour of the arrows.
    title : str, optional
        Axes title.
    scale : float, optional
        Metres drawn per m/s.
    """
    speed = np.linalg.norm(field, axis=1)
    xs, ys = np.unique(points[:, 0]), np.unique(points[:, 1])
    image = speed.reshape(len(ys), len(xs))
    mesh = ax.pcolormesh(xs, ys, image, cmap="Greys", shading="nearest", vmin=0.0)
    ax.quiver(
        *points.T,
        *field.T,
        color=color,
        angles="xy",
        scale_units="xy",
        scale=1.0 / scale,
        width=0.004,
    )
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if title:
        ax.set_title(title, fontsize=9)
    ax.figure.colorbar(mesh, ax=ax, label="speed (m/s)", shrink=0.8)


def drift_layers(scenario: Any, traj: Trajectory, every: int = 2) -> list[ArrowLayer]:
    """The true and the learned drift on the workspace grid, for the in-page explorer.

    The ``overlay`` of
    :meth:`~cbfdocs.viz.explorer.Explorer.from_grid`, with the arrow scale of
    :class:`DriftOverlay`.

    Parameters
    ----------
    scenario : AdaptiveDNNScenario
        The scenario after the run (its ``grid`` holds the arrows' tails).
    traj : Trajectory
        Its run (``extras["f_grid"]`` and ``extras["phi_grid"]`` per row).
    every : int, optional
        Keep every ``every``-th grid point (the data file stays small).

    Returns
    -------
    list of ArrowLayer
        ``"drift"`` (the true :math:`f`) and ``"learned"`` (:math:`\\Phi(x, \\hat\\theta)`).
    """
    kept = slice(None, None, max(1, int(every)))
    points = np.asarray(scenario.grid, dtype=float)[kept]
    return [
        ArrowLayer("drift", points, np.asarray(traj.extras["f_grid"])[:, kept], 0.6),
        ArrowLayer("learned", points, np.asarray(traj.extras["phi_grid"])[:, kept], 0.6),
    ]
