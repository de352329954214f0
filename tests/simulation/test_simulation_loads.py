"""Loads, model options and integrators of the simulator (simulation.md §2, §5, §7, §9.6)."""

from __future__ import annotations

import numpy as np
import pytest

from hydro2vessel.errors import Hydro2VesselError
from hydro2vessel.simulation import environment, simulate
from hydro2vessel.simulation.loads import DirectionalTable
from hydro2vessel.simulation.verification import harmonic_fit
from simhelpers import fitted_tanker

TWO_PI = 2 * np.pi


def tanker_table(name="excitation_force", **kw):
    ds = fitted_tanker()
    values = ds[name].isel(forward_speed=0).transpose("omega", "wave_direction", "influenced_dof").values
    return ds, DirectionalTable(ds["omega"].values, ds["wave_direction"].values, values, **kw)


def test_rao_interpolation_rules():
    ds, table = tanker_table(low=-ds_heave_column(), high="taper")
    w, beta = ds["omega"].values, ds["wave_direction"].values
    F = ds["excitation_force"].isel(forward_speed=0).transpose("omega", "wave_direction", "influenced_dof").values
    # exact at the data points; Re and Im linear between them (never amplitude and phase)
    np.testing.assert_allclose(table(w[[3, 20]], beta[[5, 18]]), F[[3, 20], [5, 18]], rtol=1e-12)
    mid_w = 0.5 * (w[10] + w[11])
    np.testing.assert_allclose(table([mid_w], [beta[9]])[0], 0.5 * (F[10, 9] + F[11, 9]), rtol=1e-12)
    # periodic in heading: between 350 deg and 0 deg
    np.testing.assert_allclose(table([w[15]], [np.radians(355.0)])[0], 0.5 * (F[15, 35] + F[15, 0]), rtol=1e-12)
    np.testing.assert_allclose(table([w[15]], [np.radians(-5.0)])[0], table([w[15]], [np.radians(355.0)])[0])
    # below the band: linear blend to the long-wave limit F(0) = -C[:, heave]
    C = ds["hydrostatic_stiffness"].values
    np.testing.assert_allclose(table([1e-9], [np.pi])[0], -C[:, 2], atol=1e-6 * np.abs(C).max())
    half = table([0.5 * w[0]], [np.pi])[0]
    np.testing.assert_allclose(half, 0.5 * (-C[:, 2] + F[0, 18]), rtol=1e-9, atol=1e-9 * abs(C[2, 2]))
    # above the band: linear taper to zero at 1.5 omega_max, nothing beyond
    np.testing.assert_allclose(table([1.25 * w[-1]], [np.pi])[0], 0.5 * F[-1, 18], rtol=1e-12)
    assert np.all(table([1.6 * w[-1]], [np.pi])[0] == 0)


def ds_heave_column():
    return fitted_tanker()["hydrostatic_stiffness"].values[:, 2] + 0j


def test_half_circle_data_are_refused_outside_their_headings():
    ds = fitted_tanker()
    half = ds.isel(wave_direction=slice(0, 19))  # 0 ... 180 deg only
    F = half["excitation_force"].isel(forward_speed=0).transpose("omega", "wave_direction", "influenced_dof").values
    table = DirectionalTable(half["omega"].values, half["wave_direction"].values, F)
    table([0.5], [np.radians(95.0)])
    with pytest.raises(Hydro2VesselError, match="outside the dataset's headings"):
        table([0.5], [np.radians(270.0)])


def regular(omega, beta, duration, **extra):
    sim = {"duration": duration, "time_step": 0.05, "output_interval": 0.05}
    sim.update(extra.pop("simulation", {}))
    sc = {"waves": {"spectrum": "regular", "omega": omega, "direction": beta, "amplitude": 2.0,
                    **extra.pop("waves", {})}, "simulation": sim, **extra}
    return simulate(sc, vessel=fitted_tanker())


def test_mean_drift_in_a_regular_wave_is_a_squared_times_D():
    ds, table = tanker_table("mean_drift_force", low=np.zeros(6), high="hold")
    omega, beta = float(ds["omega"].values[25]), float(ds["wave_direction"].values[14])
    run = regular(omega, beta, 300.0, waves={"drift": "mean"})
    D = ds["mean_drift_force"].isel(forward_speed=0, omega=25, wave_direction=14).values
    np.testing.assert_allclose(run["tau_drift"].values[-1], 4.0 * D, rtol=1e-12)
    assert abs(run["tau_drift"].values[0]).max() == 0  # ramped in with r(t)^2


