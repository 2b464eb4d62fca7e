"""mkdocs hook: the CLI reference, generated from the argparse parsers at build time.

``docs/cli.md`` holds the introduction and the marker ``<!-- cli-reference -->``; this hook
replaces the marker with one section per subcommand of ``activetissue`` (its usage, its
description and a table of its arguments and options, defaults and units as the parsers state
them), so the page cannot drift from ``activetissue <command> --help``.

The parser comes from ``activetissue.cli.build_parser()``. Where that function is missing,
the first function of ``activetissue.cli`` whose name mentions ``parser`` and that returns an
``argparse.ArgumentParser`` is used.
"""

from __future__ import annotations

import argparse
import html
import importlib
import inspect
import os
import sys
from pathlib import Path
from typing import Any

MARKER = "<!-- cli-reference -->"
PAGE = "cli.md"


def _import_cli() -> Any:
    try:
        return importlib.import_module("activetissue.cli")
    except ModuleNotFoundError:  # not installed: build from the source tree
        src = Path(__file__).resolve().parents[2] / "src"
        sys.path.insert(0, str(src))
        return importlib.import_module("activetissue.cli")


def top_level_parser() -> argparse.ArgumentParser:
    """The ``activetissue`` parser, from ``activetissue.cli``."""
    cli = _import_cli()
    build = getattr(cli, "build_parser", None)
    if callable(build):
        return build()
    for name, func in inspect.getmembers(cli, inspect.isfunction):
        if "parser" not in name.lower():
            continue
        try:
            params = inspect.signature(func).parameters.values()
            if any(p.default is inspect.Parameter.empty for p in params):
                continue
            parser = func()
        except Exception:  # a helper with other needs: try the next one
            continue
        if isinstance(parser, argparse.ArgumentParser):
            return parser
    raise RuntimeError("activetissue.cli: no build_parser() (or other parser factory) found")


def subcommands(parser: argparse.ArgumentParser) -> list[tuple[str, str, argparse.ArgumentParser]]:
    """(name, one-line help, parser) of every subcommand, in the order of ``--help``."""
    out = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help or "" for a in action._choices_actions}
            seen: set[int] = set()
            for name, sub in action.choices.items():
                if id(sub) in seen:  # an alias
                    continue
                seen.add(id(sub))
                out.append((name, helps.get(name, ""), sub))
    return out


def _cell(text: str) -> str:
    """Text safe inside a Markdown table cell."""
    text = " ".join(str(text).split())
    return html.escape(text, quote=False).replace("|", "\\|")


def _usage(parser: argparse.ArgumentParser) -> str:
    # a fixed width, so the page does not depend on the terminal of the build
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "88"
    try:
        return parser.format_usage().strip()
    finally:
        if old is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = old


def _help(parser: argparse.ArgumentParser, action: argparse.Action) -> str:
    if action.help is None or action.help == argparse.SUPPRESS:
        return ""
    formatter = parser._get_formatter()
    try:
        return formatter._expand_help(action)
    except (KeyError, TypeError, ValueError):
        return action.help


def _names(action: argparse.Action) -> str:
    if action.option_strings:
        names = ", ".join(f"`{s}`" for s in action.option_strings)
        if action.nargs != 0:
            metavar = action.metavar or (action.dest.upper() if action.dest else "VALUE")
            if isinstance(metavar, tuple):
                metavar = " ".join(metavar)
            names += f" `{metavar}`"
        return names
    metavar = action.metavar or action.dest
    if isinstance(metavar, tuple):
        metavar = " ".join(metavar)
    return f"`{metavar}`"


def _details(action: argparse.Action) -> str:
    bits = []
    if action.choices is not None and not isinstance(action, argparse._SubParsersAction):
        bits.append("one of " + ", ".join(f"`{c}`" for c in action.choices))
    if action.required and action.option_strings:
        bits.append("required")
    if action.nargs in ("*", "+") or isinstance(action, argparse._AppendAction):
        bits.append("repeatable" if isinstance(action, argparse._AppendAction) else "several")
    return "; ".join(bits)


def render_parser(name: str, summary: str, parser: argparse.ArgumentParser) -> str:
    """Markdown for one subcommand."""
    lines = [f"## `activetissue {name}`", ""]
    if summary:
        lines += [_cell(summary[:1].upper() + summary[1:]) + ".", ""]
    lines += ["```text", _usage(parser), "```", ""]
    if parser.description:
        lines += [html.escape(" ".join(parser.description.split()), quote=False), ""]
    rows = []
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction) or action.help == argparse.SUPPRESS:
            continue
        rows.append((_names(action), _help(parser, action), _details(action)))
    if rows:
        lines += ["| argument | meaning | notes |", "|---|---|---|"]
        lines += [f"| {n} | {_cell(h)} | {_cell(d)} |" for n, h, d in rows]
        lines.append("")
    epilog = parser.resolved_epilog() if hasattr(parser, "resolved_epilog") else parser.epilog
    if epilog and "\n" in epilog:  # laid out by hand (the --set keys): a table
        lines += _epilog_table(epilog)
    elif epilog:
        lines += [html.escape(" ".join(epilog.split()), quote=False), ""]
    return "\n".join(lines)


def _epilog_table(text: str) -> list[str]:
    """An epilog laid out as ``  KEY  description`` lines (continued deeper) as a table.

    Unindented lines are paragraphs; a line indented by two spaces starts a row, its key
    and text split at the first run of two spaces; deeper lines continue the row's text.
    """
    before: list[str] = []
    rows: list[list[str]] = []
    after: list[str] = []
    for line in text.splitlines():
        indent = len(line) - len(line.lstrip())
        if not line.strip():
            continue
        if indent == 0:
            (after if rows else before).append(line.strip())
        elif indent == 2 and not line.strip().startswith("("):
            key, _, rest = line.strip().partition("  ")
            if not rest and ": " in key:  # "model.KEY=VALUE: any model parameter; ..."
                key, _, rest = key.partition(": ")
            rows.append([key.strip(), rest.strip()])
        elif indent == 2:
            after.append(line.strip())
        elif rows:
            rows[-1][1] = f"{rows[-1][1]} {line.strip()}".strip()
    out = [_cell(" ".join(before)), ""] if before else []
    out += ["| key=default | meaning |", "|---|---|"]
    out += [f"| `{key}` | {_cell(meaning)} |" for key, meaning in rows]
    out.append("")
    if after:
        out += [_cell(" ".join(after)), ""]
    return out


def render_reference() -> str:
    """Markdown for every subcommand of ``activetissue``."""
    parser = top_level_parser()
    parts = [
        "## `activetissue`",
        "",
        "```text",
        _usage(parser),
        "```",
        "",
        html.escape(" ".join((parser.description or "").split()), quote=False),
        "",
        "| command | what it does |",
        "|---|---|",
    ]
    subs = subcommands(parser)
    for name, summary, _ in subs:
        anchor = "activetissue-" + name
        parts.append(f"| [`{name}`](#{anchor}) | {_cell(summary)} |")
    parts.append("")
    for name, summary, sub in subs:
        parts.append(render_parser(name, summary, sub))
    return "\n".join(parts)


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """Replace the marker on ``cli.md`` with the generated reference."""
    if page.file.src_uri != PAGE:
        return markdown
    if MARKER not in markdown:
        raise ValueError(f"docs/{PAGE}: the marker {MARKER} is missing")
    return markdown.replace(MARKER, render_reference())
