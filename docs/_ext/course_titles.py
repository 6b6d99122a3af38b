"""Tag the course's pages with where they stand: "Theory 3 · ...", "Demo 3 · ...".

A demo's theory page and its gallery page have near-twin titles ("RISE observer: ..."), and
the sidebar, the Prev/Next buttons, the browser tab and the search results show only the
title. This extension prefixes the titles Sphinx uses for those (``env.titles``,
``env.longtitles`` and the first entry of ``env.tocs``), not the page's own heading, from
the order of the course's toctree (``theory/index``): the theory pages before a gallery page
belong to that demo, and its gallery page is "Demo N"; pages after the last demo are the
appendix.
"""

from __future__ import annotations

from typing import Any

from docutils import nodes
from sphinx.application import Sphinx
from sphinx.environment import BuildEnvironment

#: The toctree that orders the course.
COURSE = "theory/index"
GALLERY_PREFIX = "auto_examples/plot_"
SEPARATOR = " · "


def course_tags(order: list[str]) -> dict[str, str]:
    """The tag of every page of the course, from the course's order.

    Parameters
    ----------
    order : list of str
        Document names in course order.

    Returns
    -------
    dict of str to str
        Document name to its tag, e.g. ``"Theory 2"``, ``"Demo 2"``, ``"Appendix"``.
    """
    tags: dict[str, str] = {}
    pending: list[str] = []
    demo = 0
    for doc in order:
        if doc.startswith(GALLERY_PREFIX):
            demo += 1
            for theory in pending:
                tags[theory] = f"Theory {demo}"
            tags[doc] = f"Demo {demo}"
            pending = []
        else:
            pending.append(doc)
    for doc in pending:
        tags[doc] = "Appendix"
    return tags


def _tag_title(title: nodes.Node, tag: str) -> None:
    if not isinstance(title, nodes.Element) or title.astext().startswith(tag + SEPARATOR):
        return  # already tagged (an environment pickled by an earlier build)
    title.insert(0, nodes.Text(tag + SEPARATOR))


def tag_titles(app: Sphinx, env: BuildEnvironment) -> list[str]:
    """``env-updated``: prefix the titles of the course's pages with their tags."""
    order = [str(doc) for doc in env.toctree_includes.get(COURSE, [])]
    for doc, tag in course_tags(order).items():
        for titles in (env.titles, env.longtitles):
            if doc in titles:
                _tag_title(titles[doc], tag)
        # The sidebar's entry of a page is the first link of the page's own table of
        # contents (its title), not env.titles.
        toc = env.tocs.get(doc)
        first = next(iter(toc.findall(nodes.reference)), None) if toc is not None else None
        if first is not None:
            _tag_title(first, tag)
    return []


def setup(app: Sphinx) -> dict[str, Any]:
    app.connect("env-updated", tag_titles)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
