"""Data preparation for the identification (``fluid-memory.md`` §1.3, §3.1–3.2).

Pulls A(omega), B(omega), A(inf) and B(inf) of one forward speed out of a canonical dataset as
plain arrays over (omega, influenced_dof, radiating_dof), names the couplings, and decides which
ones to fit: reciprocity at zero speed (upper triangle, symmetrised data), "no data" entries
(NaN, e.g. strip-theory surge couplings), and the unit-consistent significance threshold.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import xarray as xr

from ..dataset import DIRECTION, INFLUENCED, OMEGA, RADIATING, SPEED
from ..errors import Hydro2VesselError
from ..physics import length_scale_and_source, unit_consistent_factors

EPS_DIAGONAL = 1e-4     # OpenFAST SS_Fitting defaults (§3.2)
EPS_OFF_DIAGONAL = 5e-4


@dataclass
class SpeedData:
    """One forward speed's radiation coefficients as arrays (SI units)."""

    speed: float
    omega: np.ndarray       # (n_omega,) rad/s
    A: np.ndarray           # (n_omega, d, d)
    B: np.ndarray           # (n_omega, d, d)
    ainf: np.ndarray        # (d, d), NaN where the source has none
    binf: np.ndarray        # (d, d), zero at rest
    binf_source: str
    notes: list


def coupling_labels(ds: xr.Dataset):
    """All ordered pairs (i, k) and their labels 'Heave-Pitch' (influenced-radiating)."""
    dofs = [str(d) for d in ds[INFLUENCED].values]
    pairs = [(i, k) for i in range(len(dofs)) for k in range(len(dofs))]
    return [f"{dofs[i]}-{dofs[k]}" for i, k in pairs], pairs


def _matrix(var: xr.DataArray, speed_index: int, notes: list) -> np.ndarray:
    var = var.isel({SPEED: speed_index}) if SPEED in var.dims else var
    if DIRECTION in var.dims:
        beta = var[DIRECTION].values
        j = int(np.argmin(np.abs(np.angle(np.exp(1j * (beta - np.pi / 2))))))
        var = var.isel({DIRECTION: j})
        notes.append(f"{var.name}: heading-dependent; the beta = {np.degrees(beta[j]):.4g} deg block "
                     "is fitted (there omega_e = omega)")
    order = [d for d in (OMEGA, INFLUENCED, RADIATING) if d in var.dims]
    return np.array(var.transpose(*order).values, float)    # a copy: callers edit it, never the dataset


def speed_data(ds: xr.Dataset, speed_index: int) -> SpeedData:
    for name in ("added_mass", "radiation_damping"):
        if name not in ds:
            raise Hydro2VesselError(f"the dataset has no {name}: nothing to fit")
    notes: list = []
    d = ds.sizes[INFLUENCED]
    A = _matrix(ds["added_mass"], speed_index, notes)
    B = _matrix(ds["radiation_damping"], speed_index, notes)
    # a fitted dataset keeps the source's A(inf) apart from the model's (which may be an estimate):
    # the data are the source's
    if "added_mass_infinite_frequency_of_source" in ds:
        ainf = _matrix(ds["added_mass_infinite_frequency_of_source"], speed_index, notes)
    elif "added_mass_infinite_frequency" in ds and not _model_estimate(ds):
        ainf = _matrix(ds["added_mass_infinite_frequency"], speed_index, notes)
    else:
        ainf = np.full((d, d), np.nan)
    speed = float(ds[SPEED].values[speed_index])
    binf = np.zeros((d, d))
    binf_source = "zero (at rest)"
    if speed != 0:
        given = (_matrix(ds["radiation_damping_infinite_frequency"], speed_index, notes)
                 if "radiation_damping_infinite_frequency" in ds else np.full((d, d), np.nan))
        if np.isfinite(given).all():
            binf, binf_source = given, "dataset"
        else:
            # B(omega) tends to B(inf) at forward speed; without it, take the highest-frequency value
            binf = np.where(np.isfinite(given), given, B[-1])
            binf_source = "estimated: B at the highest frequency"
            notes.append(f"U = {speed:g} m/s: radiation_damping_infinite_frequency missing; "
                         "B(inf) taken as B at the highest data frequency")
    return SpeedData(speed, np.asarray(ds[OMEGA].values, float), A, B, ainf, binf, binf_source, notes)


def _model_estimate(ds: xr.Dataset) -> bool:
    """True when ``added_mass_infinite_frequency`` holds only a fit's estimate (no source value)."""
    return str(ds.attrs.get("added_mass_infinite_frequency_source", "")).startswith("estimated")


