"""ANSYS AQWA results (``formats/aqwa.md``).

``.AH1`` (the hydrodynamic database, 5 significant digits) is the primary source: frequencies,
directions, environment, CoG, CoB, mass, stiffness, added mass and damping per frequency (with
the 0.001 rad/s and 100 rad/s limits when option LHFR is on), total excitation (``FORCERAO``) and
far-field mean drift (``FARFIELD``). The ``.LIS`` listing of the same run, when it sits next to
it, adds what ``.AH1`` lacks: the Froude–Krylov / diffraction split and the motion RAOs (3-4
significant digits); its total excitation is checked against ``FORCERAO``.

Conventions: AQWA global axes (X forward, Y to port, Z up for the default ``x_forward``),
x(t) = Re{X exp(-iωt)} (conjugated on conversion), directions in degrees from +X towards +Y,
phases in degrees. Coefficients and forces are about each structure's CoG and phases refer to the
wave at that CoG; the reader refers all phases to the global origin (one phase reference for all
structures) and leaves the coefficients about the CoGs (the source's reference point).
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import numpy as np
import xarray as xr

from ... import dataset as dsm
from ...errors import FormatError, Hydro2VesselError, ParseError
from .._text import Lines, open_text, to_float
from ..assemble import assemble
from ..case import NO_POINT, SourceBody, SourceCase
from .conventions import FAR_FIELD_DOFS, FRAME, HIGH_FREQUENCY, KEYWORDS, LOW_FREQUENCY, structure_name

class AqwaWarning(UserWarning):
    """Something in an AQWA case that the user should know about."""


# ---------------------------------------------------------------------------------------------
# .AH1
# ---------------------------------------------------------------------------------------------
@dataclass
class Record:
    index: tuple
    values: np.ndarray
    line: int


@dataclass
class Ah1File:
    nstruct: int
    directions_deg: np.ndarray
    omega: np.ndarray
    sections: dict            # keyword -> list[Record]
    ignored: list             # unknown keywords, skipped
    version: str | None
    name: str


def _is_keyword(line: str) -> bool:
    stripped = line.lstrip()
    return bool(stripped) and stripped[0].isalpha()


def _int_token(reader: Lines, token: str, what: str) -> int:
    if not re.fullmatch(r"[-+]?\d+", token):
        raise reader.error(f"an integer index ({what})", repr(token), line=reader.index)
    return int(token)


def parse_ah1(stream: TextIO) -> Ah1File:
    """The ``.AH1`` hydrodynamic database: a header (counts, directions, frequencies), then
    keyword sections whose records start with index integers (structure, [structure,
    direction,] frequency) followed by their numbers, continued on the next lines."""
    reader = Lines.from_stream(stream)
    version = _ah1_version(reader)
    nstruct, directions, omega = _ah1_header(reader)
    sections, ignored = _ah1_sections(reader)
    return Ah1File(nstruct, directions, omega, sections, ignored, version, reader.name)


def _ah1_version(reader: Lines) -> str | None:
    """The AQWA version of the leading comment lines (``*``), which are skipped."""
    version = None
    while (ahead := reader.peek()) is not None and (ahead.lstrip().startswith("*") or not ahead.strip()):
        line = reader.next()
        if m := re.search(r"AQWA(?:-LINE)?\s+VERSION\s+(.+?)\.?\s*$", line, re.IGNORECASE):
            version = m.group(1).strip()
    return version


def _ah1_header(reader: Lines) -> tuple[int, np.ndarray, np.ndarray]:
    """NSTRUCT NDIR NFREQ DIR(1..NDIR) FREQ(1..NFREQ), wrapped over several lines."""
    tokens: list[tuple[str, int]] = []
    counts = None
    while True:
        line = reader.next("the header (NSTRUCT NDIR NFREQ, directions, frequencies)", skip_blank=True)
        if _is_keyword(line):
            raise reader.error("the directions and frequencies of the header", f"the keyword {line.split()[0]}",
                               line=reader.index)
        tokens += [(t, reader.index) for t in line.split()]
        if counts is None and len(tokens) >= 3:
            counts = [_int_token(reader, t, w) for (t, _), w in zip(tokens[:3], ("NSTRUCT", "NDIR", "NFREQ"))]
            if counts[0] < 1 or counts[1] < 1 or counts[2] < 1:
                raise reader.error("NSTRUCT, NDIR, NFREQ >= 1", " ".join(t for t, _ in tokens[:3]))
        if counts is not None and len(tokens) >= 3 + counts[1] + counts[2]:
            break
    if len(tokens) != 3 + counts[1] + counts[2]:
        raise reader.error(f"{counts[1]} directions and {counts[2]} frequencies", f"{len(tokens) - 3} numbers")
    values = []
    for token, line_number in tokens[3:]:
        try:
            value = to_float(token)
        except ValueError:
            raise ParseError(reader.name, line_number, "a number (direction or frequency)", repr(token)) from None
        if not math.isfinite(value):
            raise ParseError(reader.name, line_number, "a finite number (direction or frequency)", repr(token))
        values.append(value)
    nstruct, ndir, _ = counts
    directions, omega = np.array(values[:ndir]), np.array(values[ndir:])
    if np.any(omega <= 0) or np.any(np.diff(omega) <= 0):
        raise ParseError(reader.name, tokens[-1][1], "positive, increasing frequencies (rad/s)", repr(omega[:6]))
    return nstruct, directions, omega


def _ah1_sections(reader: Lines) -> tuple[dict[str, list[Record]], list[str]]:
    """The keyword sections (``KEYWORDS``) as records; other keywords' names in ``ignored``."""
    sections: dict[str, list[Record]] = {}
    ignored = []
    keyword = None
    while not reader.at_end():
        line = reader.next()
        if _is_keyword(line):
            parts = line.split()
            if len(parts) != 1:
                raise reader.error("a keyword alone on its line", repr(line.strip()[:60]), line=reader.index)
            keyword = parts[0].upper()
            if keyword in sections:
                raise reader.error("each keyword once", f"a second {keyword}", line=reader.index)
            if keyword in KEYWORDS:
                sections[keyword] = []
            else:
                ignored.append(keyword)
            continue
        if keyword is None:
            raise reader.error("a keyword (GENERAL, COG, ...)", repr(line.strip()[:60]), line=reader.index)
        if keyword in KEYWORDS:
            sections[keyword].append(_ah1_record(reader, keyword, line))
    return sections, ignored


