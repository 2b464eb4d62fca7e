"""The package's layering: no private name imported across modules, no print in the library."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "activetissue"
MODULES = sorted(SRC.rglob("*.py"))


def _module_name(path: Path) -> str:
    parts = path.relative_to(SRC.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_module(package: str, name: str) -> bool:
    """``from package import name`` names a module (the package's own private module)."""
    base = SRC.parent.joinpath(*package.split("."), name)
    return base.with_suffix(".py").is_file() or (base / "__init__.py").is_file()


def private_imports(path: Path) -> list[str]:
    """``from activetissue.x import _name`` where x is another module (dunders allowed)."""
    found = []
    tree = ast.parse(path.read_text(encoding="utf-8"))
    here = _module_name(path)
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if not node.module.startswith("activetissue") or node.module == here:
                continue
            for alias in node.names:
                name = alias.name
                dunder = name.startswith("__") and name.endswith("__")
                if name.startswith("_") and not dunder and not _is_module(node.module, name):
                    found.append(f"{path.relative_to(SRC)}:{node.lineno} {node.module}.{name}")
    return found


def print_calls(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return [
        f"{path.relative_to(SRC)}:{node.lineno}"
        for node in ast.walk(tree)
        if isinstance(node, ast.Call)
        and isinstance(node.func, ast.Name)
        and node.func.id == "print"
    ]


def test_scanner_finds_a_private_import(tmp_path: Path) -> None:
    # The check itself must be able to fail.
    fake = SRC / "_probe_private_import.py"
    assert not fake.exists()
    tree_file = tmp_path / "probe.py"
    tree_file.write_text("from activetissue.model.parameters import _finite\nprint(1)\n")
    # Reuse the scanners on a file placed as if it were in the package.
    orig = tree_file.read_text()
    fake.write_text(orig)
    try:
        assert private_imports(fake) == [
            "_probe_private_import.py:1 activetissue.model.parameters._finite"
        ]
        assert print_calls(fake) == ["_probe_private_import.py:2"]
    finally:
        fake.unlink()


def test_no_private_name_imported_across_modules() -> None:
    found = [hit for path in MODULES for hit in private_imports(path)]
    assert found == [], "private names imported across modules:\n" + "\n".join(found)


@pytest.mark.parametrize(
    "layer", ["model", "io", "analysis", "plots", "simulation", "assays", "pipelines", "sweep"]
)
def test_library_does_not_print(layer: str) -> None:
    found = [hit for path in sorted((SRC / layer).rglob("*.py")) for hit in print_calls(path)]
    assert found == [], "print() in the library (use return values, logging or warnings):\n" + (
        "\n".join(found)
    )
