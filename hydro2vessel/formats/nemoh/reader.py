"""Nemoh results (``formats/nemoh.md``).

A Nemoh v2 case folder holds ``Nemoh.cal`` (ρ, g, depth, bodies, DOF definitions with their
rotation points, frequencies, headings), ``Results/RadiationCoefficients.tec``,
``ExcitationForce.tec``, ``FKForce.tec``, ``DiffractionForce.tec`` (Tecplot tables) and
``Mesh/Hydrostatics.dat``, ``Mesh/KH.dat``. Capytaine's Nemoh-format export writes the same
tables into one flat folder without ``Nemoh.cal``, with placeholder header lines, bare DOF names
or ``angle=<rad>`` as zone titles and ω = 0 / ∞ rows; both are read here.

Conventions (like capytaine): mesh axes, z up, x(t) = Re{X exp(-iωt)}; amplitudes and phases
(rad) are read as X = |X| exp(i·phase) and conjugated on conversion. Zone titles are unreliable
(the excitation file's zones may be titled "Diffraction force"): the quantity comes from the file
name, the heading from the number after ``beta =`` (degrees) or ``angle=`` (radians).
"""

from __future__ import annotations

import math
import os
import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import xarray as xr

from ... import dataset as dsm
from ...errors import FormatError, Hydro2VesselError, ParseError
from ..assemble import assemble
from ..case import NO_POINT, SourceBody, SourceCase
from .conventions import FORCE_FILES, RADIATION, ROTATION, TRANSLATION, frame
from .._text import Lines, first_token_is_number, numeric_table, open_text, stream_name, to_float

AXES = ("x", "y", "z")


class NemohWarning(UserWarning):
    """Something in a Nemoh case that the user should know about."""


# ---------------------------------------------------------------------------------------------
# Nemoh.cal
# ---------------------------------------------------------------------------------------------
@dataclass
class Mode:
    """One DOF (or generalised force) definition: type 1 translation/force along ``direction``,
    type 2 rotation/moment about ``direction`` through ``point``."""
    label: str              # Surge ... Yaw
    point: tuple
    line: int


@dataclass
class CalBody:
    name: str
    dofs: list[Mode]
    forces: list[Mode]
    line: int


@dataclass
class CalFile:
    rho: float
    g: float
    depth: float                 # inf for deep water (0 in the file)
    bodies: list[CalBody]
    wave_point: tuple            # XEFF, YEFF: where the incident wave is measured (phase reference)
    omega: np.ndarray            # rad/s
    beta_deg: np.ndarray
    version: str                 # "v2" or "v3"
    name: str


def _mode(values: list[float], reader: Lines, what: str) -> Mode:
    kind = reader.as_int(values[0], f"{what} type (1 translation, 2 rotation)")
    direction = np.asarray(values[1:4], float)
    norm = np.linalg.norm(direction)
    axis = int(np.argmax(np.abs(direction))) if norm > 0 else -1
    if kind not in (TRANSLATION, ROTATION) or norm == 0 or not np.allclose(np.abs(direction) / norm, np.eye(3)[axis]) \
            or direction[axis] < 0:
        raise reader.error(f"{what}: type 1 or 2 along +x, +y or +z", " ".join(f"{v:g}" for v in values[:4]),
                           line=reader.index)
    label = dsm.RIGID_DOFS[axis + (3 if kind == ROTATION else 0)]
    return Mode(label, tuple(values[4:7]) if kind == ROTATION else (np.nan,) * 3, reader.index)


def _section(reader: Lines, title: str) -> None:
    line = reader.next(f"the '--- {title}' line", skip_blank=True)
    if not line.lstrip().startswith("---"):
        raise reader.error(f"the section line '--- {title}'", repr(line.strip()[:60]), line=reader.index)


def _count(reader: Lines, what: str, lo: int = 0) -> int:
    value = reader.as_int(reader.leading_numbers(1, what)[0], what)
    if value < lo:
        raise reader.error(f"{what} >= {lo}", str(value), line=reader.index)
    return value


