"""The communication graph of demo 7 over the scene: edges by weight, the range disc, lambda_2.

One :class:`NetworkOverlay` draws it in the mp4 (:func:`network_overlay`, the ``overlay`` of
:func:`cbfdocs.viz.animate`) and in the ``cbfdocs play connectivity`` window (the scenario's
``window_overlay``), so the two cannot drift apart.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.patches import Circle

from ..sim import Trajectory
from .style import COMPARISON_COLORS

__all__ = ["EDGE_COLOR", "NetworkOverlay", "explorer_network", "network_overlay"]

#: Colour of the edges and of the communication disc (a comparison colour, no status).
EDGE_COLOR = COMPARISON_COLORS[0]
#: Largest edge weight, :math:`e - 1`, drawn at full width.
_TOP_WEIGHT = float(np.e - 1.0)


class NetworkOverlay:
    """Edges (width and opacity by weight), the leader's range disc and a lambda_2 label.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The scene's axes.
    """

    def __init__(self, ax: Any) -> None:
        self.edges = LineCollection([], colors=EDGE_COLOR, zorder=2.5)
        ax.add_collection(self.edges)
        self.disc = Circle(
            (0.0, 0.0), 1.0, fill=False, edgecolor=EDGE_COLOR, linestyle=":", lw=1.2, zorder=2
        )
        ax.add_patch(self.disc)
        self.label = ax.text(
            0.99,
            0.98,
            "",
            transform=ax.transAxes,
            ha="right",
            va="top",
            fontsize=11,
            family="monospace",
            bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "none"},
            zorder=10,
        )

    @property
    def artists(self) -> list[Any]:
        """The artists it changes."""
        return [self.edges, self.disc, self.label]

    def show(self, x: np.ndarray, R: float, eps: float) -> list[Any]:
        """Draw the graph of positions ``x``.

        Parameters
        ----------
        x : numpy.ndarray, shape (N, 2)
            Positions (m).
        R : float
            Communication range (m).
        eps : float
            Connectivity margin (shown beside lambda_2).

        Returns
        -------
        list
            The changed artists.
        """
        from ..connectivity import edge_weights

        weights, _ = edge_weights(x, R)
        i, j = np.nonzero(np.triu(weights, k=1))
        share = weights[i, j] / _TOP_WEIGHT
        edges: Any = self.edges  # matplotlib's stubs take lists, not arrays
        edges.set_segments(list(np.stack([x[i], x[j]], axis=1)))
        edges.set_linewidth(list(0.5 + 3.0 * share))
        colors = np.tile(np.array([0.0, 0.447, 0.698, 1.0]), (i.size, 1))
        colors[:, 3] = 0.25 + 0.75 * share
        edges.set_color([tuple(c) for c in colors])
        self.disc.center = (float(x[0, 0]), float(x[0, 1]))
        self.disc.set_radius(R)
        lam2 = float(np.linalg.eigvalsh(np.diag(weights.sum(axis=1)) - weights)[1])
        self.label.set_text(f"λ2 = {lam2:.3f} (ε {eps:g})\nedges {i.size}")
        return self.artists

    def show_scenario(self, scenario: Any) -> None:
        """Draw a scenario's current graph (the window's hook).

        Parameters
        ----------
        scenario : ConnectivityScenario
            The running scenario.
        """
        self.show(scenario.x, scenario.config.R, scenario.config.eps)


def network_overlay(
    traj: Trajectory,
) -> Callable[[Any, tuple[float, float], tuple[float, float]], Callable[[int], list[Any]]]:
    """The ``overlay`` argument of :func:`cbfdocs.viz.animate` for a run of demo 7.

    Parameters
    ----------
    traj : Trajectory
        A run of :class:`~cbfdocs.scenarios.connectivity.ConnectivityScenario`.

    Returns
    -------
    callable
        ``overlay(ax, xlim, ylim)`` returning the row drawer.
    """

    def build(
        ax: Any, xlim: tuple[float, float], ylim: tuple[float, float]
    ) -> Callable[[int], list[Any]]:
        overlay = NetworkOverlay(ax)

        def draw(k: int) -> list[Any]:
            return overlay.show(
                traj.x[k], float(traj.extras["R"][k]), float(traj.extras["eps"][k])
            )

        return draw

    return build


def explorer_network(scenario: Any, traj: Trajectory) -> list[Any]:
    """The network of a run of demo 7 for the in-page explorer: what the mp4 draws.

    The ``overlay`` of :meth:`cbfdocs.viz.explorer.Explorer.from_grid`: the edges (width
    and opacity by weight, as :class:`NetworkOverlay` draws them), the leader's range disc
    of radius :math:`R` and the leader itself, marked with a dark rim.

    Parameters
    ----------
    scenario : ConnectivityScenario
        The scenario after the run (unused: everything is in the trajectory).
    traj : Trajectory
        Its run.

    Returns
    -------
    list
        A :class:`~cbfdocs.viz.explorer.GraphLayer` and an
        :class:`~cbfdocs.viz.explorer.AgentMarks`.
    """
    from ..connectivity import edge_weights
    from .explorer import AgentMarks, GraphLayer

    x = np.asarray(traj.x, dtype=float)[..., :2]
    n = x.shape[1]
    i, j = np.triu_indices(n, k=1)
    radius = np.asarray(traj.extras["R"], dtype=float).reshape(-1)
    shares = np.empty((x.shape[0], i.size))
    for k in range(x.shape[0]):
        weights, _ = edge_weights(x[k], float(radius[k]))
        shares[k] = weights[i, j] / _TOP_WEIGHT
    return [
        GraphLayer(
            pairs=np.stack([i, j], axis=1),
            weights=shares,
            color=EDGE_COLOR,
            centre=0,
            radius=radius,
            label="communication edge (wider, darker: larger weight a_ij)",
            disc_label="leader's communication range R",
        ),
        AgentMarks((0,), "leader (agent 0, dark rim)"),
    ]
