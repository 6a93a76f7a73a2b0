"""What docs/conf.py generates before Sphinx reads the sources: the landing page's README
sections (``_generated/landing.md``), the gallery's copies of the examples
(``_generated/gallery_src``), and the runs of the examples that need another Python
(:data:`ELSEWHERE`: their figures in ``_generated/figures``, shown on their gallery pages).
Plain functions, so that tests/test_docs_site.py checks them."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
GENERATED = DOCS / "_generated"
#: Where the examples run elsewhere save their figures (inside the Sphinx sources, so that
#: their pages can show them).
FIGURES = GENERATED / "figures"
#: Examples that need another Python, by file name, with the figure each saves:
#: motulator needs Python >= 3.12, so that example runs in the venv that
#: scripts/motulator_venv.py makes (the one its tests use), not in sphinx-gallery's Python.
ELSEWHERE = {"motulator_drive.py": "motulator_drive.png"}

#: README sections on the landing page, by the start of their heading (``##`` or ``###``,
#: case ignored), in this order; the first heading that matches each is taken.
LANDING = ("Two commands on a fresh machine", "The yardstick", "Against FOC",
           "The regime map")  # fmt: skip


def _readme_sections(text: str) -> list[tuple[str, str]]:
    """The ``##`` and ``###`` sections of a Markdown text (headings outside code fences),
    each up to the next heading of its level or above: (heading, text) in order."""
    lines = text.splitlines()
    heads, fence = [], False
    for i, line in enumerate(lines):
        if line.startswith("```"):
            fence = not fence
        m = None if fence else re.match(r"(#{2,3}) (.+)", line)
        if m:
            heads.append((i, len(m.group(1)), m.group(2).strip()))
    out = []
    for n, (i, level, heading) in enumerate(heads):
        end = next((j for j, lv, _ in heads[n + 1 :] if lv <= level), len(lines))
        body = lines[i:end]
        if level == 3:  # on the landing page every section is a section of its own
            body = [body[0][1:], *body[1:]]
        out.append((heading, "\n".join(body)))
    return out


def _site_links(text: str) -> str:
    """README links made valid on the site: ``docs/x.md`` is a page here; another file of
    the repository is named, not linked (the site has no copy of it)."""
    text = re.sub(r"\]\(docs/([^)#]+\.md)(#[^)]*)?\)", r"](\1\2)", text)
    return re.sub(r"\[([^\]]+)\]\((?!https?://|[\w-]+\.md|#)([^)]+)\)", r"\1 (`\2`)", text)


def landing(readme: str) -> str:
    """The landing page's Markdown: the :data:`LANDING` sections of ``readme`` that exist."""
    sections = _readme_sections(readme)
    parts = []
    for wanted in LANDING:
        for heading, body in sections:
            if heading.lower().startswith(wanted.lower()):
                parts.append(_site_links(body))
                break
    return "\n\n".join(parts) + "\n"


def write_landing() -> None:
    GENERATED.mkdir(exist_ok=True)
    text = landing((ROOT / "README.md").read_text(encoding="utf-8"))
    (GENERATED / "landing.md").write_text(text, encoding="utf-8")


def run_elsewhere(python: str) -> dict[str, str]:
    """Runs each :data:`ELSEWHERE` example with ``python``, its figure saved into
    :data:`FIGURES`: what each printed, by file name. An example that fails, or saves no
    figure, raises ``RuntimeError`` with its output (and so stops the site's build)."""
    FIGURES.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "MPLBACKEND": "Agg", "PMSM_FCS_EXAMPLE_OUT": str(FIGURES)}
    printed = {}
    for name, figure in ELSEWHERE.items():
        (FIGURES / figure).unlink(missing_ok=True)
        script = ROOT / "examples" / name
        proc = subprocess.run([python, str(script)], capture_output=True, text=True,
                              env=env, cwd=ROOT, timeout=900)  # fmt: skip
        if proc.returncode != 0 or not (FIGURES / figure).is_file():
            raise RuntimeError(
                f"examples/{name} failed in {python} (exit {proc.returncode}, figure "
                f"{figure} {'saved' if (FIGURES / figure).is_file() else 'missing'}):\n"
                f"{proc.stdout[-2000:]}\n{proc.stderr[-3000:]}"
            )
        printed[name] = proc.stdout.replace(f"{ROOT}{os.sep}", "")
    return printed


def _shown_run(name: str, printed: str) -> str:
    """The text block that ends the gallery copy of an example run elsewhere: its figure
    (also the gallery's thumbnail) and what it printed."""
    figure = (FIGURES / ELSEWHERE[name]).relative_to(DOCS).as_posix()
    output = "".join(f"#     {line}\n" if line else "#\n" for line in printed.splitlines())
    return (
        "\n\n# %%\n"
        "# Run as the site was built, in ``target/motulator-venv`` (a Python >= 3.12 with\n"
        "# motulator, made by ``scripts/motulator_venv.py``): the figure it saved and what\n"
        "# it printed.\n#\n"
        f"# .. image:: /{figure}\n#    :alt: {ELSEWHERE[name]}\n#\n"
        f"# .. code-block:: none\n#\n{output}\n"
        f"# sphinx_gallery_thumbnail_path = {figure!r}\n"
    )


def _gallery_copy(src: Path, dst: Path, printed: str | None = None) -> None:
    """``src`` with a reST title from its docstring's first line (sphinx-gallery's need);
    an example run elsewhere (``printed``: its output) ends with its figure and output."""
    text = src.read_text(encoding="utf-8")
    m = re.match(r'\s*"""(.*?)\n(.*?)"""', text, re.S)
    if m is None:
        raise ValueError(f"{src}: an example needs a module docstring")
    first, rest = m.group(1).strip(), m.group(2)
    if rest.lstrip().startswith("=="):  # already titled
        body = text
    else:
        title = first.rstrip(".")
        body = f'"""\n{title}\n{"=" * len(title)}\n{rest}"""' + text[m.end() :]
    if printed is not None:
        body = body.rstrip("\n") + _shown_run(src.name, printed)
    dst.write_text(body, encoding="utf-8")


def write_gallery_sources(printed: dict[str, str] | None = None) -> str:
    """The gallery's sources: ``examples/*.py``, and ``examples/fmu/*.py`` as a subsection;
    ``printed``: the output of the :data:`ELSEWHERE` examples (:func:`run_elsewhere`)."""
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
            shown = (printed or {}).get(script.name) if not sub else None
            _gallery_copy(script, dst / script.name, shown)
    return str(top)
