"""Benchmark of ``hydro2vessel simulate`` (issue 6, item 6).

A 3-hour, 6-DOF simulation of the fitted tanker with fluid memory and 200 wave components at
dt = 0.05 s (216 000 steps), timed against a plain Python fixed-step RK4 loop of the same linear
equations (x' = F x + G tau_wave(t), the 200-component wave sum evaluated at every stage). The
baseline is timed on a shorter stretch (``--baseline-minutes``, default 20) and scaled to 3 hours;
both runs are compared over that stretch to show they integrate the same equations.

    PYTHONPATH=. python benchmarks/simulate.py [--baseline-minutes 20]

BLAS is limited to one thread (set before numpy is imported) so that the small matrix products
of both loops are timed the same way on a shared machine.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("HYDRO2VESSEL_PROGRESS", "0")

import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests"))

from conftest import sample  # noqa: E402

import hydro2vessel as h2v  # noqa: E402
from hydro2vessel import fitting  # noqa: E402

from hydro2vessel.simulation import runner  # noqa: E402
from hydro2vessel.simulation import scenario as scn  # noqa: E402
from hydro2vessel.simulation.output import make_output  # noqa: E402

DURATION, H, N_COMPONENTS = 3 * 3600.0, 0.05, 200


def scenario(duration, output_interval=H):
    return scn.validate({
        "waves": {"spectrum": "jonswap", "Hs": 3.0, "Tp": 10.0, "direction": 3 * np.pi / 4,
                  "n_frequencies": N_COMPONENTS, "drift": "none"},
        "simulation": {"duration": duration, "time_step": H, "output_interval": output_interval, "seed": 1}})


def hydro2vessel_run(ds, duration, output_interval=H, repeat=3):
    """Best of ``repeat`` runs (the machine is shared): setup, integration and output dataset."""
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        setup = runner.build_setup(scenario(duration, output_interval), "", ds)
        out = make_output(setup, runner.execute(setup, False))
        best = min(best, time.perf_counter() - start)
    return best, out


def baseline_run(ds, duration):
    """Plain Python RK4 of the same equations: x = [eta, nu, x_r], loads from the same components."""
    setup = runner.build_setup(scenario(duration), "", ds)
    F, G = setup.model.system_matrices(setup.memory_input)
    Gt = G[:, :setup.n]
    waves = setup.waves
    coeff = waves.columns["tau_wave1"]            # a_j F_i(w_j, beta_j) exp(i phase_j), (200, 6)
    amp, phase = np.abs(coeff), np.angle(coeff)
    omega = waves.omega_e
    T_ramp = setup.T_ramp

    def tau(t):
        r = 0.5 * (1 - np.cos(np.pi * t / T_ramp)) if t < T_ramp else 1.0
        return r * (amp * np.cos(omega[:, None] * t + phase)).sum(axis=0)

    def f(t, x):
        return F @ x + Gt @ tau(t)

    n_steps = int(round(duration / H))
    x = np.zeros(F.shape[0])
    states = np.empty((n_steps + 1, x.size))
    start = time.perf_counter()
    t = 0.0
    for k in range(n_steps):
        states[k] = x
        k1 = f(t, x)
        k2 = f(t + H / 2, x + H / 2 * k1)
        k3 = f(t + H / 2, x + H / 2 * k2)
        k4 = f(t + H, x + H * k3)
        x = x + H / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t = (k + 1) * H
    states[n_steps] = x
    return time.perf_counter() - start, states


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline-minutes", type=float, default=20.0,
                        help="simulated minutes of the RK4 baseline (scaled to 3 hours)")
    args = parser.parse_args()
    # the tanker as `hydro2vessel convert` + `hydro2vessel fit` (default settings) give it
    tanker = h2v.read(sample("mss-tanker-wamit", "tanker.out"),
                      particulars=sample("mss-tanker-wamit", "particulars.toml"))
    ds = fitting.fit(tanker)
    hydro2vessel_run(ds, 60.0, repeat=1)  # warm-up (imports, caches)
    ours, out = hydro2vessel_run(ds, DURATION)
    ours_coarse, _ = hydro2vessel_run(ds, DURATION, output_interval=10 * H)
    stretch = 60.0 * args.baseline_minutes
    base, states = min((baseline_run(ds, stretch) for _ in range(2)), key=lambda r: r[0])
    scaled = base * DURATION / stretch
    n = 6
    common = states.shape[0]
    diff = np.abs(states[:, :n] - out["eta"].values[:common]).max(axis=0)
    scale = np.abs(out["eta"].values[:common]).max(axis=0)
    print(f"3 h, 6 DOF, {out.attrs['memory_model_states']} memory states, {N_COMPONENTS} wave components, "
          f"dt = {H} s ({int(DURATION / H)} steps)")
    print(f"plain Python RK4 loop (same equations, all states kept), {args.baseline_minutes:g} min timed: "
          f"{base:8.2f} s -> 3 h: {scaled:8.2f} s")
    print(f"hydro2vessel simulate (exact discretisation; setup, run and output dataset), output every step: "
          f"{ours:8.2f} s   ratio {scaled / ours:5.1f}x")
    print(f"hydro2vessel simulate, output every 0.5 s:                                          "
          f"{ours_coarse:8.2f} s   ratio {scaled / ours_coarse:5.1f}x")
    print("max |eta difference| / max |eta| over the baseline stretch: "
          + ", ".join(f"{d:.2e}" for d in (diff / np.where(scale > 0, scale, 1.0))[[2, 3, 4]]) + " (heave, roll, pitch)")


if __name__ == "__main__":
    main()
