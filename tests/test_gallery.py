"""Every gallery script runs as a test (Agg backend), as a reader who downloads it would."""

from __future__ import annotations

import ast
import gc
import os
import re
import runpy
import warnings
from pathlib import Path

import matplotlib.pyplot as plt
import pytest

from cbfdocs.viz.explorer import Explorer
from cbfdocs.viz.page_checks import PageFacts

GALLERY = Path(__file__).resolve().parents[1] / "gallery"
SCRIPTS = sorted(GALLERY.glob("plot_*.py"))
#: Where the site build writes what each script showed (docs/_ext/gallery_scraper.py).
BUILT = Path(__file__).resolve().parents[1] / "docs" / "auto_examples"
#: Run every script here even when the site build has recorded it (``make test-full``).
RUN_SCRIPTS = os.environ.get("CBFDOCS_FULL_TESTS") == "1"


def test_there_is_a_gallery():
    assert SCRIPTS, f"no plot_*.py in {GALLERY}"


@pytest.fixture(autouse=True)
def _close_figures():
    """A failing script must not leave its figures to the next test's legend check."""
    yield
    plt.close("all")


def recorded_facts(script: Path) -> PageFacts | None:
    """What the site build recorded while it ran ``script``, if it ran this version."""
    record = BUILT / f"{script.stem}.checks.json"
    if not record.is_file() or record.stat().st_mtime < script.stat().st_mtime:
        return None
    return PageFacts.read(record)


@pytest.mark.parametrize("script", SCRIPTS, ids=[s.stem for s in SCRIPTS])
def test_gallery_page_shows_what_a_demo_page_needs(script, tmp_path, monkeypatch):
    """An animation, two figures, the window's picture, one explorer, readable legends.

    The site build runs every script once and records these facts as it goes (in
    ``make test``, which builds the site first, they are read from that record); without a
    fresh record, or under ``make test-full``, the script runs here as a reader who
    downloads it would run it, and outside a site build its explorer is a standalone page.
    """
    facts = None if RUN_SCRIPTS else recorded_facts(script)
    if facts is None:
        if os.environ.get("CBFDOCS_REQUIRE_SITE") == "1" and not RUN_SCRIPTS:
            pytest.fail(f"the site build left no record of {script.name}: build the site first")
        facts = run_script(script, tmp_path, monkeypatch)
    assert not facts.problems(), facts.problems()


def run_script(script: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> PageFacts:
    """Run a gallery script in ``tmp_path`` (Agg backend) and gather its page facts."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("CBFDOCS_EXPLORER_DIR", raising=False)
    facts = PageFacts()
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*non-interactive.*")
        warnings.filterwarnings("ignore", message="Animation was deleted")
        namespace = runpy.run_path(str(script), run_name="__main__")
        facts.observe(namespace, [plt.figure(n) for n in plt.get_fignums()])
        names = [v.name for v in namespace.values() if isinstance(v, Explorer)]
        namespace.clear()  # sphinx-gallery renders the animation; here it is only built
        gc.collect()
    for name in names:
        standalone = tmp_path / f"{name}-explorer.html"
        assert standalone.is_file(), "outside a site build, publish() writes a standalone page"
    plt.close("all")
    return facts


@pytest.mark.parametrize("script", SCRIPTS, ids=[s.stem for s in SCRIPTS])
def test_gallery_page_opens_with_its_explorer(script):
    source = script.read_text(encoding="utf-8")
    docstring = ast.get_docstring(ast.parse(source)) or ""
    names = re.findall(r"^\.\. cbfdocs-explorer:: (\S+)$", docstring, flags=re.MULTILINE)
    assert len(names) == 1, "the page's introduction shows one explorer"
    published = re.findall(r'Explorer\.from_grid\(\s*"([^"]+)"', source)
    assert names == published, f"the page shows {names}, the script builds {published}"
    assert "explorer.publish()" in source


@pytest.mark.parametrize("script", SCRIPTS, ids=[s.stem for s in SCRIPTS])
def test_gallery_teaches_directly(script):
    """The page never refers to the original platform's text as "the seed"."""
    text = script.read_text(encoding="utf-8")
    assert not re.search(r"\bseed's\b|\bthe seed\b", text, flags=re.IGNORECASE)
    assert "Differences from CBF Lab" in text
    visible = re.sub(
        r"# sphinx_gallery_start_ignore.*?# sphinx_gallery_end_ignore", "", text, flags=re.S
    )
    assert not re.search(r"^\s*assert\b", visible, flags=re.MULTILINE), (
        "checks belong in hidden blocks (sphinx_gallery_start_ignore) or in tests"
    )
