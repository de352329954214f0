"""``hydro2vessel simulate``: run a time-domain simulation from a scenario file."""

from __future__ import annotations

import os

import click

from ._common import guard_outputs, output_path, report_errors, say, shown


@click.command()
@click.argument("scenario", type=click.Path(exists=True, dir_okay=False))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, allow_dash=True),
              help="Output netCDF file (written atomically).")
@click.option("--vessel", type=click.Path(exists=True, dir_okay=False), default=None,
              help="Vessel dataset with a fitted memory model (overrides [vessel] file).")
@click.option("--duration", type=float, default=None, help="Simulated time, s.")
@click.option("--time-step", "time_step", type=float, default=None, help="Integration step, s.")
@click.option("--output-interval", type=float, default=None, help="Output interval, s (a multiple of the step).")
@click.option("--seed", type=int, default=None, help="Seed of the wave (and gust) realisation.")
@click.option("--set", "settings", multiple=True, metavar="SECTION.KEY=VALUE",
              help="Override any scenario value, e.g. --set waves.Hs=4.5 --set controller.type=dp "
                   "(TOML syntax; repeatable).")
@click.option("--csv", "csv_path", type=click.Path(dir_okay=False, allow_dash=True), default=None,
              help="Also write time, eta, nu and the wave elevations as CSV.")
@report_errors
def simulate(scenario, output, vessel, duration, time_step, output_interval, seed, settings, csv_path):
    """Simulate a vessel in the time domain (Cummins equation with fluid memory).

    SCENARIO is a TOML file ('hydro2vessel template scenario' writes a commented one). The
    output holds eta, nu, nu_dot, the wave elevation and every load term with units, and the
    scenario text (after the command-line overrides) in its attributes.
    """
    from ..simulation import scenario as scn
    from ..simulation import simulate as run_simulation
    from ..simulation.output import write, write_csv

    overrides = []
    if vessel:
        overrides.append(("vessel.file", os.path.abspath(vessel)))
    for key, value in (("duration", duration), ("time_step", time_step), ("output_interval", output_interval),
                       ("seed", seed)):
        if value is not None:
            overrides.append((f"simulation.{key}", value))
    overrides += list(settings)
    inputs = [scenario] + scn.referenced_files(scn.apply_overrides(scn.load(scenario)[0], overrides))
    guard_outputs("simulate", inputs, {"-o": output, "--csv": csv_path}, stdout={"-o": None, "--csv": None})
    run = run_simulation(scenario, overrides=overrides)
    with output_path(output, ".nc") as target:
        write(run, target)
    if csv_path:
        with output_path(csv_path, ".csv") as target:
            write_csv(run, target)
    say(f"wrote {shown(output)}: {run.sizes['time']} samples over {run.attrs['duration']:g} s "
               f"({run.attrs['integrator']}, h = {run.attrs['time_step']:g} s, {run.sizes.get('component', 0)} "
               "wave components)")
