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
from typing import TextIO

import numpy as np
import xarray as xr

from ... import dataset as dsm
from ... import transforms
from ...errors import FormatError, Hydro2VesselError, ParseError
from .._text import (Lines, SourceFiles, first_token_is_number, integer_column, numeric_table, open_text,
                    stream_name)

NUMERIC_EXTENSIONS = (".1", ".2", ".3", ".3fk", ".3sc", ".4", ".7", ".8", ".9", ".hst", ".mmx")
CONTROL_EXTENSIONS = (".cfg", ".pot", ".frc")
EXTENSIONS = (".out",) + NUMERIC_EXTENSIONS + CONTROL_EXTENSIONS
SOURCE_CODES = ("wamit", "capytaine", "hams")

EXCITATION_FILES = {".2": "excitation_force_haskind", ".3": "excitation_force",
                    ".3fk": "Froude_Krylov_force", ".3sc": "diffraction_force"}
DRIFT_FILES = {".7": "mean_drift_force_control_surface", ".8": "mean_drift_force_momentum",
               ".9": "mean_drift_force_pressure"}
DRIFT_PREFERENCE = (".7", ".9", ".8")  # all six modes and robust first; momentum gives 1, 2, 6 only
DRIFT_METHOD = {".7": "control surface", ".8": "momentum conservation", ".9": "pressure integration"}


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
    lines: np.ndarray        # line numbers of finite-frequency rows
    name: str


@dataclass
class ResponseFile:          # .2 .3 .3fk .3sc .4
    per: np.ndarray
    beta: np.ndarray
    i: np.ndarray
    value: np.ndarray        # complex Re + i Im
    lines: np.ndarray
    name: str


@dataclass
class DriftFile:             # .7 .8 .9
    per: np.ndarray
    beta1: np.ndarray
    beta2: np.ndarray
    i: np.ndarray
    value: np.ndarray        # real part
    lines: np.ndarray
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
        xbody = tuple(reader.leading_numbers(4, "XBODY(1..4)"))
        imode = tuple(int(v) for v in reader.leading_numbers(6, "IMODE(1..6)"))
        bodies.append(PotBody(gdf, xbody, imode))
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
    i = integer_column(table, 1, name, numbers, "mode index I", 1, 10**6)
    j = integer_column(table, 2, name, numbers, "mode index J", 1, 10**6)
    if table.shape[0] and np.any(table[:, 0] <= 0):
        row = int(np.nonzero(table[:, 0] <= 0)[0][0])
        raise ParseError(name, int(numbers[row]), "4 fields (PER I J A) on a limit line with PER <= 0",
                         repr(lines[numbers[row] - 1].strip()))
    if table.shape[0] == 0 and not limits:
        raise ParseError(name, start + 1, "radiation data rows (PER I J A B)", "no data")
    return RadiationFile(table[:, 0], i, j, table[:, 3], table[:, 4], limits, numbers, name)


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


def _check_unique(keys: np.ndarray, name: str, numbers: np.ndarray, what: str) -> None:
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


def _omega_from_per(per: np.ndarray, iperout: int, g: float, length: float, depth: float) -> np.ndarray:
    if iperout == 1:
        return 2.0 * np.pi / per
    if iperout == 2:
        return per.astype(float)
    if iperout == 3:
        return np.sqrt(g * per / length)
    if iperout == 4:
        nu = per / length
        return np.sqrt(g * nu * (np.tanh(nu * depth) if np.isfinite(depth) else 1.0))
    raise FormatError(f"IPEROUT={iperout} is not one of 1 (period), 2 (frequency), 3, 4 (wavenumber)")


@dataclass
class _Modes:
    labels: list[str]
    length_power: np.ndarray   # 0 translations (and generalised modes), 1 rotations
    solved: np.ndarray         # IMODE per global mode (bool)
    body_of_mode: np.ndarray
    bodies: list[str]


def _modes(nbody: int, names: list[str], newmds: list[int], imodes: list[tuple]) -> _Modes:
    labels = dsm.dof_labels(names if nbody > 1 else None, [6 + n for n in newmds])
    power, solved, body_of = [], [], []
    for b in range(nbody):
        for k in range(6 + newmds[b]):
            power.append(1 if 3 <= k <= 5 else 0)
            solved.append(bool(imodes[b][k]) if k < 6 else True)
            body_of.append(b)
    return _Modes(labels, np.array(power), np.array(solved), np.array(body_of), names)


