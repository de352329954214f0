"""``hydro2vessel controlmodel``: the DP control-plant model (M, D, bias and wave-frequency model)."""

from __future__ import annotations

import click

from ._common import guard_outputs, report_errors, say


def _sea(text):
    if text is None:
        return None
    try:
        Hs, Tp, direction = (float(v) for v in text.split(","))
    except ValueError:
        raise click.BadParameter(f"{text!r}: use Hs,Tp,direction (m, s, deg)", param_hint="--sea") from None
    if not (Hs > 0 and Tp > 0):
        raise click.BadParameter(f"{text!r}: Hs and Tp must be positive", param_hint="--sea")
    return Hs, Tp, direction


@click.command()
@click.argument("vessel", metavar="VESSEL.nc", type=click.Path(exists=True, dir_okay=False))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
              help="Output file: .json, .mat (MATLAB variable 'plant') or .nc (written atomically).")
@click.option("--dofs", type=click.Choice(["3", "6"]), default="3", show_default=True,
              help="3: surge, sway, yaw (DP); 6: all rigid-body DOFs, with the restoring G.")
@click.option("--sea", default=None, metavar="HS,TP,DIRECTION",
              help="Sea state of the wave-frequency model: Hs (m), Tp (s), wave direction (deg, propagation "
                   "relative to the bow from +x towards starboard, 180 = head seas).")
@click.option("--spectrum", type=click.Choice(["jonswap", "pm"]), default="jonswap", show_default=True)
@click.option("--gamma", type=float, default=None, help="JONSWAP peak enhancement [default: DNV-RP-C205 rule].")
@click.option("--method", type=click.Choice(["spectral", "simulated"]), default="spectral", show_default=True,
              help="Wave-frequency response from |RAO|^2 S, or from a motion-RAO simulation (needs a fit).")
@click.option("--duration", type=float, default=3600.0, show_default=True, help="Simulated record (s), --method simulated.")
@click.option("--seed", type=int, default=1, show_default=True, help="Seed of the simulated sea.")
@click.option("--bias-time-constant", type=float, default=1000.0, show_default=True,
              help="Time constant T_b of the bias model (s), every DOF.")
@click.option("--speed-index", type=int, default=0, show_default=True, help="Forward speed (index) of the dataset.")
@report_errors
def controlmodel(vessel, output, dofs, sea, spectrum, gamma, method, duration, seed, bias_time_constant,
                 speed_index):
    """The DP control-plant model of a vessel: the low-frequency model M nu' + D nu = tau + b
    (M = M_RB + A(0), D the linear damping), the bias model b' = -T_b^-1 b + w_b and, with --sea,
    the wave-frequency model of each DOF (second-order, omega_0 and lambda identified from its
    wave-frequency response spectrum in that sea). Layout: docs/control-models.md.
    """
    import numpy as np

    from ..control.plant import SeaState, control_plant_model
    from ..kinds import VESSEL, open_input

    guard_outputs("controlmodel", [vessel], {"-o": output},
                  stdout={"-o": "the file type comes from its extension (.json, .mat, .nc)"})
    parsed = _sea(sea)
    if gamma is not None and spectrum != "jonswap":
        raise click.BadParameter("--gamma applies to --spectrum jonswap only", param_hint="--gamma")
    state = None if parsed is None else SeaState(parsed[0], parsed[1], np.radians(parsed[2]) % (2 * np.pi),
                                                 spectrum, gamma)
    model = control_plant_model(open_input(vessel, "controlmodel", VESSEL), int(dofs), state, speed_index=speed_index, method=method,
                                bias_time_constants=bias_time_constant, duration=duration, seed=seed)
    model.write(output)
    say(f"{'DOF':6}{'M':>12}{'D':>12}{'T = M/D s':>11}{'omega_0':>9}{'lambda':>8}{'std':>10}  wave model from")
    for k, d in enumerate(model.dofs):
        M, D = model.M[k, k], model.D[k, k]
        T = f"{M / D:11.1f}" if D > 0 else f"{'-':>11}"
        say(f"{d:6}{M:12.4e}{D:12.4e}{T}{model.omega_0[k]:9.4f}{model.damping_ratio[k]:8.4f}"
                   f"{model.response_std[k]:10.4g}  {model.wave_source[k]}")
    for note in model.notes:
        say(f"note: {note}")
    say(f"wrote {output}")
