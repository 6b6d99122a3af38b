"""The hosted site: its publishing configuration, and what every built page carries for it.

Three groups of checks:

- the configuration (``.github/workflows/pages.yml``, ``.readthedocs.yaml``,
  ``CITATION.cff``): valid against their published schemas with no network, and the
  validators do reject a broken copy; the workflow builds with the README's ``make html``;
- the hosting settings of ``docs/_ext/hosting.py`` (base URL, 404 prefix, page sources);
- the built site (``docs/_build/html``, as in ``test_site.py``, whose fixtures these reuse):
  the sitemap lists every page, every page has a description and an image for link previews,
  a "last updated" date, a source link and the licences, and the 404 page works at any depth
  when the site is served as GitHub Pages serves it.
"""

from __future__ import annotations

import functools
import http.server
import io
import os
import re
import subprocess
import sys
import threading
from collections.abc import Iterator
from datetime import date
from html.parser import HTMLParser
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit
from xml.etree import ElementTree

import pytest
import test_site as _site_tests  # also puts docs/_ext on the path
import tomllib
import yaml
from serve_site import QuietRangeRequestHandler

ROOT = Path(__file__).resolve().parents[1]
SITE = _site_tests.SITE
WORKFLOW = ROOT / ".github" / "workflows" / "pages.yml"
RTD = ROOT / ".readthedocs.yaml"
CITATION = ROOT / "CITATION.cff"
BIN = Path(sys.executable).parent

sys.path.insert(0, str(ROOT / "docs" / "_ext"))
import hosting  # noqa: E402

# The built-site fixtures of test_site.py (the site, a browser), reused here.
site = _site_tests.site
browser = _site_tests.browser

#: Pages left out of the sitemap on purpose: the 404 page and the generated pages that have
#: no source (search, the indices of Sphinx and of sphinx-proof).
NOT_DOCUMENTS = {"404.html", "search.html", "genindex.html", "py-modindex.html", "prf-prf.html"}
SITEMAP_NS = "http://www.sitemaps.org/schemas/sitemap/0.9"
SKIP_DIRS = ("_static/", "_sources/", "_downloads/", "_images/")


def _tool(name: str) -> str:
    path = BIN / name
    assert path.is_file(), f"{name} is not installed next to {sys.executable} (the dev extra)"
    return str(path)


#: An environment in which any download fails: every proxy is a closed local port.
OFFLINE_ENV = {
    **os.environ,
    **{
        k: "http://127.0.0.1:9" for k in ("HTTP_PROXY", "HTTPS_PROXY", "http_proxy", "https_proxy")
    },
    "NO_PROXY": "",
    "no_proxy": "",
}

#: (what, command without the file, the file): every check that `make check-config` runs.
CHECKS = [
    (
        "workflow schema",
        ["check-jsonschema", "--builtin-schema", "vendor.github-workflows"],
        WORKFLOW,
    ),
    (
        "workflow timeouts",
        ["check-jsonschema", "--builtin-schema", "custom.github-workflows-require-timeout"],
        WORKFLOW,
    ),
    ("actionlint", ["actionlint"], WORKFLOW),
    ("readthedocs schema", ["check-jsonschema", "--builtin-schema", "vendor.readthedocs"], RTD),
    (
        "citation schema",
        ["check-jsonschema", "--builtin-schema", "vendor.citation-file-format"],
        CITATION,
    ),
]


def _run_check(command: list[str], path: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [_tool(command[0]), *command[1:], str(path)],
        capture_output=True,
        text=True,
        env=OFFLINE_ENV,
        cwd=ROOT,
        timeout=120,
        check=False,
    )


# -- the configuration ------------------------------------------------------------------------


@pytest.mark.parametrize(("what", "command", "path"), CHECKS, ids=[c[0] for c in CHECKS])
def test_config_is_valid_offline(what: str, command: list[str], path: Path) -> None:
    """Each check passes with every download made impossible: the schemas are vendored."""
    result = _run_check(command, path)
    assert result.returncode == 0, f"{what}: {path.name}\n{result.stdout}\n{result.stderr}"