def _ah1_record(reader: Lines, keyword: str, line: str) -> Record:
    """One record: its index integers, then its numbers, continued on the next lines."""
    nidx, nval = KEYWORDS[keyword]
    start = reader.index
    parts = line.split()
    if len(parts) < nidx:
        raise reader.error(f"{nidx} index integers starting a {keyword} record", repr(line.strip()[:60]),
                           line=start)
    index = tuple(_int_token(reader, t, f"{keyword} index") for t in parts[:nidx])
    numbers = reader.numbers_of(" ".join(parts[nidx:]), None, f"{keyword} values", line_number=start)
    while len(numbers) < nval:
        more = reader.next(f"the rest of the {keyword} record of line {start}")
        if _is_keyword(more) or not more.strip():
            raise reader.error(f"{nval} numbers in the {keyword} record of line {start}",
                               f"{len(numbers)} numbers", line=reader.index)
        numbers += reader.numbers_of(more, None, f"{keyword} values", line_number=reader.index)
    if len(numbers) != nval:
        raise reader.error(f"{nval} numbers in the {keyword} record of line {start}", f"{len(numbers)}",
                           line=reader.index)
    return Record(index, np.array(numbers), start)


# ---------------------------------------------------------------------------------------------
# .LIS (the stable tables only)
# ---------------------------------------------------------------------------------------------
_TITLE = re.compile(r"^(FROUDE KRYLOV \+ DIFFRACTION FORCES|FROUDE KRYLOV FORCES|DIFFRACTION FORCES|R\.A\.O\.S)"
                    r"\s*-\s*VARIATION WITH WAVE (PERIOD/FREQUENCY|DIRECTION)$")
_KIND = {"FROUDE KRYLOV + DIFFRACTION FORCES": "total", "FROUDE KRYLOV FORCES": "Froude_Krylov_force",
         "DIFFRACTION FORCES": "diffraction_force", "R.A.O.S": "motion_rao"}
_STRUCTURE = re.compile(r"S\s*T\s*R\s*U\s*C\s*T\s*U\s*R\s*E\s+(\d+)\s*\*")
_ENV = {"depth": re.compile(r"WATER\s+DEPTH[ .]*=\s*(\S+)"), "rho": re.compile(r"DENSITY\s+OF\s+WATER[ .]*=\s*(\S+)"),
        "g": re.compile(r"ACCELERATION\s+DUE\s+TO\s+GRAVITY[ .]*=\s*(\S+)")}


