"""Frequency-domain physics on canonical datasets.

:func:`impedance` builds Z(omega_e) = C_tot - omega_e^2 M_tot + i omega_e B_tot and
:func:`solve_motion_rao` solves Z xi = F: the motion RAO implied by a dataset's own coefficients
(conventions §5.2). Importer tests compare it with the source code's RAOs, ``check`` reports the
difference, and the simulator's verification uses it as the frequency-domain reference.

Forward speed (conventions §6.3): a wave of frequency omega and relative direction beta meets the
vessel at the encounter frequency omega_e = omega - k U cos(beta)
(:func:`hydro2vessel.transforms.encounter_frequency`), and the vessel oscillates at omega_e. So Z is
evaluated at omega_e for every (omega, beta) pair, with the coefficients at |omega_e|:

* a matrix over omega **without** a heading dimension (3-D codes, zero-speed data, synthetic speed
  terms) is a function of the frequency of oscillation: it is interpolated at |omega_e| (linear,
  held at the band edges, where the ``encounter_outside_band`` attribute of Z reports the share);
* a matrix **with** a heading dimension (VERES at U > 0) is already tabulated at omega_e(omega,
  beta): it is used at its own (omega, beta);
* omega_e < 0 (following seas, faster than the waves): Z(omega_e) = conj Z(|omega_e|) because A and
  B are even and the system is real; the formula -omega_e^2 M + i omega_e B + C with the signed
  omega_e gives exactly that.

The force F(omega, beta) stays indexed by the wave frequency. At U = 0, omega_e = omega.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from .dataset import DIRECTION, INFLUENCED, OMEGA, RADIATING, SPEED, dof_info
from .transforms import dataset_encounter_frequency

ADDITIONAL = {"mass": "added_mass_additional", "damping": "radiation_damping_additional",
              "stiffness": "hydrostatic_stiffness_additional"}
EXTERNAL = {"mass": "external_mass", "damping": "external_damping", "stiffness": "external_stiffness"}


def _term(ds: xr.Dataset, name: str, missing: str) -> xr.DataArray | None:
    if name not in ds:
        return None
    var = ds[name]
    if missing == "zero":
        var = var.fillna(0.0)
    return var


def _sum(terms) -> xr.DataArray:
    terms = [t for t in terms if t is not None]
    total = terms[0]
    for term in terms[1:]:
        total = total + term
    return total


def interpolate_in_frequency(values: np.ndarray, grid: np.ndarray, query: np.ndarray) -> np.ndarray:
    """Linear interpolation of ``values`` (n_grid, ...) along its first axis at ``query`` (any
    shape), held at the first and last grid values outside the grid: (query.shape + values.shape[1:])."""
    grid = np.asarray(grid, float)
    query = np.asarray(query, float)
    if grid.size == 1:
        return np.broadcast_to(values[0], query.shape + values.shape[1:]).copy()
    j = np.clip(np.searchsorted(grid, query, side="right") - 1, 0, grid.size - 2)
    t = np.clip((query - grid[j]) / (grid[j + 1] - grid[j]), 0.0, 1.0)
    t = t.reshape(t.shape + (1,) * (values.ndim - 1))
    return (1.0 - t) * values[j] + t * values[j + 1]


def _at_encounter(var: xr.DataArray | None, omega_e: xr.DataArray) -> xr.DataArray | None:
    """A coefficient over omega without a heading dimension evaluated at |omega_e(U, omega, beta)|."""
    if var is None or OMEGA not in var.dims or DIRECTION in var.dims:
        return var
    rest = [d for d in var.dims if d not in (SPEED, OMEGA)]
    grid = var[OMEGA].values
    speeds = omega_e[SPEED].values
    out = []
    for s in range(speeds.size):
        v = var.isel({SPEED: s}) if SPEED in var.dims else var
        values = v.transpose(OMEGA, *rest).values
        out.append(interpolate_in_frequency(values, grid, np.abs(omega_e.isel({SPEED: s}).values)))
    coords = {d: var[d] for d in rest if d in var.coords}
    coords.update({SPEED: omega_e[SPEED], OMEGA: omega_e[OMEGA], DIRECTION: omega_e[DIRECTION]})
    return xr.DataArray(np.stack(out), dims=(SPEED, OMEGA, DIRECTION, *rest), coords=coords)


def impedance(ds: xr.Dataset, *, include_additional: bool = True, include_external: bool = True,
              include_viscous: bool = True, added_mass: xr.DataArray | None = None,
              radiation_damping: xr.DataArray | None = None, extra_damping: xr.DataArray | None = None,
              missing: str = "zero") -> xr.DataArray:
    """Z(omega_e) = C + C_add + C_ext - omega_e^2 (M_RB + A + A_add + A_ext) + i omega_e (B + B_add + B_ext + B_v).

    omega_e is the encounter frequency of each (forward speed, omega, wave direction), and the
    coefficients are taken at |omega_e| as the module docstring states; at zero speed omega_e =
    omega and Z has a heading dimension only when a coefficient has one.
    ``added_mass``/``radiation_damping`` replace the dataset's (e.g. a fitted model's A, B).
    ``missing="zero"`` treats NaN coefficients (not provided, e.g. strip-theory surge) as zero,
    as the source code did; ``"keep"`` propagates them. Dims: (forward_speed, omega,
    [wave_direction], influenced_dof, radiating_dof).
    """
    A = added_mass if added_mass is not None else _term(ds, "added_mass", missing)
    B = radiation_damping if radiation_damping is not None else _term(ds, "radiation_damping", missing)
    mass = [_term(ds, "inertia_matrix", missing), A]
    damping = [B, extra_damping]
    stiffness = [_term(ds, "hydrostatic_stiffness", missing)]
    if include_additional:
        mass.append(_term(ds, ADDITIONAL["mass"], missing))
        damping.append(_term(ds, ADDITIONAL["damping"], missing))
        stiffness.append(_term(ds, ADDITIONAL["stiffness"], missing))
    if include_external:
        mass.append(_term(ds, EXTERNAL["mass"], missing))
        damping.append(_term(ds, EXTERNAL["damping"], missing))
        stiffness.append(_term(ds, EXTERNAL["stiffness"], missing))
    if include_viscous:
        damping.append(_term(ds, "viscous_damping", missing))
    attrs = {}
    if np.any(ds[SPEED].values != 0):
        omega = dataset_encounter_frequency(ds)
        band = ds[OMEGA].values[[0, -1]]
        outside = (np.abs(omega.values) < band[0]) | (np.abs(omega.values) > band[1])
        attrs["encounter_outside_band"] = float(outside.mean())
        mass, damping, stiffness = ([_at_encounter(t, omega) for t in group] for group in (mass, damping, stiffness))
    else:
        omega = ds[OMEGA]
    Z = _sum(stiffness) - omega**2 * _sum(mass) + 1j * omega * _sum(damping)
    order = [d for d in (SPEED, OMEGA, DIRECTION) if d in Z.dims]
    Z = Z.transpose(*order, ..., INFLUENCED, RADIATING)
    Z = Z.drop_vars("encounter_omega", errors="ignore")
    Z.attrs = attrs
    return Z


def solve_motion_rao(ds: xr.Dataset, force: xr.DataArray | None = None, **options) -> xr.DataArray:
    """Motion RAO xi solving Z(omega_e) xi = F(omega, beta) (options as :func:`impedance`).

    ``force`` defaults to the dataset's ``excitation_force``. Returns a complex DataArray over
    (forward_speed, omega, wave_direction, radiating_dof), rad/m for rotations; at U > 0 the
    response oscillates at the encounter frequency omega_e of each (omega, beta).
    """
    F = ds["excitation_force"] if force is None else force
    Z = impedance(ds, **options)
    Z, F = xr.broadcast(Z, F, exclude=(INFLUENCED, RADIATING))
    dims = [d for d in Z.dims if d not in (INFLUENCED, RADIATING)]
    Zv = Z.transpose(*dims, INFLUENCED, RADIATING).values
    Fv = F.transpose(*dims, INFLUENCED).values
    xi = np.linalg.solve(Zv, Fv[..., None])[..., 0]
    coords = {d: Z[d] for d in dims if d in Z.coords}
    coords[RADIATING] = ds[RADIATING]
    out = xr.DataArray(xi, dims=dims + [RADIATING], coords=coords, name="motion_rao")
    out.attrs = {"long_name": "motion RAO solved from the dataset's coefficients", "units": ds["motion_rao"].attrs.get(
        "units", "SI (see units_by_block)") if "motion_rao" in ds else "SI (see units_by_block)"}
    return out.transpose(SPEED, OMEGA, DIRECTION, RADIATING, missing_dims="ignore")


def rao_relative_errors(reference: xr.DataArray, candidate: xr.DataArray, significance: float = 0.1) -> dict:
    """Relative errors |candidate - reference| / |reference| per DOF, over the components whose
    amplitude is at least ``significance`` of that DOF's peak: {dof: 1-D array}."""
    out = {}
    for dof in reference[RADIATING].values:
        ref = np.abs(reference.sel({RADIATING: dof}).values)
        err = np.abs((candidate - reference).sel({RADIATING: dof}).values)
        peak = np.nanmax(ref) if np.isfinite(ref).any() else 0.0
        mask = ref >= significance * peak if peak > 0 else np.zeros_like(ref, bool)
        if mask.any():
            out[str(dof)] = err[mask] / ref[mask]
    return out


