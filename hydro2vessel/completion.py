"""Completion steps: pure functions that fill in or add what a source does not give, each recorded
in ``history`` and, with its parameters, in the ``completion_steps`` attribute.

:func:`estimate_surge` (strip-theory surge added mass and damping), :func:`remove_equilibrium_residues`
(restoring terms of a body slightly out of equilibrium) and :func:`add_viscous_damping` (linear
viscous damping from time constants and damping ratios). The import pipeline's finishing step
(:func:`hydro2vessel.formats.finish.finish`) calls them.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import xarray as xr

from . import dataset as dsm
from . import transforms
from .errors import ConventionError

SURGE_METHODS = ("none", "soding")
SODING_COEFFICIENT = 2.7


# ---------------------------------------------------------------------------------------------
# strip-theory surge terms
# ---------------------------------------------------------------------------------------------
def _dof_index(ds: xr.Dataset, mode: str) -> int:
    labels = [str(d) for d in ds[dsm.INFLUENCED].values]
    if mode not in labels:
        raise ConventionError(f"no {mode} DOF in this dataset (single rigid body needed)")
    return labels.index(mode)


def estimate_surge(ds: xr.Dataset, method: str = "soding") -> xr.Dataset:
    """Fill the surge added mass and damping that strip theory does not compute (a model assumption).

    ``"soding"`` (the estimate MSS ``veres2vessel`` uses, Söding 1982):
    A11(0) = 2.7 rho V^(5/3) / Lpp^2 (V displaced volume, m3), alpha = A11(0) / A22(omega_1) at the
    lowest frequency omega_1, then A11(omega) = alpha A22(omega) and B11(omega) = alpha B22(omega)
    per forward speed (and heading where A depends on it). The surge couplings A13, A15, B13, B15
    (and transposes) that strip theory also leaves out are set to 0 about the current reference
    point (as MSS does). Only entries that are missing (NaN) are filled; values a source computed
    are kept. Units: A kg, B kg/s.
    """
    if method not in SURGE_METHODS or method == "none":
        raise ConventionError(f"unknown surge estimate {method!r}; use one of {', '.join(SURGE_METHODS[1:])}")
    if "added_mass" not in ds:
        dsm.add_history(ds, "surge estimate skipped: no added mass in the dataset")
        return ds
    surge, sway = _dof_index(ds, "Surge"), _dof_index(ds, "Sway")
    heave, pitch = _dof_index(ds, "Heave"), _dof_index(ds, "Pitch")
    A = ds["added_mass"]
    a11 = A.isel({dsm.INFLUENCED: surge, dsm.RADIATING: surge})
    if np.isfinite(a11.values).any():
        dsm.add_history(ds, "surge estimate skipped: the source provides A11")
        return ds
    rho = float(ds.variables["rho"].values)
    volume = float(ds.variables["displacement_volume"].values) if "displacement_volume" in ds else np.nan
    volume_source = "displacement_volume"
    if not np.isfinite(volume) and "mass" in ds:
        volume, volume_source = float(ds.variables["mass"].values) / rho, "mass / rho"
    lpp = float(ds.variables["Lpp"].values) if "Lpp" in ds else np.nan
    if not (np.isfinite(volume) and np.isfinite(lpp) and volume > 0 and lpp > 0):
        raise ConventionError("the Söding surge estimate needs the displaced volume and Lpp")
    a11_zero = SODING_COEFFICIENT * rho * volume ** (5.0 / 3.0) / lpp**2
    a22 = A.isel({dsm.INFLUENCED: sway, dsm.RADIATING: sway})
    alpha = a11_zero / a22.isel({dsm.OMEGA: 0})
    out = ds.copy()
    couplings = [(surge, heave), (heave, surge), (surge, pitch), (pitch, surge)]
    for name, sway_term in (("added_mass", a22), ("radiation_damping", None)):
        if name not in out:
            continue
        var = out[name].copy(deep=True)
        ref = sway_term if sway_term is not None else var.isel({dsm.INFLUENCED: sway, dsm.RADIATING: sway})
        values = var.values
        i_in, i_rad = var.dims.index(dsm.INFLUENCED), var.dims.index(dsm.RADIATING)
        estimate = (alpha * ref).transpose(*[d for d in var.dims if d not in (dsm.INFLUENCED, dsm.RADIATING)]).values
        index: list[Any] = [slice(None)] * values.ndim
        index[i_in], index[i_rad] = surge, surge
        current = values[tuple(index)]
        values[tuple(index)] = np.where(np.isnan(current), estimate, current)
        for i, j in couplings:
            index[i_in], index[i_rad] = i, j
            current = values[tuple(index)]
            values[tuple(index)] = np.where(np.isnan(current), 0.0, current)
        out[name] = var.copy(data=values)
    formula = ("A11(omega) = alpha A22(omega), B11(omega) = alpha B22(omega), alpha = A11(0) / A22(omega_1), "
               f"A11(0) = {SODING_COEFFICIENT} rho V^(5/3) / Lpp^2 (Soding 1982; MSS veres2vessel); "
               "A13 = A15 = B13 = B15 = 0 (and transposes) about the reference point")
    point = np.asarray(out["reference_point"].values, float).tolist()
    alpha_values = np.atleast_1d(alpha.values).ravel()
    dsm.record_step(out, "completion_steps", {
        "step": "surge_added_mass_damping", "method": "soding", "model_assumption": True, "formula": formula,
        "A11_zero_frequency_kg": a11_zero, "alpha": alpha_values.tolist(), "alpha_dims": list(alpha.dims),
        "omega_1_rad_s": float(ds[dsm.OMEGA].values[0]), "displacement_volume_m3": volume,
        "volume_from": volume_source, "Lpp_m": lpp, "reference_point_m": point})
    for name in ("added_mass", "radiation_damping"):
        if name in out:
            out.attrs[f"{name}_surge_source"] = "estimated:soding (model assumption; see completion_steps)"
    dsm.add_history(out, f"surge added mass/damping estimated (Söding, as MSS): A11(0) = {a11_zero:.6g} kg, "
                         f"alpha = {', '.join(f'{a:.6g}' for a in alpha_values[:4])}"
                         f"{' ...' if alpha_values.size > 4 else ''}; A13 = A15 = 0 about "
                         f"({point[0]:.6g}, {point[1]:.6g}, {point[2]:.6g}) m")
    return out


# ---------------------------------------------------------------------------------------------
# equilibrium residues of the restoring matrix
# ---------------------------------------------------------------------------------------------
RESIDUE_TOLERANCE = 0.01  # implied CG-CB horizontal offset, as a fraction of the body length scale
RESIDUE_ENTRIES = ((3, 5), (4, 5))  # (Roll, Yaw), (Pitch, Yaw) within each body's 6x6 block
ROUND_OFF = 1e-9  # entries below this fraction of the body's largest restoring term are left as they are


def remove_equilibrium_residues(ds: xr.Dataset, tolerance: float = RESIDUE_TOLERANCE) -> xr.Dataset:
    """Zero the restoring terms that only a body out of equilibrium has: C(4,6) and C(5,6).

    A yaw rotation psi about the vertical through the reference point o moves the centre of
    buoyancy and the centre of gravity sideways by psi (x - x_o) and forwards by -psi (y - y_o); the
    vertical buoyancy and weight then give the roll and pitch moments

        C(4,6) psi = g [rho V x_b - m x_g - (rho V - m) x_o] psi,
        C(5,6) psi = g [rho V y_b - m y_g - (rho V - m) y_o] psi     (up to the axes' signs),

    and no yaw moment from roll or pitch (C(6,4) = C(6,5) = 0). Both vanish about every point when
    the body floats in equilibrium (rho V = m, x_b = x_g, y_b = y_g), the state the linear model is
    about; WAMIT's .hst writes them from the input CG and the panel CB, so they carry the small
    mismatch of the two (the MSS tanker: C(4,6) = -3.77e6 N m/rad, x_g - x_b = 4 mm). Left in,
    that residue has no counterpart in C(6,4): ``symmetrise_restoring`` would then make the
    roll-yaw restoring indefinite with C(6,6) = 0, an unstable model.

    Rule: per free-floating body (restoring with gravity), when |C(4,6)| and |C(5,6)| divided by
    m g — the horizontal offset e they imply, m from the inertia matrix — are at most ``tolerance``
    times the length scale (Lpp, else V^(1/3)), they are residues and set to 0; the values, e and
    the threshold are recorded (``history``, ``completion_steps``). A larger e means the data
    describe a body far from equilibrium (check the CG and the mass): the terms are kept and a
    ConventionWarning says so. Other asymmetric restoring (moorings, ``external_stiffness``) is
    never touched.
    """
    from .physics import length_scale

    if "hydrostatic_stiffness" not in ds or "inertia_matrix" not in ds:
        return ds
    if ds.attrs.get("restoring_includes_gravity") == "false" or transforms._has_generalised_modes(ds):
        return ds  # without the weight terms C(4,6) is -rho g V x_b, not a residue
    C = np.array(ds.variables["hydrostatic_stiffness"].values, float)
    M = ds.variables["inertia_matrix"].values
    g = float(ds.variables["g"].values) if "g" in ds else transforms.STANDARD_GRAVITY
    limit = tolerance * length_scale(ds)
    labels = [str(d) for d in ds[dsm.INFLUENCED].values]
    zeroed: dict[str, dict] = {}
    kept: dict[str, dict] = {}
    for b in range(C.shape[0] // 6):
        weight = float(M[6 * b, 6 * b]) * g
        block = C[6 * b:6 * b + 6, 6 * b:6 * b + 6]
        round_off = ROUND_OFF * np.nanmax(np.abs(block)) if np.isfinite(block).any() else 0.0
        for i, j in RESIDUE_ENTRIES:
            i, j = 6 * b + i, 6 * b + j
            value = C[i, j]
            if not np.isfinite(value) or abs(value) <= round_off or not weight > 0:
                continue  # zero to the source's round-off: nothing to remove
            offset = abs(value) / weight
            entry = {"value": float(value), "implied_offset_m": offset}
            (zeroed if offset <= limit else kept)[f"{labels[i]}-{labels[j]}"] = entry
    if kept:
        text = ", ".join(f"{k} = {v['value']:.4g} (offset {v['implied_offset_m']:.3g} m)" for k, v in kept.items())
        warnings.warn(f"the restoring matrix describes a body out of equilibrium: {text} exceed the residue "
                      f"threshold {limit:.3g} m ({tolerance:g} of the length scale); kept as given — check the "
                      "centre of gravity and the mass", transforms.ConventionWarning, stacklevel=3)
        dsm.add_history(ds, f"warning: restoring terms of a body out of equilibrium kept: {text}")
    if not zeroed:
        return ds
    out = ds.copy()
    for key in zeroed:
        i, j = (labels.index(part) for part in key.split("-"))
        C[i, j] = 0.0
    out["hydrostatic_stiffness"] = ds["hydrostatic_stiffness"].copy(data=C)
    dsm.record_step(out, "completion_steps", {
        "step": "equilibrium_residues", "rule": "C(4,6), C(5,6) = g (rho V x_b - m x_g), g (rho V y_b - m y_g) "
        "about the reference point vanish in equilibrium; zeroed when |C|/(m g) <= threshold",
        "threshold_m": limit, "tolerance_of_length": tolerance, "zeroed": zeroed,
        "reference_point_m": np.asarray(out["reference_point"].values, float).ravel().tolist()})
    dsm.add_history(out, "equilibrium residues of the restoring zeroed: " + ", ".join(
        f"{k} = {v['value']:.6g} (implied CG-CB offset {1e3 * v['implied_offset_m']:.3g} mm)" for k, v in zeroed.items())
        + f"; threshold {limit:.3g} m")
    return out


# ---------------------------------------------------------------------------------------------
# viscous damping
# ---------------------------------------------------------------------------------------------
TIME_CONSTANT_DOFS = ("Surge", "Sway", "Yaw")
DAMPING_RATIO_DOFS = ("Heave", "Roll", "Pitch")


def _diagonal_curve(ds: xr.Dataset, names, k: int) -> np.ndarray:
    """Sum of the (k, k) entries of ``names`` per (forward_speed, omega); missing entries count as
    0, headings are averaged where a term depends on them."""
    total = np.zeros((ds.sizes[dsm.SPEED], ds.sizes[dsm.OMEGA]))
    for name in names:
        if name not in ds:
            continue
        var = ds[name].isel({dsm.INFLUENCED: k, dsm.RADIATING: k}).fillna(0.0)
        if dsm.DIRECTION in var.dims:
            var = var.mean(dsm.DIRECTION)
        var = var.broadcast_like(xr.DataArray(total, dims=(dsm.SPEED, dsm.OMEGA),
                                              coords={dsm.SPEED: ds[dsm.SPEED], dsm.OMEGA: ds[dsm.OMEGA]}))
        total = total + var.transpose(dsm.SPEED, dsm.OMEGA).values
    return total


MASS_TERMS = ("inertia_matrix", "added_mass", "added_mass_additional", "external_mass")
STIFFNESS_TERMS = ("hydrostatic_stiffness", "hydrostatic_stiffness_additional", "external_stiffness")


def natural_frequency(omega: np.ndarray, mass: np.ndarray, stiffness: np.ndarray) -> tuple[float, str]:
    """The lowest omega_n solving omega^2 M(omega) = C(omega), M and C interpolated linearly on the
    grid (rad/s). Returns the root and a note when it lies outside the grid (then the edge values
    are used)."""
    stiffness = np.broadcast_to(np.asarray(stiffness, float), omega.shape)
    if not np.all(stiffness > 0):
        raise ConventionError(f"no natural frequency: the restoring is {stiffness.min():.6g} (not positive)")
    residual = omega**2 * mass - stiffness
    sign_change = np.nonzero(np.diff(np.sign(residual)) != 0)[0]
    if sign_change.size:
        k = int(sign_change[0])
        w0, w1 = omega[k], omega[k + 1]

        def f(w):
            return w**2 * np.interp(w, omega, mass) - np.interp(w, omega, stiffness)

        for _ in range(60):   # bisection inside the grid bracket
            wm = 0.5 * (w0 + w1)
            if np.sign(f(wm)) == np.sign(f(w0)):
                w0 = wm
            else:
                w1 = wm
        return 0.5 * (w0 + w1), ""
    edge = 0 if residual[0] > 0 else -1
    return (float(np.sqrt(stiffness[edge] / mass[edge])),
            f"natural frequency outside the frequency grid: M and C at {omega[edge]:.4g} rad/s used")


def add_viscous_damping(ds: xr.Dataset, *, time_constants: dict | None = None,
                        damping_ratios: dict | None = None) -> xr.Dataset:
    """Add a diagonal linear viscous damping B_v (``viscous_damping``) about the reference point.

    ``time_constants`` {"Surge"/"Sway"/"Yaw": T (s)}: B_v,ii = (M_RB,ii + A_ii(omega_low)) / T_i,
    so that the undamped-by-waves velocity decays as exp(-t/T_i) (Fossen's time-constant form; A at
    the lowest frequency, or A(0) when the dataset has it; a missing A_ii counts as 0, noted).
    ``damping_ratios`` {"Heave"/"Roll"/"Pitch": zeta}: B_v,ii = 2 zeta_i omega_n M_ii(omega_n)
    = 2 zeta_i sqrt(C_ii M_ii(omega_n)), the damping that adds zeta_i of critical at the natural
    frequency omega_n^2 M_ii(omega_n) = C_ii(omega_n). Here M = M_RB + A + A_add + A_ext and
    C = C + C_add + C_ext (the totals the RAO solve uses; missing entries count as 0). Per forward
    speed; headings averaged where a term depends on them. Units: N s/m, N m s/rad. An existing
    ``viscous_damping`` is replaced (recorded).
    """
    time_constants = {k.capitalize(): v for k, v in (time_constants or {}).items() if v is not None}
    damping_ratios = {k.capitalize(): v for k, v in (damping_ratios or {}).items() if v is not None}
    for dof, value in time_constants.items():
        if dof not in TIME_CONSTANT_DOFS or not value > 0:
            raise ConventionError(f"time constants are for {', '.join(TIME_CONSTANT_DOFS)} and positive (s): "
                                  f"{dof} = {value!r}")
    for dof, value in damping_ratios.items():
        if dof not in DAMPING_RATIO_DOFS or not 0 <= value < 1:
            raise ConventionError(f"damping ratios are for {', '.join(DAMPING_RATIO_DOFS)} and in [0, 1): "
                                  f"{dof} = {value!r}")
    if "inertia_matrix" not in ds:
        raise ConventionError("viscous damping from time constants or damping ratios needs the inertia matrix")
    n = ds.sizes[dsm.INFLUENCED]
    nspeed = ds.sizes[dsm.SPEED]
    omega = ds[dsm.OMEGA].values
    Bv = np.zeros((nspeed, n, n))
    details, notes = {}, []
    for dof, T in time_constants.items():
        k = _dof_index(ds, dof)
        if "added_mass_zero_frequency" in ds and np.isfinite(ds.variables["added_mass_zero_frequency"].values[..., k, k]).all():
            mass = float(ds.variables["inertia_matrix"].values[k, k]) + ds.variables["added_mass_zero_frequency"].values[..., k, k]
            where = "A(0)"
        else:
            if "added_mass" in ds and not np.isfinite(ds.variables["added_mass"].values[..., k, k]).any():
                notes.append(f"{dof}: added mass not provided (NaN), B_v from M_RB and the other terms alone")
            mass = _diagonal_curve(ds, MASS_TERMS, k)[:, 0]
            where = f"M + A + A_add + A_ext at the lowest frequency {omega[0]:.4g} rad/s"
        Bv[:, k, k] = mass / T
        details[dof] = {"time_constant_s": T, "total_mass": np.atleast_1d(mass).tolist(), "added_mass_at": where,
                        "B_v": Bv[:, k, k].tolist()}
    for dof, zeta in damping_ratios.items():
        k = _dof_index(ds, dof)
        mass_curve = _diagonal_curve(ds, MASS_TERMS, k)
        stiffness_curve = _diagonal_curve(ds, STIFFNESS_TERMS, k)
        wn_list, mass_list, stiffness_list = [], [], []
        for v in range(nspeed):
            wn, note = natural_frequency(omega, mass_curve[v], stiffness_curve[v])
            if note:
                notes.append(f"{dof}: {note}")
            mass_n = float(np.interp(wn, omega, mass_curve[v]))
            Bv[v, k, k] = 2.0 * zeta * wn * mass_n
            wn_list.append(wn)
            mass_list.append(mass_n)
            stiffness_list.append(float(np.interp(wn, omega, stiffness_curve[v])))
        details[dof] = {"damping_ratio": zeta, "natural_frequency_rad_s": wn_list, "total_mass": mass_list,
                        "restoring": stiffness_list, "B_v": Bv[:, k, k].tolist()}
    out = ds.copy()
    replaced = "viscous_damping" in out
    out["viscous_damping"] = xr.Variable((dsm.SPEED, dsm.INFLUENCED, dsm.RADIATING), Bv,
                                         dsm.variable_attrs("viscous_damping"))
    point = np.asarray(out["reference_point"].values, float).tolist()
    dsm.record_step(out, "completion_steps", {
        "step": "viscous_damping", "model_assumption": True,
        "formula": "B_v,ii = (M_ii + A_ii) / T_i (surge, sway, yaw); "
                   "B_v,ii = 2 zeta_i omega_n (M_ii + A_ii(omega_n)) (heave, roll, pitch), diagonal",
        "reference_point_m": point, "dofs": details, "notes": notes, "replaced_previous": replaced})
    out.attrs["viscous_damping_source"] = "completion step (time constants / damping ratios; see completion_steps)"
    dsm.add_history(out, "viscous damping B_v added (diagonal, about the reference point): "
                         + ", ".join(f"{d} T = {v:g} s" for d, v in time_constants.items())
                         + ("; " if time_constants and damping_ratios else "")
                         + ", ".join(f"{d} zeta = {v:g}" for d, v in damping_ratios.items())
                         + (f" ({'; '.join(notes)})" if notes else ""))
    return out
