"""Sphinx configuration of the stc-drake documentation.

Build it with ``sphinx-build -W docs docs/_build`` from the repository's root.
"""

import sys
from importlib import metadata
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))           # document the work tree's stc_drake
sys.path.insert(0, str(DOCS / "_ext"))  # the local pydrake_system extension

project = "stc-drake"
author = "the stc-drake authors"
try:
    release = metadata.version("stc-drake")
except metadata.PackageNotFoundError:
    release = ""
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "pydrake_system",
]

root_doc = "index"
source_suffix = {".md": "markdown"}
exclude_patterns = ["_build", "_ext"]

# MyST: `page.md#a-heading` links resolve to the headings of levels 1 to 3.
myst_heading_anchors = 3

# The API reference: Google-style docstrings (Args:, Returns:, Raises:).
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_include_init_with_doc = False
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
autodoc_class_signature = "mixed"

html_theme = "alabaster"
html_title = f"stc-drake {release}".strip()
html_show_sourcelink = False
