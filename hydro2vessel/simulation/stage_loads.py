"""The state-dependent loads of an RK4 stage as kernels (issue 18): the example DP controller
(:class:`.controller.DPController`) evaluated inside the compiled stage, written once in the numpy
subset numba compiles (:mod:`._jit`), like the wave kernels of :mod:`.rk4`.

The classes of :mod:`.controller` and :mod:`.environment` stay the definition (and the path of the
exact integrator); :func:`dp_arrays` packs a :class:`DPController` into arrays and
:func:`dp_law` evaluates its control law and state derivative from them, term by term as
:meth:`DPController.output_and_derivative` does (tests hold the two to round-off).

Controller arrays: ``cg`` (8, 3) = [dofs, K_p, K_d, K_i, omega_ref, saturation (inf: none),
mass, (reference damping zeta_ref, feedforward, motion-RAO measurement)]; ``cf`` (n_f, n_f + 1) =
[A_f | B_f], the wave filter (n_f = 0: none); ``cs`` (m, 4) = [time, N, E, psi] setpoints, the
first at -inf (the initial setpoint). The state x_c = [reference (3 x [eta_d, eta_d', eta_d''],
row-major), integrators (3), filter (6 x n_f, row-major)]; no controller: ``cg`` has no rows.
"""

from __future__ import annotations

import math

import numpy as np

from . import _jit

TWO_PI = 2.0 * math.pi
DOFS, KP, KD, KI, OMEGA_REF, SATURATION, MASS, MISC = range(8)
ZETA_REF, FEEDFORWARD, MOTION = range(3)


def _wrap(x):
    return (x + math.pi) % TWO_PI - math.pi


def _sign(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


def _measured(index, eta, nu, wv, motion, y):
    """y = [eta_i, nu_i] of the measurement (simulation.md §6): the pose and body velocity, plus
    in motion-RAO mode the wave-frequency motion wv[2], wv[3] (translations rotated to NED)."""
    i = int(index)
    y[0], y[1] = eta[i], nu[i]
    if motion:
        b = 6 * (i // 6)
        q = i - b
        if q < 2:
            c, s = math.cos(eta[b + 5]), math.sin(eta[b + 5])
            y[0] += c * wv[2, b] - s * wv[2, b + 1] if q == 0 else s * wv[2, b] + c * wv[2, b + 1]
        else:
            y[0] += wv[2, i]
        y[1] += wv[3, i]


def dp_law(t, x, eta, nu, wv, cg, cf, cs, tau, dx):
    """The DP controller's output tau (n, only the controlled DOFs non-zero) and state derivative
    dx (n_c) at time t for its state x and the vessel's pose eta and velocity nu (NED pose, body
    velocity; wv: the stage's wave rows, for the motion-RAO measurement)."""
    nf = cf.shape[0]
    motion = cg[MISC, MOTION] != 0.0
    ym = np.empty(6)  # [N, E, psi, u, v, r] measured
    y2 = np.empty(2)
    for a in range(3):
        _measured(cg[DOFS, a], eta, nu, wv, motion, y2)
        ym[a], ym[3 + a] = y2[0], y2[1]
    y = np.empty(6)
    for a in range(6):
        y[a] = x[12 + nf * a] if nf else ym[a]
    target = cs[0]
    for m in range(cs.shape[0]):
        if t >= cs[m, 0]:
            target = cs[m]
    zr = cg[MISC, ZETA_REF]
    for a in range(3):  # the third-order reference filter
        r = target[1 + a]
        if a == 2:
            r = x[6] + _wrap(r - x[6])  # heading steps along the shortest angle
        w = cg[OMEGA_REF, a]
        ref0, ref1, ref2 = x[3 * a], x[3 * a + 1], x[3 * a + 2]
        dx[3 * a] = ref1
        dx[3 * a + 1] = ref2
        dx[3 * a + 2] = w ** 3 * (r - ref0) - (2 * zr + 1) * w ** 2 * ref1 - (2 * zr + 1) * w * ref2
    c, s = math.cos(y[2]), math.sin(y[2])
    dN, dE = y[0] - x[0], y[1] - x[3]
    e = (c * dN + s * dE, -s * dN + c * dE, _wrap(y[2] - x[6]))
    vN, vE = x[1], x[4]
    edot = (y[3] - (c * vN + s * vE), y[4] - (-s * vN + c * vE), y[5] - x[7])
    aN, aE = x[2], x[5]
    accel = (c * aN + s * aE, -s * aN + c * aE, x[8])
    tau[:] = 0.0
    for a in range(3):
        unsat = -cg[KP, a] * e[a] - cg[KD, a] * edot[a] - cg[KI, a] * x[9 + a]
        if cg[MISC, FEEDFORWARD] != 0.0:
            unsat = unsat + cg[MASS, a] * accel[a]
        limit = cg[SATURATION, a]
        tau[int(cg[DOFS, a])] = min(max(unsat, -limit), limit)
        # anti-windup: no integration further into saturation
        winding = abs(unsat) > limit and _sign(-cg[KI, a] * e[a]) == _sign(unsat)
        dx[9 + a] = 0.0 if winding else e[a]
    for a in range(6):  # the Butterworth wave filter of each measured channel
        for p in range(nf):
            total = 0.0
            for q in range(nf):
                total += x[12 + nf * a + q] * cf[p, q]
            dx[12 + nf * a + p] = total + ym[a] * cf[p, nf]


KERNELS = ("_wrap", "_sign", "_measured", "dp_law")


def dp_arrays(controller, motion: bool):
    """(cg, cf, cs) of a :class:`.controller.DPController` (the module docstring), or empty arrays
    (no controller: ``cg`` without rows) for None. ``motion``: the measurement adds the
    wave-frequency motion (motion-RAO mode)."""
    if controller is None:
        return np.zeros((0, 3)), np.zeros((0, 1)), np.zeros((1, 4))
    ctrl = controller
    saturation = np.full(3, np.inf) if ctrl.saturation is None else ctrl.saturation
    cg = np.stack([np.asarray(ctrl.dofs, float), ctrl.Kp, ctrl.Kd, ctrl.Ki, ctrl.w_ref, saturation,
                   ctrl.mass * np.ones(3), [ctrl.z_ref, float(bool(ctrl.feedforward)), float(motion)]]).astype(float)
    cf = np.concatenate([ctrl.Af, ctrl.Bf], axis=1) if ctrl.nf else np.zeros((0, 1))
    cs = np.array([[-np.inf, *ctrl.setpoint]] + [[time, *value] for time, value in ctrl.schedule], float)
    return np.ascontiguousarray(cg), np.ascontiguousarray(cf, float), np.ascontiguousarray(cs)


def compiles(controller) -> bool:
    """Whether :func:`dp_law` evaluates ``controller``: the example DP controller itself (a
    subclass may change the law, so it keeps the Python path)."""
    from .controller import DPController
    return type(controller) is DPController and len(controller.dofs) == 3


_KERNELS = {}


def kernels() -> dict:
    """Compile the kernels (once; when numba is available): ``compiled`` and ``plain`` functions
    by name."""
    if not _KERNELS:
        plain = _jit.compile_module(globals(), KERNELS)
        _KERNELS.update(plain=plain, compiled={name: globals()[name] for name in KERNELS})
    return _KERNELS


def plain_kernels() -> dict:
    """Every kernel as plain numpy calling plain numpy (the reference of the compiled ones)."""
    plain = kernels()["plain"]
    namespace = dict(globals())
    for name in KERNELS:
        namespace[name] = _jit.rebind(plain[name], namespace)
    return {name: namespace[name] for name in KERNELS}
