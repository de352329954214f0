"""WEC-Sim's BEMIO HDF5 file (``readBEMIOH5``/``writeBEMIOH5``), from a canonical dataset
(docs/exports.md §2).

Layout, as ``writeBEMIOH5`` leaves it and ``readBEMIOH5`` reads it (MATLAB writes column-major,
so an array seen from h5py/C has BEMIO's ``hydro`` index order, e.g. ``added_mass/all`` is
(6, 6 Nbody, Nf) for the body's 6 rows; vectors are (n, 1), scalars (1, 1)):

* ``bem_data/code``; ``simulation_parameters/``: ``scaled`` (0), ``g``, ``rho``, ``T``, ``w``,
  ``water_depth`` (or the text ``infinite``), ``wave_dir`` (deg);
* ``body<i>/properties/``: ``name``, ``body_number``, ``cg``, ``cb``, ``disp_vol``, ``dof``,
  ``dof_start``, ``dof_end``;
* ``body<i>/hydro_coeffs/``: ``linear_restoring_stiffness`` C/(rho g); ``added_mass/all`` A/rho
  and ``inf_freq``; ``radiation_damping/all`` B/(rho w) and ``impulse_response_fun/{K,t,w}``
  (K/rho = 2/pi int B/rho cos(w t) dw, BEMIO's normalised kernel); ``excitation/{re,im,mag,phase}``
  (and ``scattering``, ``froude-krylov``) X/(rho g); ``mean_drift/{momentum_conservation,
  control_surface,pressure_integration}/val`` D/(rho g); with a fitted dataset
  ``radiation_damping/state_space/{A,B,C,D}/all`` and ``it`` (each coupling's SISO model of
  K/rho, padded to the largest order).

Conventions (:func:`bemio_frame`): WAMIT's (x forward, y to port, z up, x(t) = Re{X e^{+iwt}},
wave direction in degrees towards +y), phases relative to the wave at the global origin (CO),
and, by default (``reference="cg"``), every body's coefficients about its own centre of gravity,
where WEC-Sim applies them; ``reference="dataset"`` keeps the dataset's reference point. The fitted
memory model follows the move exactly: K about p = H(-d)^T K H(-d) is a constant congruence, so
B becomes B H(-d) and C becomes H(-d)^T C.
"""

from __future__ import annotations

import warnings

import numpy as np
import xarray as xr

from ... import transforms
from ...dataset import BODY, DIRECTION, INFLUENCED, OMEGA, RADIATING, SPEED, body_names, dof_info
from ...errors import ExportError
from ...io import atomic_path
from ..base import Option, require_canonical, without_fit

NAME = "bemio"
DESCRIPTION = "WEC-Sim BEMIO .h5 (readBEMIOH5), with state_space from the fit"
EXTENSIONS = (".h5",)
OPTIONS = (
    Option("reference", "cg", "coefficients about each body's centre of gravity (where WEC-Sim applies them) or "
           "about the dataset's reference point", str, ("cg", "dataset")),
    Option("irf_duration", 100.0, "length (s) of the radiation impulse response functions", float),
    Option("irf_steps", 1001, "number of time steps of the impulse response functions", int),
)
HELP = ("WEC-Sim's BEMIO HDF5 file (readBEMIOH5): simulation_parameters, body properties, hydro_coeffs normalised "
        "as BEMIO does (A/rho, B/(rho w), X/(rho g)), radiation IRFs and, for a fitted dataset, state_space; "
        "WAMIT's frame, phases at the origin (needs h5py: the bemio extra).")
DISPLAY_NAME = "WEC-Sim BEMIO"
NOTES = "`.h5` as `writeBEMIOH5` (about each CG), `state_space` from a fit; needs h5py"
EXCITATION = {"excitation": "excitation_force", "scattering": "diffraction_force",
              "froude-krylov": "Froude_Krylov_force"}
MEAN_DRIFT = {"momentum_conservation": "mean_drift_force_momentum",
              "control_surface": "mean_drift_force_control_surface",
              "pressure_integration": "mean_drift_force_pressure"}
