"""The Marine Systems Simulator's MAT-files (``formats/mss.md``): ``vessel`` (``<name>.mat``) and
``vesselABC`` (``<name>ABC.mat``), written as MSS's own importers write them, and their shared
conventions table."""

from __future__ import annotations

from pathlib import Path

from ..base import Format, Option
from . import reader, writer


class MssFormat(Format):
    reader = staticmethod(reader.open_case)
    writer = staticmethod(writer.write)
    name = "mss"
    display_name = "MSS"
    description = "MSS (Marine Systems Simulator) vessel and vesselABC MAT-files"
    url = "https://github.com/cybergalactic/MSS"
    extensions = (".mat",)
    write_extensions = (".mat",)
    give = "the `<name>.mat` (its `<name>ABC.mat` next to it gives A(inf) to VERES-style files)"
    notes = "MSS's drift-mirroring defects undone where the numbers show them; `-O rao_reference_point=x,y,z` for veres2vessel files"
    read_options = (
        Option("abc", "auto", "the vesselABC file whose MA gives A(inf) to a VERES-style file (auto: <name>ABC.mat "
               "next to it when it exists)", "path"),
        Option("rao_reference_point", None, "where the file's RAOs and drift are about, m from CO in canonical axes "
               "(veres2vessel leaves them at the VERES motion reference point); default CO", "point"),
        Option("undo_mss_defects", "auto", "auto: undo MSS's drift-mirroring defects where the numbers show them; "
               "false: keep the file's values", str),
        Option("water_depth", float("inf"), "m; MSS's files do not say it (default deep water, recorded)", float),
    )
    write_notes = "as MSS's wamit2vessel/veres2vessel and vessel2ss write them; `--abc` for the fluid-memory models"
    write_options = (
        Option("abc", None, "also write the vesselABC file (MSS calls it <name>ABC.mat); needs a fitted dataset",
               "path", suffix="ABC.mat"),
        Option("name", None, "vessel.main.name [default: the output file name without .mat]", str),
        Option("viscous", None, "Bv: the dataset's viscous damping (zeros if none) or MSS's importer defaults "
               "[default: dataset; mss with --mss-compat]", str, ("dataset", "mss")),
        Option("ainf_slot", "computed", "write A(inf) at the 10 rad/s slot (WAMIT style) when computed by the "
               "source, also when estimated, or never (VERES style)", str, ("computed", "estimated", "none")),
        Option("a0_slot", "computed", "write A(0) at the zero slot only when computed, or also when estimated",
               str, ("computed", "estimated")),
        Option("speed_index", 0, "forward speed (index) of the fitted model written to vesselABC", int),
        Option("mss_compat", False, "reproduce MSS's own defects and defaults, only to compare with MSS-made files",
               bool),
        Option("veres_motion_reference_point", None, "the VERES point (m from CO, canonical axes) that mss_compat "
               "leaves the RAOs at (default: the dataset's source_reference_point)", "point"),
        Option("transfer_functions", None, "{(i, k): (numerator, denominator)} for vesselABC instead of the "
               "dataset's fit (Python only)", object),
    )
    write_summary = "MSS vessel (and vesselABC) MAT-files, as MSS's own importers write them"
    write_help = ("Write MSS's vessel (and vesselABC) MAT-files from a canonical vessel dataset.\n\n"
                  "The result loads in MATLAB and GNU Octave as if MSS's wamit2vessel/veres2vessel (and vessel2ss) "
                  "had made it: data at CO, 36 headings 0:10:350 deg, 10 speed slots, A(inf) at the 10 rad/s "
                  "placeholder, KG as height above keel.")
    output_help = "The MSS vessel file, e.g. tanker.mat (written atomically)."
    output_suffix = ".mat"
    keeps_fit = True


    def guess_can_open(self, path) -> bool:
        return reader.can_read(path)

    def case_files(self, path) -> list[Path]:
        return reader.case_files(path)

    def needs_fit(self, **options) -> bool:
        return options.get("abc") is not None


FORMATS = {"mss": MssFormat()}
