"""Issue 13: forward speed, end to end (the simulator side).

Encounter frequency (conventions §6.3): the one helper against the dispersion relation solved here,
the solved motion RAO at speed against the equation of motion written out here at omega_e (with
|omega_e| and conjugation in following seas), the motion-RAO mode's wave-frequency velocity
against the time derivative of its own wave-frequency motion, and the drift in encounter mode.
"""

from __future__ import annotations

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
    return WaveComponents(omega, chi.copy(), np.full(omega.shape, amplitude), np.zeros(omega.shape),
                          omega**2 / G, np.inf, {"frequency_method": "regular"})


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
