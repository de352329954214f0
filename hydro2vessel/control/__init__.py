"""Models for control design from a canonical vessel dataset (``docs/control-models.md``).

* :func:`natural_periods` — coupled and decoupled natural periods of heave, roll and pitch, damping
  ratios and the time constants of surge, sway and yaw (MSS ``shipPeriods``/``vesselPeriods``/
  ``DPperiods``);
"""

from .coefficients import Coefficients, coefficients
from .periods import Mode, Periods, natural_periods

__all__ = ["Coefficients", "coefficients", "Mode", "Periods", "natural_periods"]
