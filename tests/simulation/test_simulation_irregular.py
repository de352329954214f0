"""Issue 6, items 2 and 4: irregular sea statistics and reproducibility on the fitted tanker.

Item 2: JONSWAP Hs 3 m, Tp 10 s (exact normalisation, random-in-bin, 300 components), head and
beam seas, 3 hours after the ramp and transient allowance: the wave-elevation variance is Hs^2/16
within 2 %; the standard deviations of heave, roll and pitch are within 3 % of the discrete
prediction sum 0.5 a_j^2 |xi_hat(w_j)|^2 of the model-consistent RAO, and within 5 % of
sqrt(int |xi(w)|^2 S(w) dw) of the data RAO (simulation.md §9.3; with the identification-error
rule of test_simulation_regular while the temporary MSS memory model is in use).

Item 4: same seed -> bit-identical output; another seed -> a different record with the same
statistics; a longer run reproduces the shorter one over the common interval.
"""

from __future__ import annotations

import numpy as np
import pytest

from hydro2vessel.simulation import simulate
from hydro2vessel.simulation.loads import DirectionalTable
from hydro2vessel.simulation.model import CumminsModel
from hydro2vessel.simulation.spectra import make_spectrum
from hydro2vessel.simulation.verification import data_rao
from simhelpers import fitted_tanker

HS, TP = 3.0, 10.0
SETTLE = 600.0  # s: ramp (5 Tp) plus the transient allowance
DOFS = {"Heave": 2, "Roll": 3, "Pitch": 4}


def irregular(beta, seed, duration=3 * 3600 + SETTLE, output_interval=0.5, **sim):
    sc = {"waves": {"spectrum": "jonswap", "Hs": HS, "Tp": TP, "normalise": "exact", "direction": beta,
                    "n_frequencies": 300, "drift": "none"},
          "simulation": {"duration": duration, "time_step": 0.1, "output_interval": output_interval, "seed": seed,
                         **sim}}
    return simulate(sc, vessel=fitted_tanker())


@pytest.fixture(scope="module")
def runs():
    return {(name, seed): irregular(beta, seed) for name, beta in (("head", np.pi), ("beam", np.pi / 2))
            for seed in ((1, 2) if name == "head" else (1,))}


def predictions(run, beta):
    ds = fitted_tanker()
    model = CumminsModel.from_dataset(ds)
    F = ds["excitation_force"].isel(forward_speed=0).transpose("omega", "wave_direction", "influenced_dof").values
    table = DirectionalTable(ds["omega"].values, ds["wave_direction"].values, F)
    w, a = run["component_omega"].values, run["component_amplitude"].values
    xi_hat = model.motion_rao(w, table(w, np.full(w.size, beta)))
    discrete = np.sqrt(0.5 * (a[:, None] ** 2 * np.abs(xi_hat) ** 2).sum(axis=0))
    lo, hi = run.attrs["waves_omega_range"]
    fine = np.linspace(lo, hi, 4000)
    ib = int(np.argmin(np.abs(ds["wave_direction"].values - beta)))
    xi = data_rao(ds, fine)[:, ib, :]
    S = make_spectrum("jonswap", Hs=HS, Tp=TP, normalise="exact")(fine)
    continuous = np.sqrt(np.trapezoid(np.abs(xi) ** 2 * S[:, None], fine, axis=0))
    xi_hat_fine = model.motion_rao(fine, table(fine, np.full(fine.size, beta)))
    model_continuous = np.sqrt(np.trapezoid(np.abs(xi_hat_fine) ** 2 * S[:, None], fine, axis=0))
    return discrete, continuous, model_continuous


@pytest.mark.parametrize("heading,beta", [("head", np.pi), ("beam", np.pi / 2)])
def test_irregular_sea_statistics(runs, heading, beta):
    run = runs[(heading, 1)]
    assert run.attrs["duration"] - SETTLE >= 3 * 3600
    keep = run["time"].values >= SETTLE
    zeta = run["wave_elevation"].values[keep]
    assert abs(zeta[:, 0].var() / (HS**2 / 16) - 1) < 0.02
    assert abs(zeta[:, 1].var() / (HS**2 / 16) - 1) < 0.02
    discrete, continuous, model_continuous = predictions(run, beta)
    std = run["eta"].values[keep].std(axis=0)
    data_failures, explained, checked = [], [], 0
    for name, i in DOFS.items():
        if continuous[i] < 0.05 * max(continuous[j] for j in DOFS.values() if j == i) or \
                (name == "Roll" and heading == "head") or (name == "Pitch" and heading == "beam"):
            continue  # no roll in head seas (symmetric hull); beam-sea pitch is a small coupling
        checked += 1
        assert abs(std[i] / discrete[i] - 1) < 0.03, f"{name}: std {std[i]:.4g} vs discrete {discrete[i]:.4g}"
        err = abs(std[i] / continuous[i] - 1)
        if err > 0.05:
            data_failures.append(f"{name}: std {std[i]:.4g} vs data {continuous[i]:.4g} ({100 * err:.1f} %)")
            ident = abs(model_continuous[i] / continuous[i] - 1)
            if ident > 0.03:
                explained.append(data_failures[-1] + f", identification error {100 * ident:.1f} %")
    assert checked == 2
    assert not data_failures, "; ".join(data_failures + explained)


def test_another_seed_gives_another_record_with_the_same_statistics(runs):
    a, b = runs[("head", 1)], runs[("head", 2)]
    assert not np.array_equal(a["component_phase"].values, b["component_phase"].values)
    keep = a["time"].values >= SETTLE
    assert np.abs(a["eta"].values[keep, 2] - b["eta"].values[keep, 2]).max() > 0.1
    for i in (2, 4):
        sa, sb = a["eta"].values[keep, i].std(), b["eta"].values[keep, i].std()
        assert abs(sa / sb - 1) < 0.04
    assert abs(a["wave_elevation"].values[keep, 0].var() / b["wave_elevation"].values[keep, 0].var() - 1) < 0.02


def test_same_seed_gives_bit_identical_output():
    first = irregular(np.pi / 2, 7, duration=400.0, output_interval=0.1)
    second = irregular(np.pi / 2, 7, duration=400.0, output_interval=0.1)
    for name in first.data_vars:
        assert np.array_equal(first[name].values, second[name].values), name
    assert first.attrs["scenario"] == second.attrs["scenario"]


def test_longer_run_reproduces_the_shorter_one():
    short = irregular(3 * np.pi / 4, 11, duration=300.0, output_interval=0.1)
    long = irregular(3 * np.pi / 4, 11, duration=500.0, output_interval=0.1)
    common = short.sizes["time"]
    for name in ("eta", "nu", "nu_dot", "wave_elevation", "tau_wave1", "tau_memory", "tau_viscous",
                 "tau_restoring", "tau_added_mass_infinite_frequency"):
        assert np.array_equal(short[name].values, long[name].values[:common]), name
    for name in ("component_omega", "component_amplitude", "component_phase", "component_direction"):
        assert np.array_equal(short[name].values, long[name].values), name