WAMIT_SIGNS = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])


def _points(ds: xr.Dataset, name: str, nbody: int) -> np.ndarray:
    if name not in ds:
        return np.full((nbody, 3), np.nan)
    return np.asarray(ds[name].values, float).reshape(nbody, 3)


def _moved_memory_model(ds: xr.Dataset, d: np.ndarray):
    """(A, B, C) of the fitted model about the points moved by ``d`` (one row per body)."""
    from ...fitting.statespace import radiation_state_space

    A, B, C = radiation_state_space(ds, 0)
    H = np.zeros((B.shape[1], B.shape[1]))
    for b, db in enumerate(d):
        H[6 * b:6 * b + 6, 6 * b:6 * b + 6] = transforms.H_matrix(-db)
    return A, B @ H, H.T @ C


def bemio_frame(ds: xr.Dataset, reference: str = "cg") -> tuple[xr.Dataset, tuple | None]:
    """The unfitted data in BEMIO's frame about ``reference`` (phases at the global origin) and
    the memory model (A, B, C) in the same frame and point, or None without a fit."""
    require_canonical(ds)
    if ds.sizes[SPEED] != 1 or float(ds[SPEED].values[0]) != 0.0:
        raise ExportError(f"BEMIO files hold zero-speed data; this dataset has forward speed(s) "
                          f"{ds[SPEED].values.tolist()} m/s: select forward_speed=0")
    info = dof_info(ds[INFLUENCED].values)
    if any(d.rigid is None for d in info) or len(info) % 6:
        raise ExportError("generalised modes are not exported to BEMIO (hydro.gbm needs their mass and stiffness)")
    nbody = len(info) // 6
    fitted = "radiation_model_A" in ds
    plain = without_fit(ds)
    old = _points(plain, "reference_point", nbody)
    if reference == "cg":
        new = _points(plain, "center_of_gravity", nbody)
        if not np.isfinite(new).all():
            raise ExportError("the dataset has no centre of gravity: give it with the particulars, or export "
                              "about the dataset's reference point (reference='dataset')")
        plain = transforms.move_reference_point(plain, new if nbody > 1 else new[0], move_phase_reference=False)
    elif reference != "dataset":
        raise ExportError(f"reference must be 'cg' or 'dataset', not {reference!r}")
    new = _points(plain, "reference_point", nbody)
    if np.abs(plain["phase_reference_point"].values[:2]).max() > 1e-9:
        plain = transforms.shift_phase_reference(plain, np.zeros(3))
    model = _moved_memory_model(ds, new - old) if fitted else None
    out = transforms.from_canonical(plain, transforms.WAMIT).isel({SPEED: 0})
    if model is not None:
        T = np.tile(WAMIT_SIGNS, nbody)
        A, B, C = model
        model = (A, B * T[None, :], T[:, None] * C)
    return out, model


def _drift_sources(ds: xr.Dataset) -> dict[str, str]:
    """{BEMIO drift group: variable}: the per-method drift variables, and ``mean_drift_force`` under
    the method its ``mean_drift_force_source`` names when that method has no variable of its own
    (VERES: momentum conservation)."""
    out = {group: var for group, var in MEAN_DRIFT.items() if var in ds}
    if "mean_drift_force" in ds:
        source = str(ds.attrs.get("mean_drift_force_source", "")).lower()
        group = ("pressure_integration" if "pressure" in source else
                 "control_surface" if "control" in source else "momentum_conservation")
        out.setdefault(group, "mean_drift_force")
    return out


def _column(values) -> np.ndarray:
    return np.asarray(values, float).reshape(-1, 1)


def _scalar(value) -> np.ndarray:
    return np.array([[float(value)]])


