"""``hydro2vessel export`` targets for the simulators users already run: MCSimPython, OpenFAST
HydroDyn, WEC-Sim BEMIO, OrcaFlex (docs/exports.md). :func:`add_targets` adds them to the
``export`` group with that group's input handling (it is passed in, so this module does not import
``cli/export.py`` back)."""

from __future__ import annotations

import click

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


TARGETS = (_mcsimpython,)


def add_targets(group: click.Group, *, load_input, input_options) -> None:
    """Add every target of :data:`TARGETS` to ``group`` (the ``export`` command group)."""
    for make in TARGETS:
        group.add_command(make(load_input, input_options))
