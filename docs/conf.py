"""Sphinx configuration of the documentation site (``bash scripts/docs.sh`` builds it into
``docs/_build/html``, warnings as errors).

- The Markdown of ``docs/`` through myst-parser, as it is in the repository.
- The landing page (``index.md``) includes sections of ``README.md`` cut out by
  ``sitegen.py`` (``sitegen.LANDING``): the two commands, and the yardstick's answer and
  the regime map once the README has them (a section the README does not have yet is left
  out, with no warning), so the front page is the README's, not a copy kept by hand.
- The API reference (``api.rst``) by autodoc from the docstrings (numpydoc, through
  napoleon); the compiled ``pmsm_fcs._core`` gives its own signatures.
- The gallery by sphinx-gallery, running ``examples/`` and ``examples/fmu/`` (copies made
  by ``sitegen.py`` with a title from each script's first docstring line; the scripts stay
  plain scripts). ``motulator_drive.py`` needs Python >= 3.12 and motulator: this
  configuration runs it in ``target/motulator-venv`` (``scripts/motulator_venv.py`` makes
  it, the venv of the motulator tests) before the build, and its page shows the figure and
  output of that run (``sitegen.run_elsewhere``); if it fails, so does the build.
"""

from __future__ import annotations

import os
import re
import sys
import tempfile
from pathlib import Path

import pmsm_fcs

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "scripts"))
import motulator_venv  # noqa: E402
from sitegen import ELSEWHERE, run_elsewhere, write_gallery_sources, write_landing  # noqa: E402

project = "pmsm-fcs"
author = "the pmsm-fcs authors"
copyright = "the pmsm-fcs authors, MIT license"
release = version = pmsm_fcs.__version__
extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx_gallery.gen_gallery",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
# _generated: only included (landing.md) or turned into the gallery by sphinx-gallery.
exclude_patterns = ["_build", "_generated", "Thumbs.db", ".DS_Store"]
html_theme = "furo"
html_title = f"pmsm-fcs {release}"
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]
napoleon_numpy_docstring = True
napoleon_google_docstring = False
# Attributes as fields of the class, so that a documented property is not described twice.
napoleon_use_ivar = True
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "undoc-members": False}
nitpicky = False


def _absolute_values(app, what, name, obj, options, lines) -> None:
    """The docstrings write an absolute value as ``|i_d|`` (numpydoc prose, also read with
    ``help()``); in reST that is a substitution, so the bars are escaped here."""
    lines[:] = [re.sub(r"\|([A-Za-z_][\w*^]*)\|", r"\\|\1\\|", line) for line in lines]


def setup(app) -> None:
    app.connect("autodoc-process-docstring", _absolute_values)


write_landing()
_sources = write_gallery_sources(run_elsewhere(str(motulator_venv.ensure())))
# The examples write their figures here, not into the source tree (they are also shown).
os.environ.setdefault("PMSM_FCS_EXAMPLE_OUT", tempfile.mkdtemp(prefix="pmsm-fcs-docs-"))
os.environ.setdefault("MPLBACKEND", "Agg")
sphinx_gallery_conf = {
    "examples_dirs": [_sources],
    "gallery_dirs": ["gallery"],
    # Every example runs here but those run in another Python above (sitegen.ELSEWHERE).
    "filename_pattern": r"/(?!(?:" + "|".join(map(re.escape, ELSEWHERE)) + r")$)[^/]+\.py$",
    "abort_on_example_error": True,
    "only_warn_on_example_error": False,
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "write_computation_times": False,
}
