"""Issue 6, item 1: regular waves on the fitted tanker, force-RAO mode.

After transients, heave, roll and pitch amplitude and phase equal

* the model-consistent RAO [-w^2 (M_RB + A_inf) + i w (B_lin + K_hat(i w)) + C]^-1 F (simulation.md
  §9): 0.5 % and 0.5 deg — the simulator integrates its own model exactly;
* the data RAO [-w^2 (M + A(w)) + i w (B(w) + B_v) + C]^-1 F, solved by physics.solve_motion_rao
  with the damping the simulator uses (the tanker's .frc external damping): 2 % and 3 deg — the
  memory model carries A(w) and B(w).

Six frequencies (0.35, the roll, heave and pitch resonances of the data, 0.8, 1.1 rad/s) in beam,
bow-quartering (140 deg) and head seas.
"""

from __future__ import annotations

import numpy as np
import pytest

from hydro2vessel.simulation.loads import DirectionalTable
from hydro2vessel.simulation.model import CumminsModel
from hydro2vessel.simulation.verification import data_rao, natural_frequencies
from simhelpers import fitted_tanker, steady_response

# headings on the data grid (10 deg), so that the data RAO needs no heading interpolation
HEADINGS = {"beam": np.pi / 2, "bow-quartering": np.radians(140.0), "head": np.pi}
DOFS = {"Heave": 2, "Roll": 3, "Pitch": 4}


@pytest.fixture(scope="module")
def setup():
    ds = fitted_tanker()
    wn = natural_frequencies(ds)
    omegas = [0.35, wn["Roll"], wn["Heave"], wn["Pitch"], 0.8, 1.1]
    model = CumminsModel.from_dataset(ds)
    F = ds["excitation_force"].isel(forward_speed=0).transpose("omega", "wave_direction", "influenced_dof").values
    table = DirectionalTable(ds["omega"].values, ds["wave_direction"].values, F)
    # slowest decaying oscillation of the restoring modes sets the transient allowance (§9.2)
    lam = model.eigenvalues()
    osc = lam[np.abs(lam) > 0.1]
    decay = float(np.min(-osc.real))
    # peak of each DOF's data RAO over the band and all headings (the 5 % significance rule; per
    # heading, roll in head seas would count its numerical noise)
    band = np.linspace(0.2, 1.5, 300)
    peaks = {name: np.abs(data_rao(ds, band)[:, :, i]).max() for name, i in DOFS.items()}
    return ds, model, table, omegas, decay, peaks


@pytest.mark.parametrize("heading", list(HEADINGS))
def test_regular_wave_response_equals_rao(setup, heading):
    ds, model, table, omegas, decay, peaks = setup
    beta = HEADINGS[heading]
    ib = int(np.argmin(np.abs(ds["wave_direction"].values - beta)))
    xi_data_all = data_rao(ds, omegas)[:, ib, :]
    model_failures, data_failures, explained = [], [], []
    checked = 0
    for k, omega in enumerate(omegas):
        sim, run = steady_response(ds, omega, beta, decay)
        # the component of the run is the wave at the phase reference point (CO): zeta = cos(w t)
        assert run["component_phase"].values[0] == 0.0
        xi_model = model.motion_rao([omega], table([omega], [beta]))[0]
        for name, i in DOFS.items():
            if abs(xi_data_all[k, i]) < 0.05 * peaks[name]:
                continue  # below 5 % of this DOF's peak at this heading (simulation.md §9.2)
            checked += 1
            z = sim[name]
            for reference, failures, amp_tol, ph_tol in ((xi_model[i], model_failures, 0.005, 0.5),
                                                         (xi_data_all[k, i], data_failures, 0.02, 3.0)):
                amp = abs(abs(z) / abs(reference) - 1)
                phase = abs(np.degrees(np.angle(z / reference)))
                if amp > amp_tol or phase > ph_tol:
                    failures.append(f"{name} at {omega:.4f} rad/s: amplitude {100 * amp:.2f} %, phase {phase:.2f} deg")
                    if failures is data_failures:
                        ident_amp = abs(abs(xi_model[i]) / abs(reference) - 1)
                        ident_ph = abs(np.degrees(np.angle(xi_model[i] / reference)))
                        if ident_amp > amp_tol - 0.005 or ident_ph > ph_tol - 0.5:
                            explained.append(failures[-1] + f" (memory-model identification error "
                                                            f"{100 * ident_amp:.2f} %, {ident_ph:.2f} deg)")
    assert checked >= 5
    assert not model_failures, "simulation differs from its own model's RAO: " + "; ".join(model_failures)
    assert not data_failures, ("simulation differs from the data RAO: " + "; ".join(data_failures)
                               + (" — of which the fit's own error: " + "; ".join(explained) if explained else ""))


def test_regular_waves_on_a_dataset_carrying_the_models_own_coefficients(setup):
    """The same check with no identification error: a copy of the tanker whose A(w), B(w) are
    the memory model's own (A = A_inf + Im K_hat/w, B = B_ext-free Re K_hat, Ogilvie). The data RAO
    of that dataset (physics.solve_motion_rao) must then match the simulation to 2 % and 3 deg at
    data frequencies next to the resonances: the memory term enters with the right sign and the
    right frequency dependence."""
    ds, model, table, omegas, decay, peaks = setup
    w = ds["omega"].values
    K = model.memory_kernel(w)
    consistent = ds.copy()
    consistent["added_mass"] = ds["added_mass"].copy(data=(model.added_mass[None] + K.imag / w[:, None, None])[None])
    consistent["radiation_damping"] = ds["radiation_damping"].copy(data=K.real[None])
    grid = [w[np.argmin(np.abs(w - target))] for target in omegas]
    beta = HEADINGS["beam"]
    ib = int(np.argmin(np.abs(ds["wave_direction"].values - beta)))
    xi = data_rao(consistent, grid)[:, ib, :]
    worst = []
    for k, omega in enumerate(grid):
        sim, _ = steady_response(ds, float(omega), beta, decay)
        for name, i in DOFS.items():
            if abs(xi[k, i]) < 0.05 * peaks[name]:
                continue
            amp = abs(abs(sim[name]) / abs(xi[k, i]) - 1)
            phase = abs(np.degrees(np.angle(sim[name] / xi[k, i])))
            worst.append((amp, phase, name, omega))
            assert amp < 0.02 and phase < 3.0, f"{name} at {omega:.4f} rad/s: {100 * amp:.2f} %, {phase:.2f} deg"
    assert len(worst) >= 5
