"""Behaviour of the identification (fluid-memory.md 9.4, 9.1, 1.3) on synthetic kernels whose true
transfer functions are known."""

import json

import numpy as np
import pytest
import xarray as xr

from fitting_helpers import A33_INF, K33_FD, dataset, heave_pitch_dataset, kernel, samples
from hydro2vessel.fitting import fdi, fit, radiation_state_space
from hydro2vessel.fitting.report import load_report
from hydro2vessel.fitting.statespace import frequency_response

OMEGA = np.linspace(0.05, 2.5, 50)


def record(ds, label):
    rep = load_report(ds)
    return next(r for r in rep["speeds"][0]["couplings"] if r["pair_label"] == label)


def test_order_rule_either_versus_both():
    # K33 plus a second, weaker mode at 1.8 rad/s: A is matched at order 2, B needs order 4
    eps, wr, z = 0.2, 1.8, 0.1
    extra = (np.array([eps * 3.124e7 * 2 * z * wr, 0.0]), [1.0, 2 * z * wr, wr ** 2])
    s = 1j * OMEGA
    K = kernel(K33_FD, OMEGA) + np.polyval(extra[0], s) / np.polyval(extra[1], s)
    data = fdi.KernelData(OMEGA, A33_INF + K.imag / OMEGA, K.real, A33_INF)
    both = fdi.select_order(data, diagonal=True, rule="both")
    either = fdi.select_order(data, diagonal=True, rule="either")
    at2 = both.tried[0]
    assert at2["order"] == 2 and at2["r2_A"] >= 0.99 > at2["r2_B"]
    assert either.chosen.order == 2
    assert both.chosen.order == 4 and both.chosen.r2_B >= 0.99
    assert both.order_rule == "both" and either.order_rule == "either"


def test_stability_enforced_by_reflection_and_refit():
    A, B = samples(K33_FD, OMEGA)
    rng = np.random.default_rng(0)
    Bn = B * (1 + 0.01 * rng.standard_normal(OMEGA.size))
    An = A33_INF + (A - A33_INF) * (1 + 0.01 * rng.standard_normal(OMEGA.size))
    data = fdi.KernelData(OMEGA, An, Bn, A33_INF)
    # a deliberately too high order (true: 2) on noisy data: SK's best iterate has an unstable pole
    norm = fdi.normalise(data)
    sk = fdi.sanathanan_koerner(norm, 5)
    assert np.any(np.roots(sk.q[::-1]).real > 0)
    res = fdi.select_order(data, diagonal=True, order=5)
    c = res.chosen
    assert c.n_reflected > 0 and c.r2_before_stabilisation is not None
    assert c.stable and np.all(c.model.poles().real < 0)
    assert c.r2_A >= 0.99 and c.r2_B >= 0.99 and c.passive


def test_passivity_repair_keeps_thresholds():
    A, B = samples(K33_FD, OMEGA)
    B = B.copy()
    B[:4] -= 0.005 * B.max()                     # a small negative bias at the lowest frequencies
    data = fdi.KernelData(OMEGA, A, B, A33_INF)
    grid = fdi.check_grid(OMEGA.min(), OMEGA.max(), OMEGA)
    raw = fdi.fit_order(data, 3, diagonal=True, grid=grid, enforce_passivity=False)
    assert raw.violation > 1e-4                  # the unconstrained fit is not passive
    res = fdi.select_order(data, diagonal=True, order=3)
    c = res.chosen
    assert c.passivity_repair == "numerator-qp"
    assert c.violation <= 1e-6 and c.passive
    w = np.geomspace(OMEGA.min() / 100, OMEGA.max() * 100, 20000)   # a grid of its own
    assert c.model.real_part(w).min() >= -1e-6 * B.max()
    assert c.r2_A >= 0.99 and c.r2_B >= 0.99