def parse_cal(stream: TextIO) -> CalFile:
    """``Nemoh.cal``: environment, bodies with their DOFs and generalised forces, load cases."""
    reader = Lines.from_stream(stream)
    _section(reader, "Environment")
    rho = reader.leading_numbers(1, "RHO")[0]
    g = reader.leading_numbers(1, "G")[0]
    depth = reader.leading_numbers(1, "DEPTH (0 = infinite)")[0]
    xeff, yeff = reader.leading_numbers(2, "XEFF YEFF")
    if rho <= 0 or g <= 0 or depth < 0:
        raise reader.error("positive RHO and G and DEPTH >= 0", f"{rho:g} {g:g} {depth:g}")
    _section(reader, "Description of floating bodies")
    nbody = _count(reader, "number of bodies", 1)
    bodies = []
    for b in range(nbody):
        _section(reader, f"Body {b + 1}")
        start = reader.index
        mesh = reader.next("the mesh file name", skip_blank=True).split()
        if not mesh:
            raise reader.error("the mesh file name", "an empty line")
        name = os.path.splitext(re.split(r"[\\/]", mesh[0])[-1])[0] or f"body{b + 1}"
        reader.leading_numbers(2, "number of points and panels")
        dofs = [_mode(reader.leading_numbers(7, "DOF: type, direction (3), point (3)"), reader, "DOF")
                for _ in range(_count(reader, "number of degrees of freedom"))]
        forces = [_mode(reader.leading_numbers(7, "force: type, direction (3), point (3)"), reader, "force")
                  for _ in range(_count(reader, "number of generalised forces"))]
        for _ in range(_count(reader, "number of lines of additional information")):
            reader.next("a line of additional information")
        bodies.append(CalBody(name, dofs, forces, start))
    _section(reader, "Load cases to be solved")
    line_number = reader.index + 1
    tokens = [t for t in reader.next("NW WMIN WMAX", skip_blank=True).split()]
    numbers = []
    for token in tokens:
        try:
            numbers.append(to_float(token))
        except ValueError:
            break
    if len(numbers) >= 4:          # Nemoh v3: frequency type, NW, min, max
        version, freq_type, (nw, wmin, wmax) = "v3", numbers[0], numbers[1:4]
    elif len(numbers) == 3:
        version, freq_type, (nw, wmin, wmax) = "v2", 1, numbers
    else:
        raise ParseError(reader.name, line_number, "NW WMIN WMAX (Nemoh v2) or TYPE NW MIN MAX (v3)",
                         repr(" ".join(tokens)[:60]))
    nw = reader.as_int(nw, "NW", line_number)
    if nw < 1 or not (0 <= wmin <= wmax) or not all(map(math.isfinite, (wmin, wmax))):
        raise ParseError(reader.name, line_number, "NW >= 1 and 0 <= WMIN <= WMAX", f"{nw} {wmin:g} {wmax:g}")
    values = np.linspace(wmin, wmax, nw)
    if freq_type == 1:
        omega = values
    elif freq_type == 2:
        omega = 2 * np.pi * values
    elif freq_type == 3 and wmin > 0:
        omega = 2 * np.pi / values
    else:
        raise ParseError(reader.name, line_number, "frequency type 1 (rad/s), 2 (Hz) or 3 (s, > 0)",
                         f"{freq_type:g}")
    nbeta, bmin, bmax = reader.leading_numbers(3, "NBETA BMIN BMAX (degrees)")
    nbeta = reader.as_int(nbeta, "NBETA")
    if nbeta < 1:
        raise reader.error("NBETA >= 1", str(nbeta))
    return CalFile(rho, g, np.inf if depth == 0 else depth, bodies, (xeff, yeff), np.sort(omega),
                   np.linspace(bmin, bmax, nbeta), version, reader.name)


# ---------------------------------------------------------------------------------------------
# Tecplot tables
# ---------------------------------------------------------------------------------------------
@dataclass
class Zone:
    title: str
    line: int                # 1-based line of the title
    rows: np.ndarray         # (nrow, ncol), may hold inf/nan (checked by the caller)
    lines: np.ndarray        # 1-based line of each row


@dataclass
class TecFile:
    variables: list[str] | None
    zones: list[Zone]
    name: str


def _row(reader: Lines, line: str, number: int, ncols: int) -> list[float]:
    tokens = line.split()
    if len(tokens) != ncols:
        raise ParseError(reader.name, number, f"{ncols} numbers on a data row", f"{len(tokens)} fields")
    try:
        return [to_float(t) for t in tokens]
    except ValueError:
        bad = next(t for t in tokens if not first_token_is_number(t))
        raise ParseError(reader.name, number, "a number", repr(bad)) from None


