"""Plots of the fluid-memory model: fit against the data per coupling, and the memory kernel K(t).

Both read the stored model only through
:func:`hydro2vessel.fitting.statespace.radiation_state_space` (the storage contract), so they
work for any dataset carrying ``radiation_model_A/B/C``, whatever method produced it. K(t) from
the data is the fitting package's cosine transform with the w^-2 tail
(:func:`hydro2vessel.fitting.hankel.impulse_response`).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..dataset import INFLUENCED, OMEGA, SPEED
from ..errors import Hydro2VesselError
from ._common import dof_kind, finish_axes, matrix_unit, new_figure, select_dofs, select_speed, suptitle
from .frequency import _matrix_over_omega, _title, matrix_symbol, significant_pairs

KERNEL_FLOOR = 5e-3  # the automatic time axis ends where |K| stays below this of its peak


def _model(ds: xr.Dataset, s: int):
    """(A_r, B_r, C_r) at speed index s and its per-coupling transfer functions
    {(i, k): (num, den)} (:func:`hydro2vessel.fitting.statespace.coupling_transfer_functions`)."""
    from ..fitting.statespace import coupling_transfer_functions, radiation_state_space

    if "radiation_model_A" not in ds:
        raise Hydro2VesselError("the dataset has no fitted radiation model: run 'hydro2vessel fit' first")
    return radiation_state_space(ds, s), coupling_transfer_functions(ds, s)


def _pairs(ds, dofs, s, blocks) -> list[tuple[int, int]]:
    labels = [str(d) for d in ds[INFLUENCED].values]
    chosen = {labels.index(label) for label in select_dofs(ds, dofs)}
    if blocks:
        return sorted({(min(i, k), max(i, k)) for i, k in blocks if i in chosen and k in chosen})
    return significant_pairs(ds, [labels[i] for i in sorted(chosen)], s, names=("radiation_damping",))


def _coupling_poles(ds, s, i, k, tfs) -> np.ndarray:
    """The poles of K_ik: the fit's per-coupling record where stored, else of its transfer function."""
    if "radiation_model_poles" in ds and "coupling" in ds.coords:
        labels = [str(d) for d in ds[INFLUENCED].values]
        for key in ((i, k), (k, i)):
            c = list(ds["coupling"].values).index(f"{labels[key[0]]}-{labels[key[1]]}")
            poles = ds["radiation_model_poles"].isel({SPEED: s}).values[c]
            if np.isfinite(poles).any():
                return poles[np.isfinite(poles)]
    tf = tfs.get((i, k)) or tfs.get((k, i))
    return np.roots(tf[1]) if tf is not None else np.zeros(0, complex)


def _ainf_used(ds: xr.Dataset, s: int, labels: list[str]) -> np.ndarray:
    """A(inf) per coupling as the fit used it (``radiation_model_added_mass_infinite_frequency``:
    at rest the symmetrised value), else the dataset's ``added_mass_infinite_frequency``."""
    d = len(labels)
    ainf = (np.array(ds["added_mass_infinite_frequency"].isel({SPEED: s}).values, float)
            if "added_mass_infinite_frequency" in ds else np.full((d, d), np.nan))
    name = "radiation_model_added_mass_infinite_frequency"
    if name in ds and "coupling_influenced_dof" in ds.coords:
        used = ds[name].isel({SPEED: s}).values
        for c, (i, k) in enumerate(zip(ds["coupling_influenced_dof"].values, ds["coupling_radiating_dof"].values)):
            if np.isfinite(used[c]):
                ainf[labels.index(str(i)), labels.index(str(k))] = used[c]
    return ainf


