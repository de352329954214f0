"""Capytaine netCDF datasets (``formats/capytaine.md``).

Both layouts in use are read, addressing every variable by dimension name: Capytaine 3.0
(``added_mass`` over omega, influenced_dof, radiating_dof; ω = 0 and ∞ in the omega coordinate)
and 2.3 (radiating_dof before influenced_dof; no ``rotation_center``). Complex values may be
stored in the ``complex`` (re, im) layout or natively. The frequency dimension may be ``omega``
or another frequency-like one (``freq``, ``period``, ``wavenumber``, ``wavelength``).

Capytaine's conventions: mesh axes (z up; x forward and y to port for the default
``mesh_axes="x-forward"``, or x aft and y to starboard for ``"x-aft"``), x(t) = Re{X exp(-iωt)},
rotations and moments about ``rotation_center``, phases relative to the incident wave at the mesh
origin. :func:`read` returns canonical axes with the data still about the rotation centre (the
source's reference point); :func:`hydro2vessel.read` then moves them to CO.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import BinaryIO

import numpy as np
import xarray as xr

from ... import dataset as dsm
from ... import io as h2v_io
from ...dataset import DIRECTION, INFLUENCED, OMEGA, RADIATING, SPACE_DIM
from ...errors import FormatError, Hydro2VesselError, ParseError
from ...filetype import is_netcdf
from .._text import stream_name
from ..assemble import assemble
from ..case import SourceBody, SourceCase
from .conventions import FORCES, FREQUENCY_DIMS, MATRICES, SCALARS, frame



class CapytaineWarning(UserWarning):
    """Something in a capytaine dataset that the user should know about."""


# ---------------------------------------------------------------------------------------------
# detection and opening
# ---------------------------------------------------------------------------------------------
def can_read(path) -> bool:
    """True for a netCDF file that holds capytaine results (not a hydro2vessel dataset)."""
    path = Path(path)
    try:
        if not path.is_file() or not is_netcdf(path):
            return False
        raw = open_netcdf(path)
    except (OSError, Hydro2VesselError):
        return False
    if "hydro2vessel" in str(raw.attrs.get("Conventions", "")):
        return False
    return "capytaine_version" in raw.attrs or (any(v in raw.variables for v in MATRICES + FORCES)
                                                and any(d in raw.dims for d in FREQUENCY_DIMS))


def parse_netcdf(stream: BinaryIO) -> xr.Dataset:
    """The raw dataset of a netCDF file (netCDF-3 or netCDF-4/HDF5) read from a binary stream.

    The bytes are decoded in memory, independent of xarray's file cache: a file that is also
    open elsewhere (e.g. lazily in the user's session) is read safely.
    """
    import netCDF4

    name = stream_name(stream, "<netCDF stream>")
    data = stream.read()
    try:
        handle = netCDF4.Dataset("in-memory.nc", mode="r", memory=data)
        # native complex variables are netCDF compound types (r, i); netCDF4's auto_complex
        # decodes them, but refuses some ordinary files, so it is used only when needed
        if any(set(getattr(var.dtype, "names", None) or ()) in ({"r", "i"}, {"real", "imag"})
               for var in handle.variables.values()):
            handle.close()
            handle = netCDF4.Dataset("in-memory.nc", mode="r", memory=data, auto_complex=True)
    except (OSError, RuntimeError, ValueError) as exc:
        raise ParseError(name, None, "a readable netCDF file", f"{type(exc).__name__}: {exc}") from None
    try:
        return xr.open_dataset(xr.backends.NetCDF4DataStore(handle)).load()
    except (OSError, RuntimeError, ValueError, KeyError, IndexError, TypeError) as exc:
        raise ParseError(name, None, "a netCDF file xarray can decode", f"{type(exc).__name__}: {exc}") from None
    finally:
        handle.close()


def open_netcdf(path) -> xr.Dataset:
    """:func:`parse_netcdf` of the file ``path``."""
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise FormatError(f"{path}: no such file")
    with open(path, "rb") as stream:
        return parse_netcdf(stream)


# ---------------------------------------------------------------------------------------------
# parsing an opened dataset
# ---------------------------------------------------------------------------------------------
def _text(value) -> str:
    return value.decode() if isinstance(value, bytes) else str(value)


def _squeeze_scalar_dims(raw: xr.Dataset, name: str) -> xr.Dataset:
    """g, rho, water_depth, forward_speed (and body in single-body data) as 0-d values."""
    for dim in SCALARS:
        if dim in raw.dims:
            if raw.sizes[dim] != 1:
                values = np.asarray(raw[dim].values) if dim in raw.variables else "?"
                raise ParseError(name, None, f"one value of {dim}", f"{raw.sizes[dim]} values {values}: "
                                 f"select one first (ds.sel({dim}=...))")
            raw = raw.isel({dim: 0})
    return raw


def _scalar(raw: xr.Dataset, key: str, name: str, given: float | None, what: str) -> float:
    value = None
    if key in raw.variables:
        array = np.asarray(raw[key].values, dtype=object).ravel()
        try:
            array = np.asarray(array, float)
        except (TypeError, ValueError):
            raise ParseError(name, None, f"a number for {key} ({what})", repr(array[:3])) from None
        if array.size != 1:
            raise ParseError(name, None, f"one value of {key} ({what})", f"{array.size} values")
        value = float(array[0])
        if np.isnan(value):
            value = None
    if value is None:
        if given is None:
            raise FormatError(f"{name}: the dataset gives no {key} ({what}): state it (reader option {key}, "
                              f"on the command line -O {key}=VALUE)")
        return float(given)
    if given is not None and not np.isclose(value, given):
        raise FormatError(f"{name}: {key} = {value:g} in the file contradicts the stated {given:g}")
    return value


def _omega_values(raw: xr.Dataset, dim: str, g: float, depth: float, name: str) -> np.ndarray:
    """Angular frequencies along the frequency-like dimension ``dim``."""
    if dim != OMEGA and OMEGA in raw.coords and raw[OMEGA].dims == (dim,):
        values = np.asarray(raw[OMEGA].values, float)
    else:
        try:
            x = np.asarray(raw[dim].values, float)
        except (TypeError, ValueError, KeyError):
            raise ParseError(name, None, f"numeric values of the {dim} coordinate", "none or text") from None
        with np.errstate(divide="ignore", invalid="ignore"):
            if dim == OMEGA:
                values = x
            elif dim == "freq":
                values = 2 * np.pi * x
            elif dim == "period":
                values = np.where(x == 0, np.inf, 2 * np.pi / x)
            else:
                k = x if dim == "wavenumber" else np.where(x == 0, np.inf, 2 * np.pi / x)
                t = np.tanh(k * depth) if np.isfinite(depth) else 1.0
                values = np.where(np.isinf(k), np.inf, np.sqrt(g * k * t))
    if values.shape != (raw.sizes[dim],) or np.any(np.isnan(values)) or np.any(values < 0):
        raise ParseError(name, None, f"non-negative frequencies along {dim}", repr(values[:6]))
    order = np.sort(values)
    if np.any(np.diff(order) <= 0):
        raise ParseError(name, None, f"distinct frequencies along {dim}", "a repeated frequency")
    return values


def _ordered_dofs(influenced: list[str], radiating: list[str]) -> list[str]:
    """All DOF labels, body by body in order of appearance, rigid modes in canonical order."""
    labels = list(dict.fromkeys(influenced + radiating))
    info = dsm.dof_info(labels)
    return [d.label for d in sorted(info, key=lambda d: (d.body_index, d.rigid if d.rigid is not None else 6,
                                                           labels.index(d.label)))]


def _labels(raw: xr.Dataset, dim: str, name: str) -> list[str]:
    if dim not in raw.coords:
        raise ParseError(name, None, f"a {dim} coordinate (DOF labels)", "none")
    labels = [_text(v).strip() for v in np.asarray(raw[dim].values).ravel()]
    if len(set(labels)) != len(labels) or any(not label for label in labels):
        raise ParseError(name, None, f"distinct, non-empty {dim} labels", repr(labels))
    return labels


def _per_body(raw: xr.Dataset, key: str, bodies: list, name: str) -> np.ndarray | None:
    """A (body, space) array for ``key`` (rotation_center, center_of_mass, center_of_buoyancy),
    or None when absent. A single triple applies to every body."""
    if key not in raw.variables:
        return None
    var = raw[key]
    if SPACE_DIM not in var.dims or var.sizes[SPACE_DIM] != 3:
        raise ParseError(name, None, f"{key} over space_coordinate (x, y, z)", f"dims {var.dims}")
    try:
        values = np.asarray(var.transpose(..., SPACE_DIM).values, float)
    except (TypeError, ValueError):
        raise ParseError(name, None, f"numbers in {key}", "text") from None
    if values.ndim == 1:
        return np.tile(values, (len(bodies), 1))
    if values.ndim != 2:
        raise ParseError(name, None, f"{key} over (body, space_coordinate)", f"dims {var.dims}")
    other = [d for d in var.dims if d != SPACE_DIM][0]
    if values.shape[0] == 1:
        return np.tile(values[0], (len(bodies), 1))
    file_bodies = [_text(b) for b in raw[other].values] if other in raw.coords else []
    rows = []
    for body in bodies:
        if body in file_bodies:
            rows.append(values[file_bodies.index(body)])
        elif len(file_bodies) == 0 and values.shape[0] == len(bodies):
            rows.append(values[len(rows)])
        else:
            raise ParseError(name, None, f"{key} for body {body!r}", f"bodies {file_bodies}")
    return np.array(rows)


def _matrix(raw: xr.Dataset, key: str, freq_dim: str | None, dofs: list[str], name: str) -> np.ndarray:
    """``raw[key]`` over ([freq_dim,] influenced, radiating), reindexed to ``dofs`` (NaN where
    the file has no value)."""
    var = raw[key]
    core = ((freq_dim,) if freq_dim else ()) + (INFLUENCED, RADIATING)
    if set(var.dims) != set(core):
        raise ParseError(name, None, f"{key} over {core}", f"dims {var.dims}")
    if np.iscomplexobj(var.values) or var.dtype.kind not in "fiu":
        raise ParseError(name, None, f"real numbers in {key}", f"dtype {var.dtype}")
    var = var.transpose(*core)
    var = var.assign_coords({INFLUENCED: _labels(raw, INFLUENCED, name), RADIATING: _labels(raw, RADIATING, name)})
    return var.reindex({INFLUENCED: dofs, RADIATING: dofs}).values.astype(float)


def _force(raw: xr.Dataset, key: str, freq_dim: str, dofs: list[str], name: str) -> np.ndarray:
    var = raw[key]
    core = (freq_dim, DIRECTION, INFLUENCED)
    if set(var.dims) != set(core):
        raise ParseError(name, None, f"{key} over {core} (and complex)", f"dims {var.dims}")
    if var.dtype.kind not in "fiuc":
        raise ParseError(name, None, f"numbers in {key}", f"dtype {var.dtype}")
    var = var.transpose(*core).assign_coords({INFLUENCED: _labels(raw, INFLUENCED, name)})
    return var.reindex({INFLUENCED: dofs}).values.astype(complex)


def _decode_complex(raw: xr.Dataset, name: str) -> xr.Dataset:
    if h2v_io.COMPLEX_DIM not in raw.dims:
        return raw
    if raw.sizes[h2v_io.COMPLEX_DIM] != 2:
        raise ParseError(name, None, "a complex dimension of length 2 (re, im)", f"length {raw.sizes['complex']}")
    if h2v_io.COMPLEX_DIM in raw.coords:
        labels = sorted(_text(v) for v in raw[h2v_io.COMPLEX_DIM].values)
        if labels != ["im", "re"]:
            raise ParseError(name, None, "complex coordinate labels re, im", repr(labels))
    return h2v_io.decode_complex(raw)


def case_of_dataset(raw: xr.Dataset, name: str = "<dataset>", *, mesh_axes: str = "x-forward",
                    rotation_center=None, rho: float | None = None, g: float | None = None,
                    water_depth: float | None = None, co_in_source=(0.0, 0.0, 0.0),
                    files: list | None = None) -> SourceCase:
    """The case a capytaine dataset holds (as ``xarray.open_dataset`` or capytaine's own
    ``capytaine.io.xarray.merge_complex_values`` gives it), in capytaine's frame about the
    rotation centres. ``name`` labels error messages (the file name)."""
    convention = frame(mesh_axes, FormatError)
    notes: list[str] = []
    raw = _squeeze_scalar_dims(_decode_complex(raw, name), name)
    freq_dim = _frequency_dimension(raw, name)
    g_value, depth, rho_value = _environment(raw, name, g, water_depth, rho)
    omega_all = _omega_values(raw, freq_dim, g_value, depth, name)
    raw = raw.assign_coords({freq_dim: omega_all}).sortby(freq_dim)
    omega_all = raw[freq_dim].values
    dofs = _ordered_dofs(_labels(raw, INFLUENCED, name), _labels(raw, RADIATING, name) if RADIATING in raw.coords else [])
    data, limits = _radiation(raw, freq_dim, dofs, omega_all, name)
    raw, beta = _headings(raw, name)
    data.update(_forces(raw, freq_dim, dofs, omega_all, notes, name))
    for key in ("hydrostatic_stiffness", "inertia_matrix"):
        if key in raw.data_vars:
            data[key] = _matrix(raw, key, None, dofs, name)
    bodies = _bodies(raw, dofs, data.get("inertia_matrix"), rho_value, rotation_center, notes, name)
    if "draught" in raw.variables and len(bodies) == 1:
        data["draught"] = float(np.asarray(raw["draught"].values, float).ravel()[0])
    data.update(rho=rho_value, g=g_value, water_depth=depth)
    _refuse_infinities(data, bodies, name)
    version = _text(raw.attrs.get("capytaine_version", "unknown"))
    attrs = {"restoring_source": "hydrostatic_stiffness of the dataset" if "hydrostatic_stiffness" in data else "none",
             "inertia_matrix_source": "inertia_matrix of the dataset" if "inertia_matrix" in data else "none",
             "rho_source": "file" if "rho" in raw.variables else "user",
             "capytaine_frequency_dimension": freq_dim, "capytaine_mesh_axes": mesh_axes}
    for key in ("body", "body_name"):
        if key in raw.variables and raw[key].ndim == 0:
            attrs["capytaine_body_name"] = _text(raw[key].values)
    cog = np.array([b.center_of_gravity for b in bodies], float)
    read_line = (f"read capytaine {version} dataset {os.path.basename(name)} (frequency dimension {freq_dim!r}; "
                 f"omega = 0: {'yes' if limits['zero'] else 'no'}, omega = inf: {'yes' if limits['infinite'] else 'no'})")
    return SourceCase(
        source_code="capytaine", source_version=version, source_files=files or [], frame=convention,
        co_in_source=co_in_source, omega=omega_all[(omega_all > 0) & np.isfinite(omega_all)], wave_direction=beta,
        dofs=dofs, bodies=bodies, data=data,
        hull_origin_definition="source global origin (mesh origin, in the still waterline)",
        restoring_includes_gravity="true" if "hydrostatic_stiffness" in data and np.isfinite(cog).all() else "unknown",
        attrs=attrs, notes=[read_line] + notes,
        reference_point_name="rotation_center" if len(bodies) == 1 else "rotation centres of the bodies")


def _frequency_dimension(raw: xr.Dataset, name: str) -> str:
    present = [k for k in MATRICES + FORCES if k in raw.data_vars]
    if not present:
        raise ParseError(name, None, "capytaine results (added_mass, radiation_damping or excitation forces)",
                         f"variables {sorted(map(str, raw.data_vars))[:8]}")
    freq_dims = {d for k in present for d in raw[k].dims if d in FREQUENCY_DIMS}
    if len(freq_dims) != 1:
        raise ParseError(name, None, f"one frequency dimension ({', '.join(FREQUENCY_DIMS)})",
                         f"{sorted(freq_dims) or 'none'}")
    return freq_dims.pop()


def _environment(raw: xr.Dataset, name: str, g, water_depth, rho) -> tuple[float, float, float]:
    """g, depth (inf for deep water), rho; a forward speed other than 0 is refused."""
    g_value = _scalar(raw, "g", name, g, "m/s2")
    depth = _scalar(raw, "water_depth", name, water_depth, "m, inf for deep water")
    if depth <= 0:
        raise ParseError(name, None, "a positive water_depth (inf for deep water)", f"{depth}")
    rho_value = _scalar(raw, "rho", name, rho, "kg/m3")
    speed = _scalar(raw, "forward_speed", name, None, "m/s") if "forward_speed" in raw.variables else 0.0
    if speed != 0.0:
        raise FormatError(f"{name}: forward speed {speed:g} m/s: capytaine forward-speed data are not supported "
                          "(their encounter-frequency conventions are unverified)")
    return g_value, depth, rho_value


def _radiation(raw: xr.Dataset, freq_dim: str, dofs: list[str], omega_all: np.ndarray, name: str):
    """A and B at the finite frequencies, A(0) and A(inf) from the omega = 0 and inf rows."""
    finite = (omega_all > 0) & np.isfinite(omega_all)
    n = len(dofs)
    data: dict[str, object] = {}
    limits: dict = {}
    for key in MATRICES:
        if key in raw.data_vars:
            values = _matrix(raw, key, freq_dim, dofs, name)
            data[key] = values[finite][None]
            if key == "added_mass":
                limits = {"zero": values[omega_all == 0], "infinite": values[np.isinf(omega_all)]}
    for which in ("zero", "infinite"):
        block = limits.get(which)
        found = block is not None and block.shape[0] == 1
        data[f"added_mass_{which}_frequency"] = block if found else np.full((1, n, n), np.nan)
        limits[which] = found
    return data, limits


def _headings(raw: xr.Dataset, name: str) -> tuple[xr.Dataset, np.ndarray]:
    if "wave_direction" in raw.coords and raw["wave_direction"].ndim == 0 and DIRECTION not in raw.dims:
        raw = raw.expand_dims(DIRECTION)  # a single heading kept as a scalar coordinate
    beta = np.asarray(raw[DIRECTION].values, float) if DIRECTION in raw.coords else np.zeros(1)
    if np.any(~np.isfinite(beta)):
        raise ParseError(name, None, "finite wave directions (rad)", repr(beta))
    return raw, beta


def _forces(raw: xr.Dataset, freq_dim: str, dofs: list[str], omega_all: np.ndarray, notes: list, name: str) -> dict:
    finite = (omega_all > 0) & np.isfinite(omega_all)
    data = {}
    for key in FORCES:
        if key in raw.data_vars:
            values = _force(raw, key, freq_dim, dofs, name)
            if np.isfinite(values[~finite]).any():
                notes.append(f"{key}: values at omega = 0 / inf ignored (no such limit in the canonical dataset)")
            data[key] = values[finite][None]
    if "excitation_force" not in data and "Froude_Krylov_force" in data and "diffraction_force" in data:
        data["excitation_force"] = data["Froude_Krylov_force"] + data["diffraction_force"]
        notes.append("excitation_force = Froude_Krylov_force + diffraction_force")
    return data


def _bodies(raw: xr.Dataset, dofs: list[str], inertia, rho: float, rotation_center, notes: list,
            name: str) -> list[SourceBody]:
    """Each body's rotation centre (mesh coordinates), centre of mass and buoyancy, mass, volume."""
    info = dsm.dof_info(dofs)
    labels = list(dict.fromkeys(d.body for d in info))
    names = [b if b is not None else "body" for b in labels]
    centre = _rotation_centres(raw, names, info, rotation_center, notes, name)
    nanpoint = np.full((len(names), 3), np.nan)
    cog = _per_body(raw, "center_of_mass", names, name)
    cob = _per_body(raw, "center_of_buoyancy", names, name)
    cog, cob = (nanpoint if p is None else p for p in (cog, cob))
    disp = np.asarray(raw["disp_mass"].values, float).ravel() if "disp_mass" in raw.variables else np.array([])
    bodies = []
    for b, label in enumerate(labels):
        surge = next((k for k, d in enumerate(info) if d.body == label and d.rigid == 0), None)
        mass = float(inertia[surge, surge]) if inertia is not None and surge is not None else np.nan
        volume = float(disp[b]) / rho if disp.size == len(labels) else np.nan
        bodies.append(SourceBody(name=names[b], reference_point=centre[b], center_of_gravity=cog[b],
                                 center_of_buoyancy=cob[b], mass=mass if np.isfinite(mass) else volume * rho,
                                 displacement_volume=volume))
    return bodies


def _rotation_centres(raw, names, info, rotation_center, notes, name) -> np.ndarray:
    centre = _per_body(raw, "rotation_center", names, name)
    rotating = {d.body_index for d in info if d.rigid is not None and d.rigid >= 3}
    if centre is None or any(np.isnan(centre[b]).any() for b in rotating):
        if rotation_center is None:
            if rotating:
                warnings.warn(f"{name}: no rotation_center in the dataset (capytaine < 3): rotations and moments "
                              "taken about the mesh origin; state rotation_center=x,y,z if they are not",
                              CapytaineWarning, stacklevel=5)
            rotation_center = (0.0, 0.0, 0.0)
            notes.append("rotation centre not in the file: assumed at the mesh origin")
        else:
            notes.append(f"rotation centre {tuple(rotation_center)} (mesh coordinates) stated by the user")
        centre = np.tile(np.asarray(rotation_center, float), (len(names), 1))
    elif rotation_center is not None and not np.allclose(centre, np.asarray(rotation_center, float)):
        raise FormatError(f"{name}: the stated rotation centre {tuple(rotation_center)} contradicts "
                          f"rotation_center {centre.tolist()} in the file")
    return np.nan_to_num(centre)


def _refuse_infinities(data: dict, bodies: list[SourceBody], name: str) -> None:
    points = {key: [getattr(b, key) for b in bodies] for key in ("reference_point", "center_of_gravity",
                                                                  "center_of_buoyancy", "mass", "displacement_volume")}
    for key, value in {**data, **points}.items():
        values = np.asarray(value)
        if key != "water_depth" and values.dtype.kind in "fc" and np.isinf(values).any():
            raise ParseError(name, None, f"finite values (or NaN for missing ones) in {key}", "inf")


def parse_dataset(raw: xr.Dataset, name: str = "<dataset>", **options) -> xr.Dataset:
    """:func:`case_of_dataset`, assembled: the canonical dataset about the rotation centre."""
    return assemble(case_of_dataset(raw, name, **options))


def open_case(path, *, mesh_axes: str = "x-forward", rotation_center=None, rho: float | None = None,
              g: float | None = None, water_depth: float | None = None, co_in_source=(0.0, 0.0, 0.0)) -> SourceCase:
    """Read a capytaine netCDF file (in capytaine's frame, about the rotation centre).

    Parameters
    ----------
    path: the ``.nc`` file written by capytaine (``save_dataset_as_netcdf`` or ``to_netcdf``).
    mesh_axes: ``"x-forward"`` (mesh x to the bow, y to port, z up; the default, and the choice
        for axisymmetric bodies) or ``"x-aft"`` (x to the stern, y to starboard, z up).
    rotation_center: x, y, z (m, mesh coordinates) when the file has none (capytaine < 3);
        default the mesh origin, with a warning.
    rho, g, water_depth: only when the file lacks them (an error says so).
    co_in_source: position of CO in mesh coordinates (m); default the mesh origin.
    """
    path = Path(path)
    raw = open_netcdf(path)
    try:
        return case_of_dataset(raw, os.fspath(path), mesh_axes=mesh_axes, rotation_center=rotation_center,
                               rho=rho, g=g, water_depth=water_depth, co_in_source=co_in_source,
                               files=[dsm.file_record(path)])
    except Hydro2VesselError:
        raise
    except (ValueError, TypeError, KeyError, IndexError) as exc:
        # a structure this reader does not expect: say where, not how it failed inside
        raise ParseError(os.fspath(path), None, "a capytaine dataset layout", f"{type(exc).__name__}: {exc}") from None


def read(path, **options) -> xr.Dataset:
    """:func:`open_case`, assembled: the canonical dataset about the rotation centre."""
    return assemble(open_case(path, **options))