def radiation_irf(omega, B, t, n_omega: int = 1001) -> np.ndarray:
    """BEMIO's normalised kernel K(t)/rho = 2/pi int B(w)/rho cos(w t) dw, as radiationIRF computes
    it: B interpolated linearly onto ``n_omega`` equally spaced frequencies over the data band,
    trapezoid rule. B: (Nf, n, n) in N s/m per kg/m3. Returns (n, n, Nt)."""
    w = np.linspace(omega[0], omega[-1], n_omega)
    flat = B.reshape(omega.size, -1)
    Bw = np.stack([np.interp(w, omega, flat[:, c]) for c in range(flat.shape[1])], axis=-1)
    weights = np.full(w.size, w[1] - w[0]) if w.size > 1 else np.ones(1)
    weights[[0, -1]] *= 0.5                                             # the trapezoid rule
    K = (2 / np.pi) * (np.cos(np.multiply.outer(t, w)) * weights) @ Bw
    return np.moveaxis(K.reshape(t.size, *B.shape[1:]), 0, -1)


def _state_space(model, rho: float, rows: slice):
    """Per-coupling SISO models of K/rho for the body's rows: (A, B, C, D, order), padded."""
    from scipy.signal import tf2ss

    from ...fitting.statespace import modal_transfer_functions

    A, B, C = model
    tfs = modal_transfer_functions(A, B, C / rho)
    ndof = B.shape[1]
    picked = {(i, k): tf for (i, k), tf in tfs.items() if rows.start <= i < rows.stop}
    nmax = max([len(den) - 1 for _, den in picked.values()] + [1])
    m = rows.stop - rows.start
    out = {"A": np.zeros((m, ndof, nmax, nmax)), "B": np.zeros((m, ndof, nmax)), "C": np.zeros((m, ndof, 1, nmax)),
           "D": np.zeros((m, ndof)), "it": np.zeros((m, ndof))}
    for (i, k), (num, den) in picked.items():
        a, b, c, _ = tf2ss(num, den)
        n = a.shape[0]
        r = i - rows.start
        out["A"][r, k, :n, :n], out["B"][r, k, :n], out["C"][r, k, 0, :n] = a, b[:, 0], c[0]
        out["it"][r, k] = n
    return out