@dataclass
class LisFile:
    tables: dict               # (structure, kind, layout) -> list of (omega, beta_deg, 6 complex, line)
    environment: dict          # depth, rho, g
    name: str


def _table_row(line: str):
    try:
        return [to_float(t) for t in line.split()]
    except ValueError:
        return None


def parse_lis(stream: TextIO) -> LisFile:
    """The AQWA listing: Froude–Krylov, diffraction, their sum and the RAO tables of each
    structure (amplitude and phase in degrees for X Y Z RX RY RZ), and the environment."""
    reader = Lines.from_stream(stream)
    lines = reader.lines
    tables: dict = {}
    environment = {}
    structure = 1
    k = 0
    while k < len(lines):
        line = lines[k]
        if m := _STRUCTURE.search(line):
            structure = int(m.group(1))
        for key, pattern in _ENV.items():
            if key not in environment and (m := pattern.search(line)):
                try:
                    environment[key] = to_float(m.group(1))
                except ValueError:
                    raise ParseError(reader.name, k + 1, f"a number for the {key}", repr(m.group(1))) from None
        m = _TITLE.match(line.strip())
        if not m:
            k += 1
            continue
        kind, layout = _KIND[m.group(1)], m.group(2).split("/")[0].lower()
        # the data follow the units line "(SECS) (RAD/S) (DEGREES) AMP PHASE ..." and a rule
        j = k + 1
        while j < len(lines) and "AMP" not in lines[j]:
            if j > k + 8:
                raise ParseError(reader.name, j + 1, f"the column heading (AMP PHASE) of the table of line {k + 1}",
                                 repr(lines[j].strip()[:60]))
            j += 1
        j += 2  # units line and the rule below it
        rows = tables.setdefault((structure, kind, layout), [])
        period = omega = beta = None
        while j < len(lines):
            text = lines[j]
            if not text.strip():
                j += 1
                continue
            values = _table_row(text)
            if values is None or len(values) not in (13, 14, 15):
                if values is not None and len(values) > 1:
                    raise ParseError(reader.name, j + 1, "a table row of 13, 14 or 15 numbers "
                                     "(PERIOD FREQ DIRECTION, then 6 amplitude/phase pairs)", f"{len(values)} numbers")
                break
            if len(values) == 15:
                period, omega, beta = values[:3]
            elif len(values) == 14:
                period, omega = values[:2]
            else:
                beta = values[0]
            if omega is None or beta is None:
                raise ParseError(reader.name, j + 1, "PERIOD, FREQ and DIRECTION on the first row of a table",
                                 f"{len(values)} numbers")
            pairs = np.array(values[-12:])
            if not np.all(np.isfinite(pairs)) or not math.isfinite(omega) or not math.isfinite(beta):
                raise ParseError(reader.name, j + 1, "finite numbers", repr(text.strip()[:60]))
            rows.append((omega, beta, pairs[0::2] * np.exp(1j * np.radians(pairs[1::2])), j + 1))
            j += 1
        if not rows:
            raise ParseError(reader.name, j + 1, f"data rows in the table of line {k + 1}", "none")
        k = j
    return LisFile(tables, environment, reader.name)


# ---------------------------------------------------------------------------------------------
# the files of a case
# ---------------------------------------------------------------------------------------------
def case_files(path) -> dict[str, Path]:
    path = Path(path)
    if path.is_dir():
        found = sorted(p for p in path.iterdir() if p.suffix.lower() == ".ah1")
        if len(found) != 1:
            raise FormatError(f"{path}: {'no' if not found else 'several'} AQWA .AH1 file(s) in this folder")
        path = found[0]
    if not path.is_file():
        raise FormatError(f"{path}: no such file")
    if path.suffix.lower() not in (".ah1", ".lis"):
        raise FormatError(f"{path}: not an AQWA .AH1 or .LIS file")
    files = {}
    for p in path.parent.iterdir():
        if p.stem.lower() == path.stem.lower() and p.suffix.lower() in (".ah1", ".lis") and p.is_file():
            files[p.suffix.lower()] = p
    if ".ah1" not in files:
        raise FormatError(f"{path}: no .AH1 file next to it (the .LIS alone is not read: its tables are "
                          "version-dependent and incomplete)")
    return files


