"""The package's modules import one way (no circles) and export what they define.

A name imported from a module that only imports it itself is a silent re-export: the code
reading it depends on where the name passes through, not where it lives. Old paths that must
keep working go through a ``__getattr__`` that warns (``activetissue._lazy``), which this
check does not see as a definition, so nothing in the project may use them.
"""

from __future__ import annotations

import ast
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
READERS = ("src", "tests", "tools", "bench", "docs/hooks")
FACADES = ("activetissue", "activetissue.protocols")
"""The top-level names (the notebook's API, defined elsewhere by design) and the old paths
of the ``protocols`` package, which are deprecated aliases."""


def _module_file(module: str) -> tuple[Path | None, bool]:
    base = SRC / Path(*module.split("."))
    if (base / "__init__.py").is_file():
        return base / "__init__.py", True
    if base.with_suffix(".py").is_file():
        return base.with_suffix(".py"), False
    return None, False


@cache
def _names(module: str) -> tuple[frozenset[str], frozenset[str]]:
    """(names the module defines, names it imports from elsewhere). A package defines what
    its own submodules define and it imports."""
    path, package = _module_file(module)
    assert path is not None
    defined: set[str] = set()
    imported: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            defined.add(node.name)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            defined.add(node.id)
        elif isinstance(node, ast.ImportFrom):
            own = package and (node.level > 0 or (node.module or "").startswith(module + "."))
            for alias in node.names:
                (defined if own else imported).add(alias.asname or alias.name)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                imported.add(alias.asname or alias.name.split(".")[0])
    return frozenset(defined), frozenset(imported - defined)


def _re_exports(path: Path, root: Path = ROOT) -> list[str]:
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if not (isinstance(node, ast.ImportFrom) and node.level == 0 and node.module):
            continue
        module = node.module
        if not module.startswith("activetissue") or module.startswith(FACADES[1]):
            continue
        if module == FACADES[0] or _module_file(module)[0] is None:
            continue
        defined, imported = _names(module)
        for alias in node.names:
            if alias.name in defined or _module_file(f"{module}.{alias.name}")[0] is not None:
                continue
            if alias.name in imported:
                where = path.relative_to(root)
                found.append(f"{where}:{node.lineno} imports {alias.name} from {module}")
    return found


@pytest.mark.parametrize("reader", READERS)
def test_names_are_imported_from_where_they_are_defined(reader: str) -> None:
    files = sorted(
        p
        for p in (ROOT / reader).rglob("*.py")
        if "__pycache__" not in p.parts and "protocols" not in p.parts
    )
    found = [hit for path in files for hit in _re_exports(path)]
    assert found == [], "names imported through a module that does not define them:\n" + (
        "\n".join(found)
    )


def test_the_check_sees_a_re_export(tmp_path: Path) -> None:
    # sweep.store imports atomic_path from io.jsonio: taking it from sweep.store is one
    probe = tmp_path / "probe.py"
    probe.write_text(
        "from activetissue.sweep.store import atomic_path\n"
        "from activetissue.io.jsonio import atomic_path as fine\n"
        "from activetissue.assays.compression import run_compression\n"
    )
    assert _re_exports(probe, tmp_path) == [
        "probe.py:1 imports atomic_path from activetissue.sweep.store"
    ]


def test_no_import_circles() -> None:
    import grimp

    graph = grimp.build_graph("activetissue")
    circles = sorted(
        {
            tuple(sorted((module, imported)))
            for module in graph.modules
            for imported in graph.find_modules_directly_imported_by(module)
            if graph.chain_exists(importer=imported, imported=module)
        }
    )
    assert circles == [], "modules that import each other, directly or through others:\n" + (
        "\n".join(" <-> ".join(pair) for pair in circles)
    )
