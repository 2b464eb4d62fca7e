"""Moved to :mod:`activetissue.reproduce.demo`."""

from activetissue.protocols import moved

moved(__name__, "activetissue.reproduce.demo")
