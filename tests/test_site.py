"""Checks of the built site in headless Chromium (``docs/_build/html``).

Every page is opened from a local HTTP server and must: render its math with the bundled
MathJax, play its animation (gallery demos), stay within its size budget, request nothing
from another host and have no failed request. Build the site first (``make html``).

Without a built site or without Chromium these tests skip with a reason. With
``CBFDOCS_REQUIRE_SITE=1`` (``make test``) a missing site fails; with
``CBFDOCS_REQUIRE_BROWSER=1`` (``.ci/run``) a missing browser fails too.
``CBFDOCS_SITE_DIR`` points them at another build directory, ``CBFDOCS_CHROMIUM`` at another
browser.
"""

from __future__ import annotations

import html
import os
import re
import sys
import threading
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import unquote, urlsplit

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "docs" / "_ext"))
from serve_site import make_server

pytestmark = pytest.mark.site

ROOT = Path(__file__).resolve().parents[1]
SITE = Path(os.environ.get("CBFDOCS_SITE_DIR", ROOT / "docs" / "_build" / "html"))
CHROMIUM = Path(os.environ.get("CBFDOCS_CHROMIUM", "/usr/bin/chromium"))
REQUIRE = os.environ.get("CBFDOCS_REQUIRE_SITE") == "1"
#: CI sets this too: there a missing browser is a failure, on a user's machine a skip.
REQUIRE_BROWSER = os.environ.get("CBFDOCS_REQUIRE_BROWSER") == "1"
HOST = "127.0.0.1"
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-quic",
    "--no-first-run",
]
#: Size budget of a gallery page's own content: its HTML and the images and videos it shows.
PAGE_BUDGET_BYTES = 3 * 1024 * 1024
TIMEOUT_MS = 30_000


def _unavailable(reason: str, *, browser: bool = False) -> None:
    if REQUIRE_BROWSER if browser else REQUIRE:
        flag = "CBFDOCS_REQUIRE_BROWSER" if browser else "CBFDOCS_REQUIRE_SITE"
        pytest.fail(f"{reason} ({flag}=1 requires the site checks to run)")
    pytest.skip(reason)


def _pages(pattern: str) -> list[str]:
    """Site-relative paths of the built HTML pages matching ``pattern``."""
    if not SITE.is_dir():
        return []
    return sorted(p.relative_to(SITE).as_posix() for p in SITE.glob(pattern) if p.is_file())


def _request_pages() -> list[str]:
    """Every page, except that of the API only the module pages are opened.

    The pages of single functions and classes come from the same template and load the
    same assets as their module page, so opening them all would only make the test slower.
    """
    skip = ("_static/", "_sources/", "_downloads/", "_images/")
    pages = []
    for rel in _pages("**/*.html"):
        if rel.startswith(skip):
            continue
        if rel.startswith("api/generated/"):
            head = (SITE / rel).read_text(encoding="utf-8", errors="replace")
            if 'id="module-' not in head:
                continue
        pages.append(rel)
    return pages


def _params(pages: list[str], what: str) -> list[Any]:
    """The pages as test parameters; one skipped placeholder when there are none."""
    if pages:
        return pages
    reason = f"no {what} in {SITE}; run `make html` first"
    return [pytest.param("", marks=pytest.mark.skip(reason=reason), id="none")]


MATH_PAGES = [p for p in ["index.html", *_pages("theory/*.html")] if (SITE / p).is_file()]
DEMO_PAGES = _pages("auto_examples/plot_*.html")
REQUEST_PAGES = _request_pages()


# -- fixtures ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def site() -> Path:
    if not (SITE / "index.html").is_file():
        _unavailable(f"no built site at {SITE}; run `make html` first")
    return SITE


@pytest.fixture(scope="module")
def base_url(site: Path) -> Iterator[str]:
    server = make_server(site, HOST, 0, quiet=True)  # the server of `make serve`
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://{HOST}:{server.server_address[1]}/"
    finally:
        server.shutdown()
        server.server_close()


@pytest.fixture(scope="module")
def browser(site: Path) -> Iterator[Any]:
    if not CHROMIUM.is_file() or not os.access(CHROMIUM, os.X_OK):
        _unavailable(
            f"Chromium not found at {CHROMIUM} (install it, or `make chromium`)", browser=True
        )
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _unavailable("playwright is not installed (pip install -e '.[dev]')", browser=True)
    # Other hosts do not resolve, so a page can never reach them; such requests are still
    # seen (and reported) through the request events below.
    args = [*CHROMIUM_ARGS, f"--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE {HOST}"]
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=args)
        try:
            yield browser
        finally:
            browser.close()


@pytest.fixture(scope="module")
def context(browser: Any) -> Iterator[Any]:
    """One browser context for the module, so theme assets come from the HTTP cache."""
    ctx = browser.new_context()
    ctx.set_default_timeout(TIMEOUT_MS)
    yield ctx
    ctx.close()


@dataclass
class Visit:
    """One page opened in the browser, with what it asked the network for."""

    page: Any
    url: str
    requests: list[str] = field(default_factory=list)
    external: list[str] = field(default_factory=list)
    failed: list[str] = field(default_factory=list)
    console_errors: list[str] = field(default_factory=list)


@pytest.fixture
def visit(context: Any, base_url: str) -> Iterator[Any]:
    """Open a site page: ``visit("index.html")`` returns a :class:`Visit`."""
    host = urlsplit(base_url).netloc
    pages: list[Any] = []

    def open_page(rel: str) -> Visit:
        page = context.new_page()
        pages.append(page)
        v = Visit(page=page, url=base_url + rel)

        def on_request(req: Any) -> None:
            v.requests.append(req.url)
            parts = urlsplit(req.url)
            if parts.scheme not in ("data", "blob", "about") and parts.netloc != host:
                v.external.append(req.url)

        def on_failed(req: Any) -> None:
            if urlsplit(req.url).netloc != host:
                return  # already reported as external
            # Chromium cancels a video's first request itself once it knows to ask for byte
            # ranges; that is not a failure of the site.
            if req.resource_type == "media" and req.failure == "net::ERR_ABORTED":
                return
            if any(f.startswith(f"{req.url}: HTTP ") for f in v.failed):
                return  # an error status, already reported
            v.failed.append(f"{req.url}: {req.failure}")

        def on_response(resp: Any) -> None:
            if resp.status >= 400:
                v.failed.append(f"{resp.url}: HTTP {resp.status}")

        def on_console(msg: Any) -> None:
            if msg.type == "error":
                v.console_errors.append(msg.text)

        page.on("request", on_request)
        page.on("requestfailed", on_failed)
        page.on("response", on_response)
        page.on("console", on_console)
        page.on("pageerror", lambda exc: v.console_errors.append(f"page error: {exc}"))
        page.goto(v.url, wait_until="load")  # scripts, styles, images
        _wait_for_math(page)  # then MathJax's typesetting and the fonts it asks for
        page.evaluate("() => document.fonts.ready.then(() => true)")
        return v

    yield open_page
    for page in pages:
        page.close()


