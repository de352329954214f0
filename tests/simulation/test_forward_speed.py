"""Issue 13: forward speed, end to end (the simulator side).

Encounter frequency (conventions §6.3): the one helper against the dispersion relation solved here,
the solved motion RAO at speed against the equation of motion written out here at omega_e (with
|omega_e| and conjugation in following seas), the motion-RAO mode's wave-frequency velocity
against the time derivative of its own wave-frequency motion, and the drift in encounter mode.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.optimize

from hydro2vessel import physics, transforms
from hydro2vessel.simulation.loads import WaveLoads
from hydro2vessel.simulation.waves import WaveComponents

from conftest import fixture_dataset

G = 9.80665


def dispersion_k(omega, depth, g):
    """k of omega^2 = g k tanh(k h), solved independently of the code (brentq per frequency)."""
    return np.array([scipy.optimize.brentq(lambda k: g * k * np.tanh(k * depth) - w**2, 1e-12, 10 * w**2 / g + 10)
                     for w in np.atleast_1d(omega)])


def test_encounter_frequency_deep_water_finite_depth_and_following_seas():
    omega = np.linspace(0.1, 4.0, 40)
    U = 5.0
    for beta in (0.0, np.pi / 4, np.pi / 2, 3 * np.pi / 4, np.pi):
        deep = transforms.encounter_frequency(omega, beta, U, np.inf, G)
        np.testing.assert_allclose(deep, omega - omega**2 / G * U * np.cos(beta), rtol=1e-13)
        shallow = transforms.encounter_frequency(omega, beta, U, 3.0, 9.81)
        np.testing.assert_allclose(shallow, omega - dispersion_k(omega, 3.0, 9.81) * U * np.cos(beta), rtol=1e-10)
    # following seas: omega_e = 0 at omega = g / U, the maximum g / (4 U) at omega = g / (2 U), negative beyond
    assert transforms.encounter_frequency(G / U, 0.0, U, np.inf, G) == pytest.approx(0.0, abs=1e-12)
    assert transforms.encounter_frequency(G / (2 * U), 0.0, U, np.inf, G) == pytest.approx(G / (4 * U))
    assert transforms.encounter_frequency(1.5 * G / U, 0.0, U, np.inf, G) < 0
    # the dataset coordinate uses the dataset's own depth (3 m) and g (9.81)
    cyl = fixture_dataset("wecsim-cylinder-wamit").assign_coords(forward_speed=[2.0])
    we = transforms.add_encounter_frequency(cyl)["encounter_omega"]
    w, b = cyl["omega"].values, cyl["wave_direction"].values
    expected = w[:, None] - dispersion_k(w, 3.0, 9.81)[:, None] * 2.0 * np.cos(b)[None, :]
    np.testing.assert_allclose(we.isel(forward_speed=0).values, expected, rtol=1e-9)


def independent_rao(ds, U, iw, ib, heading_dependent=False):
    """[-w_e^2 (M + A(w_e)) + i w_e (B(w_e) + B_ext) + C]^-1 F(w, beta), written out here: coefficients
    interpolated at |w_e| (or taken at their own (w, beta) when they carry the heading), conjugate
    symmetry through the signed w_e."""
    w, b = ds["omega"].values, ds["wave_direction"].values
    we = w[iw] - w[iw] ** 2 / G * U * np.cos(b[ib])  # the tanker is in deep water, g = 9.80665

    def coefficient(name):
        values = np.nan_to_num(ds[name].isel(forward_speed=0).values)
        if heading_dependent:
            return values[iw, ib]
        return np.stack([[np.interp(abs(we), w, values[:, i, j]) for j in range(6)] for i in range(6)])

    Z = (-we**2 * (ds["inertia_matrix"].values + coefficient("added_mass"))
         + 1j * we * (coefficient("radiation_damping") + np.nan_to_num(ds["external_damping"].values))
         + ds["hydrostatic_stiffness"].values)
    return np.linalg.solve(Z, ds["excitation_force"].isel(forward_speed=0).values[iw, ib]), we


# (omega index, heading deg): head, bow-quartering, beam, following with omega_e > 0 and < 0
CASES = [(20, 180.0), (25, 140.0), (22, 90.0), (12, 0.0), (52, 0.0)]


def test_solved_motion_rao_at_speed_is_the_equation_of_motion_at_the_encounter_frequency():
    tanker = fixture_dataset("mss-tanker-wamit")
    U = 3.0
    moving = tanker.assign_coords(forward_speed=[U])
    solved = physics.solve_motion_rao(moving).isel(forward_speed=0).values
    at_rest = physics.solve_motion_rao(tanker).isel(forward_speed=0).values
    b = np.degrees(tanker["wave_direction"].values)
    signs = []
    for iw, heading in CASES:
        ib = int(np.argmin(np.abs(b - heading)))
        xi, we = independent_rao(tanker, U, iw, ib)
        signs.append(np.sign(we))
        np.testing.assert_allclose(solved[iw, ib], xi, rtol=1e-9, atol=1e-12 * np.abs(xi).max())
        if heading != 90.0:  # negative control: the wave frequency in place of omega_e
            assert np.abs(at_rest[iw, ib] - xi).max() > 0.05 * np.abs(xi).max()
    assert -1 in signs  # a following-sea case faster than the waves, omega_e < 0


def test_heading_dependent_coefficients_are_used_at_their_own_heading():
    """VERES-style A(omega, beta), B(omega, beta) at U > 0 are tabulated at omega_e(omega, beta):
    no re-interpolation, each heading's own matrices."""
    tanker = fixture_dataset("mss-tanker-wamit")
    U = 3.0
    beta = tanker["wave_direction"]
    scale = 1.0 + 0.3 * np.cos(beta)  # a heading dependence the solve must keep
    veres_like = tanker.assign_coords(forward_speed=[U])
    for name in ("added_mass", "radiation_damping"):
        veres_like[name] = (tanker[name] * scale).transpose("forward_speed", "omega", "wave_direction", ...)
    solved = physics.solve_motion_rao(veres_like).isel(forward_speed=0).values
    reference = veres_like.assign_coords(forward_speed=[0.0])
    b = np.degrees(beta.values)
    for iw, heading in CASES:
        ib = int(np.argmin(np.abs(b - heading)))
        xi, _ = independent_rao(reference, U, iw, ib, heading_dependent=True)
        np.testing.assert_allclose(solved[iw, ib], xi, rtol=1e-9, atol=1e-12 * np.abs(xi).max())


