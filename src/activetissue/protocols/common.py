"""Moved to :mod:`activetissue.assays.common`."""

from activetissue.protocols import moved

moved(__name__, "activetissue.assays.common")
