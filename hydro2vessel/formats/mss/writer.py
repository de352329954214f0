"""The Marine Systems Simulator's MAT-files: ``vessel`` (``<name>.mat``) and ``vesselABC``
(``<name>ABC.mat``), as MSS's ``wamit2vessel``/``veres2vessel`` and ``vessel2ss`` write them
(``docs/formats/mss.md``).

MSS uses the canonical axes, time convention, units and wave direction, so the export is mostly a
relabelling. What it does (formats/mss.md §1, §4):

* moves everything to CO, phase reference included (conventions §8), when the dataset is elsewhere;
* puts the RAOs on MSS's 36 headings 0:10:350 deg (copied when the data have exactly those,
  otherwise interpolated periodically in Re/Im, as MSS's own loaders do) and into 10 speed slots;
* WAMIT style (A(inf) computed): ``freqs = [0, w_1..w_N, 10]`` with A(0) in the first slot (when
  computed) and A(inf) at the placeholder 10 rad/s; VERES style: ``freqs = [w_1..w_N]``;
* ``main.CG``/``main.CB`` third component = height above keel (T - z), drift cells surge, sway, yaw;
* doubles only, row vectors, MSS's field names and field order.

``mss_compat=True`` reproduces MSS's known defects (formats/mss.md §5; for VERES data formats/veres.md
§9: RAOs and drift left at the VERES motion reference point (D2), the yaw drift copied when mirrored
(D3), the roll damping of one heading block (D4), k_ii about the VERES point (D6), Minv with
A(w_max) (D8)) and its interactive defaults (viscous damping, the GM_L approximation) only to
compare bit for bit with MSS-made files; never for use.

VERES-origin data also get ``vessel.roll`` (the .re7 roll-damping line), GM_T, GM_L and C_B from
the .hyd, and veres2vessel's ``Lwl := Lpp``, ``S := B (Lpp + 2 T)`` (VERES gives neither).

The ``vesselABC`` part takes per-coupling transfer functions ``{(i, k): (numerator, denominator)}``
(0-based DOF indices, coefficients in descending powers of s) and realises them in the
controllable canonical form of MATLAB's ``tf2ss``, as ``vessel2ss`` does.
:func:`transfer_functions_from_fit` reads them from the per-coupling results of
:func:`hydro2vessel.fitting.fit` (numerator, denominator, status); a dataset that carries only an
assembled model (``radiation_model_A/B/C``) is split into its SISO blocks
(:func:`transfer_functions_from_dataset`). The cells follow ``vessel2ss``: a model where there is
one; the scalar 0 for a coupling with no data (strip-theory 13, 15) and for a coupling MSS's DP
model wires that has no model (negligible, as ``vessel2ss`` writes zero data); ``[]`` for the
couplings MSS never computes.
"""

from __future__ import annotations

import os
import warnings
from typing import Any, cast

import numpy as np
import xarray as xr

from ... import transforms
from ...dataset import DIRECTION, INFLUENCED, OMEGA, PEAK, RADIATING, SPEED, dof_info
from ...errors import ConventionError
from ...io import atomic_path

from .conventions import (  # noqa: F401 - the tables of conventions.py, as the writer's names
    MSS_HEADINGS_DEG,
    MSS_HEADINGS,
    INFINITY_PLACEHOLDER,
    SPEED_SLOTS,
    DRIFT_DOFS,
    MSS_VISCOUS_TIME_CONSTANTS,
    MSS_ROLL_DAMPING_RATIOS,
    MAX_HEADING_GAP_DEG,
    SOURCE_HYDROSTATICS,
    ROLL_DAMPING,
    ROLL_HEADING,
    MSS_ROLL_HEADING,
    SIMULINK_COUPLINGS,
    _ORDER,
    _MAIN_ORDER,
    _RAO_ORDER,
    _DRIFT_ORDER, height_above_keel)


# ---------------------------------------------------------------------------------------------
# small helpers
# ---------------------------------------------------------------------------------------------
def _row(values) -> np.ndarray:
    return np.asarray(values, dtype=np.float64).reshape(1, -1)


def _scalar(value) -> np.float64:
    return np.float64(value)


def _cell(items, shape) -> np.ndarray:
    cell = np.empty(shape, dtype=object)
    for index, item in zip(np.ndindex(shape), items):
        cell[index] = item
    return cell


def wrap_phase(phase) -> np.ndarray:
    """Phase wrapped to (-pi, pi] (rad)."""
    wrapped = np.angle(np.exp(1j * np.asarray(phase, float)))
    return np.where(wrapped <= -np.pi, np.pi, wrapped)


def source_style(ds: xr.Dataset) -> str:
    """``"veres"`` for strip-theory (ShipX VERES) origin, ``"wamit"`` otherwise: it decides the
    field order and the drift cell layout (1x6 for VERES, 1x3 otherwise)."""
    code = str(ds.attrs.get("source_code", "")).lower()
    return "veres" if ("veres" in code or "shipx" in code) else "wamit"


def _finite(ds: xr.Dataset, name: str) -> bool:
    return name in ds and bool(np.isfinite(np.asarray(ds[name].values, float)).all())


def _value(ds: xr.Dataset, name: str, what: str) -> float:
    if not _finite(ds, name):
        raise ConventionError(f"MSS needs {what} ({name}); give it with the particulars "
                              "('hydro2vessel template particulars')")
    return float(ds[name].values)


def _zero_nan(array: np.ndarray, what: str, log: list) -> np.ndarray:
    array = np.asarray(array)
    array = array.astype(np.complex128 if np.iscomplexobj(array) else np.float64)
    missing = np.isnan(array)
    if missing.any():
        warnings.warn(f"{what}: {int(missing.sum())} value(s) not provided by the source (NaN) are "
                      "written as 0, because MSS cannot use NaN", stacklevel=3)
        log.append(f"{what}: NaN written as 0")
        array = np.where(missing, 0.0, array)
    return array


