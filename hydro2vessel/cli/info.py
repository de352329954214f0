"""``hydro2vessel info``: what a vessel dataset holds."""

from __future__ import annotations

import json

import click

from ._common import report_errors


@click.command()
@click.argument("file", type=click.Path(exists=True, dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Machine-readable output.")
@report_errors
def info(file, as_json):
    """Summarise a vessel dataset: particulars, frequencies, headings, speeds, DOFs, which
    quantities are present, and validation findings."""
    import hydro2vessel as h2v
    from ..summary import format_summary, summarise

    summary = summarise(h2v.load(file))
    click.echo(json.dumps(summary, indent=2) if as_json else format_summary(summary, file))