def _components(omega, chi, amplitude=1.0):
    omega = np.atleast_1d(np.asarray(omega, float))
    chi = np.broadcast_to(np.asarray(chi, float), omega.shape)
    return WaveComponents(omega=omega, direction=chi.copy(), amplitude=np.full(omega.shape, amplitude),
                          phase=np.zeros(omega.shape), wavenumber=omega**2 / G, repetition_period=np.inf,
                          attrs={"frequency_method": "regular"})


@pytest.mark.parametrize("kinematics", ["linear", "nonlinear"])
def test_motion_rao_mode_at_speed_moves_at_the_encounter_frequency(kinematics):
    """Solved motion RAOs at speed: eta_wf at the vessel equals Re{xi(omega_e) a e^{i omega_e t}}
    and nu_wf is its time derivative (i omega_e eta_wf, not i omega eta_wf), along a straight
    course at U in both kinematics."""
    tanker = fixture_dataset("mss-tanker-wamit")
    U = 3.0
    moving = tanker.assign_coords(forward_speed=[U]).drop_vars("motion_rao")
    w, b = tanker["omega"].values, tanker["wave_direction"].values
    iw, ib = 20, int(np.argmin(np.abs(np.degrees(b) - 140.0)))
    comps = _components([w[iw]], [b[ib]])
    loads = WaveLoads(moving, comps, n_bodies=1, load_mode="motion-rao", motion_rao="auto", drift="none",
                      speed=U, reference_points=moving["reference_point"].values[None])
    assert any("solved motion RAOs" in note for note in loads.notes)
    xi, we = independent_rao(tanker, U, iw, ib)
    t = np.arange(0.0, 40.0, 0.05)
    if kinematics == "linear":
        block = loads.sampler(0.05, t.size).block(0)
        eta_wf, nu_wf = block["eta_wf"], block["nu_wf"]
    else:
        loads.prepare_nonlinear()
        rows = [loads.evaluate(ti, np.array([U * ti, 0, 0, 0, 0, 0.0])) for ti in t]
        eta_wf, nu_wf = np.stack([r["eta_wf"] for r in rows]), np.stack([r["nu_wf"] for r in rows])
    expected = np.real(xi[None, :] * np.exp(1j * we * t)[:, None])
    np.testing.assert_allclose(eta_wf, expected, atol=1e-9 * np.abs(xi).max())
    derivative = np.gradient(eta_wf, t, axis=0)[2:-2]
    scale = np.abs(nu_wf).max()
    np.testing.assert_allclose(nu_wf[2:-2], derivative, atol=2e-3 * scale)
    wrong = np.real(1j * w[iw] * xi[None, :] * np.exp(1j * we * t)[:, None])  # i omega eta_wf
    assert np.abs(wrong[2:-2] - derivative).max() > 0.05 * scale


