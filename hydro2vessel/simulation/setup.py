"""From a scenario to everything a run needs (:class:`Setup`): the vessel model, the sea, the
environmental and mooring loads, the controller, the initial state and the step guidance."""

from __future__ import annotations

import hashlib
import warnings
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from ..constants import SEAWATER_DENSITY, STANDARD_GRAVITY, TWO_PI
from ..errors import Hydro2VesselError
from ..transforms import dispersion_parameters
from . import scenario as scn
from .controller import ConstantForce, DPController, as_controller
from .integrate import default_time_step, step_guidance
from .kinematics import body_origin, linear_pose
from .environment import (GUST_SPECTRA, CoefficientTable, CurrentLoad, MooringLines, NonlinearDamping, WindLoad,
                          blendermann_coefficients, default_wind_coefficients, read_coefficient_csv)
from .loads import HarmonicSum, WaveLoads
from .model import CumminsModel, check_stable
from .spectra import make_spectrum
from .waves import WaveComponents, discretise, regular, streams



@dataclass(kw_only=True)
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
    memory_hash: str = ""
    equilibrium: np.ndarray | None = None  # NED poses of the equilibrium (nonlinear kinematics)
    restoring_modes: list = field(default_factory=list)  # CumminsModel.restoring_modes() of model
    water_depth: float = np.inf        # m, the dataset's: dispersion of the wave field
    g: float = STANDARD_GRAVITY        # m/s2, the dataset's
    propulsion: np.ndarray | None = None  # constant body load balancing the resistance at U (nonlinear)

    @property
    def n(self):
        return self.model.n

    @property
    def n_bodies(self):
        return self.model.n // 6


# ---------------------------------------------------------------------------------------------
# scenario -> setup
# ---------------------------------------------------------------------------------------------
def read_scenario(scenario, overrides):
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


def load_vessel(sc, vessel):
    if vessel is not None:
        return vessel
    path = sc["vessel"]["file"]
    if not path:
        raise Hydro2VesselError("no vessel: give [vessel] file in the scenario (a dataset with a fitted "
                                "memory model, 'hydro2vessel fit')")
    from ..kinds import FITTED, open_input
    return open_input(path, "simulate", FITTED)


def _sea_state(sc, depth: float, g: float):
    """(components, spectrum, automatic ramp time, peak frequency) of the [waves] section, with the
    vessel dataset's water depth and g: the wavenumbers of the wave field are those its RAOs' phase
    references were computed with (conventions §5.1), and omega_e follows from them."""
    w = sc["waves"]
    kind = w["spectrum"]
    if kind == "none":
        empty = np.zeros(0)
        return WaveComponents(omega=empty, direction=empty, amplitude=empty, phase=empty, wavenumber=empty,
                              repetition_period=np.inf, attrs={"frequency_method": "none"}), None, 0.0, None
    if kind == "regular":
        if (w["omega"] is None) == (w["period"] is None):
            raise Hydro2VesselError("[waves] regular waves need exactly one of omega (rad/s) or period (s)")
        omega = w["omega"] if w["omega"] is not None else TWO_PI / w["period"]
        comps = regular(w["amplitude"], omega, w["direction"], w["phase"], depth=depth, g=g)
        return comps, None, 5 * TWO_PI / omega, omega
    spectrum = make_spectrum(kind, Hs=w["Hs"], Tp=w["Tp"], gamma=w["gamma"], T1=w["T1"], Tz=w["Tz"],
                             wind_speed=w["wind_speed"], normalise=w["normalise"], g=g)
    omega_range = None if w["omega_range"] == "auto" else tuple(float(v) for v in w["omega_range"])
    comps = discretise(spectrum, n_frequencies=w["n_frequencies"], mean_direction=w["direction"],
                       spreading=w["spreading"], spreading_parameter=w["spreading_parameter"],
                       n_directions=w["n_directions"], direction_method=w["direction_method"],
                       frequency_method=w["frequency_method"], omega_range=omega_range,
                       seed=sc["simulation"]["seed"], random_amplitudes=w["random_amplitudes"],
                       energy_centroid=w["energy_centroid"], depth=depth, g=g)
    return comps, spectrum, 5 * TWO_PI / spectrum.peak_frequency, spectrum.peak_frequency


