"""``hydro2vessel periods``: natural periods, damping ratios and DP time constants."""

from __future__ import annotations

import json
import sys

import click

from ._common import report_errors


def _fmt(value, spec="8.3f"):
    return format(value, spec) if value is not None else " " * (int(spec.split(".")[0]) - 1) + "-"


def format_periods(result: dict, name: str) -> str:
    """The text table of ``hydro2vessel periods``."""
    lines = [f"Natural periods of {name} at U = {result['forward_speed']:g} m/s "
             f"(coupled about the reference point {result['reference_point']}, decoupled about the CG "
             f"{[round(v, 4) for v in result['center_of_gravity']]})",
             "",
             f"{'':7}{'coupled (reference point)':^36}  {'decoupled (CG)':^36}",
             f"{'DOF':7}" + f"{'w_n rad/s':>10}{'T_n s':>9}{'zeta':>8}{'T_d s':>9}  " * 2]
    for dof in result["coupled"]:
        row = f"{dof:7}"
        for kind in ("coupled", "decoupled"):
            m = result[kind][dof]
            flag = "" if m["converged"] else "!"
            row += (f"{_fmt(m['omega'], '10.4f')}{_fmt(m['period'], '9.3f')}{_fmt(m['damping_ratio'], '8.4f')}"
                    f"{_fmt(m['damped_period'], '9.3f')}{flag:1} ")
        lines.append(row.rstrip())
    lines += ["", "T_n = 2 pi / w_n (undamped, as MSS); T_d: the period of the free decay (complex natural "
                  "frequency).", "",
              "Time constants (M_RB + A(0)) / D of the low-frequency model: "
              + ", ".join(f"{dof} {_fmt(t, '.1f').strip()} s" if t is not None else f"{dof} -"
                          for dof, t in result["time_constants"].items())
              + f"   [A(0): {result['added_mass_zero_frequency']}]"]
    lines += [f"note: {note}" for note in result["notes"]]
    return "\n".join(lines)


@click.command()
@click.argument("vessel", metavar="VESSEL.nc", type=click.Path(exists=True, dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Machine-readable output.")
@click.option("--speed-index", type=int, default=0, show_default=True, help="Forward speed (index) of the dataset.")
@click.option("--heading", type=float, default=90.0, show_default=True,
              help="Wave direction (deg) at which heading-dependent terms are taken (VERES roll damping, "
                   "A and B at U > 0).")
@report_errors
def periods(vessel, as_json, speed_index, heading):
    """Natural frequencies and periods of heave, roll and pitch, coupled (the generalised
    eigenproblem |C - w^2 (M_RB + A(w))| = 0 about the reference point, all six DOFs) and decoupled
    (w = sqrt(C_ii / (M_ii + A_ii(w))) about the CG), with their relative damping ratios and the
    period a free decay shows; and the time constants of surge, sway and yaw where linear damping
    is known. Exit code 1 when a natural frequency did not converge.
    """
    import numpy as np

    from ..control import natural_periods
    from ..kinds import VESSEL, open_input

    ds = open_input(vessel, "periods", VESSEL)
    result = natural_periods(ds, speed_index, np.radians(heading)).as_dict()
    name = str(ds.attrs.get("vessel_name", vessel))
    click.echo(json.dumps(result, indent=2) if as_json else format_periods(result, name))
    if not result["converged"]:
        failed = [f"{kind} {dof}" + (f" ({m['note']})" if m.get("note") else "") for kind in ("coupled", "decoupled")
                  for dof, m in result[kind].items() if not m["converged"]]
        click.echo(f"error: no converged natural frequency: {'; '.join(failed)}", err=True)
        sys.exit(1)
