"""Benchmarks of ``hydro2vessel simulate`` (issue 6, item 6; issue 18).

``linear``: a 3-hour, 6-DOF simulation of the fitted tanker with fluid memory and 200 wave
components at dt = 0.05 s (216 000 steps), timed against a plain Python fixed-step RK4 loop of the
same linear equations (x' = F x + G tau_wave(t), the 200-component wave sum evaluated at every
stage). The baseline is timed on a shorter stretch (``--baseline-minutes``, default 20) and scaled
to 3 hours; both runs are compared over that stretch to show they integrate the same equations.

``nonlinear`` (issue 18): nonlinear kinematics, Newman drift, 200 components, fluid memory, the
tanker, 600 s, side by side with MCSimPython's own 6-DOF seakeeping loop (its CSAD vessel:
``CSAD_DP_Seakeeping`` by RK4, ``FluidMemory`` by Euler, ``WaveLoad`` first- and second-order
loads with its full Newman QTF matrix, the same number of components and the same dt) and with the
previous RK4 loop of hydro2vessel (``tests/reference_rk4.py``; it also checks that both give the
same motions). Also the 9-direction short-crested sea (9 x 22 components for both tools, and
hydro2vessel with 9 x 200), and the DP case: the demo scenario (its DP controller, 0.5 s
output) with nonlinear kinematics and Newman drift, its controller inside the compiled stage
against the previous path (the Python controller evaluated at every stage through the hook) —
MCSimPython's peer loop has no DP controller, so this one is against real time. The peer and the previous loop are timed over ``--peer-seconds`` of
simulated time (default 60) and compared per simulated second.

``steps``: the RK4 path's motion error against a converged run at its default step and beyond
(the table of docs/simulation-rk4.md).

    PYTHONPATH=. python benchmarks/simulate.py [--case linear|nonlinear|dp|steps|all]
        [--baseline-minutes 20] [--peer-seconds 60]

MCSimPython is a peer, not a dependency (``pip install MCSimPython`` into the benchmark's venv).
BLAS is limited to one thread (set before numpy is imported) so that the small matrix products
of all loops are timed the same way on a shared machine.
"""

from __future__ import annotations

import argparse
import contextlib
import io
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

from hydro2vessel.simulation.api import execute  # noqa: E402
from hydro2vessel.simulation.setup import build_setup  # noqa: E402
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
        setup = build_setup(scenario(duration, output_interval), "", ds)
        out = make_output(setup, execute(setup, False))
        best = min(best, time.perf_counter() - start)
    return best, out


def baseline_run(ds, duration):
    """Plain Python RK4 of the same equations: x = [eta, nu, x_r], loads from the same components."""
    setup = build_setup(scenario(duration), "", ds)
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


def linear_case(ds, args):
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


# ---------------------------------------------------------------------------------------------
# issue 18: nonlinear kinematics against MCSimPython's seakeeping loop
# ---------------------------------------------------------------------------------------------
NONLINEAR_DURATION, PEER_H = 600.0, 0.05


def nonlinear_scenario(duration, time_step, n_frequencies=N_COMPONENTS, n_directions=1, output_interval=0.5):
    waves = {"spectrum": "jonswap", "Hs": 3.0, "Tp": 10.0, "direction": np.pi, "n_frequencies": n_frequencies,
             "drift": "newman"}
    if n_directions > 1:
        waves.update(spreading="cos2s", spreading_parameter=2.0, n_directions=n_directions)
    return scn.validate({"waves": waves, "simulation": {"duration": duration, "time_step": time_step,
                                                         "output_interval": output_interval, "seed": 1,
                                                         "kinematics": "nonlinear"}})


def nonlinear_run(ds, sc, repeat=3):
    """Best of ``repeat``: setup, integration and output dataset (the library call of `simulate`)."""
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        setup = build_setup(sc, "", ds)
        out = make_output(setup, execute(setup, False))
        best = min(best, time.perf_counter() - start)
    return best, out, setup


