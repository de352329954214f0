"""Fluid-memory identification: state-space models of the radiation force (``fluid-memory.md``)."""

from .statespace import (assemble_mimo, frequency_response, radiation_state_space,
                         store_state_space)

__all__ = ["assemble_mimo", "frequency_response", "radiation_state_space", "store_state_space"]
