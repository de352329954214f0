"""The MSS supply vessel (ShipX VERES, strip theory, no A(inf)); issue 5 item 4.

``test_supply_from_veres``: hydro2vessel's own import of the ShipX run with the strip-theory surge
estimate (the completion step of the VERES issue). ``test_supply_from_mss_arrays``: the same
checks on MSS's own conversion of the run (``supply.mat``, with MSS's Soding surge terms, 13/15
as "no data" and A(inf) missing), an independent input of the same vessel.
"""

import numpy as np
import pytest
import scipy.io

from conftest import sample
from fitting_helpers import supply_from_mss
from hydro2vessel.fitting import fit, radiation_state_space
from hydro2vessel.fitting.report import load_report
from hydro2vessel.fitting.statespace import frequency_response

DOFS = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]


def check_supply(out, *, surge_estimated, surge_couplings="no data"):
    sel = out.isel(forward_speed=0)
    rep = {r["pair_label"]: r for r in load_report(out)["speeds"][0]["couplings"]}
    for d in DOFS:
        label = f"{d}-{d}"
        assert str(sel["radiation_model_status"].sel(coupling=label).values) == "fitted", label
        assert int(sel["radiation_model_stable"].sel(coupling=label)) == 1
        assert int(sel["radiation_model_passive"].sel(coupling=label)) == 1
        assert float(sel["radiation_model_r2_A"].sel(coupling=label)) >= 0.98, label
        assert float(sel["radiation_model_r2_B"].sel(coupling=label)) >= 0.98, label
        assert int(sel["radiation_model_ainf_estimated"].sel(coupling=label)) == 1
        assert rep[label]["ainf_source"] == "estimated:fdi"
    for label in ("Surge-Heave", "Surge-Pitch", "Heave-Surge", "Pitch-Surge"):
        assert str(sel["radiation_model_status"].sel(coupling=label).values) == surge_couplings
    if surge_estimated:
        assert "data_estimated" in rep["Surge-Surge"]
    assert out.attrs["added_mass_infinite_frequency_source"] == "estimated:fdi"
    ainf = out["added_mass_infinite_frequency"].values[0]
    assert np.all(np.isfinite(np.diag(ainf))) and np.all(np.diag(ainf) > 0)
    A, B, C = radiation_state_space(out, 0)
    assert np.all(np.linalg.eigvals(A).real < 0)
    w = np.union1d(np.linspace(0, 10 * float(out.omega.max()), 4001), np.geomspace(1e-3, 30, 1000))
    K = frequency_response(A, B, C, w)
    Bd = out["radiation_damping"].values[0]
    for i in range(6):
        assert K[:, i, i].real.min() >= -1e-6 * np.nanmax(Bd[:, i, i]), i
    return ainf


def test_supply_from_mss_arrays():
    out = fit(supply_from_mss(sample("mss-supply-shipx", "mss-reference", "supply.mat")), method="fdi")
    ainf = check_supply(out, surge_estimated=True)
    # report (not assert) the difference from MSS's own A(inf) estimates
    ma = scipy.io.loadmat(sample("mss-supply-shipx", "mss-reference", "supplyABC.mat"),
                          simplify_cells=True)["vesselABC"]["MA"]
    diff = {d: float(ainf[i, i] / ma[i, i] - 1) for i, d in enumerate(DOFS)}
    print("A_ii(inf) relative to MSS's MA:", {d: f"{v:+.1%}" for d, v in diff.items()})


def _mss_response(cell_A, cell_B, cell_C, w):
    A = np.atleast_2d(cell_A)
    return np.array([np.atleast_1d(cell_C).ravel() @ np.linalg.solve(1j * x * np.eye(A.shape[0]) - A,
                                                                       np.atleast_1d(cell_B).ravel()) for x in w])


def test_lonely_lowest_frequency_is_dropped_as_mss_did():
    """The supply run has one frequency (0.105 rad/s) far below a dense grid (0.21 .. 3.14 rad/s).
    hydro2vessel drops it as a lonely end point inconsistent with the rest. The independent
    evidence: MSS's own heave model (supplyABC.mat, its interactive FDI) reproduces A33 on
    0.21 .. 3.14 rad/s but not at 0.105 rad/s, i.e. MSS's user left that point out too."""
    ds = supply_from_mss(sample("mss-supply-shipx", "mss-reference", "supply.mat"))
    out = fit(ds, method="fdi", couplings=["3-3", "4-4", "5-5"])
    removed = load_report(out)["speeds"][0]["removed"]
    assert removed[0]["omega"] == pytest.approx(0.1047198) and "lonely" in removed[0]["reason"]
    abc = scipy.io.loadmat(sample("mss-supply-shipx", "mss-reference", "supplyABC.mat"),
                           simplify_cells=True)["vesselABC"]
    w = ds.omega.values
    K = _mss_response(abc["Ar"][2][2], abc["Br"][2][2], abc["Cr"][2][2], w)
    A_mss = abc["MA"][2, 2] + K.imag / w
    A = ds["added_mass"].values[0, :, 2, 2]
    rel = np.abs(A_mss - A) / np.abs(A - abc["MA"][2, 2]).max()
    assert rel[0] > 0.5 and rel[1:].max() < 0.1


def test_supply_from_veres():
    import hydro2vessel as h2v

    ds = h2v.read(sample("mss-supply-shipx", "input.re7"), surge_estimate="soding")
    assert np.isfinite(ds["radiation_damping"].isel(forward_speed=0).values[..., 0, 0]).all()
    # the surge estimate sets A13 = A15 = 0 (a recorded model assumption, as MSS): nothing to fit
    check_supply(fit(ds, method="fdi"), surge_estimated=True, surge_couplings="skipped: negligible")