def cli_run(ds_path, duration, extra=()):
    """Wall time of the whole CLI process (imports, reading, numba cache, netCDF written)."""
    import subprocess
    import tempfile

    scenario = os.path.join(ROOT, "sample_data", "mss-tanker-wamit", "demo_scenario.toml")
    with tempfile.TemporaryDirectory() as tmp:
        command = [sys.executable, "-m", "hydro2vessel", "simulate", scenario, "--vessel", ds_path, "-o",
                   os.path.join(tmp, "run.nc"), "--duration", str(duration), "--set", "simulation.kinematics=nonlinear",
                   "--set", "waves.drift=newman", *extra]
        start = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True)
        return time.perf_counter() - start


def mcsimpython_loop(n_frequencies, n_directions, seconds, dt=PEER_H):
    """Seconds per simulated second of MCSimPython's 6-DOF seakeeping loop: the CSAD vessel
    (RK4), its fluid memory (Euler) and WaveLoad's first- and second-order loads, a JONSWAP sea of
    n_frequencies x n_directions components at model scale (1:90 of Hs 3 m, Tp 10 s), head seas."""
    from MCSimPython.simulator.csad import CSAD_DP_Seakeeping
    from MCSimPython.waves.wave_loads import FluidMemory, WaveLoad
    from MCSimPython.waves.wave_spectra import JONSWAP
    import MCSimPython.vessel_data.CSAD as csad

    scale = 90.0
    hs, tp = 3.0 / scale, 10.0 / np.sqrt(scale)
    wp = 2 * np.pi / tp
    w = np.linspace(0.4 * wp, 3.0 * wp, n_frequencies)
    _, S = JONSWAP(w.copy())(hs, tp, gamma=3.3)
    rng = np.random.default_rng(1)
    spread = np.linspace(-np.pi / 2, np.pi / 2, n_directions + 2)[1:-1] if n_directions > 1 else np.zeros(1)
    weights = np.cos(spread) ** 2
    weights /= weights.sum()
    amp = np.sqrt(2 * S[:, None] * (w[1] - w[0]) * weights[None, :]).ravel()
    freqs = np.repeat(w, n_directions)
    angles = np.mod(np.pi + np.tile(spread, n_frequencies), 2 * np.pi)
    eps = rng.uniform(0, 2 * np.pi, amp.size)
    with contextlib.redirect_stdout(io.StringIO()):
        vessel = CSAD_DP_Seakeeping(dt, method="RK4")
        waves = WaveLoad(amp, freqs, eps, angles, vessel._config_file, rho=1025, g=9.81, dof=6, qtf_method="Newman",
                         qtf_interp_angles=True)
        memory = FluidMemory(dt, os.path.join(os.path.dirname(csad.__file__), "vesselABC_json.json"), "CSAD")
    steps = int(round(seconds / dt))
    start = time.perf_counter()
    for k in range(steps):
        t = k * dt
        eta, nu = vessel.get_eta(), vessel.get_nu()
        tau = waves.first_order_loads(t, eta) + waves.second_order_loads(t, eta[-1])
        memory.integrate(nu)
        vessel.integrate(0.0, 0.0, tau - memory.mu)
    elapsed = time.perf_counter() - start
    states = sum(x.size for x in memory._xr)
    return elapsed / (steps * dt), states, amp.size


def reference_loop(ds, seconds, time_step):
    """Seconds per simulated second of the previous RK4 loop and its motions over ``seconds``."""
    import reference_rk4

    setup = build_setup(nonlinear_scenario(seconds, time_step), "", ds)
    start = time.perf_counter()
    ref = reference_rk4.run(setup)
    return (time.perf_counter() - start) / seconds, ref


