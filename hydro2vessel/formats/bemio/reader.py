"""BEMIO HDF5 files (WEC-Sim's ``.h5``) back to a canonical dataset: the inverse of
:mod:`hydro2vessel.formats.bemio.writer`, for the round trip and for BEMIO files made by others.

BEMIO's conventions (see the writer): WAMIT's axes and time convention, headings in degrees,
phases relative to the wave at the global origin, coefficients normalised with rho and g,
positions in metres from the origin. BEMIO does not store the point the coefficients are about;
WEC-Sim takes them about each body's centre of gravity, and so does this reader unless the file
names another (``body<i>/properties/reference_point``, written by hydro2vessel). Only the body's
own 6 x 6 block of the restoring is stored; the cross-body blocks read as zero.
"""

from __future__ import annotations

import os

import numpy as np
import xarray as xr

from ... import dataset as dsm
from ... import transforms
from ...errors import FormatError
from .writer import EXCITATION, MEAN_DRIFT


def _text(value) -> str:
    value = value[()] if hasattr(value, "shape") else value
    if isinstance(value, np.ndarray):
        value = value.ravel()[0]
    return value.decode() if isinstance(value, bytes) else str(value)


def read(path) -> xr.Dataset:
    """The BEMIO file at ``path`` as a canonical dataset (about the bodies' stated points)."""
    try:
        import h5py
    except ImportError:  # pragma: no cover - depends on the installation
        raise FormatError("reading BEMIO files needs h5py: pip install 'hydro2vessel[bemio]'") from None
    try:
        handle = h5py.File(path, "r")
    except OSError as why:
        raise FormatError(f"{path}: not an HDF5 file ({why})") from None
    with handle as f:
        try:
            return _dataset(f, path)
        except KeyError as why:
            raise FormatError(f"{path}: not a BEMIO file, {why}") from None


def _dataset(f, path) -> xr.Dataset:
    sp = f["simulation_parameters"]
    rho, g = float(np.ravel(sp["rho"])[0]), float(np.ravel(sp["g"])[0])
    omega = np.ravel(sp["w"][()])
    beta = np.radians(np.ravel(sp["wave_dir"][()]))
    depth = sp["water_depth"][()]
    depth = np.inf if isinstance(depth, bytes) or getattr(depth, "dtype", None) is not None and depth.dtype.kind == "S" \
        else float(np.ravel(depth)[0])
    bodies = sorted((k for k in f if k.startswith("body")), key=lambda k: int(k[4:]))
    names = [_text(f[b]["properties/name"]) for b in bodies]
    n = 6 * len(bodies)
    dofs = dsm.dof_labels(names if len(bodies) > 1 else None)
    A, B = np.zeros((omega.size, n, n)), np.zeros((omega.size, n, n))
    C, ainf = np.zeros((n, n)), np.zeros((n, n))
    forces = {var: np.zeros((omega.size, beta.size, n), complex) for var in EXCITATION.values()}
    drifts = {var: np.zeros((omega.size, beta.size, n)) for var in MEAN_DRIFT.values()}
    present = set()
    points: dict[str, list] = {"center_of_gravity": [], "center_of_buoyancy": [], "reference_point": []}
    volume = []
    for b, body in enumerate(bodies):
        rows = slice(6 * b, 6 * b + 6)
        hc, props = f[body]["hydro_coeffs"], f[body]["properties"]
        A[:, rows] = np.moveaxis(hc["added_mass/all"][()], -1, 0) * rho
        B[:, rows] = np.moveaxis(hc["radiation_damping/all"][()], -1, 0) * rho * omega[:, None, None]
        ainf[rows] = hc["added_mass/inf_freq"][()] * rho
        C[rows, rows] = hc["linear_restoring_stiffness"][()] * rho * g
        for group, var in EXCITATION.items():
            where = "excitation" + ("" if group == "excitation" else f"/{group}")
            if f"{where}/re" in hc:
                X = hc[f"{where}/re"][()] + 1j * hc[f"{where}/im"][()]            # (6, Nh, Nf)
                forces[var][:, :, rows] = np.moveaxis(X, 0, -1).transpose(1, 0, 2) * rho * g
                present.add(var)
        for group, var in MEAN_DRIFT.items():
            if f"mean_drift/{group}/val" in hc:
                D = hc[f"mean_drift/{group}/val"][()]
                drifts[var][:, :, rows] = np.moveaxis(D, 0, -1).transpose(1, 0, 2) * rho * g
                present.add(var)
        cg = np.ravel(props["cg"][()])
        points["center_of_gravity"].append(cg)
        points["center_of_buoyancy"].append(np.ravel(props["cb"][()]))
        points["reference_point"].append(np.ravel(props["reference_point"][()]) if "reference_point" in props else cg)
        volume.append(float(np.ravel(props["disp_vol"][()])[0]))
    one = len(bodies) == 1
    data = {"added_mass": A[None], "radiation_damping": B[None], "added_mass_infinite_frequency": ainf[None],
            "hydrostatic_stiffness": C, "phase_reference_point": np.zeros(3),
            "displacement_volume": volume[0] if one else np.array(volume),
            "rho": rho, "g": g, "water_depth": depth,
            **{k: (v[0] if one else np.array(v)) for k, v in points.items()},
            **{var: forces[var][None] for var in forces if var in present},
            **{var: drifts[var][None] for var in drifts if var in present}}
    if "mean_drift_force_momentum" in present:
        data["mean_drift_force"] = drifts["mean_drift_force_momentum"][None]
    ds = dsm.build_dataset(omega=omega, wave_direction=beta, forward_speed=[0.0], dofs=dofs, data=data,
                           bodies=names if not one else None,
                           attrs={"source_code": _text(f["bem_data/code"]) if "bem_data/code" in f else "BEMIO",
                                  "source_files": os.path.basename(str(path)), "rho": rho, "g": g,
                                  "water_depth": depth})
    dsm.add_history(ds, f"read BEMIO file {os.path.basename(str(path))}")
    ds = transforms.to_canonical(ds, transforms.WAMIT)
    return dsm.set_position_attrs(ds, "centre of gravity (BEMIO)" if "reference_point" not in f[bodies[0]]["properties"]
                                  else "as written by hydro2vessel")
