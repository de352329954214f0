"""Fixed-step RK4 of the simulator (simulation.md §1.2, §5, §7.1): nonlinear kinematics at the
cost of the linear path (issue 18).

One step from t_k to t_k + h:

* **Vessel states** X = [eta, nu, x_c] (6 N_bodies poses and velocities, controller states):
  classical RK4 with every load evaluated at each stage (t_k, t_k + h/2 twice, t_k + h).
* **Fluid memory** x_r' = A_r x_r + B_r delta(t), mu = C_r x_r (linear, possibly stiff): the
  exponential Runge-Kutta scheme of Cox & Matthews (ETDRK4, 2002) on the same four stages, the
  vessel states being its "nonlinear part". The homogeneous part e^{A_r h} is exact; the input
  (the memory's velocity delta at the stages) enters through the exact integral of the quadratic
  through delta_1, (delta_2 + delta_3)/2, delta_4:

      x_r,k+1 = Phi x_r,k + W1 delta_1 + W2 (delta_2 + delta_3) + W3 delta_4,
      W1 = h (phi1 - 3 phi2 + 4 phi3) B_r,  W2 = 2 h (phi2 - 2 phi3) B_r,  W3 = h (4 phi3 - phi2) B_r,

  phi_j = phi_j(A_r h) (:func:`.integrate.memory_propagators`). The stage memory states are
  Cox and Matthews' predictions: a = Phi_1/2 x + G delta_1, b = Phi_1/2 x + G delta_2,
  c = Phi_1/2 a + G (2 delta_3 - delta_1), G = (h/2) phi1(A_r h/2) B_r; only their outputs C_r x
  are formed (one (3n x n_r) product per step). With A_r -> 0 the scheme is the classical RK4 of
  the full state, so it keeps RK4's 4th order (measured: the error falls 16-fold per halved step);
  it is exact for inputs that are quadratic over a step, so a fast memory mode keeps its static
  gain, and it is stable for any memory pole, which therefore no longer limits the step. Cost per
  step: one (3n x n_r) and one (n_r x n_r) product instead of four (n_r x n_r) products.
* **Waves** (§5.1, §5.3, §5.4): the time factors a_j e^{i(omega_j t + eps_j)} are advanced by a
  rotation per half step and recomputed exactly every :data:`ANCHOR` steps (the values depend on
  the step index only, never on the run's length). The spatial factors e^{-i k_j s},
  s = N cos chi_j + E sin chi_j at the stage's pose, are moved between stages by their 6-term
  series when |k_j ds| <= :data:`TAYLOR_LIMIT` (relative error <= 2.2e-11 per move, <= 6e-9
  between two exact anchors) and recomputed exactly otherwise. The force, motion and drift
  tables are held per component at every data heading; summed per distinct wave direction, the
  periodic linear interpolation in the relative heading is that of the two bracketing headings'
  sums (exact: no heading tolerance). Newman's drift is Re{conj(sum_j e_j) sum_j e_j D_j}, O(N).
  ``update_heading_every = m > 1`` holds the heading weights for m steps, an approximation whose
  error in the first-order load is at most |r| m h sum_j a_j max_beta |dF_j/dbeta| for a yaw rate
  r (tested on a turning vessel).

The kernels are written once, as loops in the numpy subset numba compiles (:mod:`._jit`): with
numba installed the whole time loop of a run without Python-level loads runs compiled, the example
DP controller, current and wind coefficient loads, mooring lines and nonlinear damping included
(:mod:`.stage_loads`, evaluated inside the compiled stage); a run with user callbacks, a user
controller or a force fixed in NED (or linear kinematics with RK4) loops in Python and calls the
compiled kernels per stage (:class:`Hook`).
Without numba the same code runs as plain numpy (vectorised forms of the wave sums and of the
small loop helpers, :data:`PLAIN_HELPERS`); tests hold both to round-off.

Step size (:func:`.integrate.step_guidance`): RK4's relative frequency (phase) error on an
oscillation of frequency w is (w h)^4 / 120, its amplitude error (w h)^5 / 144 per radian. The
default step (``time_step = "auto"``) keeps the frequency error <= 3e-5 (3e-6 with
``verification``) for the vessel's fastest mode (its restoring modes and the eigenvalues of the
linearised model dominated by the vessel states) and for the highest encounter frequency of the
first-order response: w h <= (120 eps)^(1/4) = 0.245 (0.138); h |lambda| <= 2.5 on the vessel's
eigenvalues for stability. Memory poles are exempt. On the tanker in irregular seas this keeps
the motions' discretisation error below 1e-4 of their range (docs/simulation-rk4.md).
"""

from __future__ import annotations

import math

import numpy as np

from ..constants import TWO_PI
from . import _jit, stage_loads
from .environment import feedback_loads
from .kinematics import linear_to_ned, measurement, pose_function

dp_law = stage_loads.dp_law  # the compiled stage loads (compiled with these kernels)
environment = stage_loads.environment

ANCHOR = 64  # steps between exact recomputations of the wave components' time factors

# The kernels take a few packed arrays (numba compiles and calls those much faster than tuples
# of many arrays). Vessel: vm (6, n, n) = [M^-1, B_lin, C + C_ext + E_U, M_RB, A_inf, frame mass],
# vv (3, n) = [propulsion, constant load, equilibrium pose], vp = the scalars below.
# Memory: Phi (n_r, n_r), Wm (3, n_r, n) = [W1, W2, W3], Mo (3 n, n_r) = [C_r; C_r Phi_1/2;
# C_r Phi], Md (5, n, n): the stage outputs' input matrices, C_r x at stage 2 = Mo_1/2 x + Md[0] delta_1,
# stage 3: Mo_1/2 x + Md[1] delta_1 + Md[2] delta_2, stage 4: Mo_1 x + Md[3] delta_1 + Md[4] delta_3.
# Waves (components grouped by distinct direction): comp (4, n_c) = [a, omega, eps, k], groups
# (n_d + 1,) the groups' bounds, dirs (3, n_d) = [chi, cos chi, sin chi], hd (3, n_h + 1) =
# [headings, headings with the 2 pi wrap, gap after heading]; tables (n_b, n_h, n_c, 12) of force
# and motion ([Re, Im] side by side) and (n_b, n_h, n_c, 6) of drift; mean (n_b, n_d, n_h, 6) =
# sum_j a_j^2 D_j per group and heading; held (n_b, n_d, 4) = the heading weights (i0, i1, w,
# cos beta) in use; spatial (n_b, n_c), base (n_b, n_d): the spatial factors and the s they
# belong to; wp = [drift mode, U, T_ramp, status, beta].
NB, NONLINEAR, NU_R, SPEED, PSI0, VN, VE, CORIOLIS, MUNK = range(9)
MINV, DAMPING, STIFFNESS, MASS, ADDED, FRAME = range(6)
PROPULSION, CONSTANT, EQUILIBRIUM = range(3)
AMPLITUDE, OMEGA, PHASE, WAVENUMBER = range(4)
DRIFT_MODE, WAVE_SPEED, T_RAMP, STATUS, STATUS_BETA = range(5)


# ---------------------------------------------------------------------------------------------
# kinematics of one state row (the *_rows functions apply them to whole records, for the output)
# ---------------------------------------------------------------------------------------------
def wrap_scalar(x):
    return (x + math.pi) % TWO_PI - math.pi


