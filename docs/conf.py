"""Sphinx configuration of the manual's site (building-the-docs.md says how to build it).

The pages are the Markdown files of this folder, read by MyST as they are; api.md documents the
public API from its docstrings (autodoc, numpy style through napoleon); cli-reference.md holds
every command's ``--help``, and the navigation follows index.md's list of pages
(``sphinx_pycoop``, this folder's extension)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import pycoop  # noqa: E402

project = "pycoop"
release = version = pycoop.__version__
extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.napoleon",
              "sphinx_pycoop"]
source_suffix = {".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build"]
# the pages' unlabelled blocks are program output and file listings, shown as they are
highlight_language = "none"
# links to a heading of a page (`page.md#a-heading`), as GitHub makes them
myst_heading_anchors = 3

autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "description"
napoleon_google_docstring = False
napoleon_numpy_docstring = True

html_theme = "furo"
html_title = f"pycoop {release}"
