"""Progress on a terminal is a bar; in a log it is a few plain lines, not carriage returns."""

import io

from activetissue.cli._common import ProgressBar


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_plain_lines_when_stderr_is_not_a_terminal(monkeypatch):
    err = io.StringIO()
    monkeypatch.setattr("sys.stderr", err)
    clock = FakeClock()
    with ProgressBar("run", clock=clock) as progress:
        assert progress.bar is None
        for k in range(1, 5001):  # 500 τ in steps of 0.1 τ, 0.01 s each: 50 s
            clock.t = 0.01 * k
            progress(0.1 * k, 500.0, {"force": 1.25})
    text = err.getvalue()
    assert "\r" not in text
    lines = text.splitlines()
    # every 10 % (10 lines) or 10 s (5 in 50 s), whichever first: never thousands
    assert 5 <= len(lines) <= 16, lines
    assert lines[0].startswith("run: ") and "/500 τ (" in lines[0] and "force 1.25" in lines[0]
    assert "(100 %)" in lines[-1]


def test_slow_run_gets_a_line_every_ten_seconds(monkeypatch):
    err = io.StringIO()
    monkeypatch.setattr("sys.stderr", err)
    clock = FakeClock()
    with ProgressBar("fuse", clock=clock) as progress:
        for k in range(1, 601):  # 1 % per 60 updates, one update a second: 10 minutes
            clock.t = float(k)
            progress(k / 600, 1.0)
    lines = err.getvalue().splitlines()
    assert 55 <= len(lines) <= 62  # one per 10 s
    assert "elapsed" in lines[0] and lines[-1].startswith("fuse: 1/1 τ (100 %), 10:00 elapsed")


def test_short_or_quiet_runs_write_nothing(monkeypatch):
    err = io.StringIO()
    monkeypatch.setattr("sys.stderr", err)
    clock = FakeClock()
    with ProgressBar("rounding", clock=clock) as progress:
        for k in range(100):
            clock.t = 0.01 * k  # one second in all: under the 2 s delay
            progress(k, 100)
    with ProgressBar("rounding", quiet=True, clock=clock) as progress:
        clock.t = 100.0
        progress(50, 100)
    assert err.getvalue() == ""


def test_a_terminal_gets_the_bar(monkeypatch):
    monkeypatch.setattr("sys.stderr", Terminal())
    with ProgressBar("run") as progress:
        assert progress.bar is not None and not progress.plain
        progress(1.0, 10.0, "ok")
