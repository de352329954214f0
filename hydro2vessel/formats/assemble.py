"""The one assembler: a reader's :class:`~hydro2vessel.formats.case.SourceCase` -> canonical dataset.

Every reader's case goes through the same steps, in this order:

1. the provenance attributes (source code, version, files with sha256, hull origin and symmetry,
   ``mirrored_headings``, ``restoring_includes_gravity``, where A(0) and A(inf) come from, rho, g,
   depth and the particulars the source states) and the per-body packing of points and scalars;
2. the reader's notes as ``history`` lines, then the frame change
   (:func:`hydro2vessel.transforms.to_canonical`: axes, time convention, headings, positions
   relative to CO);
3. sources that refer each forward speed to its own point: every speed moved to the first
   speed's point and the speeds stacked; sources that refer each body's phases to the wave at
   that body's point: one phase reference (the source origin) for all;
4. the position attributes; a restoring given per speed, frequency and heading split into its
   constant part and ``external_stiffness``; matrices identical at every heading without a
   heading dimension.

The result is in the canonical frame, about the source's reference point(s): the finishing step
(:mod:`.finish`) then applies particulars, completion steps and the requested reference point.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr

from .. import dataset as dsm
from .. import transforms
from ..errors import FormatError
from .case import SourceCase

BODY_POINTS = ("reference_point", "center_of_gravity", "center_of_buoyancy")
BODY_SCALARS = ("mass", "displacement_volume")
PARTICULAR_ATTRS = ("Lpp", "beam", "draught")
# matrices that a forward-speed strip-theory code prints per heading; identical headings collapse
HEADING_MATRICES = ("added_mass", "radiation_damping", "added_mass_additional", "radiation_damping_additional",
                    "hydrostatic_stiffness_additional", "external_stiffness")
VARYING_RESTORING = "external_stiffness"   # where a restoring with extra dimensions waits for its split


def assemble(case: SourceCase) -> xr.Dataset:
    """The canonical dataset of a parsed case (see the module docstring), about the source's
    reference point(s)."""
    varying = _varying_restoring(case.data) or any(_varying_restoring(b.data) for b in case.speeds or ())
    attrs = provenance_attrs(case)
    ds = _stack_speeds(case, attrs) if case.speeds else _canonical(case, case.data, case.forward_speed, attrs,
                                                                   case.notes)
    if case.phases_at_body_points:
        ds = transforms.shift_phase_reference_per_body(ds, np.atleast_2d(ds["reference_point"].values), np.zeros(3))
    set_position_attrs(ds, case.reference_point_name)
    if varying:
        ds = split_varying_restoring(ds, case.source_code)
    return collapse_identical_headings(ds)


# ---------------------------------------------------------------------------------------------
# attributes and packing
# ---------------------------------------------------------------------------------------------
def provenance_attrs(case: SourceCase) -> dict:
    """The global attributes every import records, then the reader's own."""
    data = {**case.data, **(case.speeds[0].data if case.speeds else {})}
    attrs: dict[str, Any] = {
        "source_code": case.source_code,
        "source_version": case.source_version,
        "source_files": list(case.source_files),
        "hull_origin_definition": case.hull_origin_definition,
        "hull_symmetry": case.hull_symmetry,
        "mirrored_headings": "false",
        "restoring_includes_gravity": case.restoring_includes_gravity,
    }
    for which in ("zero", "infinite"):
        name = f"added_mass_{which}_frequency"
        attrs[f"{name}_source"] = "computed" if name in data and np.isfinite(_values(data[name])).any() else "missing"
    for key in ("rho", "g", "water_depth") + PARTICULAR_ATTRS:
        if key in data:
            value = float(np.asarray(_values(data[key])))
            attrs[key] = "inf" if key == "water_depth" and not np.isfinite(value) else value
    attrs.update(case.attrs)
    return attrs


def _values(value):
    return value[1] if isinstance(value, tuple) else value