def test_make_check_config_is_part_of_make_test() -> None:
    makefile = (ROOT / "Makefile").read_text(encoding="utf-8")
    test_rule = re.search(r"^test:(.*)$", makefile, flags=re.M)
    assert test_rule and "check-config" in test_rule.group(1).split()
    rule = re.search(r"^check-config:.*\n((?:\t.*\n)+)", makefile, flags=re.M)
    assert rule, "no check-config rule in the Makefile"
    for _what, command, _path in CHECKS:
        assert command[-1] in rule.group(1), f"make check-config does not run {command}"
    assert "--builtin-schema" in makefile and "--schemafile" not in rule.group(1)


#: (check, a replacement that breaks the file): each must make that check fail.
BROKEN = [
    ("workflow schema", "    runs-on: ubuntu-24.04\n    timeout-minutes: 60", "    runs_on: x"),
    ("workflow timeouts", "    timeout-minutes: 10\n", ""),
    ("actionlint", "steps.pages.outputs.base_url", "steps.page.outputs.base_url"),
    ("actionlint", "fetch-depth: 0", "fetch_depth: 0"),
    ("readthedocs schema", "version: 2", "version: 3"),
    ("readthedocs schema", "os: ubuntu-24.04", "os: windows-11"),
    ("citation schema", 'authors:\n  - name: "cbfdocs contributors"\n', ""),
]


@pytest.mark.parametrize(("what", "old", "new"), BROKEN, ids=[f"{b[0]}:{b[2]!r}" for b in BROKEN])
def test_checks_reject_a_broken_file(tmp_path: Path, what: str, old: str, new: str) -> None:
    (_, command, path) = next(c for c in CHECKS if c[0] == what)
    text = path.read_text(encoding="utf-8")
    assert old in text, f"{path.name} no longer contains {old!r}: update this test"
    broken = tmp_path / path.relative_to(ROOT)
    broken.parent.mkdir(parents=True, exist_ok=True)
    broken.write_text(text.replace(old, new, 1), encoding="utf-8")
    result = _run_check(command, broken)
    assert result.returncode != 0, f"{what} accepted {path.name} with {old!r} -> {new!r}"


def _workflow() -> dict[str, Any]:
    return dict(yaml.safe_load(WORKFLOW.read_text(encoding="utf-8")))


def test_workflow_builds_with_the_readme_command_and_deploys() -> None:
    wf = _workflow()
    triggers = wf.get("on", wf.get(True))  # YAML 1.1 reads a bare `on` as True
    assert "push" in triggers and "workflow_dispatch" in triggers
    build, deploy = wf["jobs"]["build"], wf["jobs"]["deploy"]
    steps = build["steps"]
    uses = [s.get("uses", "").split("@")[0] for s in steps]
    for action in ("actions/checkout", "actions/setup-python", "actions/setup-node"):
        assert action in uses, f"the build does not use {action}"
    assert "chromium" not in WORKFLOW.read_text(encoding="utf-8").lower().replace(
        "chromium is not needed", ""
    )
    checkout = steps[uses.index("actions/checkout")]
    assert checkout["with"]["fetch-depth"] == 0, "the page dates need the whole history"
    runs = [s["run"] for s in steps if "run" in s]
    assert any(r.startswith("make html") for r in runs), runs
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "make html" in readme
    build_step = next(s for s in steps if s.get("run", "").startswith("make html"))
    assert set(build_step["env"]) == {
        "CBFDOCS_BASEURL",
        "CBFDOCS_REPOSITORY_URL",
        "CBFDOCS_REPOSITORY_BRANCH",
    }
    upload = steps[uses.index("actions/upload-pages-artifact")]
    assert upload["with"]["path"] == "docs/_build/html"
    assert deploy["needs"] == "build"
    assert deploy["permissions"] == {"pages": "write", "id-token": "write"}
    assert deploy["steps"][0]["uses"].startswith("actions/deploy-pages@")
    cached = [s["with"]["path"] for s in steps if s.get("uses", "").startswith("actions/cache")]
    assert ".venv" in cached
    assert any("docs/auto_examples" in p and ".jupyter_cache" in p for p in cached)


