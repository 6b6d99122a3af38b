r"""Disturbance drawings for the RISE demo: field arrows, the estimate at the robot, panels.

:class:`DisturbanceOverlay` draws on the axes of a :class:`~cbfdocs.viz.SceneRenderer`
(it does not replace it): a grid of arrows of the true disturbance :math:`d(x, t)` and the
estimate :math:`\hat d` at the robot. :func:`animate_disturbed` is
:func:`cbfdocs.viz.animate` with that overlay, and
:func:`plot_observer_metrics` stacks the observer's metrics over time.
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

from ..disturbances import DisturbanceField
from ..sim import Trajectory
from ..status import SafetyStatus
from .animation import animate
from .panels import plot_status_band, stacked_panels
from .style import COMPARISON_COLORS, SCENE_STYLE

__all__ = [
    "ESTIMATE_COLOR",
    "FIELD_COLOR",
    "DisturbanceOverlay",
    "animate_disturbed",
    "explorer_overlay",
    "field_at_row",
    "plot_active_constraints",
    "plot_error_bound",
    "plot_estimate_norms",
    "plot_observer_metrics",
]

FIELD_COLOR = SCENE_STYLE["field"].color
ESTIMATE_COLOR = SCENE_STYLE["estimate"].color
TRUE_COLOR = "#08306b"
BOUND_COLOR = "#7f7f7f"


class DisturbanceOverlay:
    """Arrows of the disturbance field and of the estimate :math:`\\hat d` at the robot.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes of a scene renderer.
    xlim, ylim : tuple of float
        Region covered by the grid of field arrows (m).
    spacing : float, optional
        Distance between field arrows (m).
    field_scale : float, optional
        Metres drawn per m/s of disturbance on the grid.
    arrow_scale : float, optional
        Metres drawn per m/s of the estimate at the robot (use the renderer's, so that
        :math:`\\hat d` compares with the input arrows).
    legend : bool, optional
        Add a legend of the overlay below the renderer's.
    """

    def __init__(
        self,
        ax: Axes,
        xlim: tuple[float, float],
        ylim: tuple[float, float],
        *,
        spacing: float = 0.75,
        field_scale: float = 0.6,
        arrow_scale: float = 0.8,
        legend: bool = True,
    ) -> None:
        self.ax = ax
        gx = np.arange(xlim[0] + spacing / 2, xlim[1], spacing)
        gy = np.arange(ylim[0] + spacing / 2, ylim[1], spacing)
        X, Y = np.meshgrid(gx, gy)
        self.points = np.column_stack([X.ravel(), Y.ravel()])
        zeros = np.zeros(len(self.points))
        self._field = ax.quiver(
            self.points[:, 0],
            self.points[:, 1],
            zeros,
            zeros,
            color=FIELD_COLOR,
            alpha=0.45,
            angles="xy",
            scale_units="xy",
            scale=1.0 / field_scale,
            width=0.003,
            zorder=1,
        )
        self._estimate = ax.quiver(
            [0.0],
            [0.0],
            [0.0],
            [0.0],
            color=ESTIMATE_COLOR,
            angles="xy",
            scale_units="xy",
            scale=1.0 / arrow_scale,
            width=0.008,
            zorder=7,
        )
        if legend:
            self.add_legend()

    @property
    def artists(self) -> list[Artist]:
        """The artists :meth:`update` changes (for blitting)."""
        return [self._field, self._estimate]

    def add_legend(self) -> None:
        """Add the field and the estimate to the axes' legend (the renderer's, if any)."""
        handles: list[Any] = [
            Line2D(
                [], [], color=FIELD_COLOR, marker=">", alpha=0.6, label="disturbance $d(x, t)$"
            ),
            Line2D(
                [], [], color=ESTIMATE_COLOR, marker=">", lw=2, label=r"estimate $\hat d$ (RISE)"
            ),
        ]
        labels = [h.get_label() for h in handles]
        first = self.ax.get_legend()
        if first is not None:
            handles = list(first.legend_handles) + handles
            labels = [text.get_text() for text in first.get_texts()] + labels
        self.ax.legend(
            handles=handles,
            labels=labels,
            loc="upper left",
            bbox_to_anchor=(1.01, 1.0),
            fontsize=SCENE_STYLE.legend_fontsize,
            frameon=False,
        )

    def update(self, position: np.ndarray, field: np.ndarray, d_hat: np.ndarray) -> list[Artist]:
        """Show the field on the grid and the estimate at ``position``.

        Parameters
        ----------
        position : numpy.ndarray, shape (2,)
            Robot position (m).
        field : numpy.ndarray, shape (k, 2)
            Disturbance at the overlay's grid ``points`` (m/s).
        d_hat : numpy.ndarray, shape (2,)
            Estimate at the robot (m/s).

        Returns
        -------
        list of matplotlib.artist.Artist
            The changed artists.
        """
        self._field.set_UVC(field[:, 0], field[:, 1])
        self._estimate.set_offsets(np.asarray(position)[None])
        self._estimate.set_UVC([d_hat[0]], [d_hat[1]])
        return self.artists

    def show_scenario(self, scenario: Any) -> list[Artist]:
        """Show a running RISE scenario (for the interactive window).

        Parameters
        ----------
        scenario : RiseObserverScenario
            Anything with ``x``, ``t``, ``disturbance`` (a
            :class:`~cbfdocs.disturbances.DisturbanceField`) and
            ``observer`` (a :class:`~cbfdocs.observers.RiseObserver`).

        Returns
        -------
        list of matplotlib.artist.Artist
            The changed artists.
        """
        field = scenario.disturbance.value(self.points, scenario.t)
        return self.update(scenario.x, field, scenario.observer.estimate(scenario.x))


def field_at_row(
    traj: Trajectory, disturbance: DisturbanceField, k: int, points: np.ndarray
) -> np.ndarray:
    """The disturbance field as it was at row ``k`` of a run (components on, :math:`\\bar d`).

    Parameters
    ----------
    traj : Trajectory
        A run of :class:`~cbfdocs.scenarios.rise_observer.RiseObserverScenario` (its
        ``extras`` hold the on/off mask and the size limit :math:`d_{\\max}` of every row).
    disturbance : DisturbanceField
        The scenario's disturbance (its components).
    k : int
        Row index.
    points : numpy.ndarray, shape (p, 2)
        Where to evaluate (m).

    Returns
    -------
    numpy.ndarray, shape (p, 2)
        The disturbance (m/s).
    """
    mask = traj.extras["enabled"][k]
    field = disturbance.from_mask(mask, float(traj.extras["d_max"][k]))
    return field.value(points, float(traj.t[k]))


def explorer_overlay(
    spacing: float = 1.0,
    view: tuple[tuple[float, float], tuple[float, float]] = ((-5.0, 5.0), (-2.5, 2.5)),
    field_scale: float = 0.6,
) -> Callable[[Any, Trajectory], list[Any]]:
    """The disturbance field and the estimate as arrow layers of the in-page explorer.

    Parameters
    ----------
    spacing : float, optional
        Distance between field arrows (m).
    view : tuple, optional
        Region covered by the field arrows (m).
    field_scale : float, optional
        Metres drawn per m/s of disturbance on the grid.

    Returns
    -------
    callable
        ``overlay(scenario, trajectory) -> [field, estimate]``
        (:class:`~cbfdocs.viz.explorer.ArrowLayer`), for
        :meth:`~cbfdocs.viz.explorer.Explorer.from_grid`.
    """
    from .explorer import ArrowLayer

    (x0, x1), (y0, y1) = view
    gx = np.arange(x0 + spacing / 2, x1, spacing)
    gy = np.arange(y0 + spacing / 2, y1, spacing)
    X, Y = np.meshgrid(gx, gy)
    points = np.column_stack([X.ravel(), Y.ravel()])

    def overlay(scenario: Any, traj: Trajectory) -> list[Any]:
        field = np.stack(
            [field_at_row(traj, scenario.disturbance, k, points) for k in range(len(traj))]
        )
        estimate = np.asarray(traj.extras["d_hat"], dtype=float)[:, None, :]
        return [
            ArrowLayer("field", points, field, scale=field_scale),
            ArrowLayer("estimate", np.asarray(traj.x)[:, None, :2], estimate),
        ]

    return overlay


def animate_disturbed(
    traj: Trajectory, disturbance: DisturbanceField, **options: Any
) -> FuncAnimation:
    """Animate a RISE-demo run: :func:`cbfdocs.viz.animate` with the disturbance overlay.

    Parameters
    ----------
    traj : Trajectory
        A run of the RISE demo.
    disturbance : DisturbanceField
        The scenario's disturbance (its components; the on/off pattern comes from ``traj``).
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
        drawing = DisturbanceOverlay(ax, xlim, ylim, legend=False)  # the frame is the scene

        def draw(k: int) -> list[Any]:
            field = field_at_row(traj, disturbance, k, drawing.points)
            return drawing.update(traj.x[k], field, traj.extras["d_hat"][k])

        return draw

    return animate(traj, overlay=make_overlay, **options)


