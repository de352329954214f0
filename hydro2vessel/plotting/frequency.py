"""Frequency-domain plots of a vessel dataset: added mass and damping, RAOs, mean drift."""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..dataset import DIRECTION, INFLUENCED, OMEGA, RADIATING, SPEED
from ..errors import Hydro2VesselError
from ..physics import unit_consistent_factors
from ._common import (SYMBOLS, angle_factor, finish_axes, heading_label, matrix_unit, new_figure, select_dofs,
                      select_headings, select_speed, suptitle, vector_unit)

SIGNIFICANT_COUPLING = 1e-2  # off-diagonal pairs plotted by default: max|X_ij| / sqrt(max|X_ii| max|X_jj|)
NEGLIGIBLE_DIAGONAL = 1e-4   # diagonal entries below this of the largest (unit-consistent) are noise
MAX_DEFAULT_PAIRS = 16       # by default at most this many rows: the diagonal, then the strongest couplings
PHASE_MASK = 1e-2            # phases are not drawn where the amplitude is below this of the DOF's peak


def _title(ds: xr.Dataset, what: str, speed_index: int) -> str:
    name = ds.attrs.get("vessel_name") or ds.attrs.get("source_code", "")
    U = float(ds[SPEED].values[speed_index])
    return f"{name}: {what}" + (f", U = {U:g} m/s" if ds.sizes[SPEED] > 1 or U != 0 else "")


def matrix_symbol(symbol: str, labels, i: int, j: int) -> str:
    """A33 for single bodies, A(3,9) when DOF numbers have two digits."""
    return f"{symbol}{i + 1}{j + 1}" if len(labels) <= 9 else f"{symbol}({i + 1},{j + 1})"


def _matrix_over_omega(ds: xr.Dataset, name: str, speed_index: int) -> tuple[np.ndarray, str]:
    """(omega, i, j) values at one speed; the 90 deg block of heading-dependent (U > 0) data."""
    var = ds[name].isel({SPEED: speed_index})
    note = ""
    if DIRECTION in var.dims:
        beta = var[DIRECTION].values
        k = int(np.argmin(np.abs(np.angle(np.exp(1j * (beta - np.pi / 2))))))
        var, note = var.isel({DIRECTION: k}), f" ({heading_label(beta[k])} block)"
    return var.transpose(OMEGA, INFLUENCED, RADIATING).values, note


def significant_pairs(ds: xr.Dataset, labels, speed_index: int = 0, names=("added_mass", "radiation_damping"),
                      threshold: float = SIGNIFICANT_COUPLING, limit: int | None = MAX_DEFAULT_PAIRS
                      ) -> list[tuple[int, int]]:
    """The diagonal entries that are not noise, plus the upper-triangle couplings that matter in
    any of ``names`` (unit-consistent entries, fluid-memory §3.2), the strongest first when there
    are more than ``limit`` rows in all."""
    all_labels = [str(d) for d in ds[INFLUENCED].values]
    index = [all_labels.index(label) for label in labels]
    f = unit_consistent_factors(ds)
    peaks = []
    for name in names:
        if name in ds:
            values, _ = _matrix_over_omega(ds, name, speed_index)
            peaks.append(np.abs(np.nan_to_num(values) * f[:, None] * f[None, :]).max(axis=0))
    if not peaks:
        return []
    largest = max(float(np.diag(p).max()) for p in peaks)
    diagonal = [(i, i) for i in index if any(p[i, i] > NEGLIGIBLE_DIAGONAL * largest for p in peaks)]
    strength = {}
    for a, i in enumerate(index):
        for j in index[a + 1:]:
            ratio = max((p[i, j] / np.sqrt(p[i, i] * p[j, j]) if p[i, i] > 0 and p[j, j] > 0 else 0.0) for p in peaks)
            if ratio > threshold and (i, i) in diagonal and (j, j) in diagonal:
                strength[(i, j)] = ratio
    room = max(limit - len(diagonal), 0) if limit else len(strength)
    couplings = sorted(sorted(strength, key=strength.get, reverse=True)[:room])
    return sorted(diagonal + couplings, key=lambda ij: (ij[0], ij[1]))


