"""The output dataset of a run (simulation.md §8): time series with units, the scenario and the
provenance in the attributes; atomic netCDF and CSV writers."""

from __future__ import annotations

import csv
import hashlib
import json

import numpy as np
import xarray as xr

from .._version import __version__
from ..dataset import set_attrs
from ..io import atomic_path, save
from .kinematics import linear_to_ned, moving_equilibrium
from .rk4 import coriolis_load, current_body, restoring_displacement, speed_coupling
from .runner import Record
from .setup import Setup

LOAD_UNITS = "N (translations), N m (rotations); body axes at the reference point"
POSE_UNITS = "m (N, E, D), rad (roll, pitch, yaw)"
VEL_UNITS = "m s-1 (u, v, w), rad s-1 (p, q, r)"
ACC_UNITS = "m s-2, rad s-2"

LOAD_NAMES = {
    "tau_wave1": "first-order wave load",
    "tau_drift": "wave drift load (mean or Newman slowly varying)",
    "tau_memory": "fluid-memory (radiation) load -mu = -C_r x_r",
    "tau_added_mass_infinite_frequency": "added-mass load -A_inf nu_dot",
    "tau_extra_mass": "external/additional mass load -(A_ext + A_add) nu_dot",
    "tau_viscous": "linear damping load -B_lin nu_r (B_lin = B_v + B_ext + B_inf); at speed in nonlinear "
                   "kinematics -B_lin (nu_r + U L xi)",
    "tau_nonlinear_damping": "nonlinear viscous load -d_nl(nu_r)",
    "tau_restoring": "restoring load -g(eta) (hydrostatics and external stiffness)",
    "tau_radiation_restoring": "forward-speed radiation restoring load -E_U xi",
    "tau_propulsion": "propulsion force balancing the model's resistance at the forward speed (constant)",
    "tau_coriolis": "Coriolis-centripetal load -C_RB(nu) nu - C_A(nu_r) nu_r; at speed in nonlinear kinematics "
                    "with the frame terms -U (M_RB + A_inf) L nu",
    "tau_control": "control load",
    "tau_current": "current load from current coefficients",
    "tau_wind": "wind load",
    "tau_moor": "mooring load (linear springs and quasi-static lines)",
    "tau_ext": "external loads (constant force, user callback)",
}


def _dataset_hash(ds: xr.Dataset) -> str:
    digest = hashlib.sha256()
    for name in sorted(ds.data_vars):
        values = ds[name].values
        if values.dtype.kind in "fciu":
            digest.update(name.encode())
            digest.update(np.ascontiguousarray(values).tobytes())
    return digest.hexdigest()


