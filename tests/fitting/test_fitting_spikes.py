"""Wild points, irregular frequencies and the automatic band (fluid-memory.md 3.3-3.4; issue 5 item 5)."""

import numpy as np
import pytest

from hydro2vessel.fitting import fit, radiation_state_space, spikes
from hydro2vessel.fitting.report import load_report
from hydro2vessel.fitting.statespace import frequency_response


@pytest.fixture(scope="module")
def clean_fit(tanker):
    return fit(tanker, method="fdi")


def _bumped(tanker, j, height=0.3):
    """A narrow bump (Gaussian, half the local spacing wide) of ``height`` in B33 at omega_j."""
    ds = tanker.copy(deep=True)
    w = ds.omega.values
    bump = 1 + height * np.exp(-((w - w[j]) / (0.5 * (w[j + 1] - w[j]))) ** 2)
    ds["radiation_damping"][0, :, 2, 2] = ds["radiation_damping"][0, :, 2, 2] * bump
    return ds


def test_spike_in_b33_near_the_top_is_detected_and_the_fit_unchanged(tanker, clean_fit):
    rep_clean = load_report(clean_fit)["speeds"][0]
    lo, hi = rep_clean["band"]
    j = 41                                          # 1.96 rad/s; the fitted band ends at 2.94 rad/s
    assert tanker.omega.values[j] > lo + 0.6 * (hi - lo)
    spiked = fit(_bumped(tanker, j), method="fdi")
    removed = load_report(spiked)["speeds"][0]["removed"]
    assert {"omega": pytest.approx(float(tanker.omega.values[j])), "coupling": "Heave-Heave",
            "reason": "wild point in B"} in removed
    assert rep_clean["removed"] == []                # nothing flagged on the clean data inside the band
    w = tanker.omega.values
    w = w[(w >= lo) & (w <= hi)]
    K0 = frequency_response(*radiation_state_space(clean_fit, 0), w)
    K1 = frequency_response(*radiation_state_space(spiked, 0), w)
    for i in range(6):
        assert np.abs(K1[:, i, i] - K0[:, i, i]).max() <= 0.01 * np.abs(K0[:, i, i]).max(), i


def test_erratic_top_end_cuts_the_band(clean_fit, tanker):
    rep = load_report(clean_fit)["speeds"][0]
    # WAMIT's tanker data scatter wildly above ~3 rad/s (B33 = -4e7 at 3.93 rad/s): cut off, listed
    assert rep["band"][1] < 3.2 and rep["band"][1] >= 2.5
    assert "erratic" in rep["band_note"]
    assert float(tanker.radiation_damping.values[0, :, 2, 2].min()) < 0      # the premise


def test_user_band_and_exclusions_override_detection(tanker):
    out = fit(tanker, method="fdi", couplings=["3-3"], omega_range=(0.2, 2.0),
              exclude_frequencies=[tanker.omega.values[30]])
    rep = load_report(out)["speeds"][0]
    heave = next(r for r in rep["couplings"] if r["pair_label"] == "Heave-Heave")
    assert heave["band"][0] >= 0.2 and heave["band"][1] <= 2.0
    assert rep["removed"] == [{"omega": pytest.approx(float(tanker.omega.values[30])), "coupling": "all",
                               "reason": "excluded by the user"}]


def test_detector_on_smooth_data_flags_nothing():
    w = np.geomspace(0.05, 3.0, 60)
    s = 1j * w
    K = 3.124e7 * s / (s ** 2 + 0.6258 * s + 0.2088)
    A, B = K.imag / w, K.real
    c = spikes.clean(w, A[None], B[None], np.array([True]), ["33"])
    assert c.removed == [] and c.band_note is None and c.keep.all()
    # one wild point (20 % in B) in the middle is flagged; the strongest-neighbour rule keeps the rest
    B2 = B.copy()
    B2[25] *= 1.2
    c2 = spikes.clean(w, A[None], B2[None], np.array([True]), ["33"])
    assert [(r["omega"], r["reason"]) for r in c2.removed] == [(pytest.approx(w[25]), "wild point in B")]
