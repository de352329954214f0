"""ANSYS AQWA's results (``formats/aqwa.md``): the reader of the ``.AH1``
hydrodynamic database and the ``.LIS`` listing next to it, and its conventions table."""

from __future__ import annotations

from pathlib import Path

from ..base import Format, Option
from . import reader


class AqwaFormat(Format):
    reader = staticmethod(reader.open_case)
    name = "aqwa"
    description = "ANSYS AQWA results (.AH1 database; the .LIS listing of the same run adds the FK/diffraction split and RAOs)"
    url = "https://www.ansys.com/products/structures/ansys-aqwa"
    extensions = (".ah1", ".lis")
    give = "the `.AH1` (the `.LIS` next to it adds the FK/diffraction split and RAOs)"
    notes = "the placeholder inertia of AQWA files is flagged"
    read_options = (
        Option("lis", None, "read the .LIS of the same name: default when it exists, true requires it, false "
               "ignores it", bool),
        Option("x_forward", True, "AQWA's global X axis points to the bow (the only supported case)", bool),
        Option("rho", None, "water density, kg/m3; must agree with the file's GENERAL section", float),
        Option("g", None, "gravity, m/s2; must agree with the file's GENERAL section", float),
        Option("water_depth", None, "m; must agree with the file's GENERAL section", float),
    )

    def guess_can_open(self, path) -> bool:
        return reader.can_read(path)

    def case_files(self, path) -> list[Path]:
        return list(reader.case_files(path).values())


FORMATS = {"aqwa": AqwaFormat()}
