"""Issue 6, item 5: DP on the supply vessel in JONSWAP waves and current.

Force-RAO mode (first-order wave forces, mean drift and the current through nu_r drive the full
Cummins model); the DP PID (pole placement on M_RB + A(0), 2nd-order Butterworth wave filter,
integral action) holds the set-point: after convergence the mean position error is below 1 m
and the mean heading error below 1 deg. Negative control: without integral action the same sea
and current leave a steady offset of more than 1 m. The motion-RAO mode (MSS's DP_MotionRAO
approach) must hold position too.

Vessels: hydro2vessel's own import of the ShipX run (``hydro2vessel.read(<supply input.re7>)`` with
the strip-theory surge estimate, as a user would convert it) + ``hydro2vessel.fitting.fit``; and, as
an independent second vessel model, MSS's own conversion and fit of the same run
(simhelpers.supply_from_mss).
"""

from __future__ import annotations

import numpy as np
import pytest

import hydro2vessel as h2v
from conftest import sample
from hydro2vessel.simulation import simulate
from simhelpers import supply_from_mss

SEA = {"spectrum": "jonswap", "Hs": 3.0, "Tp": 9.0, "direction_deg": 200.0, "n_frequencies": 200, "drift": "mean"}
CURRENT = {"speed": 0.5, "direction_deg": 135.0}
SETPOINT = [10.0, -5.0, np.radians(10.0)]


def veres_fitted():
    from hydro2vessel.fitting import fit

    return fit(h2v.read(sample("mss-supply-shipx", "input.re7"), surge_estimate="soding"))


VESSELS = {"MSS conversion and fit": supply_from_mss, "hydro2vessel import + fit": veres_fitted}


def dp_run(ds, mode="force-rao", integral=True, duration=2400.0):
    sc = {"waves": SEA, "current": CURRENT,
          "controller": {"type": "dp", "setpoint": SETPOINT, "integral": integral},
          "simulation": {"duration": duration, "time_step": 0.1, "output_interval": 1.0, "seed": 3,
                         "load_mode": mode}}
    return simulate(sc, vessel=ds)


def mean_errors(run, after=1200.0):
    keep = run["time"].values >= after
    eta = run["eta"].values[keep]
    position = np.hypot(eta[:, 0].mean() - SETPOINT[0], eta[:, 1].mean() - SETPOINT[1])
    heading = abs(np.degrees(np.angle(np.exp(1j * (eta[:, 5].mean() - SETPOINT[2])))))
    return position, heading, eta


@pytest.mark.parametrize("source", list(VESSELS))
def test_dp_holds_position_and_heading_in_waves_and_current(source):
    ds = VESSELS[source]()
    run = dp_run(ds)
    position, heading, eta = mean_errors(run)
    assert position < 1.0 and heading < 1.0, (position, heading)
    # the loads are really there: mean drift and current are balanced by the thrusters
    keep = run["time"].values >= 1200.0
    control = run["tau_control"].values[keep].mean(axis=0)
    environment = (run["tau_drift"].values[keep] + run["tau_viscous"].values[keep]).mean(axis=0)
    assert np.hypot(*control[:2]) > 2e4
    assert np.allclose(control[[0, 1]], -environment[[0, 1]], rtol=0.1, atol=2e3)
    # the wave-frequency motion is in the record (force-RAO mode), not filtered away
    assert eta[:, 0].std() > 0.05
    # the reference model reached the set-point
    assert np.allclose(run["reference"].values[-1, :, 0], SETPOINT, atol=1e-3)


def test_without_integral_action_the_offset_stays():
    run = dp_run(supply_from_mss(), integral=False)
    position, _, _ = mean_errors(run)
    assert position > 1.0


def test_dp_in_motion_rao_mode():
    run = dp_run(supply_from_mss(), mode="motion-rao", duration=1800.0)
    position, heading, _ = mean_errors(run, after=1000.0)
    assert position < 1.0 and heading < 1.0
    assert "eta_wf" in run and run["eta_wf"].values[:, 2].std() > 0.1  # heave superposed from the RAO
    assert np.allclose(run["eta"].values, run["eta_lf"].values + run["eta_wf"].values)


def test_saturation_and_anti_windup():
    from hydro2vessel.simulation.controller import DPController
    limits = np.array([1e5, 1e5, 1e6])
    ctrl = DPController(n=6, mass=[7e6, 9e6, 3e9], damping=[1e5, 1e5, 1e7], saturation=limits)
    eta = np.array([-50.0, 40.0, 0, 0, 0, 0.3])  # far from the set-point: the PID asks for too much
    x = ctrl.initial_state(0.0, np.zeros(6), np.zeros(6))
    for k in range(2000):
        tau, x = ctrl.update(k * 0.1, x, eta, np.zeros(6), 0.1)
    np.testing.assert_allclose(np.abs(tau[[0, 1, 5]]), limits)
    assert np.all(x[9:12] == 0.0)  # the integrators did not wind up while saturated
    free = DPController(n=6, mass=[7e6, 9e6, 3e9], damping=[1e5, 1e5, 1e7])
    y = free.initial_state(0.0, np.zeros(6), np.zeros(6))
    for k in range(2000):
        _, y = free.update(k * 0.1, y, eta, np.zeros(6), 0.1)
    assert np.all(np.abs(y[9:12]) > 1.0)  # without saturation they integrate


def test_wave_filter_attenuates_the_wave_frequency_measurement():
    from hydro2vessel.simulation.controller import DPController
    cutoff, omega, h = 0.2, 0.6, 0.05
    ctrl = DPController(n=6, mass=[7e6, 9e6, 3e9], damping=[0, 0, 0], wave_filter=cutoff)
    x = ctrl.initial_state(0.0, np.zeros(6), np.zeros(6))
    seen = []
    for k in range(20000):
        eta = np.array([np.sin(omega * k * h), 0, 0, 0, 0, 0])
        x = ctrl.step(k * h, x, eta, np.zeros(6), h)
        seen.append(x[12])  # filtered north position
    seen = np.array(seen[10000:])
    gain = 0.5 * np.ptp(seen)
    assert gain == pytest.approx(1 / np.sqrt(1 + (omega / cutoff) ** 4), rel=0.02)  # 2nd-order Butterworth
