"""TrackMate XML exports: spots, tracks (edges between spots), units and frame interval.

Units come from ``<Model spatialunits timeunits>``, the frame interval from
``<Settings><ImageData timeinterval>`` (or the spots' times). A track that splits or merges
is cut into its unbranched segments, each a track. The table checks and repairs of
:mod:`activetissue.io.tracks` apply unchanged.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd

from activetissue.errors import UserError


class TrackMateXML(NamedTuple):
    """The spots of a TrackMate XML export, cut into unbranched tracks.

    Attributes
    ----------
    table : DataFrame
        One row per spot: TRACK_ID, FRAME, POSITION_X, POSITION_Y, POSITION_Z (file units).
    spot_ids : ndarray
        The spot ID of each row (for messages that name a spot).
    spot_times : ndarray
        POSITION_T of each row (NaN where absent).
    notes : list of str
        Spots ignored, tracks filtered or cut, one line each.
    spatial_units : str or None
        The file's ``<Model spatialunits>`` as written.
    time_units : str or None
        The file's ``<Model timeunits>`` as written.
    time_interval : float or None
        ``<ImageData timeinterval>`` when positive.
    """

    table: pd.DataFrame
    spot_ids: np.ndarray
    spot_times: np.ndarray
    notes: list[str]
    spatial_units: str | None
    time_units: str | None
    time_interval: float | None


def parse_trackmate_xml(path: Path) -> TrackMateXML:
    """Parse a TrackMate XML export (``<Model>`` with ``<AllSpots>``, ``<AllTracks>``)."""
    spots: dict[int, tuple[int, float, float, float, float]] = {}
    tracks: dict[str, list[tuple[int, int]]] = {}
    filtered: set[str] | None = None
    model_attrs: dict[str, str] = {}
    image_attrs: dict[str, str] = {}
    current: str | None = None
    try:
        for event, elem in ET.iterparse(path, events=("start", "end")):
            tag = elem.tag
            if event == "start":
                if tag == "Model":
                    model_attrs = dict(elem.attrib)
                elif tag == "Track":
                    current = elem.get("TRACK_ID") or elem.get("name") or str(len(tracks))
                    tracks[current] = []
                elif tag == "FilteredTracks":
                    filtered = set()
                continue
            if tag == "Spot":
                spots[_xml_int(elem, "ID", path)] = (
                    _xml_int(elem, "FRAME", path),
                    _xml_float(elem, "POSITION_X", path),
                    _xml_float(elem, "POSITION_Y", path),
                    _xml_float(elem, "POSITION_Z", path, default=0.0),
                    _xml_float(elem, "POSITION_T", path, default=math.nan),
                )
                elem.clear()
            elif tag == "Edge" and current is not None:
                tracks[current].append(
                    (_xml_int(elem, "SPOT_SOURCE_ID", path), _xml_int(elem, "SPOT_TARGET_ID", path))
                )
                elem.clear()
            elif tag == "Track":
                current = None
            elif tag == "TrackID" and filtered is not None:
                filtered.add(str(elem.get("TRACK_ID")))
            elif tag == "ImageData":
                image_attrs = dict(elem.attrib)
    except ET.ParseError as exc:
        raise UserError(f"{path}: not a readable XML file ({exc})") from None
    if not model_attrs:
        raise UserError(f"{path}: no <Model> element (not a TrackMate XML export)")
    if not tracks:
        raise UserError(f"{path}: no <Track> in <AllTracks>")

    notes: list[str] = []
    linked = {s for edges in tracks.values() for edge in edges for s in edge}
    if len(linked) < len(spots):
        notes.append(f"ignored {len(spots) - len(linked)} spots that belong to no track")
    if filtered is not None and len(filtered) < len(tracks):
        notes.append(f"kept the {len(filtered)} filtered tracks of {len(tracks)}")
        tracks = {k: v for k, v in tracks.items() if k in filtered}
    rows: list[tuple[str, int]] = []
    n_branched = 0
    for track_id, edges in tracks.items():
        segments = _linear_segments(edges, spots, path, track_id)
        if len(segments) > 1:
            n_branched += 1
        for k, seg in enumerate(segments):
            label = track_id if len(segments) == 1 else f"{track_id}.{k}"
            rows.extend((label, s) for s in seg)
    if n_branched:
        notes.append(f"cut {n_branched} tracks that split or merge into unbranched segments")
    spot_ids = np.array([s for _, s in rows], dtype=np.int64)
    data = np.array([spots[s] for s in spot_ids], dtype=np.float64).reshape(-1, 5)
    table = pd.DataFrame(
        {
            "TRACK_ID": [label for label, _ in rows],
            "FRAME": data[:, 0],
            "POSITION_X": data[:, 1],
            "POSITION_Y": data[:, 2],
            "POSITION_Z": data[:, 3],
        }
    )
    interval = None
    if "timeinterval" in image_attrs:
        try:
            interval = float(image_attrs["timeinterval"])
        except ValueError:
            raise UserError(f"{path}: <ImageData timeinterval> is not a number") from None
        interval = interval if interval > 0 else None
    return TrackMateXML(
        table,
        spot_ids,
        data[:, 4],
        notes,
        model_attrs.get("spatialunits"),
        model_attrs.get("timeunits"),
        interval,
    )


def _linear_segments(
    edges: list[tuple[int, int]], spots: dict[int, tuple], path: Path, track_id: str
) -> list[list[int]]:
    """Cut a track's graph of spots into unbranched chains ordered in time."""
    nxt: dict[int, list[int]] = {}
    prv: dict[int, list[int]] = {}
    nodes: set[int] = set()
    for a, b in edges:
        if a not in spots or b not in spots:
            missing = a if a not in spots else b
            raise UserError(f"{path}: track {track_id}: edge to unknown spot {missing}")
        fa, fb = spots[a][0], spots[b][0]
        if fa == fb:
            raise UserError(f"{path}: track {track_id}: edge between two spots in frame {fa}")
        if fa > fb:  # orient every edge forward in time
            a, b = b, a
        nxt.setdefault(a, []).append(b)
        prv.setdefault(b, []).append(a)
        nodes.update((a, b))

    def linear(a: int, b: int) -> bool:
        return len(nxt.get(a, ())) == 1 and len(prv.get(b, ())) == 1

    segments = []
    for s in sorted(nodes, key=lambda k: spots[k][0]):
        p = prv.get(s, [])
        if len(p) == 1 and linear(p[0], s):
            continue  # s continues a chain started earlier
        chain = [s]
        while len(nxt.get(chain[-1], ())) == 1 and linear(chain[-1], nxt[chain[-1]][0]):
            chain.append(nxt[chain[-1]][0])
        segments.append(chain)
    return segments


def _xml_int(elem: ET.Element, key: str, path: Path) -> int:
    value = elem.get(key)
    try:
        return int(float(value))  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise UserError(
            f"{path}: <{elem.tag} ID={elem.get('ID')}>: attribute {key}={value!r} is not an integer"
        ) from None


def _xml_float(elem: ET.Element, key: str, path: Path, default: float | None = None) -> float:
    value = elem.get(key)
    if value is None and default is not None:
        return default
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise UserError(
            f"{path}: <{elem.tag} ID={elem.get('ID')}>: attribute {key}={value!r} is not a number"
        ) from None
