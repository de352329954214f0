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
    "hams": "hydro2vessel.formats.wamit.hams",
    "wamit": "hydro2vessel.formats.wamit.reader",
    "veres": "hydro2vessel.formats.veres.reader",
    "seaway": "hydro2vessel.formats.veres.seaway",
    "capytaine": "hydro2vessel.formats.capytaine.reader",
    "nemoh": "hydro2vessel.formats.nemoh.reader",
    "aqwa": "hydro2vessel.formats.aqwa.reader",
}


def format_module(name: str):
    try:
        return importlib.import_module(FORMATS[name])
    except KeyError:
        raise FormatError(f"unknown format {name!r}; known formats: {', '.join(FORMATS)}") from None


def detect_format(path) -> str:
    """The name of the format that can read ``path`` (file or folder; for a list of files, the
    format of the first one; its reader checks the others)."""
    if isinstance(path, (list, tuple)):
        if not path:
            raise FormatError("no input files")
        return detect_format(path[0])
    path = Path(path)
    if not path.exists():
        raise FormatError(f"{path}: no such file or folder")
    matches = [name for name in FORMATS if format_module(name).can_read(path)]
    if not matches:
        raise FormatError(f"{path}: not a file of a known format ({', '.join(FORMATS)}); "
                          "use --format to say which it is")
    return matches[0]


def case_paths(path, format: str | None = None) -> list[Path]:
    """Every file the reader of ``path``'s case consumes (so that an output is never written over
    one of them): a module's ``case_paths`` or ``case_files``, else the file itself."""
    if isinstance(path, (list, tuple)):
        return [p for item in path for p in case_paths(item, format)]
    module = format_module(format or detect_format(path))
    if hasattr(module, "case_paths"):
        found = list(module.case_paths(path))
    elif hasattr(module, "case_files"):
        found = list(module.case_files(path).values())
    else:
        found = []
    return found + ([Path(path)] if Path(path).is_file() else [])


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
         surge_estimate=None, viscous=None, **options) -> xr.Dataset:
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
    surge_estimate: ``"none"`` or ``"soding"`` for strip-theory data without surge added mass and
        damping (:func:`hydro2vessel.completion.estimate_surge`); default: the particulars'
        ``[surge_estimate]``, else ``"none"``.
    viscous: ``{"time_constants": {"Surge": s, ...}, "damping_ratios": {"Roll": zeta, ...}}``
        (:func:`hydro2vessel.completion.add_viscous_damping`); default: the particulars'
        ``[viscous_damping]``, else none.
    options: passed to the format's reader (e.g. ``rho``, ``g`` for WAMIT).
    """
    from ..completion import finish  # the shared post-processing steps

    name = format or detect_format(path)
    module = format_module(name)
    if isinstance(path, (list, tuple)) and not getattr(module, "READS_FILE_LISTS", False):
        path = _one_case(path, module)
    _check_options(name, module.read, options)
    ds = module.read([os.fspath(p) for p in path] if isinstance(path, (list, tuple)) else os.fspath(path),
                     **options)
    return finish(ds, reference=reference, mirror=mirror, particulars=particulars,
                  surge_estimate=surge_estimate, viscous=viscous)


def _one_case(paths, module):
    """For formats whose reader takes one path (and finds the case's other files itself), a list
    of inputs must name files of one case: return the first one. Readers that take an explicit
    list of files (``READS_FILE_LISTS = True``, e.g. VERES: "only these files") get the list."""
    paths = [Path(p) for p in paths]
    if not paths:
        raise FormatError("no input given")
    first = paths[0]
    if len(paths) > 1:
        if not hasattr(module, "case_files"):
            raise FormatError(f"{module.__name__.rsplit('.', 1)[-1]} reads one input file: give one")
        members = {Path(p).resolve() for p in module.case_files(first).values()}
        strangers = [str(p) for p in paths[1:] if p.resolve() not in members and p.resolve() != first.resolve()]
        if strangers:
            raise FormatError(f"{', '.join(strangers)}: not part of the case of {first}; give the files of one "
                              "case (or use 'hydro2vessel batch' for several cases)")
    return first
