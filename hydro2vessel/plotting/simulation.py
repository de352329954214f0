"""Plots of a time-domain simulation output (``simulation.md`` §8): time series and spectra.

The output dataset has the dimension ``time`` (s), ``eta`` (pose: N, E, D in m, then roll,
pitch, yaw in rad) and ``nu`` over time and a DOF dimension, ``wave_elevation`` over time (and
optionally the points where it was evaluated, the earth origin first), the loads ``tau_*``, the
wave component table ``components`` and the sea-state parameters as attributes.

The input spectrum is rebuilt from the component table (S(w_j) = a_j^2 / (2 dw_j), summed over
directions), so the comparison needs no spectrum formula. The table is read either as one
variable ``components`` over (``component``, field) with field labels such as ``omega`` and
``amplitude`` (or the order omega, chi, a, epsilon, k of §8), or as variables over ``component``
whose names hold ``omega`` and ``amplitude``.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..dataset import RIGID_DOFS
from ..errors import Hydro2VesselError
from ._common import angle_factor, finish_axes, new_figure, suptitle, vector_unit

TIME = "time"
POSE_LABELS = ("N", "E", "D", "roll φ", "pitch θ", "yaw ψ")
# attribute spellings accepted for the sea state (first found wins): hydro2vessel.simulation's
# output (simulation/output.py: wave_spectrum, waves_Hs, ...) first, then other spellings
SEA_STATE_ATTRS = {
    "spectrum": ("wave_spectrum", "spectrum", "spectrum_type"),
    "Hs": ("waves_Hs", "Hs", "hs", "significant_wave_height", "H_s"),
    "Tp": ("waves_Tp", "Tp", "tp", "peak_period", "T_p"),
    "gamma": ("waves_spectrum_gamma", "gamma", "peak_enhancement", "jonswap_gamma"),
    "T_ramp": ("ramp_time", "T_ramp", "t_ramp", "ramp_duration"),
}


def sea_state(sim: xr.Dataset) -> dict:
    """The sea-state attributes of a simulation output that this module recognises."""
    out = {}
    for key, names in SEA_STATE_ATTRS.items():
        for name in names:
            if name in sim.attrs:
                out[key] = sim.attrs[name]
                break
    return out


def _dof_dim(var: xr.DataArray) -> str | None:
    others = [d for d in var.dims if d not in (TIME, "body")]
    return others[0] if others else None


def _dof_labels(var: xr.DataArray, dim: str) -> list[str]:
    if dim in var.coords:
        return [str(v) for v in var[dim].values]
    return list(RIGID_DOFS[: var.sizes[dim]])


def _check(sim: xr.Dataset) -> np.ndarray:
    if TIME not in sim.dims:
        raise Hydro2VesselError("not a simulation output: no 'time' dimension (simulation.md §8)")
    return np.asarray(sim[TIME].values, float)


def _elevation(sim: xr.Dataset):
    """The wave elevation at the first evaluation point (the earth origin), and its label."""
    if "wave_elevation" not in sim:
        return None, ""
    var = sim["wave_elevation"]
    extra = [d for d in var.dims if d != TIME]
    label = "ζ"
    if extra:
        first = {d: 0 for d in extra}
        if extra[0] in var.coords:
            label = f"ζ at {var[extra[0]].values[0]}"
        var = var.isel(first)
    return np.asarray(var.values, float), label


def _pose_rows(sim: xr.Dataset, variable: str, dofs):
    if variable not in sim:
        return []
    var = sim[variable]
    if "body" in var.dims:
        var = var.isel(body=0)
    dim = _dof_dim(var)
    if dim is None:
        return []
    labels = _dof_labels(var, dim)
    values = var.transpose(TIME, dim).values
    rows = []
    for k, label in enumerate(labels):
        canonical = label if label in RIGID_DOFS else RIGID_DOFS[k % 6]
        if dofs and not any(str(d).lower() in (label.lower(), canonical.lower()) for d in dofs):
            continue
        rows.append((label, canonical, values[:, k]))
    return rows


# Below these amplitudes a record is numerical noise (a roll of +-2e-7 deg in head seas), drawn
# as zero with a "no motion" note instead of being autoscaled into a signal. Units as plotted.
NO_MOTION = {"m": 1e-6, "deg": 1e-5, "m/s": 1e-6, "deg/s": 1e-5}


def no_motion_tolerance(unit: str) -> float:
    return NO_MOTION.get(unit, 1e-6)


def timeseries(sim: xr.Dataset, dofs=None, *, variable: str = "eta") -> Figure:  # noqa: F821
    """The wave elevation and the pose (or ``variable="nu"``, the velocities) against time; angles
    in degrees. dofs: which components (names such as ``Heave`` or the output's labels). A record
    whose largest value stays below :data:`NO_MOTION` (1e-6 m, 1e-5 deg) is drawn as zero and
    labelled "no motion", not autoscaled."""
    t = _check(sim)
    rows = _pose_rows(sim, variable, dofs)
    zeta, zeta_label = _elevation(sim)
    n = len(rows) + (zeta is not None)
    if n == 0:
        raise Hydro2VesselError(f"the simulation output has neither wave_elevation nor {variable}")
    fig, axes = new_figure(n, 1, row_height=1.8)
    row = 0
    if zeta is not None:
        ax = axes[0, 0]
        ax.set_gid("timeseries/wave_elevation")
        ax.plot(t, zeta, lw=0.8, label=zeta_label)
        ax.set_ylabel("ζ [m]")
        ax.set_title("wave elevation (positive up)", fontsize="medium")
        row = 1
    quantity = "position" if variable == "eta" else "velocity"
    for label, canonical, values in rows:
        ax = axes[row, 0]
        ax.set_gid(f"timeseries/{variable}/{label}")
        factor = angle_factor(canonical, quantity)
        unit = vector_unit(quantity, canonical)
        scaled = values * factor
        tolerance = no_motion_tolerance(unit)
        if not np.any(np.abs(scaled) >= tolerance):
            ax.plot(t, np.zeros_like(scaled), lw=0.8, label=label)
            ax.set_ylim(-1.0, 1.0)
            ax.text(0.5, 0.5, f"no motion (|{label}| < {tolerance:g} {unit} throughout)", transform=ax.transAxes,
                    ha="center", va="center", fontsize="small")
        else:
            ax.plot(t, scaled, lw=0.8, label=label)
        name = POSE_LABELS[RIGID_DOFS.index(canonical)] if variable == "eta" and canonical in RIGID_DOFS else label
        ax.set_ylabel(f"{name} [{unit}]")
        ax.set_title(f"{variable} {label}", fontsize="medium")
        row += 1
    finish_axes(axes, "t [s]")
    suptitle(fig, _sea_state_title(sim, "time series"))
    return fig


def _sea_state_title(sim, what) -> str:
    state = sea_state(sim)
    parts = [str(state["spectrum"])] if "spectrum" in state else []
    for key, unit in (("Hs", "m"), ("Tp", "s"), ("gamma", "")):
        if key in state:
            try:
                parts.append(f"{'γ' if key == 'gamma' else key} = {float(state[key]):g}{(' ' + unit) if unit else ''}")
            except (TypeError, ValueError):
                pass
    return f"simulation {what}" + (f": {', '.join(parts)}" if parts else "")


OMEGA_FIELDS = ("omega", "w", "ω", "frequency")
AMPLITUDE_FIELDS = ("amplitude", "a", "amp")


def _field(fields, exact, part) -> int:
    for k, name in enumerate(fields):
        if name in exact:
            return k
    for k, name in enumerate(fields):
        if part in name:
            return k
    raise Hydro2VesselError(f"the component table has no {part} field (fields: {', '.join(fields)})")


def component_table(sim: xr.Dataset):
    """(omega, amplitude) of the wave components, or None when the output has no table."""
    if "components" in sim and sim["components"].ndim == 2:
        var = sim["components"]
        dim = [d for d in var.dims if d != "component"][0] if "component" in var.dims else var.dims[1]
        comp = [d for d in var.dims if d != dim][0]
        values = var.transpose(comp, dim).values
        if dim in var.coords:
            fields = [str(v).lower() for v in var[dim].values]
            return values[:, _field(fields, OMEGA_FIELDS, "omega")].astype(float), \
                values[:, _field(fields, AMPLITUDE_FIELDS, "amplitude")].astype(float)
        return values[:, 0].astype(float), values[:, 2].astype(float)  # omega, chi, a, epsilon, k
    omega = [n for n in sim.data_vars if "component" in sim[n].dims and "omega" in n.lower()]
    amplitude = [n for n in sim.data_vars if "component" in sim[n].dims and "amplitude" in n.lower()]
    if omega and amplitude:
        return np.asarray(sim[omega[0]].values, float), np.asarray(sim[amplitude[0]].values, float)
    return None


def discrete_spectrum(omega, amplitude):
    """The one-sided spectrum S(w) (m^2 s) of discrete components: the energy a^2/2 of the
    components at each distinct frequency, divided by the width of the frequency's bin (midpoints
    between neighbouring frequencies). Returns (w, S)."""
    omega, amplitude = np.asarray(omega, float), np.asarray(amplitude, float)
    w, inverse = np.unique(np.round(omega, 12), return_inverse=True)
    energy = np.bincount(inverse, weights=amplitude**2 / 2, minlength=w.size)
    if w.size == 1:
        return w, energy
    edges = np.concatenate([[w[0] - (w[1] - w[0]) / 2], (w[1:] + w[:-1]) / 2, [w[-1] + (w[-1] - w[-2]) / 2]])
    return w, energy / np.diff(edges)


def estimated_spectrum(t, x, *, segments: int = 8):
    """Welch estimate of the one-sided spectrum of x(t) per rad/s: (w, S) with int S dw = var x."""
    from scipy.signal import welch

    dt = float(np.median(np.diff(t)))
    nperseg = max(16, min(x.size, int(2 ** np.floor(np.log2(max(x.size / segments * 2, 16))))))
    f, S = welch(x - np.mean(x), fs=1.0 / dt, nperseg=nperseg, detrend=False)
    return 2 * np.pi * f, S / (2 * np.pi)


def wave_band(table) -> tuple[float, float] | None:
    """The frequencies (rad/s) of the wave components that carry the energy (99 % of it)."""
    omega, amplitude = np.abs(np.asarray(table[0], float)), np.asarray(table[1], float)
    if omega.size == 0 or not np.any(amplitude):
        return None
    order = np.argsort(omega)
    share = np.cumsum(amplitude[order] ** 2) / np.sum(amplitude**2)
    lo = omega[order][np.searchsorted(share, 0.005)]
    hi = omega[order][min(np.searchsorted(share, 0.995), omega.size - 1)]
    return float(lo), float(hi)


def _scale_to_wave_band(ax, w, S, band) -> None:
    """The y axis of a response spectrum scaled to its wave-frequency part: the drift (slow
    surge, sway, yaw) below the band would otherwise flatten it to a line. What is cut is said."""
    lo, hi = band
    inside = (w >= 0.8 * lo) & (w <= 1.2 * hi)
    if not inside.any():
        return
    top = float(np.max(S[inside]))
    peak = float(np.max(S))
    if top > 0 and peak > 1.5 * top:
        ax.set_ylim(0.0, 1.15 * top)
        k = int(np.argmax(S))
        ax.text(0.99, 0.95, f"low-frequency peak off scale: {peak:.3g} at {w[k]:.3g} rad/s",
                transform=ax.transAxes, ha="right", va="top", fontsize="x-small")
        ax.axvspan(lo, hi, color="0.9", zorder=0, lw=0)


def spectrum(sim: xr.Dataset, dofs=None, *, variable: str = "eta", omega_max: float | None = None) -> Figure:  # noqa: F821
    """The wave elevation's spectrum estimated from the simulated record against the input
    spectrum (rebuilt from the component table), and the response spectra of the pose; the ramp
    (attribute ``T_ramp``) is left out. Rotations in deg^2 s. Hs from 4 sqrt(m0) in the legend."""
    t = _check(sim)
    state = sea_state(sim)
    start = float(state.get("T_ramp", 0.0) or 0.0)
    keep = t >= start
    if keep.sum() < 32:
        raise Hydro2VesselError("too short a record after the ramp-up for a spectrum")
    zeta, zeta_label = _elevation(sim)
    rows = _pose_rows(sim, variable, dofs)
    n = len(rows) + (zeta is not None)
    if n == 0:
        raise Hydro2VesselError(f"the simulation output has neither wave_elevation nor {variable}")
    fig, axes = new_figure(n, 1, row_height=2.0, width=8.0)
    table = component_table(sim)
    limit = omega_max
    if limit is None and table is not None:
        limit = 1.5 * float(np.max(table[0]))
    band = wave_band(table) if table is not None else None
    row = 0
    if zeta is not None:
        ax = axes[0, 0]
        ax.set_gid("spectrum/wave_elevation")
        w, S = estimated_spectrum(t[keep], zeta[keep])
        m0 = np.trapezoid(S, w)
        ax.plot(w, S, lw=1.2, label=f"simulated {zeta_label} (Hs = {4 * np.sqrt(m0):.3g} m)")
        if table is not None:
            wi, Si = discrete_spectrum(*table)
            ax.plot(wi, Si, "-", lw=1.2, label=f"input components (Hs = {4 * np.sqrt(np.sum(table[1] ** 2) / 2):.3g} m)")
        ax.set_ylabel("S_ζ [m² s]")
        ax.set_title("wave spectrum", fontsize="medium")
        ax.legend(fontsize="small", loc="best")
        row = 1
    for label, canonical, values in rows:
        ax = axes[row, 0]
        ax.set_gid(f"spectrum/{variable}/{label}")
        factor = angle_factor(canonical, "position" if variable == "eta" else "velocity")
        w, S = estimated_spectrum(t[keep], values[keep] * factor)
        ax.plot(w, S, lw=1.2, label=f"{label} (σ = {np.sqrt(np.trapezoid(S, w)):.3g})")
        if band is not None:
            _scale_to_wave_band(ax, w, S, band)
        unit = vector_unit("position" if variable == "eta" else "velocity", canonical)
        ax.set_ylabel(f"S [{unit}² s]")
        ax.set_title(f"{variable} {label}", fontsize="medium")
        ax.legend(fontsize="small", loc="best")
        row += 1
    for ax in axes.ravel():
        if limit:
            ax.set_xlim(0.0, limit)
    finish_axes(axes, "ω [rad/s]")
    suptitle(fig, _sea_state_title(sim, "spectra"))
    return fig
