"""The RK4 path (simulation.md §7.1, issue 18): exponential integration of the fluid memory, the
compiled and plain kernels, the step rules and the default step, against independent references
(the previous full-state RK4 loop of ``reference_rk4``, the exact discretisation of the linear
model, direct interpolation of the force tables, the phi-function series)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import scipy.linalg

import reference_rk4
from hydro2vessel.simulation import rk4, runner
from hydro2vessel.simulation.setup import build_setup
from hydro2vessel.simulation import scenario as scn
from hydro2vessel.simulation.integrate import memory_propagators, rk4_accuracy_limit
from hydro2vessel.simulation.loads import ramp
from simhelpers import fitted_tanker

TWO_PI = 2 * np.pi
pytestmark = pytest.mark.filterwarnings("ignore:a resonance of the model")


def setup_of(sim=None, waves=None, **sections):
    sc = {"simulation": {"kinematics": "nonlinear", "seed": 3, **(sim or {})},
          "waves": {"spectrum": "jonswap", "Hs": 3.0, "Tp": 10.0, "direction_deg": 150.0, "n_frequencies": 60,
                    "drift": "newman", **(waves or {})}, **sections}
    return build_setup(scn.validate(sc), "", fitted_tanker())


def motions(setup, plain=False):
    return rk4.run(setup, plain=plain)["motion"]


def relative_difference(a, b):
    """max |a - b| per DOF over max |b| per DOF (the displacement part, n DOFs)."""
    n = a.shape[1] // 2
    scale = np.abs(b[:, :n]).max(axis=0)
    return np.abs(a[:, :n] - b[:, :n]).max(axis=0) / np.where(scale > 0, scale, 1.0)


# ---------------------------------------------------------------------------------------------
# the memory's exponential integration
# ---------------------------------------------------------------------------------------------
def test_memory_propagators_are_the_phi_functions():
    rng = np.random.default_rng(4)
    A = rng.normal(size=(6, 6)) - 4 * np.eye(6)
    B = rng.normal(size=(6, 2))
    h = 0.4
    Phi, p1, p2, p3 = memory_propagators(A, B, h)
    M = A * h
    series = [sum(np.linalg.matrix_power(M, k) / math.factorial(k + j) for k in range(40)) for j in (1, 2, 3)]
    np.testing.assert_allclose(Phi, scipy.linalg.expm(M), atol=1e-14)
    for p, phi in zip((p1, p2, p3), series):
        np.testing.assert_allclose(p, h * phi @ B, atol=1e-14)


def test_memory_step_is_exact_for_quadratic_inputs_and_fast_poles():
    """x_r' = A_r x_r + B_r delta(t) over one step with delta quadratic in t: the ETDRK4 update
    equals the exact solution (an augmented matrix exponential) whatever the poles, here up to
    |lambda| h = 50, where classical RK4 is unstable."""
    rng = np.random.default_rng(5)
    n = 6
    lam = -np.array([0.1, 1.0, 10.0, 50.0, 200.0])
    A = np.diag(lam) + np.diag(rng.normal(size=4) * 0.1, 1)
    B = rng.normal(size=(5, n))
    C = rng.normal(size=(n, 5))

    class Model:
        pass

    model = Model()
    model.n, model.n_memory, model.memory_A, model.memory_B, model.memory_C = n, 5, A, B, C
    h = 0.25
    Phi, Wm, Mo, Md = rk4.memory_data(model, h)
    c0, c1, c2 = rng.normal(size=(3, n))
    delta = lambda t: c0 + c1 * t + c2 * t**2  # noqa: E731
    x0 = rng.normal(size=5)
    fast = Phi @ x0 + Wm[0] @ delta(0) + Wm[1] @ (2 * delta(h / 2)) + Wm[2] @ delta(h)
    # exact: [x; u0; u1; u2]' with u the polynomial's coefficients driving x through t^k
    Z = np.zeros((5 + 3, 5 + 3))
    Z[:5, :5] = A
    Z[:5, 5] = B @ c0
    Z[:5, 6] = B @ c1
    Z[:5, 7] = B @ c2
    Z[6, 5] = 1.0       # states 5, 6, 7 = 1, t, t^2: (t)' = 1, (t^2)' = 2 t
    Z[7, 6] = 2.0
    z = scipy.linalg.expm(Z * h) @ np.concatenate([x0, [1.0, 0.0, 0.0]])
    np.testing.assert_allclose(fast, z[:5], rtol=1e-11, atol=1e-12 * np.abs(z[:5]).max())
    # the stage outputs C_r x_r of the exponential-Euler predictions
    y = Mo @ x0
    np.testing.assert_allclose(y[:n], C @ x0)
    np.testing.assert_allclose(y[n:2 * n] + Md[0] @ delta(0),
                               C @ (scipy.linalg.expm(A * h / 2) @ x0 + np.linalg.solve(A, (scipy.linalg.expm(A * h / 2)
                                                                                          - np.eye(5)) @ B @ delta(0))),
                               rtol=1e-10)


# ---------------------------------------------------------------------------------------------
# compiled and plain kernels, and the previous loop
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("case", ["short-crested", "motion-rao", "dp-wind"])
def test_compiled_and_plain_kernels_agree(case):
    """The same run with the numba kernels (when installed) and the plain numpy ones: 9 wave
    directions with Newman drift, current, Coriolis and Munk terms; motion-RAO mode with mean
    drift; a DP controller with wind (both compiled in the stage)."""
    if case == "short-crested":
        setup = setup_of({"duration": 40.0, "coriolis": True, "added_mass_coriolis": True},
                         {"spreading": "cos2s", "n_directions": 9, "n_frequencies": 20},
                         current={"speed": 0.5, "direction_deg": 60.0})
    elif case == "motion-rao":
        setup = setup_of({"duration": 40.0, "load_mode": "motion-rao"}, {"drift": "mean"})
    else:
        setup = setup_of({"duration": 40.0}, {"n_frequencies": 20},
                         controller={"type": "dp", "setpoint": [5.0, 0.0, 0.1]},
                         wind={"speed": 15.0, "direction_deg": 30.0, "frontal_area": 1000.0, "lateral_area": 4000.0})
    fast, plain = rk4.run(setup), rk4.run(setup, plain=True)
    np.testing.assert_allclose(fast["motion"], plain["motion"], rtol=0, atol=1e-9 * np.abs(plain["motion"]).max())
    for name, value in plain["exogenous"].items():
        np.testing.assert_allclose(fast["exogenous"][name], value, rtol=0, atol=1e-9 * max(np.abs(value).max(), 1e-30))
    assert np.abs(plain["exogenous"]["tau_drift"]).max() > 0


def test_rk4_equals_the_previous_full_state_loop_at_the_default_step():
    """Issue 18: the new path (memory by ETDRK4, tables per direction group, series phase moves)
    against the previous loop (memory inside classical RK4, DirectionalTable per component, direct
    phases) at the default step: max |eta| difference <= 1e-4 of max |eta| in every DOF."""
    setup = setup_of({"duration": 300.0, "output_interval": 1.0})
    assert setup.h >= 0.2  # the default step of the tanker (the waves rule binds): 4 times 0.05 s
    new, old = motions(setup), reference_rk4.run(setup)
    diff = relative_difference(new, np.concatenate([old["eta"], old["nu"]], axis=1))
    assert diff.max() <= 1e-4, diff
    assert diff.max() > 1e-9  # the two schemes do differ (the memory is integrated differently)


def test_rk4_equals_the_previous_loop_at_forward_speed():
    """The straight course at 5 m/s (unified model: memory and damping on nu_r - U e1 + U L xi, the
    frame terms, the propulsion) in bow-quartering seas, against the previous loop."""
    import speedhelpers

    ds = speedhelpers.exact_speed_dataset()
    sc = scn.validate({"vessel": {"forward_speed_index": 1},
                       "simulation": {"kinematics": "nonlinear", "duration": 120.0, "output_interval": 1.0},
                       "waves": {"spectrum": "jonswap", "Hs": 2.0, "Tp": 8.0, "direction_deg": 150.0,
                                 "n_frequencies": 40, "drift": "none"}})
    setup = build_setup(sc, "", ds)
    assert setup.speed == pytest.approx(5.0)
    new, old = motions(setup), reference_rk4.run(setup)
    old = np.concatenate([old["eta"], old["nu"]], axis=1)
    new[:, 0] -= setup.speed * setup.h * setup.output_every * np.arange(new.shape[0])  # surge about the course
    old[:, 0] -= setup.speed * setup.h * setup.output_every * np.arange(old.shape[0])
    assert relative_difference(new, old).max() <= 1e-4


def test_turning_vessel_through_360_degrees():
    """A steady turn (initial yaw rate held by a yaw moment balancing the linear yaw damping)
    through 360 deg in short-crested waves: the loads cross every data heading and the 0/360 deg
    wrap; the new path equals the previous loop to 1e-4, and the recorded first-order loads equal
    the direct interpolation of the force RAOs at the recorded poses (1e-8: the phase series moves
    are bounded by 6e-9)."""
    r = TWO_PI / 300.0
    sim = {"duration": 400.0, "output_interval": 1.0, "initial_velocity": [0, 0, 0, 0, 0, r]}
    waves = {"spreading": "cos2s", "n_directions": 5, "n_frequencies": 16}
    B66 = setup_of(sim, waves).model.damping[5, 5]
    setup = setup_of(sim, waves, external_force={"tau": [0, 0, 0, 0, 0, B66 * r]})
    out = rk4.run(setup)
    psi = out["motion"][:, 5]
    assert psi[-1] - psi[0] > TWO_PI  # it turned through 360 deg
    old = reference_rk4.run(setup)
    assert relative_difference(out["motion"], np.concatenate([old["eta"], old["nu"]], axis=1)).max() <= 1e-4
    # the loads at the recorded poses, directly
    c, loads = setup.components, setup.waves
    t = np.arange(out["motion"].shape[0]) * setup.h * setup.output_every
    table = loads.force[0]
    F = np.empty_like(out["exogenous"]["tau_wave1"])
    for i, (ti, pose) in enumerate(zip(t, out["motion"][:, :6])):
        e = c.amplitude * np.exp(1j * (c.omega * ti + c.spatial_phase(pose[0], pose[1])))
        F[i] = float(ramp(ti, setup.T_ramp)) * np.real(e @ table(c.omega, np.mod(c.direction - pose[5], TWO_PI)))
    np.testing.assert_allclose(out["exogenous"]["tau_wave1"], F, rtol=0, atol=1e-8 * np.abs(F).max())


def test_held_heading_weights_err_within_their_bound():
    """update_heading_every = m keeps the heading weights for m steps: on the turning vessel the
    first-order load differs from the exact one by at most |r| m h sum_j a_j L_j, L_j the largest
    slope of component j's table between data headings (the documented bound), and by more than
    a hundredth of it (the bound is not vacuous)."""
    r, m = TWO_PI / 300.0, 8
    sim = {"duration": 320.0, "output_interval": 1.0, "initial_velocity": [0, 0, 0, 0, 0, r]}
    waves = {"n_frequencies": 30}
    exact = rk4.run(setup_of(sim, waves))
    setup = setup_of(sim, {**waves, "update_heading_every": m})
    held = rk4.run(setup)
    # the two runs follow nearly the same poses; compare the loads at the held run's poses
    c = setup.components
    per_heading = setup.waves.per_body[0]["force"][1]            # (n_c, n_h, 6)
    heading = setup.waves.force[0].heading
    gaps = np.diff(np.append(heading, heading[0] + TWO_PI))
    slope = np.abs(np.diff(np.concatenate([per_heading, per_heading[:, :1]], axis=1), axis=1)) / gaps[None, :, None]
    bound = abs(r) * m * setup.h * (c.amplitude[:, None] * slope.max(axis=1)).sum(axis=0)  # per DOF
    table = setup.waves.force[0]
    t = np.arange(held["motion"].shape[0]) * setup.h * setup.output_every
    errors = []
    for ti, pose, value in zip(t, held["motion"][:, :6], held["exogenous"]["tau_wave1"]):
        e = c.amplitude * np.exp(1j * (c.omega * ti + c.spatial_phase(pose[0], pose[1])))
        errors.append(np.abs(value - float(ramp(ti, setup.T_ramp)) * np.real(
            e @ table(c.omega, np.mod(c.direction - pose[5], TWO_PI)))))
    errors = np.max(errors, axis=0)
    bound *= np.abs(held["motion"][:, 11]).max() / r  # with the run's largest yaw rate
    assert np.all(errors <= bound * (1 + 1e-9)), (errors, bound)
    assert errors.max() > 0.01 * bound.max()
    turn = np.abs(exact["motion"][:, 5]).max()  # the same turn within 2 %
    assert np.abs(exact["motion"][:, 5] - held["motion"][:, 5]).max() < 0.02 * turn


# ---------------------------------------------------------------------------------------------
# stability and the step rules
# ---------------------------------------------------------------------------------------------
def _with_fast_memory_mode(setup, pole=100.0, static=2e5):
    """Add a memory mode K(s) = static pole / (s + pole) on heave (|lambda| h >> 2.78)."""
    model = setup.model
    nr = model.n_memory
    A = np.zeros((nr + 1, nr + 1))
    A[:nr, :nr] = model.memory_A
    A[nr, nr] = -pole
    B = np.vstack([model.memory_B, np.eye(model.n)[2] * pole])
    C = np.hstack([model.memory_C, np.eye(model.n)[:, 2:3] * static])
    model.memory_A, model.memory_B, model.memory_C = A, B, C
    setup.x0 = np.concatenate([setup.x0, [0.0]])
    return setup


def test_fast_memory_poles_do_not_limit_the_step():
    """A memory pole at -100 rad/s with h = 0.25 s (|lambda| h = 25): the RK4 path stays stable
    and equals the exact discretisation of the linear model at small amplitude (1 %), while the
    previous loop (the memory inside classical RK4) blows up (negative control)."""
    sim = {"duration": 150.0, "time_step": 0.25, "output_interval": 0.25}
    waves = {"spectrum": "regular", "omega": 0.6, "amplitude": 0.02, "direction_deg": 135.0, "drift": "none"}
    held = {"mooring": {"stiffness": [1e6, 1e6, 0, 0, 0, 1e11]}}
    nonlinear = _with_fast_memory_mode(setup_of(sim, waves, **held))
    linear = _with_fast_memory_mode(setup_of({**sim, "kinematics": "linear"}, waves, **held))
    fast = rk4.run(nonlinear)["motion"]
    exact = runner.run_exact(linear).motion
    for i in (2, 3, 4):
        scale = np.abs(exact[:, i]).max()
        assert np.abs(fast[:, i] - exact[:, i]).max() < 0.01 * scale
    with np.errstate(all="ignore"):
        old = reference_rk4.run(nonlinear)["eta"]
    assert not np.all(np.isfinite(old)) or np.abs(old[:, 2]).max() > 1e3 * np.abs(exact[:, 2]).max()


def test_default_step_is_the_largest_that_keeps_the_stated_accuracy():
    """The default RK4 step (time_step = 'auto') keeps RK4's frequency error (w h)^4/120 <= 3e-5 for
    the highest response frequency and the fastest vessel mode; on the tanker in JONSWAP seas this
    is a motion error <= 1e-4 of max |eta| against the converged run (h/8), exceeded at 1.5 times
    the rule's limit, with RK4's 4th order between."""
    base = {"duration": 300.0, "output_interval": 7.5}
    auto = setup_of(base)
    limit = min(rule["limit"] for rule in auto.guidance["rules"].values())
    assert auto.guidance["ok"] and auto.h <= limit and auto.h > 0.9 * limit
    assert auto.h == pytest.approx(7.5 / math.ceil(7.5 / limit))  # the largest whole fraction of the output
    assert auto.guidance["binding"] in ("waves", "vessel_modes")
    omega = auto.guidance["rules"][auto.guidance["binding"]]["value"] / auto.h
    assert limit * omega == pytest.approx(rk4_accuracy_limit(3e-5)) and rk4_accuracy_limit(3e-5) == pytest.approx(0.245, abs=1e-3)

    def error(h):
        return relative_difference(motions(setup_of({**base, "time_step": h})), reference)[:5].max()

    reference = motions(setup_of({**base, "time_step": auto.h / 8}))
    beyond_step = 7.5 / math.ceil(7.5 / (1.5 * limit))  # about 1.5 times the limit
    at_default, beyond = error(auto.h), error(beyond_step)
    assert at_default <= 1e-4 < beyond
    assert beyond_step > 1.3 * limit
    assert 10 < at_default / error(auto.h / 2) < 24  # 4th order: 2^4 = 16
    # verification: eps = 3e-6
    strict = setup_of({**base, "verification": True})
    assert strict.h == pytest.approx(auto.h * rk4_accuracy_limit(3e-6) / rk4_accuracy_limit(3e-5), rel=0.2)


def test_memory_poles_are_exempt_from_the_step_rules():
    setup = setup_of({"duration": 10.0})
    lam_memory = np.abs(np.linalg.eigvals(setup.model.memory_A)).max()
    lam_vessel = np.abs(setup.model.vessel_eigenvalues()).max()
    assert lam_vessel < 1.0 < lam_memory  # the tanker: vessel modes < 1 rad/s, memory poles ~2.9 rad/s
    assert setup.guidance["rules"]["stability"]["limit"] == pytest.approx(2.5 / lam_vessel)
    exact = build_setup(scn.validate({"simulation": {"duration": 10.0}}), "", fitted_tanker())
    assert exact.h == 0.05 and exact.guidance["method"] == "exact"


def test_a_heading_outside_the_data_is_a_clear_error():
    """Half the heading circle (0-180 deg, no mirroring): a vessel that turns its relative wave
    direction from 170 deg into the missing half is stopped naming the direction, compiled or
    plain (and a run that starts there is refused at setup)."""
    from hydro2vessel.errors import Hydro2VesselError

    half = fitted_tanker().sel(wave_direction=slice(0.0, np.pi + 1e-9))
    sc = {"simulation": {"kinematics": "nonlinear", "duration": 30.0, "heading_deg": 10.0,
                         "initial_velocity": [0, 0, 0, 0, 0, -0.02]},
          "waves": {"spectrum": "regular", "omega": 0.5, "direction_deg": 180.0, "drift": "none"}}
    setup = build_setup(scn.validate(sc), "", half)
    for plain in (False, True):
        with pytest.raises(Hydro2VesselError, match=r"relative wave direction 18\d\.\d deg lies outside"):
            rk4.run(setup, plain=plain)
    sc["simulation"]["heading_deg"] = -60.0
    with pytest.raises(Hydro2VesselError, match="relative wave direction 240.0 deg lies outside"):
        build_setup(scn.validate(sc), "", half)


# ---------------------------------------------------------------------------------------------
# the compiled stage loads (issue 18: DP and manoeuvring runs)
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("case", ["setpoints-saturation-feedforward", "motion-rao-ned-force"])
def test_compiled_dp_controller_equals_the_python_controller(case):
    """The DP controller inside the compiled stage (:mod:`.stage_loads`) against
    :class:`DPController` through the Python hook (the reference): motions, control load and
    reference at 1e-10 relative. First a setpoint step of heading across +-180 deg with saturation
    (which binds: anti-windup), feed-forward and the wave filter; then the motion-RAO measurement
    with a Python-level load (a force fixed in NED) beside the compiled controller. Negative control: a gain
    changed in the compiled arrays moves the motions by far more than the tolerance."""
    from hydro2vessel.simulation import stage_loads

    if case.startswith("setpoints"):
        setup = setup_of({"duration": 80.0, "output_interval": 1.0, "heading_deg": 170.0}, {"n_frequencies": 20},
                         controller={"type": "dp", "setpoint": [5.0, 2.0, np.radians(170.0)],
                                     "setpoints": [[30.0, 0.0, 0.0, np.radians(-170.0)]],
                                     "saturation": [2e5, 2e5, 2e7], "feedforward": True})
    else:
        setup = setup_of({"duration": 40.0, "output_interval": 1.0, "load_mode": "motion-rao"},
                         {"n_frequencies": 20, "drift": "mean"}, controller={"type": "dp", "setpoint": [5.0, 0.0, 0.1]},
                         external_force={"tau": [2e5, 1e5, 0, 0, 0, 0], "frame": "ned"})
    assert stage_loads.compiles(setup.controller)
    fast, reference = rk4.run(setup), rk4.run(setup, python_loads=True)
    assert np.abs(relative_difference(fast["motion"], reference["motion"])).max() <= 1e-10
    tau, tau_ref = fast["feedback"]["tau_control"], reference["feedback"]["tau_control"]
    np.testing.assert_allclose(tau, tau_ref, rtol=0, atol=1e-10 * np.abs(tau_ref).max())
    np.testing.assert_allclose(np.stack([r["reference"] for r in fast["reference"]]),
                               np.stack([r["reference"] for r in reference["reference"]]), rtol=0, atol=1e-10)
    if case.startswith("setpoints"):
        assert np.isclose(np.abs(tau_ref[:, 5]).max(), 2e7)  # the yaw moment saturates
        plain = rk4.run(setup, plain=True)  # the plain numpy kernels, the same law
        assert np.abs(relative_difference(plain["motion"], reference["motion"])).max() <= 1e-10
    else:
        assert np.abs(fast["exogenous"]["eta_wf"]).max() > 0 and np.abs(fast["feedback"]["tau_ext"]).max() > 0
    setup.controller.Kp = setup.controller.Kp * 1.01  # negative control
    assert np.abs(relative_difference(rk4.run(setup)["motion"], reference["motion"])).max() > 1e-6


def _line(x, y, distances=(900.0, 1000.0, 1200.0)):
    return {"fairlead": [x, y, -5.0], "anchor": [x + 900.0 * np.sign(x), y + 700.0 * np.sign(y)],
            "distance": list(distances), "tension": [1e5, 4e5, 2e6]}


@pytest.mark.parametrize("case", ["current-coefficients-gusts-lines-dp", "crossflow-current-wind-line"])
def test_compiled_environmental_loads_equal_the_python_loads(case):
    """Current and wind loads from coefficient tables (NPD gusts as the sampled series), two
    quasi-static mooring lines and the DP controller; then the nonlinear damping (cross-flow
    strips, surge resistance) with a current and wind on a moving, yawing vessel and a line whose
    characteristic is left (extrapolated, warned once): compiled in the stage
    (:mod:`.stage_loads`) against the objects of :mod:`.environment` through the Python hook —
    motions and every recorded load at 1e-10 relative, and the same warning."""
    wind = {"speed": 15.0, "direction_deg": 30.0, "frontal_area": 1000.0, "lateral_area": 4000.0}
    if case.startswith("current"):
        setup = setup_of({"duration": 60.0, "output_interval": 1.0}, {"n_frequencies": 20},
                         controller={"type": "dp", "setpoint": [5.0, 2.0, 0.3]},
                         wind={**wind, "gust": "npd", "gust_components": 50},
                         current={"speed": 0.8, "direction_deg": 100.0, "coefficients": "default"},
                         mooring={"line": [_line(120.0, 20.0), _line(-120.0, -20.0)]})
    else:
        setup = setup_of({"duration": 60.0, "output_interval": 1.0, "initial_velocity": [1.0, 0.5, 0, 0, 0, 0.01]},
                         {"n_frequencies": 20}, wind={**wind, "direction_deg": 200.0},
                         current={"speed": 0.5, "direction_deg": 60.0},
                         nonlinear_damping={"enabled": True, "surge_area": 5000.0, "surge_coefficient": 0.01},
                         mooring={"line": [_line(120.0, 20.0, (900.0, 1000.0, 1130.0))]})
    runs = []
    for python_loads in (False, True):
        for _, f in setup.feedback:
            if hasattr(getattr(f, "load", None), "warned"):
                f.load.warned = False
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            runs.append((rk4.run(setup, python_loads=python_loads),
                         [str(w.message) for w in caught if "mooring line" in str(w.message)]))
    (fast, fast_warnings), (reference, reference_warnings) = runs
    assert fast_warnings == reference_warnings
    assert len(fast_warnings) == (0 if case.startswith("current") else 1)
    assert relative_difference(fast["motion"], reference["motion"]).max() <= 1e-10
    assert sorted(fast["feedback"]) == sorted(reference["feedback"]) == sorted(
        [name for name, _ in setup.feedback] + (["tau_control"] if setup.controller else []))
    for name, value in reference["feedback"].items():
        assert np.abs(value).max() > 0, name
        np.testing.assert_allclose(fast["feedback"][name], value, rtol=0, atol=1e-10 * np.abs(value).max(), err_msg=name)