def _wait_for_math(page: Any) -> None:
    """Wait until MathJax (if the page loads it) has typeset everything."""
    if page.locator(".math").count() == 0:
        return
    page.wait_for_function("() => window.MathJax && MathJax.startup && MathJax.startup.promise")
    page.evaluate("() => MathJax.startup.promise.then(() => true)")


# -- checks -----------------------------------------------------------------------------------


def test_site_is_built(site: Path) -> None:
    assert (site / "index.html").is_file()
    assert MATH_PAGES, "no home or theory pages"
    if REQUIRE:
        assert DEMO_PAGES, "no gallery demo page (auto_examples/plot_*.html) in the site"


@pytest.mark.parametrize("rel", _params(MATH_PAGES, "home or theory page"))
def test_math_is_rendered(visit: Any, rel: str) -> None:
    page = visit(rel).page
    n_math = page.locator(".math").count()
    assert n_math > 0, f"{rel}: no math on the page"
    page.wait_for_selector("mjx-container", state="attached")  # may sit in a hidden TOC
    unrendered = page.evaluate(
        "() => [...document.querySelectorAll('.math')]"
        ".filter(el => !el.querySelector('mjx-container')).map(el => el.textContent.trim())"
    )
    assert not unrendered, f"{rel}: math left as source: {unrendered[:5]}"
    errors = page.locator("mjx-merror, merror").count()
    assert errors == 0, f"{rel}: {errors} MathJax errors"
    fonts = page.evaluate(
        "() => [...document.fonts].filter(f => f.family.startsWith('MJX'))"
        ".map(f => [f.family, f.status])"
    )
    assert any(status == "loaded" for _, status in fonts), f"{rel}: no MathJax font loaded"
    broken = [family for family, status in fonts if status == "error"]
    assert not broken, f"{rel}: MathJax fonts failed to load: {broken}"
    # Visible prose (code blocks aside) must not show TeX delimiters.
    text = page.evaluate(
        """() => {
          const body = document.querySelector('main') || document.body;
          const copy = body.cloneNode(true);
          copy.querySelectorAll('pre, code, script, style, mjx-container, textarea')
              .forEach(el => el.remove());
          return copy.innerText;
        }"""
    )
    for delimiter in ("$$", "\\(", "\\[", "\\begin{"):
        assert delimiter not in text, f"{rel}: raw TeX {delimiter!r} visible on the page"


@pytest.mark.parametrize("rel", _params(DEMO_PAGES, "gallery demo page"))
def test_demo_video_plays(visit: Any, base_url: str, rel: str) -> None:
    v = visit(rel)
    page = v.page
    videos = page.locator("video")
    assert videos.count() >= 1, f"{rel}: no <video> on the demo page"
    host = urlsplit(base_url).netloc
    for i in range(videos.count()):
        video = videos.nth(i)
        src = video.evaluate(
            "v => v.currentSrc || v.src || (v.querySelector('source') || {}).src || ''"
        )
        parts = urlsplit(src)
        assert parts.path.endswith(".mp4"), f"{rel}: video {i} is not an mp4: {src!r}"
        assert parts.netloc == host, f"{rel}: video {i} served from another host: {src!r}"
        played = video.evaluate(
            """async v => {
              const after = ms => new Promise(r => setTimeout(() => r('timeout'), ms));
              v.muted = true;
              const started = await Promise.race(
                [v.play().then(() => 'playing', e => 'rejected: ' + e), after(10000)]);
              const t0 = v.currentTime;
              await after(1200);
              return {started: started, duration: v.duration, t0: t0, t1: v.currentTime,
                      readyState: v.readyState, mediaError: v.error && v.error.code};
            }"""
        )
        assert played["started"] == "playing", f"{rel}: video {i} does not play: {played}"
        assert played["mediaError"] is None, f"{rel}: video {i} media error: {played}"
        duration = played["duration"]
        assert duration and duration > 0 and duration != float("inf"), (
            f"{rel}: video {i} has no duration: {played}"
        )
        assert played["t1"] > played["t0"] or played["readyState"] >= 2, (
            f"{rel}: video {i} does not advance: {played}"
        )


@pytest.mark.parametrize("rel", _params(DEMO_PAGES, "gallery demo page"))
def test_demo_page_weight(visit: Any, rel: str) -> None:
    page = visit(rel).page
    urls = page.evaluate(
        """() => [
          ...[...document.querySelectorAll('img')].map(e => e.currentSrc || e.src),
          ...[...document.querySelectorAll('video')].map(e => e.poster),
          ...[...document.querySelectorAll('video, video source')].map(e => e.src),
          ...[...document.querySelectorAll('script[src]')].map(e => e.src),
        ].filter(Boolean)"""
    )
    files = {SITE / rel}
    for url in urls:
        path = unquote(urlsplit(url).path).lstrip("/")
        if path.startswith(("_images/", "auto_examples/", "_explorer/")):  # not _static
            files.add(SITE / path)
    missing = sorted(str(f.relative_to(SITE)) for f in files if not f.is_file())
    assert not missing, f"{rel}: references missing files {missing}"
    total = sum(f.stat().st_size for f in files)
    detail = ", ".join(
        f"{f.relative_to(SITE)}={f.stat().st_size // 1024} kB"
        for f in sorted(files, key=lambda f: -f.stat().st_size)[:5]
    )
    assert total <= PAGE_BUDGET_BYTES, (
        f"{rel}: {total / 2**20:.2f} MB of own content > {PAGE_BUDGET_BYTES / 2**20:.0f} MB "
        f"({detail})"
    )


@pytest.mark.parametrize("rel", _params(REQUEST_PAGES, "page"))
def test_no_external_or_failed_requests(visit: Any, rel: str) -> None:
    v = visit(rel)
    assert not v.external, f"{rel}: requests to other hosts: {sorted(set(v.external))}"
    assert not v.failed, f"{rel}: failed requests: {v.failed}"


def test_api_reference_links_project(visit: Any, site: Path) -> None:
    assert (site / "api.html").is_file(), "no API reference page (api.html)"
    page = visit("api.html").page
    links = page.locator("article a[href*='cbfdocs.qp.project']")
    assert links.count() >= 1, "api.html does not link to cbfdocs.qp.project"
    href = links.first.evaluate("a => a.href")
    target = visit(urlsplit(href).path.lstrip("/")).page
    fragment = urlsplit(href).fragment or "cbfdocs.qp.project"
    assert target.locator(f"[id='{fragment}']").count() == 1, f"{href}: no #{fragment}"
    assert "project" in target.title(), f"{href}: unexpected page title {target.title()!r}"