def can_read(path) -> bool:
    """True for an AQWA ``.AH1`` (or ``.LIS`` with its ``.AH1``), or a folder holding one."""
    try:
        files = case_files(path)
        with open_text(files[".ah1"]) as handle:
            head = handle.read(2000)
        return "AQWA" in head.upper() or bool(re.search(r"^\s*\d+\s+\d+\s+\d+\s", head, re.MULTILINE))
    except (OSError, Hydro2VesselError):
        return False


def _parse_file(path: Path, parser):
    with open_text(path) as handle:
        return parser(handle)


# ---------------------------------------------------------------------------------------------
# assembling a case
# ---------------------------------------------------------------------------------------------
def _records(ah1: Ah1File, keyword: str) -> list[Record]:
    return ah1.sections.get(keyword, [])


def _check_index(ah1: Ah1File, record: Record, keyword: str, limits: tuple) -> tuple:
    for value, limit, what in zip(record.index, limits, ("structure", "second index", "third index")):
        if not 1 <= value <= limit:
            raise ParseError(ah1.name, record.line, f"a {keyword} {what} in 1..{limit}", str(value))
    return tuple(v - 1 for v in record.index)


def _per_structure(ah1: Ah1File, keyword: str, required: bool = False) -> dict[int, Record]:
    out = {}
    for record in _records(ah1, keyword):
        (s,) = _check_index(ah1, record, keyword, (ah1.nstruct,))
        if s in out:
            raise ParseError(ah1.name, record.line, f"one {keyword} record per structure", f"a second for {s + 1}")
        out[s] = record
    if required and len(out) != ah1.nstruct:
        raise FormatError(f"{ah1.name}: {keyword} missing for structure(s) "
                          f"{sorted(set(range(1, ah1.nstruct + 1)) - {s + 1 for s in out})}")
    return out


def _matrices(ah1: Ah1File, keyword: str, nfreq: int | None) -> np.ndarray | None:
    """(nfreq, 6N, 6N) (or (6N, 6N) without frequency index) from per-pair 6x6 records; blocks
    the file does not give are NaN."""
    records = _records(ah1, keyword)
    if not records:
        return None
    n = 6 * ah1.nstruct
    shape = (nfreq, n, n) if nfreq else (n, n)
    out = np.full(shape, np.nan)
    seen = set()
    for record in records:
        limits = (ah1.nstruct, ah1.nstruct) + ((nfreq,) if nfreq else ())
        index = _check_index(ah1, record, keyword, limits)
        if index in seen:
            raise ParseError(ah1.name, record.line, f"one {keyword} record per index", f"a second {record.index}")
        seen.add(index)
        s1, s2 = index[:2]
        block = record.values.reshape(6, 6)
        if nfreq:
            out[index[2], 6 * s1:6 * s1 + 6, 6 * s2:6 * s2 + 6] = block
        else:
            out[6 * s1:6 * s1 + 6, 6 * s2:6 * s2 + 6] = block
    if nfreq:
        for s in range(ah1.nstruct):
            missing = [f + 1 for f in range(nfreq) if (s, s, f) not in seen]
            if missing:
                raise FormatError(f"{ah1.name}: {keyword} of structure {s + 1} missing at frequency index "
                                  f"{missing[0]} (of {nfreq}): a truncated file?")
    return out


def _vectors(ah1: Ah1File, keyword: str, ncomplex: bool) -> np.ndarray | None:
    """(nfreq, ndir, 6N) from FORCERAO (amplitude and phase in degrees) or FARFIELD records."""
    records = _records(ah1, keyword)
    if not records:
        return None
    nfreq, ndir, n = ah1.omega.size, ah1.directions_deg.size, 6 * ah1.nstruct
    out = np.full((nfreq, ndir, n), np.nan, complex if ncomplex else float)
    count = np.zeros((nfreq, ndir, ah1.nstruct), int)
    for record in records:
        s, d, f = _check_index(ah1, record, keyword, (ah1.nstruct, ndir, nfreq))
        if count[f, d, s]:
            raise ParseError(ah1.name, record.line, f"one {keyword} record per structure, direction and frequency",
                             f"a second for {record.index}")
        count[f, d, s] += 1
        v = record.values
        out[f, d, 6 * s:6 * s + 6] = v[:6] * np.exp(1j * np.radians(v[6:12])) if ncomplex else v[:6]
    if not count.all():
        f, d, s = np.argwhere(count == 0)[0]
        raise FormatError(f"{ah1.name}: {keyword} missing for structure {s + 1}, direction {d + 1}, frequency "
                          f"{f + 1}: a truncated file?")
    return out


