"""Kinematics of the simulator (simulation.md §1, §2.1): NED poses of the linear model, rotation
and Euler-rate matrices, the current in body axes, the restoring displacement and the Coriolis
terms of the nonlinear model (with the equilibrium moving at the forward speed, the speed
coupling U L xi and the frame terms of a straight course at speed), and the controller's
measurement in motion-RAO mode."""

from __future__ import annotations

import numpy as np

from ..transforms import skew
from .controller import wrap


def body_origin(model, b, psi0, origin):
    rel = model.reference_points[b, :2] - model.reference_points[0, :2]
    c, s = np.cos(psi0), np.sin(psi0)
    return origin + np.array([c * rel[0] - s * rel[1], s * rel[0] + c * rel[1]])


def linear_pose(eta6, psi0, origin_b):
    """NED pose of a body from its linear displacement in the equilibrium frame (simulation.md §1.3)."""
    c, s = np.cos(psi0), np.sin(psi0)
    out = eta6.copy()
    out[0] = origin_b[0] + c * eta6[0] - s * eta6[1]
    out[1] = origin_b[1] + s * eta6[0] + c * eta6[1]
    out[5] = psi0 + eta6[5]
    return out


def pose_function(setup):
    """Fast NED pose of the linear state x at time t (one row), for the time loop."""
    n = setup.n
    c, s = float(np.cos(setup.psi0)), float(np.sin(setup.psi0))
    origins = [body_origin(setup.model, b, setup.psi0, setup.origin) for b in range(setup.n_bodies)]
    U, psi0 = setup.speed, setup.psi0

    def pose(x, t):
        eta = x[:n].copy()
        for b, o in enumerate(origins):
            i = 6 * b
            e1, e2 = x[i], x[i + 1]
            eta[i] = o[0] + U * t * c + c * e1 - s * e2
            eta[i + 1] = o[1] + U * t * s + s * e1 + c * e2
            eta[i + 5] = psi0 + x[i + 5]
        return eta
    return pose


def linear_to_ned(setup, eta, t):
    """NED poses (..., n) from linear displacements (..., n) at times t (the frame moves at U)."""
    eta = np.asarray(eta, float)
    out = eta.copy()
    c, s = np.cos(setup.psi0), np.sin(setup.psi0)
    t = np.asarray(t, float)
    for b in range(setup.n_bodies):
        o = body_origin(setup.model, b, setup.psi0, setup.origin)
        i = 6 * b
        travel = setup.speed * t
        out[..., i] = o[0] + travel * c + c * eta[..., i] - s * eta[..., i + 1]
        out[..., i + 1] = o[1] + travel * s + s * eta[..., i] + c * eta[..., i + 1]
        out[..., i + 5] = setup.psi0 + eta[..., i + 5]
    return out


