"""The MSS tanker (WAMIT, A(inf) and A(0) computed by WAMIT): fluid-memory models for every
coupling MSS identifies, checked against the data and the physical identities (issue 5 items 2,
3, 6; fluid-memory.md 9.1, 9.3)."""

import json

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

import hydro2vessel as h2v
from hydro2vessel.fitting import fit, kramers_kronig, radiation_state_space
from hydro2vessel.fitting.report import load_report
from hydro2vessel.fitting.statespace import frequency_response

MSS_COUPLINGS = ["Surge-Surge", "Surge-Heave", "Surge-Pitch", "Sway-Sway", "Sway-Roll", "Sway-Yaw",
                 "Heave-Heave", "Heave-Pitch", "Roll-Roll", "Roll-Yaw", "Pitch-Pitch", "Yaw-Yaw"]
DIAGONAL = [c for c in MSS_COUPLINGS if c.split("-")[0] == c.split("-")[1]]


@pytest.fixture(scope="module")
def fitted(tanker):
    return fit(tanker, method="fdi")


@pytest.fixture(scope="module")
def grid(tanker):
    """0 to 10 x the highest data frequency, linear, plus a log-spaced part for the low end."""
    top = 10 * float(tanker.omega.max())
    return np.union1d(np.linspace(0.0, top, 6001), np.geomspace(1e-4, top, 2000))


def test_every_mss_coupling_fitted_stable_with_zero_at_origin(fitted):
    sel = fitted.isel(forward_speed=0)
    for label in MSS_COUPLINGS:
        assert str(sel["radiation_model_status"].sel(coupling=label).values) == "fitted", label
        n = int(sel["radiation_model_order"].sel(coupling=label))
        poles = sel["radiation_model_poles"].sel(coupling=label).values[:n]
        assert np.all(poles.real < 0), label
        assert sel["radiation_model_numerator"].sel(coupling=label).values[0] == 0.0   # K(0) = 0
        assert int(sel["radiation_model_stable"].sel(coupling=label)) == 1
    # the other upper-triangle entries of this xz-symmetric hull are zero in the data: skipped
    statuses = {str(c): str(v) for c, v in zip(sel.coupling.values, sel["radiation_model_status"].values)}
    assert statuses["Surge-Sway"] == "skipped: negligible" and statuses["Heave-Surge"].startswith("copied")
    A, B, C = radiation_state_space(fitted, 0)
    K = frequency_response(A, B, C, fitted.omega.values)
    assert np.all(np.linalg.eigvals(A).real < 0)
    assert np.abs(C @ np.linalg.solve(A, B)).max() <= 1e-9 * np.abs(K).max()   # P2 for the MIMO model


def test_diagonal_r2(fitted):
    sel = fitted.isel(forward_speed=0)
    for label in DIAGONAL:
        assert float(sel["radiation_model_r2_A"].sel(coupling=label)) >= 0.99, label
        assert float(sel["radiation_model_r2_B"].sel(coupling=label)) >= 0.99, label


def test_quality_measured_independently(fitted, tanker):
    """R^2 recomputed here from the assembled model and the raw data on the reported band."""
    A, B, C = radiation_state_space(fitted, 0)
    rep = load_report(fitted)["speeds"][0]
    lo, hi = rep["band"]
    w = tanker.omega.values
    inband = (w >= lo) & (w <= hi)
    K = frequency_response(A, B, C, w[inband])
    Bd = tanker.radiation_damping.values[0][inband]
    for i in range(6):
        Bi = Bd[:, i, i]
        r2 = 1 - np.sum((Bi - K[:, i, i].real) ** 2) / np.sum((Bi - Bi.mean()) ** 2)
        assert r2 >= 0.98, i


def test_diagonal_passive_up_to_ten_times_the_top_frequency(fitted, tanker, grid):
    A, B, C = radiation_state_space(fitted, 0)
    K = frequency_response(A, B, C, grid)
    Bdata = tanker.radiation_damping.values[0]
    for i in range(6):
        assert K[:, i, i].real.min() >= -1e-6 * np.nanmax(Bdata[:, i, i]), i


