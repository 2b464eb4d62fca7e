"""Parallel-plate compression: the tissue surface tensiometer, simulated and measured."""

from activetissue.assays.compression.run import *  # noqa: F403
