"""The core and the sim stay UI-independent: no viser import anywhere under them."""

from __future__ import annotations

import ast
from pathlib import Path

import workbench

PACKAGE = Path(workbench.__file__).resolve().parent
FORBIDDEN = {"viser", "workbench.ui"}


def _imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def _offenders(folder: str) -> list[str]:
    out = []
    for path in sorted((PACKAGE / folder).rglob("*.py")):
        for name in _imported_modules(path):
            if any(name == f or name.startswith(f + ".") for f in FORBIDDEN):
                out.append(f"{path.relative_to(PACKAGE)} imports {name}")
    return out


def test_core_imports_no_ui():
    assert (PACKAGE / "core").is_dir()
    assert _offenders("core") == []


def test_sim_imports_no_ui():
    assert (PACKAGE / "sim").is_dir()
    assert _offenders("sim") == []


def test_the_scan_finds_a_viser_import(tmp_path):
    # The scanner itself must see both import forms, or the checks above prove nothing.
    f = tmp_path / "m.py"
    f.write_text("import os\nfrom viser import ViserServer\nimport viser.uplot as u\n")
    assert {"viser", "viser.uplot"} <= _imported_modules(f)
