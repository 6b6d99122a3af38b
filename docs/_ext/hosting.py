"""What a hosted copy of the course needs on every page, and where it is hosted.

Configured in the "Hosting" block at the end of ``docs/conf.py``; the publishing workflow
(``.github/workflows/pages.yml``) and ``.readthedocs.yaml`` set the environment variables read
here, so a fork publishes its own copy without editing a file:

``CBFDOCS_BASEURL``
    Where the site is served, e.g. ``https://OWNER.github.io/cbfdocs/``: the sitemap's and the
    link previews' absolute URLs, and the path under which the 404 page finds its styles and
    links (``notfound_urls_prefix``). On Read the Docs, ``READTHEDOCS_CANONICAL_URL`` is used.
    Without either, the site is built for ``make serve`` (``http://127.0.0.1:8000/``).
``CBFDOCS_REPOSITORY_URL``, ``CBFDOCS_REPOSITORY_BRANCH``
    The repository and branch that the "Repository", "Show source" and "Suggest edit" buttons
    link to (on Read the Docs: the repository it cloned). Default: conf.py's
    ``REPOSITORY_URL`` and ``main``.

The extension itself gives every page the real file it is made from (a gallery page's script,
an API page's module, not a generated ``.rst``) for the source buttons and the "last updated"
date, and gives each demo page its gallery thumbnail as the link-preview image.
"""

from __future__ import annotations

import html
import importlib
import inspect
import os
import re
import shutil
import subprocess
import unicodedata
from collections.abc import Mapping
from dataclasses import dataclass
from importlib.util import find_spec
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

from docutils import nodes
from sphinx import addnodes

__all__ = [
    "LOCAL_BASEURL",
    "Hosting",
    "git_dates_available",
    "hosting",
    "page_description",
    "source_path",
    "tex_to_text",
]

#: Where ``make serve`` serves the site: the base URL of a build made for local reading.
LOCAL_BASEURL = "http://127.0.0.1:8000/"


@dataclass(frozen=True)
class Hosting:
    """Where one build of the site will be served, and which repository it comes from."""

    baseurl: str  #: absolute URL of the site's root, ending in "/"
    repository_url: str  #: e.g. https://github.com/OWNER/cbfdocs, no trailing "/"
    branch: str

    @property
    def urls_prefix(self) -> str:
        """The path of the site's root on its host ("/" or "/cbfdocs/"), for the 404 page."""
        path = urlsplit(self.baseurl).path
        return "/" + path.strip("/") + "/" if path.strip("/") else "/"


def _https_repository(url: str) -> str:
    """``git@github.com:o/r.git`` or ``https://github.com/o/r.git`` -> ``https://github.com/o/r``."""
    url = url.strip().rstrip("/")
    ssh = re.fullmatch(r"(?:ssh://)?git@([^:/]+)[:/](.+)", url)
    if ssh:
        url = f"https://{ssh.group(1)}/{ssh.group(2)}"
    return url.removesuffix(".git")


def hosting(default_repository: str, environ: Mapping[str, str] = os.environ) -> Hosting:
    """Read the hosting settings of this build from the environment (see the module doc)."""
    baseurl = (
        environ.get("CBFDOCS_BASEURL") or environ.get("READTHEDOCS_CANONICAL_URL") or LOCAL_BASEURL
    ).strip()
    parts = urlsplit(baseurl)
    if parts.scheme not in ("http", "https") or not parts.netloc:
        raise ValueError(
            f"CBFDOCS_BASEURL must be an absolute http(s) URL such as "
            f"https://OWNER.github.io/cbfdocs/, got {baseurl!r}"
        )
    repository = (
        environ.get("CBFDOCS_REPOSITORY_URL")
        or environ.get("READTHEDOCS_GIT_CLONE_URL")
        or default_repository
    )
    branch = (
        environ.get("CBFDOCS_REPOSITORY_BRANCH")
        or environ.get("READTHEDOCS_GIT_IDENTIFIER")
        or "main"
    )
    return Hosting(
        baseurl=baseurl.rstrip("/") + "/",
        repository_url=_https_repository(repository),
        branch=branch,
    )


def git_dates_available(root: Path) -> bool:
    """Whether ``root`` is in a git work tree with its whole history.

    The per-page "last updated" dates come from it. In a shallow clone the oldest commit
    present stands for all history before it, and sphinx-last-updated-by-git warns about
    (and the strict build fails on) every page last changed there; such a build, like one
    from an unpacked archive, shows the date of the build instead.
    """
    try:
        out = subprocess.run(
            [
                "git",
                "-C",
                str(root),
                "rev-parse",
                "--is-inside-work-tree",
                "--is-shallow-repository",
            ],
            capture_output=True,
            text=True,
            check=False,
        )
    except OSError:
        return False
    return out.returncode == 0 and out.stdout.split() == ["true", "false"]


