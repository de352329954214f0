"""Fluid-memory identification against the published container-ship kernels (fluid-memory.md 9.2).

The data are sampled from the published transfer functions of Perez & Fossen (2008a, b), so the
true model is known exactly: every expected value below comes from those formulas (or from
their closed-form transforms), never from the code under test.
"""

import numpy as np
import pytest
from scipy.integrate import quad

from fitting_helpers import (A33_INF, K33_FD, K33_TD, K35_FD, K55_FD, heave_pitch_dataset, kernel,
                             samples)
from hydro2vessel.fitting import ainf, fdi, fit, hankel, passivity
from hydro2vessel.fitting.kramers_kronig import kk_transform
from hydro2vessel.fitting.rational import RationalModel, from_physical

OMEGA = np.linspace(0.05, 2.5, 50)
k, q1, q0 = 3.124e7, 0.6258, 0.2088


def monic(tf):
    num, den = np.asarray(tf[0], float), np.asarray(tf[1], float)
    return num / den[0], den / den[0]


def heave_record(ds, label="Heave-Heave"):
    return ds.sel(coupling=label).isel(forward_speed=0)


def noisy(tf, seed=0, level=0.01, ainf_value=A33_INF):
    A, B = samples(tf, OMEGA, ainf_value)
    rng = np.random.default_rng(seed)
    Bn = B * (1 + level * rng.standard_normal(OMEGA.size))
    An = ainf_value + (A - ainf_value) * (1 + level * rng.standard_normal(OMEGA.size))
    return An, Bn


# -- issue item 1 -----------------------------------------------------------------------------
def test_k33_exact_data_order_2_poles_and_zeros():
    ds = fit(heave_pitch_dataset(OMEGA, {(2, 2): K33_FD}), method="fdi")
    rec = heave_record(ds)
    assert str(rec["radiation_model_status"].values) == "fitted"
    assert int(rec["radiation_model_order"]) == 2
    poles = rec["radiation_model_poles"].values[:2]
    true_poles = np.roots(K33_FD[1])
    for p in true_poles:
        assert np.min(np.abs(poles - p)) <= 1e-6 * abs(p)
    zeros = rec["radiation_model_zeros"].values
    assert np.count_nonzero(np.isfinite(zeros)) == 1 and zeros[0] == 0       # only the one at s = 0
    num = rec["radiation_model_numerator"].values                          # ascending powers
    assert num[0] == 0.0 and num[1] == pytest.approx(k, rel=1e-6)
    den = rec["radiation_model_denominator"].values
    assert den[:3] == pytest.approx([q0, q1, 1.0], rel=1e-6)


def test_k33_one_percent_noise_order_2_and_r2():
    A, B = noisy(K33_FD)
    ds = heave_pitch_dataset(OMEGA, {(2, 2): K33_FD})
    ds["added_mass"][0, :, 2, 2] = A
    ds["radiation_damping"][0, :, 2, 2] = B
    rec = heave_record(fit(ds, method="fdi"))
    assert int(rec["radiation_model_order"]) == 2
    assert float(rec["radiation_model_r2_A"]) >= 0.999
    assert float(rec["radiation_model_r2_B"]) >= 0.999
    poles = rec["radiation_model_poles"].values[:2]
    for p in np.roots(K33_FD[1]):
        assert np.min(np.abs(poles - p)) <= 0.03 * abs(p)                   # 9.2 test 3: a few percent


