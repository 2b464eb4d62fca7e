"""Numbers that runs produced, on the pages: filled in from committed result files, checked.

A page quotes a run's number between two markers, invisible once rendered::

    D = <!-- n first-simulation.D.value x10 -->2.3 × 10⁻⁴<!-- /n --> R²/τ

``first-simulation.D.value`` is a value of ``docs/data/first-simulation.json`` (the file's
name, then the keys into it, dots between); ``x10`` how it is written (:data:`FORMATS`; a
Python format spec such as ``.2f`` also works; default ``g``). ``preset.NAME.…`` reads a
preset (``preset.ectoderm.units.time_unit_s.value``, ``activetissue.presets``) and
``derived.…`` a number computed from them (:data:`DERIVED`). A number inside code, where a
marker cannot go, is checked instead (:data:`IN_CODE`).

Each result file is made by one command, which reruns what its pages show at the sizes they
state, then writes the file and fills every page::

    python docs/hooks/page_numbers.py run                 # every file but the tests' (minutes)
    python docs/hooks/page_numbers.py run first-simulation demo
    python docs/hooks/page_numbers.py run tests           # the test suite's time
    python docs/hooks/page_numbers.py fill                # the pages, from the files as they are
    python docs/hooks/page_numbers.py check               # what is stale (exit status 1)

``tests/docs/test_page_numbers.py`` fails when a page quotes a figure its file no longer
gives, and the documentation build (this module is also an mkdocs hook) warns, which the
strict build turns into a failure. After a change that moves the numbers (a preset, the
engine, an estimator), ``run`` the files that depend on it and commit them with the pages.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "docs" / "data"
PAGES = (
    "README.md",
    "docs/index.md",
    "docs/model.md",
    "docs/tracking.md",
    "docs/tutorials/first-simulation.md",
    "docs/tutorials/your-tracks.md",
    "docs/tutorials/microscopy.md",
    "docs/tutorials/calibration.md",
    "docs/tutorials/predictions.md",
    "docs/tutorials/sweeps.md",
)
"""The pages whose markers are filled and checked (relative to the repository)."""
MARKER = re.compile(
    r"<!-- n (?P<key>[\w.-]+)(?: (?P<format>\S+))? -->(?P<text>.*?)<!-- /n -->", re.S
)
SUPERSCRIPT = str.maketrans("0123456789-", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻")


# --------------------------------------------------------------------------- formatting


def _x10(value: float, digits: int = 2) -> str:
    """2.3 × 10⁻⁴ (plain digits between 0.01 and 1000)."""
    if value == 0 or 0.01 <= abs(value) < 1000:
        return f"{value:.{digits}g}"
    exponent = math.floor(math.log10(abs(value)))
    mantissa = round(value / 10**exponent, digits - 1)
    if abs(mantissa) >= 10:
        mantissa, exponent = mantissa / 10, exponent + 1
    return f"{mantissa:.{digits - 1}f} × 10{str(exponent).translate(SUPERSCRIPT)}"


def _e(value: float, digits: int = 2) -> str:
    """2.3e-4 (no padding of the exponent)."""
    mantissa, exponent = f"{value:.{digits - 1}e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def _thousands(value: float) -> str:
    return f"{round(value):,}"


FORMATS: dict[str, Callable[[Any], str]] = {
    "x10": _x10,
    "e2": _e,
    "g2": lambda v: f"{v:.2g}",
    "g3": lambda v: f"{v:.3g}",
    "int": _thousands,
    "pct": lambda v: f"{100 * v:.2f} %",
    "pct1": lambda v: f"{100 * v:.1f} %",
    "pct0": lambda v: f"{100 * v:.0f} %",
    "signed_pct": lambda v: "0 %" if v == 0 else f"{100 * v:+.1f} %".replace("-", "−"),
    "text": str,
}
"""How a marker may write its value, beside Python's format specs."""


def _pm(q: dict[str, Any], spec: str) -> str:
    """A value and its error: "0.039 ± 0.001" (``pm``), "(2.2 ± 0.2) × 10⁻⁴" (``pm_x10``)."""
    value, error = q["value"], q.get("error")
    if value is None:
        return "not resolved"
    if error is None:
        return format_value(value, "x10" if spec == "pm_x10" else "g2")
    if spec == "pm_x10" and not 0.01 <= abs(value) < 1000:
        exponent = math.floor(math.log10(abs(value)))
        scale = 10.0**exponent
        sup = str(exponent).translate(SUPERSCRIPT)
        return f"({value / scale:.2g} ± {error / scale:.1g}) × 10{sup}"
    digits = max(0, -math.floor(math.log10(abs(error)))) if error else 0
    return f"{value:.{digits}f} ± {error:.{digits}f}"


