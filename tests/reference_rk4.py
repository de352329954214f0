"""The RK4 path of the simulator as it was before issue 18, kept as an independent reference.

A plain loop: classical RK4 on the full state [eta, nu, x_r] (the memory states inside RK4), the
wave loads of every stage from :class:`DirectionalTable` interpolation per component and the
phase a_j exp(i(omega_j t + eps_j - k_j (N cos chi_j + E sin chi_j))) computed directly, the
kinematics as explicit matrices (R(Theta), T(Theta), the skew-symmetric Coriolis matrices of
simulation.md §2.1). No controller or Python-level loads. It shares nothing with
``hydro2vessel.simulation.rk4`` but the setup (model matrices, wave components and tables).
"""

from __future__ import annotations

import numpy as np

from hydro2vessel.simulation.loads import ramp
from hydro2vessel.transforms import skew

TWO_PI = 2.0 * np.pi


def rotation(phi, theta, psi):
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    return np.array([[cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
                     [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
                     [-st, ct * sf, ct * cf]])


def euler_rate_matrix(phi, theta):
    cf, sf, ct, tt = np.cos(phi), np.sin(phi), np.cos(theta), np.tan(theta)
    return np.array([[1, sf * tt, cf * tt], [0, cf, -sf], [0, sf / ct, cf / ct]])


def wrap(a):
    return np.mod(a + np.pi, TWO_PI) - np.pi


def coriolis_load(setup, nu, nu_r):
    model, out = setup.model, np.zeros(setup.n)
    sim = setup.scenario["simulation"]
    if setup.speed:
        frame_mass = model.total_mass - (model.mass if sim["coriolis"] else 0.0)
        rates = np.zeros(setup.n)
        rates[1::6], rates[2::6] = nu[5::6], -nu[4::6]
        out += setup.speed * (frame_mass @ rates)
    for b in range(setup.n_bodies):
        i = 6 * b
        w = nu[i + 3:i + 6]
        if sim["coriolis"]:
            M = model.mass[i:i + 6, i:i + 6]
            Sw = skew(w)
            C = np.block([[M[0, 0] * Sw, Sw @ M[:3, 3:]], [M[3:, :3] @ Sw, -skew(M[3:, 3:] @ w)]])
            out[i:i + 6] += C @ nu[i:i + 6]
        if sim["added_mass_coriolis"]:
            A = model.added_mass[i:i + 6, i:i + 6]
            vr, wr = nu_r[i:i + 3], nu_r[i + 3:i + 6]
            a1, a2 = A[:3, :3] @ vr + A[:3, 3:] @ wr, A[3:, :3] @ vr + A[3:, 3:] @ wr
            C = np.block([[np.zeros((3, 3)), -skew(a1)], [-skew(a1), -skew(a2)]])
            out[i:i + 6] += C @ nu_r[i:i + 6]
    return out


def wave_loads(setup, t, eta_ned):
    """tau_wave1, tau_drift at time t for the per-body NED poses (force-RAO mode)."""
    loads, c = setup.waves, setup.components
    r = float(ramp(t, setup.T_ramp))
    tau1, drift = np.zeros(setup.n), np.zeros(setup.n)
    for b, entry in enumerate(loads.per_body):
        pose = eta_ned[6 * b:6 * b + 6]
        e = c.amplitude * np.exp(1j * (c.omega * t + c.spatial_phase(pose[0], pose[1])))
        beta = np.mod(c.direction - pose[5], TWO_PI)
        rows = slice(6 * b, 6 * b + 6)
        for name, (table, per_heading) in entry.items():
            values = table.interpolate_heading(per_heading, beta)
            if name == "force":
                tau1[rows] = r * np.real(e @ values)
            elif name == "drift":
                if loads.drift == "mean":
                    drift[rows] = r**2 * (c.amplitude**2) @ values
                else:
                    drift[rows] = r**2 * np.real(np.conj(e.sum()) * (e @ values))
    return tau1, drift


def run(setup):
    """Nonlinear kinematics by classical RK4 on [eta, nu, x_r]: dict of the recorded eta, nu, memory
    force, tau_wave1 and tau_drift at the output steps."""
    model, n, h = setup.model, setup.n, setup.h
    assert setup.kinematics == "nonlinear" and setup.controller is None and not setup.feedback
    setup.waves.prepare_nonlinear()
    Minv = np.linalg.inv(model.total_mass)
    Ar, Br, Cr = model.memory_A, model.memory_B, model.memory_C
    B_lin, K = model.damping, model.stiffness
    V = np.array([setup.current_ned[0], setup.current_ned[1], 0.0])
    U, psi0 = setup.speed, setup.psi0

    def equilibrium(t):
        eq = setup.equilibrium.copy()
        eq[0::6] += U * t * np.cos(psi0)
        eq[1::6] += U * t * np.sin(psi0)
        return eq

    def f(t, X):
        eta, nu, xr = X[:n], X[n:2 * n], X[2 * n:]
        nu_c, xi, eta_dot = np.zeros(n), np.zeros(n), np.zeros(n)
        eq = equilibrium(t)
        for b in range(setup.n_bodies):
            i = 6 * b
            R = rotation(*eta[i + 3:i + 6])
            nu_c[i:i + 3] = R.T @ V
            psi = eta[i + 5]
            d = eta[i:i + 2] - eq[i:i + 2]
            xi[i:i + 2] = rotation(0.0, 0.0, psi)[:2, :2].T @ d
            xi[i + 2] = eta[i + 2] - eq[i + 2]
            xi[i + 3:i + 5] = eta[i + 3:i + 5]
            xi[i + 5] = wrap(psi - eq[i + 5])
            eta_dot[i:i + 3] = R @ nu[i:i + 3]
            eta_dot[i + 3:i + 6] = euler_rate_matrix(eta[i + 3], eta[i + 4]) @ nu[i + 3:i + 6]
        nu_r = nu - nu_c
        tau1, drift = wave_loads(setup, t, eta)
        delta = (nu_r if setup.memory_input == "nu_r" else nu).copy()
        damping = B_lin @ nu_r
        if U:
            slip = np.zeros(n)
            slip[1::6], slip[2::6] = U * xi[5::6], -U * xi[4::6]
            delta += slip
            delta[0::6] -= U
            damping = B_lin @ (nu_r + slip) - setup.propulsion
        total = tau1 + drift + setup.constant_load - Cr @ xr - damping - K @ xi - coriolis_load(setup, nu, nu_r)
        return np.concatenate([eta_dot, Minv @ total, Ar @ xr + Br @ delta]), tau1, drift

    X = setup.x0.copy()
    rows = []
    for k in range(setup.n_steps + 1):
        t = k * h
        if k % setup.output_every == 0:
            _, tau1, drift = f(t, X)
            rows.append((X[:2 * n].copy(), Cr @ X[2 * n:], tau1, drift))
        if k == setup.n_steps:
            break
        k1 = f(t, X)[0]
        k2 = f(t + h / 2, X + h / 2 * k1)[0]
        k3 = f(t + h / 2, X + h / 2 * k2)[0]
        k4 = f(t + h, X + h * k3)[0]
        X = X + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    motion, mu, tau1, drift = (np.array(v) for v in zip(*rows))
    return {"eta": motion[:, :n], "nu": motion[:, n:], "memory_force": mu, "tau_wave1": tau1, "tau_drift": drift}