# -- 9.2 test 1: exact recovery at the true order ---------------------------------------------
@pytest.mark.parametrize("tf, diagonal", [(K33_FD, True), (K35_FD, False), (K55_FD, True)])
def test_true_order_recovers_coefficients(tf, diagonal):
    A, B = samples(tf, OMEGA)
    data = fdi.KernelData(OMEGA, A, B, A33_INF)
    n = len(tf[1]) - 1
    # K55_FD with its published four-digit coefficients is itself slightly non-passive (9.2 test 5):
    # recovering it exactly needs the passivity repair off
    res = fdi.select_order(data, diagonal=diagonal, order=n, enforce_passivity=False)
    num, den = monic(tf)
    got_num = res.chosen.model.numerator()[::-1]          # descending, trailing 0 = zero at s = 0
    got_den = res.chosen.model.denominator()[::-1]
    np.testing.assert_allclose(got_den, den, rtol=1e-8)
    np.testing.assert_allclose(got_num, num, rtol=1e-8, atol=1e-8 * np.abs(num).max())
    auto = fdi.select_order(data, diagonal=diagonal)
    assert auto.chosen.order <= n
    assert auto.chosen.r2_A >= 0.99 and auto.chosen.r2_B >= 0.99


# -- 9.2 test 2: A(inf) unknown ---------------------------------------------------------------
def test_unknown_ainf_profile_recovers_ainf_and_stays_strictly_proper():
    A, B = samples(K33_FD, OMEGA, A33_INF)
    data = fdi.KernelData(OMEGA, A, B, np.nan)
    info = ainf.profile(data, 2)
    assert info["ainf"] == pytest.approx(A33_INF, rel=1e-8)
    # the published biproper R/Q fit recovers it too on exact data, with c_{n-1} = 0 to round-off
    a_pub, model_pub, c_drop = ainf.mss_model(data, 2)
    assert a_pub == pytest.approx(A33_INF, rel=1e-8)
    assert abs(c_drop) <= 1e-10 * abs(a_pub)                   # (units of added mass)
    # on noisy data the biproper fit's c_{n-1} is no longer zero (a feed-through MSS drops)
    An, Bn = noisy(K33_FD)
    noisy_data = fdi.KernelData(OMEGA, An, Bn, np.nan)
    _, model_noisy, c_noisy = ainf.mss_model(noisy_data, 2)
    assert abs(c_noisy) > 1e-4 * abs(a_pub)
    for d in (data, noisy_data):
        fitted = fdi.select_order(d, diagonal=True, fitter=ainf.profile_fitter(
            d, diagonal=True, grid=fdi.check_grid(OMEGA.min(), OMEGA.max(), OMEGA)))
        m = fitted.chosen.model
        N, D = m.numerator(), m.denominator()
        assert N[0] == 0.0 and N.size == D.size - 1        # K(0) = 0, relative degree 1
        assert fitted.chosen.ainf_info["ainf"] == pytest.approx(A33_INF, rel=1e-2)


# -- 9.2 test 4: exact identities ---------------------------------------------------------------
def test_k33_exact_identities():
    m = from_physical(*K33_FD, omega_n=2.5, kappa=1e7)
    poles = m.poles()
    assert sorted(np.round(poles.imag, 4)) == [-0.3330, 0.3330]
    assert np.allclose(np.round(poles.real, 4), -0.3129)
    assert m.K0plus() == pytest.approx(k, rel=1e-12)
    assert m.A0_minus_Ainf() == pytest.approx(1.496e8, rel=1e-3)
    assert m.A0_minus_Ainf() == pytest.approx(k / q0, rel=1e-12)
    w = np.array([0.2, 0.5, 1.0, 2.0])
    B_formula = k * q1 * w ** 2 / ((q0 - w ** 2) ** 2 + (q1 * w) ** 2)
    A_formula = k * (q0 - w ** 2) / ((q0 - w ** 2) ** 2 + (q1 * w) ** 2)
    K = kernel(K33_FD, w)
    np.testing.assert_allclose(K.real, B_formula, rtol=1e-12)
    np.testing.assert_allclose(K.imag / w, A_formula, rtol=1e-12)


def B33(w):
    return k * q1 * w ** 2 / ((q0 - w ** 2) ** 2 + (q1 * w) ** 2)


def test_kramers_kronig_reproduces_added_mass():
    nu = np.linspace(0.0, 2.5, 1251)[1:]                 # uniform, d omega = 0.002 rad/s
    w = np.array([0.2, 0.5, 1.0, 2.0])
    expected = k * (q0 - w ** 2) / ((q0 - w ** 2) ** 2 + (q1 * w) ** 2)
    np.testing.assert_allclose(kk_transform(nu, B33(nu), w), expected, rtol=1e-4)


