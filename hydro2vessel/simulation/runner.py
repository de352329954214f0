"""Assemble a scenario into a simulation and run it (simulation.md §1–8).

:func:`simulate` is the entry point: scenario (file, mapping or None) + vessel dataset with a
fitted memory model -> output dataset (:mod:`.output`). Two integrators:

* ``exact`` (default for linear kinematics): x_{k+1} = Phi x_k + Gamma0 u_k + Gamma1 (u_{k+1} - u_k)
  with the wave, drift, current and constant loads as first-order-hold inputs; state-dependent
  loads (controller, wind, current coefficients, mooring lines, nonlinear damping, user loads)
  are sampled at t_k and held over the step (a digital controller's zero-order hold);
* ``rk4`` (nonlinear kinematics, Coriolis terms): classical RK4 on the full state with every load
  evaluated at each stage.
"""

from __future__ import annotations

import hashlib
import warnings
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from ..errors import Hydro2VesselError
from ..progress import Progress
from . import scenario as scn
from .controller import ConstantForce, DPController, as_controller, rk4_held, wrap
from .integrate import LinearRecursion, exact_discretisation, step_guidance
from .loads import (CoefficientTable, CurrentLoad, MooringLines, NonlinearDamping, WaveLoads, WindLoad,
                    HarmonicSum, blendermann_coefficients, default_wind_coefficients, read_coefficient_csv,
                    GUST_SPECTRA)
from .model import CumminsModel, check_stable, modal_summary
from .spectra import make_spectrum
from .waves import WaveComponents, discretise, regular, streams

TWO_PI = 2.0 * np.pi


@dataclass
class Setup:
    """Everything a run needs, resolved from the scenario."""

    scenario: dict
    scenario_text: str
    ds: xr.Dataset
    model: CumminsModel
    components: WaveComponents
    spectrum: object
    waves: WaveLoads
    h: float
    n_steps: int
    output_every: int
    integrator: str
    kinematics: str
    psi0: float
    origin: np.ndarray
    speed: float
    current_ned: np.ndarray            # [V_N, V_E] m/s
    feedback: list                     # [(name, f(t, eta_ned, nu_abs, nu_r) -> n-vector)]
    controller: object
    constant_load: np.ndarray
    T_ramp: float
    memory_input: str
    x0: np.ndarray
    notes: list = field(default_factory=list)
    guidance: dict = field(default_factory=dict)
    gust: object = None
    memory_hash: str = ""
    equilibrium: np.ndarray | None = None  # NED poses of the equilibrium (nonlinear kinematics)

    @property
    def n(self):
        return self.model.n

    @property
    def n_bodies(self):
        return self.model.n // 6


# ---------------------------------------------------------------------------------------------
# scenario -> setup
# ---------------------------------------------------------------------------------------------
def _read_scenario(scenario, overrides):
    if scenario is None:
        raw, text, origin = {}, "", "scenario"
    elif isinstance(scenario, dict):
        raw, text, origin = scenario, None, "scenario"
    else:
        raw, text = scn.load(scenario)
        origin = str(scenario)
    if overrides:
        raw = scn.apply_overrides(raw, overrides)
        text = None
    if text is None:
        text = scn.dumps(raw)
    return scn.validate(raw, origin), text, raw


def _load_vessel(sc, vessel):
    if vessel is not None:
        return vessel
    path = sc["vessel"]["file"]
    if not path:
        raise Hydro2VesselError("no vessel: give [vessel] file in the scenario (a dataset with a fitted "
                                "memory model, 'hydro2vessel fit')")
    from ..io import load
    return load(path)


def _sea_state(sc):
    w = sc["waves"]
    kind = w["spectrum"]
    g = 9.80665
    if kind == "none":
        empty = np.zeros(0)
        return WaveComponents(empty, empty, empty, empty, empty, np.inf, {"frequency_method": "none"}), None, 0.0, None
    if kind == "regular":
        if (w["omega"] is None) == (w["period"] is None):
            raise Hydro2VesselError("[waves] regular waves need exactly one of omega (rad/s) or period (s)")
        omega = w["omega"] if w["omega"] is not None else TWO_PI / w["period"]
        comps = regular(w["amplitude"], omega, w["direction"], w["phase"], g=g)
        return comps, None, 5 * TWO_PI / omega, omega
    spectrum = make_spectrum(kind, Hs=w["Hs"], Tp=w["Tp"], gamma=w["gamma"], T1=w["T1"], Tz=w["Tz"],
                             wind_speed=w["wind_speed"], normalise=w["normalise"], g=g)
    omega_range = None if w["omega_range"] == "auto" else tuple(float(v) for v in w["omega_range"])
    comps = discretise(spectrum, n_frequencies=w["n_frequencies"], mean_direction=w["direction"],
                       spreading=w["spreading"], spreading_parameter=w["spreading_parameter"],
                       n_directions=w["n_directions"], direction_method=w["direction_method"],
                       frequency_method=w["frequency_method"], omega_range=omega_range,
                       seed=sc["simulation"]["seed"], random_amplitudes=w["random_amplitudes"], g=g)
    return comps, spectrum, 5 * TWO_PI / spectrum.peak_frequency, spectrum.peak_frequency


def _particulars(sc):
    from ..particulars import load_particulars
    path = sc["vessel"]["particulars"]
    return load_particulars(path) if path else {}


