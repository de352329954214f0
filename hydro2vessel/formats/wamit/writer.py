"""WAMIT-format numeric files from a canonical dataset (``formats/wamit.md`` §5, §6, §8).

Writes ``STEM.1`` (added mass and damping, with the ω = 0 line ``PER = -1`` and the ω = ∞ line
``PER = 0`` when the dataset knows them), ``.3`` (excitation) and ``.3fk`` ``.3sc`` (its
Froude–Krylov and scattering parts) and ``.2`` (Haskind) when present, ``.4`` (motion RAOs), ``.hst`` (restoring),
``.8`` (momentum drift, modes 1, 2, 6), ``.7`` and ``.9`` when the dataset has control-surface or
pressure drift, and ``.mmx`` (gravity, length scale, body volumes, CB, CG and mass matrix), in
WAMIT's layout and non-dimensionalisation with length scale ``ULEN``:

  Ā = A/(ρ L^k), B̄ = B/(ρ ω L^k), C̄ = C/(ρ g L^(k-1)), X̄ = X/(ρ g L^m), Ξ̄ = Ξ L^n, D̄ = D/(ρ g L^(m-1)),

k = 3, 4, 5 for translation-translation, mixed and rotation-rotation pairs, m = 2 (forces) or 3
(moments), n = 0 (translations) or 1 (rotations). Frame: WAMIT's (x forward, y to port, z up,
exp(+iωt), β measured towards +y), every body about the global origin (CO), phases relative to
the wave at the origin. Numbers carry 7 significant digits; complex values are written as
modulus, phase (deg, not rounded) and the Re/Im columns WAMIT readers use.

Header lines are optional (``header=False``, WAMIT's ``NUMHDR=0`` and what OpenFAST wants,
``wamit.md`` P6). Data WAMIT files cannot represent are refused with a message: forward speed,
heading-dependent coefficients, generalised modes, and a missing value inside an otherwise
present mode (WAMIT marks missing data only by leaving a whole mode out).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from ... import dataset as dsm
from ... import io as h2v_io
from ... import transforms
from ..._version import __version__
from ...dataset import DIRECTION, INFLUENCED, OMEGA, RADIATING, SPEED
from ...errors import ExportError
from ..base import require_canonical, warn_left_out
from .conventions import (DRIFT_FILES, EXCITATION_FILES, FRAME, MOMENTUM_MODES, NUMERIC_EXTENSIONS, Modes,
                          period)

# every extension this writer may produce (a stale file of the same stem would mix two cases)
EXTENSIONS = (*NUMERIC_EXTENSIONS, ".out")
WRITTEN = {"added_mass", "radiation_damping", "added_mass_zero_frequency", "added_mass_infinite_frequency",
           "motion_rao", "hydrostatic_stiffness", "inertia_matrix", "mean_drift_force", "mean_drift_force_momentum",
           "center_of_gravity", "center_of_buoyancy", "reference_point", "phase_reference_point", "rho", "g",
           "water_depth", "mass", "displacement_volume", "draught", "Lpp", "beam",
           *EXCITATION_FILES.values()}
DRIFT = {ext: DRIFT_FILES[ext] for ext in (".7", ".9")}   # .8 written from the momentum drift, below


def _number(x: float) -> str:
    return f"{x:14.6E}"


def _present(values: np.ndarray, axes: tuple, name: str, labels: list[str], coords: list) -> np.ndarray:
    """Modes with data along the DOF ``axes``; a NaN inside a present mode is refused.

    ``coords``: per axis of ``values``, its (dimension name, coordinate values), for the message.
    """
    finite = np.isfinite(values)
    present = np.zeros(len(labels), bool)
    for axis in axes:
        other = tuple(a for a in range(values.ndim) if a != axis)
        present |= finite.any(axis=other)
    mask = np.ones(values.shape, bool)
    for axis in axes:
        shape = [1] * values.ndim
        shape[axis] = len(labels)
        mask &= present.reshape(shape)
    holes = mask & ~finite
    if holes.any():
        where = np.argwhere(holes)[0]
        at = ", ".join(f"{dim} = {values_[k]:.6g}" if np.asarray(values_).dtype.kind in "fiu" else f"{dim} = {values_[k]}"
                       for (dim, values_), k in zip(coords, where))
        raise ExportError(f"{name} is missing (NaN) at {at}, while the rest of that mode is given: WAMIT files can "
                          "only leave out whole modes; fill or drop those values first (e.g. select the "
                          "frequencies where all are known)")
    return present


def _check(ds: xr.Dataset, length_scale: float) -> xr.Dataset:
    require_canonical(ds)
    if not (np.isfinite(length_scale) and length_scale > 0):
        raise ExportError(f"the length scale ULEN must be positive and finite, not {length_scale!r}")
    speeds = ds[SPEED].values
    if speeds.size != 1 or speeds[0] != 0:
        raise ExportError(f"WAMIT numeric files hold zero-speed data only; this dataset has forward speed(s) "
                          f"{speeds.tolist()} m/s: select forward_speed=0 (ds.sel(forward_speed=[0.0]))")
    for name in ("added_mass", "radiation_damping"):
        if name in ds and DIRECTION in ds[name].dims:
            raise ExportError(f"{name} depends on the wave direction, which WAMIT's .1 cannot represent")
    for key in ("rho", "g"):
        if key not in ds or not (np.isfinite(float(ds[key].values)) and float(ds[key].values) > 0):
            raise ExportError(f"the dataset has no valid {key}: WAMIT's non-dimensionalisation needs it")
    if ds.sizes[OMEGA] == 0:
        raise ExportError("the dataset has no frequencies")
    return ds


def wamit_frame(ds: xr.Dataset) -> xr.Dataset:
    """The dataset about the global origin (CO) for every body, phases relative to the wave
    there, in WAMIT's axes and heading definition."""
    nbody = ds.sizes.get(dsm.BODY, 1)
    origin = np.zeros((nbody, 3)) if nbody > 1 else np.zeros(3)
    moved = transforms.move_reference_point(ds, origin)
    return transforms.from_canonical(moved, FRAME).isel({SPEED: 0})


