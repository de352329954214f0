"""What a file is from its first bytes (no third-party import: the CLI's kind check and the
readers' format detection both use it)."""

from __future__ import annotations

import os

NETCDF_MAGIC = (b"CDF\x01", b"CDF\x02", b"CDF\x05", b"\x89HDF")  # netCDF-3 classic/64-bit/CDF-5, netCDF-4 (HDF5)


def is_netcdf(path) -> bool:
    """True for a netCDF (3 or 4) file; False for folders, other files and unreadable paths."""
    if os.path.isdir(path):
        return False
    try:
        with open(path, "rb") as handle:
            return handle.read(4) in NETCDF_MAGIC
    except OSError:
        return False