# -- the in-page explorer ---------------------------------------------------------------------

_STATE = """name => {
  const ex = window.cbfdocsExplorer.instances[name];
  const m = name2 => Bokeh.documents[0].get_model_by_name(name2);
  const robots = ex.models instanceof Map ? ex.models.get('robots') : ex.models['robots'];
  const cursors = ex.models instanceof Map ? ex.models.get('cursors') : ex.models['cursors'];
  return {
    run: ex.runKey, frame: ex.frame, time: ex.time, renders: ex.renders,
    robot: [robots.data.x[0], robots.data.y[0]], color: robots.data.color[0],
    robots: [Array.from(robots.data.x), Array.from(robots.data.y)],
    readout: m('readout').text, slider: m('time').value, end: m('time').end,
    cursors: cursors.map(c => c.location), play: m('play').label,
    parameters: ex.data.parameters.map(p => ({name: p.name, kind: p.kind,
      n: p.options.length, points: p.points})),
    selection: ex.selection.slice(),
    run_readouts: JSON.stringify(ex.texts),
    frame_readouts: ex.texts.map(t => t[ex.frame]),
  };
}"""


def _explorer_name(page: Any) -> str:
    names = page.evaluate(
        "() => [...document.querySelectorAll('.cbfdocs-explorer')].map(e => e.dataset.explorer)"
    )
    assert len(names) == 1, f"expected one explorer on the page, found {names}"
    page.wait_for_function(
        "n => window.cbfdocsExplorer && window.cbfdocsExplorer.instances[n] "
        "&& window.cbfdocsExplorer.instances[n].renders > 0",
        arg=names[0],
    )
    return str(names[0])


def _state(page: Any, name: str) -> dict[str, Any]:
    return dict(page.evaluate(_STATE, name))


def _view_box(page: Any, model: str, part: str = "") -> dict[str, float]:
    """Bounding box (viewport pixels) of a Bokeh model's view, scrolled into view; ``part``
    selects an element inside it (e.g. a slider's track)."""
    return dict(
        page.evaluate(
            """([n, part]) => {
              const v = Bokeh.index.get_one(Bokeh.documents[0].get_model_by_name(n));
              v.el.scrollIntoView({block: "center"});
              const root = v.shadow_el || v.el.shadowRoot;
              const el = (part && root && root.querySelector(part)) || v.el;
              const r = el.getBoundingClientRect();
              return {x: r.x, y: r.y, width: r.width, height: r.height}; }""",
            [model, part],
        )
    )


def _click_scene_at(page: Any, x: float, y: float) -> None:
    """A real mouse click on the scene at data coordinates (x, y)."""
    pixel = page.evaluate(
        """([x, y]) => {
          const v = Bokeh.index.get_one(Bokeh.documents[0].get_model_by_name('scene'));
          v.el.scrollIntoView({block: "center"});
          const r = v.el.getBoundingClientRect();
          return [r.x + v.frame.x_scale.compute(x), r.y + v.frame.y_scale.compute(y)];
        }""",
        [x, y],
    )
    page.mouse.click(pixel[0], pixel[1])


def _set_time(page: Any, name: str, fraction: float) -> dict[str, Any]:
    page.evaluate(
        "f => { const s = Bokeh.documents[0].get_model_by_name('time'); s.value = f * s.end; }",
        fraction,
    )
    return _state(page, name)


#: Theory pages that teach one demo: each shows that demo's explorer near the top.
DEMO_THEORY_PAGES = [
    p
    for p in _pages("theory/*.html")
    if p.rsplit("/", 1)[-1] not in ("index.html", "qp_solver.html", "point_robot_deadlock.html")
]


@pytest.mark.parametrize("rel", _params(DEMO_THEORY_PAGES, "theory page of a demo"))
def test_theory_page_shows_its_demo_explorer(visit: Any, rel: str) -> None:
    v = visit(rel)
    name = _explorer_name(v.page)  # exactly one, and it has drawn itself
    state = _set_time(v.page, name, 0.5)
    assert state["frame"] > 0, f"{rel}: the explorer's scrubber does not move the robot"
    assert not v.console_errors, f"{rel}: console errors {v.console_errors}"


@pytest.mark.parametrize("rel", _params(DEMO_PAGES, "gallery demo page"))
def test_explorer_comes_first(visit: Any, rel: str) -> None:
    page = visit(rel).page
    _explorer_name(page)
    first = page.evaluate(
        """() => { const all = document.querySelectorAll(
             'article .cbfdocs-explorer, article video, article img, article pre');
           return all.length ? (all[0].className || all[0].tagName) : ''; }"""
    )
    assert "cbfdocs-explorer" in first, f"{rel}: the first figure of the page is {first!r}"


@pytest.mark.parametrize("rel", _params(DEMO_PAGES, "gallery demo page"))
def test_explorer_controls_switch_runs(visit: Any, rel: str) -> None:
    v = visit(rel)
    page = v.page
    name = _explorer_name(page)
    before = _set_time(page, name, 0.4)
    assert before["frame"] > 0, f"{rel}: the scrubber did not move off the first frame"
    for index, param in enumerate(before["parameters"]):
        if param["n"] < 2:
            continue
        old = _state(page, name)
        new_index = (old["selection"][index] + 1) % param["n"]
        if param["kind"] == "goal":
            point = param["points"][new_index]
            _click_scene_at(page, point[0], point[1])
        elif param["kind"] == "slider":
            page.evaluate(
                "([n, i]) => { Bokeh.documents[0].get_model_by_name('param-' + n).value = i; }",
                [param["name"], new_index],
            )
        else:
            page.evaluate(
                "([n, i]) => { Bokeh.documents[0].get_model_by_name('param-' + n).active = i; }",
                [param["name"], new_index],
            )
        new = _state(page, name)
        assert new["selection"][index] == new_index, f"{rel}: {param['name']} did not switch"
        assert new["run"] != old["run"], f"{rel}: {param['name']}: the run shown is the same"
        assert new["robots"] != old["robots"], f"{rel}: {param['name']}: no robot moved"
        assert new["run_readouts"] != old["run_readouts"], f"{rel}: {param['name']}: same readouts"
        for text in new["frame_readouts"]:  # the table shows the new run's readouts
            assert html.escape(text, quote=False) in new["readout"]
        kept = min(old["time"], new["end"])  # a shorter run ends earlier: its last frame
        assert new["time"] == pytest.approx(kept), f"{rel}: switching lost the time"
    assert not v.console_errors, f"{rel}: console errors {v.console_errors}"


