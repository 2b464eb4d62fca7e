"""Moved to :mod:`activetissue.assays.compression`."""

from activetissue.protocols import moved

moved(__name__, "activetissue.assays.compression")