def restoring_row(eta, eq, nb, out):
    """[Rz2(psi)^T ([N, E] - [N, E]_eq); D - D_eq; phi; theta; wrap(psi - psi_eq)] per body into
    out (simulation.md §2.1): the displacement the restoring matrix multiplies."""
    for b in range(nb):
        i = 6 * b
        c, s = math.cos(eta[i + 5]), math.sin(eta[i + 5])
        dN, dE = eta[i] - eq[i], eta[i + 1] - eq[i + 1]
        out[i] = c * dN + s * dE
        out[i + 1] = -s * dN + c * dE
        out[i + 2] = eta[i + 2] - eq[i + 2]
        out[i + 3] = eta[i + 3]
        out[i + 4] = eta[i + 4]
        out[i + 5] = wrap_scalar(eta[i + 5] - eq[i + 5])


def speed_coupling_row(xi, U, out):
    """U L xi, L xi = [0, psi, -theta, 0, 0, 0] per body into out (Fossen's unified model): the
    part of the seakeeping velocity nu - U e1 + U L xi that a pitch or yaw angle adds at speed U."""
    out[:] = 0.0
    for i in range(0, xi.size, 6):
        out[i + 1] = U * xi[i + 5]
        out[i + 2] = -U * xi[i + 4]


def current_row(eta, current, nonlinear, psi0, nb, out):
    """nu_c = R(Theta)^T [V_N, V_E, 0] per body into out; linear kinematics: heading psi0, no roll
    or pitch."""
    VN, VE = current[0], current[1]
    out[:] = 0.0
    for b in range(nb):
        i = 6 * b
        phi, theta, psi = (eta[i + 3], eta[i + 4], eta[i + 5]) if nonlinear else (0.0, 0.0, psi0)
        cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
        cp, sp = math.cos(psi), math.sin(psi)
        out[i] = cp * ct * VN + sp * ct * VE
        out[i + 1] = (-sp * cf + cp * st * sf) * VN + (cp * cf + sf * st * sp) * VE
        out[i + 2] = (sp * sf + cp * cf * st) * VN + (-cp * sf + st * sp * cf) * VE


def _cross_add(out, i, sign, a0, a1, a2, b0, b1, b2):
    """out[i:i+3] += sign (a x b)."""
    out[i] += sign * (a1 * b2 - a2 * b1)
    out[i + 1] += sign * (a2 * b0 - a0 * b2)
    out[i + 2] += sign * (a0 * b1 - a1 * b0)


def coriolis_row(nu, nu_r, mass, added_mass, frame_mass, U, coriolis, added_mass_coriolis, nb, out):
    """C_RB(nu) nu + C_A(nu_r) nu_r (simulation.md §2.1) per body into out, as on the left-hand
    side, plus the frame term U M L nu of a straight course at speed U (L nu = [0, r, -q, 0, 0, 0]
    per body; U = 0 without it).

    C_RB(nu) nu = [m w x v + w x (M12 w);  M21 (w x v) - (I_o w) x w] (Fossen's
    linear-velocity-independent form), C_A(nu_r) nu_r = [-a1 x w_r;  -a1 x v_r - a2 x w_r] with
    [a1; a2] = A_inf nu_r (the Munk terms)."""
    n = 6 * nb
    out[:] = 0.0
    if U != 0.0:
        for row in range(n):
            total = 0.0
            for b in range(nb):
                total += frame_mass[row, 6 * b + 1] * nu[6 * b + 5] - frame_mass[row, 6 * b + 2] * nu[6 * b + 4]
            out[row] = U * total
    for b in range(nb):
        i = 6 * b
        if coriolis:
            u, v, w, p, q, r = nu[i], nu[i + 1], nu[i + 2], nu[i + 3], nu[i + 4], nu[i + 5]
            m = mass[i, i]
            wv0, wv1, wv2 = q * w - r * v, r * u - p * w, p * v - q * u   # w x v
            out[i] += m * wv0
            out[i + 1] += m * wv1
            out[i + 2] += m * wv2
            c0 = mass[i, i + 3] * p + mass[i, i + 4] * q + mass[i, i + 5] * r              # M12 w
            c1 = mass[i + 1, i + 3] * p + mass[i + 1, i + 4] * q + mass[i + 1, i + 5] * r
            c2 = mass[i + 2, i + 3] * p + mass[i + 2, i + 4] * q + mass[i + 2, i + 5] * r
            _cross_add(out, i, 1.0, p, q, r, c0, c1, c2)
            for a in range(3):
                out[i + 3 + a] += mass[i + 3 + a, i] * wv0 + mass[i + 3 + a, i + 1] * wv1 + mass[i + 3 + a, i + 2] * wv2
            I0 = mass[i + 3, i + 3] * p + mass[i + 3, i + 4] * q + mass[i + 3, i + 5] * r  # I_o w
            I1 = mass[i + 4, i + 3] * p + mass[i + 4, i + 4] * q + mass[i + 4, i + 5] * r
            I2 = mass[i + 5, i + 3] * p + mass[i + 5, i + 4] * q + mass[i + 5, i + 5] * r
            _cross_add(out, i + 3, -1.0, I0, I1, I2, p, q, r)
        if added_mass_coriolis:
            a = np.zeros(6)
            for row in range(6):
                for col in range(6):
                    a[row] += added_mass[i + row, i + col] * nu_r[i + col]
            _cross_add(out, i, -1.0, a[0], a[1], a[2], nu_r[i + 3], nu_r[i + 4], nu_r[i + 5])
            _cross_add(out, i + 3, -1.0, a[0], a[1], a[2], nu_r[i], nu_r[i + 1], nu_r[i + 2])
            _cross_add(out, i + 3, -1.0, a[3], a[4], a[5], nu_r[i + 3], nu_r[i + 4], nu_r[i + 5])


def restoring_rows(eta, eq, nb):
    """:func:`restoring_row` of every row of eta, eq (m, n)."""
    out = np.empty_like(eta)
    for row in range(eta.shape[0]):
        restoring_row(eta[row], eq[row], nb, out[row])
    return out


def speed_coupling_rows(xi, U):
    out = np.empty_like(xi)
    for row in range(xi.shape[0]):
        speed_coupling_row(xi[row], U, out[row])
    return out


def current_rows(eta, current, nonlinear, psi0, nb):
    out = np.empty((eta.shape[0], 6 * nb))
    for row in range(eta.shape[0]):
        current_row(eta[row], current, nonlinear, psi0, nb, out[row])
    return out


def coriolis_rows(nu, nu_r, mass, added_mass, frame_mass, U, coriolis, added_mass_coriolis, nb):
    out = np.empty_like(nu)
    for row in range(nu.shape[0]):
        coriolis_row(nu[row], nu_r[row], mass, added_mass, frame_mass, U, coriolis, added_mass_coriolis, nb,
                     out[row])
    return out


# the row kernels applied to a setup's poses and velocities: one row or whole records (the output)
def _rows(x):
    x = np.ascontiguousarray(x, float)
    return x.reshape(1, -1) if x.ndim == 1 else x.reshape(-1, x.shape[-1])


def current_body(setup, eta_ned):
    """nu_c per body (n-vector, or (..., n) for poses (..., n)): R(Theta)^T [V_N, V_E, 0] (linear
    kinematics: heading psi0, no roll/pitch; ``eta_ned`` may then be None)."""
    n = setup.n
    nonlinear = setup.kinematics != "linear"
    if not np.any(setup.current_ned) or eta_ned is None or not nonlinear:
        shape = (n,) if eta_ned is None else np.shape(eta_ned)
        if not np.any(setup.current_ned):
            return np.zeros(shape)
        row = current_rows(np.zeros((1, n)), np.asarray(setup.current_ned, float), False, float(setup.psi0),
                           setup.n_bodies)[0]
        return np.broadcast_to(row, shape).copy()
    rows = current_rows(_rows(eta_ned), np.asarray(setup.current_ned, float), True, float(setup.psi0),
                        setup.n_bodies)
    return rows.reshape(np.shape(eta_ned))


