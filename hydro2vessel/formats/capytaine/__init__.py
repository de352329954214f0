"""capytaine's netCDF datasets (``formats/capytaine.md``): the reader (capytaine
3.0 and 2.3 layouts), the writer (what capytaine's own functions read) and their shared
conventions table."""

from __future__ import annotations

from ..base import Format, Option
from . import reader, writer
from .conventions import MESH_AXES

_MESH_AXES = Option("mesh_axes", "x-forward", "mesh axes of the file: x-forward (x bow, y port, z up) or x-aft "
                    "(x stern, y starboard, z up)", str, tuple(MESH_AXES))


class CapytaineFormat(Format):
    reader = staticmethod(reader.open_case)
    writer = staticmethod(writer.write)
    name = "capytaine"
    display_name = "capytaine"
    description = "capytaine netCDF datasets (capytaine 2.3 and 3.0 layouts)"
    url = "https://capytaine.org"
    extensions = (".nc",)
    write_extensions = (".nc",)
    give = "the `.nc` file (capytaine 2.3 or 3.0)"
    notes = "`-O mesh_axes=x-aft` for meshes with x to the stern; `-O rotation_center=x,y,z` for capytaine < 3"
    write_notes = "capytaine's frame and layout; `capytaine.io.xarray.merge_complex_values` reads it"
    read_options = (
        _MESH_AXES,
        Option("rotation_center", None, "x, y, z (m, mesh coordinates) when the file has none (capytaine < 3); "
               "default the mesh origin, with a warning", "point"),
        Option("rho", None, "water density, kg/m3, only when the file lacks it", float),
        Option("g", None, "gravity, m/s2, only when the file lacks it", float),
        Option("water_depth", None, "m (inf for deep water), only when the file lacks it", float),
        Option("co_in_source", (0.0, 0.0, 0.0), "CO in mesh coordinates, m", "point"),
    )
    write_options = (
        _MESH_AXES,
        Option("co_in_mesh", (0.0, 0.0, 0.0), "where CO lies in mesh coordinates, m", "point"),
        Option("body_name", None, "the body's name (default: the vessel name, else 'body')", str),
    )
    write_summary = "a netCDF in capytaine's frame and layout (capytaine's own functions read it)"
    write_help = ("A netCDF that capytaine's own functions read (capytaine.io.xarray.merge_complex_values): "
                  "capytaine's frame and exp(-i omega t) convention, rotations about rotation_center (the "
                  "dataset's reference point), omega = 0 and infinity as capytaine 3 stores them.")
    output_help = "Output netCDF file (written atomically)."
    output_suffix = ".nc"

    def guess_can_open(self, path) -> bool:
        return reader.can_read(path)



    def summary(self, ds, shown: list[str], path, **options) -> str:
        return (f"wrote {shown[0]}: {ds.sizes['omega']} frequencies, {ds.sizes['wave_direction']} headings, "
                f"{ds.sizes['influenced_dof']} DOFs (capytaine conventions, mesh axes "
                f"{options.get('mesh_axes', 'x-forward')})")


FORMATS = {"capytaine": CapytaineFormat()}
