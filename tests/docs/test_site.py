"""The documentation site works offline: everything it loads is in docs/, nothing from a CDN.

These read ``mkdocs.yml`` and the hooks; they do not build the site (``mkdocs build
--strict`` does, in seconds more than this suite should spend).
"""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

yaml = pytest.importorskip("yaml")

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"


class _Any:
    pass


def _config() -> dict:
    class Loader(yaml.SafeLoader):
        pass

    Loader.add_multi_constructor("", lambda loader, suffix, node: _Any())
    return yaml.load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"), Loader=Loader)


def _hook(name: str):
    spec = importlib.util.spec_from_file_location(name, DOCS / "hooks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_everything_loaded_is_local():
    config = _config()
    loaded = [
        *config["extra"].get("polyfills", []),
        *config.get("extra_javascript", []),
        *config.get("extra_css", []),
    ]
    assert loaded
    for path in loaded:
        assert not re.match(r"(?i)^(https?:)?//", str(path)), f"{path}: loaded from the network"
        assert (DOCS / path).is_file(), f"docs/{path} is missing"
    # The offline plugin adds its shim from unpkg.com unless a polyfill names iframe-worker.
    assert "offline" in config["plugins"]
    assert any("iframe-worker" in str(p) for p in config["extra"]["polyfills"])
    assert config["theme"].get("font") is False  # no font server
    for package in ("iframe-worker", "katex"):
        assert (DOCS / "assets" / "vendor" / package / "LICENSE").is_file()


def test_math_is_rendered_locally():
    config = _config()
    extensions = [e if isinstance(e, str) else next(iter(e)) for e in config["markdown_extensions"]]
    assert "pymdownx.arithmatex" in extensions
    assert "assets/vendor/katex/katex.min.js" in config["extra_javascript"]
    css = (DOCS / "assets" / "vendor" / "katex" / "katex.min.css").read_text(encoding="utf-8")
    fonts = set(re.findall(r"url\((fonts/[^)]+\.woff2)\)", css))
    assert fonts and all((DOCS / "assets" / "vendor" / "katex" / f).is_file() for f in fonts)


def test_signatures_are_formatted():
    plugin = next(p for p in _config()["plugins"] if isinstance(p, dict) and "mkdocstrings" in p)
    options = plugin["mkdocstrings"]["handlers"]["python"]["options"]
    assert options["separate_signature"] is True and options["line_length"] <= 80
    import tomllib

    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    docs_extra = pyproject["project"]["optional-dependencies"]["docs"]
    assert any(d.startswith("ruff") for d in docs_extra)  # mkdocstrings formats with ruff


def test_roles_across_lines_and_superscripts():
    roles = _hook("sphinx_roles")
    html = (
        "radius (:func:<code>activetissue.analysis.structure.\npacking_fraction</code>), "
        'δ_ij^{3/2} − Γ, <code>x^{2}</code>, <span class="arithmatex">\\(R^{2}\\)</span>'
    )
    out = roles.on_page_content(html, None, None, None)
    assert ":func:" not in out
    assert 'identifier="activetissue.analysis.structure.packing_fraction"' in out
    assert "δ_ij<sup>3/2</sup>" in out
    assert "<code>x^{2}</code>" in out and "\\(R^{2}\\)" in out  # code and math kept


def test_cli_reference_lists_the_set_keys():
    pytest.importorskip("mkdocs")
    cli = _hook("cli_reference")
    text = cli.render_reference()
    compress = text.split("## `activetissue compress`", 1)[1].split("\n## ", 1)[0]
    assert "| key=default | meaning |" in compress
    assert "| `hold_time=500 τ` |" in compress and "| `model.KEY=VALUE` |" in compress


def test_an_options_page_tables_every_field() -> None:
    from activetissue.sweep.targets import CalibrationTargets

    api = _hook("api_pages")
    table = api.options_tables("activetissue.sweep.targets")
    keys = re.findall(r"^\| `(\w+)` \|", table, flags=re.M)
    assert keys == list(CalibrationTargets.field_names())
    assert "| `phi_error` | `0.1` |" in table
    assert api.options_tables("activetissue.units") == ""  # no options there


def test_relative_roles_resolve_against_the_page_module():
    from types import SimpleNamespace

    roles = _hook("sphinx_roles")

    def page(module):
        return SimpleNamespace(file=SimpleNamespace(src_uri=f"api/{module}.md"))

    html = "(:mod:<code>.setup</code>) and :func:<code>~.write.run_header</code>"
    package = roles.on_page_content(html, page("activetissue.assays.compression"), None, None)
    module = roles.on_page_content(html, page("activetissue.assays.compression.run"), None, None)
    for out in (package, module):
        assert ":mod:" not in out and ":func:" not in out
        assert 'identifier="activetissue.assays.compression.setup"' in out
        assert 'identifier="activetissue.assays.compression.write.run_header"' in out
        assert "<code>.setup</code>" not in out and "<code>run_header</code>" in out
    # off the API pages a relative role still loses its role, linked by its own name
    assert ":mod:" not in roles.on_page_content(html, SimpleNamespace(), None, None)


def test_wide_tables_are_set_to_fit():
    css = (DOCS / "stylesheets" / "extra.css").read_text(encoding="utf-8")
    assert ":has(tr > :nth-child(10))" in css and "font-size" in css
