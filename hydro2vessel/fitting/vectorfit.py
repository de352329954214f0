"""Vector fitting with common poles (Gustavsen & Semlyen 1999; relaxed VF, Gustavsen 2006; fast VF
by one QR per entry, Deschrijver et al. 2008).

Every entry e of a matrix function f_e(s) (s = i omega) is modelled with the same poles a_p:

    f^_e(s) = sum_p x_{e,p} phi_p(s) + [s h_e] + [d_e] + [E_e / s]

with real unknowns: a real pole contributes phi = 1/(s - a); a complex pair (a, conj a)
contributes phi_1 = 1/(s - a) + 1/(s - conj a) and phi_2 = i/(s - a) - i/(s - conj a) (the real
and imaginary parts of the residue). The optional terms are the radiation impedance's
s A_inf, B_inf and E/s (fixed pole at the origin), switched on per entry. Linear equality
constraints on an entry's unknowns (K(0) = 0) are imposed by a null-space parametrisation.

Pole relocation solves, for the weighted samples of all entries at once,
f_e sigma - (f^_e)  = 0 with sigma(s) = sum_p c_p phi_p(s) + c_0 and the relaxation
Re sum_k sigma(s_k) = N; the entries' own unknowns are eliminated by one QR per entry, so the
common problem has only the P + 1 unknowns of sigma. The new poles are the zeros of sigma,
eig(A_sigma - b c^T / c_0); unstable ones are mirrored into the left half plane.

Pure numerics: arrays in, arrays out; no dataset.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

RELOCATIONS = 8
MAX_POLE_RATIO = 10.0


@dataclass(frozen=True)
class Terms:
    """Which extra terms an entry carries (besides the poles)."""

    s: bool = False        # s h (A_inf estimated)
    const: bool = False    # d (B_inf at forward speed)
    inverse: bool = False  # E / s (fixed pole at the origin: restoring at forward speed)
    zero_at_origin: bool = False   # constraint f^(0) = origin on the pole part (K(0) = 0 at rest)
    origin: float = 0.0            # the value of that constraint (-B_inf at speed: B(0) = 0)
    positive_tails: bool = False   # Re f^ >= 0 asymptotically at 0 and infinity (a diagonal at rest)

    @property
    def count(self) -> int:
        return int(self.s) + int(self.const) + int(self.inverse)


def initial_poles(lo: float, hi: float, n: int) -> np.ndarray:
    """n starting poles: complex pairs -b/100 + i b with b log-spaced over [lo, hi] (and one real
    pole at -sqrt(lo hi) when n is odd)."""
    pairs = n // 2
    b = np.geomspace(lo, hi, pairs) if pairs > 1 else np.array([np.sqrt(lo * hi)] * pairs)
    poles = []
    for v in b:
        poles += [complex(-v / 100, v), complex(-v / 100, -v)]
    if n % 2:
        poles.append(complex(-np.sqrt(lo * hi), 0.0))
    return np.array(poles)


def sort_poles(poles) -> np.ndarray:
    """Real poles and the upper members of complex pairs, each pair as (a, conj a), ordered by
    |a|; pairs are made exactly conjugate."""
    poles = np.asarray(poles, complex)
    scale = max(np.abs(poles).max(), 1e-300) if poles.size else 1.0
    real = np.sort(poles[np.abs(poles.imag) <= 1e-10 * scale].real)
    upper = poles[poles.imag > 1e-10 * scale]
    upper = upper[np.argsort(np.abs(upper))]
    out = [complex(r, 0.0) for r in real]
    for a in upper:
        out += [a, np.conj(a)]
    return np.array(out, complex)


def basis(s: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """phi_p(s) (N, P) in the real-coefficient form (poles as :func:`sort_poles` gives them)."""
    N, P = s.size, poles.size
    out = np.empty((N, P), complex)
    p = 0
    while p < P:
        a = poles[p]
        if a.imag == 0:
            out[:, p] = 1.0 / (s - a.real)
            p += 1
        else:
            u, v = 1.0 / (s - a), 1.0 / (s - np.conj(a))
            out[:, p] = u + v
            out[:, p + 1] = 1j * u - 1j * v
            p += 2
    return out


def extra_columns(s: np.ndarray, terms: Terms) -> np.ndarray:
    cols = []
    if terms.s:
        cols.append(s)
    if terms.const:
        cols.append(np.ones_like(s))
    if terms.inverse:
        cols.append(1.0 / s)
    return np.stack(cols, axis=1) if cols else np.zeros((s.size, 0), complex)


def relocate(s: np.ndarray, F: np.ndarray, W: np.ndarray, poles: np.ndarray, terms: list[Terms],
             iterations: int = RELOCATIONS, max_ratio: float = MAX_POLE_RATIO) -> np.ndarray:
    """Relocated common poles for samples F (N, m) at s (N,) with weights W (N, m). Poles beyond
    ``max_ratio`` times the highest sample frequency are dropped at the end: the data cannot
    place them (in the band they act like a constant), and they make the model stiff."""
    N, m = F.shape
    poles = sort_poles(poles)
    fitted = [e for e in range(m) if np.any(W[:, e] > 0)]
    # entries with the same extra terms share their columns: one stacked QR per kind
    kinds: dict = {}
    for e in fitted:
        kinds.setdefault((terms[e].s, terms[e].const, terms[e].inverse), []).append(e)
    FW = F * W
    for _ in range(iterations):
        P = poles.size
        Phi = basis(s, poles)
        sig_cols = np.hstack([Phi, np.ones((N, 1))])
        blocks: dict = {}
        for members in kinds.values():
            X = np.hstack([Phi, extra_columns(s, terms[members[0]])])
            blocks.update(zip(members, _sigma_rows(X, sig_cols, W[:, members], FW[:, members])))
        rows = [blocks[e] for e in fitted]
        if not rows:
            break
        # relaxation: Re sum_k sigma(s_k) = N, weighted like the rest
        sig_sum = np.concatenate([np.real(Phi.sum(axis=0)), [N]])
        weight = np.linalg.norm(np.vstack(rows)) / N
        Asys = np.vstack(rows + [weight * sig_sum[None, :]])
        b = np.zeros(Asys.shape[0])
        b[-1] = weight * N
        col = np.linalg.norm(Asys, axis=0)
        col[col == 0] = 1.0
        x, *_ = np.linalg.lstsq(Asys / col, b, rcond=None)
        x = x / col
        c, c0 = x[:P], x[P]
        if abs(c0) < 1e-8:
            c0 = 1e-8 if c0 >= 0 else -1e-8
        new = np.linalg.eigvals(_sigma_matrix(poles, c, c0))
        new = np.where(new.real > 0, -new.real + 1j * new.imag, new)
        poles = sort_poles(new)
    top = max_ratio * float(np.abs(s).max())
    kept = poles[np.abs(poles) <= top]
    return sort_poles(kept) if kept.size else poles


def _sigma_rows(X, sig_cols, W, FW) -> np.ndarray:
    """The sigma block R22 (m, P + 1, P + 1) of the QR factor of each entry's relaxed-VF matrix
    [w X, -(w f) [phi, 1]] (real rows; columns scaled to unit norm, unscaled after): with the
    entry's own unknowns eliminated, only these rows enter the pole problem (fast VF).
    X (N, k) the entry's own columns, W, FW (N, m) the weights and weighted samples."""
    own = X[None, :, :] * W.T[:, :, None]
    sig = -sig_cols[None, :, :] * FW.T[:, :, None]
    A = np.concatenate([own, sig], axis=2)
    A = np.concatenate([A.real, A.imag], axis=1)                  # (m, 2N, k + P + 1)
    scale = np.linalg.norm(A, axis=1)
    scale[scale == 0] = 1.0
    R = np.linalg.qr(A / scale[:, None, :], mode="r")
    k = X.shape[1]
    n_sigma = sig_cols.shape[1]
    return R[:, k:k + n_sigma, k:] * scale[:, None, k:]


