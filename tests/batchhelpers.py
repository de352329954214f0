"""Helpers of the batch tests that dask workers import (module-level, picklable by reference)."""

from __future__ import annotations

import os
import signal
import time

from hydro2vessel.batch.case import run_case


def logged_case(spec, vessel, *, log, victim=None, flag=None):
    """run_case that records each execution in ``log`` (one line per start: pid index) and, for
    the case ``victim`` on its first attempt (no ``flag`` file yet), kills its own worker process
    in the middle of the case (after a pause in which the client fetches the previous results)."""
    with open(log, "a", encoding="utf-8") as handle:
        handle.write(f"{os.getpid()} {spec.index}\n")
    if spec.index == victim and not os.path.exists(flag):
        with open(flag, "w", encoding="utf-8") as handle:
            handle.write(str(os.getpid()))
        time.sleep(1.0)
        os.kill(os.getpid(), signal.SIGKILL)
    return run_case(spec, vessel)


def decoupled_box(omega_max: float = 3.0, speeds=(0.0,)):
    """A synthetic 6-DOF vessel whose DOFs are decoupled and whose coefficients do not depend on
    the frequency: A(w) = A_inf, B(w) = 0, B_v diagonal, F(w, beta) constant in w (heave F0,
    roll F0r sin beta, pitch F0p cos beta, surge/sway cos/sin beta), mean drift constant in w
    (surge d0 cos beta, sway d0 sin beta), a null memory model, the same at every forward speed of ``speeds``. Its response to any spectrum
    has a closed-form integrand |F_i|^2 S(w) / |C_ii - w^2 (M_ii + A_ii) + i w B_ii|^2.
    Returns (dataset, parameters)."""
    import numpy as np

    import hydro2vessel.dataset as dsm
    from hydro2vessel.fitting import store_state_space

    omega = np.linspace(0.05, omega_max, 60)
    beta = np.radians(np.arange(0.0, 360.0, 10.0))
    M = np.diag([1e7, 1e7, 1e7, 2e9, 5e10, 5e10])
    A = np.diag([1e6, 5e6, 8e6, 2e8, 4e10, 4e10])
    C = np.diag([0.0, 0.0, 1.5e7, 3.0e8, 6.0e10, 0.0])
    wn = np.sqrt(np.diag(C) / np.diag(M + A))
    zeta = np.array([0.0, 0.0, 0.15, 0.05, 0.2, 0.0])
    Bv = np.diag(2 * zeta * wn * np.diag(M + A) + np.array([2e5, 2e5, 0, 0, 0, 4e9]))
    F0 = np.array([3e5, 3e5, 2e6, 1e7, 3e8, 0.0])
    ns = len(speeds)
    F = np.zeros((ns, omega.size, beta.size, 6), complex)
    F[..., 0] = F0[0] * np.cos(beta)
    F[..., 1] = F0[1] * np.sin(beta)
    F[..., 2] = F0[2]
    F[..., 3] = F0[3] * np.sin(beta) * 1j
    F[..., 4] = F0[4] * np.cos(beta)
    d0 = 5e4
    D = np.zeros((ns, omega.size, beta.size, 6))
    D[..., 0] = d0 * np.cos(beta)
    D[..., 1] = d0 * np.sin(beta)
    n = omega.size
    ds = dsm.build_dataset(
        omega=omega, wave_direction=beta, forward_speed=list(speeds), dofs=dsm.dof_labels(),
        data={"inertia_matrix": M, "added_mass": np.broadcast_to(A, (ns, n, 6, 6)).copy(),
              "radiation_damping": np.zeros((ns, n, 6, 6)),
              "added_mass_infinite_frequency": np.broadcast_to(A, (ns, 6, 6)).copy(),
              # no speed terms at any speed (stated: the simulator refuses a speed without them)
              "radiation_damping_infinite_frequency": np.zeros((ns, 6, 6)), "radiation_restoring": np.zeros((ns, 6, 6)),
              "hydrostatic_stiffness": C, "viscous_damping": Bv, "excitation_force": F, "mean_drift_force": D,
              "reference_point": np.zeros(3), "phase_reference_point": np.zeros(3), "rho": 1025.0, "g": 9.80665,
              "water_depth": np.inf},
        attrs={"source_code": "synthetic decoupled box (tests)"})
    empty = (-np.eye(1), np.zeros((1, 6)), np.zeros((6, 1)))  # one decoupled state: K_hat = 0
    ds = store_state_space(ds, [empty] * ns, "none (decoupled box)")
    return ds, {"M": M, "A": A, "C": C, "Bv": Bv, "F0": F0, "d0": d0}


def fake_fit(ds, states: int = 2):
    """Stand-in for hydro2vessel.fitting.fit (until it is merged): stores a passive diagonal memory
    model of ``states`` decoupled first-order states per DOF pair, and fails on datasets marked
    ``bad_fit``."""
    import numpy as np

    from hydro2vessel.errors import Hydro2VesselError
    from hydro2vessel.fitting import store_state_space

    if ds.attrs.get("bad_fit"):
        raise Hydro2VesselError("stand-in fit: this dataset is marked bad_fit")
    n = ds.sizes["influenced_dof"]
    models = []
    for _ in range(ds.sizes["forward_speed"]):
        A = -np.eye(states)
        B = np.zeros((states, n))
        B[0, 2] = 1.0
        C = np.zeros((n, states))
        C[2, 0] = 1e5
        models.append((A, B, C))
    return store_state_space(ds, models, f"stand-in fit ({states} states)")