def test_newman_drift_averages_to_the_mean_drift():
    sea = {"spectrum": "jonswap", "Hs": 4.0, "Tp": 9.0, "direction": 2.6, "n_frequencies": 250}
    base = {"simulation": {"duration": 3000.0, "time_step": 0.1, "output_interval": 0.1, "ramp_time": 1e-9},
            "mooring": {"stiffness": [1e6, 1e6, 0, 0, 0, 1e10]}, "vessel": MOORED}
    mean = simulate({"waves": {**sea, "drift": "mean"}, **base}, vessel=fitted_tanker())
    newman = simulate({"waves": {**sea, "drift": "newman"}, **base}, vessel=fitted_tanker())
    target = mean["tau_drift"].values[-1]
    average = newman["tau_drift"].values.mean(axis=0)
    for i in (0, 1, 5):  # surge, sway, yaw
        assert average[i] == pytest.approx(target[i], rel=0.05)
    assert newman["tau_drift"].values[:, 0].std() > 0.2 * abs(target[0])  # it varies slowly, as it should


# The temporary MSS memory model is slightly non-passive in sway and yaw below ~0.2 rad/s; on soft
# springs those modes would grow (the simulator warns). MSS-like viscous damping (an explicit
# option) removes that, as it would in practice.
MOORED = {"viscous_defaults": True}


def test_constant_force_on_a_spring_gives_the_static_offset():
    """simulation.md §9.6: a constant load on restoring DOFs (heave, roll, pitch and a soft linear
    mooring in surge, sway, yaw) settles at C^-1 F."""
    ds = fitted_tanker()
    K = np.array([2e5, 3e5, 0, 0, 0, 4e9])
    tau = np.array([1e5, -5e4, 2e6, 3e7, -1e8, 2e7])
    run = simulate({"external_force": {"tau": tau.tolist()}, "mooring": {"stiffness": K.tolist()}, "vessel": MOORED,
                    "simulation": {"duration": 4000.0, "time_step": 0.5, "output_interval": 10.0}}, vessel=ds)
    C = ds["hydrostatic_stiffness"].values + np.diag(K)
    np.testing.assert_allclose(run["eta"].values[-1], np.linalg.solve(C, tau), rtol=2e-3, atol=1e-9)
    assert np.abs(run["tau_memory"].values[-1]).max() < 1e-3 * np.abs(run["tau_memory"].values).max()
    np.testing.assert_allclose(run["tau_moor"].values[-1], -K * run["eta"].values[-1])


def test_current_acts_through_the_relative_velocity_and_memory_forgets_it():
    """A vessel held by springs in a current: the steady load is B_lin nu_c (surge external damping
    of the tanker), the memory force decays to zero (K(0) = 0, P2 in the time domain)."""
    ds = fitted_tanker()
    K = [2e5, 2e5, 0, 0, 0, 1e9]
    run = simulate({"current": {"speed": 1.0, "direction": 0.0}, "mooring": {"stiffness": K}, "vessel": MOORED,
                    "simulation": {"duration": 4000.0, "time_step": 0.5, "output_interval": 5.0}}, vessel=ds)
    B11 = ds["external_damping"].values[0, 0] + run_damping(run)[0, 0]
    assert run["eta"].values[-1, 0] == pytest.approx(B11 * 1.0 / K[0], rel=1e-3)
    mu = run["tau_memory"].values[:, 0]
    assert np.abs(mu).max() > 1e3 and abs(mu[-1]) < 1e-6 * np.abs(mu).max()


def run_damping(run):
    """The viscous damping the run added (MSS-like defaults), from its notes: recomputed."""
    from hydro2vessel.simulation.model import CumminsModel
    plain = CumminsModel.from_dataset(fitted_tanker())
    moored = CumminsModel.from_dataset(fitted_tanker(), viscous_defaults=True)
    return moored.damping - plain.damping