# (L, source): the one definition is :func:`hydro2vessel.physics.length_scale_and_source`
length_scale = length_scale_and_source


def dof_scale(ds: xr.Dataset, L: float) -> np.ndarray:
    """1 for translations, 1/L for rotations: X_ik s_i s_k puts every entry in the same units
    (:func:`hydro2vessel.physics.unit_consistent_factors`, the one definition)."""
    return unit_consistent_factors(ds, L)


def symmetrise(data: SpeedData) -> dict:
    """At rest: A, B (and A(inf) where both halves exist) replaced by (X + X^T)/2 (P12).

    Returns the relative asymmetry max|X_ik - X_ki| / max|X_ik| per unordered pair (i, k)."""
    asym: dict = {}
    d = data.A.shape[1]
    for name in ("A", "B"):
        X = getattr(data, name)
        XT = np.swapaxes(X, 1, 2)
        for i in range(d):
            for k in range(i + 1, d):
                a, b = X[:, i, k], XT[:, i, k]
                both = np.concatenate([a, b])
                scale = float(np.max(np.abs(both[np.isfinite(both)]))) if np.isfinite(both).any() else 0.0
                diff = np.abs(a - b)
                if scale > 0:
                    asym.setdefault((i, k), {})[name] = (float(np.max(diff[np.isfinite(diff)])) / scale
                                                         if np.isfinite(diff).any() else None)
        with np.errstate(invalid="ignore"):
            sym = np.where(np.isfinite(X) & np.isfinite(XT), 0.5 * (X + XT), np.where(np.isfinite(X), X, XT))
        setattr(data, name, sym)
    ai = data.ainf
    data.ainf = np.where(np.isfinite(ai) & np.isfinite(ai.T), 0.5 * (ai + ai.T), np.where(np.isfinite(ai), ai, ai.T))
    return asym


LONG_WAVE_KL = 0.05        # k L below which the long-wave limit of the surge excitation holds
LONG_WAVE_AGREEMENT = 0.01  # the estimates of the lowest points agree within 1 %


def inferred_rigid_body_mass(ds: xr.Dataset):
    """M_RB (6, 6) of a single freely floating body that the dataset gives no inertia for, from
    the physics of the data: in long waves (k L << 1) the surge excitation is G. I. Taylor's
    F1 = (rho V + A11) times the horizontal fluid acceleration, omega^2 cos(beta) / tanh(k h) per
    unit amplitude (uniform over the draft to O(k L tanh k h); deep water: tanh = 1), so the
    displaced mass is |F1| tanh(k h) / (omega^2 |cos beta|) - A11 on the lowest frequencies, and a
    freely floating body weighs what it displaces: m on the translations. The
    rotational inertia and the centre of gravity are not in the data: the rotations keep M_RB = 0
    (their fluid inertia alone) and the centre of gravity is taken at the reference point.

    Returns (M (6, 6), note), or (None, reason) where the data do not let it be inferred
    (several bodies, no long-wave frequencies, no excitation, estimates that disagree)."""
    from ..constants import SEAWATER_DENSITY
    from ..transforms import dispersion_parameters, wavenumber

    if ds.sizes[INFLUENCED] != 6:
        return None, "several bodies: no rigid-body mass inferred"
    if "excitation_force" not in ds or "added_mass" not in ds:
        return None, "no excitation force: no rigid-body mass inferred"
    omega = np.asarray(ds[OMEGA].values, float)
    depth, g = dispersion_parameters(ds)
    rho = float(ds["rho"].values) if "rho" in ds else SEAWATER_DENSITY
    C = np.asarray(ds["hydrostatic_stiffness"].values, float).reshape(-1, 6, 6)[0] if "hydrostatic_stiffness" in ds \
        else np.zeros((6, 6))
    L = max(length_scale(ds)[0], np.sqrt(max(C[2, 2], 0.0) / (rho * g)))   # the waterplane's size at least
    k = wavenumber(omega, depth, g)
    use = np.flatnonzero(k * L <= LONG_WAVE_KL)[:4]
    if use.size < 2:
        return None, "no long-wave frequencies (k L <= 0.05) in the data: no rigid-body mass inferred"
    F = ds["excitation_force"]
    F = F.isel({SPEED: 0}) if SPEED in F.dims else F
    beta = np.asarray(F[DIRECTION].values, float)
    b = int(np.argmax(np.abs(np.cos(beta))))
    F1 = np.abs(F.transpose(OMEGA, DIRECTION, INFLUENCED).values[use, b, 0])
    A = ds["added_mass"]
    A = A.isel({SPEED: 0}) if SPEED in A.dims else A
    A11 = np.asarray(A.transpose(OMEGA, ...).values, float).reshape(omega.size, -1, 6, 6)[use, 0, 0, 0]
    shallow = np.tanh(k[use] * depth) if np.isfinite(depth) else 1.0
    m = F1 * shallow / (omega[use] ** 2 * abs(np.cos(beta[b]))) - A11
    if not (np.all(m > 0) and np.ptp(m) <= LONG_WAVE_AGREEMENT * m.mean()):
        return None, "the long-wave surge excitation does not give one displaced mass: no rigid-body mass inferred"
    mass = float(m[0])
    M = np.zeros((6, 6))
    M[0, 0] = M[1, 1] = M[2, 2] = mass
    return M, (f"no inertia matrix: M_RB inferred, a freely floating body's displaced mass {mass:.5g} kg from the "
               f"long-wave surge excitation (|F1| tanh(kh)/(w^2 |cos beta|) - A11 at {omega[use[0]]:.3g} rad/s) on the "
               "translations; rotational inertia unknown: 0 (the rotations' fluid inertia alone)")