def coefficients(ds: xr.Dataset, dofs=None, *, speed=None, pairs=None) -> Figure:  # noqa: F821
    """Added mass A(w) and radiation damping B(w) per DOF pair, with A(0) (marker at w = 0) and
    A(inf) (dashed line) where the dataset has them.

    dofs: DOF names to include (default all); pairs: explicit 0-based (i, j) pairs (default: the
    diagonal and the significant couplings among ``dofs``); speed: forward speed in m/s (default
    the first). Returns the Figure; one row per pair, columns A and B.
    """
    if "added_mass" not in ds and "radiation_damping" not in ds:
        raise Hydro2VesselError("the dataset has no added mass or damping to plot")
    s = select_speed(ds, speed)
    labels = [str(d) for d in ds[INFLUENCED].values]
    if pairs is None:
        pairs = significant_pairs(ds, select_dofs(ds, dofs), s)
    if not pairs:
        raise Hydro2VesselError("no DOF pair with data to plot")
    omega = ds[OMEGA].values
    columns = [n for n in ("added_mass", "radiation_damping") if n in ds]
    fig, axes = new_figure(len(pairs), len(columns))
    data = {n: _matrix_over_omega(ds, n, s) for n in columns}
    a0 = ds["added_mass_zero_frequency"].isel({SPEED: s}).values if "added_mass_zero_frequency" in ds else None
    ainf = ds["added_mass_infinite_frequency"].isel({SPEED: s}).values \
        if "added_mass_infinite_frequency" in ds else None
    for row, (i, j) in enumerate(pairs):
        for col, name in enumerate(columns):
            ax = axes[row, col]
            values, note = data[name]
            symbol = matrix_symbol(SYMBOLS[name], labels, i, j)
            ax.set_gid(f"{name}/{labels[i]}/{labels[j]}")
            ax.plot(omega, values[:, i, j], "-", lw=1.4, label=f"{SYMBOLS[name]}(ω)")
            if name == "added_mass":
                if a0 is not None and np.isfinite(a0[i, j]):
                    ax.plot([0.0], [a0[i, j]], "o", ms=5, clip_on=False, zorder=3, label="A(0)")
                if ainf is not None and np.isfinite(ainf[i, j]):
                    ax.axhline(ainf[i, j], ls="--", lw=1.0, color="0.3", label="A(∞)")
            ax.set_title(f"{symbol}  {labels[i]}–{labels[j]}{note}", fontsize="medium")
            ax.set_ylabel(f"{symbol} [{matrix_unit(name, labels[i], labels[j])}]")
            ax.set_xlim(left=0.0)
            if row == 0:
                ax.legend(fontsize="small", loc="best")
    finish_axes(axes, "ω [rad/s]")
    suptitle(fig, _title(ds, "added mass and potential damping", s))
    return fig


def _vector_rows(ds, variable, dofs, headings, speed):
    s = select_speed(ds, speed)
    var = ds[variable].isel({SPEED: s})
    dof_dim = INFLUENCED if INFLUENCED in var.dims else RADIATING
    values = var.transpose(OMEGA, DIRECTION, dof_dim).values
    labels = [str(d) for d in var[dof_dim].values]
    # DOFs whose (unit-consistent) values are noise, e.g. the yaw moment on an axisymmetric body,
    # are left out unless asked for
    f = unit_consistent_factors(ds)  # moments / L; rotations (rad/m) * L
    peak = np.abs(np.nan_to_num(values)).max(axis=(0, 1)) * (1 / f if dof_dim == RADIATING else f)
    with_data = [label for k, label in enumerate(labels) if np.isfinite(values[:, :, k]).any()
                 and peak[k] > (0.0 if dofs else NEGLIGIBLE_DIAGONAL * peak.max())]
    chosen = select_dofs(ds, dofs, available=with_data)
    if not chosen:
        raise Hydro2VesselError(f"{variable}: no DOF with data to plot")
    return s, values, labels, chosen, select_headings(ds, headings)


