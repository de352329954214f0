"""Figures of a run show motion, not numerical noise, and the wave-frequency band of every
response (issue 16)."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from hydro2vessel import plotting

DOFS = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]


@pytest.fixture(scope="module")
def run():
    """Head seas: heave and pitch respond, roll is numerical noise (+-2e-7 deg), surge has a slow
    drift 30 times the variance of its wave-frequency motion."""
    rng = np.random.default_rng(3)
    w = np.linspace(0.4, 1.4, 60) + rng.uniform(0, 0.01, 60)
    a = 0.2 * np.exp(-((w - 0.8) / 0.2) ** 2)
    eps = rng.uniform(0, 2 * np.pi, w.size)
    t = np.arange(0.0, 3600.0, 0.5)
    zeta = (a[None, :] * np.cos(w[None, :] * t[:, None] + eps[None, :])).sum(axis=1)
    eta = np.zeros((t.size, 6))
    eta[:, 0] = 0.3 * zeta + 2.0 * np.sin(0.01 * t)      # wave-frequency surge plus a slow drift
    eta[:, 2] = -0.9 * zeta
    eta[:, 3] = np.radians(2e-7) * np.sin(0.9 * t)       # noise: +-2e-7 deg
    eta[:, 4] = 0.01 * zeta
    table = np.stack([w, np.zeros_like(w), a, eps, w**2 / 9.81], axis=1)
    return xr.Dataset({"eta": (("time", "dof"), eta), "wave_elevation": (("time",), zeta),
                       "components": (("component", "field"), table)},
                      coords={"time": t, "dof": DOFS, "field": ["omega", "direction", "amplitude", "phase", "wavenumber"]},
                      attrs={"T_ramp": 0.0})


def _axis(fig, gid):
    return next(ax for ax in fig.axes if ax.get_gid() == gid)


def test_noise_is_drawn_as_no_motion(run):
    fig = plotting.timeseries(run)
    roll = _axis(fig, "timeseries/eta/Roll")
    assert np.all(roll.get_lines()[0].get_ydata() == 0) and roll.get_ylim() == (-1.0, 1.0)
    assert any("no motion" in text.get_text() and "1e-05 deg" in text.get_text() for text in roll.texts)
    # negative control: a real signal is drawn as it is
    pitch = _axis(fig, "timeseries/eta/Pitch")
    np.testing.assert_allclose(pitch.get_lines()[0].get_ydata(), np.degrees(run["eta"].values[:, 4]))
    assert not pitch.texts


def test_response_spectra_are_scaled_to_the_wave_band(run):
    fig = plotting.spectrum(run, ["Surge", "Heave"])
    surge, heave = _axis(fig, "spectrum/eta/Surge"), _axis(fig, "spectrum/eta/Heave")
    w, S = surge.get_lines()[0].get_data()
    band = (w > 0.5) & (w < 1.2)
    assert S.max() > 10 * S[band].max()                   # the drift peak dominates the raw spectrum
    assert surge.get_ylim()[1] == pytest.approx(1.15 * S[(w >= 0.8 * 0.4) & (w <= 1.2 * 1.41)].max(), rel=0.05)
    assert any("off scale" in text.get_text() for text in surge.texts)
    assert not heave.texts                                  # nothing cut where the band dominates
