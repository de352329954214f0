"""MSS's ``vessel`` MAT-files (``<name>.mat``, ``formats/mss.md`` §2) and their ``vesselABC``
companions (``<name>ABC.mat``, §3) back to a canonical vessel dataset.

The values are in MSS's frame, which is the canonical one, about CO. The reader undoes MSS's
layout: A(0) and A(inf) leave their omega = 0 and 10 rad/s slots (WAMIT-style files), the RAO and
drift cells give up their unused speed slots, ``main.CG``/``main.CB`` turn from heights above the
keel into z (down from the waterline), the drift cells surge, sway, yaw go back to their DOFs.
A VERES-style file has no A(inf); the ``vesselABC`` next to it gives MSS's ``MA`` instead.

MSS's own importers have known defects (``formats/mss.md`` §5). ``undo_mss_defects="auto"``
finds the two that the numbers show and undoes them: the WAMIT drift at 190..350 deg copied from
10..170 deg without reversing the heading order (defect 1), the VERES yaw drift not negated when
mirrored (defect 2). The VERES RAOs and drift left at the VERES motion reference point (defect 3)
cannot be seen in the file: ``rao_reference_point`` says where they are. Defect 5 (rotational
motion RAOs times ULEN) is invisible at ULEN = 1 and cannot be undone without it.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ... import dataset as dsm
from ... import transforms
from ...dataset import DIRECTION, INFLUENCED, OMEGA, RADIATING, SPEED
from ...errors import FormatError, ParseError
from ..assemble import assemble
from ..case import NO_POINT, SourceBody, SourceCase
from .conventions import DRIFT_DOFS, FRAME, INFINITY_PLACEHOLDER, MSS_HEADINGS, z_of_height_above_keel

PARITY = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])   # mirror image of a DOF (x-z plane)


def load(path, variable: str):
    """One variable of a MAT-file as nested dicts and arrays (MATLAB shapes kept, doubles)."""
    import scipy.io

    try:
        data = scipy.io.loadmat(os.fspath(path), mat_dtype=True, squeeze_me=False, struct_as_record=True)
    except Exception as exc:  # noqa: BLE001 - scipy's decoder raises zlib.error, struct.error, ... for a damaged file
        raise ParseError(path, None, "a MATLAB MAT-file (v5/v7)", f"{type(exc).__name__}: {exc}") from None
    if variable not in data:
        raise ParseError(path, None, f"a variable {variable!r} (MSS writes it)",
                         f"variables {sorted(k for k in data if not k.startswith('__'))}")
    return _plain(data[variable])


def _plain(value):
    """MATLAB structs -> dicts, 1x1 numbers -> floats, char arrays -> str, cells -> object arrays."""
    if isinstance(value, np.ndarray) and value.dtype.names:
        return {name: _plain(value[name][0, 0]) for name in value.dtype.names}
    if isinstance(value, np.ndarray) and value.dtype == object:
        out = np.empty(value.shape, dtype=object)
        for index in np.ndindex(value.shape):
            out[index] = _plain(value[index])
        return out
    if isinstance(value, np.ndarray) and value.dtype.kind == "U":
        return "".join(value.ravel().tolist())
    if isinstance(value, np.ndarray) and value.size == 1 and value.dtype.kind in "fiub":
        return float(value.ravel()[0])
    return value


def can_read(path) -> bool:
    """True for a MAT-file holding an MSS ``vessel`` structure."""
    path = Path(path)
    if not path.is_file() or path.suffix.lower() != ".mat":
        return False
    try:
        import scipy.io

        return any(name == "vessel" for name, _, _ in scipy.io.whosmat(os.fspath(path)))
    except (ValueError, TypeError, OSError, NotImplementedError):
        return False


def abc_path(path) -> Path | None:
    """MSS's name for the vesselABC file of ``path``: ``<name>ABC.mat`` next to it, if it exists."""
    path = Path(path)
    candidate = path.with_name(path.stem + "ABC" + path.suffix)
    return candidate if candidate.is_file() else None


