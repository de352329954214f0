"""Kinematics of the simulator (simulation.md §1, §2.1): NED poses of the linear model, the
equilibrium moving at the forward speed, and the controller's measurement in motion-RAO mode.

The nonlinear terms (current in body axes, restoring displacement, speed coupling U L xi, Coriolis
and frame terms) are written once, as the row kernels of :mod:`.rk4` (compiled with numba when
available); :mod:`.rk4` also applies them to a setup's whole records (``current_body``,
``restoring_displacement``, ``speed_coupling``, ``coriolis_load``). This module imports no other
module of the simulator."""

from __future__ import annotations

import numpy as np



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