def _lis_tables(lis: LisFile, ah1: Ah1File, omega: np.ndarray) -> dict[str, np.ndarray]:
    """LIS tables on the AH1 grid: {kind: (nfreq, ndir, 6N) complex}. The listing prints each
    table twice (by period and by direction): both are read and must agree."""
    nfreq, ndir, n = omega.size, ah1.directions_deg.size, 6 * ah1.nstruct
    spacing = np.min(np.diff(omega)) if omega.size > 1 else 1.0
    layouts: dict[tuple, np.ndarray] = {}
    first_line: dict[tuple, int] = {}
    for (structure, kind, layout), rows in lis.tables.items():
        if not 1 <= structure <= ah1.nstruct:
            raise ParseError(lis.name, rows[0][3], f"a structure in 1..{ah1.nstruct}", str(structure))
        table = layouts.setdefault((kind, layout), np.full((nfreq, ndir, n), np.nan, complex))
        first_line.setdefault((kind, layout), rows[0][3])
        s = structure - 1
        for w, beta, values, line in rows:
            f = int(np.argmin(np.abs(omega - w)))
            d = int(np.argmin(np.abs(ah1.directions_deg - beta)))
            # printed with 3 decimals (frequency) and 2 (direction)
            if abs(omega[f] - w) > min(6e-4, 0.4 * spacing) or abs(ah1.directions_deg[d] - beta) > 6e-3:
                raise ParseError(lis.name, line, "a frequency and direction of the .AH1",
                                 f"{w:g} rad/s, {beta:g} deg")
            if np.isfinite(table[f, d, 6 * s]):
                raise ParseError(lis.name, line, "one row per frequency and direction", "a second row")
            table[f, d, 6 * s:6 * s + 6] = values
    out: dict[str, np.ndarray] = {}
    for (kind, layout), table in sorted(layouts.items()):
        if np.isnan(table).any():
            f, d, k = np.argwhere(np.isnan(table))[0]
            raise FormatError(f"{lis.name}: the {kind} tables by {layout} (line {first_line[(kind, layout)]}) miss "
                              f"structure {k // 6 + 1} at {omega[f]:.4g} rad/s, {ah1.directions_deg[d]:g} deg")
        if kind in out:
            scale = np.maximum(np.abs(out[kind]).max(axis=(0, 1), keepdims=True), 1e-300)
            if np.max(np.abs(out[kind] - table) / scale) > 1e-3:
                raise FormatError(f"{lis.name}: the {kind} tables by direction and by period disagree "
                                  f"(line {first_line[(kind, layout)]})")
        else:
            out[kind] = table
    return out