def restoring_displacement(setup, eta_ned, eq):
    """[Rz2(psi)^T ([N, E] - [N, E]_eq); D - D_eq; phi; theta; wrap(psi - psi_eq)] per body: the
    displacement that the restoring matrix multiplies in nonlinear kinematics (simulation.md §2.1);
    ``eta_ned`` (n,) or (..., n), ``eq`` (n,) or like eta_ned, e.g. :func:`.kinematics.moving_equilibrium`. At
    speed it is the seakeeping displacement xi of the straight-course perturbation model."""
    shape = np.shape(eta_ned)
    eq = np.broadcast_to(np.asarray(eq, float), shape)
    return restoring_rows(_rows(eta_ned), _rows(eq), setup.n_bodies).reshape(shape)


def speed_coupling(setup, xi):
    """U L xi per body, L xi = [0, psi, -theta, 0, 0, 0] (Fossen's unified model): the part of the
    seakeeping velocity xi' = nu - U e1 + U L xi that a pitch or yaw angle adds at forward speed
    (heave velocity of the hull w - U theta, sway v + U psi). Zero at rest."""
    if not setup.speed:
        return np.zeros(np.shape(xi))
    return speed_coupling_rows(_rows(xi), float(setup.speed)).reshape(np.shape(xi))


def coriolis_load(setup, nu, nu_r):
    """C_RB(nu) nu + C_A(nu_r) nu_r (options of simulation.md §2.1), as it appears on the left-hand
    side, for nu, nu_r (n,) or (..., n); at forward speed in nonlinear kinematics also the frame
    term U M L nu of the straight-course perturbation model (Fossen's unified model: the
    seakeeping acceleration is xi'' = nu' + U L nu, L nu = [0, r, -q, 0, 0, 0]) with
    M = A_inf + A_ext, plus M_RB when the rigid-body C_RB(nu) nu (whose linearisation about U e1 it
    is) is off. :func:`coriolis_row` has the formulas."""
    model, sim = setup.model, setup.scenario["simulation"]
    U = float(setup.speed) if setup.kinematics == "nonlinear" else 0.0
    frame_mass = model.total_mass - (model.mass if sim["coriolis"] else 0.0)
    out = coriolis_rows(_rows(nu), _rows(np.broadcast_to(nu_r, np.shape(nu))), np.ascontiguousarray(model.mass),
                        np.ascontiguousarray(model.added_mass), np.ascontiguousarray(frame_mass), U,
                        bool(sim["coriolis"]), bool(sim["added_mass_coriolis"]), setup.n_bodies)
    return out.reshape(np.shape(nu))


def pose_rates(eta, nu, nb):
    """eta' = J(Theta) nu per body: R(Theta) [u, v, w] and T(Theta) [p, q, r] (simulation.md §1.2)."""
    out = np.empty_like(nu)
    for b in range(nb):
        i = 6 * b
        cf, sf = math.cos(eta[i + 3]), math.sin(eta[i + 3])
        ct, st = math.cos(eta[i + 4]), math.sin(eta[i + 4])
        cp, sp = math.cos(eta[i + 5]), math.sin(eta[i + 5])
        u, v, w, p, q, r = nu[i], nu[i + 1], nu[i + 2], nu[i + 3], nu[i + 4], nu[i + 5]
        out[i] = cp * ct * u + (-sp * cf + cp * st * sf) * v + (sp * sf + cp * cf * st) * w
        out[i + 1] = sp * ct * u + (cp * cf + sf * st * sp) * v + (-cp * sf + st * sp * cf) * w
        out[i + 2] = -st * u + ct * sf * v + ct * cf * w
        out[i + 3] = p + sf * st / ct * q + cf * st / ct * r
        out[i + 4] = cf * q - sf * r
        out[i + 5] = sf / ct * q + cf / ct * r
    return out


def matvec(A, x):
    """A x (BLAS for large matrices)."""
    out = np.zeros(A.shape[0])
    accumulate(out, A, x, 1.0)
    return out


def accumulate(out, A, x, scale):
    """out += scale A x, in loops for small matrices (no array expressions: numba compiles these
    far faster, and they run as fast at these sizes), BLAS for large ones."""
    m, n = A.shape
    if m * n > 1024:
        product = np.dot(A, x)
        for i in range(m):
            out[i] += scale * product[i]
        return
    for i in range(m):
        total = 0.0
        for j in range(n):
            total += A[i, j] * x[j]
        out[i] += scale * total


def copy_into(dst, src):
    """dst[...] = src for 1-D or 2-D arrays of one shape, in loops (see :func:`accumulate`)."""
    flat_dst, flat_src = dst.reshape(-1), src.reshape(-1)
    for i in range(flat_src.size):
        flat_dst[i] = flat_src[i]


def add_scaled(x, a, y):
    """x += a y in place."""
    for i in range(x.size):
        x[i] += a * y[i]


def axpy(x, a, y):
    """x + a y (a new array)."""
    out = np.empty_like(x)
    for i in range(x.size):
        out[i] = x[i] + a * y[i]
    return out


def time_factors(zk, rot, zh, zf, comp, t, anchor):
    """zh = zk rot, zf = zh rot (the time factors at t + h/2 and t + h); with ``anchor`` first
    zk = a e^{i(omega t + eps)} exactly."""
    for j in range(zk.size):
        if anchor:
            arg = comp[OMEGA, j] * t + comp[PHASE, j]
            zk[j] = comp[AMPLITUDE, j] * complex(math.cos(arg), math.sin(arg))
        zh[j] = zk[j] * rot[j]
        zf[j] = zh[j] * rot[j]


def rk4_combine(X, dX, h):
    """X += h/6 (k1 + 2 k2 + 2 k3 + k4)."""
    for i in range(X.size):
        X[i] += (h / 6.0) * (dX[0, i] + 2.0 * dX[1, i] + 2.0 * dX[2, i] + dX[3, i])


# numpy forms of the loop helpers above, for the plain path (loops are slow in Python)
def _accumulate_numpy(out, A, x, scale):
    out += scale * np.dot(A, x)


def _copy_into_numpy(dst, src):
    dst[...] = src


def _add_scaled_numpy(x, a, y):
    x += a * y


def _axpy_numpy(x, a, y):
    return x + a * y


def _time_factors_numpy(zk, rot, zh, zf, comp, t, anchor):
    if anchor:
        zk[:] = comp[AMPLITUDE] * np.exp(1j * (comp[OMEGA] * t + comp[PHASE]))
    zh[:] = zk * rot
    zf[:] = zh * rot


def _rk4_combine_numpy(X, dX, h):
    X += (h / 6.0) * (dX[0] + 2.0 * dX[1] + 2.0 * dX[2] + dX[3])


PLAIN_HELPERS = {"accumulate": _accumulate_numpy, "copy_into": _copy_into_numpy, "axpy": _axpy_numpy,
                 "add_scaled": _add_scaled_numpy,
                 "time_factors": _time_factors_numpy, "rk4_combine": _rk4_combine_numpy}


