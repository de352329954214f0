"""ShipX VERES's conventions (``formats/veres.md``), shared by the VERES and SEAWAY readers:

* axes x aft, y starboard, z up; x from Lpp/2 (positive aft), z from the baseline, so CO (Lpp/2,
  centre line, waterline) is (0, 0, T) in VERES coordinates; x(t) = Re{X exp(+i omega t)};
* headings in degrees, 0 = head seas (the canonical direction is 180 deg - beta);
* every speed about its own motion reference point (XMTN, 0, ZMTN), phases at that point;
* modes 1..NDOF (6, or 7 for surface-effect ships), dimensional SI except the ``.re2`` drift:
  F1', F2' times rho g B^2/Lpp and F6' times rho g B^2 (:func:`drift_scale`);
* strip theory: no surge added mass and damping (:data:`SURGE_PAIRS`), no A(0) or A(inf);
* files identified by their title line (:data:`TITLES`), never by the extension.
"""

from __future__ import annotations

import numpy as np

from ...transforms import X_AFT_Z_UP, SourceConvention

FRAME = SourceConvention("VERES", "x aft, y starboard, z up", X_AFT_Z_UP, False)
# title (line 1, before " - VERES Version") -> file kind; longest first so that prefixes do not clash
TITLES = (
    ("WAVE EXCITATION FORCE TRANSFER FUNCTIONS", "re8"),
    ("MOTION IMPULSE RESPONSE FUNCTIONS", "re9"),
    ("HYDRODYNAMIC COEFFICIENTS", "re7"),
    ("MOTION TRANSFER FUNCTIONS", "re1"),
    ("ADDED RESISTANCE", "re2"),
    ("INPUT DATA FOR SEAWAY PROGRAM", "swy"),
)
HYD_MARK = "DATA-CHECK PROPERTIES"
SURGE_PAIRS = ((0, 0), (0, 2), (2, 0), (0, 4), (4, 0))  # strip theory does not compute these
DRIFT_DOFS = (0, 1, 5)        # the .re2 columns F1', F2', F6': surge, sway, yaw
ROLL = 3                      # 0-based index of roll


def co_in_source(draught: float) -> tuple:
    """CO (Lpp/2, centre line, waterline) in VERES coordinates, m."""
    return (0.0, 0.0, draught)


def point(x_aft: float, z_above_base: float) -> np.ndarray:
    """A VERES header point (x from Lpp/2 positive aft, z above the baseline) as VERES xyz."""
    return np.array([x_aft, 0.0, z_above_base])


def drift_scale(rho: float, g: float, beam: float, lpp: float) -> np.ndarray:
    """The dimensional scale of the .re2 columns F1', F2', F6' (N/m2, N/m2, N m/m2)."""
    return np.array([rho * g * beam**2 / lpp, rho * g * beam**2 / lpp, rho * g * beam**2])