def test_drift_in_encounter_mode_is_taken_at_the_encounter_frequency():
    tanker = fixture_dataset("mss-tanker-wamit")
    U = 3.0
    moving = tanker.assign_coords(forward_speed=[U])
    w, b = tanker["omega"].values, tanker["wave_direction"].values
    D = tanker["mean_drift_force"].isel(forward_speed=0).values
    for heading, omega in ((180.0, 0.5), (0.0, 0.8), (0.0, 4.5)):
        ib = int(np.argmin(np.abs(np.degrees(b) - heading)))
        loads = WaveLoads(moving, _components([omega], [b[ib]], 2.0), n_bodies=1, drift="mean",
                          rao_frequency="encounter", speed=U,
                          reference_points=moving["reference_point"].values[None])
        we = omega - omega**2 / G * U * np.cos(b[ib])
        expected = 4.0 * np.array([np.interp(abs(we), w, D[:, ib, i]) for i in range(6)])
        np.testing.assert_allclose(loads.mean_drift, expected, rtol=1e-10, atol=1e-12 * np.abs(expected).max())
        at_wave = 4.0 * np.array([np.interp(omega, w, D[:, ib, i]) for i in range(6)])
        assert np.abs(at_wave - expected).max() > 0.01 * np.abs(expected).max()