def moving_equilibrium_row(vv, vp, t):
    """NED poses of the equilibrium at time t: carried along the course psi0 at U."""
    eq = vv[EQUILIBRIUM].copy()
    U = vp[SPEED]
    if U != 0.0:
        dN, dE = U * t * math.cos(vp[PSI0]), U * t * math.sin(vp[PSI0])
        for i in range(0, eq.size, 6):
            eq[i] += dN
            eq[i + 1] += dE
    return eq


# ---------------------------------------------------------------------------------------------
# the right-hand side
# ---------------------------------------------------------------------------------------------
def ramp_value(t, T_ramp):
    if T_ramp <= 0.0 or t >= T_ramp:
        return 1.0
    return 0.5 * (1.0 - math.cos(math.pi * max(t, 0.0) / T_ramp))


def heading_interval(beta, hd):
    """(i0, i1, w, ok): periodic linear interpolation between data headings i0 and i1 with weight
    w on i1; ok is False inside a gap of the heading grid (or off a single heading)."""
    nh = hd.shape[1] - 1
    if nh == 1:
        return 0, 0, 0.0, abs(wrap_scalar(beta - hd[0, 0])) <= 1e-6
    ext = hd[1]
    i = -1  # the last heading <= beta (ext is sorted; a short scan); beta = 2 pi (what x % 2 pi
    while i + 1 < nh and ext[i + 1] <= beta:  # gives for x = -1e-17) stays in the last interval
        i += 1
    if i < 0:
        i0, i1, lo, hi = nh - 1, 0, ext[nh - 1] - TWO_PI, ext[0]
    else:
        i0, i1, lo, hi = i, (i + 1) % nh, ext[i], ext[i + 1]
    w = (beta - lo) / (hi - lo) if hi > lo else 0.0
    exact = abs(w) <= 1e-9 or abs(w - 1.0) <= 1e-9
    return i0, i1, w, hd[2, i0] == 0.0 or exact


def _weights(psi, dirs, hd, wp, held):
    """Per distinct direction d: held[d] = (i0, i1, w, cos beta) of the relative heading
    beta = chi_d - psi; sets the status when beta lies outside the data's headings."""
    for d in range(dirs.shape[1]):
        beta = (dirs[0, d] - psi) % TWO_PI
        i0, i1, w, ok = heading_interval(beta, hd)
        if not ok:
            wp[STATUS] = 1.0
            wp[STATUS_BETA] = beta
        held[d, 0], held[d, 1], held[d, 2], held[d, 3] = i0, i1, w, math.cos(beta)


def wave_loads(zt, r, eta, stage, anchor, update, comp, groups, dirs, hd, force, drift, motion, mean, held, spatial,
               base, wp, out):
    """First-order load, drift, wave-frequency motion and velocity (body axes) at the poses eta,
    for the time factors zt = a_j e^{i(omega_j t + eps_j)} and ramp r: out rows 0..3 (4, n).

    The tables hold each component (grouped by distinct direction, ``groups``) at every data
    heading, real and imaginary parts side by side; the loads are interpolated linearly in the
    relative heading of each direction, which for sums of components of one direction is the
    interpolation of the two bracketing headings' sums. With ``update`` False the heading weights
    of the last update are kept (``update_heading_every``). A relative direction inside a gap of
    the heading grid sets the status wp[STATUS] = 1. Vectorised numpy (the plain path; ``stage``,
    ``anchor``, ``spatial`` and ``base`` serve :func:`wave_loads_compiled`, the same in loops)."""
    nb, nc, nd = held.shape[0], comp.shape[1], dirs.shape[1]
    out[:] = 0.0
    if nc == 0:
        return
    k = comp[WAVENUMBER]
    for b in range(nb):
        i = 6 * b
        s = np.repeat(eta[i] * dirs[1] + eta[i + 1] * dirs[2], np.diff(groups))
        e = zt * np.exp(-1j * k * s)                                   # a_j e^{i phi_j}
        if update:
            _weights(eta[i + 5], dirs, hd, wp, held[b])
            if wp[STATUS] != 0.0:
                return
        total = e.sum()
        er, ei = e.real, e.imag
        for d in range(nd):
            g = slice(groups[d], groups[d + 1])
            i0, i1, w, cosb = int(held[b, d, 0]), int(held[b, d, 1]), held[b, d, 2], held[b, d, 3]
            lerp = np.array([1.0 - w, w])
            pair = [i0, i1]
            if force.shape[1]:
                F = force[b][pair][:, g]                                     # (2, n_g, 12)
                out[0, i:i + 6] += r * (lerp @ (er[g] @ F[:, :, :6] - ei[g] @ F[:, :, 6:]))
            if drift.shape[1]:
                if wp[DRIFT_MODE] == 1.0:
                    out[1, i:i + 6] += r * r * (lerp @ mean[b, d][pair])
                else:
                    D = drift[b][pair][:, g]                                 # (2, n_g, 6)
                    out[1, i:i + 6] += r * r * (lerp @ (total.real * (er[g] @ D) + total.imag * (ei[g] @ D)))
            if motion.shape[1]:
                M = motion[b][pair][:, g]
                we = comp[OMEGA, g] - k[g] * wp[WAVE_SPEED] * cosb      # the encounter frequency
                out[2, i:i + 6] += r * (lerp @ (er[g] @ M[:, :, :6] - ei[g] @ M[:, :, 6:]))
                # Re(i omega_e e X) = -omega_e Im(e X)
                out[3, i:i + 6] -= r * (lerp @ ((we * er[g]) @ M[:, :, 6:] + (we * ei[g]) @ M[:, :, :6]))


TAYLOR_LIMIT = 0.05  # |k_j ds| below which e^{-i k_j ds} is its 6-term series (error <= x^6/720 = 2.2e-11)


