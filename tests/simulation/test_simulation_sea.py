"""Sea-state model of the simulator (simulation.md §3): spectra, spreading, discretisation, seeds."""

from __future__ import annotations


import numpy as np
import pytest
from scipy.integrate import quad

from hydro2vessel.errors import Hydro2VesselError
from hydro2vessel.simulation import spectra, waves
from hydro2vessel.simulation.spectra import make_spectrum, moment


def test_pierson_moskowitz_forms_have_the_stated_variance():
    # (Hs, Tp): m0 = A / (4 B) = Hs^2/16 exactly; (Hs, T1) and (Hs, Tz) to their constants' precision
    assert moment(make_spectrum("pm", Hs=3.0, Tp=10.0)) == pytest.approx(9 / 16, rel=1e-6)
    assert moment(make_spectrum("ittc", Hs=3.0, T1=7.72)) == pytest.approx(9 / 16, rel=3e-3)
    assert moment(make_spectrum("bretschneider", Hs=3.0, Tz=7.10)) == pytest.approx(9 / 16, rel=8e-3)  # 123/(4 495)
    # fully developed PM from wind speed: Hs = 0.21 V^2 / g (the classical result)
    s = make_spectrum("pm", wind_speed=15.0)
    assert s.significant_wave_height == pytest.approx(0.21 * 15.0**2 / 9.80665, rel=0.01)


def test_jonswap_dnv_rule_normalisation_and_peak():
    assert spectra.dnv_gamma(3.0, 10.0) == 1.0        # r = 5.77
    assert spectra.dnv_gamma(4.0, 7.0) == 5.0         # r = 3.5
    assert spectra.dnv_gamma(4.0, 8.5) == pytest.approx(np.exp(5.75 - 1.15 * 4.25))
    w = np.linspace(0.05, 4, 2000)
    # gamma = 1 is Pierson-Moskowitz
    np.testing.assert_allclose(make_spectrum("jonswap", Hs=3, Tp=10, gamma=1)(w),
                               make_spectrum("pm", Hs=3, Tp=10)(w), rtol=1e-12)
    for gamma in (1.0, 2.0, 3.3, 5.0, 7.0):
        parametric = make_spectrum("jonswap", Hs=3, Tp=10, gamma=gamma)
        assert abs(parametric.m0 / (9 / 16) - 1) < 0.02  # DNV: A_gamma within ~2 % for 1 <= gamma <= 7
        exact = make_spectrum("jonswap", Hs=3, Tp=10, gamma=gamma, normalise="exact")
        assert exact.m0 == pytest.approx(9 / 16, rel=1e-9)
        fine = np.linspace(0.5, 0.75, 20001)
        assert fine[np.argmax(exact(fine))] == pytest.approx(2 * np.pi / 10, abs=2e-4)


def test_torsethaugen_two_peaks_and_normalisation():
    for Hs, Tp in ((4.0, 8.0), (4.0, 16.0)):  # wind dominated (Tp <= Tf = 10.5 s) and swell dominated
        s = make_spectrum("torsethaugen", Hs=Hs, Tp=Tp)
        assert abs(s.m0 / (Hs**2 / 16) - 1) < 0.06
        assert make_spectrum("torsethaugen", Hs=Hs, Tp=Tp, normalise="exact").m0 == pytest.approx(Hs**2 / 16, rel=1e-9)
        (H1, Tp1, _), (H2, Tp2, _) = s.params["systems"]
        assert Tp1 == Tp and H1**2 + H2**2 == pytest.approx(Hs**2) and H2 > 0.3 * Hs
        w = np.linspace(0.1, 3, 5000)
        S = s(w)
        peaks = np.nonzero((S[1:-1] > S[:-2]) & (S[1:-1] > S[2:]))[0]
        if Tp > 12:  # the swell-dominated case shows both peaks
            assert len(peaks) == 2
            found = sorted(w[1:-1][peaks])
            assert found[0] == pytest.approx(2 * np.pi / Tp1, rel=0.02)
            assert found[1] == pytest.approx(2 * np.pi / Tp2, rel=0.1)  # shifted by the primary's flank


def test_bad_spectrum_parameters_are_refused():
    with pytest.raises(Hydro2VesselError, match="Hs"):
        make_spectrum("jonswap", Tp=10)
    with pytest.raises(Hydro2VesselError, match="positive"):
        make_spectrum("jonswap", Hs=-1, Tp=10)
    with pytest.raises(Hydro2VesselError, match="unknown wave spectrum"):
        make_spectrum("ochi", Hs=3, Tp=10)


