"""Line-oriented reading of ASCII outputs with exact error positions.

Every ``parse_*`` function of a format module takes an open text stream; this module turns such a
stream into numbered lines and offers the few token operations the parsers need, each raising a
:class:`~hydro2vessel.errors.ParseError` that names the file and the line.
"""

from __future__ import annotations

import hashlib
import io
import math
import os
import re
from pathlib import Path
from typing import IO, Any, TextIO, cast

import numpy as np

from ..errors import ParseError
from ._numbers import tokenize

# Fortran drops the "E" of three-digit exponents ("0.123456-100"); accept that form too.
_FORTRAN_EXPONENT = re.compile(r"^([+-]?(?:\d+\.?\d*|\.\d+))([+-]\d{2,3})$")


def to_float(token: str) -> float:
    """Parse one Fortran-style number (``E``/``D`` exponents, missing ``E``)."""
    try:
        return float(token)
    except ValueError:
        pass
    text = token.replace("D", "E").replace("d", "e")
    try:
        return float(text)
    except ValueError:
        match = _FORTRAN_EXPONENT.match(token)
        if match:
            return float(f"{match.group(1)}e{match.group(2)}")
        raise


def open_text(path) -> TextIO:
    """Open an ASCII output file: universal newlines, undecodable bytes kept visible."""
    return open(path, encoding="utf-8", errors="replace", newline=None)


class TextBuffer(io.TextIOBase):
    """A read-only text stream over a string that knows the file it came from.

    Unlike ``io.StringIO`` it hands out the string without copying (parsers read whole files),
    and it keeps line ends as they are (parsers use ``str.splitlines``: LF and CRLF alike).
    """

    def __init__(self, text: str, name: str):
        super().__init__()
        self._text, self._pos, self.name = text, 0, name

    def readable(self) -> bool:
        return True

    def read(self, size: int | None = -1) -> str:
        start = self._pos
        end = len(self._text) if size is None or size < 0 else min(len(self._text), start + size)
        self._pos = end
        return self._text if (start == 0 and end == len(self._text)) else self._text[start:end]

    def readline(self, size: int | None = -1) -> str:  # type: ignore[override]  # a text stream's
        end = self._text.find("\n", self._pos)
        end = len(self._text) if end < 0 else end + 1
        if size is not None and size >= 0:
            end = min(end, self._pos + size)
        line, self._pos = self._text[self._pos:end], end
        return line


def text_stream(data: bytes, name: str) -> TextIO:
    """A text stream over bytes already read."""
    return cast(TextIO, TextBuffer(data.decode("utf-8", errors="replace"), name))


class SourceFiles:
    """Reads each input file once: a text stream for its parser, and its sha256 record for the
    ``source_files`` attribute from the same bytes."""

    def __init__(self):
        self._records: dict[str, dict] = {}

    def stream(self, path) -> TextIO:
        path = Path(path)
        data = path.read_bytes()
        if str(path) not in self._records:
            self._records[str(path)] = _record(path.name, data)
        return text_stream(data, str(path))

    def records(self) -> list[dict]:
        return list(self._records.values())


def _record(name: str, data: bytes) -> dict:
    return {"path": name, "sha256": hashlib.sha256(data).hexdigest()}


def stream_name(stream: IO[Any], default: str = "<stream>") -> str:
    name = getattr(stream, "name", None)
    return os.fspath(name) if isinstance(name, (str, os.PathLike)) else default


