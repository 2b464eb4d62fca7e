"""Benchmark and validation of `activetissue track` on rendered movies.

Speed (default): render a movie of nuclei filling a 512 × 512 × 60 stack (0.86 × 0.86 × 4 µm
voxels: an ellipsoidal aggregate of jittered, caged nuclei 14 µm apart), then time
``track_movie`` on it (detection with ``--workers`` processes, linking, output) and score
the result against the truth. The target is 100 frames in under 10 minutes on 2 cores;
``--frames 20`` measures a shorter movie and projects to 100 frames (detection costs the
same per frame; linking was measured to grow linearly with the number of frames).

    python bench/track.py                       # 100 frames, 512 x 512 x 60, 2 workers
    python bench/track.py --frames 20 --workers 2
    python bench/track.py --table               # detection vs SNR and z-voxel size
    python bench/track.py --validate            # the validation figures of the tests

``--validate`` prints the figures of the validation tests (tests/pipelines/test_track.py).
``--table`` runs the model (150 cells, ``per_cell`` reading at σ 0.70, p_t 0.04, Γ 0.04,
R = 8 µm, a frame every 2 min at τ = 78 s), renders 20 frames at each SNR and z-voxel
size, tracks them and prints the share of nuclei found within 2 µm, the share of true
links kept and the localisation error: the table in docs/tracking.md.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from activetissue.imaging import nuclei as nu
from activetissue.imaging.render import RenderSettings, fit_volume, render_stack
from activetissue.io.movie import write_movie
from activetissue.pipelines.track import track_movie

VOXEL = (0.86, 0.86, 4.0)
DIAMETER = (8.0, 8.0, 12.0)


def caged_aggregate(
    shape_xyz: tuple[int, int, int], frames: int, seed: int, spacing: float = 14.0
) -> np.ndarray:
    """Nuclei on a jittered FCC lattice inside an ellipsoid filling the stack, caged.

    Each nucleus rattles around its site (an Ornstein-Uhlenbeck walk, 1.3 µm per axis);
    positions (frames, N, 3) in µm in the stack's coordinates.
    """
    rng = np.random.default_rng(seed)
    extent = (np.array(shape_xyz) - 1) * np.array(VOXEL)
    a = spacing * np.sqrt(2.0)  # FCC cube edge for nearest neighbours ``spacing`` apart
    n = np.ceil(extent / a).astype(int) + 1
    cells = np.stack(np.meshgrid(*[np.arange(k) for k in n], indexing="ij"), -1).reshape(-1, 3)
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    sites = ((cells[:, None, :] + basis[None]) * a).reshape(-1, 3)
    centre = 0.5 * extent
    semi = 0.5 * extent - np.array([8.0, 8.0, 10.0])
    sites = sites[np.sum(((sites - centre) / semi) ** 2, axis=1) <= 1.0]
    sites = sites + rng.uniform(-1.0, 1.0, size=sites.shape)
    u = np.zeros_like(sites)
    out = np.empty((frames, len(sites), 3))
    for k in range(frames):
        u = 0.8 * u + rng.normal(0.0, 0.8, size=u.shape)
        out[k] = sites + u
    return out


def speed(args: argparse.Namespace) -> None:
    shape_xyz = tuple(int(s) for s in args.shape.split(","))
    shape_zyx = (shape_xyz[2], shape_xyz[1], shape_xyz[0])
    pos = caged_aggregate(shape_xyz, args.frames, seed=1)
    settings = RenderSettings(voxel_size=VOXEL, snr=args.snr)
    with tempfile.TemporaryDirectory(dir=args.tmp) as tmp:
        movie = Path(tmp) / "bench.tif"
        t0 = time.perf_counter()
        from activetissue.imaging.render import iter_render

        write_movie(
            movie,
            iter_render(pos, shape_zyx, settings, seed=1),
            voxel_size=VOXEL,
            frame_interval=2.0,
            shape=(args.frames, *shape_zyx),
        )
        t_render = time.perf_counter() - t0
        t0 = time.perf_counter()
        record = track_movie(
            movie, Path(tmp) / "out", diameter=DIAMETER, workers=args.workers, quiet=args.quiet
        )
        t_track = time.perf_counter() - t0
        tracks = pd.read_parquet(Path(tmp) / "out" / "tracks.parquet")
        size_gb = movie.stat().st_size / 1e9
    # Linking alone, timed again on the tracked detections (it is a share of t_track).
    t0 = time.perf_counter()
    nu.link_nuclei(tracks.drop(columns="particle"), search_range=8.0)
    t_link = time.perf_counter() - t0
    truth = pd.DataFrame(
        {
            "particle": np.tile(np.arange(pos.shape[1]), args.frames),
            "frame": np.repeat(np.arange(args.frames), pos.shape[1]),
            "x": pos[:, :, 0].ravel(),
            "y": pos[:, :, 1].ravel(),
            "z": pos[:, :, 2].ravel(),
        }
    )
    score, matches = nu.match_detections(truth, tracks, 2.0)
    per_frame = (t_track - t_link) / args.frames
    projected = per_frame * 100 + t_link * 100 / args.frames
    load = os.getloadavg()
    print(
        f"movie: {args.frames} frames of {shape_xyz[0]} x {shape_xyz[1]} x {shape_xyz[2]} "
        f"voxels ({size_gb:.2f} GB), {pos.shape[1]} nuclei, SNR {args.snr:g}"
    )
    print(f"render + write: {t_render:.1f} s")
    print(
        f"track_movie, {args.workers} worker(s): {t_track:.1f} s = "
        f"{per_frame:.2f} s per frame for reading, detection and filters + {t_link:.1f} s "
        f"linking (timed alone) + output"
    )
    if args.frames != 100:
        print(f"projected to 100 frames: {projected / 60:.1f} min (target < 10 min on 2 cores)")
    else:
        print(f"100 frames: {t_track / 60:.1f} min (target < 10 min on 2 cores)")
    print(
        f"found {score.recall:.2%} of the nuclei within 2 um (precision {score.precision:.2%}), "
        f"kept {nu.link_recovery(matches):.2%} of the true links; "
        f"{record['linking']['statistics']['n_tracks']} tracks"
    )
    print(f"load average during the run: {load[0]:.1f} (1 min) on {os.cpu_count()} cores")


def simulate(frames: int, seed: int = 1) -> np.ndarray:
    """The tests' truth: 150 cells, per_cell at the ectoderm calibration, µm, every 2 min."""
    from activetissue.assays.droplet import prepare_droplet
    from activetissue.model.integrator import Engine
    from activetissue.model.parameters import ModelParameters
    from activetissue.sweep.observables import limit_threads

    with limit_threads(1):
        tissue, _ = prepare_droplet(150, seed=3, max_rounding_time=10.0)
        params = ModelParameters(
            adhesion=0.04, active_force=0.70, persistence_time=0.04, active_scope="per_cell"
        )
        sim = Engine(tissue, params, dt=0.01, seed=seed)
        sim.advance(3000)
        pos = [sim.positions.copy()]
        for _ in range(frames - 1):
            sim.advance(154)
            pos.append(sim.positions.copy())
    return np.array(pos) * 8.0


