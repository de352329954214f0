"""Nemoh's results (``formats/nemoh.md``): the reader of a Nemoh v2/v3 case
and of capytaine's Nemoh-format export, and its conventions table."""

from __future__ import annotations

from pathlib import Path

from ..base import Format, Option
from . import reader
from .conventions import MESH_AXES


class NemohFormat(Format):
    reader = staticmethod(reader.open_case)
    name = "nemoh"
    description = "Nemoh results (Nemoh.cal, Results/*.tec, Mesh/Hydrostatics.dat, KH.dat) and capytaine's Nemoh export"
    url = "https://gitlab.com/lheea/Nemoh"
    extensions = (".cal", ".tec", ".dat")
    give = "the case folder (or `Nemoh.cal`, a `.tec`)"
    notes = "capytaine's Nemoh export (no `Nemoh.cal`) needs `-O rho= -O g= -O water_depth=`"
    read_options = (
        Option("rho", None, "water density, kg/m3, without a Nemoh.cal (else it must agree with it)", float),
        Option("g", None, "gravity, m/s2, without a Nemoh.cal (else it must agree with it)", float),
        Option("water_depth", None, "m (inf for deep water), without a Nemoh.cal (else it must agree with it)",
               float),
        Option("rotation_center", None, "x, y, z (m, mesh coordinates) of the rotation point without a "
               "Nemoh.cal; default the mesh origin, with a warning", "point"),
        Option("mesh_axes", "x-forward", "mesh axes: x-forward (x bow, y port, z up) or x-aft", str, tuple(MESH_AXES)),
        Option("co_in_source", (0.0, 0.0, 0.0), "CO in mesh coordinates, m", "point"),
    )

    def guess_can_open(self, path) -> bool:
        return reader.can_read(path)

    def case_files(self, path) -> list[Path]:
        return list(reader.case_files(path).values())


FORMATS = {"nemoh": NemohFormat()}
