"""The layout keeps its small rooms (issue 23): no Python module of the package over
:data:`PY_LIMIT` lines, no Rust file over :data:`RS_LIMIT`, and no import circle in the Python
package or in a Rust crate. Every failure lists all the offenders.

Python imports are read with :mod:`ast`, never executed, and counted in two graphs:

- **module level**: the imports Python runs while it imports the module (anywhere outside a
  function body, ``if TYPE_CHECKING:`` blocks excepted, which never run). A circle here can
  break at import time, depending on which module is imported first.
- **all imports**: the module-level ones and those inside functions (imported when the
  function runs). A function-level import that closes a circle does not fail at import, but
  it is still two modules that need each other, the circle deferred rather than removed; the
  layout wants every dependency to go one way, so this graph must have no circle either.

An import counts as an edge to the module whose names it takes: ``from pkg import name``
to ``pkg.name`` when that is a module of the package, else to ``pkg``; ``_core`` (the
compiled extension, ``_core.pyi``) is a module with no imports. The parents that Python
initialises before a submodule are not counted: a package's ``__init__`` gathering its
children's names (parent -> child) is the allowed direction, and the interpreter's
initialisation of the parent is not a use of the parent's names by the child (a child
that does take names from its parent's ``__init__`` gets its edge).

Rust: per crate (``rust/*/src``), an edge from each module to every module of the same
crate that its code names by a ``crate::`` path (in ``use`` declarations, braces expanded,
or inline) or by a ``super::`` path outside inline modules, resolved to the longest prefix
that is a module (``use crate::plant::Plant`` -> ``plant``). Inline ``mod tests { use
super::*; }`` refers to its own file and is not an edge. Comments and string literals are
removed first.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Iterable
from pathlib import Path
from typing import Optional

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "python" / "pmsm_fcs"
RUST = ROOT / "rust"
#: The limits of docs/STYLE (issue 23): lines per Python module and per Rust file.
PY_LIMIT = 450
RS_LIMIT = 600


# -- line counts -------------------------------------------------------------------------
def _lines(path: Path) -> int:
    return len(path.read_text(encoding="utf-8").splitlines())


def _rust_files() -> list[Path]:
    return sorted(p for p in RUST.rglob("*.rs") if "target" not in p.relative_to(RUST).parts)


def _too_long(paths: Iterable[Path], limit: int) -> list[str]:
    return [f"{p.relative_to(ROOT)}: {n} lines" for p in paths if (n := _lines(p)) > limit]


def test_no_python_module_over_the_limit():
    offenders = _too_long(sorted(PACKAGE.rglob("*.py")), PY_LIMIT)
    assert not offenders, f"Python modules over {PY_LIMIT} lines:\n" + "\n".join(offenders)


def test_no_rust_file_over_the_limit():
    offenders = _too_long(_rust_files(), RS_LIMIT)
    assert not offenders, f"Rust files over {RS_LIMIT} lines:\n" + "\n".join(offenders)


# -- cycles ------------------------------------------------------------------------------
def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with a circle (Tarjan), each sorted, the list
    sorted: every group of modules that import each other, directly or round a loop."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:  # recursion depth: the longest import chain (tens)
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in graph.get(v, ()):
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(found)


def _describe(groups: list[list[str]], graph: dict[str, set[str]]) -> str:
    """Each circle's modules and the edges among them."""
    out = []
    for g in groups:
        members = set(g)
        edges = [f"    {a} -> {b}" for a in g for b in sorted(graph[a] & members)]
        out.append("  " + ", ".join(g) + "\n" + "\n".join(edges))
    return "\n".join(out)


def test_cycles_finds_a_circle_and_only_circles():
    # The checker itself: a three-module circle and a self-import are found, a chain is not.
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": set(), "e": {"e"}, "f": {"d"}}
    assert cycles(graph) == [["a", "b", "c"], ["e"]]
    assert cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []


