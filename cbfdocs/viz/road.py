r"""The road of the adaptive cruise control preset, seen from above, over a scene.

The car is one-dimensional (speed :math:`v`, gap :math:`z` to the lead car), so its scene is
drawn in the frame of the ego car: the ego car at :math:`x = 0` as the robot of
:class:`~cbfdocs.viz.SceneRenderer` (coloured by its safety status), the lead car at
:math:`x = z` as an obstacle, and the acceleration arrows along the lane. :class:`RoadOverlay`
adds what the renderer has no layer for: the lane, and the headway region
:math:`0 \le x \le T_h v` ahead of the ego car, coloured by the status too. The barrier
:math:`h = z - T_h v` is the length of lane between the end of that region and the lead car;
it is negative when the lead car is inside the region.
"""

from __future__ import annotations

from typing import Any

from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.patches import Patch, Rectangle

from ..status import SafetyStatus
from .scene import input_legend_handles, status_legend_handles
from .style import SCENE_STYLE

__all__ = ["HEADWAY_ALPHA", "LANE_WIDTH", "RoadOverlay"]

#: Width of the lane (m).
LANE_WIDTH = 3.7
#: Opacity of the headway region (its colour is the status colour).
HEADWAY_ALPHA = 0.35


class RoadOverlay:
    """The lane and the status-coloured headway region of the cruise control window.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes of a scene renderer (built with ``legend=False``: this overlay draws the
        legend of the road scene).
    xlim, ylim : tuple of float
        View limits (m).
    legend : bool, optional
        Draw the legend under the road.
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
        road = SCENE_STYLE["road"]
        half = 0.5 * LANE_WIDTH
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_xlabel("distance ahead of the ego car (m)")
        ax.set_ylabel("lane (m)")
        ax.add_patch(
            Rectangle(
                (xlim[0], -half), xlim[1] - xlim[0], LANE_WIDTH, facecolor=road.color, zorder=0
            )
        )
        for y in (-half, half):
            ax.axhline(y, color=road.edge, linewidth=road.width, zorder=1)
        self._region = Rectangle(
            (0.0, -half),
            0.0,
            LANE_WIDTH,
            facecolor=SafetyStatus.NOMINAL.color,
            edgecolor="none",
            alpha=HEADWAY_ALPHA,
            zorder=1,
        )
        ax.add_patch(self._region)
        self._view_end = float(xlim[1])
        # the lead car beyond the view (a faster lead car pulls away): its gap at the edge
        self._ahead = ax.text(
            0.99,
            0.5,
            "",
            transform=ax.transAxes,
            ha="right",
            va="center",
            fontsize=SCENE_STYLE.legend_fontsize,
            visible=False,
            zorder=5,
        )
        if legend:
            self.add_legend()

    @property
    def artists(self) -> list[Artist]:
        """The artists :meth:`update` changes (for blitting)."""
        return [self._region, self._ahead]

    def add_legend(self) -> None:
        """The legend of the road scene, under the road: cars, headway region, arrows."""
        obstacle = SCENE_STYLE["obstacle"]
        handles = status_legend_handles("ego car", markersize=9)
        handles += [
            Patch(facecolor=obstacle.color, edgecolor=obstacle.edge, label="lead car"),
            Patch(
                facecolor=SafetyStatus.NOMINAL.color,
                alpha=HEADWAY_ALPHA,
                label="gap the barrier requires (status colour)",
            ),
            *input_legend_handles(acceleration=True),
        ]
        self.ax.legend(
            handles=handles,
            loc="upper center",
            bbox_to_anchor=(0.5, -0.9),
            ncol=2,
            fontsize=SCENE_STYLE.legend_fontsize,
            frameon=False,
        )

    def update(self, length: float, status: SafetyStatus, gap: float = 0.0) -> list[Artist]:
        """Show a headway region of ``length`` metres in the colour of ``status``.

        Parameters
        ----------
        length : float
            :math:`T_h v` (m).
        status : SafetyStatus
            The ego car's status.
        gap : float, optional
            The gap :math:`z` to the lead car (m): beyond the view, the road's right edge
            says how far ahead the lead car is.

        Returns
        -------
        list of Artist
            The changed artists.
        """
        self._region.set_width(max(0.0, float(length)))
        self._region.set_facecolor(status.color)
        beyond = float(gap) > self._view_end
        self._ahead.set_visible(beyond)
        self._ahead.set_text(f"lead car {float(gap):.0f} m ahead →" if beyond else "")
        return self.artists

    def show_scenario(self, scenario: Any) -> list[Artist]:
        """Show the headway region of the running cruise control preset (for the window).

        Parameters
        ----------
        scenario : cbfdocs.scenarios.adaptive_cruise.AdaptiveCruise
            The running preset.

        Returns
        -------
        list of Artist
            The changed artists.
        """
        v, z = (float(value) for value in scenario.x)
        return self.update(scenario.config.required_gap(v), scenario.scene().status, z)
