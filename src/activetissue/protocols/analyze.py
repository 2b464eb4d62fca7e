"""Moved to :mod:`activetissue.pipelines.analyze`."""

from activetissue.protocols import moved

moved(__name__, "activetissue.pipelines.analyze")
