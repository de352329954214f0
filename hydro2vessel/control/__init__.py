"""Models for control design from a canonical vessel dataset (``docs/control-models.md``).

* :func:`natural_periods` — coupled and decoupled natural periods of heave, roll and pitch, damping
  ratios, the complex natural frequency of the free decay, and the time constants of surge, sway
  and yaw (MSS ``shipPeriods``/``vesselPeriods``/``DPperiods``); :func:`loading_conditions` —
  the periods against GM_T, GM_L and draught (MSS ``loadcond``, computed);
* :func:`equivalent_matrices` / :func:`add_maneuvering_model` — the manoeuvring model's A_eq and
  B_eq (MSS ``computeManeuveringModel``);
* :func:`control_plant_model` — the DP control-plant model (M, D, bias and wave-frequency model),
  written by :meth:`ControlPlantModel.write` and read by :func:`read_control_model`.
"""

from .coefficients import Coefficients, coefficients
from .maneuvering import add_maneuvering_model, equivalent_matrices
from .periods import Mode, Periods, loading_conditions, natural_periods
from .plant import ControlPlantModel, SeaState, control_plant_model, read_control_model

__all__ = ["Coefficients", "coefficients", "Mode", "Periods", "natural_periods", "loading_conditions",
           "equivalent_matrices", "add_maneuvering_model", "ControlPlantModel", "SeaState", "control_plant_model",
           "read_control_model"]