# ---------------------------------------------------------------------------------------------
# preparing the dataset: one body, CO, MSS's headings
# ---------------------------------------------------------------------------------------------
def _require_single_rigid_body(ds: xr.Dataset) -> None:
    dofs = dof_info(ds[INFLUENCED].values)
    if len(dofs) != 6 or [d.rigid for d in dofs] != list(range(6)) or dofs[0].body is not None:
        raise ConventionError("MSS's vessel structure holds one rigid body with 6 DOFs; this dataset has "
                              f"DOFs {[d.label for d in dofs]}")


def to_co(ds: xr.Dataset, log: list) -> xr.Dataset:
    """The dataset with every matrix, RAO and phase referred to CO (formats/mss.md §4.3)."""
    ref = np.asarray(ds["reference_point"].values, float) if "reference_point" in ds else np.zeros(3)
    phase = np.asarray(ds["phase_reference_point"].values, float) if "phase_reference_point" in ds else np.zeros(3)
    if np.all(np.abs(ref) < 1e-12) and np.all(np.abs(phase[:2]) < 1e-12):
        return ds
    if any(str(v).startswith("radiation_model_") for v in ds.data_vars):
        raise ConventionError("the dataset is not at CO and carries a fitted radiation model, which cannot be "
                              "moved: move the unfitted dataset to CO ('hydro2vessel convert --reference co'), "
                              "fit again, then export")
    log.append(f"moved from {ds.attrs.get('reference_point_name', 'the reference point')} at "
               f"{np.round(ref, 6).tolist()} m to CO (phase reference included)")
    return transforms.move_reference_point(ds, "co")


def _periodic_gap_deg(beta: np.ndarray) -> float:
    if beta.size == 0:
        return 360.0
    b = np.sort(np.mod(beta, 2 * np.pi))
    return float(np.degrees(np.max(np.diff(np.concatenate([b, [b[0] + 2 * np.pi]])))))


def _headings_complete(ds: xr.Dataset, log: list) -> xr.Dataset:
    """Mirror a half circle for a symmetric hull; refuse data MSS's grid cannot be filled from."""
    beta = ds[DIRECTION].values
    if _periodic_gap_deg(beta) > MAX_HEADING_GAP_DEG and ds.attrs.get("hull_symmetry") == "xz":
        ds = transforms.mirror_headings(ds)
        log.append("headings mirrored for the port/starboard-symmetric hull (conventions §9)")
        beta = ds[DIRECTION].values
    gap = _periodic_gap_deg(beta)
    if gap > MAX_HEADING_GAP_DEG:
        raise ConventionError(
            f"MSS needs wave loads over the full circle of headings; the data have {beta.size} heading(s) "
            f"({', '.join(f'{b:g}' for b in np.round(np.degrees(beta), 3))} deg) with a gap of {gap:.0f} deg"
            + ("" if ds.attrs.get("hull_symmetry") == "xz" else " and the hull is not declared symmetric"))
    return ds


def periodic_interpolation_weights(beta, target):
    """Indices (lo, hi) into ``beta`` and weights w so that x(target) = (1 - w) x[lo] + w x[hi]:
    linear interpolation, periodic over 2 pi (``beta`` ascending in [0, 2 pi))."""
    return transforms.periodic_heading_weights(beta, target)


def on_mss_headings(values: np.ndarray, beta: np.ndarray, axis: int) -> tuple[np.ndarray, bool]:
    """Values over the data headings (along ``axis``) on MSS's 0:10:350 grid: copied when the data
    have exactly those headings, otherwise interpolated linearly and periodically (Re and Im
    separately for complex values). Returns (values, interpolated)."""
    if beta.size == MSS_HEADINGS.size and np.allclose(beta, MSS_HEADINGS, atol=transforms.HEADING_TOL):
        return values, False
    lo, hi, w = periodic_interpolation_weights(beta, MSS_HEADINGS)
    shape = [1] * values.ndim
    shape[axis] = w.size
    w = w.reshape(shape)
    return (1 - w) * np.take(values, lo, axis=axis) + w * np.take(values, hi, axis=axis), True


# ---------------------------------------------------------------------------------------------
# the vessel structure
# ---------------------------------------------------------------------------------------------
def _frequency_grid(ds: xr.Dataset, ainf_slot: str, a0_slot: str, log: list):
    """(data frequency indices, WAMIT style?, A(0) slot?) following formats/mss.md §4.1."""
    omega = ds[OMEGA].values
    keep = np.nonzero(omega < INFINITY_PLACEHOLDER)[0]
    if keep.size < omega.size:
        warnings.warn(f"{omega.size - keep.size} frequency(ies) at or above {INFINITY_PLACEHOLDER:g} rad/s left out of "
                      "vessel.freqs: MSS keeps A(inf) at that placeholder", stacklevel=3)
        log.append(f"A, B: frequencies >= {INFINITY_PLACEHOLDER:g} rad/s dropped")
    ainf_name, ainf_source = _source_ainf(ds)
    has_ainf = _finite(ds, ainf_name)
    if ainf_slot not in ("computed", "estimated", "none"):
        raise ValueError("ainf_slot must be 'computed', 'estimated' or 'none'")
    wamit_style = has_ainf and (ainf_source == "computed" if ainf_slot == "computed" else ainf_slot == "estimated")
    if ainf_slot == "estimated" and wamit_style and ainf_source != "computed":
        log.append(f"WAMIT-style grid forced with the estimated A(inf) ({ainf_source})")
    a0_source = str(ds.attrs.get("added_mass_zero_frequency_source", "missing"))
    zero_slot = False
    if wamit_style:
        has_a0 = _finite(ds, "added_mass_zero_frequency")
        if has_a0 and (a0_source == "computed" or (a0_slot == "estimated" and a0_source.startswith("estimated"))):
            zero_slot = True
            if a0_source != "computed":
                log.append(f"A(0) slot written from the estimated A(0) ({a0_source})")
        else:
            warnings.warn("A(0) is not known: vessel.freqs has no zero slot (vessel2ss needs only the infinity "
                          "slot; viscous.m and DPperiods.m will take A(w_1) as the low-frequency value)",
                          stacklevel=3)
            log.append("no A(0) slot")
    return keep, wamit_style, zero_slot


