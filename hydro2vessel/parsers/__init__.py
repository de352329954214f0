"""Moved to :mod:`hydro2vessel.formats` (one package per format); this old import path stays
for a while. ``hydro2vessel.parsers.wamit`` and the other modules are aliases of the readers."""

from ..formats.registry import ORDER as FORMATS
from ..formats.registry import case_paths, detect_format, read

__all__ = ["FORMATS", "case_paths", "detect_format", "read"]
