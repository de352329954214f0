"""What a reader returns: a :class:`SourceCase`, the parsed case in the source's own frame.

Readers only parse: they put dimensional SI values (non-dimensionalisation already undone) in the
source's axes, time convention and heading definition, about the source's reference point(s), into
a SourceCase, together with what the files say about where they came from. The assembler
(:func:`hydro2vessel.formats.assemble.assemble`) turns every SourceCase into a canonical dataset
the same way: provenance attributes, history, the frame change, per-body packing, positions.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..transforms import SourceConvention

NO_POINT = (np.nan, np.nan, np.nan)


@dataclass(kw_only=True)
class SourceBody:
    """One body's points (m, source coordinates) and scalars; NaN where the source is silent."""

    name: str
    reference_point: Any = (0.0, 0.0, 0.0)     # the point matrices, forces and motions are about
    center_of_gravity: Any = NO_POINT
    center_of_buoyancy: Any = NO_POINT
    mass: float = np.nan                        # kg
    displacement_volume: float = np.nan         # m3
    radii_of_gyration: Any = None               # m, about the CG (sources that state them)


@dataclass(kw_only=True)
class SpeedBlock:
    """One forward speed of a source that refers each speed to its own point (VERES's XMTN, ZMTN):
    its values (registry names, source frame, dims including ``forward_speed`` of length 1) about
    ``reference_point`` (m, source coordinates). The assembler moves every block to the first
    block's point and stacks them."""

    forward_speed: float
    reference_point: Any
    data: dict = field(default_factory=dict)


@dataclass(kw_only=True)
class SourceCase:
    """A parsed case, in the source's frame (see the module docstring).

    ``data`` maps registry names (:data:`hydro2vessel.dataset.VARIABLES`) to arrays over their
    registry dimensions or to ``(dims, array)``; per-body points and scalars go in ``bodies``
    (packed once, by the assembler). A restoring ``hydrostatic_stiffness`` given over more
    dimensions than (influenced_dof, radiating_dof), e.g. per speed, frequency and heading, is
    split by the assembler into a constant part and ``external_stiffness``.
    """

    source_code: str                          # e.g. "WAMIT", "ShipX VERES"
    source_version: str = "unknown"
    source_files: list = field(default_factory=list)   # [{"path": name, "sha256": hex}] per file read
    frame: SourceConvention                   # axes and time convention of the values
    co_in_source: Any = (0.0, 0.0, 0.0)       # where CO lies in source coordinates (m)
    omega: Any                                # rad/s, ascending, positive and finite
    wave_direction: Any                       # rad, in the source's definition
    forward_speed: Any = (0.0,)               # m/s (ignored when ``speeds`` is given)
    dofs: list                                # DOF labels (dataset.dof_labels form)
    bodies: list                              # SourceBody per body
    data: dict = field(default_factory=dict)
    speeds: list | None = None                # SpeedBlock per forward speed, when each has its own point
    phase_reference_point: Any = (0.0, 0.0, 0.0)   # source coordinates (m)
    phases_at_body_points: bool = False       # each body's phases refer to the wave at its reference point
    hull_origin_definition: str = "source global origin (in the still waterline)"
    hull_symmetry: str = "none"
    restoring_includes_gravity: str = "unknown"
    attrs: dict = field(default_factory=dict)  # format-specific provenance (wamit_iperout, ...)
    notes: list = field(default_factory=list)  # history lines, in order
    reference_point_name: str = "source_origin"

    @property
    def multibody(self) -> bool:
        return len(self.bodies) > 1
