"""The safety status of a step, with the colours CBF Lab gives each one.

One enum is used everywhere: the scene renderer colours the robot with it, the metric
panels draw a status band with it and the CLI counts it.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np

__all__ = ["MODIFICATION_TOL", "SafetyStatus", "classify", "classify_each"]

#: A filtered input closer than this (relative to ``1 + ||u_nom||``) counts as unmodified.
MODIFICATION_TOL = 1e-9


class SafetyStatus(IntEnum):
    """Safety status of one step, ordered from best to worst."""

    NOMINAL = 0
    """Green: the filter is inactive, the nominal input is applied."""
    MODIFIED = 1
    """Orange: the CBF filter changed the nominal input."""
    INFEASIBLE = 2
    """Purple: no input satisfies every constraint; emergency fallback applied."""
    VIOLATED = 3
    """Red: a barrier is negative (the state left the safe set)."""

    @property
    def color(self) -> str:
        """Matplotlib colour of the status (CBF Lab's legend)."""
        return STATUS_COLORS[self]

    @property
    def label(self) -> str:
        """Legend text of the status."""
        return STATUS_LABELS[self]


STATUS_COLORS: dict[SafetyStatus, str] = {
    SafetyStatus.NOMINAL: "#2ca02c",
    SafetyStatus.MODIFIED: "#ff7f0e",
    SafetyStatus.INFEASIBLE: "#9467bd",
    SafetyStatus.VIOLATED: "#d62728",
}

STATUS_LABELS: dict[SafetyStatus, str] = {
    SafetyStatus.NOMINAL: "nominal (filter inactive)",
    SafetyStatus.MODIFIED: "filter modifying",
    # the fallback differs by demo (a stop in most; the least-violating input in demos 3
    # and 4 and the cruise control): each page says which
    SafetyStatus.INFEASIBLE: "infeasible: fallback input",
    SafetyStatus.VIOLATED: "constraint violated",
}


def classify(violated: bool, feasible: bool, u_nom: np.ndarray, u: np.ndarray) -> SafetyStatus:
    """Status of one step, the worst condition first.

    Parameters
    ----------
    violated : bool
        Whether a barrier value is below its tolerance at this step.
    feasible : bool
        Whether the safety QP had a solution.
    u_nom, u : numpy.ndarray
        Nominal and applied input.

    Returns
    -------
    SafetyStatus
        ``VIOLATED`` > ``INFEASIBLE`` > ``MODIFIED`` > ``NOMINAL``.
    """
    if violated:
        return SafetyStatus.VIOLATED
    if not feasible:
        return SafetyStatus.INFEASIBLE
    change = float(np.linalg.norm(np.asarray(u) - np.asarray(u_nom)))
    if change > MODIFICATION_TOL * (1.0 + float(np.linalg.norm(u_nom))):
        return SafetyStatus.MODIFIED
    return SafetyStatus.NOMINAL


def classify_each(
    violated: np.ndarray, feasible: np.ndarray, u_nom: np.ndarray, u: np.ndarray
) -> np.ndarray:
    """:func:`classify` for ``N`` agents at once (the same rule, row by row).

    Parameters
    ----------
    violated, feasible : numpy.ndarray of bool, shape (N,)
        Per agent: a barrier of the agent below its tolerance; its QP had a solution.
    u_nom, u : numpy.ndarray, shape (N, d)
        Nominal and applied inputs.

    Returns
    -------
    numpy.ndarray of int, shape (N,)
        :class:`SafetyStatus` values.
    """
    change = np.linalg.norm(np.asarray(u) - np.asarray(u_nom), axis=1)
    modified = change > MODIFICATION_TOL * (1.0 + np.linalg.norm(u_nom, axis=1))
    out = np.where(modified, int(SafetyStatus.MODIFIED), int(SafetyStatus.NOMINAL))
    out = np.where(~np.asarray(feasible, dtype=bool), int(SafetyStatus.INFEASIBLE), out)
    return np.where(np.asarray(violated, dtype=bool), int(SafetyStatus.VIOLATED), out)