def _header(stem: str, ext: str) -> str:
    return f" WAMIT-format numeric output -- {Path(stem).name}{ext} -- written by hydro2vessel {__version__}\n"


def _radiation_lines(ds: xr.Dataset, modes: Modes, rho: float, L: float) -> list[str]:
    k = modes.pair_exponent()
    lines = []
    for per, var in ((-1.0, "added_mass_zero_frequency"), (0.0, "added_mass_infinite_frequency")):
        if var not in ds:
            continue
        M = ds[var].transpose(INFLUENCED, RADIATING).values
        if not np.isfinite(M).any():
            continue
        present = _present(M, (0, 1), var, modes.labels, [(INFLUENCED, modes.labels), (RADIATING, modes.labels)])
        Mbar = M / (rho * L ** k)
        for i in np.nonzero(present)[0]:
            for j in np.nonzero(present)[0]:
                lines.append(f"{_number(per)}{modes.number[i]:6d}{modes.number[j]:6d}{_number(Mbar[i, j])}\n")
    if "added_mass" not in ds or "radiation_damping" not in ds:
        return lines
    A = ds["added_mass"].transpose(OMEGA, INFLUENCED, RADIATING).values
    B = ds["radiation_damping"].transpose(OMEGA, INFLUENCED, RADIATING).values
    omega = ds[OMEGA].values
    where = [(OMEGA, omega), (INFLUENCED, modes.labels), (RADIATING, modes.labels)]
    present = _present(A, (1, 2), "added_mass", modes.labels, where)
    if not np.array_equal(present, _present(B, (1, 2), "radiation_damping", modes.labels, where)):
        raise ExportError("added_mass and radiation_damping cover different modes; WAMIT's .1 holds both per line")
    Abar = A / (rho * L ** k)
    Bbar = B / (rho * omega[:, None, None] * L ** k)
    index = np.nonzero(present)[0]
    for f, w in enumerate(omega):
        printed = _number(period(w))
        for i in index:
            for j in index:
                lines.append(f"{printed}{modes.number[i]:6d}{modes.number[j]:6d}{_number(Abar[f, i, j])}"
                             f"{_number(Bbar[f, i, j])}\n")
    return lines


