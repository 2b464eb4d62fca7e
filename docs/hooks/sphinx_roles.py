"""mkdocs hook: Sphinx cross-reference roles in docstrings become links.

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
    r"(?P<target>[A-Za-z_][\w.]*)(?P<call>\(\))?</code>"
)


def _link(match: re.Match[str]) -> str:
    target = match["target"]
    title = target.rsplit(".", 1)[-1] if match["tilde"] else target
    title += match["call"] or ""
    ident = html.escape(target, quote=True)
    return f'<autoref identifier="{ident}" optional><code>{html.escape(title)}</code></autoref>'


def on_page_content(html_text: str, page: Any, config: Any, files: Any) -> str:
    """Replace ``:role:<code>target</code>`` by an optional cross-reference."""
    return ROLE.sub(_link, html_text)
