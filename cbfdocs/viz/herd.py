"""The herding demo's own layers: sheep apart from the dogs, and each dog's reach.

The scene renderer draws every agent as a disc coloured by its status. Demo 8 adds the
sheep in blue (ringed red while inside the protected zone) and a dotted circle of radius
:math:`\\sqrt{k_r/s}` round each dog: inside it, that dog alone pushes a sheep faster
than the sheep's pull. :func:`animate_herding` is the animation of the gallery page and
of ``cbfdocs run herding --save``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from matplotlib.animation import FuncAnimation
from matplotlib.artist import Artist
from matplotlib.axes import Axes

from ..sim import Trajectory
from ..status import SafetyStatus
from .animation import animate
from .style import COMPARISON_COLORS

__all__ = ["SHEEP_COLOR", "animate_herding", "herd_overlay"]

#: Fill colour of a sheep.
SHEEP_COLOR = COMPARISON_COLORS[0]
#: Drawn diameter of a sheep (m).
SHEEP_SIZE = 0.12


def herd_overlay(
    traj: Trajectory, n_dogs: int, radius: float
) -> Callable[[Axes, Any, Any], Callable[[int], list[Artist]]]:
    """The sheep and the dogs' reach, as an ``overlay`` of :func:`cbfdocs.viz.animate`.

    Parameters
    ----------
    traj : Trajectory
        A herding run (agents stored dogs first; ``extras["zone_distance"]`` per sheep).
    n_dogs : int
        Number of dogs.
    radius : float
        Reach of a dog, :math:`\\sqrt{k_r/s}` (m).

    Returns
    -------
    callable
        ``build(ax, xlim, ylim)``, which adds the layers and returns ``draw(k)``.
    """
    from matplotlib.collections import EllipseCollection

    def build(ax: Axes, xlim: Any, ylim: Any) -> Callable[[int], list[Artist]]:
        common: dict[str, Any] = {
            "units": "xy",
            "offsets": np.zeros((0, 2)),
            "offset_transform": ax.transData,
        }
        sheep = EllipseCollection([], [], [], facecolors=SHEEP_COLOR, zorder=8, **common)
        rings = EllipseCollection(
            [], [], [], facecolors="none", edgecolors="#555555", linestyles=":",
            linewidths=1.0, zorder=4, **common,
        )  # fmt: skip
        ax.add_collection(sheep)
        ax.add_collection(rings)
        ax.text(
            0.99,
            0.01,
            "blue: sheep · dotted: a dog's reach √(k_r/s)",
            transform=ax.transAxes,
            ha="right",
            va="bottom",
            fontsize=9,
            bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "none"},
        )

        def draw(k: int) -> list[Artist]:
            x = traj.x[k]
            inside = np.asarray(traj.extras["zone_distance"][k]) < 0
            size = np.full(len(x) - n_dogs, SHEEP_SIZE)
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


def animate_herding(traj: Trajectory, n_dogs: int, radius: float, **options: Any) -> FuncAnimation:
    """A herding run as an animation: the scene with the sheep and the dogs' reach.

    Parameters
    ----------
    traj : Trajectory
        A herding run.
    n_dogs : int
        Number of dogs.
    radius : float
        Reach of a dog (m).
    **options
        Passed to :func:`cbfdocs.viz.animate` (``title``, ``max_frames``, ...).

    Returns
    -------
    matplotlib.animation.FuncAnimation
        The animation.
    """
    return animate(traj, overlay=herd_overlay(traj, n_dogs, radius), **options)