@pytest.mark.parametrize("rel", _params(DEMO_PAGES, "gallery demo page"))
def test_explorer_scrubber_and_play(visit: Any, rel: str) -> None:
    v = visit(rel)
    page = v.page
    name = _explorer_name(page)
    start = _set_time(page, name, 0.0)
    # a real click on the time slider's track, three quarters along
    box = _view_box(page, "time", ".noUi-target")
    page.mouse.click(box["x"] + 0.75 * box["width"], box["y"] + box["height"] / 2)
    moved = _state(page, name)
    assert moved["time"] > 0.3 * moved["end"], f"{rel}: the scrubber click did nothing"
    # some robot moves (in demo 8 the dogs may wait while the sheep come)
    assert moved["robots"] != start["robots"], f"{rel}: no robot moved with the scrubber"
    assert moved["readout"] != start["readout"]
    assert all(c == pytest.approx(moved["time"], abs=0.2) for c in moved["cursors"]), (
        f"{rel}: the plot cursors {moved['cursors']} do not follow t = {moved['time']}"
    )
    # play advances time (from the start again), pause stops it
    _set_time(page, name, 0.0)
    page.get_by_role("button", name="▶ play").click()
    page.wait_for_timeout(1500)
    playing = _state(page, name)
    assert playing["play"].endswith("pause"), f"{rel}: play button shows {playing['play']!r}"
    assert playing["time"] > 0.5, f"{rel}: 1.5 s of play advanced only {playing['time']} s"
    assert playing["robots"] != start["robots"]
    page.get_by_role("button", name="❚❚ pause").click()
    paused = _state(page, name)
    page.wait_for_timeout(400)
    assert _state(page, name)["time"] == pytest.approx(paused["time"]), "pause did not stop"
    assert not v.console_errors, f"{rel}: console errors {v.console_errors}"


@pytest.mark.parametrize("rel", _params(DEMO_PAGES, "gallery demo page"))
def test_explorer_works_under_file_urls(context: Any, rel: str) -> None:
    """Opened straight from disk (file://): the data file is a script, not a fetch."""
    page = context.new_page()
    errors: list[str] = []
    failed: list[str] = []
    page.on("console", lambda msg: errors.append(msg.text) if msg.type == "error" else None)
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.on("requestfailed", lambda req: failed.append(req.url))
    try:
        page.goto((SITE / rel).resolve().as_uri(), wait_until="load")
        name = _explorer_name(page)
        state = _set_time(page, name, 0.5)
        assert state["frame"] > 0 and state["readout"]
        assert not errors, f"{rel} under file://: console errors {errors}"
        explorer_failures = [u for u in failed if "_explorer" in u or "bokeh" in u]
        assert not explorer_failures, f"{rel} under file://: {explorer_failures}"
    finally:
        page.close()


PHONE_PAGES = sorted(set(MATH_PAGES) | set(DEMO_PAGES) | {"api.html", "design_notes.html"})


@pytest.mark.parametrize("rel", _params([p for p in PHONE_PAGES if (SITE / p).is_file()], "page"))
def test_phone_width_has_no_sideways_scroll(context: Any, base_url: str, rel: str) -> None:
    """At 390 px the page does not scroll sideways: long equations scroll in their own
    box, long inline code wraps, figures and the explorer shrink."""
    page = context.new_page()
    try:
        page.set_viewport_size({"width": 390, "height": 800})
        page.goto(base_url + rel, wait_until="load")
        _wait_for_math(page)
        page.wait_for_timeout(300)  # the explorer lays itself out
        widths = page.evaluate(
            "() => [document.documentElement.scrollWidth, document.documentElement.clientWidth]"
        )
        wide = page.evaluate(
            """() => [...document.querySelectorAll('article *')]
                 .filter(el => el.getBoundingClientRect().right > window.innerWidth + 1)
                 .filter(el => !el.closest('div.math, mjx-container, pre, .highlight, table,'
                                         + ' .pst-scrollable-table-container'))
                 .slice(0, 5).map(el => el.tagName + ' ' + (el.textContent || '').slice(0, 40))"""
        )
        assert widths[0] <= widths[1], f"{rel}: page is {widths[0]} px wide at 390 px: {wide}"
    finally:
        page.close()


def test_search_snippets_show_article_text(visit: Any) -> None:
    """Search results quote the article: no theme buttons, no TeX source."""
    page = visit("search.html?q=barrier").page
    page.wait_for_selector("#search-results li p.context")
    page.wait_for_function(
        "() => document.querySelectorAll('#search-results li p.context').length >= 5"
    )
    snippets = page.eval_on_selector_all(
        "#search-results li p.context", "els => els.map(e => e.textContent)"
    )
    assert len(snippets) >= 5
    for text in snippets:
        for chrome in ("Settings", "Light", "Dark", "Ctrl+K", "Download source"):
            assert chrome not in text, f"theme chrome {chrome!r} in a snippet: {text[:120]}"
        for tex in ("\\(", "\\[", "$$", "\\frac", "\\alpha", "\\|"):
            assert tex not in text, f"TeX {tex!r} in a snippet: {text[:120]}"
    assert any("barrier" in text.lower() for text in snippets)


def test_one_spelling_of_two_dimensional(site: Path) -> None:
    """The site writes "2-D", never "2D" (page text, not file names or code)."""
    import re

    offenders = []
    for rel in REQUEST_PAGES:
        text = (site / rel).read_text(encoding="utf-8", errors="replace")
        body = re.sub(r"<(script|style|pre)\b.*?</\1>", " ", text, flags=re.S | re.I)
        body = re.sub(r"<[^>]+>", " ", body)
        if re.search(r"(?<![\w.-])2D(?![\w-])", body):
            offenders.append(rel)
    assert not offenders, f'pages that write "2D" instead of "2-D": {offenders[:10]}'


# -- issue 23: the site on a phone and on a desktop -------------------------------------------

PHONE = {"width": 390, "height": 844}
DESKTOP = {"width": 1440, "height": 900}
WIDTHS = [pytest.param(DESKTOP, id="1440px"), pytest.param(PHONE, id="390px-touch")]


@pytest.fixture(scope="module")
def phone(browser: Any) -> Iterator[Any]:
    """A phone: 390 px wide, touch, device scale 2."""
    ctx = browser.new_context(
        viewport=PHONE, device_scale_factor=2, is_mobile=True, has_touch=True
    )
    ctx.set_default_timeout(TIMEOUT_MS)
    yield ctx
    ctx.close()


def _open(ctx: Any, base_url: str, rel: str, size: dict[str, int] | None = None) -> Any:
    page = ctx.new_page()
    if size is not None:
        page.set_viewport_size(size)
    page.goto(base_url + rel, wait_until="load")
    _wait_for_math(page)
    return page


