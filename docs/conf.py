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
    "canonical",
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
# the tables list what the module pages document: the names in a module's __all__
autosummary_ignore_module_all = False
autodoc_default_options = {"members": True, "show-inheritance": False}
autodoc_typehints = "none"
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
# numpydoc's docstring checks (numpydoc.validate.ERROR_MSGS); a failed check is a warning,
# so an error of the build. The parameters: every one documented (PR01), none unknown
# (PR02), in the signature's order (PR03), ``name : type`` with a space (PR10), a type not
# ending in a period (PR05), the long type names (PR06), a description (PR07) starting with
# a capital (PR08) and ending with a period (PR09). The returns: a description starting
# with a capital (RT04) and ending with a period (RT05). The layout: the summary right
# after the quotes (GL01), no tabs (GL05), known sections (GL06), a deprecation before the
# extended summary (GL09), directives with two colons (GL10), no leading space in the
# summary (SS04), See Also descriptions ending with a period (SA02).
numpydoc_validation_checks = {
    "PR01", "PR02", "PR03", "PR05", "PR06", "PR07", "PR08", "PR09", "PR10",
    "RT04", "RT05",
    "GL01", "GL05", "GL06", "GL09", "GL10",
    "SS04", "SA02",
}
# Not validated: the code generated from theory/ (its docstrings are written by
# theory/codegen.py), the numba kernels (compiled loops whose arguments are the arrays of
# their one caller, internal) and private names.
numpydoc_validation_exclude = {
    r"^toolkit\.friction\.generated\.",
    r"^toolkit\.simulation\.kernel(_laws|_servo|_stribeck|_lugre)?\.",
    r"^toolkit\.linear\.(freqresp|rankone)_kernel\.",
    r"\._(?!_)",
}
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
