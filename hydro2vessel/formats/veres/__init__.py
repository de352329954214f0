"""ShipX's files (``formats/veres.md``, ``formats/seaway.md``): the VERES reader (``.re1 .re2 .re7
.re8 .re9 .hyd``, any subset) and the reader of the SEAWAY export ``.swy`` of the same runs, with
their shared conventions table."""

from __future__ import annotations

from pathlib import Path

from ..base import Format, Option
from . import reader, seaway

_POINT = Option("motion_reference", None, "(XMTN, ZMTN), m in VERES coordinates (x from Lpp/2 positive aft, z "
                "above the baseline), where no file states the motion reference point", "point")
_DEPTH = Option("water_depth", float("inf"), "m; the files do not say it (default deep water, recorded)", float)


class VeresFormat(Format):
    reader = staticmethod(reader.open_case)
    name = "veres"
    description = "ShipX VERES results (.re1 .re2 .re7 .re8 .re9 .hyd, recognised by their title lines)"
    url = "https://www.sintef.no/en/software/shipx/"
    extensions = (".re1", ".re2", ".re7", ".re8", ".re9", ".hyd")
    reads_file_lists = True
    give = "the run's folder, any one of its files, or a list of files (exactly those)"
    notes = "forward speeds become a dimension; `--surge-estimate soding` for strip theory's missing surge terms"
    read_options = (_POINT, _DEPTH,
                    Option("clip_roll_damping", False, "clip negative VISCDL + VISCDNL to zero (MSS does; VERES's "
                           "own RAOs use the values as printed)", bool))

    def guess_can_open(self, path) -> bool:
        return reader.can_read(path)

    def case_files(self, path) -> list[Path]:
        return list(reader.case_files(path).values())


class SeawayFormat(Format):
    reader = staticmethod(seaway.open_case)
    name = "seaway"
    description = "ShipX's SEAWAY export (.swy: motion RAOs and added resistance, VERES conventions)"
    url = "https://www.sintef.no/en/software/shipx/"
    extensions = (".swy",)
    give = "the `.swy` file (a `.hyd` of the same name adds mass and radii)"
    notes = "pitch and roll a few per cent from VERES's own RAOs (warned); `-O motion_reference=XMTN,ZMTN`"
    read_options = (Option("motion_reference", None, "(XMTN, ZMTN), m in VERES coordinates; default (LCG, T), "
                           "ShipX's default (the file does not state it)", "point"), _DEPTH)

    def guess_can_open(self, path) -> bool:
        return seaway.can_read(path)

    def case_files(self, path) -> list[Path]:
        return seaway.case_paths(path)


FORMATS = {"veres": VeresFormat(), "seaway": SeawayFormat()}