def dp_case(ds):
    """The demo scenario's DP run, 600 s: the library call (setup, run, output dataset) with the
    controller compiled in the stage, and the previous path (DPController through the hook), the
    same setup; the motions of both compared."""
    from hydro2vessel.simulation import rk4

    raw, _ = scn.load(os.path.join(ROOT, "sample_data", "mss-tanker-wamit", "demo_scenario.toml"))
    sc = scn.validate(scn.apply_overrides(raw, [("simulation.duration", NONLINEAR_DURATION),
                                                ("simulation.kinematics", "nonlinear"), ("waves.drift", "newman")]))
    nonlinear_run(ds, scn.validate(scn.apply_overrides(raw, [("simulation.duration", 10.0),
                                                             ("simulation.kinematics", "nonlinear")])), repeat=1)
    ours, out, setup = nonlinear_run(ds, sc)
    start = time.perf_counter()
    previous = rk4.run(setup, python_loads=True)
    previous_time = time.perf_counter() - start
    start = time.perf_counter()
    compiled = rk4.run(setup)
    run_time = time.perf_counter() - start
    scale = np.abs(previous["motion"][:, :6]).max(axis=0)
    diff = np.abs(compiled["motion"][:, :6] - previous["motion"][:, :6]).max(axis=0) / scale
    print(f"DP: demo scenario (DP controller, wave filter), nonlinear, Newman drift, {setup.components.size} components, "
          f"dt = {setup.h:g} s, {NONLINEAR_DURATION:g} s")
    print(f"hydro2vessel, controller compiled in the stage (setup, run, output dataset): {ours:7.3f} s "
          f"({NONLINEAR_DURATION / ours:6.0f}x real time); the run alone {run_time:7.3f} s")
    print(f"previous path, DPController through the Python hook (the run alone): {previous_time:7.3f} s "
          f"({NONLINEAR_DURATION / previous_time:6.0f}x real time)   ratio {previous_time / run_time:6.1f}x")
    print("  max |eta difference| / max |eta| (N, E, D, roll, pitch, yaw): " + ", ".join(f"{d:.1e}" for d in diff))
    return out


def nonlinear_case(ds, args):
    import tempfile

    from hydro2vessel.io import save
    from hydro2vessel.simulation import _jit

    print(f"\nnonlinear kinematics + Newman drift + {N_COMPONENTS} components + memory, tanker, "
          f"{NONLINEAR_DURATION:g} s (numba {'on' if _jit.available() else 'off: the plain numpy path'})")
    nonlinear_run(ds, nonlinear_scenario(10.0, PEER_H), repeat=1)  # warm-up (numba cache, imports)
    ours, out, setup = nonlinear_run(ds, nonlinear_scenario(NONLINEAR_DURATION, PEER_H))
    auto, out_auto, setup_auto = nonlinear_run(ds, nonlinear_scenario(NONLINEAR_DURATION, "auto"))
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "tanker_fit.nc")
        save(ds, path)
        cli_run(path, 10.0)  # warm-up
        cli = min(cli_run(path, NONLINEAR_DURATION) for _ in range(2))
    seconds = args.peer_seconds
    previous, ref = reference_loop(ds, seconds, PEER_H)
    eta = out["eta"].values[:ref["eta"].shape[0]]  # the same output times
    diff = np.abs(eta - ref["eta"]).max(axis=0) / np.abs(eta).max(axis=0)
    per_second = ours / NONLINEAR_DURATION
    print(f"memory states {setup.model.n_memory}, {setup.components.size} components; times per simulated second, "
          "real-time factor = simulated / wall")
    print(f"hydro2vessel, dt = {PEER_H} s (setup, run, output dataset): {ours:7.3f} s for {NONLINEAR_DURATION:g} s = "
          f"{per_second * 1e3:7.3f} ms/s  ({1 / per_second:6.0f}x real time)")
    print(f"hydro2vessel, default dt = {setup_auto.h:g} s ({setup_auto.guidance['binding']} rule): {auto:7.3f} s = "
          f"{auto / NONLINEAR_DURATION * 1e3:7.3f} ms/s  ({NONLINEAR_DURATION / auto:6.0f}x real time)")
    print(f"hydro2vessel simulate CLI process, demo scenario with DP, dt = {PEER_H} s (imports, read, run, netCDF "
          f"written): {cli:7.3f} s ({NONLINEAR_DURATION / cli:6.0f}x real time)")
    print(f"previous hydro2vessel RK4 loop, dt = {PEER_H} s, {seconds:g} s timed: {previous * 1e3:7.3f} ms/s  "
          f"({1 / previous:6.1f}x real time)   ratio {previous / per_second:6.1f}x")
    print("  max |eta difference| / max |eta| against it (N, E, D, roll, pitch, yaw): "
          + ", ".join(f"{d:.1e}" for d in diff))
    dp_case(ds)
    try:
        import MCSimPython  # noqa: F401
    except ImportError:
        print("MCSimPython is not installed: pip install MCSimPython (benchmark only, a peer)")
        return
    peer, states, count = mcsimpython_loop(N_COMPONENTS, 1, seconds)
    print(f"MCSimPython CSAD_DP_Seakeeping + FluidMemory + WaveLoad ({count} components, {states} memory states), "
          f"dt = {PEER_H} s, {seconds:g} s timed: {peer * 1e3:7.3f} ms/s  ({1 / peer:6.1f}x real time)")
    print(f"  ratio MCSimPython / hydro2vessel per simulated second: {peer / per_second:6.1f}x at the same dt, "
          f"{peer / (auto / NONLINEAR_DURATION):6.1f}x at hydro2vessel's default dt   (target >= 70x)")
    # the 9-direction short-crested sea
    n_f = 22  # 9 x 22 = 198 components: MCSimPython's QTF matrix (6 x 360 x N x N) stays at 0.7 GB
    short, _, setup9 = nonlinear_run(ds, nonlinear_scenario(NONLINEAR_DURATION, PEER_H, n_f, 9), repeat=2)
    full, _, setup_full = nonlinear_run(ds, nonlinear_scenario(NONLINEAR_DURATION, PEER_H, N_COMPONENTS, 9), repeat=1)
    peer9, _, count9 = mcsimpython_loop(n_f, 9, min(seconds, 20.0))
    print(f"9 directions x {n_f} frequencies ({count9} components), dt = {PEER_H} s: hydro2vessel "
          f"{short / NONLINEAR_DURATION * 1e3:7.3f} ms/s ({NONLINEAR_DURATION / short:6.0f}x real time), MCSimPython "
          f"{peer9 * 1e3:8.2f} ms/s ({1 / peer9:6.2f}x real time): ratio {peer9 / (short / NONLINEAR_DURATION):6.1f}x")
    print(f"9 directions x {N_COMPONENTS} frequencies ({setup_full.components.size} components), hydro2vessel only: "
          f"{full:7.3f} s for {NONLINEAR_DURATION:g} s ({NONLINEAR_DURATION / full:6.0f}x real time)")


