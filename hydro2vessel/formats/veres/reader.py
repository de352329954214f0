"""ShipX VERES output files (``formats/veres.md``).

VERES (SINTEF Ocean's strip-theory seakeeping program) exports, per run:

* ``.re1`` motion transfer functions, ``.re8`` wave excitation (total, or total/FK/diffraction),
* ``.re7`` hydrodynamic coefficients (version 1: A, B, C; version 2 also the "additional" blocks
  A_add, B_add, C_add) and the viscous roll-damping line,
* ``.re2`` added resistance / mean drift (non-dimensional, surge, sway, yaw),
* ``.re9`` motion impulse-response fit (parsed and checked, not stored: its definition is unknown),
* ``.hyd`` the data-check table (parsed by label).

Files are identified by their title line, never by the extension. Any subset works; the user names
a folder or any one file of the run (the others are the VERES files with the same name stem), or an
explicit list of files. Every file is parsed by ``parse_*`` functions on open text streams: the
numeric body is checked against the layout the header announces (token counts per line, found on
the bytes) and converted in bulk, exactly (:mod:`._numbers`); anything unusual goes line by line,
so a damaged file gives ``FILE:LINE: expected ...``.

:func:`read` converts each forward speed with :func:`transforms.to_canonical` (VERES: x aft,
y starboard, z up, x from Lpp/2, z from the baseline, so CO is (0, 0, T) in VERES coordinates),
moves every speed from its own motion reference point (XMTN, 0, ZMTN) to one common point (the
first speed's), and stacks the speeds along ``forward_speed``. Strip-theory surge terms
(A11, A13, A15, B11, B13, B15 and transposes) are stored as NaN, not as zeros; VERES has no A(inf)
or A(0) (NaN, source "missing").
"""

from __future__ import annotations

import json
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO, cast

import numpy as np

from ... import dataset as dsm
from ... import transforms
from ...errors import FormatError, Hydro2VesselError, ParseError
from .._numbers import tokenize
from .._text import Lines, SourceFiles, stream_name, text_stream, to_float
from ..assemble import assemble
from ..case import SourceBody, SourceCase, SpeedBlock
from .conventions import (DRIFT_DOFS, FRAME, HYD_MARK, ROLL, SURGE_PAIRS, TITLES, co_in_source, drift_scale,
                          point)

VERES_KINDS = ("re1", "re2", "re7", "re8", "re9", "hyd")
MAX_DOF = 12                      # NDOF >= 6 (7 for surface-effect ships); more is a damaged header
TEN_PERCENT = 0.1


# ---------------------------------------------------------------------------------------------
# records
# ---------------------------------------------------------------------------------------------
@dataclass
class Header:
    kind: str
    title: str
    version: str | None
    text: dict                       # run name, ship name, loading condition
    rho: float
    g: float
    lpp: float
    beam: float
    draught: float
    lcg: float | None = None         # from Lpp/2, + aft (m)
    vcg: float | None = None         # above the baseline (m)
    nvel: int = 0
    nhead: int = 0
    nfreq: int = 0
    ndof: int = 6
    re7_version: int | None = None
    extra: dict = field(default_factory=dict)   # .swy: CB/CW/CM, ZG, line 11
    name: str = ""


@dataclass
class TransferFile:          # .re1, .re8 (and the .swy motion block)
    header: Header
    speed_lines: np.ndarray  # (NV, 5): VEL SINK TRIM XMTN ZMTN (.swy: 3 columns)
    headings_deg: np.ndarray  # (NH,)
    omega: np.ndarray        # (NF,)
    values: np.ndarray       # (NV, NH, NF, NDOF) complex; VERES axes
    parts: dict              # .re8 9-number variant: name -> (NV, NH, NF, NDOF)
    name: str
    resistance: np.ndarray | None = None   # .swy: R1 R2 (NV, NH, NF, 2)


@dataclass
class CoefficientFile:       # .re7
    header: Header
    mass: np.ndarray         # (NDOF, NDOF)
    speed_lines: np.ndarray
    headings_deg: np.ndarray
    omega: np.ndarray
    blocks: dict             # "A", "B", "C" (+ "A_add", "B_add", "C_add"): (NV, NH, NF, n, n)
    roll: np.ndarray         # (NV, NH, NF, 3): VISCDL VISCDN VISCDNL
    name: str


@dataclass
class DriftFile:             # .re2
    header: Header
    speeds: np.ndarray       # (NV,)
    headings_deg: np.ndarray
    omega: np.ndarray        # 4 decimals
    values: np.ndarray       # (NV, NH, NF, 3): F1' F2' F6'
    name: str


@dataclass
class ImpulseFile:           # .re9
    header: Header
    speed_lines: np.ndarray
    npoles: np.ndarray       # (NV, NDOF, NDOF)
    name: str


@dataclass
class HydFile:               # .hyd
    values: dict             # key -> {"specified": x|None, "calculated": x|None, "used": x, "line": n}
    name: str


# ---------------------------------------------------------------------------------------------
# identification
# ---------------------------------------------------------------------------------------------
READS_FILE_LISTS = True  # read() takes an explicit list of files ("only these"), see formats.registry.read


def _kind_of_title(line: str) -> str | None:
    head = line.strip().upper()
    for title, kind in TITLES:
        if head.startswith(title):
            return kind
    return None


def identify(path) -> str | None:
    """The kind of a ShipX export ('re1', 're2', 're7', 're8', 're9', 'hyd', 'swy') from its
    first lines, or None."""
    try:
        with open(path, "rb") as handle:
            head = handle.read(600).decode("latin-1")
    except (OSError, IsADirectoryError):
        return None
    lines = head.splitlines()
    if not lines:
        return None
    kind = _kind_of_title(lines[0])
    if kind:
        return kind
    if any(HYD_MARK in line.upper() for line in lines[:3]):
        return "hyd"
    return None


# ---------------------------------------------------------------------------------------------
# header and body machinery (shared with the .swy reader)
# ---------------------------------------------------------------------------------------------
def _positive(reader: Lines, values, names, line):
    for value, name in zip(values, names):
        if not value > 0:
            raise ParseError(reader.name, line, f"a positive {name}", repr(value))


def _count(reader: Lines, value: float, name: str, line: int, lo: int, hi: int | None = None) -> int:
    ivalue = reader.as_int(value, name, line)
    if ivalue < lo or (hi is not None and ivalue > hi):
        rng = f"{lo}..{hi}" if hi is not None else f">= {lo}"
        raise ParseError(reader.name, line, f"{name} {rng}", str(ivalue))
    return ivalue