def packed_bodies(case: SourceCase, reference_point=None) -> dict:
    """Per-body points and scalars: (body, ...) arrays for several bodies, the body's own for one."""
    out = {}
    points = {"reference_point": [b.reference_point for b in case.bodies] if reference_point is None
              else [reference_point]}
    for key in BODY_POINTS[1:] + BODY_SCALARS + ("radii_of_gyration",):
        given = [getattr(b, key) for b in case.bodies]
        if key != "radii_of_gyration" or any(v is not None for v in given):
            points[key] = given
    for key, listed in points.items():
        values = np.asarray(listed, float)
        out[key] = values if case.multibody else values[0]
    out["phase_reference_point"] = np.asarray(case.phase_reference_point, float)
    return out


def _canonical(case: SourceCase, data: dict, forward_speed, attrs: dict, notes, reference_point=None) -> xr.Dataset:
    """One dataset in the source frame (varying restoring parked), its notes, then canonical."""
    data = {**packed_bodies(case, reference_point), **data}
    if _varying_restoring(data):
        data[VARYING_RESTORING] = data.pop("hydrostatic_stiffness")
    ds = dsm.build_dataset(omega=case.omega, wave_direction=case.wave_direction, forward_speed=forward_speed,
                           dofs=case.dofs, data=data, attrs=attrs,
                           bodies=[b.name for b in case.bodies] if case.multibody else None)
    for note in notes:
        dsm.add_history(ds, note)
    return transforms.to_canonical(ds, case.frame, co_in_source=case.co_in_source)


def _varying_restoring(data: dict) -> bool:
    value = data.get("hydrostatic_stiffness")
    return isinstance(value, tuple) and tuple(value[0]) != dsm.MATRIX


def set_position_attrs(ds: xr.Dataset, name: str) -> None:
    """The stored points as global attributes (conventions §12), and the radii of gyration where
    the source states them."""
    dsm.set_position_attrs(ds, name)
    if "radii_of_gyration" in ds:
        dsm.set_attrs(ds, radii_of_gyration=np.asarray(ds["radii_of_gyration"].values, float).ravel())


# ---------------------------------------------------------------------------------------------
# forward speeds with their own reference points
# ---------------------------------------------------------------------------------------------
def _stack_speeds(case: SourceCase, attrs: dict) -> xr.Dataset:
    """Each speed block to canonical, moved to the first block's point, stacked along
    forward_speed (in ascending speed)."""
    if case.multibody:
        raise FormatError(f"{case.source_code}: forward-speed blocks with their own reference points are "
                          "supported for one body only")
    converted = [_canonical(case, {**case.data, **block.data}, [block.forward_speed], attrs,
                            case.notes if k == 0 else (), reference_point=block.reference_point)
                 for k, block in enumerate(case.speeds or ())]
    common = converted[0]["reference_point"].values.astype(float)
    moved, notes = [], []
    for ds in converted:
        here = ds["reference_point"].values.astype(float)
        if np.abs(here - common).max() > 1e-9:
            ds = transforms.move_reference_point(ds, common)
            # the phase reference followed horizontally; its height is immaterial: make it the common point's
            ds["phase_reference_point"] = ds["phase_reference_point"].copy(data=common.copy())
            notes.append(f"speed {float(ds[dsm.SPEED].values[0]):.6g} m/s: moved from its own reference point "
                         f"({here[0]:.6g}, {here[1]:.6g}, {here[2]:.6g}) m to the first speed's "
                         f"({common[0]:.6g}, {common[1]:.6g}, {common[2]:.6g}) m (canonical, from CO)")
        moved.append(ds)
    out = moved[0] if len(moved) == 1 else _concat_speeds(moved)
    out = out.copy()
    for note in notes:
        dsm.add_history(out, note)
    return out


def _concat_speeds(moved: list[xr.Dataset]) -> xr.Dataset:
    per_speed = [n for n, v in moved[0].data_vars.items() if dsm.SPEED in v.dims]
    for ds in moved[1:]:
        for name, var in ds.data_vars.items():
            if name not in per_speed and not _close(moved[0][name].values, var.values):
                raise FormatError(f"{name} differs between speeds after moving to one reference point")
    stacked = xr.concat([ds[per_speed] for ds in moved], dim=dsm.SPEED, combine_attrs="override")
    rest = moved[0].drop_vars(per_speed).drop_dims(dsm.SPEED)
    out = xr.merge([rest, stacked], combine_attrs="override")
    out.attrs = dict(moved[0].attrs)
    for name in moved[0].data_vars:
        out[name].attrs = moved[0][name].attrs
    return out.sortby(dsm.SPEED)