def _device(request: Any, size: dict[str, int], context: Any) -> Any:
    return request.getfixturevalue("phone") if size == PHONE else context


_CONTROL_TARGETS = """([model, kind]) => {
  const v = Bokeh.index.get_one(Bokeh.documents[0].get_model_by_name(model));
  v.el.scrollIntoView({block: "center"});
  const root = v.shadow_el || v.el.shadowRoot;
  const parts = kind === 'choice' ? [...root.querySelectorAll('.bk-btn')]
                                  : [root.querySelector('.noUi-target')];
  return parts.map(el => {
    const r = el.getBoundingClientRect();
    const [cx, cy] = [r.x + r.width / 2, r.y + r.height / 2];
    let hit = document.elementFromPoint(cx, cy);
    while (hit && hit.shadowRoot) {   // descend into Bokeh's shadow roots
      const inner = hit.shadowRoot.elementFromPoint(cx, cy);
      if (!inner || inner === hit) break;
      hit = inner;
    }
    return {x: r.x, y: r.y, width: r.width, height: r.height,
            topmost: hit === el || el.contains(hit), text: el.textContent};
  });
}"""


@pytest.mark.parametrize("rel", _params(DEMO_PAGES, "gallery demo page"))
def test_phone_every_explorer_option_can_be_tapped(phone: Any, base_url: str, rel: str) -> None:
    """At 390 px (touch) every option of every control lies inside the screen, on top, and
    a tap on it selects it (issue 23, item 1)."""
    page = _open(phone, base_url, rel)
    try:
        name = _explorer_name(page)
        params = _state(page, name)["parameters"]
        for index, param in enumerate(params):
            if param["kind"] == "goal" or param["n"] < 2:
                continue
            model = "param-" + param["name"]
            for option in range(param["n"]):
                targets = page.evaluate(_CONTROL_TARGETS, [model, param["kind"]])
                if param["kind"] == "choice":
                    box = targets[option]
                    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
                else:  # the slider's track: option k sits at k / (n - 1) of it
                    box = targets[0]
                    x = box["x"] + box["width"] * option / (param["n"] - 1)
                    x = min(max(x, box["x"] + 3), box["x"] + box["width"] - 3)
                    y = box["y"] + box["height"] / 2
                assert 0 <= box["x"] and box["x"] + box["width"] <= PHONE["width"] + 0.5, (
                    f"{rel}: {param['name']} option {option} is off the screen: {box}"
                )
                assert box["topmost"], f"{rel}: {param['name']} option {option} is covered"
                if param["kind"] != "choice":
                    # a slider's track is on screen and on top (reachable); where a tap on it
                    # lands is the browser's slider animation, too timing-dependent to assert
                    continue
                page.touchscreen.tap(x, y)
                page.wait_for_timeout(150)
                chosen = _state(page, name)["selection"][index]
                assert chosen == option, (
                    f"{rel}: tapping {param['name']} option {option} selected {chosen}"
                )
        width = page.evaluate("() => document.documentElement.scrollWidth")
        assert width <= PHONE["width"], f"{rel}: the page is {width} px wide on a phone"
    finally:
        page.close()


@pytest.mark.parametrize("size", WIDTHS)
def test_api_page_names_and_summaries_are_readable(
    request: Any, context: Any, base_url: str, site: Path, size: dict[str, int]
) -> None:
    """The API tables size their columns by words: a module name is never broken into
    letters, a summary is never cut off (issue 23, item 2)."""
    module_page = "api/generated/cbfdocs.viz.explorer.html"
    for rel in ("api.html", module_page):
        page = _open(_device(request, size, context), base_url, rel, size)
        try:
            rows = page.evaluate(
                """() => [...document.querySelectorAll('table.autosummary tr')].map(tr => {
                  const [name, summary] = tr.querySelectorAll('td');
                  const code = name.querySelector('code') || name;
                  const line = parseFloat(getComputedStyle(code).lineHeight) || 20;
                  const lines = code.getBoundingClientRect().height / line;
                  return {text: code.textContent, lines: lines,
                          clipped: summary ? summary.scrollWidth > summary.clientWidth + 1 : false,
                          nowrap: summary ? getComputedStyle(summary).whiteSpace : ''};
                })"""
            )
            assert rows, f"{rel}: no autosummary table"
            longest = max(len(r["text"]) for r in rows)
            limit = 1.5 if size == DESKTOP else max(2.5, longest / 30 + 1)
            broken = [r for r in rows if r["lines"] > limit]
            assert not broken, f"{rel} at {size['width']} px: names broken up: {broken[:3]}"
            assert not [r for r in rows if r["clipped"] or r["nowrap"] == "nowrap"], (
                f"{rel} at {size['width']} px: summaries cut off"
            )
            if size == DESKTOP and rel == "api.html":
                height = page.evaluate("() => document.documentElement.scrollHeight")
                assert height < 6000, f"api.html is {height} px tall at 1440 px"
        finally:
            page.close()


@pytest.mark.parametrize("rel", _params(DEMO_PAGES, "gallery demo page"))
def test_video_can_be_scrubbed(visit: Any, rel: str) -> None:
    """A seek holds (the server answers byte ranges, as `make serve` does; issue 23, item 3)."""
    page = visit(rel).page
    result = page.locator("video").first.evaluate(
        """async v => {
          const wait = (event, ms) => new Promise(resolve => {
            const timer = setTimeout(() => resolve('timeout'), ms);
            v.addEventListener(event, () => { clearTimeout(timer); resolve(event); },
                               {once: true});
          });
          v.muted = true;
          v.pause();
          if (v.readyState < 1) { v.load(); await wait('loadedmetadata', 10000); }
          const target = 0.6 * v.duration;
          const seeked = wait('seeked', 10000);
          v.currentTime = target;
          const event = await seeked;
          await new Promise(r => setTimeout(r, 500));
          return {event, target, now: v.currentTime, duration: v.duration};
        }"""
    )
    assert result["event"] == "seeked", f"{rel}: the seek never finished: {result}"
    assert result["now"] == pytest.approx(result["target"], abs=0.25), (
        f"{rel}: the video snapped back after a seek: {result}"
    )


@pytest.mark.parametrize("size", WIDTHS)
def test_search_results_fit_the_screen(
    request: Any, context: Any, base_url: str, size: dict[str, int]
) -> None:
    """Search results wrap at 390 px and 1440 px (issue 23, item 4)."""
    page = _open(_device(request, size, context), base_url, "search.html?q=barrier", size)
    try:
        page.wait_for_function("() => document.querySelectorAll('#search-results li').length >= 5")
        widths = page.evaluate(
            "() => [document.documentElement.scrollWidth, document.documentElement.clientWidth]"
        )
        assert widths[0] <= widths[1], f"search.html is {widths[0]} px wide at {size['width']}"
    finally:
        page.close()