def format_value(value: Any, spec: str | None) -> str:
    """A value as a page writes it (``spec``: a name of :data:`FORMATS` or a format spec;
    ``pm``, ``pm_x10`` for a ``{value, error}`` mapping)."""
    if isinstance(value, dict) and spec in ("pm", "pm_x10"):
        return _pm(value, spec)
    if value is None:
        return "—"
    if isinstance(value, str):
        return value
    if spec in FORMATS:
        return FORMATS[spec](value)
    return format(value, spec or "g")


# --------------------------------------------------------------------------- sources


def _presets() -> dict[str, Any]:
    try:
        from activetissue.presets import load_preset, preset_names
    except ModuleNotFoundError:  # not installed: read the source tree
        sys.path.insert(0, str(ROOT / "src"))
        from activetissue.presets import load_preset, preset_names
    return {name: load_preset(name).to_dict() for name in preset_names()}


def _tau(sources: Sources, preset: str = "ectoderm") -> float:
    return float(sources.get(f"preset.{preset}.units.time_unit_s.value"))


DERIVED: dict[str, Callable[[Sources], Any]] = {
    # 2 min of the ectoderm's τ, to 0.1 τ, and in steps of 0.01 τ (a microscope's frame)
    "frame_tau": lambda s: round(120.0 / _tau(s), 1),
    "frame_steps": lambda s: round(round(120.0 / _tau(s), 1) / 0.01),
    "frame_steps_exact": lambda s: round(120.0 / _tau(s) / 0.01),
}
"""Numbers computed from the sources (``derived.frame_steps``)."""


class Sources:
    """The values markers name: the result files, the presets, :data:`DERIVED`."""

    def __init__(self, data: Path = DATA) -> None:
        self.data = data
        self._files: dict[str, Any] = {}

    def _root(self, name: str) -> Any:
        if name not in self._files:
            if name == "preset":
                self._files[name] = _presets()
            elif name == "derived":
                self._files[name] = {k: f(self) for k, f in DERIVED.items()}
            else:
                path = self.data / f"{name}.json"
                if not path.is_file():
                    raise KeyError(f"{path.relative_to(ROOT)} does not exist")
                self._files[name] = json.loads(path.read_text(encoding="utf-8"))
        return self._files[name]

    def get(self, key: str) -> Any:
        """The value ``key`` names (``file.key.key``); KeyError naming what is missing."""
        name, _, rest = key.partition(".")
        node = self._root(name)
        for part in rest.split(".") if rest else ():
            if isinstance(node, list) and part.isdigit():
                node = node[int(part)]
            elif isinstance(node, dict) and part in node:
                node = node[part]
            else:
                raise KeyError(f"{key}: no {part!r} in {name}")
        return node


TAU = "preset.ectoderm.units.time_unit_s.value"
MICROSCOPY, CALIBRATION = "docs/tutorials/microscopy.md", "docs/tutorials/calibration.md"


def _nine_frames(steps: int) -> str:
    return str(9 * steps)


def _g(value: float) -> str:
    return f"{value:g}"


IN_CODE: tuple[tuple[str, str, str, Callable[[Any], str]], ...] = (
    # (page, pattern whose group 1 is the number, source key, the number from its value)
    (MICROSCOPY, r"output_every = (\d+)", "derived.frame_steps", str),
    (MICROSCOPY, r"(?m)^steps = (\d+)", "derived.frame_steps", _nine_frames),
    (MICROSCOPY, r"checkpoint_every = (\d+)", "derived.frame_steps", _nine_frames),
    (MICROSCOPY, r"# 9 intervals of ([\d,]+) steps", "derived.frame_steps", "{:,}".format),
    (MICROSCOPY, r"--tau ([\d.]+)s", TAU, _g),
    (CALIBRATION, r"`time_unit=([\d.]+)` \(s\)", TAU, _g),
    (CALIBRATION, r"--tissue mesendoderm --time-unit ([\d.]+)s", TAU, _g),
    ("README.md", r"--tissue mesendoderm --time-unit ([\d.]+)s", TAU, _g),
)
"""Numbers inside code blocks and inline code, where no marker can go: each must read as
its source gives it (the microscopy tutorial's run is nine frames long)."""


# --------------------------------------------------------------------------- fill, check


def _expected(sources: Sources, match: re.Match[str]) -> str:
    return format_value(sources.get(match["key"]), match["format"])


