"""Moved to :mod:`activetissue.assays.tension`."""

from activetissue.protocols import moved

moved(__name__, "activetissue.assays.tension")