def test_output_cache_is_never_restored_across_package_versions() -> None:
    """The outputs' restore key is the exact key minus its last part, and the part kept
    hashes the package: outputs computed by another version of cbfdocs never come back."""
    steps = _workflow()["jobs"]["build"]["steps"]
    outputs = next(s for s in steps if "docs/auto_examples" in s.get("with", {}).get("path", ""))[
        "with"
    ]
    key, restore = outputs["key"], outputs["restore-keys"].strip()
    first, _, last = key.rpartition("-${{")
    assert restore == first + "-", (key, restore)
    assert "cbfdocs/**" in first and "docs/_ext/**" in first and "pyproject.toml" in first
    assert "gallery/**" in last


def test_readthedocs_runs_the_same_build() -> None:
    rtd = yaml.safe_load(RTD.read_text(encoding="utf-8"))
    commands = rtd["build"]["commands"]
    assert any(c.startswith("make html") for c in commands)
    assert any("docs/_build/html" in c and "$READTHEDOCS_OUTPUT/html" in c for c in commands)
    workflow_build = next(
        s["run"] for s in _workflow()["jobs"]["build"]["steps"] if "make html" in s.get("run", "")
    )
    assert workflow_build in commands, "Read the Docs and the workflow build differently"


def _conf_repository() -> str:
    conf = (ROOT / "docs" / "conf.py").read_text(encoding="utf-8")
    found = re.search(r'^REPOSITORY_URL = "([^"]+)"$', conf, flags=re.M)
    assert found, "docs/conf.py has no REPOSITORY_URL line"
    return found.group(1)


def test_citation_and_licences_match_the_project() -> None:
    cff = yaml.safe_load(CITATION.read_text(encoding="utf-8"))
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert cff["version"] == project["version"]
    assert cff["license"] == project["license"]["text"] == "MIT"
    assert cff["repository-code"] == _conf_repository()
    assert (ROOT / "LICENSE").read_text(encoding="utf-8").startswith("MIT License")
    text_licence = (ROOT / "LICENSES" / "CC-BY-4.0.txt").read_text(encoding="utf-8")
    assert text_licence.startswith("Creative Commons Attribution 4.0 International Public")
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "## Hosting" in readme and "GitHub Pages" in readme and "CC-BY-4.0" in readme


# -- the hosting settings ---------------------------------------------------------------------


def test_local_build_is_for_make_serve() -> None:
    site_ = hosting.hosting("https://github.com/o/r", environ={})
    assert site_.baseurl == "http://127.0.0.1:8000/" == hosting.LOCAL_BASEURL
    assert site_.urls_prefix == "/"
    assert (site_.repository_url, site_.branch) == ("https://github.com/o/r", "main")


@pytest.mark.parametrize(
    ("environ", "baseurl", "prefix", "repository", "branch"),
    [
        (  # the GitHub Pages workflow (configure-pages gives no trailing slash)
            {
                "CBFDOCS_BASEURL": "https://fork.github.io/cbfdocs",
                "CBFDOCS_REPOSITORY_URL": "https://github.com/fork/cbfdocs",
                "CBFDOCS_REPOSITORY_BRANCH": "main",
            },
            "https://fork.github.io/cbfdocs/",
            "/cbfdocs/",
            "https://github.com/fork/cbfdocs",
            "main",
        ),
        (  # a custom domain at the root
            {"CBFDOCS_BASEURL": "https://cbf.example.org"},
            "https://cbf.example.org/",
            "/",
            "https://github.com/o/r",
            "main",
        ),
        (  # Read the Docs
            {
                "READTHEDOCS_CANONICAL_URL": "https://cbfdocs.readthedocs.io/en/latest/",
                "READTHEDOCS_GIT_CLONE_URL": "git@github.com:fork/cbfdocs.git",
                "READTHEDOCS_GIT_IDENTIFIER": "dev",
            },
            "https://cbfdocs.readthedocs.io/en/latest/",
            "/en/latest/",
            "https://github.com/fork/cbfdocs",
            "dev",
        ),
    ],
    ids=["github-pages", "custom-domain", "readthedocs"],
)
def test_hosting_follows_the_environment(
    environ: dict[str, str], baseurl: str, prefix: str, repository: str, branch: str
) -> None:
    site_ = hosting.hosting("https://github.com/o/r", environ=environ)
    assert (site_.baseurl, site_.urls_prefix) == (baseurl, prefix)
    assert (site_.repository_url, site_.branch) == (repository, branch)


