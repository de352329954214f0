"""``hydro2vessel batch``: a scenario over a grid of sea states (and vessels), and convert/fit
over many inputs, serially or on a dask cluster.

    hydro2vessel batch SCENARIO.toml --grid GRID.toml -o RESULTS.nc [--method time|spectral|both]
    hydro2vessel batch convert 'cases/*/hull.out' -o OUTDIR/
    hydro2vessel batch fit 'OUTDIR/*.nc' -o FITDIR/
"""

from __future__ import annotations

import json
import os

import click
import numpy as np

from ._common import guard_outputs, output_path, parse_options, report_errors, say, shown
from .convert import convert_options, read_options, summary


class BatchGroup(click.Group):
    """``batch SCENARIO ...`` runs the grid (the ``run`` subcommand); ``batch convert|fit ...``."""

    def parse_args(self, ctx, args):
        if args and args[0] not in self.commands and not args[0].startswith("-"):
            args = ["run"] + list(args)
        return super().parse_args(ctx, args)


def executor_options(func):
    for option in reversed([
        click.option("--scheduler", default=None, metavar="ADDRESS",
                     help="Address of a running dask.distributed scheduler (e.g. tcp://host:8786); the workers "
                          "need hydro2vessel installed. [default: DASK_SCHEDULER_ADDRESS or dask's "
                          "scheduler-address setting, else a LocalCluster on this machine]"),
        click.option("--scheduler-file", default=None, type=click.Path(dir_okay=False), metavar="FILE",
                     help="The scheduler file of a running cluster ('dask scheduler --scheduler-file', dask-mpi)."),
        click.option("--workers", type=click.IntRange(min=1), default=None,
                     help="Worker processes of the LocalCluster (one thread each). [default: the CPUs this "
                          "process may use (dask.system.CPU_COUNT: affinity, cgroup limits)]"),
        click.option("--serial", is_flag=True, help="Run the cases one after another in this process (no dask)."),
        click.option("--retries", type=click.IntRange(min=0), default=2, show_default=True,
                     help="How often a case may lose its worker (killed, out of memory) and be run again: the "
                          "LocalCluster's allowed-failures (a remote scheduler keeps its own); a case whose data "
                          "were lost is resubmitted up to this often."),
    ]):
        func = option(func)
    return func


def output_folder_options(func):
    """-o OUTDIR and --summary of the commands that write one output per input."""
    func = click.option("--summary", "summary_path", type=click.Path(dir_okay=False, allow_dash=True), default=None,
                        help="Summary CSV file. [default: OUTDIR/summary.csv]")(func)
    return click.option("-o", "--output", "outdir", required=True, type=click.Path(file_okay=False, allow_dash=True),
                        help="Output folder: one <case>.nc per input, and summary.csv.")(func)


def _executor(scheduler, workers, serial, retries, scheduler_file=None):
    from ..batch import make_executor

    return make_executor(scheduler=scheduler, workers=workers, serial=serial, retries=retries,
                         scheduler_file=scheduler_file)


@click.group(cls=BatchGroup)
def batch():
    """Batch work: a scenario over a grid (operability over a scatter diagram), or convert/fit
    over many inputs, on a dask cluster when dask is installed (pip install 'hydro2vessel[dask]'),
    else serially with the same results.

    \b
    hydro2vessel batch SCENARIO.toml --grid GRID.toml -o RESULTS.nc   (see 'batch run --help')
    hydro2vessel batch convert 'cases/*/hull.out' -o OUTDIR/
    hydro2vessel batch fit 'OUTDIR/*.nc' -o FITDIR/
    """


@batch.command("run")
@click.argument("scenario", type=click.Path(exists=True, dir_okay=False))
@click.option("--grid", "grid_path", required=True, type=click.Path(exists=True, dir_okay=False),
              help="TOML grid of the scenario keys to sweep ('hydro2vessel template grid').")
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, allow_dash=True),
              help="Results netCDF file (written atomically).")