def case_files(path) -> list[Path]:
    abc = abc_path(path)
    return [Path(path)] + ([abc] if abc else [])


def open_case(path, *, abc="auto", rao_reference_point=None, undo_mss_defects="auto",
              water_depth: float = np.inf) -> SourceCase:
    """Read an MSS ``vessel`` MAT-file (MSS's frame, about CO).

    Parameters
    ----------
    path: the ``<name>.mat`` file.
    abc: the ``vesselABC`` file whose ``MA`` gives A(inf) to a VERES-style file; ``"auto"``
        (default) takes ``<name>ABC.mat`` next to it when it exists, ``None`` none.
    rao_reference_point: where the file's RAOs and drift are about, m from CO in canonical axes
        (MSS's veres2vessel leaves them at the VERES motion reference point, defect 3); default CO.
    undo_mss_defects: ``"auto"`` undoes MSS's drift-mirroring defects 1 and 2 where the numbers
        show them; ``False`` keeps the file's values.
    water_depth: m; MSS's files do not say it (default deep water, recorded).
    """
    path = Path(path)
    if not path.is_file():
        raise FormatError(f"{path}: no such file")
    vessel = load(path, "vessel")
    notes = [f"read MSS vessel structure {path.name}"]
    files = [path]
    if undo_mss_defects not in ("auto", False):
        raise FormatError(f"undo_mss_defects must be 'auto' or False, not {undo_mss_defects!r}")
    grid = _grid(vessel, path)
    data = _matrices(vessel, grid, path, notes)
    main = vessel.get("main")
    if not isinstance(main, dict):
        raise ParseError(path, None, "vessel.main, a structure (name, Lpp, B, T, m, CG, ...)",
                         "no such field" if main is None else type(main).__name__)
    body, particulars = _main(main, path)
    particulars["water_depth"] = float(water_depth)
    if not np.isfinite(water_depth):
        notes.append("water depth: not in MSS's files; deep water assumed")
    waves = _waves(vessel, grid, path, notes, undo_mss_defects)
    if rao_reference_point is not None:
        waves = _moved_to_co(waves, grid, np.asarray(rao_reference_point, float), particulars, notes)
    data.update(waves)
    abc_file = abc_path(path) if abc == "auto" else (Path(abc) if abc is not None else None)
    if abc_file is not None and not np.isfinite(data["added_mass_infinite_frequency"]).any():
        record = read_abc(abc_file)
        data["added_mass_infinite_frequency"] = record["MA"][None]
        notes.append(f"A(inf) from {abc_file.name}: vesselABC.MA (the A(inf) of MSS's fluid-memory models)")
        files.append(abc_file)
    data.update(particulars)
    style = "veres" if _cells(vessel.get("driftfrc", {}).get("amp")) == 6 or "roll" in vessel else "wamit"
    if "roll" in vessel:
        notes.append("vessel.roll not read: MSS's layout does not say which heading block it holds")
    attrs = {"mss_style": style, "restoring_source": f"{path.name} vessel.C", "inertia_matrix_source": f"{path.name} vessel.MRB",
             **({"vessel_name": str(main["name"])} if "name" in main else {}),
             **{f"mss_{k}": float(main[k]) for k in ("GM_T", "GM_L", "C_B", "k44", "k55", "k66") if k in main}}
    if len(files) > 1:
        attrs["added_mass_infinite_frequency_source"] = f"estimated (vesselABC.MA of {files[1].name})"
    return SourceCase(
        source_code=f"MSS vessel file ({'veres2vessel' if style == 'veres' else 'wamit2vessel'} layout)",
        source_version="unknown", source_files=[dsm.file_record(p) for p in files], frame=FRAME,
        omega=grid["omega"], wave_direction=grid["headings"], forward_speed=grid["speeds"], dofs=list(dsm.RIGID_DOFS),
        bodies=[body], data=data, hull_origin_definition=dsm.HULL_ORIGIN_CO, restoring_includes_gravity="true",
        attrs=attrs, notes=notes, reference_point_name="CO")