def parse_tec(stream: TextIO) -> TecFile:
    """A Nemoh Tecplot file: header lines, then zones (a title line followed by data rows).

    The column count comes from the quoted names of the ``VARIABLES`` header when there is one,
    else from the first data row; every row must have it. A zone title that states ``I=n``
    must be followed by n rows.
    """
    reader = Lines.from_stream(stream)
    lines = reader.lines
    kinds = [None if not line.strip() else first_token_is_number(line) for line in lines]
    numeric = [k for k, kind in enumerate(kinds) if kind]
    if not numeric:
        raise ParseError(reader.name, len(lines) or 1, "data rows", "none")
    text_before = [k for k in range(numeric[0]) if kinds[k] is False]
    if not text_before:
        raise ParseError(reader.name, numeric[0] + 1, "a header and a zone title before the data", "a data row")
    header = [lines[k] for k in text_before[:-1]]
    variables = re.findall(r'"([^"]*)"', "\n".join(header)) if any("VARIABLES" in h.upper() for h in header) else None
    ncols = len(variables) if variables else len(lines[numeric[0]].split())
    zones: list[Zone] = []
    title, title_line, rows, row_lines = None, None, [], []

    def close():
        if title is None:
            return
        if not rows:
            raise ParseError(reader.name, title_line, "data rows after the zone title", "none")
        count = re.search(r"\bI\s*=\s*(\d+)", title)
        if count and int(count.group(1)) != len(rows):
            raise ParseError(reader.name, row_lines[-1], f"{count.group(1)} rows in the zone ({title.strip()[:40]!r})",
                             f"{len(rows)} rows")
        zones.append(Zone(title.strip(), title_line, np.array(rows, float), np.array(row_lines)))

    for k in range(text_before[-1], len(lines)):
        if kinds[k] is None:
            continue
        if kinds[k]:
            rows.append(_row(reader, lines[k], k + 1, ncols))
            row_lines.append(k + 1)
        else:
            close()
            title, title_line, rows, row_lines = lines[k], k + 1, [], []
    close()
    return TecFile(variables, zones, reader.name)


# ---------------------------------------------------------------------------------------------
# Hydrostatics.dat and KH.dat
# ---------------------------------------------------------------------------------------------
_NUMBER = r"([-+]?(?:\d+\.?\d*|\.\d+)(?:[EeDd][-+]?\d+)?)"


@dataclass
class Hydrostatics:
    cb: tuple
    cg: tuple
    volume: float
    waterplane_area: float | None


def parse_hydrostatics(stream: TextIO) -> Hydrostatics:
    """``Hydrostatics.dat``: three ``XF = .. - XG = ..`` lines (x, y, z by position: capytaine
    labels all three XF), ``Displacement = ..`` and optionally ``Waterplane area = ..``."""
    reader = Lines.from_stream(stream)
    cb, cg = [], []
    for axis in AXES:
        line = reader.next(f"the {axis.upper()}F = .. - {axis.upper()}G = .. line", skip_blank=True)
        values = re.findall(r"=\s*" + _NUMBER, line)
        if len(values) != 2:
            raise reader.error(f"'{axis.upper()}F = number - {axis.upper()}G = number'", repr(line.strip()[:60]))
        cb.append(to_float(values[0]))
        cg.append(to_float(values[1]))
    volume = area = None
    while not reader.at_end():
        line = reader.next()
        match = re.search(r"^\s*([A-Za-z][A-Za-z ]*?)\s*=\s*" + _NUMBER + r"\s*$", line)
        if not match:
            raise reader.error("'Displacement = number' or 'Waterplane area = number'", repr(line.strip()[:60]))
        key = match.group(1).lower()
        if key.startswith("displacement"):
            volume = to_float(match.group(2))
        elif key.startswith("waterplane"):
            area = to_float(match.group(2))
    if volume is None or not math.isfinite(volume) or volume < 0:
        raise reader.error("a 'Displacement = number' line (m3)", "none" if volume is None else repr(volume))
    return Hydrostatics(tuple(cb), tuple(cg), volume, area)


def parse_kh(stream: TextIO) -> np.ndarray:
    """``KH.dat``: the 6x6 dimensional hydrostatic stiffness (six rows of six numbers)."""
    lines = stream.read().splitlines()
    name = stream_name(stream)
    table, numbers = numeric_table(lines, 0, 6, name, what="a row of the 6x6 stiffness matrix")
    if table.shape[0] != 6:
        raise ParseError(name, int(numbers[-1]) + 1 if len(numbers) else 1, "6 rows of 6 numbers",
                         f"{table.shape[0]} rows")
    return table


