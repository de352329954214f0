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

The environmental loads of :mod:`.environment` on the first body, likewise (:func:`environment`,
packed by :func:`environment_arrays`): current and wind from coefficient tables (the wind speed,
gusts included, as a series on the step grid), quasi-static mooring lines and the nonlinear
damping (quadratic surge resistance, cross-flow drag by strips). Rows of the stage loads ``lo``:
:data:`LOAD_NAMES`.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ..constants import TWO_PI
from . import _jit
from .controller import DPController
from .environment import CurrentLoad, MooringLines, NonlinearDamping, WindLoad

DOFS, KP, KD, KI, OMEGA_REF, SATURATION, MASS, MISC = range(8)
ZETA_REF, FEEDFORWARD, MOTION = range(3)
LOAD_NAMES = ("tau_control", "tau_current", "tau_wind", "tau_moor", "tau_nonlinear_damping")
CONTROL, CURRENT, WIND, MOOR, DAMPING = range(5)
# coefficient loads ep (2, 9): [active, rho / 2, speed, going-to direction, factor of CX, CY, CK, CN, gusts]
ACTIVE, HALF_RHO, SPEED, DIRECTION, FACTORS, GUSTS = 0, 1, 2, 3, 4, 8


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


def _interp(x, xp, fp, m):
    """np.interp(x, xp[:m], fp[:m]) for x inside [xp[0], xp[m - 1]] (a bisection)."""
    lo, hi = 0, m - 1
    if x >= xp[hi]:
        return fp[hi]
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xp[mid] <= x:
            lo = mid
        else:
            hi = mid
    return fp[lo] + (fp[hi] - fp[lo]) / (xp[hi] - xp[lo]) * (x - xp[lo])


def _coefficient_load(p, table, m, speed, eta, nu, out):
    """q [f_X C_X, f_Y C_Y, 0, f_K C_K, 0, f_N C_N], q = rho V_r^2 / 2, of the flow of ``speed``
    going to p[DIRECTION] relative to the hull (:func:`.environment.relative_flow`); the table
    (5, M) = [angle, C_X, C_Y, C_K, C_N] periodic over three turns, m entries."""
    psi = eta[5]
    ua = speed * math.cos(p[DIRECTION] - psi) - nu[0]
    va = speed * math.sin(p[DIRECTION] - psi) - nu[1]
    V = math.hypot(ua, va)
    g = math.atan2(-va, -ua) % TWO_PI
    q = p[HALF_RHO] * V ** 2
    for row, dof in ((1, 0), (2, 1), (3, 3), (4, 5)):
        out[dof] = q * p[FACTORS + row - 1] * _interp(g, table[0], table[row], m)


def _line_tension(d, T, m, dist):
    """The tension of a line at horizontal distance dist: the characteristic (d, T) with m points,
    extrapolated with its end slopes (:meth:`.environment.MooringLines.tension`)."""
    if dist < d[0]:
        return T[0] + (dist - d[0]) * (T[1] - T[0]) / (d[1] - d[0])
    if dist > d[m - 1]:
        return T[m - 1] + (dist - d[m - 1]) * (T[m - 1] - T[m - 2]) / (d[m - 1] - d[m - 2])
    return _interp(dist, d, T, m)


def _mooring(mg, mt, eta, status, out):
    """The quasi-static lines' load: per line mg = [fairlead x, y, z (body), anchor N, E, points]
    and mt = [distances, tensions]; status = [outside, line, distance] of the first distance
    outside its characteristic."""
    psi = eta[5]
    c, s = math.cos(psi), math.sin(psi)
    for a in range(mg.shape[0]):
        rx, ry, rz, aN, aE, m = mg[a, 0], mg[a, 1], mg[a, 2], mg[a, 3], mg[a, 4], int(mg[a, 5])
        dN = aN - (eta[0] + c * rx - s * ry)
        dE = aE - (eta[1] + s * rx + c * ry)
        dist = math.hypot(dN, dE)
        if (dist < mt[a, 0, 0] or dist > mt[a, 0, m - 1]) and status[0] == 0.0:
            status[0], status[1], status[2] = 1.0, a, dist
        tension = _line_tension(mt[a, 0], mt[a, 1], m, dist) / max(dist, 1e-9)
        FN, FE = tension * dN, tension * dE
        fx, fy = c * FN + s * FE, -s * FN + c * FE
        out[0] += fx
        out[1] += fy
        out[3] += -rz * fy        # r x f, f = [fx, fy, 0]
        out[4] += rz * fx
        out[5] += rx * fy - ry * fx


def _crossflow(strips, dp, nu_r, out):
    """The nonlinear damping's load: -[S |u_r| u_r, sum q, 0, 0, 0, sum q x],
    q = (rho/2) T C_d |v_r + x r| (v_r + x r) dx over the strips x; dp = [rho T C_d / 2, S]."""
    u, v, r = nu_r[0], nu_r[1], nu_r[5]
    Y = N = 0.0
    for i in range(strips.shape[1]):
        vx = v + strips[0, i] * r
        q = dp[0] * abs(vx) * vx * strips[1, i]
        Y += q
        N += q * strips[0, i]
    out[0] = -dp[1] * abs(u) * u
    out[1] = -Y
    out[5] = -N