def _merged(section: str, sc, parts):
    """Scenario section over the particulars section of the same name (scenario wins if set)."""
    base = dict(parts.get(section, {}))
    defaults = {k: d for k, (d, _) in scn.SCHEMA[section].items()}
    for key, value in sc[section].items():
        if key not in base or value != defaults.get(key):
            base[key] = value
    return base


def _scalar(ds, name, default=None):
    if name in ds and np.isfinite(ds[name].values).all():
        return float(ds[name].values)
    if name in ds.attrs:
        return float(ds.attrs[name])
    return default


def _coefficient_table(spec: str, what: str, wind: dict | None = None) -> CoefficientTable:
    if spec == "default":
        return default_wind_coefficients()
    if spec == "blendermann":
        if wind is None:
            raise Hydro2VesselError(f"{what}: 'blendermann' coefficients are for wind only")
        AF, AL = wind["frontal_area"], wind["lateral_area"]
        Loa = wind["length_overall"]
        Hm = AL / Loa
        sH = wind["lateral_centroid_height"] if wind.get("lateral_centroid_height") is not None else Hm
        angle = np.radians(np.arange(0.0, 180.1, 5.0))
        coeffs = blendermann_coefficients(angle, wind["vessel_type"], AF / AL, wind["lateral_centroid_x"] / Loa,
                                          sH / Hm)
        return CoefficientTable(angle, coeffs, f"Blendermann (1994), {wind['vessel_type']}")
    return read_coefficient_csv(spec)


def _wind(sc, parts, ds, setup_notes, h, n_steps, chunk):
    wind = _merged("wind", sc, parts)
    if not wind.get("speed"):
        return None, None
    Lpp = _scalar(ds, "Lpp")
    if wind.get("length_overall") is None:
        wind["length_overall"] = Lpp
    missing = [k for k in ("frontal_area", "lateral_area", "length_overall") if wind.get(k) is None]
    if missing:
        raise Hydro2VesselError(f"wind loads need {', '.join(missing)} (m2, m) in [wind] of the scenario or "
                                "the particulars file")
    if wind.get("lateral_height") is None:
        wind["lateral_height"] = wind["lateral_area"] / wind["length_overall"]
    table = _coefficient_table(wind.get("coefficients", "default"), "wind", wind)
    setup_notes.append(f"wind coefficients: {table.source}")
    V = float(wind["speed"])
    gust = None
    speed_series = lambda k: V  # noqa: E731
    if wind.get("gust", "none") != "none":
        spectrum = GUST_SPECTRA[wind["gust"]]
        lo, hi = (float(v) for v in wind["gust_omega_range"])
        n = int(wind["gust_components"])
        rng = streams(sc["simulation"]["seed"])["gust"]
        dw = (hi - lo) / n
        w = lo + dw * (np.arange(n) + rng.random(n))
        kwargs = {"height": wind["height"]} if wind["gust"] == "npd" else {}
        a = np.sqrt(2 * spectrum(w, V, **kwargs) * dw)
        eps = TWO_PI * rng.random(n)
        gust = HarmonicSum(w, a * np.exp(1j * eps), h, chunk)
        cache = {}

        def speed_series(k):  # noqa: F811
            q = k // chunk
            if q not in cache:
                cache.clear()
                cache[q] = np.real(gust.block(q)[:, 0])
            return V + cache[q][k - q * chunk]
        setup_notes.append(f"wind gusts: {wind['gust']} spectrum, {n} components in [{lo}, {hi}] rad/s")
    load = WindLoad(table, speed=speed_series, direction=wind["direction"], frontal_area=wind["frontal_area"],
                    lateral_area=wind["lateral_area"], length=wind["length_overall"],
                    lateral_height=wind["lateral_height"], rho_air=wind.get("rho_air", 1.225))
    return load, gust


def _body_slice(n, body=0):
    return slice(6 * body, 6 * body + 6)


def _first_body(load, n):
    """Wrap a 6-DOF load f(k, eta6, nu6) as an n-vector on the first body."""
    def f(k, eta, nu, nu_r):
        out = np.zeros(n)
        out[:6] = load(k, eta[:6], nu[:6])
        return out
    return f