def plot_observer_metrics(traj: Trajectory, title: str = "") -> Figure:
    r"""The observer's metrics over time, with the safety status and the active constraints.

    Panels: :math:`\|\hat d\|` against :math:`\|d\|` (CBF Lab's two metrics); the
    components of both; :math:`\|\tilde d\|` against the stated bound
    :math:`2\bar d e^{-\lambda t}` and the bound the filter used (log scale); the status
    band; the number of active constraints (the CBF is active where it is positive).

    Parameters
    ----------
    traj : Trajectory
        A run of the RISE demo.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        Five panels sharing the time axis.
    """
    fig, axes = stacked_panels([2, 2, 2.4, 0.8, 1.4], figsize=(7.5, 10.5), hspace=0.75)
    d, d_hat, t = traj.extras["d"], traj.extras["d_hat"], traj.t
    plot_estimate_norms(axes[0], traj)
    for i, (name, style) in enumerate((("x", "-"), ("y", "--"))):
        axes[1].plot(t, d[:, i], color=TRUE_COLOR, ls=style, lw=1.2, label=f"$d_{name}$")
        axes[1].plot(
            t, d_hat[:, i], color=ESTIMATE_COLOR, ls=style, lw=1.2, label=rf"$\hat d_{name}$"
        )
    axes[1].set_ylabel("components\n(m/s)")
    axes[1].legend(fontsize=9, ncol=4, loc="upper right")
    plot_error_bound(axes[2], traj)
    plot_status_band(axes[3], traj)
    plot_active_constraints(axes[4], traj)
    # Every legend above its panel, none over the curves.
    for ax in (axes[0], axes[1], axes[2], axes[4]):
        handles, labels = ax.get_legend_handles_labels()
        if handles:
            ax.legend(
                handles,
                labels,
                fontsize=9,
                ncol=min(len(handles), 4 if len(labels[0]) < 16 else 2),
                loc="lower left",
                bbox_to_anchor=(0.0, 1.0),
                frameon=False,
                borderaxespad=0.2,
                handlelength=1.6,
                columnspacing=1.0,
            )
    if title:
        fig.suptitle(title)
    fig.subplots_adjust(top=0.93, bottom=0.05)
    return fig


