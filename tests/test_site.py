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