def open_case(path, *, lis: bool | None = None, x_forward: bool = True, rho: float | None = None,
              g: float | None = None, water_depth: float | None = None) -> SourceCase:
    """Read an AQWA case, in AQWA's frame (about each structure's CoG, phases relative to the wave
    at that CoG).

    Parameters
    ----------
    path: the ``.AH1`` file (or the ``.LIS`` next to it, or their folder).
    lis: read the ``.LIS`` of the same name for the Froude–Krylov/diffraction split and the RAOs:
        ``None`` (default) when it exists, ``True`` requires it, ``False`` ignores it.
    x_forward: AQWA's global X axis points to the bow (the only supported case).
    rho, g, water_depth: the file's GENERAL values are used; stated values must agree with them.
    """
    if not x_forward:
        raise FormatError("only AQWA models with global X towards the bow are supported")
    files = case_files(path)
    ah1 = _parse_file(files[".ah1"], parse_ah1)
    if lis is True and ".lis" not in files:
        raise FormatError(f"{files['.ah1']}: no .LIS file of the same name next to it")
    listing = _parse_file(files[".lis"], parse_lis) if ".lis" in files and lis is not False else None
    used = [files[".ah1"]] + ([files[".lis"]] if listing else [])
    notes: list[str] = []
    depth, rho, g = _environment(ah1, listing, files, rho, g, water_depth)
    data, limit_sources = _radiation_data(ah1)
    stiffness, mass, placeholder = _structure_matrices(ah1, data, notes)
    force, drift = _wave_loads(ah1, data)
    if listing:
        data.update(_listing_data(listing, ah1, force, files, notes))
    bodies = _structures(ah1, mass, rho)
    draft = _per_structure(ah1, "DRAFT")
    if ah1.nstruct == 1 and 0 in draft:
        data["draught"] = float(draft[0].values[0])
    data.update(rho=rho, g=g, water_depth=depth)
    name = files[".ah1"].name
    attrs = {
        "restoring_source": f"{name} HYDSTIFFNESS" if stiffness else "none",
        "inertia_matrix_source": (f"{name} MASS" + (" (rotational inertia is a placeholder)" if placeholder else ""))
        if mass else "none",
        "rho_source": f"{name} GENERAL",
        "added_mass_zero_frequency_source": limit_sources["zero"],
        "added_mass_infinite_frequency_source": limit_sources["infinite"],
        "mean_drift_force_source": "AQWA FARFIELD (far field: surge, sway, yaw)" if drift is not None else "none",
    }
    history = [f"read AQWA {ah1.version or ''} {', '.join(p.name for p in used)}; coefficients and forces "
               "about each structure's CoG, phases relative to the wave at the CoG"]
    if ah1.ignored:
        history.append(f"{name}: sections not read: {', '.join(ah1.ignored)}")
    return SourceCase(
        source_code="AQWA", source_version=ah1.version or "unknown", source_files=[dsm.file_record(p) for p in used],
        frame=FRAME, omega=ah1.omega, wave_direction=np.radians(ah1.directions_deg),
        dofs=dsm.dof_labels([b.name for b in bodies] if len(bodies) > 1 else None), bodies=bodies, data=data,
        phase_reference_point=bodies[0].reference_point, phases_at_body_points=True,
        restoring_includes_gravity="true" if stiffness else "unknown", attrs=attrs, notes=history + notes,
        reference_point_name="CoG" if len(bodies) == 1 else "CoG of each structure")


def read(path, **options) -> xr.Dataset:
    """:func:`open_case`, assembled: canonical, about each structure's CoG, phases referred to the
    global origin."""
    return assemble(open_case(path, **options))


def _environment(ah1: Ah1File, listing: LisFile | None, files: dict, rho, g, water_depth) -> tuple:
    """Depth, rho, g of the GENERAL section; stated values and the listing's must agree."""
    general = _per_structure(ah1, "GENERAL", required=False)
    if not general:
        raise FormatError(f"{ah1.name}: no GENERAL section (water depth, density, gravity)")
    depth, rho_file, g_file = general[min(general)].values[:3]
    if not (depth > 0 and rho_file > 0 and g_file > 0):
        raise ParseError(ah1.name, general[min(general)].line, "positive DEPTH RHO G",
                         f"{depth:g} {rho_file:g} {g_file:g}")
    for key, stated, value in (("water_depth", water_depth, depth), ("rho", rho, rho_file), ("g", g, g_file)):
        if stated is not None and not np.isclose(stated, value):
            raise FormatError(f"{ah1.name}: {key} = {value:g} in the GENERAL section contradicts the stated {stated:g}")
    if listing:
        for key, value in (("depth", depth), ("rho", rho_file), ("g", g_file)):
            if key in listing.environment and not np.isclose(listing.environment[key], value, rtol=1e-3):
                raise FormatError(f"{listing.name}: {key} {listing.environment[key]:g} differs from "
                                  f"{value:g} of {files['.ah1'].name}: not the same run?")
    return depth, rho_file, g_file


def _radiation_data(ah1: Ah1File) -> tuple[dict, dict]:
    """A, B per frequency; A(0), A(inf) from the 0.001 and 100 rad/s records where present."""
    n = 6 * ah1.nstruct
    A = _matrices(ah1, "ADDEDMASS", ah1.omega.size)
    B = _matrices(ah1, "DAMPING", ah1.omega.size)
    if A is None or B is None:
        raise FormatError(f"{ah1.name}: ADDEDMASS or DAMPING missing")
    data: dict[str, object] = {"added_mass": A[None], "radiation_damping": B[None]}
    sources = {}
    for which, keyword, w in (("zero", "ADDEDMASS_LF", LOW_FREQUENCY), ("infinite", "ADDEDMASS_HF", HIGH_FREQUENCY)):
        M = _matrices(ah1, keyword, None)
        data[f"added_mass_{which}_frequency"] = (M if M is not None else np.full((n, n), np.nan))[None]
        sources[which] = f"computed at {w:g} rad/s (AQWA {keyword})" if M is not None else "missing"
    return data, sources


