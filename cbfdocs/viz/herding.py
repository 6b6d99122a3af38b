"""Demo 8 in the in-page explorer: the dogs marked apart from the sheep.

The runs store the agents dogs first (``x[:n_dogs]``, see
:class:`~cbfdocs.scenarios.herding.HerdingScenario`); the explorer draws the dogs with a
dark rim and the sheep smaller, both coloured by status (a sheep turns red inside the
protected zone).
"""

from __future__ import annotations

from typing import Any

from ..sim import Trajectory

__all__ = ["SHEEP_SCALE", "explorer_herd"]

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