def steps_case(ds, args):
    """The RK4 path's motion error against a converged run (h = 0.025 s) at the default step and
    beyond it (docs/simulation-rk4.md), and the previous loop at the default step."""
    import reference_rk4

    def run(h, previous=False):
        sc = nonlinear_scenario(NONLINEAR_DURATION, h, output_interval=3.0)
        setup = build_setup(sc, "", ds)
        return setup, (reference_rk4.run(setup)["eta"] if previous else execute(setup, False).motion[:, :6])

    auto, _ = run("auto")
    rules = {name: round(rule["limit"], 4) for name, rule in auto.guidance["rules"].items()}
    print(f"\nRK4 step study, {NONLINEAR_DURATION:g} s: default h = {auto.h:g} s, rule limits {rules} s")
    _, fine = run(0.025)
    scale = np.abs(fine).max(axis=0)
    for h in (0.2, 0.25, 0.3, 0.375, 0.5):
        _, eta = run(h)
        print(f"h = {h:5.3f} s: max |eta - eta(0.025 s)| / max |eta| (N, E, D, roll, pitch, yaw): "
              + ", ".join(f"{d:.1e}" for d in np.abs(eta - fine).max(axis=0) / scale))
    _, old = run(auto.h, previous=True)
    _, new = run(auto.h)
    print(f"previous loop at h = {auto.h:g} s against it: "
          + ", ".join(f"{d:.1e}" for d in np.abs(new - old).max(axis=0) / scale))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", choices=("linear", "nonlinear", "dp", "steps", "all"), default="all",
                        help="nonlinear includes dp")
    parser.add_argument("--baseline-minutes", type=float, default=20.0,
                        help="simulated minutes of the RK4 baseline (scaled to 3 hours)")
    parser.add_argument("--peer-seconds", type=float, default=60.0,
                        help="simulated seconds of MCSimPython's loop and of the previous RK4 loop")
    args = parser.parse_args()
    # the tanker as `hydro2vessel convert` + `hydro2vessel fit` (default settings) give it
    tanker = h2v.read(sample("mss-tanker-wamit", "tanker.out"),
                      particulars=sample("mss-tanker-wamit", "particulars.toml"))
    ds = fitting.fit(tanker)
    if args.case in ("linear", "all"):
        linear_case(ds, args)
    if args.case in ("nonlinear", "all"):
        nonlinear_case(ds, args)
    if args.case == "dp":
        dp_case(ds)
    if args.case in ("steps", "all"):
        steps_case(ds, args)


if __name__ == "__main__":
    main()
