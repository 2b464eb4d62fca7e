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
