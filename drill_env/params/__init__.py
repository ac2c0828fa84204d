"""Frozen, validated parameter dataclasses in SI units, with the paper's presets.

* Geometry and materials: :class:`PipeSection`, :class:`DrillString`, :func:`paper_table1_string`,
  :func:`reference_rgd_string`.
* Lumped dynamic model: :class:`BitParams`, :class:`LumpedStringParams`, :class:`LumpedModel`,
  :func:`paper_table2` (M = 3.4e4 kg) and :func:`lumped_from_geometry` (docs/physics.md §A.7).
"""

from drill_env.params.geometry import (
    GRAVITY_M_PER_S2,
    DrillString,
    PipeSection,
    paper_table1_string,
    physics_d5_string,
    pipe_5in_4p25in,
    reference_rgd_string,
)
from drill_env.params.lumped import (
    MUD_DENSITY_DEFAULT_KG_PER_M3,
    BitParams,
    LumpedModel,
    LumpedStringParams,
    lumped_from_geometry,
    paper_table2,
)

__all__ = [
    "GRAVITY_M_PER_S2",
    "MUD_DENSITY_DEFAULT_KG_PER_M3",
    "BitParams",
    "DrillString",
    "LumpedModel",
    "LumpedStringParams",
    "PipeSection",
    "lumped_from_geometry",
    "paper_table1_string",
    "paper_table2",
    "physics_d5_string",
    "pipe_5in_4p25in",
    "reference_rgd_string",
]
