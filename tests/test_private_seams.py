"""No module reads another module's private names: each room talks through public seams.

The package is parsed (ast), not imported. A read ``x._name`` is a violation when x is not
``self``/``cls``/``super()`` and ``_name`` is not defined in the reading module itself (a method, a
class, a module-level name, or an attribute the module assigns). ``from m import _name`` of
a private name is a violation; importing a private *module* (``from .. import _kernels``) is
fine, as long as what is then read from it is public.
"""

from __future__ import annotations

import ast
from pathlib import Path

import uwrctl_pin

PACKAGE = Path(uwrctl_pin.__file__).parent

# Reads the "control" helper is removing (control/ and its kernels), listed so the check
# stays strict everywhere else. The lead empties this list when the branches are merged.
ALLOWED: set[tuple[str, str]] = {
    ("uwrctl_pin/control/ppt.py", "self.fuzzy._inv2s_lower"),  # IT2FNN's widths, control/
    ("uwrctl_pin/control/ppt.py", "self.fuzzy._inv2s_upper"),
    # the standard library's documented exit without finalisation (docs/errors.md)
    ("uwrctl_pin/cli/signals.py", "os._exit"),
}


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _defined_here(tree: ast.Module) -> set[str]:
    """Private attribute names this module owns: its methods, classes and assigned attributes."""
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            names.add(node.name)
        elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store | ast.Del):
            names.add(node.attr)
    for node in ast.walk(tree):
        if isinstance(node, ast.ClassDef):
            for stmt in node.body:
                targets = (stmt.targets if isinstance(stmt, ast.Assign)
                           else [stmt.target] if isinstance(stmt, ast.AnnAssign) else [])
                names.update(t.id for t in targets if isinstance(t, ast.Name))
    return names


def _violations(path: Path, package: Path = PACKAGE) -> list[tuple[str, str]]:
    module = path.relative_to(package.parent).as_posix()
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    own = _defined_here(tree)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and _private(node.attr):
            reader = node.value
            if isinstance(reader, ast.Name) and reader.id in ("self", "cls"):
                continue
            if (isinstance(reader, ast.Call) and isinstance(reader.func, ast.Name)
                    and reader.func.id == "super"):
                continue  # a subclass extending its base's hook
            if node.attr in own:
                continue
            found.append((module, f"line {node.lineno}: {ast.unparse(node)}"))
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
              and node.func.id in ("getattr", "setattr", "hasattr") and len(node.args) >= 2
              and isinstance(node.args[1], ast.Constant) and isinstance(node.args[1].value, str)
              and _private(node.args[1].value) and node.args[1].value not in own
              and not (isinstance(node.args[0], ast.Name) and node.args[0].id in ("self", "cls"))):
            found.append((module, f"line {node.lineno}: {ast.unparse(node)}"))
        elif isinstance(node, ast.ImportFrom):
            for alias in node.names:
                if _private(alias.name) and not _is_module(node, alias.name, path, package):
                    found.append((module, f"line {node.lineno}: from {'.' * node.level}"
                                          f"{node.module or ''} import {alias.name}"))
    return found


def _is_module(node: ast.ImportFrom, name: str, path: Path, package: Path) -> bool:
    """Whether ``from <node.module> import name`` imports a module of the package."""
    if node.level == 0:
        base = package.parent / Path(*(node.module or "").split("."))
    else:
        base = path.parent
        for _ in range(node.level - 1):
            base = base.parent
        if node.module:
            base = base / Path(*node.module.split("."))
    return (base / f"{name}.py").exists() or (base / name / "__init__.py").exists()


def test_no_module_reads_another_modules_private_names():
    found = [v for path in sorted(PACKAGE.rglob("*.py")) for v in _violations(path)]
    unexpected = [v for v in found if (v[0], v[1].split(": ", 1)[1]) not in ALLOWED]
    assert not unexpected, "private reads across modules:\n" + "\n".join(
        f"{m} {where}" for m, where in unexpected)


def test_the_check_sees_a_private_read(tmp_path):
    """The checker flags ``other._x`` and ``from .m import _f``, not ``self._x``."""
    package = tmp_path / "uwrctl_pin"  # a copy of the shape, never the package's own source
    package.mkdir()
    (package / "files.py").write_text("_hidden = 1\n")
    sample = package / "_probe_for_test.py"
    sample.write_text("from .files import _hidden\n\n"
                      "def f(self, leg):\n    self._ok = 1\n    return leg._mass + self._ok\n")
    found = [where for _, where in _violations(sample, package)]
    assert found == ["line 1: from .files import _hidden", "line 5: leg._mass"]
