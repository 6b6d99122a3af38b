"""Sphinx configuration of the cbfdocs course site.

The build must pass ``sphinx-build -W -n --keep-going`` on a machine without network, and the
built pages must not request anything from another host. Hence: MathJax is served from the
site (``_ext/offline_mathjax.py``), intersphinx only uses inventories stored on disk, and the
theme is configured without remote assets.
"""

from __future__ import annotations

import builtins
import importlib
import importlib.util
import inspect
import re
import sys
from pathlib import Path

import numpydoc.xref

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(DOCS / "_ext"))  # local extension: offline_mathjax
sys.path.insert(0, str(ROOT))  # import cbfdocs from the checkout even if not installed

import cbfdocs
from cbfdocs.viz import configure_ffmpeg

# -- Project --------------------------------------------------------------------------------------

project = "cbfdocs"
html_title = "cbfdocs — Control Barrier Functions"
author = "cbfdocs contributors"
copyright = "cbfdocs contributors"
version = release = cbfdocs.__version__

extensions = [
    "myst_nb",
    "parallel_notebooks",  # after myst_nb, before the gallery: see docs/_ext
    "sphinx_gallery.gen_gallery",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
    "sphinx.ext.intersphinx",
    "sphinx.ext.mathjax",
    "sphinxcontrib.bibtex",
    "sphinxcontrib.video",
    "sphinx_proof",
    "sphinx_exercise",
    "sphinx_togglebutton",  # collapses exercise solutions (":class: dropdown")
    "offline_mathjax",
    "explorer_embed",
    "details",
    # the hosted site: configured in the "Hosting" block at the end of this file
    "sphinx_sitemap",
    "notfound.extension",
    "sphinxext.opengraph",
    "hosting",
    "course_titles",  # "Theory 3 · ...", "Demo 3 · ..." in the sidebar, Prev/Next and search
    "page_numbers",  # exercises, theorems and figures numbered per page
]

templates_path = ["_templates"]
exclude_patterns = [
    "_build",
    "_templates",
    "**.ipynb_checkpoints",
    # sphinx-gallery writes a notebook next to every generated page; myst-nb would otherwise
    # read it as a second copy of the page.
    "auto_examples/*.ipynb",
    "auto_examples/**/*.ipynb",
    # Left over by older builds; not written any more (see write_computation_times below).
    "sg_execution_times.rst",
    "auto_examples/sg_execution_times.rst",
    "Thumbs.db",
    ".DS_Store",
]
nitpicky = True  # same as -n; keeps `make html` as strict as CI
# Each gallery script draws its own thumbnail while it runs (cbfdocs.viz.thumbnail); a build
# that does not run the scripts (html-noplot on a fresh clone) has none yet and shows the
# default one. tests/test_site.py checks that a full build wrote every thumbnail.
suppress_warnings = ["sphinx_gallery.thumbnail"]

# -- MyST and notebooks ---------------------------------------------------------------------------

myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
# Theory pages are MyST notebooks: their {code-cell} blocks run at build time. "cache" re-runs a
# page only when its code changes (the cache lives in docs/_build/.jupyter_cache).
nb_execution_mode = "cache"
nb_execution_timeout = 300
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True
# myst-nb would add require.js and the widget manager from a CDN to pages with widget state.
nb_ipywidgets_js: dict[str, dict[str, str]] = {}

# -- API reference --------------------------------------------------------------------------------

autosummary_generate = True  # pages go to docs/api/generated (the :toctree: of api.rst)
# A module's page documents exactly its __all__, re-exports included (cbfdocs.viz.animate is
# documented there, not under cbfdocs.viz.animation).
autosummary_ignore_module_all = False
autosummary_imported_members = False
autodoc_member_order = "bysource"
# Types are documented in the numpydoc "Parameters"/"Returns" sections, which link them;
# repeating the annotations in signatures would only add unresolvable references to
# typing/numpy names and make signatures hard to read.
autodoc_typehints = "none"
autodoc_default_options = {"exclude-members": "__init__, __new__"}

numpydoc_show_class_members = False  # the class template lists members itself
numpydoc_class_members_toctree = False
numpydoc_attributes_as_param_list = True
# Types in "Parameters" are cross-referenced, but only the words listed in
# numpydoc_xref_aliases: free text such as "array_like of shape (n,), optional" stays text
# and cannot break the nitpicky build.
numpydoc_xref_param_type = True
numpydoc_xref_ignore = "all"

