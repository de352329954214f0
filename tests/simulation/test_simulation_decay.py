"""Issue 6, item 3: free decay and energy (simulation.md §9.1, §9.4).

* natural periods: the decay's damped period (zero up-crossings, skipping the first cycle) within
  2 % of the frequency-domain prediction from the data, det(C - w^2 (M_RB + A(w))) = 0 (coupled,
  fixed point), for heave and roll of the tanker (heave coupled with pitch) and of the capytaine
  cylinder (decoupled, the fixture simulation.md §9.1 names for heave). The tanker's heave decay
  depends on how well the fit carries A and B near the resonance: with the default R2 = 0.99 fit
  it came out 4 % short (9.41 s against 9.82 s); the R2 = 0.999 fit of simhelpers gives 9.90 s;
* tightly: the decay equals the exact solution expm(F t) x(0) of the model's linear state matrix
  (memory states included): the integration is exact;
* passivity: E(t) <= E(0) at every step and W_r(t) >= -1e-6 E(0);
* energy balance E + W_v + W_r = E(0) to 1e-5 (symmetric parts of C and A_inf, as §9.4 asks);
* negative controls with the published non-passive container-ship kernel K33_TD
  (fluid-memory.md §9.2), and its passive FDI counterpart K33_FD.
"""

from __future__ import annotations

import numpy as np
import pytest

from hydro2vessel.simulation import simulate
from hydro2vessel.simulation.model import CumminsModel
from hydro2vessel.simulation.verification import (decay_period, energy_balance,
                                                   free_response, logarithmic_decrement,
                                                   memory_passivity_violations, memory_work,
                                                   natural_frequencies, run_energy_balance)
import hydro2vessel as h2v
from hydro2vessel import fitting

from conftest import sample
from simhelpers import fitted_tanker

START = {"Heave": [0, 0, 1.0, 0, 0, 0], "Roll": [0, 0, 0, np.radians(5.0), 0, 0]}
INDEX = {"Heave": 2, "Roll": 3}


def decay(dof, h=0.02, duration=400.0):
    # A_inf symmetrised (reciprocity at rest): WAMIT's A46 and A64 differ by 0.5 %, and
    # E = nu^T M nu / 2 is conserved only for a symmetric M (the energy balance below, 1e-5).
    # The restoring is used as imported.
    sc = {"simulation": {"duration": duration, "time_step": h, "initial_displacement": START[dof]},
          "vessel": {"symmetrise_added_mass": True}}
    return simulate(sc, vessel=fitted_tanker())


@pytest.fixture(scope="module")
def runs():
    # the tanker as imported: WAMIT's C46 = -3.77e6 N m/rad, a 4 mm CG-CB residue, was zeroed at
    # import (completion.remove_equilibrium_residues), so C is symmetric without symmetrising and
    # the model is stable: no warning of any kind
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return {dof: decay(dof) for dof in START}


@pytest.fixture(scope="module")
def model():
    return CumminsModel.from_dataset(fitted_tanker(), symmetrise_added_mass=True)


@pytest.mark.parametrize("dof", list(START))
def test_decay_equals_the_exact_solution_of_the_model(runs, model, dof):
    """The integration is exact: x(t) = expm(F t) x(0) of the linear state matrix (incl. the
    memory states) at every stored time, to round-off."""
    import scipy.linalg

    run = runs[dof]
    t, eta = run["time"].values, run["eta"].values
    F, _ = model.system_matrices()
    x0 = np.zeros(F.shape[0])
    x0[:6] = START[dof]
    step = scipy.linalg.expm(F * (t[1] - t[0]))
    x, worst = x0.copy(), 0.0
    scale = np.abs(eta).max()
    for k in range(1, t.size):
        x = step @ x
        worst = max(worst, float(np.abs(x[:6] - eta[k]).max()))
    assert worst < 1e-8 * scale


@pytest.mark.parametrize("dof", list(START))
def test_tanker_decay_period_equals_the_frequency_domain_prediction(runs, model, dof):
    t, x = runs[dof]["time"].values, runs[dof]["eta"].values[:, INDEX[dof]]
    Td = decay_period(t, x, skip=1, cycles=5 if dof == "Heave" else 8)
    predicted = 2 * np.pi / natural_frequencies(fitted_tanker())[dof]
    assert abs(Td / predicted - 1) < 0.02, f"{dof}: decay period {Td:.3f} s, prediction {predicted:.3f} s"
    # the fitted model carries A(w): its own undamped prediction is the data's
    own = 2 * np.pi / natural_frequencies(fitted_tanker(), added_mass=model.added_mass_at)[dof]
    assert abs(own / predicted - 1) < 0.005
    assert 0.01 < logarithmic_decrement(t, x) < 0.3


@pytest.fixture(scope="module")
def cylinder():
    """capytaine's cylinder (r 5 m, draft 10 m, CG 6 m below the waterline), fitted."""
    return fitting.fit(h2v.read(sample("capytaine-cylinder", "cylinder.nc")))


