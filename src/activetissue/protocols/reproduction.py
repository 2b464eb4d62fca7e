"""Moved to :mod:`activetissue.reproduce.readings`."""

from activetissue.protocols import moved

moved(__name__, "activetissue.reproduce.readings")