def parse_header(reader: Lines, kind: str) -> Header:
    """Lines 1-6 (text) and the numeric header of a ShipX export of ``kind``."""
    expected_title = next(t for t, k in TITLES if k == kind)
    title = reader.next("the title line")
    if _kind_of_title(title) != kind:
        raise ParseError(reader.name, 1, f"the title {expected_title!r}", repr(title.strip()[:60]))
    version = None
    match = re.search(r"VERES\s+Version\s+(\S+)", title, re.IGNORECASE)
    if match:
        version = match.group(1)
    text = {}
    for n in range(2, 7):
        entry = reader.next(f"text line {n} of the header").strip()
        if ":" in entry:
            key, value = entry.split(":", 1)
            text[key.strip().lower().replace(" ", "_")] = value.strip()
    rho, g = reader.numbers(2, "RHO G", skip_blank=False)
    _positive(reader, (rho, g), ("RHO", "G"), reader.index)
    lpp, beam, draught = reader.numbers(3, "LPP B T", skip_blank=False)
    _positive(reader, (lpp, beam, draught), ("LPP", "B", "T"), reader.index)
    head = Header(kind, title.strip(), version, text, rho, g, lpp, beam, draught, name=reader.name)
    if kind == "re2":
        counts = reader.numbers(3, "NOVEL NOHEAD NOFREQ", skip_blank=False)
        line = reader.index
        head.nvel, head.nhead, head.nfreq = (_count(reader, v, n, line, 1)
                                             for v, n in zip(counts, ("NOVEL", "NOHEAD", "NOFREQ")))
        return head
    head.lcg, second = reader.numbers(2, "LCG VCG" if kind != "swy" else "LCG ZG", skip_blank=False)
    if kind == "swy":
        head.extra["ZG"] = second
        head.vcg = draught + second
        cb, cw, cm = reader.numbers(3, "CB CW CM", skip_blank=False)
        head.extra.update(CB=cb, CW=cw, CM=cm)
        head.extra["line11"] = reader.numbers(2, "two x positions (line 11)", skip_blank=False)
    else:
        head.vcg = second
    counts_line = reader.numbers(None, "NOVEL NOHEAD NOFREQ NDOF", skip_blank=False)
    line = reader.index
    if kind == "re7":
        if len(counts_line) == 2:       # "-1 k": version marker, then the counts
            if counts_line[0] != -1:
                raise ParseError(reader.name, line, "the file-version marker '-1 k'", repr(counts_line))
            head.re7_version = _count(reader, counts_line[1], "re7 file version", line, 1, 2)
            counts_line = reader.numbers(None, "NOVEL NOHEAD NOFREQ NDOF", skip_blank=False)
            line = reader.index
        else:
            head.re7_version = 1
    if len(counts_line) != 4:
        raise ParseError(reader.name, line, "4 numbers (NOVEL NOHEAD NOFREQ NDOF)",
                         f"{len(counts_line)} fields")
    head.nvel, head.nhead, head.nfreq = (_count(reader, v, n, line, 1)
                                         for v, n in zip(counts_line[:3], ("NOVEL", "NOHEAD", "NOFREQ")))
    head.ndof = _count(reader, counts_line[3], "NDOF", line, 6, MAX_DOF)
    return head


@dataclass
class Body:
    """The numeric body of a file checked against its layout."""
    values: np.ndarray       # all numbers, in file order
    lines: np.ndarray        # 1-based line number of each layout row
    codes: np.ndarray        # layout code of each row

    def rows(self, code: int) -> np.ndarray:
        return self.lines[self.codes == code]


HEAD_LINES = 32   # lines split before the body: more than any header (11) and the .re8 variant probe


class ExportLines(Lines):
    """The lines of one VERES export, split only as far as its header on the fast path: the
    numeric body after it is converted in bulk from the text (:func:`structured_body`), and all
    lines are split only when an error message needs them (or a reader goes past the header)."""

    def __init__(self, text: str, name: str):
        ends, pos = [], -1
        for _ in range(HEAD_LINES):
            pos = text.find("\n", pos + 1)
            if pos < 0:
                break
            ends.append(pos)
        head = text[:ends[-1] + 1] if pos >= 0 else text
        lines = head.splitlines()
        # the head is split exactly as the whole text would be: every line break in it is a "\n"
        self._ends = ends if pos >= 0 and len(lines) == len(ends) else None
        super().__init__(lines if self._ends is not None else text.splitlines(), name)
        self.text = text

    def split_all(self) -> None:
        if self._ends is not None:
            self.lines, self._ends = self.text.splitlines(), None

    def rest(self) -> str | None:
        """The text from line ``index`` on (None once all lines are split)."""
        if self._ends is None or self.index > len(self._ends):
            return None
        return self.text[self._ends[self.index - 1] + 1:] if self.index else self.text

    def row_limit(self) -> int:
        """More rows than the text can hold (a non-blank line but the last takes two characters)."""
        return len(self.text) // 2 + 2

    def next(self, what: str = "another line", skip_blank: bool = False) -> str:
        while True:
            if self.index >= len(self.lines):
                self.split_all()
            line = super().next(what)
            if not skip_blank or line.strip():
                return line

    def peek(self) -> str | None:
        if self.index >= len(self.lines):
            self.split_all()
        return super().peek()

    def at_end(self, skip_blank: bool = True) -> bool:
        self.split_all()
        return super().at_end(skip_blank)


@dataclass(frozen=True)
class Layout:
    """The rows a header announces: row k holds ``counts[k]`` numbers of kind ``codes[k]``.
    ``rows`` is the announced total; the arrays stop after ``limit`` rows (more than the file can
    hold, :meth:`ExportLines.row_limit`), so that a damaged header announcing billions of rows
    costs nothing and still gets the message a short file gets."""
    counts: np.ndarray
    codes: np.ndarray
    rows: int


def lines_of(count: int, code: int, times: int = 1, *, limit: int | None = None) -> Layout:
    """``times`` layout rows of ``count`` numbers of kind ``code``."""
    stored = times if limit is None else min(times, limit)
    return Layout(np.full(stored, count, np.int64), np.full(stored, code, np.int64), times)


def sequence(*parts: Layout, limit: int) -> Layout:
    return Layout(np.concatenate([p.counts for p in parts])[:limit], np.concatenate([p.codes for p in parts])[:limit],
                  sum(p.rows for p in parts))


