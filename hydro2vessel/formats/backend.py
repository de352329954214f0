"""hydro2vessel as an xarray backend: ``xr.open_dataset("tanker.out", engine="hydro2vessel")``.

The entry point (``[project.entry-points."xarray.backends"]`` in ``pyproject.toml``) names
:class:`Hydro2VesselBackendEntrypoint`; xarray finds it once the package is installed. Opening a
file this way is :func:`hydro2vessel.read` (format detection, assembly, finishing) and returns the
same canonical vessel dataset; the keyword arguments are :func:`~hydro2vessel.formats.registry.read`'s
(``format``, ``reference``, ``mirror``, ``particulars``, ``surge_estimate``, ``viscous``) plus the
reader's options (``hydro2vessel formats`` lists them), passed as ``backend_kwargs`` or directly.
"""

from __future__ import annotations

import os
from typing import Any, ClassVar
from collections.abc import Iterable

import xarray as xr
from xarray.backends import BackendEntrypoint

from ..errors import Hydro2VesselError
from .registry import detect_format, read

FINISH_PARAMETERS = ("format", "reference", "mirror", "particulars", "surge_estimate", "viscous")


class Hydro2VesselBackendEntrypoint(BackendEntrypoint):
    """Every hydrodynamic format hydro2vessel reads, as one xarray engine."""

    description: ClassVar[str] = ("Hydrodynamic-code outputs (WAMIT, HAMS, VERES, SEAWAY, capytaine, Nemoh, AQWA, "
                                  "MSS .mat) as hydro2vessel's canonical vessel dataset")
    url: ClassVar[str] = "docs/formats/README.md (hydro2vessel repository; no project URL is declared yet)"
    # explicit: open_dataset takes the readers' options as **options, which xarray cannot inspect
    open_dataset_parameters: ClassVar[tuple | None] = ("filename_or_obj", "drop_variables") + FINISH_PARAMETERS

    def open_dataset(self, filename_or_obj: Any, *, drop_variables: str | Iterable[str] | None = None,
                     **options: Any) -> xr.Dataset:
        """The canonical vessel dataset of the case ``filename_or_obj`` names (a path)."""
        ds = read(_path(filename_or_obj), **options)
        if drop_variables is not None:
            names = [drop_variables] if isinstance(drop_variables, str) else list(drop_variables)
            ds = ds.drop_vars(names, errors="ignore")
        return ds

    def guess_can_open(self, filename_or_obj: Any) -> bool:
        """True when a hydro2vessel reader claims the file or folder (never raises)."""
        try:
            detect_format(_path(filename_or_obj))
        except (Hydro2VesselError, TypeError, OSError, ValueError):
            return False
        return True


def _path(filename_or_obj: Any) -> str:
    """The readers take paths (several formats are sets of files), not open file objects."""
    try:
        return os.fspath(filename_or_obj)
    except TypeError:
        raise TypeError(f"the hydro2vessel engine opens paths, not {type(filename_or_obj).__name__} objects "
                        "(a case is often several files)") from None