# -- Python --------------------------------------------------------------------------------
def python_modules() -> dict[str, Path]:
    """Dotted name -> file of every module of the package (``_core`` by its stub)."""
    mods = {}
    for p in sorted(PACKAGE.rglob("*.py")) + [PACKAGE / "_core.pyi"]:
        parts = list(p.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        mods[".".join(parts)] = p
    return mods


def _is_type_checking(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING"
    )


def _imports(tree: ast.AST) -> Iterable[tuple[ast.AST, bool]]:
    """Every import node and whether it runs at module level."""

    def walk(node: ast.AST, in_function: bool) -> Iterable[tuple[ast.AST, bool]]:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                yield child, not in_function
            elif isinstance(child, ast.If) and _is_type_checking(child):
                for sub in child.body:  # typing only: never run, counted as deferred
                    yield from walk(ast.Module(body=[sub], type_ignores=[]), True)
                for sub in child.orelse:
                    yield from walk(ast.Module(body=[sub], type_ignores=[]), in_function)
            else:
                inner = in_function or isinstance(
                    child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)
                )
                yield from walk(child, inner)

    yield from walk(tree, False)


def _targets(node: ast.AST, name: str, is_pkg: bool, mods: dict[str, Path]) -> list[str]:
    """The package's modules an import node of module ``name`` takes names from."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names if a.name in mods]
    assert isinstance(node, ast.ImportFrom)
    if node.level:
        base = name.split(".") if is_pkg else name.split(".")[:-1]
        base = base[: len(base) - (node.level - 1)]
        src = ".".join(base + ([node.module] if node.module else []))
    else:
        src = node.module or ""
    out = []
    for alias in node.names:
        sub = f"{src}.{alias.name}"
        if sub in mods:
            out.append(sub)
        elif src in mods:
            out.append(src)
    return out


def python_graphs() -> tuple[dict[str, set[str]], dict[str, set[str]]]:
    """The module-level import graph and the graph of all imports (see the docstring)."""
    mods = python_modules()
    top: dict[str, set[str]] = {m: set() for m in mods}
    every: dict[str, set[str]] = {m: set() for m in mods}
    for name, path in mods.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        for node, at_top in _imports(tree):
            for t in _targets(node, name, path.name == "__init__.py", mods):
                if t == name:
                    continue  # ``from . import x`` inside package ``x``'s own __init__
                every[name].add(t)
                if at_top:
                    top[name].add(t)
    return top, every


def test_python_imports_are_read_as_described():
    # The reader on this package's own modules: a relative import, an absolute one and a
    # function-level one, each resolved to the module it takes names from.
    top, every = python_graphs()
    assert "pmsm_fcs._core" in top["pmsm_fcs.bench.spec"]
    assert "pmsm_fcs.errors" in top["pmsm_fcs.bench.spec"]
    assert "pmsm_fcs.bench.spec" in top["pmsm_fcs.bench"]
    simulation = "pmsm_fcs.simulation"
    assert simulation not in top["pmsm_fcs.bench.states"]
    assert simulation in every["pmsm_fcs.bench.states"]  # record_states imports it lazily


def test_no_import_circle_at_module_level():
    top, _ = python_graphs()
    found = cycles(top)
    assert not found, "Python modules importing each other at module level:\n" + _describe(
        found, top
    )


def test_no_import_circle_counting_imports_in_functions():
    _, every = python_graphs()
    found = cycles(every)
    assert not found, (
        "Python modules importing each other (function-level imports counted):\n"
        + _describe(found, every)
    )


# -- Rust ----------------------------------------------------------------------------------
_TOKENS = re.compile(
    r"//[^\n]*|/\*.*?\*/"  # comments (doc comments too)
    r"|b?r(#*)\".*?\"\1"  # raw strings
    r"|b?\"(?:\\.|[^\"\\])*\""  # strings
    r"|b?'(?:\\.|[^'\\])'",  # char literals (not lifetimes: those have no closing quote)
    re.S,
)


def strip_rust(text: str) -> str:
    """The code without comments and literals (each replaced by a space)."""
    return _TOKENS.sub(" ", text)


def rust_modules(src: Path) -> dict[tuple[str, ...], Path]:
    """Module path (``()`` the crate root) -> file of one crate's ``src``."""
    mods = {}
    for p in sorted(src.rglob("*.rs")):
        parts = list(p.relative_to(src).with_suffix("").parts)
        if parts[-1] == "mod" or (len(parts) == 1 and parts[0] in ("lib", "main")):
            parts.pop()
        if "bin" in parts[:1]:
            continue  # binaries are crates of their own
        mods[tuple(parts)] = p
    return mods