@pytest.mark.parametrize("bad", ["cbfdocs.github.io/cbfdocs", "/cbfdocs/", "ftp://x/"])
def test_hosting_rejects_a_relative_base_url(bad: str) -> None:
    with pytest.raises(ValueError, match="CBFDOCS_BASEURL"):
        hosting.hosting("https://github.com/o/r", environ={"CBFDOCS_BASEURL": bad})


@pytest.mark.parametrize(
    ("pagename", "suffix", "expected"),
    [
        ("theory/hocbf", ".md", "docs/theory/hocbf.md"),
        ("index", ".md", "docs/index.md"),
        ("auto_examples/plot_point_robot", ".rst", "gallery/plot_point_robot.py"),
        ("auto_examples/index", ".rst", "gallery/README.rst"),
        ("api/generated/cbfdocs.qp.project", ".rst", "cbfdocs/qp.py"),
        ("api/generated/cbfdocs.qp", ".rst", "cbfdocs/qp.py"),
        ("api/generated/cbfdocs.viz.animate", ".rst", "cbfdocs/viz/animation.py"),  # re-export
        ("theory/no_such_page", ".md", None),
        ("auto_examples/plot_no_such_demo", ".rst", None),
    ],
)
def test_page_sources(pagename: str, suffix: str, expected: str | None) -> None:
    found = hosting.source_path(
        pagename,
        suffix,
        srcdir=ROOT / "docs",
        root=ROOT,
        examples="../gallery",
        gallery="auto_examples",
    )
    assert found == expected
    if expected:
        assert (ROOT / expected).is_file()


@pytest.mark.parametrize(
    ("tex", "text"),
    [
        (r"\dot x = u", "ẋ = u"),
        (r"\mathcal{C} = \{x : h(x) \ge 0\}", "C = {x : h(x) ≥ 0}"),
        (r"\dot h(x, u) \ge -\alpha\, h(x)", "ḣ(x, u) ≥ -α h(x)"),
        (r"u_{\mathrm{nom}} = k(x_g - x)", "u_nom = k(x_g - x)"),
        (r"\frac{a+b}{2}", "(a+b)/2"),
        (r"\lambda_2(L) \in \mathbb{R}", "λ_2(L) ∈ ℝ"),
        (r"N^{2/3}", "N^(2/3)"),
        (r"\gamma\bar h_{i,j}", "γh̄_(i,j)"),
        (r"\tfrac12\|u\|^2, \ell \le u", "1/2‖u‖^2, ℓ ≤ u"),
    ],
)
def test_preview_text_reads_math_as_text(tex: str, text: str) -> None:
    assert hosting.tex_to_text(tex) == text


def test_page_description_skips_notes_and_code_and_cuts_at_a_word() -> None:
    from docutils import nodes

    doc = nodes.document("", "")
    doc += nodes.title("", "The title")
    doc += nodes.note("", nodes.paragraph("", "Go to the end to download the full example code."))
    doc += nodes.literal_block("", "print('code')")
    doc += nodes.paragraph(
        "",
        "",
        nodes.Text("A single integrator "),
        nodes.math("", r"\dot x = u"),
        nodes.Text(" drives."),
    )
    doc += nodes.paragraph("", "Then " + "many words " * 40)
    text = hosting.page_description(doc, length=80)
    assert text.startswith("A single integrator ẋ = u drives. Then many words")
    assert len(text) <= 80 and text.endswith("…") and "Go to the end" not in text
    assert "print" not in text and "The title" not in text
    short = nodes.document("", "")
    short += nodes.paragraph("", "Short.")
    assert hosting.page_description(short) == "Short."