def wave_loads_compiled(zt, r, eta, stage, anchor, update, comp, groups, dirs, hd, force, drift, motion, mean, held,
                        spatial, base, wp, out):
    """:func:`wave_loads` in loops, for numba (the same sums in another order).

    The spatial factors e^{-i k_j s} (s = N cos chi + E sin chi) are kept in ``spatial`` (n_b, n_c)
    with the s they belong to in ``base`` (n_b, n_d): computed exactly at every ``anchor`` (stage 0
    of every ANCHOR-th step) and whenever |k_j (s - s_base)| > TAYLOR_LIMIT, and otherwise moved by
    e^{-i k_j (s - s_base)} as its 6-term series (relative error <= 2.2e-11 per move; at most
    4 ANCHOR moves between anchors: <= 6e-9), and re-based at stage 0."""
    nb, nc, nd = held.shape[0], comp.shape[1], dirs.shape[1]
    out[:] = 0.0
    if nc == 0:
        return
    k = comp[WAVENUMBER]
    k_max = 0.0
    for j in range(nc):
        k_max = max(k_max, k[j])
    er = np.empty(nc)
    ei = np.empty(nc)
    ds = np.empty(nd)
    for b in range(nb):
        i = 6 * b
        exact = anchor
        for d in range(nd):
            ds[d] = eta[i] * dirs[1, d] + eta[i + 1] * dirs[2, d] - base[b, d]
            if k_max * abs(ds[d]) > TAYLOR_LIMIT:
                exact = True
        for d in range(nd):
            for j in range(groups[d], groups[d + 1]):
                if exact:
                    arg = -k[j] * (base[b, d] + ds[d])
                    f = complex(math.cos(arg), math.sin(arg))
                else:
                    x = -k[j] * ds[d]
                    x2 = x * x
                    f = spatial[b, j] * complex(1.0 - x2 * (0.5 - x2 * (1.0 / 24.0 - x2 / 720.0)),
                                                x * (1.0 - x2 * (1.0 / 6.0 - x2 / 120.0)))
                if stage == 0 or exact:
                    spatial[b, j] = f
                e = zt[j] * f
                er[j], ei[j] = e.real, e.imag
            if stage == 0 or exact:
                base[b, d] += ds[d]
        if update:
            _weights(eta[i + 5], dirs, hd, wp, held[b])
            if wp[STATUS] != 0.0:
                return
        tr = ti = 0.0
        for j in range(nc):
            tr += er[j]
            ti += ei[j]
        for d in range(nd):
            j0, j1 = groups[d], groups[d + 1]
            i0, i1, w, cosb = int(held[b, d, 0]), int(held[b, d, 1]), held[b, d, 2], held[b, d, 3]
            if force.shape[1]:
                lo = _real_sums(er, ei, force[b, i0], j0, j1)
                hi = _real_sums(er, ei, force[b, i1], j0, j1)
                for q in range(6):
                    out[0, i + q] += r * ((1.0 - w) * lo[q] + w * hi[q])
            if drift.shape[1] and wp[DRIFT_MODE] == 1.0:
                for q in range(6):
                    out[1, i + q] += r * r * ((1.0 - w) * mean[b, d, i0, q] + w * mean[b, d, i1, q])
            elif drift.shape[1]:
                lo_r, lo_i = _drift_sums(er, ei, drift[b, i0], j0, j1)
                hi_r, hi_i = _drift_sums(er, ei, drift[b, i1], j0, j1)
                for q in range(6):
                    out[1, i + q] += r * r * (tr * ((1.0 - w) * lo_r[q] + w * hi_r[q])
                                              + ti * ((1.0 - w) * lo_i[q] + w * hi_i[q]))
            if motion.shape[1]:
                lo = _real_sums(er, ei, motion[b, i0], j0, j1)
                hi = _real_sums(er, ei, motion[b, i1], j0, j1)
                vlo = _velocity_sums(er, ei, motion[b, i0], comp, cosb * wp[WAVE_SPEED], j0, j1)
                vhi = _velocity_sums(er, ei, motion[b, i1], comp, cosb * wp[WAVE_SPEED], j0, j1)
                for q in range(6):
                    out[2, i + q] += r * ((1.0 - w) * lo[q] + w * hi[q])
                    out[3, i + q] += r * ((1.0 - w) * vlo[q] + w * vhi[q])


def _real_sums(er, ei, T, j0, j1):
    """Re sum_j e_j T_j,q for q = 0..5, T (n_c, 12) = [Re, Im] (local accumulators)."""
    s0 = s1 = s2 = s3 = s4 = s5 = 0.0
    for j in range(j0, j1):
        a, b = er[j], ei[j]
        s0 += a * T[j, 0] - b * T[j, 6]
        s1 += a * T[j, 1] - b * T[j, 7]
        s2 += a * T[j, 2] - b * T[j, 8]
        s3 += a * T[j, 3] - b * T[j, 9]
        s4 += a * T[j, 4] - b * T[j, 10]
        s5 += a * T[j, 5] - b * T[j, 11]
    return (s0, s1, s2, s3, s4, s5)


def _drift_sums(er, ei, D, j0, j1):
    """(Re, Im) of sum_j e_j D_j,q for q = 0..5, D (n_c, 6) real."""
    r0 = r1 = r2 = r3 = r4 = r5 = 0.0
    i0 = i1 = i2 = i3 = i4 = i5 = 0.0
    for j in range(j0, j1):
        a, b = er[j], ei[j]
        r0 += a * D[j, 0]
        r1 += a * D[j, 1]
        r2 += a * D[j, 2]
        r3 += a * D[j, 3]
        r4 += a * D[j, 4]
        r5 += a * D[j, 5]
        i0 += b * D[j, 0]
        i1 += b * D[j, 1]
        i2 += b * D[j, 2]
        i3 += b * D[j, 3]
        i4 += b * D[j, 4]
        i5 += b * D[j, 5]
    return (r0, r1, r2, r3, r4, r5), (i0, i1, i2, i3, i4, i5)


def _velocity_sums(er, ei, X, comp, Ucos, j0, j1):
    """Re sum_j i omega_e,j e_j X_j,q = -sum_j omega_e,j Im(e_j X_j,q), omega_e = omega - k U cos beta."""
    out = np.zeros(6)
    for j in range(j0, j1):
        we = comp[OMEGA, j] - comp[WAVENUMBER, j] * Ucos
        a, b = we * er[j], we * ei[j]
        for q in range(6):
            out[q] -= a * X[j, 6 + q] + b * X[j, q]
    return out


def rates(t, X, mu, tau, vm, vv, vp, out):
    """Vessel-state rates for the known loads tau (waves, constant, feedback, control; n) and the
    memory force mu: out rows eta', nu', delta (the memory input) (3, n)."""
    n = vm.shape[1]
    nb = int(vp[NB])
    nonlinear = vp[NONLINEAR] != 0.0
    U = vp[SPEED]
    eta = X[:n]
    nu = X[n:2 * n]
    nu_r = np.empty(n)
    current_row(eta, vp[VN:VE + 1], nonlinear, vp[PSI0], nb, nu_r)
    loads = np.empty(n)
    delta = out[2]
    for i in range(n):
        nu_r[i] = nu[i] - nu_r[i]
        delta[i] = nu_r[i] if vp[NU_R] != 0.0 else nu[i]
        loads[i] = tau[i] - mu[i]
    if nonlinear:
        xi = np.empty(n)
        restoring_row(eta, moving_equilibrium_row(vv, vp, t), nb, xi)
        accumulate(loads, vm[STIFFNESS], xi, -1.0)
        corio = np.empty(n)
        coriolis_row(nu, nu_r, vm[MASS], vm[ADDED], vm[FRAME], U, vp[CORIOLIS] != 0.0, vp[MUNK] != 0.0, nb, corio)
        if U != 0.0:
            # the straight-course perturbation model: memory and damping see xi' = nu_r - U e1 + U L xi
            slip = np.empty(n)
            speed_coupling_row(xi, U, slip)
            for i in range(n):
                delta[i] += slip[i] - (U if i % 6 == 0 else 0.0)
                slip[i] += nu_r[i]
                loads[i] += vv[PROPULSION, i] - corio[i]
            accumulate(loads, vm[DAMPING], slip, -1.0)
        else:
            for i in range(n):
                loads[i] -= corio[i]
            accumulate(loads, vm[DAMPING], nu_r, -1.0)
        copy_into(out[0], pose_rates(eta, nu, nb))
    else:
        accumulate(loads, vm[STIFFNESS], eta, -1.0)
        accumulate(loads, vm[DAMPING], nu_r, -1.0)
        for i in range(n):
            out[0, i] = nu[i]
    out[1, :] = 0.0
    accumulate(out[1], vm[MINV], loads, 1.0)


