"""Every number a page quotes from a run reads as its committed result file gives it.

The numbers sit between markers (``<!-- n first-simulation.D pm_x10 -->…<!-- /n -->``) and
come from ``docs/data/*.json``, which ``python docs/hooks/page_numbers.py run`` makes by
rerunning what the pages show; numbers inside code are checked against their sources
(docs/hooks/page_numbers.py). A page edited by hand, or a result file regenerated without
filling the pages, fails here.
"""

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def numbers():
    spec = importlib.util.spec_from_file_location(
        "page_numbers", ROOT / "docs" / "hooks" / "page_numbers.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_pages_quote_their_result_files(numbers):
    stale = numbers.check()
    assert not stale, (
        "numbers that their sources no longer give (python docs/hooks/page_numbers.py fill, "
        "or run NAME to remake a file):\n" + "\n".join(stale)
    )


def test_a_figure_its_source_no_longer_gives_is_found(numbers):
    sources = numbers.Sources()
    page = (ROOT / "docs" / "tutorials" / "first-simulation.md").read_text(encoding="utf-8")
    # The tutorial as it was before the isotropy fix: D 23 times today's.
    old = page.replace(
        numbers.format_value(sources.get("first-simulation.D"), "pm_x10"),
        "(4.9 ± 0.2) × 10⁻³",
        1,
    )
    assert old != page
    (stale,) = numbers.stale_numbers("first-simulation.md", old, sources)
    assert "first-simulation.D reads '(4.9 ± 0.2) × 10⁻³'" in stale
    assert numbers.fill_text(old, sources) == page


def test_numbers_in_code_follow_their_sources(numbers):
    page = (ROOT / "docs" / "tutorials" / "calibration.md").read_text(encoding="utf-8")
    wrong = page.replace("`time_unit=", "`time_unit=86.0` (s) and `time_unit=", 1)
    problems = numbers.stale_numbers("docs/tutorials/calibration.md", wrong, numbers.Sources())
    assert any("86.0 (in code) should be" in p for p in problems)


def test_every_result_file_is_quoted_and_says_how_it_was_made(numbers):
    pages = "".join((ROOT / p).read_text(encoding="utf-8") for p in numbers.PAGES)
    quoted = {m["key"].split(".", 1)[0] for m in numbers.MARKER.finditer(pages)}
    files = {p.stem for p in numbers.DATA.glob("*.json")}
    assert files == set(numbers.RUNS)
    assert files <= quoted
    for name in files:
        made = json.loads((numbers.DATA / f"{name}.json").read_text(encoding="utf-8"))
        assert made["command"].startswith(("python ", "activetissue ")), name


@pytest.mark.parametrize(
    ("value", "spec", "text"),
    [
        (2.19e-4, "x10", "2.2 × 10⁻⁴"),
        ({"value": 2.19e-4, "error": 1.99e-5}, "pm_x10", "(2.2 ± 0.2) × 10⁻⁴"),
        ({"value": 180.5, "error": 19.5}, "pm", "180 ± 20"),
        ({"value": None, "error": None}, "pm", "not resolved"),
        (3.9e-4, "e2", "3.9e-4"),
        (0.99978, "pct", "99.98 %"),
        (-0.0026, "signed_pct", "−0.3 %"),
        (1500.0, "int", "1,500"),
        (3.7, None, "3.7"),
    ],
)
def test_formats(numbers, value, spec, text):
    assert numbers.format_value(value, spec) == text


class _Pytest:
    """Stands in for the suite's subprocess: prints a report, ends with ``returncode``."""

    def __init__(self, lines, returncode):
        self.lines, self.returncode = lines, returncode

    def __call__(self, argv, *, stdout, **kwargs):
        stdout.write("".join(f"{line}\n" for line in self.lines))
        stdout.flush()
        return self

    def poll(self):
        return self.returncode


@pytest.mark.parametrize(
    ("lines", "returncode"),
    [
        (["FAILED tests/a.py::test_x - boom", "1 failed, 9 passed in 3.00s"], 1),
        (["ERROR tests/b.py::test_y", "9 passed, 1 error in 3.00s"], 1),
        (["interrupted"], 2),
    ],
)
def test_the_tests_file_is_made_only_from_a_suite_that_passes(
    numbers, tmp_path, monkeypatch, capsys, lines, returncode
):
    monkeypatch.setattr(numbers, "DATA", tmp_path)
    monkeypatch.setattr(numbers, "fill", lambda: [])  # the pages are not this test's
    monkeypatch.setattr(numbers, "check", lambda: [])
    monkeypatch.setattr(numbers.subprocess, "Popen", _Pytest(lines, returncode))
    assert numbers.main(["run", "tests"]) == 2
    assert not (tmp_path / "tests.json").exists()
    err = [line for line in capsys.readouterr().err.splitlines() if "running" not in line]
    assert len(err) == 1 and "not every test passed" in err[0] and "tests.json" in err[0]
    # A suite that passes is written.
    monkeypatch.setattr(numbers.subprocess, "Popen", _Pytest(["10 passed in 3.00s"], 0))
    assert numbers.main(["run", "tests"]) == 0
    made = json.loads((tmp_path / "tests.json").read_text(encoding="utf-8"))
    assert made["result"] == "10 passed in 3.00s"
