"""mkdocs hook: one API reference page per module listed in ``extra.api_modules``.

``mkdocs.yml`` holds the only list of documented modules, grouped by section::

    extra:
      api_modules:
        Model:
          - activetissue.model.parameters

For each module this hook adds a generated page ``api/<dotted.path>.md`` holding the
mkdocstrings directive ``::: <dotted.path>``, and appends the pages, by section, to the
``API reference`` entry of the navigation. A module that does not exist makes
``mkdocs build --strict`` fail with its dotted path, so a module that moved is fixed in
``mkdocs.yml`` alone.

The top-level names (``activetissue.__all__``, loaded lazily by the package) are tabulated on
``api/index.md`` in place of the marker ``<!-- top-level-names -->``: each name, the first
paragraph of its docstring and a link to its documentation on the page of the module that
defines it.
That module is found from the object itself (``__module__``), so the table follows the code;
a defining module missing from ``extra.api_modules`` gets its page under "More modules".

A module that defines options (subclasses of :class:`activetissue.options.Options`, whose
fields carry their unit and description) gets a table of each class's fields after its
reference: key, default, unit, what it does, as ``--set`` takes them.
"""

from __future__ import annotations

import importlib
import inspect
import sys
from pathlib import Path
from typing import Any

from mkdocs.structure.files import File, Files

NAV_TITLE = "API reference"
MORE = "More modules"
MARKER = "<!-- top-level-names -->"
INDEX = "api/index.md"


def _package() -> Any:
    try:
        return importlib.import_module("activetissue")
    except ModuleNotFoundError:  # not installed: build from the source tree
        sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "src"))
        return importlib.import_module("activetissue")


def top_level_names() -> list[tuple[str, str, str]]:
    """(name, defining module, first docstring paragraph) of the names in ``__all__``."""
    pkg = _package()
    out = []
    for name in getattr(pkg, "__all__", []):
        if name.startswith("_"):
            continue
        obj = getattr(pkg, name)
        module = getattr(obj, "__module__", None) or pkg.__name__
        first = (inspect.getdoc(obj) or "").strip().split("\n\n")[0]
        out.append((name, module, " ".join(first.split())))
    return out


def _modules(config: Any) -> dict[str, list[str]]:
    groups = (config.get("extra") or {}).get("api_modules") or {}
    if not isinstance(groups, dict):
        raise TypeError("extra.api_modules: expected a mapping of section -> list of modules")
    out = {str(k): [str(m) for m in v] for k, v in groups.items()}
    listed = {m for ms in out.values() for m in ms}
    extra = sorted({m for _, m, _ in top_level_names()} - listed)
    if extra:
        out.setdefault(MORE, []).extend(extra)
    return out


def _page_uri(module: str) -> str:
    return f"api/{module}.md"


def on_config(config: Any) -> Any:
    """Append the generated module pages to the ``API reference`` navigation entry."""
    groups = _modules(config)
    nav = config.get("nav") or []
    for item in nav:
        if isinstance(item, dict) and NAV_TITLE in item:
            entries = item[NAV_TITLE]
            if not isinstance(entries, list):
                entries = [entries]
            for section, modules in groups.items():
                entries.append({section: [{m: _page_uri(m)} for m in modules]})
            item[NAV_TITLE] = entries
            break
    else:
        raise ValueError(f"mkdocs.yml: the nav has no {NAV_TITLE!r} entry for the module pages")
    return config


def options_tables(module: str) -> str:
    """A Markdown table of the fields of each options class defined in ``module``."""
    from activetissue.options import Options

    mod = importlib.import_module(module)
    out = []
    for name, cls in sorted(vars(mod).items()):
        if not (
            inspect.isclass(cls)
            and issubclass(cls, Options)
            and cls is not Options
            and cls.__module__ == module
        ):
            continue
        rows = [
            f"## The fields of `{name}`",
            "",
            f"Each is a keyword of the call and a `--set {cls.key_prefix}KEY=VALUE` key of "
            "its command.",
            "",
            "| key | default | unit | what it does |",
            "|---|---|---|---|",
        ]
        for key, default, unit, text in cls.help_rows():
            text = " ".join(str(text).split()).replace("|", "\\|")
            rows.append(f"| `{key}` | `{default!r}` | {unit} | {text} |")
        out.append("\n".join(rows))
    return "\n\n".join(out)


def _content(module: str) -> str:
    tables = options_tables(module)
    return (
        f"# `{module}`\n\n"
        "Units are stated in each docstring: natural units of the model are length R (mean "
        "cell radius), time τ = b/K and force K·R.\n\n"
        f"::: {module}\n"
        "    options:\n"
        "      show_root_heading: false\n"
        "      heading_level: 2\n" + (f"\n{tables}\n" if tables else "")
    )


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """Put the table of top-level names on ``api/index.md``."""
    if page.file.src_uri != INDEX:
        return markdown
    if MARKER not in markdown:
        raise ValueError(f"docs/{INDEX}: the marker {MARKER} is missing")
    rows = ["| name | what it is | defined in |", "|---|---|---|"]
    for name, module, doc in top_level_names():
        doc = doc.replace("|", "\\|")
        # A module path may break at its dots, never inside a name (<wbr>); the names of the
        # first column do not break at all (docs/stylesheets/extra.css).
        shown = "<code>" + ".<wbr>".join(module.split(".")) + "</code>"
        rows.append(f"| [`at.{name}`][{module}.{name}] | {doc} | [{shown}]({module}.md) |")
    return markdown.replace(MARKER, "\n".join(rows))


def on_files(files: Files, config: Any) -> Files:
    """Add one generated Markdown page per listed module."""
    for modules in _modules(config).values():
        for module in modules:
            uri = _page_uri(module)
            if files.get_file_from_path(uri) is None:
                files.append(File.generated(config, uri, content=_content(module)))
    return files
