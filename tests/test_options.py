"""The options base: typed fields with units, validated, read from --set and from a record."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import pytest

from activetissue import _checks
from activetissue.errors import UserError
from activetissue.options import Options, model_unit, option, parse_override


@dataclasses.dataclass(frozen=True)
class HoldOptions(Options):
    hold_time: float = option(
        500.0, unit="τ", help="Time the plates are held.", check=_checks.positive
    )
    strain: float = option(
        0.1,
        help="Fraction of the z-radius.",
        check=lambda n, v: _checks.number(n, v, minimum=0, strict=True, maximum=0.9),
    )
    closing: str = option(
        "both", help="Which plates move.", check=lambda n, v: _checks.choice(n, v, ("both", "top"))
    )
    sectors: int = option(
        8, help="Sectors of the profile.", check=lambda n, v: _checks.integer(n, v, minimum=1)
    )
    window: tuple[float, float] = option((0.0, 1.0), unit="τ", help="A window.")

    def check_together(self) -> None:
        if self.window[0] >= self.window[1]:
            raise UserError(f"window: start {self.window[0]} is not before end {self.window[1]}")


def test_defaults_validate_and_numbers_are_normalised() -> None:
    o = HoldOptions(hold_time=300).validate()
    assert o.hold_time == 300.0 and isinstance(o.hold_time, float)  # int in, float out
    assert HoldOptions().validate() == HoldOptions()


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"hold_time": -1.0}, "hold_time"),
        ({"strain": 0.0}, "strain"),
        ({"closing": "side"}, "closing"),
        ({"sectors": 2.5}, "sectors"),
        ({"window": (2.0, 1.0)}, "window"),
    ],
)
def test_a_bad_value_is_a_one_line_error_naming_its_field(changes, message) -> None:
    with pytest.raises(UserError) as err:
        HoldOptions(**changes).validate()
    assert str(err.value).startswith(message) and "\n" not in str(err.value)


def test_overrides_read_toml_text_or_a_mapping() -> None:
    o = HoldOptions.from_overrides(["hold_time=3000", "closing=top", "window=[0.5, 2]"])
    assert (o.hold_time, o.closing, o.window) == (3000.0, "top", (0.5, 2))
    assert HoldOptions.from_overrides({"strain": 0.2}, base=o).hold_time == 3000.0
    with pytest.raises(UserError, match=r"^--set hold: unknown key \(one of hold_time, "):
        HoldOptions.from_overrides(["hold=1"])
    with pytest.raises(UserError, match="hold_time"):
        HoldOptions.from_overrides({"hold_time": "long"})
    with pytest.raises(UserError, match="expected key=value"):
        parse_override("hold_time")


def test_a_record_reads_back_as_the_same_object() -> None:
    o = HoldOptions.from_overrides({"hold_time": 42.0, "window": (1.0, 3.0)})
    record = o.to_dict()
    assert record["window"] == [1.0, 3.0] and list(record) == list(HoldOptions.field_names())
    assert HoldOptions.from_dict(record) == o  # lists come back as tuples
    with pytest.raises(UserError, match=r"^later: unknown option"):
        HoldOptions.from_dict({**record, "later": 1})
    assert HoldOptions.from_dict({**record, "later": 1}, strict=False) == o
    assert HoldOptions.from_dict({}) == HoldOptions()


def test_help_rows_carry_default_unit_and_text() -> None:
    rows = {name: (default, unit, text) for name, default, unit, text in HoldOptions.help_rows()}
    assert rows["hold_time"] == (500.0, "τ", "Time the plates are held.")
    assert rows["sectors"][1] == ""


def test_the_cli_lists_every_field_and_routes_model_keys() -> None:
    from activetissue.cli._common import options_help, read_settings

    text = options_help(HoldOptions)
    for line in ("hold_time=500 τ", "strain=0.1", "closing=both", "window=[0,1]"):
        assert line in text
    assert "model.KEY=VALUE" in text
    opts, model = read_settings(HoldOptions, ["hold_time=10", "model.adhesion=0.1"], model=True)
    assert opts.hold_time == 10.0 and model == {"adhesion": 0.1}
    with pytest.raises(
        UserError, match=r"--set nope: unknown key \(model\.KEY or one of hold_time"
    ):
        read_settings(HoldOptions, ["nope=1"], model=True)


def test_a_key_given_twice_is_refused_whichever_way() -> None:
    # one rule for every command: by its flag and by --set, or twice by --set
    from activetissue.cli._common import read_settings

    with pytest.raises(UserError, match="--set hold_time: also given as --hold; give it once"):
        read_settings(HoldOptions, ["hold_time=10"], {"hold_time": 20.0}, {"hold_time": "--hold"})
    with pytest.raises(UserError, match="--set strain: given twice; give it once"):
        read_settings(HoldOptions, ["strain=0.1", "strain=0.2"])
    with pytest.raises(UserError, match=r"--set model\.adhesion: given twice"):
        read_settings(HoldOptions, ["model.adhesion=0.1", "model.adhesion=0.2"], model=True)
    # a flag not given (None) leaves --set free; without model=True a model key is unknown
    opts, _ = read_settings(HoldOptions, ["hold_time=10"], {"hold_time": None})
    assert opts.hold_time == 10.0
    with pytest.raises(UserError, match=r"--set model\.adhesion: unknown key"):
        read_settings(HoldOptions, ["model.adhesion=0.1"])


def test_the_model_block_is_left_out_where_no_model_runs() -> None:
    from activetissue.cli._common import options_help

    text = options_help(HoldOptions, model_keys=False)
    assert "hold_time=500 τ" in text and "model." not in text


def test_a_call_naming_an_unknown_keyword_is_a_type_error() -> None:
    o = HoldOptions.from_keywords({"hold_time": 7}, caller="hold")
    assert o.hold_time == 7.0
    assert HoldOptions.from_keywords({}, o, caller="hold") == o
    with pytest.raises(TypeError, match=r"^hold\(\) got an unexpected keyword argument 'hold'"):
        HoldOptions.from_keywords({"hold": 7}, caller="hold")
    with pytest.raises(TypeError, match="options must be HoldOptions"):
        HoldOptions.from_keywords({}, {"hold_time": 7}, caller="hold")
    with pytest.raises(UserError, match=r"^hold: unknown option \(one of hold_time"):
        HoldOptions.from_overrides({"hold": 7})  # a mapping is no --set text


@dataclasses.dataclass(frozen=True)
class TableOptions(Options):
    length_unit_um: float | None = model_unit("µm")
    limits: Mapping = option(None, help="A table of limits.")


def test_tables_round_trip_and_model_units_are_optional_positives() -> None:
    o = TableOptions.from_overrides({"limits": {"range": [1, 2]}})
    assert o.limits == {"range": (1, 2)} and o.to_dict()["limits"] == {"range": [1, 2]}
    assert TableOptions.from_dict(o.to_dict()) == o
    assert TableOptions.from_overrides({"length_unit_um": 8}).length_unit_um == 8.0
    with pytest.raises(UserError, match=r"^length_unit_um: 0 must be > 0"):
        TableOptions.from_overrides({"length_unit_um": 0})


@pytest.mark.parametrize(
    ("check", "value", "expected"),
    [
        (_checks.flag, True, True),
        (_checks.flag, 0, False),
        (_checks.flag, "no", UserError),
        (_checks.flag, 2, UserError),
        (_checks.whole(1), "10", 10),
        (_checks.whole(1), 0, UserError),
        (_checks.whole(0), 2.0, UserError),
        (_checks.optional(_checks.positive), None, None),
        (_checks.optional(_checks.positive), -1, UserError),
        (_checks.one_of(("a", "b")), "b", "b"),
        (_checks.one_of(("a", "b")), "c", UserError),
        (_checks.non_negative, 0, 0.0),
    ],
)
def test_the_field_checks(check, value, expected) -> None:
    import numpy as np

    if expected is UserError:
        with pytest.raises(UserError, match=r"^f: "):
            check("f", value)
    else:
        assert check("f", value) == expected
    assert _checks.integer("f", np.int64(3)) == 3  # numpy's integers are integers


def test_a_record_that_todays_checks_refuse_still_reads(caplog) -> None:
    good = HoldOptions.from_overrides({"hold_time": 30})
    assert HoldOptions.from_record({**good.to_dict(), "later": 1}) == good
    old = {"hold_time": 30, "closing": "sideways", "sectors": 4, "window": [2, 1]}
    with caplog.at_level("WARNING"):
        o = HoldOptions.from_record(old)
    # the refused value takes its default; the others are kept, not judged together
    assert (o.hold_time, o.closing, o.sectors, o.window) == (30.0, "both", 4, (2, 1))
    assert "closing = 'sideways' is read as the default 'both'" in caplog.text


@pytest.mark.parametrize(
    "module",
    [
        "activetissue.analysis.glassy_options",
        "activetissue.pipelines.analysis_options",
        "activetissue.assays.registry",
        "activetissue.assays.droplet.options",
        "activetissue.assays.run.options",
        "activetissue.assays.tension.options",
    ],
)
def test_a_light_module_imports_no_numerical_library(module: str) -> None:
    # what --help reads: the options, their defaults and the assays' descriptions
    import subprocess
    import sys

    code = (
        f"import sys, importlib; importlib.import_module({module!r}); "
        "print(sorted(m for m in ('numpy', 'pandas', 'scipy', 'numba') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
