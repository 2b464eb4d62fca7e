"""Moved to :mod:`activetissue.assays.fusion`."""

from activetissue.protocols import moved

moved(__name__, "activetissue.assays.fusion")