def test_finite_depth_cylinder_simulation_reproduces_the_data_rao():
    """WEC-Sim's cylinder in 3 m of water, placed 20 m from the earth origin: the simulated
    surge, heave and pitch, referred to the wave at the origin, equal the data RAO
    [-w^2 (M + A(w)) + i w B(w) + C + K]^-1 F(w) e^{-i k N0} with the finite-depth k (2 %, 3 deg).
    The springs K make the VCG = 0 body (C44 = C55 < 0 as WAMIT wrote it) stable and keep it on
    station; the deep-water wavenumber would put the response 18-106 deg off in phase."""
    from hydro2vessel.simulation import simulate
    from hydro2vessel.simulation.verification import harmonic_fit

    from conftest import fitted_dataset

    ds = fitted_dataset("wecsim-cylinder-wamit")
    w = ds["omega"].values
    springs = np.diag([5.0, 5.0, 0.0, 1500.0, 1500.0, 5.0])
    M, C = ds["inertia_matrix"].values, ds["hydrostatic_stiffness"].values
    A, B = (ds[name].isel(forward_speed=0).values for name in ("added_mass", "radiation_damping"))
    F = ds["excitation_force"].isel(forward_speed=0, wave_direction=0).values
    N0 = 20.0
    checked = 0
    for omega in (1.0, 1.8, 2.7):  # kh = 0.6 ... 2.2
        at = lambda X: np.stack([[np.interp(omega, w, X[:, i, j]) for j in range(6)] for i in range(6)])  # noqa: E731
        force = np.array([np.interp(omega, w, F[:, i].real) + 1j * np.interp(omega, w, F[:, i].imag) for i in range(6)])
        xi = np.linalg.solve(-omega**2 * (M + at(A)) + 1j * omega * at(B) + C + springs, force)
        k = dispersion_k(omega, 3.0, 9.81)[0]
        run = simulate({"waves": {"spectrum": "regular", "omega": omega, "direction": 0.0, "drift": "none"},
                        "mooring": {"stiffness": springs.tolist()},
                        "simulation": {"duration": 300.0, "time_step": 0.01, "position": [N0, 0.0]}}, vessel=ds)
        assert run["component_wavenumber"].values[0] == pytest.approx(k, rel=1e-9)
        assert abs(k - omega**2 / 9.81) * N0 > np.radians(3.0)  # deep water would fail the phase check
        t = run["time"].values
        keep = t > t[-1] - 10 * 2 * np.pi / omega
        reference = xi * np.exp(-1j * k * N0)
        for i in (0, 2, 4):
            z = harmonic_fit(t[keep], run["eta"].values[keep, i], omega)
            assert abs(abs(z) / abs(reference[i]) - 1) < 0.02, (omega, i)
            assert abs(np.degrees(np.angle(z / reference[i]))) < 3.0, (omega, i)
            checked += 1
        # the elevation at the vessel lags the origin's by k N0
        zeta = [harmonic_fit(t[keep], run["wave_elevation"].values[keep, p], omega, trend=False) for p in (0, 1)]
        assert np.angle(zeta[1] / zeta[0]) == pytest.approx(np.angle(np.exp(-1j * k * N0)), abs=1e-6)
    assert checked == 9


# ---------------------------------------------------------------------------------------------
# the simulator at speed: the supply with the STF heave-pitch speed terms (speedhelpers)
# ---------------------------------------------------------------------------------------------
# (name, heading deg, wave frequency rad/s), on the data grids: the head-sea cases, near
# the heave/pitch resonance in encounter, roll resonance in beam seas, following seas, and
# stern-quartering seas faster than the waves at 7.5 m/s (omega_e < 0)
SPEED_CASES = [("head", 180.0, 0.45), ("head", 180.0, 0.60), ("bow-quartering", 140.0, 0.70),
               ("beam", 90.0, 0.58), ("following", 0.0, 0.45), ("stern-quartering", 30.0, 1.80)]


@pytest.fixture(scope="module", params=["exact", "fit"])
def speed_vessel(request):
    """``exact``: models that reproduce the STF data exactly (built in speedhelpers); ``fit``: the
    supply's own data with the STF terms and the default fit (needs the forward-speed fit)."""
    import speedhelpers

    if request.param == "exact":
        return speedhelpers.exact_speed_dataset()
    if not speedhelpers.fit_stores_speed_terms():
        pytest.xfail("waits for the forward-speed fit (issue 13, fit side): the fit stores no B_inf(U), E_U")
    return speedhelpers.fitted_stf_dataset()


def test_the_forward_speed_fit_meets_the_response_target_at_every_speed():
    """Issue 12/13: the default fit of the STF supply at 2.5, 5 and 7.5 m/s responds within 2 % of
    its data in every DOF, heading and speed (fitting.response's metric), converged, and its
    assembled vessel is stable at every speed (the simulator's state matrix)."""
    import speedhelpers
    from hydro2vessel.fitting.response import TARGET, response_error, table
    from hydro2vessel.simulation.model import CumminsModel

    fitted = speedhelpers.fitted_stf_dataset()
    err = response_error(fitted)
    print(table(err))
    assert float(err["response_error"].max()) <= TARGET, table(err)
    assert int(fitted.attrs["radiation_model_converged"]) == 1
    for s in range(1, fitted.sizes["forward_speed"]):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            lam = CumminsModel.from_dataset(fitted, s).eigenvalues()
        assert lam.real.max() <= 1e-8 * np.abs(lam).max(), (s, lam.real.max())