def rotation(phi, theta, psi):
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    return np.array([[cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
                     [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
                     [-st, ct * sf, ct * cf]])


def euler_rate_matrix(phi, theta):
    cf, sf, ct, tt = np.cos(phi), np.sin(phi), np.cos(theta), np.tan(theta)
    return np.array([[1, sf * tt, cf * tt], [0, cf, -sf], [0, sf / ct, cf / ct]])


def current_body(setup, eta_ned):
    """nu_c per body (n-vector): R(Theta)^T [V_N, V_E, 0] (linear kinematics: heading psi0, no roll/pitch)."""
    n = setup.n
    out = np.zeros(n)
    if not np.any(setup.current_ned):
        return out
    V = np.array([setup.current_ned[0], setup.current_ned[1], 0.0])
    for b in range(setup.n_bodies):
        i = 6 * b
        if setup.kinematics == "linear":
            R = rotation(0.0, 0.0, setup.psi0)
        else:
            R = rotation(*eta_ned[i + 3:i + 6])
        out[i:i + 3] = R.T @ V
    return out


def moving_equilibrium(setup, t):
    """NED poses of the equilibrium at time(s) t (..., n): the initial equilibrium carried along
    the course psi0 at the forward speed U (a straight course at constant speed)."""
    t = np.asarray(t, float)
    eq = np.broadcast_to(setup.equilibrium, t.shape + setup.equilibrium.shape).copy()
    if setup.speed:
        travel = setup.speed * t
        eq[..., 0::6] += (travel * np.cos(setup.psi0))[..., None]
        eq[..., 1::6] += (travel * np.sin(setup.psi0))[..., None]
    return eq


def restoring_displacement(setup, eta_ned, eq):
    """[Rz2(psi)^T ([N, E] - [N, E]_eq); D - D_eq; phi; theta; wrap(psi - psi_eq)] per body: the
    displacement that the restoring matrix multiplies in nonlinear kinematics (simulation.md §2.1);
    ``eq`` (n,) or (..., n), e.g. :func:`moving_equilibrium`. At speed it is the seakeeping
    displacement xi of the straight-course perturbation model."""
    eta_ned = np.asarray(eta_ned, float)
    eq = np.asarray(eq, float)
    vec = np.zeros_like(eta_ned)
    for b in range(setup.n_bodies):
        i = 6 * b
        psi = eta_ned[..., i + 5]
        c, s = np.cos(psi), np.sin(psi)
        dN, dE = eta_ned[..., i] - eq[..., i], eta_ned[..., i + 1] - eq[..., i + 1]
        vec[..., i] = c * dN + s * dE
        vec[..., i + 1] = -s * dN + c * dE
        vec[..., i + 2] = eta_ned[..., i + 2] - eq[..., i + 2]
        vec[..., i + 3:i + 5] = eta_ned[..., i + 3:i + 5]
        vec[..., i + 5] = wrap(psi - eq[..., i + 5])
    return vec


def speed_coupling(setup, xi):
    """U L xi per body, L xi = [0, psi, -theta, 0, 0, 0] (Fossen's unified model): the part of the
    seakeeping velocity xi' = nu - U e1 + U L xi that a pitch or yaw angle adds at forward speed
    (heave velocity of the hull w - U theta, sway v + U psi). Zero at rest."""
    xi = np.asarray(xi, float)
    out = np.zeros_like(xi)
    if setup.speed:
        out[..., 1::6] = setup.speed * xi[..., 5::6]
        out[..., 2::6] = -setup.speed * xi[..., 4::6]
    return out


def coriolis_load(setup, nu, nu_r):
    """C_RB(nu) nu + C_A(nu_r) nu_r (options of simulation.md §2.1), as it appears on the left-hand
    side; at forward speed in nonlinear kinematics also the frame term U M L nu of the
    straight-course perturbation model (Fossen's unified model: the seakeeping acceleration is
    xi'' = nu' + U L nu, L nu = [0, r, -q, 0, 0, 0]) with M = A_inf + A_ext, plus M_RB when the
    rigid-body C_RB(nu) nu (whose linearisation about U e1 it is) is off."""
    model, out = setup.model, np.zeros(setup.n)
    sim = setup.scenario["simulation"]
    if setup.kinematics == "nonlinear" and setup.speed:
        frame_mass = model.total_mass - (model.mass if sim["coriolis"] else 0.0)
        rates = np.zeros(setup.n)
        rates[1::6], rates[2::6] = nu[5::6], -nu[4::6]
        out += setup.speed * (frame_mass @ rates)
    for b in range(setup.n_bodies):
        i = 6 * b
        w = nu[i + 3:i + 6]
        if sim["coriolis"]:
            M = model.mass[i:i + 6, i:i + 6]
            m, M12, M21, Io = M[0, 0], M[:3, 3:], M[3:, :3], M[3:, 3:]
            Sw = skew(w)
            C = np.block([[m * Sw, Sw @ M12], [M21 @ Sw, -skew(Io @ w)]])
            out[i:i + 6] += C @ nu[i:i + 6]
        if sim["added_mass_coriolis"]:
            A = model.added_mass[i:i + 6, i:i + 6]
            vr, wr = nu_r[i:i + 3], nu_r[i + 3:i + 6]
            a1 = A[:3, :3] @ vr + A[:3, 3:] @ wr
            a2 = A[3:, :3] @ vr + A[3:, 3:] @ wr
            C = np.block([[np.zeros((3, 3)), -skew(a1)], [-skew(a1), -skew(a2)]])
            out[i:i + 6] += C @ nu_r[i:i + 6]
    return out


def measurement(setup, eta_ned, nu, wf_eta=None, wf_nu=None):
    """What the controller sees: the pose and body velocity, plus the wave-frequency motion in
    motion-RAO mode (translations rotated to NED)."""
    if wf_eta is None:
        return eta_ned, nu
    eta = eta_ned.copy()
    for b in range(setup.n_bodies):
        i = 6 * b
        psi = eta_ned[i + 5]
        c, s = np.cos(psi), np.sin(psi)
        eta[i] += c * wf_eta[i] - s * wf_eta[i + 1]
        eta[i + 1] += s * wf_eta[i] + c * wf_eta[i + 1]
        eta[i + 2:i + 6] += wf_eta[i + 2:i + 6]
    return eta, nu + wf_nu