def test_negligible_coupling_is_skipped_and_reported():
    A = np.zeros((OMEGA.size, 6, 6))
    B = np.zeros((OMEGA.size, 6, 6))
    ainf = np.zeros((6, 6))
    A[:, 2, 2], B[:, 2, 2] = samples(K33_FD, OMEGA)
    ainf[2, 2] = A33_INF
    # roll: damping at 1e-6 of heave's (after the L^2 scaling of a rotational entry)
    L = 300.0
    A[:, 3, 3], B[:, 3, 3] = samples(K33_FD, OMEGA, 0.0)
    A[:, 3, 3] *= 1e-6 * L ** 2
    B[:, 3, 3] *= 1e-6 * L ** 2
    ds = fit(dataset(OMEGA, A, B, ainf=ainf, Lpp=L), method="fdi")
    roll = record(ds, "Roll-Roll")
    assert roll["status"] == "skipped: negligible"
    assert roll["significance"]["B_relative"] == pytest.approx(1e-6, rel=1e-6)
    assert str(ds["radiation_model_status"].sel(coupling="Roll-Roll").values[0]) == "skipped: negligible"
    assert record(ds, "Heave-Heave")["status"] == "fitted"
    Ar, Br, Cr = radiation_state_space(ds, 0)
    K = frequency_response(Ar, Br, Cr, OMEGA)
    assert np.all(K[:, 3, :] == 0) and np.all(K[:, :, 3] == 0)        # K^ identically 0 there


def test_spike_in_A_and_B_is_removed_and_fit_unchanged():
    clean = fit(heave_pitch_dataset(OMEGA, {(2, 2): K33_FD}), method="fdi")
    spiked_ds = heave_pitch_dataset(OMEGA, {(2, 2): K33_FD})
    j = 30
    spiked_ds["radiation_damping"][0, j, 2, 2] *= 1.3
    spiked_ds["added_mass"][0, j, 2, 2] += 0.3 * abs(float(spiked_ds["added_mass"][0, j, 2, 2]) - A33_INF)
    spiked = fit(spiked_ds, method="fdi")
    removed = load_report(spiked)["speeds"][0]["removed"]
    assert [r["omega"] for r in removed] == [pytest.approx(OMEGA[j])]
    assert load_report(clean)["speeds"][0]["removed"] == []
    for name in ("radiation_model_numerator", "radiation_model_denominator"):
        a = clean[name].sel(coupling="Heave-Heave").values
        b = spiked[name].sel(coupling="Heave-Heave").values
        np.testing.assert_allclose(b, a, rtol=1e-6, atol=1e-6 * np.abs(a).max())


def _strip_times(text: str):
    def strip(x):
        if isinstance(x, dict):
            return {k: strip(v) for k, v in x.items() if k != "time_s"}
        if isinstance(x, list):
            return [strip(v) for v in x]
        return x
    return strip(json.loads(text))


def test_identical_input_gives_identical_output():
    ds = heave_pitch_dataset(OMEGA, {(2, 2): K33_FD, (2, 4): (1e9 * np.array([1.209, 0.3973, 0.0]),
                                                                [1.0, 2.954, 1.149, 0.2478])})
    a, b = fit(ds, method="fdi"), fit(ds, method="fdi")
    # every number bit-identical; only the wall-clock times of the report (and history) differ
    for name in a.variables:
        assert a[name].dtype == b[name].dtype
        np.testing.assert_array_equal(a[name].values, b[name].values)
    assert _strip_times(a.attrs["radiation_model_report"]) == _strip_times(b.attrs["radiation_model_report"])