def _particulars(sc):
    """The [wind], [current] and [mooring] sections of the particulars file, checked with the
    scenario's keys (a typo is an error naming the file)."""
    from ..particulars import load_particulars
    path = sc["vessel"]["particulars"]
    if not path:
        return {}
    data = load_particulars(path)
    out = {}
    for section in ("wind", "current", "mooring"):
        given = data.get(section) or {}
        if not given:
            continue
        resolved = scn.validate({section: given}, data.get("_origin", str(path)))[section]
        names = {k[:-4] if k.endswith("_deg") else k for k in given}
        if "direction_from" in names:
            names.add("direction")
        out[section] = {k: resolved[k] for k in names if k in resolved}
    return out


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


def _first_body(load, n):
    """Wrap a 6-DOF load f(k, eta6, nu6) as an n-vector on the first body (``f.load``: the load
    object, which the RK4 stage evaluates compiled, :mod:`.stage_loads`)."""
    def f(k, eta, nu, nu_r):
        out = np.zeros(n)
        out[:6] = load(k, eta[:6], nu[:6])
        return out
    f.load = load
    return f


def _timing(sim, h):
    """(h, n_steps, output_every, notes) from the [simulation] section and the step h (s)."""
    notes = []
    n_steps = int(round(sim["duration"] / h))
    if abs(n_steps * h - sim["duration"]) > 1e-9 * sim["duration"]:
        notes.append(f"duration rounded to a whole number of steps: {n_steps * h:.6g} s")
    out_dt = h if sim["output_interval"] == "auto" else float(sim["output_interval"])
    output_every = max(1, int(round(out_dt / h)))
    if abs(output_every * h - out_dt) > 1e-9 * out_dt:
        raise Hydro2VesselError(f"output_interval {out_dt} s is not a multiple of the time step {h} s")
    return h, n_steps, output_every, notes


def _mooring_stiffness(mooring, n):
    if mooring.get("stiffness") is None:
        return None
    K = np.asarray(mooring["stiffness"], float)
    K = np.diag(K) if K.ndim == 1 else K
    if K.shape != (n, n):
        raise Hydro2VesselError(f"[mooring] stiffness must be {n} diagonal values or a {n}x{n} matrix "
                                "(N/m, N m/rad)")
    return K


def _integrator(sim):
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
    return integrator


def _state_loads(sc, parts, ds, model, h, n_steps, notes, external_load):
    """The state-dependent loads [(name, f(k, eta, nu, nu_r))], the constant body load and the
    current velocity in NED."""
    n = model.n
    feedback = []
    current = _merged("current", sc, parts)
    Vc = float(current.get("speed") or 0.0)
    current_ned = Vc * np.array([np.cos(current["direction"]), np.sin(current["direction"])])
    B, T, Lpp = _scalar(ds, "beam"), _scalar(ds, "draught"), _scalar(ds, "Lpp")
    rho = _scalar(ds, "rho", SEAWATER_DENSITY)
    if current.get("coefficients", "none") not in ("none", None) and Vc > 0:
        if sc["nonlinear_damping"]["enabled"]:
            raise Hydro2VesselError("current-load coefficients replace the nonlinear damping d_nl: use one, not both")
        AF = current.get("frontal_area") or (B * T if B and T else None)
        AL = current.get("lateral_area") or (Lpp * T if Lpp and T else None)
        L = current.get("length") or Lpp
        if None in (AF, AL, L):
            raise Hydro2VesselError("current coefficients need frontal_area, lateral_area and length (or the "
                                    "dataset's beam, draught and Lpp)")
        table = _coefficient_table(current["coefficients"], "current")
        load = CurrentLoad(table, speed=Vc, direction=current["direction"], frontal_area=AF, lateral_area=AL,
                           length=L, rho=rho)
        feedback.append(("tau_current", _first_body(load, n)))
    wind, _ = _wind(sc, parts, ds, notes, h, n_steps, sc["simulation"]["chunk"])
    if wind is not None:
        feedback.append(("tau_wind", _first_body(wind, n)))
    lines = _merged("mooring", sc, parts).get("line") or []
    if lines:
        feedback.append(("tau_moor", _first_body(MooringLines(lines), n)))
    nl = sc["nonlinear_damping"]
    if nl["enabled"]:
        if None in (B, T, Lpp):
            raise Hydro2VesselError("nonlinear damping needs the dataset's Lpp, beam and draught")
        d = NonlinearDamping(rho=rho, length=Lpp, draught=T, beam=B, x_o=float(model.reference_points[0, 0]),
                             surge_area=nl["surge_area"], surge_coefficient=nl["surge_coefficient"],
                             crossflow_coefficient=None if nl["crossflow_coefficient"] == "hoerner"
                             else nl["crossflow_coefficient"], n_strips=nl["strips"])

        def d_nl(k, eta, nu, nu_r, d=d):
            out = np.zeros(n)
            out[:6] = d(nu_r[:6])
            return out
        d_nl.load = d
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
    return feedback, constant, current_ned


