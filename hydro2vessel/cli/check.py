"""``hydro2vessel check``: physical consistency of a vessel dataset."""

from __future__ import annotations

import json
import sys

import click

from ._common import report_errors


@click.command()
@click.argument("file", type=click.Path(exists=True, dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Machine-readable output (one record per check).")
@click.option("--width", type=int, default=100, show_default=True, help="Width of the text table.")
@report_errors
def check(file, as_json, width):
    """Check a vessel dataset for physical consistency: symmetry of A and B, B_ii >= 0,
    Kramers-Kronig consistency, A(w) -> A(inf), the Haskind relation, restoring, the RAO equation,
    and the stability and passivity of a fitted memory model. Each row has pass/warn/fail and the
    number behind it.

    Exit code 0 when nothing fails (warnings allowed), 1 when a check fails, 2 on bad input.
    """
    from ..check import FAIL, format_table, run_checks, worst_status

    from ..kinds import VESSEL, open_input

    results = run_checks(open_input(file, "check", VESSEL))
    if as_json:
        click.echo(json.dumps({"file": file, "status": worst_status(results),
                               "checks": [r.as_dict() for r in results]}, indent=2))
    else:
        click.echo(f"{file}\n" + format_table(results, width))
    if worst_status(results) == FAIL:
        sys.exit(1)