def estimated_entries(ds: xr.Dataset) -> dict:
    """Couplings whose A/B were estimated by an import step (e.g. the strip-theory surge
    estimate of ``formats/veres.md`` §8 item 8), from the ``completion_steps`` records:
    {(i, k): description}."""
    try:
        steps = json.loads(ds.attrs.get("completion_steps", "[]"))
    except (TypeError, ValueError):
        steps = []
    dofs = [str(d) for d in ds[INFLUENCED].values]
    out = {}
    for step in steps if isinstance(steps, list) else []:
        text = json.dumps(step).lower()
        if "surge" in text and ("a11" in text or "b11" in text or "estimate" in text):
            for i, d in enumerate(dofs):
                if d.endswith("Surge"):
                    out[(i, i)] = str(step.get("step", step.get("name", "surge estimate"))) \
                        if isinstance(step, dict) else "surge estimate"
    return out


def _nanmax0(x: np.ndarray, axis=0) -> np.ndarray:
    """nanmax that gives 0 (not a warning) where everything is NaN."""
    finite = np.isfinite(x)
    return np.where(finite.any(axis=axis), np.max(np.where(finite, x, -np.inf), axis=axis), 0.0)


def significance(data: SpeedData, scale: np.ndarray, pairs, eps_d=EPS_DIAGONAL, eps_o=EPS_OFF_DIAGONAL) -> dict:
    """For each pair: the scaled max |B_ik| and max omega |A_ik - A_ref| relative to the largest
    diagonal, and whether the coupling is negligible (§3.2). A_ref = A(inf) if known, else the mean.

    The decision rests on B: K(t) = (2/pi) int B cos, so a negligible B means a negligible
    kernel whatever A does (Kramers-Kronig); §3.2 also asks for A to be negligible, but on real
    data (WAMIT's two-body RM3) an A_ik that varies while B_ik is numerical noise is mesh noise or
    an inconsistent A(inf), not fluid memory, and fitting it gives meaningless models. Such
    couplings are skipped with ``A_not_negligible`` set, for the report."""
    S = scale[:, None] * scale[None, :]
    Bs = np.abs(data.B - data.binf) * S[None]
    finite = np.isfinite(data.A)
    count = finite.sum(axis=0)
    mean = np.where(count > 0, np.where(finite, data.A, 0.0).sum(axis=0) / np.maximum(count, 1), 0.0)
    Aref = np.where(np.isfinite(data.ainf), data.ainf, mean)
    Ks = np.abs(data.omega[:, None, None] * (data.A - Aref[None])) * S[None]
    bmax, kmax = _nanmax0(Bs), _nanmax0(Ks)
    diag_b, diag_k = float(np.max(np.diag(bmax))), float(np.max(np.diag(kmax)))
    out = {}
    for i, k in pairs:
        eps = eps_d if i == k else eps_o
        rb = bmax[i, k] / diag_b if diag_b > 0 else 0.0
        rk = kmax[i, k] / diag_k if diag_k > 0 else 0.0
        out[(i, k)] = {"B_relative": float(rb), "A_relative": float(rk), "negligible": bool(rb <= eps),
                       "A_not_negligible": bool(rb <= eps < rk)}
    return out