def _source_ainf(ds: xr.Dataset) -> tuple[str, str]:
    """(variable, source) of the data's A(inf) for vessel.A: a fitted dataset keeps the source's
    in ``added_mass_infinite_frequency_of_source`` when the fit replaced some entries by its own
    (vesselABC's MA is the fit's)."""
    if "added_mass_infinite_frequency_of_source" in ds:
        var = ds["added_mass_infinite_frequency_of_source"]
        return str(var.name), str(var.attrs.get("source", "computed"))
    return "added_mass_infinite_frequency", str(ds.attrs.get("added_mass_infinite_frequency_source", "missing"))


def _speed_block(var: xr.DataArray, log: list) -> xr.DataArray:
    """A or B without a heading dimension: the 90 deg block for U > 0 heading-dependent data."""
    if DIRECTION not in var.dims:
        return var
    beta = var[DIRECTION].values
    k = int(np.argmin(np.abs(np.angle(np.exp(1j * (beta - np.pi / 2))))))
    log.append(f"{var.name}: heading dependence dropped, the {np.degrees(beta[k]):.4g} deg block exported "
               "(MSS's choice: there the encounter frequency equals the wave frequency)")
    return var.isel({DIRECTION: k})


def _matrices(ds: xr.Dataset, keep, wamit_style: bool, zero_slot: bool, log: list) -> dict:
    """A, B, C over the MSS frequency slots: arrays 6 x 6 x Nf (x Nv)."""
    nv = ds.sizes[SPEED]
    A = _speed_block(ds["added_mass"], log).transpose(SPEED, OMEGA, INFLUENCED, RADIATING).values[:, keep]
    B = _speed_block(ds["radiation_damping"], log).transpose(SPEED, OMEGA, INFLUENCED, RADIATING).values[:, keep]
    freqs = ds[OMEGA].values[keep]
    if wamit_style:
        ainf = ds[_source_ainf(ds)[0]].transpose(SPEED, INFLUENCED, RADIATING).values[:, None]
        binf = np.zeros_like(ainf)
        if _finite(ds, "radiation_damping_infinite_frequency"):
            binf = ds["radiation_damping_infinite_frequency"].transpose(SPEED, INFLUENCED, RADIATING).values[:, None]
        A, B = np.concatenate([A, ainf], axis=1), np.concatenate([B, binf], axis=1)
        freqs = np.concatenate([freqs, [INFINITY_PLACEHOLDER]])
        if zero_slot:
            a0 = ds["added_mass_zero_frequency"].transpose(SPEED, INFLUENCED, RADIATING).values[:, None]
            A, B = np.concatenate([a0, A], axis=1), np.concatenate([np.zeros_like(a0), B], axis=1)
            freqs = np.concatenate([[0.0], freqs])
    nf = freqs.size
    C = np.broadcast_to(ds["hydrostatic_stiffness"].values, (nv, nf, 6, 6))
    out = {}
    for name, values in (("A", A), ("B", B), ("C", C)):
        values = _zero_nan(np.moveaxis(np.asarray(values), (0, 1), (3, 2)), f"vessel.{name}", log)  # 6x6xNfxNv
        out[name] = values[..., 0] if nv == 1 else values
    out["freqs"] = freqs
    return out


def mss_default_viscous_damping(freqs, A, B, C, MRB, log: list | None = None) -> np.ndarray:
    """MSS's importer defaults for ``Bv`` (6 x 6 x Nf; formats/mss.md §2.3), on MSS's own arrays
    (first speed): Bv_ii(w) = beta_i exp(-w), beta_i = (MRB_ii + A_ii(freqs(1)))/T_i with
    T = 50, 100, 20 s in surge, sway and yaw; in roll a constant that raises the damping ratio at
    the roll natural frequency to the next of 0.05, 0.10, ... 0.25."""
    from scipy.optimize import brentq

    A = A if A.ndim == 3 else A[..., 0]
    B = B if B.ndim == 3 else B[..., 0]
    G = C[:, :, -1] if C.ndim == 3 else C[:, :, -1, 0]
    w = np.asarray(freqs, float)
    Bv = np.zeros((6, 6, w.size))
    for i, T in MSS_VISCOUS_TIME_CONSTANTS.items():
        Bv[i, i] = (MRB[i, i] + A[i, i, 0]) / T * np.exp(-w)
    if G[3, 3] <= 0:
        if log is not None:
            log.append("Bv: no default roll damping (C44 <= 0)")
        return Bv
    m44 = MRB[3, 3] + A[3, 3]

    def residual(x):
        return x - np.sqrt(G[3, 3] / np.interp(x, w, m44))

    w0 = np.sqrt(G[3, 3] / m44[0])
    grid = np.linspace(max(w[0], 1e-6), w[-1], 2000)
    values = residual(grid)
    roots = [brentq(residual, grid[k], grid[k + 1]) for k in np.nonzero(np.diff(np.sign(values)) != 0)[0]]
    if not roots:
        if log is not None:
            log.append("Bv: no roll natural frequency in the band; no default roll damping")
        return Bv
    w4 = min(roots, key=lambda r: abs(r - w0))
    M44 = MRB[3, 3] + np.interp(w4, w, A[3, 3])
    zeta = 0.5 * np.interp(w4, w, B[3, 3]) / (M44 * w4)
    target = next((z for z in MSS_ROLL_DAMPING_RATIOS if zeta < z), zeta)
    Bv[3, 3] = 2 * (target - zeta) * w4 * M44
    if log is not None:
        log.append(f"Bv: MSS defaults (roll damping ratio {zeta:.4f} raised to {target:.2f} at {w4:.4g} rad/s)")
    return Bv


