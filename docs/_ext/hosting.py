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

import os
import re
import shutil
import subprocess
from collections.abc import Mapping
from dataclasses import dataclass
from importlib.util import find_spec
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

__all__ = ["LOCAL_BASEURL", "Hosting", "git_dates_available", "hosting", "source_path"]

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
    """Whether ``root`` is inside a git work tree (the per-page "last updated" dates)."""
    try:
        out = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "--is-inside-work-tree"],
            capture_output=True,
            text=True,
            check=False,
        )
    except OSError:
        return False
    return out.returncode == 0 and out.stdout.strip() == "true"


def _gallery_dirs(config: Any) -> tuple[str, str]:
    """(examples dir relative to the source dir, gallery output dir) of sphinx-gallery."""
    conf = getattr(config, "sphinx_gallery_conf", None) or {}
    examples, gallery = conf.get("examples_dirs", ""), conf.get("gallery_dirs", "")
    examples = examples[0] if isinstance(examples, list | tuple) else examples
    gallery = gallery[0] if isinstance(gallery, list | tuple) else gallery
    return str(examples), str(gallery)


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
                candidates.append(Path(spec.origin).resolve())
                break
    else:
        candidates.append((srcdir / f"{pagename}{suffix}").resolve())
    for path in candidates:
        if path.is_file() and path.is_relative_to(root.resolve()):
            return path.relative_to(root.resolve()).as_posix()
    return None


def _note_gallery_dependency(app: Any, docname: str, source: list[str]) -> None:
    """A gallery page depends on its script: its "last updated" date is the script's."""
    examples, gallery = _gallery_dirs(app.config)
    if not gallery or not docname.startswith(gallery + "/"):
        return
    script = Path(app.srcdir, examples, docname[len(gallery) + 1 :] + ".py")
    if script.is_file():
        app.env.note_dependency(str(script.resolve()))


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


def _page_context(
    app: Any, pagename: str, templatename: str, context: dict[str, Any], doctree: Any
) -> None:
    config = app.config
    root = Path(config.hosting_root)
    examples, gallery = _gallery_dirs(config)
    suffix = context.get("page_source_suffix") or ""
    context["cbfdocs_source_path"] = source_path(
        pagename, suffix, srcdir=Path(app.srcdir), root=root, examples=examples, gallery=gallery
    )
    if doctree is None:
        return
    image = _thumbnail_url(app, pagename, config.html_baseurl)
    if image:
        # opengraph reads the page's metadata; a copy, so the environment keeps its own
        meta = dict(context.get("meta") or {})
        meta.setdefault("og:image", image)
        meta.setdefault("og:image:alt", f"The {context.get('title', 'demo')} demo")
        context["meta"] = meta
    if pagename == getattr(config, "notfound_pagename", "404"):
        context["metatags"] = context.get("metatags", "") + (
            '<meta name="robots" content="noindex" />\n'
        )


def setup(app: Any) -> dict[str, Any]:
    app.add_config_value("hosting_root", "", "html")
    app.connect("source-read", _note_gallery_dependency)
    # before sphinxext-opengraph and the theme's source buttons (both at the default 500)
    app.connect("html-page-context", _page_context, priority=400)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