def build_setup(sc, text, ds, *, controller=None, external_load=None) -> Setup:
    sim, waves_sc = sc["simulation"], sc["waves"]
    notes: list = []
    h = float(sim["time_step"])
    n_steps = int(round(sim["duration"] / h))
    if abs(n_steps * h - sim["duration"]) > 1e-9 * sim["duration"]:
        notes.append(f"duration rounded to a whole number of steps: {n_steps * h:.6g} s")
    out_dt = h if sim["output_interval"] == "auto" else float(sim["output_interval"])
    output_every = max(1, int(round(out_dt / h)))
    if abs(output_every * h - out_dt) > 1e-9 * out_dt:
        raise Hydro2VesselError(f"output_interval {out_dt} s is not a multiple of the time step {h} s")
    speed_index = sc["vessel"]["forward_speed_index"]
    components, spectrum, T_ramp_auto, omega_peak = _sea_state(sc)
    components.check_duration(n_steps * h, waves_sc["allow_repetition"])
    psi0 = float(sim["heading"])
    w_lin = sc["vessel"]["linearisation_frequency"]
    w_lin = (omega_peak if omega_peak else None) if w_lin == "auto" else float(w_lin)
    parts = _particulars(sc)
    mooring = _merged("mooring", sc, parts)
    n_dofs = ds.sizes["influenced_dof"]
    K_moor = None
    if mooring.get("stiffness") is not None:
        K = np.asarray(mooring["stiffness"], float)
        K_moor = np.diag(K) if K.ndim == 1 else K
        if K_moor.shape != (n_dofs, n_dofs):
            raise Hydro2VesselError(f"[mooring] stiffness must be {n_dofs} diagonal values or a {n_dofs}x{n_dofs} "
                                    "matrix (N/m, N m/rad)")
    model = CumminsModel.from_dataset(ds, speed_index, viscous_defaults=sc["vessel"]["viscous_defaults"],
                                      roll_damping_ratio=sc["vessel"]["roll_damping_ratio"],
                                      symmetrise_restoring=sc["vessel"]["symmetrise_restoring"],
                                      symmetrise_added_mass=sc["vessel"]["symmetrise_added_mass"],
                                      linearisation_frequency=w_lin,
                                      heading=np.mod(waves_sc["direction"] - psi0, TWO_PI),
                                      include_additional=sc["vessel"]["include_additional"],
                                      mooring_stiffness=K_moor)
    notes += model.notes
    check_stable(model)
    U = model.forward_speed
    kinematics = sim["kinematics"]
    if (sim["coriolis"] or sim["added_mass_coriolis"]) and kinematics == "linear":
        raise Hydro2VesselError("[simulation] coriolis terms belong to the nonlinear model: set "
                                "kinematics = 'nonlinear' (they must be off in the linear model)")
    integrator = sim["integrator"]
    if integrator == "auto":
        integrator = "exact" if kinematics == "linear" else "rk4"
    if integrator == "exact" and kinematics == "nonlinear":
        raise Hydro2VesselError("the exact discretisation needs the linear model; use integrator = 'rk4' "
                                "for nonlinear kinematics")
    T_ramp = T_ramp_auto if sim["ramp_time"] == "auto" else float(sim["ramp_time"])
    origin = np.asarray(sim["position"], float)
    if origin.shape != (2,):
        raise Hydro2VesselError("[simulation] position must be [N, E] (m)")
    wl = WaveLoads(ds, components, n_bodies=model.n // 6, speed_index=speed_index, load_mode=sim["load_mode"],
                   drift=waves_sc["drift"], rao_frequency=waves_sc["rao_frequency"],
                   motion_rao=waves_sc["motion_rao"], psi0=psi0, origin=origin, speed=U,
                   reference_points=model.reference_points, T_ramp=T_ramp, notes=notes)
    if kinematics == "nonlinear":
        wl.prepare_nonlinear()
    if waves_sc["rao_frequency"] == "wave" and U > 0 and components.size:
        notes.append("zero-speed-style interpolation at the wave frequency with U > 0: valid for small Froude "
                     "numbers (option rao_frequency = 'encounter' for comparison)")
    # current
    current = _merged("current", sc, parts)
    Vc = float(current.get("speed") or 0.0)
    current_ned = Vc * np.array([np.cos(current["direction"]), np.sin(current["direction"])])
    feedback = []
    n = model.n
    if current.get("coefficients", "none") not in ("none", None) and Vc > 0:
        if sc["nonlinear_damping"]["enabled"]:
            raise Hydro2VesselError("current-load coefficients replace the nonlinear damping d_nl: use one, not both")
        B, T, Lpp = _scalar(ds, "beam"), _scalar(ds, "draught"), _scalar(ds, "Lpp")
        AF = current.get("frontal_area") or (B * T if B and T else None)
        AL = current.get("lateral_area") or (Lpp * T if Lpp and T else None)
        L = current.get("length") or Lpp
        if None in (AF, AL, L):
            raise Hydro2VesselError("current coefficients need frontal_area, lateral_area and length (or the "
                                    "dataset's beam, draught and Lpp)")
        table = _coefficient_table(current["coefficients"], "current")
        feedback.append(("tau_current", _first_body(CurrentLoad(table, speed=Vc, direction=current["direction"],
                                                                frontal_area=AF, lateral_area=AL, length=L,
                                                                rho=_scalar(ds, "rho", 1025.0)), n)))
    wind, gust = _wind(sc, parts, ds, notes, h, n_steps, sim["chunk"])
    if wind is not None:
        feedback.append(("tau_wind", _first_body(wind, n)))
    lines = mooring.get("line") or []
    if lines:
        feedback.append(("tau_moor", _first_body(MooringLines(lines), n)))
    nl = sc["nonlinear_damping"]
    if nl["enabled"]:
        B, T, Lpp = _scalar(ds, "beam"), _scalar(ds, "draught"), _scalar(ds, "Lpp")
        if None in (B, T, Lpp):
            raise Hydro2VesselError("nonlinear damping needs the dataset's Lpp, beam and draught")
        d = NonlinearDamping(rho=_scalar(ds, "rho", 1025.0), length=Lpp, draught=T, beam=B,
                             x_o=float(model.reference_points[0, 0]), surge_area=nl["surge_area"],
                             surge_coefficient=nl["surge_coefficient"],
                             crossflow_coefficient=None if nl["crossflow_coefficient"] == "hoerner"
                             else nl["crossflow_coefficient"], n_strips=nl["strips"])

        def d_nl(k, eta, nu, nu_r, d=d):
            out = np.zeros(n)
            out[:6] = d(nu_r[:6])
            return out
        feedback.append(("tau_nonlinear_damping", d_nl))
        notes.append(f"nonlinear damping: cross-flow C_d,2D = {d.Cd:.3f}, {nl['strips']} strips")
    constant = np.zeros(n)
    ext = sc["external_force"]
    if ext["tau"] is not None:
        tau = np.asarray(ext["tau"], float)
        if tau.size != n:
            raise Hydro2VesselError(f"[external_force] tau needs {n} values (N, N m)")
        if ext["frame"] == "body":
            constant = tau  # a known input: first-order hold, exact
        else:
            feedback.append(("tau_ext", _first_body(ConstantForce(tau[:6], "ned"), n)))
    if external_load is not None:
        def user(k, eta, nu, nu_r, f=external_load):
            return np.asarray(f(k * h, eta, nu), float).reshape(n)
        feedback.append(("tau_ext_callback", user))
    ctrl = as_controller(controller, n) if controller is not None else _dp_controller(sc, model, components, notes)
    # initial state
    disp = np.zeros(n) if sim["initial_displacement"] is None else np.asarray(sim["initial_displacement"], float)
    vel = np.zeros(n) if sim["initial_velocity"] is None else np.asarray(sim["initial_velocity"], float)
    if disp.size != n or vel.size != n:
        raise Hydro2VesselError(f"initial_displacement and initial_velocity need {n} values")
    equilibrium = np.zeros(n)
    for b in range(n // 6):
        equilibrium[6 * b:6 * b + 6] = _linear_to_ned(np.zeros(6), psi0, _body_origin(model, b, psi0, origin))
    if kinematics == "nonlinear":
        eta0 = np.zeros(n)
        for b in range(n // 6):
            eta0[6 * b:6 * b + 6] = _linear_to_ned(disp[6 * b:6 * b + 6], psi0, _body_origin(model, b, psi0, origin))
        vel = vel.copy()
        vel[0::6] += U
    else:
        eta0 = disp
    x0 = np.concatenate([eta0, vel, np.zeros(model.n_memory)])
    A_r, B_r, C_r = model.memory_A, model.memory_B, model.memory_C
    digest = hashlib.sha256(np.ascontiguousarray(A_r).tobytes() + np.ascontiguousarray(B_r).tobytes()
                            + np.ascontiguousarray(C_r).tobytes()).hexdigest()
    setup = Setup(sc, text, ds, model, components, spectrum, wl, h, n_steps, output_every, integrator, kinematics,
                  psi0, origin, U, current_ned, feedback, ctrl, constant, T_ramp, sim["memory_input"], x0, notes,
                  gust=gust, memory_hash=digest, equilibrium=equilibrium)
    setup.guidance = step_guidance(h, eigenvalues=model.eigenvalues(), omega_max_encounter=wl.omega_max_encounter,
                                   method=integrator, verification=sim["verification"])
    if not setup.guidance["ok"]:
        rule = setup.guidance["rules"][setup.guidance["binding"]]
        warnings.warn(f"time step {h} s exceeds the step guidance ({rule['rule']}: h <= {rule['limit']:.4g} s)",
                      stacklevel=3)
    return setup


def _dp_controller(sc, model, components, notes):
    c = sc["controller"]
    if c["type"] == "none":
        return None
    body = int(c["body"])
    dofs = [6 * body, 6 * body + 1, 6 * body + 5]
    A0 = model.low_frequency_added_mass()
    mass = np.array([model.mass[i, i] + A0[i, i] for i in dofs])
    damping = np.array([model.damping[i, i] for i in dofs])
    bandwidth = c["bandwidth"] if c["bandwidth"] is not None else TWO_PI / c["closed_loop_period"]
    wf = c["wave_filter"]
    if wf == "auto":
        wf = 4.0 * bandwidth
        if components.size:
            wf = min(wf, 0.5 * float(np.min(components.omega)))
    elif wf == "none":
        wf = None
    saturation = None if c["saturation"] == "none" else c["saturation"]
    ctrl = DPController(n=model.n, mass=mass, damping=damping, setpoint=c["setpoint"],
                        setpoints=[(item[0], item[1:]) for item in c["setpoints"]], dofs=dofs, bandwidth=bandwidth,
                        zeta=c["zeta"], reference_periods=c["reference_periods"],
                        reference_damping=c["reference_damping"], saturation=saturation, wave_filter=wf,
                        filter_order=c["filter_order"], integral=c["integral"], feedforward=c["feedforward"])
    notes.append(f"DP controller: gains by pole placement on M_RB + A(0), bandwidth {bandwidth:.4g} rad/s, "
                 f"wave filter cut-off {wf if wf else 'none'} rad/s")
    return ctrl


# ---------------------------------------------------------------------------------------------
# kinematics helpers
# ---------------------------------------------------------------------------------------------
def _body_origin(model, b, psi0, origin):
    rel = model.reference_points[b, :2] - model.reference_points[0, :2]
    c, s = np.cos(psi0), np.sin(psi0)
    return origin + np.array([c * rel[0] - s * rel[1], s * rel[0] + c * rel[1]])


def _linear_to_ned(eta6, psi0, origin_b):
    """NED pose of a body from its linear displacement in the equilibrium frame (simulation.md §1.3)."""
    c, s = np.cos(psi0), np.sin(psi0)
    out = eta6.copy()
    out[0] = origin_b[0] + c * eta6[0] - s * eta6[1]
    out[1] = origin_b[1] + s * eta6[0] + c * eta6[1]
    out[5] = psi0 + eta6[5]
    return out


def _pose_function(setup: Setup):
    """Fast NED pose of the linear state x at time t (one row), for the time loop."""
    n = setup.n
    c, s = float(np.cos(setup.psi0)), float(np.sin(setup.psi0))
    origins = [_body_origin(setup.model, b, setup.psi0, setup.origin) for b in range(setup.n_bodies)]
    U, psi0 = setup.speed, setup.psi0

    def pose(x, t):
        eta = x[:n].copy()
        for b, o in enumerate(origins):
            i = 6 * b
            e1, e2 = x[i], x[i + 1]
            eta[i] = o[0] + U * t * c + c * e1 - s * e2
            eta[i + 1] = o[1] + U * t * s + s * e1 + c * e2
            eta[i + 5] = psi0 + x[i + 5]
        return eta
    return pose


def linear_to_ned(setup: Setup, eta, t):
    """NED poses (..., n) from linear displacements (..., n) at times t (the frame moves at U)."""
    eta = np.asarray(eta, float)
    out = eta.copy()
    c, s = np.cos(setup.psi0), np.sin(setup.psi0)
    t = np.asarray(t, float)
    for b in range(setup.n_bodies):
        o = _body_origin(setup.model, b, setup.psi0, setup.origin)
        i = 6 * b
        travel = setup.speed * t
        out[..., i] = o[0] + travel * c + c * eta[..., i] - s * eta[..., i + 1]
        out[..., i + 1] = o[1] + travel * s + s * eta[..., i] + c * eta[..., i + 1]
        out[..., i + 5] = setup.psi0 + eta[..., i + 5]
    return out


def rotation(phi, theta, psi):
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    return np.array([[cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
                     [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
                     [-st, ct * sf, ct * cf]])


def euler_rate_matrix(phi, theta):
    cf, sf, ct, tt = np.cos(phi), np.sin(phi), np.cos(theta), np.tan(theta)
    return np.array([[1, sf * tt, cf * tt], [0, cf, -sf], [0, sf / ct, cf / ct]])


def _skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def _current_body(setup, eta_ned):
    """nu_c per body (n-vector): R(Theta)^T [V_N, V_E, 0] (linear kinematics: heading psi0, no roll/pitch)."""
    n = setup.n
    out = np.zeros(n)
    if not np.any(setup.current_ned):
        return out
    V = np.array([setup.current_ned[0], setup.current_ned[1], 0.0])
    for b in range(setup.n_bodies):
        i = 6 * b
        if setup.kinematics == "linear":
            R = rotation(0.0, 0.0, setup.psi0)
        else:
            R = rotation(*eta_ned[i + 3:i + 6])
        out[i:i + 3] = R.T @ V
    return out


# ---------------------------------------------------------------------------------------------
# runs
# ---------------------------------------------------------------------------------------------
@dataclass
class Record:
    """What a run keeps at the output steps."""

    steps: np.ndarray                 # output step indices
    motion: np.ndarray                # (n_out, 2n): eta (linear state or NED pose), nu
    memory_force: np.ndarray          # (n_out, n): mu = C_r x_r
    exogenous: dict                   # name -> (n_out, ...)
    feedback: dict                    # name -> (n_out, n)
    reference: list = field(default_factory=list)
    memory_states: np.ndarray | None = None  # (n_out, n_r) when asked for


def _feedback_loads(setup, k, eta_ned, nu, nu_r, names_out=None):
    total = np.zeros(setup.n)
    for name, f in setup.feedback:
        value = f(k, eta_ned, nu, nu_r)
        total += value
        if names_out is not None:
            names_out[name] = value
    return total


def _measurement(setup, eta_ned, nu, wf_eta=None, wf_nu=None):
    """What the controller sees: the pose and body velocity, plus the wave-frequency motion in
    motion-RAO mode (translations rotated to NED)."""
    if wf_eta is None:
        return eta_ned, nu
    eta = eta_ned.copy()
    for b in range(setup.n_bodies):
        i = 6 * b
        psi = eta_ned[i + 5]
        c, s = np.cos(psi), np.sin(psi)
        eta[i] += c * wf_eta[i] - s * wf_eta[i + 1]
        eta[i + 1] += s * wf_eta[i] + c * wf_eta[i + 1]
        eta[i + 2:i + 6] += wf_eta[i + 2:i + 6]
    return eta, nu + wf_nu


def run_exact(setup: Setup, bar=None) -> Record:
    model, n, h = setup.model, setup.n, setup.h
    F, G = model.system_matrices(setup.memory_input)
    Phi, Gam0, Gam1 = exact_discretisation(F, G, h)
    # contiguous copies: a strided matrix makes every matrix-vector product slower
    Phi = np.ascontiguousarray(Phi)
    PhiT = np.ascontiguousarray(Phi.T)
    chunk = setup.scenario["simulation"]["chunk"]
    every = setup.output_every
    # super-steps: the output stride when it is long enough (no fill needed), else 32 with fill
    stride = every if every >= 8 and chunk % every == 0 else 32
    recursion = LinearRecursion(Phi, p=stride, fill=stride != every)
    A0T, A1T = np.ascontiguousarray((Gam0 - Gam1).T), np.ascontiguousarray(Gam1.T)
    nu_c = _current_body(setup, None)
    current_input = nu_c @ (A0T[n:] + A1T[n:])
    Gzoh = np.ascontiguousarray(Gam0[:, :n])
    sampler = setup.waves.sampler(h, chunk)
    N = setup.n_steps
    ctrl = setup.controller
    nx = model.n_states
    x = setup.x0.copy()
    t0 = 0.0
    eta_ned0 = linear_to_ned(setup, x[:n], t0)
    nc = ctrl.n_states if ctrl is not None else 0
    xc = ctrl.initial_state(t0, eta_ned0, x[n:2 * n]) if ctrl is not None else np.zeros(0)
    use_step = ctrl is not None and hasattr(ctrl, "step")
    has_update = ctrl is not None and hasattr(ctrl, "update")
    forward = np.zeros(n)
    forward[0::6] = setup.speed
    pose = _pose_function(setup)
    closed = bool(setup.feedback) or ctrl is not None
    steps_out = np.arange(0, N + 1, setup.output_every)
    n_out = steps_out.size
    keep_memory = setup.scenario["simulation"]["save_memory_states"]
    motion = np.empty((n_out, 2 * n))
    memory_force = np.empty((n_out, n))
    memory_states = np.empty((n_out, model.n_memory)) if keep_memory else None
    CrT = np.ascontiguousarray(model.memory_C.T)
    exo_out: dict = {}
    fb_out: dict = {name: np.zeros((n_out, n)) for name, _ in setup.feedback}
    if ctrl is not None:
        fb_out["tau_control"] = np.zeros((n_out, n))
    reference = []
    wf = setup.waves.motion is not None
    next_block = sampler.block(0)
    out_pos = 0
    n_chunks = -(-(N + 1) // chunk)
    for q in range(n_chunks):
        block, next_block = next_block, sampler.block(q + 1)
        tau = block["tau_wave1"] + block["tau_drift"] + setup.constant_load
        tau_next = np.concatenate([tau[1:], (next_block["tau_wave1"][:1] + next_block["tau_drift"][:1]
                                             + setup.constant_load)])
        # first-order hold of the known inputs; the current enters as a constant input
        W = tau @ A0T[:n] + tau_next @ A1T[:n]
        W += current_input
        first = q * chunk
        last = min(first + chunk, N + 1)  # steps first .. last-1 of this chunk
        # output rows of this chunk (steps_out = 0, every, 2 every, ...)
        rows = np.arange(-(-first // every) * every, last, every)
        local = rows - first
        for name in ("tau_wave1", "tau_drift", "wave_elevation", "eta_wf", "nu_wf"):
            if name in block:
                if name not in exo_out:
                    exo_out[name] = np.empty((n_out,) + block[name].shape[1:])
                exo_out[name][out_pos:out_pos + rows.size] = block[name][local]
        if not closed:
            # the time loop proper: x_{k+1} = Phi x_k + w_k for the whole chunk in BLAS products
            buffer, x = recursion.run(x, W)
            kept = buffer[local] if recursion.fill else buffer[local // every]
            motion[out_pos:out_pos + rows.size] = kept[:, :2 * n]
            memory_force[out_pos:out_pos + rows.size] = kept[:, 2 * n:] @ CrT
            if keep_memory:
                memory_states[out_pos:out_pos + rows.size] = kept[:, 2 * n:]
        else:
            record_set = set(local.tolist())
            j = out_pos
            for m in range(last - first):
                k = first + m
                t = k * h
                eta_ned = pose(x, t)
                nu = x[n:2 * n]
                nu_abs = nu + forward if setup.speed else nu
                names = {} if m in record_set else None
                fb = _feedback_loads(setup, k, eta_ned, nu_abs, nu - nu_c, names) if setup.feedback else 0.0
                if ctrl is not None:
                    meas = _measurement(setup, eta_ned, nu_abs, block["eta_wf"][m] if wf else None,
                                        block["nu_wf"][m] if wf else None)
                    if has_update:
                        tau_c, xc_next = ctrl.update(t, xc, *meas, h)
                    else:
                        tau_c = ctrl.output(t, xc, *meas)
                        xc_next = ctrl.step(t, xc, *meas, h) if use_step else rk4_held(ctrl, t, xc, *meas, h)
                    fb = fb + tau_c
                if m in record_set:
                    motion[j] = x[:2 * n]
                    memory_force[j] = x[2 * n:] @ CrT
                    if keep_memory:
                        memory_states[j] = x[2 * n:]
                    for name, value in names.items():
                        fb_out[name][j] = value
                    if ctrl is not None:
                        fb_out["tau_control"][j] = tau_c
                        if hasattr(ctrl, "record"):
                            reference.append(ctrl.record(t, xc))
                    j += 1
                if k < N:
                    if ctrl is not None:
                        xc = xc_next
                    x = x @ PhiT + W[m] + Gzoh @ fb
        out_pos += rows.size
        if bar is not None:
            bar.update(last - first)
    return Record(steps_out, motion, memory_force, exo_out, fb_out, reference, memory_states)


def restoring_displacement(setup, eta_ned, eq):
    """[Rz2(psi)^T ([N, E] - [N, E]_eq); D - D_eq; phi; theta; wrap(psi - psi_eq)] per body: the
    displacement that the restoring matrix multiplies in nonlinear kinematics (simulation.md §2.1)."""
    eta_ned = np.asarray(eta_ned, float)
    vec = np.zeros_like(eta_ned)
    for b in range(setup.n_bodies):
        i = 6 * b
        psi = eta_ned[..., i + 5]
        c, s = np.cos(psi), np.sin(psi)
        dN, dE = eta_ned[..., i] - eq[i], eta_ned[..., i + 1] - eq[i + 1]
        vec[..., i] = c * dN + s * dE
        vec[..., i + 1] = -s * dN + c * dE
        vec[..., i + 2] = eta_ned[..., i + 2] - eq[i + 2]
        vec[..., i + 3:i + 5] = eta_ned[..., i + 3:i + 5]
        vec[..., i + 5] = wrap(psi - eq[i + 5])
    return vec


def coriolis_load(setup, nu, nu_r):
    """C_RB(nu) nu + C_A(nu_r) nu_r (options of simulation.md §2.1), as it appears on the left-hand side."""
    model, out = setup.model, np.zeros(setup.n)
    sim = setup.scenario["simulation"]
    for b in range(setup.n_bodies):
        i = 6 * b
        v, w = nu[i:i + 3], nu[i + 3:i + 6]
        if sim["coriolis"]:
            M = model.mass[i:i + 6, i:i + 6]
            m, M12, M21, Io = M[0, 0], M[:3, 3:], M[3:, :3], M[3:, 3:]
            Sw = _skew(w)
            C = np.block([[m * Sw, Sw @ M12], [M21 @ Sw, -_skew(Io @ w)]])
            out[i:i + 6] += C @ nu[i:i + 6]
        if sim["added_mass_coriolis"]:
            A = model.added_mass[i:i + 6, i:i + 6]
            vr, wr = nu_r[i:i + 3], nu_r[i + 3:i + 6]
            a1 = A[:3, :3] @ vr + A[:3, 3:] @ wr
            a2 = A[3:, :3] @ vr + A[3:, 3:] @ wr
            C = np.block([[np.zeros((3, 3)), -_skew(a1)], [-_skew(a1), -_skew(a2)]])
            out[i:i + 6] += C @ nu_r[i:i + 6]
    return out


def run_rk4(setup: Setup, bar=None) -> Record:
    """Fixed-step RK4 on [eta, nu, x_r, x_c] with all loads at each stage."""
    model, n, h = setup.model, setup.n, setup.h
    nr = model.n_memory
    Minv = np.linalg.inv(model.total_mass)
    Ar, Br, Cr = model.memory_A, model.memory_B, model.memory_C
    B_lin, K = model.damping, model.stiffness
    ctrl = setup.controller
    nonlinear = setup.kinematics == "nonlinear"
    N = setup.n_steps
    chunk = setup.scenario["simulation"]["chunk"]
    every = setup.scenario["waves"]["update_heading_every"]
    sampler = None if nonlinear else setup.waves.sampler(h / 2, chunk)
    cache = {}

    def exogenous(k2):  # k2: index on the half-step grid
        q = k2 // chunk
        if q not in cache:
            if len(cache) > 2:
                cache.pop(min(cache))
            cache[q] = sampler.block(q)
        blk = cache[q]
        m = k2 - q * chunk
        return {name: blk[name][m] for name in ("tau_wave1", "tau_drift", "eta_wf", "nu_wf", "wave_elevation")
                if name in blk}

    x0 = setup.x0.copy()
    eq = setup.equilibrium
    eta_ned0 = x0[:n] if nonlinear else linear_to_ned(setup, x0[:n], 0.0)
    xc0 = ctrl.initial_state(0.0, eta_ned0, x0[n:2 * n]) if ctrl is not None else np.zeros(0)
    X = np.concatenate([x0, xc0])
    nx = model.n_states
    state = {"step": 0}

    def loads_at(t, X, k2=None, names=None):
        eta, nu, xr, xc = X[:n], X[n:2 * n], X[2 * n:2 * n + nr], X[2 * n + nr:]
        eta_ned = eta if nonlinear else linear_to_ned(setup, eta, t)
        nu_c = _current_body(setup, eta_ned)
        nu_r = nu - nu_c
        if nonlinear:
            upd = state["step"] % every == 0
            wave = setup.waves.evaluate(t, eta_ned, update_heading=upd)
            nu_abs = nu
        else:
            wave = exogenous(k2)
            nu_abs = nu.copy()
            nu_abs[0::6] += setup.speed
        tau = wave.get("tau_wave1", 0) + wave.get("tau_drift", 0) + setup.constant_load
        fb = _feedback_loads(setup, int(round(t / h)), eta_ned, nu_abs, nu_r, names)
        tau_c, dxc = None, np.zeros(0)
        if ctrl is not None:
            meas = _measurement(setup, eta_ned, nu_abs, wave.get("eta_wf") if setup.waves.motion is not None else None,
                                wave.get("nu_wf") if setup.waves.motion is not None else None)
            tau_c = ctrl.output(t, xc, *meas)
            dxc = ctrl.derivative(t, xc, *meas)
        restoring = K @ (restoring_displacement(setup, eta_ned, eq) if nonlinear else eta)
        corio = coriolis_load(setup, nu, nu_r) if nonlinear else 0.0
        delta = nu_r if setup.memory_input == "nu_r" else nu
        if nonlinear and setup.speed:
            delta = delta.copy()
            delta[0::6] -= setup.speed  # memory acts on the perturbation of the selected speed
        total = tau + fb + (tau_c if tau_c is not None else 0.0) - Cr @ xr - B_lin @ nu_r - restoring - corio
        return eta_ned, nu_r, wave, fb, tau_c, dxc, total, delta

    def f(t, X, k2):
        eta, nu, xr = X[:n], X[n:2 * n], X[2 * n:2 * n + nr]
        eta_ned, nu_r, wave, fb, tau_c, dxc, total, delta = loads_at(t, X, k2)
        if nonlinear:
            eta_dot = np.empty(n)
            for b in range(setup.n_bodies):
                i = 6 * b
                phi, theta, psi = eta[i + 3:i + 6]
                eta_dot[i:i + 3] = rotation(phi, theta, psi) @ nu[i:i + 3]
                eta_dot[i + 3:i + 6] = euler_rate_matrix(phi, theta) @ nu[i + 3:i + 6]
        else:
            eta_dot = nu
        return np.concatenate([eta_dot, Minv @ total, Ar @ xr + Br @ delta, dxc])

    steps_out = np.arange(0, N + 1, setup.output_every)
    n_out = steps_out.size
    states = np.empty((n_out, X.size))
    exo_out: dict = {}
    fb_out: dict = {name: np.zeros((n_out, n)) for name, _ in setup.feedback}
    if ctrl is not None:
        fb_out["tau_control"] = np.zeros((n_out, n))
    reference = []
    j = 0
    tick = 0
    for k in range(N + 1):
        t = k * h
        state["step"] = k
        if k == steps_out[min(j, n_out - 1)] and j < n_out:
            names = {}
            eta_ned, nu_r, wave, fb, tau_c, dxc, total, delta = loads_at(t, X, 2 * k, names)
            states[j] = X
            for name in ("tau_wave1", "tau_drift", "eta_wf", "nu_wf", "wave_elevation"):
                if name in wave:
                    if name not in exo_out:
                        exo_out[name] = np.zeros((n_out,) + np.shape(wave[name]))
                    exo_out[name][j] = wave[name]
            for name, value in names.items():
                fb_out[name][j] = value
            if ctrl is not None:
                fb_out["tau_control"][j] = tau_c
                if hasattr(ctrl, "record"):
                    reference.append(ctrl.record(t, X[nx:]))
            j += 1
        if k < N:
            X = _rk4_indexed(f, t, X, h, 2 * k)
        tick += 1
        if bar is not None and tick == 256:
            bar.update(tick)
            tick = 0
    if bar is not None and tick:
        bar.update(tick)
    if nonlinear and "wave_elevation" not in exo_out:
        exo_out["wave_elevation"] = _elevation_nonlinear(setup, steps_out * h, states[:, :n])
    keep_memory = setup.scenario["simulation"]["save_memory_states"]
    return Record(steps_out, states[:, :2 * n], states[:, 2 * n:nx] @ Cr.T, exo_out, fb_out, reference,
                  states[:, 2 * n:nx] if keep_memory else None)


def _rk4_indexed(f, t, X, h, k2):
    k1 = f(t, X, k2)
    k2v = f(t + h / 2, X + h / 2 * k1, k2 + 1)
    k3 = f(t + h / 2, X + h / 2 * k2v, k2 + 1)
    k4 = f(t + h, X + h * k3, k2 + 2)
    return X + h / 6 * (k1 + 2 * k2v + 2 * k3 + k4)


def _elevation_nonlinear(setup, t, eta_ned):
    c = setup.components
    origin = c.elevation(t)
    p = setup.waves.phase_ref[:2] - setup.model.reference_points[0, :2]
    vessel = np.empty_like(origin)
    for i, ti in enumerate(t):
        psi = eta_ned[i, 5]
        N = eta_ned[i, 0] + np.cos(psi) * p[0] - np.sin(psi) * p[1]
        E = eta_ned[i, 1] + np.sin(psi) * p[0] + np.cos(psi) * p[1]
        vessel[i] = c.elevation(ti, N, E)
    return np.stack([origin, vessel], axis=1)


# ---------------------------------------------------------------------------------------------
# entry point
# ---------------------------------------------------------------------------------------------
def simulate(scenario=None, vessel: xr.Dataset | None = None, *, overrides=(), controller=None,
             external_load=None, progress: bool | None = None) -> xr.Dataset:
    """Run a time-domain simulation.

    ``scenario``: a TOML path, a mapping (sections as in ``templates/scenario.toml``) or None
    (defaults); ``vessel``: a canonical dataset with a fitted memory model (otherwise
    ``[vessel] file``); ``overrides``: ``"section.key=value"`` strings; ``controller``: any
    callable tau(t, eta, nu) or controller object (replaces ``[controller]``);
    ``external_load``: a callable tau_ext(t, eta, nu) (n-vector, body axes). Returns the output
    dataset of simulation.md §8.
    """
    from .output import make_output

    sc, text, raw = _read_scenario(scenario, overrides)
    ds = _load_vessel(sc, vessel)
    setup = build_setup(sc, text, ds, controller=controller, external_load=external_load)
    record = execute(setup, progress)
    out = make_output(setup, record)
    if sc["simulation"]["step_check"]:
        half = dict(raw)
        half = scn.apply_overrides(half, [("simulation.time_step", setup.h / 2),
                                          ("simulation.output_interval", setup.h * setup.output_every),
                                          ("simulation.step_check", False)])
        sc2 = scn.validate(half)
        setup2 = build_setup(sc2, text, ds, controller=controller, external_load=external_load)
        out2 = make_output(setup2, execute(setup2, progress))
        diff = float(np.max(np.abs(out2["eta"].values - out["eta"].values)))
        out.attrs["step_check_max_eta_difference"] = diff
        out.attrs["step_check"] = f"rerun with h/2 = {setup.h / 2} s: max |eta difference| {diff:.3g}"
    return out


def execute(setup: Setup, progress: bool | None = None) -> Record:
    bar = Progress(setup.n_steps + 1, "simulate")
    if progress is False:
        bar.active = False
    elif progress is True:
        bar.active = True
    try:
        if setup.integrator == "exact":
            return run_exact(setup, bar)
        return run_rk4(setup, bar)
    finally:
        bar.close()
