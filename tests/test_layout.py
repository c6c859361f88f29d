"""The package's imports point one way, file to file (docs/design.md).

Parsed (ast), not imported, so lazy imports inside functions count too, and so do module
names written as strings (``importlib.import_module("uwrctl_pin.x")``, the CLI's lazy
command registry, the deprecated aliases). Two checks:

* rooms: a module never imports a module of a higher room;
* files: no circle of imports anywhere (equal rooms included), e.g. ``a -> b -> a``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import uwrctl_pin

PACKAGE = Path(uwrctl_pin.__file__).parent

#: Height of each room, in the order data flows; the utility modules are the floor.
RANK = {
    "exceptions": 0, "files": 0, "_arrays": 0, "_kernels": 0, "interrupts": 0, "limits": 0,
    "extras": 0,
    "legs": 1, "robot": 1.5, "control": 2, "plants": 3, "effects": 3, "sim": 5, "walking": 6,
    "adapters": 6, "locomotion": 6.5,
    "scenario": 7, "results": 8, "sweep": 9, "tune": 9, "bench": 9, "viewer": 10,
    "study": 11, "gait": 11,  # deprecated aliases of moved rooms (one release)
    "cli": 12,
}

#: A room's deprecated aliases of names that moved up a room (one release): its
#: ``__init__``'s lazy ``__getattr__`` names their new home, the one upward name allowed.
ALIASES = {"walking": "locomotion"}  # issue 33: the whole robot left walking/


def module_name(path: Path, package: Path = PACKAGE) -> str:
    """Dotted name below ``uwrctl_pin`` ('' for the package itself)."""
    parts = path.relative_to(package).with_suffix("").parts
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def imported_modules(path: Path, package: Path = PACKAGE) -> list[tuple[int, str]]:
    """(line, module below uwrctl_pin) of every package module ``path`` imports or names."""
    known = {module_name(p, package) for p in package.rglob("*.py")}
    own = module_name(path, package)
    own_package = own if path.name == "__init__.py" else own.rpartition(".")[0]
    found: list[tuple[int, str]] = []

    def add(line: int, dotted: str) -> None:
        while dotted and dotted not in known:  # a name inside a module: the module
            dotted = dotted.rpartition(".")[0]
        if dotted and dotted != own:
            found.append((line, dotted))

    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = own_package.split(".") if own_package else []
                base = base[:len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            elif (node.module or "").split(".")[0] == "uwrctl_pin":
                target = node.module.partition(".")[2]
            else:
                continue
            for alias in node.names:
                sub = f"{target}.{alias.name}" if target else alias.name
                add(node.lineno, sub if sub in known else target)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("uwrctl_pin."):
                    add(node.lineno, alias.name.partition(".")[2])
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            if node.value.startswith("uwrctl_pin.") and " " not in node.value:
                add(node.lineno, node.value.partition(".")[2])
    return found


def room_of(module: str) -> str | None:
    """The room of a module (None for the package's namespace and its body ``_api``)."""
    room = module.split(".")[0]
    return None if room in ("", "_api") else room


MODULES = sorted(p for p in PACKAGE.rglob("*.py") if room_of(module_name(p)))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: p.relative_to(PACKAGE).as_posix())
def test_imports_point_down(path):
    room = room_of(module_name(path))
    assert room in RANK, f"{path} is in no known room; add it to RANK and docs/design.md"
    allowed = ALIASES.get(room) if path.name == "__init__.py" and \
        module_name(path) == room else None
    upward = [(line, target) for line, target in imported_modules(path)
              if room_of(target) and RANK[room_of(target)] > RANK[room]
              and room_of(target) != allowed]
    assert not upward, f"{room} imports higher rooms: {upward}"
    if room == "viewer":  # the two top rooms: the viewer never calls the CLI
        assert "cli" not in {room_of(target) for _, target in imported_modules(path)}


