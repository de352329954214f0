"""WAMIT's files (``formats/wamit.md``): the reader (WAMIT's own output, and capytaine's and HAMS's
WAMIT-format files), the writer of the numeric files, and their shared conventions table."""

from __future__ import annotations

from pathlib import Path

from ..base import Format, Option, has_extension
from . import hams, reader, writer
from .conventions import EXTENSIONS, NUMERIC_EXTENSIONS, SOURCE_CODES

_CONSTANTS = (
    Option("rho", None, "water density, kg/m3, when the .out/.frc/.mmx do not give it (WAMIT 7 .out files, "
           ".frc alternative 1)", float),
    Option("g", None, "gravity, m/s2, when no .out or .mmx gives it", float),
    Option("length_scale", None, "ULEN, m, when no .out/.mmx gives it (default then 1, recorded)", float),
    Option("water_depth", None, "m (inf for deep water) when neither .out nor .pot gives it (default then "
           "deep water, recorded)", float),
)
_GEOMETRY = (
    Option("co_in_source", (0.0, 0.0, 0.0), "CO in WAMIT global coordinates, m (MSS requires the origin for "
           "ships)", "point"),
    Option("drift_method", "auto", "mean_drift_force from: auto (.7, else .9, else .8), .7/control_surface, "
           ".8/momentum, .9/pressure; every drift file is kept as its own variable", str),
    Option("x_forward", True, "the WAMIT x axis points to the bow (the only supported case)", bool),
)


class WamitFormat(Format):
    reader = staticmethod(reader.open_case)
    writer = staticmethod(writer.write)
    name = "wamit"
    display_name = "WAMIT"
    description = "WAMIT output (.out .1 .2 .3 .3fk .3sc .4 .7 .8 .9 .hst .mmx, control files .cfg .pot .frc)"
    url = "https://www.wamit.com/manual.htm"
    extensions = EXTENSIONS
    write_extensions = (".1",)
    give = "any file of the case (`.out`, `.1`, ...)"
    notes = "`-O source_code=capytaine` for capytaine's WAMIT export (transposed `.1`); `--rho` for WAMIT 7"
    write_notes = "`.1 .2 .3 .3fk .3sc .4 .7 .8 .9 .hst .mmx` about CO, WAMIT's non-dimensionalisation (OpenFAST-ready)"
    read_options = _CONSTANTS + (
        Option("source_code", "wamit", "who wrote the files: wamit, capytaine (transposed .1) or hams "
               "(conjugated excitation)", str, SOURCE_CODES),
        Option("iperout", None, "meaning of the first column: 1 period, 2 frequency, 3/4 wavenumber "
               "(default: the .cfg's IPEROUT, else 1)", int),
    ) + _GEOMETRY
    write_options = (
        Option("length_scale", 1.0, "WAMIT length scale ULEN (m) of the non-dimensionalisation", float, cli="--ulen"),
        Option("header", False, "start every numeric file with a text header line (WAMIT NUMHDR=1); OpenFAST "
               "wants none", bool, cli="--header/--no-header"),
    )
    write_summary = "WAMIT-format numeric files (.1 .3 .4 .hst .mmx ...) about CO, OpenFAST-ready"
    write_help = ("WAMIT-format numeric files (.1 with the omega = 0 and infinity lines, .3 .3fk .3sc, .4, .hst, "
                  ".7 .8 .9, .mmx) in WAMIT's frame and non-dimensionalisation, about CO.")
    output_help = "Output path without extension (STEM: writes STEM.1, STEM.3, ...)."
    stdout_reason = "WAMIT's format is a set of files (STEM.1, STEM.3, ...)"

    def guess_can_open(self, path) -> bool:
        return reader.can_read(path)

    def case_files(self, path) -> list[Path]:
        return list(reader.case_files(path).values())


    def output_paths(self, path, **options) -> list[str]:
        stem = _stem(path)
        return [stem + ext for ext in writer.EXTENSIONS]

    def summary(self, ds, shown: list[str], path, **options) -> str:
        stem = Path(_stem(path))
        names = [stem.name + ext for ext in writer.EXTENSIONS if (stem.parent / (stem.name + ext)).exists()]
        return f"wrote {', '.join(names)} in {stem.parent} (ULEN = {options.get('length_scale', 1.0):g})"


class HamsFormat(Format):
    reader = staticmethod(hams.open_case)
    name = "hams"
    description = "HAMS's WAMIT-format output (Output/Wamit_format/*.1 .3 .hst), with HAMS's excitation sign"
    url = "https://github.com/YingyiLiu/HAMS"
    extensions = NUMERIC_EXTENSIONS
    give = "a file in HAMS's `Output/Wamit_format/`"
    notes = "WAMIT reader with the excitation conjugated (HAMS's sign); `--rho --g`"
    read_options = _CONSTANTS + (
        Option("iperout", None, "meaning of the first column; only periods (1) are accepted", int),) + _GEOMETRY

    def guess_can_open(self, path) -> bool:
        return hams.can_read(path)

    def case_files(self, path) -> list[Path]:
        return hams.case_paths(path)


def _stem(path) -> str:
    path = str(path)
    return path[: -len(Path(path).suffix)] if has_extension(path, writer.EXTENSIONS) else path


FORMATS = {"wamit": WamitFormat(), "hams": HamsFormat()}
