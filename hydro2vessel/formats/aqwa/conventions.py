"""ANSYS AQWA's conventions (``formats/aqwa.md``):

* global axes X forward, Y to port, Z up (the supported ``x_forward`` case);
  x(t) = Re{X exp(-i omega t)} (conjugated on conversion);
* directions in degrees from +X towards +Y; phases in degrees; no scaling (SI);
* each structure's coefficients and forces about its CoG, its phases relative to the wave at that
  CoG; structures named ``structure1``, ``structure2`` ...;
* the ``.AH1`` keyword records: index integers (structure, [structure, direction,] frequency),
  then values (:data:`KEYWORDS`); A(0) and A(inf) approximated at 0.001 and 100 rad/s.
"""

from __future__ import annotations

from ...transforms import Z_UP_Y_PORT, SourceConvention

FRAME = SourceConvention("AQWA", "global X forward, Y port, Z up", Z_UP_Y_PORT, True)
# keyword -> (number of leading index integers, number of values)
KEYWORDS = {
    "GENERAL": (1, 5), "COG": (1, 3), "DRAFT": (1, 1), "COB": (1, 3), "DISPLACEMENT": (1, 1),
    "MASS": (1, 36), "HYDSTIFFNESS": (1, 36), "ADDEDMASS": (3, 36), "DAMPING": (3, 36),
    "ADDEDMASS_LF": (2, 36), "DAMPING_LF": (2, 36), "ADDEDMASS_HF": (2, 36), "FIDD": (1, 6),
    "FORCERAO": (3, 12), "FARFIELD": (3, 6),
}
LOW_FREQUENCY = 0.001   # rad/s, AQWA's ADDEDMASS_LF
HIGH_FREQUENCY = 100.0  # rad/s, AQWA's ADDEDMASS_HF
FAR_FIELD_DOFS = (0, 1, 5)   # the far-field (momentum) drift gives surge, sway and yaw only


def structure_name(index: int) -> str:
    return f"structure{index + 1}"
