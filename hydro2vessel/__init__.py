"""hydro2vessel: hydrodynamic-code outputs to simulation-ready vessel models.

>>> import hydro2vessel as h2v
>>> ds = h2v.read("tanker.out", particulars={"vessel": {"Lpp": 246, "beam": 46, "draught": 10}})
>>> h2v.save(ds, "tanker.nc")
"""

from ._version import __version__
from .io import load, save
from .formats import read
from .validation import validate

__all__ = ["__version__", "read", "save", "load", "validate"]