def plot_estimate_norms(ax: Axes, traj: Trajectory) -> None:
    r""":math:`\|\hat d\|` against :math:`\|d\|` over time, with the bound :math:`\bar d`.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    traj : Trajectory
        A run of the RISE demo.
    """
    t = traj.t
    ax.plot(t, np.linalg.norm(traj.extras["d"], axis=1), color=TRUE_COLOR, label=r"$\|d\|$ actual")
    ax.plot(
        t,
        np.linalg.norm(traj.extras["d_hat"], axis=1),
        color=ESTIMATE_COLOR,
        label=r"$\|\hat d\|$ estimate",
    )
    ax.plot(t, traj.extras["d_bar"], color=BOUND_COLOR, ls=":", label=r"bound $\bar d$")
    ax.set_ylabel("norm (m/s)")
    ax.legend(fontsize=9, ncol=3, loc="lower right")


def plot_error_bound(ax: Axes, traj: Trajectory) -> None:
    r""":math:`\|\tilde d\|` against the stated bound and the filter's bound (log scale).

    Rows where the error exceeds the stated bound are marked.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    traj : Trajectory
        A run of the RISE demo.
    """
    t, err = traj.t, traj.extras["d_tilde"]
    bound, used = traj.extras["bound"], traj.extras["bound_used"]
    floor = 1e-4
    ax.semilogy(
        t, np.maximum(err, floor), color="k", lw=1.2, label=r"$\|\tilde d\| = \|d - \hat d\|$"
    )
    ax.semilogy(
        t,
        np.maximum(bound, floor),
        color=BOUND_COLOR,
        label=r"stated bound $2\bar d e^{-\lambda t}$",
    )
    ax.semilogy(t, used, color=BOUND_COLOR, ls="--", label="bound used by the filter")
    above = err > bound
    ax.plot(
        t[above],
        np.maximum(err[above], floor),
        "o",
        ms=2.5,
        color=COMPARISON_COLORS[1],  # not red: red is the violated safety status
        label=f"above the stated bound ({int(above.sum())} rows)",
    )
    ax.set_ylim(floor, None)
    ax.set_ylabel("error (m/s)")
    ax.legend(fontsize=9, loc="upper right", ncol=2)


def plot_active_constraints(ax: Axes, traj: Trajectory) -> None:
    """Number of active CBF rows per step; shaded where the CBF is active.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    traj : Trajectory
        A recorded run.
    """
    t, n = traj.t, traj.n_active
    top = max(1, int(n.max()))
    ax.fill_between(
        t,
        0,
        (n > 0) * float(top),
        step="post",
        color=SafetyStatus.MODIFIED.color,
        alpha=0.2,
        lw=0,
        label="CBF active",
    )
    ax.step(t, n, where="post", color=SafetyStatus.MODIFIED.color, label="active constraints")
    ax.set_ylabel("active\nconstraints")
    ax.set_yticks(range(top + 1))
    ax.legend(fontsize=9, loc="upper right", ncol=2)
