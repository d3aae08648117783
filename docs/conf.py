"""Sphinx configuration of the dither-toolkit documentation (``make docs``).

The build is offline (no intersphinx, no downloads) and runs with warnings as errors.
The examples gallery (``docs/examples/plot_*.py``) is executed during the build, and
the performance page is generated from ``benchmarks/results/*.json``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(DOCS / "_ext"))
os.environ.setdefault("MPLBACKEND", "agg")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


import toolkit  # noqa: E402  (after the path is set)

project = "dither-toolkit"
author = "dither-toolkit developers"
copyright = "dither-toolkit developers"
try:
    from importlib.metadata import version as _version

    release = _version("dither-toolkit")
except Exception:  # not installed: the source tree is still documented
    release = "0.1.0"

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
    "citations",
    "benchresults",
    "modeltables",
    "clihelp",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "examples", "Thumbs.db", ".DS_Store"]
templates_path = []

myst_enable_extensions = ["colon_fence", "dollarmath", "deflist"]
myst_heading_anchors = 3

autosummary_generate = True
autodoc_default_options = {"members": True, "show-inheritance": False}
autodoc_typehints = "none"
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_validation_checks = set()
# The docstrings list their sources (the paper with its equation numbers) under
# References without always citing them inline; that is deliberate, not an error.
suppress_warnings = ["ref.citation"]

sphinx_gallery_conf = {
    "examples_dirs": str(DOCS / "examples"),
    "gallery_dirs": str(DOCS / "gallery"),
    "filename_pattern": r"/plot_",
    "abort_on_example_error": True,
    "download_all_examples": False,
    "within_subsection_order": "FileNameSortKey",
    "min_reported_time": 0,
    "show_memory": False,
    "image_scrapers": ("matplotlib", "figscraper.figure_scraper"),
}

html_theme = "furo"
html_title = f"dither-toolkit {release}"
html_static_path = []

assert toolkit.__name__ == "toolkit"