class DataRao:
    """The data RAO at speed, [-w_e^2 (M + A(|w_e|)) + i w_e (B(|w_e|) + B_v) + C]^-1 F(w, beta),
    written out here from the dataset's arrays (deep water; A, B indexed by the frequency of
    oscillation; F and the headings on their own grids)."""

    def __init__(self, ds, s):
        self.w, self.b = ds["omega"].values, ds["wave_direction"].values
        self.U, self.g = float(ds["forward_speed"].values[s]), float(ds["g"].values)
        self.M, self.C = ds["inertia_matrix"].values, ds["hydrostatic_stiffness"].values
        self.A, self.B = ds["added_mass"].values[s], ds["radiation_damping"].values[s]
        self.Bv = ds["viscous_damping"].values[s]
        self.F = ds["excitation_force"].values[s]

    def encounter(self, omega, beta):
        return omega - omega**2 / self.g * self.U * np.cos(beta)

    def __call__(self, omega, ib):
        omega = np.atleast_1d(np.asarray(omega, float))
        we = self.encounter(omega, self.b[ib])

        def at(x, values):  # linear in omega along the first axis, per matrix or vector entry
            flat = values.reshape(values.shape[0], -1)
            return np.stack([np.interp(x, self.w, flat[:, k]) for k in range(flat.shape[1])], -1).reshape(
                (x.size,) + values.shape[1:])

        A, B = at(np.abs(we), self.A), at(np.abs(we), self.B)
        F = at(omega, self.F[:, ib].real) + 1j * at(omega, self.F[:, ib].imag)
        e = we[:, None, None]
        Z = -e**2 * (self.M + A) + 1j * e * (B + self.Bv) + self.C
        return np.linalg.solve(Z, F[..., None])[..., 0], we

    def peaks(self):
        """Each DOF's largest |xi| over all headings and the wave frequencies whose |omega_e| lies in
        the data band: the scale of the 'significant response' (5 % of it)."""
        peak = np.zeros(6)
        for ib in range(self.b.size):
            xi, we = self(self.w, ib)
            inside = (np.abs(we) >= self.w[0]) & (np.abs(we) <= self.w[-1])
            peak = np.maximum(peak, np.abs(xi[inside]).max(axis=0))
        return peak


def regular_at_speed(ds, s, omega, beta, waves=None, **simulation):
    from hydro2vessel.simulation import simulate

    we = DataRao(ds, s).encounter(omega, beta)
    T = 2 * np.pi / abs(we)
    # ramp, transients of the slowest mode (none in motion-RAO mode: no wave load on the model), 12 periods
    transients = 0.0 if simulation.get("load_mode") == "motion-rao" else 300.0
    duration = 5 * 2 * np.pi / omega + transients + 12 * T
    return simulate({"vessel": {"forward_speed_index": s},
                     "waves": {"spectrum": "regular", "omega": omega, "direction": beta, "drift": "none",
                               **(waves or {})},
                     "simulation": {"duration": duration, "time_step": 0.05, **simulation}}, vessel=ds), we, T


