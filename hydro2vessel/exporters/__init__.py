"""Moved to :mod:`hydro2vessel.formats` (the writers sit next to their readers); this old import
path stays for a while. ``hydro2vessel.exporters.mss`` and the others are aliases of the writers."""

from ..formats.base import ExportWarning, require_canonical

__all__ = ["ExportWarning", "require_canonical"]