def _viscous(ds: xr.Dataset, freqs, mats: dict, MRB, viscous: str, log: list) -> np.ndarray:
    if viscous == "mss":
        return mss_default_viscous_damping(freqs, mats["A"], mats["B"], mats["C"], MRB, log)
    if viscous != "dataset":
        raise ValueError("viscous must be 'dataset' or 'mss'")
    if "viscous_damping" not in ds:
        log.append("Bv: the dataset has no viscous damping; zeros written (MSS users fill it with viscous.m)")
        return np.zeros((6, 6, freqs.size))
    var = ds["viscous_damping"]
    if SPEED in var.dims:
        if var.sizes[SPEED] > 1:
            log.append("Bv: viscous damping of the first forward speed exported")
        var = var.isel({SPEED: 0})
    if OMEGA in var.dims:
        values = var.transpose(OMEGA, INFLUENCED, RADIATING).values
        w = var[OMEGA].values
        flat = values.reshape(w.size, -1)
        out = np.stack([np.interp(freqs, w, flat[:, c]) for c in range(36)], axis=-1).reshape(freqs.size, 6, 6)
        return _zero_nan(np.moveaxis(out, 0, -1), "vessel.Bv", log)
    return _zero_nan(np.repeat(var.values[:, :, None], freqs.size, axis=2), "vessel.Bv", log)


def _main(ds: xr.Dataset, name: str, MRB: np.ndarray, style: str, mss_compat: bool, log: list,
          veres_point=None) -> dict:
    T = _value(ds, "draught", "the draught T at CO")
    Lpp = _value(ds, "Lpp", "the length between perpendiculars Lpp")
    beam = _value(ds, "beam", "the beam B")
    rho, g = _value(ds, "rho", "the water density"), _value(ds, "g", "gravity")
    m = float(ds["mass"].values) if _finite(ds, "mass") else float(MRB[0, 0])
    nabla = float(ds["displacement_volume"].values) if _finite(ds, "displacement_volume") else m / rho
    if not _finite(ds, "center_of_gravity"):
        raise ConventionError("MSS needs the centre of gravity (center_of_gravity)")
    cg = np.asarray(ds["center_of_gravity"].values, float)
    main: dict[str, Any] = {"name": name, "T": T, "B": beam, "Lpp": Lpp, "m": m, "rho": rho, "g": g, "nabla": nabla}
    M_k = MRB
    if mss_compat and style == "veres":
        # D6: veres2vessel takes k_ii from M_RB about the VERES motion reference point, before the move
        M_k = transforms.H_matrix(-veres_point).T @ MRB @ transforms.H_matrix(-veres_point)
        log.append("k44, k55, k66 from M_RB about the VERES motion reference point (MSS, mss_compat)")
    for k, label in ((3, "k44"), (4, "k55"), (5, "k66")):
        main[label] = np.sqrt(M_k[k, k] / m)  # about CO (formats/mss.md §2.1)
    if str(ds.attrs.get("wamit_frc_alternative", "")) == "1":
        # wamit2vessel writes k46 for a .frc alternative 1 (the XPRDCT(1,3) radius, M46 = m k46|k46|);
        # here signed in MSS's axes and about CO like k44..k66; MSS copies the WAMIT-axes number
        main["k46"] = float(np.sign(M_k[3, 5]) * np.sqrt(abs(M_k[3, 5]) / m))
        if mss_compat:
            main["k46"] = -main["k46"]
            log.append("k46 in WAMIT's axes, as wamit2vessel copies it from the .frc (mss_compat)")
    main["CG"] = _row([cg[0], cg[1], height_above_keel(T, cg[2])])
    if _finite(ds, "center_of_buoyancy"):
        cb = np.asarray(ds["center_of_buoyancy"].values, float)
        main["CB"] = _row([cb[0], cb[1], height_above_keel(T, cb[2])])
    C = np.nan_to_num(ds["hydrostatic_stiffness"].values)
    source: dict[str, Any] = {key: ds.attrs.get(attr) for key, attr in SOURCE_HYDROSTATICS.items() if attr in ds.attrs}
    if ds.attrs.get("restoring_includes_gravity", "true") == "false" and not ("GM_T" in source and "GM_L" in source):
        log.append("GM_T, GM_L: the restoring matrix has no gravity terms, so neither do they")
    if source:
        log.append(f"{', '.join(source)} from the source's hydrostatics (attributes "
                   f"{', '.join(SOURCE_HYDROSTATICS[key] for key in source)})")
    if "GM_T" in source:
        main["GM_T"] = float(source["GM_T"])
    else:
        main["GM_T"] = C[3, 3] / (m * g)
    if mss_compat and style == "wamit":
        factor = 0.8 if Lpp >= 100 else (0.65 if Lpp >= 50 else 0.5)
        lcf = -0.1 * Lpp
        main["GM_L"] = (C[4, 4] - rho * g * factor * Lpp * beam * lcf**2) / (m * g)
        log.append("GM_L: MSS's waterplane approximation (mss_compat)")
    elif "GM_L" in source:
        main["GM_L"] = float(source["GM_L"])
    else:
        main["GM_L"] = (C[4, 4] - (C[2, 4] ** 2 / C[2, 2] if C[2, 2] != 0 else 0.0)) / (m * g)
    if "C_B" in source:
        main["C_B"] = float(source["C_B"])
    if style == "veres":
        # veres2vessel writes Lwl and S although VERES gives neither: its approximations
        main["Lwl"], main["S"] = Lpp, beam * (Lpp + 2 * T)
        log.append("Lwl := Lpp and S := B (Lpp + 2 T): veres2vessel's approximations (the VERES files give "
                   "neither the waterline length nor the wetted surface)")
    ordered = {key: main[key] for key in _MAIN_ORDER[style] if key in main}
    return {key: (value if isinstance(value, (str, np.ndarray)) else _scalar(value)) for key, value in ordered.items()}


def _heading_block(ds: xr.Dataset, variable: str, beta: float, log: list) -> xr.DataArray:
    """``variable`` at the data heading nearest to ``beta`` (rad)."""
    headings = ds[DIRECTION].values
    j = int(np.argmin(np.abs(np.angle(np.exp(1j * (headings - beta))))))
    if abs(np.angle(np.exp(1j * (headings[j] - beta)))) > transforms.HEADING_TOL:
        log.append(f"{variable}: no data at {np.degrees(beta):.4g} deg; the nearest heading "
                   f"{np.degrees(headings[j]):.4g} deg taken")
    return ds[variable].isel({DIRECTION: j})