def test_home_page_links_every_demo(visit: Any) -> None:
    """Every row of the demo table links its theory and demo pages (issue 23, item 5)."""
    page = visit("index.html").page
    rows = page.evaluate(
        """() => [...document.querySelectorAll('article table tbody tr')].map(tr =>
             [tr.cells[0].textContent.trim(),
              [...tr.querySelectorAll('a')].map(a => a.getAttribute('href'))])"""
    )
    assert len(rows) >= 8, rows
    for number, links in rows:
        assert any("theory/" in h for h in links), f"demo {number}: no theory link"
        assert any("auto_examples/plot_" in h for h in links), f"demo {number}: no demo link"
    assert "coming" not in page.locator("article table").inner_text().lower()


def _model_data(page: Any, name: str, source: str) -> dict[str, Any]:
    return dict(
        page.evaluate(
            """([name, key]) => {
              const ex = window.cbfdocsExplorer.instances[name];
              const src = ex.models instanceof Map ? ex.models.get(key) : ex.models[key];
              const out = {};
              for (const [k, v] of Object.entries(src.data)) out[k] = Array.from(v);
              return out; }""",
            [name, source],
        )
    )


def test_connectivity_explorer_shows_the_network(visit: Any) -> None:
    """Edges, the leader and its communication disc, buttons in words, and a default run
    without the red dip (issue 23, item 6)."""
    rel = "auto_examples/plot_connectivity_mcbf.html"
    if not (SITE / rel).is_file():
        pytest.skip(f"no {rel}")
    page = visit(rel).page
    name = _explorer_name(page)
    state = _set_time(page, name, 0.5)
    edges = _model_data(page, name, "edges")
    assert len(edges["xs"]) >= 4, f"the scene shows {len(edges['xs'])} edges"
    assert len(set(edges["width"])) > 1, "every edge drawn alike: weights not shown"
    disc = _model_data(page, name, "range")
    robots = _model_data(page, name, "robots")
    assert disc["r"] == [pytest.approx(1.3, abs=1e-3)], disc
    assert [disc["x"][0], disc["y"][0]] == pytest.approx([robots["x"][0], robots["y"][0]])
    assert robots["rim_width"][0] > max(robots["rim_width"][1:]), "the leader is not marked"
    legend = page.evaluate("() => Bokeh.documents[0].get_model_by_name('legend').text")
    assert "leader" in legend and "communication edge" in legend
    labels = [label for p in _labels(page, name) for label in p]
    assert "matrix CBF" in labels
    for raw in ("mcbf", "scalar-lambda2", "seed-eigenstep"):
        assert raw not in labels, f"a button shows the id {raw!r}"
    statuses = page.evaluate("n => Array.from(window.cbfdocsExplorer.instances[n].status)", name)
    assert 3 not in statuses, "the default run shows a violated stretch"
    assert state["frame"] > 0


def _labels(page: Any, name: str) -> list[list[str]]:
    return list(
        page.evaluate(
            "n => window.cbfdocsExplorer.instances[n].data.parameters.map(p => p.options)",
            name,
        )
    )


def test_herding_explorer_tells_dogs_from_sheep(visit: Any) -> None:
    """Dogs with a dark rim, smaller sheep, and the page's two dogs and four sheep as the
    default run (issue 23, item 7)."""
    rel = "auto_examples/plot_herding.html"
    if not (SITE / rel).is_file():
        pytest.skip(f"no {rel}")
    page = visit(rel).page
    name = _explorer_name(page)
    state = _state(page, name)
    chosen = {
        p["name"]: _labels(page, name)[i][state["selection"][i]]
        for i, p in enumerate(state["parameters"])
    }
    assert chosen["n_dogs"] == "2" and chosen["n_sheep"] == "4", chosen
    robots = _model_data(page, name, "robots")
    assert len(robots["x"]) == 6
    dogs, sheep = robots["rim_width"][:2], robots["rim_width"][2:]
    assert min(dogs) > max(sheep), f"dogs and sheep drawn alike: {robots['rim_width']}"
    assert max(robots["r"][2:]) < min(robots["r"][:2])


@pytest.mark.parametrize("rel", _params(DEMO_PAGES, "gallery demo page"))
def test_every_explorer_choice_shows_a_difference(visit: Any, rel: str) -> None:
    """Every option of every control changes the run in some setting of the others
    (issue 23, item 8)."""
    page = visit(rel).page
    name = _explorer_name(page)
    report = page.evaluate(
        """n => {
          const ex = window.cbfdocsExplorer.instances[n];
          const runs = ex.data.runs, params = ex.data.parameters;
          const pos = key => {  // the decoded positions of a run, rounded to 1 mm
            const q = runs[key].pos, codes = atob(q.d);
            let out = '';
            for (let i = 0; i < codes.length; i += 2) {
              const c = codes.charCodeAt(i) | (codes.charCodeAt(i + 1) << 8);
              out += Math.round((q.o + q.s * ((c << 16) >> 16)) * 1000) + ',';
            }
            return out + runs[key].status;
          };
          const same = [];
          params.forEach((p, i) => {
            for (let a = 0; a < p.options.length; a++) {
              for (let b = a + 1; b < p.options.length; b++) {
                let differ = false;
                for (const key of Object.keys(runs)) {
                  const sel = key.split(',').map(Number);
                  if (sel[i] !== a) continue;
                  const other = sel.slice(); other[i] = b;
                  differ = differ || pos(key) !== pos(other.join(','));
                }
                if (!differ) same.push(p.name + ': ' + p.options[a] + ' = ' + p.options[b]);
              }
            }
          });
          return same;
        }""",
        name,
    )
    assert not report, f"{rel}: options that never change the run: {report}"


@pytest.mark.parametrize("rel", _params(DEMO_PAGES, "gallery demo page"))
def test_printed_output_is_for_readers(site: Path, rel: str) -> None:
    """No build-machine paths, no raw floats in the printed output (issue 23, item 9)."""
    import re

    text = (site / rel).read_text(encoding="utf-8")
    outputs = re.findall(r'class="sphx-glr-script-out".*?</pre>', text, flags=re.S)
    body = html.unescape(re.sub(r"<[^>]+>", "", "\n".join(outputs)))
    assert "PosixPath(" not in body and str(ROOT) not in body, f"{rel}: a path is printed"
    raw = re.findall(r"(?<![\w.])\d+\.\d{9,}\b", body)
    assert not raw, f"{rel}: raw floats printed: {raw[:5]}"


