"""The ``hydro2vessel`` command line: a thin layer over the library.

Commands are registered in :data:`COMMANDS` and imported only when used, so that ``convert``
does not pay for matplotlib and a broken optional command cannot break the others.
"""

from __future__ import annotations

import importlib

import click

from .._version import __version__

# command name -> "module:attribute"
COMMANDS = {
    "batch": "hydro2vessel.cli.batch:batch",
    "check": "hydro2vessel.cli.check:check",
    "controlmodel": "hydro2vessel.cli.controlmodel:controlmodel",
    "convert": "hydro2vessel.cli.convert:convert",
    "export": "hydro2vessel.cli.export:export",
    "fit": "hydro2vessel.cli.fit:fit",
    "formats": "hydro2vessel.cli.formats:formats",
    "info": "hydro2vessel.cli.info:info",
    "maneuvering": "hydro2vessel.cli.maneuvering:maneuvering",
    "periods": "hydro2vessel.cli.periods:periods",
    "plot": "hydro2vessel.cli.plot:plot",
    "report": "hydro2vessel.cli.report:report",
    "template": "hydro2vessel.cli.template:template",
    "simulate": "hydro2vessel.cli.simulate:simulate",
}


class LazyGroup(click.Group):
    def list_commands(self, ctx):
        return sorted(COMMANDS)

    def get_command(self, ctx, name):
        target = COMMANDS.get(name)
        if target is None:
            return None
        module, attribute = target.split(":")
        return getattr(importlib.import_module(module), attribute)


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="hydro2vessel")
def main():
    """Hydrodynamic-code outputs (WAMIT, ShipX VERES, SEAWAY, capytaine, Nemoh, AQWA, HAMS) to
    simulation-ready vessel models: convert, inspect, fit fluid memory, simulate, plot, export.

    Run 'hydro2vessel COMMAND --help' for the inputs of each command.
    """
