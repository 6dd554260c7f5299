"""The layering the README's Architecture section claims, checked on every import statement.

Layers: ui, bench, cli -> sim -> core -> config. Inside core the rooms are ordered
maps -> the shared modules at core's top level -> planning | control -> navigation.
Imports inside functions count as much as those at the top of a module.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import workbench

PACKAGE = Path(workbench.__file__).resolve().parent

# layer -> what it must never import (prefix match on the dotted module name)
FORBIDDEN = {
    "core": ("workbench.sim", "workbench.ui", "workbench.bench", "workbench.cli", "viser", "pymunk"),
    "sim": ("workbench.ui", "workbench.bench", "workbench.cli", "viser"),
    "config.py": ("workbench.core", "workbench.sim", "workbench.ui", "workbench.bench", "workbench.cli"),
}
# core room -> the core rooms it may import ("shared" = the modules at core's top level)
CORE_ROOMS = {
    "maps": {"maps"},
    "shared": {"maps", "shared"},
    "planning": {"maps", "shared", "planning"},
    "control": {"maps", "shared", "control"},
    "navigation": {"maps", "shared", "planning", "control", "navigation"},
}


def imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names.update(f"{node.module}.{a.name}" for a in node.names)
    return names


def core_room(module: str) -> str | None:
    """The core room of a dotted module name (None outside core)."""
    parts = module.split(".")
    if parts[:2] != ["workbench", "core"] or len(parts) < 3:
        return None
    return parts[2] if parts[2] in CORE_ROOMS else "shared"


def _files(layer: str) -> list[Path]:
    target = PACKAGE / layer
    return [target] if target.is_file() else sorted(target.rglob("*.py"))


@pytest.mark.parametrize("layer", sorted(FORBIDDEN))
def test_layer_imports_nothing_above_it(layer):
    files = _files(layer)
    assert files
    offenders = [f"{p.relative_to(PACKAGE)} imports {name}" for p in files for name in sorted(imported_modules(p))
                 if any(name == f or name.startswith(f + ".") for f in FORBIDDEN[layer])]
    assert offenders == []


def test_core_rooms_import_only_downwards():
    offenders = []
    for path in _files("core"):
        own = core_room("workbench." + ".".join(path.relative_to(PACKAGE).with_suffix("").parts))
        for name in sorted(imported_modules(path)):
            room = core_room(name)
            if room is not None and room not in CORE_ROOMS[own]:
                offenders.append(f"{path.relative_to(PACKAGE)} ({own}) imports {name} ({room})")
    assert offenders == []


def test_the_scan_sees_every_import_form(tmp_path):
    # The scanner must see both import forms and imports inside functions, or the checks prove nothing.
    f = tmp_path / "m.py"
    f.write_text("import os\nfrom viser import ViserServer\nimport viser.uplot as u\n"
                 "def f():\n    from workbench.sim import episode\n")
    assert {"viser", "viser.uplot", "workbench.sim.episode"} <= imported_modules(f)
    assert core_room("workbench.core.planning.pipeline") == "planning"
    assert core_room("workbench.core.trajectory") == "shared"