# ---------------------------------------------------------------------------------------------
# the files of a case
# ---------------------------------------------------------------------------------------------
def _find(folder: Path, name: str) -> Path | None:
    if not folder.is_dir():
        return None
    lower = name.lower()
    return next((p for p in sorted(folder.iterdir()) if p.name.lower() == lower and p.is_file()), None)


def case_files(path) -> dict[str, Path]:
    """The files of the Nemoh case ``path`` names (its folder, ``Nemoh.cal`` or any result file)."""
    path = Path(path)
    if not path.exists():
        raise FormatError(f"{path}: no such file or folder")
    root = path if path.is_dir() else path.parent
    if path.is_file() and root.name.lower() in ("results", "mesh") and _find(root.parent, "Nemoh.cal"):
        root = root.parent
    results = root / "Results" if (root / "Results").is_dir() else root
    results = next((p for p in root.iterdir() if p.is_dir() and p.name.lower() == "results"), results)
    mesh = next((p for p in root.iterdir() if p.is_dir() and p.name.lower() == "mesh"), root)
    files = {}
    if cal := _find(root, "Nemoh.cal"):
        files["cal"] = cal
    for name in (RADIATION, *FORCE_FILES):
        if found := _find(results, name):
            files[name] = found
    for key in ("Hydrostatics.dat", "KH.dat"):
        if found := _find(mesh, key):
            files[key] = found
    multi = sorted(p for p in mesh.iterdir() if re.fullmatch(r"(hydrostatics|kh)_\d+\.dat", p.name.lower()))
    for p in multi:
        files[p.name] = p
    if RADIATION not in files and "ExcitationForce.tec" not in files:
        raise FormatError(f"{path}: no Nemoh results ({RADIATION} or ExcitationForce.tec) in {results}")
    return files


def can_read(path) -> bool:
    """True for a Nemoh case folder, its ``Nemoh.cal`` or one of its result ``.tec`` files."""
    path = Path(path)
    try:
        if path.is_file() and path.name.lower() not in {n.lower() for n in (RADIATION, *FORCE_FILES, "nemoh.cal")}:
            return False
        case_files(path)
        return True
    except (OSError, Hydro2VesselError):
        return False


def _parse_file(path: Path, parser):
    with open_text(path) as handle:
        return parser(handle)


# ---------------------------------------------------------------------------------------------
# assembling a case
# ---------------------------------------------------------------------------------------------
def _zone_dof(zone: Zone, k: int, dofs: list[str], per_body: list[int], name: str) -> int:
    """Index of the radiating DOF of zone ``k``: from 'body b in DoF d', a bare DOF name, or order."""
    if m := re.search(r"body\s+(\d+)\s+in\s+DoF\s+(\d+)", zone.title, re.IGNORECASE):
        body, dof = int(m.group(1)), int(m.group(2))
        if not (1 <= body <= len(per_body) and 1 <= dof <= per_body[body - 1]):
            raise ParseError(name, zone.line, "a body and DoF of the case", zone.title)
        return sum(per_body[:body - 1]) + dof - 1
    if zone.title in dofs:
        return dofs.index(zone.title)
    return k


def _heading(zone: Zone, name: str) -> float:
    """Heading (degrees) of an excitation zone: 'beta = <deg>' (Nemoh) or 'angle=<rad>' (capytaine)."""
    if m := re.search(r"beta\s*=\s*" + _NUMBER, zone.title, re.IGNORECASE):
        return to_float(m.group(1))
    if m := re.search(r"angle\s*=\s*" + _NUMBER, zone.title, re.IGNORECASE):
        return math.degrees(to_float(m.group(1)))
    raise ParseError(name, zone.line, "a heading in the zone title ('beta = <deg>' or 'angle=<rad>')",
                     repr(zone.title[:60]))


def _omega_column(tec: TecFile, zone: Zone) -> np.ndarray:
    w = zone.rows[:, 0]
    bad = np.isnan(w) | (w < 0)
    if bad.any():
        row = int(np.nonzero(bad)[0][0])
        raise ParseError(tec.name, int(zone.lines[row]), "a frequency >= 0 (rad/s) in the first column", repr(w[row]))
    if np.any(np.diff(w) <= 0):
        row = int(np.nonzero(np.diff(w) <= 0)[0][0]) + 1
        raise ParseError(tec.name, int(zone.lines[row]), "increasing frequencies", repr(w[row]))
    return w