def environment(k, eta, nu, nu_r, tables, sizes, ep, gust, mg, mt, strips, dp, status, lo):
    """The environmental loads on the first body at step index k (the wind speed's sample) for the
    NED pose eta, body velocity nu and relative velocity nu_r: rows CURRENT.. DAMPING of lo."""
    for row in range(1, lo.shape[0]):
        lo[row, :] = 0.0
    for a in range(2):
        if ep[a, ACTIVE] != 0.0:
            speed = gust[min(k, gust.size - 1)] if ep[a, GUSTS] != 0.0 else ep[a, SPEED]
            _coefficient_load(ep[a], tables[a], int(sizes[a]), speed, eta, nu, lo[CURRENT + a])
    if mg.shape[0]:
        _mooring(mg, mt, eta, status, lo[MOOR])
    if dp.shape[0]:
        _crossflow(strips, dp, nu_r, lo[DAMPING])


KERNELS = ("_wrap", "_sign", "_measured", "dp_law", "_interp", "_coefficient_load", "_line_tension", "_mooring",
           "_crossflow", "environment")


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


ENVIRONMENT_ARGUMENTS = ("tables", "sizes", "ep", "gust", "mg", "mt", "strips", "dp", "status")


def environment_arrays(feedback, n_steps: int):
    """The arrays of :func:`environment` (by :data:`ENVIRONMENT_ARGUMENTS`) for the loads of
    ``feedback`` (:attr:`.setup.Setup.feedback`, ``(name, f)`` with ``f.load`` the object of
    :mod:`.environment`) it evaluates, and ``"names"``, ``"rest"``: the compiled loads' names and
    the feedback left to Python (NED forces, user callbacks, other objects)."""
    kinds = {"tau_current": CurrentLoad, "tau_wind": WindLoad, "tau_moor": MooringLines,
             "tau_nonlinear_damping": NonlinearDamping}
    compiled = {name: f.load for name, f in feedback if type(getattr(f, "load", None)) is kinds.get(name)}
    out = {"names": list(compiled), "rest": [(name, f) for name, f in feedback if name not in compiled]}
    tables = [np.zeros((5, 0)), np.zeros((5, 0))]
    ep = np.zeros((2, 9))
    gust = np.zeros(0)
    for a, name in enumerate(("tau_current", "tau_wind")):
        load = compiled.get(name)
        if load is None:
            continue
        table = load.table
        angle = np.concatenate([table.angle - TWO_PI, table.angle, table.angle + TWO_PI])
        tables[a] = np.stack([angle] + [np.tile(table.coefficients[key], 3) for key in ("CX", "CY", "CK", "CN")])
        if name == "tau_current":
            speed, factors = load.V, [load.AF, load.AL, 0.0, load.AL * load.L]
        else:  # the wind speed, mean and gusts, sampled as the Python path samples it
            gust = np.array([load.speed(k) for k in range(n_steps + 2)], float)
            speed, factors = 0.0, [load.AF, load.AL, load.AL * load.HL, load.AL * load.L]
        ep[a] = [1.0, 0.5 * load.rho, speed, load.direction, *factors, float(name == "tau_wind")]
    width = max(t.shape[1] for t in tables)
    out.update(tables=np.stack([np.pad(t, ((0, 0), (0, width - t.shape[1])), constant_values=np.inf) for t in tables]),
               sizes=np.array([t.shape[1] for t in tables], float), ep=ep, gust=gust)
    lines = compiled["tau_moor"].lines if "tau_moor" in compiled else []
    points = max([line[2].size for line in lines], default=0)
    mg, mt = np.zeros((len(lines), 6)), np.zeros((len(lines), 2, points))
    for a, (fairlead, anchor, d, T) in enumerate(lines):
        mg[a] = [*fairlead, *anchor, d.size]
        mt[a, :, :d.size] = d, T
        mt[a, :, d.size:] = np.inf
    out.update(mg=mg, mt=mt)
    damping = compiled.get("tau_nonlinear_damping")
    if damping is None:
        out.update(strips=np.zeros((2, 0)), dp=np.zeros(0))
    else:
        out.update(strips=np.stack([damping.x, np.full(damping.x.size, damping.dx)]),
                   dp=np.array([0.5 * damping.rho * damping.T * damping.Cd, damping.surge]))
    out["status"] = np.zeros(3)
    out["objects"] = compiled
    return out


def report(arrays) -> None:
    """Warn about what the kernels signalled (a mooring line outside its characteristic), as the
    Python path does."""
    status = arrays["status"]
    lines = arrays["objects"].get("tau_moor")
    if status[0] and lines is not None and not lines.warned:
        d = lines.lines[int(status[1])][2]
        warnings.warn(f"mooring line distance {status[2]:.1f} m outside its characteristic "
                      f"[{d[0]:.1f}, {d[-1]:.1f}] m: extrapolated", stacklevel=4)
        lines.warned = True


def compiles(controller) -> bool:
    """Whether :func:`dp_law` evaluates ``controller``: the example DP controller itself (a
    subclass may change the law, so it keeps the Python path)."""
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
    namespace = _jit.plain_namespace(kernels()["plain"], globals(), KERNELS)
    return {name: namespace[name] for name in KERNELS}
