"""The code of the documentation runs, so the docs cannot rot.

For each page (``docs/index.md``, ``docs/architecture.md`` and every
``docs/tutorials/*.md``) the fenced blocks are run in the order of the page, inside a fresh
temporary working directory:

* ```` ```python ```` blocks are executed in one namespace per page (later blocks see the
  names of earlier ones);
* ```` ```bash ```` blocks are run line by line as ``activetissue`` commands, in the page's
  temporary directory; every command of such a block must start with ``activetissue ``
  (comments, blank lines and ``\\`` continuations are allowed). They run in this process
  through ``activetissue.cli.main`` — the console script's entry point — because a fresh
  interpreter spends 2-5 s importing numba, pandas and matplotlib per command, more than the
  toy commands themselves; :func:`test_console_script` checks that the installed script is
  that entry point.

A block preceded by the line ``<!-- skip -->`` (blank lines between are allowed) is not run:
use it for commands that install things, need a cluster or take hours. A block of another
language with a title (```` ```toml title="run.toml" ````, shown as a file name on the site) is
written to that file in the temporary directory, so the commands after it can read it; other
fences (``text``, ...) are ignored. Failures name the page, the block and its line.

The pages use toy sizes (80-200 cells, a few hundred to a few thousand steps) and say in the
prose what a real size is. Simulations run on one numba thread here: at these sizes threads
only cost, and the suite shares the machine.
"""

from __future__ import annotations

import contextlib
import io
import re
import shlex
import traceback
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[2] / "docs"
PAGES = [DOCS / "index.md", DOCS / "architecture.md", *sorted((DOCS / "tutorials").glob("*.md"))]
SKIP = "<!-- skip -->"
FENCE = re.compile(r"^(?P<fence>`{3,}|~{3,})\s*(?P<lang>[\w+-]*)(?P<info>.*)$")
TITLE = re.compile(r'title="(?P<title>[^"]+)"')
RUN_LANGS = {"python", "py", "bash", "sh", "shell"}
SLOW_PAGES: set[str] = set()
"""Pages (e.g. ``"tutorials/microscopy.md"``) whose code runs only with ``pytest -m slow``."""


def _page_param(path: Path) -> object:
    name = path.relative_to(DOCS).as_posix()
    marks = [pytest.mark.slow] if name in SLOW_PAGES else []
    return pytest.param(path, id=name, marks=marks)


@dataclass
class Block:
    """One fenced code block of a page."""

    number: int  # 1-based among the page's runnable blocks
    line: int  # line of the opening fence, 1-based
    lang: str
    code: str
    skip: bool
    file: str | None = None  # a titled non-code block: written to this file

    @property
    def where(self) -> str:
        return f"block {self.number} (line {self.line}, ```{self.lang})"


def code_blocks(text: str) -> list[Block]:
    """The python and bash fenced blocks of a Markdown page, in order.

    Only fences that start a line are read (not those indented inside lists or
    admonitions).
    """
    blocks: list[Block] = []
    lines = text.splitlines()
    i = 0
    previous = ""  # last non-blank line before the current one
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            if lines[i].strip():
                previous = lines[i].strip()
            i += 1
            continue
        fence, lang, start = m["fence"], m["lang"].lower(), i
        body = []
        i += 1
        while i < len(lines) and not lines[i].startswith(fence):
            body.append(lines[i])
            i += 1
        if i >= len(lines):
            raise ValueError(f"unclosed code fence at line {start + 1}")
        i += 1
        code, skip = "\n".join(body) + "\n", previous == SKIP
        title = TITLE.search(m["info"])
        if lang in RUN_LANGS:
            blocks.append(Block(len(blocks) + 1, start + 1, lang, code, skip))
        elif title:
            blocks.append(Block(len(blocks) + 1, start + 1, lang, code, skip, title["title"]))
        previous = fence
    return blocks


def shell_commands(code: str) -> list[list[str]]:
    """The commands of a bash block, continuation lines joined, comments removed."""
    commands, pending = [], ""
    for raw in code.splitlines():
        line = raw.rstrip()
        if line.endswith("\\"):
            pending += line[:-1] + " "
            continue
        line, pending = pending + line, ""
        words = shlex.split(line, comments=True)
        if words:
            commands.append(words)
    if pending.strip():
        commands.append(shlex.split(pending, comments=True))
    return commands