def _check_same_grid(tec: TecFile, zone: Zone, w: np.ndarray, grid: np.ndarray, reference: str, rtol=1e-6):
    if w.shape != grid.shape or not np.allclose(w, grid, rtol=rtol, atol=0):
        row = 0 if w.shape != grid.shape else int(np.nonzero(~np.isclose(w, grid, rtol=rtol, atol=0))[0][0])
        row = min(row, len(zone.lines) - 1)
        raise ParseError(tec.name, int(zone.lines[row]), f"the frequencies of {reference} ({grid.size} values)",
                         f"{w.size} values, {w[row]:.7g} rad/s at this row")


def _finite_rows(tec: TecFile, zone: Zone, values: np.ndarray, keep: np.ndarray, what: str) -> None:
    bad = ~np.isfinite(values) & keep[:, None]
    if bad.any():
        row = int(np.nonzero(bad.any(axis=1))[0][0])
        raise ParseError(tec.name, int(zone.lines[row]), f"finite {what}", "inf or nan")


def _radiation(tec: TecFile, forces: list[str], dofs: list[str], per_body: list[int]):
    n_force, n_dof = len(forces), len(dofs)
    if tec.zones[0].rows.shape[1] != 1 + 2 * n_force:
        raise ParseError(tec.name, int(tec.zones[0].lines[0]), f"{1 + 2 * n_force} columns (omega, then A and B "
                         f"for {n_force} forces)", f"{tec.zones[0].rows.shape[1]}")
    if len(tec.zones) != n_dof:
        raise ParseError(tec.name, tec.zones[-1].line, f"{n_dof} zones (one per radiating DOF)",
                         f"{len(tec.zones)} zones")
    grid = _omega_column(tec, tec.zones[0])
    A = np.full((grid.size, n_force, n_dof), np.nan)
    B = A.copy()
    seen = set()
    for k, zone in enumerate(tec.zones):
        j = _zone_dof(zone, k, dofs, per_body, tec.name)
        if j in seen:
            raise ParseError(tec.name, zone.line, "one zone per radiating DOF", f"a second zone for {dofs[j]}")
        seen.add(j)
        w = _omega_column(tec, zone)
        _check_same_grid(tec, zone, w, grid, "the first zone")
        limit = (w == 0) | np.isinf(w)
        _finite_rows(tec, zone, zone.rows[:, 1::2], np.ones(w.size, bool), "added mass")
        _finite_rows(tec, zone, zone.rows[:, 2::2], ~limit, "damping")
        A[:, :, j] = zone.rows[:, 1::2]
        B[:, :, j] = zone.rows[:, 2::2]
    return grid, A, B


def _excitation(tec: TecFile, forces: list[str]):
    n_force = len(forces)
    zone0 = tec.zones[0]
    if zone0.rows.shape[1] != 1 + 2 * n_force:
        raise ParseError(tec.name, int(zone0.lines[0]), f"{1 + 2 * n_force} columns (omega, then |F| and phase "
                         f"for {n_force} forces)", f"{zone0.rows.shape[1]}")
    grid = _omega_column(tec, zone0)
    headings: list[float] = []
    blocks: list[np.ndarray] = []
    for zone in tec.zones:
        beta = _heading(zone, tec.name)
        if any(abs(beta - b) < 1e-6 for b in headings):
            raise ParseError(tec.name, zone.line, "one zone per heading", f"a second zone for {beta:g} deg")
        w = _omega_column(tec, zone)
        _check_same_grid(tec, zone, w, grid, "the first zone")
        limit = (w == 0) | np.isinf(w)
        _finite_rows(tec, zone, zone.rows[:, 1:], ~limit, "force amplitudes and phases")
        headings.append(beta)
        blocks.append(zone.rows[:, 1::2] * np.exp(1j * zone.rows[:, 2::2]))
    return grid, np.asarray(headings), np.stack(blocks, axis=1)   # (omega, beta, force)


def _points(modes: list[Mode], cal_name: str) -> np.ndarray | None:
    points = {m.point for m in modes if m.label in dsm.RIGID_DOFS[3:]}
    if len(points) > 1:
        line = next(m.line for m in modes if m.label in dsm.RIGID_DOFS[3:] and m.point != next(iter(points)))
        raise ParseError(cal_name, line, "one rotation point for all rotations and moments of a body",
                         f"points {sorted(points)}")
    return np.asarray(points.pop(), float) if points else None


