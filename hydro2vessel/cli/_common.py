"""Shared plumbing of the CLI commands: error reporting, warnings, option parsing."""

from __future__ import annotations

import functools
import os
import sys
import traceback
import warnings

import click

from ..errors import Hydro2VesselError


def report_errors(func):
    """Run a command body; user errors and warnings become one-line messages on stderr.

    Exit codes: 0 success, 1 a check failed (commands that check), 2 bad input,
    3 an internal error (set HYDRO2VESSEL_DEBUG=1 for the traceback).
    """

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                result = func(*args, **kwargs)
            except (Hydro2VesselError, FileNotFoundError, IsADirectoryError, PermissionError) as exc:
                _flush(caught)
                click.echo(f"error: {exc}", err=True)
                sys.exit(2)
            except click.exceptions.ClickException:
                _flush(caught)
                raise
            except KeyboardInterrupt:
                click.echo("interrupted: nothing was written", err=True)
                sys.exit(130)
            except Exception as exc:  # noqa: BLE001 - last line of defence for users
                _flush(caught)
                if os.environ.get("HYDRO2VESSEL_DEBUG"):
                    traceback.print_exc()
                click.echo(f"internal error: {type(exc).__name__}: {exc} "
                           "(set HYDRO2VESSEL_DEBUG=1 for details; please report it)", err=True)
                sys.exit(3)
        _flush(caught)
        return result

    return wrapper


def _flush(caught) -> None:
    seen = set()
    for item in caught:
        text = str(item.message)
        if text not in seen:
            seen.add(text)
            click.echo(f"warning: {text}", err=True)


def parse_point(text: str | None):
    """``co``, ``cg``, ``source`` or ``X,Y,Z`` (m)."""
    if text is None:
        return None
    key = text.strip().lower()
    if key in ("co", "cg", "source"):
        return key
    try:
        values = [float(v) for v in key.split(",")]
    except ValueError:
        raise click.BadParameter(f"{text!r}: use co, cg, source or X,Y,Z in metres") from None
    if len(values) != 3:
        raise click.BadParameter(f"{text!r}: a point needs three coordinates X,Y,Z")
    return values


def parse_options(pairs) -> dict:
    """``KEY=VALUE`` pairs; values parsed as int, float, true/false where they look like one."""
    out = {}
    for pair in pairs or ():
        if "=" not in pair:
            raise click.BadParameter(f"{pair!r}: use KEY=VALUE")
        key, value = pair.split("=", 1)
        out[key.strip().replace("-", "_")] = _value(value.strip())
    return out


def _value(text: str):
    low = text.lower()
    if low in ("true", "yes", "on"):
        return True
    if low in ("false", "no", "off"):
        return False
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    if "," in text:
        return [_value(v) for v in text.split(",")]
    return text