def test_quasi_static_mooring_line_acts_like_its_characteristic():
    ds = fitted_tanker()
    k = 4e5  # N/m: linear characteristic of one line ahead of the vessel, pretension 1e6 N
    line = {"fairlead": [120.0, 0.0, 0.0], "anchor": [1120.0, 0.0], "distance": [900.0, 1100.0],
            "tension": [1e6 - 100 * k, 1e6 + 100 * k]}
    run = simulate({"mooring": {"line": [line], "stiffness": [0, 3e5, 0, 0, 0, 1e9]}, "vessel": MOORED,
                    "simulation": {"duration": 3000.0, "time_step": 0.5, "output_interval": 5.0}}, vessel=ds)
    # pretension pulls the vessel forward until the line force balances: 1e6 - k (1000 - d) = 0 at x = 2.5 m
    x = run["eta"].values[-1, 0]
    assert x == pytest.approx(1e6 / k, rel=2e-3)
    assert abs(run["tau_moor"].values[-1, 0]) < 1e-3 * 1e6


def test_wind_default_coefficients_and_signs():
    table = environment.default_wind_coefficients()
    angles = np.radians(np.arange(0, 181, 10.0))
    expected = environment.blendermann_coefficients(angles, "offshore supply vessel", 0.30, 0.0, 1.0)
    for key in ("CX", "CY", "CK", "CN"):
        np.testing.assert_allclose(table(angles)[key], expected[key], atol=1e-6)
    # head wind pushes aft; wind from starboard pushes to port and heels to port; symmetry
    assert table(0.0)["CX"] < 0 and table(np.pi)["CX"] > 0
    assert table(np.pi / 2)["CY"] < 0 and table(np.pi / 2)["CK"] < 0
    assert table(-np.pi / 3)["CY"] == pytest.approx(-table(np.pi / 3)["CY"])
    # relative angle: a ship heading north in wind blowing towards the west (from the east: starboard)
    V, gamma = environment.relative_flow(10.0, 1.5 * np.pi, 0.0, 0.0, 0.0)
    assert V == pytest.approx(10.0) and gamma == pytest.approx(np.pi / 2)


def test_wind_load_in_a_run_and_missing_areas_are_an_error():
    ds = fitted_tanker()
    sc = {"wind": {"speed": 20.0, "direction_deg": 270.0, "frontal_area": 1000.0, "lateral_area": 4000.0},
          "mooring": {"stiffness": [1e6, 1e6, 0, 0, 0, 1e10]}, "vessel": MOORED,
          "simulation": {"duration": 100.0, "time_step": 0.5}}
    run = simulate(sc, vessel=ds)
    q = 0.5 * 1.225 * 20.0**2
    np.testing.assert_allclose(run["tau_wind"].values[0, 1], q * 4000.0 * -0.9, rtol=1e-3)  # from starboard
    gusty = simulate({**sc, "wind": {**sc["wind"], "gust": "npd"}}, vessel=ds)
    assert gusty["tau_wind"].values[:, 1].std() > 0.05 * abs(run["tau_wind"].values[0, 1])
    with pytest.raises(Hydro2VesselError, match="frontal_area"):
        simulate({"wind": {"speed": 10.0}}, vessel=ds)


def test_npd_spectrum_variance_matches_dnv():
    # DNV-RP-C205: the NPD spectrum's variance; turbulence intensity ~ 0.06-0.12 at 10-20 m/s, 10 m
    w = np.linspace(1e-4, 20, 400001)
    for U in (10.0, 20.0):
        sigma = np.sqrt(np.trapezoid(environment.npd_gust_spectrum(w, U), w))
        assert 0.05 < sigma / U < 0.15


def test_nonlinear_damping_opposes_the_cross_flow():
    d = environment.NonlinearDamping(rho=1025.0, length=246.0, draught=10.0, beam=46.0)
    assert d.Cd == pytest.approx(0.63, abs=0.01)  # Hoerner at B/(2T) = 2.3
    tau = d(np.array([0.0, 1.0, 0, 0, 0, 0.0]))
    assert tau[1] == pytest.approx(-0.5 * 1025 * 10.0 * d.Cd * 246.0, rel=1e-9) and abs(tau[5]) < 1e-6 * abs(tau[1])
    assert d(np.array([0.0, 0.0, 0, 0, 0, 0.01]))[5] < 0


def test_motion_rao_mode_superposes_the_dataset_rao():
    ds = fitted_tanker()
    omega, beta = 0.5, np.radians(140.0)  # a data heading; omega between data frequencies
    run = regular(omega, beta, 200.0, simulation={"load_mode": "motion-rao"})
    assert any("dataset motion RAOs" in note for note in eval(run.attrs["notes"]))
    t = run["time"].values
    keep = t > t[-1] - 10 * TWO_PI / omega
    xi = ds["motion_rao"].isel(forward_speed=0).interp(omega=omega).sel(wave_direction=beta, method="nearest").values
    for i in (2, 3, 4):
        z = harmonic_fit(t[keep], run["eta_wf"].values[keep, i], omega, trend=False) / 2.0  # a = 2 m
        assert z == pytest.approx(xi[i], rel=1e-6)
    assert np.abs(run["tau_wave1"].values).max() == 0  # no first-order force in this mode


