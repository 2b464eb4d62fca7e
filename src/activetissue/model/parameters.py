"""Model parameters in the paper's natural units, and their validation.

Units: length R (mean cell radius), force K·R (K: cortical spring constant), time
τ = b/K (b: drag coefficient). In these units the model has three dimensionless
parameters: ``adhesion`` Γ, ``active_force`` σ and ``persistence_time`` p_t.
"""

from __future__ import annotations

import functools
import logging
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields
from typing import Any, ClassVar, Self

import numpy as np

from activetissue import _checks
from activetissue.errors import UserError
from activetissue.options import Options, check_keys, option
from activetissue.presets import DEFAULT_PRESET, known_presets, load_preset, preset_model

ACTIVE_SCOPES = ("per_pair", "per_cell")
XI_NORMALIZATIONS = ("chi", "unit_variance", "unit_mean")
RENEWAL_RULES = ("deterministic", "poisson")
BOUNDARIES = ("free", "periodic")
WIDTH_READINGS = ("full", "half")
CONTACT_LAWS = ("harmonic", "hertz")
RING_POINTS = ("per_step", "persistent", "lab_frame")
DEFAULT_RING_POINT = "per_step"
"""The default ring-point reading: the paper's "at each timestep ... a randomly chosen point
along that ring" (docs/reproduction.md, the scorecard)."""
DEFAULT_SCOPE = "per_cell"
"""The default reading of "which contacts are active" (docs/reproduction.md, the scorecard)."""

logger = logging.getLogger(__name__)
_rounded_windows: set[tuple[float, float]] = set()
"""(p_t, dt) pairs already warned about in this process: one warning each, not one per run."""


def _from_default_preset(key: str) -> Callable[[], Any]:
    """Default factory: the value of ``key`` in the default preset (read once, cached)."""
    return lambda: load_preset(DEFAULT_PRESET).model[key]


# Moments of the chi distribution with k = 3 (the norm of a 3-vector of unit normals).
CHI3_MEAN = 2.0 * math.sqrt(2.0 / math.pi)  # ≈ 1.5958
CHI3_SD = math.sqrt(3.0 - CHI3_MEAN**2)  # ≈ 0.6734


def xi_scale(normalization: str) -> float:
    """Factor that turns a χ₃ draw into ξ for the given normalisation.

    ``chi`` (default, the textbook chi distribution with k = 3): ξ = χ₃, mean ≈ 1.596;
    ``unit_variance`` (the paper's words "unit variance"): ξ = χ₃/sd(χ₃), mean ≈ 2.370;
    ``unit_mean``: ξ = χ₃/mean(χ₃). The three are the same model with σ rescaled.
    """
    if normalization == "unit_variance":
        return 1.0 / CHI3_SD
    if normalization == "chi":
        return 1.0
    if normalization == "unit_mean":
        return 1.0 / CHI3_MEAN
    raise UserError(
        f"model.xi_normalization: {normalization!r} is not one of {', '.join(XI_NORMALIZATIONS)}"
    )


