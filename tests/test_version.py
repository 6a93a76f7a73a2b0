"""One version everywhere: the workspace's Cargo version is the wheel's, ``pmsm_fcs.__version__``,
the C header's macros and string, and the newest section of CHANGELOG.md."""

from __future__ import annotations

import re
import sys
from importlib import metadata
from pathlib import Path

import pmsm_fcs as pf

if sys.version_info >= (3, 11):
    import tomllib
else:  # the package's own dependency below 3.11
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]


def cargo_version() -> str:
    with open(ROOT / "Cargo.toml", "rb") as f:
        return tomllib.load(f)["workspace"]["package"]["version"]


def test_the_version_is_one_release():
    assert re.fullmatch(r"\d+\.\d+\.\d+", cargo_version())


def test_python_and_the_wheel_say_the_cargo_version():
    v = cargo_version()
    assert pf.__version__ == v  # the compiled module's CARGO_PKG_VERSION
    assert metadata.version("pmsm-fcs") == v  # maturin takes the wheel's from Cargo


def test_every_crate_of_the_lock_file_has_it():
    lock = (ROOT / "Cargo.lock").read_text(encoding="utf-8")
    ours = re.findall(r'name = "(pmsm-fcs[-a-z]*)"\nversion = "([^"]+)"', lock)
    assert {name for name, _ in ours} == {
        "pmsm-fcs-capi",
        "pmsm-fcs-core",
        "pmsm-fcs-python",
        "pmsm-fcs-sim",
    }
    assert {v for _, v in ours} == {cargo_version()}


def test_the_c_header_says_it():
    header = (ROOT / "include" / "pmsm_fcs.h").read_text(encoding="utf-8")
    keys = ("MAJOR", "MINOR", "PATCH")
    parts = [re.search(rf"#define PMSM_FCS_VERSION_{k} (\d+)", header) for k in keys]
    assert all(parts), "the header lacks a PMSM_FCS_VERSION_* macro"
    assert ".".join(m.group(1) for m in parts if m) == cargo_version()
    assert f'version string of the library ("{cargo_version()}")' in header


def test_the_changelog_has_its_section_first():
    text = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    sections = re.findall(r"^## (\S+)", text, flags=re.M)
    released = [s for s in sections if s != "Unreleased"]
    assert released[0] == cargo_version()
    first = text.split(f"## {cargo_version()}\n", 1)[1].split("\n## ", 1)[0]
    # Breaking changes first (Keep a Changelog's sections after them).
    assert re.findall(r"^### (.+)$", first, flags=re.M)[0] == "Breaking changes"
