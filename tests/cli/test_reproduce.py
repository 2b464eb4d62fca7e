"""The reproduce command, through the main parser."""

from __future__ import annotations

import json

from activetissue.cli import build_parser, main


def test_cli_reproduce(tmp_path, capsys):
    argv = ["reproduce", "--out", str(tmp_path), "--stages", "tracks", "--cells", "60",
            "--time-scale", "0.1", "--readings", "per_cell:chi", "--quiet"]  # fmt: skip
    args = build_parser().parse_args(argv)
    assert args.readings == "per_cell:chi" and not args.full
    assert main(argv) == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["stages"]["tracks"]["status"] == "ok"
    assert s["stages"]["readings"]["status"] == "ok"
    assert "per_cell-chi" in (tmp_path / "report.md").read_text()
    capsys.readouterr()
    assert main(["reproduce", "--out", str(tmp_path), "--stages", "nope"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--stages" in err[0]


def test_reproduce_is_listed_once(capsys):
    assert main(["--help"]) == 0
    assert capsys.readouterr().out.count("reproduce") >= 1
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    assert list(sub.choices).count("reproduce") == 1