def _complex_lines(values: np.ndarray, omega, beta_deg, modes: Modes, name: str, drift: bool = False,
                   only=None) -> list[str]:
    """``PER BETA I Mod Pha Re Im`` (or ``PER BETA BETA I ...`` for drift) rows of non-dimensional values
    over (omega, beta, dof)."""
    present = _present(values, (2,), name, modes.labels,
                       [(OMEGA, omega), ("wave_direction (WAMIT, deg)", beta_deg), ("dof", modes.labels)])
    if only is not None:
        present &= np.isin(modes.rigid, only)
    index = np.nonzero(present)[0]
    lines = []
    for f, w in enumerate(omega):
        per = _number(period(w))
        for b, beta in enumerate(beta_deg):
            head = per + _number(beta) + (_number(beta) if drift else "")
            for i in index:
                x = complex(values[f, b, i])
                phase = np.degrees(np.angle(x)) if x != 0 else 0.0
                lines.append(f"{head}{modes.number[i]:6d}{_number(abs(x))}{_number(phase)}"
                             f"{_number(x.real)}{_number(x.imag)}\n")
    return lines


def _mmx_text(ds: xr.Dataset, modes: Modes, rho: float, g: float, L: float, stem: str) -> str:
    out = [f" WAMIT-format mass output -- {Path(stem).name}.mmx -- written by hydro2vessel {__version__}\n\n",
           f" Gravity:     {g:.6f}                Length scale:        {L:.6f}\n\n",
           f" NBODY = {modes.nbody:5d}       IALTFRC = 1\n"]
    M = ds["inertia_matrix"].values if "inertia_matrix" in ds else None
    k = modes.pair_exponent()
    for b in range(modes.nbody):
        sel = {dsm.BODY: b} if dsm.BODY in ds.dims else {}
        out.append(f" \n WAMIT  Ouputs for body N = {b + 1:5d}    IALTFRCN = 1\n")
        volume = float(ds["displacement_volume"].isel(sel).values) if "displacement_volume" in ds else np.nan
        if np.isfinite(volume):
            v = volume / L**3
            out.append(f" Volumes (VOLX,VOLY,VOLZ):    {v:14.6E}{v:14.6E}{v:14.6E}\n")
        for key, label in (("center_of_buoyancy", "Center of Buoyancy (Xb,Yb,Zb):"),
                           ("center_of_gravity", "Center of Gravity:  (Xg,Yg,Zg)")):
            if key in ds:
                p = np.asarray(ds[key].isel(sel).values, float) / L
                if np.isfinite(p).all():
                    out.append(f" {label} {p[0]:14.6E}{p[1]:14.6E}{p[2]:14.6E}\n")
        if M is None:
            continue
        rows = np.nonzero(modes.body == b)[0]
        out.append("\n Normalized mass matrix: \n     I     J     MASS(I,J)/RHO\n")
        for i in rows:
            for j in rows:
                if np.isfinite(M[i, j]):
                    out.append(f"{modes.rigid[i] + 1:6d}{modes.rigid[j] + 1:6d}  {M[i, j] / (rho * L ** k[i, j]):13.6E}\n")
    return "".join(out)


