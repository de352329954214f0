"""Structural and physical sanity of a canonical vessel dataset: :func:`validate`.

Each finding has a level (``error``: the dataset breaks the contract; ``warning``: the data are
physically suspicious; ``info``), a short code and an explanation with the number behind it.
``hydro2vessel check`` builds its fuller table on top of these.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr

from . import dataset as dsm
from .dataset import DIRECTION, INFLUENCED, OMEGA, RADIATING, SPEED, VARIABLES

REQUIRED_ATTRS = ("Conventions", "coordinate_system", "time_convention", "phase_convention",
                  "wave_direction_convention", "angle_units", "reference_point_name")


@dataclass(frozen=True)
class Finding:
    level: str      # "error" | "warning" | "info"
    code: str
    message: str

    def __str__(self) -> str:
        return f"{self.level}: {self.code}: {self.message}"


def _dofs(ds):
    return [str(d) for d in ds[INFLUENCED].values] if INFLUENCED in ds.coords else []


def _check_coordinates(ds, out):
    if OMEGA in ds.coords:
        w = ds[OMEGA].values
        if w.size and (not np.all(np.isfinite(w)) or np.any(w <= 0)):
            out.append(Finding("error", "omega", "omega must hold positive finite frequencies only "
                                                 "(0 and infinity live in their own variables)"))
        if w.size > 1 and np.any(np.diff(w) <= 0):
            out.append(Finding("error", "omega", "omega must be strictly increasing"))
    if DIRECTION in ds.coords:
        b = ds[DIRECTION].values
        if b.size and (np.any(b < 0) or np.any(b >= 2 * np.pi) or np.any(np.diff(b) <= 0)):
            out.append(Finding("error", "wave_direction", "wave_direction must be ascending, unique, in [0, 2 pi) rad"))
    if SPEED in ds.coords and not np.all(np.isfinite(ds[SPEED].values)):
        out.append(Finding("error", "forward_speed", "forward_speed must be finite"))
    if INFLUENCED in ds.coords and RADIATING in ds.coords:
        if list(ds[INFLUENCED].values) != list(ds[RADIATING].values):
            out.append(Finding("error", "dof_labels", "influenced_dof and radiating_dof must hold the same labels"))


def _check_variables(ds, out):
    for name, var in ds.data_vars.items():
        spec = VARIABLES.get(name)
        if spec is None:
            continue
        expected = set(spec.dims) | ({dsm.BODY} if name in dsm.PER_BODY and dsm.BODY in ds.dims else set())
        allowed = expected | set(spec.optional_dims)
        if not expected <= set(var.dims) <= allowed:
            out.append(Finding("error", "dims", f"{name} has dims {var.dims}, expected {tuple(sorted(expected))}"))
        for attr in ("units", "long_name"):
            if attr not in var.attrs:
                out.append(Finding("error", "attributes", f"{name} has no {attr!r} attribute"))
        values = np.asarray(var.values)
        if values.dtype.kind in "fc":
            if np.isinf(values).any() and name != "water_depth":
                out.append(Finding("error", "non_finite", f"{name} holds infinite values"))
            n_nan = int(np.isnan(values).sum())
            if n_nan and name != "water_depth":
                out.append(Finding("info", "missing", f"{name}: {n_nan} of {values.size} values not provided (NaN)"))
        if name == "water_depth" and (np.isnan(values).any() or np.any(values <= 0)):
            out.append(Finding("error", "water_depth", "water_depth must be positive (inf for deep water)"))


def _check_attrs(ds, out):
    for attr in REQUIRED_ATTRS:
        if attr not in ds.attrs:
            out.append(Finding("error", "attributes", f"global attribute {attr!r} is missing"))


def matrix_asymmetry(values: np.ndarray) -> float:
    """max |X - X^T| / max |X| over the trailing two axes (NaN ignored)."""
    x = np.nan_to_num(values)
    scale = np.abs(x).max()
    return float(np.abs(x - np.swapaxes(x, -1, -2)).max() / scale) if scale > 0 else 0.0


def _check_physics(ds, out, symmetry_tol, damping_tol):
    dofs = _dofs(ds)
    zero_speed = [k for k, u in enumerate(ds[SPEED].values)] if SPEED in ds.coords else []
    zero_speed = [k for k in zero_speed if ds[SPEED].values[k] == 0]
    for name in ("added_mass", "radiation_damping"):
        if name in ds and zero_speed:
            var = ds[name].isel({SPEED: zero_speed}).transpose(..., INFLUENCED, RADIATING)
            asym = matrix_asymmetry(var.values)
            if asym > symmetry_tol:
                out.append(Finding("warning", "asymmetric", f"{name} at zero speed is not symmetric: "
                                                            f"max |X - X^T| = {asym:.2e} of max |X|"))
    if "radiation_damping" in ds:
        B = ds["radiation_damping"].transpose(..., OMEGA, INFLUENCED, RADIATING).values
        diag = np.diagonal(B, axis1=-2, axis2=-1)
        for k, dof in enumerate(dofs):
            d = diag[..., k]
            if not np.isfinite(d).any():
                continue
            peak = np.nanmax(np.abs(d))
            low = np.nanmin(d)
            if peak > 0 and low < -damping_tol * peak:
                where = np.unravel_index(np.nanargmin(d), d.shape)
                w = float(ds[OMEGA].values[where[-1]])
                out.append(Finding("warning", "negative_damping",
                                   f"B[{dof},{dof}] = {low:.4g} < 0 at omega = {w:.4g} rad/s "
                                   f"({-low / peak:.1%} of its peak)"))
    if "hydrostatic_stiffness" in ds:
        C = ds["hydrostatic_stiffness"].values
        for k, dof in enumerate(dofs):
            mode = dsm.dof_info([dof])[0].mode
            if mode in ("Heave", "Roll", "Pitch") and np.isfinite(C[k, k]) and C[k, k] < 0:
                out.append(Finding("warning", "negative_restoring",
                                   f"C[{dof},{dof}] = {C[k, k]:.4g} < 0: statically unstable in {mode.lower()}"))
    if "inertia_matrix" in ds and len(dofs) == 6 and "center_of_gravity" in ds:
        M = ds["inertia_matrix"].values
        r = ds["center_of_gravity"].values - ds["reference_point"].values
        m = M[0, 0]
        if np.isfinite(M).all() and np.isfinite(r).all() and m > 0:
            expected = {(0, 4): m * r[2], (1, 3): -m * r[2], (1, 5): m * r[0], (2, 4): -m * r[0],
                        (0, 5): -m * r[1], (2, 3): m * r[1]}
            scale = m * max(np.abs(r).max(), 1.0)
            bad = [f"M({i + 1},{j + 1}) = {M[i, j]:.4g}, m r gives {v:.4g}" for (i, j), v in expected.items()
                   if abs(M[i, j] - v) > 1e-4 * scale or abs(M[j, i] - v) > 1e-4 * scale]
            if bad:
                out.append(Finding("warning", "inertia_cg", "inertia matrix inconsistent with mass and CG: "
                                   + "; ".join(bad)))


KK_WARNING = 0.20   # rms Kramers-Kronig residual above 20 % of rms(A - A_inf) on a diagonal entry


def _check_kramers_kronig(ds, out, tol=KK_WARNING):
    """A(omega) and B(omega) against each other through the Kramers-Kronig relation (one number
    per diagonal coupling, the worst reported; cheap: closed-form integrals)."""
    if "added_mass" not in ds or "radiation_damping" not in ds or ds.sizes.get(OMEGA, 0) < 8:
        return
    from .fitting.kramers_kronig import kramers_kronig

    try:
        kk = kramers_kronig(ds)
    except (ValueError, KeyError, IndexError):
        return
    dofs = _dofs(ds)
    diagonal = [f"{d}-{d}" for d in dofs]
    err = kk["kk_relative_error"].sel(coupling=diagonal)
    values = err.values
    if not np.isfinite(values).any():
        return
    s, j = np.unravel_index(np.nanargmax(values), values.shape)
    worst = float(values[s, j])
    speed = float(err["forward_speed"].values[s])
    where = f"{diagonal[j]}" + (f" at U = {speed:g} m/s" if err.sizes["forward_speed"] > 1 else "")
    text = (f"Kramers-Kronig consistency of A and B: rms(A - A_inf - KK[B]) / rms(A - A_inf) = {worst:.1%} "
            f"(worst diagonal entry, {where}; 0 = consistent)")
    out.append(Finding("warning" if worst > tol else "info", "kramers_kronig", text))


def _check_rao_equation(ds, out, rao_tol):
    """The source's motion RAOs against the ones solved from the dataset's own coefficients
    (conventions §5.2): a mismatch means a wrong time convention, axis or unit, or damaged input."""
    needed = ("motion_rao", "excitation_force", "added_mass", "radiation_damping", "hydrostatic_stiffness",
              "inertia_matrix")
    if not all(n in ds for n in needed) or DIRECTION in ds["added_mass"].dims:
        return
    from .physics import rao_agreement, solve_motion_rao

    try:
        solved = solve_motion_rao(ds)
    except np.linalg.LinAlgError:
        out.append(Finding("warning", "rao_equation", "the equation of motion is singular at some frequency"))
        return
    agreement = rao_agreement(ds["motion_rao"], solved, significance=0.1)
    worst = max(agreement.items(), key=lambda kv: kv[1][0], default=None)
    if worst is not None and worst[1][0] > rao_tol:
        out.append(Finding("warning", "rao_equation",
                           f"motion RAOs do not follow from the coefficients: median error {worst[1][0]:.1%} "
                           f"in {worst[0]} (components above 10 % of the DOF's peak)"))


def validate(ds: xr.Dataset, *, symmetry_tol: float = 1e-2, damping_tol: float = 1e-3,
             rao_tol: float = 0.02) -> list[Finding]:
    """Problems of a vessel dataset, each with an explanation.

    Shapes and units against the registry, coordinates (omega positive and ascending, headings in
    [0, 2 pi)), non-finite values, asymmetric A/B at zero speed beyond ``symmetry_tol`` (relative),
    negative B_ii beyond ``damping_tol`` of its peak, negative heave/roll/pitch restoring, the
    inertia matrix against mass and CG, the Kramers-Kronig consistency of A and B, and the
    source's motion RAOs against the RAOs solved from the coefficients (median relative error
    above ``rao_tol`` in any DOF).
    """
    out: list[Finding] = []
    _check_attrs(ds, out)
    _check_coordinates(ds, out)
    _check_variables(ds, out)
    _check_physics(ds, out, symmetry_tol, damping_tol)
    _check_kramers_kronig(ds, out)
    _check_rao_equation(ds, out, rao_tol)
    return out
