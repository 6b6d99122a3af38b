"""The site's own Sphinx extension that executes the theory notebooks ahead of reading.

A tiny Sphinx project with two MyST notebooks is built in a subprocess: both must be executed
by the pool (``docs/_ext/parallel_notebooks.py``) and then found in the cache by myst-nb, so
the pages show the outputs without myst-nb executing anything itself.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

DOCS_EXT = Path(__file__).resolve().parents[1] / "docs" / "_ext"

NOTEBOOK = """---
jupytext:
  text_representation:
    format_name: myst
kernelspec:
  display_name: Python 3
  language: python
  name: python3
---

# Page {n}

```{{code-cell}} python
print("answer", {n} * 7)
```
"""

CONF = f"""
import sys
sys.path.insert(0, {str(DOCS_EXT)!r})
extensions = ["myst_nb", "parallel_notebooks"]
exclude_patterns = ["_build"]
nb_execution_mode = "cache"
nb_execution_raise_on_error = True
"""


def write_project(root: Path) -> Path:
    """Write the tiny project: an index and two notebook pages; returns its source folder."""
    src = root / "src"
    src.mkdir()
    (src / "conf.py").write_text(CONF)
    (src / "index.md").write_text("# Home\n\n```{toctree}\npage1\npage2\n```\n")
    for n in (1, 2):
        (src / f"page{n}.md").write_text(NOTEBOOK.format(n=n))
    # A stale copy where an earlier build left page sources: must not be executed.
    stale = src / "_build" / "html" / "_sources"
    stale.mkdir(parents=True)
    (stale / "page1.md").write_text(NOTEBOOK.format(n=9))
    return src


def run_sphinx(src: Path, out: Path, workers: str) -> str:
    """Build the project in a fresh interpreter; returns the log (stdout and stderr)."""
    env = {"CBFDOCS_NOTEBOOK_WORKERS": workers, "PATH": str(Path(sys.executable).parent)}
    result = subprocess.run(
        [sys.executable, "-m", "sphinx", "-b", "html", "-W", str(src), str(out)],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    log = result.stdout + result.stderr
    assert result.returncode == 0, log
    return log


def test_notebooks_run_ahead_and_myst_nb_uses_the_cache(tmp_path: Path) -> None:
    out = tmp_path / "build" / "html"
    log = run_sphinx(write_project(tmp_path), out, workers="2")
    assert "executing 2 notebooks ahead of reading (2 workers)" in log
    assert "page1.md: executed in" in log and "page2.md: executed in" in log
    assert log.count("Using cached notebook") == 2, log
    assert "Executing notebook using" not in log, "myst-nb executed a page itself"
    assert "answer 7" in (out / "page1.html").read_text()
    assert "answer 14" in (out / "page2.html").read_text()


def test_switched_off_leaves_execution_to_myst_nb(tmp_path: Path) -> None:
    out = tmp_path / "build" / "html"
    log = run_sphinx(write_project(tmp_path), out, workers="0")
    assert "ahead of reading" not in log
    assert log.count("Executing notebook using") == 2, log
    assert "answer 14" in (out / "page2.html").read_text()


def test_course_tags_follow_the_course_order() -> None:
    sys.path.insert(0, str(DOCS_EXT))
    from course_titles import course_tags

    order = [
        "theory/point_robot",
        "theory/point_robot_deadlock",
        "auto_examples/plot_point_robot",
        "theory/hocbf",
        "auto_examples/plot_double_integrator_hocbf",
        "theory/qp_solver",
    ]
    assert course_tags(order) == {
        "theory/point_robot": "Theory 1",
        "theory/point_robot_deadlock": "Theory 1",
        "auto_examples/plot_point_robot": "Demo 1",
        "theory/hocbf": "Theory 2",
        "auto_examples/plot_double_integrator_hocbf": "Demo 2",
        "theory/qp_solver": "Appendix",
    }


def test_serve_site_parses_byte_ranges() -> None:
    sys.path.insert(0, str(DOCS_EXT))
    import pytest
    from serve_site import parse_range

    assert parse_range("bytes=0-499", 1000) == (0, 499)
    assert parse_range("bytes=500-", 1000) == (500, 999)
    assert parse_range("bytes=-200", 1000) == (800, 999)
    assert parse_range("bytes=900-5000", 1000) == (900, 999)
    assert parse_range("bytes=10-20, 30-40", 1000) == (10, 20)  # the first range only
    assert parse_range("items=0-1", 1000) is None
    assert parse_range("bytes=-", 1000) is None
    with pytest.raises(ValueError):
        parse_range("bytes=1000-", 1000)
    with pytest.raises(ValueError):
        parse_range("bytes=20-10", 1000)


def test_serve_site_answers_ranges_over_http(tmp_path: Path) -> None:
    """The server of `make serve`: 206 with the asked bytes, 416 past the end, 200 without."""
    import threading
    import urllib.error
    import urllib.request

    sys.path.insert(0, str(DOCS_EXT))
    from serve_site import make_server

    data = bytes(range(256)) * 40
    (tmp_path / "index.html").write_text("<p>site</p>", encoding="utf-8")
    (tmp_path / "video.mp4").write_bytes(data)
    server = make_server(tmp_path, "127.0.0.1", 0, quiet=True)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    url = f"http://127.0.0.1:{server.server_address[1]}/video.mp4"
    try:
        request = urllib.request.Request(url, headers={"Range": "bytes=1000-1099"})
        with urllib.request.urlopen(request) as response:
            assert response.status == 206
            assert response.headers["Content-Range"] == f"bytes 1000-1099/{len(data)}"
            assert response.read() == data[1000:1100]
        with urllib.request.urlopen(url) as response:
            assert response.status == 200 and response.headers["Accept-Ranges"] == "bytes"
            assert response.read() == data
        past = urllib.request.Request(url, headers={"Range": f"bytes={len(data)}-"})
        try:
            urllib.request.urlopen(past)
            raise AssertionError("a range past the end was answered")
        except urllib.error.HTTPError as error:
            assert error.code == 416
    finally:
        server.shutdown()
        server.server_close()


def test_make_serve_uses_the_range_server() -> None:
    makefile = (DOCS_EXT.parents[1] / "Makefile").read_text(encoding="utf-8")
    serve = makefile.split("\nserve:", 1)[1].split("\n\n", 1)[0]
    assert "docs/_ext/serve_site.py" in serve and "http.server" not in serve