@dataclass(frozen=True)
class ModelParameters(Options):
    """Parameters of the active adhesive sphere model (natural units).

    The defaults of Γ, σ and p_t are the ``ectoderm`` preset (:mod:`activetissue.presets`),
    calibrated under the default reading; :meth:`from_dict` with ``preset = "name"`` starts
    from another preset.

    Parameters
    ----------
    adhesion : float
        Γ, adhesion relative to cortical tension (length R). Contacts attract while
        0 < δ < Γ (harmonic law). Paper best fit 0.04.
    active_force : float
        σ, magnitude of the active contractile force (force K·R). Paper best fit 0.88.
    persistence_time : float
        p_t, time (τ) a contact keeps its active force before renewing. Paper best fit
        0.07 (ectoderm), 0.08 (mesendoderm). Must be >= dt. Under deterministic renewal
        a window is a whole number of steps, round(p_t/dt): a p_t that is not a multiple
        of dt runs as the nearest one, with a warning that names the window used.
    active_scope : {"per_cell", "per_pair"}
        ``per_cell`` (default): every cell pulls on one of its contacts, chosen at random
        at each renewal. ``per_pair``: every overlapping pair carries one active force,
        its puller drawn at each renewal.
    ring_point : {"per_step", "persistent", "lab_frame"}
        Where on the contact ring an active force acts. ``per_step`` (default, the
        paper's "at each timestep ... a randomly chosen point along that ring"): a new
        uniform angle at every step; ξ, the partner and the window are kept for p_t.
        ``persistent``: the point is kept for the window, carried without lab axes (an
        isotropic unit vector drawn at renewal, projected onto the ring's plane at every
        step). ``lab_frame``: an angle held in a frame built from the lab axes, which
        makes the tissue anisotropic (droplets stretch along x and flatten along z);
        activetissue ≤ 0.2 ran this way. It is kept only so that the isotropy tests can
        show they detect the bias: never use it for results.
    contact_law : {"harmonic", "hertz"}
        Repulsion of the DMT contact force: ``harmonic`` (default, the paper's), magnitude
        δ − Γ; ``hertz``, δ^{3/2} − Γ (the same constant DMT adhesion Γ, the same units).
    xi_normalization : {"chi", "unit_variance", "unit_mean"}
        Normalisation of the chi-distributed (k = 3) magnitude ξ: ``chi`` (default), ξ = χ₃,
        the reading under which the paper's Table 1 comes closest to its reported dynamics
        (docs/reproduction.md); ``unit_variance``, χ₃/sd(χ₃) (σ × 1.485);
        ``unit_mean``, χ₃/mean(χ₃) (σ × 0.627).
    renewal : {"deterministic", "poisson"}
        ``deterministic`` (default): renewal every round(p_t/dt) steps, with a random
        phase for contacts present at step 0. ``poisson``: renewal with probability
        dt/p_t per step (geometric window lengths, drawn once per window).
    boundary : {"free", "periodic"}
        Free droplet (default) or periodic cube of side ``box_length``.
    box_length : float or None
        Side of the periodic cube (R); required when ``boundary = "periodic"``.
    max_overlap : float or None
        If set, a pair with overlap δ_ij > max_overlap (R) stops the run as unstable.
        Default None (no bound): under the default reading, strongly contracted pairs
        routinely reach δ ≈ 2 R (centres nearly coincide), which the model allows.
        Exactly coincident centres always stop the run (their normal is undefined).
    max_step_displacement : float
        A cell moving more than this (R) in one step stops the run as unstable. Default
        2 R (a force above 200 K·R at dt = 0.01): each contact's force is bounded (δ ≤ 2.1 R
        plus σξ), but in the strongly contracted clumps of the default reading (~40
        contacts) transients near 100 K·R occur when clumps merge, so 1 R is too tight.
    skin : float
        Verlet-list skin (R); a performance knob, results do not depend on it.
    """

    key_prefix: ClassVar[str] = "model."

    adhesion: float = option(
        default_factory=_from_default_preset("adhesion"),
        unit="R",
        help="Γ, adhesion relative to cortical tension (length R); default: the default preset's.",
        check=functools.partial(_checks.number, minimum=0.0),
    )
    active_force: float = option(
        default_factory=_from_default_preset("active_force"),
        unit="K·R",
        help="σ, magnitude of the active contractile force (K·R); default: the default preset's.",
        check=functools.partial(_checks.number, minimum=0.0),
    )
    persistence_time: float = option(
        default_factory=_from_default_preset("persistence_time"),
        unit="τ",
        help="p_t, time (τ) a contact keeps its active force before renewing, at least dt; "
        "default: the default preset's.",
        check=functools.partial(_checks.number, minimum=0.0),
    )
    active_scope: str = option(
        DEFAULT_SCOPE,
        help="Which contacts are active: one per cell (``per_cell``) or every pair (``per_pair``).",
        check=_checks.one_of(ACTIVE_SCOPES),
    )
    ring_point: str = option(
        DEFAULT_RING_POINT,
        help="Where on the contact ring an active force acts (``per_step``, ``persistent``, "
        "``lab_frame``).",
        check=_checks.one_of(RING_POINTS),
    )
    contact_law: str = option(
        "harmonic",
        help="Repulsion of the contact force: δ − Γ (``harmonic``) or δ^{3/2} − Γ (``hertz``).",
        check=_checks.one_of(CONTACT_LAWS),
    )
    xi_normalization: str = option(
        "chi",
        help="Normalisation of the magnitude ξ (``chi``, ``unit_variance``, ``unit_mean``).",
        check=_checks.one_of(XI_NORMALIZATIONS),
    )
    renewal: str = option(
        "deterministic",
        help="Renewal every round(p_t/dt) steps (``deterministic``) or with probability "
        "dt/p_t per step (``poisson``).",
        check=_checks.one_of(RENEWAL_RULES),
    )
    boundary: str = option(
        "free",
        help="A free droplet (``free``) or a periodic cube of side ``box_length`` (``periodic``).",
        check=_checks.one_of(BOUNDARIES),
    )
    box_length: float | None = option(
        None, unit="R", help="Side of the periodic cube (R); required for a periodic boundary."
    )
    max_overlap: float | None = option(
        None,
        unit="R",
        help="An overlap beyond this (R) stops the run as unstable; unset: no bound.",
        check=_checks.optional(functools.partial(_checks.number, minimum=0.0, strict=True)),
    )
    max_step_displacement: float = option(
        2.0,
        unit="R",
        help="A cell moving more than this (R) in one step stops the run as unstable.",
        check=functools.partial(_checks.number, minimum=0.0, strict=True),
    )
    skin: float = option(
        0.8,
        unit="R",
        help="Verlet-list skin (R); a performance knob, results do not depend on it.",
        check=functools.partial(_checks.number, minimum=0.0, strict=True),
    )

    def validate(self, dt: float | None = None) -> Self:
        """Refuse out-of-range values with a one-line :class:`UserError` naming the key.

        Every field's check (:meth:`Options.validate <activetissue.options.Options.validate>`)
        and, with ``dt``, the time step and the persistence time at it (p_t >= dt; a window
        that deterministic renewal rounds to whole steps is warned about once). Returns the
        parameters, normalised (an integer value as a float).
        """
        if dt is not None:
            check_dt(dt)
        out = super().validate()
        if out is not self and "_preset" in self.__dict__:
            object.__setattr__(out, "_preset", self.__dict__["_preset"])
        if dt is not None:
            if self.persistence_time < dt:
                raise UserError(
                    f"model.persistence_time: {self.persistence_time} is shorter than dt = {dt}"
                )
            if self.renewal == "deterministic":
                self._warn_if_rounded(dt)
        return out

    def check_together(self) -> None:
        """A periodic boundary needs its box: ``box_length`` > 0."""
        if self.boundary == "periodic":
            if self.box_length is None:
                raise UserError("model.box_length: required for a periodic boundary")
            _checks.number("model.box_length", self.box_length, minimum=0.0, strict=True)

    def renewal_steps(self, dt: float) -> int:
        """Steps per persistence window for the deterministic rule, round(p_t/dt) >= 1."""
        return max(1, round(self.persistence_time / dt))

    def _warn_if_rounded(self, dt: float) -> None:
        """Warn (once per value) when deterministic renewal rounds p_t to whole steps."""
        ratio = self.persistence_time / dt
        steps = self.renewal_steps(dt)
        key = (float(self.persistence_time), float(dt))
        if abs(ratio - steps) <= 1e-6 * max(1.0, ratio) or key in _rounded_windows:
            return
        _rounded_windows.add(key)
        logger.warning(
            "model.persistence_time: %g τ is not a whole number of steps of dt = %g τ; "
            "deterministic renewal uses %d steps, a window of %g τ",
            self.persistence_time,
            dt,
            steps,
            round(steps * dt, 12),
        )

    @property
    def reading(self) -> str:
        """The reading of the model these parameters select, in words."""
        return (
            f"{self.active_scope}, {self.ring_point} ring point, {self.xi_normalization} xi, "
            f"{self.renewal} renewal, {self.contact_law} contacts"
        )

    def preset(self) -> str | None:
        """Name of the preset these parameters are (every preset value equal, every other key
        at its default): the one :meth:`from_dict` was given, while they are still its, else
        the first of :func:`~activetissue.presets.known_presets` (the shipped presets, then
        the preset files read in this process by their paths); None for a custom set."""
        base = {f.name: getattr(type(self)(), f.name) for f in fields(self)}
        mine = self.to_dict()
        named = self.__dict__.get("_preset")
        for name in (named, *known_presets()) if named is not None else known_presets():
            values = {**base, **preset_model(name)}
            if all(mine[k] == values[k] for k in mine):
                return name
        return None

    def describe(self) -> dict[str, Any]:
        """What every output records beside the values: the reading and the preset."""
        return {"reading": self.reading, "preset": self.preset()}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, strict: bool = True) -> Self:
        """Build from a mapping (e.g. the ``[model]`` table of a TOML file).

        ``preset = "name"`` starts from that preset (:mod:`activetissue.presets`); every
        other key given overrides it. Each value is read as its field's type (a number as a
        float); its range is checked by :meth:`validate`. With ``strict`` an unknown key is
        an error (:func:`activetissue.options.check_keys`); without, it is ignored.
        """
        known = {f.name: f for f in fields(cls)}
        data = dict(data)
        kwargs: dict[str, Any] = {}
        name = data.pop("preset", None)
        if name is not None:
            preset = load_preset(name).model
            check_keys(preset, tuple(known), prefix=f"model.preset: {name}: model.")
            kwargs.update(preset)
        if strict:
            check_keys(data, tuple(known), prefix="model.", others="preset")
        for key, value in data.items():
            if key in known:
                kwargs[key] = _coerce(f"model.{key}", value, known[key].type)
        params = cls(**kwargs)
        if kwargs and name is not None:
            # Which preset was named (two presets may hold the same values: a file written
            # from a shipped one); not a field, so records, equality and hashes ignore it.
            object.__setattr__(params, "_preset", name)
        return params


