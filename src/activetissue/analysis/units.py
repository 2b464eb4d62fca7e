"""Units now live in :mod:`activetissue.units`; this name is kept for existing imports."""

from activetissue.units import (  # noqa: F401
    Quantity,
    conversion_factor,
    convert,
    diffusion_unit,
    normalize_unit,
    parse_quantity,
    quantity_dict,
    to_unit,
)
