"""``hydro2vessel report``: one self-contained HTML page about a vessel dataset."""

from __future__ import annotations

import click

from ._common import guard_outputs, output_path, report_errors, say, shown


@click.command()
@click.argument("file", type=click.Path(exists=True, dir_okay=False))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, allow_dash=True),
              help="The HTML page to write (atomically).")
@click.option("--title", default=None, help="Page title [default: from the vessel name].")
@click.option("--svg", "as_svg", is_flag=True, help="Embed the figures as inline SVG instead of PNG.")
@click.option("--dpi", type=int, default=80, show_default=True, help="Resolution of the embedded PNG figures.")
@report_errors
def report(file, output, title, as_svg, dpi):
    """Write one HTML page with the particulars, the table of physical checks and the main figures
    (coefficients, RAOs, drift, fit and K(t) where the data have them). The page loads nothing
    from outside itself: figures are embedded."""
    from ..kinds import VESSEL, open_input
    from ..report import write_report

    guard_outputs("report", [file], {"-o": output}, stdout={"-o": None})
    with output_path(output, ".html") as target:
        page = write_report(open_input(file, "report", VESSEL), target, title=title,
                            image_format="svg" if as_svg else "png", dpi=dpi)
    say(f"wrote {shown(output)} ({len(page) / 1e6:.2f} MB)")