def _structure_matrices(ah1: Ah1File, data: dict, notes: list):
    """Restoring and mass, block-diagonal (separate rigid bodies); a placeholder inertia (the mass
    on the rotational diagonal) is flagged."""
    n, nstruct = 6 * ah1.nstruct, ah1.nstruct
    stiffness = _per_structure(ah1, "HYDSTIFFNESS")
    mass = _per_structure(ah1, "MASS")
    for key, records in (("hydrostatic_stiffness", stiffness), ("inertia_matrix", mass)):
        if records:
            # separate rigid bodies: no hydrostatic or inertial coupling between structures
            M = np.zeros((n, n))
            for s in range(nstruct):
                M[6 * s:6 * s + 6, 6 * s:6 * s + 6] = records[s].values.reshape(6, 6) if s in records else np.nan
            data[key] = M
    placeholder = [s + 1 for s, record in mass.items()
                   if np.allclose(np.diag(record.values.reshape(6, 6))[3:], record.values[0], rtol=1e-6)]
    if placeholder:
        message = (f"{ah1.name}: the MASS of structure(s) {placeholder} has the mass on the rotational diagonal "
                   "(I44 = I55 = I66 = m): a placeholder inertia, not the body's; state the inertia before "
                   "using motion RAOs or time-domain models")
        warnings.warn(message, AqwaWarning, stacklevel=4)
        notes.append("warning: " + message)
    return stiffness, mass, placeholder


def _wave_loads(ah1: Ah1File, data: dict):
    """FORCERAO (total excitation) and FARFIELD (far-field drift: surge, sway, yaw only)."""
    n = 6 * ah1.nstruct
    force = _vectors(ah1, "FORCERAO", True)
    if force is not None:
        data["excitation_force"] = force[None]
    drift = _vectors(ah1, "FARFIELD", False)
    if drift is not None:
        # the far-field method gives surge, sway and yaw only: AQWA's zeros elsewhere are not results
        drift[..., [k for k in range(n) if k % 6 not in FAR_FIELD_DOFS]] = np.nan
        data["mean_drift_force_momentum"] = drift[None]
        data["mean_drift_force"] = drift[None]
    return force, drift


def _listing_data(listing: LisFile, ah1: Ah1File, force, files: dict, notes: list) -> dict:
    """The .LIS tables: the FK/diffraction split and the RAOs (deg/m -> rad/m); its total
    excitation must equal FORCERAO."""
    n = 6 * ah1.nstruct
    tables = _lis_tables(listing, ah1, ah1.omega)
    data: dict[str, np.ndarray] = {}
    if "total" in tables and force is not None:
        scale = np.maximum(np.abs(force).max(axis=(0, 1), keepdims=True), 1e-300)
        worst = float(np.max(np.abs(tables["total"] - force) / scale))
        if worst > 1e-2:
            raise FormatError(f"{listing.name}: its FROUDE KRYLOV + DIFFRACTION table differs from FORCERAO of "
                              f"{files['.ah1'].name} by {worst:.1%} of the largest force: not the same run?")
        notes.append(f".LIS total excitation equals FORCERAO to {worst:.1e} of each DOF's largest value")
    for kind in ("Froude_Krylov_force", "diffraction_force"):
        if kind in tables:
            data[kind] = tables[kind][None]
    if "motion_rao" in tables:
        rao = tables["motion_rao"]
        rotational = [k for k in range(n) if k % 6 >= 3]
        rao[..., rotational] *= np.pi / 180.0   # the listing prints deg/m
        data["motion_rao"] = rao[None]
    notes.append(f"{listing.name}: " + ", ".join(k for k in tables if k != "total") + " (3-4 significant digits)")
    return data


def _structures(ah1: Ah1File, mass: dict, rho: float) -> list[SourceBody]:
    """Each structure about its CoG, with its CoB, displaced volume and mass."""
    cog = _per_structure(ah1, "COG", required=True)
    cob = _per_structure(ah1, "COB")
    volume = _per_structure(ah1, "DISPLACEMENT")
    bodies = []
    for s in range(ah1.nstruct):
        v = volume[s].values[0] if s in volume else np.nan
        bodies.append(SourceBody(name=structure_name(s), reference_point=cog[s].values, center_of_gravity=cog[s].values,
                                 center_of_buoyancy=cob[s].values if s in cob else NO_POINT, displacement_volume=v,
                                 mass=mass[s].values[0] if s in mass else rho * v))
    return bodies
