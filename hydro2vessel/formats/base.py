"""The surface every format shares: :class:`Format` (what a format is, how its cases are found,
read and written) and :class:`Option` (one documented reader or writer option).

A format package (``formats/wamit/``, ...) defines one :class:`Format` subclass per format it
holds and lists the instances in its ``FORMATS``; :mod:`.registry` orders them. Readers return a
:class:`~hydro2vessel.formats.case.SourceCase` in the source's own frame (parsing only); the
assembler (:mod:`.assemble`) and the finishing step (:mod:`.finish`) are shared by all of them.
Writers take a canonical dataset and write atomically (a failure leaves nothing behind).
"""

from __future__ import annotations

import inspect
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from collections.abc import Callable, Sequence

from .. import dataset as dsm
from ..errors import ExportError, FormatError
from .assemble import assemble


class ExportWarning(UserWarning):
    """Part of a dataset that an export leaves out (the target format has no place for it)."""


@dataclass(frozen=True)
class Option:
    """One keyword option of a reader or writer.

    ``type`` is what the command line parses (``float``, ``int``, ``str``, ``bool``, ``"point"``
    for x,y,z, ``"path"``) and ``choices`` the accepted strings; ``cli`` the flag of the
    ``hydro2vessel export`` command (default ``--name-with-dashes``; readers take ``-O name=value``).
    """

    name: str
    default: Any
    doc: str
    type: Any = str
    choices: tuple | None = None
    cli: str | None = None
    suffix: str = ""          # "path" options: the suffix of the temporary file behind '-'

    @property
    def flag(self) -> str:
        return self.cli or "--" + self.name.replace("_", "-")

    def describe(self) -> str:
        default = "" if self.default is None else f" (default {self.default!r})"
        choices = f" [{'|'.join(map(str, self.choices))}]" if self.choices else ""
        return f"{self.name}{choices}{default}: {self.doc}"


class Format:
    """One file format hydro2vessel reads, writes, or both (as xarray's ``BackendEntrypoint``).

    Class attributes describe it. A reader sets ``reader`` (the function ``(path, **options) ->
    SourceCase`` whose keyword-only parameters ``read_options`` documents) and overrides
    :meth:`guess_can_open` and :meth:`case_files`; a writer sets ``writer`` (``(ds, path,
    **options)``, documented by ``write_options``) and, for several output files,
    :meth:`output_paths`.
    """

    reader: Callable[..., Any] | None = None    # (path, **options) -> SourceCase
    writer: Callable[..., Any] | None = None    # (ds, path, **options) -> export log (list of lines) or anything

    name: str = ""
    display_name: str = ""            # as the format's users write it (WAMIT, capytaine, MSS)
    description: str = ""
    url: str = ""
    extensions: tuple[str, ...] = ()
    read_options: tuple[Option, ...] = ()
    write_options: tuple[Option, ...] = ()
    write_extensions: tuple[str, ...] = ()   # what hydro2vessel.write recognises the format by
    reads_file_lists = False          # open_case takes an explicit list of files ("only these")
    give = ""                         # what the user names: "any file of the case", "the folder" ...
    notes = ""                        # one line for the README table: the options that matter most
    write_notes = ""
    # the 'hydro2vessel export NAME' command: its help, the -o help, why '-o -' cannot work (None:
    # it can), the suffix of the temporary file behind '-o -'
    write_help = ""
    write_summary = ""                # one line for 'hydro2vessel export --help'
    output_help = "Output file (written atomically)."
    stdout_reason: str | None = None
    output_suffix = ""
    keeps_fit = False                 # the target has a place for the fitted fluid-memory model

    # -- capabilities ------------------------------------------------------------------------
    @property
    def can_read(self) -> bool:
        return self.reader is not None

    @property
    def can_write(self) -> bool:
        return self.writer is not None

    # -- reading -----------------------------------------------------------------------------
    def guess_can_open(self, path) -> bool:
        """True when ``path`` (a file or folder) looks like a case of this format. Cheap, and never
        raises: detection asks every reader in the registry's order."""
        return False

    def case_files(self, path) -> list[Path]:
        """Every file the reader of ``path``'s case consumes (so that no output overwrites one)."""
        return [Path(path)] if Path(path).is_file() else []

    def open_case(self, path, **options):
        """Parse the case ``path`` names into a :class:`~hydro2vessel.formats.case.SourceCase` in
        the source's own frame."""
        if self.reader is None:
            raise FormatError(f"{self.name} is not a format hydro2vessel reads")
        return self.reader(path, **options)

    def open_dataset(self, path, **options):
        """The case as a canonical dataset about the source's reference point (assembled, not
        finished)."""
        return assemble(self.open_case(path, **options))

    # -- writing -----------------------------------------------------------------------------
    def write(self, ds, path, **options) -> list[str]:
        """Write the canonical dataset ``ds`` to ``path`` (atomically); returns the export log."""
        if self.writer is None:
            raise ExportError(f"{self.name} is not a format hydro2vessel writes")
        log = self.writer(ds, path, **options)
        return log if isinstance(log, list) and all(isinstance(line, str) for line in log) else []

    def output_paths(self, path, **options) -> list[str]:
        """Every file :meth:`write` may produce for ``path`` (outputs must never overwrite inputs)."""
        return [os.fspath(path)]

    def summary(self, ds, shown: list[str], path, **options) -> str:
        """The command line's last line after a write (``shown``: the outputs as the user named them)."""
        return "wrote " + " and ".join(shown)

    def needs_fit(self, **options) -> bool:
        """True when the export needs a fitted fluid-memory model."""
        return False

    # -- options -----------------------------------------------------------------------------
    def check_options(self, options: dict, writing: bool = False) -> None:
        """Unknown options are a user error (named with the known ones), not an internal one."""
        known = [o.name for o in (self.write_options if writing else self.read_options)]
        unknown = sorted(set(options) - set(known))
        if unknown:
            verb = "writer" if writing else "reader"
            raise FormatError(f"the {self.name} {verb} has no option {', '.join(unknown)}; its options: "
                              f"{', '.join(known) or 'none'}")

    def describe(self) -> str:
        """Name, what it does, what it reads from and writes to, and every option with its doc."""
        roles = [r for r, ok in (("reader", self.can_read), ("writer", self.can_write)) if ok]
        lines = [f"{self.name} ({' and '.join(roles)}): {self.description}"]
        if self.extensions:
            lines.append(f"  extensions: {' '.join(self.extensions)}")
        for title, options in (("read options", self.read_options if self.can_read else ()),
                               ("write options", self.write_options if self.can_write else ())):
            if options:
                lines.append(f"  {title}:")
                lines += [f"    {o.describe()}" for o in options]
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"<Format {self.name}: {'read' if self.can_read else ''}{'/' if self.can_read and self.can_write else ''}" \
               f"{'write' if self.can_write else ''}>"