def _initial_state(sim, model, kinematics, psi0, origin, U):
    """(x0, equilibrium NED poses): x0 = [eta (linear displacement or NED pose), nu, x_r = 0]."""
    n = model.n
    disp = np.zeros(n) if sim["initial_displacement"] is None else np.asarray(sim["initial_displacement"], float)
    vel = np.zeros(n) if sim["initial_velocity"] is None else np.asarray(sim["initial_velocity"], float)
    if disp.size != n or vel.size != n:
        raise Hydro2VesselError(f"initial_displacement and initial_velocity need {n} values")
    equilibrium, eta0 = np.zeros(n), disp
    poses = np.zeros(n)
    for b in range(n // 6):
        o = body_origin(model, b, psi0, origin)
        equilibrium[6 * b:6 * b + 6] = linear_pose(np.zeros(6), psi0, o)
        poses[6 * b:6 * b + 6] = linear_pose(disp[6 * b:6 * b + 6], psi0, o)
    if kinematics == "nonlinear":
        eta0 = poses
        vel = vel.copy()
        vel[0::6] += U  # nonlinear kinematics: nu is the total velocity
    return np.concatenate([eta0, vel, np.zeros(model.n_memory)]), equilibrium


def build_setup(sc, text, ds, *, controller=None, external_load=None) -> Setup:
    """Resolve a validated scenario against a vessel dataset."""
    sim, waves_sc = sc["simulation"], sc["waves"]
    notes: list = []
    speed_index = sc["vessel"]["forward_speed_index"]
    depth, g = dispersion_parameters(ds)
    components, spectrum, T_ramp_auto, omega_peak = _sea_state(sc, depth, g)
    psi0 = float(sim["heading"])
    w_lin = sc["vessel"]["linearisation_frequency"]
    w_lin = (omega_peak if omega_peak else None) if w_lin == "auto" else float(w_lin)
    parts = _particulars(sc)
    vessel = sc["vessel"]
    model = CumminsModel.from_dataset(
        ds, speed_index, viscous_defaults=vessel["viscous_defaults"], roll_damping_ratio=vessel["roll_damping_ratio"],
        symmetrise_restoring=vessel["symmetrise_restoring"], symmetrise_added_mass=vessel["symmetrise_added_mass"],
        linearisation_frequency=w_lin, heading=np.mod(waves_sc["direction"] - psi0, TWO_PI),
        include_additional=vessel["include_additional"],
        mooring_stiffness=_mooring_stiffness(_merged("mooring", sc, parts), ds.sizes["influenced_dof"]))
    notes += model.notes
    # the state matrix's eigenvalues and the vessel's natural modes, for the checks, the step
    # guidance and the batch's transient allowance
    eigenvalues, modes = model.eigenvalues(), model.restoring_modes()
    check_stable(eigenvalues)
    check_resolution(modes, components, notes)
    U = model.forward_speed
    kinematics = sim["kinematics"]
    integrator = _integrator(sim)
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
    # the step rules: for RK4 the vessel's own modes (the memory is integrated exponentially) and the
    # frequencies of its first-order response; for the exact method the wave elevation's
    if integrator == "rk4":
        rule_eigenvalues, rule_frequency = model.vessel_eigenvalues(), wl.response_frequency(model)
    else:
        rule_eigenvalues, rule_frequency = eigenvalues, wl.omega_max_encounter
    natural = [w for _, w, _ in modes]
    h = sim["time_step"]
    if h == scn.AUTO:
        guidance = step_guidance(1.0, eigenvalues=rule_eigenvalues, omega_max_encounter=rule_frequency,
                                 method=integrator, verification=sim["verification"], natural_frequencies=natural)
        out_dt = None if sim["output_interval"] == scn.AUTO else float(sim["output_interval"])
        h = default_time_step(guidance, out_dt)
        notes.append(f"time step {h:.4g} s (auto: {guidance['binding'] or 'default'} rule)")
    h, n_steps, output_every, timing_notes = _timing(sim, float(h))
    notes += timing_notes
    components.check_duration(n_steps * h, waves_sc["allow_repetition"])
    if waves_sc["rao_frequency"] == "wave" and U > 0 and components.size:
        notes.append("zero-speed-style interpolation at the wave frequency with U > 0: valid for small Froude "
                     "numbers (option rao_frequency = 'encounter' for comparison)")
    feedback, constant, current_ned = _state_loads(sc, parts, ds, model, h, n_steps, notes, external_load)
    ctrl = as_controller(controller, model.n) if controller is not None else \
        _dp_controller(sc, model, components, notes)
    x0, equilibrium = _initial_state(sim, model, kinematics, psi0, origin, U)
    propulsion = _propulsion(model, feedback, U, kinematics, sim, equilibrium, notes)
    digest = hashlib.sha256(b"".join(np.ascontiguousarray(m).tobytes()
                                     for m in (model.memory_A, model.memory_B, model.memory_C))).hexdigest()
    setup = Setup(scenario=sc, scenario_text=text, ds=ds, model=model, components=components, spectrum=spectrum,
                  waves=wl, h=h, n_steps=n_steps, output_every=output_every, integrator=integrator,
                  kinematics=kinematics, psi0=psi0, origin=origin, speed=U, current_ned=current_ned, feedback=feedback,
                  controller=ctrl, constant_load=constant, T_ramp=T_ramp, memory_input=sim["memory_input"], x0=x0,
                  notes=notes, memory_hash=digest, equilibrium=equilibrium, restoring_modes=modes, water_depth=depth,
                  g=g, propulsion=propulsion)
    setup.guidance = step_guidance(h, eigenvalues=rule_eigenvalues, omega_max_encounter=rule_frequency,
                                   method=integrator, verification=sim["verification"], natural_frequencies=natural)
    if not setup.guidance["ok"]:
        rule = setup.guidance["rules"][setup.guidance["binding"]]
        warnings.warn(f"time step {h} s exceeds the step guidance ({rule['rule']}: h <= {rule['limit']:.4g} s)",
                      stacklevel=3)
    return setup


def _propulsion(model, feedback, U, kinematics, sim, equilibrium, notes) -> np.ndarray:
    """The constant body load of a straight course at speed U in nonlinear kinematics: minus the
    loads the model applies at the steady state nu = nu_r = U e1 in calm water, i.e. the thrust
    B_lin U e1 (+ the nonlinear resistance -d_nl(U e1)) and any steady coupling moment of B_lin.
    With it, the nonlinear model is the linear model's perturbation about U (simulation.md §2.3).
    Wind and current loads are not balanced: they may change the speed, as at sea."""
    n = model.n
    if kinematics != "nonlinear" or not U:
        return np.zeros(n)
    steady = np.zeros(n)
    steady[0::6] = U
    force = model.damping @ steady
    parts = [f"B_lin U e1 (surge {force[0]:.4g} N)"]
    for name, f in feedback:
        if name == "tau_nonlinear_damping":
            resistance = -f(0, equilibrium, steady, steady)
            force = force + resistance
            parts.append(f"-d_nl(U e1) (surge {resistance[0]:.4g} N)")
    notes.append(f"straight course at {U:g} m/s: propulsion force {force[0]:.6g} N balancing " + " + ".join(parts)
                 + "; memory and damping act on the seakeeping velocity nu_r - U e1 + U L xi, with the frame "
                 "terms U (M_RB + A_inf) L nu (unified model)")
    if sim["added_mass_coriolis"]:
        message = ("added_mass_coriolis at forward speed: the Munk terms of C_A(nu_r) with A_inf repeat speed terms "
                   "the forward-speed data already carry (B_inf(U), E_U, A(omega, U)); they are counted twice")
        notes.append(message)
        warnings.warn(message, stacklevel=4)
    return force


def check_resolution(modes: list, components: WaveComponents, notes: list) -> None:
    """Warn when a lightly damped natural mode of the vessel (``modes`` of
    :meth:`CumminsModel.restoring_modes`) falls between too sparse wave frequencies: the variance needs d_omega <= zeta omega_n there
    (simulation.md §3.3)."""
    if components.size < 2 or components.attrs.get("frequency_method") in ("regular", "none"):
        return
    w = np.unique(components.omega)
    for _, wn, zeta in modes:
        if zeta <= 0 or zeta >= 0.2 or not w[0] < wn < w[-1]:
            continue
        if components.attrs.get("frequency_method") == "equal-energy":
            i = int(np.clip(np.searchsorted(w, wn), 1, w.size - 1))
            spacing = w[i] - w[i - 1]  # local bin width
        else:
            lo, hi = components.attrs["omega_range"]
            spacing = (hi - lo) / components.attrs["n_frequencies"]
        if spacing > zeta * wn:
            message = (f"a resonance of the model at {wn:.3f} rad/s (damping ratio {zeta:.3f}) is under-resolved: "
                       f"component spacing {spacing:.4f} rad/s > zeta omega_n = {zeta * wn:.4f} rad/s; use more "
                       "frequencies")
            notes.append(message)
            warnings.warn(message, stacklevel=4)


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
