"""mkdocs hook: Sphinx cross-reference roles in docstrings become links; ``x^{n}`` superscripts.

The package's numpydoc docstrings use Sphinx roles (``:func:`activetissue.sweep.run_sweep```,
``:class:`~activetissue.io.tracks.Tracks```). mkdocstrings renders them as the role's name
followed by inline code. This hook turns each into an optional cross-reference: a link where
the target is documented on the site, plain inline code otherwise (no warning, so the strict
build is not broken by a reference to an undocumented name). A leading ``~`` shows the last
component only, as in Sphinx. A target that starts with a dot (``:mod:`.setup```) is relative
to the module of the API page it is on: its package's, for a package, else its parent's.
"""

from __future__ import annotations

import html
import importlib.util
import re
from typing import Any

ROLE = re.compile(
    r":(?:py:)?(?:mod|func|class|meth|attr|data|exc|obj|const):<code>(?P<tilde>~?)"
    # a docstring may wrap a long target across lines: whitespace after a dot is dropped
    r"(?P<target>\.?[A-Za-z_][\w]*(?:\.\s*[A-Za-z_]\w*)*)(?P<call>\(\))?</code>"
)
API_PAGE = re.compile(r"^api/(?P<module>[\w.]+)\.md$")
SUPERSCRIPT = re.compile(
    # code, and math for the renderer (arithmatex), are kept as they are
    r"(?P<keep><(?P<tag>pre|code|script|style)\b.*?</(?P=tag)>"
    r"|<(?P<box>span|div) class=\"arithmatex\">.*?</(?P=box)>)"
    r"|(?<=[^\s>])\^\{(?P<sup>[^{}<>\s]{1,12})\}",
    re.S,
)
"""Pseudo-TeX superscripts in prose (``δ^{3/2}``): drawn as superscripts, outside code."""


def _superscripts(html_text: str) -> str:
    return SUPERSCRIPT.sub(lambda m: m["keep"] or f"<sup>{m['sup']}</sup>", html_text)


def _base(page: Any) -> str | None:
    """The package a relative target on ``page`` is read from: the API page's module if it
    is a package, else its parent; None off the API pages."""
    uri = getattr(getattr(page, "file", None), "src_uri", "") or ""
    found = API_PAGE.match(uri)
    if found is None:
        return None
    module = found["module"]
    spec = importlib.util.find_spec(module)
    is_package = spec is not None and spec.submodule_search_locations is not None
    return module if is_package else module.rpartition(".")[0]


def _link(match: re.Match[str], base: str | None) -> str:
    target = re.sub(r"\s+", "", match["target"])
    shown = target.lstrip(".")
    if target.startswith(".") and base:
        target = base + target
    title = shown.rsplit(".", 1)[-1] if match["tilde"] else shown
    title += match["call"] or ""
    ident = html.escape(target.lstrip("."), quote=True)
    return f'<autoref identifier="{ident}" optional><code>{html.escape(title)}</code></autoref>'


def on_page_content(html_text: str, page: Any, config: Any, files: Any) -> str:
    """Replace ``:role:<code>target</code>`` by an optional cross-reference, and pseudo-TeX
    superscripts of prose by superscripts."""
    base = _base(page)
    return _superscripts(ROLE.sub(lambda m: _link(m, base), html_text))
