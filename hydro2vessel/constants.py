"""Constants the package uses in more than one place, defined once.

The gravity and density here are fallbacks only: every canonical dataset records the ``g`` and
``rho`` its hydrodynamic code used (a non-dimensional result is meaningless without them), and
every conversion uses the dataset's own values. These apply where a dataset or an argument gives
none.
"""

from __future__ import annotations

import math

TWO_PI = 2.0 * math.pi
STANDARD_GRAVITY = 9.80665   # m/s2, standard gravity (3rd CGPM, 1901), where a dataset gives no g
SEAWATER_DENSITY = 1025.0    # kg/m3, sea water, where a dataset gives no rho
