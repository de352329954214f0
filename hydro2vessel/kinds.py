"""What kind of file a command was given, from the file's own content (never its name).

hydro2vessel's commands read four kinds of its own netCDF files and the outputs of hydrodynamic
codes::

    vessel       a canonical vessel dataset              made by  hydro2vessel convert
    fitted       a vessel dataset with its memory model  made by  hydro2vessel fit
    simulation   a time-domain simulation output         made by  hydro2vessel simulate
    batch        the statistics of a batch over a grid   made by  hydro2vessel batch
    hydro        a hydrodynamic code's output (WAMIT, VERES, SEAWAY, capytaine, Nemoh, AQWA, HAMS)

Every command checks its input once, at its entry, with :func:`open_input` (one line)::

    ds = open_input(path, "fit", VESSEL)                    # a vessel dataset, fitted or not
    ds = open_input(path, "simulate --vessel", FITTED)      # only a fitted one
    ds = open_input(path, "info", VESSEL, HYDRO, read=h2v.read)

A file of another kind is refused with a message that says what the file is, what the command
needs and which command makes it (a :class:`~hydro2vessel.errors.KindError`, exit code 2).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from .errors import KindError
from .filetype import is_netcdf

VESSEL, FITTED, SIMULATION, BATCH, HYDRO = "vessel", "fitted", "simulation", "batch", "hydro"
UNKNOWN_NETCDF, UNKNOWN = "netcdf", "unknown"

SIMULATION_TITLE = "hydro2vessel time-domain simulation"
BATCH_TITLE = "hydro2vessel batch results"


@dataclass(frozen=True)
class Kind:
    description: str      # "a vessel dataset with a fitted memory model"
    made_by: str          # how to make one


KINDS = {
    VESSEL: Kind("a vessel dataset (hydrodynamic data in hydro2vessel's canonical form)",
                 "hydro2vessel convert HYDRO_OUTPUT -o VESSEL.nc"),
    FITTED: Kind("a vessel dataset with a fitted fluid-memory model",
                 "hydro2vessel fit VESSEL.nc -o FITTED.nc"),
    SIMULATION: Kind("a time-domain simulation output", "hydro2vessel simulate SCENARIO.toml -o RUN.nc"),
    BATCH: Kind("the results of a batch over a grid", "hydro2vessel batch SCENARIO.toml --grid GRID.toml -o RESULTS.nc"),
    HYDRO: Kind("the output of a hydrodynamic code (WAMIT, ShipX VERES, SEAWAY, capytaine, Nemoh, AQWA, HAMS)",
                "your hydrodynamic code"),
    UNKNOWN_NETCDF: Kind("a netCDF file that is neither a hydro2vessel file nor capytaine results", ""),
    UNKNOWN: Kind("not a file hydro2vessel knows (no hydro2vessel netCDF, no known hydrodynamic format)", ""),
}


def kind_of_dataset(ds) -> str:
    """The kind of an opened netCDF dataset, from its attributes and variables."""
    title = str(ds.attrs.get("title", ""))
    if title == SIMULATION_TITLE or ("time" in ds.dims and "eta" in ds.variables):
        return SIMULATION
    if title == BATCH_TITLE or "eta_std" in ds.variables:
        return BATCH
    ours = "hydro2vessel" in str(ds.attrs.get("Conventions", "")) or "hydro2vessel_version" in ds.attrs
    if ours and "influenced_dof" in ds.dims:
        if "radiation_model_A" in ds.variables:
            return FITTED
        return VESSEL
    return UNKNOWN_NETCDF


@dataclass(frozen=True)
class Header:
    """What :func:`kind_of_dataset` reads of a netCDF file, without its data."""

    attrs: dict
    dims: frozenset
    variables: frozenset


def netcdf_header(path) -> Header | None:
    """The global attributes, dimension and variable names of a netCDF file, read with netCDF4
    alone (no data decoded, no xarray); None when it cannot be opened."""
    if not is_netcdf(path):
        return None
    import netCDF4

    try:
        with netCDF4.Dataset(os.fspath(path), "r") as handle:
            return Header({name: handle.getncattr(name) for name in handle.ncattrs()}, frozenset(handle.dimensions),
                          frozenset(handle.variables))
    except (OSError, RuntimeError, ValueError, KeyError):
        return None


def own_kind(path) -> str | None:
    """The kind of one of hydro2vessel's own netCDF files (vessel, fitted, simulation, batch) from
    its header alone, else None (not netCDF, unreadable, or another netCDF)."""
    header = netcdf_header(path)
    kind = kind_of_dataset(header) if header is not None else UNKNOWN_NETCDF
    return None if kind == UNKNOWN_NETCDF else kind


def kind_of_file(path) -> tuple[str, object]:
    """``(kind, dataset)`` of a file or folder; the dataset is the loaded hydro2vessel netCDF
    (None for other kinds). For ``hydro`` the second item is the format name. A netCDF file is
    recognised from its header (:func:`own_kind`); only hydro2vessel's own files are loaded, and
    only other netCDF files are offered to the capytaine reader."""
    from .formats import get_format, readers

    path = os.fspath(path)
    if is_netcdf(path):
        if own_kind(path) is not None:
            from .io import load

            try:
                ds = load(path)
            except Exception:  # noqa: BLE001 - unreadable netCDF: a reader may still claim it
                ds = None
            if ds is not None:
                kind = kind_of_dataset(ds)
                if kind != UNKNOWN_NETCDF:
                    return kind, ds
        if get_format("capytaine").guess_can_open(Path(path)):
            return HYDRO, "capytaine"
        return UNKNOWN_NETCDF, None
    for name in readers():
        if name == "capytaine":
            continue
        try:
            if get_format(name).guess_can_open(Path(path)):
                return HYDRO, name
        except Exception:  # noqa: BLE001 - a reader that cannot tell does not claim the file
            continue
    return UNKNOWN, None


def describe(kind: str, detail=None, path=None) -> str:
    text = KINDS[kind].description
    if kind == HYDRO and isinstance(detail, str):
        text = f"{detail} output (a hydrodynamic code's)"
    elif kind == UNKNOWN and path is not None and os.fspath(path).lower().endswith(".nc"):
        text = "not a readable netCDF file (it does not start like one), " + text
    return text


def refusal(path, kind: str, command: str, accepted, detail=None) -> str:
    """The message for ``path`` of ``kind`` given to ``command``, which reads ``accepted``."""
    wanted = [k for k in accepted if k != FITTED or VESSEL not in accepted]
    needs = " or ".join(KINDS[k].description for k in wanted)
    if VESSEL in accepted and FITTED in accepted:
        needs = needs.replace("a vessel dataset", "a vessel dataset (fitted or not)", 1)
    makers = "; ".join(f"'{KINDS[k].made_by}'" for k in wanted if KINDS[k].made_by and k != HYDRO)
    text = f"{path} is {describe(kind, detail, path)}; 'hydro2vessel {command}' needs {needs}"
    if makers:
        text += f": make one with {makers}"
    if kind == VESSEL and FITTED in accepted and VESSEL not in accepted:
        text += " (this file is the input of that command)"
    return text


def open_input(path, command: str, *accepted: str, read=None):
    """Check the kind of ``path`` for ``command`` and return its content: the loaded dataset for
    hydro2vessel's own files, ``read(path)`` for a hydrodynamic code's output (when ``HYDRO`` is
    accepted). Anything else raises :class:`KindError` naming the kind and the command that
    makes the right one. ``VESSEL`` accepts fitted vessel datasets too."""
    if not os.path.exists(os.fspath(path)):
        raise FileNotFoundError(f"{path}: no such file or folder")
    kind, content = kind_of_file(path)
    if HYDRO in accepted and read is not None and kind in (UNKNOWN, UNKNOWN_NETCDF):
        return read(path)  # the reader names what it expected, file and line (a damaged file)
    ok = kind in accepted or (kind == FITTED and VESSEL in accepted)
    if not ok:
        raise KindError(refusal(path, kind, command, accepted, content), kind=kind)
    if kind == HYDRO:
        return read(path) if read is not None else content
    return content


def refuse_own_files(paths, command: str) -> None:
    """For commands that read hydrodynamic output (convert): hydro2vessel's own files are refused
    with what they are; anything else goes to the readers, whose errors are the precise ones."""
    for path in paths if isinstance(paths, (list, tuple)) else [paths]:
        if is_netcdf(path):
            kind, _ = kind_of_file(path)
            if kind in (VESSEL, FITTED, SIMULATION, BATCH):
                message = (f"{path} is {describe(kind)}, already a hydro2vessel file; 'hydro2vessel {command}' "
                           f"needs {KINDS[HYDRO].description}")
                if kind in (VESSEL, FITTED):
                    message += " (give this file directly to info, check, fit, plot, report or export)"
                raise KindError(message, kind=kind)


def require_dataset(ds, origin, command: str, *accepted: str):
    """:func:`open_input` for a dataset already in memory (library entry points)."""
    kind = kind_of_dataset(ds)
    if not (kind in accepted or (kind == FITTED and VESSEL in accepted)):
        raise KindError(refusal(origin, kind, command, accepted), kind=kind)
    return ds
