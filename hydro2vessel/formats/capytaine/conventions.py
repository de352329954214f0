"""capytaine's conventions (``formats/capytaine.md``), used by the reader and
the writer alike.

* mesh axes, z up: x forward and y to port (``mesh_axes="x-forward"``, capytaine's default and the
  choice for axisymmetric bodies) or x aft and y to starboard (``"x-aft"``);
* x(t) = Re{X exp(-i omega t)}: complex values are the conjugates of the canonical ones;
* wave direction in radians, the propagation direction from mesh +x towards +y;
* rotations and moments about each body's ``rotation_center``, phases relative to the incident
  wave at the mesh origin;
* dimensions ``omega`` (or another frequency-like one, :data:`FREQUENCY_DIMS`), ``wave_direction``,
  ``influenced_dof``, ``radiating_dof``; omega = 0 and omega = inf as values of the omega
  coordinate (capytaine 3.0); complex values split along a ``complex`` dimension (re, im) or native;
* DOF labels ``Surge`` ... ``Yaw``, ``<body>__<DOF>`` for several bodies; no scaling (SI).
"""

from __future__ import annotations

from ...errors import Hydro2VesselError
from ...transforms import X_AFT_Z_UP, Z_UP_Y_PORT, SourceConvention

MESH_AXES = {
    "x-forward": SourceConvention("capytaine", "mesh axes: x forward, y port, z up", Z_UP_Y_PORT, True),
    "x-aft": SourceConvention("capytaine", "mesh axes: x aft, y starboard, z up", X_AFT_Z_UP, True),
}
FREQUENCY_DIMS = ("omega", "freq", "period", "wavenumber", "wavelength")
MATRICES = ("added_mass", "radiation_damping")
FORCES = ("excitation_force", "Froude_Krylov_force", "diffraction_force")
SCALARS = ("g", "rho", "water_depth", "forward_speed")


def frame(mesh_axes: str, error: type[Hydro2VesselError]) -> SourceConvention:
    """The frame of ``mesh_axes``; an ``error`` naming the choices for anything else."""
    if mesh_axes not in MESH_AXES:
        raise error(f"mesh_axes must be one of {', '.join(MESH_AXES)}, not {mesh_axes!r}")
    return MESH_AXES[mesh_axes]