def rao(ds: xr.Dataset, dofs=None, *, kind: str = "motion", headings=None, speed=None) -> Figure:  # noqa: F821
    """Amplitude and phase of the motion RAO (``kind="motion"``) or the excitation force
    (``kind="force"``) per DOF, one line per heading (degrees; default 0, 45, 90, 135, 180 where
    present). Rotational motions in deg/m, phases in degrees (lead relative to the wave at the
    phase reference point); phases of components below 1 % of the DOF's peak are not drawn."""
    variable = {"motion": "motion_rao", "force": "excitation_force"}.get(kind)
    if variable is None:
        raise Hydro2VesselError(f"unknown RAO kind {kind!r}: use 'motion' or 'force'")
    if variable not in ds:
        raise Hydro2VesselError(f"the dataset has no {variable}" + (" (try the force RAO)" if kind == "motion" else ""))
    s, values, labels, chosen, columns = _vector_rows(ds, variable, dofs, headings, speed)
    omega, beta = ds[OMEGA].values, ds[DIRECTION].values
    fig, axes = new_figure(len(chosen), 2)
    quantity = "motion" if kind == "motion" else "force"
    for row, label in enumerate(chosen):
        k = labels.index(label)
        factor = angle_factor(label, quantity)
        amp_ax, phase_ax = axes[row]
        amp_ax.set_gid(f"{variable}/{label}/amplitude")
        phase_ax.set_gid(f"{variable}/{label}/phase")
        peak = np.nanmax(np.abs(values[:, columns, k]))
        for b in columns:
            x = values[:, b, k]
            amp_ax.plot(omega, np.abs(x) * factor, label=heading_label(beta[b]))
            phase = np.degrees(np.angle(x))
            phase = np.where(phase <= -180.0, 180.0, phase)
            phase_ax.plot(omega, np.where(np.abs(x) >= PHASE_MASK * peak, phase, np.nan), label=heading_label(beta[b]))
        amp_ax.set_ylabel(f"|{label}| [{vector_unit(quantity, label)}]")
        amp_ax.set_title(f"{label} {'motion RAO' if kind == 'motion' else 'excitation force'}", fontsize="medium")
        phase_ax.set_ylabel("phase [deg]")
        phase_ax.set_ylim(-180, 180)
        phase_ax.set_yticks([-180, -90, 0, 90, 180])
        if row == 0:
            amp_ax.legend(fontsize="small", loc="best")
    finish_axes(axes, "ω [rad/s]")
    what = "motion RAOs" if kind == "motion" else "excitation forces per unit wave amplitude"
    suptitle(fig, _title(ds, what, s))
    return fig


def drift(ds: xr.Dataset, dofs=None, *, headings=None, speed=None, variable: str = "mean_drift_force") -> Figure:  # noqa: F821
    """Mean drift force coefficients (signed, per unit amplitude squared) per DOF, one line per
    heading (degrees)."""
    if variable not in ds:
        raise Hydro2VesselError(f"the dataset has no {variable}")
    s, values, labels, chosen, columns = _vector_rows(ds, variable, dofs, headings, speed)
    omega, beta = ds[OMEGA].values, ds[DIRECTION].values
    fig, axes = new_figure(len(chosen), 1, width=8.0)
    for row, label in enumerate(chosen):
        k = labels.index(label)
        ax = axes[row, 0]
        ax.set_gid(f"{variable}/{label}")
        for b in columns:
            ax.plot(omega, values[:, b, k], label=heading_label(beta[b]))
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.set_ylabel(f"{label} [{vector_unit('drift', label)}]")
        ax.set_title(f"{label} mean drift", fontsize="medium")
        if row == 0:
            ax.legend(fontsize="small", loc="best")
    finish_axes(axes, "ω [rad/s]")
    suptitle(fig, _title(ds, "mean drift force coefficients", s))
    return fig
