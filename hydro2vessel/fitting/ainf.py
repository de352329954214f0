"""Joint identification of A(inf) and the memory model when the source gives no A(inf)
(``fluid-memory.md`` §5.1).

hydro2vessel's default is the *profile* method: for a trial value a the problem is the A(inf)-known
FDI of §4 with K_a(i omega) = B + i omega (A - a); its converged SK cost J_n(a) (F-space, one fixed
amplitude scale so that costs compare across a) is minimised over the scalar a. The final model has
the exact structure K = sP/Q (strictly proper, K(0) = 0), unlike the published biproper R/Q fit,
whose estimate r_n is computed too, as a seed and for the report (``mss_compat`` uses it with
MSS's c_{n-1} drop).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize_scalar

from . import fdi
from .rational import RationalModel

COARSE_POINTS = 17
IDENTIFIED = 0.02   # A(inf) counts as identified when the profile's uncertainty is within 2 %


def published_estimate(data: fdi.KernelData, n: int, iterations: int = fdi.SK_ITERATIONS):
    """Perez & Fossen (2008b) / MSS: A_c = A - iB/omega fitted by R/Q, deg R = deg Q = n.

    Returns (A_inf estimate r_n, R ascending (normalised, physical scale applied), Q~, omega_n)."""
    omega_n = float(data.omega.max())
    Ac = data.A - 1j * (data.B - data.binf) / data.omega
    scale = float(np.abs(Ac).max()) or 1.0
    u = np.ones_like(data.omega) if data.u is None else np.asarray(data.u, float)
    norm = fdi.Normalised(1j * data.omega / omega_n, Ac / scale, u, scale, omega_n)
    sk = fdi.sanathanan_koerner(norm, n, iterations, numerator_degree=n)
    return float(sk.p[-1] * scale), sk.p * scale, sk.q, omega_n


def mss_model(data: fdi.KernelData, n: int, iterations: int = fdi.SK_ITERATIONS):
    """MSS's model for unknown A(inf): K = s (R - a Q)/Q with the s^(n-1) term dropped, no refit."""
    a, R, q, omega_n = published_estimate(data, n, iterations)
    memory = (R - a * q)[:-1]          # degree n - 1 (in s~), c_{n-1} = memory[-1]
    kappa = float(np.abs(data.with_ainf(a).K).max()) or 1.0
    # K = s (R - aQ)/Q in physical s = omega_n s~ (R - aQ)/Q; in the normalised form
    # K = kappa s~ P~/Q~ with P~ = omega_n (R - aQ)/kappa, truncated to degree n - 2.
    p = omega_n * memory[:-1] / kappa
    return a, RationalModel(p, q, kappa, omega_n), float(memory[-1])


def _profile_cost(data, n, kappa0, omega_n, iterations):
    def J(a):
        norm = fdi.normalise(data.with_ainf(a), kappa=kappa0, omega_n=omega_n)
        try:
            return fdi.sanathanan_koerner(norm, n, iterations).cost
        except (np.linalg.LinAlgError, FloatingPointError):
            return np.inf
    return J