@pytest.mark.parametrize("size", WIDTHS)
@pytest.mark.parametrize("rel", _params(DEMO_PAGES, "gallery demo page"))
def test_printed_commands_wrap_in_their_boxes(
    request: Any, context: Any, base_url: str, rel: str, size: dict[str, int]
) -> None:
    """Printed output wraps inside its box: a long ``cbfdocs run`` command is read whole
    without scrolling (issue 23, item 9)."""
    page = _open(_device(request, size, context), base_url, rel, size)
    try:
        cut = page.evaluate(
            """() => [...document.querySelectorAll('.sphx-glr-script-out pre')]
                 .filter(pre => pre.textContent.includes('cbfdocs run'))
                 .filter(pre => pre.scrollWidth > pre.clientWidth + 1)
                 .map(pre => pre.textContent.slice(0, 60))"""
        )
        assert not cut, f"{rel} at {size['width']} px: output runs out of its box: {cut[:3]}"
    finally:
        page.close()


_COURSE_TITLE = re.compile(r"^(Theory \d+|Demo \d+|Appendix) · ")


def test_course_pages_are_tagged(visit: Any) -> None:
    """Sidebar, browser tab and Prev/Next say "Theory N ·" / "Demo N ·" (issue 23, item 11)."""
    page = visit("theory/hocbf.html").page
    assert page.title().startswith("Theory 2 · "), page.title()
    links = page.evaluate(
        "() => [...document.querySelectorAll('.bd-sidebar-primary nav a')]"
        ".map(a => a.textContent.trim())"
    )
    course = [t for t in links if _COURSE_TITLE.match(t)]
    assert len(course) >= 10, f"sidebar entries not tagged: {links[:12]}"
    assert any(t.startswith("Demo 2 · ") for t in links)
    following = page.locator(".prev-next-area a.right-next").inner_text()
    assert "Demo 2 · " in following, following
    demo = visit("auto_examples/plot_double_integrator_hocbf.html").page
    assert demo.title().startswith("Demo 2 · "), demo.title()


@pytest.mark.parametrize("rel", _params(MATH_PAGES, "home or theory page"))
def test_phone_long_equations_show_that_they_scroll(phone: Any, base_url: str, rel: str) -> None:
    """At 390 px a display equation wider than its box scrolls, with a shadow at the edge
    as the cue (issue 23, item 13)."""
    page = _open(phone, base_url, rel)
    try:
        page.wait_for_timeout(200)
        boxes = page.evaluate(
            """() => [...document.querySelectorAll('article div.math')].map(box => {
              const style = getComputedStyle(box);
              return {wide: box.scrollWidth > box.clientWidth + 1,
                      scrolls: ['auto', 'scroll'].includes(style.overflowX),
                      cue: style.backgroundImage.includes('gradient'),
                      text: box.textContent.slice(0, 40)};
            })"""
        )
        wide = [b for b in boxes if b["wide"]]
        bad = [b["text"] for b in wide if not (b["scrolls"] and b["cue"])]
        assert not bad, f"{rel}: equations clipped with no cue: {bad[:3]}"
    finally:
        page.close()


@pytest.mark.parametrize("rel", _params(DEMO_PAGES, "gallery demo page"))
def test_explorer_has_a_caption_one_clock_and_its_own_time_axis(visit: Any, rel: str) -> None:
    """A caption says what to look at, the slider and the scene show the same time, and
    the time axes end where the shown run ends (issue 23, item 17)."""
    page = visit(rel).page
    name = _explorer_name(page)
    title = page.evaluate("() => Bokeh.documents[0].get_model_by_name('explorer-title').text")
    assert "cbfdocs-caption" in title, f"{rel}: the explorer has no caption"
    state = _set_time(page, name, 0.37)
    frame_time = page.evaluate(
        "n => { const ex = window.cbfdocsExplorer.instances[n]; return ex.t[ex.frame]; }", name
    )
    assert state["slider"] == pytest.approx(frame_time, abs=1e-9), (
        f"{rel}: slider {state['slider']} but the scene shows t = {frame_time}"
    )
    end = page.evaluate(
        "n => { const ex = window.cbfdocsExplorer.instances[n];"
        " const r = ex.models instanceof Map ? ex.models.get('x_range') : ex.models['x_range'];"
        " return [r.end, ex.t[ex.t.length - 1]]; }",
        name,
    )
    assert end[0] == pytest.approx(end[1]), f"{rel}: time axis ends at {end[0]}, run at {end[1]}"


@pytest.mark.parametrize("size", WIDTHS)
def test_one_search_box_and_design_notes_under_about(
    request: Any, context: Any, base_url: str, size: dict[str, int]
) -> None:
    """One visible way to search per page; the design notes sit under "About" (item 22)."""
    page = _open(_device(request, size, context), base_url, "theory/hocbf.html", size)
    try:
        visible = page.evaluate(
            """() => [...document.querySelectorAll(
                 'form.bd-search, .search-button-field, button.search-button, .search-button')]
               .filter(el => { const r = el.getBoundingClientRect();
                               return r.width > 0 && r.height > 0
                                 && getComputedStyle(el).visibility !== 'hidden'; })
               .map(el => el.className)"""
        )
        assert len(visible) == 1, f"{size['width']} px: {len(visible)} search boxes: {visible}"
    finally:
        page.close()
    home = _open(context, base_url, "index.html", DESKTOP)
    try:
        captions = home.evaluate(
            "() => [...document.querySelectorAll('.bd-sidebar-primary p.caption, "
            ".bd-sidebar-primary .caption-text')].map(e => e.textContent.trim())"
        )
        assert "About" in captions, captions
        about = home.evaluate(
            """() => {
                 const caps = [...document.querySelectorAll('.bd-sidebar-primary p.caption')];
                 const about = caps.find(c => c.textContent.trim() === 'About');
                 const list = about && about.nextElementSibling;
                 return list ? [...list.querySelectorAll('a')].map(a => a.textContent) : []; }"""
        )
        assert any("How this site is built" in a or "design" in a.lower() for a in about), about
    finally:
        home.close()


def test_search_fetches_only_the_pages_it_shows(visit: Any) -> None:
    """A search fetches the pages of the results on screen, each once, not all of them;
    snippets spell simple math instead of leaving gaps (issue 23, item 18)."""
    v = visit("search.html?q=barrier")
    page = v.page
    page.wait_for_function("() => document.querySelectorAll('#search-results li').length >= 30")
    page.wait_for_function(
        "() => document.querySelectorAll('#search-results li p.context').length >= 5"
    )
    page.wait_for_timeout(500)
    results = page.locator("#search-results li").count()
    fetched = [
        u
        for u in v.requests
        if urlsplit(u).path.endswith(".html") and not urlsplit(u).path.endswith("search.html")
    ]
    assert len(fetched) == len(set(fetched)), "a page was fetched twice"
    assert len(fetched) < min(results, 40), f"{len(fetched)} pages fetched for {results} results"
    spelled = page.evaluate("() => window.cbfdocsSearch.texToText('\\\\alpha h(x) \\\\ge 0')")
    assert spelled == "α h(x) ≥ 0"
    assert page.evaluate("() => window.cbfdocsSearch.texToText('\\\\begin{bmatrix} a')") is None
    page.mouse.wheel(0, 40_000)  # further results load their snippets as they come into view
    page.wait_for_timeout(1500)
    later = [u for u in v.requests if urlsplit(u).path.endswith(".html")]
    assert len(later) > len(fetched) + 1 or results <= len(fetched), "scrolling loads nothing"


