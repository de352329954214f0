"""Time integration (simulation.md §7).

* :func:`exact_discretisation` — x_{k+1} = Phi x_k + Gamma0 u_k + Gamma1 (u_{k+1} - u_k) for
  x' = F x + G u with u piecewise linear (first-order hold), from one matrix exponential of Van
  Loan's augmented matrix; exact for the linear model whatever the step.
* :func:`rk4_step` — the classical 4th-order Runge-Kutta step for the nonlinear options.
* :func:`step_guidance` — the three step-size rules of §7.1, with the binding one.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ..errors import Hydro2VesselError


def exact_discretisation(F: np.ndarray, G: np.ndarray, h: float):
    """(Phi, Gamma0, Gamma1) of the first-order-hold discretisation with step ``h`` (s).

    expm([[F h, G h, 0], [0, 0, I], [0, 0, 0]]) = [[Phi, Gamma0, Gamma1], [0, I, I], [0, 0, I]].
    The augmented matrix is balanced by a diagonal similarity first (its block structure is kept),
    because the input columns (1/mass ~ 1e-8) and the state entries differ by many decades.
    """
    if not h > 0:
        raise Hydro2VesselError(f"time step must be positive, not {h}")
    n, m = F.shape[0], G.shape[1]
    Z = np.zeros((n + 2 * m, n + 2 * m))
    Z[:n, :n] = F * h
    Z[:n, n:n + m] = G * h
    Z[n:n + m, n + m:] = np.eye(m)
    Zb, T = scipy.linalg.matrix_balance(Z, permute=False, separate=True)
    scale = T[0]
    E = scipy.linalg.expm(Zb) * (scale[:, None] / scale[None, :])
    return E[:n, :n], E[:n, n:n + m], E[:n, n + m:]


def rk4_step(f, t: float, x: np.ndarray, h: float, sample: int | None = None) -> np.ndarray:
    """One classical RK4 step of x' = f(t, x). With ``sample`` (the step's index on a half-step
    grid of precomputed inputs), f is called as f(t, x, index) with indices sample, sample + 1,
    sample + 1, sample + 2 for the four stages."""
    if sample is None:
        k1 = f(t, x)
        k2 = f(t + 0.5 * h, x + 0.5 * h * k1)
        k3 = f(t + 0.5 * h, x + 0.5 * h * k2)
        k4 = f(t + h, x + h * k3)
    else:
        k1 = f(t, x, sample)
        k2 = f(t + 0.5 * h, x + 0.5 * h * k1, sample + 1)
        k3 = f(t + 0.5 * h, x + 0.5 * h * k2, sample + 1)
        k4 = f(t + h, x + h * k3, sample + 2)
    return x + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)


def step_guidance(h: float, *, eigenvalues, omega_max_encounter: float | None, method: str,
                  verification: bool = False, natural_frequencies=None) -> dict:
    """The step-size rules of simulation.md §7.1 and which one binds.

    1. accuracy in waves: omega_max,e h <= 0.2 (verification) or 0.5 (production); for the exact
       method this bounds the first-order-hold sampling of the loads (amplitude error ~(w h)^2/12);
    2. RK4 stability: h |lambda|max <= 2.5 (not a limit for the exact method);
    3. natural periods: h <= T_n,min / 50 (RK4 only; the exact method is exact at any step), with
       the vessel's ``natural_frequencies`` (rad/s) when given, else the oscillatory eigenvalues.
    """
    lam = np.asarray(eigenvalues)
    rules = {}
    accuracy = 0.2 if verification else 0.5
    if omega_max_encounter:
        rules["waves"] = {"limit": accuracy / omega_max_encounter, "value": h * omega_max_encounter,
                          "rule": f"omega_max,e h <= {accuracy}"}
    if method == "rk4":
        lam_max = float(np.abs(lam).max()) if lam.size else 0.0
        if lam_max > 0:
            rules["stability"] = {"limit": 2.5 / lam_max, "value": h * lam_max, "rule": "h |lambda|max <= 2.5"}
        osc = (np.asarray(natural_frequencies, float) if natural_frequencies is not None
               else np.abs(lam[np.abs(lam.imag) > 1e-6]))
        if osc.size:
            Tmin = 2 * np.pi / osc.max()
            rules["natural_periods"] = {"limit": Tmin / 50, "value": h / Tmin, "rule": "h <= T_n,min / 50"}
    binding = min(rules, key=lambda k: rules[k]["limit"]) if rules else None
    return {"method": method, "time_step": h, "rules": rules, "binding": binding,
            "ok": all(h <= r["limit"] * (1 + 1e-9) for r in rules.values())}


class LinearRecursion:
    """x_{k+1} = Phi x_k + w_k over a block of steps, with matrix products instead of a Python
    loop per step.

    Steps are grouped in super-steps of ``p``: the super-step recursion
    x_{(j+1)p} = Phi^p x_{jp} + sum_i Phi^(p-1-i) w_{jp+i} runs in Python (one product per p
    steps); when every step is wanted (``fill``), the states inside all super-steps are then filled
    p-1 times with one matrix product each, vectorised over the super-steps. Independent
    subsystems of Phi (exact zero coupling, e.g. the symmetric and antisymmetric DOF sets of a
    port/starboard-symmetric hull) are advanced separately, which halves the work.
    """

    def __init__(self, Phi: np.ndarray, p: int = 32, fill: bool = True):
        from scipy.sparse.csgraph import connected_components

        self.p, self.fill = int(p), bool(fill)
        n = Phi.shape[0]
        pattern = (Phi != 0) | (Phi.T != 0)
        count, labels = connected_components(pattern, directed=False)
        self.blocks = []
        for c in range(count):
            idx = np.flatnonzero(labels == c)
            sub = Phi[np.ix_(idx, idx)]
            powers = [np.eye(idx.size)]
            for _ in range(self.p):
                powers.append(powers[-1] @ sub)
            self.blocks.append((idx, np.ascontiguousarray(sub.T), np.ascontiguousarray(powers[self.p].T),
                                np.ascontiguousarray(np.concatenate([powers[self.p - 1 - i].T
                                                                     for i in range(self.p)]))))
        self.n = n

    def run(self, x0: np.ndarray, W: np.ndarray):
        """States of a block driven by W (L, n), L a multiple of p, and the state after it.

        Returns x_0 ... x_{L-1} (L, n) with ``fill``, else x_0, x_p, x_2p, ... (L/p, n)."""
        L, n = W.shape
        p = self.p
        if L % p:
            raise ValueError(f"block length {L} is not a multiple of {p}")
        q = L // p
        X = np.empty((q, p, n) if self.fill else (q, n))
        x_end = np.empty(n)
        for idx, PhiT, PhipT, inputT in self.blocks:
            m = idx.size
            Wc = W[:, idx]
            S = Wc.reshape(q, p * m) @ inputT
            starts = np.empty((q, m))
            x = x0[idx]
            for j in range(q):
                starts[j] = x
                x = x @ PhipT + S[j]
            x_end[idx] = x
            if not self.fill:
                X[:, idx] = starts
                continue
            Wb = Wc.reshape(q, p, m)
            Xc = np.empty((q, p, m))
            Xc[:, 0] = starts
            for k in range(1, p):
                Xc[:, k] = Xc[:, k - 1] @ PhiT + Wb[:, k - 1]
            X[:, :, idx] = Xc
        return (X.reshape(L, n) if self.fill else X), x_end
