"""A run's problems are said on the terminal, not only in the output's attributes (issue 16)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import xarray as xr

from hydro2vessel.simulation.run_checks import RunWarning, excursions, warn_about_run

from conftest import fitted_dataset


def _run(omega, amplitude, x, y, psi_deg):
    t = np.arange(len(x), dtype=float)
    eta = np.zeros((t.size, 6))
    eta[:, 0], eta[:, 1], eta[:, 5] = x, y, np.radians(psi_deg)
    return xr.Dataset({"eta": (("time", "dof"), eta), "component_omega": ("component", np.asarray(omega, float)),
                       "component_amplitude": ("component", np.asarray(amplitude, float))},
                      coords={"time": t, "dof": ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]})


def _vessel(omega_min, omega_max, lpp=None):
    ds = xr.Dataset(coords={"omega": np.linspace(omega_min, omega_max, 20)})
    if lpp is not None:
        ds["Lpp"] = lpp
    return ds


def test_energy_outside_the_data_and_a_drifting_turning_vessel_are_warned_about():
    # 30 % of the variance above the data's 1.5 rad/s; 800 m of drift, 1100 deg of yaw
    omega = [0.5, 1.0, 2.0]
    a2 = np.array([0.35, 0.35, 0.30])
    out = _run(omega, np.sqrt(a2), np.linspace(0, 800, 50), np.zeros(50), np.linspace(0, 1100, 50))
    with pytest.warns(RunWarning) as caught:
        messages = warn_about_run(out, _vessel(0.2, 1.5, lpp=246.0))
    texts = [str(w.message) for w in caught]
    assert texts == messages and len(messages) == 3
    assert messages[0].startswith("30 % of the wave energy of the run lies outside the frequency range")
    assert "moved 800 m horizontally" in messages[1] and "yawed 1100 deg" in messages[2]
    assert excursions(out) == pytest.approx((800.0, 1100.0))


def test_a_quiet_run_gives_no_warning():
    out = _run([0.5, 1.0], [1.0, 1.0], 5 * np.sin(np.arange(50.0)), np.zeros(50), 2 * np.sin(np.arange(50.0)))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert warn_about_run(out, _vessel(0.2, 1.5, lpp=246.0)) == []


def test_simulate_warns_on_the_terminal_when_the_waves_lie_beyond_the_data():
    from hydro2vessel.simulation import simulate

    vessel = fitted_dataset("capytaine-cylinder")          # data up to 2.5 rad/s
    scenario = {"simulation": {"duration": 20.0, "time_step": 0.05},
                "waves": {"spectrum": "regular", "amplitude": 0.1, "omega": 3.0}}
    with pytest.warns(RunWarning, match=r"100 % of the wave energy of the run lies outside"):
        out = simulate(scenario, vessel)
    assert "outside the frequency range" in out.attrs["run_warnings"]