def test_git_dates_need_the_whole_history(tmp_path: Path) -> None:
    """Page dates come from git only in a full clone; elsewhere the build date is shown."""

    def git(*args: str, cwd: Path) -> None:
        subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True)

    plain = tmp_path / "unpacked"
    plain.mkdir()
    assert not hosting.git_dates_available(plain)
    repo = tmp_path / "repo"
    repo.mkdir()
    git("init", "-q", cwd=repo)
    for n in (1, 2):
        (repo / "page.md").write_text(f"version {n}\n", encoding="utf-8")
        git("add", "page.md", cwd=repo)
        git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", f"v{n}", cwd=repo)
    assert hosting.git_dates_available(repo)
    git("clone", "-q", "--depth", "1", repo.as_uri(), str(tmp_path / "shallow"), cwd=tmp_path)
    assert not hosting.git_dates_available(tmp_path / "shallow")


def _tiny_site(tmp_path: Path, extensions: list[str]) -> tuple[Path, Path]:
    src, out = tmp_path / "src", tmp_path / "out"
    src.mkdir()
    (src / "conf.py").write_text(
        f"import sys\nsys.path.insert(0, {str(ROOT / 'docs' / '_ext')!r})\n"
        f"extensions = {extensions!r}\n"
        "html_baseurl = 'https://example.org/course/'\n"
        "sitemap_url_scheme = '{link}'\n"
        f"hosting_root = {str(tmp_path)!r}\n",
        encoding="utf-8",
    )
    (src / "index.rst").write_text("Home\n====\n\n.. toctree::\n\n   a\n   b\n", encoding="utf-8")
    for name in "ab":
        (src / f"{name}.rst").write_text(f"Page {name}\n======\n\nText.\n", encoding="utf-8")
    return src, out


