"""The integrators' runs of a :class:`.setup.Setup` (simulation.md §7); :func:`.api.simulate`
is the entry point that builds the setup, calls :func:`run_exact` or :func:`run_rk4` and makes
the output dataset (:mod:`.output`).

Two integrators:

* ``exact`` (default for linear kinematics): x_{k+1} = Phi x_k + Gamma0 u_k + Gamma1 (u_{k+1} - u_k)
  with the wave, drift, current and constant loads as first-order-hold inputs; state-dependent
  loads (controller, wind, current coefficients, mooring lines, nonlinear damping, user loads)
  are sampled at t_k and held over the step (a digital controller's zero-order hold);
* ``rk4`` (nonlinear kinematics, Coriolis terms; :mod:`.rk4`): classical RK4 on the vessel and
  controller states with every load evaluated at each stage, the fluid memory integrated
  exponentially on the same stages (ETDRK4), compiled with numba when installed.

Forward speed U (simulation.md §2.3): linear kinematics integrate the perturbation about a
straight course at U (the equilibrium frame moves at U along psi0; no resistance, no thrust).
Nonlinear kinematics carry the total body velocity nu and write the same hydrodynamics in the
seakeeping perturbations of that course (Fossen's unified model): memory and B_lin act on
xi' = nu_r - U e1 + U L xi, C and E_U on the displacement xi from the equilibrium moving at U, the
frame terms U (M_RB + A_inf) L nu join the Coriolis loads, and a constant propulsion force
(:attr:`Setup.propulsion`) balances the resistance B_lin U e1 (+ d_nl(U e1)) the model implies. So
both kinematics agree at small amplitudes; the mean speed is checked against U.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import rk4
from .controller import rk4_held
from .environment import feedback_loads
from .integrate import LinearRecursion, exact_discretisation
from .kinematics import linear_to_ned, measurement, pose_function
from .rk4 import current_body
from .setup import Setup


@dataclass(kw_only=True)
class Record:
    """What a run keeps at the output steps."""

    steps: np.ndarray                 # output step indices
    motion: np.ndarray                # (n_out, 2n): eta (linear state or NED pose), nu
    memory_force: np.ndarray          # (n_out, n): mu = C_r x_r
    exogenous: dict                   # name -> (n_out, ...)
    feedback: dict                    # name -> (n_out, n)
    reference: list = field(default_factory=list)
    memory_states: np.ndarray | None = None  # (n_out, n_r) when asked for


def run_exact(setup: Setup, bar=None) -> Record:
    model, n, h = setup.model, setup.n, setup.h
    F, G = model.system_matrices(setup.memory_input)
    Phi, Gam0, Gam1 = exact_discretisation(F, G, h)
    # contiguous copies: a strided matrix makes every matrix-vector product slower
    Phi = np.ascontiguousarray(Phi)
    PhiT = np.ascontiguousarray(Phi.T)
    chunk = setup.scenario["simulation"]["chunk"]
    every = setup.output_every
    # super-steps: the output stride when it is long enough (no fill needed), else 32 with fill
    stride = every if every >= 8 and chunk % every == 0 else 32
    A0T, A1T = np.ascontiguousarray((Gam0 - Gam1).T), np.ascontiguousarray(Gam1.T)
    nu_c = current_body(setup, None)
    current_input = nu_c @ (A0T[n:] + A1T[n:])
    keep_memory = setup.scenario["simulation"]["save_memory_states"]
    # what is recorded: the motions [eta, nu] and the memory force mu = C_r x_r (all states only
    # when the memory states are kept)
    recorded = np.zeros((3 * n, model.n_states))
    recorded[:2 * n, :2 * n] = np.eye(2 * n)
    recorded[2 * n:, 2 * n:] = model.memory_C
    recursion = LinearRecursion(Phi, A0T[:n].T, A1T[:n].T, current_input, p=stride, fill=stride != every,
                                outputs=None if keep_memory else recorded)
    Gzoh = np.ascontiguousarray(Gam0[:, :n])
    sampler = setup.waves.sampler(h, chunk)
    N = setup.n_steps
    ctrl = setup.controller
    x = setup.x0.copy()
    t0 = 0.0
    eta_ned0 = linear_to_ned(setup, x[:n], t0)
    xc = ctrl.initial_state(t0, eta_ned0, x[n:2 * n]) if ctrl is not None else np.zeros(0)
    use_step = ctrl is not None and hasattr(ctrl, "step")
    has_update = ctrl is not None and hasattr(ctrl, "update")
    forward = np.zeros(n)
    forward[0::6] = setup.speed
    pose = pose_function(setup)
    closed = bool(setup.feedback) or ctrl is not None
    steps_out = np.arange(0, N + 1, setup.output_every)
    n_out = steps_out.size
    motion = np.empty((n_out, 2 * n))
    memory_force = np.empty((n_out, n))
    memory_states = np.empty((n_out, model.n_memory)) if keep_memory else None
    CrT = np.ascontiguousarray(model.memory_C.T)
    exo_out: dict = {}
    fb_out: dict = {name: np.zeros((n_out, n)) for name, _ in setup.feedback}
    if ctrl is not None:
        fb_out["tau_control"] = np.zeros((n_out, n))
    reference = []
    wf = setup.waves.motion is not None
    next_block = sampler.block(0)
    out_pos = 0
    n_chunks = -(-(N + 1) // chunk)
    for q in range(n_chunks):
        block, next_block = next_block, sampler.block(q + 1)
        # the known loads at the chunk's steps and the next chunk's first (first-order hold)
        tau = np.concatenate([block["tau_wave1"] + block["tau_drift"],
                              next_block["tau_wave1"][:1] + next_block["tau_drift"][:1]]) + setup.constant_load
        first = q * chunk
        last = min(first + chunk, N + 1)  # steps first .. last-1 of this chunk
        # output rows of this chunk (steps_out = 0, every, 2 every, ...)
        rows = np.arange(-(-first // every) * every, last, every)
        local = rows - first
        for name in ("tau_wave1", "tau_drift", "wave_elevation", "eta_wf", "nu_wf"):
            if name in block:
                if name not in exo_out:
                    exo_out[name] = np.empty((n_out,) + block[name].shape[1:])
                exo_out[name][out_pos:out_pos + rows.size] = block[name][local]
        if not closed:
            # the time loop proper, x_{k+1} = Phi x_k + B0 tau_k + B1 tau_{k+1} + c, for the whole chunk
            # in BLAS products
            buffer, x = recursion.run(x, tau)
            kept = buffer[local] if recursion.fill else buffer[local // every]
            motion[out_pos:out_pos + rows.size] = kept[:, :2 * n]
            memory_force[out_pos:out_pos + rows.size] = (kept[:, 2 * n:] if recursion.outputs is not None
                                                         else kept[:, 2 * n:] @ CrT)
            if keep_memory:
                memory_states[out_pos:out_pos + rows.size] = kept[:, 2 * n:]
        else:
            W = tau[:-1] @ A0T[:n] + tau[1:] @ A1T[:n] + current_input
            record_set = set(local.tolist())
            j = out_pos
            for m in range(last - first):
                k = first + m
                t = k * h
                eta_ned = pose(x, t)
                nu = x[n:2 * n]
                nu_abs = nu + forward if setup.speed else nu
                names = {} if m in record_set else None
                fb = feedback_loads(setup, k, eta_ned, nu_abs, nu - nu_c, names) if setup.feedback else 0.0
                if ctrl is not None:
                    meas = measurement(setup, eta_ned, nu_abs, block["eta_wf"][m] if wf else None,
                                        block["nu_wf"][m] if wf else None)
                    if has_update:
                        tau_c, xc_next = ctrl.update(t, xc, *meas, h)
                    else:
                        tau_c = ctrl.output(t, xc, *meas)
                        xc_next = ctrl.step(t, xc, *meas, h) if use_step else rk4_held(ctrl, t, xc, *meas, h)
                    fb = fb + tau_c
                if m in record_set:
                    motion[j] = x[:2 * n]
                    memory_force[j] = x[2 * n:] @ CrT
                    if keep_memory:
                        memory_states[j] = x[2 * n:]
                    for name, value in names.items():
                        fb_out[name][j] = value
                    if ctrl is not None:
                        fb_out["tau_control"][j] = tau_c
                        if hasattr(ctrl, "record"):
                            reference.append(ctrl.record(t, xc))
                    j += 1
                if k < N:
                    if ctrl is not None:
                        xc = xc_next
                    x = x @ PhiT + W[m] + Gzoh @ fb
        out_pos += rows.size
        if bar is not None:
            bar.update(last - first)
    return Record(steps=steps_out, motion=motion, memory_force=memory_force, exogenous=exo_out, feedback=fb_out,
                  reference=reference, memory_states=memory_states)


def run_rk4(setup: Setup, bar=None) -> Record:
    """Fixed-step RK4 on [eta, nu, x_c] with all loads at each stage and the fluid memory by
    exponential integration (:mod:`.rk4`)."""
    out = rk4.run(setup, bar)
    exogenous = out["exogenous"]
    if setup.kinematics == "nonlinear" and "wave_elevation" not in exogenous:
        exogenous["wave_elevation"] = _elevation_nonlinear(setup, out_times(setup), out["motion"][:, :setup.n])
    return Record(steps=np.arange(0, setup.n_steps + 1, setup.output_every), motion=out["motion"],
                  memory_force=out["memory_force"], exogenous=exogenous, feedback=out["feedback"],
                  reference=out["reference"], memory_states=out["memory_states"])


def out_times(setup) -> np.ndarray:
    return np.arange(0, setup.n_steps + 1, setup.output_every) * setup.h


def _elevation_nonlinear(setup, t, eta_ned, rows: int = 4096):
    """Wave elevation at the earth origin and at the phase reference point of the vessel's actual
    pose (first body), (n_t, 2); in blocks of ``rows`` times."""
    c = setup.components
    p = setup.waves.phase_ref[:2] - setup.model.reference_points[0, :2]
    out = np.empty((t.size, 2))
    cos_chi, sin_chi = np.cos(c.direction), np.sin(c.direction)
    for start in range(0, t.size, rows):
        sl = slice(start, start + rows)
        psi = eta_ned[sl, 5]
        N = eta_ned[sl, 0] + np.cos(psi) * p[0] - np.sin(psi) * p[1]
        E = eta_ned[sl, 1] + np.sin(psi) * p[0] + np.cos(psi) * p[1]
        time = np.multiply.outer(t[sl], c.omega) + c.phase
        out[sl, 0] = np.cos(time) @ c.amplitude
        out[sl, 1] = np.cos(time - c.wavenumber * (N[:, None] * cos_chi + E[:, None] * sin_chi)) @ c.amplitude
    return out
