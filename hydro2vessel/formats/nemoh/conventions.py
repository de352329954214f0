"""Nemoh's conventions (``formats/nemoh.md``), as capytaine's:

* mesh axes, z up: x forward and y to port (``mesh_axes="x-forward"``, the default) or x aft and
  y to starboard (``"x-aft"``); x(t) = Re{X exp(-i omega t)} (conjugated on conversion);
* forces as amplitude and phase (rad): X = |X| exp(i phase);
* headings in degrees after ``beta =`` in a zone title (Nemoh), in radians after ``angle=``
  (capytaine's Nemoh-format export); the propagation direction from mesh +x towards +y;
* each DOF and generalised force defined in ``Nemoh.cal`` by a type (1 translation, 2 rotation),
  a direction (+x, +y or +z) and, for rotations, the point they are about; no scaling (SI);
* phases relative to the incident wave at (XEFF, YEFF) of ``Nemoh.cal``;
* which file holds which quantity: :data:`RADIATION`, :data:`FORCE_FILES`.
"""

from __future__ import annotations

from ...errors import FormatError
from ...transforms import X_AFT_Z_UP, Z_UP_Y_PORT, SourceConvention

MESH_AXES = {
    "x-forward": SourceConvention("Nemoh", "mesh axes: x forward, y port, z up", Z_UP_Y_PORT, True),
    "x-aft": SourceConvention("Nemoh", "mesh axes: x aft, y starboard, z up", X_AFT_Z_UP, True),
}
RADIATION = "RadiationCoefficients.tec"
FORCE_FILES = {"ExcitationForce.tec": "excitation_force", "FKForce.tec": "Froude_Krylov_force",
               "DiffractionForce.tec": "diffraction_force"}
TRANSLATION, ROTATION = 1, 2   # DOF types of Nemoh.cal


def frame(mesh_axes: str) -> SourceConvention:
    if mesh_axes not in MESH_AXES:
        raise FormatError(f"mesh_axes must be one of {', '.join(MESH_AXES)}, not {mesh_axes!r}")
    return MESH_AXES[mesh_axes]
