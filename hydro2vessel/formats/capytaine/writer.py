"""A capytaine-style netCDF from a canonical dataset (``formats/capytaine.md``).

The file is what capytaine 3.0's ``assemble_dataset`` + ``save_dataset_as_netcdf`` write, so
capytaine users open it with ``xarray.open_dataset`` and ``capytaine.io.xarray.merge_complex_values``:

* capytaine's frame and time convention: mesh axes z up, x forward and y to port (or x aft and y
  to starboard with ``mesh_axes="x-aft"``), x(t) = Re{X exp(-iωt)} (complex values conjugated),
  wave direction in radians from mesh +x towards +y;
* rotations and moments about ``rotation_center`` (the dataset's reference point, in mesh
  coordinates), phases relative to the incident wave at the mesh origin (``co_in_mesh`` says where
  CO lies in mesh coordinates; default the origin);
* dimensions (omega, influenced_dof, radiating_dof) for added mass and damping, (omega,
  wave_direction, influenced_dof) for the forces; ω = 0 and ω = ∞ as omega values when the
  dataset knows A(0) and A(∞), with B = 0 and the forces NaN there (as capytaine 3.0 does);
  ``freq``, ``period``, ``wavenumber``, ``wavelength`` along omega; ``g``, ``rho``,
  ``water_depth``, ``forward_speed``, ``body``, ``rotation_center``, ``center_of_mass`` as
  coordinates;
* complex values in capytaine's layout (a leading ``complex`` dimension, coordinate re, im).

Motion RAOs, drift and external or viscous matrices have no place in capytaine's dataset and
are left out (named in a warning).
"""

from __future__ import annotations


import numpy as np
import xarray as xr

from ... import dataset as dsm
from ... import io as h2v_io
from ... import transforms
from ..._version import __version__
from ...dataset import DIRECTION, INFLUENCED, OMEGA, RADIATING, SPACE_DIM, SPEED
from ...errors import ExportError
from ..base import require_canonical, warn_left_out
from .conventions import MESH_AXES, frame

WRITTEN = {"added_mass", "radiation_damping", "added_mass_zero_frequency", "added_mass_infinite_frequency",
           "excitation_force", "Froude_Krylov_force", "diffraction_force", "hydrostatic_stiffness",
           "inertia_matrix", "center_of_gravity", "center_of_buoyancy", "reference_point",
           "phase_reference_point", "rho", "g", "water_depth", "mass", "displacement_volume", "draught"}
# capytaine's own attributes of these names (capytaine.io.xarray.VARIABLES_ATTRIBUTES)
ATTRS = {
    OMEGA: {"long_name": "Angular frequency", "units": "rad/s"},
    "freq": {"long_name": "Frequency", "units": "Hz"},
    "period": {"long_name": "Period", "units": "s"},
    "wavenumber": {"long_name": "Angular wavenumber", "units": "rad/m"},
    "wavelength": {"long_name": "Wave length", "units": "m"},
    DIRECTION: {"long_name": "Wave direction", "units": "rad"},
    RADIATING: {"long_name": "Radiating DOF"},
    INFLUENCED: {"long_name": "Influenced DOF"},
    "added_mass": {"long_name": "Added mass"},
    "radiation_damping": {"long_name": "Radiation damping"},
    "diffraction_force": {"long_name": "Diffraction force"},
    "Froude_Krylov_force": {"long_name": "Froude Krylov force"},
    "disp_mass": {"long_name": "Diplaced mass", "units": "kg"},   # sic, as capytaine writes it
}


def _check(ds: xr.Dataset, mesh_axes: str) -> None:
    require_canonical(ds)
    frame(mesh_axes, ExportError)
    speeds = ds[SPEED].values
    if speeds.size != 1 or speeds[0] != 0:
        raise ExportError(f"only zero-speed data are exported to capytaine (forward speed {speeds.tolist()} m/s: "
                          "its encounter-frequency conventions are not verified); select forward_speed=0")
    for name in ("added_mass", "radiation_damping"):
        if name in ds and DIRECTION in ds[name].dims:
            raise ExportError(f"{name} depends on the wave direction, which a zero-speed capytaine dataset cannot hold")
    for key in ("rho", "g", "water_depth"):
        if key not in ds:
            raise ExportError(f"the dataset has no {key}, which a capytaine dataset must state")


