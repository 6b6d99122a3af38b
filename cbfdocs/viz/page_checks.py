"""What every demo page must show, checked while its gallery script runs.

A demo page needs an animation (its video), at least two figures (the metric plots), a
picture of its ``cbfdocs play`` window, exactly one explorer, and legends readable at the
page's width. :class:`PageFacts` gathers these from a script's namespace and its open
figures, block by block: the site build's scraper records them for every script it runs
(``docs/_ext/gallery_scraper.py``, next to each generated example as ``*.checks.json``),
and ``tests/test_gallery.py`` reads that record instead of running every script a second
time; a script run as a test gathers the same facts.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["COLUMN_PX", "MIN_LEGEND_PT", "PageFacts", "shown_legend_points"]

#: Widest a figure is shown on a page (CSS pixels): wider images are scaled down.
COLUMN_PX = 784
#: Smallest legend text, in points as the reader sees it at that width.
MIN_LEGEND_PT = 9.0


def shown_legend_points(fig: Any, legend: Any) -> float:
    """Legend text size (pt) as displayed: a figure wider than the column is scaled down.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    legend : matplotlib.legend.Legend
        One of its legends.

    Returns
    -------
    float
        The smallest text size of the legend, in points at the page's width.
    """
    width_px = fig.get_figwidth() * fig.dpi
    scale = min(1.0, COLUMN_PX / width_px) * fig.dpi / 96  # image pixels to CSS pixels
    return float(min(t.get_fontsize() for t in legend.get_texts()) * scale)


@dataclass
class PageFacts:
    """What a gallery script has shown so far.

    Attributes
    ----------
    animations, figures, windows, explorers : int
        Distinct animations, figures (window pictures excluded), play windows and
        explorers seen.
    small_legends : list of str
        Legends below ``MIN_LEGEND_PT`` at the page's width (``"figure 3: 7.2 pt"``).
    """

    animations: int = 0
    figures: int = 0
    windows: int = 0
    explorers: int = 0
    small_legends: list[str] = field(default_factory=list)
    _seen: dict[str, set[int]] = field(default_factory=dict, init=False, repr=False)

    def observe(self, namespace: dict[str, Any], figures: list[Any]) -> None:
        """Add what the namespace holds and the figures open now show.

        Parameters
        ----------
        namespace : dict
            The script's globals.
        figures : list of matplotlib.figure.Figure
            Its open figures.
        """
        from matplotlib.animation import Animation

        from ..interactive import PlayWindow
        from .explorer import Explorer

        values = list(namespace.values())
        window_figures = {id(v.fig) for v in values if isinstance(v, PlayWindow)}
        self._count("animations", [v for v in values if isinstance(v, Animation)])
        self._count("windows", [v for v in values if isinstance(v, PlayWindow)])
        self._count("explorers", [v for v in values if isinstance(v, Explorer)])
        plots = [fig for fig in figures if id(fig) not in window_figures]
        for fig in plots:
            if id(fig) in self._seen.get("figures", set()):
                continue
            for ax in fig.axes:
                legend = ax.get_legend()
                if legend is not None and legend.get_texts():
                    size = shown_legend_points(fig, legend)
                    if size < MIN_LEGEND_PT:
                        self.small_legends.append(f"figure {fig.number}: {size:.1f} pt")
        self._count("figures", plots)

    def _count(self, kind: str, objects: list[Any]) -> None:
        seen = self._seen.setdefault(kind, set())
        seen.update(id(obj) for obj in objects)
        setattr(self, kind, len(seen))

    def problems(self) -> list[str]:
        """What the page lacks, one sentence each (empty: the page is complete).

        Returns
        -------
        list of str
            The missing parts.
        """
        out = []
        if not self.animations:
            out.append("every demo page needs an animation (its video)")
        if self.figures < 2:
            out.append("a demo page shows its metric plots too (at least two figures)")
        if not self.windows:
            out.append("every demo page shows a picture of its cbfdocs play window")
        if self.explorers != 1:
            out.append(f"every demo page has one explorer (found {self.explorers})")
        if self.small_legends:
            out.append(f"legends below {MIN_LEGEND_PT} pt at the page's width: "
                       f"{self.small_legends}")  # fmt: skip
        return out

    def write(self, path: Path) -> None:
        """Save the facts as JSON.

        Parameters
        ----------
        path : pathlib.Path
            Where to write.
        """
        facts = {k: v for k, v in asdict(self).items() if not k.startswith("_")}
        path.write_text(json.dumps(facts, indent=1), encoding="utf-8")

    @classmethod
    def read(cls, path: Path) -> PageFacts:
        """Load facts saved by :meth:`write`.

        Parameters
        ----------
        path : pathlib.Path
            A ``*.checks.json`` file.

        Returns
        -------
        PageFacts
            The facts.
        """
        return cls(**json.loads(path.read_text(encoding="utf-8")))
