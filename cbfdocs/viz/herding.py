"""Drawing demo 8: the dogs apart from the sheep, in the mp4 and in the in-page explorer.

The runs store the agents dogs first (``x[:n_dogs]``, see
:class:`~cbfdocs.scenarios.herding.HerdingScenario`). In the videos the sheep are blue
discs over their status disc (a red rim: inside the zone) and each dog carries a dotted
circle of its repulsion radius (:func:`herd_overlay`); the explorer draws the dogs with a
dark rim and the sheep smaller, both coloured by status (:func:`explorer_herd`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..sim import Trajectory
from ..status import SafetyStatus
from .style import COMPARISON_COLORS

__all__ = ["SHEEP_CAPTION", "SHEEP_SCALE", "explorer_herd", "herd_overlay"]

#: The videos' key to the sheep and the dogs' circles.
SHEEP_CAPTION = "blue: sheep · dotted: repulsion radius √(k_r/s_g)"

#: Size of a sheep relative to a dog in the explorer's scene.
SHEEP_SCALE = 0.7


def explorer_herd(scenario: Any, traj: Trajectory) -> list[Any]:
    """The ``overlay`` of :meth:`cbfdocs.viz.explorer.Explorer.from_grid` for demo 8.

    Parameters
    ----------
    scenario : HerdingScenario
        The scenario after the run (its configuration gives the number of dogs).
    traj : Trajectory
        Its run.

    Returns
    -------
    list
        One :class:`~cbfdocs.viz.explorer.AgentMarks`: the dogs.
    """
    from .explorer import AgentMarks

    n_dogs = int(scenario.config.n_dogs)
    return [
        AgentMarks(
            tuple(range(n_dogs)),
            "dog (dark rim)",
            others="sheep (smaller)",
            others_scale=SHEEP_SCALE,
        )
    ]


def herd_overlay(
    traj: Trajectory, n_dogs: int, radius: float
) -> Callable[[Any, tuple[float, float], tuple[float, float]], Callable[[int], list[Any]]]:
    r"""The ``overlay`` of :func:`cbfdocs.viz.animate` for a run of demo 8.

    Parameters
    ----------
    traj : Trajectory
        A run of :class:`~cbfdocs.scenarios.herding.HerdingScenario`.
    n_dogs : int
        Number of dogs (the first agents).
    radius : float
        Repulsion radius drawn around each dog, :math:`\sqrt{k_r/s_g}` (m): inside it, one
        dog pushes a sheep faster than the sheep's pull towards its goal.

    Returns
    -------
    callable
        ``overlay(ax, xlim, ylim)`` returning the row drawer.
    """
    from matplotlib.collections import EllipseCollection

    def build(
        ax: Any, xlim: tuple[float, float], ylim: tuple[float, float]
    ) -> Callable[[int], list[Any]]:
        common: dict[str, Any] = {
            "units": "xy",
            "offsets": np.zeros((0, 2)),
            "offset_transform": ax.transData,
        }
        sheep = EllipseCollection([], [], [], facecolors=COMPARISON_COLORS[0], zorder=8, **common)
        rings = EllipseCollection(
            [],
            [],
            [],
            facecolors="none",
            edgecolors="#555555",
            linestyles=":",
            linewidths=1.0,
            zorder=4,
            **common,
        )
        ax.add_collection(sheep)
        ax.add_collection(rings)
        # The key goes under the title, clear of the clock and of the x ticks.
        title = ax.get_title()
        ax.set_title(f"{title}\n{SHEEP_CAPTION}" if title else SHEEP_CAPTION, fontsize=10)

        def draw(k: int) -> list[Any]:
            x = np.asarray(traj.x[k])
            inside = np.asarray(traj.extras["zone_distance"][k]) < 0
            size = np.full(len(x) - n_dogs, 0.12)
            sheep.set_offsets(x[n_dogs:])
            sheep.set_widths(size)
            sheep.set_heights(size)
            sheep.set_angles(0 * size)
            sheep.set_edgecolor(list(np.where(inside, SafetyStatus.VIOLATED.color, "black")))
            ring = np.full(n_dogs, 2 * radius)
            rings.set_offsets(x[:n_dogs])
            rings.set_widths(ring)
            rings.set_heights(ring)
            rings.set_angles(0 * ring)
            return [sheep, rings]

        return draw

    return build