def fill_text(text: str, sources: Sources) -> str:
    """``text`` with every marker's number written from its source (a marker whose source
    is missing is left as it is: :func:`stale_numbers` reports it)."""

    def write(m: re.Match[str]) -> str:
        try:
            want = _expected(sources, m)
        except KeyError:
            return m.group(0)
        return m.group(0).replace(f"-->{m['text']}<!--", f"-->{want}<!--", 1)

    return MARKER.sub(write, text)


def _line(text: str, index: int) -> int:
    return text.count("\n", 0, index) + 1


def stale_numbers(page: str, text: str, sources: Sources) -> list[str]:
    """Where ``text`` (the page ``page``) quotes a number its source no longer gives."""
    problems = []
    for m in MARKER.finditer(text):
        try:
            want = _expected(sources, m)
        except KeyError as exc:
            problems.append(f"{page}:{_line(text, m.start())}: {exc.args[0]}")
            continue
        if m["text"] != want:
            problems.append(
                f"{page}:{_line(text, m.start())}: {m['key']} reads {m['text']!r}, its "
                f"source gives {want!r}"
            )
    for where, pattern, key, expected in IN_CODE:
        if where != page:
            continue
        want = expected(sources.get(key))
        for m in re.finditer(pattern, text):
            if m.group(1) != want:
                problems.append(
                    f"{page}:{_line(text, m.start())}: {m.group(1)} (in code) should be "
                    f"{want}, from {key}"
                )
    return problems


def check(pages: Iterable[str] = PAGES, sources: Sources | None = None) -> list[str]:
    """Every stale number of ``pages``, as ``page:line: what`` lines."""
    sources = sources or Sources()
    out = []
    for page in pages:
        out += stale_numbers(page, (ROOT / page).read_text(encoding="utf-8"), sources)
    return out


def fill(pages: Iterable[str] = PAGES, sources: Sources | None = None) -> list[str]:
    """Rewrite the markers of ``pages`` from their sources; the pages changed."""
    sources = sources or Sources()
    changed = []
    for page in pages:
        path = ROOT / page
        text = path.read_text(encoding="utf-8")
        new = fill_text(text, sources)
        if new != text:
            from activetissue.io.jsonio import atomic_write

            atomic_write(path, lambda fh, new=new: fh.write(new))
            changed.append(page)
    return changed


# --------------------------------------------------------------------------- mkdocs hook


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """Warn (an error under ``--strict``) where a page's marked number is stale."""
    import logging

    log = logging.getLogger("mkdocs.plugins.page_numbers")
    for problem in stale_numbers(f"docs/{page.file.src_uri}", markdown, Sources()):
        log.warning("%s (python docs/hooks/page_numbers.py fill)", problem)
    return markdown


# --------------------------------------------------------------------------- the runs


def _mean_error(values: list[float | None]) -> dict[str, Any]:
    """Mean and standard error over seeds (None where a seed's value is not resolved)."""
    got = [float(v) for v in values if v is not None]
    if not got:
        return {"value": None, "error": None, "n": 0, "values": values}
    mean = sum(got) / len(got)
    var = sum((v - mean) ** 2 for v in got) / (len(got) - 1) if len(got) > 1 else math.nan
    error = math.sqrt(var / len(got)) if len(got) > 1 else None
    return {"value": mean, "error": error, "n": len(got), "values": values}


def _load() -> float:
    return os.getloadavg()[0]


def _machine() -> dict[str, Any]:
    import platform

    from activetissue import __version__

    return {"cores": os.cpu_count(), "python": platform.python_version(), "version": __version__}


