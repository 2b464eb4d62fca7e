"""The API reference shows what the code does: docstring parameters against signatures.

mkdocstrings renders each numpydoc ``Parameters`` entry as a row of a table with the type and
the default *of the signature*. The modules walked are those the API pages are generated from
(``extra.api_modules`` in ``mkdocs.yml``, and the modules defining the top-level names), read
the way the site reads them (griffe, numpy style). A test fails when

* a ``Parameters`` (or ``Other Parameters``, ``Attributes``) entry groups several names
  (``a, b : int``): griffe gives every name the first one's default, so the table contradicts
  the signature above it;
* the default the docs render for a parameter is not the signature's;
* a parameter's description states a default (``default 10``, ``Default: "full"``,
  ``(default True)``) that is a plain literal and differs from the signature's default;
* a ``Parameters`` heading is not a numpydoc section (``Attributes (after compute)``
  renders as one run-on paragraph).
"""

from __future__ import annotations

import ast
import importlib
import inspect
import re
from pathlib import Path

import pytest

griffe = pytest.importorskip("griffe")
yaml = pytest.importorskip("yaml")

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
TABLE_SECTIONS = ("Parameters", "Other Parameters", "Attributes")
UNDERLINE = re.compile(r"^\s*-{3,}\s*$")
GROUPED = re.compile(r"^(?P<names>[A-Za-z_*][\w*]*(?:\s*,\s*[A-Za-z_*][\w*]*)+)\s*(?::.*)?$")
# "default 10", "default: 0.5", "Default True", "(default "full")", "defaults to 3"
STATED = re.compile(
    r"\b[Dd]efault(?:s to| is|:)?\s+(?P<value>``[^`]+``|`[^`]+`|\"[^\"]*\"|'[^']*'|"
    r"[-+]?\d[\d_]*(?:\.\d*)?(?:[eE][-+]?\d+)?|True|False|None)(?P<after>\S*)"
)


class _Lenient:  # mkdocs.yml has tags such as !!python/name that safe_load refuses
    pass


def _yaml_loader():
    class Loader(yaml.SafeLoader):
        pass

    Loader.add_multi_constructor("", lambda loader, suffix, node: _Lenient())
    return Loader


def api_modules() -> list[str]:
    """The modules of the API pages: ``extra.api_modules`` plus the top-level names' homes."""
    config = yaml.load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"), Loader=_yaml_loader())
    listed = [m for ms in config["extra"]["api_modules"].values() for m in ms]
    import activetissue

    # as docs/hooks/api_pages.py: a top-level name's page is that of its defining module
    homes = {getattr(getattr(activetissue, n), "__module__", None) for n in activetissue.__all__}
    return sorted(set(listed) | {h for h in homes if h and h.startswith("activetissue.")})


@pytest.fixture(scope="module")
def package():
    return griffe.load(
        "activetissue", search_paths=[str(SRC)], docstring_parser="numpy", resolve_aliases=False
    )


def _public(obj, prefix=""):
    """Documented public functions, classes and methods defined in ``obj`` (not imported)."""
    for name, member in obj.members.items():
        if name.startswith("_") or member.is_alias:
            continue
        if member.is_function or member.is_class:
            if member.docstring is not None:
                yield f"{prefix}{name}", member
            if member.is_class:
                yield from _public(member, f"{prefix}{name}.")


def _sections(doc: str) -> dict[str, list[str]]:
    """Raw lines of each underlined numpydoc section."""
    lines = doc.expandtabs().splitlines()
    out: dict[str, list[str]] = {}
    current = None
    for i, line in enumerate(lines):
        if i + 1 < len(lines) and UNDERLINE.match(lines[i + 1]) and line.strip():
            current = line.strip()
            out[current] = []
        elif current is not None and not UNDERLINE.match(line):
            out[current].append(line)
    return out


def _entries(lines: list[str]) -> list[tuple[str, str]]:
    """(head line, description) of each entry: heads are the least-indented lines."""
    body = [ln for ln in lines if ln.strip()]
    if not body:
        return []
    indent = min(len(ln) - len(ln.lstrip()) for ln in body)
    out: list[tuple[str, str]] = []
    for ln in lines:
        if ln.strip() and len(ln) - len(ln.lstrip()) == indent:
            out.append((ln.strip(), ""))
        elif out:
            out[-1] = (out[-1][0], out[-1][1] + " " + ln.strip())
    return out


_MISSING = object()


