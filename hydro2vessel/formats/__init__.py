"""Every file format hydro2vessel reads or writes, one package per hydrodynamic code.

``wamit/`` (with HAMS, which writes WAMIT's files), ``veres/`` (with ShipX's SEAWAY export),
``capytaine/``, ``nemoh/``, ``aqwa/``, ``mss/``: each holds its records, reader and writer.
"""

from .registry import FORMATS, case_paths, detect_format, format_module, read

__all__ = ["FORMATS", "case_paths", "detect_format", "format_module", "read"]
