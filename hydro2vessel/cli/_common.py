"""Shared plumbing of the CLI commands: error reporting, warnings, option parsing."""

from __future__ import annotations

import contextlib
import functools
import os
import shutil
import sys
import tempfile
import traceback
import warnings

import click

from ..errors import Hydro2VesselError


def report_errors(func):
    """Run a command body; user errors and warnings become one-line messages on stderr.

    Exit codes: 0 success, 1 a check failed (commands that check), 2 bad input,
    3 an internal error (set HYDRO2VESSEL_DEBUG=1 for the traceback), 130 interrupted,
    141 standard output closed by its reader (``| head``).
    """

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        _state["stdout_taken"] = False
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
            except BrokenPipeError:
                # the reader of standard output went away (| head): not an error of ours; keep
                # Python from complaining again when it flushes the closed stream at exit
                with contextlib.suppress(OSError):
                    os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
                sys.exit(141)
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


# ---------------------------------------------------------------------------------------------
# outputs: never over an input, '-' for standard output
# ---------------------------------------------------------------------------------------------
STDOUT = "-"
_state = {"stdout_taken": False}


def say(message: str = "", **kwargs) -> None:
    """A progress or result line: on stdout, or on stderr while stdout carries an output file."""
    click.echo(message, err=_state["stdout_taken"], **kwargs)


def shown(path) -> str:
    """How an output path is named in messages."""
    return "standard output" if path == STDOUT else os.fspath(path)


def _same_file(a: str, b: str) -> bool:
    if os.path.abspath(a) == os.path.abspath(b) or os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)  # hard links, case-insensitive file systems
    except OSError:
        return False


def input_files(paths) -> list[str]:
    """Every file the inputs stand for: a hydrodynamic case's files (WAMIT's .1 .3 ... next to the
    .out; a VERES run; a Nemoh folder), plain files as they are."""
    from ..formats import case_paths
    from ..kinds import own_kind

    found = []
    for path in paths:
        if path is None:
            continue
        path = os.fspath(path)
        if os.path.isfile(path):
            found.append(path)
            if own_kind(path) is not None:
                continue  # one of hydro2vessel's files, never part of a hydrodynamic case
        try:
            found += [os.fspath(p) for p in case_paths(path)]
        except Exception:  # noqa: BLE001 - not a case of a known format: the path alone
            pass
    return found


def guard_outputs(command: str, inputs, outputs: dict, *, stdout: dict | None = None) -> None:
    """Refuse (exit 2, nothing written) an output that is one of the command's input files or
    another output of the same run, and a '-' (standard output) where the format cannot go there.

    ``outputs``: option label -> path or list of paths (None: not written). ``stdout``: label ->
    None when '-' works for it (binary: not to a terminal), or the reason why it does not.
    """
    from ..errors import Hydro2VesselError

    stdout = stdout or {}
    files = input_files(inputs)
    seen: dict[str, str] = {}
    dashes = []
    for label, value in outputs.items():
        for path in ([value] if isinstance(value, (str, os.PathLike)) else list(value or ())):
            path = os.fspath(path)
            if path == STDOUT:
                if label not in stdout or stdout[label]:
                    reason = stdout.get(label) or "this output cannot go to standard output"
                    raise Hydro2VesselError(f"{label} -: {reason}; give a file name")
                dashes.append(label)
                continue
            for other in files:
                if _same_file(path, other):
                    raise Hydro2VesselError(f"{label} {path}: that is an input of 'hydro2vessel {command}' ({other}); "
                                            "it is left as it was: give another output name")
            for other, other_label in seen.items():
                if _same_file(path, other):
                    raise Hydro2VesselError(f"{label} {path}: the same file as {other_label} {other}")
            seen[path] = label
    if len(dashes) > 1:
        raise Hydro2VesselError(f"{' and '.join(dashes)} both want standard output: give one of them a file name")
    if dashes:
        if _binary_stdout().isatty():
            raise Hydro2VesselError(f"{dashes[0]} -: this output is a binary file; redirect standard output "
                                    "(> FILE) or pipe it, not to a terminal")
        _state["stdout_taken"] = True


def _binary_stdout():
    return getattr(sys.stdout, "buffer", sys.stdout)


@contextlib.contextmanager
def output_path(path, suffix: str = ""):
    """A path to write an output to: ``path`` itself, or for '-' a temporary file whose bytes go
    to standard output once the block succeeded (netCDF-4/HDF5, PNG and MAT writers need a real,
    seekable file)."""
    if path != STDOUT:
        yield path
        return
    with tempfile.TemporaryDirectory(prefix="hydro2vessel-stdout-") as folder:
        tmp = os.path.join(folder, "output" + suffix)
        yield tmp
        stream = _binary_stdout()
        with open(tmp, "rb") as handle:
            shutil.copyfileobj(handle, stream)
        stream.flush()
