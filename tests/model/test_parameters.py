"""Model parameters: a persistence time that deterministic renewal rounds is said so."""

import logging

import pytest

from activetissue.model import parameters
from activetissue.model.parameters import ModelParameters


@pytest.mark.rounds_persistence
def test_a_rounded_persistence_time_is_warned_once_with_the_window_used(caplog):
    caplog.set_level(logging.WARNING, logger=parameters.__name__)
    ModelParameters(persistence_time=0.015).validate(0.01)
    ModelParameters(persistence_time=0.015).validate(0.01)  # the same value: once
    (record,) = caplog.records
    message = record.getMessage()
    assert "model.persistence_time: 0.015 τ" in message
    assert "2 steps, a window of 0.02 τ" in message
    caplog.clear()
    ModelParameters(persistence_time=0.044).validate(0.01)
    assert "4 steps, a window of 0.04 τ" in caplog.records[0].getMessage()


def test_whole_windows_and_poisson_renewal_say_nothing(caplog):
    caplog.set_level(logging.WARNING, logger=parameters.__name__)
    for p_t in (0.01, 0.04, 0.07, 0.1, 0.3, 1.0):
        ModelParameters(persistence_time=p_t).validate(0.01)
    ModelParameters(persistence_time=0.015, renewal="poisson").validate(0.01)
    ModelParameters(persistence_time=0.05).validate(0.025)
    assert caplog.records == []


def test_the_parameters_are_options_with_the_model_s_names():
    from activetissue.errors import UserError
    from activetissue.options import Options

    assert issubclass(ModelParameters, Options) and ModelParameters.key_prefix == "model."
    # what every summary, checkpoint and trajectory records: the same keys, in this order
    assert list(ModelParameters().to_dict()) == [
        "adhesion", "active_force", "persistence_time", "active_scope", "ring_point",
        "contact_law", "xi_normalization", "renewal", "boundary", "box_length", "max_overlap",
        "max_step_displacement", "skin",
    ]  # fmt: skip
    rows = {name: (default, unit) for name, default, unit, _ in ModelParameters.help_rows()}
    assert rows["persistence_time"] == (ModelParameters().persistence_time, "τ")
    with pytest.raises(UserError, match=r"^model\.sigma: unknown key \(preset or one of adh"):
        ModelParameters.from_dict({"sigma": 1.0})
    with pytest.raises(UserError, match=r"^model\.adhesion: expected a number, got 'x'$"):
        ModelParameters.from_dict({"adhesion": "x"})
    with pytest.raises(UserError, match=r"^model\.skin: 0 out of range \(must be > 0\.0\)$"):
        ModelParameters(skin=0).validate(0.01)
    with pytest.raises(UserError, match=r"^model\.persistence_time: 0\.001 is shorter than dt"):
        ModelParameters(persistence_time=0.001).validate(0.01)
    with pytest.raises(UserError, match=r"^model\.box_length: required for a periodic"):
        ModelParameters(boundary="periodic").validate()
    assert ModelParameters.from_dict({"adhesion": 1}).adhesion == 1.0  # read as a float
    assert ModelParameters.from_dict({"sigma": 1.0}, strict=False) == ModelParameters()


def test_a_checked_copy_keeps_the_preset_it_was_named_by():
    named = ModelParameters.from_dict({"preset": "mesendoderm"})
    # an integer where a float is held: validate returns a normalised copy
    given = ModelParameters(**{**named.to_dict(), "max_step_displacement": 2})
    object.__setattr__(given, "_preset", "mesendoderm")
    checked = given.validate(0.01)
    assert checked is not given and checked.max_step_displacement == 2.0
    assert checked.preset() == "mesendoderm" and checked == given