def _roll_struct(ds: xr.Dataset, keep, mss_compat: bool, log: list) -> dict | None:
    """``vessel.roll`` (formats/mss.md §2.6) from the VERES roll-damping variables, over the
    exported frequencies: ``Bv44`` = max(VISCDL + VISCDNL, 0) (Nf x Nv) and ``veres`` = the raw
    line VISCDL, VISCDN, VISCDNL (1 x 3 x Nf x Nv). MSS's layout has no heading: the default takes
    the beam-sea block, ``mss_compat`` MSS's following-sea block (D4)."""
    if not all(name in ds for name in ROLL_DAMPING):
        return None
    beta = MSS_ROLL_HEADING if mss_compat else ROLL_HEADING
    blocks = []
    for name in ROLL_DAMPING:
        var = _heading_block(ds, name, beta, log) if DIRECTION in ds[name].dims else ds[name]
        blocks.append(var.transpose(OMEGA, SPEED).values[keep])
    lines = _zero_nan(np.stack(blocks), "vessel.roll", log)              # (3, Nf, Nv)
    log.append(f"roll: VERES roll damping of the {np.degrees(beta):g} deg heading block"
               + (" (MSS's choice, D4, mss_compat)" if mss_compat else
                  " (MSS's layout has no heading; MSS takes the following-sea block)"))
    veres = lines[None]
    return {"Bv44": np.maximum(lines[0] + lines[2], 0.0), "veres": veres[..., 0] if veres.shape[-1] == 1 else veres}


def _rao_struct(values: np.ndarray, omega: np.ndarray, style: str) -> dict:
    """values: complex (Nv, Nr, 36, 6) -> {w, amp, phase}, each cell Nr x 36 x 10."""
    nv, nr = values.shape[:2]
    amp, phase = [], []
    for dof in range(6):
        a = np.zeros((nr, 36, SPEED_SLOTS))
        p = np.zeros((nr, 36, SPEED_SLOTS))
        a[:, :, :nv] = np.moveaxis(np.abs(values[..., dof]), 0, -1)
        p[:, :, :nv] = np.moveaxis(wrap_phase(np.angle(values[..., dof])), 0, -1)
        amp.append(a)
        phase.append(p)
    parts = {"w": _row(omega), "amp": _cell(amp, (1, 6)), "phase": _cell(phase, (1, 6))}
    return {key: parts[key] for key in _RAO_ORDER[style]}


def _mss_drift_mirroring(D: np.ndarray, style: str) -> np.ndarray:
    """MSS's drift mirroring defects on the 36-heading grid (formats/mss.md §5, bugs 1 and 2).
    D: (Nv, Nr, 36, 3) surge, sway, yaw."""
    D = D.copy()
    if style == "wamit":  # 190..350 deg copied from 10..170 deg (no reversal), signs +, -, -
        D[:, :, 19:36] = D[:, :, 1:18] * np.array([1.0, -1.0, -1.0])
    else:  # heading order reversed correctly, but the yaw moment keeps its sign
        D[:, :, 19:36, 2] = D[:, :, 17:0:-1, 2]
    return D


def _drift_struct(D: np.ndarray, omega: np.ndarray, style: str) -> dict:
    nv, nr = D.shape[:2]
    cells = []
    for c in range(6 if style == "veres" else 3):
        a = np.zeros((nr, 36, SPEED_SLOTS))
        if c < 3:
            a[:, :, :nv] = np.moveaxis(D[..., c], 0, -1)
        cells.append(a)
    parts = {"w": _row(omega), "amp": _cell(cells, (1, len(cells)))}
    return {key: parts[key] for key in _DRIFT_ORDER[style]}


def _maneuvering_fields(ds: xr.Dataset, log: list) -> dict:
    """``omega_p`` (1 x Np), ``A_eq`` and ``B_eq`` (6 x 6 x Np x Nv) as MSS's
    computeManeuveringModel stores them (read by plotAB_eq: A_eq(:,:,k,velNo)), when the dataset
    has the manoeuvring model ('hydro2vessel maneuvering'); B_eq is the potential damping's, as in
    MSS since 2026-04 (no Bv)."""
    if "added_mass_equivalent" not in ds:
        return {}
    fields = {"omega_p": _row(ds[PEAK].values)}
    for key, name in (("A_eq", "added_mass_equivalent"), ("B_eq", "radiation_damping_equivalent")):
        values = ds[name].transpose(INFLUENCED, RADIATING, PEAK, SPEED).values
        fields[key] = _zero_nan(values, f"vessel.{key}", log)
    log.append(f"A_eq, B_eq, omega_p: manoeuvring model for {ds.sizes[PEAK]} peak frequencies "
               f"({ds.attrs.get('maneuvering_spectrum', 'pm')} weighting)")
    return fields


def without_memory_model(ds: xr.Dataset) -> xr.Dataset:
    """The dataset without its fitted radiation model (the transforms refuse fitted data)."""
    names = [v for v in ds.data_vars if str(v).startswith("radiation_model")]
    out = ds.drop_vars(names)
    used = {d for v in out.data_vars.values() for d in v.dims}
    out = out.drop_dims([d for d in {d for n in names for d in ds[n].dims} if d not in used], errors="ignore")
    out.attrs = {k: v for k, v in ds.attrs.items() if not k.startswith("radiation_model")}
    return out


def source_motion_reference_point(ds: xr.Dataset, point=None) -> np.ndarray:
    """The VERES motion reference point (XMTN, 0, ZMTN) in canonical axes from CO (m): ``point``
    when given, else the dataset's ``source_reference_point`` (first forward speed)."""
    if point is None and "source_reference_point" in ds:
        point = np.asarray(ds["source_reference_point"].values, float).reshape(-1, 3)[0]
    if point is None:
        raise ConventionError("mss_compat for VERES data needs the VERES motion reference point "
                              "(veres_motion_reference_point=(x, y, z) m from CO, canonical axes)")
    return np.asarray(point, float)


