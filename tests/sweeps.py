"""How large the statistical sweeps are: quick in ``make test``, full in ``make test-full``.

A safety claim is checked over many seeded random cases in both; ``make test-full``
(``CBFDOCS_FULL_TESTS=1``) runs the counts the pages quote (100 starts, 50 teams, ...),
``make test`` a smaller sample of the same cases so that it stays within its time budget.
"""

from __future__ import annotations

import os

__all__ = ["FULL_TESTS", "sweep_size"]

#: Whether the long sweeps run at full size (``make test-full``).
FULL_TESTS = os.environ.get("CBFDOCS_FULL_TESTS") == "1"


def sweep_size(quick: int, full: int) -> int:
    """The number of seeded cases of a sweep: ``full`` under ``make test-full``, else
    ``quick``."""
    return full if FULL_TESTS else quick