def validate(args: argparse.Namespace) -> None:
    """The validation of tests/pipelines/test_track.py, with its figures printed."""
    from activetissue.pipelines.analyze import analyze_path
    from activetissue.pipelines.render import render_trajectory

    cases = [
        ("60 frames, SNR 10 (default suite)", 60, 1, {}),
        ("150 frames, SNR 10 (slow test)", 150, 2, {}),
        (
            "150 frames, SNR 5, bleaching 0.2 %/frame, attenuation length 200 um",
            150,
            2,
            {"snr": 5.0, "bleaching": 0.002, "attenuation_length": 200.0},
        ),
    ]
    for name, frames, seed, extra in cases:
        pos = simulate(frames, seed) / 8.0
        with tempfile.TemporaryDirectory(dir=args.tmp) as tmp:
            d = Path(tmp)
            from activetissue.io.trajectory import TrajectoryWriter, make_frame

            with TrajectoryWriter(d / "t.gsd") as w:
                for k, p in enumerate(pos):
                    w.append(make_frame(p, np.ones(len(p)), step=154 * k, time=1.54 * k))
            render_trajectory(d / "t.gsd", d / "m.tif", seed=seed, **extra)
            rec = track_movie(d / "m.tif", d / "out", diameter=DIAMETER)
            truth = pd.read_parquet(d / "m.truth.parquet")
            tracks = pd.read_parquet(d / "out" / "tracks.parquet")
            score, matches = nu.match_detections(truth, tracks, 2.0)
            dyn = {}
            for label, path in (
                ("truth", d / "m.truth.parquet"),
                ("tracks", d / "out" / "tracks.parquet"),
            ):
                summary = analyze_path(
                    path,
                    d / label,
                    frame_interval="2min",
                    length_unit="um",
                    radius="8um",
                    skip=0,
                    max_lag=frames // 2,
                    n_bootstrap=0,
                )
                dyn[label] = (summary["D"]["value"], summary["t_c"]["value"])
        (d_t, tc_t), (d_k, tc_k) = dyn["truth"], dyn["tracks"]
        st = rec["linking"]["statistics"]
        print(
            f"{name}: found {score.recall:.2%} within 2 um (precision {score.precision:.2%}, "
            f"rms error x,y,z {', '.join(f'{e:.2f}' for e in score.rms_error)} um); "
            f"links kept {nu.link_recovery(matches):.2%}; {st['n_tracks']} tracks for "
            f"{truth['particle'].nunique()} cells, {st['gaps_filled']} gaps filled; "
            f"D {d_k:.3g} vs {d_t:.3g} um^2/min ({d_k / d_t - 1:+.1%}); "
            f"t_c {tc_k:g} vs {tc_t:g} min ({tc_k / tc_t - 1:+.1%}); minmass "
            f"{rec['detection']['minmass']['method']}",
            flush=True,
        )