class Lines:
    """Numbered lines of one text file, with token helpers that raise precise errors.

    ``index`` is 0-based into ``lines``; error messages use 1-based line numbers.
    """

    def __init__(self, lines: list[str], name: str):
        self.lines = lines
        self.name = name
        self.index = 0

    @classmethod
    def from_stream(cls, stream: TextIO, name: str | None = None) -> Lines:
        text = stream.read()
        return cls(text.splitlines(), name or stream_name(stream))

    # -- position -------------------------------------------------------------------------
    @property
    def line_number(self) -> int:
        """1-based number of the line that :meth:`next` returns next."""
        return self.index + 1

    def at_end(self, skip_blank: bool = True) -> bool:
        if skip_blank:
            while self.index < len(self.lines) and not self.lines[self.index].strip():
                self.index += 1
        return self.index >= len(self.lines)

    def error(self, expected: str, found: str | None = None, line: int | None = None) -> ParseError:
        return ParseError(self.name, line if line is not None else min(self.index, len(self.lines)) or 1,
                          expected, found)

    def next(self, what: str = "another line", skip_blank: bool = False) -> str:
        """Return the next line (optionally skipping blank lines); error at end of file."""
        while True:
            if self.index >= len(self.lines):
                raise ParseError(self.name, len(self.lines) + 1, what, "end of file")
            line = self.lines[self.index]
            self.index += 1
            if not skip_blank or line.strip():
                return line

    def peek(self) -> str | None:
        return self.lines[self.index] if self.index < len(self.lines) else None

    # -- tokens ---------------------------------------------------------------------------
    def numbers(self, count: int | None = None, what: str = "numbers", *, at_least: bool = False,
                skip_blank: bool = True, finite: bool = True) -> list[float]:
        """Read the next line as numbers.

        ``count`` exact number of numbers (or the minimum with ``at_least``); ``None`` = any,
        as long as the line is all numbers.
        """
        line = self.next(what, skip_blank=skip_blank)
        return self.numbers_of(line, count, what, at_least=at_least, finite=finite,
                               line_number=self.index)

    def leading_numbers(self, count: int, what: str, *, skip_blank: bool = True,
                        finite: bool = True, more_allowed: bool = False) -> list[float]:
        """The first ``count`` numbers of the next line; free text after them is ignored, but
        (unless ``more_allowed``) a further number is an error: a shifted value must not pass."""
        line = self.next(what, skip_blank=skip_blank)
        tokens = line.split()
        values = []
        for token in tokens[:count + 1]:
            try:
                values.append(to_float(token))
            except ValueError:
                break
        if len(values) < count or (len(values) > count and not more_allowed):
            expected = f"{count} leading numbers ({what})"
            raise ParseError(self.name, self.index, expected, f"{len(values)}: {line.strip()[:60]!r}")
        values = values[:count]
        if finite:
            self._check_finite(values, what, self.index, line)
        return values

    def numbers_of(self, line: str, count: int | None, what: str, *, at_least: bool = False,
                   finite: bool = True, line_number: int | None = None) -> list[float]:
        tokens = line.split()
        ln = line_number if line_number is not None else self.index
        if count is not None and (len(tokens) < count if at_least else len(tokens) != count):
            wanted = f"{'at least ' if at_least else ''}{count} numbers ({what})"
            raise ParseError(self.name, ln, wanted, f"{len(tokens)} fields: {line.strip()[:70]!r}")
        values = []
        for token in tokens:
            try:
                values.append(to_float(token))
            except ValueError:
                raise ParseError(self.name, ln, f"a number ({what})", repr(token)) from None
        if finite:
            self._check_finite(values, what, ln, line)
        return values

    def _check_finite(self, values, what, line_number, line):
        for v in values:
            if not math.isfinite(v):
                raise ParseError(self.name, line_number, f"a finite number ({what})", repr(line.strip()[:70]))

    def integers(self, count: int | None = None, what: str = "integers", **kw) -> list[int]:
        values = self.numbers(count, what, **kw)
        return [self.as_int(v, what, self.index) for v in values]

    def as_int(self, value: float, what: str, line_number: int | None = None) -> int:
        if value != int(value):
            raise ParseError(self.name, line_number or self.index, f"an integer ({what})", repr(value))
        return int(value)


