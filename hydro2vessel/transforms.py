"""Frame, reference-point and heading operations on vessel datasets.

Pure functions: each takes a dataset and returns a new one, recording what it did in the
``history`` attribute. Every importer uses them, so each convention is implemented once:

* :func:`to_canonical` — source axes, time convention and heading definition to canonical
  (``conventions.md`` §10.1 steps 2–4);
* :func:`move_reference_point` — matrices, forces and motions to another point, with the phase
  reference (§8);
* :func:`shift_phase_reference` — the phase reference alone (§8.3);
* :func:`mirror_headings` — fill 180°–360° from 0°–180° for port/starboard-symmetric hulls (§9).

Rules are applied along the DOF dimensions: along ``influenced_dof`` a force map F_new = Fm F_old,
along ``radiating_dof`` of a matrix the inverse-transpose of the motion map, along
``radiating_dof`` of a motion vector the motion map itself. Zero entries of a map never multiply
(NaN marks "not provided" and must not leak into other DOFs).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import xarray as xr

from . import dataset as dsm
from .constants import STANDARD_GRAVITY, TWO_PI
from .dataset import DIRECTION, INFLUENCED, OMEGA, RADIATING, SPACE_DIM, SPEED, VARIABLES
from .errors import ConventionError



class ConventionWarning(UserWarning):
    """A transform did what was asked, with a consequence the user should know about."""

# Headings closer than this (rad) are the same heading.
HEADING_TOL = 1e-6


def periodic_heading_weights(headings, target) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lo, hi, w): linear interpolation over headings, periodic over 2 pi, as
    x(target) = (1 - w) x[lo] + w x[hi]. ``headings`` (rad) ascending in [0, 2 pi); ``target``
    (rad) any angle or array of angles (wrapped). Between the last heading and the first the
    interval wraps through 2 pi; one heading gives lo = hi = 0. The one implementation for the MSS
    export's grid and the simulator's load tables (:class:`.simulation.loads.DirectionalTable`;
    the compiled RK4 kernel :func:`.simulation.rk4.heading_interval` is its scalar form, tested
    equal)."""
    headings = np.asarray(headings, float)
    ext = np.concatenate([headings, [headings[0] + TWO_PI]])
    t = np.mod(np.asarray(target, float) - headings[0], TWO_PI) + headings[0]
    hi = np.clip(np.searchsorted(ext, t, side="right"), 1, ext.size - 1)
    lo = hi - 1
    w = (t - ext[lo]) / (ext[hi] - ext[lo])
    return lo, np.mod(hi, headings.size), w


