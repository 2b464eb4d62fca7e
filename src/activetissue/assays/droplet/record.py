"""What preparing a droplet leaves: :class:`DropletReport`, which the run
(:mod:`~activetissue.assays.droplet.run`) fills, the measurement
(:mod:`~activetissue.assays.droplet.measure`) judges and the droplet file
(:mod:`~activetissue.assays.droplet.write`) records."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any


@dataclass
class DropletReport:
    """What happened while preparing a droplet (recorded in the droplet file)."""

    cells: int
    seed: int
    box_length: float
    minimisation: dict = field(default_factory=dict)
    initial_shape: str = "cube"
    rounding_time: float = 0.0
    rounded: bool = False
    stationary: bool = False
    asphericity_initial: float = 0.0
    asphericity_final: float = 0.0
    asphericity_ball: float = 0.0
    rounding: dict = field(default_factory=dict)
    hull_volume_final: float = 0.0
    history: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return asdict(self)

    def summary(self) -> dict[str, Any]:
        """What the droplet file records of its preparation: every field but the history,
        under ``"protocol": "droplet"``."""
        return {
            "protocol": "droplet",
            **{k: v for k, v in self.to_dict().items() if k != "history"},
        }
