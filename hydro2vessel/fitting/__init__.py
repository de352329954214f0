"""Fluid-memory identification: state-space models of the radiation force (``fluid-memory.md``).

``fit(ds)`` identifies every coupling and forward speed (by default vector fitting with common
poles per DOF group, accepted when the vessel's motion RAOs follow the data's; the per-coupling FDI
and the Hankel route as options) and returns the dataset with the models; ``response_error(ds)``
is the response metric of a fitted dataset; ``kramers_kronig(ds)`` measures the A–B consistency
of the data per coupling.
"""

from .kramers_kronig import kramers_kronig
from .response import response_error
from .statespace import (assemble_mimo, coupling_transfer_functions, frequency_response, radiation_state_space,
                         store_state_space)


def __getattr__(name):
    """``fit`` on first use (PEP 562): the identification (scipy.optimize) is not imported by the
    simulator, which needs only the state-space helpers."""
    if name == "fit":
        from .identification import fit
        return fit
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = ["fit", "kramers_kronig", "response_error", "assemble_mimo", "coupling_transfer_functions",
           "frequency_response", "radiation_state_space", "store_state_space"]