def profile(data: fdi.KernelData, n: int, *, seeds=(), iterations: int = fdi.SK_ITERATIONS) -> dict:
    """The A(inf) minimising J_n(a) (§5.1), with the bracket, the seeds and an uncertainty.

    ``uncertainty`` is the change of a that doubles the cost (from the curvature at the minimum):
    a flat profile means A(inf) is poorly identified.
    """
    A_hi = float(data.A[np.argmax(data.omega)])
    span = float(np.ptp(data.A)) or abs(A_hi) or 1.0
    pub = published_estimate(data, n, iterations)[0]
    seeds = [s for s in list(seeds) + [pub] if s is not None and np.isfinite(s)]
    a0 = seeds[0] if seeds else A_hi
    kappa0 = float(np.abs(data.with_ainf(a0).K).max()) or 1.0
    omega_n = float(data.omega.max())
    J = _profile_cost(data, n, kappa0, omega_n, iterations)
    lo, hi = A_hi - span, A_hi + span
    widened = False
    while True:
        trial = np.unique(np.concatenate([np.linspace(lo, hi, COARSE_POINTS),
                                          [s for s in seeds if lo <= s <= hi]]))
        costs = np.array([J(a) for a in trial])
        j = int(np.argmin(costs))
        at_edge = j in (0, trial.size - 1)
        if at_edge and not widened:
            widened = True
            lo, hi = (lo - span, hi) if j == 0 else (lo, hi + span)
            continue
        break
    left, right = trial[max(j - 1, 0)], trial[min(j + 1, trial.size - 1)]
    res = minimize_scalar(J, bounds=(left, right), method="bounded",
                          options={"xatol": 1e-10 * max(abs(trial[j]), span)})
    a_hat, J_min = (float(res.x), float(res.fun)) if res.fun <= costs[j] else (float(trial[j]), float(costs[j]))
    h = 1e-3 * span
    curvature = (J(a_hat + h) - 2 * J_min + J(a_hat - h)) / h ** 2
    uncertainty = float(np.sqrt(2 * J_min / curvature)) if curvature > 0 and J_min > 0 else 0.0
    return {"ainf": a_hat, "cost": J_min, "bracket": [float(lo), float(hi)], "widened": widened,
            "published_estimate": pub, "seeds": [float(s) for s in seeds], "uncertainty": uncertainty,
            "at_edge": bool(at_edge)}


def profile_fitter(data: fdi.KernelData, *, diagonal: bool, grid, seeds=(), iterations=fdi.SK_ITERATIONS,
                   stabilise=True, enforce_passivity=True, cost_space="F", refine_below=None):
    """An order-n fitter for :func:`fdi.select_order` that estimates A(inf) first."""
    def fitter(n):
        info = profile(data, n, seeds=seeds, iterations=iterations)
        # J_n(a) is the SK cost before stabilisation. Where SK needs an unstable pole, the
        # stabilised model at the profile's a can miss the thresholds; then the seeds (Kramers-
        # Kronig, published R/Q estimate) are tried too and the best final model is kept.
        def at(a):
            return fdi.fit_order(data.with_ainf(a), n, diagonal=diagonal, grid=grid, cost_space=cost_space,
                                 iterations=iterations, stabilise=stabilise,
                                 enforce_passivity=enforce_passivity, refine_below=refine_below)
        best, chosen_a = at(info["ainf"]), info["ainf"]
        thresholds = refine_below or (0.99, 0.99)
        if not best.meets(thresholds, "both"):
            for a in info["seeds"]:
                if abs(a - info["ainf"]) <= 1e-9 * max(abs(info["ainf"]), 1e-300):
                    continue
                cand = at(a)
                if cand.score > best.score + 1e-12:
                    best, chosen_a = cand, a
        scale = max(abs(info["ainf"]), float(np.ptp(data.A)))
        relative = info["uncertainty"] / scale if scale > 0 else 0.0
        best.ainf_info = dict(info, ainf=float(chosen_a), profile_ainf=info["ainf"],
                              ainf_from="profile" if chosen_a == info["ainf"] else "seed",
                              relative_uncertainty=relative,
                              identified=bool(chosen_a == info["ainf"] and relative <= IDENTIFIED))
        return best
    return fitter


def mss_fitter(data: fdi.KernelData, *, diagonal: bool, grid, iterations=fdi.SK_ITERATIONS):
    """MSS compatibility: the biproper R/Q estimate with the c_{n-1} drop, no stabilisation."""
    def fitter(n):
        a, model, c_drop = mss_model(data, n, iterations)
        cand = fdi.fit_order(data.with_ainf(a), n, diagonal=diagonal, grid=grid, stabilise=False,
                             enforce_passivity=False, model=model)
        cand.ainf_info = {"ainf": a, "published_estimate": a, "dropped_c": c_drop}
        return cand
    return fitter