def _rao_point_dataset(ds_co: xr.Dataset, point: np.ndarray, log: list) -> xr.Dataset:
    """mss_compat for VERES data (D2): RAOs and drift at the VERES motion reference point, the
    phase referred to its horizontal position."""
    log.append(f"RAOs and drift left at the VERES motion reference point {np.round(point, 6).tolist()} m from CO "
               "(MSS, D2, mss_compat)")
    return transforms.move_reference_point(without_memory_model(ds_co), point)


def vessel_struct(ds: xr.Dataset, *, name: str | None = None, mss_compat: bool = False,
                  viscous: str | None = None, ainf_slot: str = "computed", a0_slot: str = "computed",
                  veres_motion_reference_point=None) -> tuple[dict, list[str]]:
    """The MSS ``vessel`` structure as nested dicts/arrays (savemat-ready) and the export log.

    Options: ``name`` (``main.name``; default the dataset's ``vessel_name``); ``viscous``:
    ``"dataset"`` (default; the dataset's ``viscous_damping`` or zeros) or ``"mss"`` (MSS's
    interactive defaults); ``ainf_slot``: ``"computed"`` (WAMIT style only when A(inf) was
    computed by the source), ``"estimated"`` (force the WAMIT style with an estimated A(inf)) or
    ``"none"``; ``a0_slot``: ``"computed"`` or ``"estimated"`` (allow an estimated A(0) in the zero
    slot); ``mss_compat``: reproduce MSS's defects (formats/mss.md §5, veres.md §9) and its
    defaults; ``veres_motion_reference_point``: the VERES point (m from CO, canonical axes) that
    ``mss_compat`` leaves the RAOs at (default: the dataset's ``source_reference_point``).
    """
    log: list[str] = []
    _require_single_rigid_body(ds)
    style = source_style(ds)
    speeds = ds[SPEED].values
    if speeds.size > SPEED_SLOTS:
        raise ConventionError(f"MSS holds at most {SPEED_SLOTS} forward speeds; the dataset has {speeds.size}")
    for needed in ("added_mass", "radiation_damping", "hydrostatic_stiffness", "inertia_matrix"):
        if needed not in ds:
            raise ConventionError(f"MSS's vessel structure needs {needed}, which the dataset does not have")
    ds = to_co(ds, log)
    has_waves = any(v in ds for v in ("excitation_force", "motion_rao", "mean_drift_force"))
    if has_waves:
        ds = _headings_complete(ds, log)
    name = name or str(ds.attrs.get("vessel_name", "vessel"))
    veres_compat = mss_compat and style == "veres"
    point = source_motion_reference_point(ds, veres_motion_reference_point) if veres_compat else None
    MRB = _zero_nan(ds["inertia_matrix"].values, "vessel.MRB", log)
    keep, wamit_style, zero_slot = _frequency_grid(ds, ainf_slot, a0_slot, log)
    mats = _matrices(ds, keep, wamit_style, zero_slot, log)
    freqs = mats.pop("freqs")
    parts = {
        "main": _main(ds, name, MRB, style, mss_compat, log, point),
        "velocities": _row(speeds),
        "headings": _row(MSS_HEADINGS),
        "MRB": MRB,
        "freqs": _row(freqs),
        **mats,
        "Bv": _viscous(ds, freqs, mats, MRB, "mss" if (viscous is None and mss_compat) else (viscous or "dataset"),
                       log),
    }
    roll = _roll_struct(ds, keep, mss_compat, log)
    if roll is not None:
        parts["roll"] = roll
    waves = _rao_point_dataset(ds, cast(np.ndarray, point), log) if (veres_compat and has_waves) else ds
    beta, omega = waves[DIRECTION].values, waves[OMEGA].values
    interpolated = False
    for field, variable in (("forceRAO", "excitation_force"), ("motionRAO", "motion_rao")):
        if variable in waves:
            values = waves[variable].transpose(SPEED, OMEGA, DIRECTION, ...).values
        elif field == "motionRAO" and "excitation_force" in waves:
            from ...physics import solve_motion_rao

            values = solve_motion_rao(waves).transpose(SPEED, OMEGA, DIRECTION, RADIATING).values
            log.append("motionRAO solved from the coefficients (the source gave no motion RAOs)")
        else:
            warnings.warn(f"the dataset has no {variable}: vessel.{field} is not written", stacklevel=2)
            continue
        values, interpolated = on_mss_headings(_zero_nan(values, f"vessel.{field}", log), beta, axis=2)
        parts[field] = _rao_struct(values, omega, style)
    if "mean_drift_force" in waves:
        D = waves["mean_drift_force"].transpose(SPEED, OMEGA, DIRECTION, INFLUENCED).values[..., list(DRIFT_DOFS)]
        D, interpolated_drift = on_mss_headings(_zero_nan(D, "vessel.driftfrc", log), beta, axis=2)
        interpolated = interpolated or interpolated_drift
        if mss_compat:
            D = _mss_drift_mirroring(D, style)
            log.append("drift mirrored as MSS does (mss_compat: "
                       + ("190-350 deg copied from 10-170 deg" if style == "wamit" else "yaw sign kept") + ")")
        parts["driftfrc"] = _drift_struct(D, omega, style)
    elif has_waves:
        warnings.warn("the dataset has no mean_drift_force: vessel.driftfrc is not written", stacklevel=2)
    if interpolated:
        log.append(f"RAOs interpolated in Re/Im (periodic, linear) from {beta.size} headings onto 0:10:350 deg")
    vessel = {key: parts[key] for key in _ORDER[style] if key in parts}
    vessel.update(_maneuvering_fields(ds, log))  # appended, as computeManeuveringModel does
    return vessel, log