def _stage(k, s, ts, Xs, zs, mus, update, h, vm, vv, vp, comp, groups, dirs, hd, force, drift, motion, mean, held,
           spatial, base, wp, cg, cf, cs, tables, sizes, ep, gust, mg, mt, strips, dp, status, hook, wv, r_, dc, lo):
    """One RK4 stage: the loads at (ts, Xs) and the rates into r_ (vessel) and dc (the compiled
    controller's state), the compiled loads into the rows of lo (:data:`.stage_loads.LOAD_NAMES`);
    False when the status was set."""
    n = wv.shape[1]
    if vp[NONLINEAR] != 0.0:
        wave_loads(zs, ramp_value(ts, wp[T_RAMP]), Xs, s, s == 0 and k % ANCHOR == 0, update, comp, groups, dirs, hd,
                   force, drift, motion, mean, held, spatial, base, wp, wv)
        if wp[STATUS] != 0.0:
            return False
    tau = np.empty(n)
    if hook is not None:
        extra = hook.stage(k, s, ts, Xs, wv)  # fills wv in linear kinematics
        for i in range(n):
            tau[i] = wv[0, i] + wv[1, i] + vv[CONSTANT, i] + extra[i]
    else:
        for i in range(n):
            tau[i] = wv[0, i] + wv[1, i] + vv[CONSTANT, i]
    if cg.shape[0]:
        dp_law(ts, Xs[2 * n:], Xs[:n], Xs[n:2 * n], wv, cg, cf, cs, lo[0], dc)
        add_scaled(tau, 1.0, lo[0])
    if ep[0, 0] != 0.0 or ep[1, 0] != 0.0 or mg.shape[0] > 0 or dp.shape[0] > 0:
        nu = Xs[n:2 * n]
        nu_r = np.empty(n)
        current_row(Xs[:n], vp[VN:VE + 1], True, vp[PSI0], int(vp[NB]), nu_r)
        for i in range(n):
            nu_r[i] = nu[i] - nu_r[i]
        environment(int(round(ts / h)), Xs[:n], nu, nu_r, tables, sizes, ep, gust, mg, mt, strips, dp, status, lo)
        for row in range(1, lo.shape[0]):
            add_scaled(tau, 1.0, lo[row])
    rates(ts, Xs, mus, tau, vm, vv, vp, r_)
    return True


def advance(k0, k1, final, h, X, xr, zk, vm, vv, vp, Phi, Wm, Mo, Md, comp, groups, dirs, hd, force, drift, motion,
            mean, held, spatial, base, wp, rot, cg, cf, cs, tables, sizes, ep, gust, mg, mt, strips, dp, status,
            every_heading, every_out, states, memory_force, memory_states, waves_out, loads_out, hook):
    """Steps k0 .. k1-1 of RK4 (vessel) + ETDRK4 (memory) from X = [eta, nu, x_c], x_r and the
    time factors zk = a e^{i(omega t_k0 + eps)} (all updated in place), recording every
    ``every_out`` steps (and step k1 itself when ``final``) into states, memory_force,
    memory_states (when it has rows), waves_out and loads_out (the compiled stage loads).
    ``cg``, ``cf``, ``cs``: the compiled DP controller (:mod:`.stage_loads`; ``cg`` without rows:
    none), its states X[2 n:]; ``tables`` .. ``status``: the compiled environmental loads
    (:func:`.stage_loads.environment_arrays`). ``hook`` (None when compiled) supplies the
    Python-level loads, the controller's rates and the linear kinematics' exogenous waves per
    stage. Returns 0, or 1 when the status was set (a relative heading outside the data)."""
    n = vm.shape[1]
    nx = X.size
    nr = xr.size
    wv = np.zeros((4, n))
    r_ = np.zeros((3, n))
    dX = np.zeros((4, nx))
    delta = np.zeros((4, n))
    dc = np.zeros(nx - 2 * n)
    lo = np.zeros((loads_out.shape[1], n))
    last = k1 + 1 if final else k1
    nc = zk.size
    zh = np.empty(nc, np.complex128)
    zf = np.empty(nc, np.complex128)
    for k in range(k0, last):
        t = k * h
        update = k % every_heading == 0
        time_factors(zk, rot, zh, zf, comp, t, k % ANCHOR == 0)
        y = matvec(Mo, xr)
        for s in range(4):
            if s == 0:
                ts, Xs, zs, mus = t, X, zk, y[:n].copy()
            elif s == 1:
                ts, Xs, zs, mus = t + 0.5 * h, axpy(X, 0.5 * h, dX[0]), zh, y[n:2 * n].copy()
                accumulate(mus, Md[0], delta[0], 1.0)
            elif s == 2:
                ts, Xs, zs, mus = t + 0.5 * h, axpy(X, 0.5 * h, dX[1]), zh, y[n:2 * n].copy()
                accumulate(mus, Md[1], delta[0], 1.0)
                accumulate(mus, Md[2], delta[1], 1.0)
            else:
                ts, Xs, zs, mus = t + h, axpy(X, h, dX[2]), zf, y[2 * n:].copy()
                accumulate(mus, Md[3], delta[0], 1.0)
                accumulate(mus, Md[4], delta[2], 1.0)
            if not _stage(k, s, ts, Xs, zs, mus, update, h, vm, vv, vp, comp, groups, dirs, hd, force, drift, motion,
                          mean, held, spatial, base, wp, cg, cf, cs, tables, sizes, ep, gust, mg, mt, strips, dp,
                          status, hook, wv, r_, dc, lo):
                return 1
            copy_into(dX[s, :n], r_[0])
            copy_into(dX[s, n:2 * n], r_[1])
            copy_into(delta[s], r_[2])
            if cg.shape[0]:
                copy_into(dX[s, 2 * n:], dc)
            elif hook is not None and nx > 2 * n:
                dX[s, 2 * n:] = hook.controller_rate()
            if s == 0:
                if k % every_out == 0:
                    j = k // every_out
                    copy_into(states[j], X)
                    copy_into(memory_force[j], y[:n])
                    if memory_states.shape[0]:
                        copy_into(memory_states[j], xr)
                    copy_into(waves_out[j], wv)
                    copy_into(loads_out[j], lo)
                    if hook is not None:
                        hook.record(j, t, X)
                if k == k1:
                    return 0
        rk4_combine(X, dX, h)
        if nr:
            x_new = matvec(Phi, xr)
            add_scaled(delta[1], 1.0, delta[2])  # delta_2 + delta_3
            accumulate(x_new, Wm[0], delta[0], 1.0)
            accumulate(x_new, Wm[1], delta[1], 1.0)
            accumulate(x_new, Wm[2], delta[3], 1.0)
            copy_into(xr, x_new)
        copy_into(zk, zf)
    return 0


KERNELS = ("wrap_scalar", "restoring_row", "speed_coupling_row", "current_row", "_cross_add",
           "coriolis_row", "restoring_rows", "speed_coupling_rows", "current_rows", "coriolis_rows", "pose_rates",
           "matvec", "accumulate", "copy_into", "add_scaled", "axpy", "time_factors", "rk4_combine", "moving_equilibrium_row", "ramp_value", "heading_interval", "_weights", "wave_loads",
           "wave_loads_compiled", "_real_sums", "_drift_sums", "_velocity_sums", "rates", "_stage", "advance")


_KERNELS = {}


def kernels() -> dict:
    """The kernels, compiled on first use: ``advance`` (whole loop compiled, no hook),
    ``advance_hooked`` (plain loop and stages calling the compiled wave loads and rates) and the
    plain functions of :func:`plain_kernels`."""
    if not _KERNELS:
        globals().update({name: stage_loads.kernels()["compiled"][name] for name in ("dp_law", "environment")})
        plain = _jit.compile_module(globals(), KERNELS)
        if _jit.available():  # the loop form of the wave loads where it is compiled
            globals()["wave_loads"] = globals()["wave_loads_compiled"]
        else:
            globals().update(PLAIN_HELPERS)

        stage = _jit.rebind(plain["_stage"], globals())
        _KERNELS.update(advance=globals()["advance"], advance_hooked=_jit.rebind(plain["advance"], globals(),
                                                                                  _stage=stage), plain=plain)
    return _KERNELS