def test_impulse_response_and_tail():
    nu = np.linspace(0.0, 2.5, 1251)[1:]
    t = np.linspace(0, 60, 1201)
    sigma, wd = 0.3129, 0.3330
    wd = np.sqrt(q0 - (q1 / 2) ** 2)                       # 0.33300...; the spec's value to 4 digits
    exact = k * np.exp(-sigma * t) * (np.cos(wd * t) - (sigma / wd) * np.sin(wd * t))
    got = hankel.impulse_response(nu, B33(nu), t)
    assert np.abs(got - exact).max() <= 1e-3 * np.abs(exact).max()
    no_tail = hankel.impulse_response(nu, B33(nu), [0.0], tail=False)[0]
    deficit = k - no_tail
    expected = 2 / np.pi * quad(B33, 2.5, np.inf, limit=200)[0]
    assert deficit == pytest.approx(expected, rel=0.01)
    # at t = 0 the tail beta / omega^2 above Omega adds exactly (2/pi) B(Omega) Omega
    with_tail = hankel.impulse_response(nu, B33(nu), [0.0])[0]
    assert abs((with_tail - no_tail) - 2 / np.pi * B33(2.5) * 2.5) < 1e-9 * k


# -- 9.2 test 5: negative controls ----------------------------------------------------------
def test_passivity_checker_flags_realisation_theory_k33():
    grid = fdi.check_grid(0.05, 2.5)
    out = passivity.check_transfer_function(*K33_TD, grid)
    assert not out["passive"]
    assert not out["zero_at_origin"] and out["K0"] > 0                      # violates P2
    re_low = kernel(K33_TD, [1e-5]).real[0]
    assert re_low == pytest.approx(-0.0524e7 / 0.2, rel=1e-3)               # Re K(i0) < 0
    assert out["rhp_zeros"].size == 1
    assert out["rhp_zeros"][0].real == pytest.approx(0.0524 / 3.4522, rel=1e-9)   # +0.0152
    assert round(out["rhp_zeros"][0].real, 4) == 0.0152
    # the published K55_FD is slightly non-passive below about 0.13 rad/s (~0.2 % of its peak)
    k55 = passivity.check_transfer_function(*K55_FD, grid)
    assert not k55["passive"] and 1e-3 < k55["violation"] < 3e-3 and k55["omega_at_min"] < 0.13
    assert passivity.check_transfer_function(*K33_FD, grid)["passive"]


def test_exact_passivity_test_against_dense_grid():
    for tf, expected in ((K33_FD, True), (K55_FD, False), (K35_FD, True)):
        m = from_physical(*tf, omega_n=2.5)
        assert passivity.exact_test(m.p, m.q) is expected
    # n = 2: passive iff p0 and q1 have the same sign
    assert passivity.exact_test(np.array([1.0]), np.array([0.2, 0.6, 1.0]))
    assert not passivity.exact_test(np.array([-1.0]), np.array([0.2, 0.6, 1.0]))


# -- 9.2 test 6: realisation route ----------------------------------------------------------
def test_hankel_realisation_of_k33():
    nu = np.linspace(0.0, 2.5, 1251)[1:]
    res = hankel.realise(nu, B33(nu))
    assert res.order == 2
    lam = np.linalg.eigvals(res.A)
    for p in np.roots(K33_FD[1]):
        assert np.min(np.abs(lam - p)) <= 0.01 * abs(p)
    assert res.K0_after_repair <= 1e-9
    assert abs(res.C @ np.linalg.solve(res.A, res.B)) <= 1e-9 * k


def test_normalised_model_round_trip():
    m = from_physical(*K55_FD, omega_n=2.5, kappa=3e11)
    w = np.geomspace(0.01, 30, 50)
    np.testing.assert_allclose(m.response(w), kernel(K55_FD, w), rtol=1e-12)
    assert isinstance(m, RationalModel) and m.order == 3
