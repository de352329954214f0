"""``hydro2vessel export``: a vessel dataset in another tool's format.

A click group; each format is a subcommand (``mss`` here; ``capytaine`` and ``wamit`` join it).
"""

from __future__ import annotations

import click

from ._common import report_errors


@click.group()
def export():
    """Write a vessel dataset in the format of another tool (run 'hydro2vessel export FORMAT --help')."""


@export.command("mss")
@click.argument("file", type=click.Path(exists=True, dir_okay=False))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
              help="The MSS vessel file, e.g. tanker.mat (written atomically).")
@click.option("--abc", "abc_output", type=click.Path(dir_okay=False), default=None,
              help="Also write the vesselABC file (MSS calls it <name>ABC.mat); needs a fitted dataset.")
@click.option("--name", default=None, help="vessel.main.name [default: the output file name without .mat].")
@click.option("--viscous", type=click.Choice(["dataset", "mss"]), default=None,
              help="Bv: the dataset's viscous damping (zeros if none) or MSS's importer defaults "
                   "[default: dataset; mss with --mss-compat].")
@click.option("--ainf-slot", type=click.Choice(["computed", "estimated", "none"]), default="computed",
              show_default=True, help="Write A(inf) at the 10 rad/s slot (WAMIT style) when computed by the "
                                      "source, also when estimated, or never (VERES style).")
@click.option("--a0-slot", type=click.Choice(["computed", "estimated"]), default="computed", show_default=True,
              help="Write A(0) at the zero slot only when computed, or also when estimated.")
@click.option("--speed-index", type=int, default=0, show_default=True,
              help="Forward speed (index) of the fitted model written to vesselABC.")
@click.option("--mss-compat", is_flag=True,
              help="Reproduce MSS's own defects and defaults, only to compare with MSS-made files.")
@report_errors
def mss(file, output, abc_output, name, viscous, ainf_slot, a0_slot, speed_index, mss_compat):
    """Write MSS's vessel (and vesselABC) MAT-files from a canonical vessel dataset.

    The result loads in MATLAB and GNU Octave as if MSS's wamit2vessel/veres2vessel (and
    vessel2ss) had made it: data at CO, 36 headings 0:10:350 deg, 10 speed slots, A(inf) at the
    10 rad/s placeholder, KG as height above keel.
    """
    import hydro2vessel as h2v
    from ..exporters.mss import export_mss

    ds = h2v.load(file)
    options = {"name": name, "viscous": viscous, "ainf_slot": ainf_slot, "a0_slot": a0_slot, "mss_compat": mss_compat}
    log = export_mss(ds, output, abc_output, speed_index=speed_index,
                     **{k: v for k, v in options.items() if v is not None})
    for line in log:
        click.echo(f"  {line}")
    click.echo(f"wrote {output}" + (f" and {abc_output}" if abc_output else ""))