def read(path, **options) -> xr.Dataset:
    """:func:`open_case`, assembled: the canonical dataset at CO."""
    return assemble(open_case(path, **options))


# ---------------------------------------------------------------------------------------------
# the vessel structure
# ---------------------------------------------------------------------------------------------
def _array(vessel: dict, key: str, path, what: str, field: str = "vessel") -> np.ndarray:
    """``field.key`` (a struct of the file, default ``vessel``) as finite doubles, else a ParseError."""
    if key not in vessel:
        raise ParseError(path, None, f"{field}.{key} ({what})", "no such field")
    try:
        value = np.asarray(vessel[key], float)
    except (TypeError, ValueError):
        raise ParseError(path, None, f"numbers in {field}.{key} ({what})", f"{type(vessel[key]).__name__}") from None
    if not np.isfinite(value).all():
        raise ParseError(path, None, f"finite numbers in {field}.{key} ({what})", "NaN or inf")
    return value


def _blocks(vessel: dict, key: str, path, what: str) -> np.ndarray:
    """A 6 x 6 matrix or a 6 x 6 x N stack (MSS's C and Bv per frequency slot) as 6 x 6 x N."""
    value = _array(vessel, key, path, what)
    if value.size == 0 or value.size % 36 or value.shape[:2] != (6, 6):
        raise ParseError(path, None, f"vessel.{key} ({what}) of size 6 x 6 (x N)", f"size {value.shape}")
    return value.reshape(6, 6, -1)


def _struct(vessel: dict, key: str, path) -> dict | None:
    """The RAO structure ``vessel.<key>`` (fields w, amp and, but for drift, phase), or None."""
    if key not in vessel:
        return None
    struct = vessel[key]
    if not isinstance(struct, dict) or "w" not in struct or "amp" not in struct:
        raise ParseError(path, None, f"vessel.{key} a structure with fields w, amp, phase",
                         type(struct).__name__ if not isinstance(struct, dict) else f"fields {sorted(struct)}")
    return struct


def _cells(cell) -> int:
    return np.asarray(cell, dtype=object).size if cell is not None else 0


def _grid(vessel: dict, path) -> dict:
    """The frequency slots of A, B (which hold A(0), A(inf)), the RAO frequencies, headings, speeds."""
    freqs = _array(vessel, "freqs", path, "frequency slots, rad/s").ravel()
    speeds = _array(vessel, "velocities", path, "forward speeds, m/s").ravel()
    headings = _array(vessel, "headings", path, "headings, rad").ravel()
    if np.any(np.diff(freqs) <= 0) or freqs.size == 0:
        raise ParseError(path, None, "ascending vessel.freqs", repr(freqs[:6]))
    if headings.size != MSS_HEADINGS.size or not np.allclose(headings, MSS_HEADINGS, atol=1e-9):
        raise ParseError(path, None, "vessel.headings = 0:10:350 deg (rad)", f"{headings.size} values")
    infinity = freqs[-1] == INFINITY_PLACEHOLDER
    zero = freqs[0] == 0.0
    data_slots = np.arange(int(zero), freqs.size - int(infinity))
    rao_w = [_array(struct, "w", path, "frequencies, rad/s", f"vessel.{k}").ravel()
             for k in ("motionRAO", "forceRAO", "driftfrc") if (struct := _struct(vessel, k, path)) is not None]
    omega = freqs[data_slots]
    for w in rao_w:
        omega = _union(omega, w)
    if omega.size == 0 or omega[0] <= 0:
        raise ParseError(path, None, "positive frequencies in vessel.freqs and the RAO w", repr(omega[:4]))
    return {"freqs": freqs, "slots": data_slots, "zero": zero, "infinity": infinity, "omega": omega,
            "headings": headings, "speeds": speeds}