def _gallery_dirs(config: Any) -> tuple[str, str]:
    """(examples dir relative to the source dir, gallery output dir) of sphinx-gallery."""
    conf = getattr(config, "sphinx_gallery_conf", None) or {}
    examples, gallery = conf.get("examples_dirs", ""), conf.get("gallery_dirs", "")
    examples = examples[0] if isinstance(examples, list | tuple) else examples
    gallery = gallery[0] if isinstance(gallery, list | tuple) else gallery
    return str(examples), str(gallery)


def _defining_file(module: str, attrs: list[str]) -> Path | None:
    """The file that defines ``module.attr1.attr2`` (a re-export's own module), if any."""
    if not attrs:
        return None
    try:
        obj: Any = importlib.import_module(module)
        for attr in attrs:
            obj = getattr(obj, attr)
        found = inspect.getsourcefile(inspect.unwrap(obj))
    except Exception:  # not importable, a constant, a builtin: the module's file stands
        return None
    return Path(found).resolve() if found else None


def source_path(
    pagename: str, suffix: str, *, srcdir: Path, root: Path, examples: str, gallery: str
) -> str | None:
    """The repository file that page ``pagename`` is made from, relative to ``root``.

    A gallery page comes from its script (the index from the gallery's header), an API page
    from its module; any other page from its own source file. ``None`` when no file in the
    repository is the page's source.
    """
    candidates: list[Path] = []
    if gallery and pagename.startswith(gallery + "/"):
        name = pagename[len(gallery) + 1 :]
        folder = (srcdir / examples).resolve()
        if name == "index":
            candidates += [folder / "GALLERY_HEADER.rst", folder / "README.rst"]
        else:
            candidates.append(folder / f"{name}.py")
    elif pagename.startswith("api/generated/"):
        dotted = pagename.rsplit("/", 1)[-1].split(".")
        for n in range(len(dotted), 0, -1):  # the longest importable module name
            try:
                spec = find_spec(".".join(dotted[:n]))
            except (ImportError, ValueError):
                spec = None
            if spec is not None and spec.origin and spec.origin.endswith(".py"):
                defined = _defining_file(".".join(dotted[:n]), dotted[n:])
                candidates += [p for p in (defined, Path(spec.origin).resolve()) if p]
                break
    else:
        candidates.append((srcdir / f"{pagename}{suffix}").resolve())
    for path in candidates:
        if path.is_file() and path.is_relative_to(root.resolve()):
            return path.relative_to(root.resolve()).as_posix()
    return None


# -- descriptions for link previews ------------------------------------------------------------

_SYMBOLS = {
    **dict.fromkeys(("le", "leq"), "≤"),
    **dict.fromkeys(("ge", "geq"), "≥"),
    **dict.fromkeys(("ne", "neq"), "≠"),
    **dict.fromkeys(("to", "rightarrow"), "→"),
    **dict.fromkeys(("|", "lVert", "rVert", "Vert"), "‖"),
    **dict.fromkeys(("ldots", "dots", "cdots"), "…"),
    **dict.fromkeys((",", ";", ":", "quad", "qquad", " "), " "),
    **dict.fromkeys(("left", "right", "big", "Big", "bigl", "bigr", "displaystyle", "!"), ""),
    "in": "∈",
    "notin": "∉",
    "subset": "⊂",
    "subseteq": "⊆",
    "cup": "∪",
    "cap": "∩",
    "mapsto": "↦",
    "infty": "∞",
    "nabla": "∇",
    "partial": "∂",
    "cdot": "·",
    "times": "×",
    "top": "ᵀ",
    "approx": "≈",
    "sim": "∼",
    "pm": "±",
    "sum": "Σ",
    "forall": "∀",
    "exists": "∃",
    "mid": "|",
    "langle": "⟨",
    "rangle": "⟩",
    "{": "{",
    "}": "}",
    "alpha": "α",
    "beta": "β",
    "gamma": "γ",
    "delta": "δ",
    "epsilon": "ε",
    "varepsilon": "ε",
    "zeta": "ζ",
    "eta": "η",
    "theta": "θ",
    "kappa": "κ",
    "lambda": "λ",
    "mu": "μ",
    "nu": "ν",
    "xi": "ξ",
    "pi": "π",
    "rho": "ρ",
    "sigma": "σ",
    "tau": "τ",
    "phi": "φ",
    "varphi": "φ",
    "chi": "χ",
    "psi": "ψ",
    "omega": "ω",
    "ell": "ℓ",
    "upsilon": "υ",
    "Gamma": "Γ",
    "Delta": "Δ",
    "Theta": "Θ",
    "Lambda": "Λ",
    "Sigma": "Σ",
    "Phi": "Φ",
    "Psi": "Ψ",
    "Omega": "Ω",
}
_ACCENTS = {"dot": "\u0307", "ddot": "\u0308", "hat": "\u0302", "bar": "\u0304", "tilde": "\u0303"}
_BLACKBOARD = {"R": "ℝ", "N": "ℕ", "Z": "ℤ", "Q": "ℚ", "C": "ℂ"}
_ARG = r"(?:\{([^{}]*)\}|\s*(\\[A-Za-z]+|[A-Za-z0-9]))"  # {group} or one token