def rao_agreement(reference: xr.DataArray, candidate: xr.DataArray, significance: float = 0.1) -> dict:
    """Relative error |candidate - reference| / |reference| per DOF, over components whose
    amplitude is at least ``significance`` of that DOF's peak. Returns {dof: (median, max)}."""
    return {dof: (float(np.median(rel)), float(np.max(rel)))
            for dof, rel in rao_relative_errors(reference, candidate, significance).items()}


NO_LENGTH = "none (L = 1 m: no Lpp or displaced volume in the dataset)"


def length_scale_and_source(ds: xr.Dataset) -> tuple[float, str]:
    """(L in m, where it came from) for unit-consistent comparisons (fluid-memory §3.2): rotations
    are compared with translations as L x angle. The first that exists, finite and positive:

    1. the ``Lpp`` variable (several bodies: the largest) -> ``"Lpp"``;
    2. the cube root of the ``displacement_volume`` variable (several bodies: the largest) ->
       ``"displacement_volume"``;
    3. the ``Lpp`` attribute (particulars recorded as attributes) -> ``"Lpp"``;
    4. 1 m -> :data:`NO_LENGTH` (no length in the dataset: the comparison is in the data's units).

    Entries that are NaN (a body without particulars) are skipped, not fatal. ``check``, ``fit``,
    the fit's acceptance and the control models all use this one function."""
    for name, power in (("Lpp", 1.0), ("displacement_volume", 1.0 / 3.0)):
        if name in ds:
            values = np.atleast_1d(np.asarray(ds[name].values, float))
            values = values[np.isfinite(values) & (values > 0)]
            if values.size:
                return float(values.max() ** power), name
    try:
        L = float(ds.attrs.get("Lpp", np.nan))
    except (TypeError, ValueError):
        L = np.nan
    if np.isfinite(L) and L > 0:
        return L, "Lpp"
    return 1.0, NO_LENGTH


def length_scale(ds: xr.Dataset) -> float:
    """L (m) of :func:`length_scale_and_source`."""
    return length_scale_and_source(ds)[0]


def unit_consistent_factors(ds: xr.Dataset, L: float | None = None) -> np.ndarray:
    """Per-DOF factors f making matrix entries f_i X_ij f_j comparable across DOFs
    (fluid-memory §3.2): 1 for translations, 1/L for rotations (L from :func:`length_scale`
    unless given)."""
    L = length_scale(ds) if L is None else L
    return np.array([1.0 / L if d.rigid is not None and d.rigid >= 3 else 1.0 for d in dof_info(ds[INFLUENCED].values)])
