"""``hydro2vessel export``: a vessel dataset to the files other tools read (one subcommand per
target format; more formats add a subcommand here)."""

from __future__ import annotations

import os

import click

from ._common import guard_outputs, output_path, parse_options, report_errors, say, shown


def load_input(path: str, fmt: str | None, options, command: str, fitted: bool = False) -> "xarray.Dataset":  # noqa: F821
    """A canonical dataset from a hydro2vessel vessel netCDF (``fitted``: with its memory model),
    or from any importable file (read with the defaults of ``hydro2vessel convert``); any other
    kind of file is refused (:mod:`hydro2vessel.kinds`)."""
    import hydro2vessel as h2v
    from ..kinds import FITTED, HYDRO, VESSEL, open_input

    def read(p):
        return h2v.read(p, format=fmt, **parse_options(options))

    if fmt not in (None, "netcdf"):
        return read(path)  # the format is named: its reader decides
    accepted = (FITTED,) if fitted else ((VESSEL,) if fmt == "netcdf" else (VESSEL, HYDRO))
    return open_input(path, command, *accepted, read=read)


def _unfitted(ds, target: str):
    """The hydrodynamic data of a fitted dataset (its memory model is not part of ``target``)."""
    import warnings

    from ..formats.mss.writer import without_memory_model

    if "radiation_model_A" not in ds:
        return ds
    warnings.warn(f"the fitted fluid-memory model is not exported: {target} has no place for it", stacklevel=2)
    return without_memory_model(ds)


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
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, allow_dash=True),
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
    from ..formats.capytaine import writer as exporter

    guard_outputs("export capytaine", [input], {"-o": output}, stdout={"-o": None})
    ds = _unfitted(load_input(input, fmt, options, "export capytaine"), "capytaine's format")
    with output_path(output, ".nc") as target:
        exporter.write(ds, target, mesh_axes=mesh_axes)
    say(f"wrote {shown(output)}: {ds.sizes['omega']} frequencies, {ds.sizes['wave_direction']} headings, "
               f"{ds.sizes['influenced_dof']} DOFs (capytaine conventions, mesh axes {mesh_axes})")


@export.command("wamit")
@click.argument("input", type=click.Path(exists=True))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, allow_dash=True),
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
    from ..formats.wamit import writer as exporter

    stem = output[: -len(os.path.splitext(output)[1])] if os.path.splitext(output)[1].lower() in exporter.EXTENSIONS \
        else output
    targets = [stem + ext for ext in exporter.EXTENSIONS]
    guard_outputs("export wamit", [input], {"-o": output if output == "-" else targets},
                  stdout={"-o": "WAMIT's format is a set of files (STEM.1, STEM.3, ...)"})
    ds = _unfitted(load_input(input, fmt, options, "export wamit"), "WAMIT's format")
    paths = exporter.write(ds, output, length_scale=length_scale, header=header)
    say(f"wrote {', '.join(p.name for p in paths)} in {paths[0].parent} (ULEN = {length_scale:g})")


@export.command("mss")
@click.argument("input", type=click.Path(exists=True))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, allow_dash=True),
              help="The MSS vessel file, e.g. tanker.mat (written atomically).")
@click.option("--abc", "abc_output", type=click.Path(dir_okay=False, allow_dash=True), default=None,
              help="Also write the vesselABC file (MSS calls it <name>ABC.mat); needs a fitted dataset.")
@click.option("--name", default=None, help="vessel.main.name [default: the output file name without .mat].")
@click.option("--viscous", type=click.Choice(["dataset", "mss"]), default=None,
              help="Bv: the dataset's viscous damping (zeros if none) or MSS's importer defaults "
                   "[default: dataset; mss with --mss-compat].")
@click.option("--ainf-slot", type=click.Choice(["computed", "estimated", "none"]), default="computed",
              show_default=True, help="Write A(inf) at the 10 rad/s slot (WAMIT style) when computed by the "
                                      "source, also when estimated, or never (VERES style).")
@click.option("--a0-slot", type=click.Choice(["computed", "estimated"]), default="computed", show_default=True,
              help="Write A(0) at the zero slot only when computed, or also when estimated.")
@click.option("--speed-index", type=int, default=0, show_default=True,
              help="Forward speed (index) of the fitted model written to vesselABC.")
@click.option("--mss-compat", is_flag=True,
              help="Reproduce MSS's own defects and defaults, only to compare with MSS-made files.")
@_input_options
@report_errors
def mss(input, output, abc_output, name, viscous, ainf_slot, a0_slot, speed_index, mss_compat, fmt, options):
    """Write MSS's vessel (and vesselABC) MAT-files from a canonical vessel dataset.

    The result loads in MATLAB and GNU Octave as if MSS's wamit2vessel/veres2vessel (and
    vessel2ss) had made it: data at CO, 36 headings 0:10:350 deg, 10 speed slots, A(inf) at the
    10 rad/s placeholder, KG as height above keel.
    """
    from ..formats.mss.writer import export_mss

    guard_outputs("export mss", [input], {"-o": output, "--abc": abc_output}, stdout={"-o": None, "--abc": None})
    ds = load_input(input, fmt, options, "export mss --abc" if abc_output else "export mss", fitted=bool(abc_output))
    if name is None and output == "-":
        name = "vessel"
    options = {"name": name, "viscous": viscous, "ainf_slot": ainf_slot, "a0_slot": a0_slot, "mss_compat": mss_compat}
    with output_path(output, ".mat") as target, output_path(abc_output, "ABC.mat") as abc_target:
        log = export_mss(ds, target, abc_target, speed_index=speed_index,
                         **{k: v for k, v in options.items() if v is not None})
    for line in log:
        say(f"  {line}")
    say(f"wrote {shown(output)}" + (f" and {shown(abc_output)}" if abc_output else ""))


from .export_targets import add_targets  # noqa: E402  (MCSimPython, OpenFAST, BEMIO, OrcaFlex)
add_targets(export, load_input=load_input, input_options=_input_options)
