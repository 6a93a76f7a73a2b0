"""The README's Python example runs and prints what its comments say."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

README = Path(__file__).parent.parent / "README.md"


def test_readme_example_runs_and_its_comments_hold():
    text = README.read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks
    code = blocks[0]
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, str(README), "exec"), {})
    printed = out.getvalue().splitlines()
    promised = [m.strip() for m in re.findall(r"print\(.*\)\s+#\s*(.*)", code)]
    assert len(printed) == len(promised)
    for got, want in zip(printed, promised):
        # A comment may shorten a float with "...": the pieces around it appear in order.
        pieces = want.split("...")
        assert got.startswith(pieces[0]), (got, want)
        pos = len(pieces[0])
        for piece in pieces[1:]:
            pos = got.find(piece, pos)
            assert pos >= 0, (got, want)
