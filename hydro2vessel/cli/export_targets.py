"""``hydro2vessel export`` targets for the simulators users already run: MCSimPython, OpenFAST
HydroDyn, WEC-Sim BEMIO, OrcaFlex (docs/exports.md). :func:`add_targets` adds them to the
``export`` group with that group's input handling (it is passed in, so this module does not import
``cli/export.py`` back)."""

from __future__ import annotations

import os

import click

from ..errors import ExportError

from ._common import guard_outputs, output_path, report_errors, say, shown


def _mcsimpython(load_input, input_options):
    @click.command("mcsimpython", short_help="MCSimPython's vessel_json.json and vesselABC_json.json.")
    @click.argument("input", type=click.Path(exists=True))
    @click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
                  help="The vessel file, e.g. vessel_json.json (written atomically).")
    @click.option("--abc", "abc_output", type=click.Path(dir_okay=False), default=None,
                  help="Also write the fluid-memory file (vesselABC_json.json); needs a fitted dataset.")
    @click.option("--name", default=None, help="main.name [default: the dataset's vessel name].")
    @click.option("--speed-index", type=int, default=0, show_default=True,
                  help="Forward speed (index) of the fluid-memory model.")
    @input_options
    @report_errors
    def mcsimpython(input, output, abc_output, name, speed_index, fmt, options):
        """MCSimPython's vessel_json.json (and vesselABC_json.json): MSS's vessel structures as
        JSON, RAO phases as lags (MCSimPython's WaveLoad), about CO, 36 headings."""
        from ..formats.mcsimpython import writer

        guard_outputs("export mcsimpython", [input], {"-o": output, "--abc": abc_output})
        ds = load_input(input, fmt, options, "export mcsimpython --abc" if abc_output else "export mcsimpython",
                        fitted=bool(abc_output))
        with output_path(output, ".json") as target, output_path(abc_output, ".json") as abc_target:
            log = writer.write(ds, target, abc_path=abc_target, name=name, speed_index=speed_index)
        for line in log:
            say(f"  {line}")
        say(f"wrote {shown(output)}" + (f" and {shown(abc_output)}" if abc_output else ""))

    return mcsimpython


def _openfast(load_input, input_options):
    @click.command("openfast", short_help="OpenFAST HydroDyn: the WAMIT set and the state-space radiation .ss.")
    @click.argument("input", type=click.Path(exists=True))
    @click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
                  help="Output path without extension (STEM: writes STEM.1, STEM.3, STEM.hst, ..., STEM.ss).")
    @click.option("--fit", "fit_first", is_flag=True,
                  help="Fit the fluid-memory model first (hydro2vessel fit's defaults) when INPUT has none.")
    @click.option("--ulen", "length_scale", type=float, default=1.0, show_default=True,
                  help="WAMIT length scale ULEN (m) of the numeric files.")
    @input_options
    @report_errors
    def openfast(input, output, fit_first, length_scale, fmt, options):
        """HydroDyn's potential-flow input for PotMod = 1, RdtnMod = 2: the WAMIT numeric files
        without header lines and STEM.ss, the fitted radiation model in HydroDyn's layout (WAMIT
        axes about CO, output = radiation force, states grouped by DOF). Exit status 1 when --fit
        did not meet its target (the files are written all the same)."""
        import sys

        from ..formats.openfast import writer

        stem = os.path.splitext(output)[0] if os.path.splitext(output)[1].lower() in writer.EXTENSIONS else output
        guard_outputs("export openfast", [input], {"-o": [stem + ext for ext in writer.EXTENSIONS]})
        ds = load_input(input, fmt, options, "export openfast")
        converged = True
        if "radiation_model_A" not in ds:
            if not fit_first:
                raise ExportError(f"{input} has no fitted fluid-memory model, which HydroDyn's .ss holds: run "
                                  "'hydro2vessel fit' first, or add --fit")
            from ..fitting import fit

            ds = fit(ds)
            converged = str(ds.attrs.get("radiation_model_converged", "1")) != "0"
        paths = writer.write(ds, stem, length_scale=length_scale)
        say(f"wrote {', '.join(p.name for p in paths)} in {paths[0].parent} (ULEN = {length_scale:g}); HydroDyn: "
            f"PotFile = {os.path.basename(stem)}, RdtnMod = 2")
        if not converged:
            click.echo("error: the fluid-memory fit did not meet its target (run 'hydro2vessel fit' for its table)",
                       err=True)
            sys.exit(1)

    return openfast


def _bemio(load_input, input_options):
    @click.command("bemio", short_help="WEC-Sim's BEMIO .h5 (readBEMIOH5), with state_space from a fit.")
    @click.argument("input", type=click.Path(exists=True))
    @click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, allow_dash=True),
                  help="Output .h5 file (written atomically).")
    @click.option("--reference", type=click.Choice(["cg", "dataset"]), default="cg", show_default=True,
                  help="Coefficients about each body's centre of gravity (where WEC-Sim applies them) or about "
                       "the dataset's reference point.")
    @click.option("--irf-duration", type=float, default=100.0, show_default=True,
                  help="Length (s) of the radiation impulse response functions.")
    @input_options
    @report_errors
    def bemio(input, output, reference, irf_duration, fmt, options):
        """WEC-Sim's BEMIO HDF5 file: simulation_parameters, body properties, hydro_coeffs
        normalised as BEMIO does (A/rho, B/(rho w), X/(rho g)), radiation IRFs and, for a fitted
        dataset, state_space; WAMIT's frame, phases at the origin (needs h5py: the bemio extra)."""
        from ..formats.bemio import writer

        guard_outputs("export bemio", [input], {"-o": output}, stdout={"-o": None})
        ds = load_input(input, fmt, options, "export bemio")
        with output_path(output, ".h5") as target:
            writer.write(ds, target, reference=reference, irf_duration=irf_duration)
        say(f"wrote {shown(output)}: {ds.sizes['omega']} frequencies, {ds.sizes['wave_direction']} headings, "
            f"about {'each body' + chr(39) + 's CG' if reference == 'cg' else 'the dataset reference point'}"
            + ("" if "radiation_model_A" in ds else " (no state_space: the dataset is not fitted)"))

    return bemio


TARGETS = (_mcsimpython, _openfast, _bemio)


def add_targets(group: click.Group, *, load_input, input_options) -> None:
    """Add every target of :data:`TARGETS` to ``group`` (the ``export`` command group)."""
    for make in TARGETS:
        group.add_command(make(load_input, input_options))
