"""``hydro2vessel formats``: every format read or written, with its options (the registry's)."""

from __future__ import annotations

import json

import click

from ._common import report_errors, say


@click.command()
@click.argument("names", nargs=-1)
@click.option("--json", "as_json", is_flag=True, help="Machine-readable output.")
@report_errors
def formats(names, as_json):
    """List the formats hydro2vessel reads (convert, --format, -O KEY=VALUE) and writes (export), in
    the order detection tries the readers, with every option and its default; NAMES selects some."""
    from ..errors import FormatError
    from ..formats import get_format, list_formats

    chosen = [get_format(n) for n in names] if names else list(list_formats().values())
    if as_json:
        def options(items):
            return [{"name": o.name, "default": o.default if o.type is not object else None, "doc": o.doc,
                     "choices": list(o.choices) if o.choices else None} for o in items]
        say(json.dumps([{"name": f.name, "description": f.description, "url": f.url, "reads": f.can_read,
                         "writes": f.can_write, "extensions": list(f.extensions),
                         "read_options": options(f.read_options) if f.can_read else [],
                         "write_options": options(f.write_options) if f.can_write else []} for f in chosen],
                       indent=2, default=str))
        return
    if not chosen:
        raise FormatError("no formats registered")
    say("\n\n".join(f.describe() for f in chosen))
