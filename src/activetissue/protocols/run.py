"""Moved to :mod:`activetissue.assays.run`."""

from activetissue.protocols import moved

moved(__name__, "activetissue.assays.run")
