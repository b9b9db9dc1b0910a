"""Sphinx configuration of the nlqr documentation site.

Build: ``python -m sphinx -W --keep-going -b html docs docs/_build/html`` (warnings are
errors). The gallery (``docs/gallery_src/plot_*.py``) is executed by sphinx-gallery at
every build; with the environment variable ``CI`` set its examples run at reduced size.
"""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "examples"))  # the gallery imports examples/*.py
sys.path.insert(0, str(HERE / "gallery_src"))
sys.path.insert(0, str(HERE / "_ext"))

from nlqr_gallery import WrittenFigures  # noqa: E402 - after the path is set

project = "nlqr"
author = "the nlqr engineers"
copyright = "2026, the nlqr engineers"  # noqa: A001 - Sphinx's name
release = version = "0.1.0"

extensions = [
    "myst_parser",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.intersphinx",
    "sphinx.ext.mathjax",
    "sphinx-mathjax-offline",  # MathJax shipped with the site: it renders offline too
    "sphinx_click",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "_ext", "gallery_src"]
myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3

html_theme = "furo"
html_title = "nlqr"
html_static_path: list[str] = []

autosummary_generate = True
autodoc_typehints = "none"  # numpydoc's Parameters sections carry the types
autodoc_default_options = {"members": True, "inherited-members": False}
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

intersphinx_mapping = {
    "python": ("https://docs.python.org/3", None),
}
intersphinx_disabled_reftypes = ["*"]
intersphinx_timeout = 1
# no network here or in CI: intersphinx is off unless NLQR_DOCS_INTERSPHINX is set
if not os.environ.get("NLQR_DOCS_INTERSPHINX"):
    intersphinx_mapping = {}

# Links to files of the repository outside docs/ are written as paths in the markdown
# pages (they read well on GitHub too); MyST would warn that they are not documents.
suppress_warnings = ["myst.xref_missing"]

# --- pages not listed in index.md ------------------------------------------------------

_LISTED_ELSEWHERE = {"index", "README"}


def _unlisted_pages(index_text: str) -> list[str]:
    """Top-level markdown pages of docs/ that index.md's toctrees do not name."""
    names = {line.strip() for line in index_text.splitlines()}
    return sorted(p.stem for p in HERE.glob("*.md") if p.stem not in names | _LISTED_ELSEWHERE)


def _add_unlisted_pages(app, docname, source):  # noqa: ANN001 - Sphinx's event API
    """A "More" toctree in index.md for every page of docs/ it does not list."""
    if docname != "index":
        return
    extra = _unlisted_pages(source[0])
    if extra:
        source[0] += "\n```{toctree}\n:maxdepth: 1\n:caption: More\n\n" + "\n".join(extra)
        source[0] += "\n```\n"


def setup(app):  # noqa: ANN001, ANN201 - Sphinx's extension API
    app.connect("source-read", _add_unlisted_pages)


# --- the gallery ------------------------------------------------------------------------

GALLERY_OUT = HERE / "_build" / "gallery-out"
"""Where gallery examples write their figures; the scraper below picks them up."""
os.environ["NLQR_GALLERY_OUT"] = str(GALLERY_OUT)
if GALLERY_OUT.exists():
    shutil.rmtree(GALLERY_OUT)


sphinx_gallery_conf = {
    "examples_dirs": "gallery_src",
    "gallery_dirs": "gallery",
    "filename_pattern": r"/plot_",
    "image_scrapers": (WrittenFigures(GALLERY_OUT),),
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "reset_modules": (),
    "show_memory": False,
    "plot_gallery": "True",
}
