"""hydro2vessel: hydrodynamic-code outputs to simulation-ready vessel models.

>>> import hydro2vessel as h2v
>>> ds = h2v.read("tanker.out", particulars={"vessel": {"Lpp": 246, "beam": 46, "draught": 10}})
>>> h2v.save(ds, "tanker.nc")
>>> h2v.write(ds, "tanker.mat", format="mss")       # any writer of h2v.list_formats()
"""

from ._version import __version__
from .io import load, save
from .formats import list_formats, read, write
from .validation import validate

__all__ = ["__version__", "list_formats", "read", "write", "save", "load", "validate"]
