"""``hydro2vessel maneuvering``: the manoeuvring model's equivalent added mass and damping."""

from __future__ import annotations

import click

from ._common import guard_outputs, output_path, report_errors, say, shown


def _peaks(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise click.BadParameter(f"{text!r}: use comma-separated frequencies in rad/s, e.g. 0.4,0.6,0.8") from None
    if not values or any(not v > 0 for v in values):
        raise click.BadParameter(f"{text!r}: peak frequencies must be positive (rad/s)")
    return values


@click.command()
@click.argument("vessel", metavar="VESSEL.nc", type=click.Path(exists=True, dir_okay=False))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
              help="Output netCDF: the vessel dataset with the equivalent matrices (written atomically).")
@click.option("--peak-frequencies", required=True, metavar="W1,W2,...",
              help="Peak frequencies omega_p of the weighting spectrum, rad/s.")
@click.option("--spectrum", type=click.Choice(["pm", "jonswap"]), default="pm", show_default=True,
              help="pm: MSS's weighting (PM in its wind-speed form, omega_p = g/U_19.5, maximum at "
                   "0.877 omega_p); jonswap: DNV JONSWAP with its maximum at omega_p.")
@click.option("--gamma", type=float, default=None, help="JONSWAP peak enhancement [default: 3.3].")
@report_errors
def maneuvering(vessel, output, peak_frequencies, spectrum, gamma):
    """Equivalent constant added mass A_eq = int A(w) S_N(w) dw and potential damping
    B_eq = int B(w) S_N(w) dw (S_N the normalised wave spectrum) for every forward speed and peak
    frequency: the matrices of the unified seakeeping-manoeuvring model (MSS
    computeManeuveringModel). Stored as added_mass_equivalent and radiation_damping_equivalent
    (forward_speed, peak_frequency, influenced_dof, radiating_dof); 'export mss' writes them as
    vessel.A_eq, vessel.B_eq and vessel.omega_p.
    """
    import numpy as np

    import hydro2vessel as h2v
    from ..control.maneuvering import add_maneuvering_model
    from ..errors import Hydro2VesselError
    from ..kinds import VESSEL, open_input

    if gamma is not None and spectrum != "jonswap":
        raise Hydro2VesselError("--gamma applies to --spectrum jonswap only")
    guard_outputs("maneuvering", [vessel], {"-o": output}, stdout={"-o": None})
    out = add_maneuvering_model(open_input(vessel, "maneuvering", VESSEL), _peaks(peak_frequencies), spectrum,
                                gamma)
    with output_path(output, ".nc") as target:
        h2v.save(out, target)
    dofs = [str(d) for d in out["influenced_dof"].values]
    say(f"{'U m/s':>6} {'w_p rad/s':>9}  " + "  ".join(f"{'A_eq ' + d[:5]:>12}" for d in dofs)
               + "   (diagonal; B_eq in the file)")
    for v, U in enumerate(out["forward_speed"].values):
        for k, wp in enumerate(out["peak_frequency"].values):
            diag = np.diag(out["added_mass_equivalent"].values[v, k])
            say(f"{U:6.3g} {wp:9.4g}  " + "  ".join(f"{x:12.4e}" for x in diag))
    say(f"wrote {shown(output)}")
