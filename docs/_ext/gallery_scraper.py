"""sphinx-gallery's matplotlib scraper, saving each animation once: as the page's mp4.

sphinx-gallery renders every animation twice, as a GIF for a possible thumbnail and as the
mp4 the page plays. The demo pages choose still figures as thumbnails
(``sphinx_gallery_thumbnail_number``), so the GIF is never shown; a small still takes its
place, and skipping the GIF halves the time the gallery spends drawing animation
frames, most of the build. Everything else is
sphinx-gallery's own scraper. Configured as ``image_scrapers = ("gallery_scraper.scrape",)``.
"""

from __future__ import annotations

from pathlib import Path, PurePosixPath
from typing import Any

from sphinx_gallery import scrapers

from cbfdocs.viz.animation import VIDEO_WRITER
from cbfdocs.viz.page_checks import PageFacts

__all__ = ["scrape"]

#: What each script run in this process has shown so far, by source file.
_FACTS: dict[str, PageFacts] = {}


def _record_page_facts(block_vars: dict[str, Any]) -> None:
    """Add this block's figures and namespace to its script's facts, and save them next to
    the generated example (``*.checks.json``, read by ``tests/test_gallery.py``)."""
    import matplotlib.pyplot as plt

    namespace = block_vars.get("example_globals") or vars(block_vars["fake_main"])
    facts = _FACTS.setdefault(block_vars["src_file"], PageFacts())
    facts.observe(namespace, [plt.figure(n) for n in plt.get_fignums()])
    facts.write(Path(block_vars["target_file"]).with_suffix(".checks.json"))


def _video_rst(anim: Any, image_path: PurePosixPath, gallery_conf: Any) -> str:
    """The ``video`` directive of one animation, saved as mp4 only."""
    from matplotlib import rcParams

    fig = anim._fig
    _, fmt = gallery_conf["matplotlib_animations"]
    video = Path(image_path).with_suffix(f".{fmt}")
    # cbfdocs' ffmpeg writer sends each frame as the animation drew it, instead of drawing
    # the figure a second time for savefig (same pixels, half the drawing).
    anim.save(video, writer=VIDEO_WRITER)
    # sphinx-gallery expects an image at image_path: a small still of the last frame
    # (one frame, where the GIF was all of them), usable as a thumbnail.
    fig.savefig(Path(image_path).with_suffix(".png"), dpi=40)
    options = ["autoplay"]
    if getattr(anim, "_repeat", False):
        options.append("loop")
    dpi = rcParams["savefig.dpi"]
    if dpi == "figure":
        dpi = fig.dpi
    width, height = fig.get_size_inches()
    uri = scrapers._as_relative_rst_path(video, gallery_conf["src_dir"])
    return scrapers._ANIMATION_VIDEO_RST.format(
        video=f"/{uri}",
        width=int(width * dpi),
        height=int(height * dpi),
        options="".join(f"   :{opt}:\n" for opt in options),
    )


def scrape(block: Any, block_vars: dict[str, Any], gallery_conf: Any, **kwargs: Any) -> str:
    """sphinx-gallery's ``matplotlib_scraper``, with animations saved as mp4 only.

    Parameters
    ----------
    block, block_vars, gallery_conf
        As sphinx-gallery passes them to a scraper.
    **kwargs
        Passed on (``savefig`` options).

    Returns
    -------
    str
        The reStructuredText of the block's images and videos.
    """
    _record_page_facts(block_vars)
    _, fmt = gallery_conf["matplotlib_animations"]
    usable = fmt not in (None, "html5", "jshtml") and all(
        hasattr(scrapers, name)
        for name in ("_anim_rst", "_as_relative_rst_path", "_ANIMATION_VIDEO_RST")
    )
    if not usable:  # embedded formats, or a sphinx-gallery without these helpers
        return scrapers.matplotlib_scraper(block, block_vars, gallery_conf, **kwargs)
    original = scrapers._anim_rst
    scrapers._anim_rst = _video_rst
    try:
        return scrapers.matplotlib_scraper(block, block_vars, gallery_conf, **kwargs)
    finally:
        scrapers._anim_rst = original
