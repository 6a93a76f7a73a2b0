"""The documentation site's generated sources (docs/sitegen.py): the landing page takes the
README's sections as they are, including those a later change adds, and the gallery's
copies of the examples get the title sphinx-gallery needs. (The site itself is built with
warnings as errors by scripts/docs.sh, which scripts/test.sh runs.)"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("sitegen", ROOT / "docs" / "sitegen.py")
sitegen = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(sitegen)

README = """# pkg

## Two commands on a fresh machine

```bash
bash scripts/test.sh
## not a heading: inside a fence
```

## Example

Not on the landing page.

## What the reproduction finds

### The regime map

FCS wins below a pulse number of 20 ([spec](docs/spec.md#fmu), [code](python/x.py)).

### Another finding

Not on the landing page either.
"""


def test_landing_takes_the_readme_sections_that_exist_in_order():
    page = sitegen.landing(README)
    assert page.startswith("## Two commands on a fresh machine")
    assert "## not a heading: inside a fence" in page  # the fence is kept whole
    assert "## The regime map" in page  # a ### section becomes a section of its own
    assert page.index("Two commands") < page.index("regime map")
    assert "Not on the landing page" not in page
    assert "[spec](spec.md#fmu)" in page  # docs/ pages are pages of the site
    assert "code (`python/x.py`)" in page  # other files are named, not linked


def test_landing_of_the_readme_has_its_two_commands():
    page = sitegen.landing((ROOT / "README.md").read_text(encoding="utf-8"))
    assert "bash scripts/reproduce.sh" in page and "bash scripts/test.sh" in page


def test_gallery_copies_get_a_title_from_the_docstring(tmp_path):
    src = ROOT / "examples" / "one_decision.py"
    sitegen._gallery_copy(src, tmp_path / "x.py")
    lines = (tmp_path / "x.py").read_text().splitlines()
    title = "One decision of each controller, and what it counted"
    assert lines[:3] == ['"""', title, "=" * len(title)]
    code = src.read_text().split('"""', 2)[2]
    assert (tmp_path / "x.py").read_text().endswith(code)  # the script itself unchanged


def _elsewhere_in(tmp_path, monkeypatch, script: str) -> None:
    """sitegen with one example to run elsewhere, ``examples/x.py`` = ``script``, in a
    scratch tree (its figures under tmp_path/docs/_generated/figures)."""
    (tmp_path / "examples").mkdir()
    (tmp_path / "examples" / "x.py").write_text(script)
    docs = tmp_path / "docs"
    monkeypatch.setattr(sitegen, "ROOT", tmp_path)
    monkeypatch.setattr(sitegen, "DOCS", docs)
    monkeypatch.setattr(sitegen, "FIGURES", docs / "_generated" / "figures")
    monkeypatch.setattr(sitegen, "ELSEWHERE", {"x.py": "x.png"})


SAVES = '''"""Saves x.png.

Prints three lines.
"""
import os, pathlib, sys
print("line one")
print()
print("fine")
pathlib.Path(os.environ["PMSM_FCS_EXAMPLE_OUT"], "x.png").write_bytes(b"png")
sys.exit(0)
'''


def test_an_example_run_elsewhere_shows_its_figure_and_output(tmp_path, monkeypatch):
    import sys

    _elsewhere_in(tmp_path, monkeypatch, SAVES)
    printed = sitegen.run_elsewhere(sys.executable)
    assert printed == {"x.py": "line one\n\nfine\n"}
    assert (tmp_path / "docs" / "_generated" / "figures" / "x.png").read_bytes() == b"png"
    sitegen._gallery_copy(tmp_path / "examples" / "x.py", tmp_path / "y.py", printed["x.py"])
    page = (tmp_path / "y.py").read_text()
    assert page.startswith('"""\nSaves x.png\n===========\n')
    assert SAVES.split('"""', 2)[2].rstrip("\n") in page  # the script itself unchanged
    tail = page.split("# %%\n", 1)[1]
    assert "# .. image:: /_generated/figures/x.png\n" in tail
    assert "#     line one\n#\n#     fine\n" in tail
    assert tail.endswith("# sphinx_gallery_thumbnail_path = '_generated/figures/x.png'\n")
    compile(page, "y.py", "exec")  # still a Python script


def test_an_example_run_elsewhere_that_fails_stops_the_build(tmp_path, monkeypatch):
    import sys

    _elsewhere_in(tmp_path, monkeypatch, SAVES.replace("sys.exit(0)", "sys.exit(3)"))
    with pytest.raises(RuntimeError, match=r"(?s)examples/x\.py failed .*exit 3.*line one"):
        sitegen.run_elsewhere(sys.executable)
    no_figure = SAVES.replace('write_bytes(b"png")', "exists()")
    (tmp_path / "examples" / "x.py").write_text(no_figure)
    with pytest.raises(RuntimeError, match="figure x.png missing"):
        sitegen.run_elsewhere(sys.executable)