def test_assembled_model_passive_where_the_data_are(fitted, tanker, grid):
    A, B, C = radiation_state_space(fitted, 0)
    K = frequency_response(A, B, C, grid)
    H = 0.5 * (K + np.conj(np.swapaxes(K, 1, 2)))
    Bdata = tanker.radiation_damping.values[0]
    scale = 1 / np.sqrt(np.nanmax(np.abs(np.diagonal(Bdata, axis1=1, axis2=2)), axis=0))
    lam_model = np.linalg.eigvalsh(H * scale[None, :, None] * scale[None, None, :])[:, 0]
    # the data's B(omega) matrix, symmetrised and interpolated on the grid inside the data range
    w = tanker.omega.values
    Bsym = 0.5 * (Bdata + np.swapaxes(Bdata, 1, 2))
    inside = (grid >= w.min()) & (grid <= w.max())
    Bi = np.stack([[np.interp(grid[inside], w, Bsym[:, a, b]) for b in range(6)] for a in range(6)], axis=-1)
    Bi = np.moveaxis(Bi, 0, 1)
    lam_data = np.linalg.eigvalsh(Bi * scale[None, :, None] * scale[None, None, :])[:, 0]
    data_psd = lam_data >= 0
    assert data_psd.sum() > 0.5 * inside.sum()               # the premise: mostly PSD inside
    assert np.all(lam_model[inside][data_psd] >= -1e-6)
    # and outside the data range, where there is nothing to compare with, the model is PSD too
    assert np.all(lam_model[~inside] >= -1e-6)


def test_ainf_withheld_is_estimated_within_3_percent(tanker):
    withheld = tanker.copy(deep=True)
    withheld["added_mass_infinite_frequency"][:] = np.nan
    withheld.attrs["added_mass_infinite_frequency_source"] = "missing"
    out = fit(withheld, method="fdi", couplings=["1-1", "2-2", "3-3", "4-4", "5-5", "6-6"])
    est = out["added_mass_infinite_frequency"].values[0]
    true = tanker["added_mass_infinite_frequency"].values[0]
    for i in range(6):
        assert est[i, i] == pytest.approx(true[i, i], rel=0.03), i
    assert out.attrs["added_mass_infinite_frequency_source"] == "estimated:fdi"
    assert "profile" in json.loads(out.attrs["added_mass_infinite_frequency_estimator"])["method"]
    assert np.all(out["radiation_model_ainf_estimated"].sel(coupling="Heave-Heave").values == 1)