def _radiation_blocks(src: xr.Dataset, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(omega, A, B) as capytaine stores them: omega = 0 and inf in the omega coordinate where the
    dataset has A(0), A(inf) (their damping zero), NaN where the dataset has no A or B."""
    omega = src[OMEGA].values
    blocks_A, blocks_B, omegas = [], [], []
    limits = {}
    for which in ("zero", "infinite"):
        name = f"added_mass_{which}_frequency"
        limits[which] = name in src and np.isfinite(src[name].values).any()
    if limits["zero"]:
        omegas.append(0.0)
        blocks_A.append(src["added_mass_zero_frequency"].transpose(INFLUENCED, RADIATING).values[None])
        blocks_B.append(np.zeros((1, n, n)))
    omegas += list(omega)
    if "added_mass" in src:
        blocks_A.append(src["added_mass"].transpose(OMEGA, INFLUENCED, RADIATING).values)
        blocks_B.append(src["radiation_damping"].transpose(OMEGA, INFLUENCED, RADIATING).values
                        if "radiation_damping" in src else np.full((omega.size, n, n), np.nan))
    else:
        blocks_A.append(np.full((omega.size, n, n), np.nan))
        blocks_B.append(np.full((omega.size, n, n), np.nan))
    if limits["infinite"]:
        omegas.append(np.inf)
        blocks_A.append(src["added_mass_infinite_frequency"].transpose(INFLUENCED, RADIATING).values[None])
        blocks_B.append(np.zeros((1, n, n)))
    return np.asarray(omegas, float), np.concatenate(blocks_A), np.concatenate(blocks_B)


def _frequency_coords(omegas: np.ndarray, depth: float, g: float) -> dict:
    """capytaine's frequency-like coordinates over ``omegas`` (rad/s, 0 and inf included)."""
    finite = (omegas > 0) & np.isfinite(omegas)
    k = np.full(omegas.shape, np.inf)
    k[omegas == 0] = 0.0
    k[finite] = transforms.wavenumber(omegas[finite], depth, g)
    with np.errstate(divide="ignore"):
        return {
            OMEGA: (OMEGA, omegas, ATTRS[OMEGA]),
            "freq": (OMEGA, omegas / (2 * np.pi), ATTRS["freq"]),
            "period": (OMEGA, np.where(omegas == 0, np.inf, 2 * np.pi / omegas), ATTRS["period"]),
            "wavenumber": (OMEGA, k, ATTRS["wavenumber"]),
            "wavelength": (OMEGA, np.where(k == 0, np.inf, 2 * np.pi / k), ATTRS["wavelength"]),
        }


def to_capytaine(ds: xr.Dataset, *, mesh_axes: str = "x-forward", co_in_mesh=(0.0, 0.0, 0.0),
                 body_name: str | None = None) -> xr.Dataset:
    """The capytaine dataset (complex values native; :func:`write` splits them) for ``ds``."""
    _check(ds, mesh_axes)
    convention = MESH_AXES[mesh_axes]
    R = convention.R
    # phases relative to the wave at the mesh origin (canonical coordinates -R co_in_mesh)
    origin = -(R @ np.asarray(co_in_mesh, float))
    ds = transforms.shift_phase_reference(ds, [origin[0], origin[1], 0.0])
    src = transforms.from_canonical(ds, convention, co_in_source=co_in_mesh).isel({SPEED: 0})
    dofs = [str(d) for d in src[INFLUENCED].values]
    multi = dsm.BODY in src.dims
    n = len(dofs)
    g, rho, depth = (float(src[k].values) for k in ("g", "rho", "water_depth"))

    omegas, added_mass, damping = _radiation_blocks(src, n)
    finite = (omegas > 0) & np.isfinite(omegas)
    coords = _frequency_coords(omegas, depth, g)
    coords.update({
        DIRECTION: (DIRECTION, src[DIRECTION].values, ATTRS[DIRECTION]),
        INFLUENCED: (INFLUENCED, np.array(dofs), ATTRS[INFLUENCED]),
        RADIATING: (RADIATING, np.array(dofs), ATTRS[RADIATING]),
        SPACE_DIM: (SPACE_DIM, np.array(["x", "y", "z"])),
        "g": ((), g), "rho": ((), rho), "water_depth": ((), depth), "forward_speed": ((), 0.0),
    })
    names = [str(b) for b in src[dsm.BODY].values] if multi else [
        body_name or str(ds.attrs.get("vessel_name") or ds.attrs.get("capytaine_body_name") or "body")]
    coords["body"] = (dsm.BODY, np.array(names)) if multi else ((), names[0])
    coords["body_name"] = coords["body"]     # what BEMIO's readCAPYTAINE.m reads (capytaine 3.0 writes body)
    point_dims = (dsm.BODY, SPACE_DIM) if multi else (SPACE_DIM,)
    coords["rotation_center"] = (point_dims, src["reference_point"].values.astype(float))
    if "center_of_gravity" in src and np.isfinite(src["center_of_gravity"].values).all():
        coords["center_of_mass"] = (point_dims, src["center_of_gravity"].values.astype(float))

    data: dict[str, tuple] = {
        "added_mass": ((OMEGA, INFLUENCED, RADIATING), added_mass, ATTRS["added_mass"]),
        "radiation_damping": ((OMEGA, INFLUENCED, RADIATING), damping, ATTRS["radiation_damping"]),
    }
    for name in ("diffraction_force", "Froude_Krylov_force", "excitation_force"):
        if name in src:
            values = np.full((omegas.size, src.sizes[DIRECTION], n), np.nan + 0j)
            values[finite] = src[name].transpose(OMEGA, DIRECTION, INFLUENCED).values
            data[name] = ((OMEGA, DIRECTION, INFLUENCED), values, ATTRS.get(name, {}))
    for name in ("hydrostatic_stiffness", "inertia_matrix"):
        if name in src:
            data[name] = ((INFLUENCED, RADIATING), src[name].transpose(INFLUENCED, RADIATING).values, {})
    if "center_of_buoyancy" in src and np.isfinite(src["center_of_buoyancy"].values).all():
        data["center_of_buoyancy"] = (point_dims, src["center_of_buoyancy"].values.astype(float), {})
    if "draught" in src and np.isfinite(float(src["draught"].values)):
        data["draught"] = ((), float(src["draught"].values), {})
    if "displacement_volume" in src and np.isfinite(src["displacement_volume"].values).all():
        data["disp_mass"] = (src["displacement_volume"].dims, rho * src["displacement_volume"].values,
                             ATTRS["disp_mass"])
    out = xr.Dataset({k: xr.Variable(*v) for k, v in data.items()},
                     coords={k: xr.Variable(*v) for k, v in coords.items()})
    history = ds.attrs.get("history", "")
    dsm.set_attrs(out, exported_by=f"hydro2vessel {__version__}",
                  note=f"capytaine conventions: {convention.frame}; {convention.time_convention}; rotations and "
                       "moments about rotation_center; phases relative to the incident wave at the mesh origin",
                  source_code=str(ds.attrs.get("source_code", "unknown")),
                  source_version=str(ds.attrs.get("source_version", "unknown")),
                  source_files=str(ds.attrs.get("source_files", "[]")),
                  history=(history + "\n" if history else "") + src.attrs["history"].splitlines()[-1])
    return out


def write(ds: xr.Dataset, path, *, mesh_axes: str = "x-forward", co_in_mesh=(0.0, 0.0, 0.0),
          body_name: str | None = None) -> None:
    """Write ``ds`` as a capytaine netCDF (atomically; see the module docstring)."""
    out = to_capytaine(ds, mesh_axes=mesh_axes, co_in_mesh=co_in_mesh, body_name=body_name)
    warn_left_out(ds, WRITTEN, "capytaine file (capytaine's dataset has no place for them)")
    encoded = h2v_io.encode_complex(out)
    encoding = {name: {"dtype": "U"} for name, var in encoded.variables.items() if var.dtype.kind in "OU"}
    with h2v_io.atomic_path(path, suffix=".nc.tmp") as tmp:
        encoded.to_netcdf(tmp, engine="netcdf4", format="NETCDF4", encoding=encoding)
