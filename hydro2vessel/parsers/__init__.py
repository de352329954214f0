"""Moved to :mod:`hydro2vessel.formats` (one package per format); this old import path stays
for a while. ``hydro2vessel.parsers.wamit`` and the other modules are aliases of the readers."""

from ..formats.registry import FORMATS, case_paths, detect_format, format_module, read

__all__ = ["FORMATS", "case_paths", "detect_format", "format_module", "read"]