def test_kramers_kronig_estimate_and_consistency(tanker, fitted):
    kk = kramers_kronig(tanker)
    true = tanker["added_mass_infinite_frequency"].values[0]
    for i, dof in enumerate(["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]):
        label = f"{dof}-{dof}"
        est = float(kk["kk_added_mass_infinite_frequency"].sel(coupling=label)[0])
        assert est == pytest.approx(true[i, i], rel=0.03), label
        assert float(kk["kk_relative_error"].sel(coupling=label)[0]) < 0.1
    # inconsistent data: B halved leaves A unchanged, so the A-B consistency number must grow
    bad = tanker.copy(deep=True)
    bad["radiation_damping"][:] = 0.5 * bad["radiation_damping"]
    worse = kramers_kronig(bad)
    assert float(worse["kk_relative_error"].sel(coupling="Heave-Heave")[0]) > \
        3 * float(kk["kk_relative_error"].sel(coupling="Heave-Heave")[0])
    finding = [f for f in h2v.validate(tanker) if f.code == "kramers_kronig"]
    assert len(finding) == 1 and finding[0].level == "info"
    assert [f for f in h2v.validate(bad) if f.code == "kramers_kronig"][0].level == "warning"
    # the fitted dataset keeps the KK estimate as a diagnostic next to the A(inf) used
    rec = fitted.isel(forward_speed=0).sel(coupling="Heave-Heave")
    assert float(rec["radiation_model_ainf_kramers_kronig"]) == pytest.approx(true[2, 2], rel=0.03)
    assert int(rec["radiation_model_ainf_estimated"]) == 0


def test_hankel_route_stable_and_reported_next_to_fdi(tanker):
    out = fit(tanker, method="hankel")
    rep = load_report(out)
    assert rep["method"] == "realisation-hankel"
    A, B, C = radiation_state_space(out, 0)
    assert np.all(np.linalg.eigvals(A).real < 0)
    recs = {r["pair_label"]: r for r in rep["speeds"][0]["couplings"]}
    for label in MSS_COUPLINGS:
        r = recs[label]
        assert r["status"] == "fitted" and r["stable"]
        assert r["K0"] <= 1e-9                                   # after the constrained refit of C
        assert "feedthrough_tustin" in r and np.isfinite(r["feedthrough_tustin"])
        assert r["fdi"]["K0"] == 0.0 and r["fdi"]["order"] >= 2  # FDI's figures next to them
    # the defects the route repairs are real on this data: K(0) != 0 and a Tustin feed-through
    assert max(recs[c]["K0_before_repair"] for c in MSS_COUPLINGS) > 1e-3
    assert max(abs(recs[c]["feedthrough_tustin_relative"]) for c in MSS_COUPLINGS) > 1e-3


def test_fitted_dataset_round_trips(fitted, tmp_path):
    h2v.save(fitted, tmp_path / "tanker_fit.nc")
    xr.testing.assert_identical(h2v.load(tmp_path / "tanker_fit.nc"), fitted)


def test_cli_fit(tanker, tmp_path):
    from hydro2vessel.cli import main

    src, out, rep = tmp_path / "tanker.nc", tmp_path / "out.nc", tmp_path / "report.json"
    h2v.save(tanker, src)
    result = CliRunner().invoke(main, ["fit", str(src), "-o", str(out), "--report", str(rep), "--method", "fdi",
                                       "--couplings", "3-3,3-5,5-5"])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert lines[0].split()[:6] == ["coupling", "order", "R2_A", "R2_B", "stable", "passive"]
    assert any(line.startswith("Heave-Pitch") for line in lines)
    assert "\r" not in result.output                            # no progress bar when piped
    report = json.loads(rep.read_text())
    assert {r["pair_label"] for r in report["speeds"][0]["couplings"] if r["status"] == "fitted"} == \
        {"Heave-Heave", "Heave-Pitch", "Pitch-Pitch"}
    assert "radiation_model_A" in h2v.load(out)
    bad = CliRunner().invoke(main, ["fit", str(src), "-o", str(tmp_path / "x.nc"), "--omega-range", "3,1"])
    assert bad.exit_code == 2 and "lower limit" in bad.output
    assert not (tmp_path / "x.nc").exists()


def test_mss_compat_reproduces_mss_choices(tanker):
    """mss_compat: the 'either' rule, no removal, no stabilisation or passivity repair (MSS only
    checks); the resulting frequency responses are compared with tankerABC.mat by
    benchmarks/fit.py (a report, not an assertion: MSS's band was chosen by hand)."""
    out = fit(tanker, method="fdi", mss_compat=True, omega_range=(0.03, 3.0))
    rep = load_report(out)
    speed = rep["speeds"][0]
    assert speed["removed"] == [] and speed["band_note"] is None
    recs = [r for r in speed["couplings"] if r["status"] == "fitted"]
    assert {r["order_rule"] for r in recs} == {"either"}
    assert all(r["passivity_repair"] == "none" and r["n_reflected"] == 0 for r in recs)
    assert all(r["method"] == "fdi-sk+mss-compat" for r in recs)
    # MSS does not enforce passivity: on this band some diagonal fits are not passive
    assert any(r["diagonal"] and not r["passive"] for r in recs)