def plain_kernels() -> dict:
    """Every kernel as plain numpy calling plain numpy (the reference of the compiled ones)."""
    loads = stage_loads.plain_kernels()
    namespace = _jit.plain_namespace(kernels()["plain"], globals(), KERNELS,
                                     {**PLAIN_HELPERS, "dp_law": loads["dp_law"], "environment": loads["environment"]})
    return {name: namespace[name] for name in KERNELS}


# ---------------------------------------------------------------------------------------------
# from a setup to the kernels' data
# ---------------------------------------------------------------------------------------------
def vessel_data(setup):
    """(vm, vv, vp) of a setup (the layout at the top of the module)."""
    model, n = setup.model, setup.n
    sim = setup.scenario["simulation"]
    coriolis, munk = bool(sim["coriolis"]), bool(sim["added_mass_coriolis"])
    propulsion = setup.propulsion if setup.propulsion is not None else np.zeros(n)
    vm = np.stack([np.linalg.inv(model.total_mass), model.damping, model.stiffness, model.mass, model.added_mass,
                   model.total_mass - (model.mass if coriolis else 0.0)]).astype(float)
    vv = np.stack([np.asarray(propulsion, float), np.asarray(setup.constant_load, float),
                   np.asarray(setup.equilibrium, float)])
    vp = np.array([setup.n_bodies, setup.kinematics == "nonlinear", setup.memory_input == "nu_r", setup.speed,
                   setup.psi0, setup.current_ned[0], setup.current_ned[1], coriolis, munk], float)
    return np.ascontiguousarray(vm), np.ascontiguousarray(vv), vp


def memory_data(model, h: float):
    """(Phi, Wm, Mo, Md): the ETDRK4 matrices of the memory model for step h (module docstring)."""
    from .integrate import memory_propagators

    n, nr = model.n, model.n_memory
    A, B, C = model.memory_A, model.memory_B, model.memory_C
    if nr == 0:
        return np.zeros((0, 0)), np.zeros((3, 0, n)), np.zeros((3 * n, 0)), np.zeros((5, n, n))
    Phi, p1, p2, p3 = memory_propagators(A, B, h)      # p_j = h phi_j(A h) B
    Phi_h, q1, _, _ = memory_propagators(A, B, h / 2)  # q1 = (h/2) phi1(A h/2) B
    Wm = np.stack([p1 - 3.0 * p2 + 4.0 * p3, 2.0 * (p2 - 2.0 * p3), 4.0 * p3 - p2])
    Mo = np.concatenate([C, C @ Phi_h, C @ Phi])
    Da = C @ q1
    Md = np.stack([Da, np.zeros_like(Da), Da, C @ Phi_h @ q1 - Da, 2.0 * Da])
    f = np.ascontiguousarray
    return f(Phi), f(Wm), f(Mo), f(Md)


WAVE_ARGUMENTS = ("comp", "groups", "dirs", "hd", "force", "drift", "motion", "mean", "held", "spatial", "base",
                  "wp")


def wave_data(loads, h: float, nonlinear: bool = True) -> dict:
    """The kernels' wave arrays of a :class:`.loads.WaveLoads` by argument name
    (:data:`WAVE_ARGUMENTS`, ``rot`` for the step h, ``order``) and ``names``, the tables' names.
    The components are grouped by distinct direction (``order``; the order of the sums)."""
    c, nb = loads.c, loads.nb
    nc = c.size
    entries, heading, gap, names = [{} for _ in range(nb)], np.zeros(1), np.zeros(1), []
    if nonlinear and nc:
        entries = loads.per_body  # WaveLoads.prepare_nonlinear
        tables = [t for t, _ in entries[0].values()]
        names = [t.name for t in tables]
        if tables:
            heading, gap = tables[0].heading, tables[0].gap_after.astype(float)
    nh = heading.size
    chi, index = np.unique(c.direction, return_inverse=True) if nc else (np.zeros(0), np.zeros(0, np.int64))
    order = np.argsort(index, kind="stable")
    groups = np.searchsorted(index[order], np.arange(chi.size + 1)).astype(np.int64)

    def table(name, split):
        """(n_b, n_h, n_c, 12) [Re, Im] or (n_b, n_h, n_c, 6), components in group order."""
        if name not in entries[0]:
            return np.zeros((nb, 0, 0, 12 if split else 6))
        values = np.stack([e[name][1][order].transpose(1, 0, 2) for e in entries])  # (n_b, n_h, n_c, 6)
        values = np.concatenate([values.real, values.imag], axis=-1) if split else values.real
        return np.ascontiguousarray(values, float)

    drift = table("drift", False)
    amplitude = c.amplitude[order]
    mean = np.zeros((nb, chi.size, nh, 6))
    for d in range(chi.size):
        g = slice(groups[d], groups[d + 1])
        if drift.shape[1]:
            mean[:, d] = np.einsum("j,bhjq->bhq", amplitude[g] ** 2, drift[:, :, g])
    drift_mode = 0 if "drift" not in entries[0] else (2 if loads.drift == "newman" else 1)
    comp = np.stack([c.amplitude, c.omega, c.phase, c.wavenumber])[:, order] if nc else np.zeros((4, 0))
    return {"comp": np.ascontiguousarray(comp, float), "groups": groups,
            "dirs": np.ascontiguousarray(np.stack([chi, np.cos(chi), np.sin(chi)])),
            "hd": np.stack([np.append(heading, 0.0), np.append(heading, heading[0] + TWO_PI), np.append(gap, 0.0)]),
            "force": table("force", True), "drift": drift, "motion": table("motion", True), "mean": mean,
            "held": np.zeros((nb, chi.size, 4)), "spatial": np.zeros((nb, nc), complex),
            "base": np.zeros((nb, chi.size)), "wp": np.array([drift_mode, loads.U, loads.T_ramp, 0.0, 0.0]),
            "rot": np.exp(0.5j * h * comp[OMEGA]), "order": order, "names": names}


