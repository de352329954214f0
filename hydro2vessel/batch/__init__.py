"""Batch work: many cases of one scenario over a grid, and convert/fit over many inputs.

:func:`run_batch` runs a scenario over a grid of swept keys (``hydro2vessel batch``) on the
serial executor or a dask cluster (:func:`make_executor`); :mod:`.files` converts or fits many
inputs on the same machinery.
"""

from .executor import make_executor
from .grid import Grid, load_grid
from .run import run_batch

__all__ = ["Grid", "load_grid", "make_executor", "run_batch"]
