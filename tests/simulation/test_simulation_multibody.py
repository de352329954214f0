"""N-body Cummins model (simulation.md §2.2): two tankers side by side, without hydrodynamic
interaction, in one 12-DOF dataset whose phases refer to one common origin.

Independent reference: each body must respond exactly like the single-body tanker, body b with
the phase of the wave at its own position (150 m to starboard): xi_b = xi_a exp(-i k y_b sin beta).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

import hydro2vessel.dataset as dsm
from hydro2vessel import fitting
from hydro2vessel.simulation import simulate
from hydro2vessel.simulation.verification import harmonic_fit
from hydro2vessel.transforms import wavenumber
from simhelpers import fitted_tanker

Y_B = 150.0


def two_tankers():
    ds = fitted_tanker()
    A_r, B_r, C_r = fitting.radiation_state_space(ds)
    s = {"forward_speed": 0}
    w, beta = ds["omega"].values, ds["wave_direction"].values
    k = wavenumber(w, np.inf, float(ds["g"].values))
    shift = np.exp(-1j * k[:, None] * Y_B * np.sin(beta)[None, :])  # wave at body b relative to the origin

    def block(name):
        v = ds[name].isel(s).values if "forward_speed" in ds[name].dims else ds[name].values
        return scipy.linalg.block_diag(v, v) if v.ndim == 2 else np.stack([scipy.linalg.block_diag(x, x) for x in v])

    F = ds["excitation_force"].isel(s).transpose("omega", "wave_direction", "influenced_dof").values
    D = ds["mean_drift_force"].isel(s).transpose("omega", "wave_direction", "influenced_dof").values
    data = {
        "mean_drift_force": np.concatenate([D, D], axis=-1)[None],
        "inertia_matrix": block("inertia_matrix"), "hydrostatic_stiffness": block("hydrostatic_stiffness"),
        "external_damping": block("external_damping"),
        "added_mass_infinite_frequency": block("added_mass_infinite_frequency")[None],
        "added_mass": block("added_mass")[None], "radiation_damping": block("radiation_damping")[None],
        "excitation_force": np.concatenate([F, F * shift[:, :, None]], axis=-1)[None],
        "reference_point": np.array([[0.0, 0.0, 0.0], [0.0, Y_B, 0.0]]),
        "phase_reference_point": np.zeros(3), "rho": float(ds["rho"].values), "g": float(ds["g"].values),
        "water_depth": np.inf,
    }
    two = dsm.build_dataset(omega=w, wave_direction=beta, forward_speed=[0.0], dofs=dsm.dof_labels(["a", "b"]),
                            data=data, bodies=["a", "b"])
    model = (scipy.linalg.block_diag(A_r, A_r), scipy.linalg.block_diag(B_r, B_r), scipy.linalg.block_diag(C_r, C_r))
    return fitting.store_state_space(two, [model], "two copies of the temporary tanker model")


def test_two_bodies_respond_with_their_own_wave_phase():
    omega, beta = 0.55, np.pi / 2
    sc = {"waves": {"spectrum": "regular", "omega": omega, "direction": beta, "amplitude": 0.05, "drift": "none"},
          "simulation": {"duration": 500.0, "time_step": 0.05}}
    pair = simulate(sc, vessel=two_tankers())
    single = simulate(sc, vessel=fitted_tanker())
    assert pair.sizes["dof"] == 12 and list(pair["dof"].values[:2]) == ["a__Surge", "a__Sway"]
    t = pair["time"].values
    keep = t > t[-1] - 10 * 2 * np.pi / omega
    k = omega**2 / 9.80665
    for i in (2, 3, 4):  # heave, roll, pitch
        za = harmonic_fit(t[keep], pair["eta"].values[keep, i], omega)
        zb = harmonic_fit(t[keep], pair["eta"].values[keep, 6 + i], omega)
        z1 = harmonic_fit(t[keep], single["eta"].values[keep, i], omega)
        assert za == pytest.approx(z1, rel=1e-9)
        assert zb == pytest.approx(z1 * np.exp(-1j * k * Y_B), rel=2e-3)
    # body b sits 150 m to starboard (east, heading north) in NED
    assert pair["eta"].values[0, 7] == pytest.approx(Y_B)


def test_two_bodies_with_nonlinear_kinematics():
    """Per-body poses, rotations and wave phases at each body's actual position (RK4)."""
    sc = {"waves": {"spectrum": "regular", "omega": 0.55, "direction": 2.0, "amplitude": 0.5, "drift": "mean"},
          "simulation": {"duration": 60.0, "time_step": 0.05, "kinematics": "nonlinear", "heading_deg": 30.0}}
    pair = simulate(sc, vessel=two_tankers())
    single = simulate(sc, vessel=fitted_tanker())
    np.testing.assert_allclose(pair["eta"].values[:, :6], single["eta"].values, rtol=1e-9, atol=1e-12)
    # body b: 150 m to starboard of a, rotated with the heading of 30 deg
    start = np.radians(30.0)
    assert pair["eta"].values[0, 6] == pytest.approx(-Y_B * np.sin(start))
    assert pair["eta"].values[0, 7] == pytest.approx(Y_B * np.cos(start))
    assert np.abs(pair["tau_wave1"].values[:, 8]).max() > 0.5 * np.abs(pair["tau_wave1"].values[:, 2]).max()