# -- Intersphinx: local inventories only ----------------------------------------------------------
# No network at build time: a mapping is enabled only when its inventory is stored on disk as
# docs/_intersphinx/<name>.inv (fetch it once, elsewhere, to get links to the external docs).

_INTERSPHINX_URLS = {
    "python": "https://docs.python.org/3/",
    "numpy": "https://numpy.org/doc/stable/",
    "scipy": "https://docs.scipy.org/doc/scipy/",
    "matplotlib": "https://matplotlib.org/stable/",
}
intersphinx_mapping = {
    name: (url, str(DOCS / "_intersphinx" / f"{name}.inv"))
    for name, url in _INTERSPHINX_URLS.items()
    if (DOCS / "_intersphinx" / f"{name}.inv").is_file()
}
intersphinx_timeout = 1


def _module_exists(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False


def _api_modules() -> list[str]:
    """Module names listed (one per line) in the autosummary table of api.rst."""
    text = (DOCS / "api.rst").read_text(encoding="utf-8")
    return re.findall(r"^\s{3,}(cbfdocs(?:\.\w+)*)\s*$", text, flags=re.MULTILINE)


def _class_aliases(modules: list[str]) -> dict[str, str]:
    """Map the short and full names of documented cbfdocs classes to their API pages.

    Lets docstrings write ``Projection`` or ``cbfdocs.qp.Projection`` as a type and get a link.
    Names defined in two documented modules are ambiguous and stay plain text.
    """
    found: dict[str, list[str]] = {}
    for modname in modules:
        try:
            module = importlib.import_module(modname)
        except Exception:  # autodoc reports import errors with more context
            continue
        for name in getattr(module, "__all__", ()):
            obj = getattr(module, name, None)
            if inspect.isclass(obj) and obj.__module__ == modname:
                found.setdefault(name, []).append(f"{modname}.{name}")
    aliases = {}
    for name, targets in found.items():
        for target in targets:
            aliases[target] = f":class:`~{target}`"
        if len(targets) == 1:
            aliases[name] = f":class:`~{targets[0]}`"
    return aliases


def _alias_target_available(target: str) -> bool:
    """numpydoc's default aliases point at the python and numpy inventories: use them only
    when the inventory is there, otherwise render the words as plain text."""
    return all(name not in target or name in intersphinx_mapping for name in ("python", "numpy"))


numpydoc_xref_aliases = {
    key: value if _alias_target_available(value) else key
    for key, value in numpydoc.xref.DEFAULT_LINKS.items()
}
numpydoc_xref_aliases.update(_class_aliases(_api_modules()))


def _prune_stale_api_pages(modules: list[str]) -> None:
    """Delete generated API pages whose object left ``__all__`` or whose module left api.rst.

    autosummary rewrites the pages it needs but never deletes one, and a leftover page fails
    the -W build ("document isn't included in any toctree") until ``make clean``.
    """
    generated = DOCS / "api" / "generated"
    if not generated.is_dir():
        return
    expected, exhaustive = set(modules), set()
    for modname in modules:
        try:
            names = getattr(importlib.import_module(modname), "__all__", None)
        except Exception:
            continue
        if names is not None:  # the module lists its members: any other page is stale
            exhaustive.add(modname)
            expected.update(f"{modname}.{name}" for name in names)
    for page in generated.glob("*.rst"):
        name = page.stem
        owner = max((m for m in modules if name.startswith(m + ".")), key=len, default=None)
        if name in expected:
            continue
        direct_member = owner is not None and "." not in name[len(owner) + 1 :]
        if owner in exhaustive or not direct_member or _module_exists(name):
            page.unlink()


_prune_stale_api_pages(_api_modules())

# Unresolvable references to things documented elsewhere. Each entry is needed only while the
# corresponding inventory is absent (see intersphinx above); our own names are never ignored.
nitpick_ignore: list[tuple[str, str]] = []
nitpick_ignore_regex: list[tuple[str, str]] = []
if "python" not in intersphinx_mapping:
    # Builtins (float, int, ValueError, ...) appear in class bases and in explicit roles.
    nitpick_ignore += [
        (role, name)
        for role in ("py:class", "py:obj", "py:exc", "py:data", "py:func")
        for name in dir(builtins)
        if not name.startswith("_")
    ]
    # The standard library modules that cbfdocs signatures, bases and docstrings mention.
    nitpick_ignore_regex.append(
        (
            r"py:.*",
            r"(typing|collections|collections\.abc|enum|dataclasses|pathlib|abc|os|io)"
            r"(\..*)?",
        )
    )
# Third-party libraries: numpy types, the scipy/matplotlib objects passed around, qpsolvers
# (backend names) and torch (the DNN demo).
_third_party = [
    name for name in ("numpy", "scipy", "matplotlib") if name not in intersphinx_mapping
] + ["np", "mpl", "qpsolvers", "torch", "imageio_ffmpeg"]
nitpick_ignore_regex.append((r"py:.*", rf"({'|'.join(_third_party)})(\..*)?"))

# Modules planned in DESIGN.md that docstrings already mention but that do not exist yet.
# An entry stops applying as soon as the module exists: from then on a reference to it
# fails until the module is listed in api.rst, as it should.
_PLANNED_MODULES = [
    "barriers", "dynamics", "filters", "status", "sim", "scenarios", "scenarios.point_robot",
    "viz", "interactive", "cli", "observers", "learning", "matrix", "multiagent", "herding",
]  # fmt: skip
nitpick_ignore += [
    ("py:mod", f"cbfdocs.{name}")
    for name in _PLANNED_MODULES
    if not _module_exists(f"cbfdocs.{name}")
]

# -- Bibliography ---------------------------------------------------------------------------------

bibtex_bibfiles = ["refs.bib"]
bibtex_default_style = "plain"
bibtex_reference_style = "author_year"

# -- Gallery --------------------------------------------------------------------------------------

configure_ffmpeg()  # for animations saved while Sphinx runs, outside an example

sphinx_gallery_conf = {
    "examples_dirs": "../gallery",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "within_subsection_order": "gallery_order.DemoOrder",
    "minigallery_sort_order": "gallery_order.minigallery_key",  # the home page's thumbnails
    "matplotlib_animations": (True, "mp4"),
    # sphinx-gallery resets matplotlib (rcdefaults) before each example; the second entry
    # then restores rcParams["animation.ffmpeg_path"] to the imageio-ffmpeg binary.
    "reset_modules": ("matplotlib", "cbfdocs.viz.reset_for_gallery"),
    "backreferences_dir": "api/generated/backreferences",
    "doc_module": ("cbfdocs",),
    "download_all_examples": True,
    # Two gallery scripts at a time (the build budget: 5 minutes on 2 cores). Sphinx itself
    # reads serially (sphinx-proof does not support parallel reading): the theory notebooks
    # run ahead of reading, two at a time, in _ext/parallel_notebooks.py.
    "parallel": 2,
    # sphinx-gallery's scraper, minus the GIF it renders of every animation (the thumbnails
    # are still figures): each animation is drawn once, as its mp4.
    "image_scrapers": ("gallery_scraper.scrape",),
    "remove_config_comments": True,
    # A cell's last expression is shown as its repr, unless it is a path (what
    # Explorer.publish returns: the build machine's own path means nothing to a reader) or
    # a matplotlib artist (``Text(0.5, 1, '...')``).
    "ignore_repr_types": r"pathlib\.|matplotlib\.(text|axes|legend|lines|patches|collections)",
    "show_signature": False,
    # The timing pages load jQuery and DataTables from CDNs; timings belong in `make bench`.
    "write_computation_times": False,
    # plot_gallery is not set here: `-D plot_gallery=0` (make html-noplot) decides.
}

# -- HTML -----------------------------------------------------------------------------------------

html_theme = "sphinx_book_theme"
html_static_path = ["_static"]
html_css_files = ["custom.css"]
html_js_files = ["autoplay-muted.js", "search-snippets.js"]
html_favicon = "_static/favicon.svg"
html_theme_options = {
    # No repository, issue, edit or launch buttons: nothing that points at a remote service.
    # The download button offers the page source and print-to-PDF, both local.
    "use_repository_button": False,
    "use_issues_button": False,
    "use_edit_page_button": False,
    "use_download_button": True,
    "use_fullscreen_button": True,
    "launch_buttons": {},
    "home_page_in_toc": True,
    "show_toc_level": 2,
    "navigation_with_keys": False,
    "show_navbar_depth": 1,
    # Only the current page's branch of the sidebar is rendered: with the full tree every
    # one of the ~400 pages carried the whole API reference, and rendering it was a third
    # of the clean build.
    "collapse_navbar": True,
    "icon_links": [],
}
# The theme's sidebar repeats the search field of the header (two search boxes on every
# page); the header's field (an icon on a phone) is the one that stays.
html_sidebars = {"**": ["navbar-logo.html", "icon-links.html", "sbt-sidebar-nav.html"]}
# An empty default mode makes the theme log a console error on a first visit.
html_context = {"default_mode": "auto"}

mathjax_path = "mathjax/tex-chtml-full.js"  # copied into _static by _ext/offline_mathjax.py
mathjax3_config = {
    # Everything needed is in tex-chtml-full.js; nothing is loaded on demand.
    "loader": {"load": []},
    "options": {"menuOptions": {"settings": {"explorer": False}}},
}

# -- Hosting: base URL, sitemap, 404 page, link previews, page dates, source links ------------
# Everything a hosted copy needs (issue 30): docs/_ext/hosting.py says which environment
# variables the publishing workflow sets, README "Hosting" how a fork publishes its copy.

from hosting import git_dates_available, hosting

#: The repository the pages' source buttons link to: the one setting a fork changes (or it
#: sets CBFDOCS_REPOSITORY_URL; the publishing workflow sets it to the repository it runs in).
#: CITATION.cff names the same repository.
REPOSITORY_URL = "https://github.com/cbfdocs/cbfdocs"

_site = hosting(REPOSITORY_URL)
hosting_root = str(ROOT)

# Where the site is served: the sitemap and the link previews' absolute URLs, and the path
# under which the 404 page (404.md) finds its styles and links, at any depth.
html_baseurl = _site.baseurl
sitemap_url_scheme = "{link}"
# not documents: the 404 page, search, and the indices Sphinx and sphinx-proof generate
sitemap_excludes = ["404.html", "search.html", "genindex.html", "py-modindex.html", "prf-prf.html"]
notfound_urls_prefix = _site.urls_prefix

# Link previews: the page's title and first words; a demo page's image is its gallery
# thumbnail (hosting.py), any other page's the course card. No generated social cards.
ogp_site_url = _site.baseurl
ogp_site_name = "cbfdocs — Control Barrier Functions"
ogp_image = "_static/cbfdocs-card.png"
ogp_image_alt = "cbfdocs: a robot kept outside an obstacle's safety margin"
ogp_description_length = 200
ogp_social_cards = {"enable": False}
ogp_enable_meta_description = False  # hosting.py writes it, with the same text

# "Last updated" on every page: the last commit of the page's source (a gallery page: its
# script; an API page: its module). Outside a git checkout with its whole history (an
# unpacked archive, a shallow clone) it is the date of the build.
html_last_updated_fmt = "%Y-%m-%d"
if git_dates_available(ROOT):
    extensions.append("sphinx_last_updated_by_git")
    git_last_updated_timezone = "UTC"
    # generated pages (gallery, API) keep their "download source" (.rst) button
    git_untracked_show_sourcelink = True
    sitemap_show_lastmod = True

# Source links: the repository, and each page's own file in it ("Show source", "Suggest
# edit"): a gallery page's script, an API page's module (hosting.py), not a generated .rst.
# They are links, nothing is requested from the repository's host: this turns on the
# repository and edit buttons that html_theme_options above leaves off.
html_theme_options.update(
    {
        "repository_url": _site.repository_url,
        "repository_branch": _site.branch,
        "path_to_docs": "docs",
        "use_repository_button": True,
        "use_source_button": True,
        "use_edit_page_button": True,
        # The licences, in every page's footer.
        "extra_footer": (
            "Text and figures: "
            '<a href="https://creativecommons.org/licenses/by/4.0/">CC BY 4.0</a>; '
            f'code: <a href="{_site.repository_url}/blob/{_site.branch}/LICENSE">MIT</a>. '
            f'<a href="{_site.repository_url}/blob/{_site.branch}/CITATION.cff">'
            "Cite this course</a>."
        ),
    }
)
html_context.update(
    {
        "edit_page_provider_name": "GitHub",
        "edit_page_url_template": (
            f"{_site.repository_url}/edit/{_site.branch}/"
            "{{ cbfdocs_source_path or (doc_path + file_name) }}"
        ),
    }
)