@pytest.mark.parametrize("dof, start", [("Heave", [0, 0, 1.0, 0, 0, 0]), ("Roll", [0, 0, 0, np.radians(5.0), 0, 0])])
def test_cylinder_decay_periods_equal_the_frequency_domain_prediction(cylinder, dof, start):
    run = simulate({"simulation": {"duration": 600.0, "time_step": 0.05, "initial_displacement": start}},
                   vessel=cylinder)
    i = {"Heave": 2, "Roll": 3}[dof]
    t, x = run["time"].values, run["eta"].values[:, i]
    Td = decay_period(t, x, skip=1, cycles=8)
    predicted = 2 * np.pi / natural_frequencies(cylinder)[dof]
    assert abs(Td / predicted - 1) < 0.02, f"{dof}: decay period {Td:.3f} s, prediction {predicted:.3f} s"
    report = run_energy_balance(run, CumminsModel.from_dataset(cylinder))
    assert report.energy_excess <= 1e-9 and report.memory_work_min >= -1e-6


@pytest.mark.parametrize("dof", list(START))
def test_free_decay_is_passive_and_conserves_energy(runs, model, dof):
    report = run_energy_balance(runs[dof], model)
    assert report.balance_error < 1e-5
    assert report.energy_excess <= 1e-9  # E(t) <= E(0) at every step
    assert report.memory_work_min >= -1e-6
    assert report.passive and not report.violations()
    assert report.energy[-1] < 0.05 * report.energy[0]  # and it is dissipated
    assert report.restoring_asymmetry == 0.0  # symmetric as imported, as §9.4 requires: nothing symmetrised
    assert not any("restoring matrix symmetrised" in note for note in runs[dof].attrs["notes"].split('"'))
    assert "equilibrium residues of the restoring zeroed: Roll-Yaw" in fitted_tanker().attrs["history"]


# published container-ship kernels (Perez & Fossen 2008a), fluid-memory.md §9.2
K33_TD = (np.array([[-0.7212, -0.2], [1.0, 0.0]]), np.array([[1.0], [0.0]]), 1e7 * np.array([[3.4522, -0.0524]]))
K33_FD = (np.array([[-0.6258, -0.2088], [1.0, 0.0]]), np.array([[1.0], [0.0]]), np.array([[3.124e7, 0.0]]))
A33_INF = 1.0397e8  # kg, the container ship's A33 at infinite frequency
M33 = 1.0e8         # kg: a representative rigid-body mass (the check does not depend on it)


def heave_only(kernel):
    A_r, B_r, C_r = kernel
    return CumminsModel(dofs=["Heave"], mass=[[M33]], added_mass=[[A33_INF]], damping=[[0.0]], restoring=[[0.0]],
                        memory_A=A_r, memory_B=B_r, memory_C=C_r)


def test_prescribed_velocity_exposes_the_non_passive_kernel():
    t = np.arange(0.0, 600.0, 0.05)
    nu = np.sin(0.03 * t)  # inside K33_TD's negative-damping band (below ~0.064 rad/s)
    _, W_td = memory_work(*K33_TD, t, nu)
    _, W_fd = memory_work(*K33_FD, t, nu)
    assert W_td.min() < 0
    assert memory_passivity_violations(W_td, scale=np.abs(W_fd).max())
    assert W_fd.min() >= -1e-9 * np.abs(W_fd).max()
    assert not memory_passivity_violations(W_fd, scale=np.abs(W_fd).max())


def test_non_passive_kernel_makes_energy_grow_and_is_flagged():
    report_td = energy_balance(*free_response(heave_only(K33_TD), 600.0, 0.05, nu0=[1.0]), heave_only(K33_TD))
    assert report_td.energy_excess > 0.01 and not report_td.passive
    assert any("exceeded E(0)" in v for v in report_td.violations())
    fd = heave_only(K33_FD)
    t, eta, nu, mu = free_response(fd, 600.0, 0.05, nu0=[1.0])
    report_fd = energy_balance(t, eta, nu, mu, fd)
    assert report_fd.passive and report_fd.energy_excess <= 1e-9
    assert report_fd.balance_error < 1e-5
    # K(0) = 0 leaves a steady drift undamped: the final velocity is v0 (M + A_inf) / (M + A(0)) (P10)
    A0 = fd.low_frequency_added_mass()[0, 0]
    assert abs(A0 - A33_INF - 3.124e7 / 0.2088) < 1e-6 * A0
    assert abs(nu[-1, 0] / ((M33 + A33_INF) / (M33 + A0)) - 1) < 1e-4


def test_state_space_memory_equals_the_direct_convolution():
    """simulation.md §9.6: for a prescribed velocity (a chirp over the wave band) the memory force
    of the state-space model equals the direct convolution of its impulse response C e^{A t} B to
    0.1 % of the peak (heave, and the pitch-heave coupling)."""
    from hydro2vessel import fitting
    from hydro2vessel.simulation.verification import convolution, impulse_response
    A_r, B_r, C_r = fitting.radiation_state_space(fitted_tanker())
    h = 0.02  # the convolution's quadrature error is O(h^2): poles up to 10x the band (30 rad/s)
    t = np.arange(0.0, 200.0, h)
    chirp = np.sin(0.2 * t + 0.5 * (1.2 / 200.0) * t**2)  # 0.2 -> 1.4 rad/s
    nu = np.zeros((t.size, 6))
    nu[:, 2] = chirp
    mu_ss, _ = memory_work(A_r, B_r[:, [2]], C_r, t, chirp)
    K = impulse_response(A_r, B_r, C_r, t)  # over the whole record: the convolution is then exact
    mu_conv = convolution(K, nu, h)
    for i in (2, 4):
        peak = np.abs(mu_ss[:, i]).max()
        assert np.abs(mu_ss[:, i] - mu_conv[:, i]).max() < 1e-3 * peak