def tex_to_text(tex: str) -> str:
    """Inline TeX as plain text for a link preview: ``\\dot x \\ge -\\alpha h`` -> ``ẋ ≥ -α h``.

    Link previews show text, not math: this reads the common commands of the course's
    formulas as Unicode and drops the markup of the rest (braces, unknown commands' names
    are kept as words).
    """
    text = tex.strip().replace("\\{", "\0lb").replace("\\}", "\0rb")  # literal braces

    def group(arg: str) -> str:
        return arg if re.fullmatch(r"\w+|\\[A-Za-z]+", arg) else f"({arg})"

    text = re.sub(
        r"\\[td]?frac\s*(?:\{([^{}]*)\}|(\w))\s*(?:\{([^{}]*)\}|(\w))",
        lambda m: f"{group(m.group(1) or m.group(2))}/{group(m.group(3) or m.group(4))}",
        text,
    )
    text = re.sub(r"\\sqrt\s*\{([^{}]*)\}", r"√(\1)", text)
    text = re.sub(
        r"\\mathbb\s*\{?([A-Z])\}?", lambda m: _BLACKBOARD.get(m.group(1), m.group(1)), text
    )

    def accent(m: re.Match[str]) -> str:
        base = m.group(2) if m.group(2) is not None else m.group(3)
        base = tex_to_text(base) if base.startswith("\\") else base
        return "{" + base + _ACCENTS[m.group(1)] + "}"  # braces end a preceding command

    text = re.sub(r"\\(" + "|".join(_ACCENTS) + r")\b" + _ARG, accent, text)
    text = re.sub(
        r"\\(?:mathrm|mathcal|mathbf|mathit|boldsymbol|text|textrm|operatorname)\s*\{([^{}]*)\}",
        r"\1",
        text,
    )
    text = re.sub(r"\\([A-Za-z]+|.)", lambda m: _SYMBOLS.get(m.group(1), m.group(1)), text)
    text = re.sub(r"([_^])\{([^{}]*)\}", lambda m: m.group(1) + group(m.group(2)), text)
    text = text.replace("{", "").replace("}", "").replace("\0lb", "{").replace("\0rb", "}")
    return unicodedata.normalize("NFC", re.sub(r"\s+", " ", text).strip())


#: Where the words of a page's description are not: notes and other boxes (a gallery page's
#: download note), code, captions, sidebars, citations.
_NOT_PROSE = (
    nodes.Admonition,
    nodes.admonition,
    nodes.sidebar,
    nodes.topic,
    nodes.raw,
    nodes.literal_block,
    nodes.caption,
    nodes.footnote,
    nodes.citation,
    nodes.table,
    nodes.field_list,
)


def _prose(node: nodes.Node) -> str:
    if isinstance(node, nodes.math):
        return " " + tex_to_text(node.astext()) + " "
    if isinstance(node, nodes.Text):
        return str(node)
    if isinstance(node, nodes.footnote_reference):
        return ""
    return "".join(_prose(child) for child in node.children)


def page_description(doctree: nodes.Node, length: int = 200) -> str:
    """The first words of a page's prose, at most ``length`` characters, math as text."""
    words: list[str] = []
    size = 0
    for para in doctree.findall(nodes.paragraph):
        parent, inside = para.parent, False
        while parent is not None:
            # an API entry (addnodes.desc) is an Admonition to docutils, but its text is prose
            if isinstance(parent, _NOT_PROSE) and not isinstance(parent, addnodes.desc):
                inside = True
                break
            parent = parent.parent
        if inside:
            continue
        text = re.sub(r"\s+", " ", _prose(para)).strip()
        text = re.sub(r"\s+([.,;:!?)\]])", r"\1", re.sub(r"([(\[])\s+", r"\1", text))
        if not text:
            continue
        words.append(text)
        size += len(text) + 1
        if size > length:
            break
    text = " ".join(words)
    if len(text) <= length:
        return text
    cut = text[: length - 1].rsplit(" ", 1)[0].rstrip(",;:")
    return cut + "…"