# ---------------------------------------------------------------------------------------------
# small linear algebra
# ---------------------------------------------------------------------------------------------
def skew(r) -> np.ndarray:
    """Cross-product matrix S(r), S(r) a = r x a."""
    x, y, z = np.asarray(r, float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def H_matrix(r) -> np.ndarray:
    """Fossen's Hmtrx: [[I, S(r)^T], [0, I]]; the velocity of point p = o + r is H(r) nu_o."""
    H = np.eye(6)
    H[:3, 3:] = skew(r).T
    return H



def dispersion_parameters(ds: xr.Dataset) -> tuple[float, float]:
    """(water depth h in m, np.inf for deep water; gravity g in m/s2) of a dataset: the two numbers
    every wavenumber and encounter frequency of that dataset is computed with."""
    depth = float(ds.variables["water_depth"].values) if "water_depth" in ds else np.inf
    g = float(ds.variables["g"].values) if "g" in ds and np.isfinite(ds.variables["g"].values) else STANDARD_GRAVITY
    return depth, g


def wavenumber(omega, depth=np.inf, g=STANDARD_GRAVITY) -> np.ndarray:
    """Wavenumber k (rad/m) solving omega^2 = g k tanh(k h); deep water when depth is inf or <= 0."""
    omega = np.asarray(omega, float)
    k_deep = omega**2 / g
    if depth is None or not np.isfinite(depth) or depth <= 0:
        return k_deep
    h = float(depth)
    # Newton on f(k) = k tanh(kh) - omega^2/g from a start that is good in both limits.
    k = np.where(k_deep * h > 1.0, k_deep, omega / np.sqrt(g * h))
    k = np.maximum(k, 1e-12)
    target = k_deep
    for _ in range(50):
        t = np.tanh(k * h)
        f = k * t - target
        df = t + k * h * (1.0 - t**2)
        step = f / df
        k = np.maximum(k - step, 1e-14)
        if np.all(np.abs(step) <= 1e-14 * np.maximum(k, 1e-14)):
            break
    return np.where(omega == 0, 0.0, k)


def _apply_along(op: np.ndarray, values: np.ndarray, axis: int) -> np.ndarray:
    """out[..., i, ...] = sum_j op[i, j] values[..., j, ...] along ``axis``, skipping op == 0."""
    if np.count_nonzero(op - np.diag(np.diagonal(op))) == 0:  # diagonal map: one broadcast product
        shape = [1] * values.ndim
        shape[axis] = op.shape[0]
        return values * np.diagonal(op).reshape(shape)
    moved = np.moveaxis(values, axis, -1)
    out = np.zeros(moved.shape, dtype=np.result_type(moved.dtype, op.dtype))
    for i in range(op.shape[0]):
        for j in np.nonzero(op[i])[0]:
            out[..., i] += op[i, j] * moved[..., j] if op[i, j] != 1.0 else moved[..., j]
    return np.moveaxis(out, -1, axis)


def replace_data(ds: xr.Dataset, updates: dict) -> xr.Dataset:
    """A shallow copy of ``ds`` with new values (same shapes) for some variables.

    Cheaper than ``ds[name] = ...``, which re-aligns the whole dataset on every assignment.
    """
    out = ds.copy(deep=False)
    for name, values in updates.items():
        var = out.variables[name]
        if np.shape(values) != var.shape:
            raise ValueError(f"{name}: new values of shape {np.shape(values)} for a variable of shape {var.shape}")
        var.data = np.asarray(values)
    return out


def _dof_map(ds: xr.Dataset, block_of_body) -> np.ndarray:
    """Full NDOF x NDOF map with a 6x6 block per body on its rigid modes; identity on
    generalised modes. ``block_of_body(body_index)`` returns the 6x6 block."""
    dofs = dsm.dof_info(ds.variables[INFLUENCED].values)
    n = len(dofs)
    full = np.eye(n)
    by_body: dict[int, list[tuple[int, int]]] = {}
    for k, dof in enumerate(dofs):
        if dof.rigid is not None:
            by_body.setdefault(dof.body_index, []).append((dof.rigid, k))
    for body_index, pairs in by_body.items():
        block = block_of_body(body_index)
        for ri, ki in pairs:
            for rj, kj in pairs:
                full[ki, kj] = block[ri, rj]
    return full


def _has_generalised_modes(ds: xr.Dataset) -> bool:
    return any(d.rigid is None for d in dsm.dof_info(ds.variables[INFLUENCED].values))


def _refuse_fitted(ds: xr.Dataset, what: str) -> None:
    if ds.attrs.get("radiation_model") or any(str(v).startswith("radiation_model") for v in ds.data_vars):
        raise ConventionError(f"{what} is not defined for a dataset that carries a fitted "
                              "radiation model: apply it to the unfitted dataset, then fit again")


def _unknown_dof_variables(ds: xr.Dataset) -> list[str]:
    return [name for name in ds.data_vars if name not in VARIABLES
            and (INFLUENCED in ds.variables[name].dims or RADIATING in ds.variables[name].dims)]


def _rebuild(ds: xr.Dataset, updates: dict, beta: np.ndarray | None = None) -> xr.Dataset:
    """A new dataset: ``updates`` replace variable values (same shapes; not index coordinates);
    ``beta`` (optional) replaces the headings, and every heading-dependent variable is put in
    ascending heading order.

    The values go into a shallow copy, which keeps xarray's indexes and skips the alignment of a
    fresh construction (most of the time of a WAMIT conversion's transforms)."""
    out = ds.copy(deep=False)
    for name, values in updates.items():
        out.variables[name].data = values
    if beta is None:
        return out
    # new heading values without a merge: drop the index, replace the values, index them again
    out = out.drop_indexes(DIRECTION)
    out.variables[DIRECTION].data = np.asarray(beta, float)
    out = out.set_xindex(DIRECTION)
    order = np.argsort(beta, kind="stable")
    return out.isel({DIRECTION: order}) if np.any(order != np.arange(order.size)) else out


def apply_dof_maps(ds: xr.Dataset, force_map: np.ndarray, motion_map: np.ndarray) -> xr.Dataset:
    """Apply F_new = force_map F, xi_new = motion_map xi to every DOF-indexed variable.

    Matrices (force per motion) become force_map X motion_map^{-1}.
    """
    return replace_data(ds, _dof_map_updates(ds, force_map, motion_map))


def _dof_map_updates(ds: xr.Dataset, force_map: np.ndarray, motion_map: np.ndarray) -> dict:
    unknown = _unknown_dof_variables(ds)
    if unknown:
        raise ConventionError(f"cannot transform variables {unknown}: their kind is not registered")
    inverse_transpose = np.linalg.inv(motion_map).T
    inverse_transpose[np.abs(inverse_transpose) < 1e-15] = 0.0
    updates = {}
    for name in ds.data_vars:
        var = ds.variables[name]
        if INFLUENCED not in var.dims and RADIATING not in var.dims:
            continue
        kind = VARIABLES[name].kind
        values = var.values
        if INFLUENCED in var.dims:
            values = _apply_along(force_map, values, var.dims.index(INFLUENCED))
        if RADIATING in var.dims:
            op = motion_map if kind == "motion" else inverse_transpose
            values = _apply_along(op, values, var.dims.index(RADIATING))
        updates[name] = values.astype(var.dtype, copy=False)
    return updates


# ---------------------------------------------------------------------------------------------
# source conventions
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SourceConvention:
    """How a source code's axes and time convention relate to canonical.

    ``rotation`` maps source vector components to canonical ones (v_can = R v_src, det R = +1).
    ``conjugate`` is True for exp(-i omega t) sources (capytaine, Nemoh, AQWA).
    """

    name: str
    frame: str
    rotation: tuple
    conjugate: bool

    @property
    def R(self) -> np.ndarray:
        return np.asarray(self.rotation, float)

    @property
    def time_convention(self) -> str:
        return "x(t) = Re{X exp(-i omega t)}" if self.conjugate else "x(t) = Re{X exp(+i omega t)}"


Z_UP_Y_PORT = ((1, 0, 0), (0, -1, 0), (0, 0, -1))
X_AFT_Z_UP = ((-1, 0, 0), (0, 1, 0), (0, 0, -1))

WAMIT = SourceConvention("WAMIT", "x forward, y port, z up", Z_UP_Y_PORT, False)
HAMS = SourceConvention("HAMS", "x forward, y port, z up", Z_UP_Y_PORT, False)
VERES = SourceConvention("VERES", "x aft, y starboard, z up", X_AFT_Z_UP, False)
CAPYTAINE = SourceConvention("capytaine", "mesh axes: x forward, y port, z up", Z_UP_Y_PORT, True)
CAPYTAINE_X_AFT = SourceConvention("capytaine", "mesh axes: x aft, y starboard, z up", X_AFT_Z_UP, True)
NEMOH = SourceConvention("Nemoh", "mesh axes: x forward, y port, z up", Z_UP_Y_PORT, True)
AQWA = SourceConvention("AQWA", "global X forward, Y port, Z up", Z_UP_Y_PORT, True)


def heading_to_canonical(beta_source, rotation) -> np.ndarray:
    """Map propagation directions (rad) through the axis rotation: e_c = R e_s, in [0, 2 pi)."""
    beta = np.asarray(beta_source, float)
    R = np.asarray(rotation, float)
    ex = R[0, 0] * np.cos(beta) + R[0, 1] * np.sin(beta)
    ey = R[1, 0] * np.cos(beta) + R[1, 1] * np.sin(beta)
    return wrap_heading(np.arctan2(ey, ex))


def wrap_heading(beta) -> np.ndarray:
    """Headings in [0, 2 pi), with values within HEADING_TOL of 2 pi mapped to 0."""
    beta = np.mod(np.asarray(beta, float), TWO_PI)
    beta = np.where(np.abs(beta - TWO_PI) < HEADING_TOL, 0.0, beta)
    return np.where(np.abs(beta) < HEADING_TOL, 0.0, beta)


def normalise_headings(ds: xr.Dataset) -> xr.Dataset:
    """Wrap headings into [0, 2 pi), sort them and drop duplicates (e.g. -180 and 180 deg),
    checking that duplicates carry the same data."""
    beta = wrap_heading(ds.variables[DIRECTION].values)
    if np.any(beta != ds.variables[DIRECTION].values) or np.any(np.diff(beta) <= 0):
        ds = _rebuild(ds, {}, beta)
    beta = ds.variables[DIRECTION].values
    keep = np.ones(beta.size, bool)
    keep[1:] = np.diff(beta) > HEADING_TOL
    if beta.size > 1 and abs(beta[-1] - TWO_PI - beta[0]) < HEADING_TOL:
        keep[-1] = False
    if not keep.all():
        dropped = np.nonzero(~keep)[0]
        worst = 0.0
        for k in dropped:
            ref = k - 1 if k > 0 and abs(beta[k] - beta[k - 1]) <= HEADING_TOL else 0
            worst = max(worst, _max_relative_difference(ds.isel({DIRECTION: k}), ds.isel({DIRECTION: ref})))
        ds = ds.isel({DIRECTION: np.nonzero(keep)[0]})
        dsm.add_history(ds, f"dropped {len(dropped)} duplicate heading(s); largest relative "
                            f"difference between duplicates {worst:.2e}")
    return ds


def _max_relative_difference(a: xr.Dataset, b: xr.Dataset) -> float:
    worst = 0.0
    for name in a.data_vars:
        if DIRECTION not in a[name].dims and name in b:
            continue
        x, y = np.asarray(a[name].values), np.asarray(b[name].values)
        scale = np.nanmax(np.abs(x)) if np.isfinite(x).any() else 0.0
        if scale > 0:
            worst = max(worst, float(np.nanmax(np.abs(x - y)) / scale))
    return worst


def to_canonical(ds: xr.Dataset, convention: SourceConvention, co_in_source=(0.0, 0.0, 0.0)) -> xr.Dataset:
    """Convert a dataset holding a source's values (source axes, headings, time convention,
    positions in source coordinates) to the canonical frame.

    ``co_in_source``: the position of CO (the canonical origin) in source coordinates; stored
    positions become R (p - co_in_source). Phases keep their reference point (only its
    coordinates change); :func:`move_reference_point` re-references them.
    """
    R = convention.R
    if not np.allclose(R @ R.T, np.eye(3)) or np.linalg.det(R) < 0:
        raise ConventionError(f"{convention.name}: the axis map must be a proper rotation")
    full = _dof_map(ds, lambda _: _six_dof_rotation(R))
    updates = _dof_map_updates(ds, full, full)
    if convention.conjugate:
        for name in ds.data_vars:
            values = updates.get(name, ds.variables[name].values)
            if np.iscomplexobj(values):
                updates[name] = np.conj(values)
    co = np.asarray(co_in_source, float)
    for name in dsm.variables_of_kind(ds, "position"):
        var = ds.variables[name]
        axis = var.dims.index(SPACE_DIM)
        moved = (np.moveaxis(var.values, axis, -1) - co) @ R.T
        updates[name] = np.moveaxis(moved, -1, axis)
    out = _rebuild(ds, updates, heading_to_canonical(ds.variables[DIRECTION].values, R))
    out = normalise_headings(out)
    dsm.set_attrs(out, **dsm.CANONICAL_ATTRS)
    dsm.set_attrs(out, source_frame=convention.frame, source_time_convention=convention.time_convention)
    dsm.add_history(out, f"converted from {convention.name} ({convention.frame}; "
                         f"{convention.time_convention}): axis map R = {R.astype(int).tolist()}, "
                         f"heading e_can = R e_src, {'conjugated' if convention.conjugate else 'no conjugation'}")
    return out


def _six_dof_rotation(R: np.ndarray) -> np.ndarray:
    """T6 = blkdiag(R, R): translations and rotations (forces and moments) alike."""
    T6 = np.zeros((6, 6))
    T6[:3, :3] = R
    T6[3:, 3:] = R
    T6[np.abs(T6) < 1e-15] = 0.0
    return T6


def _map_positions(ds: xr.Dataset, mapping) -> None:
    """Apply ``mapping`` (rows of xyz -> rows of xyz) to every position variable, in place."""
    for name in dsm.variables_of_kind(ds, "position"):
        var = ds[name]
        axis = var.dims.index(SPACE_DIM)
        moved = mapping(np.moveaxis(var.values.astype(float), axis, -1))
        ds[name] = var.copy(data=np.moveaxis(moved, -1, axis))


def from_canonical(ds: xr.Dataset, convention: SourceConvention, co_in_source=(0.0, 0.0, 0.0)) -> xr.Dataset:
    """The inverse of :func:`to_canonical`, for exporters: canonical values in a source code's
    axes, heading definition and time convention.

    Vectors become T6^T v, matrices T6^T X T6 (T6 = blkdiag(R, R)); headings e_src = R^T e_can,
    in [0, 2 pi) and sorted; complex amplitudes are conjugated for exp(-i omega t) sources;
    positions become R^T p + co_in_source (``co_in_source``: where CO lies in source
    coordinates). The phase reference point is not moved (only its coordinates change): shift it
    first with :func:`shift_phase_reference` where the target format fixes it. The result is no
    longer canonical; the canonical attributes are replaced by ``time_convention`` and ``frame``.
    """
    R = convention.R
    if not np.allclose(R @ R.T, np.eye(3)) or np.linalg.det(R) < 0:
        raise ConventionError(f"{convention.name}: the axis map must be a proper rotation")
    full = _dof_map(ds, lambda _: _six_dof_rotation(R.T))
    out = apply_dof_maps(ds, full, full)
    _map_positions(out, lambda p: p @ R + np.asarray(co_in_source, float))
    beta = heading_to_canonical(out[DIRECTION].values, R.T)
    out = out.assign_coords({DIRECTION: (DIRECTION, beta, out[DIRECTION].attrs)}).sortby(DIRECTION)
    if convention.conjugate:
        for name, var in out.data_vars.items():
            if np.iscomplexobj(var.values):
                out[name] = var.copy(data=np.conj(var.values))
    for key in dsm.CANONICAL_ATTRS:
        out.attrs.pop(key, None)
    dsm.set_attrs(out, frame=convention.frame, time_convention=convention.time_convention)
    dsm.add_history(out, f"converted to {convention.name} ({convention.frame}; {convention.time_convention}): "
                         f"vectors R^T v, R = {R.astype(int).tolist()}, "
                         f"{'conjugated' if convention.conjugate else 'no conjugation'}")
    return out


# ---------------------------------------------------------------------------------------------
# reference point and phase reference
# ---------------------------------------------------------------------------------------------
def _per_body_points(ds: xr.Dataset, point) -> np.ndarray:
    nbody = ds.sizes.get(dsm.BODY, 1)
    p = np.asarray(point, float)
    if p.shape == (3,):
        return np.tile(p, (nbody, 1))
    if p.shape == (nbody, 3):
        return p
    raise ConventionError(f"reference point must be 3 numbers (or one triple per body), got shape {p.shape}")


def resolve_point(ds: xr.Dataset, point) -> tuple[np.ndarray, str]:
    """Turn ``"co"``, ``"cg"``, ``"source"`` or coordinates into per-body points and a name."""
    if isinstance(point, str):
        key = point.lower()
        if key == "co":
            return _per_body_points(ds, np.zeros(3)), "CO"
        if key == "cg":
            if "center_of_gravity" not in ds or not np.isfinite(ds.variables["center_of_gravity"].values).all():
                raise ConventionError("the centre of gravity is not known: cannot move to CG")
            return _per_body_points(ds, ds.variables["center_of_gravity"].values), "CG"
        if key == "source":
            return _per_body_points(ds, ds.variables["reference_point"].values), ds.attrs.get("reference_point_name", "source_origin")
        raise ConventionError(f"unknown reference point {point!r}: use co, cg, source or x,y,z")
    return _per_body_points(ds, point), "custom"


def shift_phase_reference(ds: xr.Dataset, new_point) -> xr.Dataset:
    """Refer phases to the incident wave at another horizontal point (conventions §8.3).

    Every complex variable over (omega, wave_direction) is multiplied by
    exp(+i k (dx cos beta + dy sin beta)), d = new - old phase reference point.
    """
    new = np.asarray(new_point, float)
    old = ds.variables["phase_reference_point"].values.astype(float)
    d = new - old
    updates = {"phase_reference_point": np.array([new[0], new[1], old[2]])}
    if abs(d[0]) < 1e-12 and abs(d[1]) < 1e-12:
        return replace_data(ds, updates)
    k = wavenumber(ds.variables[OMEGA].values, *dispersion_parameters(ds))
    beta = ds.variables[DIRECTION].values
    factor = np.exp(1j * k[:, None] * (d[0] * np.cos(beta)[None, :] + d[1] * np.sin(beta)[None, :]))
    factor = xr.Variable((OMEGA, DIRECTION), factor)
    for name in ds.data_vars:
        var = ds.variables[name]
        if OMEGA in var.dims and DIRECTION in var.dims and np.iscomplexobj(var.values):
            updates[name] = (var * factor).transpose(*var.dims).values
    out = replace_data(ds, updates)
    dsm.add_history(out, f"phase reference moved by ({d[0]:.6g}, {d[1]:.6g}) m to "
                         f"({new[0]:.6g}, {new[1]:.6g}) m")
    return out


def shift_phase_reference_per_body(ds: xr.Dataset, old_points, new_point) -> xr.Dataset:
    """Refer the phases of every body's DOFs, given relative to the wave at ``old_points[b]``
    (one horizontal point per body, m, canonical axes), to the single ``new_point`` (§8.3).

    For sources that refer each body's phases to its own point (AQWA: each structure's CoG).
    Complex variables over (omega, wave_direction) are multiplied, DOF by DOF, by
    exp(+i k (dx cos beta + dy sin beta)) with d = new_point - old_points[body of the DOF].
    """
    new = np.asarray(new_point, float)
    old = _per_body_points(ds, old_points)
    d = new[None, :] - old
    dofs = dsm.dof_info(ds.variables[INFLUENCED].values)
    dx = np.array([d[dof.body_index, 0] for dof in dofs])
    dy = np.array([d[dof.body_index, 1] for dof in dofs])
    out = ds.copy()
    ref = ds.variables["phase_reference_point"].values.astype(float)
    out["phase_reference_point"] = ds["phase_reference_point"].copy(data=np.array([new[0], new[1], ref[2]]))
    if np.all(np.abs(dx) < 1e-12) and np.all(np.abs(dy) < 1e-12):
        return out
    k = wavenumber(ds.variables[OMEGA].values, *dispersion_parameters(ds))
    beta = ds.variables[DIRECTION].values
    phase = k[:, None, None] * (dx[None, None, :] * np.cos(beta)[None, :, None]
                                + dy[None, None, :] * np.sin(beta)[None, :, None])
    for name, var in ds.data_vars.items():
        if not (np.iscomplexobj(var.values) and OMEGA in var.dims and DIRECTION in var.dims):
            continue
        dof_dim = INFLUENCED if INFLUENCED in var.dims else RADIATING
        factor = xr.DataArray(np.exp(1j * phase), dims=(OMEGA, DIRECTION, dof_dim))
        out[name] = (var * factor).transpose(*var.dims).assign_attrs(var.attrs)
    moves = "; ".join(f"body {b}: ({db[0]:.6g}, {db[1]:.6g}) m" for b, db in zip(dsm.body_names(ds), d))
    dsm.add_history(out, f"phase reference of each body moved to ({new[0]:.6g}, {new[1]:.6g}) m: {moves}")
    return out


def move_reference_point(ds: xr.Dataset, point="co", *, move_phase_reference: bool = True) -> xr.Dataset:
    """Move matrices, forces and motions to another reference point (conventions §8.2).

    ``point``: ``"co"``, ``"cg"``, ``"source"`` or coordinates (m, relative to CO, canonical
    axes; one triple per body for multi-body data). With ``move_phase_reference`` (default) the
    phase reference follows the (first body's) new point horizontally.
    """
    _refuse_fitted(ds, "moving the reference point")
    new_points, name = resolve_point(ds, point)
    old_points = _per_body_points(ds, ds.variables["reference_point"].values)
    d = new_points - old_points
    out = ds
    if np.any(np.abs(d) > 1e-12):
        if _has_generalised_modes(ds):
            raise ConventionError("the reference point of generalised modes cannot be moved "
                                  "(their mode shapes are not known)")
        force_map = _dof_map(ds, lambda b: H_matrix(-d[b]).T)
        motion_map = _dof_map(ds, lambda b: H_matrix(d[b]))
        out = apply_dof_maps(ds, force_map, motion_map)
        _note_spread_gaps(ds, out)
        out = replace_data(out, {"reference_point": new_points.reshape(ds["reference_point"].shape)})
        for b, db in enumerate(d):
            label = f" (body {dsm.body_names(ds)[b]})" if len(d) > 1 else ""
            dsm.add_history(out, f"reference point moved by ({db[0]:.6g}, {db[1]:.6g}, {db[2]:.6g}) m "
                                 f"to {name}{label}: matrices H(-d)^T X H(-d), forces H(-d)^T F, "
                                 "motions H(d) xi")
        _warn_static_load(out)
    out = out.copy(deep=False)
    dsm.set_attrs(out, reference_point=np.asarray(new_points[0], float), reference_point_name=name)
    if move_phase_reference:
        out = shift_phase_reference(out, new_points[0])
    dsm.set_attrs(out, phase_reference_point=out["phase_reference_point"].values.astype(float))
    return out


def _note_spread_gaps(before: xr.Dataset, after: xr.Dataset) -> None:
    """Missing (NaN) entries that the move mixed into entries that were known, e.g. strip theory's
    unknown surge terms into the pitch added mass about a point off the waterline: say so."""
    spread = []
    for name in after.data_vars:
        var = after.variables[name]
        if INFLUENCED not in var.dims and RADIATING not in var.dims:
            continue
        lost = int(np.count_nonzero(np.isnan(var.values)) - np.count_nonzero(np.isnan(before.variables[name].values)))
        if lost > 0:
            spread.append(f"{name} ({lost} values)")
    if spread:
        text = ("the reference-point move mixed missing (NaN) entries into known ones: " + ", ".join(spread)
                + " are now NaN (fill the missing terms first, e.g. the strip-theory surge estimate)")
        warnings.warn(text, ConventionWarning, stacklevel=3)
        dsm.add_history(after, "warning: " + text)


def _warn_static_load(ds: xr.Dataset) -> None:
    if "hydrostatic_stiffness" not in ds or _has_generalised_modes(ds):
        return
    C = ds.variables["hydrostatic_stiffness"].values
    if C.shape[-1] != 6:
        return
    scale = max(abs(C[3, 3]), abs(C[4, 4]), 1e-30)
    unbalanced = max(abs(C[3, 5] - C[5, 3]), abs(C[4, 5] - C[5, 4])) / scale
    if unbalanced > 1e-3:
        dsm.add_history(ds, f"note: C(4,6)/C(5,6) not balanced ({unbalanced:.2e} of C44/C55): the body "
                            "may not be in equilibrium, so moving C by congruence is approximate")


# ---------------------------------------------------------------------------------------------
# heading mirroring
# ---------------------------------------------------------------------------------------------
PARITY = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])