def keyword_options(function) -> list[str]:
    """The keyword-only parameters of ``function`` (what its Option list must document)."""
    return [k for k, p in inspect.signature(function).parameters.items() if p.kind is p.KEYWORD_ONLY]


def has_extension(path, extensions: Sequence[str]) -> bool:
    return Path(path).suffix.lower() in {e.lower() for e in extensions}


def require_canonical(ds) -> None:
    """Refuse anything but a canonical vessel dataset (e.g. a raw capytaine file opened with
    ``hydro2vessel.load``): writers rely on its dimensions and conventions."""
    needed = (dsm.SPEED, dsm.OMEGA, dsm.DIRECTION, dsm.INFLUENCED, dsm.RADIATING)
    missing = [d for d in needed if d not in ds.dims]
    if missing or ds.attrs.get("time_convention") != dsm.CANONICAL_ATTRS["time_convention"]:
        raise ExportError("not a canonical hydro2vessel dataset" + (f" (no dimension {', '.join(missing)})"
                          if missing else " (its time convention is not exp(+i omega t))")
                          + ": convert the source file first, or name its --format")


def warn_left_out(ds, written, target: str, stacklevel: int = 3) -> list[str]:
    """Warn (ExportWarning) about the variables of ``ds`` that a writer has no place for: those not
    in ``written``. ``target`` names the files and why, e.g. "WAMIT files (WAMIT's numeric outputs
    have no place for them)". Returns their names."""
    left_out = [str(name) for name in ds.data_vars if name not in written]
    if left_out:
        warnings.warn(f"not in the {target}: {', '.join(left_out)}", ExportWarning, stacklevel=stacklevel)
    return left_out


# the fit's variables beyond radiation_model_* (fluid-memory.md §15): the source's A(inf) it
# replaced, and the speed terms B_inf(U), E_U (exactly zero at rest)
FIT_COMPANIONS = ("added_mass_infinite_frequency_of_source", "radiation_damping_infinite_frequency",
                  "radiation_restoring")


def without_fit(ds):
    """The hydrodynamic data of a dataset without anything the fluid-memory fit added; A(inf) is
    the one the fit used (the transforms refuse fitted datasets, whose model would not follow)."""
    from .mss.writer import without_memory_model

    return without_memory_model(ds).drop_vars(list(FIT_COMPANIONS), errors="ignore")
