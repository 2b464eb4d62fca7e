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
"""

from __future__ import annotations

from typing import Any

from mkdocs.structure.files import File, Files

NAV_TITLE = "API reference"


def _modules(config: Any) -> dict[str, list[str]]:
    groups = (config.get("extra") or {}).get("api_modules") or {}
    if not isinstance(groups, dict):
        raise TypeError("extra.api_modules: expected a mapping of section -> list of modules")
    return {str(k): [str(m) for m in v] for k, v in groups.items()}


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


def _content(module: str) -> str:
    return (
        f"# `{module}`\n\n"
        "Units are stated in each docstring: natural units of the model are length R (mean "
        "cell radius), time τ = b/K and force K·R.\n\n"
        f"::: {module}\n"
        "    options:\n"
        "      show_root_heading: false\n"
        "      heading_level: 2\n"
    )


def on_files(files: Files, config: Any) -> Files:
    """Add one generated Markdown page per listed module."""
    for modules in _modules(config).values():
        for module in modules:
            uri = _page_uri(module)
            if files.get_file_from_path(uri) is None:
                files.append(File.generated(config, uri, content=_content(module)))
    return files
