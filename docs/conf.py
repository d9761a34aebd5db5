"""Sphinx configuration: the markdown guides (MyST) and the API reference from the numpydoc
docstrings. Built with warnings as errors in .ci/run:

    python -m sphinx -W -b html docs docs/_build/html
"""

project = "ridebands"
author = "the ridebands developers"
extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.autosummary", "numpydoc"]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build"]
autosummary_generate = False
autodoc_default_options = {"members": True, "undoc-members": False}
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
myst_heading_anchors = 3
# the guides link to the examples and benchmarks beside docs/ (files, not pages)
suppress_warnings = ["myst.xref_missing"]
html_theme = "alabaster"
