"""Terminal warnings about a finished run (issue 16): what the output's ``notes`` record is also
said where the user sees it.

* wave energy outside the vessel data's frequency range (loads extrapolated below the lowest
  frequency, dropped above) or outside the simulated components;
* a large horizontal excursion or yaw of the vessel: a free-floating vessel that drifts away or
  turns round is far from the small-motion model the hydrodynamic data describe.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import xarray as xr

ENERGY_SHARE = 0.01        # warn above 1 % of the wave variance
YAW_DEG = 30.0             # yaw excursion beyond which the relative wave heading has changed much
DRIFT_LENGTHS = 1.0        # horizontal excursion in ship lengths (100 m when the length is unknown)
DRIFT_DEFAULT = 100.0      # m


class RunWarning(UserWarning):
    """Something about a simulated run the user should know before using its results."""


def energy_outside_data(out: xr.Dataset, vessel: xr.Dataset) -> tuple[float, float, float]:
    """(share of the components' variance outside the data's frequency range, omega_min, omega_max)."""
    omega = np.asarray(vessel["omega"].values, float)
    if "component_amplitude" not in out or omega.size == 0:
        return 0.0, np.nan, np.nan
    a2 = np.asarray(out["component_amplitude"].values, float) ** 2
    w = np.abs(np.asarray(out["component_omega"].values, float))
    total = a2.sum()
    lo, hi = float(omega.min()), float(omega.max())
    share = float(a2[(w < lo) | (w > hi)].sum() / total) if total > 0 else 0.0
    return share, lo, hi


def excursions(out: xr.Dataset) -> tuple[float, float]:
    """(largest horizontal distance from the start, or at forward speed from the straight course at U
    along the initial heading, m; largest yaw change, deg) of the first body."""
    if "eta" not in out or "dof" not in out["eta"].dims:
        return 0.0, 0.0
    eta = out["eta"]
    labels = [str(d) for d in eta["dof"].values]
    try:
        x, y, psi = (eta.isel(dof=labels.index(name)).values for name in (labels[0], labels[1], labels[5]))
    except IndexError:
        return 0.0, 0.0
    # at forward speed the reference is the straight course at U along the initial heading
    speed = float(out.attrs.get("forward_speed", 0.0) or 0.0)
    if speed and x.size and "time" in out.coords:
        run = speed * (np.asarray(out["time"].values, float) - float(out["time"].values[0]))
        x, y = x - run * np.cos(psi[0]), y - run * np.sin(psi[0])
    drift = float(np.max(np.hypot(x - x[0], y - y[0]))) if x.size else 0.0
    yaw = float(np.degrees(np.max(np.abs(psi - psi[0])))) if psi.size else 0.0
    return drift, yaw


def warn_about_run(out: xr.Dataset, vessel: xr.Dataset) -> list[str]:
    """Issue the run's warnings (:class:`RunWarning`) and return their texts."""
    messages = []
    share, lo, hi = energy_outside_data(out, vessel)
    if share > ENERGY_SHARE:
        messages.append(f"{100 * share:.3g} % of the wave energy of the run lies outside the frequency range of the "
                        f"vessel data ({lo:.3g}-{hi:.3g} rad/s): its loads are extrapolated below and dropped above")
    outside = float(out.attrs.get("waves_m0_fraction_outside_range", 0.0) or 0.0)
    if outside > ENERGY_SHARE:
        messages.append(f"{100 * outside:.3g} % of the spectrum's energy lies outside the simulated wave components "
                        f"(omega_range {out.attrs.get('waves_omega_range', '?')} rad/s)")
    drift, yaw = excursions(out)
    length = float(vessel["Lpp"].values) if "Lpp" in vessel and np.isfinite(vessel["Lpp"].values).all() else None
    limit = DRIFT_LENGTHS * length if length else DRIFT_DEFAULT
    if drift > limit:
        messages.append(f"the vessel moved {drift:.4g} m horizontally during the run (more than "
                        f"{'one ship length' if length else f'{DRIFT_DEFAULT:g} m'}): no mooring or controller holds "
                        "it; statistics of such a run describe a drifting vessel")
    if yaw > YAW_DEG:
        messages.append(f"the vessel yawed {yaw:.4g} deg from its initial heading during the run (more than "
                        f"{YAW_DEG:g} deg): the relative wave heading, and with it the loads, changed far beyond the "
                        "small-motion assumption")
    for message in messages:
        warnings.warn(message, RunWarning, stacklevel=3)
    out.attrs["run_warnings"] = json.dumps(messages)
    return messages
