"""``activetissue calibrate``: its options and ``--set`` build the targets; errors are one line."""

import pytest

from activetissue.cli import main
from activetissue.sweep.calibration_options import CalibrationOptions
from activetissue.sweep.targets import CalibrationTargets

from .test_analyze import check_set_keys_help, one_line


@pytest.fixture
def captured(monkeypatch):
    """Replace the calibration by a record of what it was called with."""
    import activetissue.sweep.calibrate as calibrate_module
    import activetissue.sweep.report as report_module

    calls = []

    def fake(targets=None, options=None, **kwargs):
        calls.append((targets, {**(options or CalibrationOptions()).to_dict(), **kwargs}))
        return {"preset": None}

    monkeypatch.setattr(calibrate_module, "calibrate", fake)
    monkeypatch.setattr(report_module, "format_calibration", lambda result: "table")
    return calls


def test_options_and_set_become_the_targets(tmp_path, captured, capsys):
    argv = [
        "calibrate", "--radius", "8um", "--D", "0.22", "--t-c", "20min",
        "--time-unit", "78s", "--set", "D_error=0.05", "--set", "alpha_range=[0.8, 1.2]",
        "--set", "constraints={D_min = 1e-5}", "--sweep", "grid", "--out", str(tmp_path / "c"),
        "--no-refine", "--seeds", "2", "--quiet",
    ]  # fmt: skip
    assert main(argv) == 0
    ((targets, kwargs),) = captured
    assert targets == CalibrationTargets(
        radius=8.0, D=0.22, D_error=0.05, t_c=20.0, time_unit=78.0,
        alpha_range=(0.8, 1.2), constraints={"D_min": 1e-5},
    )  # fmt: skip
    assert kwargs == {
        "sweep_dir": "grid", "grid": None, "fit": None, "fixed": None, "refine": False,
        "seeds": 2, "max_rounds": 2, "verify": None, "out_dir": str(tmp_path / "c"),
        "scheduler": None, "workers": None, "progress": False,
    }  # fmt: skip
    # How the targets are matched is a --set key too.
    argv = ["calibrate", "--tissue", "ectoderm", "--set", 'fit=["active_force"]',
            "--set", "max_rounds=3", "--sweep", "g", "--out", str(tmp_path / "f")]  # fmt: skip
    assert main(argv) == 0
    assert (captured[-1][1]["fit"], captured[-1][1]["max_rounds"]) == (["active_force"], 3)
    # Without --sweep the shipped grid (grid=None), refined only when asked.
    assert main(["calibrate", "--tissue", "ectoderm", "--out", str(tmp_path / "d")]) == 0
    assert {k: captured[-1][1][k] for k in ("sweep_dir", "grid", "refine")} == {
        "sweep_dir": None,
        "grid": None,
        "refine": None,
    }
    argv = ["calibrate", "--tissue", "ectoderm", "--grid", "g.parquet", "--refine", "--out", "e"]
    assert main(argv) == 0
    called = captured[-1][1]
    assert (called["grid"], called["refine"]) == ("g.parquet", True)
    # The tracks' options reach their fields too (--min-lag is t_c_min_lag).
    argv = [
        "calibrate", "--tracks", "t.csv", "--frame-interval", "2min", "--length-unit", "um",
        "--radius", "8", "--min-lag", "4min", "--skip", "10", "--sweep", "g", "--out", "o",
    ]  # fmt: skip
    assert main(argv) == 0
    targets = captured[-1][0]
    assert (targets.tracks, targets.frame_interval, targets.length_unit) == ("t.csv", "2min", "um")
    assert (targets.t_c_min_lag, targets.skip, targets.radius) == (4.0, 10.0, 8.0)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--tissue", "ectoderm", "--set", "D=-1"], "D: -1 must be > 0"),
        (["--tissue", "ectoderm", "--set", "Dee=1"], "--set Dee: unknown key (one of tracks, "),
        (["--D", "0.2", "--set", "D=0.3", "--tissue", "ectoderm"], "--set D: also given by"),
        (["--tissue", "ectoderm", "--skip", "10min"], "skip: says how to read tracks"),
        (["--radius", "8um", "--D", "0.2"], "t_c: required"),
        (["--tissue", "ectoderm", "--time-unit", "3um"], "time_unit: '3um' is not a time"),
    ],
)
def test_a_bad_target_is_one_line_and_writes_nothing(tmp_path, capsys, extra, message):
    out = tmp_path / "calib"
    code, err = one_line(capsys, ["calibrate", *extra, "--sweep", "grid", "--out", str(out)])
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith(f"activetissue: error: {message}"), err[0]
    assert not out.exists()


def test_help_lists_every_target_with_its_default_and_unit(capsys):
    class Keys:  # the targets first, then how they are matched
        @staticmethod
        def field_names():
            return (*CalibrationTargets.field_names(), *CalibrationOptions.field_names())

        @staticmethod
        def help_rows():
            return [*CalibrationTargets.help_rows(), *CalibrationOptions.help_rows()]

    text = check_set_keys_help(capsys, "calibrate", Keys)
    flat = " ".join(text.split("--set keys", 1)[1].split())
    for unit in ("µm", "µm²/min", "min", "s"):
        assert f", {unit}" in flat, unit  # each unset quantity states its unit
    assert "phi_error=0.1 " in flat