def symmetry_evidence(ds: xr.Dataset, tol: float = 1e-3) -> tuple[bool, str]:
    """Whether the data show port/starboard symmetry: cross-parity couplings of A and B are
    negligible and antisymmetric responses vanish in head and following seas (§9.4)."""
    P = _dof_map(ds, lambda _: np.diag(PARITY))
    s = np.diag(P)
    cross = np.outer(s, s) < 0
    reasons = []
    for name in ("added_mass", "radiation_damping", "hydrostatic_stiffness", "inertia_matrix"):
        if name not in ds.variables:
            continue
        values = np.abs(np.nan_to_num(ds.variables[name].transpose(..., INFLUENCED, RADIATING).values))
        values = values.reshape((-1,) + values.shape[-2:]).max(axis=0)
        diagonal = np.diagonal(values)
        if not cross.any() or diagonal.max() <= 0:
            continue
        # DOFs without a diagonal term (e.g. no surge restoring) are measured against the largest one
        scale = np.maximum(np.sqrt(np.outer(diagonal, diagonal)), 1e-3 * diagonal.max())
        worst = (values[cross] / scale[cross]).max()
        if worst > tol:
            reasons.append(f"{name} cross-parity coupling {worst:.1e}")
    beta = ds.variables[DIRECTION].values
    for name in ("excitation_force", "motion_rao"):
        if name not in ds.variables:
            continue
        var = ds.variables[name]
        axis_dim = INFLUENCED if INFLUENCED in var.dims else RADIATING
        for b0 in (0.0, np.pi):
            hit = np.nonzero(np.abs(beta - b0) < HEADING_TOL)[0]
            if not hit.size:
                continue
            sel = np.abs(np.nan_to_num(var.isel({DIRECTION: hit[0]}).transpose(..., axis_dim).values))
            scale = np.maximum(sel.max(axis=-1, keepdims=True), 1e-300)
            worst = (sel[..., s < 0] / scale).max() if (s < 0).any() else 0.0
            if worst > max(tol, 1e-6):
                reasons.append(f"{name} antisymmetric DOFs at {np.degrees(b0):.0f} deg: {worst:.1e}")
    return (not reasons), "; ".join(reasons) or "cross-parity terms negligible"