def table(args: argparse.Namespace) -> None:
    frames = 20
    pos_um = simulate(frames)
    rows = []
    for vz in (2.0, 4.0, 6.0):
        for snr in (20.0, 10.0, 5.0, 3.0, 2.0):
            vox = (0.86, 0.86, vz)
            dz = max(12.0, 3 * vz)  # the z diameter must span 3 voxels
            shifted, shape, _ = fit_volume(pos_um, vox, margin=0.5 * dz + vz)
            stack = render_stack(shifted, shape, RenderSettings(voxel_size=vox, snr=snr), seed=1)
            with tempfile.TemporaryDirectory(dir=args.tmp) as tmp:
                movie = Path(tmp) / "m.tif"
                write_movie(movie, stack, voxel_size=vox, frame_interval=2.0)
                track_movie(movie, Path(tmp) / "out", diameter=(8.0, 8.0, dz))
                tracks = pd.read_parquet(Path(tmp) / "out" / "tracks.parquet")
            truth = pd.DataFrame(
                {
                    "particle": np.tile(np.arange(shifted.shape[1]), frames),
                    "frame": np.repeat(np.arange(frames), shifted.shape[1]),
                    "x": shifted[:, :, 0].ravel(),
                    "y": shifted[:, :, 1].ravel(),
                    "z": shifted[:, :, 2].ravel(),
                }
            )
            score, matches = nu.match_detections(truth, tracks, 2.0)
            rows.append(
                {
                    "z voxel (um)": vz,
                    "SNR": snr,
                    "found within 2 um": f"{score.recall:.1%}",
                    "precision": f"{score.precision:.1%}",
                    "links kept": f"{nu.link_recovery(matches):.1%}",
                    "rms error x (um)": f"{score.rms_error[0]:.2f}",
                    "rms error z (um)": f"{score.rms_error[2]:.2f}",
                }
            )
            print(rows[-1], flush=True)
    cols = list(rows[0])
    print("| " + " | ".join(cols) + " |")
    print("|" + "---|" * len(cols))
    for r in rows:
        print(
            "| " + " | ".join(f"{r[c]:g}" if isinstance(r[c], float) else r[c] for c in cols) + " |"
        )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--frames", type=int, default=100, help="movie length (100)")
    p.add_argument("--shape", default="512,512,60", help="stack X,Y,Z in voxels")
    p.add_argument("--workers", type=int, default=2, help="detection processes (2)")
    p.add_argument("--snr", type=float, default=10.0, help="rendering SNR (10)")
    p.add_argument("--tmp", default=None, help="folder for the temporary movie")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--table", action="store_true", help="detection vs SNR and z voxel")
    p.add_argument("--validate", action="store_true", help="the tests' validation figures")
    args = p.parse_args()
    if args.table:
        table(args)
    elif args.validate:
        validate(args)
    else:
        speed(args)


if __name__ == "__main__":
    main()
