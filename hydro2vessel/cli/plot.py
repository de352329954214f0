"""``hydro2vessel plot``: figures of a vessel dataset or a simulation output."""

from __future__ import annotations

import click

from ._common import guard_outputs, output_path, report_errors, say, shown

KINDS = ("coefficients", "rao", "drift", "fit", "irf", "timeseries", "spectrum", "periods", "maneuvering")


def _split(values) -> list[str]:
    return [v.strip() for value in values or () for v in value.split(",") if v.strip()]


@click.command()
@click.argument("kind", type=click.Choice(KINDS))
@click.argument("file", type=click.Path(exists=True, dir_okay=False))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, allow_dash=True),
              help="Output image: .png, .pdf or .svg (written atomically; '-': PNG to standard output).")
@click.option("--dof", "dofs", multiple=True, metavar="NAMES",
              help="DOFs to show, comma-separated or repeated (Surge..Yaw; body__Heave for one body).")
@click.option("--heading", "headings", multiple=True, metavar="DEG",
              help="Wave directions in degrees (propagation, 180 = head seas), comma-separated or repeated.")
@click.option("--speed", type=float, default=None, help="Forward speed in m/s [default: the first].")
@click.option("--quantity", type=click.Choice(["motion", "force"]), default=None,
              help="rao: motion RAO or excitation force [default: motion when the data have it].")
@click.option("--dpi", type=int, default=150, show_default=True, help="Resolution of .png output.")
@report_errors
def plot(kind, file, output, dofs, headings, speed, quantity, dpi):
    """Plot KIND from FILE (a vessel dataset; a simulation output for timeseries and spectrum).

    \b
    coefficients  A(w) and B(w) per DOF pair, A(0) and A(inf) marked
    rao           motion (or force) RAO amplitude and phase, several headings
    drift         mean drift force coefficients
    fit           data against the fitted memory model per coupling, with its poles
    irf           retardation functions K(t) from the data and from the model
    timeseries    simulated wave elevation and motions
    spectrum      simulated spectra against the input wave spectrum
    periods       roll, pitch, heave periods against GM_T, GM_L, draught (computed)
    maneuvering   A(w), B(w) with A_eq, B_eq at the peak frequencies ('hydro2vessel maneuvering')
    """
    from .. import plotting
    from ..errors import Hydro2VesselError
    from ..kinds import FITTED, SIMULATION, VESSEL, open_input

    guard_outputs(f"plot {kind}", [file], {"-o": output}, stdout={"-o": None})
    accepted = {"timeseries": SIMULATION, "spectrum": SIMULATION, "fit": FITTED}.get(kind, VESSEL)
    ds = open_input(file, f"plot {kind}", accepted)
    dof_list = _split(dofs) or None
    try:
        heading_list = [float(h) for h in _split(headings)] or None
    except ValueError:
        raise click.BadParameter("headings are numbers in degrees", param_hint="--heading") from None
    options = {}
    if kind in ("coefficients", "rao", "drift", "fit", "irf", "periods", "maneuvering"):
        options["speed"] = speed
    if kind in ("rao", "drift"):
        options["headings"] = heading_list
    elif heading_list:
        raise Hydro2VesselError(f"--heading does not apply to the {kind} plot")
    if kind == "rao":
        options["kind"] = quantity or ("motion" if "motion_rao" in ds else "force")
    function, _ = plotting.PLOTS[kind]
    fig = function(ds, dof_list, **options)
    with output_path(output, ".png") as target:
        plotting.save_figure(fig, target, dpi=dpi)
    say(f"wrote {shown(output)}")
