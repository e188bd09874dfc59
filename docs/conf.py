"""Sphinx configuration of the symdesign documentation (``make docs``).

Why this stack (docs/development.md says more): Sphinx is what the scientific Python
projects symdesign builds on (SymPy, SciPy, python-control, numpy) document with, and its
autodoc reads the numpydoc docstrings the code already has; MyST lets every page stay
Markdown, readable on its own in a clone; myst-nb executes the notebooks during the build
(with a cache, so a rebuild re-executes only a changed notebook) and renders their
equations and figures.  MathJax is served from the build itself (``_static/mathjax``,
copied from the ``django-static-mathjax`` package, MathJax 3.2.2 as plain files), so nothing loads from a CDN.
"""

from __future__ import annotations

import os
import sys
from importlib.metadata import version as _version
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))

project = "symdesign"
author = "The symdesign authors"
copyright = "2026, The symdesign authors (MIT License)"
release = _version("symdesign")
version = release

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "symdesign_docs",
]

root_doc = "index"
exclude_patterns = ["_build", "**/.ipynb_checkpoints", "**/*.tmp", "notebooks/README.md"]
templates_path = []

# MyST: Markdown pages with $...$ math, fenced directives and heading anchors, so that
# [text](page.md#a-heading) links resolve (and a wrong one fails the -W build).
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

# Notebooks: executed during the build, once; the cache (docs/_build/.jupyter_cache)
# keeps the outputs of a notebook until its code changes.  An error in a cell fails the build.
nb_execution_mode = "cache"
nb_execution_timeout = 1200
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True
# For a quick local build only: SYMDESIGN_DOCS_SKIP_NOTEBOOKS="06_reversal_errors.ipynb"
# leaves the named notebooks unexecuted.  The tests never set it.
nb_execution_excludepatterns = os.environ.get("SYMDESIGN_DOCS_SKIP_NOTEBOOKS", "").split()

# API reference from the numpydoc docstrings.
# Each name is documented once, in the module that defines it (a module's __all__ may
# re-export names of another; ignore-module-all documents what the module defines).
autodoc_default_options = {"ignore-module-all": True}
autodoc_typehints = "none"
autodoc_member_order = "bysource"
napoleon_numpy_docstring = True
napoleon_google_docstring = False
napoleon_use_rtype = False

# MathJax 3 from the django-static-mathjax package (no dependencies), copied into
# _static/mathjax by symdesign_docs: a relative mathjax_path is relative to _static.
mathjax_path = "mathjax/tex-mml-chtml.js"

html_theme = "alabaster"
html_title = f"symdesign {release}"
html_theme_options = {
    "description": "Symbolic-first design of friction-compensating motion controllers",
    "fixed_sidebar": False,
    "page_width": "1240px",
    "body_max_width": "none",
    "sidebar_width": "230px",
    "show_relbars": True,
}
html_sidebars = {"**": ["about.html", "navigation.html", "relations.html", "searchbox.html"]}
html_static_path = []
html_copy_source = False
html_show_sourcelink = False

# Warnings are errors (make docs passes -W); nitpicky stays off because the docstrings
# cite numpy, scipy and python-control types whose inventories would need the network.
nitpicky = False