def _sigma_matrix(poles, c, c0):
    """A - b c^T / c0 of sigma in real form (zeros of sigma = its eigenvalues)."""
    P = poles.size
    A = np.zeros((P, P))
    b = np.zeros(P)
    p = 0
    while p < P:
        a = poles[p]
        if a.imag == 0:
            A[p, p] = a.real
            b[p] = 1.0
            p += 1
        else:
            A[p:p + 2, p:p + 2] = [[a.real, a.imag], [-a.imag, a.real]]
            b[p], b[p + 1] = 2.0, 0.0
            p += 2
    return A - np.outer(b, c) / c0


@dataclass
class EntryFit:
    """One entry's unknowns: x (P) on the poles and the extra terms (h, d, E)."""

    x: np.ndarray
    h: float = 0.0
    d: float = 0.0
    E: float = 0.0


def constraint_row(poles: np.ndarray) -> np.ndarray:
    """g with g . x = f^(0) of the pole part (real: phi_p(0) is real in this basis)."""
    return np.real(basis(np.array([0.0 + 0.0j]), poles)[0])


def fit_residues(s, F, W, poles, terms: list[Terms], real_only=None) -> list[EntryFit]:
    """Weighted least squares for every entry's unknowns with the poles fixed. ``real_only``
    (N,) marks samples of which only the real part is a target (the damping tails outside the
    band)."""
    Phi = basis(s, poles)
    P = poles.size
    out = []
    wi = np.ones(s.size) if real_only is None else np.where(real_only, 0.0, 1.0)
    for e in range(F.shape[1]):
        t = terms[e]
        X = np.hstack([Phi, extra_columns(s, t)])
        w = W[:, e]
        Ar = np.vstack([(X * w[:, None]).real, (X * (w * wi)[:, None]).imag])
        br = np.concatenate([(F[:, e] * w).real, (F[:, e] * w * wi).imag])
        Nmat, x0 = None, 0.0
        if t.zero_at_origin:
            g = np.concatenate([constraint_row(poles), np.zeros(t.count)])
            # null space of g: an orthonormal basis (Householder-free: via SVD of the row)
            _, _, Vt = np.linalg.svd(g[None, :])
            Nmat = Vt[1:].T
            if t.origin:
                x0 = t.origin * g / float(g @ g)
                br = br - Ar @ x0
            Ar = Ar @ Nmat
        col = np.linalg.norm(Ar, axis=0)
        col[col == 0] = 1.0
        z, *_ = np.linalg.lstsq(Ar / col, br, rcond=None)
        z = z / col
        if t.positive_tails:
            E = np.hstack([tail_rows(poles), np.zeros((2, t.count))])
            E = E @ Nmat if Nmat is not None else E
            if np.any(E @ z < 0):
                from .passivity import constrained_least_squares

                try:
                    z = constrained_least_squares(Ar, br, E)
                except (ValueError, np.linalg.LinAlgError):
                    pass
        x = Nmat @ z + x0 if Nmat is not None else z
        out.append(_unpack(x, P, t))
    return out


