"""``hydro2vessel export``: a vessel dataset to the files other tools read, one subcommand per
writer of the format registry (:func:`hydro2vessel.formats.list_formats`): its help, options and
defaults come from the writer's :class:`~hydro2vessel.formats.base.Option` list, so a new writer
needs no code here."""

from __future__ import annotations

import contextlib

import click

from ..formats import list_formats
from ._common import guard_outputs, output_path, parse_options, parse_point, report_errors, say, shown


def load_input(path: str, fmt: str | None, options, command: str, fitted: bool = False) -> xarray.Dataset:  # noqa: F821
    """A canonical dataset from a hydro2vessel vessel netCDF (``fitted``: with its memory model),
    or from any importable file (read with the defaults of ``hydro2vessel convert``); any other
    kind of file is refused (:mod:`hydro2vessel.kinds`)."""
    import hydro2vessel as h2v
    from ..kinds import FITTED, HYDRO, VESSEL, open_input

    def read(p):
        return h2v.read(p, format=fmt, **parse_options(options))

    if fmt not in (None, "netcdf"):
        return read(path)  # the format is named: its reader decides
    accepted = (FITTED,) if fitted else ((VESSEL,) if fmt == "netcdf" else (VESSEL, HYDRO))
    return open_input(path, command, *accepted, read=read)


def _unfitted(ds, target: str):
    """The hydrodynamic data of a fitted dataset (its memory model is not part of ``target``)."""
    import warnings

    from ..formats.mss.writer import without_memory_model

    if "radiation_model_A" not in ds:
        return ds
    warnings.warn(f"the fitted fluid-memory model is not exported: {target} has no place for it", stacklevel=2)
    return without_memory_model(ds)


@click.group()
def export():
    """Write a vessel dataset (a hydro2vessel netCDF, or any file 'convert' reads) in another
    tool's format."""


def _click_option(option) -> click.Option:
    """A command-line option from a writer's Option."""
    text = option.doc if "." in option.doc.split()[0] else option.doc[:1].upper() + option.doc[1:]
    if option.type is bool:
        switch = "/" in option.flag   # --header/--no-header; otherwise a flag that turns it on
        return click.Option([option.flag, option.name], is_flag=True, default=bool(option.default),
                            show_default=switch, help=text + ".")
    kind = {float: float, int: int, str: str, "point": str,
            "path": click.Path(dir_okay=False, allow_dash=True)}[option.type]
    if option.choices:
        kind = click.Choice(list(option.choices))
    if option.type == "point":   # parsed in the command; the writer's own default applies when omitted
        default = "" if option.default is None else f"  [default: {','.join(f'{v:g}' for v in option.default)}]"
        return click.Option([option.flag, option.name], type=str, default=None, metavar="X,Y,Z",
                            help=text + "." + default)
    return click.Option([option.flag, option.name], type=kind, default=option.default,
                        show_default=option.default is not None, help=text + ".")


def _command(fmt) -> click.Command:
    """``hydro2vessel export NAME INPUT -o OUTPUT [writer options]`` for one writer."""
    options = [o for o in fmt.write_options if o.type is not object]
    extra = [o for o in options if o.type == "path"]      # further output files (MSS's --abc)

    def callback(input, output, fmt_in, reader_options, **values):
        given = {o.flag: values[o.name] for o in extra}
        for option in options:
            if option.type == "point" and values[option.name] is not None:
                values[option.name] = parse_point(values[option.name])
        guard_outputs(f"export {fmt.name}", [input], {"-o": output if output == "-" else fmt.output_paths(output),
                                                      **given}, stdout={"-o": fmt.stdout_reason, **dict.fromkeys(given)})
        label = f"export {fmt.name}" + "".join(f" {flag}" for flag, path in given.items() if path is not None)
        ds = load_input(input, fmt_in, reader_options, label, fitted=fmt.needs_fit(**values))
        if not fmt.keeps_fit:
            ds = _unfitted(ds, f"{fmt.display_name}'s format")
        if output == "-" and "name" in values and values["name"] is None:
            values["name"] = "vessel"   # not the name of the temporary file behind '-o -'
        with contextlib.ExitStack() as stack:
            target = stack.enter_context(output_path(output, fmt.output_suffix))
            for option in extra:
                values[option.name] = stack.enter_context(output_path(values[option.name], option.suffix))
            log = fmt.write(ds, target, **{k: v for k, v in values.items() if v is not None})
        for line in log:
            say(f"  {line}")
        outputs = [shown(output)] + [shown(path) for path in given.values() if path is not None]
        say(fmt.summary(ds, outputs, output, **values))

    params = [click.Argument(["input"], type=click.Path(exists=True)),
              click.Option(["-o", "--output"], required=True, type=click.Path(dir_okay=False, allow_dash=True),
                           help=fmt.output_help)]
    params += [_click_option(o) for o in options]
    params += [click.Option(["--format", "fmt_in"], default=None,
                            help="Format of INPUT (netcdf for a hydro2vessel dataset, or a reader's name); detected "
                                 "when omitted."),
               click.Option(["-O", "--option", "reader_options"], multiple=True, metavar="KEY=VALUE",
                            help="Reader option when INPUT is not a hydro2vessel netCDF (repeatable).")]
    return click.Command(fmt.name, params=params, callback=report_errors(callback), help=fmt.write_help,
                         short_help=fmt.write_summary or fmt.description)


for _fmt in list_formats().values():
    if _fmt.can_write:
        export.add_command(_command(_fmt))
