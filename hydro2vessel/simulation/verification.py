"""Checks of a simulation against frequency-domain theory and physical identities (simulation.md §9).

* :func:`harmonic_fit` — amplitude and phase of a steady regular-wave response;
* :func:`decay_period` / :func:`logarithmic_decrement` — free-decay period and damping;
* :func:`natural_frequencies` — omega_n from the frequency-domain data: the fixed point of
  det(C - omega^2 (M + A(omega))) = 0 over the restoring DOFs, coupled as the data are;
* :func:`data_rao` — the data RAO on any frequency grid (A, B, F interpolated, then
  :func:`hydro2vessel.physics.solve_motion_rao`);
* :func:`energy_balance` — E(t) + W_v(t) + W_r(t) = E(0) and the passivity of the memory;
* :func:`memory_work` — W_r for a prescribed velocity (negative controls of §9.4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.integrate

from ..dataset import DIRECTION, INFLUENCED, OMEGA, RADIATING, SPEED
from .integrate import exact_discretisation


def harmonic_fit(t, x, omega, trend: bool = True):
    """Complex amplitude X of x(t) ~ c0 + Re{X e^{i w t}} (+ c3 t) by least squares."""
    t = np.asarray(t, float)
    cols = [np.ones_like(t), np.cos(omega * t), np.sin(omega * t)]
    if trend:
        cols.append(t - t.mean())
    coef = np.linalg.lstsq(np.column_stack(cols), np.asarray(x, float), rcond=None)[0]
    return coef[1] - 1j * coef[2]


def upcrossings(t, x):
    """Times of zero up-crossings (linear interpolation between samples)."""
    x = np.asarray(x, float)
    i = np.nonzero((x[:-1] < 0) & (x[1:] >= 0))[0]
    return t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])


def decay_period(t, x, skip: int = 1, cycles: int | None = None) -> float:
    """Mean damped period from successive zero up-crossings, skipping the first ``skip`` cycles."""
    times = upcrossings(np.asarray(t, float), np.asarray(x, float) - 0.0)
    times = times[skip:]
    if cycles is not None:
        times = times[:cycles + 1]
    if times.size < 3:
        raise ValueError("fewer than two whole cycles to measure a period")
    return float((times[-1] - times[0]) / (times.size - 1))


def logarithmic_decrement(t, x, skip: int = 1, cycles: int = 5) -> float:
    """Damping ratio zeta = delta / sqrt(4 pi^2 + delta^2) from successive positive peaks."""
    x = np.asarray(x, float)
    i = np.nonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:]) & (x[1:-1] > 0))[0] + 1
    peaks = x[i][skip:skip + cycles + 1]
    delta = np.log(peaks[0] / peaks[-1]) / (peaks.size - 1)
    return float(delta / np.sqrt(4 * np.pi**2 + delta**2))


def natural_frequencies(ds, speed_index: int = 0, dofs=("Heave", "Roll", "Pitch"), extra_mass=None,
                        added_mass=None, iterations: int = 100) -> dict:
    """omega_n of the modes dominated by each restoring DOF from the frequency-domain data.

    Generalised eigenproblem C phi = w^2 (M_RB + A(w)) phi over all DOFs (free DOFs give the
    zero eigenvalues and, through the added-mass couplings, the inertia the restoring modes drive):
    each finite mode is followed by fixed-point iteration w <- eig(w), i.e. the root of
    det(C - w^2 (M + A(w))) = 0. The mode is the one storing the largest share of its potential
    energy in that DOF. ``added_mass``: a callable w -> (n, n) replacing the data's A(w) (e.g. a
    fitted model's A_hat(w) = A_inf + Im K_hat(i w)/w). Returns {dof: omega_n} (rad/s).
    """
    labels = [str(d) for d in ds[INFLUENCED].values]
    A = np.nan_to_num(ds["added_mass"].isel({SPEED: speed_index}).transpose(OMEGA, INFLUENCED, RADIATING).values)
    omega = ds[OMEGA].values
    M = ds["inertia_matrix"].values + (0 if extra_mass is None else extra_mass)
    C = np.nan_to_num(ds["hydrostatic_stiffness"].values)

    def A_at(w):
        if added_mass is not None:
            return np.asarray(added_mass(w), float)
        return np.stack([[np.interp(w, omega, A[:, i, j]) for j in range(A.shape[2])] for i in range(A.shape[1])])

    out = {}
    for dof in dofs:
        i = labels.index(dof)
        w = np.sqrt(C[i, i] / (M[i, i] + A_at(0.5)[i, i]))
        for _ in range(iterations):
            lam, vec = scipy.linalg.eig(C, M + A_at(w))
            lam = lam.real
            finite = np.isfinite(lam) & (lam > 1e-12)
            # share of the mode's potential energy stored in DOF i
            pe = (np.conj(vec) * (C @ vec)).real
            share = pe[i] / np.where(np.abs(pe.sum(axis=0)) > 0, pe.sum(axis=0), np.inf)
            k = int(np.argmax(np.where(finite, share, -np.inf)))
            w_new = float(np.sqrt(lam[k]))
            if abs(w_new - w) < 1e-12 * w:
                break
            w = w_new
        out[dof] = w_new
    return out


def data_rao(ds, omega, speed_index: int = 0):
    """The data RAO [-w^2 (M + A(w)) + i w (B(w) + B_ext + B_v) + C]^-1 F(w) on the grid ``omega``
    (A, B, F linearly interpolated in omega, Re/Im separately): (n_omega, n_heading, n_dof)."""
    from ..physics import solve_motion_rao

    sub = ds.isel({SPEED: [speed_index]})
    keep = [v for v in sub.data_vars if OMEGA in sub[v].dims or INFLUENCED in sub[v].dims or v in ("rho", "g")]
    sub = sub[keep]
    fine = sub.interp({OMEGA: np.asarray(omega, float)})
    return solve_motion_rao(fine).isel({SPEED: 0}).transpose(OMEGA, DIRECTION, RADIATING).values


@dataclass(kw_only=True)
class EnergyReport:
    """Energy bookkeeping of a free run (simulation.md §9.4), in joules."""

    time: np.ndarray
    energy: np.ndarray            # E(t) = nu^T M nu / 2 + eta^T C_sym eta / 2
    viscous_work: np.ndarray      # W_v(t) = int nu^T B_lin nu dt
    memory_work: np.ndarray       # W_r(t) = int nu^T mu dt
    balance_error: float          # max |E + W_v + W_r - E(0)| / E(0)
    energy_excess: float          # max (E - E(0)) / E(0)
    memory_work_min: float        # min W_r / E(0)
    restoring_asymmetry: float

    @property
    def passive(self) -> bool:
        """The fluid never returned more energy than it received, and E never exceeded E(0)."""
        return self.memory_work_min >= -1e-6 and self.energy_excess <= 1e-6

    def violations(self) -> list:
        out = []
        if self.memory_work_min < -1e-6:
            out.append(f"memory work W_r fell to {self.memory_work_min:.3g} E(0): the fluid-memory model "
                       "returned more energy than it received (non-passive)")
        if self.energy_excess > 1e-6:
            out.append(f"mechanical energy exceeded E(0) by {self.energy_excess:.3g} E(0)")
        return out


def _cumulative_simpson(y, t):
    return scipy.integrate.cumulative_simpson(y, x=t, initial=0.0)


def energy_balance(t, eta, nu, mu, model) -> EnergyReport:
    """E, W_v and W_r of a free run (no external loads) sampled at every step (Simpson quadrature).

    ``eta``, ``nu`` (n_t, n): linear displacements and velocities; ``mu`` (n_t, n) the memory force.
    """
    t, eta, nu, mu = (np.asarray(a, float) for a in (t, eta, nu, mu))
    E = model.energy(eta, nu)
    Wv = _cumulative_simpson(np.einsum("ti,ij,tj->t", nu, model.damping, nu), t)
    Wr = _cumulative_simpson(np.einsum("ti,ti->t", nu, mu), t)
    E0 = E[0]
    return EnergyReport(time=t, energy=E, viscous_work=Wv, memory_work=Wr,
                        balance_error=float(np.max(np.abs(E + Wv + Wr - E0)) / E0),
                        energy_excess=float(np.max(E - E0) / E0), memory_work_min=float(np.min(Wr) / E0),
                        restoring_asymmetry=model.restoring_asymmetry())


def run_energy_balance(run, model) -> EnergyReport:
    """:func:`energy_balance` of an output dataset of a linear-kinematics run with heading 0 at
    the origin (its eta is then the linear displacement)."""
    if run.attrs.get("kinematics") != "linear" or float(run.attrs.get("heading", 0.0)) != 0.0:
        raise ValueError("energy bookkeeping needs a linear-kinematics run with heading 0")
    eta = run["eta_lf"].values if "eta_lf" in run else run["eta"].values
    return energy_balance(run["time"].values, eta, run["nu"].values, -run["tau_memory"].values, model)


def free_response(model, duration: float, h: float, eta0=None, nu0=None):
    """Free motion of a :class:`~hydro2vessel.simulation.model.CumminsModel` (exact
    discretisation, no loads, memory at rest): (t, eta, nu, mu)."""
    F, G = model.system_matrices()
    Phi = np.ascontiguousarray(exact_discretisation(F, G, h)[0].T)
    n, N = model.n, int(round(duration / h))
    x = np.zeros(model.n_states)
    if eta0 is not None:
        x[:n] = eta0
    if nu0 is not None:
        x[n:2 * n] = nu0
    X = np.empty((N + 1, x.size))
    for k in range(N + 1):
        X[k] = x
        x = x @ Phi
    mu = X[:, 2 * n:] @ model.memory_C.T
    return np.arange(N + 1) * h, X[:, :n], X[:, n:2 * n], mu


def memory_work(A_r, B_r, C_r, t, nu):
    """mu(t) and W_r(t) = int nu mu dt of a memory model driven by a prescribed velocity nu(t)
    (exact first-order-hold discretisation on the grid ``t``, uniform step). A passive model has
    W_r(t) >= 0 for every input; :func:`memory_passivity_violations` reports where it is not."""
    A_r, B_r, C_r = (np.atleast_2d(np.asarray(a, float)) for a in (A_r, B_r, C_r))
    nu = np.asarray(nu, float).reshape(len(t), -1)
    h = float(t[1] - t[0])
    Phi, G0, G1 = exact_discretisation(A_r, B_r, h)
    x = np.zeros(A_r.shape[0])
    mu = np.empty((len(t), C_r.shape[0]))
    for k in range(len(t)):
        mu[k] = C_r @ x
        if k + 1 < len(t):
            x = Phi @ x + (G0 - G1) @ nu[k] + G1 @ nu[k + 1]
    W = _cumulative_simpson(np.einsum("ti,ti->t", nu, mu), t)
    return mu, W


def memory_passivity_violations(W, scale: float, tolerance: float = 1e-6) -> list:
    """Messages when the memory work W_r(t) of a prescribed-velocity test goes negative."""
    W = np.asarray(W, float)
    if W.min() < -tolerance * scale:
        k = int(np.argmin(W))
        return [f"fluid-memory model not passive: memory work W_r = {W[k]:.4g} J < 0 at sample {k} "
                "(the fluid returned more energy than it received)"]
    return []


def damped_modes(t, x, n_modes: int, decimate: int = 1):
    """Complex exponents lambda (1/s) of x(t) ~ sum_m c_m exp(lambda_m t) by the matrix-pencil
    method (Hua & Sarkar 1990) on uniformly sampled data; conjugate pairs count as two modes.
    Returns the eigenvalues with Im >= 0, sorted by |Im|."""
    t = np.asarray(t, float)[::decimate]
    x = np.asarray(x, float)[::decimate]
    dt = t[1] - t[0]
    N = x.size
    L = N // 3
    Y = np.lib.stride_tricks.sliding_window_view(x, L + 1)  # (N - L, L + 1) Hankel rows
    U, s, Vh = np.linalg.svd(Y, full_matrices=False)
    V = Vh[:n_modes].conj().T
    V1, V2 = V[:-1], V[1:]
    z = np.linalg.eigvals(np.linalg.pinv(V1) @ V2)
    lam = np.log(z.astype(complex)) / dt
    lam = lam[lam.imag >= 0]
    return lam[np.argsort(np.abs(lam.imag))]


def impulse_response(A_r, B_r, C_r, t):
    """K(t) = C_r exp(A_r t) B_r of a memory model on the uniform grid ``t``: (n_t, n, n)."""
    A_r, B_r, C_r = (np.atleast_2d(np.asarray(a, float)) for a in (A_r, B_r, C_r))
    step = scipy.linalg.expm(A_r * (t[1] - t[0]))
    E = np.eye(A_r.shape[0])
    out = np.empty((len(t), C_r.shape[0], B_r.shape[1]))
    for k in range(len(t)):
        out[k] = C_r @ E @ B_r
        E = step @ E
    return out


def convolution(K, nu, h: float):
    """mu(t_k) = sum_m K(t_m) nu(t_k - t_m) w_m h with trapezoid weights (simulation.md §7.4):
    the direct-convolution cross-check of the memory force; K (n_m, n, n), nu (n_t, n)."""
    nu = np.asarray(nu, float).reshape(len(nu), -1)
    weights = np.full(K.shape[0], h)
    weights[0] = weights[-1] = h / 2
    mu = np.zeros((nu.shape[0], K.shape[1]))
    for m in range(K.shape[0]):
        if m >= nu.shape[0]:
            break
        mu[m:] += (nu[:nu.shape[0] - m] @ K[m].T) * weights[m]
    return mu
