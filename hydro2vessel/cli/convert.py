"""``hydro2vessel convert``: hydrodynamic output to a canonical vessel netCDF.

The options and the reading are shared with ``hydro2vessel batch convert``
(:func:`convert_options`, :func:`read_options`, :func:`summary`).
"""

from __future__ import annotations

import click

from ..completion import SURGE_METHODS
from ..formats import list_formats
from ._common import guard_outputs, output_path, parse_options, parse_point, report_errors, say, shown

def format_help() -> str:
    """The --format help, from the format registry."""
    names = [name for name, fmt in list_formats().items() if fmt.can_read]
    return (f"Input format: {', '.join(names)}; detected when omitted ('hydro2vessel formats' describes each "
            "format and its -O options).")


_OPTIONS = [
    click.option("--format", "fmt", default=None, help=format_help()),
    click.option("--lpp", type=float, default=None, help="Length between perpendiculars, m."),
    click.option("--beam", type=float, default=None, help="Beam, m."),
    click.option("--draft", "--draught", "draught", type=float, default=None, help="Draught at CO, m."),
    click.option("--particulars", type=click.Path(exists=True, dir_okay=False), default=None,
                 help="TOML file of vessel particulars (see 'hydro2vessel template particulars')."),
    click.option("--reference", default="co", show_default=True,
                 help="Reference point of the output: co, cg, source, or X,Y,Z (m from CO, x fwd, y stbd, z down)."),
    click.option("--mirror-headings/--no-mirror-headings", "mirror", default=None,
                 help="Complete 180-360 deg from 0-180 deg for a port/starboard-symmetric hull "
                      "[default: when the data cover half the circle and the hull is known to be symmetric]."),
    click.option("--rho", type=float, default=None, help="Water density, kg/m3 (when the files do not give it)."),
    click.option("--g", "gravity", type=float, default=None, help="Gravity, m/s2 (when the files do not give it)."),
    click.option("-O", "--option", "options", multiple=True, metavar="KEY=VALUE",
                 help="Format-specific reader option, e.g. -O source_code=capytaine, "
                      "-O motion_reference=5.386,6.0 (VERES/SEAWAY XMTN,ZMTN) (repeatable; "
                      "'hydro2vessel formats' lists them)."),
    click.option("--surge-estimate", type=click.Choice(SURGE_METHODS), default=None,
                 help="Fill the surge added mass/damping strip theory (VERES, SEAWAY) does not compute: "
                      "'soding' = A11 = alpha A22, B11 = alpha B22, alpha = A11(0)/A22(w1), "
                      "A11(0) = 2.7 rho V^(5/3)/Lpp^2 (as MSS; recorded as a model assumption). "
                      "[default: the particulars' [surge_estimate] method, else none: surge terms stay NaN]"),
    click.option("--time-constants", default=None, metavar="SURGE,SWAY,YAW",
                 help="Viscous damping from time constants in s, B_v = (M + A)/T per DOF ('-' skips one), "
                      "e.g. 100,100,50. [default: the particulars' [viscous_damping], else no B_v]"),
    click.option("--damping-ratios", default=None, metavar="HEAVE,ROLL,PITCH",
                 help="Viscous damping as extra fractions of critical damping at the natural frequency, "
                      "B_v = 2 zeta sqrt(C (M + A)) ('-' skips one), e.g. -,0.05,-. "
                      "[default: the particulars' [viscous_damping], else no B_v]"),
]


def convert_options(func):
    """The reading options of ``convert`` (also used by ``batch convert``)."""
    for option in reversed(_OPTIONS):
        func = option(func)
    return func


def read_options(fmt, lpp, beam, draught, particulars, reference, mirror, rho, gravity, options,
                 surge_estimate, time_constants, damping_ratios) -> dict:
    """Keyword arguments of :func:`hydro2vessel.read` from the command-line options (the
    particulars file is read here, once)."""
    from ..particulars import load_particulars, merge, viscous_settings

    reader_options = parse_options(options)
    if rho is not None:
        reader_options["rho"] = rho
    if gravity is not None:
        reader_options["g"] = gravity
    vessel = merge(load_particulars(particulars) if particulars else {}, Lpp=lpp, beam=beam, draught=draught)
    vessel.setdefault("_origin", particulars or "command line")
    viscous = viscous_settings(vessel)
    viscous["time_constants"].update(_triple(time_constants, ("Surge", "Sway", "Yaw"), "--time-constants"))
    viscous["damping_ratios"].update(_triple(damping_ratios, ("Heave", "Roll", "Pitch"), "--damping-ratios"))
    has_particulars = any(vessel.get(k) for k in ("vessel", "surge_estimate", "viscous_damping"))
    return dict(format=fmt, reference=parse_point(reference), mirror="auto" if mirror is None else mirror,
                particulars=vessel if has_particulars else None, surge_estimate=surge_estimate,
                viscous=viscous, **reader_options)


def summary(ds) -> str:
    return (f"{ds.sizes['omega']} frequencies, {ds.sizes['wave_direction']} headings, "
            f"{ds.sizes['forward_speed']} speed(s), {ds.sizes['influenced_dof']} DOFs")


def strip_theory_note(ds) -> str | None:
    if ds.attrs.get("strip_theory") == "true" and "added_mass" in ds and "added_mass_surge_source" not in ds.attrs:
        return ("strip theory gives no surge added mass/damping (stored as NaN); "
                "--surge-estimate soding fills them as a recorded model assumption")
    return None


@click.command()
@click.argument("inputs", nargs=-1, required=True, type=click.Path(exists=True))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, allow_dash=True),
              help="Output netCDF file (written atomically; '-' for standard output, not a terminal). "
                   "Never one of the case's input files.")
@convert_options
@report_errors
def convert(inputs, output, **options):
    """Convert the output of a hydrodynamic code into a canonical vessel dataset.

    INPUTS are the files of one case (any one of them is enough; the reader finds the others
    with the same name stem) or its folder. The result is in hydro2vessel's frame: x forward,
    y starboard, z down, exp(+i omega t), wave direction = propagation direction (pi = head
    seas), SI units, about the chosen reference point.

    Completion steps (each recorded in the output's completion_steps and history attributes):
    heading mirroring (--mirror-headings), the strip-theory surge estimate (--surge-estimate)
    and viscous damping (--time-constants, --damping-ratios, or [viscous_damping] in the
    particulars file). Nothing is asked interactively. 'hydro2vessel batch convert' converts
    many cases at once.
    """
    import hydro2vessel as h2v
    from ..kinds import refuse_own_files

    refuse_own_files(list(inputs), "convert")
    guard_outputs("convert", list(inputs) + [options.get("particulars")], {"-o": output}, stdout={"-o": None})
    ds = h2v.read(list(inputs) if len(inputs) > 1 else inputs[0], **read_options(**options))
    with output_path(output, ".nc") as target:
        h2v.save(ds, target)
    say(f"wrote {shown(output)}: {summary(ds)}")
    note = strip_theory_note(ds)
    if note:
        say(f"note: {note}")


def _triple(text, dofs, option) -> dict:
    """``a,b,c`` (numbers or '-') -> {dof: value} for the given values."""
    if text is None:
        return {}
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != len(dofs):
        raise click.BadParameter(f"{text!r}: give {len(dofs)} values {','.join(dofs).upper()} ('-' skips one)",
                                 param_hint=option)
    out = {}
    for dof, part in zip(dofs, parts):
        if part in ("-", ""):
            continue
        try:
            out[dof] = float(part)
        except ValueError:
            raise click.BadParameter(f"{part!r} is not a number", param_hint=option) from None
    return out