def _union(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The frequencies of ``a`` and those of ``b`` that are not ``a``'s to print precision: MSS
    copies the drift frequencies of VERES's .re2 with its 4 decimals (5e-5 rad/s), the others with
    all digits; never more than a quarter of the grid spacing."""
    if a.size == 0:
        return np.sort(b)
    spacing = np.min(np.diff(np.sort(a))) if a.size > 1 else np.inf
    tol = np.minimum(5e-5 + 1e-6 * b, 0.25 * spacing)
    near = np.min(np.abs(b[:, None] - a[None, :]), axis=1) <= tol
    return np.sort(np.concatenate([a, b[~near]]))


def _on_grid(values: np.ndarray, w: np.ndarray, omega: np.ndarray, axis: int) -> np.ndarray:
    """``values`` over the frequencies ``w`` (along ``axis``) on the union grid, NaN elsewhere."""
    index = np.array([int(np.argmin(np.abs(omega - x))) for x in w])
    shape = list(values.shape)
    shape[axis] = omega.size
    out = np.full(shape, np.nan, dtype=values.dtype if values.dtype.kind == "c" else float)
    where: list[Any] = [slice(None)] * values.ndim
    where[axis] = index
    out[tuple(where)] = values
    return out


def _speed_stack(values: np.ndarray, nv: int, path, what: str) -> np.ndarray:
    """6 x 6 x Nf (x Nv) -> (Nv, Nf, 6, 6)."""
    if values.ndim == 3:
        values = values[..., None]
    if values.ndim != 4 or values.shape[:2] != (6, 6) or values.shape[3] != nv:
        raise ParseError(path, None, f"{what} of size 6 x 6 x Nf (x {nv} speeds)", f"size {values.shape}")
    return np.moveaxis(values, (2, 3), (1, 0))


def _matrices(vessel: dict, grid: dict, path, notes: list) -> dict:
    """A, B (their data slots on the grid; A(0), A(inf) from their slots), MRB, C, Bv."""
    nv = grid["speeds"].size
    freqs, slots = grid["freqs"], grid["slots"]
    A = _speed_stack(_array(vessel, "A", path, "added mass"), nv, path, "vessel.A")
    B = _speed_stack(_array(vessel, "B", path, "potential damping"), nv, path, "vessel.B")
    if A.shape[1] != freqs.size or B.shape[1] != freqs.size:
        raise ParseError(path, None, f"vessel.A and vessel.B over the {freqs.size} frequency slots",
                         f"{A.shape[1]} and {B.shape[1]} slots")
    data: dict[str, Any] = {"added_mass": _on_grid(A[:, slots], freqs[slots], grid["omega"], 1),
            "radiation_damping": _on_grid(B[:, slots], freqs[slots], grid["omega"], 1)}
    nan = np.full((nv, 6, 6), np.nan)
    data["added_mass_zero_frequency"] = A[:, 0] if grid["zero"] else nan
    data["added_mass_infinite_frequency"] = A[:, -1] if grid["infinity"] else nan.copy()
    MRB = _blocks(vessel, "MRB", path, "rigid-body mass")
    if MRB.shape[2] != 1:
        raise ParseError(path, None, "vessel.MRB (rigid-body mass) of size 6 x 6", f"size {MRB.shape}")
    data["inertia_matrix"] = MRB[:, :, 0]
    C = _blocks(vessel, "C", path, "restoring")
    data["hydrostatic_stiffness"] = C[:, :, -1]   # MSS's G = vessel.C(:,:,end)
    if not np.allclose(C, C[:, :, -1:], rtol=1e-12, atol=0):
        notes.append("vessel.C differs between its slots: the last one (MSS's G) taken")
    if "Bv" in vessel:
        Bv = _blocks(vessel, "Bv", path, "viscous damping")
        if Bv.shape[2] not in (1, freqs.size):
            raise ParseError(path, None, f"vessel.Bv of size 6 x 6 (x {freqs.size} frequency slots)", f"size {Bv.shape}")
        if np.any(Bv):
            if np.allclose(Bv, Bv[:, :, :1], rtol=1e-12, atol=0):
                data["viscous_damping"] = Bv[:, :, 0]
            else:
                values = _on_grid(np.moveaxis(Bv[:, :, slots], 2, 0), freqs[slots], grid["omega"], 0)
                data["viscous_damping"] = ((OMEGA, INFLUENCED, RADIATING), values)
                notes.append("vessel.Bv depends on the frequency: kept per frequency (the 0 and 10 rad/s slots left out)")
    return data


def _rao(vessel: dict, key: str, grid: dict, path, cells: int) -> np.ndarray | None:
    """(Nv, omega, heading, DOF) complex from the amp/phase cells (drift: real, ``cells`` DOFs)."""
    struct = _struct(vessel, key, path)
    if struct is None:
        return None
    nv = grid["speeds"].size
    w = _array(struct, "w", path, "frequencies, rad/s", f"vessel.{key}").ravel()
    amp = np.asarray(struct["amp"], dtype=object).ravel()
    phase = np.asarray(struct["phase"], dtype=object).ravel() if "phase" in struct else None
    if amp.size < cells:
        raise ParseError(path, None, f"vessel.{key}.amp with {cells} cells", f"{amp.size} cells")
    values = []
    for k in range(cells):
        a = np.asarray(amp[k], float)
        if a.ndim == 2:
            a = a[..., None]
        if a.shape[:2] != (w.size, 36) or a.shape[2] < nv:
            raise ParseError(path, None, f"vessel.{key}.amp{{{k + 1}}} of size {w.size} x 36 x (>= {nv} speeds)",
                             f"size {a.shape}")
        value = a[..., :nv]
        if phase is not None:
            value = value * np.exp(1j * np.asarray(phase[k], float).reshape(a.shape)[..., :nv])
        values.append(np.moveaxis(value, 2, 0))          # (Nv, Nr, 36)
    return _on_grid(np.stack(values, axis=-1), w, grid["omega"], 1)


def _waves(vessel: dict, grid: dict, path, notes: list, undo) -> dict:
    data = {}
    for key, name in (("forceRAO", "excitation_force"), ("motionRAO", "motion_rao")):
        values = _rao(vessel, key, grid, path, 6)
        if values is not None:
            data[name] = values
    drift = _rao(vessel, "driftfrc", grid, path, 3)
    if drift is not None:
        drift = drift.real
        if undo:
            drift = _undo_drift_mirroring(drift, notes)
        D = np.full(drift.shape[:3] + (6,), np.nan)
        D[..., list(DRIFT_DOFS)] = drift
        data["mean_drift_force"] = D
    return data


def _undo_drift_mirroring(D: np.ndarray, notes: list) -> np.ndarray:
    """MSS's drift mirroring defects on the 36 headings (surge, sway, yaw cells), where the numbers
    show them: 190..350 deg copied from 10..170 deg with signs (+, -, -) and no reversal (defect 1,
    WAMIT), or reversed with the yaw moment's sign kept (defect 2, VERES). The correct mirror image
    is D(360 - beta) = (D1, -D2, -D6)(beta)."""
    lower, upper, reverse = D[:, :, 1:18], D[:, :, 19:36], D[:, :, 17:0:-1]
    sign = np.array([1.0, -1.0, -1.0])
    scale = max(float(np.abs(D).max()), 1e-300)

    def equal(a, b):
        return bool(np.all(np.abs(a - b) <= 1e-12 * scale))

    out = D.copy()
    if equal(upper, lower * sign) and not equal(upper, reverse * sign):
        out[:, :, 19:36] = reverse * sign
        notes.append("mean drift at 190..350 deg mirrored again from 10..170 deg: MSS copied it without reversing "
                     "the heading order (formats/mss.md §5, defect 1)")
    elif equal(upper[..., 2], reverse[..., 2]) and not equal(upper[..., 2], -reverse[..., 2]):
        out[:, :, 19:36, 2] = -reverse[..., 2]
        notes.append("yaw drift at 190..350 deg negated: MSS mirrored it without the sign change (formats/mss.md §5, "
                     "defect 2)")
    return out


def _moved_to_co(waves: dict, grid: dict, point: np.ndarray, particulars: dict, notes: list) -> dict:
    """RAOs and drift about ``point`` (phases at its horizontal position) moved to CO."""
    if not waves:
        return waves
    ds = dsm.build_dataset(omega=grid["omega"], wave_direction=grid["headings"], forward_speed=grid["speeds"],
                           dofs=list(dsm.RIGID_DOFS), data={**waves, "reference_point": point,
                                                            "phase_reference_point": np.array([*point[:2], 0.0]),
                                                            **{k: particulars[k] for k in ("rho", "g", "water_depth")}},
                           attrs={})
    ds = transforms.move_reference_point(ds, np.zeros(3))
    notes.append(f"RAOs and drift moved from {np.round(point, 6).tolist()} m (where the file has them, "
                 "formats/mss.md §5 defect 3) to CO")
    return {name: ds.variables[name].transpose(SPEED, OMEGA, DIRECTION, ...).values for name in waves}


def _main(main: dict, path) -> tuple[SourceBody, dict]:
    """The body (mass, volume, CG and CB with their heights above the keel back to z) and the
    particulars of ``vessel.main``."""
    def number(key, required=True):
        if key not in main:
            if required:
                raise ParseError(path, None, f"vessel.main.{key}", "no such field")
            return np.nan
        return float(np.asarray(main[key], float).ravel()[0])

    T = number("T")
    points = {}
    for key, name in (("CG", "center_of_gravity"), ("CB", "center_of_buoyancy")):
        if key in main:
            x, y, height = np.asarray(main[key], float).ravel()[:3]
            points[name] = np.array([x, y, z_of_height_above_keel(T, height)])
    mass = number("m")
    body = SourceBody(name="vessel", reference_point=np.zeros(3), mass=mass,
                      center_of_gravity=points.get("center_of_gravity", NO_POINT),
                      center_of_buoyancy=points.get("center_of_buoyancy", NO_POINT),
                      displacement_volume=number("nabla", False))
    return body, {"Lpp": number("Lpp"), "beam": number("B"), "draught": T, "rho": number("rho"), "g": number("g")}


# ---------------------------------------------------------------------------------------------
# the vesselABC structure
# ---------------------------------------------------------------------------------------------
def read_abc(path) -> dict:
    """The ``vesselABC`` record: ``MRB``, ``MA``, ``G``, ``Minv`` (6 x 6), ``r_g`` (3,) and
    ``couplings`` {(i, k): (A, B, C, D)} (0-based DOFs) of every coupling with a model;
    ``no_data`` lists the couplings MSS writes as scalar zeros."""
    record = load(path, "vesselABC")
    out: dict[str, Any] = {}
    for key in ("MRB", "MA", "G", "Minv"):
        value = np.asarray(record.get(key), float) if key in record else None
        if value is None or value.shape != (6, 6):
            raise ParseError(path, None, f"vesselABC.{key} of size 6 x 6", "missing" if value is None else f"{value.shape}")
        out[key] = value
    out["r_g"] = np.asarray(record.get("r_g", np.full(3, np.nan)), float).ravel()
    couplings, no_data = {}, []
    cells = {key: np.asarray(record[key], dtype=object) for key in ("Ar", "Br", "Cr", "Dr")}
    for i, k in np.ndindex(6, 6):
        A, B, C, D = (np.atleast_2d(np.asarray(cells[key][i, k], float)) for key in ("Ar", "Br", "Cr", "Dr"))
        if A.size == 0:
            continue
        if A.shape == (1, 1) and not np.any(A) and not np.any(C):
            no_data.append((i, k))
            continue
        couplings[(i, k)] = (A, B.reshape(-1, 1), C.reshape(1, -1), D.reshape(1, 1))
    out["couplings"], out["no_data"] = couplings, no_data
    return out