def mirror_headings(ds: xr.Dataset, *, require_declared: bool = False, tol: float = 1e-3) -> xr.Dataset:
    """Complete the heading circle for a port/starboard-symmetric hull (conventions §9).

    For every stored beta not in {0, pi} whose mirror 2 pi - beta is missing, add it with
    X(2 pi - beta) = s X(beta) (forces, motions, drift; s = (+,-,+,-,+,-)) and, for
    heading-dependent matrices, P A(beta) P. Where both are present they are compared.
    Allowed when ``hull_symmetry == "xz"`` is declared or the data confirm it.
    """
    _refuse_fitted(ds, "mirroring headings")
    if _has_generalised_modes(ds):
        raise ConventionError("headings cannot be mirrored with generalised modes (mode shapes unknown)")
    if dsm.BODY in ds.dims and "reference_point" in ds and np.any(np.abs(ds.variables["reference_point"].values[:, 1]) > 1e-9):
        raise ConventionError("mirroring needs every body on the centre plane y = 0")
    declared = ds.attrs.get("hull_symmetry") == "xz"
    confirmed, evidence = symmetry_evidence(ds, tol)
    if require_declared and not declared:
        raise ConventionError("hull symmetry is not declared (hull_symmetry != 'xz')")
    if not (declared or confirmed):
        raise ConventionError(f"the hull is not known to be port/starboard symmetric: {evidence}")
    beta = ds.variables[DIRECTION].values
    P = _dof_map(ds, lambda _: np.diag(PARITY))
    new_beta, sources = [], []
    for k, b in enumerate(beta):
        if abs(b) < HEADING_TOL or abs(b - np.pi) < HEADING_TOL:
            continue
        mirror = wrap_heading(TWO_PI - b)
        if np.any(np.abs(beta - mirror) < HEADING_TOL):
            continue
        new_beta.append(float(mirror))
        sources.append(k)
    consistency = _mirror_consistency(ds, P)
    if new_beta:
        heading_vars = [n for n in ds.data_vars if DIRECTION in ds.variables[n].dims]
        part = _dof_map_updates(_take_headings(ds, heading_vars, sources), P, P)
        # the stored headings and copies of the sources in ascending heading order (one positional
        # selection, no merge), then the rule's values into the copies
        beta_all = np.concatenate([beta, new_beta])
        order = np.argsort(beta_all, kind="stable")
        extended = ds.drop_vars([c for c in ds.coords if c != DIRECTION and DIRECTION in ds.variables[c].dims])
        extended = extended.isel({DIRECTION: np.concatenate([np.arange(beta.size), sources])[order]})
        updates = {}
        for name, extra in part.items():
            var = ds.variables[name]
            axis = var.dims.index(DIRECTION)
            updates[name] = np.take(np.concatenate([var.values, extra], axis=axis), order, axis=axis)
        out = _rebuild(extended, updates, beta_all[order])
    else:
        out = ds.copy(deep=False)
    filled = ", ".join(f"{np.degrees(b):.6g}" for b in sorted(new_beta))
    dsm.set_attrs(out, hull_symmetry="xz", mirrored_headings=f"true: {filled} deg" if new_beta
                  else ds.attrs.get("mirrored_headings", "false"))
    basis = "declared" if declared else f"confirmed by the data ({evidence})"
    dsm.add_history(out, f"mirrored {len(new_beta)} heading(s) X(2pi-beta) = s X(beta), "
                         f"s = (+,-,+,-,+,-); symmetry {basis}; {consistency}")
    if "encounter_omega" in ds.coords:
        out = add_encounter_frequency(out.drop_vars("encounter_omega", errors="ignore"))
    return out


