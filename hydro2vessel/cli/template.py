"""``hydro2vessel template``: write a commented template file."""

from __future__ import annotations

from importlib import resources

import click

from ._common import guard_outputs, report_errors


def template_names() -> list[str]:
    return sorted(p.name.rsplit(".", 1)[0] for p in resources.files("hydro2vessel.templates").iterdir()
                  if p.name.endswith(".toml"))


@click.command()
@click.argument("kind")
@click.option("-o", "--output", type=click.Path(dir_okay=False, allow_dash=True), default=None,
              help="File to write (default: print to standard output).")
@report_errors
def template(kind, output):
    """Print or write a template: particulars, scenario, grid (see the list with KIND=list)."""
    from ..errors import Hydro2VesselError
    from ..io import write_text_atomic

    names = template_names()
    if kind == "list":
        click.echo("\n".join(names))
        return
    if kind not in names:
        raise Hydro2VesselError(f"no template {kind!r}; available: {', '.join(names)}")
    text = resources.files("hydro2vessel.templates").joinpath(f"{kind}.toml").read_text(encoding="utf-8")
    if output and output != "-":
        guard_outputs("template", [], {"-o": output})
        write_text_atomic(output, text)
        click.echo(f"wrote {output}")
    else:
        click.echo(text, nl=False)