@dataclass
class _Layout:
    """Bodies, DOFs and generalised forces of a case, and where each goes in the canonical order."""
    names: list[str]
    dofs: list[str]            # canonical order
    dof_labels: list[str]      # radiating DOFs, in the files' order
    force_labels: list[str]    # influenced DOFs (generalised forces), in the files' order
    per_body: list[int]        # DOFs per body
    points: list               # rotation point of each body (mesh coordinates)
    source_code: str
    version: str

    @property
    def dof_index(self) -> list[int]:
        return [self.dofs.index(label) for label in self.dof_labels]

    @property
    def force_index(self) -> list[int]:
        return [self.dofs.index(label) for label in self.force_labels]


def open_case(path, *, rho: float | None = None, g: float | None = None, water_depth: float | None = None,
              rotation_center=None, mesh_axes: str = "x-forward", co_in_source=(0.0, 0.0, 0.0)) -> SourceCase:
    """Read a Nemoh case (or capytaine's Nemoh-format export), in Nemoh's frame.

    Parameters
    ----------
    path: the case folder, its ``Nemoh.cal`` or one of its result ``.tec`` files.
    rho, g, water_depth: needed when there is no ``Nemoh.cal`` (capytaine's export); when given
        with a ``Nemoh.cal`` they must agree with it. Depth in m, ``inf`` for deep water.
    rotation_center: x, y, z (m, mesh coordinates) of the rotation point when there is no
        ``Nemoh.cal``; default the mesh origin, with a warning.
    mesh_axes: ``"x-forward"`` (mesh x to the bow, y to port, z up; default) or ``"x-aft"``.
    co_in_source: position of CO in mesh coordinates (m).
    """
    convention = frame(mesh_axes)
    files = case_files(path)
    notes: list[str] = []
    cal = _parse_file(files["cal"], parse_cal) if "cal" in files else None
    rho_value, g_value, depth = _environment(path, files, cal, rho, g, water_depth)
    tecs = {name: _parse_file(files[name], parse_tec) for name in (RADIATION, *FORCE_FILES) if name in files}
    layout = _layout_of_cal(cal) if cal is not None else _layout_of_export(path, files, tecs, rotation_center, notes)
    if cal is not None and rotation_center is not None and not np.allclose(layout.points,
                                                                            np.asarray(rotation_center, float)):
        raise FormatError(f"{files['cal']}: the rotation points {np.array(layout.points).tolist()} contradict the "
                          f"stated rotation_center {tuple(rotation_center)}")
    data, limits, grid = _radiation_data(tecs, layout)
    forces, headings, grid = _force_data(tecs, layout, grid)
    data.update(forces)
    omega, headings = _case_grid(path, files, cal, grid, headings)
    hydro, stiffness = _hydrostatics(files, layout, notes)
    if stiffness is not None:
        data["hydrostatic_stiffness"] = stiffness
    data.update(rho=rho_value, g=g_value, water_depth=depth)
    bodies = [SourceBody(name=name, reference_point=point,
                         center_of_gravity=h.cg if h else NO_POINT, center_of_buoyancy=h.cb if h else NO_POINT,
                         displacement_volume=h.volume if h else np.nan, mass=rho_value * (h.volume if h else np.nan))
              for name, point, h in zip(layout.names, layout.points, hydro)]
    attrs = {"restoring_source": files["KH.dat"].name if stiffness is not None else "none",
             "inertia_matrix_source": "none (Nemoh gives no mass matrix; mass = rho * displacement)",
             "rho_source": "Nemoh.cal" if cal else "user"}
    return SourceCase(
        source_code=layout.source_code, source_version=layout.version,
        source_files=[dsm.file_record(p) for p in files.values()], frame=convention, co_in_source=co_in_source,
        omega=omega, wave_direction=np.radians(headings), dofs=layout.dofs, bodies=bodies, data=data,
        phase_reference_point=np.array([*cal.wave_point, 0.0]) if cal else np.zeros(3),
        hull_origin_definition="source global origin (mesh origin, in the still waterline)",
        restoring_includes_gravity="true" if stiffness is not None and all(h for h in hydro) else "unknown",
        attrs=attrs, notes=[f"read {layout.source_code} {layout.version} case: "
                            + ", ".join(p.name for p in files.values())] + notes,
        reference_point_name="rotation point (Nemoh.cal)" if cal else "rotation_center")