def make_output(setup: Setup, record: Record) -> xr.Dataset:
    model, n = setup.model, setup.n
    steps = record.steps
    t = steps * setup.h
    eta_state, nu = record.motion[:, :n], record.motion[:, n:]
    nonlinear = setup.kinematics == "nonlinear"
    eta = eta_state if nonlinear else linear_to_ned(setup, eta_state, t)
    if nonlinear:
        nu_c = current_body(setup, eta)
        disp = restoring_displacement(setup, eta, moving_equilibrium(setup, t) if setup.speed
                                      else setup.equilibrium)
    else:
        nu_c = np.broadcast_to(current_body(setup, None), nu.shape)
        disp = eta_state
    nu_r = nu - nu_c if np.any(nu_c) else nu
    straight_course = nonlinear and setup.speed != 0
    damped = nu_r + speed_coupling(setup, disp) if straight_course else nu_r
    shape = (t.size, n)

    def linear(matrix, x):
        """-x matrix^T, or untouched zeros when the matrix is zero (cheap for long records)."""
        return -(x @ matrix.T) if np.any(matrix) else np.zeros(shape)

    def plus(*parts):
        parts = [p for p in parts if p is not None]
        if not parts:
            return np.zeros(shape)
        out = np.array(np.broadcast_to(parts[0], shape))
        for p in parts[1:]:
            out += p
        return out

    fb = record.feedback
    loads = {
        "tau_wave1": record.exogenous.get("tau_wave1", np.zeros(shape)),
        "tau_drift": record.exogenous.get("tau_drift", np.zeros(shape)),
        "tau_memory": -record.memory_force,
        "tau_viscous": linear(model.damping, damped),
        "tau_restoring": linear(model.restoring, disp),
        "tau_moor": plus(linear(model.mooring_stiffness, disp) if np.any(model.mooring_stiffness) else None,
                         fb.get("tau_moor")),
        "tau_ext": plus(setup.constant_load if np.any(setup.constant_load) else None, fb.get("tau_ext"),
                        fb.get("tau_ext_callback")),
    }
    if np.any(model.radiation_restoring):
        loads["tau_radiation_restoring"] = linear(model.radiation_restoring, disp)
    for name in ("tau_control", "tau_current", "tau_wind", "tau_nonlinear_damping"):
        if name in fb:
            loads[name] = fb[name]
    sim = setup.scenario["simulation"]
    if nonlinear and (sim["coriolis"] or sim["added_mass_coriolis"] or straight_course):
        loads["tau_coriolis"] = -coriolis_load(setup, nu, nu_r)
    if straight_course:
        loads["tau_propulsion"] = np.broadcast_to(setup.propulsion, shape)
    active = [v for k, v in loads.items() if k in record.exogenous or k in fb or k in
              ("tau_memory", "tau_viscous", "tau_restoring", "tau_radiation_restoring", "tau_moor", "tau_ext",
               "tau_coriolis", "tau_propulsion")]
    total = plus(*active)
    nu_dot = total @ np.linalg.inv(model.total_mass).T
    loads["tau_added_mass_infinite_frequency"] = -(nu_dot @ model.added_mass.T)
    if np.any(model.extra_mass):
        loads["tau_extra_mass"] = -(nu_dot @ model.extra_mass.T)
    dof = [str(d) for d in model.dofs]
    coords = {"time": ("time", t, {"long_name": "time", "units": "s"}), "dof": ("dof", np.asarray(dof, dtype=object))}
    data = {}
    wf = record.exogenous.get("eta_wf")
    if wf is not None:
        eta_wf_ned = _wf_to_ned(setup, eta, wf)
        data["eta_lf"] = (("time", "dof"), eta, {"long_name": "low-frequency pose in NED", "units": POSE_UNITS})
        data["eta_wf"] = (("time", "dof"), eta_wf_ned, {"long_name": "wave-frequency motion superposed from the "
                                                        "motion RAOs (translations in NED)", "units": POSE_UNITS})
        data["nu_wf"] = (("time", "dof"), record.exogenous["nu_wf"],
                         {"long_name": "wave-frequency body velocity from the motion RAOs", "units": VEL_UNITS})
        data["eta"] = (("time", "dof"), eta + eta_wf_ned, {"long_name": "pose in NED: eta_lf + eta_wf",
                                                            "units": POSE_UNITS})
    else:
        data["eta"] = (("time", "dof"), eta, {"long_name": "pose of the reference point in NED (zyx Euler "
                                               "angles)", "units": POSE_UNITS})
    data["nu"] = (("time", "dof"), nu, {"long_name": "body-fixed velocity at the reference point"
                                        + (" (perturbation of the forward speed)" if not nonlinear and setup.speed else ""),
                                        "units": VEL_UNITS})
    data["nu_dot"] = (("time", "dof"), nu_dot, {"long_name": "body-fixed acceleration", "units": ACC_UNITS})
    for name, value in loads.items():
        data[name] = (("time", "dof"), np.asarray(value), {"long_name": LOAD_NAMES[name], "units": LOAD_UNITS})
    elev = record.exogenous.get("wave_elevation")
    if elev is None:
        elev = np.zeros((t.size, 2))
    data["wave_elevation"] = (("time", "elevation_point"), elev,
                              {"long_name": "wave elevation, positive up", "units": "m"})
    coords["elevation_point"] = ("elevation_point", np.array(["earth_origin", "phase_reference_point"], dtype=object))
    if record.memory_states is not None:
        data["x_memory"] = (("time", "memory_state"), record.memory_states,
                            {"long_name": "fluid-memory states", "units": "1"})
    if record.reference:
        ref = np.stack([r["reference"] for r in record.reference])  # (n_out, 3, 3)
        coords["dp_axis"] = ("dp_axis", np.array(["north", "east", "heading"], dtype=object))
        coords["derivative"] = ("derivative", np.array([0, 1, 2]))
        data["reference"] = (("time", "dp_axis", "derivative"), ref,
                             {"long_name": "DP reference eta_d and its first two time derivatives",
                              "units": "m, m s-1, m s-2 (north, east); rad, rad s-1, rad s-2 (heading)"})
    for name, var in setup.components.to_dataset().data_vars.items():
        data[name] = (var.dims, var.values, var.attrs)
    out = xr.Dataset(data, coords=coords)
    attrs = _attributes(setup)
    set_attrs(out, **attrs)
    return out


def _wf_to_ned(setup, eta_ned, wf):
    out = wf.copy()
    for b in range(setup.n_bodies):
        i = 6 * b
        psi = eta_ned[:, i + 5]
        c, s = np.cos(psi), np.sin(psi)
        out[:, i] = c * wf[:, i] - s * wf[:, i + 1]
        out[:, i + 1] = s * wf[:, i] + c * wf[:, i + 1]
    return out