def bemio_content(ds: xr.Dataset, *, reference: str = "cg", irf_duration: float = 100.0,
                  irf_steps: int = 1001) -> dict:
    """{HDF5 path: array or str} of the file (h5py's index order; see the module docstring)."""
    w, model = bemio_frame(ds, reference)
    rho, g = float(w["rho"].values), float(w["g"].values)
    omega = w[OMEGA].values
    nbody = len(dof_info(w[INFLUENCED].values)) // 6
    names = [n or "body" for n in body_names(w)] if BODY in w.dims else [str(ds.attrs.get("vessel_name", "body1"))]
    depth = float(w["water_depth"].values)
    content = {
        "bem_data/code": str(ds.attrs.get("source_code", "hydro2vessel")),
        "simulation_parameters/scaled": _scalar(0), "simulation_parameters/g": _scalar(g),
        "simulation_parameters/rho": _scalar(rho), "simulation_parameters/w": _column(omega),
        "simulation_parameters/T": _column(2 * np.pi / omega),
        "simulation_parameters/wave_dir": _column(np.degrees(w[DIRECTION].values)),
        "simulation_parameters/water_depth": "infinite" if np.isinf(depth) else _scalar(depth),
    }
    A = w["added_mass"].transpose(INFLUENCED, RADIATING, OMEGA).values / rho
    B = w["radiation_damping"].transpose(INFLUENCED, RADIATING, OMEGA).values / (rho * omega)
    t = np.linspace(0.0, irf_duration, irf_steps)
    K = radiation_irf(omega, np.moveaxis(w["radiation_damping"].transpose(INFLUENCED, RADIATING, OMEGA).values,
                                          -1, 0) / rho, t)
    ainf = (w["added_mass_infinite_frequency"].transpose(INFLUENCED, RADIATING).values / rho
            if "added_mass_infinite_frequency" in w else np.full(A.shape[:2], np.nan))
    C = np.nan_to_num(w["hydrostatic_stiffness"].transpose(INFLUENCED, RADIATING).values) / (rho * g)
    points = {key: _points(w, var, nbody) for key, var in (("cg", "center_of_gravity"), ("cb", "center_of_buoyancy"),
                                                           ("ref", "reference_point"))}
    volume = np.asarray(w["displacement_volume"].values, float).reshape(-1) if "displacement_volume" in w \
        else np.full(nbody, np.nan)
    for b in range(nbody):
        rows = slice(6 * b, 6 * b + 6)
        root = f"body{b + 1}"
        props, hc = f"{root}/properties", f"{root}/hydro_coeffs"
        content.update({
            f"{props}/name": names[b], f"{props}/body_number": _scalar(b + 1),
            f"{props}/cg": _column(points["cg"][b]), f"{props}/cb": _column(points["cb"][b]),
            # not BEMIO's: the point the coefficients are about (BEMIO's readers take the cg)
            f"{props}/reference_point": _column(points["ref"][b]),
            f"{props}/disp_vol": _scalar(volume[b] if volume.size > b else np.nan),
            f"{props}/dof": _scalar(6), f"{props}/dof_start": _scalar(6 * b + 1), f"{props}/dof_end": _scalar(6 * b + 6),
            f"{hc}/linear_restoring_stiffness": C[rows, rows],
            f"{hc}/added_mass/all": A[rows], f"{hc}/added_mass/inf_freq": ainf[rows],
            f"{hc}/radiation_damping/all": B[rows],
            f"{hc}/radiation_damping/impulse_response_fun/K": K[rows],
            f"{hc}/radiation_damping/impulse_response_fun/t": _column(t),
            f"{hc}/radiation_damping/impulse_response_fun/w": _column(omega),
        })
        for group, var in EXCITATION.items():
            if var not in w:
                continue
            X = w[var].transpose(INFLUENCED, DIRECTION, OMEGA).values[rows] / (rho * g)
            where = f"{hc}/excitation" + ("" if group == "excitation" else f"/{group}")
            content.update({f"{where}/re": X.real, f"{where}/im": X.imag, f"{where}/mag": np.abs(X),
                            f"{where}/phase": np.angle(X)})
        for group, var in _drift_sources(ds).items():
            content[f"{hc}/mean_drift/{group}/val"] = \
                w[var].transpose(INFLUENCED, DIRECTION, OMEGA).values[rows] / (rho * g)
        if model is not None:
            for key, value in _state_space(model, rho, rows).items():
                content[f"{hc}/radiation_damping/state_space/{key}" + ("" if key == "it" else "/all")] = value
    return content


def write(ds: xr.Dataset, path, *, reference: str = "cg", irf_duration: float = 100.0,
          irf_steps: int = 1001) -> list[str]:
    """Write the BEMIO ``.h5`` atomically (needs h5py: ``pip install hydro2vessel[bemio]``)."""
    try:
        import h5py
    except ImportError:  # pragma: no cover - depends on the installation
        raise ExportError("writing BEMIO files needs h5py: pip install 'hydro2vessel[bemio]'") from None
    content = bemio_content(ds, reference=reference, irf_duration=irf_duration, irf_steps=irf_steps)
    bad = [key for key, value in content.items() if not isinstance(value, str) and np.isnan(value).any()
           and not key.endswith(("cb", "disp_vol", "inf_freq"))]
    if bad:
        warnings.warn(f"not provided by the source (NaN) in the BEMIO file: {', '.join(bad)}", stacklevel=2)
    with atomic_path(path, suffix=".h5") as tmp:
        with h5py.File(tmp, "w") as handle:
            for key, value in content.items():
                handle.create_dataset(key, data=np.bytes_(value) if isinstance(value, str) else value)
    return [f"BEMIO file about {'each body' + chr(39) + 's centre of gravity' if reference == 'cg' else 'the dataset reference point'}"
            + ("" if "radiation_model_A" in ds else "; no state_space (the dataset is not fitted)")]
