"""Time-domain route: impulse response by cosine transform, realised by Hankel SVD
(``fluid-memory.md`` §7). Offered for cross-checks against FDI.

* :func:`impulse_response`: K(t) = (2/pi) [int_0^Omega B cos(omega t) d omega + tail], B piecewise
  linear on the data with B(0) = 0 (each segment integrated exactly: Filon type, no aliasing) and
  the Greenhow tail beta/omega^2 beyond Omega, integrated in closed form with the sine integral.
* :func:`realise`: Kung's Hankel-SVD realisation of the Markov parameters h_j = dt K(j dt),
  converted to continuous time by impulse invariance (A_c = log(Phi)/dt, D_c = 0), put in real
  modal form; unstable modes reflected; C refitted to the IRF under C A^-1 B = 0 (the K(0) = 0
  repair). The feed-through the bilinear (Tustin) conversion of the same realisation would have,
  and K(0) before the repair, are reported for comparison with FDI.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.special import sici

from .fdi import r_squared
from .statespace import frequency_response

IRF_DECAY = 1e-3          # T_end: |K(t)| stays below this fraction of max |K| afterwards
MAX_HANKEL = 500          # Hankel matrix size m (2m - 1 Markov parameters)


def impulse_response(omega, B, t, tail: bool = True) -> np.ndarray:
    """K(t) from B(omega) (at rest; pass B - B_inf at forward speed). Units: B per second."""
    w = np.concatenate([[0.0], np.asarray(omega, float)])
    b = np.concatenate([[0.0], np.asarray(B, float)])
    t = np.atleast_1d(np.asarray(t, float))[:, None]
    h = np.diff(w)
    mid = 0.5 * (w[1:] + w[:-1])
    slope = np.diff(b) / h
    Om, B_end = w[-1], b[-1]
    # int_0^Om B cos(wt) dw = B(Om) sin(Om t)/t + sum slope_j (cos(w_j+1 t) - cos(w_j t))/t^2,
    # written with sinc so that t -> 0 is exact: (cos b t - cos a t)/t^2 = -2 sin(m t) sin(h t/2)/t^2
    sinc = lambda x: np.sinc(x / np.pi)  # noqa: E731 - sin(x)/x
    body = B_end * Om * sinc(Om * t[:, 0])
    step = max(1, int(2e6 // max(t.shape[0], 1)))       # bounded memory: segments in chunks
    for j in range(0, h.size, step):
        sl = slice(j, j + step)
        body = body - np.sum((slope[sl] * mid[sl] * h[sl])[None, :] * sinc(mid[None, sl] * t)
                             * sinc(0.5 * h[None, sl] * t), axis=1)
    out = body
    if tail:
        beta = B_end * Om ** 2
        tt = t[:, 0]
        si, _ = sici(Om * tt)
        out = out + beta * (np.cos(Om * tt) / Om - tt * (np.pi / 2 - si))
    return (2.0 / np.pi) * out


def k0plus_integral(omega, B) -> float:
    """(2/pi) int_0^inf B d omega with the omega^-2 tail: K(0+) from the data (P5)."""
    return float(impulse_response(omega, B, [0.0])[0])


@dataclass
class HankelResult:
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    order: int
    dt: float
    t_end: float
    omega_tail: float
    irf_r2: float
    K0_before_repair: float        # |K^(0)| / max |K^(i omega)| before the constrained refit of C
    K0_after_repair: float
    feedthrough_tustin: float      # D_c of the bilinear conversion of the same realisation
    n_reflected: int
    n_dropped: int
    converged: bool
    tried: list = field(default_factory=list)
    warnings: list = field(default_factory=list)

    def response(self, omega) -> np.ndarray:
        return siso_response(self.A, self.B, self.C, omega)


def siso_response(A, B, C, omega) -> np.ndarray:
    """C (i omega I - A)^-1 B for a SISO realisation (B: (n,), C: (n,))."""
    return frequency_response(A, np.asarray(B)[:, None], np.asarray(C)[None, :], omega)[:, 0, 0]


def time_grid(omega_hi: float, B_fun, t_cap: float = 2000.0) -> tuple[float, np.ndarray, np.ndarray, list]:
    """Delta t <= 2 pi / (20 omega_hi); T_end where |K| stays below 1e-3 max |K| (§7.1).

    K is evaluated block by block (bounded memory) until a whole block stays below the decay
    threshold, or up to ``t_cap`` seconds."""
    dt = 2 * np.pi / (20 * omega_hi)
    block = 1024
    ts, Ks, peak = [], [], 0.0
    start = 0
    while True:
        t = (start + np.arange(block)) * dt
        K = B_fun(t)
        ts.append(t)
        Ks.append(K)
        peak = max(peak, float(np.abs(K).max()))
        start += block
        if np.all(np.abs(K) <= IRF_DECAY * peak) or t[-1] >= t_cap:
            break
    t, K = np.concatenate(ts), np.concatenate(Ks)
    warnings = []
    above = np.flatnonzero(np.abs(K) > IRF_DECAY * peak)
    last = int(above[-1]) + 1 if above.size else t.size - 1
    if last >= t.size - 1:
        warnings.append(f"K(t) has not decayed to {IRF_DECAY:g} of its peak by t = {t[-1]:.4g} s")
    last = min(last, t.size - 1, 2 * MAX_HANKEL - 1)
    return dt, t[:last + 1], K[:last + 1], warnings


def _real_modal(mu: np.ndarray, residues: np.ndarray):
    """Real modal realisation of sum_m r_m/(s - mu_m) (complex pairs as 2x2 blocks)."""
    blocks_A, blocks_B, blocks_C = [], [], []
    used = np.zeros(mu.size, bool)
    for m in range(mu.size):
        if used[m]:
            continue
        used[m] = True
        if abs(mu[m].imag) <= 1e-12 * max(abs(mu[m]), 1e-300):
            blocks_A.append(np.array([[mu[m].real]]))
            blocks_B.append(np.array([1.0]))
            blocks_C.append(np.array([residues[m].real]))
            continue
        # its conjugate partner
        rest = np.flatnonzero(~used)
        j = rest[np.argmin(np.abs(mu[rest] - np.conj(mu[m])))] if rest.size else m
        used[j] = True
        lam, r = (mu[m], residues[m]) if mu[m].imag > 0 else (mu[j], residues[j])
        s, w = lam.real, lam.imag
        blocks_A.append(np.array([[s, w], [-w, s]]))
        blocks_B.append(np.array([1.0, 0.0]))
        blocks_C.append(np.array([2 * r.real, 2 * r.imag]))
    n = sum(b.shape[0] for b in blocks_A)
    A = np.zeros((n, n))
    o = 0
    for b in blocks_A:
        k = b.shape[0]
        A[o:o + k, o:o + k] = b
        o += k
    return A, np.concatenate(blocks_B) if blocks_B else np.zeros(0), \
        np.concatenate(blocks_C) if blocks_C else np.zeros(0)


def _state_impulse(A, B, t) -> np.ndarray:
    """e^{A t} B for the real modal form, shape (len(t), n)."""
    n = A.shape[0]
    X = np.zeros((t.size, n))
    k = 0
    while k < n:
        if k + 1 < n and A[k, k + 1] != 0:
            s, w = A[k, k], A[k, k + 1]
            e = np.exp(s * t)
            X[:, k], X[:, k + 1] = e * np.cos(w * t), -e * np.sin(w * t)
            k += 2
        else:
            X[:, k] = np.exp(A[k, k] * t) * B[k]
            k += 1
    return X


def _refit_C(A, B, t, K, enforce_zero: bool) -> np.ndarray:
    """C by least squares to the IRF samples, optionally under C A^-1 B = 0 (null-space form)."""
    X = _state_impulse(A, B, t)
    if not enforce_zero:
        return np.linalg.lstsq(X, K, rcond=None)[0]
    g = np.linalg.solve(A, B)
    # orthonormal basis of {c : g.c = 0}
    _, _, Vt = np.linalg.svd(g[None, :])
    N = Vt[1:].T
    z = np.linalg.lstsq(X @ N, K, rcond=None)[0]
    return N @ z


def _discrete(U, S, Vt, r):
    """Kung: (Phi, Gamma, C_d) of order r from the Hankel SVD."""
    sq = np.sqrt(S[:r])
    O = U[:, :r] * sq
    Ctrl = sq[:, None] * Vt[:r]
    Phi = np.linalg.lstsq(O[:-1], O[1:], rcond=None)[0]
    return Phi, Ctrl[:, 0], O[0]


def realise(omega, B, *, max_order: int = 20, min_order: int = 2, irf_r2: float = 0.99,
            omega_lo: float | None = None, tail: bool = True) -> HankelResult:
    """Hankel-SVD realisation of the kernel whose damping is B(omega) (B - B_inf at speed)."""
    omega = np.asarray(omega, float)
    B = np.asarray(B, float)
    omega_lo = omega_lo or float(omega.min())
    dt, t, K, warnings = time_grid(omega.max(), lambda tt: impulse_response(omega, B, tt, tail))
    n_markov = t.size - 1
    m = max(2, min(MAX_HANKEL, (n_markov + 1) // 2))
    h = dt * K[1:2 * m]
    if h.size < 2 * m - 1:
        h = np.concatenate([h, np.zeros(2 * m - 1 - h.size)])
    idx = np.arange(m)
    H = h[idx[:, None] + idx[None, :]]
    U, S, Vt = np.linalg.svd(H)
    grid = np.geomspace(omega_lo / 100, omega.max() * 100, 400)
    best, tried = None, []
    for r in range(min_order, min(max_order, m - 1) + 1):
        Phi, Gamma, Cd = _discrete(U, S, Vt, r)
        lam, W = np.linalg.eig(Phi)
        Winv_G = np.linalg.solve(W, Gamma)
        Cd_W = Cd @ W
        keep = ~((np.abs(lam.imag) <= 1e-12 * np.abs(lam)) & (lam.real <= 0))
        mu = np.log(lam[keep].astype(complex)) / dt
        n_reflected = int(np.sum(mu.real >= 0))
        mu = np.where(mu.real >= 0, -np.maximum(np.abs(mu.real), 1e-6 * np.abs(mu)) + 1j * mu.imag, mu)
        residues = Cd_W[keep] * Winv_G[keep] / (lam[keep] * dt)
        if mu.size == 0:
            continue
        A_c, B_c, C_c = _real_modal(mu, residues)
        if A_c.shape[0] == 0:
            continue
        Khat = siso_response(A_c, B_c, C_c, grid)
        scale = float(np.abs(Khat).max()) or 1.0
        K0_before = float(abs(C_c @ np.linalg.solve(A_c, B_c))) / scale
        C_c = _refit_C(A_c, B_c, t, K, enforce_zero=True)
        Kfit = _state_impulse(A_c, B_c, t) @ C_c
        r2 = r_squared(K, Kfit)
        Khat = siso_response(A_c, B_c, C_c, grid)
        K0_after = float(abs(C_c @ np.linalg.solve(A_c, B_c))) / (float(np.abs(Khat).max()) or 1.0)
        D_tustin = float(-(Cd @ np.linalg.solve(np.eye(r) + Phi, Gamma)))
        res = HankelResult(A_c, B_c, C_c, A_c.shape[0], dt, float(t[-1]), float(omega.max()), r2,
                           K0_before, K0_after, D_tustin, n_reflected, int((~keep).sum()), r2 >= irf_r2,
                           warnings=list(warnings))
        tried.append({"order": A_c.shape[0], "hankel_order": r, "irf_r2": r2})
        if best is None or r2 > best.irf_r2:
            best = res
        if r2 >= irf_r2:
            best = res
            break
    if best is None:
        raise FloatingPointError("the Hankel realisation produced no usable mode")
    best.tried = tried
    if not best.converged:
        best.warnings.append(f"no order up to {max_order} reached IRF R2 >= {irf_r2}")
    return best


def hankel_singular_values(omega, B, tail: bool = True) -> np.ndarray:
    """The normalised Hankel singular values sigma_r / sigma_1 (for order diagnostics)."""
    omega = np.asarray(omega, float)
    dt, t, K, _ = time_grid(omega.max(), lambda tt: impulse_response(omega, B, tt, tail))
    m = max(2, min(MAX_HANKEL, t.size // 2))
    h = dt * K[1:2 * m]
    idx = np.arange(m)
    S = np.linalg.svd(h[idx[:, None] + idx[None, :]], compute_uv=False)
    return S / S[0]


def passivity_margin(result: HankelResult, grid, b_scale: float) -> float:
    """min Re K^ over the grid / max B (negative: non-passive)."""
    return float(np.min(result.response(grid).real)) / b_scale