def _pair_rule(present: np.ndarray, modes: _Modes, name: str) -> np.ndarray:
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


def _radiation(rad: RadiationFile, modes: _Modes, omega: np.ndarray, iperout, g, L, depth, transpose: bool):
    n = len(modes.labels)
    name = rad.name
    for arr, what in ((rad.i, "I"), (rad.j, "J")):
        if arr.size and arr.max() > n:
            row = int(np.argmax(arr))
            raise ParseError(name, int(rad.lines[row]), f"mode index {what} <= {n}", str(int(arr[row])))
    A = B = None
    if rad.per.size:
        w = _omega_from_per(rad.per, iperout, g, L, depth)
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


def _responses(resp: ResponseFile, modes: _Modes, omega, beta_deg, iperout, g, L, depth):
    n = len(modes.labels)
    name = resp.name
    if resp.i.max() > n:
        row = int(np.argmax(resp.i))
        raise ParseError(name, int(resp.lines[row]), f"mode index <= {n}", str(int(resp.i[row])))
    w = _omega_from_per(resp.per, iperout, g, L, depth)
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


def _check_blocks(count: np.ndarray, keys: np.ndarray, lines: np.ndarray, name: str, what: str,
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
    pattern = blocks.any(axis=0)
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


def _drift(drift: DriftFile, modes: _Modes, omega, beta_deg, iperout, g, L, depth):
    n = len(modes.labels)
    name = drift.name
    if np.any(np.abs(drift.beta1 - drift.beta2) > 1e-6):
        row = int(np.nonzero(np.abs(drift.beta1 - drift.beta2) > 1e-6)[0][0])
        raise ParseError(name, int(drift.lines[row]), "unidirectional drift (BETA1 = BETA2); bidirectional "
                                                      "drift is not supported: drop this file", "BETA1 != BETA2")
    if np.abs(drift.i).max() > n:
        row = int(np.argmax(np.abs(drift.i)))
        raise ParseError(name, int(drift.lines[row]), f"mode index within +-{n}", str(int(drift.i[row])))
    w = _omega_from_per(drift.per, iperout, g, L, depth)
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
    return D[..., :n], D[..., n:], count.any(axis=(0, 1))[n:]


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


def read(path, *, rho: float | None = None, g: float | None = None, length_scale: float | None = None,
         source_code: str = "wamit", iperout: int | None = None, co_in_source=(0.0, 0.0, 0.0),
         drift_method: str = "auto", x_forward: bool = True,
         water_depth: float | None = None) -> xr.Dataset:
    """Read a WAMIT case into a canonical vessel dataset.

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
    files = case_files(path)
    sources = SourceFiles()
    notes: list[str] = []
    cfg = _parse_file(sources, files[".cfg"], parse_cfg) if ".cfg" in files else {}
    pot = _parse_file(sources, files[".pot"], parse_pot, _cfg_int(cfg, "IALTPOT")) if ".pot" in files else None
    out = _parse_file(sources, files[".out"], parse_out) if ".out" in files else None
    mmx = _parse_file(sources, files[".mmx"], parse_mmx) if ".mmx" in files else None

    nbody = len(pot.bodies) if pot else (len(out.bodies) if out and out.bodies else
                                         (len(mmx.bodies) if mmx and mmx.bodies else 1))
    frc = _parse_file(sources, files[".frc"], parse_frc, _cfg_int(cfg, "IALTFRC"), nbody) if ".frc" in files else None

    # body names, origins, IMODE, generalised modes
    names = []
    for b in range(nbody):
        name = None
        if out and b < len(out.bodies) and out.bodies[b].name:
            name = out.bodies[b].name
        elif pot and pot.bodies[b].gdf:
            name = os.path.splitext(os.path.basename(pot.bodies[b].gdf))[0]
        names.append(name or f"body{b + 1}")
    if len(set(names)) < len(names):
        names = [f"{n}{b + 1}" for b, n in enumerate(names)]
    xbody = []
    for b in range(nbody):
        xb = None
        if out and b < len(out.bodies) and out.bodies[b].xbody:
            xb = out.bodies[b].xbody
        elif pot:
            xb = pot.bodies[b].xbody
        xb = tuple(xb) if xb is not None else (0.0, 0.0, 0.0, 0.0)
        if abs(xb[3]) > 1e-9:
            raise FormatError(f"body {names[b]}: PHIBODY = {xb[3]} deg; rotated bodies are not supported")
        xbody.append(np.array(xb[:3], float))
    imodes = [pot.bodies[b].imode if pot else (1,) * 6 for b in range(nbody)]
    newmds = []
    for b in range(nbody):
        key = f"NEWMDS({b + 1})"
        newmds.append(_cfg_int(cfg, key, _cfg_int(cfg, "NEWMDS", 0) if nbody == 1 else 0) or 0)
    modes = _modes(nbody, names, newmds, imodes)

    # physical constants
    g_value = g if g is not None else (out.g if out and out.g else (mmx.g if mmx and mmx.g else None))
    if g_value is None:
        raise FormatError(f"{path}: the acceleration of gravity is not in the case files (no .out or .mmx): "
                          "give g (CLI --g)")
    rho_value = rho
    rho_source = "user"
    if rho_value is None:
        if out and out.rho:
            rho_value, rho_source = out.rho, ".out"
        elif frc and frc.rho:
            rho_value, rho_source = frc.rho, ".frc"
    if rho_value is None:
        raise FormatError(f"{path}: the water density is not in the case files (WAMIT 7 .out files and "
                          ".frc alternative 1 do not give it): give rho (CLI --rho)")
    L = length_scale or (out.length_scale if out and out.length_scale else
                         (mmx.length_scale if mmx and mmx.length_scale else None))
    if L is None:
        L = 1.0
        notes.append("length scale ULEN not in the case files: assumed 1")
    if any(newmds) and L != 1.0:
        raise FormatError("generalised modes with ULEN != 1 need the user's non-dimensionalisation exponents; "
                          "rescale the case to ULEN = 1")
    depth = out.depth if out and out.depth is not None else (pot.depth if pot else None)
    if water_depth is not None:
        if depth is not None and not np.isclose(depth, water_depth):
            raise FormatError(f"{path}: water depth {depth:g} of the case files contradicts the stated {water_depth:g}")
        depth = float(water_depth)
    elif depth is None:
        depth = np.inf
        notes.append("water depth not in the case files (no .out or .pot): assumed infinite")
    if iperout is None:
        iperout = _cfg_int(cfg, "IPEROUT", _cfg_int(cfg, "IPERIO", 1))
    if source_code == "hams" and iperout != 1:
        raise FormatError("HAMS WAMIT-format files with non-period output: the meaning of their limit lines "
                          "is ambiguous; export periods (or state iperout=1 if they are periods)")

    # numeric files
    parsed = {}
    for ext in NUMERIC_EXTENSIONS:
        if ext in files and ext not in (".hst", ".mmx"):
            parser = parse_radiation if ext == ".1" else (parse_drift if ext in DRIFT_FILES else parse_response)
            parsed[ext] = _parse_file(sources, files[ext], parser)
    # the case's frequency list: from the first numeric file, checked against all others
    omegas = {ext: _unique_sorted(_omega_from_per(rec.per, iperout, g_value, L, depth))
              for ext, rec in parsed.items() if rec.per.size}
    if not omegas:
        omega = np.zeros(0)
    else:
        first = next(iter(omegas))
        omega = omegas[first]
        for ext, w in omegas.items():
            _check_periods(omega, w, str(files[ext]), files[first].name)
    expected = None
    if out is not None and out.periods is not None:
        expected, reference = out.periods[out.periods > 0], files[".out"].name
        expected = 2 * np.pi / expected if iperout == 1 else _omega_from_per(expected, iperout, g_value, L, depth)
    elif pot is not None and pot.periods is not None:
        iperin = _cfg_int(cfg, "IPERIN", _cfg_int(cfg, "IPERIO", 1))
        values = pot.periods[pot.periods > 0]
        expected, reference = _omega_from_per(values, iperin, g_value, L, depth), files[".pot"].name
    if expected is not None and omega.size:
        # .out and .pot print fewer digits: tolerate that, but stay well below the grid spacing
        expected = _unique_sorted(expected)
        spacing = np.min(np.diff(expected) / expected[1:]) if expected.size > 1 else 1.0
        rtol = min(1e-3, 0.25 * spacing)
        for ext in omegas:
            _check_periods(expected, omegas[ext], str(files[ext]), reference, rtol)

    beta_sets = [np.unique(np.round(rec.beta, 6)) for ext, rec in parsed.items() if ext != ".1" and hasattr(rec, "beta")]
    beta_sets += [np.unique(np.round(rec.beta1, 6)) for ext, rec in parsed.items() if ext in DRIFT_FILES]
    beta_deg = np.unique(np.concatenate(beta_sets)) if beta_sets else (
        np.asarray(pot.headings_deg, float) if pot is not None and pot.headings_deg is not None else np.zeros(1))
    for ext, rec in parsed.items():
        if ext == ".1":
            continue
        file_beta = np.unique(np.round(rec.beta if hasattr(rec, "beta") else rec.beta1, 6))
        if file_beta.size != beta_deg.size or np.any(np.abs(file_beta - beta_deg) > 1e-6):
            raise ParseError(str(files[ext]), None, f"the headings {beta_deg.tolist()} deg of the other files",
                             f"{file_beta.tolist()}")

    n = len(modes.labels)
    data: dict[str, object] = {}
    power = modes.length_power
    kA = 3 + power[:, None] + power[None, :]

    transposed = source_code == "capytaine"
    if ".1" in parsed:
        A, B, limits = _radiation(parsed[".1"], modes, omega, iperout, g_value, L, depth, transposed)
        scale = rho_value * L ** kA
        if A is not None:
            data["added_mass"] = (A * scale)[None]
            data["radiation_damping"] = (B * scale * omega[:, None, None])[None]
        for which in ("zero", "infinite"):
            if which in limits:
                data[f"added_mass_{which}_frequency"] = (limits[which] * scale)[None]
            else:
                data[f"added_mass_{which}_frequency"] = np.full((1, n, n), np.nan)
        if transposed:
            notes.append("capytaine-written .1: I and J swapped back (capytaine writes the transpose)")
        elif _looks_like_capytaine(files[".1"]):
            warnings.warn(f"{files['.1']}: no header, tabs and I varying fastest look like a capytaine export, "
                          "whose .1 holds the transpose; read with source_code='capytaine' if so",
                          WamitWarning, stacklevel=2)
            notes.append("warning: the .1 file looks capytaine-written but was read as WAMIT's (I, J)")
    force_scale = rho_value * g_value * L ** (2 + power)
    for ext, var in EXCITATION_FILES.items():
        if ext in parsed:
            X = _responses(parsed[ext], modes, omega, beta_deg, iperout, g_value, L, depth) * force_scale
            if source_code == "hams":
                X = np.conj(X)
            data[var] = X[None]
    if source_code == "hams" and any(ext in parsed for ext in EXCITATION_FILES):
        notes.append("HAMS: excitation conjugated (HAMS writes the opposite sign of Im)")
    if ".4" in parsed:
        data["motion_rao"] = (_responses(parsed[".4"], modes, omega, beta_deg, iperout, g_value, L, depth)
                              / L ** power)[None]
    drift_scale = rho_value * g_value * L ** (1 + power)
    for ext, var in DRIFT_FILES.items():
        if ext in parsed:
            D, negative, negative_present = _drift(parsed[ext], modes, omega, beta_deg, iperout, g_value, L, depth)
            data[var] = (D * drift_scale)[None]
            if negative_present.any():
                # the second set of moments with the forces of the same method, so that it moves
                # between reference points like any force vector
                alternative = np.where(np.isnan(negative), D, negative) * drift_scale
                rotational = np.isin(np.arange(n), np.nonzero(power == 1)[0])
                alternative[..., rotational & ~negative_present] = np.nan
                data[f"{var}_alternative_moments"] = alternative[None]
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

    # restoring
    restoring_source = None
    if ".hst" in files:
        i, j, c = _parse_file(sources, files[".hst"], parse_hst)
        if max(i.max(), j.max()) > n:
            raise FormatError(f"{files['.hst']}: mode index {max(i.max(), j.max())} > {n} modes of the case")
        C = np.full((n, n), np.nan)
        C[i - 1, j - 1] = c
        C = np.where(np.isnan(C), np.where(np.outer(modes.solved, modes.solved), 0.0, np.nan), C)
        kC = kA - 1 if source_code != "capytaine" else kA  # capytaine's .hst uses 3/4/5 (wamit.md P3)
        data["hydrostatic_stiffness"] = C * rho_value * g_value * L ** kC
        restoring_source = files[".hst"].name
    elif out is not None and any(b.restoring for b in out.bodies):
        C = np.zeros((n, n))
        offsets = np.cumsum([0] + [6 + k for k in newmds])
        for b, body in enumerate(out.bodies[:nbody]):
            for (i, j), v in body.restoring.items():
                C[offsets[b] + i - 1, offsets[b] + j - 1] = v
                if (i, j) in ((3, 4), (3, 5), (4, 5)):
                    C[offsets[b] + j - 1, offsets[b] + i - 1] = v
        data["hydrostatic_stiffness"] = C * rho_value * g_value * L ** (kA - 1)
        restoring_source = f"{files['.out'].name} (5 significant digits; no .hst)"

    # mass properties (WAMIT coordinates, about each body origin)
    volumes, cbs, cgs = [], [], []
    for b in range(nbody):
        vol = cb = cg = None
        ob = out.bodies[b] if out and b < len(out.bodies) else None
        mb = mmx.bodies[b] if mmx and b < len(mmx.bodies) else None
        for src in (ob, mb):
            if src is None:
                continue
            src_vol = src.volumes if isinstance(src, OutBody) else src["volumes"]
            src_cb = src.cb if isinstance(src, OutBody) else src["cb"]
            src_cg = src.cg if isinstance(src, OutBody) else src["cg"]
            vol = vol or src_vol
            cb = cb or src_cb
            cg = cg or src_cg
        if cg is None and frc is not None:
            if frc.alternative == 2 and frc.cg is not None and nbody == 1:
                cg = frc.cg
            elif frc.alternative == 1 and b < len(frc.vcg) and cb is not None:
                cg = (cb[0], cb[1], frc.vcg[b])
        volumes.append(float(np.mean(vol)) * L**3 if vol else np.nan)
        if vol:
            spread = (max(vol) - min(vol)) / max(np.mean(vol), 1e-300)
            if spread > 1e-3:
                notes.append(f"body {names[b]}: VOLX/VOLY/VOLZ spread {spread:.1e}")
        cbs.append(np.asarray(cb, float) * L + xbody[b] if cb else np.full(3, np.nan))
        cgs.append(np.asarray(cg, float) * L + xbody[b] if cg else np.full(3, np.nan))
    mass_matrix = None
    mass_source = None
    if frc is not None and frc.alternative == 2 and frc.mass is not None:
        if frc.mass.shape[0] != n:
            raise FormatError(f"{files['.frc']}: a {frc.mass.shape[0]}x{frc.mass.shape[0]} mass matrix for {n} modes")
        mass_matrix, mass_source = frc.mass, f"{files['.frc'].name} (alternative 2)"
    elif mmx is not None and mmx.bodies and nbody * 6 == n:
        mass_matrix = np.zeros((n, n))
        for b, body in enumerate(mmx.bodies[:nbody]):
            kB = kA[6 * b:6 * b + 6, 6 * b:6 * b + 6]
            mass_matrix[6 * b:6 * b + 6, 6 * b:6 * b + 6] = body["mass"] * rho_value * L ** kB
        mass_source = f"{files['.mmx'].name}"
    elif frc is not None and frc.alternative == 1 and nbody * 6 == n and all(np.isfinite(v) for v in volumes):
        mass_matrix = np.zeros((n, n))
        for b in range(nbody):
            m = rho_value * volumes[b]
            r = cgs[b] - xbody[b]
            Rg = frc.xprdct[b] * L
            block = np.zeros((6, 6))
            block[:3, :3] = m * np.eye(3)
            block[:3, 3:] = -m * transforms.skew(r)
            block[3:, :3] = m * transforms.skew(r)
            block[3:, 3:] = m * Rg * np.abs(Rg)
            mass_matrix[6 * b:6 * b + 6, 6 * b:6 * b + 6] = block
        mass_source = f"{files['.frc'].name} (alternative 1: rho*volume, CG, XPRDCT radii about the body axes)"
    if mass_matrix is not None:
        data["inertia_matrix"] = mass_matrix
    if frc is not None and frc.alternative == 2:
        for attr, var in (("damping", "external_damping"), ("stiffness", "external_stiffness")):
            matrix = getattr(frc, attr)
            if matrix is not None and np.any(matrix != 0):
                data[var] = matrix

    per_body = nbody > 1
    masses = []
    for b in range(nbody):
        if mass_matrix is not None:
            masses.append(float(mass_matrix[6 * b, 6 * b]))
        else:
            masses.append(rho_value * volumes[b] if np.isfinite(volumes[b]) else np.nan)
    data["center_of_gravity"] = np.array(cgs) if per_body else cgs[0]
    data["center_of_buoyancy"] = np.array(cbs) if per_body else cbs[0]
    data["reference_point"] = np.array(xbody) if per_body else xbody[0]
    data["phase_reference_point"] = np.zeros(3)
    data["mass"] = np.array(masses) if per_body else masses[0]
    data["displacement_volume"] = np.array(volumes) if per_body else volumes[0]
    data["rho"] = rho_value
    data["g"] = g_value
    data["water_depth"] = depth

    symmetric = bool(out and out.symmetry and re.search(r"Y\s*=\s*0", out.symmetry, re.IGNORECASE))
    attrs = {
        "source_code": {"wamit": "WAMIT", "capytaine": "capytaine (WAMIT format)", "hams": "HAMS (WAMIT format)"}[source_code],
        "source_version": (out.version if out and out.version else "unknown"),
        "source_files": sources.records(),
        "hull_origin_definition": "source global origin (in the still waterline)",
        "hull_symmetry": "xz" if symmetric else "none",
        "mirrored_headings": "false",
        "restoring_includes_gravity": "true" if "hydrostatic_stiffness" in data else "unknown",
        "restoring_source": restoring_source or "none",
        "inertia_matrix_source": mass_source or "none",
        "wamit_frc_alternative": frc.alternative if frc is not None else "none",
        "rho_source": rho_source,
        "length_scale": L,
        "water_depth": "inf" if not np.isfinite(depth) else depth,
        "rho": rho_value,
        "g": g_value,
        "wamit_iperout": iperout,
        "wamit_symmetry": (out.symmetry if out and out.symmetry else "unknown"),
        "added_mass_zero_frequency_source": "computed" if ".1" in parsed and "zero" in limits else "missing",
        "added_mass_infinite_frequency_source": "computed" if ".1" in parsed and "infinite" in limits else "missing",
        "mean_drift_force_source": f"WAMIT {chosen} ({DRIFT_METHOD[chosen]})" if chosen else "none",
    }
    if "hydrostatic_stiffness" in data and np.all(np.isfinite(cgs)):
        attrs["restoring_includes_gravity"] = "true"
    ds = dsm.build_dataset(omega=omega, wave_direction=np.radians(beta_deg), forward_speed=[0.0],
                           dofs=modes.labels, data=data, attrs=attrs, bodies=names if per_body else None)
    for note in notes:
        dsm.add_history(ds, note)
    if mass_matrix is not None and nbody == 1 and n == 6:
        _note_mass_consistency(ds, mass_matrix, cgs[0] - xbody[0])
    ds = transforms.to_canonical(ds, transforms.HAMS if source_code == "hams" else transforms.WAMIT,
                                 co_in_source=co_in_source)
    dsm.set_position_attrs(ds, "source_origin" if not per_body else "body origins (XBODY)")
    return ds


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


def _note_mass_consistency(ds, M: np.ndarray, r: np.ndarray) -> None:
    """Report (not correct) inconsistencies of M_RB with its mass and CG (conventions §7)."""
    m = M[0, 0]
    expected = {(0, 4): m * r[2], (1, 3): -m * r[2], (1, 5): m * r[0], (2, 4): -m * r[0],
                (0, 5): -m * r[1], (2, 3): m * r[1]}
    bad = []
    for (i, j), value in expected.items():
        tol = 1e-4 * max(abs(value), m * 1e-3)
        if abs(M[i, j] - value) > tol or abs(M[j, i] - value) > tol:
            bad.append(f"M({i + 1},{j + 1}) = {M[i, j]:.6g}, m*r gives {value:.6g}")
    if bad:
        dsm.add_history(ds, "note: inertia matrix inconsistent with its mass and CG (kept as given): "
                            + "; ".join(bad))
