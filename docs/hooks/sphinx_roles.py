"""mkdocs hook: Sphinx cross-reference roles in docstrings become links; ``x^{n}`` superscripts.

The package's numpydoc docstrings use Sphinx roles (``:func:`activetissue.sweep.run_sweep```,
``:class:`~activetissue.io.tracks.Tracks```). mkdocstrings renders them as the role's name
followed by inline code. This hook turns each into an optional cross-reference: a link where
the target is documented on the site, plain inline code otherwise (no warning, so the strict
build is not broken by a reference to an undocumented name). A leading ``~`` shows the last
component only, as in Sphinx.
"""

from __future__ import annotations

import html
import re
from typing import Any

ROLE = re.compile(
    r":(?:py:)?(?:mod|func|class|meth|attr|data|exc|obj|const):<code>(?P<tilde>~?)"
    # a docstring may wrap a long target across lines: whitespace after a dot is dropped
    r"(?P<target>[A-Za-z_][\w]*(?:\.\s*[A-Za-z_]\w*)*)(?P<call>\(\))?</code>"
)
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


def _link(match: re.Match[str]) -> str:
    target = re.sub(r"\s+", "", match["target"])
    title = target.rsplit(".", 1)[-1] if match["tilde"] else target
    title += match["call"] or ""
    ident = html.escape(target, quote=True)
    return f'<autoref identifier="{ident}" optional><code>{html.escape(title)}</code></autoref>'


def on_page_content(html_text: str, page: Any, config: Any, files: Any) -> str:
    """Replace ``:role:<code>target</code>`` by an optional cross-reference, and pseudo-TeX
    superscripts of prose by superscripts."""
    return _superscripts(ROLE.sub(_link, html_text))