def _take_headings(ds: xr.Dataset, names: list[str], index) -> xr.Dataset:
    """The variables ``names`` at the heading positions ``index``, as a light dataset."""
    variables = {}
    for name in names:
        var = ds.variables[name]
        variables[name] = xr.Variable(var.dims, np.take(var.values, index, axis=var.dims.index(DIRECTION)))
    coords = {c: ds.variables[c] for c in (INFLUENCED, RADIATING) if c in ds.coords}
    return xr.Dataset(variables, coords=coords)


def _mirror_consistency(ds: xr.Dataset, P: np.ndarray) -> str:
    """Largest relative difference between stored pairs (beta, 2 pi - beta) after the rule."""
    beta = ds.variables[DIRECTION].values
    pairs = []
    for k, b in enumerate(beta):
        j = np.nonzero(np.abs(beta - wrap_heading(TWO_PI - b)) < HEADING_TOL)[0]
        if j.size and j[0] > k and abs(b) >= HEADING_TOL and abs(b - np.pi) >= HEADING_TOL:
            pairs.append((k, int(j[0])))
    worst = 0.0
    if pairs:
        heading_vars = [n for n in ds.data_vars if DIRECTION in ds.variables[n].dims]
        first = _take_headings(ds, heading_vars, [k for k, _ in pairs])
        mapped = _dof_map_updates(first, P, P)
        second = _take_headings(ds, heading_vars, [j for _, j in pairs])
        for name in heading_vars:
            a = mapped.get(name, first.variables[name].values)
            b = second.variables[name].values
            scale = np.nanmax(np.abs(b)) if np.isfinite(b).any() else 0.0
            if scale > 0:
                worst = max(worst, float(np.nanmax(np.abs(a - b)) / scale))
    return f"{len(pairs)} stored mirror pair(s), largest relative difference {worst:.2e}"


