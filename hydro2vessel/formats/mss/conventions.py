"""The Marine Systems Simulator's conventions (``formats/mss.md``), used by the MSS reader and writer.

* MSS's frame is the canonical one (x forward, y starboard, z down; x(t) = Re{X exp(+i omega t)};
  wave direction the propagation direction, 180 deg head seas; SI, radians): :data:`FRAME`;
* everything about CO, phases relative to the wave at CO;
* 36 headings 0:10:350 deg; RAO and drift arrays with 10 speed slots; WAMIT-style files keep A(0)
  at omega = 0 and A(inf) at the placeholder 10 rad/s, VERES-style files the data frequencies only;
* ``main.CG``/``main.CB`` third component the height above the keel (T - z); drift cells surge,
  sway, yaw; field names and orders of MSS's own importers;
* the vesselABC couplings of MSS's Simulink DP model, and the importers' viscous defaults.
"""

from __future__ import annotations

import numpy as np

from ...transforms import SourceConvention

FRAME = SourceConvention("MSS", "x forward, y starboard, z down (Fossen)", ((1, 0, 0), (0, 1, 0), (0, 0, 1)), False)
MSS_HEADINGS_DEG = np.arange(0, 360, 10)
MSS_HEADINGS = np.deg2rad(MSS_HEADINGS_DEG)
INFINITY_PLACEHOLDER = 10.0  # rad/s: where WAMIT-style MSS files keep A(inf)
SPEED_SLOTS = 10
DRIFT_DOFS = (0, 1, 5)  # surge, sway, yaw
# The MSS importers' viscous-damping defaults (viscous.m, as used for the reference files).
MSS_VISCOUS_TIME_CONSTANTS = {0: 50.0, 1: 100.0, 5: 20.0}
MSS_ROLL_DAMPING_RATIOS = (0.05, 0.10, 0.15, 0.20, 0.25)
# Largest gap between data headings (deg) that periodic interpolation may bridge.
MAX_HEADING_GAP_DEG = 90.0
# main fields the source's own hydrostatics give, by the names its importer stores them under
# (VERES .hyd: formats/veres/reader.py)
SOURCE_HYDROSTATICS = {"GM_T": "hyd_GMt", "GM_L": "hyd_GMl", "C_B": "hyd_Cb"}
# the VERES roll-damping line (.re7): VISCDL, VISCDN, VISCDNL, as vessel.roll.veres holds them
ROLL_DAMPING = ("roll_damping_linear", "roll_damping_quadratic", "roll_damping_equivalent_linear")
ROLL_HEADING = np.pi / 2           # default export: the beam-sea block (where roll damping matters)
MSS_ROLL_HEADING = 0.0             # MSS: the last block it reads, VERES 180 deg = canonical 0 (D4)

# The 18 SISO blocks MSS's Simulink DP model wires (0-based): the port/starboard-symmetric set.
_SYMMETRIC_UPPER = ((0, 0), (0, 2), (0, 4), (1, 1), (1, 3), (1, 5), (2, 2), (2, 4), (3, 3), (3, 5), (4, 4), (5, 5))
SIMULINK_COUPLINGS = frozenset(_SYMMETRIC_UPPER + tuple((k, i) for i, k in _SYMMETRIC_UPPER if i != k))

# Field order of MSS's own files (tanker.mat from wamit2vessel, supply.mat from veres2vessel).
_ORDER = {
    "wamit": ("main", "velocities", "headings", "MRB", "C", "freqs", "A", "B", "motionRAO", "forceRAO",
              "driftfrc", "Bv"),
    "veres": ("main", "MRB", "A", "B", "C", "roll", "freqs", "headings", "velocities", "Bv", "forceRAO",
              "motionRAO", "driftfrc"),
}
_MAIN_ORDER = {
    "wamit": ("name", "T", "B", "Lpp", "m", "rho", "k44", "k55", "k66", "k46", "g", "nabla", "CB", "GM_T",
              "GM_L", "CG", "C_B", "Lwl", "S"),
    "veres": ("g", "Lpp", "T", "B", "rho", "CG", "m", "k44", "k55", "k66", "k46", "nabla", "name", "GM_L",
              "GM_T", "C_B", "CB", "Lwl", "S"),
}
_RAO_ORDER = {"wamit": ("w", "amp", "phase"), "veres": ("amp", "phase", "w")}
_DRIFT_ORDER = {"wamit": ("w", "amp"), "veres": ("amp", "w")}




def height_above_keel(draught: float, z: float) -> float:
    """MSS's CG/CB height (KG, KB) of a canonical z (down from the waterline at CO), m."""
    return draught - z


def z_of_height_above_keel(draught: float, height: float) -> float:
    """The canonical z of MSS's KG or KB, m."""
    return draught - height
