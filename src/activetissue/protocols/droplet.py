"""Moved to :mod:`activetissue.assays.droplet`."""

from activetissue.protocols import moved

moved(__name__, "activetissue.assays.droplet")
