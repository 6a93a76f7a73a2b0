"""The documentation site's generated sources (docs/sitegen.py): the landing page takes the
README's sections as they are, including those a later change adds, and the gallery's
copies of the examples get the title sphinx-gallery needs. (The site itself is built with
warnings as errors by scripts/docs.sh, which scripts/test.sh runs.)"""

from __future__ import annotations

import importlib.util
from pathlib import Path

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