# ---------------------------------------------------------------------------------------------
# the vesselABC structure
# ---------------------------------------------------------------------------------------------
def tf2ss(numerator, denominator):
    """Controllable canonical form of MATLAB's ``tf2ss`` for a strictly proper SISO K(s).

    numerator, denominator: coefficients in descending powers of s. Returns (A, B, C, D) with A's
    first row [-q_{n-1} ... -q_0] and ones on the sub-diagonal, B = [1, 0, ..., 0]^T, C the
    numerator coefficients padded to n (so C ends with 0 when K(0) = 0) and D = 0.
    """
    from ...lti import tf2ss as canonical_form

    return canonical_form(numerator, denominator)


def transfer_function(A, B, C, *, zero_tol: float = 1e-9):
    """(numerator, denominator) of C (sI - A)^-1 B, descending powers, monic denominator.

    The constant numerator coefficient is set to exactly 0 when |K(0)| <= ``zero_tol`` times the
    peak |K(i w)| (round-off of a model with the zero at s = 0, fluid-memory P2).
    """
    from ...lti import ss2tf

    return ss2tf(A, B, C, zero_tol=zero_tol)


def transfer_functions_from_dataset(ds: xr.Dataset, speed_index: int = 0) -> dict:
    """{(i, k): (num, den)} of every non-zero entry of the dataset's stored fluid-memory model (its
    per-coupling view, :func:`hydro2vessel.fitting.statespace.coupling_transfer_functions`)."""
    from ...fitting.statespace import coupling_transfer_functions

    if "radiation_model_A" not in ds:
        raise ConventionError("vesselABC needs a fitted fluid-memory model: run 'hydro2vessel fit' first")
    try:
        return coupling_transfer_functions(ds, speed_index)
    except ValueError as why:
        raise ConventionError(f"the stored fluid-memory model has no per-coupling form for vesselABC: {why}") from None


NO_DATA = None  # value of a coupling "with no data": MSS writes the scalar 0 in all four cells
FIT_RESULTS = ("radiation_model_status", "radiation_model_order", "radiation_model_numerator",
               "radiation_model_denominator")


def transfer_functions_from_fit(ds: xr.Dataset, speed_index: int = 0) -> tuple[dict, dict, dict] | None:
    """The per-coupling results of :func:`hydro2vessel.fitting.fit` at one speed, or None when the
    dataset does not carry them: ({(i, k): (num, den) or NO_DATA}, {status: [labels]} of the
    couplings without a model, {(i, k): A(inf) the fit used}). num, den in descending powers of s
    (the stored coefficients are ascending); "fitted" and "copied from ..." couplings have a
    model, "no data" ones NO_DATA."""
    if not all(name in ds for name in FIT_RESULTS):
        return None
    labels = [str(d) for d in ds[INFLUENCED].values]
    at = {SPEED: speed_index}
    status = ds["radiation_model_status"].isel(at).values
    order = ds["radiation_model_order"].isel(at).values
    numerator = ds["radiation_model_numerator"].isel(at).values
    denominator = ds["radiation_model_denominator"].isel(at).values
    used = (ds["radiation_model_added_mass_infinite_frequency"].isel(at).values
            if "radiation_model_added_mass_infinite_frequency" in ds else np.full(status.size, np.nan))
    rows = ds["coupling_influenced_dof"].values
    cols = ds["coupling_radiating_dof"].values
    tfs: dict[tuple[int, int], Any] = {}
    others: dict[str, list[str]] = {}
    ainf: dict[Any, Any] = {}
    for c in range(status.size):
        pair = (labels.index(str(rows[c])), labels.index(str(cols[c])))
        text, n = str(status[c]), int(order[c])
        if (text == "fitted" or text.startswith("copied from")) and n > 0:
            den = denominator[c, :n + 1][::-1]
            tfs[pair] = (numerator[c, :n][::-1] / den[0], den / den[0])
            if np.isfinite(used[c]):
                ainf[pair] = float(used[c])
        elif text == "no data":
            tfs[pair] = NO_DATA
        else:
            others.setdefault(text, []).append(f"{labels[pair[0]]}-{labels[pair[1]]}")
    return tfs, others, ainf


def abc_struct(transfer_functions: dict, *, MRB, MA, G, r_g, Minv=None, symmetric_copies: bool = True,
               ndof: int = 6) -> dict:
    """The MSS ``vesselABC`` structure (formats/mss.md §3).

    ``transfer_functions``: {(i, k): (numerator, denominator)} with 0-based DOF indices, or
    {(i, k): None} for a coupling with no data (scalar zeros, as ``supplyABC.mat``); couplings not
    given are empty (``[]``). With ``symmetric_copies`` a missing (k, i) gets the model of (i, k)
    (reciprocity, fluid-memory P12). ``Minv`` defaults to inv(MRB + MA).
    """
    tfs = dict(transfer_functions)
    if symmetric_copies:
        for (i, k), value in list(tfs.items()):
            tfs.setdefault((k, i), value)
    cells = {key: np.empty((ndof, ndof), dtype=object) for key in ("Ar", "Br", "Cr", "Dr")}
    for index in np.ndindex(ndof, ndof):
        for cell in cells.values():
            cell[index] = np.zeros((0, 0))
    outside = []
    for (i, k), value in sorted(tfs.items()):
        if value is NO_DATA:
            for cell in cells.values():
                cell[i, k] = np.zeros((1, 1))
            continue
        A, B, C, D = tf2ss(*value)
        cells["Ar"][i, k], cells["Br"][i, k], cells["Cr"][i, k], cells["Dr"][i, k] = A, B, C, D
        if (i, k) not in SIMULINK_COUPLINGS:
            outside.append(f"{i + 1}{k + 1}")
    if outside:
        warnings.warn(f"vesselABC: couplings {', '.join(outside)} are written, but MSS's Simulink DP model wires "
                      "only the 18 port/starboard-symmetric blocks and ignores them", stacklevel=2)
    MRB, MA, G = (np.asarray(x, np.float64) for x in (MRB, MA, G))
    Minv = np.linalg.inv(MRB + MA) if Minv is None else np.asarray(Minv, np.float64)
    return {**cells, "MRB": MRB, "MA": MA, "G": G, "Minv": Minv, "r_g": _row(r_g)}