def read(path, **options) -> xr.Dataset:
    """:func:`open_case`, assembled: the canonical dataset about the rotation points."""
    return assemble(open_case(path, **options))


def _environment(path, files: dict, cal: CalFile | None, rho, g, water_depth) -> tuple[float, float, float]:
    """rho, g and the depth: Nemoh.cal's (stated values must agree), else the stated ones."""
    def constant(key, given, from_cal, what):
        if from_cal is None:
            if given is None:
                raise FormatError(f"{path}: no Nemoh.cal, so {key} ({what}) is not known: state it (reader "
                                  f"option {key}, on the command line -O {key}=VALUE)")
            return float(given)
        if given is not None and not np.isclose(float(given), from_cal):
            raise FormatError(f"{files['cal']}: {key} = {from_cal:g} contradicts the stated {given:g}")
        return from_cal

    rho_value = constant("rho", rho, cal.rho if cal else None, "kg/m3")
    g_value = constant("g", g, cal.g if cal else None, "m/s2")
    depth = constant("water_depth", water_depth, cal.depth if cal else None, "m, inf for deep water")
    if depth <= 0 or rho_value <= 0 or g_value <= 0:
        raise FormatError(f"{path}: rho, g and water_depth must be positive (inf for deep water)")
    return rho_value, g_value, depth


def _layout_of_cal(cal: CalFile) -> _Layout:
    """DOFs and generalised forces, body by body, from Nemoh.cal."""
    names = [b.name for b in cal.bodies]
    if len(set(names)) < len(names):
        names = [f"{n}{k + 1}" for k, n in enumerate(names)]
    multi = len(names) > 1
    dof_labels: list[str] = []
    force_labels: list[str] = []
    per_body: list[Any] = []
    points: list[Any] = []
    for name, body in zip(names, cal.bodies):
        prefix = f"{name}{dsm.BODY_SEPARATOR}" if multi else ""
        for modes, out in ((body.dofs, dof_labels), (body.forces, force_labels)):
            labels = [prefix + m.label for m in modes]
            if len(set(labels)) < len(labels):
                raise ParseError(cal.name, body.line, "each rigid mode defined once per body", repr(labels))
            out.extend(labels)
        per_body.append(len(body.dofs))
        point = _points(body.dofs + body.forces, cal.name)
        points.append(point if point is not None else np.zeros(3))
    return _Layout(names, _canonical_order(dof_labels + force_labels), dof_labels, force_labels, per_body, points,
                   "Nemoh", cal.version)


def _layout_of_export(path, files: dict, tecs: dict, rotation_center, notes: list) -> _Layout:
    """capytaine's export: zone titles are the DOF names, one body, the same DOFs and forces."""
    zones = tecs[RADIATION].zones if RADIATION in tecs else []
    dof_labels = [z.title for z in zones] or list(dsm.RIGID_DOFS)
    if not all(label in dsm.RIGID_DOFS for label in dof_labels) or len(set(dof_labels)) < len(dof_labels):
        raise ParseError(str(files.get(RADIATION, path)), zones[0].line if zones else None,
                         "zone titles naming the DOFs (Surge ... Yaw)", repr(dof_labels))
    if rotation_center is None:
        if any(label in dsm.RIGID_DOFS[3:] for label in dof_labels):
            warnings.warn(f"{path}: no Nemoh.cal: rotations and moments taken about the mesh origin; state "
                          "rotation_center=x,y,z if they are not", NemohWarning, stacklevel=4)
        rotation_center = (0.0, 0.0, 0.0)
        notes.append("no Nemoh.cal: rotation point assumed at the mesh origin")
    return _Layout(["body"], _canonical_order(dof_labels), dof_labels, list(dof_labels), [len(dof_labels)],
                   [np.asarray(rotation_center, float)], "capytaine (Nemoh format)", "unknown")


def _canonical_order(labels: list[str]) -> list[str]:
    return [d.label for d in sorted(dsm.dof_info(dict.fromkeys(labels)), key=lambda d: (d.body_index, d.rigid))]