def _literal(text: str):
    """A docstring's default as a Python value, or ``_MISSING`` when it is not a literal."""
    text = str(text).strip().strip("`")
    try:
        return ast.literal_eval(text.replace("_", "") if text[:1].isdigit() else text)
    except (ValueError, SyntaxError):
        return _MISSING


def _runtime_defaults(dotted: str, name: str) -> dict[str, object]:
    """The signature defaults of the live object (names such as ``DEFAULT_SCOPE`` resolved)."""
    try:
        obj = importlib.import_module(dotted)
    except ImportError:
        return {}
    for part in name.split("."):
        obj = getattr(obj, part)
    try:
        params = inspect.signature(obj).parameters.values()
    except (TypeError, ValueError):
        return {}
    return {p.name: p.default for p in params if p.default is not inspect.Parameter.empty}


def _same(rendered: object, signature: object, actual: object) -> bool:
    if str(rendered) == str(signature):
        return True
    value = _literal(rendered)
    return value is not _MISSING and actual is not _MISSING and value == actual


def problems(package, modules: list[str]) -> list[str]:
    found = []
    for dotted in modules:
        module = package[dotted.split(".", 1)[1]] if "." in dotted else package
        for name, obj in _public(module):
            where = f"{dotted}.{name}"
            raw = obj.docstring.value
            sections = _sections(raw)
            for title in sections:
                if title.startswith(TABLE_SECTIONS) and title not in TABLE_SECTIONS:
                    found.append(f"{where}: section {title!r} is not a numpydoc section")
            for title in TABLE_SECTIONS:
                for head, _ in _entries(sections.get(title, [])):
                    if GROUPED.match(head):
                        found.append(f"{where}: {title} entry {head!r} groups several names")
            function = obj if obj.is_function else obj.members.get("__init__")
            if function is None or not function.is_function:
                function = obj  # a dataclass: griffe gives its fields as parameters
            try:
                signature = {p.name: p.default for p in function.parameters}
            except AttributeError:
                continue
            runtime = _runtime_defaults(dotted, name)
            for section in obj.docstring.parse("numpy"):
                if section.kind.value != "parameters":
                    continue
                for p in section.value:
                    if p.name not in signature:
                        continue
                    sig = signature[p.name]
                    actual = runtime.get(p.name, _literal(sig))
                    if not _same(p.default, sig, actual):
                        found.append(
                            f"{where}: the docs render {p.name}={p.default} but the "
                            f"signature says {p.name}={sig}"
                        )
                    if str(sig) == "None":
                        continue  # "default 4 R" for None: what None stands for
                    for m in STATED.finditer(p.description or ""):
                        tail = m["after"] + m.string[m.end() : m.end() + 3]
                        if re.match(r"\s*(?:[^\W\d]|%|µ)", tail):
                            continue  # "default 20 τ", "default 4R": a quantity, not a literal
                        stated = _literal(m["value"])
                        if stated is _MISSING:
                            stated = m["value"].strip("`\"'")  # a bare word: a string
                        if stated != actual:
                            found.append(
                                f"{where}: {p.name}: the description says default "
                                f"{m['value']} but the signature says {sig}"
                            )
    return found


def test_modules_are_found() -> None:
    mods = api_modules()
    assert "activetissue.assays.droplet" in mods and "activetissue.analysis.glassy" in mods


def test_docstrings_match_signatures(package) -> None:
    found = problems(package, api_modules())
    assert not found, f"{len(found)} problems:\n" + "\n".join(found)


def test_checker_catches_grouped_and_wrong_defaults(tmp_path, monkeypatch) -> None:
    """The checks can fail: a module with each mistake once."""
    pkg = tmp_path / "fake"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "mod.py").write_text(
        '''
def f(a: int = 1, b: int = 2, *, c: str = "full", d: int = 3):
    """Do.

    Parameters
    ----------
    a, b : int
        Two numbers.
    c : str
        A reading (default "half").
    d : int
        A count (default 3).
    """


class K:
    """A class.

    Attributes (after compute)
    --------------------------
    x : float
    """
'''
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    fake = griffe.load("fake", search_paths=[str(tmp_path)], docstring_parser="numpy")
    found = problems(fake, ["fake.mod"])
    text = "\n".join(found)
    assert "groups several names" in text
    assert "the docs render b=2" not in text and "b=1" in text
    assert 'says default "half"' in text
    assert "d:" not in text
    assert "is not a numpydoc section" in text