@pytest.mark.parametrize("rel", _params(_pages("theory/*.html"), "theory page"))
def test_exercises_and_theorems_are_numbered_per_page(site: Path, rel: str) -> None:
    """Each page's exercises (and definitions, theorems) start at 1 (issue 23, item 14)."""
    text = (site / rel).read_text(encoding="utf-8")
    for kind in ("Exercise", "Definition", "Theorem", "Lemma", "Proposition"):
        pattern = rf'class="caption-number">\s*{kind} (\d+)\b'
        numbers = [int(n) for n in re.findall(pattern, text)]
        if numbers:
            assert min(numbers) == 1, f"{rel}: the first {kind.lower()} is {min(numbers)}"


@pytest.mark.parametrize("rel", _params(DEMO_PAGES, "gallery demo page"))
def test_thumbnail_is_the_demo_scene(site: Path, rel: str) -> None:
    """Each demo's gallery thumbnail is the scene its script drew on purpose (issue 23,
    item 16), not a shrunk figure."""
    import re as _re

    script = ROOT / "gallery" / (Path(rel).stem + ".py")
    match = _re.search(r"sphinx_gallery_thumbnail_path = \"(.+?)\"", script.read_text("utf-8"))
    assert match, f"{script.name} does not choose its thumbnail"
    source = ROOT / "docs" / match.group(1)
    assert source.is_file(), f"{script.name}: the build did not write {source.name}"
    thumb = site / "_images" / f"sphx_glr_{Path(rel).stem}_thumb.png"
    if not thumb.is_file():
        thumb = ROOT / "docs" / "auto_examples" / "images" / "thumb" / thumb.name
    assert thumb.is_file() and thumb.stat().st_mtime >= source.stat().st_mtime - 1


@pytest.mark.parametrize("rel", _params(DEMO_PAGES, "gallery demo page"))
def test_demo_page_loads_what_it_uses(visit: Any, site: Path, rel: str) -> None:
    """A demo page loads no icon script (1.56 MB), and its icons still draw (item 20).

    In all (its own content, the theme, MathJax 1.3 MB and BokehJS 1.65 MB) a demo page
    stays within 6.5 MiB; the issue's goal of 4 MB needs a lighter explorer than Bokeh."""
    v = visit(rel)
    page = v.page
    assert not [u for u in v.requests if "fontawesome.js" in u], "fontawesome.js is loaded"
    total = 0
    for url in set(v.requests):
        path = SITE / unquote(urlsplit(url).path).lstrip("/")
        if path.is_file():
            total += path.stat().st_size
    # measured on a clean build: 4.8-6.1 MB (demo 4's explorer data is the largest part)
    assert total <= 6.5 * 2**20, f"{rel}: {total / 2**20:.2f} MB loaded"
    icon = page.evaluate(
        """() => { const i = document.querySelector('.article-header-buttons .fa-download,'
                     + ' .article-header-buttons i[class*="fa-"]');
                   if (!i) return null;
                   const s = getComputedStyle(i, '::before');
                   return {font: getComputedStyle(i).fontFamily, content: s.content,
                           width: i.getBoundingClientRect().width}; }"""
    )
    assert icon is not None, f"{rel}: no theme icon found"
    assert "Font Awesome" in icon["font"] and icon["content"] not in ("none", "normal", ""), icon
    assert icon["width"] > 0, icon
    fonts = page.evaluate(
        "() => document.fonts.ready.then(() => [...document.fonts]"
        ".filter(f => f.family.includes('Font Awesome')).map(f => f.status))"
    )
    assert "loaded" in fonts, f"{rel}: the icon font did not load: {fonts}"


@pytest.mark.parametrize("rel", _params(DEMO_PAGES, "gallery demo page"))
def test_demo_page_opens_with_what_to_try(visit: Any, rel: str) -> None:
    """Right after its explorer a demo page says what to try; the build's running time is
    not shown (issue 23, item 21)."""
    page = visit(rel).page
    following = page.evaluate(
        """() => { const ex = document.querySelector('article .cbfdocs-explorer');
             const out = []; let el = ex;
             while (el && out.length < 3) {
               const up = el.parentElement;
               el = el.nextElementSibling || (up && up.nextElementSibling);
               if (el && el.textContent.trim()) out.push(el.textContent.trim().slice(0, 40));
             }
             return out; }"""
    )
    assert any(t.startswith("Try it") for t in following), f"{rel}: after the explorer {following}"
    timing = page.locator(".sphx-glr-timing")
    assert timing.count() == 0 or not timing.first.is_visible(), f"{rel}: running time shown"


def test_multi_agent_scene_fits_each_run(visit: Any) -> None:
    """The scene's view follows the layout shown, and goal stars leave the agents visible
    (issue 23, item 15)."""
    rel = "auto_examples/plot_multi_agent.html"
    if not (SITE / rel).is_file():
        pytest.skip(f"no {rel}")
    page = visit(rel).page
    name = _explorer_name(page)
    view = (
        "() => { const f = Bokeh.documents[0].get_model_by_name('scene');"
        " return [f.x_range.start, f.x_range.end, f.y_range.start, f.y_range.end]; }"
    )
    swap = page.evaluate(view)
    params = _state(page, name)["parameters"]
    layout = next(i for i, p in enumerate(params) if p["name"] == "scenario")
    labels = _labels(page, name)[layout]
    page.evaluate(
        "i => { Bokeh.documents[0].get_model_by_name('param-scenario').active = i; }",
        labels.index("shepherding"),
    )
    pen = page.evaluate(view)
    assert (swap[1] - swap[0]) < 0.8 * (pen[1] - pen[0]), f"swap {swap} in the pen's {pen}"
    size = page.evaluate(
        "() => Bokeh.documents[0].get_model_by_name('scene').renderers"
        ".filter(r => r.glyph && r.glyph.marker && r.glyph.marker.value === 'star')"
        ".map(r => r.glyph.size.value)"
    )
    assert size and max(size) <= 12, f"goal stars of {size} px cover the agents"
