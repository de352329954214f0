"""``hydro2vessel fit``: fluid-memory state-space models for a vessel dataset."""

from __future__ import annotations

import sys

import click

from ._common import guard_outputs, output_path, parse_options, report_errors, say, shown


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
              help="Output netCDF file: the dataset with the fitted models (written atomically, also when "
                   "the target is missed, with the figures recorded).")
@click.option("--method", type=click.Choice(["vf", "fdi", "hankel"]), default="vf", show_default=True,
              help="vf: vector fitting with common poles per DOF group, accepted by the vessel's response; "
                   "fdi: per-coupling Perez-Fossen FDI with the R^2 order rule; hankel: impulse response + "
                   "Hankel-SVD realisation, for comparison.")
@click.option("--target", type=float, default=None,
              help="vf: largest response error accepted per DOF, heading and speed, as a fraction of the "
                   "DOF's peak RAO (default 0.02).")
@click.option("--ainf", type=click.Choice(["auto", "data", "estimate"]), default="auto", show_default=True,
              help="A(inf): auto = the data's where it is consistent and suffices, estimated with the memory "
                   "otherwise; data = always the data's (where it has one); estimate = always estimated.")
@click.option("--max-order", type=click.IntRange(2, 40), default=None,
              help="fdi/hankel: highest model order tried per coupling (default 20; vf: -O max_poles=N).")
@click.option("--r2", "r2", default=None,
              help="fdi/hankel: R^2 threshold on A and B (one value, or R_A,R_B; default 0.99).")
@click.option("--omega-range", default="auto", show_default=True,
              help="Frequency band, auto or MIN,MAX in rad/s.")
@click.option("--couplings", default=None,
              help="fdi/hankel: auto (default: negligible couplings skipped), all, or a list such as "
                   "3-3,3-5,5-5 (1-based DOF numbers) or Heave-Pitch.")
@click.option("-O", "--option", "fit_options", multiple=True, metavar="KEY=VALUE",
              help="Any option of hydro2vessel.fitting.fit (repeatable), as in 'batch fit', e.g. "
                   "-O max_poles=30 -O passivity=check.")
@click.option("--report", "report_file", type=click.Path(dir_okay=False, allow_dash=True), default=None,
              help="Also write the full quality report as JSON.")
@click.option("--all", "show_all", is_flag=True, help="List every coupling in the table (copies, skipped).")
@report_errors
def fit(input_file, output, method, target, ainf, max_order, r2, omega_range, couplings, fit_options,
        report_file, show_all):
    """Identify fluid-memory (radiation) models K(s) for every coupling and forward speed of a
    vessel dataset, and store them with the assembled state-space model for simulation.

    Non-interactive: band, wild points, irregular frequencies, negligible couplings and orders are
    chosen automatically. The default (vf) accepts a model when the vessel's motion RAOs with it
    match the frequency-domain solution of the data within the target for every DOF, heading and
    speed, and the model is passive at rest (exact test) and stable at speed. Exit status 1 when
    the target is missed or anything did not converge (the dataset is written all the same).
    """
    import hydro2vessel as h2v
    from ..fitting import fit as fit_dataset
    from ..fitting.report import dumps, load_report, table
    from ..io import write_text_atomic
    from ..kinds import VESSEL, open_input

    options = parse_options(fit_options)
    if method == "vf":
        given = [name for name, v in (("--max-order", max_order), ("--r2", r2), ("--couplings", couplings))
                 if v is not None]
        if given:
            raise click.BadParameter(f"{', '.join(given)}: option(s) of --method fdi/hankel; vf raises its order "
                                     "until the response target holds (use --target, -O max_poles=N)")
        if target is not None:
            options.setdefault("target", target)
        options.setdefault("ainf", ainf)
    else:
        options = {"max_order": 20 if max_order is None else max_order, "r2": _r2(r2 or "0.99"),
                   "couplings": couplings or "auto", "ainf": "estimate" if ainf == "estimate" else "auto",
                   **options}
    options.setdefault("omega_range", _omega_range(omega_range))
    guard_outputs("fit", [input_file], {"-o": output, "--report": report_file}, stdout={"-o": None, "--report": None})
    ds = open_input(input_file, "fit", VESSEL)
    out = fit_dataset(ds, method, **options)     # unknown -O names: a Hydro2VesselError naming them
    with output_path(output, ".nc") as target:
        h2v.save(out, target)
    rep = load_report(out)
    if report_file:
        with output_path(report_file, ".json") as target:
            write_text_atomic(target, dumps(rep, indent=2) + "\n")
    errors = out["radiation_model_response_error"] if "radiation_model_response_error" in out else None
    say(table(rep, all_couplings=show_all, errors=errors))
    for speed in rep["speeds"]:
        for rec in speed.get("couplings", []):
            for text in rec.get("warnings", []) or []:
                click.echo(f"warning: {rec['pair_label']}: {text}", err=True)
        for text in speed.get("warnings", []) + [n for g in speed.get("groups", []) for n in g.get("notes", [])]:
            click.echo(f"warning: {text}", err=True)
    say(f"wrote {shown(output)}" + (f" and {shown(report_file)}" if report_file else ""))
    if method == "vf" and not rep.get("converged", False):
        click.echo("error: the fluid-memory model does not meet the target (see NO / NOT CONVERGED / NOT PASSIVE "
                   "above); the dataset was written with the figures recorded", err=True)
        sys.exit(1)