def _run_python(block: Block, namespace: dict, page: str) -> None:
    import matplotlib.pyplot as plt

    from tests.plots.layout import layout_problems

    error = None
    try:
        exec(compile(block.code, f"<{page} {block.where}>", "exec"), namespace)
        # The page's own figures read well too: nothing cut off, no tick labels overlap.
        problems = [
            p for n in plt.get_fignums() for p in layout_problems(plt.figure(n), f"figure {n}")
        ]
        if problems:
            error = "its figures do not read well:\n" + "\n".join(problems)
    except Exception:
        error = traceback.format_exc()
    finally:
        plt.close("all")
    if error is not None:
        pytest.fail(f"{page}: {block.where} failed:\n{block.code}\n{error}", pytrace=False)


def _run_shell(block: Block, page: str) -> None:
    from activetissue.cli import main

    for words in shell_commands(block.code):
        if words[0] != "activetissue":
            pytest.fail(
                f"{page}: {block.where} runs {words[0]!r}; only `activetissue ...` commands "
                f"are run: mark the block with {SKIP} on the line before it",
                pytrace=False,
            )
        out, err = io.StringIO(), io.StringIO()
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                code = main(words[1:])
        except Exception:
            code = f"an exception\n{traceback.format_exc()}"
        if code != 0:
            pytest.fail(
                f"{page}: {block.where}: `{shlex.join(words)}` exited with {code}\n"
                f"--- stdout\n{out.getvalue()[-3000:]}\n--- stderr\n{err.getvalue()[-3000:]}",
                pytrace=False,
            )


@pytest.fixture
def one_thread():
    """Numba on one thread for the page (restored afterwards)."""
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(before)


@pytest.mark.parametrize("path", [_page_param(p) for p in PAGES])
def test_page_code_runs(path: Path, tmp_path: Path, monkeypatch, one_thread) -> None:
    page = f"docs/{path.relative_to(DOCS).as_posix()}"
    blocks = code_blocks(path.read_text(encoding="utf-8"))
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    import matplotlib

    matplotlib.use("Agg")
    namespace: dict = {"__name__": "__docs__"}
    for block in blocks:
        if block.skip:
            continue
        if block.file is not None:
            target = tmp_path / block.file
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(block.code, encoding="utf-8")
        elif block.lang in ("python", "py"):
            _run_python(block, namespace, page)
        else:
            _run_shell(block, page)


def test_pages_found() -> None:
    """The tutorials exist and each has code that runs (a page of skipped code is a smell)."""
    names = {p.name for p in PAGES}
    expected = {
        "index.md",
        "architecture.md",
        "first-simulation.md",
        "your-tracks.md",
        "microscopy.md",
        "calibration.md",
        "predictions.md",
        "sweeps.md",
    }
    assert expected <= names, expected - names
    for path in PAGES:
        blocks = code_blocks(path.read_text(encoding="utf-8"))
        assert any(not b.skip for b in blocks), f"{path.name}: no code block runs"


def test_block_parser() -> None:
    text = "\n".join(
        [
            "Intro",
            "```python",
            "x = 1",
            "```",
            "<!-- skip -->",
            "",
            "```bash",
            "pip install activetissue",
            "```",
            "```toml",
            "a = 1",
            "```",
            '```toml title="run.toml"',
            "steps = 10",
            "```",
            "````bash",
            "activetissue run run.toml \\",
            "    --out run1   # a comment",
            "````",
        ]
    )
    blocks = code_blocks(text)
    assert [(b.lang, b.skip, b.line, b.file) for b in blocks] == [
        ("python", False, 2, None),
        ("bash", True, 7, None),
        ("toml", False, 13, "run.toml"),
        ("bash", False, 16, None),
    ]
    assert blocks[2].code == "steps = 10\n"
    assert shell_commands(blocks[3].code) == [["activetissue", "run", "run.toml", "--out", "run1"]]


def test_console_script() -> None:
    """The installed ``activetissue`` script is the entry point the pages' commands call."""
    from activetissue.cli import main

    scripts = [ep for ep in entry_points(group="console_scripts") if ep.name == "activetissue"]
    assert scripts, "the activetissue console script is not installed (pip install -e .)"
    assert scripts[0].load() is main
