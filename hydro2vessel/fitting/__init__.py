"""Fluid-memory identification: state-space models of the radiation force (``fluid-memory.md``).

``fit(ds)`` identifies every coupling and forward speed (FDI by default, the Hankel route for
comparison) and returns the dataset with the models; ``kramers_kronig(ds)`` measures the A–B
consistency of the data per coupling.
"""

from .identification import fit
from .kramers_kronig import kramers_kronig
from .statespace import (assemble_mimo, frequency_response, radiation_state_space,
                         store_state_space)

__all__ = ["fit", "kramers_kronig", "assemble_mimo", "frequency_response", "radiation_state_space",
           "store_state_space"]