def tail_rows(poles) -> np.ndarray:
    """Rows (2, P): lim_{w->0} Re f^(i w)/w^2 = sum r/a^3 and lim_{w->inf} w^2 Re f^(i w) =
    -sum r a, as linear functions of the real unknowns (K(0) = 0 assumed for the first)."""
    out = np.zeros((2, poles.size))
    p = 0
    while p < poles.size:
        a = poles[p]
        if a.imag == 0:
            out[:, p] = [1.0 / a.real ** 3, -a.real]
            p += 1
        else:
            for row, q in ((0, 1.0 / a ** 3), (1, -a)):
                out[row, p], out[row, p + 1] = 2 * q.real, -2 * q.imag
            p += 2
    return out


def _unpack(x, P, t: Terms) -> EntryFit:
    fit = EntryFit(np.asarray(x[:P], float))
    k = P
    if t.s:
        fit.h = float(x[k])
        k += 1
    if t.const:
        fit.d = float(x[k])
        k += 1
    if t.inverse:
        fit.E = float(x[k])
    return fit


def evaluate(s, poles, fits: list[EntryFit]) -> np.ndarray:
    """f^_e(s) (N, m), extra terms included."""
    Phi = basis(s, poles)
    X = np.stack([f.x for f in fits], axis=1) if fits else np.zeros((poles.size, 0))
    out = Phi @ X
    for e, f in enumerate(fits):
        out[:, e] += s * f.h + f.d + (f.E / s if f.E else 0.0)
    return out


