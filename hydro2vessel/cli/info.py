"""``hydro2vessel info``: what a vessel dataset holds."""

from __future__ import annotations

import json

import click

from ._common import report_errors


@click.command()
@click.argument("file", type=click.Path(exists=True))
@click.option("--json", "as_json", is_flag=True, help="Machine-readable output.")
@report_errors
def info(file, as_json):
    """Summarise a vessel dataset: particulars, frequencies, headings, speeds, DOFs, which
    quantities are present, and validation findings.

    FILE is a vessel netCDF, or the output of a hydrodynamic code (a file of the case or its
    folder; any format 'convert' reads), which is then read with convert's defaults."""
    import hydro2vessel as h2v
    from ..kinds import HYDRO, VESSEL, open_input
    from ..summary import format_summary, summarise

    summary = summarise(open_input(file, "info", VESSEL, HYDRO, read=h2v.read))
    click.echo(json.dumps(summary, indent=2) if as_json else format_summary(summary, file))