@click.option("--method", type=click.Choice(["time", "spectral", "both"]), default="time", show_default=True,
              help="time: simulate each case; spectral: statistics from the RAOs and the spectrum (fast "
                   "screening, linear model only); both: the two along a 'method' dimension.")
@click.option("--vessel", type=click.Path(exists=True, dir_okay=False), default=None,
              help="Vessel dataset (overrides [vessel] file).")
@click.option("--set", "settings", multiple=True, metavar="SECTION.KEY=VALUE",
              help="Override a scenario value for every case, e.g. --set simulation.duration=10800.")
@executor_options
@report_errors
def run(scenario, grid_path, output, method, vessel, settings, scheduler, scheduler_file, workers, serial, retries):
    """Run SCENARIO at every point of the grid and write the statistics of each case.

    The grid names scenario keys and their values (waves.Hs = [1, 2, 3], waves.Tp = [...],
    waves.direction_deg = [...], vessel.forward_speed_index = [...], vessel.file = [...]); their
    product is the set of cases. Each case gets a seed derived from its grid point alone, so a
    point gives the same realisation in any grid. The results hold, per grid point, method and
    DOF: eta_mean, eta_std, eta_max, eta_mpm (most probable maximum) and eta_tz (zero-crossing
    period) of the motion; with a
    [criteria] section in the scenario (roll_std_deg = 2, heave_std = 1.0, ...) the pass/fail
    table and, when the grid gives [weights], the operability in per cent.
    """
    from ..batch import load_grid, run_batch
    from ..io import save
    from ..simulation import scenario as scn

    raw = scn.apply_overrides(scn.load(scenario)[0], list(settings))
    grid = load_grid(grid_path)
    swept = [str(v) for v in grid.dimension("vessel").values] if "vessel" in grid.names else []
    guard_outputs("batch", [scenario, grid_path, vessel] + scn.referenced_files(raw) + swept, {"-o": output},
                  stdout={"-o": None})
    results = run_batch(scenario, grid_path, vessel=vessel, overrides=list(settings), method=method,
                        executor=_executor(scheduler, workers, serial, retries, scheduler_file))
    with output_path(output, ".nc") as target:
        save(results, target)
    dims = [d for d in results["eta_std"].dims if d not in ("method", "dof")]
    shape = " x ".join(f"{results.sizes[d]} {d}" for d in dims) or "1 case"
    say(f"wrote {shown(output)}: {results.attrs['cases']} cases ({shape}), methods {results.attrs['methods']}, "
               f"{results.attrs['failed_cases']} failed, {results.attrs['elapsed_seconds']:.1f} s on "
               f"{results.attrs['executor']}")
    if results.attrs.get("workers_lost"):
        say(f"note: {results.attrs['workers_lost']} worker(s) were lost during the batch; their cases ran again")
    if "operability" in results:
        say(_operability_text(results))
    elif "operable" in results:
        share = (results["operable"] == 1).mean(dims)
        for m in results["method"].values:
            say(f"operable ({m}): {100 * float(share.sel({'method': m})):.1f} % of the grid points (unweighted)")
    failures = json.loads(results.attrs["failures"])
    for line in failures[:10]:
        click.echo(f"failed: {line}", err=True)
    if len(failures) > 10:
        click.echo(f"failed: ... and {len(failures) - 10} more (case_status, case_notes in {output})", err=True)
    if failures:
        raise SystemExit(1)


def _operability_text(results) -> str:
    op = results["operability"]
    lines = [f"operability (%, weighted over {op.attrs['weighted_dims']}):"]
    other = [d for d in op.dims if d != "method"]
    for m in results["method"].values:
        sub = op.sel({"method": m})
        if not other:
            lines.append(f"  {m}: {float(sub):.1f}")
            continue
        for index in np.ndindex(*[sub.sizes[d] for d in other]):
            label = ", ".join(f"{d} = {sub[d].values[i]}" for d, i in zip(other, index))
            lines.append(f"  {m}: {label}: {float(sub.values[index]):.1f}")
    return "\n".join(lines)


