"""The package's layering: no private name imported across modules, no print in the library;
the scripts beside it (bench, tools, examples) use only its public names and leave sys.path
alone."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "src" / "activetissue"
MODULES = sorted(SRC.rglob("*.py"))
SCRIPTS = sorted(p for d in ("bench", "tools", "examples") for p in (REPO / d).rglob("*.py"))


def _module_name(path: Path, root: Path = SRC) -> str:
    parts = path.relative_to(root.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_module(package: str, name: str, root: Path = SRC) -> bool:
    """``from package import name`` names a module (the package's own private module)."""
    base = root.parent.joinpath(*package.split("."), name)
    return base.with_suffix(".py").is_file() or (base / "__init__.py").is_file()


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def private_imports(path: Path, root: Path = SRC) -> list[str]:
    """``from activetissue.x import _name`` where x is another module (dunders allowed).

    ``root`` is the package's folder that ``path`` lies in (the source tree's by default)."""
    found = []
    tree = ast.parse(path.read_text(encoding="utf-8"))
    here = _module_name(path, root)
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if not node.module.startswith("activetissue") or node.module == here:
                continue
            for alias in node.names:
                name = alias.name
                if _private(name) and not _is_module(node.module, name, root):
                    found.append(f"{path.relative_to(root)}:{node.lineno} {node.module}.{name}")
    return found


def print_calls(path: Path, root: Path = SRC) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return [
        f"{path.relative_to(root)}:{node.lineno}"
        for node in ast.walk(tree)
        if isinstance(node, ast.Call)
        and isinstance(node.func, ast.Name)
        and node.func.id == "print"
    ]


def script_private_imports(path: Path) -> list[str]:
    """A script's import of a private name or module of activetissue (``_name`` anywhere)."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if any(_private(p) for p in node.module.split(".")):
                names = [node.module]  # a private module: its names need not be listed
            else:
                names = [f"{node.module}.{a.name}" for a in node.names if _private(a.name)]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names if any(_private(p) for p in a.name.split("."))]
        else:
            continue
        found += [(node.lineno, name) for name in names if name.split(".")[0] == "activetissue"]
    return [f"{path.name}:{line} {name}" for line, name in sorted(found)]


def sys_path_edits(path: Path) -> list[str]:
    """``sys.path`` changed by a script (insert, append, assignment) or a module loaded by
    its file's path: a script reaches a sibling by a package import instead."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Call):
            func = ast.unparse(node.func)
            if func in ("sys.path.insert", "sys.path.append", "sys.path.extend") or (
                func.endswith("spec_from_file_location")
            ):
                found.append((node.lineno, func))
        elif isinstance(node, ast.Assign | ast.AugAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            if any(ast.unparse(t).split("[")[0] == "sys.path" for t in targets):
                found.append((node.lineno, "sys.path ="))
    return [f"{path.name}:{line} {what}" for line, what in sorted(found)]


def test_scanner_finds_a_private_import(tmp_path: Path) -> None:
    # The check itself must be able to fail: a probe module in a package folder under
    # tmp_path, scanned as if it were in activetissue (the source tree is not written).
    package = tmp_path / "activetissue"
    package.mkdir()
    fake = package / "_probe_private_import.py"
    fake.write_text("from activetissue.model.parameters import _finite\nprint(1)\n")
    assert private_imports(fake, package) == [
        "_probe_private_import.py:1 activetissue.model.parameters._finite"
    ]
    assert print_calls(fake, package) == ["_probe_private_import.py:2"]
    # the package's own private module may be imported across modules
    (package / "_checks.py").write_text("")
    fake.write_text("from activetissue import _checks\n")
    assert private_imports(fake, package) == []


def test_script_scanners_find_private_imports_and_path_edits(tmp_path: Path) -> None:
    probe = tmp_path / "probe.py"
    probe.write_text(
        "import sys\n"
        "from pathlib import Path\n"
        "sys.path.insert(0, str(Path(__file__).parent))\n"
        "from activetissue.sweep.execute import _save_droplet, run_sweep\n"
        "import activetissue._lazy\n"
        "from activetissue import _checks\n"
        "from activetissue.assays.droplet import save_droplet\n"
        "from activetissue._lazy import lazy_exports\n"
        "import importlib.util\n"
        "spec = importlib.util.spec_from_file_location('x', 'x.py')\n"
        "sys.path += ['.']\n"
        "from bench._common import droplet\n"
    )
    assert script_private_imports(probe) == [
        "probe.py:4 activetissue.sweep.execute._save_droplet",
        "probe.py:5 activetissue._lazy",
        "probe.py:6 activetissue._checks",
        "probe.py:8 activetissue._lazy",
    ]
    assert sys_path_edits(probe) == [
        "probe.py:3 sys.path.insert",
        "probe.py:10 importlib.util.spec_from_file_location",
        "probe.py:11 sys.path =",
    ]


def test_no_private_name_imported_across_modules() -> None:
    found = [hit for path in MODULES for hit in private_imports(path)]
    assert found == [], "private names imported across modules:\n" + "\n".join(found)


def test_scripts_import_only_public_names() -> None:
    assert SCRIPTS, "no scripts found under bench/ and tools/"
    found = [hit for path in SCRIPTS for hit in script_private_imports(path)]
    assert found == [], "private names of activetissue imported by scripts:\n" + "\n".join(found)


def test_scripts_leave_sys_path_alone() -> None:
    found = [hit for path in SCRIPTS for hit in sys_path_edits(path)]
    assert found == [], (
        "scripts that edit sys.path or load a module by path (bench is a package: "
        "`from bench._common import ...`, run as `python -m bench.<name>`):\n" + "\n".join(found)
    )


@pytest.mark.parametrize(
    "layer",
    ["model", "io", "analysis", "imaging", "plots", "simulation", "assays", "pipelines", "sweep"],
)
def test_library_does_not_print(layer: str) -> None:
    found = [hit for path in sorted((SRC / layer).rglob("*.py")) for hit in print_calls(path)]
    assert found == [], "print() in the library (use return values, logging or warnings):\n" + (
        "\n".join(found)
    )