def test_forward_speed_gives_the_encounter_frequency():
    # the zero-speed tanker used at 3 m/s, its speed terms stated as zero (B_inf(U) = E_U = 0)
    ds = fitted_tanker().assign_coords(forward_speed=[3.0])
    zero = ds["added_mass_infinite_frequency"] * 0.0
    ds = ds.assign(radiation_damping_infinite_frequency=zero, radiation_restoring=zero)
    omega, U = 0.5, 3.0
    run = simulate({"waves": {"spectrum": "regular", "omega": omega, "direction": np.pi, "drift": "none"},
                    "simulation": {"duration": 600.0, "time_step": 0.05}}, vessel=ds)
    omega_e = omega + omega**2 / 9.80665 * U
    t, heave = run["time"].values, run["eta"].values[:, 2]
    keep = t > 300
    spectrum = np.abs(np.fft.rfft(heave[keep] - heave[keep].mean()))
    freqs = TWO_PI * np.fft.rfftfreq(keep.sum(), 0.05)
    assert freqs[np.argmax(spectrum)] == pytest.approx(omega_e, abs=TWO_PI / (t[-1] - 300) * 1.01)
    assert np.ptp(run["eta"].values[keep, 0]) > 0.9 * U * 300  # the frame moves at U
    assert any("forward speed 3 m/s: B_inf(U)" in note for note in eval(run.attrs["notes"]))


def test_nonlinear_kinematics_rk4_matches_the_linear_model_for_small_motions():
    held = {"mooring": {"stiffness": [1e6, 1e6, 0, 0, 0, 1e11]}, "vessel": MOORED}  # no drift-off
    small = {"amplitude": 0.02}  # the kinematic nonlinearity is O(amplitude)
    lin = regular(0.6, 3 * np.pi / 4, 150.0, simulation={"time_step": 0.05}, waves=small, **held)
    nl = regular(0.6, 3 * np.pi / 4, 150.0, simulation={"time_step": 0.05, "kinematics": "nonlinear",
                                                         "coriolis": True, "added_mass_coriolis": True},
                 waves=small, **held)
    assert nl.attrs["integrator"] == "rk4" and lin.attrs["integrator"] == "exact"
    for i in (2, 3, 4):
        scale = np.abs(lin["eta"].values[:, i]).max()
        assert np.abs(nl["eta"].values[:, i] - lin["eta"].values[:, i]).max() < 0.01 * scale
    assert np.abs(nl["tau_coriolis"].values).max() > 0


def test_rigid_body_coriolis_does_no_work():
    from hydro2vessel.simulation import rk4, scenario
    from hydro2vessel.simulation.setup import build_setup
    sc = scenario.validate({"simulation": {"kinematics": "nonlinear", "coriolis": True}})
    setup = build_setup(sc, "", fitted_tanker())
    rng = np.random.default_rng(0)
    for _ in range(5):
        nu = rng.normal(size=6)
        tau = rk4.coriolis_load(setup, nu, nu)
        assert abs(nu @ tau) < 1e-9 * np.abs(tau).max() * np.abs(nu).max()


def test_nonlinear_kinematics_turns_the_track():
    """An initial surge speed and yaw rate: with eta' = J(Theta) nu the NED track follows the
    heading as the vessel turns (linear kinematics would keep it on the initial heading)."""
    ds = fitted_tanker()
    u, r = 2.0, 0.01
    sc = {"simulation": {"duration": 300.0, "time_step": 0.05, "kinematics": "nonlinear",
                         "initial_velocity": [u, 0, 0, 0, 0, r]}}
    with pytest.warns(UserWarning, match="mean surge speed"):  # 2 m/s on zero-speed data, as it should
        run = simulate(sc, vessel=ds)
    psi = run["eta"].values[:, 5]
    assert psi[-1] > 0.3  # it turned (the yaw rate decays through the memory, not fully)
    N, E = run["eta"].values[:, 0], run["eta"].values[:, 1]
    heading_of_track = np.arctan2(np.gradient(E), np.gradient(N))
    keep = slice(10, -10)
    assert np.abs(np.angle(np.exp(1j * (heading_of_track[keep] - psi[keep])))).max() < 0.2