# ---------------------------------------------------------------------------------------------
# the run
# ---------------------------------------------------------------------------------------------
class Hook:
    """The Python side of a stage: state-dependent loads (wind, current coefficients, mooring
    lines, nonlinear damping, NED forces, user callbacks), the controller, and in linear
    kinematics the exogenous wave loads sampled on the half-step grid."""

    def __init__(self, setup, n_out, controller, feedback):
        self.setup, self.n = setup, setup.n
        self.feedback = feedback  # the loads left to Python
        self.h = setup.h
        self.nonlinear = setup.kinematics == "nonlinear"
        self.ctrl = controller
        self.both = hasattr(self.ctrl, "output_and_derivative")
        self.feedback_loads, self.measurement, self.current_body = feedback_loads, measurement, current_body
        self.pose = None if self.nonlinear else pose_function(setup)
        self.forward = np.zeros(self.n)
        self.forward[0::6] = setup.speed
        self.motion = setup.waves.motion is not None
        self.fb_out = {name: np.zeros((n_out, self.n)) for name, _ in feedback}
        if self.ctrl is not None:
            self.fb_out["tau_control"] = np.zeros((n_out, self.n))
        self.reference, self.elevation = [], None
        self.dxc = np.zeros(0)
        self.wave_elevation = np.zeros(2)
        self.names, self.tau_c = {}, None
        if not self.nonlinear:
            self.chunk = setup.scenario["simulation"]["chunk"]
            self.sampler = setup.waves.sampler(self.h / 2, self.chunk)
            self.cache = {}
            self.elevation = np.zeros((n_out, 2))
            self.nu_c = current_body(setup, None)

    def exogenous(self, k2):
        q = k2 // self.chunk
        if q not in self.cache:
            if len(self.cache) > 2:
                self.cache.pop(min(self.cache))
            self.cache[q] = self.sampler.block(q)
        return self.cache[q], k2 - q * self.chunk

    def stage(self, k, s, t, X, wv):
        n, setup = self.n, self.setup
        eta, nu, xc = X[:n], X[n:2 * n], X[2 * n:]
        if self.nonlinear:
            eta_ned, nu_abs = eta, nu
            nu_r = nu - self.current_body(setup, eta_ned)
        else:
            block, m = self.exogenous(2 * k + (s + 1) // 2)
            wv[0] = block["tau_wave1"][m]
            wv[1] = block["tau_drift"][m]
            if self.motion:
                wv[2] = block["eta_wf"][m]
                wv[3] = block["nu_wf"][m]
            self.wave_elevation = block["wave_elevation"][m]
            eta_ned, nu_abs, nu_r = self.pose(eta, t), nu + self.forward, nu - self.nu_c
        self.names = {} if s == 0 else None
        total = self.feedback_loads(self, int(round(t / self.h)), eta_ned, nu_abs, nu_r, self.names) \
            if self.feedback else np.zeros(n)  # (feedback_loads reads .n and .feedback)
        if self.ctrl is not None:
            meas = self.measurement(setup, eta_ned, nu_abs, wv[2] if self.motion else None,
                                    wv[3] if self.motion else None)
            if self.both:
                self.tau_c, self.dxc = self.ctrl.output_and_derivative(t, xc, *meas)
            else:
                self.tau_c = self.ctrl.output(t, xc, *meas)
                self.dxc = self.ctrl.derivative(t, xc, *meas)
            total = total + self.tau_c
        return total

    def controller_rate(self):
        return self.dxc

    def record(self, j, t, X):
        for name, value in self.names.items():
            self.fb_out[name][j] = value
        if self.ctrl is not None:
            self.fb_out["tau_control"][j] = self.tau_c
            if hasattr(self.ctrl, "record"):
                self.reference.append(self.ctrl.record(t, X[2 * self.n:]))
        if self.elevation is not None:
            self.elevation[j] = self.wave_elevation


def check_status(waves: dict) -> None:
    """Raise the error a kernel signalled in the status of ``waves`` (:func:`wave_data`)."""
    from ..errors import Hydro2VesselError

    wp = waves["wp"]
    if wp[STATUS]:
        wp[STATUS] = 0.0
        raise Hydro2VesselError(f"{'/'.join(waves['names'])}: relative wave direction "
                                f"{np.degrees(wp[STATUS_BETA]):.1f} deg lies outside the dataset's headings; mirror "
                                "the headings (symmetric hull) or compute the full circle")


def run(setup, bar=None, plain: bool = False, python_loads: bool = False) -> dict:
    """RK4 of a setup (nonlinear kinematics, or linear with integrator = 'rk4'): the recorded
    arrays of :class:`.runner.Record` by name. ``plain``: the plain numpy kernels even where numba
    is installed (the reference of the compiled ones); ``python_loads``: the controller and the
    environmental loads through the Python :class:`Hook` even where they compile (the reference of
    :mod:`.stage_loads`)."""
    model, n, h, N = setup.model, setup.n, setup.h, setup.n_steps
    ctrl = setup.controller
    nonlinear = setup.kinematics == "nonlinear"
    vm, vv, vp = vessel_data(setup)
    Phi, Wm, Mo, Md = memory_data(model, h)
    waves = wave_data(setup.waves, h, nonlinear)
    every_out = setup.output_every
    every_heading = int(setup.scenario["waves"]["update_heading_every"])
    n_out = N // every_out + 1
    x0 = setup.x0
    if ctrl is not None:
        xc0 = ctrl.initial_state(0.0, x0[:n] if nonlinear else linear_to_ned(setup, x0[:n], 0.0), x0[n:2 * n])
    else:
        xc0 = np.zeros(0)
    compiled = nonlinear and not python_loads and ctrl is not None and stage_loads.compiles(ctrl)
    cg, cf, cs = stage_loads.dp_arrays(ctrl if compiled else None, setup.waves.motion is not None)
    python_ctrl = None if compiled else ctrl
    env = stage_loads.environment_arrays(setup.feedback if nonlinear and not python_loads else [], N)
    rest = env["rest"] if nonlinear and not python_loads else setup.feedback
    X = np.ascontiguousarray(np.concatenate([x0[:2 * n], xc0]), float)
    xr = np.array(x0[2 * n:], float)
    zk = np.zeros(waves["comp"].shape[1], complex)
    states = np.zeros((n_out, X.size))
    memory_force = np.zeros((n_out, n))
    keep_memory = setup.scenario["simulation"]["save_memory_states"]
    memory_states = np.zeros((n_out if keep_memory else 0, model.n_memory))
    waves_out = np.zeros((n_out, 4, n))
    loads_out = np.zeros((n_out, len(stage_loads.LOAD_NAMES) if compiled or env["names"] else 0, n))
    hooked = bool(rest) or python_ctrl is not None or not nonlinear
    kernel = kernels()
    advance_ = plain_kernels()["advance"] if plain else kernel["advance_hooked"] if hooked else kernel["advance"]
    hook = Hook(setup, n_out, python_ctrl, rest) if hooked else None
    w = waves
    chunk = max(1, int(setup.scenario["simulation"]["chunk"]))
    for k0 in range(0, N + 1, chunk):
        k1 = min(k0 + chunk, N)
        final = k1 == N
        status = advance_(k0, k1, final, h, X, xr, zk, vm, vv, vp, Phi, Wm, Mo, Md,
                          *(w[name] for name in WAVE_ARGUMENTS), w["rot"], cg, cf, cs,
                          *(env[name] for name in stage_loads.ENVIRONMENT_ARGUMENTS), every_heading, every_out,
                          states, memory_force, memory_states, waves_out, loads_out, hook)
        if status:
            check_status(w)
        if bar is not None:
            bar.update(k1 - k0 + (1 if final else 0))
        if final:
            break
    exogenous = {"tau_wave1": waves_out[:, 0], "tau_drift": waves_out[:, 1]}
    if nonlinear or setup.waves.motion is not None:
        exogenous.update(eta_wf=waves_out[:, 2], nu_wf=waves_out[:, 3])
    if hook is not None and hook.elevation is not None:
        exogenous["wave_elevation"] = hook.elevation
    feedback, reference = (hook.fb_out, hook.reference) if hook is not None else ({}, [])
    stage_loads.report(env)
    for name in env["names"] + (["tau_control"] if compiled else []):
        feedback[name] = loads_out[:, stage_loads.LOAD_NAMES.index(name)]
    if compiled:
        reference = [{"reference": r} for r in states[:, 2 * n:2 * n + 9].reshape(-1, 3, 3)]  # DPController.record
    return {"motion": states[:, :2 * n], "memory_force": memory_force, "exogenous": exogenous, "feedback": feedback,
            "reference": reference, "memory_states": memory_states if keep_memory else None}
