"""Number exercises, definitions, theorems and figures per page, not across the site.

Sphinx numbers enumerable nodes (figures, and the blocks of sphinx-exercise and sphinx-proof)
per section number of a numbered toctree; the course's toctree is not numbered, so every
page shared one counter and the HOCBF page started at "Exercise 8", the QP appendix at
"Exercise 36". After Sphinx has assigned its numbers (``env-get-updated``), this extension
restarts every counter on every page, keeping the order of appearance.
"""

from __future__ import annotations

from typing import Any

from sphinx.application import Sphinx
from sphinx.environment import BuildEnvironment


def renumber(
    numbers: dict[str, dict[str, tuple[int, ...]]],
) -> dict[str, dict[str, tuple[int, ...]]]:
    """One page's numbers, restarted at 1 for each kind, in their order.

    Parameters
    ----------
    numbers : dict
        Kind (``"figure"``, ``"exercise"``, ...) to node id to its number, in the order
        Sphinx met the nodes on the page.

    Returns
    -------
    dict
        The same ids, numbered ``(1,), (2,), ...`` per kind.
    """
    return {kind: {node: (i + 1,) for i, node in enumerate(ids)} for kind, ids in numbers.items()}


def number_per_page(app: Sphinx, env: BuildEnvironment) -> list[str]:
    """``env-get-updated``, after Sphinx's own numbering: restart the numbers per page."""
    changed = []
    for docname, numbers in env.toc_fignumbers.items():
        fresh = renumber(numbers)
        if fresh != numbers:
            env.toc_fignumbers[docname] = fresh
            changed.append(docname)
    return changed


def setup(app: Sphinx) -> dict[str, Any]:
    app.connect("env-get-updated", number_per_page, priority=900)  # after the toctree's
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