def vessel_abc_struct(ds: xr.Dataset, transfer_functions: dict | None = None, *, speed_index: int = 0,
                      mss_compat: bool = False) -> tuple[dict, list[str]]:
    """``vesselABC`` for a dataset: MRB, MA = A(inf) (computed, or the estimate the fit used and
    stored; for the fitted couplings the value each model was identified with), G = C, r_g from
    the dataset at CO, Minv = inv(MRB + MA); the couplings from ``transfer_functions`` or, when
    omitted, from the fit's per-coupling results
    (:func:`transfer_functions_from_fit`), else from the SISO blocks of the stored model. A
    coupling of MSS's DP model (:data:`SIMULINK_COUPLINGS`) without a model is the scalar 0, as
    ``vessel2ss`` writes a coupling with zero data; other couplings without a model are ``[]``.
    ``mss_compat`` for VERES data takes Minv from MRB + A(w_max) (MSS, D8)."""
    log: list[str] = []
    _require_single_rigid_body(ds)
    ds = to_co(ds, log)
    ainf_used: dict = {}
    if transfer_functions is None:
        from_fit = transfer_functions_from_fit(ds, speed_index)
        if from_fit is not None:
            transfer_functions, others, ainf_used = from_fit
            log.append("vesselABC couplings from the fit's numerators and denominators ("
                       + ", ".join(f"{len(v)} {k}" for k, v in sorted(others.items())) + " without a model)")
        else:
            transfer_functions = transfer_functions_from_dataset(ds, speed_index)
            log.append("vesselABC couplings: the SISO blocks of the stored model")
    tfs = dict(transfer_functions)
    zero = sorted(pair for pair in SIMULINK_COUPLINGS if pair not in tfs and pair[::-1] not in tfs)
    for pair in zero:
        tfs[pair] = NO_DATA
    if any(value is NO_DATA for value in tfs.values()):
        dofs = [str(d) for d in ds[INFLUENCED].values]
        log.append("scalar 0 (vessel2ss's form of a coupling without memory) in "
                   + ", ".join(f"{dofs[i]}-{dofs[k]}" for (i, k), v in sorted(tfs.items()) if v is NO_DATA))
    if "added_mass_infinite_frequency" not in ds or not np.isfinite(ds["added_mass_infinite_frequency"].values).any():
        raise ConventionError("vesselABC needs A(inf) (computed, or estimated by the fluid-memory fit)")
    MA = np.array(ds["added_mass_infinite_frequency"].isel({SPEED: speed_index}).values, float)
    for (i, k), value in ainf_used.items():  # the A(inf) each model was identified with (symmetrised at rest)
        MA[i, k] = value
    MA = _zero_nan(MA, "vesselABC.MA", log)
    MRB = _zero_nan(ds["inertia_matrix"].values, "vesselABC.MRB", log)
    Minv = None
    if mss_compat and source_style(ds) == "veres":
        A = _speed_block(ds["added_mass"], []).isel({SPEED: speed_index}).transpose(OMEGA, INFLUENCED, RADIATING)
        Minv = np.linalg.inv(MRB + np.nan_to_num(A.values[-1]))
        log.append(f"Minv from MRB + A(w_max = {float(A[OMEGA].values[-1]):.4g} rad/s) (MSS, D8, mss_compat)")
    log.append(f"MA from A(inf) ({ds.attrs.get('added_mass_infinite_frequency_source', 'unknown source')})")
    structure = abc_struct(tfs, MRB=MRB, MA=MA, G=np.nan_to_num(ds["hydrostatic_stiffness"].values),
                           r_g=np.asarray(ds["center_of_gravity"].values, float), Minv=Minv)
    return structure, log


# ---------------------------------------------------------------------------------------------
# writing
# ---------------------------------------------------------------------------------------------
def write_mat(path, variable: str, structure: dict) -> None:
    """One MATLAB variable in a v5 MAT-file (compressed, 'v7' flavour), written atomically."""
    from scipy.io import savemat

    with atomic_path(path, suffix=".mat") as tmp:
        with open(tmp, "wb") as handle:
            savemat(handle, {variable: structure}, format="5", do_compression=True, oned_as="row")


def write(ds: xr.Dataset, path, *, abc=None, transfer_functions: dict | None = None, speed_index: int = 0,
          name: str | None = None, mss_compat: bool = False, viscous: str | None = None,
          ainf_slot: str = "computed", a0_slot: str = "computed", veres_motion_reference_point=None) -> list[str]:
    """Write ``vessel`` to ``path`` and, with ``abc``, ``vesselABC`` to that path (the options:
    :func:`vessel_struct`, :func:`vessel_abc_struct`). Returns the export log."""
    options = dict(mss_compat=mss_compat, viscous=viscous, ainf_slot=ainf_slot, a0_slot=a0_slot,
                   veres_motion_reference_point=veres_motion_reference_point,
                   name=name if name is not None else os.path.splitext(os.path.basename(os.fspath(path)))[0])
    vessel, log = vessel_struct(ds, **options)
    structure = None
    if abc is not None:
        structure, abc_log = vessel_abc_struct(ds, transfer_functions, speed_index=speed_index, mss_compat=mss_compat)
        log += abc_log
    write_mat(path, "vessel", vessel)
    if structure is not None:
        write_mat(abc, "vesselABC", structure)
    return log


def export_mss(ds: xr.Dataset, path, abc_path=None, **options) -> list[str]:
    """The former name of :func:`write` (``abc_path`` is its ``abc``)."""
    return write(ds, path, abc=abc_path, **options)


__all__ = ["write", "export_mss", "vessel_struct", "vessel_abc_struct", "abc_struct", "tf2ss", "transfer_function",
           "transfer_functions_from_dataset", "transfer_functions_from_fit", "mss_default_viscous_damping",
           "write_mat", "MSS_HEADINGS", "SIMULINK_COUPLINGS"]
