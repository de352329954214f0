"""The finishing step every import shares, after the assembler (:mod:`.assemble`).

:func:`finish` applies vessel particulars (:func:`apply_particulars`), optionally estimates the
strip-theory surge terms (:func:`hydro2vessel.completion.estimate_surge`), zeroes the equilibrium
residues of the restoring matrix (:func:`hydro2vessel.completion.remove_equilibrium_residues`),
moves the data to the requested reference point, mirrors headings for symmetric hulls, optionally
adds viscous damping (:func:`hydro2vessel.completion.add_viscous_damping`) and adds the encounter
frequency. Each step is recorded in the ``history`` attribute; the completion steps that change,
fill in or add data (surge estimate, residues, mirroring, viscous damping) are also recorded with
their parameters as JSON records in the ``completion_steps`` attribute.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr

from .. import dataset as dsm
from .. import transforms
from ..completion import SURGE_METHODS, add_viscous_damping, estimate_surge, remove_equilibrium_residues
from ..dataset import DIRECTION
from ..errors import ConventionError
from ..particulars import check_against_data, load_particulars, viscous_settings


def apply_particulars(ds: xr.Dataset, particulars) -> xr.Dataset:
    """Set Lpp, beam, draught, ... from particulars (they override the source, with a note)."""
    data = load_particulars(particulars) if not (isinstance(particulars, dict) and "_origin" in particulars) \
        else particulars
    vessel = data.get("vessel", {}) if data else {}
    if not vessel:
        return ds
    origin = data.get("_origin", "particulars")
    check_against_data(vessel, ds, origin)
    out = ds.copy()
    for key in ("Lpp", "beam", "draught", "displacement_volume"):
        if key not in vessel:
            continue
        value = float(vessel[key])
        if key in out and np.isfinite(out[key].values).all() and not np.isclose(float(out[key].values), value):
            dsm.add_history(out, f"{key} {float(out[key].values):.6g} of the source replaced by {value:.6g} "
                                 f"from {origin}")
        out[key] = xr.Variable((), value, dsm.variable_attrs(key))
        dsm.set_attrs(out, **{key: value})
    for key in ("center_of_gravity", "radii_of_gyration"):
        if key in vessel:
            if key in out and np.isfinite(out[key].values).all() and not np.allclose(out[key].values, vessel[key]):
                dsm.add_history(out, f"{key} of the source replaced by {vessel[key]} from {origin}")
            out[key] = xr.Variable((dsm.SPACE_DIM,), np.asarray(vessel[key], float), dsm.variable_attrs(key))
            dsm.set_attrs(out, **{key: np.asarray(vessel[key], float)})
    if "name" in vessel:
        dsm.set_attrs(out, vessel_name=str(vessel["name"]))
    if "Lpp" in vessel and out.attrs.get("hull_origin_definition", "").startswith("source global origin"):
        dsm.set_attrs(out, hull_origin_definition=dsm.HULL_ORIGIN_CO + "; taken at the source's global "
                      "origin (the modelling rule MSS requires for WAMIT ships)")
    dsm.add_history(out, f"particulars from {origin}: " + ", ".join(f"{k}={v}" for k, v in vessel.items()))
    return out


def half_circle(ds: xr.Dataset) -> bool:
    """True when all headings lie in [0, pi] or all in [pi, 2 pi] (mirroring would complete them)."""
    beta = ds.variables[DIRECTION].values
    tol = transforms.HEADING_TOL
    lower = np.all(beta <= np.pi + tol)
    upper = np.all((beta >= np.pi - tol) | (beta <= tol))
    return bool(beta.size > 1 and (lower or upper))


def finish(ds: xr.Dataset, *, reference="co", mirror="auto", particulars=None, surge_estimate=None,
           viscous=None, equilibrium_residues: bool = True) -> xr.Dataset:
    """Particulars, surge estimate, equilibrium residues of the restoring, reference point,
    mirroring, viscous damping and encounter frequency (see :func:`hydro2vessel.read`).

    ``equilibrium_residues``: zero the restoring terms of a body slightly out of equilibrium
    (:func:`remove_equilibrium_residues`); ``False`` keeps the source's matrix as written.

    ``surge_estimate``: ``"none"`` or ``"soding"`` (:func:`estimate_surge`); default: the
    particulars' ``[surge_estimate] method``, else ``"none"``. It runs at the source's reference
    point, before the move, because its A13 = A15 = 0 assumption is about that point.
    ``viscous``: ``{"time_constants": {dof: s}, "damping_ratios": {dof: ratio}}``
    (:func:`add_viscous_damping`); default: the particulars' ``[viscous_damping]`` section, else
    none. It runs after the move: B_v is diagonal about the output reference point.
    """
    data = load_particulars(particulars) if not (isinstance(particulars, dict) and "_origin" in particulars) \
        else particulars
    ds = apply_particulars(ds, data)
    if surge_estimate is None:
        surge_estimate = (data or {}).get("surge_estimate", {}).get("method", "none")
    if surge_estimate not in SURGE_METHODS:
        raise ConventionError(f"surge_estimate must be one of {', '.join(SURGE_METHODS)}, not {surge_estimate!r}")
    if surge_estimate != "none":
        ds = estimate_surge(ds, method=surge_estimate)
    if equilibrium_residues:
        ds = remove_equilibrium_residues(ds)  # before any move: congruence is exact for a balanced body
    elif equilibrium_residues is not False:
        raise ConventionError(f"equilibrium_residues must be True or False, not {equilibrium_residues!r}")
    if isinstance(reference, str) and reference == "co" and dsm.BODY in ds.dims:
        reference = "source"  # several bodies keep their own reference points unless asked
    if not (isinstance(reference, str) and reference == "source"):
        ds = transforms.move_reference_point(ds, reference)
    before = set(np.round(np.degrees(ds.variables[DIRECTION].values), 6))
    if mirror is True:
        ds = transforms.mirror_headings(ds)
    elif mirror == "auto" and half_circle(ds):
        try:
            ds = transforms.mirror_headings(ds)
        except ConventionError as why:
            dsm.add_history(ds, f"headings not mirrored: {why}")
    elif mirror not in (False, "auto"):
        raise ConventionError(f"mirror must be 'auto', True or False, not {mirror!r}")
    filled = sorted(set(np.round(np.degrees(ds.variables[DIRECTION].values), 6)) - before)
    if filled:
        dsm.record_step(ds, "completion_steps", {
            "step": "mirror_headings", "rule": "X(2pi - beta) = s X(beta), s = (+1, -1, +1, -1, +1, -1); "
            "heading-dependent matrices P X P", "filled_headings_deg": [float(b) for b in filled],
            "basis": "declared" if ds.attrs.get("hull_symmetry") == "xz" else "confirmed by the data"})
    if viscous is None:
        viscous = viscous_settings(data)
    if viscous and (viscous.get("time_constants") or viscous.get("damping_ratios")):
        ds = add_viscous_damping(ds, time_constants=viscous.get("time_constants"),
                                 damping_ratios=viscous.get("damping_ratios"))
    ds = transforms.add_encounter_frequency(ds)
    return mirror_particulars_in_attrs(ds)


PARTICULAR_VARIABLES = ("Lpp", "beam", "draught", "displacement_volume", "mass", "center_of_gravity",
                        "center_of_buoyancy", "radii_of_gyration", "rho", "g")


def mirror_particulars_in_attrs(ds: xr.Dataset) -> xr.Dataset:
    """conventions §12: particulars, rho, g and depth are global attributes too (where known), so
    that ``ncdump -h`` tells what the file describes."""
    values: dict[str, Any] = {}
    for name in PARTICULAR_VARIABLES:
        if name in ds.variables and np.isfinite(ds.variables[name].values).all():
            v = np.asarray(ds.variables[name].values, float)
            values[name] = float(v) if v.ndim == 0 else v.ravel()
    depth = float(ds.variables["water_depth"].values) if "water_depth" in ds else np.inf
    values["water_depth"] = depth if np.isfinite(depth) else "inf"
    out = ds.copy(deep=False)
    dsm.set_attrs(out, **values)
    return out
