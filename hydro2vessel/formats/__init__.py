"""Every file format hydro2vessel reads or writes, one package per hydrodynamic code.

``wamit/`` (with HAMS, which writes WAMIT's files), ``veres/`` (with ShipX's SEAWAY export),
``capytaine/``, ``nemoh/``, ``aqwa/``, ``mss/``: each holds its records, reader, writer and one
conventions table that both use, behind one :class:`~hydro2vessel.formats.base.Format` each.
:mod:`.registry` orders them; readers return a :class:`~hydro2vessel.formats.case.SourceCase`
that :mod:`.assemble` turns into a canonical dataset and :mod:`.finish` completes.
"""

from .registry import (case_paths, detect_format, formats_table, get_format, list_formats, open_case,
                       open_source_dataset, read, readers, write, writers)

__all__ = ["case_paths", "detect_format", "formats_table", "get_format", "list_formats", "open_case", "open_source_dataset", "read",
           "readers", "write", "writers"]
