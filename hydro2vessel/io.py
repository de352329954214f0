"""netCDF storage of vessel datasets: capytaine's complex layout, atomic writes.

Complex variables are stored as real variables with a leading ``complex`` dimension whose
coordinate is ``["re", "im"]`` (capytaine's layout), so capytaine users and plain netCDF tools can
read the files. ``load(save(ds))`` gives back an identical dataset.
"""

from __future__ import annotations

import contextlib
import os
import tempfile

import numpy as np
import xarray as xr

from .errors import Hydro2VesselError

COMPLEX_DIM = "complex"


def _temporary_next_to(path: str, suffix: str) -> str:
    """An empty temporary file in the target's folder (so the final rename is atomic), with the
    permissions a plain ``open(path, "w")`` would give (mkstemp makes it 0600)."""
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    handle, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=suffix, dir=directory)
    os.close(handle)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    return tmp


def fsync_file(path: str) -> None:
    """Flush a written file's data to the disk (before it is renamed over its target)."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def fsync_directory(path: str) -> None:
    """Make a rename in ``path``'s folder durable (POSIX; folders cannot be opened on Windows)."""
    try:
        fd = os.open(os.path.dirname(os.path.abspath(path)) or ".", os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass  # some file systems refuse fsync on a folder; the data themselves were synced
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path, suffix: str | None = None):
    """Yield a temporary path next to ``path``; rename it over ``path`` only on success.

    An exception (or an interrupt) inside the block removes the temporary file, so a failed
    write never leaves a partial or corrupt output behind. The file is fsynced before the rename
    and its folder after it, so that a power loss leaves the old file or the new one, never an
    empty one.
    """
    path = os.fspath(path)
    tmp = _temporary_next_to(path, suffix or ".tmp")
    try:
        yield tmp
        fsync_file(tmp)
        os.replace(tmp, path)
        fsync_directory(path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.remove(tmp)
        raise


@contextlib.contextmanager
def atomic_paths(paths):
    """:func:`atomic_path` for a set of files that belong together (e.g. WAMIT's .1 .3 .hst).

    Yields one temporary path per target. Only when the block succeeds are they renamed over
    the targets; should a rename fail, the targets already replaced are restored from backups,
    so the set is never left half old, half new (or half written).
    """
    targets = [os.path.abspath(os.fspath(p)) for p in paths]
    temporaries = []
    try:
        for target in targets:
            temporaries.append(_temporary_next_to(target, ".tmp"))
        yield list(temporaries)
        for tmp in temporaries:
            fsync_file(tmp)
        backups, done = {}, []
        try:
            for target in targets:
                if os.path.exists(target):
                    handle, backup = tempfile.mkstemp(prefix="." + os.path.basename(target) + ".",
                                                      suffix=".bak", dir=os.path.dirname(target))
                    os.close(handle)
                    try:
                        os.replace(target, backup)
                    except BaseException:
                        os.remove(backup)
                        raise
                    backups[target] = backup
            for tmp, target in zip(temporaries, targets):
                os.replace(tmp, target)
                done.append(target)
        except BaseException:
            for target in done:
                with contextlib.suppress(OSError):
                    os.remove(target)
            for target, backup in backups.items():
                with contextlib.suppress(OSError):
                    os.replace(backup, target)
            raise
        for folder in {os.path.dirname(t) for t in targets}:
            fsync_directory(os.path.join(folder, "x"))
        for backup in backups.values():
            with contextlib.suppress(OSError):
                os.remove(backup)
    finally:
        for tmp in temporaries:
            with contextlib.suppress(FileNotFoundError):
                os.remove(tmp)


def read_text(path, what: str) -> str:
    """The text of a small input file (scenario, grid, ...); a missing file is a user error."""
    origin = os.fspath(path)
    try:
        with open(origin, encoding="utf-8") as handle:
            return handle.read()
    except FileNotFoundError:
        raise Hydro2VesselError(f"{origin}: no such {what}") from None


def write_text_atomic(path, text: str) -> None:
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8") as handle:
            handle.write(text)


def _check_attrs(name: str, attrs: dict) -> None:
    for key, value in attrs.items():
        ok = isinstance(value, (str, int, float, np.integer, np.floating)) and not isinstance(value, bool)
        ok = ok or (isinstance(value, np.ndarray) and value.dtype.kind in "iuf")
        if not ok:
            raise TypeError(f"attribute {key!r} of {name} has type {type(value).__name__}, which netCDF "
                            "cannot round-trip; use hydro2vessel.dataset.set_attrs")


def encode_complex(ds: xr.Dataset) -> xr.Dataset:
    """Split complex variables into a leading ``complex`` dimension (re, im)."""
    out = ds.copy()
    complex_names = [n for n, v in ds.variables.items() if np.iscomplexobj(v.values)]
    for name in complex_names:
        var = ds[name]
        stacked = np.stack([var.values.real, var.values.imag])
        out[name] = xr.Variable((COMPLEX_DIM,) + var.dims, stacked, var.attrs)
    if complex_names:
        out = out.assign_coords({COMPLEX_DIM: (COMPLEX_DIM, np.array(["re", "im"], dtype=object))})
    return out


def decode_complex(ds: xr.Dataset) -> xr.Dataset:
    """Inverse of :func:`encode_complex`; also accepts capytaine files."""
    if COMPLEX_DIM not in ds.dims:
        return ds
    out = ds.copy()
    labels = [str(v) for v in ds[COMPLEX_DIM].values] if COMPLEX_DIM in ds.coords else ["re", "im"]
    re, im = labels.index("re"), labels.index("im")
    for name, var in ds.data_vars.items():
        if COMPLEX_DIM in var.dims:
            real = var.isel({COMPLEX_DIM: re}).values
            imag = var.isel({COMPLEX_DIM: im}).values
            dims = tuple(d for d in var.dims if d != COMPLEX_DIM)
            # assembled part by part: real + 1j * imag would turn an infinite imaginary part
            # into a NaN real part (inf * 0j)
            values = np.empty(real.shape, dtype=np.result_type(real.dtype, imag.dtype, np.complex64))
            values.real, values.imag = real, imag
            out[name] = xr.Variable(dims, values, var.attrs)
    return out.drop_vars(COMPLEX_DIM, errors="ignore")


def _string_encoding(ds: xr.Dataset) -> dict:
    return {name: {"dtype": str} for name, var in ds.variables.items() if var.dtype.kind in "OU"}


def write_netcdf4(ds: xr.Dataset, path, encoding: dict | None = None) -> None:
    """``ds.to_netcdf(path, engine="netcdf4", format="NETCDF4", encoding=encoding)`` through
    xarray's netCDF4 store with xarray's own netCDF-C/HDF5 locks given: ``to_netcdf`` asks dask for
    its scheduler to choose a write lock, and with dask installed that imports dask.distributed
    (about 0.5 s of a CLI process). The data are in memory (no chunks), so nothing is deferred."""
    try:
        from xarray.backends import NetCDF4DataStore
        from xarray.backends.locks import HDF5_LOCK, NETCDFC_LOCK, combine_locks
    except ImportError:   # xarray moved its store internals: the public writer, slower to import
        ds.to_netcdf(os.fspath(path), engine="netcdf4", format="NETCDF4", encoding=encoding)
        return
    with NetCDF4DataStore.open(os.fspath(path), mode="w", format="NETCDF4",
                               lock=combine_locks([NETCDFC_LOCK, HDF5_LOCK])) as store:
        ds.dump_to_store(store, encoding=encoding or {})


def save(ds: xr.Dataset, path) -> None:
    """Write a vessel dataset to netCDF-4 atomically (temporary file, then rename)."""
    _check_attrs("the dataset", ds.attrs)
    for name, var in ds.variables.items():
        _check_attrs(name, var.attrs)
    encoded = encode_complex(ds)
    with atomic_path(path, suffix=".nc.tmp") as tmp:
        write_netcdf4(encoded, tmp, _string_encoding(encoded))


def load(path) -> xr.Dataset:
    """Read a vessel dataset written by :func:`save` (fully into memory; the file is closed)."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise Hydro2VesselError(f"{path}: no such file")
    try:
        with xr.open_dataset(path, engine="netcdf4") as handle:
            ds = handle.load()
    except OSError as exc:
        raise Hydro2VesselError(f"{path}: not a readable netCDF file ({exc})") from None
    return decode_complex(ds)