# ---------------------------------------------------------------------------------------------
# encounter frequency
# ---------------------------------------------------------------------------------------------
def encounter_frequency(omega, beta, speed, depth=np.inf, g=STANDARD_GRAVITY, *, k=None) -> np.ndarray:
    """Signed encounter frequency omega_e = omega - k(omega) U cos(beta) (rad/s; conventions §6.3).

    ``omega``: wave frequency in the earth frame (rad/s); ``beta``: relative propagation direction
    (rad, 0 = following seas, pi = head seas); ``speed``: forward speed U along +x_b (m/s); all
    broadcast against each other. k solves omega^2 = g k tanh(k h) (``depth`` h in m, inf: deep
    water, where omega_e = omega - omega^2 U cos(beta) / g); pass ``k`` when it is already known for
    these omega, depth and g. This is the only implementation: the dataset coordinate, the solved
    RAOs, the simulator's wave phases and the spectral statistics all use it.

    The map omega -> omega_e is single-valued but not monotonic in following seas (cos beta > 0):
    omega_e rises to a maximum (g / (4 U cos beta) in deep water, at omega = g / (2 U cos beta)),
    falls through zero at omega = g / (U cos beta) and is negative beyond, so one |omega_e| belongs
    to up to three wave frequencies. Consumers therefore evaluate coefficients at |omega_e| per
    (omega, beta) pair and conjugate where omega_e < 0, and never sort or interpolate along omega_e.
    """
    omega = np.asarray(omega, float)
    if k is None:
        k = wavenumber(omega, depth, g)
    return omega - np.asarray(k, float) * np.asarray(speed, float) * np.cos(np.asarray(beta, float))


def dataset_encounter_frequency(ds: xr.Dataset) -> xr.DataArray:
    """omega_e over (forward_speed, omega, wave_direction) of a dataset, with its depth and g."""
    depth, g = dispersion_parameters(ds)
    U = ds.variables[SPEED].values
    beta = ds.variables[DIRECTION].values
    we = encounter_frequency(ds.variables[OMEGA].values[None, :, None], beta[None, None, :], U[:, None, None], depth, g)
    return xr.DataArray(we, dims=(SPEED, OMEGA, DIRECTION),
                        coords={SPEED: ds[SPEED], OMEGA: ds[OMEGA], DIRECTION: ds[DIRECTION]},
                        attrs=dsm.COORD_ATTRS["encounter_omega"])


def add_encounter_frequency(ds: xr.Dataset) -> xr.Dataset:
    """Add the signed encounter frequency omega_e = omega - k U cos(beta) as a coordinate when
    any forward speed is non-zero (conventions §6.3)."""
    if not np.any(ds.variables[SPEED].values != 0):
        return ds
    we = dataset_encounter_frequency(ds)
    return ds.assign_coords(encounter_omega=(we.dims, we.values, we.attrs))
