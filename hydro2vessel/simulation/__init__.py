"""Time-domain simulation of vessels from canonical datasets (``docs/simulation.md``).

>>> from hydro2vessel.simulation import simulate
>>> run = simulate("scenario.toml")            # or simulate(mapping, vessel=dataset)
"""

from .model import CumminsModel
from .api import simulate
from .spectra import make_spectrum
from .waves import discretise, propagation_from_coming_from, regular

__all__ = ["CumminsModel", "simulate", "make_spectrum", "discretise", "regular", "propagation_from_coming_from"]