@pytest.mark.parametrize("kind,parameter", [("cos2s", 1.0), ("cos2s", 7.5), ("cosn", 2.0), ("cosn", 5.0)])
def test_spreading_functions_integrate_to_one(kind, parameter):
    D, half = waves.spreading_function(kind, parameter)
    assert quad(D, -half, half)[0] == pytest.approx(1.0, rel=1e-9)
    if kind == "cosn" and parameter == 2.0:
        assert D(0.0) == pytest.approx(2 / np.pi)  # MSS's cos^2 spreading


def test_discretisation_variance_and_methods():
    s = make_spectrum("jonswap", Hs=3, Tp=10, gamma=3.3, normalise="exact")
    lo, hi = waves.frequency_range(s)
    for method in ("random-in-bin", "equal-energy", "uniform"):
        c = waves.discretise(s, n_frequencies=300, frequency_method=method, seed=4)
        assert np.all((c.omega >= lo) & (c.omega <= hi))
        # random-in-bin is a Monte-Carlo estimate of m0 (percent level); the others are exact in-band
        tolerance = 0.03 if method == "random-in-bin" else 2e-3
        assert 0.5 * np.sum(c.amplitude**2) == pytest.approx(s.m0, rel=tolerance)
        assert c.attrs["m0_fraction_outside_range"] == pytest.approx(1e-3, rel=0.05)
    equal = waves.discretise(s, n_frequencies=100, frequency_method="equal-energy")
    assert np.ptp(equal.amplitude) < 1e-12  # equal energy per component
    uniform = waves.discretise(s, n_frequencies=100, frequency_method="uniform")
    T_rep = 2 * np.pi / np.diff(uniform.omega).mean()
    assert uniform.repetition_period == pytest.approx(T_rep)
    uniform.check_duration(0.9 * T_rep)
    with pytest.raises(Hydro2VesselError, match="repeats"):
        uniform.check_duration(1.1 * T_rep)
    with pytest.warns(UserWarning, match="repeats"):
        uniform.check_duration(1.1 * T_rep, allow_repetition=True)
    equal.check_duration(1e9)  # random frequencies never repeat


def test_short_crested_sea_and_independent_streams():
    s = make_spectrum("jonswap", Hs=3, Tp=10)
    long = waves.discretise(s, n_frequencies=50, seed=9, mean_direction=1.0)
    short = waves.discretise(s, n_frequencies=50, seed=9, mean_direction=1.0, spreading="cos2s",
                             spreading_parameter=4, n_directions=9, direction_method="random")
    # the frequency stream does not depend on the number of directions
    np.testing.assert_array_equal(long.omega, short.omega.reshape(50, 9)[:, 0])
    assert 0.5 * np.sum(short.amplitude**2) == pytest.approx(0.5 * np.sum(long.amplitude**2), rel=1e-12)
    spread = np.angle(np.exp(1j * (short.direction - 1.0)))
    assert np.all(np.abs(spread) <= np.pi) and spread.std() > 0.2
    w = (short.amplitude.reshape(50, 9) ** 2).sum(axis=0)
    assert np.argmax(w) == 4  # the mean direction carries the most energy
    other = waves.discretise(s, n_frequencies=50, seed=10)
    assert not np.array_equal(other.phase, long.phase)


def test_wave_elevation_and_direction_conventions():
    c = waves.regular(2.0, 0.5, direction=np.pi / 2, phase=0.3)  # travelling towards east
    k = c.wavenumber[0]
    assert k == pytest.approx(0.25 / 9.80665)
    t = np.array([0.0, 1.0, 7.0])
    np.testing.assert_allclose(c.elevation(t, 100.0, 50.0), 2.0 * np.cos(0.5 * t - k * 50.0 + 0.3))
    assert waves.propagation_from_coming_from(np.radians(270.0)) == pytest.approx(np.pi / 2)  # from west -> east


def test_under_resolved_roll_resonance_is_warned():
    from hydro2vessel.simulation import simulate
    from simhelpers import fitted_tanker
    sc = {"waves": {"spectrum": "jonswap", "Hs": 3.0, "Tp": 10.0, "n_frequencies": 20, "direction": 1.6},
          "simulation": {"duration": 10.0, "time_step": 0.1}}
    with pytest.warns(UserWarning, match="under-resolved"):
        simulate(sc, vessel=fitted_tanker())
