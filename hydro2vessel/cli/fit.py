"""``hydro2vessel fit``: fluid-memory state-space models for a vessel dataset."""

from __future__ import annotations

import click

from ._common import guard_outputs, output_path, report_errors, say, shown


def _omega_range(text: str):
    if text is None or text.strip().lower() == "auto":
        return "auto"
    try:
        lo, hi = (float(v) for v in text.split(","))
    except ValueError:
        raise click.BadParameter(f"{text!r}: use auto or MIN,MAX in rad/s") from None
    return lo, hi


def _r2(text: str):
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise click.BadParameter(f"{text!r}: use R or R_A,R_B (e.g. 0.99)") from None
    if len(values) not in (1, 2):
        raise click.BadParameter(f"{text!r}: use R or R_A,R_B")
    return values[0] if len(values) == 1 else tuple(values)


@click.command()
@click.argument("input_file", metavar="IN.nc", type=click.Path(exists=True, dir_okay=False))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, allow_dash=True),
              help="Output netCDF file: the dataset with the fitted models (written atomically).")
@click.option("--method", type=click.Choice(["fdi", "hankel"]), default="fdi", show_default=True,
              help="fdi: frequency-domain identification (stable, passive); hankel: impulse response + "
                   "Hankel-SVD realisation, for comparison.")
@click.option("--max-order", type=click.IntRange(2, 40), default=20, show_default=True,
              help="Highest model order tried per coupling.")
@click.option("--r2", "r2", default="0.99", show_default=True,
              help="R^2 threshold on A and B (one value, or R_A,R_B).")
@click.option("--omega-range", default="auto", show_default=True,
              help="Frequency band, auto or MIN,MAX in rad/s.")
@click.option("--couplings", default="auto", show_default=True,
              help="auto (negligible couplings skipped), all, or a list such as 3-3,3-5,5-5 "
                   "(1-based DOF numbers) or Heave-Pitch.")
@click.option("--report", "report_file", type=click.Path(dir_okay=False, allow_dash=True), default=None,
              help="Also write the full quality report as JSON.")
@click.option("--all", "show_all", is_flag=True, help="List every coupling in the table (copies, skipped).")
@report_errors
def fit(input_file, output, method, max_order, r2, omega_range, couplings, report_file, show_all):
    """Identify fluid-memory (radiation) models K(s) for every coupling and forward speed of a
    vessel dataset, and store them with the assembled state-space model for simulation.

    Non-interactive: the band, wild points, irregular frequencies, negligible couplings and the
    orders are chosen automatically; every model is stable, and passive (FDI).
    """
    import hydro2vessel as h2v
    from ..fitting import fit as fit_dataset
    from ..fitting.report import dumps, load_report, table
    from ..io import write_text_atomic
    from ..kinds import VESSEL, open_input

    guard_outputs("fit", [input_file], {"-o": output, "--report": report_file}, stdout={"-o": None, "--report": None})
    ds = open_input(input_file, "fit", VESSEL)
    out = fit_dataset(ds, method, max_order=max_order, r2=_r2(r2), omega_range=_omega_range(omega_range),
                      couplings=couplings)
    with output_path(output, ".nc") as target:
        h2v.save(out, target)
    rep = load_report(out)
    if report_file:
        with output_path(report_file, ".json") as target:
            write_text_atomic(target, dumps(rep, indent=2) + "\n")
    say(table(rep, all_couplings=show_all))
    for speed in rep["speeds"]:
        for rec in speed["couplings"]:
            for text in rec.get("warnings", []) or []:
                click.echo(f"warning: {rec['pair_label']}: {text}", err=True)
        for text in speed.get("warnings", []):
            click.echo(f"warning: {text}", err=True)
    say(f"wrote {shown(output)}" + (f" and {shown(report_file)}" if report_file else ""))