def _coerce(name: str, value: Any, kind: str) -> Any:
    """A value of the ``[model]`` table as its field's type (``kind``, as annotated)."""
    if kind == "str":
        if not isinstance(value, str):
            raise UserError(f"{name}: expected a string, got {value!r}")
        return value
    if value is None and kind.endswith("| None"):
        return None
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise UserError(f"{name}: expected a number, got {value!r}")
    return float(value)


def check_dt(dt: float) -> None:
    _checks.number("dt", dt, minimum=0.0, strict=True)


def sample_radii(
    n_cells: int,
    rng: np.random.Generator,
    width: float = 0.1,
    reading: str = "full",
) -> np.ndarray:
    """Draw cell radii from the paper's symmetric triangular distribution, mean 1.

    Parameters
    ----------
    n_cells : int
        Number of cells, >= 2.
    rng : numpy.random.Generator
        Source of randomness (seeded by the caller).
    width : float
        The paper's "width 0.1". With ``reading="full"`` (default) it is the full width
        of the support, [1 - width/2, 1 + width/2]; with ``"half"`` the half-width,
        [1 - width, 1 + width]. Must leave radii positive.
    reading : {"full", "half"}

    Returns
    -------
    ndarray (n_cells,)
        Radii in units of R.
    """
    if isinstance(n_cells, bool) or not isinstance(n_cells, int | np.integer) or n_cells < 2:
        raise UserError(f"cells: need an integer >= 2, got {n_cells!r}")
    _checks.choice("radius_width_reading", reading, WIDTH_READINGS)
    _checks.number("radius_width", width, minimum=0.0)
    if width >= 1.0:
        raise UserError(f"radius_width: {width} out of range (must be < 1)")
    half = width / 2.0 if reading == "full" else width
    if half == 0.0:
        return np.ones(n_cells)
    return rng.triangular(1.0 - half, 1.0, 1.0 + half, size=n_cells)
