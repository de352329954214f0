"""Time integration (simulation.md §7).

* :func:`exact_discretisation` — x_{k+1} = Phi x_k + Gamma0 u_k + Gamma1 (u_{k+1} - u_k) for
  x' = F x + G u with u piecewise linear (first-order hold), from one matrix exponential of Van
  Loan's augmented matrix; exact for the linear model whatever the step.
* :func:`memory_propagators` — e^{A h} and h phi_j(A h) B (j = 1, 2, 3), the exponential
  integration of the fluid memory in the RK4 path (:mod:`.rk4`).
* :func:`step_guidance` — the step-size rules of §7.1 with the binding one;
  :func:`default_time_step` — the largest step they allow (``time_step = "auto"``).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ..errors import Hydro2VesselError


def phi_functions(F: np.ndarray, G: np.ndarray, h: float, order: int) -> list:
    """[e^{F h}, h phi1(F h) G, ..., h phi_order(F h) G] (phi_j(z) = sum_k z^k / (k + j)!,
    phi1(z) = (e^z - 1)/z) from one matrix exponential: the first block row of
    expm([[F h, G h, 0, ...], [0, 0, I, ...], ..., [0, ..., 0]]) (``order`` input blocks).
    The augmented matrix is balanced by a diagonal similarity first (its block structure is kept),
    because the input columns (1/mass ~ 1e-8) and the state entries differ by many decades."""
    if not h > 0:
        raise Hydro2VesselError(f"time step must be positive, not {h}")
    n, m = F.shape[0], G.shape[1]
    Z = np.zeros((n + order * m, n + order * m))
    Z[:n, :n] = F * h
    Z[:n, n:n + m] = G * h
    for j in range(1, order):
        Z[n + (j - 1) * m:n + j * m, n + j * m:n + (j + 1) * m] = np.eye(m)
    Zb, T = scipy.linalg.matrix_balance(Z, permute=False, separate=True)
    scale = T[0]
    E = scipy.linalg.expm(Zb) * (scale[:, None] / scale[None, :])
    return [E[:n, :n]] + [E[:n, n + j * m:n + (j + 1) * m] for j in range(order)]


def exact_discretisation(F: np.ndarray, G: np.ndarray, h: float):
    """(Phi, Gamma0, Gamma1) of the first-order-hold discretisation with step ``h`` (s):
    Gamma0 = h phi1(F h) G, Gamma1 = h phi2(F h) G (:func:`phi_functions`)."""
    return tuple(phi_functions(F, G, h, 2))


def memory_propagators(A: np.ndarray, B: np.ndarray, h: float):
    """(e^{A h}, h phi1(A h) B, h phi2(A h) B, h phi3(A h) B) for the exponential integration of
    x' = A x + B u over a step h (the RK4 path's fluid memory, :mod:`.rk4`)."""
    return tuple(phi_functions(A, B, h, 3))


# RK4's relative frequency error the step rules allow (production, verification): 3e-5 keeps the
# motions' discretisation error below 1e-4 of their range on the tanker in irregular seas
RK4_FREQUENCY_ERROR = {False: 3e-5, True: 3e-6}
EXACT_DEFAULT_STEP = 0.05  # s: the exact discretisation is exact at any step; this samples the loads


def rk4_accuracy_limit(frequency_error: float) -> float:
    """The largest w h whose RK4 relative frequency (phase) error (w h)^4 / 120 is ``frequency_error``."""
    return (120.0 * frequency_error) ** 0.25


def step_guidance(h: float, *, eigenvalues, omega_max_encounter: float | None, method: str,
                  verification: bool = False, natural_frequencies=None) -> dict:
    """The step-size rules of simulation.md §7.1 and which one binds.

    Exact method (the linear model, exact at any step): accuracy in waves omega_max,e h <= 0.2
    (verification) or 0.5 (production), the first-order-hold sampling of the loads (amplitude
    error ~(w h)^2/12), with omega_max,e of the wave elevation.

    RK4 (:mod:`.rk4`; the fluid memory is integrated exponentially, so its poles set no limit and
    ``eigenvalues`` are the vessel's modes, :meth:`CumminsModel.vessel_eigenvalues`). RK4's relative
    frequency error on an oscillation w is (w h)^4 / 120 (amplitude error (w h)^5 / 144 per radian);
    with eps = 3e-5 (3e-6 with ``verification``) per rule:

    1. waves: omega_max,e h <= (120 eps)^(1/4) = 0.245 (0.138), omega_max,e the highest encounter
       frequency of the first-order response (:meth:`WaveLoads.response_frequency`);
    2. vessel modes: w_max h <= the same, w_max the fastest natural frequency (``natural_frequencies``)
       or oscillatory vessel eigenvalue;
    3. stability: h |lambda|max <= 2.5 on the vessel's eigenvalues (RK4's real-axis limit is 2.78).
    """
    lam = np.asarray(eigenvalues)
    rules = {}
    if method == "rk4":
        accuracy = rk4_accuracy_limit(RK4_FREQUENCY_ERROR[bool(verification)])
        text = f"{accuracy:.3g} (RK4 frequency error {RK4_FREQUENCY_ERROR[bool(verification)]:g})"
    else:
        accuracy = 0.2 if verification else 0.5
        text = f"{accuracy}"
    if omega_max_encounter:
        rules["waves"] = {"limit": accuracy / omega_max_encounter, "value": h * omega_max_encounter,
                          "rule": f"omega_max,e h <= {text}"}
    if method == "rk4":
        lam_max = float(np.abs(lam).max()) if lam.size else 0.0
        if lam_max > 0:
            rules["stability"] = {"limit": 2.5 / lam_max, "value": h * lam_max, "rule": "h |lambda|max <= 2.5"}
        osc = np.abs(lam[np.abs(lam.imag) > 1e-6])
        if natural_frequencies is not None and len(natural_frequencies):
            osc = np.concatenate([osc, np.asarray(natural_frequencies, float)])
        if osc.size:
            w = float(osc.max())
            rules["vessel_modes"] = {"limit": accuracy / w, "value": h * w, "rule": f"omega_n,max h <= {text}"}
    binding = min(rules, key=lambda k: rules[k]["limit"]) if rules else None
    return {"method": method, "time_step": h, "rules": rules, "binding": binding,
            "ok": all(h <= r["limit"] * (1 + 1e-9) for r in rules.values())}


def default_time_step(guidance: dict, output_interval: float | None = None) -> float:
    """``time_step = "auto"``: for RK4 the largest step the rules of ``guidance`` allow, a whole
    fraction of ``output_interval`` when one is given, else rounded down to two significant
    digits; for the exact method 0.05 s (it is exact at any step; the step samples the loads)."""
    if guidance["method"] != "rk4":
        return EXACT_DEFAULT_STEP
    limits = [r["limit"] for r in guidance["rules"].values()]
    h = min(limits) if limits else EXACT_DEFAULT_STEP
    if output_interval:
        return float(output_interval) / np.ceil(float(output_interval) / h * (1 - 1e-12))
    digits = 10.0 ** (np.floor(np.log10(h)) - 1)
    return float(np.floor(h / digits * (1 + 1e-12)) * digits)


class LinearRecursion:
    """x_{k+1} = Phi x_k + B0 u_k + B1 u_{k+1} + c over a block of steps (the exact discretisation
    with first-order hold of low-dimensional inputs u, e.g. the 6 N_bodies wave loads), with
    matrix products instead of a Python loop per step.

    Steps are grouped in super-steps of ``p``: x_{(j+1)p} = Phi^p x_{jp} + [u_{jp} .. u_{jp+p}] M + c_p
    runs in Python (one small product per p steps). When every step is wanted (``fill``) the steps
    inside all super-steps follow, vectorised over the super-steps: with ``outputs`` O only
    y = O x is formed, as one product of the super-step starts and one of the inputs with the
    precomputed impulse responses O Phi^k, O Phi^k B (far fewer operations than the states when
    O has few rows, as the motions and memory forces do); without, the states are filled p-1 times
    with one product each. Independent subsystems of Phi (exact zero coupling, e.g. the symmetric
    and antisymmetric DOF sets of a port/starboard-symmetric hull) are advanced separately.
    """

    def __init__(self, Phi: np.ndarray, B0: np.ndarray, B1: np.ndarray, constant: np.ndarray,
                 p: int = 32, fill: bool = True, outputs: np.ndarray | None = None):
        from scipy.sparse.csgraph import connected_components

        self.p, self.fill = int(p), bool(fill)
        self.n, self.r = Phi.shape[0], B0.shape[1]
        self.outputs = None if outputs is None or not self.fill else np.asarray(outputs, float)
        p, r = self.p, self.r
        pattern = (Phi != 0) | (Phi.T != 0)
        count, labels = connected_components(pattern, directed=False)
        self.blocks = []
        o = 0 if self.outputs is None else self.outputs.shape[0]
        self.input_response = np.zeros(((p + 1) * r, p * o))  # Gu, summed over the blocks
        self.constant_response = np.zeros(p * o)
        for component in range(count):
            idx = np.flatnonzero(labels == component)
            sub = Phi[np.ix_(idx, idx)]
            powers = [np.eye(idx.size)]
            for _ in range(p):
                powers.append(powers[-1] @ sub)
            b0, b1, c = B0[idx], B1[idx], constant[idx]
            # x_{jp+k} - Phi^k x_{jp} = sum_{i<k} Phi^(k-1-i) (B0 u_{jp+i} + B1 u_{jp+i+1} + c): the
            # response to an input depends only on the lag d = k-1-i, so Phi^d B0, Phi^d B1 and the
            # partial sums of Phi^d c are formed once per lag
            lag_b0 = [P @ b0 for P in powers[:p]]
            lag_b1 = [P @ b1 for P in powers[:p]]
            constant_sums = np.cumsum([np.zeros(idx.size)] + [P @ c for P in powers[:p]], axis=0)

            def impulse(k, seen0, seen1):
                """((p+1) r, rows): the response at sub-step k to u_{jp} .. u_{jp+p}, from the lag
                responses as seen (the states, or the outputs O Phi^d B)."""
                M = np.zeros(((p + 1) * r, seen0[0].shape[0]))
                for i in range(k):
                    M[i * r:(i + 1) * r] += seen0[k - 1 - i].T
                    M[(i + 1) * r:(i + 2) * r] += seen1[k - 1 - i].T
                return M
            block = {"idx": idx, "PhipT": np.ascontiguousarray(powers[p].T),
                     "super_input": impulse(p, lag_b0, lag_b1), "super_constant": constant_sums[p]}
            if self.fill and self.outputs is None:
                block["PhiT"], block["b0T"], block["b1T"], block["c"] = np.ascontiguousarray(sub.T), b0.T, b1.T, c
            elif self.fill:
                O = self.outputs[:, idx]
                block["state_response"] = np.ascontiguousarray(np.concatenate([(O @ powers[k]).T for k in range(p)], axis=1))
                seen0, seen1 = [O @ g for g in lag_b0], [O @ g for g in lag_b1]
                for k in range(1, p):
                    self.input_response[:, k * o:(k + 1) * o] += impulse(k, seen0, seen1)
                    self.constant_response[k * o:(k + 1) * o] += O @ constant_sums[k]
            self.blocks.append(block)

    def run(self, x0: np.ndarray, U: np.ndarray):
        """Response to the inputs U = u_0 .. u_L ((L+1, r), L a multiple of p) from x_0 = x0.

        Returns (Y, x_L): Y is x_0 .. x_{L-1} (L, n) with ``fill``, O x_0 .. O x_{L-1} (L, n_out) with
        ``fill`` and ``outputs``, else x_0, x_p, x_2p, ... (L/p, n)."""
        L = U.shape[0] - 1
        p, r = self.p, self.r
        if L % p or U.shape[1] != r:
            raise ValueError(f"inputs of shape {U.shape}: want (L + 1, {r}) with L a multiple of {p}")
        q = L // p
        # row j: u_{jp} .. u_{jp+p}, the inputs one super-step sees (its last is the next one's first)
        windows = np.concatenate([U[:-1].reshape(q, p * r), U[p::p]], axis=1)
        x_end = np.empty(self.n)
        if not self.fill:
            X = np.empty((q, self.n))
        elif self.outputs is None:
            X = np.empty((q, p, self.n))
        else:
            X = windows @ self.input_response + self.constant_response
        for block in self.blocks:
            idx = block["idx"]
            S = windows @ block["super_input"] + block["super_constant"]
            starts = np.empty((q, idx.size))
            x = x0[idx]
            PhipT = block["PhipT"]
            for j in range(q):
                starts[j] = x
                x = x @ PhipT + S[j]
            x_end[idx] = x
            if not self.fill:
                X[:, idx] = starts
            elif self.outputs is not None:
                X += starts @ block["state_response"]
            else:
                Wb = (U[:-1] @ block["b0T"] + U[1:] @ block["b1T"] + block["c"]).reshape(q, p, idx.size)
                Xc = np.empty((q, p, idx.size))
                Xc[:, 0] = starts
                for k in range(1, p):
                    Xc[:, k] = Xc[:, k - 1] @ block["PhiT"] + Wb[:, k - 1]
                X[:, :, idx] = Xc
        return X.reshape(L, -1) if self.fill else X, x_end