def _note_source_dependency(app: Any, docname: str, source: list[str]) -> None:
    """A page made from another file (a gallery page from its script, the gallery's index
    from its header) depends on that file: its "last updated" date is that file's."""
    examples, gallery = _gallery_dirs(app.config)
    if not gallery or not docname.startswith(gallery + "/"):
        return  # API pages: autodoc records their modules itself
    path = source_path(
        docname,
        "",
        srcdir=Path(app.srcdir),
        root=Path(app.config.hosting_root),
        examples=examples,
        gallery=gallery,
    )
    if path is not None:
        app.env.note_dependency(str(Path(app.config.hosting_root, path).resolve()))


def _thumbnail_url(app: Any, pagename: str, baseurl: str) -> str | None:
    """Absolute URL of a demo page's gallery thumbnail in the built site."""
    _, gallery = _gallery_dirs(app.config)
    if not gallery or not pagename.startswith(gallery + "/"):
        return None
    stem = pagename[len(gallery) + 1 :]
    rel = f"{gallery}/images/thumb/sphx_glr_{stem}_thumb.png"
    source = Path(app.srcdir, rel)
    if not source.is_file():
        return None
    if rel in app.env.images:  # a page shows it: Sphinx copies it under this name
        name = app.env.images[rel][1]
    else:  # no page shows it: copy it ourselves
        name = source.name
        target = Path(app.outdir, app.builder.imagedir, name)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(source, target)
    return f"{baseurl}{app.builder.imagedir}/{name}"


def _absolute_links_in_404(app: Any, doctree: nodes.document, docname: str) -> None:
    """The 404 page's own links as absolute paths, like its theme's.

    The page is served at any depth (``/theory/missing/page.html``), so a relative link in
    its text (``index.html``) would point next to the missing address. sphinx-notfound-page
    rewrites the theme's links and the page's images with ``notfound_urls_prefix``; this
    does the same for the references in its body.
    """
    if docname != getattr(app.config, "notfound_pagename", None):
        return
    prefix = app.config.notfound_urls_prefix or "/"
    for ref in doctree.findall(nodes.reference):
        uri = ref.get("refuri", "")
        if uri and not uri.startswith(("#", "/")) and not urlsplit(uri).scheme:
            ref["refuri"] = prefix + uri


def _start_build(app: Any) -> None:
    app.hosting_written = set()


def _complete_sitemap(app: Any, exception: Exception | None) -> None:
    """List the pages this build did not rewrite in the sitemap too.

    sphinx-sitemap lists the pages written by the current build only, so after an
    incremental build (a prose edit) the sitemap would hold just the edited pages. Runs
    before sphinx-sitemap writes the file, and adds the other documents as it would.
    """
    if exception is not None or "sphinx_sitemap" not in app.extensions:
        return
    if app.builder.format != "html" or not hasattr(app.env.app, "sitemap_links"):
        return
    import sphinx_sitemap

    for docname in sorted(app.env.found_docs - app.hosting_written):
        sphinx_sitemap.add_html_link(app, docname, "page.html", {}, None)


def _page_context(
    app: Any, pagename: str, templatename: str, context: dict[str, Any], doctree: Any
) -> None:
    app.hosting_written.add(pagename)
    config = app.config
    root = Path(config.hosting_root)
    examples, gallery = _gallery_dirs(config)
    suffix = context.get("page_source_suffix") or ""
    context["cbfdocs_source_path"] = source_path(
        pagename, suffix, srcdir=Path(app.srcdir), root=root, examples=examples, gallery=gallery
    )
    if doctree is None:
        return
    # the preview text: the page's first words, math as text (opengraph's own parser keeps
    # TeX source and a gallery page's download note); also the page's <meta name=description>
    meta = dict(context.get("meta") or {})  # a copy, so the environment keeps its own
    description = page_description(doctree, getattr(config, "ogp_description_length", 200))
    if description and "og:description" not in meta:
        meta["og:description"] = description
        context["metatags"] = context.get("metatags", "") + (
            f'<meta name="description" content="{html.escape(description)}" />\n'
        )
    context["meta"] = meta
    image = _thumbnail_url(app, pagename, config.html_baseurl)
    if image:
        meta.setdefault("og:image", image)
        meta.setdefault("og:image:alt", f"The {context.get('title', 'demo')} demo")
    if pagename == getattr(config, "notfound_pagename", "404"):
        context["metatags"] = context.get("metatags", "") + (
            '<meta name="robots" content="noindex" />\n'
        )


def setup(app: Any) -> dict[str, Any]:
    app.add_config_value("hosting_root", "", "html")
    app.connect("builder-inited", _start_build)
    app.connect("source-read", _note_source_dependency)
    app.connect("doctree-resolved", _absolute_links_in_404)
    # before sphinx-sitemap writes sitemap.xml (at the default priority, 500)
    app.connect("build-finished", _complete_sitemap, priority=400)
    # before sphinxext-opengraph and the theme's source buttons (both at the default 500)
    app.connect("html-page-context", _page_context, priority=400)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
