"""Importers, one module per source format, registered in one place.

Each format module exposes ``can_read(path) -> bool`` and ``read(path, **options) -> Dataset``
(canonical axes, the source's own reference point). :func:`read` picks the format, then applies
the steps every import shares (:func:`finish`): particulars, reference point, heading mirroring,
encounter frequency.
"""

from __future__ import annotations

import importlib
import inspect
import os
from pathlib import Path

import xarray as xr

from ..errors import FormatError

# name -> module (imported lazily so that a broken optional importer cannot break the others)
# Detection tries them in this order: HAMS claims only its Output/Wamit_format folders, so it
# comes before WAMIT, whose reader would accept those files too.
FORMATS: dict[str, str] = {
    "hams": "hydro2vessel.parsers.hams",
    "wamit": "hydro2vessel.parsers.wamit",
    "capytaine": "hydro2vessel.parsers.capytaine",
    "nemoh": "hydro2vessel.parsers.nemoh",
    "aqwa": "hydro2vessel.parsers.aqwa",
}


def format_module(name: str):
    try:
        return importlib.import_module(FORMATS[name])
    except KeyError:
        raise FormatError(f"unknown format {name!r}; known formats: {', '.join(FORMATS)}") from None


def detect_format(path) -> str:
    """The name of the format that can read ``path`` (file or folder)."""
    path = Path(path)
    if not path.exists():
        raise FormatError(f"{path}: no such file or folder")
    matches = [name for name in FORMATS if format_module(name).can_read(path)]
    if not matches:
        raise FormatError(f"{path}: not a file of a known format ({', '.join(FORMATS)}); "
                          "use --format to say which it is")
    return matches[0]


def _check_options(name: str, reader, options: dict) -> None:
    """Unknown reader options are a user error (named), not an internal one."""
    parameters = inspect.signature(reader).parameters
    if any(p.kind is p.VAR_KEYWORD for p in parameters.values()):
        return
    known = [k for k, p in parameters.items() if p.kind is p.KEYWORD_ONLY]
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise FormatError(f"the {name} reader has no option {', '.join(unknown)}; its options: {', '.join(known)}")


def read(path, format: str | None = None, *, reference="co", mirror="auto", particulars=None,
         **options) -> xr.Dataset:
    """Read hydrodynamic output into a canonical vessel dataset.

    Parameters
    ----------
    path: a file of the case (or a folder; for formats made of several files, any one of them).
    format: the format name (see :data:`FORMATS`); detected from the files when omitted.
    reference: ``"co"`` (default for one body), ``"cg"``, ``"source"`` (the source's own point;
        the default for several bodies) or three coordinates (m, relative to CO, canonical axes).
    mirror: ``"auto"`` completes the heading circle when the data cover one half and the hull is
        declared or shown symmetric; ``True`` requires it; ``False`` never mirrors.
    particulars: a mapping or a TOML file of vessel particulars (see ``templates/particulars.toml``).
    options: passed to the format's reader (e.g. ``rho``, ``g`` for WAMIT).
    """
    from ..completion import finish  # the shared post-processing steps

    name = format or detect_format(path)
    module = format_module(name)
    _check_options(name, module.read, options)
    ds = module.read(os.fspath(path), **options)
    return finish(ds, reference=reference, mirror=mirror, particulars=particulars)
