"""Exceptions with messages meant for users (the CLI prints them without a traceback)."""

from __future__ import annotations

import os


class Hydro2VesselError(Exception):
    """Base class of every error hydro2vessel reports to a user."""


class ParseError(Hydro2VesselError, ValueError):
    """A file does not have the expected layout.

    The message has the form ``FILE:LINE: expected ..., found ...`` so that editors and
    terminals can jump to the place.
    """

    def __init__(self, path, line: int | None, expected: str, found: str | None = None):
        self.path = os.fspath(path) if path is not None else "<input>"
        self.line = line
        self.expected = expected
        self.found = found
        where = f"{self.path}:{line}" if line else self.path
        text = f"{where}: expected {expected}"
        if found is not None:
            text += f", found {found}"
        super().__init__(text)


class FormatError(Hydro2VesselError, ValueError):
    """The input cannot be identified, or files of one case contradict each other."""


class ConventionError(Hydro2VesselError, ValueError):
    """A frame, reference-point or mirroring operation is not defined for this dataset."""


class ExportError(Hydro2VesselError, ValueError):
    """The dataset holds something the target format cannot represent (or an output would
    overwrite part of another case)."""


class KindError(Hydro2VesselError, ValueError):
    """A command was given a file of another kind (a simulation output where a vessel dataset
    belongs, ...); the message names the kind and the command that makes the right one."""

    def __init__(self, message: str, kind: str | None = None):
        super().__init__(message)
        self.kind = kind


class NotConvergedWarning(UserWarning):
    """A result a command computed missed its target (a fit inside an export): the command says so
    and exits 1, as ``hydro2vessel fit`` does."""