def residues(poles, x) -> np.ndarray:
    """Complex residues r_p of the pole part for each pole in :func:`sort_poles` order, from the
    real unknowns x (..., P): real pole: r = x_p; pair: r = x_p + i x_{p+1} for a and its
    conjugate for conj a."""
    x = np.asarray(x, float)
    r = np.zeros(x.shape, complex)
    p = 0
    P = poles.size
    while p < P:
        if poles[p].imag == 0:
            r[..., p] = x[..., p]
            p += 1
        else:
            r[..., p] = x[..., p] + 1j * x[..., p + 1]
            r[..., p + 1] = x[..., p] - 1j * x[..., p + 1]
            p += 2
    return r


# ---------------------------------------------------------------------------------------------
# passive by construction: second-order sections with PSD residue matrices
# ---------------------------------------------------------------------------------------------
def sections(poles) -> list:
    """Second-order sections Q_p(s) = s^2 + b s + c (b > 0, c > 0) from the poles: each complex
    pair, and the real poles two by two (an odd one pairs with a pole at twice its value).
    Returns [(a1, a2)] pole pairs (a2 = conj a1 for complex ones)."""
    poles = sort_poles(poles)
    out, real = [], []
    p = 0
    while p < poles.size:
        if poles[p].imag == 0:
            real.append(poles[p].real)
            p += 1
        else:
            out.append((poles[p], poles[p + 1]))
            p += 2
    real = sorted(real)
    if len(real) % 2:
        real.append(2.0 * real[-1] if real else -1.0)
    for a1, a2 in zip(real[0::2], real[1::2]):
        if a1 == a2:
            a2 = 1.01 * a2
        out.append((complex(a1), complex(a2)))
    return out


def section_poles(secs) -> np.ndarray:
    return sort_poles(np.array([a for pair in secs for a in pair], complex))


def section_basis(s, secs) -> np.ndarray:
    """s / ((s - a1)(s - a2)) per section (N, n_sections): Re >= 0 for every real w."""
    return np.stack([s / ((s - a1) * (s - a2)) for a1, a2 in secs], axis=1)


def section_residues(secs, m) -> tuple[np.ndarray, np.ndarray]:
    """Poles (sort_poles order) and the real unknowns x (..., P) of sum_p m_p s/((s-a1)(s-a2))
    in the pole-residue basis of :func:`basis` (m: (..., n_sections))."""
    m = np.asarray(m, float)
    pole_list, res = [], []
    for q, (a1, a2) in enumerate(secs):
        pole_list += [a1, a2]
        res += [m[..., q] * a1 / (a1 - a2), m[..., q] * a2 / (a2 - a1)]
    poles = np.array(pole_list, complex)
    R = np.stack(res, axis=-1)
    order = _sort_index(poles)
    poles, R = poles[order], R[..., order]
    x = np.zeros(R.shape, float)
    p = 0
    while p < poles.size:
        if abs(poles[p].imag) <= 1e-10 * max(abs(poles[p]), 1e-300):
            x[..., p] = R[..., p].real
            p += 1
        else:
            x[..., p], x[..., p + 1] = R[..., p].real, R[..., p].imag
            p += 2
    return poles, x


def _sort_index(poles):
    """The permutation that :func:`sort_poles` applies (real first, pairs (a, conj a))."""
    scale = max(np.abs(poles).max(), 1e-300)
    idx = np.arange(poles.size)
    real = idx[np.abs(poles.imag) <= 1e-10 * scale]
    real = real[np.argsort(poles[real].real)]
    upper = idx[poles.imag > 1e-10 * scale]
    upper = upper[np.argsort(np.abs(poles[upper]))]
    out = list(real)
    for u in upper:
        lower = [j for j in idx if poles[j] == np.conj(poles[u]) and j not in out]
        out += [u, lower[0]]
    return np.array(out, int)