def fit(ds: xr.Dataset, dofs=None, *, speed=None, pairs=None, omega=None) -> Figure:  # noqa: F821
    """Data against the fitted model per coupling: A(w) and A_hat = Im H(iw)/w, B(w) and
    B_hat = Re H(iw) with H = iw A_inf + B_inf + E/(iw) + K(iw) the model's radiation impedance
    (the A_inf the fit used), the poles of the coupling (rad/s) and the fitted band shaded; then
    the response the fit is judged by: |xi| of the data against the model per DOF, at the case
    (heading or unit force) with the largest difference.

    omega: the model's frequency grid (default 0.1 w_min .. 1.5 w_max, 600 points).
    """
    from ..fitting.response import comparison, fitted_terms, model_impedance

    s = select_speed(ds, speed)
    mimo, tfs = _model(ds, s)
    labels = [str(d) for d in ds[INFLUENCED].values]
    pairs = pairs or _pairs(ds, dofs, s, tfs)
    if not pairs:
        raise Hydro2VesselError("no fitted coupling to plot")
    w_data = ds[OMEGA].values
    grid = np.asarray(omega, float) if omega is not None else np.linspace(0.1 * w_data[0], 1.5 * w_data[-1], 600)
    ainf_model, binf, E, _ = fitted_terms(ds, s)
    ainf = _ainf_used(ds, s, labels)
    H = model_impedance(grid[:, None], np.nan_to_num(ainf), binf, E, mimo)[:, 0]
    A_data, _ = _matrix_over_omega(ds, "added_mass", s) if "added_mass" in ds else (None, "")
    B_data, _ = _matrix_over_omega(ds, "radiation_damping", s)
    band = _band(ds, s)
    prob, xi = comparison(ds, s)
    judged = [i for i in range(len(labels)) if prob.judged[:, i].any()]
    rao_rows = (len(judged) + 2) // 3
    fig, axes = new_figure(len(pairs) + rao_rows, 3, sharex=False)
    for row, (i, k) in enumerate(pairs):
        ax_a, ax_b, ax_p = axes[row]
        li, lk = labels[i], labels[k]
        for ax, name in ((ax_a, "added_mass"), (ax_b, "radiation_damping")):
            ax.set_gid(f"fit/{li}/{lk}/{name}")
            symbol = matrix_symbol("A" if name == "added_mass" else "B", labels, i, k)
            ax.set_ylabel(f"{symbol} [{matrix_unit(name, li, lk)}]")
            ax.set_title(f"{symbol}  {li}–{lk}", fontsize="medium")
            ax.set_xlabel("ω [rad/s]")
            if band is not None:
                ax.axvspan(band[0], band[1], color="0.85", alpha=0.5, lw=0, label="fitted band")
        if A_data is not None:
            ax_a.plot(w_data, A_data[:, i, k], "o", ms=3, label="data")
        if np.isfinite(ainf[i, k]):
            ax_a.plot(grid, H[:, i, k].imag / grid, "-", label="model")
            ax_a.axhline(ainf[i, k], ls="--", lw=1.0, color="0.3", label="A(∞)")
        ax_b.plot(w_data, B_data[:, i, k], "o", ms=3, label="data")
        ax_b.plot(grid, H[:, i, k].real, "-", label="model")
        poles = _coupling_poles(ds, s, i, k, tfs)
        ax_p.set_gid(f"fit/{li}/{lk}/poles")
        ax_p.plot(poles.real, poles.imag, "x", ms=6, label=f"{poles.size} poles")
        ax_p.axvline(0.0, color="0.5", lw=0.6)
        ax_p.set_xlabel("Re λ [rad/s]")
        ax_p.set_ylabel("Im λ [rad/s]")
        ax_p.set_title("poles", fontsize="medium")
        if row == 0:
            for ax in (ax_a, ax_b, ax_p):
                ax.legend(fontsize="small", loc="best")
    err = prob.errors(xi)
    for n, i in enumerate(judged):
        ax = axes[len(pairs) + n // 3, n % 3]
        c = int(np.nanargmax(np.where(np.isfinite(err[:, i]), err[:, i], -1.0)))
        case = prob.cases[c]
        case_txt = (f"β = {np.degrees(case):.0f}°" if prob.forcing == "excitation_force"
                    else f"unit force in {labels[int(case)]}")
        ok = prob.valid[:, c]
        ax.set_gid(f"rao/{labels[i]}")
        ax.plot(prob.omega[ok], np.abs(prob.xi_data[ok, c, i]), "-", lw=1.6, label="data")
        ax.plot(prob.omega[ok], np.abs(xi[ok, c, i]), "--", lw=1.2, label="model")
        ax.set_title(f"|ξ| {labels[i]}, {case_txt}: error {err[c, i]:.2%}", fontsize="medium")
        ax.set_xlabel("ω [rad/s]")
        unit = ("rad/m" if dof_kind(labels[i]) == "r" else "m/m") if prob.forcing == "excitation_force" else "SI"
        ax.set_ylabel(f"|ξ| [{unit}]")
        ax.legend(fontsize="small", loc="best")
    for n in range(len(judged), rao_rows * 3):
        fig.delaxes(axes[len(pairs) + n // 3, n % 3])
    for ax in axes.ravel():
        ax.grid(True, alpha=0.3)
    method = ds.attrs.get("radiation_model", "fitted model")
    suptitle(fig, _title(ds, f"fluid-memory fit ({method})", s))
    return fig


def _band(ds, s):
    """The fitted band of speed index s from the fit's report (None without one)."""
    from ..fitting.report import REPORT_ATTR, load_report

    if REPORT_ATTR not in ds.attrs:
        return None
    speeds = load_report(ds).get("speeds", [])
    return speeds[s].get("band") if s < len(speeds) else None


def impulse_response_from_damping(omega, damping, t, *, tail: bool = True) -> np.ndarray:
    """K(t) of each column of ``damping`` (omega along axis 0, SI damping units; at rest) by
    :func:`hydro2vessel.fitting.hankel.impulse_response`: (t.size, n_columns), damping units per
    second. A column's NaN frequencies are left out (the transform runs on its finite points);
    a column with fewer than two finite points gives NaN."""
    from ..fitting.hankel import impulse_response

    omega = np.asarray(omega, float)
    columns = np.asarray(damping, float).reshape(omega.size, -1)
    t = np.atleast_1d(np.asarray(t, float))
    out = np.full((t.size, columns.shape[1]), np.nan)
    for c in range(columns.shape[1]):
        finite = np.isfinite(columns[:, c])
        if finite.sum() >= 2:
            out[:, c] = impulse_response(omega[finite], columns[finite, c], t, tail)
    return out


def impulse_response_from_model(A, B, C, t) -> np.ndarray:
    """K(t) = C exp(A t) B of a state-space model (t in s): array (t.size, n_out, n_in)."""
    from scipy.linalg import expm

    A, B, C = (np.atleast_2d(np.asarray(x, float)) for x in (A, B, C))
    t = np.atleast_1d(np.asarray(t, float))
    if A.shape[0] == 0:
        return np.zeros((t.size, C.shape[0], B.shape[1]))
    lam, V = np.linalg.eig(A)
    if np.linalg.cond(V) < 1e8:
        left, right = C @ V, np.linalg.solve(V, B)
        return np.real(np.einsum("in,tn,nk->tik", left, np.exp(np.outer(t, lam)), right))
    return np.stack([C @ expm(A * ti) @ B for ti in t])


def kernel_time_grid(omega, damping) -> np.ndarray:
    """Automatic times (s) for K(t): step <= 2 pi / (20 w_max), to where |K| stays below
    0.5 % of its peak (plus 20 %). damping: (omega, n) columns that decide."""
    omega = np.asarray(omega, float)
    B = np.abs(np.nan_to_num(np.asarray(damping, float).reshape(omega.size, -1)))
    weight = B.sum(axis=1)
    centre = float(np.sum(omega * weight) / np.sum(weight)) if weight.sum() > 0 else float(omega.mean())
    horizon = 40 * 2 * np.pi / centre
    dt = min(2 * np.pi / (20 * omega[-1]), horizon / 400)
    t = np.arange(0.0, horizon + dt, dt)
    K = np.nan_to_num(np.abs(impulse_response_from_damping(omega, damping, t)))
    above = np.nonzero((K > KERNEL_FLOOR * K.max(axis=0, keepdims=True)).any(axis=1))[0]
    end = t[above[-1]] * 1.2 if above.size else horizon
    return t[t <= max(end, 10 * dt)]


def irf(ds: xr.Dataset, dofs=None, *, speed=None, pairs=None, t=None, tail: bool = True) -> Figure:  # noqa: F821
    """Memory kernels K_ik(t): from the data by the cosine transform of B (fluid-memory §7.1,
    with the w^-2 tail unless ``tail=False``) and, when the dataset is fitted, from the model
    (C_r exp(A_r t) B_r). t: times in s (automatic by default)."""
    if "radiation_damping" not in ds:
        raise Hydro2VesselError("the dataset has no radiation damping")
    s = select_speed(ds, speed)
    fitted = "radiation_model_A" in ds
    mimo, blocks = _model(ds, s) if fitted else (None, {})
    pairs = pairs or _pairs(ds, dofs, s, blocks)
    if not pairs:
        raise Hydro2VesselError("no coupling to plot")
    labels = [str(d) for d in ds[INFLUENCED].values]
    omega = ds[OMEGA].values
    B, _ = _matrix_over_omega(ds, "radiation_damping", s)
    columns = np.stack([B[:, i, k] for i, k in pairs], axis=1)
    if t is None:  # the diagonal kernels set the time axis: couplings ring longer on spiky data
        diagonal = [row for row, (i, k) in enumerate(pairs) if i == k] or list(range(len(pairs)))
        t = kernel_time_grid(omega, columns[:, diagonal])
    t = np.asarray(t, float)
    K_data = impulse_response_from_damping(omega, columns, t, tail=tail)
    K_model = impulse_response_from_model(*mimo, t) if fitted else None
    fig, axes = new_figure(len(pairs), 1, width=8.0)
    for row, (i, k) in enumerate(pairs):
        ax = axes[row, 0]
        li, lk = labels[i], labels[k]
        ax.set_gid(f"irf/{li}/{lk}")
        missing = int((~np.isfinite(columns[:, row])).sum())
        if np.isfinite(K_data[:, row]).all():
            note = f"; {missing} NaN frequenc{'y' if missing == 1 else 'ies'} left out" if missing else ""
            ax.plot(t, K_data[:, row], "-", lw=1.6,
                    label="from B(ω) (cosine transform" + (" + tail" if tail else "") + note + ")")
        if K_model is not None:
            ax.plot(t, K_model[:, i, k], "--", lw=1.2, label="model")
        symbol = matrix_symbol("K", labels, i, k)
        ax.set_ylabel(f"{symbol} [{matrix_unit('kernel', li, lk)}]")
        ax.set_title(f"{symbol}(t)  {li}–{lk}", fontsize="medium")
        ax.axhline(0.0, color="0.5", lw=0.6)
        if row == 0:
            ax.legend(fontsize="small", loc="best")
    finish_axes(axes, "t [s]")
    suptitle(fig, _title(ds, "retardation functions K(t)", s))
    return fig