def find_cycle(graph: dict[str, list[str]]) -> list[str] | None:
    """One import circle of ``graph`` (module -> imported modules), or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in graph.get(node, []):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt):] + [nxt]
            if not state.get(nxt):
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if not state.get(node):
            found = visit(node)
            if found:
                return found
    return None


def package_graph(package: Path = PACKAGE) -> dict[str, list[str]]:
    return {module_name(p, package): sorted({m for _, m in imported_modules(p, package)})
            for p in package.rglob("*.py")}


def test_no_import_circles():
    cycle = find_cycle(package_graph())
    assert cycle is None, f"import circle: {' -> '.join(cycle)}"


def _fake_package(root: Path, files: dict[str, str]) -> Path:
    package = root / "uwrctl_pin"
    for name, text in files.items():
        path = package / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return package


def test_the_checker_sees_upward_string_and_relative_imports(tmp_path):
    package = _fake_package(tmp_path, {
        "__init__.py": "", "_kernels.py": "", "legs/__init__.py": "",
        "sim/__init__.py": "", "sim/plant.py": "",
        "legs/probe.py": ("from ..sim.plant import Plant\nfrom .. import _kernels\n"
                          "def f():\n    import importlib\n"
                          "    return importlib.import_module('uwrctl_pin.sim')\n"),
    })
    assert imported_modules(package / "legs" / "probe.py", package) == [
        (1, "sim.plant"), (2, "_kernels"), (5, "sim")]


def test_the_checker_sees_a_circle_of_equal_rank(tmp_path):
    package = _fake_package(tmp_path, {
        "__init__.py": "", "cli/__init__.py": "",
        "cli/a.py": "from . import b\n",
        "cli/b.py": "def f():\n    from .a import x\n",
        "cli/c.py": "from .a import y\n",
    })
    assert find_cycle(package_graph(package)) == ["cli.a", "cli.b", "cli.a"]
    (package / "cli" / "b.py").write_text("")
    assert find_cycle(package_graph(package)) is None


def _design_rooms() -> dict[str, set[str]]:
    """Room -> module paths named in docs/design.md's rooms table (braces expanded)."""
    import re

    text = (PACKAGE.parent / "docs" / "design.md").read_text(encoding="utf-8")
    rooms: dict[str, set[str]] = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.split("|")[1:-1]]
        if len(cells) != 3 or not cells[0] or cells[0] in ("room", "---"):
            continue
        room = cells[0].strip("`").rstrip("/")
        names: set[str] = set()
        for item in re.findall(r"`([^`]+)`", cells[1]):
            brace = re.fullmatch(r"(.*)\{([^}]*)\}(.*)", item)
            parts = [brace[1] + x + brace[3] for x in brace[2].split(",")] if brace else [item]
            names.update(parts)
        rooms[room] = names
    return rooms


def test_design_md_names_every_module():
    rooms = _design_rooms()
    missing = []
    for path in MODULES + [PACKAGE / "__init__.py"]:
        rel = path.relative_to(PACKAGE)
        if rel.name == "__init__.py" and len(rel.parts) > 1 and rel.parts[0] not in (
                "study", "gait", "cli"):
            continue  # a room's own __init__ lists its modules
        room = rel.parts[0] if len(rel.parts) > 1 else "floor"
        inner = Path(*rel.parts[1:]).as_posix() if len(rel.parts) > 1 else rel.name
        if room in ("study", "gait"):
            room, inner = "deprecated", rel.as_posix()
        if rel.name in ("__init__.py", "_api.py") and len(rel.parts) == 1:
            continue  # the namespace and its body
        if inner not in rooms.get(room, set()):
            missing.append(rel.as_posix())
    assert not missing, f"modules docs/design.md does not name: {missing}"


def test_every_kernel_uses_the_shared_compile_settings():
    """numba's njit is called in one place (``_kernels.jit``), so one setting covers all."""
    found = []
    for path in PACKAGE.rglob("*.py"):
        if path.name == "_kernels.py":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Name) and node.id == "njit":
                found.append(f"{path.relative_to(PACKAGE)}:{node.lineno}")
            elif isinstance(node, ast.Attribute) and node.attr == "njit":
                found.append(f"{path.relative_to(PACKAGE)}:{node.lineno}")
    assert not found, f"njit outside _kernels.py: {found}"


def test_the_library_never_touches_pyplot_or_the_backend():
    """Figures are Figure objects on their own canvas: no pyplot, no matplotlib.use."""
    found = []
    for path in PACKAGE.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import | ast.ImportFrom):
                names = [a.name for a in node.names]
                module = getattr(node, "module", None) or ""
                if "matplotlib.pyplot" in names + [module] or (
                        module == "matplotlib" and "pyplot" in names):
                    found.append(f"{path.relative_to(PACKAGE)}:{node.lineno}")
            elif isinstance(node, ast.Attribute) and node.attr == "use" and \
                    isinstance(node.value, ast.Name) and node.value.id == "matplotlib":
                found.append(f"{path.relative_to(PACKAGE)}:{node.lineno}")
    assert not found, f"pyplot or matplotlib.use in the library: {found}"