@pytest.mark.parametrize("load_mode", ["force-rao", "motion-rao"])
def test_regular_waves_at_speed_reproduce_the_rao_at_the_encounter_frequency(speed_vessel, load_mode):
    """Head, bow-quartering, beam, following and stern-quartering seas (omega_e < 0 at 7.5 m/s) at
    U = 2.5, 5, 7.5 m/s: the steady response equals the data RAO at omega_e within 2 % and 3 deg in
    every DOF whose amplitude is at least 5 % of its peak. In motion-RAO mode the wave-frequency
    motion comes from the solved RAOs, and nu_wf = i omega_e eta_wf."""
    from hydro2vessel.simulation.verification import harmonic_fit

    ds = speed_vessel
    failures, checked, faster_than_waves = [], 0, 0
    for s, U in enumerate(ds["forward_speed"].values):
        reference = DataRao(ds, s)
        peak = reference.peaks()
        for name, heading, omega in SPEED_CASES:
            ib = int(np.argmin(np.abs(np.degrees(reference.b) - heading)))
            iw = int(np.argmin(np.abs(reference.w - omega)))
            xi, we = reference(reference.w[iw], ib)
            xi, we = xi[0], float(we[0])
            run, we, T = regular_at_speed(ds, s, float(reference.w[iw]), float(reference.b[ib]),
                                          waves={"motion_rao": "solved"}, load_mode=load_mode)
            t = run["time"].values
            keep = t >= t[-1] - 10 * T - 1e-9
            eta = run["eta"].values[keep].copy()
            eta[:, 0] -= U * t[keep]  # the equilibrium frame moves at U along north
            for i in range(6):
                if abs(xi[i]) < 0.05 * peak[i]:
                    continue
                z = harmonic_fit(t[keep], eta[:, i], we, trend=i in (0, 1, 5))
                amp, phase = abs(abs(z) / abs(xi[i]) - 1), abs(np.degrees(np.angle(z / xi[i])))
                checked += 1
                faster_than_waves += we < 0
                if amp > 0.02 or phase > 3.0:
                    failures.append(f"U = {U} m/s, {name} seas, omega = {reference.w[iw]:.3f} (omega_e = {we:.3f}) "
                                    f"rad/s, DOF {i + 1}: {100 * amp:.2f} %, {phase:.2f} deg")
            if load_mode == "motion-rao":
                assert any("solved motion RAOs" in note for note in eval(run.attrs["notes"]))
                wf = [harmonic_fit(t[keep], run[v].values[keep, i], we, trend=False)
                      for v in ("eta_wf", "nu_wf") for i in range(6)]
                np.testing.assert_allclose(wf[6:], 1j * we * np.array(wf[:6]), atol=1e-8 * np.abs(wf).max())
    assert checked >= 50 and faster_than_waves >= 2, (checked, faster_than_waves)
    assert not failures, "; ".join(failures)


@pytest.mark.parametrize("load_mode", ["force-rao", "motion-rao"])
def test_jonswap_response_at_speed_has_the_spectral_standard_deviation(speed_vessel, load_mode):
    """3 h of JONSWAP head seas (Hs 2 m, Tp 9 s) at 5 m/s: the heave and pitch standard deviations
    equal the spectral value sqrt(int |xi(omega_e(omega))|^2 S(omega) d omega) of the data RAO
    within 5 %, and the discrete prediction sum a_j^2 |xi_j|^2 / 2 of the run's components within 3 %."""
    from hydro2vessel.simulation import simulate
    from hydro2vessel.simulation.spectra import make_spectrum

    ds = speed_vessel
    s = int(np.argmin(np.abs(ds["forward_speed"].values - 5.0)))
    reference = DataRao(ds, s)
    ib = int(np.argmin(np.abs(np.degrees(reference.b) - 180.0)))
    run = simulate({"vessel": {"forward_speed_index": s},
                    "waves": {"spectrum": "jonswap", "Hs": 2.0, "Tp": 9.0, "direction": np.pi, "drift": "none",
                              "normalise": "exact", "motion_rao": "solved"},
                    "simulation": {"duration": 3 * 3600.0 + 300.0, "time_step": 0.045, "output_interval": 0.45,
                                   "load_mode": load_mode}}, vessel=ds)
    t = run["time"].values
    keep = t > 300.0
    lo, hi = run.attrs["waves_omega_range"]
    omega = np.linspace(lo, hi, 1200)
    S = make_spectrum("jonswap", Hs=2.0, Tp=9.0, normalise="exact", g=reference.g)(omega)
    xi, _ = reference(omega, ib)
    xi_components, _ = reference(run["component_omega"].values, ib)
    a = run["component_amplitude"].values
    for i in (2, 4):
        sigma = run["eta"].values[keep, i].std()
        spectral = np.sqrt(np.trapezoid(np.abs(xi[:, i]) ** 2 * S, omega))
        discrete = np.sqrt(0.5 * np.sum(a**2 * np.abs(xi_components[:, i]) ** 2))
        assert sigma == pytest.approx(spectral, rel=0.05), (i, sigma, spectral)
        assert sigma == pytest.approx(discrete, rel=0.03), (i, sigma, discrete)