def test_user_load_callback_equals_the_constant_external_force():
    ds = fitted_tanker()
    tau = np.array([0.0, 0.0, 1e6, 1e7, 0.0, 0.0])
    sim = {"simulation": {"duration": 200.0, "time_step": 0.1}}
    a = simulate({**sim, "external_force": {"tau": tau.tolist()}}, vessel=ds)
    b = simulate(sim, vessel=ds, external_load=lambda t, eta, nu: tau)
    np.testing.assert_allclose(b["eta"].values, a["eta"].values, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b["tau_ext"].values, a["tau_ext"].values)


def test_speed_departing_from_the_data_speed_is_warned():
    with pytest.warns(UserWarning, match="mean surge speed"):
        run = simulate({"simulation": {"duration": 100.0, "time_step": 0.05, "kinematics": "nonlinear",
                                       "initial_velocity": [3.0, 0, 0, 0, 0, 0]}}, vessel=fitted_tanker())
    assert any("mean surge speed" in note for note in eval(run.attrs["notes"]))


def test_step_check_reports_the_half_step_difference():
    run = regular(0.6, np.pi / 2, 100.0, simulation={"step_check": True, "time_step": 0.1, "output_interval": 0.1})
    assert 0 < run.attrs["step_check_max_eta_difference"] < 1e-2  # exact model: only the FOH sampling
    assert "h/2" in run.attrs["step_check"]


def test_reference_filter_tracks_a_step_without_overshoot():
    """simulation.md §9.6: the third-order reference model with zeta_ref = 1 reaches a 10 m step
    without overshoot."""
    from hydro2vessel.simulation.controller import DPController
    ctrl = DPController(n=6, mass=[1e7, 1e7, 1e9], damping=[0, 0, 0], setpoint=[10.0, 0.0, 0.0])
    x = ctrl.initial_state(0.0, np.zeros(6), np.zeros(6))
    north = []
    for k in range(6000):
        x = ctrl.step(k * 0.1, x, np.zeros(6), np.zeros(6), 0.1)
        north.append(x[0])
    north = np.array(north)
    assert north[-1] == pytest.approx(10.0, abs=1e-3)
    assert north.max() <= 10.0 + 1e-9 and np.all(np.diff(north) >= -1e-12)


def test_rk4_and_exact_integrators_agree_on_the_linear_model():
    """The same linear model by RK4 (h |lambda|max ~ 0.07) and by exact discretisation."""
    exact = regular(0.6, 2.2, 150.0, waves={"drift": "newman"})
    rk4 = regular(0.6, 2.2, 150.0, waves={"drift": "newman"}, simulation={"integrator": "rk4"})
    assert rk4.attrs["integrator"] == "rk4"
    for name in ("eta", "nu", "tau_memory", "tau_drift"):
        scale = np.abs(exact[name].values).max()
        assert np.abs(rk4[name].values - exact[name].values).max() < 2e-4 * scale, name


def test_heading_and_position_change_only_the_wave_phase():
    """Turning the vessel and the waves together (psi0 + 90 deg, chi + 90 deg) leaves the body
    response unchanged; moving the vessel by d shifts the response phase by -k d along the waves."""
    first = {"drift": "none"}  # a free hull would drift off under the mean drift force
    base = regular(0.6, np.pi * 0.75, 200.0, waves=first)
    turned = regular(0.6, np.pi * 0.75 + np.pi / 2, 200.0, waves=first, simulation={"heading_deg": 90.0})
    for i in (2, 3, 4):
        np.testing.assert_allclose(turned["eta"].values[:, i], base["eta"].values[:, i], rtol=1e-9,
                                   atol=1e-9 * np.abs(base["eta"].values[:, i]).max())
    d = 37.0
    moved = regular(0.6, 0.0, 200.0, waves=first, simulation={"position": [d, 0.0]})
    still = regular(0.6, 0.0, 200.0, waves=first)
    t = still["time"].values
    keep = t > 150
    k = 0.36 / 9.80665
    for i in (2, 4):
        a = harmonic_fit(t[keep], still["eta"].values[keep, i], 0.6)
        b = harmonic_fit(t[keep], moved["eta"].values[keep, i], 0.6)
        assert b == pytest.approx(a * np.exp(-1j * k * d), rel=1e-3)
