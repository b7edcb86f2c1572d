"""The model tests stand on the model layer alone (fmus: the cores, the interface tables and their
start values): no file under tests/models/ imports orchestration, directly or through what it
imports of tests/support/ or fmus/. Read with ast, nothing imported."""
from __future__ import annotations

import ast
import functools
from pathlib import Path

from support import ROOT

TESTS = ROOT / "tests"
FOLLOWED = {"support": TESTS, "fmus": ROOT}   # the packages whose modules are followed: the folder above each


def _module_file(name: str, followed: dict[str, Path]) -> Path | None:
    """The source file of a module of a followed package, None for any other module."""
    parts = name.split(".")
    if parts[0] not in followed:
        return None
    base = followed[parts[0]].joinpath(*parts)
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


def _package(path: Path, followed: dict[str, Path]) -> list[str]:
    """The package that the relative imports of a followed module start from."""
    for top, where in followed.items():
        if path.is_relative_to(where / top):
            return list(path.relative_to(where).parts[:-1])
    return []


@functools.lru_cache(maxsize=None)
def _imports(path: Path) -> tuple:
    """The import statements of `path` as (level, module, names): `import a.b` is (0, "a.b", ()),
    `from ..a import b` (2, "a", ("b",)), importlib.import_module("a") or __import__("a") (0, "a", ())."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [(0, a.name, ()) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            found.append((node.level, node.module or "", tuple(a.name for a in node.names if a.name != "*")))
        elif (isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant)
              and isinstance(node.args[0].value, str)
              and ((isinstance(node.func, ast.Attribute) and node.func.attr == "import_module")
                   or (isinstance(node.func, ast.Name) and node.func.id in ("import_module", "__import__")))):
            found.append((0, node.args[0].value, ()))
    return tuple(found)


def imported(path: Path, followed: dict[str, Path] = FOLLOWED) -> set[str]:
    """Every module name the imports of `path` name: `import a.b`, `from a import b` (a and a.b),
    relative imports resolved, and importlib.import_module / __import__ of a literal name."""
    names = set()
    for level, module, members in _imports(path):
        if level:
            pkg = _package(path, followed)
            pkg = pkg[:len(pkg) - (level - 1)]
            module = ".".join(pkg + ([module] if module else []))
        names.add(module)
        names.update(f"{module}.{m}" for m in members)
    return {n for n in names if n}


def orchestration_imports(start: Path, followed: dict[str, Path] = FOLLOWED) -> list[list[str]]:
    """Each chain start -> module -> ... that ends in an import of orchestration."""
    first = str(start.relative_to(ROOT)) if start.is_relative_to(ROOT) else start.name
    found, seen, todo = [], {start}, [(start, [first])]
    while todo:
        path, chain = todo.pop()
        names = imported(path, followed)
        for name in sorted(names):
            if name == "orchestration" or name.startswith("orchestration."):
                if name.rpartition(".")[0] not in names:   # `from a import b`: a, not a.b as well
                    found.append(chain + [name])
            elif (dep := _module_file(name, followed)) is not None and dep not in seen:
                seen.add(dep)
                todo.append((dep, chain + [name]))
    return found


def test_no_model_test_imports_orchestration():
    files = sorted((TESTS / "models").rglob("*.py"))
    assert len(files) > 30
    chains = [c for f in files for c in orchestration_imports(f)]
    assert not chains, "\n".join(" -> ".join(c) for c in chains)


def test_the_check_follows_support_modules(tmp_path):
    """An import of orchestration two support modules down is found, an import by name too."""
    (tmp_path / "support").mkdir()
    (tmp_path / "support" / "__init__.py").write_text("")
    (tmp_path / "support" / "a.py").write_text("from support import b\n")
    (tmp_path / "support" / "b.py").write_text("import importlib\n\nimportlib.import_module('orchestration.api')\n")
    (tmp_path / "test_x.py").write_text("from support.a import thing\nfrom fmus.core import Core\n")
    chains = orchestration_imports(tmp_path / "test_x.py", {**FOLLOWED, "support": tmp_path})
    assert chains == [["test_x.py", "support.a", "support.b", "orchestration.api"]]