def _attributes(setup: Setup) -> dict:
    sc = setup.scenario
    sim, waves = sc["simulation"], sc["waves"]
    comps = setup.components
    attrs = {
        "title": "hydro2vessel time-domain simulation",
        "hydro2vessel_version": __version__,
        "scenario": setup.scenario_text,
        "scenario_resolved": json.dumps(sc),
        "seed": sim["seed"],
        "integrator": setup.integrator,
        "integrator_description": ("exact discretisation (Van Loan, first-order hold of the known loads, "
                                   "zero-order hold of state-dependent loads)" if setup.integrator == "exact"
                                   else "fixed-step classical RK4 of the vessel states, loads at every stage; "
                                   "fluid memory by exponential RK (ETDRK4) on the same stages"),
        "time_step": setup.h,
        "output_interval": setup.h * setup.output_every,
        "duration": setup.n_steps * setup.h,
        "ramp_time": setup.T_ramp,
        "kinematics": setup.kinematics,
        "load_mode": sim["load_mode"],
        "memory_input": setup.memory_input,
        "drift_model": waves["drift"],
        "options": json.dumps({"coriolis": sim["coriolis"], "added_mass_coriolis": sim["added_mass_coriolis"],
                               "nonlinear_damping": sc["nonlinear_damping"]["enabled"],
                               "controller": sc["controller"]["type"], "wind": sc["wind"]["speed"] > 0,
                               "current": setup.current_ned.tolist()}),
        "forward_speed": setup.speed,
        "forward_speed_formulation": _speed_formulation(setup),
        "propulsion_force": np.asarray(setup.propulsion if setup.propulsion is not None else np.zeros(setup.n),
                                       float).tolist(),
        "heading": setup.psi0,
        "wave_spectrum": waves["spectrum"],
        "step_guidance": json.dumps(setup.guidance),
        "model_summary": json.dumps(_model_summary(setup)),
        "notes": json.dumps(setup.notes),
        "vessel_dataset_sha256": _dataset_hash(setup.ds),
        "memory_model_sha256": setup.memory_hash,
        "memory_model_method": str(setup.ds.attrs.get("radiation_model", "unknown")),
        "memory_model_states": setup.model.n_memory,
        "wave_direction_convention": "chi: propagation direction in NED from north towards east; "
                                     "relative direction beta = chi - psi",
        "eta_convention": "NED pose of each body's reference point; zyx Euler angles; yaw unwrapped",
    }
    if setup.ds.attrs.get("source_files"):
        attrs["vessel_source_files"] = setup.ds.attrs["source_files"]
    if sc["vessel"]["file"]:
        attrs["vessel_file"] = sc["vessel"]["file"]
    for key, value in comps.attrs.items():
        attrs[f"waves_{key}"] = value
    if setup.spectrum is not None:
        for key, value in setup.spectrum.attrs().items():
            attrs[f"waves_{key}"] = value
    if hasattr(setup.controller, "describe"):
        attrs["controller"] = json.dumps({k: (np.asarray(v).tolist() if isinstance(v, np.ndarray) else v)
                                          for k, v in setup.controller.describe().items()})
    return attrs


def _speed_formulation(setup) -> str:
    if not setup.speed:
        return "at rest"
    if setup.kinematics == "linear":
        return ("perturbation about a straight course at U along psi0: eta, nu are the seakeeping displacement and "
                "velocity in the frame moving at U; no resistance and no propulsion enter")
    return ("straight course at U: nu is the total body velocity; memory and B_lin act on the seakeeping velocity "
            "nu_r - U e1 + U L xi, E_U and C on the displacement xi from the equilibrium moving at U, frame terms "
            "U (M_RB + A_inf) L nu; the constant propulsion_force (N, N m, body axes) balances the resistance "
            "B_lin U e1 (+ d_nl(U e1)) the model implies")


def _model_summary(setup):
    from .model import modal_summary
    summary = modal_summary(setup.model)
    summary["restoring_asymmetry"] = setup.model.restoring_asymmetry()
    return summary


def write(run: xr.Dataset, path) -> None:
    """Save a run to netCDF atomically (object string coordinates encoded as strings)."""
    save(run, path)


def write_csv(run: xr.Dataset, path) -> None:
    """CSV of time, eta, nu and the wave elevations (one row per output time), written atomically."""
    dofs = [str(d) for d in run["dof"].values]
    header = ["time_s"] + [f"eta_{d}" for d in dofs] + [f"nu_{d}" for d in dofs] + \
        [f"wave_elevation_{p}" for p in run["elevation_point"].values]
    columns = [run["time"].values] + [run["eta"].values[:, i] for i in range(len(dofs))] + \
        [run["nu"].values[:, i] for i in range(len(dofs))] + \
        [run["wave_elevation"].values[:, i] for i in range(run.sizes["elevation_point"])]
    with atomic_path(path, suffix=".csv.tmp") as tmp:
        with open(tmp, "w", newline="", encoding="utf-8") as handle:
            writer = csv.writer(handle)
            writer.writerow(header)
            for row in zip(*columns):
                writer.writerow([f"{v:.10g}" for v in row])
