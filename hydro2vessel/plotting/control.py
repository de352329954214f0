"""Figures of the control-design models: natural periods over loading conditions (MSS
``loadcond``, computed) and the manoeuvring model's equivalent matrices (MSS ``plotAB_eq``)."""

from __future__ import annotations

import xarray as xr

from ..dataset import INFLUENCED, OMEGA, PEAK, SPEED
from ..errors import Hydro2VesselError
from ._common import SYMBOLS, finish_axes, matrix_unit, new_figure, select_dofs, select_speed, suptitle
from .frequency import _matrix_over_omega, matrix_symbol, significant_pairs


def _name(ds: xr.Dataset) -> str:
    return str(ds.attrs.get("vessel_name") or ds.attrs.get("source_code", "vessel"))


def periods(ds: xr.Dataset, dofs=None, *, speed=None, n: int = 25) -> Figure:  # noqa: F821
    """Roll period against GM_T, pitch period against GM_L and heave period against draught,
    computed for each value (coupled, solid; decoupled at the CG, dashed) with the
    loading-condition model of :data:`hydro2vessel.control.periods.LOADING_MODEL`; the design point
    starred. ``dofs`` is not used (the three panels are fixed)."""
    from ..control.periods import loading_conditions

    s = select_speed(ds, speed)
    sweep = loading_conditions(ds, s, n=n)
    panels = [("Roll", "GM_T", sweep["GM_T"].values, "GM_T_design", "GM_T [m]"),
              ("Pitch", "GM_L", sweep["GM_L"].values, "GM_L_design", "GM_L [m]")]
    if "draught" in sweep.coords:
        panels.append(("Heave", "draught", sweep["draught"].values, "draught_design", "draught T [m]"))
    fig, axes = new_figure(len(panels), 1, sharex=False, row_height=2.6, width=8.5)
    for ax, (dof, _, x, design_key, xlabel) in zip(axes[:, 0], panels):
        key = dof.lower()
        ax.set_gid(f"periods/{dof}")
        ax.plot(x, sweep[f"period_{key}"].values, "-", lw=1.6, label="coupled (reference point)")
        ax.plot(x, sweep[f"period_{key}_decoupled"].values, "--", lw=1.2, label="decoupled (CG)")
        x0, T0 = sweep.attrs[design_key], sweep.attrs[f"period_{key}_design"]
        ax.plot([x0], [T0], "r*", ms=10, zorder=3, label=f"design: {x0:.4g} m, T = {T0:.3g} s")
        ax.axhline(T0, color="0.4", lw=0.8)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(f"T_{dof.lower()} [s]")
        ax.set_title(f"{dof} natural period against {xlabel.split(' [')[0]}", fontsize="medium")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small", loc="best")
    suptitle(fig, f"{_name(ds)}: natural periods against the loading condition\n(computed: GM by KG, draught by "
                  "mass at the CG; A(ω), B(ω) of the design)")
    return fig


def maneuvering(ds: xr.Dataset, dofs=None, *, speed=None) -> Figure:  # noqa: F821
    """A_ij(w) and B_ij(w) with the equivalent A_eq,ij and B_eq,ij at each peak frequency w_p (red
    squares), as MSS's plotAB_eq: one row per DOF pair (the diagonal and the significant couplings
    among ``dofs``), columns A and B."""
    if "added_mass_equivalent" not in ds:
        raise Hydro2VesselError("the dataset has no manoeuvring model: run 'hydro2vessel maneuvering' first")
    s = select_speed(ds, speed)
    labels = [str(d) for d in ds[INFLUENCED].values]
    pairs = significant_pairs(ds, select_dofs(ds, dofs), s)
    if not pairs:
        raise Hydro2VesselError("no DOF pair with data to plot")
    omega, peaks = ds[OMEGA].values, ds[PEAK].values
    fig, axes = new_figure(len(pairs), 2)
    for col, (name, eq) in enumerate((("added_mass", "added_mass_equivalent"),
                                      ("radiation_damping", "radiation_damping_equivalent"))):
        values, note = _matrix_over_omega(ds, name, s)
        equivalent = ds[eq].isel({SPEED: s}).values
        for row, (i, j) in enumerate(pairs):
            ax = axes[row, col]
            symbol = matrix_symbol(SYMBOLS[name], labels, i, j)
            ax.set_gid(f"{eq}/{labels[i]}/{labels[j]}")
            ax.plot(omega, values[:, i, j], "-o", ms=2.5, lw=1.2, label="data")
            ax.plot(peaks, equivalent[:, i, j], "-s", color="tab:red", ms=5, lw=1.2, label="equivalent at ω_p")
            ax.set_title(f"{symbol}  {labels[i]}–{labels[j]}{note}", fontsize="medium")
            ax.set_ylabel(f"{symbol} [{matrix_unit(name, labels[i], labels[j])}]")
            ax.set_xlim(left=0.0)
            if row == 0:
                ax.legend(fontsize="small", loc="best")
    finish_axes(axes, "ω, ω_p [rad/s]")
    U = float(ds[SPEED].values[s])
    suptitle(fig, f"{_name(ds)}: manoeuvring model A_eq, B_eq ({ds.attrs.get('maneuvering_spectrum', 'pm')} "
                  f"weighting)" + (f", U = {U:g} m/s" if U else ""))
    return fig