def _build_sitemap(src: Path, out: Path) -> set[str]:
    result = subprocess.run(
        [_tool("sphinx-build"), "-q", "-b", "html", str(src), str(out)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    return set(_sitemap(out))


@pytest.mark.parametrize("fixed", [True, False], ids=["with-hosting", "sitemap-alone"])
def test_sitemap_stays_complete_after_an_incremental_build(tmp_path: Path, fixed: bool) -> None:
    """sphinx-sitemap alone lists only the pages a build rewrote; hosting.py adds the rest."""
    extensions = ["sphinx_sitemap", "hosting"] if fixed else ["sphinx_sitemap"]
    src, out = _tiny_site(tmp_path, extensions)
    pages = {f"https://example.org/course/{p}.html" for p in ("index", "a", "b")}
    assert pages <= _build_sitemap(src, out)
    (src / "a.rst").write_text("Page a\n======\n\nText, edited.\n", encoding="utf-8")
    again = _build_sitemap(src, out)
    if fixed:
        assert pages <= again, f"after an edit the sitemap lost {sorted(pages - again)}"
    else:  # the limitation the fix is for: if this starts passing, the fix can go
        assert not pages <= again


# -- the built site ---------------------------------------------------------------------------


class _Head(HTMLParser):
    """The meta tags, the canonical link, the footer text and the links of one page."""

    def __init__(self) -> None:
        super().__init__()
        self.meta: dict[str, str] = {}
        self.links: list[dict[str, str]] = []
        self.text: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = {k: v or "" for k, v in attrs}
        if tag == "meta":
            key = a.get("property") or a.get("name")
            if key:
                self.meta.setdefault(key, a.get("content", ""))
        elif tag in ("a", "link"):
            self.links.append(a)

    def handle_data(self, data: str) -> None:
        self.text.append(data)


@functools.cache
def _parse(rel: str) -> _Head:
    head = _Head()
    head.feed((SITE / rel).read_text(encoding="utf-8", errors="replace"))
    return head


def _built_documents() -> list[str]:
    """Every built page made from a source document, except the 404 page."""
    pages = [
        rel
        for rel in _site_tests._pages("**/*.html")
        if not rel.startswith(SKIP_DIRS) and rel not in NOT_DOCUMENTS
    ]
    sourceless = [
        rel
        for rel in pages
        if not list((SITE / "_sources").glob(rel.removesuffix(".html") + ".*"))
    ]
    assert not sourceless, f"pages without a source, neither documents nor listed: {sourceless}"
    return pages


def _site_url(site: Path) -> str:
    """The base URL the site was built for, read from the home page's preview URL."""
    url = _parse("index.html").meta.get("og:url", "")
    assert url.endswith("index.html"), f"index.html: og:url is {url!r}"
    return url[: -len("index.html")]


def _sitemap(site: Path) -> list[str]:
    path = site / "sitemap.xml"
    assert path.is_file(), "no sitemap.xml in the site"
    ns = {"s": SITEMAP_NS}
    return [loc.text or "" for loc in ElementTree.parse(path).getroot().findall("s:url/s:loc", ns)]


def test_sitemap_lists_every_page(site: Path) -> None:
    base = _site_url(site)
    urls = _sitemap(site)
    assert len(urls) == len(set(urls)), "the sitemap lists a page twice"
    outside = [u for u in urls if not u.startswith(base)]
    assert not outside, f"sitemap URLs outside {base}: {outside[:5]}"
    listed = {u[len(base) :] for u in urls}
    documents = set(_built_documents())
    assert documents, "no pages in the site"
    assert not documents - listed, (
        f"pages missing from the sitemap: {sorted(documents - listed)[:10]}"
    )
    assert not listed - documents, (
        f"sitemap entries with no page: {sorted(listed - documents)[:10]}"
    )
    assert not listed & NOT_DOCUMENTS
    if hosting.git_dates_available(ROOT):
        root = ElementTree.parse(site / "sitemap.xml").getroot()
        lastmods = root.findall(f"{{{SITEMAP_NS}}}url/{{{SITEMAP_NS}}}lastmod")
        assert len(lastmods) == len(urls), "not every sitemap entry has its lastmod date"


def _image_file(site: Path, base: str, url: str) -> Path:
    assert url.startswith(base), f"preview image {url!r} is not on the site ({base})"
    return site / url[len(base) :]


def test_every_page_has_preview_metadata(site: Path) -> None:
    base = _site_url(site)
    problems = []
    for rel in _built_documents():
        meta = _parse(rel).meta
        for key in ("og:title", "og:description", "description", "og:image", "og:image:alt"):
            if not meta.get(key, "").strip():
                problems.append(f"{rel}: no {key}")
        if meta.get("og:url") != base + rel:
            problems.append(f"{rel}: og:url {meta.get('og:url')!r}")
        if meta.get("og:image") and not _image_file(site, base, meta["og:image"]).is_file():
            problems.append(f"{rel}: preview image {meta['og:image']} is not in the site")
    assert not problems, "\n".join(problems[:20])


@pytest.mark.parametrize("rel", _site_tests._params(_site_tests.DEMO_PAGES, "gallery demo page"))
def test_demo_preview_image_is_its_thumbnail(site: Path, rel: str) -> None:
    stem = Path(rel).stem
    image = _parse(rel).meta.get("og:image", "")
    assert re.search(rf"/sphx_glr_{re.escape(stem)}_thumb(_\d+)?\.png$", image), (
        f"{rel}: the preview image is {image!r}, not the demo's thumbnail"
    )
    thumb = ROOT / "docs" / "auto_examples" / "images" / "thumb" / f"sphx_glr_{stem}_thumb.png"
    built = _image_file(site, _site_url(site), image)
    if thumb.is_file():  # the gallery's own thumbnail, as sphinx-gallery wrote it
        assert built.read_bytes() == thumb.read_bytes()
    description = _parse(rel).meta.get("og:description", "")
    assert "Go to the end" not in description, f"{rel}: the description is the download note"


def _git_date(path: str) -> str:
    out = subprocess.run(
        ["git", "-C", str(ROOT), "log", "-1", "--format=%cs", "--", path],
        capture_output=True,
        text=True,
        check=False,
    )
    return out.stdout.strip()


def test_every_page_has_its_date_source_link_and_licences(site: Path) -> None:
    repository, branch = _conf_repository(), "main"
    env_repository = os.environ.get("CBFDOCS_REPOSITORY_URL")
    if env_repository:
        repository = env_repository.rstrip("/")
        branch = os.environ.get("CBFDOCS_REPOSITORY_BRANCH", branch)
    blob = f"{repository}/blob/{branch}/"
    git = hosting.git_dates_available(ROOT)
    problems = []
    for rel in _built_documents():
        head = _parse(rel)
        text = " ".join(head.text)
        updated = re.search(r"Last updated on (\d{4}-\d{2}-\d{2})", text)
        if not updated:
            problems.append(f"{rel}: no 'Last updated' date")
        if "CC BY 4.0" not in text or "MIT" not in text:
            problems.append(f"{rel}: no licences in the footer")
        sources = [
            a["href"].removesuffix("?plain=1")
            for a in head.links
            if a.get("href", "").startswith(blob)
            and "LICENSE" not in a["href"]
            and "CITATION" not in a["href"]
        ]
        if not sources:
            problems.append(f"{rel}: no 'Show source' link into {blob}")
            continue
        source = sources[0][len(blob) :]
        if not (ROOT / source).is_file():
            problems.append(f"{rel}: source link to {source}, which is not in the repository")
            continue
        if rel.startswith("auto_examples/plot_") and source != f"gallery/{Path(rel).stem}.py":
            problems.append(f"{rel}: source link to {source}, not its gallery script")
        if git and updated and _git_date(source) and updated.group(1) < _git_date(source):
            problems.append(f"{rel}: last updated {updated.group(1)}, before its source's commit")
        if updated and updated.group(1) > date.today().isoformat():
            problems.append(f"{rel}: last updated in the future ({updated.group(1)})")
    assert not problems, "\n".join(problems[:20])


# -- the 404 page in a browser ----------------------------------------------------------------


class _PagesHandler(QuietRangeRequestHandler):
    """Serves the site under ``prefix`` and answers any missing path with the site's
    ``404.html`` and status 404, as GitHub Pages (and Read the Docs) do."""

    prefix = "/"

    def translate_path(self, path: str) -> str:
        route = urlsplit(path).path
        if not route.startswith(self.prefix):
            return str(Path(self.directory) / "\0missing")
        return super().translate_path("/" + route[len(self.prefix) :])

    def send_head(self) -> Any:
        target = Path(self.translate_path(self.path))
        exists = target.is_file() or (target.is_dir() and (target / "index.html").is_file())
        if exists:
            return super().send_head()
        body = (Path(self.directory) / "404.html").read_bytes()
        self.send_response(404)
        self.send_header("Content-Type", "text/html; charset=utf-8")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        return io.BytesIO(body)


def _notfound_prefix(site: Path) -> str:
    """The path under which the built 404 page loads its assets ("/" or "/cbfdocs/")."""
    html = (site / "404.html").read_text(encoding="utf-8")
    found = re.search(r'<link[^>]+href="([^"]*)_static/[^"]+\.css', html)
    assert found, "404.html loads no stylesheet from _static"
    return found.group(1)


@pytest.fixture(scope="module")
def pages_url(site: Path) -> Iterator[str]:
    prefix = _notfound_prefix(site)
    assert prefix.startswith("/") and prefix.endswith("/"), f"404 page prefix {prefix!r}"
    handler = type("Handler", (_PagesHandler,), {"prefix": prefix})
    server = http.server.ThreadingHTTPServer(
        (_site_tests.HOST, 0), functools.partial(handler, directory=str(site))
    )
    server.daemon_threads = True
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        yield f"http://{_site_tests.HOST}:{server.server_address[1]}{prefix}"
    finally:
        server.shutdown()
        server.server_close()


def test_404_prefix_is_where_the_site_is_served(site: Path) -> None:
    assert _notfound_prefix(site) == urlsplit(_site_url(site)).path


MISSING = [
    "no-such-page.html",
    "theory/no-such-page.html",
    "auto_examples/plot_no_such_demo.html",
    "a/b/c/d/e/f/",
    "api/generated/x/y/z/cbfdocs.nothing.html",
]


@pytest.mark.parametrize("missing", MISSING)
def test_404_page_works_at_any_depth(browser: Any, pages_url: str, missing: str) -> None:
    context = browser.new_context()
    context.set_default_timeout(_site_tests.TIMEOUT_MS)
    page = context.new_page()
    host = urlsplit(pages_url).netloc
    external, failed = [], []
    page.on(
        "request",
        lambda r: (
            external.append(r.url)
            if urlsplit(r.url).scheme in ("http", "https") and urlsplit(r.url).netloc != host
            else None
        ),
    )
    page.on("requestfailed", lambda r: failed.append(f"{r.url}: {r.failure}"))
    page.on(
        "response",
        lambda r: (
            failed.append(f"{r.url}: HTTP {r.status}")
            if r.status >= 400 and r.url != pages_url + missing
            else None
        ),
    )
    try:
        response = page.goto(pages_url + missing, wait_until="load")
        assert response is not None and response.status == 404
        assert "Page not found" in page.title()
        assert page.locator("article h1").first.inner_text().strip().startswith("Page not found")
        sheets = page.evaluate(
            """() => [...document.styleSheets].map(s => {
                 try { return [s.href, s.cssRules.length]; } catch (e) { return [s.href, -1]; }
               })"""
        )
        theme = [s for s in sheets if s[0] and "/_static/" in s[0]]
        assert theme, f"{missing}: no stylesheet from the site's _static"
        assert all(n > 0 for _, n in theme), f"{missing}: stylesheets not loaded: {theme}"
        images = page.evaluate(
            "() => [...document.images].filter(i => i.complete && i.naturalWidth === 0)"
            ".map(i => i.src)"
        )
        assert not images, f"{missing}: broken images {images}"
        assert not failed, f"{missing}: failed requests {failed}"
        assert not external, f"{missing}: requests to other hosts {external}"
        # the page's links work from here: the home page, and the course
        for label, target in (("home page", "index.html"), ("course", "theory/index.html")):
            link = page.locator("article a", has_text=label).first
            href = link.evaluate("a => a.href")
            assert href == pages_url + target, f"{missing}: {label} link goes to {href}"
        page.locator("article a", has_text="course").first.click()
        page.wait_for_load_state("load")
        assert page.url == pages_url + "theory/index.html"
        assert "Page not found" not in page.title()
    finally:
        context.close()


# -- the preview metadata in a browser --------------------------------------------------------


def _preview_pages() -> list[str]:
    pages = ["index.html", "theory/index.html", "api.html", *_site_tests.DEMO_PAGES]
    return [p for p in pages if (SITE / p).is_file()]


@pytest.mark.parametrize("rel", _site_tests._params(_preview_pages(), "page"))
def test_preview_image_loads(browser: Any, site: Path, pages_url: str, rel: str) -> None:
    """The page's preview tags as a browser reads them, and the image they name loads."""
    base = _site_url(site)
    context = browser.new_context()
    context.set_default_timeout(_site_tests.TIMEOUT_MS)
    page = context.new_page()
    try:
        page.goto(pages_url + rel, wait_until="load")
        tags = page.evaluate(
            """() => Object.fromEntries([...document.querySelectorAll('meta[property^="og:"],'
                 + ' meta[name="description"]')]
                 .map(m => [m.getAttribute('property') || m.getAttribute('name'), m.content]))"""
        )
        assert tags.get("og:title", "").strip() and page.title().startswith(tags["og:title"][:20])
        assert len(tags.get("og:description", "")) >= 40, f"{rel}: description {tags}"
        assert tags.get("description") == tags["og:description"]
        image = tags.get("og:image", "")
        assert image.startswith(base), f"{rel}: og:image {image!r}"
        size = page.evaluate(
            """url => new Promise(resolve => { const i = new Image();
                 i.onload = () => resolve([i.naturalWidth, i.naturalHeight]);
                 i.onerror = () => resolve([0, 0]); i.src = url; })""",
            pages_url + image[len(base) :],
        )
        assert size[0] >= 200 and size[1] >= 100, f"{rel}: preview image {image} is {size}"
    finally:
        context.close()