def _radiation_data(tecs: dict, layout: _Layout):
    """A, B at the finite frequencies and the omega = 0 / inf rows, on the canonical DOFs."""
    data: dict[str, object] = {}
    limits = {"zero": False, "infinite": False}
    if RADIATION not in tecs:
        return data, limits, None
    n = len(layout.dofs)
    w, A, B = _radiation(tecs[RADIATION], layout.force_labels, layout.dof_labels, layout.per_body)
    finite = (w > 0) & np.isfinite(w)
    full_A = np.full((w.size, n, n), np.nan)
    full_B = full_A.copy()
    where = np.ix_(np.arange(w.size), np.asarray(layout.force_index), np.asarray(layout.dof_index))
    full_A[where] = A
    full_B[where] = B
    data["added_mass"] = full_A[finite][None]
    data["radiation_damping"] = full_B[finite][None]
    for which, mask in (("zero", w == 0), ("infinite", np.isinf(w))):
        limits[which] = bool(mask.any())
        data[f"added_mass_{which}_frequency"] = full_A[mask] if mask.any() else np.full((1, n, n), np.nan)
    return data, limits, w


def _force_data(tecs: dict, layout: _Layout, grid):
    """The excitation tables on the canonical DOFs, checked against each other's grids."""
    data, headings = {}, None
    n = len(layout.dofs)
    for fname, var in FORCE_FILES.items():
        if fname not in tecs:
            continue
        tec = tecs[fname]
        w, beta, X = _excitation(tec, layout.force_labels)
        if grid is None:
            grid = w
        else:
            _check_same_grid(tec, tec.zones[0], w, grid, RADIATION, rtol=1e-5)
        order = np.argsort(beta)
        if headings is None:
            headings = beta[order]
        elif beta.size != headings.size or not np.allclose(beta[order], headings, atol=1e-4):
            raise ParseError(tec.name, tec.zones[0].line, f"the headings {headings.tolist()} deg of the other files",
                             f"{np.sort(beta).tolist()}")
        full = np.full((w.size, beta.size, n), np.nan, complex)
        full[:, :, layout.force_index] = X[:, order]
        data[var] = full[(w > 0) & np.isfinite(w)][None]
    return data, headings, grid


def _case_grid(path, files: dict, cal: CalFile | None, grid, headings):
    """The positive finite frequencies of the tables (checked against Nemoh.cal) and the headings."""
    if grid is None:
        raise FormatError(f"{path}: no Nemoh result tables")
    omega = grid[(grid > 0) & np.isfinite(grid)]
    if omega.size == 0:
        raise FormatError(f"{path}: no positive, finite frequency in the result tables")
    if cal is not None:
        expected = cal.omega[cal.omega > 0]
        if expected.size != omega.size or not np.allclose(expected, omega, rtol=1e-5):
            raise FormatError(f"{files[RADIATION if RADIATION in files else 'ExcitationForce.tec']}: the frequencies "
                              f"do not match the {cal.omega.size} of Nemoh.cal ({cal.omega[0]:g}..{cal.omega[-1]:g} rad/s)")
        if headings is not None and (headings.size != cal.beta_deg.size or
                                     not np.allclose(headings, np.sort(cal.beta_deg), atol=1e-3)):
            raise FormatError(f"{path}: the headings {headings.tolist()} deg of the tables do not match "
                              f"Nemoh.cal ({cal.beta_deg.tolist()})")
    if headings is None:
        headings = np.sort(cal.beta_deg) if cal is not None else np.zeros(1)
    return omega, headings


def _hydrostatics(files: dict, layout: _Layout, notes: list):
    """Each body's Hydrostatics.dat (or None) and the restoring of KH.dat (one body) on the DOFs."""
    bodies = len(layout.names)
    hydro = []
    for b in range(bodies):
        candidates = ["Hydrostatics.dat"] if bodies == 1 else [f"Hydrostatics_{b}.dat", f"Hydrostatics_{b + 1}.dat"]
        found = next((files[c] for c in files if c.lower() in [x.lower() for x in candidates]), None)
        hydro.append(_parse_file(found, parse_hydrostatics) if found else None)
    C = None
    if bodies == 1 and "KH.dat" in files:
        block = _parse_file(files["KH.dat"], parse_kh)
        n = len(layout.dofs)
        C = np.full((n, n), np.nan)
        rigid = [dsm.dof_info([label])[0].rigid for label in layout.dofs]
        C[np.ix_(range(n), range(n))] = block[np.ix_(np.asarray(rigid), np.asarray(rigid))]
    elif bodies > 1 and any(k.lower().startswith("kh_") for k in files):
        notes.append("multi-body KH_k.dat files not read (their numbering is unverified)")
    return hydro, C
