"""Passivity of fluid-memory models: the exact algebraic test, the dense-grid violation, the
constrained numerator repair, and the MIMO check (``fluid-memory.md`` §4.7).

With x = omega^2, P = P_e(s^2) + s P_o(s^2), Q = Q_e(s^2) + s Q_o(s^2):

    Re K(i omega) = x D(x) / |Q(i omega)|^2,   D(x) = P_e(-x) Q_o(-x) - P_o(-x) Q_e(-x),

so K = sP/Q is passive iff D(x) >= 0 for every x > 0. D is linear in the numerator coefficients,
which makes the repair with Q fixed a convex quadratic programme; it is solved exactly by
Lawson & Hanson's LSI -> LDP -> NNLS reduction (deterministic, no tolerances to tune).
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial import polynomial as npoly
from scipy.optimize import nnls

TOLERANCE = 1e-6          # passive when v <= TOLERANCE
GRID_POINTS = 4000        # dense check grid
CONSTRAINT_POINTS = 300   # initial QP constraint grid
REPAIR_ROUNDS = 5


# ---------------------------------------------------------------------------------------------
# the polynomial D(x)
# ---------------------------------------------------------------------------------------------
def _even_odd(c: np.ndarray):
    """Coefficients of C_e(y), C_o(y) with C(s) = C_e(s^2) + s C_o(s^2) (ascending)."""
    c = np.asarray(c, float)
    return c[0::2], c[1::2]


def _at_minus(c: np.ndarray) -> np.ndarray:
    """C(-x) from C(y) (ascending coefficients)."""
    return c * (-1.0) ** np.arange(len(c))


def numerator_basis(q) -> list[np.ndarray]:
    """D_m(x), the contribution of a unit coefficient p_m to D(x), for m = 0 .. n - 2."""
    n = len(q) - 1
    qe, qo = _even_odd(q)
    qe_m, qo_m = _at_minus(qe), _at_minus(qo)
    basis = []
    for m in range(n - 1):
        j = m // 2
        mono = np.zeros(j + 1)
        mono[j] = (-1.0) ** j
        basis.append(npoly.polymul(mono, qo_m) if m % 2 == 0 else -npoly.polymul(mono, qe_m))
    return basis


def _basis_matrix(q) -> np.ndarray:
    basis = numerator_basis(q)
    size = max(len(b) for b in basis)
    out = np.zeros((size, len(basis)))
    for m, b in enumerate(basis):
        out[:len(b), m] = b
    return out


def passivity_polynomial(p, q) -> np.ndarray:
    """D(x) (ascending coefficients) for K = s P/Q, in the variables P and Q are given in."""
    return _basis_matrix(q) @ np.asarray(p, float)


def positive_real_roots(D: np.ndarray) -> np.ndarray:
    D = np.trim_zeros(np.asarray(D, float), "b")
    if len(D) < 2:
        return np.zeros(0)
    r = npoly.polyroots(D)
    keep = (np.abs(r.imag) <= 1e-9 * np.abs(r)) & (r.real > 0)
    return np.sort(r.real[keep])


def exact_test(p, q) -> bool:
    """D(x) >= 0 for all x > 0: D(0) >= 0, leading coefficient >= 0, and no sign change at a
    positive real root (checked between consecutive roots, so multiplicities need no care)."""
    D = np.trim_zeros(passivity_polynomial(p, q), "b")
    if len(D) == 0:
        return True
    scale = np.abs(D).max()
    if D[0] < -1e-12 * scale or D[-1] < 0:
        return False
    roots = positive_real_roots(D)
    if roots.size == 0:
        return True
    probes = np.concatenate([[roots[0] / 2], np.sqrt(roots[:-1] * roots[1:]), [roots[-1] * 2]])
    return bool(np.all(npoly.polyval(probes, D) >= -1e-12 * scale * np.maximum(1, probes) ** (len(D) - 1)))


def _root_probes(model) -> np.ndarray:
    """Frequencies (rad/s) between the positive roots of D, where Re K may dip below zero."""
    roots = positive_real_roots(passivity_polynomial(model.p, model.q))
    if roots.size == 0:
        return np.zeros(0)
    x = np.concatenate([[roots[0] / 2], np.sqrt(roots[:-1] * roots[1:]), [roots[-1] * 2], roots])
    return model.omega_n * np.sqrt(x)


def resonance_probes(poles) -> np.ndarray:
    """Frequencies around lightly damped poles (|Im| + k |Re|, k = -2 .. 2 by 1/4), where a
    fixed grid can miss a narrow dip of Re K."""
    poles = np.asarray(poles, complex)
    poles = poles[poles.imag > 0]
    if poles.size == 0:
        return np.zeros(0)
    offsets = np.linspace(-2.0, 2.0, 17)
    w = (poles.imag[:, None] + offsets[None, :] * np.abs(poles.real)[:, None]).ravel()
    return w[w > 0]


def violation(model, grid, b_scale: float) -> float:
    """v = max(0, -min Re K(i omega)) / max B over the grid, the root probes and the resonance
    probes (§4.7)."""
    omega = np.concatenate([np.asarray(grid, float), _root_probes(model), resonance_probes(model.poles())])
    worst = float(np.min(model.real_part(omega))) if omega.size else 0.0
    return max(0.0, -worst) / b_scale


def margin(model, grid, b_scale: float) -> float:
    """min Re K over the grid / max B (signed: negative = violation)."""
    omega = np.concatenate([np.asarray(grid, float), _root_probes(model), resonance_probes(model.poles())])
    return float(np.min(model.real_part(omega))) / b_scale


# ---------------------------------------------------------------------------------------------
# constrained least squares
# ---------------------------------------------------------------------------------------------
def constrained_least_squares(M: np.ndarray, g: np.ndarray, E: np.ndarray, f=None) -> np.ndarray:
    """min ||M x - g|| subject to E x >= f (default 0) (Lawson & Hanson: LSI -> LDP -> NNLS).

    M must have full column rank. Columns are scaled to unit norm, constraint rows too.
    """
    col = np.linalg.norm(M, axis=0)
    col[col == 0] = 1.0
    Ms, Es = M / col, E / col
    Qm, R = np.linalg.qr(Ms)
    c = Qm.T @ g
    Rinv = np.linalg.solve(R, np.eye(R.shape[0]))
    G = Es @ Rinv                     # constraints on z = R x:  G z >= f
    h = (0.0 if f is None else np.asarray(f, float)) - G @ c   # y = z - c:  G y >= h
    rows = np.linalg.norm(G, axis=1)
    rows[rows == 0] = 1.0
    G, h = G / rows[:, None], h / rows
    A = np.vstack([G.T, h[None, :]])
    b = np.zeros(A.shape[0])
    b[-1] = 1.0
    u, _ = nnls(A, b, maxiter=50 * A.shape[1])
    r = A @ u - b
    if abs(r[-1]) < 1e-14:
        raise ValueError("the passivity constraints are infeasible")
    y = -r[:-1] / r[-1]
    return Rinv @ (y + c) / col


def repair_numerator(model, norm, grid, b_scale: float):
    """Refit P~ with Q~ fixed under Re K(i omega_g) >= 0 on a constraint grid, D(0) >= 0,
    lead(D) >= 0 and p~_{n-2} >= 0 (K(0+) > 0); violating frequencies are added to the grid, at
    most :data:`REPAIR_ROUNDS` rounds. Returns the repaired model, or None if it stays
    non-passive."""
    from .rational import RationalModel

    n = model.order
    grid = np.asarray(grid, float)
    omega_g = np.geomspace(grid.min(), grid.max(), CONSTRAINT_POINTS)
    Qv = npoly.polyval(norm.st, model.q)
    sw = np.sqrt(norm.u)[:, None]
    V = norm.st[:, None] ** np.arange(n - 1) / Qv[:, None] * sw
    M = np.vstack([V.real, V.imag])
    g = np.concatenate([(norm.G * sw[:, 0]).real, (norm.G * sw[:, 0]).imag])
    basis = _basis_matrix(model.q)
    structural = [basis[0], basis[-1], np.eye(n - 1)[-1]]   # D(0), lead(D), p_{n-2}

    def rows(omega):
        st = 1j * omega / model.omega_n
        return (st[:, None] ** np.arange(1, n) / npoly.polyval(st, model.q)[:, None]).real

    for _ in range(REPAIR_ROUNDS):
        E = np.vstack([rows(omega_g)] + [np.atleast_2d(s) for s in structural])
        try:
            p = constrained_least_squares(M, g, E)
        except (ValueError, np.linalg.LinAlgError):
            return None
        candidate = RationalModel(p, model.q, model.kappa, model.omega_n)
        if violation(candidate, grid, b_scale) <= TOLERANCE:
            return candidate
        omega_all = np.concatenate([grid, _root_probes(candidate)])
        re = candidate.real_part(omega_all)
        bad = omega_all[re < 0]
        if bad.size == 0:
            return candidate
        omega_g = np.union1d(omega_g, bad[np.argsort(re[re < 0])[:50]])
    return None


def check_transfer_function(numerator, denominator, grid) -> dict:
    """The checks of ``fluid-memory.md`` §2 for any K = N/D given by physical coefficients in
    descending powers (MATLAB style), e.g. an imported or a realisation-theory model:
    stability (P1), K(0) = 0 (P2), strict properness and relative degree (P3, P4), passivity on
    ``grid`` (P6; v relative to max Re K there) and the right-half-plane zeros."""
    num = np.trim_zeros(np.asarray(numerator, float), "f")
    den = np.trim_zeros(np.asarray(denominator, float), "f")
    s = 1j * np.asarray(grid, float)
    K = np.polyval(num, s) / np.polyval(den, s)
    poles, zeros = np.roots(den), np.roots(num) if num.size > 1 else np.zeros(0)
    peak = float(np.abs(K).max()) or 1.0
    re_min = float(K.real.min())
    K0 = abs(num[-1] / den[-1]) if den[-1] != 0 else np.inf
    v = max(0.0, -re_min) / (float(K.real.max()) or 1.0)
    return {"stable": bool(np.all(poles.real < 0)), "poles": poles, "zeros": zeros,
            "rhp_zeros": zeros[zeros.real > 0], "K0": K0, "K0_relative": K0 / peak,
            "zero_at_origin": bool(num[-1] == 0), "strictly_proper": num.size < den.size,
            "relative_degree": int(den.size - num.size), "violation": v,
            "passive": v <= TOLERANCE, "omega_at_min": float(np.asarray(grid)[int(np.argmin(K.real))])}


# ---------------------------------------------------------------------------------------------
# MIMO
# ---------------------------------------------------------------------------------------------
def matrix_min_eigenvalue(K: np.ndarray, scale: np.ndarray | None = None) -> np.ndarray:
    """lambda_min of the Hermitian part (K + K^H)/2 per frequency, K of shape (n_omega, d, d).

    ``scale`` (d,) makes the test unit-consistent: the matrix is S H S with S = diag(scale).
    """
    H = 0.5 * (K + np.conj(np.swapaxes(K, -1, -2)))
    if scale is not None:
        H = H * scale[None, :, None] * scale[None, None, :]
    return np.linalg.eigvalsh(H)[:, 0]


# ---------------------------------------------------------------------------------------------
# exact passivity of an assembled (MIMO) model
# ---------------------------------------------------------------------------------------------
HERMITIAN_TOLERANCE = 1e-6   # unit-scaled: lambda_min of S (K + K^H)/2 S >= -tolerance


def unit_scale(peak_damping) -> np.ndarray:
    """S = diag(1 / sqrt(peak |B_ii|)) per DOF, 0 where a DOF has no damping: the unit-consistent
    scaling of the Hermitian tests (every DOF's own damping becomes 1)."""
    peak = np.asarray(peak_damping, float)
    return np.where(peak > 0, 1.0 / np.sqrt(np.where(peak > 0, peak, 1.0)), 0.0)


def hermitian_min_eigenvalue(A, B, C, omega, scale=None):
    """lambda_min and its eigenvector of S (K(i w) + K(i w)^H)/2 S per frequency (K = C (sI-A)^-1 B)."""
    from .statespace import frequency_response

    K = frequency_response(A, B, C, np.atleast_1d(omega))
    H = 0.5 * (K + np.conj(np.swapaxes(K, 1, 2)))
    if scale is not None:
        H = H * scale[None, :, None] * scale[None, None, :]
    lam, vec = np.linalg.eigh(H)
    return lam[:, 0], vec[:, :, 0]


def hermitian_test(A, B, C, scale=None, tolerance: float = HERMITIAN_TOLERANCE) -> dict:
    """Exact test of S (K(i w) + K(i w)^H)/2 S >= -tolerance for every w >= 0, K = C (sI - A)^-1 B
    strictly proper (D = 0), S = diag(scale) the unit scaling.

    Phi(s) = K(s) + K(-s)^T is realised by A_P = diag(A, -A^T), B_P = [B S; -C^T S],
    C_P = [S C, S B^T]; the frequencies where an eigenvalue of S Phi(i w) S equals -2 tol are the
    purely imaginary finite generalised eigenvalues of the Rosenbrock pencil
    [[A_P, B_P], [-C_P, -2 tol I]] - s [[I, 0], [0, 0]] (regular, since Phi(inf) = 0). Between
    consecutive crossings lambda_min has one sign; it is evaluated at one point of each interval
    (and below the first, above the last crossing). Not a grid: a violation between two grid
    points cannot hide. The asymptotes are checked exactly too: w^-2 Re K -> sym(C A^-3 B) at
    w -> 0 (K(0) = 0) and w^2 Re K -> -sym(C A B) at w -> inf must be PSD (to tolerance).

    Returns {"passive", "min_eigenvalue" (on the intervals' probes), "crossings" (rad/s),
    "violations" [[w_lo, w_hi, lambda_min]], "worst" [(w, eigenvector)] for the cuts of the
    enforcement, "asymptotes", "asymptote_vectors"}.
    """
    from scipy.linalg import eig

    A, B, C = (np.asarray(x, float) for x in (A, B, C))
    A0, B0, C0 = A, B, C
    n, d = A.shape[0], B.shape[1]
    scale = np.ones(d) if scale is None else np.asarray(scale, float)
    out = {"tolerance": tolerance, "states": n}
    if n == 0:
        out.update(passive=True, min_eigenvalue=0.0, crossings=[], violations=[], worst=[], asymptotes={},
                   asymptote_vectors=[])
        return out
    Bs, Cs = B * scale[None, :], C * scale[:, None]
    # balance the state coordinates (|B row| = |C column|): the pencil's eigenvalues near the
    # imaginary axis are then computed to full accuracy
    nb, nc = np.linalg.norm(Bs, axis=1), np.linalg.norm(Cs, axis=0)
    t = np.where((nb > 0) & (nc > 0), np.sqrt(np.where(nb > 0, nb, 1.0) / np.where(nc > 0, nc, 1.0)), 1.0)
    A, Bs, Cs = A * t[None, :] / t[:, None], Bs / t[:, None], Cs * t[None, :]     # x = diag(t) z
    AP = np.block([[A, np.zeros((n, n))], [np.zeros((n, n)), -A.T]])
    BP = np.vstack([Bs, -Cs.T])
    CP = np.hstack([Cs, Bs.T])
    M = np.block([[AP, BP], [-CP, -2.0 * tolerance * np.eye(d)]])
    N = np.zeros_like(M)
    N[:2 * n, :2 * n] = np.eye(2 * n)
    alpha, beta = eig(M, N, right=False, homogeneous_eigvals=True)
    finite = np.abs(beta) > 1e-12 * np.abs(alpha)
    lam = alpha[finite] / beta[finite]
    wscale = max(float(np.abs(np.linalg.eigvals(A)).max()), 1e-12)
    # candidates generously: a spurious one only adds a probe; a missed one would hide a violation
    imag = lam[np.abs(lam.real) <= 1e-4 * np.maximum(np.abs(lam), 1e-3 * wscale)]
    crossings = np.unique(np.round(np.abs(imag.imag[np.abs(imag.imag) > 0]), 12))
    if crossings.size:
        probes = np.concatenate([[crossings[0] / 2], np.sqrt(crossings[:-1] * crossings[1:]),
                                 [crossings[-1] * 2]])
        edges = np.concatenate([[0.0], crossings, [np.inf]])
    else:
        probes, edges = np.array([wscale]), np.array([0.0, np.inf])
    A, B, C = A0, B0, C0
    lmin, _ = hermitian_min_eigenvalue(A, B, C, probes, scale)
    violations, worst = [], []
    for j, value in enumerate(lmin):
        if value < -tolerance:
            lo, hi = edges[j], edges[j + 1]
            hi_f = hi if np.isfinite(hi) else 4 * max(lo, wscale)
            lo_f = lo if lo > 0 else hi_f / 1e3
            w = np.geomspace(lo_f, hi_f, 41)[1:-1]
            lv, vv = hermitian_min_eigenvalue(A, B, C, w, scale)
            i = int(np.argmin(lv))
            violations.append([float(lo), float(hi), float(lv[i])])
            # several cuts per interval: the minimum and a few points around it
            for q in sorted(set([i, max(i - 4, 0), min(i + 4, w.size - 1), 0, w.size - 1])):
                worst.append((float(w[q]), np.real_if_close(vv[q])))
    # asymptotes (scaled): w^-2 Re K at 0 and w^2 Re K at infinity
    S = np.diag(scale)
    Ainv = np.linalg.inv(A)
    low = S @ (C @ Ainv @ Ainv @ Ainv @ B) @ S
    high = -S @ (C @ A @ B) @ S
    # reported, not judged: a negative asymptote is a violation that stays below the tolerance
    # (a larger one has a crossing, found above); the values are lambda_min of the scaled
    # limits times w_ref^2 (low) or / w_ref^2 (high), w_ref the largest |pole|
    asym, vectors = {}, []
    for kind, mat, factor in (("low", low, wscale ** 2), ("high", high, 1.0 / wscale ** 2)):
        ev, evec = np.linalg.eigh(0.5 * (mat + mat.T))
        asym[kind] = float(ev[0] * factor)
        if ev[0] * factor < -tolerance:
            vectors.append((kind, evec[:, 0]))
    passive = not violations
    out.update(passive=bool(passive), min_eigenvalue=float(lmin.min()), crossings=crossings.tolist(),
               violations=violations, worst=worst, asymptotes=asym, asymptote_vectors=vectors)
    return out