def _close(a, b, rtol: float = 1e-6) -> bool:
    """Equal up to rounding relative to the largest entry (NaN equal to NaN)."""
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype.kind not in "fc":
        return bool(np.array_equal(a, b))
    finite = np.isfinite(a)
    scale = float(np.abs(a[finite]).max()) if finite.any() else 0.0
    return bool(np.allclose(a, b, rtol=rtol, atol=rtol * scale, equal_nan=True))


# ---------------------------------------------------------------------------------------------
# restoring per speed, frequency and heading; matrices per heading
# ---------------------------------------------------------------------------------------------
def split_varying_restoring(ds: xr.Dataset, source: str) -> xr.Dataset:
    """A restoring C(U, omega, beta): the first speed's, frequency's and heading's becomes
    ``hydrostatic_stiffness``; any variation is kept in ``external_stiffness`` so that the sum is
    what the source used."""
    full = ds.variables[VARYING_RESTORING]
    base = full.isel({d: 0 for d in (dsm.SPEED, dsm.OMEGA, dsm.DIRECTION) if d in full.dims})
    hydrostatic = xr.Variable(base.dims, base.values.copy(), dsm.variable_attrs("hydrostatic_stiffness"))
    delta = full - base
    scale = float(np.nanmax(np.abs(base.values))) if np.isfinite(base.values).any() else 0.0
    if scale == 0 or np.nanmax(np.abs(delta.values)) <= 1e-12 * scale:
        return ds.drop_vars(VARYING_RESTORING).assign(hydrostatic_stiffness=hydrostatic)
    out = ds.assign(hydrostatic_stiffness=hydrostatic,
                    external_stiffness=xr.Variable(delta.dims, delta.values, dsm.variable_attrs("external_stiffness")))
    out.attrs["external_stiffness_source"] = (f"{source} C(U, omega, beta) minus hydrostatic_stiffness (the first "
                                              "speed, frequency and heading): the speed/frequency/heading "
                                              "dependence of the source's restoring")
    dsm.add_history(out, "the source's restoring varies with speed, frequency or heading: the variation is kept "
                         "in external_stiffness")
    return out


def _identical_along(var, dim: str) -> bool:
    values = var.transpose(dim, ...).values
    return all(np.array_equal(values[0], values[k], equal_nan=True) for k in range(1, values.shape[0]))


def collapse_identical_headings(ds: xr.Dataset) -> xr.Dataset:
    """Drop the wave_direction dimension of the matrices that are identical at every heading
    (always at U = 0); keep it where any speed's values differ per heading. (One assignment of
    all changed variables: each ``ds[name] = ...`` would re-merge the whole dataset.)"""
    changed, kept = {}, []
    for name in HEADING_MATRICES:
        if name not in ds or dsm.DIRECTION not in ds.variables[name].dims:
            continue
        var = ds.variables[name]
        if _identical_along(var, dsm.DIRECTION):
            changed[name] = var.isel({dsm.DIRECTION: 0})
        else:
            kept.append(name)
            changed[name] = var.transpose(*[d for d in (dsm.SPEED, dsm.OMEGA, dsm.DIRECTION, dsm.INFLUENCED,
                                                       dsm.RADIATING) if d in var.dims])
    if "external_stiffness" in ds:
        var = changed.get("external_stiffness", ds.variables["external_stiffness"])
        if dsm.OMEGA in var.dims and _identical_along(var, dsm.OMEGA):
            changed["external_stiffness"] = var.isel({dsm.OMEGA: 0})
    if not changed:
        return ds
    out = ds.assign(changed)
    if kept:
        dsm.add_history(out, "matrices that differ per heading (forward speed, encounter frequency) keep their "
                             "wave_direction dimension: " + ", ".join(kept))
    return out