def _expand(tree: str) -> list[str]:
    """The paths of a ``use`` tree: ``a::{b, c::{d, e}}`` -> ``a::b``, ``a::c::d``, ..."""
    tree = re.sub(r"\s*(::|\{|\}|,)\s*", r"\1", tree.strip())
    depth, start = 0, None
    for i, ch in enumerate(tree):
        if ch == "{":
            if depth == 0:
                start = i
            depth += 1
        elif ch == "}":
            depth -= 1
    if start is None:
        return [tree]
    head, body = tree[:start], tree[start + 1 : tree.rindex("}")]
    parts, depth, cur = [], 0, ""
    for ch in body:
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
            continue
        depth += ch == "{"
        depth -= ch == "}"
        cur += ch
    parts.append(cur)
    return [head + q for p in parts if p for q in _expand(p)]


_USE = re.compile(r"\buse\s+([^;]*);")
_INLINE = re.compile(r"\b(crate|super)((?:\s*::\s*[A-Za-z_][A-Za-z0-9_]*)+)")
_MOD_BLOCK = re.compile(r"\bmod\s+[A-Za-z_][A-Za-z0-9_]*\s*\{")


def _inline_depths(code: str) -> list[int]:
    """For each character, how many inline ``mod name { ... }`` blocks enclose it."""
    depths = [0] * len(code)
    stack: list[bool] = []  # per open brace: whether it opened an inline module
    opens = {m.end() - 1 for m in _MOD_BLOCK.finditer(code)}
    d = 0
    for i, ch in enumerate(code):
        if ch == "{":
            stack.append(i in opens)
            d += i in opens
        elif ch == "}" and stack:
            d -= stack.pop()
        depths[i] = d
    return depths


def _resolve(path: list[str], here: tuple[str, ...],
             mods: dict[tuple[str, ...], Path]) -> Optional[tuple[str, ...]]:  # fmt: skip
    """The module a ``crate::``/``super::`` path names: its longest prefix that is one."""
    if path[0] == "crate":
        base: tuple[str, ...] = ()
        rest = path[1:]
    else:  # super (possibly repeated)
        base, rest = here, path
        while rest and rest[0] == "super":
            base, rest = base[:-1], rest[1:]
    best = None
    for k in range(len(rest) + 1):
        cand = base + tuple(rest[:k])
        if cand in mods:
            best = cand
    return best


def rust_graph(src: Path) -> dict[str, set[str]]:
    """One crate's module graph (names as ``crate::a::b``)."""
    mods = rust_modules(src)

    def label(m: tuple[str, ...]) -> str:
        return "::".join(("crate", *m))

    graph: dict[str, set[str]] = {label(m): set() for m in mods}
    for here, path in mods.items():
        code = strip_rust(path.read_text(encoding="utf-8"))
        depths = _inline_depths(code)
        paths: list[tuple[int, list[str]]] = []
        for m in _USE.finditer(code):
            for p in _expand(m.group(1)):
                p = re.sub(r"\s+as\s+\w+$", "", p)  # a rename names the same item
                segs = [s for s in p.split("::") if s]
                if segs and segs[0] in ("crate", "super"):
                    paths.append((m.start(), segs))
        for m in _INLINE.finditer(code):
            segs = [m.group(1)] + [s.strip() for s in m.group(2).split("::") if s.strip()]
            paths.append((m.start(), segs))
        for pos, segs in paths:
            if segs[0] == "super" and depths[pos] > 0:
                continue  # an inline module's super: its own file
            segs = [s for s in segs if s not in ("*", "self")] or segs
            target = _resolve(segs, here, mods)
            if target is not None and target != here:
                graph[label(here)].add(label(target))
    return graph


def rust_crates() -> dict[str, Path]:
    return {p.parent.name: p for p in sorted(RUST.glob("*/src")) if p.is_dir()}


def test_rust_paths_are_read_as_described():
    # The reader on this workspace: the simulator's closed loop uses its plant.
    graph = rust_graph(rust_crates()["sim"])
    assert "crate::plant" in graph["crate::closed_loop"]
    assert _expand("crate::a::{b, c::{d, e as f}}") == [
        "crate::a::b",
        "crate::a::c::d",
        "crate::a::c::e as f",
    ]


def test_no_module_circle_in_a_rust_crate():
    report = []
    for crate, src in rust_crates().items():
        graph = rust_graph(src)
        found = cycles(graph)
        if found:
            report.append(f"rust/{crate}:\n" + _describe(found, graph))
    assert not report, "Rust modules using each other:\n" + "\n".join(report)
