"""HAMS's WAMIT-format output (``formats/hams.md``, ``wamit.md`` P7).

HAMS writes ``Output/Wamit_format/*.1 .3 .hst`` in WAMIT's layout and non-dimensionalisation, but
with the opposite sign of the imaginary part of the excitation (HAMS issue #26). This module is a
thin layer over the WAMIT reader (``source_code="hams"``: ``.3`` conjugated, non-period files
refused). It claims files only inside a HAMS ``Output/Wamit_format`` folder, or when the format is
named explicitly, so that WAMIT's own files keep being read as WAMIT's.

From ``Input/ControlFile.in`` (when the case folder has it) it takes the water depth (negative =
infinite), the output frequency type (only 4 = period is accepted) and ``Reference_body_length``
as the length scale. These keys follow HAMS's example control files (unverified: no fixture).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import TextIO

import numpy as np
import xarray as xr

from ... import dataset as dsm
from ...errors import FormatError, ParseError
from . import reader as wamit
from .._text import Lines, open_text, to_float
from ..assemble import assemble
from ..case import SourceCase

PERIOD_OUTPUT = 4   # HAMS output frequency types: 1, 2 wavenumbers, 3 frequency, 4 period, 5 wavelength
_KEYS = {"water_depth": r"Waterdepth", "output_frequency_type": r"Output_frequency_type",
         "length_scale": r"Reference_body_length"}


END_MARK = "END HAMS CONTROL FILE"


def hams_case_root(path) -> Path | None:
    """The HAMS case folder when ``path`` is (a file in) its ``Output/Wamit_format`` folder."""
    path = Path(path)
    folder = path if path.is_dir() else path.parent
    if folder.name.lower() == "wamit_format" and folder.parent.name.lower() == "output":
        return folder.parent.parent
    return None


def can_read(path) -> bool:
    """True only for WAMIT-format files inside a HAMS ``Output/Wamit_format`` folder."""
    return hams_case_root(path) is not None and wamit.can_read(path)


def control_file(path) -> Path | None:
    """The case's ``Input/ControlFile.in``, when ``path`` is in a HAMS case that has one."""
    root = hams_case_root(path)
    if root is None or not (root / "Input").is_dir():
        return None
    return next((p for p in (root / "Input").iterdir() if p.name.lower() == "controlfile.in"), None)


def case_paths(path) -> list[Path]:
    """The WAMIT-format files of the case and its control file."""
    control = control_file(path)
    return list(wamit.case_files(path).values()) + ([control] if control else [])


def parse_control(stream: TextIO) -> dict:
    """The keys of ``ControlFile.in`` this reader uses: ``water_depth`` (inf when negative),
    ``output_frequency_type``, ``length_scale``; absent keys are left out. Reading stops at the
    ``----End HAMS Control file----`` line, as HAMS's own reader does (HAMS's example and
    certification cases explain the frequency-type options in free text after it); ``#`` lines
    are section marks."""
    reader = Lines.from_stream(stream)
    out = {}
    for number, line in enumerate(reader.lines, start=1):
        if END_MARK in line.upper():
            break  # HAMS stops here; its example files explain the options after this line
        if line.lstrip().startswith("#"):
            continue
        for key, label in _KEYS.items():
            if m := re.match(r"^\s*" + label + r"\b[\s:=]*(\S+)", line, re.IGNORECASE):
                try:
                    value = to_float(m.group(1))
                except ValueError:
                    raise ParseError(reader.name, number, f"a number after {label}", repr(m.group(1))) from None
                if not np.isfinite(value):
                    raise ParseError(reader.name, number, f"a finite number after {label}", repr(m.group(1)))
                out[key] = value
    if "water_depth" in out and out["water_depth"] <= 0:
        out["water_depth"] = np.inf
    return out


def open_case(path, *, rho: float | None = None, g: float | None = None, water_depth: float | None = None,
              length_scale: float | None = None, **options) -> SourceCase:
    """Read HAMS's WAMIT-format output (any of its files, or the ``Wamit_format`` folder).

    ``rho`` and ``g`` are needed (HAMS's numeric files do not give them); ``water_depth`` and
    ``length_scale`` default to ``Input/ControlFile.in`` when it exists, else deep water and 1.
    Further options go to :func:`hydro2vessel.formats.wamit.reader.open_case`.
    """
    control = {}
    control_path = control_file(path)
    if control_path is not None:
        with open_text(control_path) as handle:
            control = parse_control(handle)
        kind = control.get("output_frequency_type")
        if kind is not None and int(kind) != PERIOD_OUTPUT:
            raise FormatError(f"{control_path}: Output_frequency_type = {int(kind)}; only period output (4) has "
                              "an unambiguous meaning of the limit lines: rerun HAMS with period output")
    depth = water_depth if water_depth is not None else control.get("water_depth")
    scale = length_scale if length_scale is not None else control.get("length_scale")
    case = wamit.open_case(path, rho=rho, g=g, length_scale=scale, water_depth=depth, source_code="hams", **options)
    if control_path is not None:
        case.source_files.append(dsm.file_record(control_path))
        case.notes.append(f"HAMS {control_path.name}: " + ", ".join(f"{k} = {v:g}" for k, v in control.items()))
    else:
        case.notes.append("HAMS: no Input/ControlFile.in; output taken as periods (the only accepted type)")
    return case


def read(path, **options) -> xr.Dataset:
    """:func:`open_case`, assembled: the canonical dataset about the source's origin."""
    return assemble(open_case(path, **options))