def run_demo() -> dict[str, Any]:
    """``activetissue demo`` as the README and the home page show it: once after an install
    (no compiled kernels: an empty numba cache), once more with them compiled."""
    result: dict[str, Any] = {"command": "activetissue demo --out DIR", "machine": _machine()}
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(tmp) / "numba-cache")}
        for label in ("first", "compiled"):
            out = Path(tmp) / label
            start = time.perf_counter()
            subprocess.run(
                ["activetissue", "demo", "--out", str(out)],
                check=True,
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
            result[f"wall_{label}_s"] = time.perf_counter() - start
            result[f"load_{label}"] = _load()
        demo = json.loads((out / "demo.json").read_text(encoding="utf-8"))
    result["compile_s"] = result["wall_first_s"] - result["wall_compiled_s"]
    result["cells"] = demo["droplet"]["cells"]
    result["time"] = demo["record"]["time"]
    result["seed"] = demo["record"]["seed"]
    result["preset"] = demo["preset"]["name"]
    for row in demo["comparison"]:
        result[row["quantity"]] = {"natural": row["natural"], "physical": row["physical"]}
    result["structure"] = demo["structure"]
    return result


FIRST_SIMULATION = {"cells": 1000, "duration": 3000.0, "transient": 20.0, "seeds": [1, 2, 3]}
"""The runs behind the first-simulation tutorial's numbers: the calibration's droplets, half
its length (long enough for the diffusive window at the preset: t_c ≈ 100 τ)."""


def run_first_simulation() -> dict[str, Any]:
    """The ectoderm preset's glassy dynamics on its calibration's droplets (1,000 cells, 3,000 τ
    after a 20 τ transient), a droplet and a run per seed."""
    import numba

    import activetissue as at

    size = FIRST_SIMULATION
    preset = at.load_preset("ectoderm")
    per_seed: dict[str, list[Any]] = {k: [] for k in ("D", "alpha", "t_c", "tau_star")}
    start = time.perf_counter()
    numba.set_num_threads(1)  # one core: the numbers do not depend on it, the time would
    for seed in size["seeds"]:
        tissue, _ = at.prepare_droplet(size["cells"], seed=seed, initial_shape="cube")
        sim = at.Simulation(tissue, at.ModelParameters(), dt=0.01, seed=seed)
        steps = round((size["duration"] + size["transient"]) / 0.01)
        traj = sim.run(steps, record_every=100)
        gd = at.GlassyDynamics(radius=1.0, remove_rotation=True).compute(
            traj.to_tracks().skip(size["transient"])
        )
        summary = gd.summary
        for key in per_seed:
            per_seed[key].append(summary[key]["value"])
    wall = time.perf_counter() - start
    out: dict[str, Any] = {
        "command": "python docs/hooks/page_numbers.py run first-simulation",
        **size,
        "preset": "ectoderm",
        "wall_s": wall,
        "load": _load(),
        "machine": _machine(),
    }
    for key, values in per_seed.items():
        out[key] = _mean_error(values)
    tau_min = preset.time_unit_s / 60.0
    scale = {"D": preset.length_unit_um**2 / tau_min, "t_c": tau_min}
    for key, factor in scale.items():
        q = out[key]
        out[f"{key}_physical"] = {
            "value": None if q["value"] is None else q["value"] * factor,
            "error": None if q["error"] is None else q["error"] * factor,
            "unit": "um^2/min" if key == "D" else "min",
        }
    return out


MICROSCOPY_CASES = (
    ("default", 60, 1, {}),
    ("long", 150, 2, {}),
    ("dim", 150, 2, {"snr": 5.0, "bleaching": 0.002, "attenuation_length": 200.0}),
)
"""The tracking validation's movies: name, frames, seed, render settings."""
STEPS_PER_FRAME = 154
"""Steps of 0.01 τ between the validation movie's frames (1.54 τ, shown as 2 min)."""
VALIDATION_ANALYSIS = {
    "frame_interval": "2min",
    "length_unit": "um",
    "radius": "8um",
    "skip": 0,
    "n_bootstrap": 0,
    "estimator": "paper",
}
"""How the validation analyses both the tracks and the truth (D by the paper's window, as
the tracking test compares)."""


def _validation_truth(frames: int, seed: int) -> Any:
    """Cell centres (frames, N, 3) in R: the test suite's 150-cell droplet, σ 0.70, p_t 0.04."""
    import numpy as np

    import activetissue as at

    tissue, _ = at.prepare_droplet(150, seed=3, initial_shape="cube", max_rounding_time=10.0)
    params = at.ModelParameters(adhesion=0.04, active_force=0.70, persistence_time=0.04)
    sim = at.Simulation(tissue, params, dt=0.01, seed=seed)
    sim.run(3000)
    positions = [sim.positions.copy()]
    for _ in range(frames - 1):
        sim.run(STEPS_PER_FRAME)
        positions.append(sim.positions.copy())
    return np.array(positions)


def _step_statistics(positions_um: Any) -> dict[str, float]:
    """The rms step between frames, the share of steps above 6 µm and the distances to the
    nearest neighbour (median, smallest), in µm."""
    import numpy as np
    from scipy.spatial import cKDTree

    steps = np.linalg.norm(np.diff(positions_um, axis=0), axis=-1).ravel()
    nearest = np.concatenate([cKDTree(p).query(p, k=2)[0][:, 1] for p in positions_um])
    return {
        "rms_step_um": float(np.sqrt(np.mean(steps**2))),
        "steps_above_6um": float(np.mean(steps > 6.0)),
        "nearest_median_um": float(np.median(nearest)),
        "nearest_min_um": float(nearest.min()),
    }


def run_microscopy() -> dict[str, Any]:
    """The tracking validation of the microscopy tutorial: each movie rendered from a run,
    tracked with --diameter 8,8,12um and the defaults, against its truth."""
    import numba
    import numpy as np
    import pandas as pd

    from activetissue.imaging import nuclei
    from activetissue.io.trajectory import TrajectoryWriter, make_frame
    from activetissue.pipelines.analyze import analyze_path
    from activetissue.pipelines.render import render_trajectory
    from activetissue.pipelines.track import track_movie

    out: dict[str, Any] = {"command": "python docs/hooks/page_numbers.py run microscopy"}
    start = time.perf_counter()
    numba.set_num_threads(1)
    for name, frames, seed, extra in MICROSCOPY_CASES:
        positions = _validation_truth(frames, seed)
        with tempfile.TemporaryDirectory() as tmp:
            d = Path(tmp)
            with TrajectoryWriter(d / "t.gsd") as w:
                for k, p in enumerate(positions):
                    w.append(
                        make_frame(
                            p,
                            np.ones(len(p)),
                            step=STEPS_PER_FRAME * k,
                            time=STEPS_PER_FRAME * 0.01 * k,
                        )
                    )
            render_trajectory(d / "t.gsd", d / "m.tif", seed=seed, **extra)
            record = track_movie(d / "m.tif", d / "tracks", diameter="8,8,12um")
            truth = pd.read_parquet(d / "m.truth.parquet")
            if name == "default":  # trackpy's centroid alone, for the sub-voxel refinement
                track_movie(d / "m.tif", d / "com", diameter="8,8,12um", refine="com")
                com = pd.read_parquet(d / "com" / "tracks.parquet")
                com_error = [
                    float(e) for e in nuclei.match_detections(truth, com, 2.0)[0].rms_error
                ]
            tracks = pd.read_parquet(d / "tracks" / "tracks.parquet")
            score, matches = nuclei.match_detections(truth, tracks, 2.0)
            dynamics = {}
            for label, path in (("truth", d / "m.truth.parquet"), ("tracks", d / "tracks")):
                table = path / "tracks.parquet" if path.is_dir() else path
                # lags with at least half the movie's time origins, as the test compares
                settings = {**VALIDATION_ANALYSIS, "max_lag": frames // 2}
                s = analyze_path(table, d / f"a-{label}", **settings)
                t_c = s["t_c"]["value"] if s["t_c"]["resolved"] else s["t_c"]["lower_bound"]
                dynamics[label] = {"D": s["D"]["value"], "t_c": t_c}
        stats = record["linking"]["statistics"]
        case = {
            "frames": frames,
            "seed": seed,
            "render": extra,
            "found": score.recall,
            "precision": score.precision,
            "rms_error_um": [float(e) for e in score.rms_error],
            "links_kept": nuclei.link_recovery(matches),
            "tracks": stats["n_tracks"],
            "cells": int(truth["particle"].nunique()),
            "D_tracks": dynamics["tracks"]["D"],
            "D_truth": dynamics["truth"]["D"],
            "D_difference": dynamics["tracks"]["D"] / dynamics["truth"]["D"] - 1.0,
            "t_c_tracks": dynamics["tracks"]["t_c"],
            "t_c_truth": dynamics["truth"]["t_c"],
            "t_c_difference": dynamics["tracks"]["t_c"] / dynamics["truth"]["t_c"] - 1.0,
            "minmass": record["detection"]["minmass"]["method"],
        }
        case["rms_error_text"] = ", ".join(f"{e:.2f}" for e in case["rms_error_um"])
        if name == "default":
            case.update(_step_statistics(positions * 8.0))
            case["rms_error_com_um"] = com_error
        out[name] = case
    out["wall_s"] = time.perf_counter() - start
    out["load"] = _load()
    out["machine"] = _machine()
    return out


DETECTION = {"frames": 20, "z_voxels": (2.0, 4.0, 6.0), "snr": (20.0, 10.0, 5.0, 3.0, 2.0)}
"""The detection table: the validation's droplet over 20 frames at each z-section and SNR."""


def run_detection() -> dict[str, Any]:
    """How detection degrades with SNR and z-voxel size: each movie tracked with
    --diameter 8,8,max(12, 3 × z voxel)um, against its truth."""
    import numba
    import numpy as np
    import pandas as pd

    from activetissue.imaging import nuclei
    from activetissue.io.trajectory import TrajectoryWriter, make_frame
    from activetissue.pipelines.render import render_trajectory
    from activetissue.pipelines.track import track_movie

    numba.set_num_threads(1)
    start = time.perf_counter()
    positions = _validation_truth(DETECTION["frames"], 1)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        with TrajectoryWriter(d / "t.gsd") as w:
            for k, p in enumerate(positions):
                w.append(make_frame(p, np.ones(len(p)), step=STEPS_PER_FRAME * k, time=1.54 * k))
        for vz in DETECTION["z_voxels"]:
            dz = max(12.0, 3 * vz)  # the z diameter spans at least 3 voxels
            for snr in DETECTION["snr"]:
                movie = d / f"m-{vz:g}-{snr:g}.tif"
                voxels = (0.86, 0.86, vz)
                render_trajectory(
                    d / "t.gsd", movie, voxel_size=voxels, margin=0.5 * dz + vz, snr=snr, seed=1
                )
                track_movie(movie, d / movie.stem, diameter=(8.0, 8.0, dz))
                truth = pd.read_parquet(movie.with_name(movie.stem + ".truth.parquet"))
                tracks = pd.read_parquet(d / movie.stem / "tracks.parquet")
                score, matches = nuclei.match_detections(truth, tracks, 2.0)
                rows.append(
                    {
                        "z_voxel_um": vz,
                        "snr": snr,
                        "found": score.recall,
                        "precision": score.precision,
                        "links_kept": nuclei.link_recovery(matches),
                        "rms_error_x_um": float(score.rms_error[0]),
                        "rms_error_z_um": float(score.rms_error[2]),
                    }
                )
    return {
        "command": "python docs/hooks/page_numbers.py run detection",
        **DETECTION,
        "rows": rows,
        "wall_s": time.perf_counter() - start,
        "load": _load(),
        "machine": _machine(),
    }


def _timed(argv: list[str], cwd: Path) -> dict[str, float]:
    """Run an ``activetissue`` command line; its wall time (s) and the load after it."""
    start = time.perf_counter()
    subprocess.run(
        ["activetissue", *argv],
        cwd=cwd,
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    return {"wall_s": time.perf_counter() - start, "load": _load()}


CHAIN = {
    "cells": 300,
    "seed": 5,
    "frames": 200,
    "frame_interval": "2min",
    "voxel_size": "0.86,0.86,4",
    "diameter": "8,8,12um",
    "radius": "8um",
    "radius_error": 1.0,
    "min_lag": "4min",
}
"""The predictions tutorial's chain: a droplet of a synthetic tissue (:data:`TISSUE`) filmed
every 2 min, the movie rendered and tracked, calibrated, then predicted at the quick size."""

TISSUE = """# The synthetic tissue the predictions tutorial films: a fluid point of the grid's
# reading between its nodes (D ~ 1e-3 R^2/tau, t_c ~ 50 tau), with tau = 15 s so that a
# frame every 2 min (8 tau) resolves its crossover; R 8 um, K R = Y R^2.
[tissue]
description = "a synthetic tissue for the predictions tutorial"
source = "docs/hooks/page_numbers.py"
[tissue.model]
adhesion = 0.04
active_force = 0.97
persistence_time = 0.07
xi_normalization = "chi"
[tissue.units]
time_unit_s = { value = 15.0 }
length_unit_um = { value = 8.0 }
force_unit_dyn = { value = 2.8e-4 }
"""
"""The truth of the chain: what calibration should find again."""


def run_predictions(grid: str | None = None) -> dict[str, Any]:
    """The predictions tutorial's chain, each step a command timed as a user runs it: the
    synthetic movie of :data:`TISSUE` (droplet, run, render, track), ``calibrate`` on the
    shipped grid (or ``grid``), ``predict`` of the preset it writes at the quick size. Its
    figures are copied to ``docs/figures/``."""
    import shutil
    import tomllib

    c = CHAIN
    truth = tomllib.loads(TISSUE)["tissue"]
    tau_s = truth["units"]["time_unit_s"]["value"]
    frame = round(120.0 / tau_s / 0.01)  # 2 min in steps of 0.01 τ
    steps = (c["frames"] - 1) * frame
    out: dict[str, Any] = {
        "command": "python docs/hooks/page_numbers.py run predictions"
        + (f" --grid {Path(grid).name}" if grid else ""),
        **c,
        "frame_steps": frame,
        "steps": steps,
        "duration": steps * 0.01,
        "truth": {**truth["model"], "time_unit_s": tau_s},
    }
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        (d / "tissue.toml").write_text(TISSUE, encoding="utf-8")
        (d / "run.toml").write_text(
            f'initial = "prep/droplet.gsd"\nsteps = {steps}\ndt = 0.01\n'
            f"output_every = {frame}\ncheckpoint_every = {steps}\nseed = {c['seed']}\n"
            '[model]\npreset = "tissue.toml"\n',
            encoding="utf-8",
        )
        cells, seed = str(c["cells"]), str(c["seed"])
        droplet = ["droplet", "--cells", cells, "--seed", seed, "--preset", "tissue.toml"]
        out["droplet"] = _timed([*droplet, "--out", "prep", "--quiet"], d)
        out["run"] = _timed(["run", "run.toml", "--out", "run1", "--quiet"], d)
        render = ["render", "run1/trajectory.gsd", "--voxel-size", c["voxel_size"],
                  "--radius-um", "8", "--frame-interval", c["frame_interval"], "--snr", "10",
                  "--out", "movie.tif", "--quiet"]  # fmt: skip
        out["render"] = _timed(render, d)
        track = ["track", "movie.tif", "--diameter", c["diameter"], "--out", "tracks", "--quiet"]
        out["track"] = _timed(track, d)
        calibrate = ["calibrate", "--tracks", "tracks/tracks.parquet", "--length-unit", "um",
                     "--frame-interval", c["frame_interval"], "--radius", c["radius"],
                     "--set", f"radius_error={c['radius_error']}", "--min-lag", c["min_lag"],
                     "--out", "calib", "--quiet"]  # fmt: skip
        if grid:
            calibrate += ["--grid", str(Path(grid).resolve())]
        out["calibrate"] = _timed(calibrate, d)
        out["predict"] = _timed(["predict", "calib/preset.toml", "--out", "pred", "--quiet"], d)
        calib = json.loads((d / "calib" / "calibration.json").read_text(encoding="utf-8"))
        pred = json.loads((d / "pred" / "prediction.json").read_text(encoding="utf-8"))
        figures = ROOT / "docs" / "figures"
        shutil.copyfile(d / "calib" / "calibration.png", figures / "chain_calibration.png")
        shutil.copyfile(d / "pred" / "prediction.png", figures / "chain_prediction.png")
        tracked = json.loads((d / "tracks" / "track.json").read_text(encoding="utf-8"))
    out["tracks"] = tracked["linking"]["statistics"]["n_tracks"]
    out["chain_wall_s"] = out["calibrate"]["wall_s"] + out["predict"]["wall_s"]
    out["chain_wall_min"] = out["chain_wall_s"] / 60.0
    g = calib["grid_source"]
    out["grid"] = {**g, "description": _grid_text(g)}
    keys = ("D", "D_error", "t_c", "t_c_error", "tau_star", "tau_star_error")
    out["calibration"] = {
        "targets": {k: calib["targets"][k] for k in keys},
        "parameters": calib["parameters"],
        "time_unit_s": calib["time_unit_s"],
        "force_unit_dyn": calib["force_unit_dyn"],
        "mismatch": calib["mismatch"],
        "reading": calib["model_reading"],
    }
    xi = calib["model_reading"].get("xi_normalization")
    out["truth"]["active_force_in_grid_reading"] = _in_reading(truth["model"], xi)
    fusion = pred["predictions"]["fusion_time"]
    out["prediction"] = {
        "sizes": pred["sizes"],
        "units": pred["units"],
        "wall_time_s": pred["wall_time_s"],
        "rows": {k: _prediction_row(r) for k, r in pred["predictions"].items()},
        "tension": fusion["tension"],
        "tension_ratio": fusion.get("tension_ratio"),
    }
    out["load"] = _load()
    out["machine"] = _machine()
    return out


def _prediction_row(r: dict[str, Any]) -> dict[str, Any]:
    """What the tutorial quotes of one prediction: its values, the experiment's, the verdict."""
    phys = ("value", "error", "unit", "statistical_error")
    return {
        "natural": {x: r["natural"].get(x) for x in ("value", "error", "unit", "note")},
        "physical": {x: r["physical"].get(x) for x in phys},
        "experiment": r.get("experiment"),
        "verdict": r["verdict"],
    }


def _grid_text(g: dict[str, Any]) -> str:
    """A calibration grid in words, as the tutorial names it."""
    which = "the shipped grid" if g.get("grid") == "shipped" else f"the grid {g.get('grid')}"
    return (
        f"{which} ({g.get('points')} points × {g.get('seeds')} seeds, {g.get('cells')} cells, "
        f"{g.get('duration'):g} τ, ξ {g['reading']['xi_normalization']})"
    )


def _in_reading(model: dict[str, Any], xi: str | None) -> float:
    """σ of a preset (its own ξ normalisation) in the grid's: the same forces σ ξ."""
    from activetissue.model.parameters import ModelParameters, xi_scale

    own = model.get("xi_normalization", ModelParameters().xi_normalization)
    return float(model["active_force"]) * xi_scale(own) / xi_scale(xi or own)


class RunFailed(Exception):
    """A run whose result file is not written (its message: one line, what failed)."""


def run_tests() -> dict[str, Any]:
    """``python -m pytest`` as after an install: no compiled kernels yet (an empty numba
    cache); its wall time, the load average sampled every 30 s, and its last line.

    Raises
    ------
    RunFailed
        A test failed or errored (or pytest did not finish): the README quotes the time of a
        suite that passes, and a failing run's is not that.
    """
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(tmp) / "numba-cache")}
        log = Path(tmp) / "pytest.log"  # a file, not a pipe: a long report would fill a pipe
        start = time.perf_counter()
        with open(log, "w", encoding="utf-8") as fh:
            proc = subprocess.Popen(
                [sys.executable, "-m", "pytest", "-q", "-rfE", "-p", "no:cacheprovider"],
                cwd=ROOT,
                env=env,
                stdout=fh,
                stderr=subprocess.STDOUT,
                text=True,
            )
            loads = []
            while proc.poll() is None:
                loads.append(_load())
                time.sleep(min(30.0, 1.0 + len(loads)))
        wall = time.perf_counter() - start
        lines = [line for line in log.read_text(encoding="utf-8").splitlines() if line]
    result = lines[-1] if lines else ""
    not_passed = [line for line in lines if line.startswith(("FAILED", "ERROR"))]
    if proc.returncode != 0 or not_passed:
        raise RunFailed(
            f"tests: not every test passed ({result or f'pytest exit status {proc.returncode}'}"
            f"; {len(not_passed)} failed or errored): "
            f"{os.path.relpath(DATA / 'tests.json', ROOT)} is left as it was"
        )
    return {
        "command": "python -m pytest (an empty numba cache)",
        "wall_s": wall,
        "wall_min": wall / 60.0,
        "load_mean": sum(loads) / len(loads) if loads else _load(),
        "load_max": max(loads, default=_load()),
        "result": result,
        "machine": _machine(),
    }


SLOW_RUNS: dict[str, Callable[[], dict[str, Any]]] = {"tests": run_tests}
"""Made only when named (``run tests``): the README's test-suite time, several minutes."""


RUNS: dict[str, Callable[[], dict[str, Any]]] = {
    "demo": run_demo,
    "first-simulation": run_first_simulation,
    "microscopy": run_microscopy,
    "detection": run_detection,
    "predictions": run_predictions,
    **SLOW_RUNS,
}
"""Each result file (``docs/data/NAME.json``) and the runs that make it."""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="action", required=True)
    run = sub.add_parser("run", help="rerun and write docs/data/NAME.json, then fill the pages")
    run.add_argument(
        "names", nargs="*", metavar="NAME", help=f"of {', '.join(RUNS)} (default: all)"
    )
    run.add_argument(
        "--grid",
        default=None,
        help="predictions: calibrate on this grid file instead of the shipped grid",
    )
    sub.add_parser("fill", help="write every marked number from its source")
    sub.add_parser("check", help="list the stale numbers (exit status 1 if any)")
    args = parser.parse_args(argv)
    if args.action == "run":
        from activetissue.io.jsonio import write_json

        unknown = sorted(set(args.names) - set(RUNS))
        if unknown:
            parser.error(f"unknown {', '.join(unknown)} (from {', '.join(RUNS)})")
        for name in args.names or [n for n in RUNS if n not in SLOW_RUNS]:
            print(f"{name}: running", file=sys.stderr, flush=True)
            try:
                extra = {"grid": args.grid} if name == "predictions" and args.grid else {}
                made = RUNS[name](**extra)
            except RunFailed as exc:
                print(f"page_numbers: error: {exc}", file=sys.stderr)
                return 2
            write_json(DATA / f"{name}.json", made)
    if args.action in ("run", "fill"):
        for page in fill():
            print(f"filled {page}", file=sys.stderr)
    problems = check()
    for problem in problems:
        print(problem)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
