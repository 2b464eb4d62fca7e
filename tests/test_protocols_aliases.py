"""The old ``activetissue.protocols.*`` paths still import, as the new modules, and warn."""

from __future__ import annotations

import importlib
import sys
import warnings

import pytest

MOVED = {
    "runner": "activetissue.simulation",
    "common": "activetissue.assays.common",
    "droplet": "activetissue.assays.droplet",
    "run": "activetissue.assays.run",
    "compression": "activetissue.assays.compression",
    "fusion": "activetissue.assays.fusion",
    "tension": "activetissue.assays.tension",
    "analyze": "activetissue.pipelines.analyze",
    "demo": "activetissue.reproduce.demo",
    "reproduction": "activetissue.reproduce.readings",
}


@pytest.mark.parametrize(("old", "new"), sorted(MOVED.items()))
def test_an_old_path_is_the_new_module_and_warns(old: str, new: str) -> None:
    name = f"activetissue.protocols.{old}"
    sys.modules.pop(name, None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        module = importlib.import_module(name)
    assert module is importlib.import_module(new)
    assert any(w.category is DeprecationWarning and new in str(w.message) for w in caught)


def test_the_imaging_path_keeps_its_names() -> None:
    sys.modules.pop("activetissue.protocols.imaging", None)
    with pytest.warns(DeprecationWarning, match="pipelines"):
        old = importlib.import_module("activetissue.protocols.imaging")
    from activetissue.pipelines.render import render_trajectory
    from activetissue.pipelines.track import track_movie

    assert old.track_movie is track_movie and old.render_trajectory is render_trajectory


def test_nothing_in_the_package_uses_an_old_path() -> None:
    from pathlib import Path

    src = Path(importlib.import_module("activetissue").__file__).parent
    users = [
        str(p.relative_to(src))
        for p in src.rglob("*.py")
        if "protocols" not in p.parts and "activetissue.protocols" in p.read_text("utf-8")
    ]
    assert users == []
