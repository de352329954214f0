"""WAMIT output files (``formats/wamit.md``).

Files of one case share a stem: ``.cfg .pot .frc`` (control), ``.out`` (metadata, parsed by
label), ``.1`` (added mass and damping, with the ω = 0 / ∞ lines), ``.2 .3 .3fk .3sc``
(excitation: Haskind, diffraction, Froude–Krylov, scattering), ``.4`` (motion RAOs), ``.7 .8 .9``
(mean drift: control surface, momentum, pressure), ``.hst`` (restoring), ``.mmx`` (mass). Any
subset works. The ``parse_*`` functions take an open text stream and return plain records;
:func:`read` turns a case into a canonical dataset.

The same reader handles WAMIT-format files written by other codes: ``source_code="capytaine"``
transposes the ``.1`` matrices (capytaine writes I and J swapped, ``wamit.md`` P2) and
``source_code="hams"`` conjugates the excitation (HAMS writes the opposite sign, P7).
"""

from __future__ import annotations

import os
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO, cast

import numpy as np
import xarray as xr

from ... import transforms
from ...errors import FormatError, Hydro2VesselError, ParseError
from ..assemble import assemble
from ..case import SourceBody, SourceCase
from .conventions import (CONJUGATED_EXCITATION, CONTROL_EXTENSIONS, DRIFT_FILES, DRIFT_METHOD, DRIFT_PREFERENCE,
                          EXCITATION_FILES, EXTENSIONS, FRAME, HAMS_FRAME, HST_EXPONENT_OFFSET, NUMERIC_EXTENSIONS,
                          SOURCE_CODES, SOURCE_NAMES, TRANSPOSED_RADIATION, Modes, omega_from_per)
from .._text import (Lines, RowLines, SourceFiles, first_token_is_number, integer_column, numeric_table,
                    open_text, stream_name)

class WamitWarning(UserWarning):
    """Something in a WAMIT case that the user should know about."""


# ---------------------------------------------------------------------------------------------
# records
# ---------------------------------------------------------------------------------------------
@dataclass
class PotBody:
    gdf: str | None
    xbody: tuple = (0.0, 0.0, 0.0, 0.0)
    imode: tuple = (1, 1, 1, 1, 1, 1)


@dataclass
class PotFile:
    depth: float                  # inf for deep water
    periods: np.ndarray | None    # PER input values, in .pot order (meaning: IPERIN)
    headings_deg: np.ndarray | None
    bodies: list[PotBody]
    form: str                     # "standard" | "old"


@dataclass
class FrcFile:
    alternative: int
    rho: float | None = None
    cg: tuple | None = None                 # alt 2: XCG YCG ZCG
    mass: np.ndarray | None = None          # alt 2: dimensional 6Nx6N
    damping: np.ndarray | None = None
    stiffness: np.ndarray | None = None
    vcg: list[float] = field(default_factory=list)           # alt 1, per body
    xprdct: list[np.ndarray] = field(default_factory=list)   # alt 1, per body 3x3


@dataclass
class OutBody:
    name: str | None = None
    xbody: tuple | None = None
    volumes: tuple | None = None
    cb: tuple | None = None
    cg: tuple | None = None
    radii: np.ndarray | None = None
    restoring: dict = field(default_factory=dict)   # (i, j) -> non-dimensional C


@dataclass
class OutFile:
    version: str | None = None
    g: float | None = None
    length_scale: float | None = None
    depth: float | None = None
    rho: float | None = None
    symmetry: str | None = None
    periods: np.ndarray | None = None     # period table (s), incl. -1 and 0
    bodies: list[OutBody] = field(default_factory=list)


@dataclass
class MmxFile:
    g: float | None
    length_scale: float | None
    bodies: list[dict]                     # each: volumes, cb, cg, mass (6x6 non-dimensional)


@dataclass
class RadiationFile:
    per: np.ndarray          # PER values of the finite-frequency rows
    i: np.ndarray
    j: np.ndarray
    added_mass: np.ndarray
    damping: np.ndarray
    limits: dict             # PER value -> list of (i, j, A) for the 4-field lines
    lines: np.ndarray | RowLines        # line numbers of finite-frequency rows
    name: str


@dataclass
class ResponseFile:          # .2 .3 .3fk .3sc .4
    per: np.ndarray
    beta: np.ndarray
    i: np.ndarray
    value: np.ndarray        # complex Re + i Im
    lines: np.ndarray | RowLines
    name: str


@dataclass
class DriftFile:             # .7 .8 .9
    per: np.ndarray
    beta1: np.ndarray
    beta2: np.ndarray
    i: np.ndarray
    value: np.ndarray        # real part
    lines: np.ndarray | RowLines
    name: str


# ---------------------------------------------------------------------------------------------
# control files
# ---------------------------------------------------------------------------------------------
class Config(dict):
    """``.cfg`` keys (upper case) -> value strings, remembering file and line for errors."""

    def __init__(self, name: str = "<cfg>"):
        super().__init__()
        self.name = name
        self.lines: dict[str, int] = {}

    def integer(self, key: str, default: int | None = None) -> int | None:
        value = self.get(key)
        if value is None:
            return default
        try:
            number = float(value)
            if number != int(number):
                raise ValueError
            return int(number)
        except (ValueError, OverflowError):
            raise ParseError(self.name, self.lines.get(key), f"an integer for {key}", repr(value)) from None


