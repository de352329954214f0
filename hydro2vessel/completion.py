"""Steps every import shares, applied after a format module has read its files.

:func:`finish` applies vessel particulars, moves the data to the requested reference point,
mirrors headings for symmetric hulls and adds the encounter frequency. Each step is recorded in
the ``history`` attribute.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from . import dataset as dsm
from . import transforms
from .dataset import DIRECTION
from .errors import ConventionError
from .particulars import load_particulars


def apply_particulars(ds: xr.Dataset, particulars) -> xr.Dataset:
    """Set Lpp, beam, draught, ... from particulars (they override the source, with a note)."""
    data = load_particulars(particulars) if not (isinstance(particulars, dict) and "_origin" in particulars) \
        else particulars
    vessel = data.get("vessel", {}) if data else {}
    if not vessel:
        return ds
    out = ds.copy()
    origin = data.get("_origin", "particulars")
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
    beta = ds[DIRECTION].values
    tol = transforms.HEADING_TOL
    lower = np.all(beta <= np.pi + tol)
    upper = np.all((beta >= np.pi - tol) | (beta <= tol))
    return bool(beta.size > 1 and (lower or upper))


def finish(ds: xr.Dataset, *, reference="co", mirror="auto", particulars=None) -> xr.Dataset:
    """Particulars, reference point, mirroring and encounter frequency (see :func:`hydro2vessel.read`)."""
    ds = apply_particulars(ds, particulars)
    if isinstance(reference, str) and reference == "co" and dsm.BODY in ds.dims:
        reference = "source"  # several bodies keep their own reference points unless asked
    if not (isinstance(reference, str) and reference == "source"):
        ds = transforms.move_reference_point(ds, reference)
    if mirror is True:
        ds = transforms.mirror_headings(ds)
    elif mirror == "auto" and half_circle(ds):
        try:
            ds = transforms.mirror_headings(ds)
        except ConventionError as why:
            dsm.add_history(ds, f"headings not mirrored: {why}")
    elif mirror not in (False, "auto"):
        raise ConventionError(f"mirror must be 'auto', True or False, not {mirror!r}")
    ds = transforms.add_encounter_frequency(ds)
    return mirror_particulars_in_attrs(ds)


PARTICULAR_VARIABLES = ("Lpp", "beam", "draught", "displacement_volume", "mass", "center_of_gravity",
                        "center_of_buoyancy", "radii_of_gyration", "rho", "g")


def mirror_particulars_in_attrs(ds: xr.Dataset) -> xr.Dataset:
    """conventions §12: particulars, rho, g and depth are global attributes too (where known), so
    that ``ncdump -h`` tells what the file describes."""
    values = {}
    for name in PARTICULAR_VARIABLES:
        if name in ds.variables and np.isfinite(ds.variables[name].values).all():
            v = np.asarray(ds.variables[name].values, float)
            values[name] = float(v) if v.ndim == 0 else v.ravel()
    depth = float(ds["water_depth"].values) if "water_depth" in ds else np.inf
    values["water_depth"] = depth if np.isfinite(depth) else "inf"
    out = ds.copy(deep=False)
    dsm.set_attrs(out, **values)
    return out
