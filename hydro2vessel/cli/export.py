"""``hydro2vessel export``: a vessel dataset to the files other tools read (one subcommand per
target format; more formats add a subcommand here)."""

from __future__ import annotations

import click

from ._common import parse_options, report_errors


def load_input(path: str, fmt: str | None, options) -> "xarray.Dataset":  # noqa: F821
    """A canonical dataset from a hydro2vessel netCDF, or from any importable file (read with
    the defaults of ``hydro2vessel convert``)."""
    import hydro2vessel as h2v
    from ..parsers import capytaine

    if fmt == "netcdf" or (fmt is None and path.lower().endswith(".nc") and not capytaine.can_read(path)):
        return h2v.load(path)
    return h2v.read(path, format=fmt, **parse_options(options))


def _input_options(func):
    func = click.option("-O", "--option", "options", multiple=True, metavar="KEY=VALUE",
                        help="Reader option when INPUT is not a hydro2vessel netCDF (repeatable).")(func)
    func = click.option("--format", "fmt", default=None,
                        help="Format of INPUT (netcdf for a hydro2vessel dataset, or an importer's name); "
                             "detected when omitted.")(func)
    return func


@click.group()
def export():
    """Write a vessel dataset (a hydro2vessel netCDF, or any file 'convert' reads) in another
    tool's format."""


@export.command("capytaine")
@click.argument("input", type=click.Path(exists=True))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
              help="Output netCDF file (written atomically).")
@click.option("--mesh-axes", type=click.Choice(["x-forward", "x-aft"]), default="x-forward", show_default=True,
              help="Mesh axes of the capytaine file: x-forward (x bow, y port, z up) or x-aft (x stern, "
                   "y starboard, z up).")
@_input_options
@report_errors
def capytaine(input, output, mesh_axes, fmt, options):
    """A netCDF that capytaine's own functions read (capytaine.io.xarray.merge_complex_values):
    capytaine's frame and exp(-i omega t) convention, rotations about rotation_center (the
    dataset's reference point), omega = 0 and infinity as capytaine 3 stores them."""
    from ..exporters import capytaine as exporter

    ds = load_input(input, fmt, options)
    exporter.write(ds, output, mesh_axes=mesh_axes)
    click.echo(f"wrote {output}: {ds.sizes['omega']} frequencies, {ds.sizes['wave_direction']} headings, "
               f"{ds.sizes['influenced_dof']} DOFs (capytaine conventions, mesh axes {mesh_axes})")


@export.command("wamit")
@click.argument("input", type=click.Path(exists=True))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
              help="Output path without extension (STEM: writes STEM.1, STEM.3, ...).")
@click.option("--ulen", "length_scale", type=float, default=1.0, show_default=True,
              help="WAMIT length scale ULEN (m) of the non-dimensionalisation.")
@click.option("--header/--no-header", default=False, show_default=True,
              help="Start every numeric file with a text header line (WAMIT NUMHDR=1); OpenFAST wants none.")
@_input_options
@report_errors
def wamit(input, output, length_scale, header, fmt, options):
    """WAMIT-format numeric files (.1 with the omega = 0 and infinity lines, .3 .3fk .3sc, .4,
    .hst, .7 .8 .9, .mmx) in WAMIT's frame and non-dimensionalisation, about CO."""
    from ..exporters import wamit as exporter

    ds = load_input(input, fmt, options)
    paths = exporter.write(ds, output, length_scale=length_scale, header=header)
    click.echo(f"wrote {', '.join(p.name for p in paths)} in {paths[0].parent} (ULEN = {length_scale:g})")