def _guard_cases(command, cases, outdir, summary_path, extra_inputs=()):
    """No case output (OUTDIR/<case>.nc) nor the summary over an input of the batch."""
    outputs = {"-o": "-" if outdir == "-" else [os.path.join(outdir, c.name + ".nc") for c in cases],
               "--summary": summary_path or os.path.join(outdir, "summary.csv")}
    refused = "a batch writes one file per case into a folder"
    guard_outputs(command, [c.source for c in cases] + list(extra_inputs), outputs,
                  stdout={"-o": refused, "--summary": "the summary goes next to the outputs"})


def _write_summary(rows, outdir, summary_path):
    from ..batch.files import summary_csv, summary_table
    from ..io import write_text_atomic

    path = summary_path or os.path.join(outdir, "summary.csv")
    write_text_atomic(path, summary_csv(rows))
    click.echo(summary_table(rows))
    failed = sum(r.status != "ok" for r in rows)
    click.echo(f"{len(rows) - failed} of {len(rows)} case(s) written to {outdir}; summary in {path}")
    if failed:
        raise SystemExit(1)


@batch.command("convert")
@click.argument("inputs", nargs=-1, required=True)
@output_folder_options
@convert_options
@executor_options
@report_errors
def convert_many(inputs, outdir, summary_path, scheduler, scheduler_file, workers, serial, retries, **options):
    """Convert many cases, one output per case (the options of 'hydro2vessel convert' apply to all).

    INPUTS: glob patterns (quote them: 'cases/*/hull.out'), files, or folders of cases. A case
    that fails is reported in the summary; the others are written.
    """
    from ..batch.files import FileCase, convert_task, find_inputs, output_names, run_files

    paths = find_inputs(inputs, "hydro")
    kwargs = read_options(**options)
    cases = [FileCase(index=i, name=name, source=str(p), options=kwargs)
             for i, (p, name) in enumerate(zip(paths, output_names(paths)))]
    _guard_cases("batch convert", cases, outdir, summary_path, [options.get("particulars")])
    with _executor(scheduler, workers, serial, retries, scheduler_file) as executor:
        rows = run_files(cases, convert_task, executor, outdir, summary, label="convert")
    _write_summary(rows, outdir, summary_path)


@batch.command("fit")
@click.argument("inputs", nargs=-1, required=True)
@output_folder_options
@click.option("-O", "--option", "fit_options", multiple=True, metavar="KEY=VALUE",
              help="Option of hydro2vessel.fitting.fit (repeatable).")
@executor_options
@report_errors
def fit_many(inputs, outdir, summary_path, fit_options, scheduler, scheduler_file, workers, serial, retries):
    """Fit the fluid-memory model of many vessel datasets, one output per input.

    INPUTS: glob patterns ('converted/*.nc'), netCDF files, or folders of them.
    """
    from ..batch.files import find_inputs, fit_task, fitting_function, run_files

    function = fitting_function()
    cases = fit_cases(find_inputs(inputs, "dataset"), function, parse_options(fit_options))
    _guard_cases("batch fit", cases, outdir, summary_path)
    with _executor(scheduler, workers, serial, retries, scheduler_file) as executor:
        rows = run_files(cases, fit_task, executor, outdir, _fit_summary, label="fit")
    _write_summary(rows, outdir, summary_path)


def fit_cases(paths, function, options):
    """FileCases of datasets read here (a file that cannot be read is a failed case)."""
    from ..batch.files import FileCase, output_names
    from ..errors import Hydro2VesselError
    from ..kinds import VESSEL, open_input

    cases = []
    for i, (path, name) in enumerate(zip(paths, output_names(paths))):
        try:
            ds = open_input(path, "batch fit", VESSEL)
        except Hydro2VesselError as exc:
            ds = exc
        cases.append(FileCase(index=i, name=name, source=str(path), options=options, dataset=ds, function=function))
    return cases


def _fit_summary(ds) -> str:
    states = ds["radiation_model_states"].values.tolist() if "radiation_model_states" in ds else "?"
    return f"{summary(ds)}; memory states per speed: {states}"