def repeat(part: Layout, times: int, limit: int) -> Layout:
    # a truncated part is longer than limit already: one copy then holds the first limit rows
    copies = min(times, -(-limit // part.counts.size)) if part.counts.size else 0
    return Layout(np.tile(part.counts, copies)[:limit], np.tile(part.codes, copies)[:limit], times * part.rows)


def _bulk_body(reader: ExportLines, layout: Layout) -> Body | None:
    """The fast path of :func:`structured_body`: token counts per line from the bytes, then an
    exact vectorised conversion of all tokens (:mod:`._numbers`, ``float``'s semantics). None when
    anything is unusual (non-ASCII text, other blanks, a layout mismatch, a token that is not a
    finite number): the line-by-line path then finds and reports it."""
    text = reader.rest()
    tokens = tokenize(text) if text is not None else None
    if tokens is None:
        return None
    nonblank = np.flatnonzero(tokens.per_line)
    if nonblank.size != layout.rows or not np.array_equal(tokens.per_line[nonblank], layout.counts):
        return None
    values = tokens.values()
    if values is None:
        return None
    line_numbers = reader.index + nonblank + 1
    reader.index += tokens.line_count
    return Body(values, line_numbers, layout.codes)


def structured_body(reader: Lines, layout: Layout, what: dict) -> Body:
    """Check that the lines after the header have exactly the token counts of the layout
    (``layout.counts[k]`` numbers on layout row k, blank lines ignored) and convert them to floats.

    ``what[code]`` names the content of a row for error messages. Raises ParseError at the first
    row that does not fit, at a token that is not a number, or at a non-finite number. A clean
    body is converted in bulk (:func:`_bulk_body`); anything else line by line.
    """
    if isinstance(reader, ExportLines):
        body = _bulk_body(reader, layout)
        if body is not None:
            return body
        reader.split_all()
    counts, codes, total = layout.counts, layout.codes, layout.rows
    start = reader.index
    lines = reader.lines[start:]
    tokens_per_line = np.fromiter((len(line.split()) for line in lines), dtype=np.int64, count=len(lines))
    nonblank = np.nonzero(tokens_per_line)[0]
    found = tokens_per_line[nonblank]
    n = min(found.size, counts.size)
    bad = np.nonzero(found[:n] != counts[:n])[0]
    if bad.size:
        k = int(bad[0])
        ln = start + int(nonblank[k]) + 1
        raise ParseError(reader.name, ln, f"{counts[k]} numbers ({what[codes[k]]})",
                         f"{found[k]} fields: {reader.lines[ln - 1].strip()[:70]!r}")
    if found.size < total:
        k = found.size
        raise ParseError(reader.name, len(reader.lines) + 1,
                         f"{counts[k]} numbers ({what[codes[k]]}): the header announces "
                         f"{total} data lines", f"end of file after {found.size}")
    if found.size > total:
        ln = start + int(nonblank[total]) + 1
        raise ParseError(reader.name, ln, "the end of the file (all blocks the header announces were read)",
                         repr(reader.lines[ln - 1].strip()[:70]))
    line_numbers = start + nonblank + 1
    text = " ".join(lines)
    try:
        values = np.array(text.split(), dtype=float)
    except ValueError:
        values = _convert_slowly(reader, lines, nonblank, start, what, codes)
    if not np.all(np.isfinite(values)):
        first = int(np.nonzero(~np.isfinite(values))[0][0])
        row = int(np.searchsorted(np.cumsum(counts), first, side="right"))
        ln = int(line_numbers[row])
        raise ParseError(reader.name, ln, f"finite numbers ({what[codes[row]]})",
                         repr(reader.lines[ln - 1].strip()[:70]))
    reader.index = len(reader.lines)
    return Body(values, line_numbers, codes)


def _convert_slowly(reader, lines, nonblank, start, what, codes) -> np.ndarray:
    """Token by token (Fortran 'D' exponents, missing 'E'); a ParseError at the first bad token."""
    out = []
    for row, k in enumerate(nonblank):
        for token in lines[k].split():
            try:
                out.append(to_float(token))
            except ValueError:
                raise ParseError(reader.name, start + int(k) + 1, f"a number ({what[codes[row]]})",
                                 repr(token)) from None
    return np.asarray(out, dtype=float)


# row codes
SPEED, HEADING, FREQ, MATRIX_ROW, ROLL_LINE, DOF_LINE, DRIFT_LINE, PAIR, POLE, RESIST = range(10)
WHAT = {SPEED: "the speed line VEL SINK TRIM XMTN ZMTN", HEADING: "the heading line HEAD (deg)",
        FREQ: "the frequency line FREQ (rad/s)", MATRIX_ROW: "a matrix row",
        ROLL_LINE: "the roll-damping line VISCDL VISCDN VISCDNL", DOF_LINE: "a DOF line IDOF Re Im",
        DRIFT_LINE: "a drift line FREQ F1 F2 F6", PAIR: "the speed/heading line VEL HEAD",
        POLE: "a pole line Re(r) Im(r) Re(p) Im(p)", RESIST: "the added-resistance line R1 R2"}


def transfer_layout(nvel, nhead, nfreq, ndof, dof_tokens, speed_tokens=5, resist=False, *, limit: int) -> Layout:
    per_freq = sequence(lines_of(1, FREQ), *([lines_of(2, RESIST)] if resist else []), lines_of(dof_tokens, DOF_LINE, ndof),
                        limit=limit)
    per_head = sequence(lines_of(1, HEADING), repeat(per_freq, nfreq, limit), limit=limit)
    return repeat(sequence(lines_of(speed_tokens, SPEED), repeat(per_head, nhead, limit), limit=limit), nvel, limit)


def _grid_checks(reader: Lines, body: Body, head_values: np.ndarray, freq_values: np.ndarray):
    """Headings identical for every speed and unique; frequencies identical for every heading
    and speed, positive and unique. ``head_values`` (NV, NH), ``freq_values`` (NV, NH, NF)."""
    head_lines = body.rows(HEADING).reshape(head_values.shape)
    freq_lines = body.rows(FREQ).reshape(freq_values.shape)
    _same_everywhere(reader, head_values, head_lines, "the heading list of the first speed block", axis_count=1)
    _same_everywhere(reader, freq_values, freq_lines, "the frequency list of the first heading block", axis_count=2)
    headings = head_values[0]
    omega = freq_values[0, 0]
    _unique(reader, np.mod(np.round(headings, 6), 360.0), head_lines[0], "a heading not listed before")
    bad = np.nonzero(~(omega > 0))[0]
    if bad.size:
        raise ParseError(reader.name, int(freq_lines[0, 0, bad[0]]), "a positive wave frequency (rad/s)",
                         repr(float(omega[bad[0]])))
    _unique(reader, omega, freq_lines[0, 0], "a frequency not listed before in this heading block")
    return headings, omega


def _same_everywhere(reader, values, lines, reference, axis_count):
    flat = values.reshape((-1,) + values.shape[values.ndim - axis_count:])
    flat_lines = lines.reshape(flat.shape)
    first = flat[0]
    tol = 1e-7 * np.maximum(np.abs(first), 1.0)
    bad = np.nonzero(np.any((np.abs(flat - first) > tol).reshape(flat.shape[0], -1), axis=1))[0]
    if bad.size:
        b = int(bad[0])
        pos = np.nonzero((np.abs(flat[b] - first) > tol).ravel())[0][0]
        raise ParseError(reader.name, int(flat_lines[b].ravel()[pos]), f"{first.ravel()[pos]:.7g} as in {reference}",
                         repr(float(flat[b].ravel()[pos])))


def _unique(reader, values, lines, what):
    order = np.argsort(values, kind="stable")
    dup = np.nonzero(np.diff(values[order]) <= 1e-9 * np.maximum(np.abs(values[order][1:]), 1.0))[0]
    if dup.size:
        k = int(max(order[dup[0]], order[dup[0] + 1]))
        raise ParseError(reader.name, int(lines[k]), what, f"{values[k]:.7g} again")


def _speeds(reader: Lines, speed_lines: np.ndarray, body: Body) -> None:
    lines = body.rows(SPEED)
    _unique(reader, speed_lines[:, 0], lines, "a forward speed not listed before")


# ---------------------------------------------------------------------------------------------
# parsers (one per file kind; each takes an open text stream)
# ---------------------------------------------------------------------------------------------
def _reader(stream: TextIO) -> Lines:
    return Lines.from_stream(stream, stream_name(stream))


def _export_reader(stream: TextIO) -> ExportLines:
    return ExportLines(stream.read(), stream_name(stream))


def parse_transfer(stream: TextIO, kind: str = "re1") -> TransferFile:
    """``.re1`` (motions, m/m and rad/m) or ``.re8`` (excitation, N/m and N m/m) in VERES axes;
    also the ``.swy`` export (kind ``"swy"``: 3-number speed lines, R1 R2 before the DOF lines)."""
    reader = _export_reader(stream)
    head = parse_header(reader, kind)
    nv, nh, nf, n = head.nvel, head.nhead, head.nfreq, head.ndof
    # the .re8 variant with total, FK, diffraction, diffraction without speed terms: 9 numbers
    dof_tokens = 3
    if kind == "re8":
        sample = [line for line in reader.lines[reader.index:reader.index + 4] if line.strip()]
        if len(sample) >= 4 and len(sample[3].split()) == 9:
            dof_tokens = 9
    swy = kind == "swy"
    speed_tokens, extra = (3, 2) if swy else (5, 0)
    announced = transfer_layout(nv, nh, nf, n, dof_tokens, speed_tokens=speed_tokens, resist=swy,
                                limit=reader.row_limit())
    what = {**WHAT, SPEED: "the speed line VEL SINK TRIM"} if swy else WHAT
    body = structured_body(reader, announced, what)
    per_speed = body.values.reshape(nv, -1)
    speed_lines = per_speed[:, :speed_tokens]
    per_head = per_speed[:, speed_tokens:].reshape(nv, nh, -1)
    head_values = per_head[..., 0]
    per_freq = per_head[..., 1:].reshape(nv, nh, nf, -1)
    freq_values = per_freq[..., 0]
    rows = per_freq[..., 1 + extra:].reshape(nv, nh, nf, n, dof_tokens)
    _check_dof_column(reader, body, rows[..., 0], n)
    headings, omega = _grid_checks(reader, body, head_values, freq_values)
    _speeds(reader, speed_lines, body)
    values = rows[..., 1] + 1j * rows[..., 2]
    parts = {}
    if dof_tokens == 9:
        for k, part in enumerate(("Froude_Krylov_force", "diffraction_force", "diffraction_force_without_speed_terms")):
            parts[part] = rows[..., 3 + 2 * k] + 1j * rows[..., 4 + 2 * k]
    resistance = per_freq[..., 1:1 + extra] if swy else None
    return TransferFile(head, speed_lines, headings, omega, values, parts, reader.name, resistance)


def _check_dof_column(reader, body, idof, n):
    expected = np.arange(1, n + 1)
    bad = np.nonzero((idof != expected).ravel())[0]
    if bad.size:
        k = int(bad[0])
        lines = body.rows(DOF_LINE)
        raise ParseError(reader.name, int(lines[k]), f"DOF number {expected[k % n]} (IDOF)",
                         repr(float(idof.ravel()[k])))


def parse_re1(stream: TextIO) -> TransferFile:
    return parse_transfer(stream, "re1")


def parse_re8(stream: TextIO) -> TransferFile:
    return parse_transfer(stream, "re8")


def parse_re7(stream: TextIO) -> CoefficientFile:
    """``.re7`` version 1 or 2: M, then per speed/heading/frequency A (A_add) B (B_add) C (C_add)
    and the roll-damping line, dimensional SI in VERES axes about (XMTN, 0, ZMTN)."""
    reader = _export_reader(stream)
    head = parse_header(reader, "re7")
    nv, nh, nf, n = head.nvel, head.nhead, head.nfreq, head.ndof
    names = ("A", "A_add", "B", "B_add", "C", "C_add") if (head.re7_version or 1) >= 2 else ("A", "B", "C")
    nmat = len(names)
    limit = reader.row_limit()
    per_freq = sequence(lines_of(1, FREQ), lines_of(n, MATRIX_ROW, n * nmat), lines_of(3, ROLL_LINE), limit=limit)
    per_head = sequence(lines_of(1, HEADING), repeat(per_freq, nf, limit), limit=limit)
    per_speed = sequence(lines_of(5, SPEED), repeat(per_head, nh, limit), limit=limit)
    what = dict(WHAT)
    what[MATRIX_ROW] = f"a matrix row of {n} numbers"
    body = structured_body(reader, sequence(lines_of(n, MATRIX_ROW, n), repeat(per_speed, nv, limit), limit=limit), what)
    mass = body.values[:n * n].reshape(n, n)
    per_speed_values = body.values[n * n:].reshape(nv, -1)
    speed_lines = per_speed_values[:, :5]
    per_head_values = per_speed_values[:, 5:].reshape(nv, nh, -1)
    head_values = per_head_values[..., 0]
    per_freq_values = per_head_values[..., 1:].reshape(nv, nh, nf, -1)
    freq_values = per_freq_values[..., 0]
    matrices = per_freq_values[..., 1:1 + nmat * n * n].reshape(nv, nh, nf, nmat, n, n)
    roll = per_freq_values[..., 1 + nmat * n * n:]
    headings, omega = _grid_checks(reader, body, head_values, freq_values)
    _speeds(reader, speed_lines, body)
    if not mass[0, 0] > 0:
        raise ParseError(reader.name, int(body.lines[0]), "a positive mass M(1,1) (kg)", repr(float(mass[0, 0])))
    blocks = {name: matrices[..., k, :, :] for k, name in enumerate(names)}
    return CoefficientFile(head, mass, speed_lines, headings, omega, blocks, roll, reader.name)


def parse_re2(stream: TextIO) -> DriftFile:
    """``.re2``: per speed and heading ``VEL HEAD`` then NOFREQ lines ``FREQ F1' F2' F6'``."""
    reader = _export_reader(stream)
    head = parse_header(reader, "re2")
    nv, nh, nf = head.nvel, head.nhead, head.nfreq
    limit = reader.row_limit()
    block = sequence(lines_of(2, PAIR), lines_of(4, DRIFT_LINE, nf, limit=limit), limit=limit)
    body = structured_body(reader, repeat(block, nv * nh, limit), WHAT)
    blocks = body.values.reshape(nv, nh, -1)
    speed_values = blocks[..., 0]
    head_values = blocks[..., 1]
    rows = blocks[..., 2:].reshape(nv, nh, nf, 4)
    pair_lines = body.rows(PAIR).reshape(nv, nh)
    drift_lines = body.rows(DRIFT_LINE).reshape(nv, nh, nf)
    _same_everywhere(reader, speed_values.T[None], pair_lines.T[None], "the speed of the first heading block",
                     axis_count=1)
    _same_everywhere(reader, head_values, pair_lines, "the heading list of the first speed block", axis_count=1)
    _same_everywhere(reader, rows[..., 0], drift_lines, "the frequency list of the first block", axis_count=2)
    _unique(reader, speed_values[:, 0], pair_lines[:, 0], "a forward speed not listed before")
    _unique(reader, np.mod(np.round(head_values[0], 6), 360.0), pair_lines[0], "a heading not listed before")
    omega = rows[0, 0, :, 0]
    bad = np.nonzero(~(omega > 0))[0]
    if bad.size:
        raise ParseError(reader.name, int(drift_lines[0, 0, bad[0]]), "a positive wave frequency (rad/s)",
                         repr(float(omega[bad[0]])))
    _unique(reader, omega, drift_lines[0, 0], "a frequency not listed before in this block")
    return DriftFile(head, speed_values[:, 0], head_values[0], omega, rows[..., 1:], reader.name)


def parse_re9(stream: TextIO) -> ImpulseFile:
    """``.re9``: per speed the speed line, then NDOF**2 blocks ``i j NPOLE`` + NPOLE pole lines
    (layout of ``veres.md`` §5; the meaning of the fit is not known, so only its shape is kept)."""
    reader = _reader(stream)
    head = parse_header(reader, "re9")
    n = head.ndof
    speed_lines, npoles = [], np.zeros((head.nvel, n, n), dtype=np.int64)
    for v in range(head.nvel):
        speed_lines.append(reader.numbers(5, WHAT[SPEED]))
        for i in range(1, n + 1):
            for j in range(1, n + 1):
                ii, jj, npole = reader.numbers(3, "the block line i j NPOLE")
                line = reader.index
                if (reader.as_int(ii, "i", line), reader.as_int(jj, "j", line)) != (i, j):
                    raise ParseError(reader.name, line, f"the block of pair i={i} j={j}", f"{ii:g} {jj:g}")
                npoles[v, i - 1, j - 1] = _count(reader, npole, "NPOLE", line, 0, 10000)
                for _ in range(npoles[v, i - 1, j - 1]):
                    reader.numbers(4, WHAT[POLE])
    if not reader.at_end():
        raise ParseError(reader.name, reader.line_number, "the end of the file", repr((reader.peek() or "").strip()[:60]))
    return ImpulseFile(head, np.asarray(speed_lines), npoles, reader.name)


HYD_LABELS = (
    ("Lpp", re.compile(r"^\s*length\s+between\s+perpendiculars", re.I)),
    ("beam", re.compile(r"^\s*breadth", re.I)),
    ("draught", re.compile(r"^\s*draught", re.I)),
    ("sinkage", re.compile(r"^\s*sinkage", re.I)),
    ("trim", re.compile(r"^\s*trim", re.I)),
    ("displacement", re.compile(r"^\s*displacement", re.I)),
)
HYD_SYMBOLS = ("KB", "VCG", "LCB", "LCG", "Cb", "Cw", "Cp", "Cm", "GMl", "GMt", "r44", "r55", "r66", "r46")
_HYD_SYMBOL = re.compile(r",\s*(" + "|".join(HYD_SYMBOLS) + r")\b", re.I)
_HYD_VALUE = re.compile(r"^([-+]?(?:\d+\.?\d*|\.\d+)(?:[EeDd][-+]?\d+)?)(\*?)$")


def parse_hyd(stream: TextIO) -> HydFile:
    """``.hyd`` data check: values by label (``veres.md`` §6). A row has one or two values
    (Specified, Calculated); the one marked ``*`` is the one VERES used (else the last)."""
    reader = _reader(stream)
    lines = reader.lines
    if not any(HYD_MARK in line.upper() for line in lines[:3]):
        raise ParseError(reader.name, 2, f"the title {HYD_MARK!r}", repr(lines[1].strip()[:60]) if len(lines) > 1 else "end of file")
    columns = None
    values: dict = {}
    for k, line in enumerate(lines):
        if re.search(r"\bSpecified\b.*\bCalculated\b", line):
            columns = (line.index("Specified") + len("Specified"), line.index("Calculated") + len("Calculated"))
            continue
        key: str | None = None
        rest_start = 0
        for name, pattern in HYD_LABELS:
            match = pattern.search(line)
            if match:
                key, rest_start = name, match.end()
                break
        if key is None:
            match = _HYD_SYMBOL.search(line)
            if match:
                key = next(s for s in HYD_SYMBOLS if s.lower() == match.group(1).lower())
                rest_start = match.end()
        if key is None:
            continue
        close = line.rfind(")")
        start = max(rest_start, close + 1)
        tokens = [(m.group(0), m.end() + start) for m in re.finditer(r"\S+", line[start:])]
        if not 1 <= len(tokens) <= 2:
            raise ParseError(reader.name, k + 1, f"one or two values of {key} (Specified, Calculated)",
                             f"{len(tokens)} fields: {line.strip()[:70]!r}")
        entry: dict[str, Any] = {"specified": None, "calculated": None, "used": None, "line": k + 1}
        for position, (token, end) in enumerate(tokens):
            match = _HYD_VALUE.match(token)
            if not match:
                raise ParseError(reader.name, k + 1, f"a number of {key}", repr(token))
            value = to_float(match.group(1))
            if not math.isfinite(value):
                raise ParseError(reader.name, k + 1, f"a finite number of {key}", repr(token))
            column = "calculated"
            if len(tokens) == 2:
                column = "specified" if position == 0 else "calculated"
            elif columns is not None:
                column = "specified" if abs(end - columns[0]) < abs(end - columns[1]) else "calculated"
            entry[column] = value
            if match.group(2):
                entry["used"] = value
        if entry["used"] is None:
            entry["used"] = to_float(cast(re.Match, _HYD_VALUE.match(tokens[-1][0])).group(1))   # matched above
        if key in values:
            raise ParseError(reader.name, k + 1, f"{key} once (first on line {values[key]['line']})", "it again")
        values[key] = entry
    if not values:
        raise ParseError(reader.name, len(reader.lines) + 1, "labelled data-check values (Lpp, Breadth, Draught, ..., r66)",
                         "end of file without any")
    return HydFile(values, reader.name)


PARSERS = {"re1": parse_re1, "re8": parse_re8, "re7": parse_re7, "re2": parse_re2, "re9": parse_re9,
           "hyd": parse_hyd}


def parse_file(path, kind: str | None = None):
    """Parse one ShipX file by its kind (identified from its title when not given)."""
    kind = kind or identify(path)
    if kind not in PARSERS:
        raise FormatError(f"{path}: not a VERES file (line 1 is not a VERES title, nor a .hyd data check)")
    return PARSERS[kind](text_stream(Path(path).read_bytes(), os.fspath(path)))


# ---------------------------------------------------------------------------------------------
# finding the files of a run
# ---------------------------------------------------------------------------------------------
def _stem(path: Path) -> str:
    return path.stem if path.suffix else path.name


EXPECTED_TITLES = {".re1": "MOTION TRANSFER FUNCTIONS", ".re2": "ADDED RESISTANCE", ".re7": "HYDRODYNAMIC COEFFICIENTS",
                   ".re8": "WAVE EXCITATION FORCE TRANSFER FUNCTIONS", ".re9": "MOTION IMPULSE RESPONSE FUNCTIONS",
                   ".hyd": HYD_MARK}


def _untitled(path: Path) -> ParseError:
    """The error for a file named like a VERES export whose title line is missing or damaged: it
    would otherwise be left out of the run without a word."""
    try:
        with open(path, "rb") as handle:
            first = handle.readline(200).decode("latin-1").strip()
    except OSError:
        first = ""
    title = EXPECTED_TITLES[path.suffix.lower()]
    return ParseError(path, 1, f"the title line {title!r} (VERES files are recognised by it; name the other "
                               "files of the run explicitly to leave this one out)",
                      repr(first[:60]) if first else "an empty line")


def _check_titled(path: Path, kinds) -> str | None:
    """The kind of ``path``; a ParseError when it is named like a VERES file of ``kinds`` but has
    no title line."""
    kind = identify(path)
    if kind is None and path.suffix.lower() in EXPECTED_TITLES and path.suffix.lower().lstrip(".") in kinds:
        raise _untitled(path)
    return kind


def case_files(path, kinds=VERES_KINDS) -> dict[str, Path]:
    """kind -> path for the run ``path`` names: a folder (one run in it), one file (the files with
    the same stem next to it), or a list of files (exactly those). A file with a VERES extension
    but no title line is an error at its line 1, never silently left out."""
    if isinstance(path, (list, tuple)):
        found: dict[str, Path] = {}
        for item in path:
            item = Path(item)
            if item.is_dir():
                raise FormatError(f"{item}: give files or one folder, not both")
            kind = _check_titled(item, kinds)
            if kind is None or kind not in kinds:
                raise FormatError(f"{item}: not a {'/'.join(kinds)} file (identified by its title line)")
            if kind in found:
                raise FormatError(f"{item}: a second {kind} file (first: {found[kind]})")
            found[kind] = item
        return found
    path = Path(path)
    if path.is_dir():
        by_stem: dict[str, dict[str, Path]] = {}
        untitled: dict[str, list[Path]] = {}
        for item in sorted(path.iterdir()):
            if item.is_file():
                kind = identify(item)
                if kind is not None and kind in kinds:
                    by_stem.setdefault(_stem(item), {})[kind] = item
                elif kind is None and item.suffix.lower().lstrip(".") in kinds:
                    untitled.setdefault(_stem(item), []).append(item)
        for stem, items in untitled.items():
            if stem in by_stem or not by_stem:
                raise _untitled(items[0])
        if not by_stem:
            raise FormatError(f"{path}: no {'/'.join(kinds)} files (by title line) in this folder")
        if len(by_stem) > 1:
            raise FormatError(f"{path}: several runs in this folder ({', '.join(sorted(by_stem))}): name one file")
        return next(iter(by_stem.values()))
    if not path.exists():
        raise FormatError(f"{path}: no such file")
    kind = _check_titled(path, kinds)
    if kind is None or kind not in kinds:
        raise FormatError(f"{path}: not a {'/'.join(kinds)} file (identified by its title line)")
    found = {kind: path}
    for item in sorted(path.parent.iterdir()):
        if item != path and item.is_file() and _stem(item) == _stem(path):
            other = _check_titled(item, kinds)
            if other is not None and other in kinds and other not in found:
                found[other] = item
    return found


def can_read(path) -> bool:
    """True for a VERES export (by title) or a folder holding one VERES run."""
    try:
        files = case_files(path)
    except ParseError:
        return True  # a VERES file without its title: read() reports it at its line 1
    except (OSError, Hydro2VesselError, TypeError):
        return False
    return any(kind in files for kind in ("re1", "re2", "re7", "re8"))


def sibling_swy(files: dict[str, Path]) -> Path | None:
    """The .swy export of the same run, if there is one next to the VERES files."""
    any_file = next(iter(files.values()))
    for item in any_file.parent.iterdir():
        if item.is_file() and _stem(item) == _stem(any_file) and identify(item) == "swy":
            return item
    return None


# ---------------------------------------------------------------------------------------------
# assembling a run
# ---------------------------------------------------------------------------------------------
veres_point = point   # the former name


def _same(a, b, rtol=1e-6, atol=0.0) -> bool:
    return bool(np.allclose(np.asarray(a, float), np.asarray(b, float), rtol=rtol, atol=atol))


def _check_headers(records: dict) -> Header:
    """Files of one run must agree on the header values they share; returns the fullest header."""
    order = [k for k in ("re7", "re1", "re8", "re9", "re2") if k in records]
    first = records[order[0]]
    reference = first.header
    for kind in order[1:]:
        other = records[kind].header
        for attr in ("rho", "g", "lpp", "beam", "draught", "lcg", "vcg"):
            a, b = getattr(reference, attr), getattr(other, attr)
            if a is not None and b is not None and not _same(a, b):
                raise FormatError(f"{other.name}: {attr.upper()} = {b:.8g} differs from {a:.8g} in {reference.name}")
        for attr in ("nvel", "nhead", "nfreq") + (("ndof",) if kind != "re2" else ()):
            a, b = getattr(reference, attr), getattr(other, attr)
            if a != b:
                raise FormatError(f"{other.name}: {attr.upper()} = {b} differs from {a} in {reference.name}")
    return reference


def _check_grids(records: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
    """Speeds (speed lines), headings and frequencies common to the files; .re2 by nearest value."""
    exact = [k for k in ("re7", "re1", "re8") if k in records]
    if exact:
        ref = records[exact[0]]
        speed_lines, headings, omega, name = ref.speed_lines, ref.headings_deg, ref.omega, ref.name
        for kind in exact[1:]:
            rec = records[kind]
            for label, a, b in (("speed lines (VEL SINK TRIM XMTN ZMTN)", speed_lines, rec.speed_lines),
                                ("headings", headings, rec.headings_deg), ("frequencies", omega, rec.omega)):
                if a.shape != b.shape or not _same(a, b, rtol=1e-6, atol=1e-6):
                    raise FormatError(f"{rec.name}: its {label} differ from those of {name}")
    else:
        ref = records["re2"]
        speed_lines = np.column_stack([ref.speeds, np.full((ref.speeds.size, 4), np.nan)])
        headings, omega, name = ref.headings_deg, ref.omega, ref.name
    if "re9" in records:
        rec = records["re9"]
        if not _same(rec.speed_lines, speed_lines, rtol=1e-6, atol=1e-6) and exact:
            raise FormatError(f"{rec.name}: its speed lines differ from those of {name}")
    if "re2" in records and exact:
        rec = records["re2"]
        if not _same(rec.speeds, speed_lines[:, 0], rtol=1e-5, atol=5e-6):
            raise FormatError(f"{rec.name}: speeds {rec.speeds.tolist()} differ from those of {name}")
        if not _same(rec.headings_deg, headings, atol=5e-3):
            raise FormatError(f"{rec.name}: headings {rec.headings_deg.tolist()} differ from those of {name}")
    return speed_lines, headings, omega, name


def _drift_index(drift: DriftFile, omega: np.ndarray) -> np.ndarray:
    """Position of each .re2 frequency (4 decimals) on the run's grid (nearest, tolerance 5e-5)."""
    index = np.abs(drift.omega[:, None] - omega[None, :]).argmin(axis=1)
    miss = np.abs(omega[index] - drift.omega) > 5e-5 + 1e-9
    if miss.any():
        k = int(np.nonzero(miss)[0][0])
        raise FormatError(f"{drift.name}: frequency {drift.omega[k]:.4f} rad/s is not on the frequency grid of "
                          "the other files (tolerance 5e-5)")
    if np.unique(index).size != index.size:
        raise FormatError(f"{drift.name}: two frequencies fall on the same frequency of the other files")
    return index


def _radii_from_mass(M: np.ndarray, r_offset: np.ndarray) -> np.ndarray:
    """Radii of gyration about the CG from M about a point with CG offset r (VERES axes)."""
    m = M[0, 0]
    Mg = _move_matrix(M, r_offset)
    diag = np.diag(Mg)[3:6]
    return np.sqrt(np.maximum(diag, 0.0) / m)


def _move_matrix(X: np.ndarray, d: np.ndarray) -> np.ndarray:
    """A force-per-motion matrix about a point moved by d (conventions §8.2): H(-d)^T X H(-d)."""
    H = transforms.H_matrix(-np.asarray(d, float))
    n = X.shape[-1]
    if n != 6:
        full = np.eye(n)
        full[:6, :6] = H
        H = full
    return H.T @ X @ H


def _mass_point(M: np.ndarray, cg: np.ndarray) -> np.ndarray:
    """The point (VERES xyz) about which M_RB is given, from its m x r coupling terms and the CG."""
    m = M[0, 0]
    # upper-right block of M_RB about p is -m S(r), r = CG - p (any right-handed axes)
    r = np.array([(M[1, 5] - M[2, 4]) / 2.0, (M[2, 3] - M[0, 5]) / 2.0, (M[0, 4] - M[1, 3]) / 2.0]) / m
    return cg - r


def open_case(path, *, motion_reference=None, water_depth: float = np.inf,
              clip_roll_damping: bool = False) -> SourceCase:
    """Read a VERES run (VERES's frame, every speed about its own motion reference point; the
    assembler moves them to the first speed's).

    Parameters
    ----------
    path: a folder holding one run, any one file of it, or a list of files (exactly those).
    motion_reference: (XMTN, ZMTN) in VERES coordinates (m; x from Lpp/2 positive aft, z above the
        baseline) when no file gives the speed line (only ``.re2``/``.hyd``); default: the files'.
    water_depth: m; the VERES files do not say it (default deep water, recorded).
    clip_roll_damping: clip negative VISCDL + VISCDNL to zero before storing it as
        ``external_damping`` (MSS does; VERES's own RAOs use the values as printed; default off).
    """
    files = case_files(path)
    if not any(k in files for k in ("re1", "re2", "re7", "re8")):
        raise FormatError(f"{path}: no VERES hydrodynamic data (.re1, .re2, .re7 or .re8) in "
                          f"{', '.join(str(p) for p in files.values())}")
    sources = SourceFiles()      # each file read once: its text for the parser, its sha256 from the same bytes
    records: dict[str, Any] = {kind: PARSERS[kind](sources.stream(p)) for kind, p in files.items()}
    notes: list[str] = []
    hyd, impulse = records.pop("hyd", None), records.pop("re9", None)
    header = _check_headers(records)
    if impulse is not None:
        _check_headers({**records, "re9": impulse})
    speed_lines, headings_deg, omega, _ = _check_grids({**records, **({"re9": impulse} if impulse else {})})
    hydv = hyd.values if hyd else {}
    if hyd:
        _check_hyd(hyd, header, [records[k].name for k in records][0])
    cg, cb, lcg = _centres(header, hydv)
    speed_lines = _motion_reference(path, speed_lines, motion_reference, header, hydv, lcg, notes)
    points = np.column_stack([speed_lines[:, 3], np.zeros(speed_lines.shape[0]), speed_lines[:, 4]])
    order = np.argsort(omega)
    data_speed: list[dict] = [dict() for _ in points]
    attrs: dict = {}
    coef = records.get("re7")
    if coef is not None:
        _coefficients(coef, data_speed, order, cg, points, attrs, notes, clip_roll_damping)
    _wave_data(records, data_speed, order, omega[order], headings_deg.size, header, attrs, notes)
    if coef is not None and "re1" in records:
        _roll_wave_amplitude(coef, records["re1"], data_speed, order, attrs, notes)
    body = _body(coef, hydv, cg, cb, points, header.rho, notes)
    attrs.update(_provenance(records, header, coef, hydv))
    if not np.isfinite(water_depth):
        notes.append("water depth: not in the VERES files; deep water assumed")
    if impulse is not None:
        notes.append(f"{os.path.basename(impulse.name)}: motion impulse-response fit parsed ({int(impulse.npoles.sum())} poles in "
                     f"{impulse.npoles.size} blocks) and not stored: its definition is not known (veres.md §5)")
    swy = sibling_swy(files) if not isinstance(path, (list, tuple)) else None
    if swy is not None:
        notes.append(f"{swy.name} (SEAWAY export) not read: the VERES files of the same run are exact")
    n = next((records[k].header.ndof for k in ("re7", "re1", "re8") if k in records), 6)
    return SourceCase(
        source_code="ShipX VERES", source_version=header.version or "unknown", source_files=sources.records(),
        frame=FRAME, co_in_source=co_in_source(header.draught), omega=omega[order],
        wave_direction=np.radians(headings_deg), dofs=dsm.dof_labels(modes_per_body=[n]), bodies=[body],
        data={"Lpp": header.lpp, "beam": header.beam, "draught": header.draught, "rho": header.rho, "g": header.g,
              "water_depth": water_depth},
        speeds=speed_blocks(speed_lines, points, data_speed), hull_origin_definition=dsm.HULL_ORIGIN_CO,
        hull_symmetry="xz", restoring_includes_gravity="true" if coef is not None else "unknown", attrs=attrs,
        notes=notes, reference_point_name="VERES motion reference point (XMTN, 0, ZMTN)")


def read(path, **options):
    """:func:`open_case`, assembled: canonical, at the first speed's motion reference point."""
    return assemble(open_case(path, **options))


def speed_blocks(speed_lines: np.ndarray, points: np.ndarray, data_speed: list[dict]) -> list[SpeedBlock]:
    """One block per speed line (VEL SINK TRIM ...): its values about its own point, which is also
    its phase reference."""
    return [SpeedBlock(forward_speed=speed_lines[v, 0], reference_point=points[v],
                       data={**data_speed[v], "phase_reference_point": points[v],
                             "source_reference_point": ((dsm.SPEED, dsm.SPACE_DIM), points[v][None]),
                             "sinkage": np.array([speed_lines[v, 1]]), "trim": np.radians([speed_lines[v, 2]])})
            for v in range(len(points))]


def _centres(header: Header, hydv: dict):
    """CG (header LCG/VCG, more digits than the .hyd; else the .hyd) and CB (.hyd) in VERES xyz."""
    lcg, vcg = header.lcg, header.vcg
    if lcg is None and "LCG" in hydv:
        lcg = header.lpp / 2.0 - hydv["LCG"]["used"]
    if vcg is None and "VCG" in hydv:
        vcg = hydv["VCG"]["used"]
    cg = point(lcg, vcg) if lcg is not None and vcg is not None else np.full(3, np.nan)
    cb = np.full(3, np.nan)
    if "LCB" in hydv and "KB" in hydv:
        cb = point(header.lpp / 2.0 - hydv["LCB"]["used"], hydv["KB"]["used"])
    return cg, cb, lcg


def _motion_reference(path, speed_lines, motion_reference, header: Header, hydv: dict, lcg, notes: list):
    """The speed lines with XMTN, ZMTN: the files', else the stated point, else (LCG, waterline)."""
    T = header.draught
    if not np.isnan(speed_lines[:, 3:5]).any():
        if motion_reference is not None:
            raise FormatError("motion_reference is given, but the files state XMTN and ZMTN per speed")
        return speed_lines
    if motion_reference is None:
        if "LCG" in hydv or header.lcg is not None:
            motion_reference = (lcg, T)
            notes.append(f"the motion reference point is not in the files read: assumed (LCG, waterline) = "
                         f"({lcg:.6g}, {T:.6g}) m in VERES coordinates, as in ShipX's default")
        else:
            raise FormatError(f"{path}: the VERES motion reference point (XMTN, ZMTN) is not in these files; "
                              "give motion_reference=XMTN,ZMTN (-O motion_reference=...) or add .re1/.re7/.re8")
    xm, zm = (float(v) for v in motion_reference)
    speed_lines = speed_lines.copy()
    speed_lines[:, 3], speed_lines[:, 4] = xm, zm
    return speed_lines


def _wave_data(records: dict, data_speed: list, order, omega: np.ndarray, nhead: int, header: Header, attrs: dict,
               notes: list) -> None:
    """Excitation (.re8, with its parts), motion RAOs (.re1) and the .re2 drift, per speed."""
    for kind, var in (("re8", "excitation_force"), ("re1", "motion_rao")):
        rec = records.get(kind)
        if rec is None:
            continue
        for v, data in enumerate(data_speed):
            data[var] = np.transpose(rec.values[v][:, order], (1, 0, 2))[None]
            for part, values in rec.parts.items():
                data[part] = np.transpose(values[v][:, order], (1, 0, 2))[None]
        if rec.parts:
            notes.append(f"{os.path.basename(rec.name)}: total, Froude-Krylov, diffraction and "
                         "diffraction-without-speed-terms parts")
    if "re2" not in records:
        return
    drift = records["re2"]
    n = next((records[k].header.ndof for k in ("re7", "re1", "re8") if k in records), 6)
    index = _drift_index(drift, omega) if any(k in records for k in ("re1", "re7", "re8")) \
        else np.argsort(np.argsort(drift.omega))
    scale = drift_scale(header.rho, header.g, header.beam, header.lpp)
    for v, data in enumerate(data_speed):
        D = np.full((omega.size, nhead, n), np.nan)
        for c, dof in enumerate(DRIFT_DOFS):
            D[index, :, dof] = drift.values[v, :, :, c].T * scale[c]
        data["mean_drift_force"] = D[None]
    attrs["mean_drift_force_source"] = (f"VERES {os.path.basename(drift.name)} (added resistance and mean drift; surge, sway "
                                        "and yaw; F1, F2 x rho g B^2/Lpp, F6 x rho g B^2; yaw moment "
                                        "assumed about the motion reference point)")


def _body(coef, hydv: dict, cg, cb, points, rho: float, notes: list) -> SourceBody:
    """The ship's mass (.re7, else the .hyd displacement), volume, centres and radii of gyration
    (.hyd, else from the .re7 mass matrix)."""
    mass = float(coef.mass[0, 0]) if coef is not None else (
        hydv["displacement"]["used"] * 1000.0 if "displacement" in hydv else np.nan)
    radii = np.full(3, np.nan)
    if all(k in hydv for k in ("r44", "r55", "r66")):
        radii = np.array([hydv[k]["used"] for k in ("r44", "r55", "r66")])
    elif coef is not None and np.isfinite(cg).all():
        radii = _radii_from_mass(coef.mass, cg - points[0])
        notes.append("radii of gyration from the .re7 mass matrix (no .hyd)")
    return SourceBody(name="ship", reference_point=points[0], center_of_gravity=cg, center_of_buoyancy=cb,
                      mass=mass, displacement_volume=mass / rho if np.isfinite(mass) else np.nan,
                      radii_of_gyration=radii)


def _provenance(records: dict, header: Header, coef, hydv: dict) -> dict:
    attrs = {"veres_titles": {k: records[k].header.title for k in records}, "veres_run": header.text,
             "hull_symmetry_basis": "strip theory (VERES) models port/starboard-symmetric hulls",
             "strip_theory": "true"}
    if coef is not None:
        attrs["veres_re7_version"] = coef.header.re7_version
    if hydv:
        attrs["veres_hydrostatics"] = {k: {c: v[c] for c in ("specified", "calculated", "used")}
                                       for k, v in hydv.items()}
        for key in ("GMt", "GMl", "Cb", "Cw", "Cp", "Cm", "r46"):
            if key in hydv:
                attrs[f"hyd_{key}"] = hydv[key]["used"]
    return attrs


def _coefficients(coef: CoefficientFile, data_speed, order, cg_veres, points, attrs, notes, clip):
    n = coef.mass.shape[0]
    blocks = {name: values[:, :, order] for name, values in coef.blocks.items()}   # (NV, NH, NF, n, n)
    roll = coef.roll[:, :, order]
    # strip theory: surge terms not computed (printed as zeros) -> NaN
    missing = []
    for name in ("A", "B"):
        for i, j in SURGE_PAIRS:
            if not np.any(blocks[name][..., i, j]):
                blocks[name][..., i, j] = np.nan
                missing.append(f"{name}{i + 1}{j + 1}")
    if missing:
        text = ("strip theory: surge terms not computed (zeros in the .re7 stored as NaN): "
                + ", ".join(sorted(set(missing))))
        attrs["added_mass_source"] = "ShipX VERES strip theory; " + text
        attrs["radiation_damping_source"] = "ShipX VERES strip theory; " + text
        notes.append(text)
    # M_RB: one matrix in the header; find the point it is about from its m x r terms
    M = coef.mass
    point_of_mass = _mass_point(M, cg_veres) if np.isfinite(cg_veres).all() else points[0]
    names = {"A": "added_mass", "B": "radiation_damping", "C": "hydrostatic_stiffness",
             "A_add": "added_mass_additional", "B_add": "radiation_damping_additional",
             "C_add": "hydrostatic_stiffness_additional"}
    for v, data in enumerate(data_speed):
        d = points[v] - point_of_mass
        if np.abs(d).max() > 1e-3:
            Mv = _move_matrix(M, d)
            notes.append(f"M_RB of the .re7 is about ({point_of_mass[0]:.6g}, 0, {point_of_mass[2]:.6g}) (VERES "
                         f"coordinates, from its m x r terms and the CG); moved to speed {v + 1}'s motion reference point")
        else:
            Mv = M
        data["inertia_matrix"] = Mv
        for key, name in names.items():
            if key in blocks:
                # VERES (NH, NF, n, n) -> (speed, omega, wave_direction, n, n)
                data[name] = ((dsm.SPEED, dsm.OMEGA, dsm.DIRECTION, dsm.INFLUENCED, dsm.RADIATING),
                              np.transpose(blocks[key][v], (1, 0, 2, 3))[None])
        viscdl, viscdn, viscdnl = (np.transpose(roll[v, ..., c], (1, 0))[None] for c in range(3))
        data["roll_damping_linear"] = viscdl
        data["roll_damping_quadratic"] = viscdn
        data["roll_damping_equivalent_linear"] = viscdnl
        total = viscdl + viscdnl
        if clip:
            total = np.maximum(total, 0.0)
        Bext = np.zeros(total.shape + (n, n))
        Bext[..., ROLL, ROLL] = total
        data["external_damping"] = ((dsm.SPEED, dsm.OMEGA, dsm.DIRECTION, dsm.INFLUENCED, dsm.RADIATING), Bext)
        data["added_mass_infinite_frequency"] = np.full((1, n, n), np.nan)
        data["added_mass_zero_frequency"] = np.full((1, n, n), np.nan)
    attrs["external_damping_source"] = (
        "ShipX VERES .re7 roll-damping line: VISCDL + VISCDNL (linear plus equivalent-linearised quadratic viscous "
        "roll damping) on the roll-roll entry, per speed, frequency and heading; VERES's own .re1 uses it"
        + ("; negative totals clipped to 0" if clip else ""))
    attrs["inertia_matrix_source"] = f"{os.path.basename(coef.name)} (rigid-body mass matrix)"
    attrs["restoring_source"] = f"{os.path.basename(coef.name)} (C blocks, with the weight terms)"
    if (coef.header.re7_version or 1) >= 2:
        attrs["additional_blocks"] = ("VERES version-2 'additional' A, B, C blocks kept as *_additional; "
                                      "VERES's own RAOs include them")


def _roll_wave_amplitude(coef: CoefficientFile, motions: TransferFile, data_speed, order, attrs, notes):
    """Recover the roll-linearisation wave amplitude zeta_a = VISCDNL / ((8/(3 pi)) omega |phi| VISCDN)
    (veres.md §2) where the roll response and VISCDN are significant; report its spread."""
    omega = coef.omega[order]
    values, spreads = [], []
    for v, data in enumerate(data_speed):
        roll = coef.roll[v][:, order]                              # (NH, NF, 3)
        phi = np.abs(motions.values[v][:, order, ROLL])            # (NH, NF) rad/m
        ok = (phi >= TEN_PERCENT * phi.max()) & (roll[..., 1] > 0) & (roll[..., 2] > 0) if phi.max() > 0 else \
            np.zeros(phi.shape, bool)
        if ok.any():
            za = roll[..., 2][ok] / (8.0 / (3.0 * np.pi) * omega[None, :].repeat(phi.shape[0], 0)[ok] * phi[ok]
                                     * roll[..., 1][ok])
            value = float(np.median(za))
            spreads.append((float(za.min()), float(za.max()), int(za.size)))
        else:
            value = np.nan
        values.append(value)
        data["roll_damping_wave_amplitude"] = np.array([value])
    attrs["roll_damping_wave_amplitude_spread"] = json.dumps(
        [{"min_m": lo, "max_m": hi, "count": k} for lo, hi, k in spreads]) if spreads else "none"
    if spreads:
        text = "; ".join(f"speed {v + 1}: median {values[v]:.6g} m, range {lo:.6g}..{hi:.6g} m over {k} values"
                         for v, (lo, hi, k) in enumerate(spreads))
        notes.append("roll-damping linearisation wave amplitude recovered from VISCDNL, VISCDN and the .re1 roll RAO "
                     f"(where |roll| >= 10% of its peak): {text}")


def _check_hyd(hyd: HydFile, header: Header, other: str) -> None:
    """The .hyd prints 3 decimals: its main dimensions and CG must agree with the other files."""
    values = hyd.values
    checks = [("Lpp", header.lpp), ("beam", header.beam), ("draught", header.draught)]
    if header.lcg is not None:
        checks.append(("LCG", header.lpp / 2.0 - header.lcg))
    if header.vcg is not None:
        checks.append(("VCG", header.vcg))
    for key, expected in checks:
        if key in values and abs(values[key]["used"] - expected) > 1.5e-3 + 1e-5 * abs(expected):
            raise FormatError(f"{hyd.name}: {key} = {values[key]['used']:.6g} (line {values[key]['line']}) "
                              f"differs from {expected:.6g} in {other}")
