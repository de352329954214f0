"""``hydro2vessel convert``: hydrodynamic output to a canonical vessel netCDF."""

from __future__ import annotations

import click

from ._common import parse_options, parse_point, report_errors


@click.command()
@click.argument("inputs", nargs=-1, required=True, type=click.Path(exists=True))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
              help="Output netCDF file (written atomically).")
@click.option("--format", "fmt", default=None,
              help="Input format (wamit, veres, seaway, capytaine, nemoh, aqwa, hams); detected when omitted.")
@click.option("--lpp", type=float, default=None, help="Length between perpendiculars, m.")
@click.option("--beam", type=float, default=None, help="Beam, m.")
@click.option("--draft", "--draught", "draught", type=float, default=None, help="Draught at CO, m.")
@click.option("--particulars", type=click.Path(exists=True, dir_okay=False), default=None,
              help="TOML file of vessel particulars (see 'hydro2vessel template particulars').")
@click.option("--reference", default="co", show_default=True,
              help="Reference point of the output: co, cg, source, or X,Y,Z (m from CO, x fwd, y stbd, z down).")
@click.option("--mirror-headings/--no-mirror-headings", "mirror", default=None,
              help="Complete 180-360 deg from 0-180 deg for a port/starboard-symmetric hull "
                   "[default: when the data cover half the circle and the hull is known to be symmetric].")
@click.option("--rho", type=float, default=None, help="Water density, kg/m3 (when the files do not give it).")
@click.option("--g", "gravity", type=float, default=None, help="Gravity, m/s2 (when the files do not give it).")
@click.option("-O", "--option", "options", multiple=True, metavar="KEY=VALUE",
              help="Format-specific reader option, e.g. -O source_code=capytaine (repeatable).")
@report_errors
def convert(inputs, output, fmt, lpp, beam, draught, particulars, reference, mirror, rho, gravity, options):
    """Convert the output of a hydrodynamic code into a canonical vessel dataset.

    INPUTS are the files of one case (any one of them is enough; the reader finds the others
    with the same name stem) or its folder. The result is in hydro2vessel's frame: x forward,
    y starboard, z down, exp(+i omega t), wave direction = propagation direction (pi = head
    seas), SI units, about the chosen reference point.
    """
    import hydro2vessel as h2v
    from ..particulars import load_particulars, merge

    reader_options = parse_options(options)
    if rho is not None:
        reader_options["rho"] = rho
    if gravity is not None:
        reader_options["g"] = gravity
    vessel = merge(load_particulars(particulars) if particulars else {}, Lpp=lpp, beam=beam, draught=draught)
    vessel.setdefault("_origin", particulars or "command line")
    ds = h2v.read(list(inputs) if len(inputs) > 1 else inputs[0], format=fmt,
                  reference=parse_point(reference), mirror="auto" if mirror is None else mirror,
                  particulars=vessel if vessel.get("vessel") else None, **reader_options)
    h2v.save(ds, output)
    click.echo(f"wrote {output}: {ds.sizes['omega']} frequencies, {ds.sizes['wave_direction']} headings, "
               f"{ds.sizes['forward_speed']} speed(s), {ds.sizes['influenced_dof']} DOFs")
