"""Kinematics of the simulator (simulation.md §1, §2.1): NED poses of the linear model, the current
in body axes, the restoring displacement and the Coriolis terms of the nonlinear model (with the
equilibrium moving at the forward speed, the speed coupling U L xi and the frame terms of a
straight course at speed), and the controller's measurement in motion-RAO mode.

The nonlinear terms are written once, as the row kernels of :mod:`.rk4` (compiled with numba
when available); the functions here apply them to one row or to whole records."""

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


def _rows(x):
    x = np.ascontiguousarray(x, float)
    return x.reshape(1, -1) if x.ndim == 1 else x.reshape(-1, x.shape[-1])


def current_body(setup, eta_ned):
    """nu_c per body (n-vector, or (..., n) for poses (..., n)): R(Theta)^T [V_N, V_E, 0] (linear
    kinematics: heading psi0, no roll/pitch; ``eta_ned`` may then be None)."""
    from . import rk4
    n = setup.n
    nonlinear = setup.kinematics != "linear"
    if not np.any(setup.current_ned) or eta_ned is None or not nonlinear:
        shape = (n,) if eta_ned is None else np.shape(eta_ned)
        if not np.any(setup.current_ned):
            return np.zeros(shape)
        row = rk4.current_rows(np.zeros((1, n)), np.asarray(setup.current_ned, float), False, float(setup.psi0),
                               setup.n_bodies)[0]
        return np.broadcast_to(row, shape).copy()
    rows = rk4.current_rows(_rows(eta_ned), np.asarray(setup.current_ned, float), True, float(setup.psi0),
                            setup.n_bodies)
    return rows.reshape(np.shape(eta_ned))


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
    ``eta_ned`` (n,) or (..., n), ``eq`` (n,) or like eta_ned, e.g. :func:`moving_equilibrium`. At
    speed it is the seakeeping displacement xi of the straight-course perturbation model."""
    from . import rk4
    shape = np.shape(eta_ned)
    eq = np.broadcast_to(np.asarray(eq, float), shape)
    return rk4.restoring_rows(_rows(eta_ned), _rows(eq), setup.n_bodies).reshape(shape)


def speed_coupling(setup, xi):
    """U L xi per body, L xi = [0, psi, -theta, 0, 0, 0] (Fossen's unified model): the part of the
    seakeeping velocity xi' = nu - U e1 + U L xi that a pitch or yaw angle adds at forward speed
    (heave velocity of the hull w - U theta, sway v + U psi). Zero at rest."""
    from . import rk4
    if not setup.speed:
        return np.zeros(np.shape(xi))
    return rk4.speed_coupling_rows(_rows(xi), float(setup.speed)).reshape(np.shape(xi))


def coriolis_load(setup, nu, nu_r):
    """C_RB(nu) nu + C_A(nu_r) nu_r (options of simulation.md §2.1), as it appears on the left-hand
    side, for nu, nu_r (n,) or (..., n); at forward speed in nonlinear kinematics also the frame
    term U M L nu of the straight-course perturbation model (Fossen's unified model: the
    seakeeping acceleration is xi'' = nu' + U L nu, L nu = [0, r, -q, 0, 0, 0]) with
    M = A_inf + A_ext, plus M_RB when the rigid-body C_RB(nu) nu (whose linearisation about U e1 it
    is) is off. :func:`.rk4.coriolis_row` has the formulas."""
    from . import rk4
    model, sim = setup.model, setup.scenario["simulation"]
    U = float(setup.speed) if setup.kinematics == "nonlinear" else 0.0
    frame_mass = model.total_mass - (model.mass if sim["coriolis"] else 0.0)
    out = rk4.coriolis_rows(_rows(nu), _rows(np.broadcast_to(nu_r, np.shape(nu))), np.ascontiguousarray(model.mass),
                            np.ascontiguousarray(model.added_mass), np.ascontiguousarray(frame_mass), U,
                            bool(sim["coriolis"]), bool(sim["added_mass_coriolis"]), setup.n_bodies)
    return out.reshape(np.shape(nu))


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
