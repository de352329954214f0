"""Re-export: the single-threaded BLAS block is shared by the simulator, the fit and batch runs."""

from .._blas import single_threaded_blas  # noqa: F401
