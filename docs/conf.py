"""Sphinx configuration of the documentation site (``bash scripts/docs.sh`` builds it into
``docs/_build/html``, warnings as errors).

- The Markdown of ``docs/`` through myst-parser, as it is in the repository.
- The landing page (``index.md``) includes sections of ``README.md`` cut out here
  (:data:`LANDING`): the two commands, and the yardstick's answer and the regime map once
  the README has them (a section the README does not have yet is left out, with no warning),
  so the site's front page is the README's, never a copy kept in sync by hand.
- The API reference (``api.rst``) by autodoc from the docstrings (numpydoc, through
  napoleon); the compiled ``pmsm_fcs._core`` gives its own signatures.
- The gallery by sphinx-gallery, running ``examples/`` and ``examples/fmu/`` (copies made
  here with a title taken from each script's first docstring line; the scripts stay plain
  scripts). ``motulator_drive.py`` needs Python >= 3.12 and motulator: shown, not run.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from pathlib import Path

import pmsm_fcs

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
GENERATED = DOCS / "_generated"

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

#: README sections on the landing page, by the start of their heading (case ignored).
LANDING = ("Two commands on a fresh machine", "The yardstick", "The regime map")


def _readme_sections(text: str) -> dict[str, str]:
    """The ``## `` sections of a Markdown text (outside code fences), by heading."""
    sections: dict[str, list[str]] = {}
    current, fence = None, False
    for line in text.splitlines():
        if line.startswith("```"):
            fence = not fence
        if not fence and line.startswith("## "):
            current = line[3:].strip()
            sections[current] = []
        if current is not None:
            sections[current].append(line)
    return {k: "\n".join(v) for k, v in sections.items()}


def _site_links(text: str) -> str:
    """README links made valid on the site: ``docs/x.md`` is a page here; another file of
    the repository is named, not linked (the site has no copy of it)."""
    text = re.sub(r"\]\(docs/([^)#]+\.md)(#[^)]*)?\)", r"](\1\2)", text)
    return re.sub(r"\[([^\]]+)\]\((?!https?://|[\w-]+\.md|#)([^)]+)\)", r"\1 (`\2`)", text)


def write_landing() -> None:
    sections = _readme_sections((ROOT / "README.md").read_text(encoding="utf-8"))
    parts = []
    for wanted in LANDING:
        for heading, body in sections.items():
            if heading.lower().startswith(wanted.lower()):
                parts.append(_site_links(body))
                break
    GENERATED.mkdir(exist_ok=True)
    (GENERATED / "landing.md").write_text("\n\n".join(parts) + "\n", encoding="utf-8")


def _gallery_copy(src: Path, dst: Path) -> None:
    """``src`` with a reST title from its docstring's first line (sphinx-gallery's need)."""
    text = src.read_text(encoding="utf-8")
    m = re.match(r'\s*"""(.*?)\n(.*?)"""', text, re.S)
    if m is None:
        raise ValueError(f"{src}: an example needs a module docstring")
    first, rest = m.group(1).strip(), m.group(2)
    if rest.lstrip().startswith("=="):  # already titled
        shutil.copyfile(src, dst)
        return
    title = first.rstrip(".")
    body = f'"""\n{title}\n{"=" * len(title)}\n{rest}"""' + text[m.end() :]
    dst.write_text(body, encoding="utf-8")


def write_gallery_sources() -> str:
    """The gallery's sources: ``examples/*.py``, and ``examples/fmu/*.py`` as a subsection."""
    top = GENERATED / "gallery_src"
    shutil.rmtree(top, ignore_errors=True)
    for sub, header in (
        ("", "Examples\n========\n\nThe scripts of ``examples/``, run as the documentation "
         "is built; each one also runs alone with ``python``."),
        ("fmu", "The FMU\n-------\n\nThe controller as an FMI 2.0 co-simulation FMU "
         "(``pmsm-fcs export-fmu``; ``examples/fmu/README.md`` for Simulink and OpenModelica)."),
    ):  # fmt: skip
        dst = top / sub
        dst.mkdir(parents=True)
        (dst / "GALLERY_HEADER.rst").write_text(header + "\n", encoding="utf-8")
        for script in sorted((ROOT / "examples" / sub).glob("*.py")):
            _gallery_copy(script, dst / script.name)
    return str(top)


def _absolute_values(app, what, name, obj, options, lines) -> None:
    """The docstrings write an absolute value as ``|i_d|`` (numpydoc prose, also read with
    ``help()``); in reST that is a substitution, so the bars are escaped here."""
    lines[:] = [re.sub(r"\|([A-Za-z_][\w*^]*)\|", r"\\|\1\\|", line) for line in lines]


def setup(app) -> None:
    app.connect("autodoc-process-docstring", _absolute_values)


write_landing()
_sources = write_gallery_sources()
# The examples write their figures here, not into the source tree (they are also shown).
os.environ.setdefault("PMSM_FCS_EXAMPLE_OUT", tempfile.mkdtemp(prefix="pmsm-fcs-docs-"))
os.environ.setdefault("MPLBACKEND", "Agg")
sphinx_gallery_conf = {
    "examples_dirs": [_sources],
    "gallery_dirs": ["gallery"],
    # Every example runs but motulator's (Python >= 3.12 and motulator, not in this build).
    "filename_pattern": r"/(?!motulator_drive)[^/]+\.py$",
    "abort_on_example_error": True,
    "only_warn_on_example_error": False,
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "write_computation_times": False,
}