def parse_cfg(stream: TextIO) -> Config:
    """``KEY=value`` lines; keys upper-cased (``NEWMDS(2)`` kept with its index); comments after
    the value and lines starting with ``!`` ignored."""
    out = Config(stream_name(stream))
    for number, raw in enumerate(stream.read().splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("!") or "=" not in line:
            continue
        key, _, rest = line.partition("=")
        tokens = rest.split()
        key = key.strip().upper().replace(" ", "")
        out[key] = tokens[0] if tokens else ""
        out.lines[key] = number
    return out


def _cfg_int(cfg: dict, key: str, default: int | None = None) -> int | None:
    if isinstance(cfg, Config):
        return cfg.integer(key, default)
    value = cfg.get(key)
    return default if value is None else int(float(value))


def _depth(value: float) -> float:
    return np.inf if value <= 0 else float(value)


def _uniform_or_list(reader: Lines, count: int, what: str) -> np.ndarray:
    """NPER/NBETA convention: count < 0 gives |count| uniform values from (first, step)."""
    if count < 0:
        first, step = reader.leading_numbers(2, f"first {what} and increment")
        return first + step * np.arange(-count)
    values: list[float] = []
    while len(values) < count:
        line = reader.next(f"{count} {what} values", skip_blank=True)
        for token in line.split():
            if len(values) >= count:
                break
            values.append(reader.numbers_of(token, 1, what, line_number=reader.index)[0])
    return np.asarray(values, float)


def parse_pot(stream: TextIO, ialtpot: int | None = None) -> PotFile:
    """Potential control file, standard form or the old single-body form (``IALTPOT=1``)."""
    reader = Lines.from_stream(stream)
    reader.next("title line")
    form = "old" if ialtpot == 1 else "standard"
    if ialtpot is None:  # detect: the old form has 5 numbers on line 4 and 3 on line 5
        counts = [len(_leading_numeric_tokens(line)) for line in reader.lines[3:5]]
        form = "old" if counts == [5, 3] else "standard"
    if form == "old":
        reader.leading_numbers(1, "ISOR")
        reader.leading_numbers(1, "IRR")
        hbot, *xbody = reader.leading_numbers(5, "HBOT XBODY(1..4)")
        reader.leading_numbers(3, "IQUAD ILOG IDIAG")
        reader.leading_numbers(2, "IRAD IDIFF")
        imode = tuple(int(v) for v in reader.leading_numbers(6, "IMODE(1..6)"))
        nper = reader.as_int(reader.leading_numbers(1, "NPER")[0], "NPER")
        periods = _uniform_or_list(reader, nper, "PER")
        nbeta = reader.as_int(reader.leading_numbers(1, "NBETA")[0], "NBETA")
        headings = _uniform_or_list(reader, nbeta, "BETA")
        return PotFile(_depth(hbot), periods, headings, [PotBody(None, tuple(xbody), imode)], form)
    hbot = reader.leading_numbers(1, "HBOT (water depth)")[0]
    reader.leading_numbers(2, "IRAD IDIFF")
    nper = reader.as_int(reader.leading_numbers(1, "NPER")[0], "NPER")
    periods = _uniform_or_list(reader, nper, "PER")
    nbeta = reader.as_int(reader.leading_numbers(1, "NBETA")[0], "NBETA")
    headings = _uniform_or_list(reader, nbeta, "BETA")
    nbody = reader.as_int(reader.leading_numbers(1, "NBODY")[0], "NBODY")
    if nbody < 1:
        raise reader.error("NBODY >= 1", str(nbody))
    bodies = []
    for _ in range(nbody):
        gdf = reader.next("GDF file name", skip_blank=True).split()[0]
        placement = tuple(reader.leading_numbers(4, "XBODY(1..4)"))
        imode = tuple(int(v) for v in reader.leading_numbers(6, "IMODE(1..6)"))
        bodies.append(PotBody(gdf, placement, imode))
    return PotFile(_depth(hbot), periods, headings, bodies, form)


def _leading_numeric_tokens(line: str) -> list[str]:
    out = []
    for token in line.split():
        if not first_token_is_number(token):
            break
        out.append(token)
    return out


def parse_frc(stream: TextIO, ialtfrc: int | None = None, nbody: int = 1) -> FrcFile:
    """Force control file, alternative 1 or 2, chosen by ``IALTFRC`` or by structure (§4)."""
    reader = Lines.from_stream(stream)
    name = reader.name
    structural = None
    if len(reader.lines) >= 5:
        structural = 1 if len(_leading_numeric_tokens(reader.lines[4])) == 3 else 2
    alternative = ialtfrc or structural or 1
    if ialtfrc and structural and ialtfrc != structural:
        raise ParseError(name, 5, f"the layout of .frc alternative {ialtfrc} (IALTFRC in the .cfg)",
                         f"the layout of alternative {structural}")
    reader.next("title line")
    reader.leading_numbers(9, "IOPTN(1..9)")
    frc = FrcFile(alternative)
    if alternative == 1:
        for _ in range(nbody):
            frc.vcg.append(reader.leading_numbers(1, "VCG")[0])
            rows = [reader.leading_numbers(3, "XPRDCT row") for _ in range(3)]
            frc.xprdct.append(np.array(rows))
        return frc
    if alternative != 2:
        raise ParseError(name, None, ".frc alternative 1 or 2", f"IALTFRC={alternative}")
    frc.rho = reader.leading_numbers(1, "RHO")[0]
    frc.cg = tuple(reader.leading_numbers(3, "XCG YCG ZCG"))
    n = 6 * nbody
    for attr, what in (("mass", "IMASS"), ("damping", "IDAMP"), ("stiffness", "ISTIF")):
        flag = reader.as_int(reader.leading_numbers(1, what)[0], what)
        if flag == 1:
            setattr(frc, attr, np.array([reader.leading_numbers(n, f"{what} matrix row") for _ in range(n)]))
        elif flag != 0:
            raise reader.error(f"{what} = 0 or 1", str(flag))
    return frc


# ---------------------------------------------------------------------------------------------
# .out and .mmx metadata (by label)
# ---------------------------------------------------------------------------------------------
_NUM = r"([-+]?(?:\d+\.?\d*|\.\d+)(?:[EeDd][-+]?\d+)?)"
_RE = {
    "version": re.compile(r"WAMIT\s+Version\s+(\S+)"),
    "g_L": re.compile(r"Gravity:\s*" + _NUM + r"\s+Length scale:\s*" + _NUM),
    "depth": re.compile(r"Water depth:\s*(\S+)"),
    "rho": re.compile(r"Water density:\s*" + _NUM),
    "symmetry": re.compile(r"(?:Global\s+)?Symmetr(?:y|ies):\s*(\S+)"),
    "xbody": re.compile(r"XBODY\s*=\s*" + _NUM + r"\s+YBODY\s*=\s*" + _NUM + r"\s+ZBODY\s*=\s*" + _NUM
                        + r"\s+PHIBODY\s*=\s*" + _NUM),
    "volumes": re.compile(r"Volumes\s*\(VOLX,VOLY,VOLZ\):\s*" + _NUM + r"\s+" + _NUM + r"\s+" + _NUM),
    "cb": re.compile(r"Center of Buoyancy\s*\(Xb,Yb,Zb\):\s*" + _NUM + r"\s+" + _NUM + r"\s+" + _NUM),
    "cg": re.compile(r"Center of Gravity\s*:?\s*\(Xg,Yg,Zg\):?\s*" + _NUM + r"\s+" + _NUM + r"\s+" + _NUM),
    "c33": re.compile(r"C\(3,3\),C\(3,4\),C\(3,5\):\s*" + _NUM + r"\s+" + _NUM + r"\s+" + _NUM),
    "c44": re.compile(r"C\(4,4\),C\(4,5\),C\(4,6\):\s*" + _NUM + r"\s+" + _NUM + r"\s+" + _NUM),
    "c55": re.compile(r"C\(5,5\),C\(5,6\):\s*" + _NUM + r"\s+" + _NUM),
    "radii": re.compile(r"Radii of gyration:\s*" + _NUM + r"\s+" + _NUM + r"\s+" + _NUM + r"\s*\n\s*"
                        + _NUM + r"\s+" + _NUM + r"\s+" + _NUM + r"\s*\n\s*" + _NUM + r"\s+" + _NUM
                        + r"\s+" + _NUM),
    "gdf_one": re.compile(r"Input from Geometric Data File:\s*(\S+)"),
    "gdf_many": re.compile(r"^\s*N=\s*(\d+)\s+(\S+\.gdf)\s*$", re.IGNORECASE | re.MULTILINE),
}


def _f(text: str) -> float:
    return float(text.replace("D", "E").replace("d", "e"))


def _body_block(text: str) -> OutBody:
    body = OutBody()
    if m := _RE["xbody"].search(text):
        body.xbody = tuple(_f(v) for v in m.groups())
    if m := _RE["volumes"].search(text):
        body.volumes = tuple(_f(v) for v in m.groups())
    if m := _RE["cb"].search(text):
        body.cb = tuple(_f(v) for v in m.groups())
    if m := _RE["cg"].search(text):
        body.cg = tuple(_f(v) for v in m.groups())
    if m := _RE["radii"].search(text):
        body.radii = np.array([_f(v) for v in m.groups()]).reshape(3, 3)
    for key, pairs in (("c33", ((3, 3), (3, 4), (3, 5))), ("c44", ((4, 4), (4, 5), (4, 6))),
                       ("c55", ((5, 5), (5, 6)))):
        if m := _RE[key].search(text):
            for pair, value in zip(pairs, m.groups()):
                body.restoring[pair] = _f(value)
    return body


OUT_HEADER_END = "Output from  WAMIT"


def parse_out(stream: TextIO) -> OutFile:
    """Metadata of the ``.out`` summary (never its numbers that numeric files also hold).

    Only the part before the FORCE output is read (the rest can be megabytes of tables)."""
    chunks, tail = [], ""
    while True:
        chunk = stream.read(1 << 16)
        if not chunk:
            break
        chunks.append(chunk)
        if OUT_HEADER_END in tail + chunk:
            break
        tail = chunk[-len(OUT_HEADER_END):]
    text = "".join(chunks).replace("\r", "")
    end = text.find(OUT_HEADER_END)
    header = text if end < 0 else text[:end]
    out = OutFile()
    if m := _RE["version"].search(header):
        out.version = m.group(1)
    if m := _RE["g_L"].search(header):
        out.g, out.length_scale = _f(m.group(1)), _f(m.group(2))
    if m := _RE["depth"].search(header):
        out.depth = np.inf if m.group(1).lower().startswith("inf") else _f(m.group(1))
    if m := _RE["rho"].search(header):
        out.rho = _f(m.group(1))
    if m := _RE["symmetry"].search(header):
        out.symmetry = m.group(1)
    periods = []
    table = re.search(r"Period\s+Time\s+RAD\s+DIFF[^\n]*\n((?:[ \t]*[-+\d.]+[ \t]+\d\d:\d\d:\d\d[^\n]*\n)+)", header)
    if table:
        periods = [_f(line.split()[0]) for line in table.group(1).splitlines() if line.strip()]
    out.periods = np.asarray(periods, float) if periods else None
    names = [m.group(2) for m in _RE["gdf_many"].finditer(header)]
    if not names and (m := _RE["gdf_one"].search(header)):
        names = [m.group(1)]
    params = header.find("BODY PARAMETERS")
    blocks = re.split(r"Body number:\s*N=\s*\d+", header[params:]) if params >= 0 else []
    blocks = [b for b in blocks[1:]] if len(blocks) > 1 else blocks[:1]
    out.bodies = [_body_block(b) for b in blocks]
    for body, name in zip(out.bodies, names):
        body.name = os.path.splitext(os.path.basename(name))[0]
    if end < 0:
        _warn_truncated_out(stream_name(stream), text, params, out)
    return out


def _warn_truncated_out(name: str, text: str, params: int, out: OutFile) -> None:
    """A ``.out`` without WAMIT's force output was cut (or trimmed by hand): say what it lacks."""
    last = text.count("\n") + (0 if text.endswith("\n") else 1)
    if params < 0:
        detail = ("before its BODY PARAMETERS: no volume, centre of buoyancy, centre of gravity or restoring "
                  "come from it (the mass properties then come from the .frc/.mmx alone, if at all)")
    else:
        missing = []
        for n, body in enumerate(out.bodies or [OutBody()], start=1):
            lacks = [what for what, value in (("volumes", body.volumes), ("centre of buoyancy", body.cb),
                                               ("restoring", body.restoring), ("centre of gravity", body.cg))
                     if not value]
            if lacks:
                missing.append(f"body {n}: no {', '.join(lacks)}")
        detail = ("inside its BODY PARAMETERS (" + "; ".join(missing) + ")") if missing else \
            "after its BODY PARAMETERS (they are complete)"
    warnings.warn(f"{name}:{last}: the file ends before WAMIT's force output ('{OUT_HEADER_END}'), {detail}; "
                  "a truncated .out?", WamitWarning, stacklevel=3)


def parse_mmx(stream: TextIO) -> MmxFile:
    """``.mmx``: gravity, length scale and per-body mass matrices (MASS(I,J)/RHO)."""
    reader = Lines.from_stream(stream)
    text = "\n".join(reader.lines)
    g = length = None
    if m := _RE["g_L"].search(text):
        g, length = _f(m.group(1)), _f(m.group(2))
    bodies = []
    starts = [k for k, line in enumerate(reader.lines) if re.search(r"Ouputs? for body N\s*=", line)]
    for n, start in enumerate(starts):
        stop = starts[n + 1] if n + 1 < len(starts) else len(reader.lines)
        block = "\n".join(reader.lines[start:stop])
        info = _body_block(block)
        mass = np.full((6, 6), np.nan)
        head = next((k for k in range(start, stop) if "MASS(I,J)" in reader.lines[k].upper()), None)
        if head is not None:
            for k in range(head + 1, stop):
                tokens = reader.lines[k].split()
                if len(tokens) != 3:
                    if tokens:
                        break
                    continue
                values = reader.numbers_of(reader.lines[k], 3, "I J MASS(I,J)/RHO", line_number=k + 1)
                i, j = int(values[0]), int(values[1])
                if not (1 <= i <= 6 and 1 <= j <= 6):
                    raise ParseError(reader.name, k + 1, "mode indices 1..6", f"{i} {j}")
                mass[i - 1, j - 1] = values[2]
        bodies.append({"volumes": info.volumes, "cb": info.cb, "cg": info.cg, "mass": mass})
    return MmxFile(g, length, bodies)


# ---------------------------------------------------------------------------------------------
# numeric files
# ---------------------------------------------------------------------------------------------
def _data_start(lines: list[str]) -> int:
    """Index of the first data line: one optional text header line (NUMHDR=1) is skipped."""
    for k, line in enumerate(lines):
        if line.strip():
            return k if first_token_is_number(line) else k + 1
    return len(lines)


def _read_lines(stream: TextIO) -> tuple[list[str], str]:
    name = stream_name(stream)
    return stream.read().splitlines(), name


def parse_radiation(stream: TextIO) -> RadiationFile:
    """``.1``: ``PER I J A B`` rows, and ``PER I J A`` rows for the ω = 0 / ∞ limits."""
    lines, name = _read_lines(stream)
    start = _data_start(lines)
    limits: dict[float, list] = {}
    reader = Lines(lines, name)
    k = start
    # The limit lines (4 fields) come first in every file seen; later ones go the slow path.
    while k < len(lines):
        tokens = lines[k].split()
        if not tokens:
            k += 1
            continue
        if len(tokens) != 4:
            break
        per, i, j, a = reader.numbers_of(lines[k], 4, "PER I J A(I,J)", line_number=k + 1)
        limits.setdefault(per, []).append((reader.as_int(i, "I", k + 1), reader.as_int(j, "J", k + 1), a, k + 1))
        k += 1
    numbers: np.ndarray | RowLines
    try:
        table, numbers = numeric_table(lines, k, 5, name, what="PER I J A(I,J) B(I,J)")
    except ParseError as error:
        # Maybe limit lines further down: sort them out line by line.
        rows, nums = [], []
        for n in range(k, len(lines)):
            tokens = lines[n].split()
            if not tokens:
                continue
            if len(tokens) == 4:
                per, i, j, a = reader.numbers_of(lines[n], 4, "PER I J A(I,J)", line_number=n + 1)
                if per > 0:
                    raise ParseError(name, n + 1, "5 fields (PER I J A B) for a finite period",
                                     f"4 fields: {lines[n].strip()!r}") from None
                limits.setdefault(per, []).append((reader.as_int(i, "I", n + 1), reader.as_int(j, "J", n + 1), a, n + 1))
                continue
            rows.append(reader.numbers_of(lines[n], 5, "PER I J A(I,J) B(I,J)", line_number=n + 1))
            nums.append(n + 1)
        if not rows and not limits:
            raise error
        table, numbers = np.array(rows, float).reshape(-1, 5), np.array(nums, int)
        bad = ~np.isfinite(table).all(axis=1)
        if bad.any():
            ln = int(numbers[np.nonzero(bad)[0][0]])
            raise ParseError(name, ln, "finite numbers", repr(lines[ln - 1].strip())) from None
    for values in limits.values():
        for (_, _, a, ln) in values:
            if not np.isfinite(a):
                raise ParseError(name, ln, "a finite added-mass value", repr(lines[ln - 1].strip()))
    mode_i = integer_column(table, 1, name, numbers, "mode index I", 1, 10**6)
    mode_j = integer_column(table, 2, name, numbers, "mode index J", 1, 10**6)
    if table.shape[0] and np.any(table[:, 0] <= 0):
        row = int(np.nonzero(table[:, 0] <= 0)[0][0])
        raise ParseError(name, int(numbers[row]), "4 fields (PER I J A) on a limit line with PER <= 0",
                         repr(lines[numbers[row] - 1].strip()))
    if table.shape[0] == 0 and not limits:
        raise ParseError(name, start + 1, "radiation data rows (PER I J A B)", "no data")
    return RadiationFile(table[:, 0], mode_i, mode_j, table[:, 3], table[:, 4], limits, numbers, name)


def parse_response(stream: TextIO) -> ResponseFile:
    """``.2 .3 .3fk .3sc .4``: ``PER BETA I Mod Pha Re Im`` rows (Re and Im are used)."""
    lines, name = _read_lines(stream)
    start = _data_start(lines)
    table, numbers = numeric_table(lines, start, 7, name, what="PER BETA I Mod Pha Re Im")
    if table.shape[0] == 0:
        raise ParseError(name, start + 1, "data rows (PER BETA I Mod Pha Re Im)", "no data")
    i = integer_column(table, 2, name, numbers, "mode index I", 1, 10**6)
    _check_positive_period(table[:, 0], name, numbers, lines)
    return ResponseFile(table[:, 0], table[:, 1], i, table[:, 5] + 1j * table[:, 6], numbers, name)


def parse_drift(stream: TextIO) -> DriftFile:
    """``.7 .8 .9``: ``PER BETA1 BETA2 I Mod Pha Re Im`` rows; drift is the real part.
    Modes -4..-6 (a second set of moments) are kept apart by the caller."""
    lines, name = _read_lines(stream)
    start = _data_start(lines)
    table, numbers = numeric_table(lines, start, 8, name, what="PER BETA1 BETA2 I Mod Pha Re Im")
    if table.shape[0] == 0:
        raise ParseError(name, start + 1, "data rows (PER BETA1 BETA2 I Mod Pha Re Im)", "no data")
    i = integer_column(table, 3, name, numbers, "mode index I", -10**6, 10**6)
    if np.any(i == 0):
        row = int(np.nonzero(i == 0)[0][0])
        raise ParseError(name, int(numbers[row]), "a non-zero mode index", "0")
    _check_positive_period(table[:, 0], name, numbers, lines)
    return DriftFile(table[:, 0], table[:, 1], table[:, 2], i, table[:, 6], numbers, name)


def parse_hst(stream: TextIO) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``.hst``: ``I J C(I,J)`` rows (the full matrix, zeros included)."""
    lines, name = _read_lines(stream)
    start = _data_start(lines)
    table, numbers = numeric_table(lines, start, 3, name, what="I J C(I,J)")
    if table.shape[0] == 0:
        raise ParseError(name, start + 1, "data rows (I J C(I,J))", "no data")
    i = integer_column(table, 0, name, numbers, "mode index I", 1, 10**6)
    j = integer_column(table, 1, name, numbers, "mode index J", 1, 10**6)
    _check_unique(np.stack([i, j], axis=1), name, numbers, "(I, J)")
    return i, j, table[:, 2]


def _check_positive_period(per, name, numbers, lines):
    bad = per <= 0
    if bad.any():
        row = int(np.nonzero(bad)[0][0])
        ln = int(numbers[row])
        raise ParseError(name, ln, "a positive period/frequency in the first column", repr(lines[ln - 1].strip()))


def _check_unique(keys: np.ndarray, name: str, numbers: np.ndarray | RowLines, what: str) -> None:
    if keys.shape[0] < 2:
        return
    order = np.lexsort(keys.T[::-1])
    sorted_keys = keys[order]
    dup = np.all(sorted_keys[1:] == sorted_keys[:-1], axis=1)
    if dup.any():
        k = int(np.nonzero(dup)[0][0])
        first, second = sorted((int(numbers[order[k]]), int(numbers[order[k + 1]])))
        raise ParseError(name, second, f"one row per {what}",
                         f"a second row for {tuple(sorted_keys[k + 1].tolist())} (first at line {first})")


# ---------------------------------------------------------------------------------------------
# finding the files of a case
# ---------------------------------------------------------------------------------------------
def _suffix(path: Path) -> str:
    return path.suffix.lower()


def case_files(path) -> dict[str, Path]:
    """The WAMIT files of the case ``path`` names (any one of them, their stem, or a folder)."""
    path = Path(path)
    if path.is_dir():
        stems = sorted({p.stem for p in path.iterdir() if _suffix(p) in (".1", ".3", ".out", ".4", ".hst")})
        if not stems:
            raise FormatError(f"{path}: no WAMIT files (.out, .1, .3, .4, .hst) in this folder")
        if len(stems) > 1:
            raise FormatError(f"{path}: several WAMIT cases in this folder ({', '.join(stems)}): name one file")
        folder, stem = path, stems[0]
    else:
        folder, stem = path.parent, path.stem if _suffix(path) in EXTENSIONS else path.name
        if not path.exists() and not any((folder / (stem + e)).exists() for e in EXTENSIONS):
            raise FormatError(f"{path}: no such file")
    found = {}
    lower = {p.name.lower(): p for p in folder.iterdir()} if folder.is_dir() else {}
    for ext in EXTENSIONS:
        candidate = lower.get((stem + ext).lower())
        if candidate is not None and candidate.is_file():
            found[ext] = candidate
    if not any(ext in found for ext in NUMERIC_EXTENSIONS):
        raise FormatError(f"{path}: no WAMIT numeric output files ({' '.join(NUMERIC_EXTENSIONS)}) "
                          f"next to it with stem {stem!r}")
    return found


def can_read(path) -> bool:
    """True for a WAMIT output file (or a folder holding one case)."""
    path = Path(path)
    try:
        if path.is_dir():
            case_files(path)
            return True
        ext = _suffix(path)
        if ext == ".out":
            with open_text(path) as handle:
                return "WAMIT" in handle.read(4000)
        if ext in NUMERIC_EXTENSIONS or ext in CONTROL_EXTENSIONS:
            case_files(path)
            return True
    except (OSError, Hydro2VesselError):
        return False
    return False


# ---------------------------------------------------------------------------------------------
# assembling a case
# ---------------------------------------------------------------------------------------------
def _parse_file(sources: SourceFiles, path: Path, parser, *args):
    return parser(sources.stream(path), *args)


def _pair_rule(present: np.ndarray, modes: Modes, name: str) -> np.ndarray:
    """Value for pairs never written: 0 where both modes were solved (zero by symmetry), NaN
    where either was not computed (wamit.md §7)."""
    solved = modes.solved & present
    return np.where(np.outer(solved, solved), 0.0, np.nan)


def _frequency_index(omega_file: np.ndarray, omega_grid: np.ndarray, name: str, lines) -> np.ndarray:
    idx = np.searchsorted(omega_grid, omega_file)
    idx = np.clip(idx, 0, omega_grid.size - 1)
    left = np.clip(idx - 1, 0, omega_grid.size - 1)
    pick = np.where(np.abs(omega_grid[left] - omega_file) < np.abs(omega_grid[idx] - omega_file), left, idx)
    # numeric files print 6 (v6 style) or 7 (v7 style) significant digits
    bad = np.abs(omega_grid[pick] - omega_file) > 1e-5 * omega_grid[pick]
    if bad.any():
        row = int(np.nonzero(bad)[0][0])
        raise ParseError(name, int(lines[row]), "a period of the case's frequency list",
                         f"{omega_file[row]:.7g} rad/s")
    return pick


def _unique_sorted(values: np.ndarray, rtol: float = 1e-6) -> np.ndarray:
    values = np.sort(values)
    if values.size == 0:
        return values
    keep = np.ones(values.size, bool)
    keep[1:] = np.diff(values) > rtol * values[1:]
    return values[keep]


def _heading_index(beta_file: np.ndarray, beta_grid: np.ndarray) -> np.ndarray:
    """Index of each file heading in the (sorted, rounded) heading grid."""
    idx = np.clip(np.searchsorted(beta_grid, beta_file - 5e-7), 0, beta_grid.size - 1)
    return idx


def _radiation(rad: RadiationFile, modes: Modes, omega: np.ndarray, iperout, g, L, depth, transpose: bool):
    n = len(modes.labels)
    name = rad.name
    for arr, what in ((rad.i, "I"), (rad.j, "J")):
        if arr.size and arr.max() > n:
            row = int(np.argmax(arr))
            raise ParseError(name, int(rad.lines[row]), f"mode index {what} <= {n}", str(int(arr[row])))
    A = B = None
    if rad.per.size:
        w = omega_from_per(rad.per, iperout, g, L, depth)
        f = _frequency_index(w, omega, name, rad.lines)
        keys = np.stack([f, rad.i - 1, rad.j - 1], axis=1)
        count = _count_keys(keys, (omega.size, n, n))
        _check_blocks(count, keys, rad.lines, name, "mode pair (I, J)", 1)
        present = np.zeros(n, bool)
        present[rad.i - 1] = True
        present[rad.j - 1] = True
        fill = _pair_rule(present, modes, name)
        A = np.broadcast_to(fill, (omega.size, n, n)).copy()
        B = A.copy()
        A[f, rad.i - 1, rad.j - 1] = rad.added_mass
        B[f, rad.i - 1, rad.j - 1] = rad.damping
    limits = {}
    for per, rows in rad.limits.items():
        which = _limit_kind(per, iperout, name, rows[0][3])
        M = np.full((n, n), np.nan)
        present = np.zeros(n, bool)
        for i, j, a, ln in rows:
            if not (1 <= i <= n and 1 <= j <= n):
                raise ParseError(name, ln, f"mode indices 1..{n}", f"{i} {j}")
            if not np.isnan(M[i - 1, j - 1]):
                raise ParseError(name, ln, "one row per mode pair (I, J)", "a second row")
            M[i - 1, j - 1] = a
            present[[i - 1, j - 1]] = True
        M = np.where(np.isnan(M), _pair_rule(present, modes, name), M)
        if which in limits:
            raise ParseError(name, rows[0][3], "one block per limit", f"a second {which}-frequency block")
        limits[which] = M
    if transpose:
        A = None if A is None else np.swapaxes(A, -1, -2)
        B = None if B is None else np.swapaxes(B, -1, -2)
        limits = {k: v.T.copy() for k, v in limits.items()}
    return A, B, limits


def _limit_kind(per: float, iperout: int, name: str, line: int) -> str:
    if iperout == 1:
        if per == 0:
            return "infinite"
        if per < 0:
            return "zero"
    else:
        warnings.warn(f"{name}: limit lines with IPEROUT={iperout}; their meaning is unverified "
                      "(taken as 0 -> zero frequency, negative -> infinite frequency)", WamitWarning, stacklevel=3)
        return "zero" if per == 0 else "infinite"
    raise ParseError(name, line, "PER = -1 (zero frequency) or 0 (infinite frequency) on a 4-field line",
                     f"PER = {per}")


def _responses(resp: ResponseFile, modes: Modes, omega, beta_deg, iperout, g, L, depth):
    n = len(modes.labels)
    name = resp.name
    if resp.i.max() > n:
        row = int(np.argmax(resp.i))
        raise ParseError(name, int(resp.lines[row]), f"mode index <= {n}", str(int(resp.i[row])))
    w = omega_from_per(resp.per, iperout, g, L, depth)
    f = _frequency_index(w, omega, name, resp.lines)
    b = _heading_index(resp.beta, beta_deg)
    keys = np.stack([f, b, resp.i - 1], axis=1)
    count = _count_keys(keys, (omega.size, beta_deg.size, n))
    _check_blocks(count, keys, resp.lines, name, "mode I", 2)
    present = count.any(axis=(0, 1))
    fill = np.where(present | ~modes.solved, np.nan, 0.0)
    X = np.broadcast_to(fill.astype(complex), (omega.size, beta_deg.size, n)).copy()
    X[f, b, resp.i - 1] = resp.value
    return X


def _count_keys(keys: np.ndarray, shape: tuple) -> np.ndarray:
    """How many rows carry each key (period, heading, mode...)."""
    flat = np.ravel_multi_index(tuple(keys.T), shape)
    return np.bincount(flat, minlength=int(np.prod(shape))).reshape(shape)


def _check_blocks(count: np.ndarray, keys: np.ndarray, lines: np.ndarray | RowLines, name: str, what: str,
                  nblock: int) -> None:
    """Every block (the leading ``nblock`` dims: period, heading) must hold the same set of rows
    (the trailing dims: modes or mode pairs). A row missing from one block is a damaged file
    (truncated, or a line deleted), not a zero; a repeated row is ambiguous."""
    block_shape, item_shape = count.shape[:nblock], count.shape[nblock:]
    if (count > 1).any():
        dup = np.argwhere(count > 1)[0]
        rows = np.nonzero(np.all(keys == dup, axis=1))[0]
        raise ParseError(name, int(lines[rows[1]]), f"one row per {what} in each block",
                         f"a second row (first at line {int(lines[rows[0]])})")
    blocks = count.reshape(int(np.prod(block_shape)), -1).astype(bool)
    pattern = np.asarray(blocks.any(axis=0))
    bad = (blocks != pattern[None]).any(axis=1)
    if not bad.any():
        return
    block = int(np.nonzero(bad)[0][0])
    block_of_row = np.ravel_multi_index(tuple(keys[:, :nblock].T), block_shape)
    rows = np.nonzero(block_of_row == block)[0]
    missing = np.nonzero(pattern & ~blocks[block])[0]
    item = np.unravel_index(missing[0], item_shape) if missing.size else None
    label = " ".join(str(int(v) + 1) for v in item) if item is not None else "?"
    line = int(lines[rows[-1]]) if rows.size else None
    raise ParseError(name, line, f"a row for {what} {label} in every block (a truncated file or a deleted line?)",
                     "none in the block ending here" if rows.size else "a block with no rows")


def _drift(drift: DriftFile, modes: Modes, omega, beta_deg, iperout, g, L, depth):
    n = len(modes.labels)
    name = drift.name
    if np.any(np.abs(drift.beta1 - drift.beta2) > 1e-6):
        row = int(np.nonzero(np.abs(drift.beta1 - drift.beta2) > 1e-6)[0][0])
        raise ParseError(name, int(drift.lines[row]), "unidirectional drift (BETA1 = BETA2); bidirectional "
                                                      "drift is not supported: drop this file", "BETA1 != BETA2")
    if np.abs(drift.i).max() > n:
        row = int(np.argmax(np.abs(drift.i)))
        raise ParseError(name, int(drift.lines[row]), f"mode index within +-{n}", str(int(drift.i[row])))
    w = omega_from_per(drift.per, iperout, g, L, depth)
    f = _frequency_index(w, omega, name, drift.lines)
    b = _heading_index(drift.beta1, beta_deg)
    # modes 1..n, then -4..-6 (rotational modes of each body) as extra columns
    neg = drift.i < 0
    column = np.where(neg, n + np.abs(drift.i) - 1, drift.i - 1)
    keys = np.stack([f, b, column], axis=1)
    count = _count_keys(keys, (omega.size, beta_deg.size, 2 * n))
    _check_blocks(count, keys, drift.lines, name, "mode I", 2)
    D = np.full((omega.size, beta_deg.size, 2 * n), np.nan)
    D[f, b, column] = drift.value
    return D[..., :n], D[..., n:], np.asarray(count.any(axis=(0, 1)))[n:]


def _check_periods(omega_case: np.ndarray, omega_file: np.ndarray, name: str, reference: str,
                   rtol: float = 1e-5):
    """Every file of a case must hold the case's frequency list exactly (to print precision)."""
    close = np.abs(omega_file[None, :] - omega_case[:, None]) <= rtol * omega_case[:, None]
    missing = omega_case[~close.any(axis=1)]
    extra = omega_file[~close.any(axis=0)]
    if missing.size or extra.size:
        found = []
        if missing.size:
            found.append(f"{len(missing)} frequencies of {reference} missing (e.g. {missing[0]:.6g} rad/s, "
                         f"period {2 * np.pi / missing[0]:.6g} s)")
        if extra.size:
            found.append(f"{len(extra)} frequencies not in {reference} (e.g. {extra[0]:.6g} rad/s)")
        raise ParseError(name, None, f"the frequencies of {reference}", "; ".join(found))


@dataclass
class _Case:
    """What the control and metadata files of a case say, as the numeric files are read."""
    files: dict
    sources: SourceFiles
    source_code: str
    notes: list
    cfg: dict
    pot: PotFile | None
    out: OutFile | None
    mmx: MmxFile | None
    frc: FrcFile | None = None
    names: list = field(default_factory=list)
    xbody: list = field(default_factory=list)
    newmds: list = field(default_factory=list)
    modes: Modes = None  # type: ignore[assignment]  # set from the .cfg/.out/.1 before any numeric file is read
    g: float = np.nan
    rho: float = np.nan
    rho_source: str = "user"
    length: float = 1.0
    depth: float = np.inf
    iperout: int = 1

    @property
    def nbody(self) -> int:
        return len(self.names)

    def omega(self, per: np.ndarray, iperout: int | None = None) -> np.ndarray:
        return omega_from_per(per, self.iperout if iperout is None else iperout, self.g, self.length, self.depth)


def open_case(path, *, rho: float | None = None, g: float | None = None, length_scale: float | None = None,
              source_code: str = "wamit", iperout: int | None = None, co_in_source=(0.0, 0.0, 0.0),
              drift_method: str = "auto", x_forward: bool = True, water_depth: float | None = None) -> SourceCase:
    """Read a WAMIT case (WAMIT's frame, every body about its XBODY origin).

    Parameters
    ----------
    path: any file of the case, its stem, or a folder holding one case.
    rho, g: water density (kg/m³) and gravity (m/s²) when the ``.out``/``.frc``/``.mmx`` do not
        give them (an error names what is missing).
    length_scale: ULEN (m), when no ``.out``/``.mmx`` gives it (default then 1, recorded).
    source_code: ``"wamit"``, ``"capytaine"`` (transposed ``.1``) or ``"hams"`` (conjugated
        excitation).
    iperout: meaning of the first column (1 period, 2 frequency, 3/4 wavenumber); from the
        ``.cfg`` by default.
    co_in_source: position of CO in WAMIT global coordinates (m); default the origin, as MSS
        requires for ships.
    drift_method: ``"auto"`` (control surface .7, else pressure .9, else momentum .8) or one of
        ``".7"``/``"control_surface"``, ``".8"``/``"momentum"``, ``".9"``/``"pressure"`` for
        ``mean_drift_force``; every drift file is kept as its own variable.
    x_forward: the WAMIT x axis points to the bow (the default and MSS's requirement).
    water_depth: m (``inf`` for deep water) when neither ``.out`` nor ``.pot`` gives it (HAMS
        output, exported numeric files); default then deep water, recorded in the history.
    """
    source_code = source_code.lower()
    if source_code not in SOURCE_CODES:
        raise FormatError(f"source_code must be one of {', '.join(SOURCE_CODES)}, not {source_code!r}")
    if not x_forward:
        raise FormatError("only WAMIT models with x towards the bow are supported: rotate the model "
                          "(or give co_in_source) so that x points forward")
    case = _control(path, source_code)
    _constants(case, path, rho, g, length_scale, water_depth, iperout)
    parsed = {ext: _parse_file(case.sources, case.files[ext], parse_radiation if ext == ".1" else
                               (parse_drift if ext in DRIFT_FILES else parse_response))
              for ext in NUMERIC_EXTENSIONS if ext in case.files and ext not in (".hst", ".mmx")}
    omega = _frequencies(case, parsed)
    beta_deg = _headings(case, parsed)
    data: dict[str, object] = {}
    _radiation_data(case, parsed, omega, data)
    _wave_data(case, parsed, omega, beta_deg, data)
    chosen = _chosen_drift(drift_method, parsed, data)
    restoring_source = _restoring(case, data)
    volumes, cbs, cgs = _mass_properties(case)
    mass_matrix, mass_source = _mass_matrix(case, volumes, cgs, data)
    bodies = [SourceBody(name=case.names[b], reference_point=case.xbody[b], center_of_gravity=cgs[b],
                         center_of_buoyancy=cbs[b], displacement_volume=volumes[b],
                         mass=float(mass_matrix[6 * b, 6 * b]) if mass_matrix is not None else
                         (case.rho * volumes[b] if np.isfinite(volumes[b]) else np.nan)) for b in range(case.nbody)]
    data.update(rho=case.rho, g=case.g, water_depth=case.depth)
    if mass_matrix is not None and case.nbody == 1 and len(case.modes.labels) == 6:
        case.notes += _mass_consistency(mass_matrix, cgs[0] - case.xbody[0])
    out, frc = case.out, case.frc
    symmetric = bool(out and out.symmetry and re.search(r"Y\s*=\s*0", out.symmetry, re.IGNORECASE))
    attrs = {"restoring_source": restoring_source or "none", "inertia_matrix_source": mass_source or "none",
             "wamit_frc_alternative": frc.alternative if frc is not None else "none", "rho_source": case.rho_source,
             "length_scale": case.length, "wamit_iperout": case.iperout,
             "wamit_symmetry": (out.symmetry if out and out.symmetry else "unknown"),
             "mean_drift_force_source": f"WAMIT {chosen} ({DRIFT_METHOD[chosen]})" if chosen else "none"}
    return SourceCase(
        source_code=SOURCE_NAMES[source_code], source_version=(out.version if out and out.version else "unknown"),
        source_files=case.sources.records(), frame=HAMS_FRAME if source_code == "hams" else FRAME,
        co_in_source=co_in_source, omega=omega, wave_direction=np.radians(beta_deg), dofs=case.modes.labels,
        bodies=bodies, data=data, hull_symmetry="xz" if symmetric else "none",
        restoring_includes_gravity="true" if "hydrostatic_stiffness" in data else "unknown", attrs=attrs,
        notes=case.notes, reference_point_name="source_origin" if case.nbody == 1 else "body origins (XBODY)")


def read(path, **options) -> xr.Dataset:
    """:func:`open_case`, assembled: the canonical dataset about the source's origin."""
    return assemble(open_case(path, **options))


def _control(path, source_code: str) -> _Case:
    """The control and metadata files (.cfg .pot .out .mmx .frc) and the bodies and modes they give."""
    files = case_files(path)
    sources = SourceFiles()
    cfg = _parse_file(sources, files[".cfg"], parse_cfg) if ".cfg" in files else {}
    pot = _parse_file(sources, files[".pot"], parse_pot, _cfg_int(cfg, "IALTPOT")) if ".pot" in files else None
    out = _parse_file(sources, files[".out"], parse_out) if ".out" in files else None
    mmx = _parse_file(sources, files[".mmx"], parse_mmx) if ".mmx" in files else None
    case = _Case(files, sources, source_code, [], cfg, pot, out, mmx)
    nbody = len(pot.bodies) if pot else (len(out.bodies) if out and out.bodies else
                                         (len(mmx.bodies) if mmx and mmx.bodies else 1))
    if ".frc" in files:
        case.frc = _parse_file(sources, files[".frc"], parse_frc, _cfg_int(cfg, "IALTFRC"), nbody)
    names = []
    for b in range(nbody):
        name = None
        if out and b < len(out.bodies) and out.bodies[b].name:
            name = out.bodies[b].name
        elif pot and pot.bodies[b].gdf:
            name = os.path.splitext(os.path.basename(pot.bodies[b].gdf))[0]
        names.append(name or f"body{b + 1}")
    case.names = [f"{n}{b + 1}" for b, n in enumerate(names)] if len(set(names)) < len(names) else names
    for b in range(nbody):
        xb = out.bodies[b].xbody if out and b < len(out.bodies) and out.bodies[b].xbody else (
            pot.bodies[b].xbody if pot else None)
        xb = tuple(xb) if xb is not None else (0.0, 0.0, 0.0, 0.0)
        if abs(xb[3]) > 1e-9:
            raise FormatError(f"body {case.names[b]}: PHIBODY = {xb[3]} deg; rotated bodies are not supported")
        case.xbody.append(np.array(xb[:3], float))
    imodes = [pot.bodies[b].imode if pot else (1,) * 6 for b in range(nbody)]
    case.newmds = [_cfg_int(cfg, f"NEWMDS({b + 1})", _cfg_int(cfg, "NEWMDS", 0) if nbody == 1 else 0) or 0
                   for b in range(nbody)]
    case.modes = Modes.of_case(case.names, case.newmds, imodes)
    return case


def _constants(case: _Case, path, rho, g, length_scale, water_depth, iperout) -> None:
    """g, rho, ULEN, depth and IPEROUT: stated, else from the case files (each source recorded)."""
    out, mmx, frc, pot = case.out, case.mmx, case.frc, case.pot
    gravity = g if g is not None else (out.g if out and out.g else (mmx.g if mmx and mmx.g else None))
    if gravity is None:
        raise FormatError(f"{path}: the acceleration of gravity is not in the case files (no .out or .mmx): "
                          "give g (CLI --g)")
    case.g = gravity
    if rho is None and out and out.rho:
        rho, case.rho_source = out.rho, ".out"
    elif rho is None and frc and frc.rho:
        rho, case.rho_source = frc.rho, ".frc"
    if rho is None:
        raise FormatError(f"{path}: the water density is not in the case files (WAMIT 7 .out files and "
                          ".frc alternative 1 do not give it): give rho (CLI --rho)")
    case.rho = rho
    L = length_scale or (out.length_scale if out and out.length_scale else
                         (mmx.length_scale if mmx and mmx.length_scale else None))
    if L is None:
        L = 1.0
        case.notes.append("length scale ULEN not in the case files: assumed 1")
    if any(case.newmds) and L != 1.0:
        raise FormatError("generalised modes with ULEN != 1 need the user's non-dimensionalisation exponents; "
                          "rescale the case to ULEN = 1")
    case.length = L
    depth = out.depth if out and out.depth is not None else (pot.depth if pot else None)
    if water_depth is not None:
        if depth is not None and not np.isclose(depth, water_depth):
            raise FormatError(f"{path}: water depth {depth:g} of the case files contradicts the stated {water_depth:g}")
        depth = float(water_depth)
    elif depth is None:
        depth = np.inf
        case.notes.append("water depth not in the case files (no .out or .pot): assumed infinite")
    case.depth = depth
    case.iperout = iperout if iperout is not None else cast(int, _cfg_int(case.cfg, "IPEROUT", _cfg_int(case.cfg, "IPERIO", 1)))
    if case.source_code == "hams" and case.iperout != 1:
        raise FormatError("HAMS WAMIT-format files with non-period output: the meaning of their limit lines "
                          "is ambiguous; export periods (or state iperout=1 if they are periods)")


def _frequencies(case: _Case, parsed: dict) -> np.ndarray:
    """The case's frequency list: from the first numeric file, checked against all others and
    against the .out's period table (or the .pot's periods) to their printed precision."""
    files = case.files
    omegas = {ext: _unique_sorted(case.omega(rec.per)) for ext, rec in parsed.items() if rec.per.size}
    if not omegas:
        return np.zeros(0)
    first = next(iter(omegas))
    omega = omegas[first]
    for ext, w in omegas.items():
        _check_periods(omega, w, str(files[ext]), files[first].name)
    expected = None
    if case.out is not None and case.out.periods is not None:
        expected, reference = case.out.periods[case.out.periods > 0], files[".out"].name
        expected = 2 * np.pi / expected if case.iperout == 1 else case.omega(expected)
    elif case.pot is not None and case.pot.periods is not None:
        iperin = _cfg_int(case.cfg, "IPERIN", _cfg_int(case.cfg, "IPERIO", 1))
        expected, reference = case.omega(case.pot.periods[case.pot.periods > 0], iperin), files[".pot"].name
    if expected is not None:
        # .out and .pot print fewer digits: tolerate that, but stay well below the grid spacing
        expected = _unique_sorted(expected)
        spacing = np.min(np.diff(expected) / expected[1:]) if expected.size > 1 else 1.0
        rtol = min(1e-3, 0.25 * spacing)
        for ext in omegas:
            _check_periods(expected, omegas[ext], str(files[ext]), reference, rtol)
    return omega


def _headings(case: _Case, parsed: dict) -> np.ndarray:
    """The headings (deg) of the wave files, the same in each; else the .pot's; else 0."""
    pot = case.pot
    beta_sets = [np.unique(np.round(rec.beta, 6)) for ext, rec in parsed.items() if ext != ".1" and hasattr(rec, "beta")]
    beta_sets += [np.unique(np.round(rec.beta1, 6)) for ext, rec in parsed.items() if ext in DRIFT_FILES]
    beta_deg = np.unique(np.concatenate(beta_sets)) if beta_sets else (
        np.asarray(pot.headings_deg, float) if pot is not None and pot.headings_deg is not None else np.zeros(1))
    for ext, rec in parsed.items():
        if ext == ".1":
            continue
        file_beta = np.unique(np.round(rec.beta if hasattr(rec, "beta") else rec.beta1, 6))
        if file_beta.size != beta_deg.size or np.any(np.abs(file_beta - beta_deg) > 1e-6):
            raise ParseError(str(case.files[ext]), None, f"the headings {beta_deg.tolist()} deg of the other files",
                             f"{file_beta.tolist()}")
    return beta_deg


def _radiation_data(case: _Case, parsed: dict, omega: np.ndarray, data: dict) -> None:
    """A, B and the omega = 0 / inf lines of the .1, dimensional (rho L^k, times omega for B)."""
    if ".1" not in parsed:
        return
    n = len(case.modes.labels)
    transposed = case.source_code in TRANSPOSED_RADIATION
    A, B, limits = _radiation(parsed[".1"], case.modes, omega, case.iperout, case.g, case.length, case.depth,
                              transposed)
    scale = case.rho * case.length ** case.modes.pair_exponent()
    if A is not None:
        data["added_mass"] = (A * scale)[None]
        data["radiation_damping"] = (B * scale * omega[:, None, None])[None]
    for which in ("zero", "infinite"):
        data[f"added_mass_{which}_frequency"] = (limits[which] * scale)[None] if which in limits else \
            np.full((1, n, n), np.nan)
    if transposed:
        case.notes.append("capytaine-written .1: I and J swapped back (capytaine writes the transpose)")
    elif _looks_like_capytaine(case.files[".1"]):
        warnings.warn(f"{case.files['.1']}: no header, tabs and I varying fastest look like a capytaine export, "
                      "whose .1 holds the transpose; read with source_code='capytaine' if so",
                      WamitWarning, stacklevel=4)
        case.notes.append("warning: the .1 file looks capytaine-written but was read as WAMIT's (I, J)")


def _wave_data(case: _Case, parsed: dict, omega: np.ndarray, beta_deg: np.ndarray, data: dict) -> None:
    """Excitation (rho g L^m), motion RAOs (1/L^n) and mean drift (rho g L^(m-1)), every drift file
    as its own variable and WAMIT's second set of moments (modes -4..-6) apart."""
    modes, L, g = case.modes, case.length, case.g
    power = modes.length_power
    grid = (omega, beta_deg, case.iperout, g, L, case.depth)
    force_scale = case.rho * g * L ** (2 + power)
    for ext, var in EXCITATION_FILES.items():
        if ext in parsed:
            X = _responses(parsed[ext], modes, *grid) * force_scale
            data[var] = (np.conj(X) if case.source_code in CONJUGATED_EXCITATION else X)[None]
    if case.source_code in CONJUGATED_EXCITATION and any(ext in parsed for ext in EXCITATION_FILES):
        case.notes.append("HAMS: excitation conjugated (HAMS writes the opposite sign of Im)")
    if ".4" in parsed:
        data["motion_rao"] = (_responses(parsed[".4"], modes, *grid) / L ** power)[None]
    drift_scale = case.rho * g * L ** (1 + power)
    for ext, var in DRIFT_FILES.items():
        if ext in parsed:
            D, negative, negative_present = _drift(parsed[ext], modes, *grid)
            data[var] = (D * drift_scale)[None]
            if negative_present.any():
                # the second set of moments with the forces of the same method, so that it moves
                # between reference points like any force vector
                alternative = np.where(np.isnan(negative), D, negative) * drift_scale
                rotational = np.isin(np.arange(len(modes.labels)), np.nonzero(power == 1)[0])
                alternative[..., rotational & ~negative_present] = np.nan
                data[f"{var}_alternative_moments"] = alternative[None]


def _chosen_drift(drift_method: str, parsed: dict, data: dict) -> str | None:
    """The drift file that becomes ``mean_drift_force``."""
    if drift_method == "auto":
        chosen = next((e for e in DRIFT_PREFERENCE if e in parsed), None)
    else:
        key = str(drift_method).strip().lower().lstrip("0").lstrip(".").replace("-", "_").replace(" ", "_")
        chosen = {"7": ".7", "8": ".8", "9": ".9", "control_surface": ".7", "momentum": ".8",
                  "pressure": ".9"}.get(key)
        if chosen is None:
            raise FormatError(f"drift_method must be auto, .7 (control_surface), .8 (momentum) or "
                              f".9 (pressure), not {drift_method!r}")
        if chosen not in parsed:
            raise FormatError(f"drift_method {chosen}: no {chosen} file in this case")
    if chosen:
        data["mean_drift_force"] = data[DRIFT_FILES[chosen]]
    return chosen


def _restoring(case: _Case, data: dict) -> str | None:
    """C from the .hst (rho g L^(k-1); capytaine's with L^k), else the .out's 5 digits."""
    files, modes, L = case.files, case.modes, case.length
    n = len(modes.labels)
    kA = modes.pair_exponent()
    if ".hst" in files:
        i, j, c = _parse_file(case.sources, files[".hst"], parse_hst)
        if max(i.max(), j.max()) > n:
            raise FormatError(f"{files['.hst']}: mode index {max(i.max(), j.max())} > {n} modes of the case")
        C = np.full((n, n), np.nan)
        C[i - 1, j - 1] = c
        C = np.where(np.isnan(C), np.where(np.outer(modes.solved, modes.solved), 0.0, np.nan), C)
        data["hydrostatic_stiffness"] = C * case.rho * case.g * L ** (kA + HST_EXPONENT_OFFSET[case.source_code])
        return files[".hst"].name
    out = case.out
    if out is None or not any(b.restoring for b in out.bodies):
        return None
    C = np.zeros((n, n))
    offsets = np.cumsum([0] + [6 + k for k in case.newmds])
    for b, body in enumerate(out.bodies[:case.nbody]):
        for (i, j), v in body.restoring.items():
            C[offsets[b] + i - 1, offsets[b] + j - 1] = v
            if (i, j) in ((3, 4), (3, 5), (4, 5)):
                C[offsets[b] + j - 1, offsets[b] + i - 1] = v
    data["hydrostatic_stiffness"] = C * case.rho * case.g * L ** (kA - 1)
    return f"{files['.out'].name} (5 significant digits; no .hst)"


def _mass_properties(case: _Case) -> tuple[list, list, list]:
    """Volume, CB and CG of each body (WAMIT coordinates, m): the .out's, else the .mmx's; the CG
    also from the .frc."""
    out, mmx, frc, L = case.out, case.mmx, case.frc, case.length
    volumes, cbs, cgs = [], [], []
    for b in range(case.nbody):
        vol = cb = cg = None
        for src in (out.bodies[b] if out and b < len(out.bodies) else None,
                    mmx.bodies[b] if mmx and b < len(mmx.bodies) else None):
            if src is None:
                continue
            vol = vol or (src.volumes if isinstance(src, OutBody) else src["volumes"])
            cb = cb or (src.cb if isinstance(src, OutBody) else src["cb"])
            cg = cg or (src.cg if isinstance(src, OutBody) else src["cg"])
        if cg is None and frc is not None:
            if frc.alternative == 2 and frc.cg is not None and case.nbody == 1:
                cg = frc.cg
            elif frc.alternative == 1 and b < len(frc.vcg) and cb is not None:
                cg = (cb[0], cb[1], frc.vcg[b])
        volumes.append(float(np.mean(vol)) * L**3 if vol else np.nan)
        if vol:
            spread = (max(vol) - min(vol)) / max(np.mean(vol), 1e-300)
            if spread > 1e-3:
                case.notes.append(f"body {case.names[b]}: VOLX/VOLY/VOLZ spread {spread:.1e}")
        cbs.append(np.asarray(cb, float) * L + case.xbody[b] if cb else np.full(3, np.nan))
        cgs.append(np.asarray(cg, float) * L + case.xbody[b] if cg else np.full(3, np.nan))
    return volumes, cbs, cgs


def _mass_matrix(case: _Case, volumes: list, cgs: list, data: dict):
    """M_RB from the .frc (alternative 2), the .mmx, or the .frc's alternative 1 radii; and the
    .frc's external damping and stiffness."""
    files, frc, mmx, L = case.files, case.frc, case.mmx, case.length
    n, nbody = len(case.modes.labels), case.nbody
    kA = case.modes.pair_exponent()
    mass_matrix = mass_source = None
    if frc is not None and frc.alternative == 2 and frc.mass is not None:
        if frc.mass.shape[0] != n:
            raise FormatError(f"{files['.frc']}: a {frc.mass.shape[0]}x{frc.mass.shape[0]} mass matrix for {n} modes")
        mass_matrix, mass_source = frc.mass, f"{files['.frc'].name} (alternative 2)"
    elif mmx is not None and mmx.bodies and nbody * 6 == n:
        mass_matrix = np.zeros((n, n))
        for b, body in enumerate(mmx.bodies[:nbody]):
            kB = kA[6 * b:6 * b + 6, 6 * b:6 * b + 6]
            mass_matrix[6 * b:6 * b + 6, 6 * b:6 * b + 6] = body["mass"] * case.rho * L ** kB
        mass_source = f"{files['.mmx'].name}"
    elif frc is not None and frc.alternative == 1 and nbody * 6 == n and all(np.isfinite(v) for v in volumes):
        mass_matrix = np.zeros((n, n))
        for b in range(nbody):
            mass_matrix[6 * b:6 * b + 6, 6 * b:6 * b + 6] = _radii_mass(case.rho * volumes[b], cgs[b] - case.xbody[b],
                                                                        frc.xprdct[b] * L)
        mass_source = f"{files['.frc'].name} (alternative 1: rho*volume, CG, XPRDCT radii about the body axes)"
    if mass_matrix is not None:
        data["inertia_matrix"] = mass_matrix
    if frc is not None and frc.alternative == 2:
        for attr, var in (("damping", "external_damping"), ("stiffness", "external_stiffness")):
            matrix = getattr(frc, attr)
            if matrix is not None and np.any(matrix != 0):
                data[var] = matrix
    return mass_matrix, mass_source


def _radii_mass(m: float, r: np.ndarray, Rg: np.ndarray) -> np.ndarray:
    """A body's 6x6 M_RB about its origin from its mass, CG offset r and signed radii Rg (XPRDCT)."""
    block = np.zeros((6, 6))
    block[:3, :3] = m * np.eye(3)
    block[:3, 3:] = -m * transforms.skew(r)
    block[3:, :3] = m * transforms.skew(r)
    block[3:, 3:] = m * Rg * np.abs(Rg)
    return block


def _looks_like_capytaine(path: Path) -> bool:
    with open_text(path) as handle:
        head = [handle.readline() for _ in range(3)]
    if not head[0] or not first_token_is_number(head[0]) or "\t" not in head[0]:
        return False
    try:
        rows = [line.split() for line in head[:2]]
        return rows[0][1] != rows[1][1] and rows[0][2] == rows[1][2]
    except IndexError:
        return False


def _mass_consistency(M: np.ndarray, r: np.ndarray) -> list[str]:
    """A note on (not a correction of) inconsistencies of M_RB with its mass and CG (conventions §7)."""
    m = M[0, 0]
    expected = {(0, 4): m * r[2], (1, 3): -m * r[2], (1, 5): m * r[0], (2, 4): -m * r[0],
                (0, 5): -m * r[1], (2, 3): m * r[1]}
    bad = []
    for (i, j), value in expected.items():
        tol = 1e-4 * max(abs(value), m * 1e-3)
        if abs(M[i, j] - value) > tol or abs(M[j, i] - value) > tol:
            bad.append(f"M({i + 1},{j + 1}) = {M[i, j]:.6g}, m*r gives {value:.6g}")
    return ["note: inertia matrix inconsistent with its mass and CG (kept as given): " + "; ".join(bad)] if bad else []
