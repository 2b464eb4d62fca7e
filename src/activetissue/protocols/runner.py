"""Moved to :mod:`activetissue.simulation`."""

from activetissue.protocols import moved

moved(__name__, "activetissue.simulation")
