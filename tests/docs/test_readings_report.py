"""docs/reproduction.md's generated tables are what the committed evidence files give."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "reproduction.md"


@pytest.fixture(scope="module")
def report():
    spec = importlib.util.spec_from_file_location(
        "readings_report", ROOT / "tools" / "readings_report.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_page_is_up_to_date_with_its_evidence(report):
    text = PAGE.read_text(encoding="utf-8")
    names = report.re.findall(r"<!-- BEGIN (\S+) -->", text)
    assert set(report.BLOCKS) <= set(names), "a generated block is missing from the page"
    assert report.render(text) == text, (
        "docs/reproduction.md is stale: python tools/readings_report.py --update "
        "docs/reproduction.md"
    )


@pytest.mark.parametrize(
    ("x", "err", "text"),
    [
        (0.004176, 3.4e-6, "0.004176 ± 0.000003"),
        (5.47e-4, 5.1e-6, "(5.47 ± 0.05)e-4"),
        (72.9, 24.6, "73 ± 25"),
        (0.9774, 0.0023, "0.977 ± 0.002"),
        (0.0613, 0.0014, "0.0613 ± 0.0014"),
        (2.5, math.nan, "2.5"),
    ],
)
def test_a_number_is_given_to_its_error(report, x, err, text):
    assert report.fmt(x, err) == text