class RowLines:
    """Row index -> 1-based line number of a numeric table, computed only when asked for
    (it is needed for error messages, not on the fast path)."""

    def __init__(self, lines: list[str], first: int, rows: int | None = None, numbers=None):
        self._lines, self._first, self._numbers = lines, first, numbers
        self._rows = rows

    def _map(self) -> np.ndarray:
        if self._numbers is None:
            keep = [k for k in range(self._first, len(self._lines)) if self._lines[k].strip()]
            self._numbers = np.asarray(keep, dtype=int) + 1
        return self._numbers

    def __getitem__(self, index):
        return self._map()[index]

    def __len__(self) -> int:
        return len(self._map()) if self._rows is None else self._rows


def numeric_table(lines: list[str], first: int, ncols: int, name: str, *,
                  what: str = "a data row") -> tuple[np.ndarray, RowLines]:
    """Parse ``lines[first:]`` (blank lines ignored) as a table with ``ncols`` numeric columns.

    Fast path: the exact bulk conversion of :mod:`._numbers` (plain ASCII, ``ncols`` numbers on every
    non-blank line), then :func:`numpy.loadtxt`. Any irregularity (wrong field count, text, Fortran
    exponents without ``E``) falls back to a line-by-line parse, which either succeeds or raises
    a ParseError at the offending line. Non-finite values are rejected with their line number.
    Returns ``(table, line_numbers)``; ``line_numbers[k]`` is the 1-based line of row k.
    """
    if not any(line.strip() for line in lines[first:]):
        return np.zeros((0, ncols)), RowLines(lines, first, 0, np.zeros(0, int))
    tokens = tokenize("\n".join(lines[first:]))
    if tokens is not None and np.all(tokens.per_line[tokens.per_line > 0] == ncols):
        values = tokens.values()     # exact and vectorised; None sends an odd token to the paths below
        if values is not None:
            return values.reshape(-1, ncols), RowLines(lines, first, values.size // ncols,
                                                       first + np.flatnonzero(tokens.per_line) + 1)
    try:
        table = np.loadtxt(lines[first:], dtype=float, ndmin=2, comments=None)
        if table.shape[1] != ncols:
            raise ValueError("column count")
        line_numbers = RowLines(lines, first, table.shape[0])
    except ValueError:
        rows, numbers = [], []
        reader = Lines(lines, name)
        for k in range(first, len(lines)):
            line = lines[k]
            if not line.strip():
                continue
            rows.append(reader.numbers_of(line, ncols, what, finite=False, line_number=k + 1))
            numbers.append(k + 1)
        table = np.array(rows, dtype=float).reshape(-1, ncols)
        line_numbers = RowLines(lines, first, len(numbers), np.array(numbers, dtype=int))
    bad = ~np.isfinite(table)
    if bad.any():
        row = int(np.nonzero(bad.any(axis=1))[0][0])
        ln = int(line_numbers[row])
        raise ParseError(name, ln, f"finite numbers ({what})", repr(lines[ln - 1].strip()[:70]))
    return table, line_numbers


def integer_column(table: np.ndarray, column: int, name: str, line_numbers: np.ndarray | RowLines,
                   what: str, lo: int | None = None, hi: int | None = None) -> np.ndarray:
    """Column ``column`` of a numeric table as integers, checked for integrality and range."""
    values = table[:, column]
    ints = np.rint(values).astype(np.int64)
    bad = values != ints
    if lo is not None:
        bad |= ints < lo
    if hi is not None:
        bad |= ints > hi
    if bad.any():
        row = int(np.nonzero(bad)[0][0])
        rng = f" in {lo}..{hi}" if lo is not None and hi is not None else ""
        raise ParseError(name, int(line_numbers[row]), f"an integer {what}{rng}", repr(values[row]))
    return ints


def first_token_is_number(line: str) -> bool:
    tokens = line.split()
    if not tokens:
        return False
    try:
        to_float(tokens[0])
        return True
    except ValueError:
        return False