def test_structure_of_every_model():
    ds = fit(heave_pitch_dataset(OMEGA, {(2, 2): K33_FD, (2, 4): (1e9 * np.array([1.209, 0.3973, 0.0]),
                                                                  [1.0, 2.954, 1.149, 0.2478]),
                                         (4, 4): (1e11 * np.array([2.931, 0.902, 0.0]),
                                                  [1.0, 1.974, 0.8207, 0.2819])}), method="fdi")
    sel = ds.isel(forward_speed=0)
    for label in ("Heave-Heave", "Heave-Pitch", "Pitch-Pitch"):
        n = int(sel["radiation_model_order"].sel(coupling=label))
        num = sel["radiation_model_numerator"].sel(coupling=label).values
        den = sel["radiation_model_denominator"].sel(coupling=label).values
        assert num[0] == 0.0                                   # K(0) = 0 exactly
        assert den[n] == 1.0 and np.all(den[n + 1:] == 0)       # Q monic, degree n
        assert num[n - 1] != 0 and np.all(num[n:] == 0)        # deg sP = n - 1
        assert np.all(sel["radiation_model_poles"].sel(coupling=label).values[:n].real < 0)
    A, B, C = radiation_state_space(ds, 0)
    K = frequency_response(A, B, C, OMEGA)
    K0 = C @ np.linalg.solve(A, B)
    assert np.abs(K0).max() <= 1e-12 * np.abs(K).max()
    np.testing.assert_allclose(K[:, 2, 4], K[:, 4, 2], rtol=1e-13)   # the symmetric copy
    for name in ("radiation_model_numerator", "radiation_model_denominator", "radiation_model_poles"):
        np.testing.assert_array_equal(sel[name].sel(coupling="Heave-Pitch").values,
                                      sel[name].sel(coupling="Pitch-Heave").values)
    assert "radiation_model_D" not in ds                           # D_r = 0: no feed-through at all


def test_every_forward_speed_is_fitted_with_b_infinity():
    """U > 0: K_U = B - B_inf + i omega (A - A_inf), one model per speed (1.3)."""
    A0, B0 = samples(K33_FD, OMEGA)
    A = np.zeros((2, OMEGA.size, 6, 6))
    B = np.zeros((2, OMEGA.size, 6, 6))
    A[:, :, 2, 2] = A0
    B[0, :, 2, 2] = B0
    binf = 2.0e6
    B[1, :, 2, 2] = 0.8 * B0 + binf              # another kernel at speed, plus B(inf)
    A[1, :, 2, 2] = A33_INF + 0.8 * (A0 - A33_INF)
    ainf = np.zeros((2, 6, 6))
    ainf[:, 2, 2] = A33_INF
    Binf = np.zeros((2, 6, 6))
    Binf[1, 2, 2] = binf
    from hydro2vessel.dataset import CANONICAL_ATTRS, build_dataset, dof_labels
    ds = build_dataset(omega=OMEGA, wave_direction=[np.pi], forward_speed=[0.0, 5.0], dofs=dof_labels(),
                       data={"added_mass": A, "radiation_damping": B, "added_mass_infinite_frequency": ainf,
                             "radiation_damping_infinite_frequency": Binf, "Lpp": np.float64(300)},
                       attrs=dict(CANONICAL_ATTRS, reference_point_name="CO"))
    out = fit(ds, method="fdi")
    for s, factor in ((0, 1.0), (1, 0.8)):
        rec = out.isel(forward_speed=s).sel(coupling="Heave-Heave")
        assert int(rec["radiation_model_order"]) == 2
        num = rec["radiation_model_numerator"].values
        assert num[1] == pytest.approx(factor * 3.124e7, rel=1e-6)
        Ar, Br, Cr = radiation_state_space(out, s)
        K = frequency_response(Ar, Br, Cr, OMEGA)[:, 2, 2]
        np.testing.assert_allclose(K, factor * kernel(K33_FD, OMEGA), rtol=1e-6)
    rep = load_report(out)
    assert rep["speeds"][1]["binf_source"] == "dataset"
    assert out["radiation_model_states"].values.tolist() == [2, 2]


def test_save_load_round_trip(tmp_path):
    import hydro2vessel as h2v
    ds = fit(heave_pitch_dataset(OMEGA, {(2, 2): K33_FD}), method="fdi")
    h2v.save(ds, tmp_path / "fit.nc")
    xr.testing.assert_identical(h2v.load(tmp_path / "fit.nc"), ds)