def test_linear_and_nonlinear_kinematics_agree_at_speed_with_the_speed_held():
    """5 m/s in head seas (0.25 m waves at 0.6 rad/s): nonlinear kinematics (eta' = J(Theta) nu, nu
    the total velocity) give the heave and pitch amplitudes of the linear model within 2 %, the
    propulsion balances the model's resistance B_lin U e1 (recorded), and the mean speed stays
    within 1 % of U, with no warning."""
    import warnings

    from hydro2vessel.simulation.verification import harmonic_fit
    import speedhelpers

    ds = speedhelpers.exact_speed_dataset()
    s, U, omega = 1, 5.0, 0.6
    amplitudes, runs = {}, {}
    for kinematics in ("linear", "nonlinear"):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            run, we, T = regular_at_speed(ds, s, omega, np.pi, waves={"amplitude": 0.25}, time_step=0.1,
                                          kinematics=kinematics, duration=160.0)
        t = run["time"].values
        keep = t >= t[-1] - 10 * T
        amplitudes[kinematics] = [abs(harmonic_fit(t[keep], run["eta"].values[keep, i], we)) for i in (2, 4)]
        runs[kinematics] = run
    np.testing.assert_allclose(amplitudes["nonlinear"], amplitudes["linear"], rtol=0.02)
    nl = runs["nonlinear"]
    thrust = (ds["viscous_damping"].values[s][:, 0] + ds["radiation_damping_infinite_frequency"].values[s][:, 0]) * U
    np.testing.assert_allclose(nl.attrs["propulsion_force"], thrust, rtol=1e-12, atol=1e-6 * abs(thrust[0]))
    np.testing.assert_allclose(nl["tau_propulsion"].values[-1], thrust, rtol=1e-12, atol=1e-6 * abs(thrust[0]))
    assert "straight course" in nl.attrs["forward_speed_formulation"]
    u = nl["nu"].values[:, 0]
    assert abs(u.mean() / U - 1) < 0.01 and abs(u[keep].mean() / U - 1) < 0.01
    # the recorded loads close the equation of motion: M nu' = sum of the loads
    total = sum(nl[v].values for v in nl.data_vars if v.startswith("tau_") and v not in (
        "tau_added_mass_infinite_frequency", "tau_extra_mass"))
    M = ds["inertia_matrix"].values + ds["added_mass_infinite_frequency"].values[s]
    np.testing.assert_allclose(nl["nu_dot"].values @ M.T, total, atol=1e-9 * np.abs(total).max())


def test_a_dataset_at_speed_without_the_speed_terms_is_refused():
    """An unfitted speed, or a fit that stored no B_inf(U) and E_U, must not run with B_inf = 0."""
    from hydro2vessel.errors import Hydro2VesselError
    from hydro2vessel.simulation import simulate
    import speedhelpers

    ds = speedhelpers.exact_speed_dataset()
    old_fit = ds.drop_vars(["radiation_damping_infinite_frequency", "radiation_restoring"])
    with pytest.raises(Hydro2VesselError, match="radiation_damping_infinite_frequency and no radiation_restoring.*"
                                                "hydro2vessel fit"):
        simulate({"vessel": {"forward_speed_index": 1}}, vessel=old_fit)


def test_mean_speed_departing_from_the_data_speed_is_warned_at_speed():
    """The automatic tolerance at speed is 1 % of U: a constant 200 kN surge push on the linear
    model at 5 m/s (the perturbation grows towards 200 kN / B_v11 = 1.4 m/s) departs from U and is
    warned."""
    from hydro2vessel.simulation import simulate
    import speedhelpers

    ds = speedhelpers.exact_speed_dataset()
    with pytest.warns(UserWarning, match="mean surge speed .* by more than 0.05 m/s"):
        simulate({"vessel": {"forward_speed_index": 1}, "external_force": {"tau": [2e5, 0, 0, 0, 0, 0]},
                  "simulation": {"duration": 200.0, "time_step": 0.1}}, vessel=ds)
