"""Exporters: the canonical vessel dataset written in the formats other tools read.

* :mod:`hydro2vessel.exporters.mss` — the Marine Systems Simulator's ``vessel`` and ``vesselABC``
  MAT-files (``mss-export.md``).
"""
