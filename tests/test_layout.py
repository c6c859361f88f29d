"""The rooms' imports point one way: a lower room never imports a higher one (docs/design.md).

Parsed (ast), not imported, so lazy imports inside functions count too.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import uwrctl_pin

PACKAGE = Path(uwrctl_pin.__file__).parent

#: Height of each room; the package's utility modules are the floor.
RANK = {"exceptions": 0, "files": 0, "_arrays": 0, "_kernels": 0, "interrupts": 0, "limits": 0,
        "legs": 1, "robot": 1.5, "control": 2, "sim": 3, "effects": 3, "plants": 3,
        "study": 4, "gait": 3, "viewer": 5, "adapters": 5, "cli": 6}


def _room(parts: tuple[str, ...]) -> str | None:
    """The room of a module path inside the package (None for the package's __init__)."""
    room = parts[0].removesuffix(".py") if parts else "__init__"
    # _api is the top-level namespace's body (imported lazily by __init__): no room.
    return None if room in ("__init__", "_api") else room


def _imported_rooms(path: Path) -> list[tuple[int, str]]:
    """(line, room) of every package module this file imports."""
    relative = path.relative_to(PACKAGE).with_suffix("").parts
    package = relative[:-1]  # the module's own package, as parts below uwrctl_pin
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - (node.level - 1)] if node.level > 1 else package
                target = (*base, *(node.module or "").split(".")) if node.module else base
            elif (node.module or "").startswith("uwrctl_pin"):
                target = tuple(node.module.split(".")[1:])
            else:
                continue
            if not target:  # ``from .. import _kernels``: each name is a module
                found += [(node.lineno, alias.name) for alias in node.names]
            else:
                found.append((node.lineno, target[0]))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("uwrctl_pin."):
                    found.append((node.lineno, alias.name.split(".")[1]))
    return [(line, room) for line, room in found if room in RANK]


MODULES = sorted(p for p in PACKAGE.rglob("*.py") if _room(p.relative_to(PACKAGE).parts))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: p.relative_to(PACKAGE).as_posix())
def test_imports_point_down(path):
    room = _room(path.relative_to(PACKAGE).parts)
    assert room in RANK, f"{path} is in no known room; add it to RANK and docs/design.md"
    upward = [(line, target) for line, target in _imported_rooms(path)
              if RANK[target] > RANK[room] and target != room]
    assert not upward, f"{room} imports higher rooms: {upward}"
    if room == "viewer":  # the two top rooms: the viewer never calls the CLI
        assert "cli" not in {target for _, target in _imported_rooms(path)}


def test_the_checker_sees_an_upward_import(tmp_path):
    probe = PACKAGE / "legs" / "_probe_layout.py"
    probe.write_text("from ..sim.plant import Plant\nfrom .. import _kernels\n")
    try:
        assert _imported_rooms(probe) == [(1, "sim"), (2, "_kernels")]
    finally:
        probe.unlink()