def file_texts(ds: xr.Dataset, stem, *, length_scale: float = 1.0, header: bool = False) -> dict[str, str]:
    """The contents of every file of the export, by extension (nothing is written)."""
    ds = _check(ds, float(length_scale))
    modes = Modes.of_dataset(ds)
    w = wamit_frame(ds)
    L = float(length_scale)
    rho, g = float(w["rho"].values), float(w["g"].values)
    omega = w[OMEGA].values
    beta_deg = np.degrees(w[DIRECTION].values)
    scale_force = rho * g * L ** (2 + modes.length_power)
    scale_drift = rho * g * L ** (1 + modes.length_power)
    texts: dict[str, list[str]] = {}
    radiation = _radiation_lines(w, modes, rho, L)
    if radiation:
        texts[".1"] = radiation
    for ext, name in EXCITATION_FILES.items():
        if name in w:
            X = w[name].transpose(OMEGA, DIRECTION, INFLUENCED).values / scale_force
            texts[ext] = _complex_lines(X, omega, beta_deg, modes, name)
    if "motion_rao" in w:
        xi = w["motion_rao"].transpose(OMEGA, DIRECTION, RADIATING).values * L ** modes.length_power
        texts[".4"] = _complex_lines(xi, omega, beta_deg, modes, "motion_rao")
    drift = dict(DRIFT, **{".8": "mean_drift_force_momentum"})
    if not any(name in w for name in drift.values()) and "mean_drift_force" in w:
        # drift of an unnamed method: .8 when it has only surge, sway and yaw (as .8), else .9
        D = w["mean_drift_force"].transpose(OMEGA, DIRECTION, INFLUENCED).values
        only_126 = not np.isfinite(D[..., ~np.isin(modes.rigid, MOMENTUM_MODES)]).any()
        drift = {".8" if only_126 else ".9": "mean_drift_force"}
    for ext, name in drift.items():
        if name in w:
            D = w[name].transpose(OMEGA, DIRECTION, INFLUENCED).values / scale_drift
            texts[ext] = _complex_lines(D.astype(complex), omega, beta_deg, modes, name, drift=True,
                                        only=MOMENTUM_MODES if ext == ".8" else None)
    if "hydrostatic_stiffness" in w:
        C = w["hydrostatic_stiffness"].values
        present = _present(C, (0, 1), "hydrostatic_stiffness", modes.labels,
                           [(INFLUENCED, modes.labels), (RADIATING, modes.labels)])
        Cbar = C / (rho * g * L ** (modes.pair_exponent() - 1))
        texts[".hst"] = [f"{modes.number[i]:6d}{modes.number[j]:6d}  {Cbar[i, j]:13.6E}\n"
                         for i in np.nonzero(present)[0] for j in np.nonzero(present)[0]]
    if not texts:
        raise ExportError("nothing to write: the dataset has no added mass, excitation, RAO, drift or restoring")
    out = {ext: (_header(stem, ext) if header else "") + "".join(lines) for ext, lines in texts.items()}
    out[".mmx"] = _mmx_text(w, modes, rho, g, L, stem)
    return out


def write(ds: xr.Dataset, stem, *, length_scale: float = 1.0, header: bool = False, out: bool = False) -> list[Path]:
    """Write the WAMIT-format files ``STEM.1``, ``STEM.3`` ... (see the module docstring).

    ``stem``: the path without extension (an extension of the list is stripped). All files are
    written to temporaries first and renamed together, so a failure leaves no partial set; a
    file of the same stem that this export would not rewrite (left from another case) is an
    error, since a reader would mix it in. Returns the paths written.
    """
    stem = Path(stem)
    if stem.suffix.lower() in EXTENSIONS:
        stem = stem.with_suffix("")
    texts = file_texts(ds, stem, length_scale=length_scale, header=header)
    if out:  # the .out summary BEMIO's readWAMIT and OrcaFlex's import parse, from the same numbers
        from .out_writer import out_text

        w = wamit_frame(_check(ds, float(length_scale)))
        texts[".out"] = out_text(texts, w, rho=float(w["rho"].values), g=float(w["g"].values),
                                 L=float(length_scale), nbody=Modes.of_dataset(ds).nbody)
    warn_left_out(ds, set(WRITTEN) | set(DRIFT.values()),
                  "WAMIT files (WAMIT's numeric outputs have no place for them)")
    targets = {ext: stem.parent / (stem.name + ext) for ext in texts}
    stale = [stem.parent / (stem.name + ext) for ext in EXTENSIONS
             if ext not in texts and (stem.parent / (stem.name + ext)).exists()]
    if stale:
        raise ExportError(f"{', '.join(str(p) for p in stale)} already exist(s) and would not be rewritten: "
                          "remove them or choose another name, so that the case does not mix two datasets")
    with h2v_io.atomic_paths(targets.values()) as temporaries:
        for tmp, text in zip(temporaries, texts.values()):
            with open(tmp, "w", encoding="ascii", newline="\n") as handle:
                handle.write(text)
    return list(targets.values())
