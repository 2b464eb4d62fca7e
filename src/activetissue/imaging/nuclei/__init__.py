"""Nuclei in 3D stacks: detection (Crocker–Grier, via trackpy), filters, linking, and scores.

Pure functions on arrays and DataFrames; nothing here reads or writes files.

Detection (:func:`locate_frame`)
    trackpy's 3D ``locate`` on one stack (Z, Y, X) with the feature diameter and separation
    given in µm and converted per axis into voxels (odd sizes for the diameter, so the
    anisotropic voxels of a confocal stack are handled), then its sub-voxel refinement: the
    centroid of the band-passed image within the feature's ellipsoid, iterated until it
    moves less than half a voxel (trackpy's ``refine_com``). The band-pass clip level is set
    from a robust estimate of the frame's noise (3 standard deviations of band-passed noise),
    which discards most noise maxima before the (costly) refinement. Positions are returned
    in µm with voxel (0, 0, 0) centred at the origin.

Filters
    * :func:`edge_filter`: features closer to a face of the stack than their radius are cut
      by it (their centroid is biased) and dropped;
    * :func:`aggregate_mask` / :func:`inside_mask`: features outside the aggregate (a mask
      from the Gaussian-smoothed image, Otsu threshold, grown by one feature radius, holes
      filled, small components dropped) are debris or loose cells and dropped;
    * :func:`choose_minmass`: the smallest integrated brightness of a nucleus, chosen from
      the distribution of candidate masses over the movie (Otsu's threshold on log mass
      where that distribution is bimodal, else 4 robust standard deviations below the
      median log mass).

Linking (:func:`link_nuclei`)
    trackpy's ``link`` on positions in µm with a memory for missed frames and an adaptive
    search range where the subnetworks are too crowded; :class:`LinkingStats` counts tracks,
    lengths, gaps filled and the links left unmade (ambiguous or cut by the adaptive search).

Scores against a known truth (:func:`match_detections`, :func:`link_recovery`), used to
validate the chain on movies rendered by :mod:`activetissue.imaging.render`.

The parts live in :mod:`.detection` (geometry, one frame), :mod:`.filters` (edges,
aggregate, minmass), :mod:`.linking` and :mod:`.scores`; every public name is importable
from here.
"""

from __future__ import annotations

from activetissue.imaging.nuclei.detection import (
    COARSE_AXIS_VOXELS,
    MIN_DIAMETER_VOXELS,
    OUTPUT_COLUMNS,
    POS,
    FeatureGeometry,
    bandpass_noise_factor,
    check_frame,
    feature_geometry,
    locate_frame,
    noise_sigma,
    odd_voxels,
    refine_gaussian,
)
from activetissue.imaging.nuclei.filters import (
    SEPARABILITY_BIMODAL,
    AggregateMask,
    MinmassChoice,
    aggregate_mask,
    choose_minmass,
    edge_filter,
    inside_mask,
)
from activetissue.imaging.nuclei.linking import (
    LinkingStats,
    link_nuclei,
    linking_statistics,
)
from activetissue.imaging.nuclei.scores import (
    DetectionScore,
    link_recovery,
    match_detections,
)

__all__ = [
    "COARSE_AXIS_VOXELS",
    "MIN_DIAMETER_VOXELS",
    "OUTPUT_COLUMNS",
    "POS",
    "SEPARABILITY_BIMODAL",
    "AggregateMask",
    "DetectionScore",
    "FeatureGeometry",
    "LinkingStats",
    "MinmassChoice",
    "aggregate_mask",
    "bandpass_noise_factor",
    "check_frame",
    "choose_minmass",
    "edge_filter",
    "feature_geometry",
    "inside_mask",
    "link_nuclei",
    "link_recovery",
    "linking_statistics",
    "locate_frame",
    "match_detections",
    "noise_sigma",
    "odd_voxels",
    "refine_gaussian",
]
