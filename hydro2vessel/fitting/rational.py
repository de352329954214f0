"""The fluid-memory transfer function K(s) = s P(s) / Q(s), kept in normalised variables.

``fluid-memory.md`` §4.1–4.2: with s~ = s / omega_n and an amplitude scale kappa,

    K(s) = kappa * s~ * P~(s~) / Q~(s~),   Q~ monic of degree n,  deg P~ <= n - 2,

so K(0) = 0, K is strictly proper and has relative degree 1 for every coefficient value. All
arithmetic is done on the normalised coefficients (|s~| <= 1 over the fitted band); physical
coefficients, which spread over many decades at high order, are derived only for reports and
exports. Coefficient arrays are in *ascending* powers throughout (index m = power of s).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial as npoly


@dataclass(frozen=True)
class RationalModel:
    """K(s) = kappa (s/omega_n) P~(s/omega_n) / Q~(s/omega_n).

    p: P~ in ascending powers (length n - 1); q: Q~ in ascending powers (length n + 1, q[n] = 1);
    kappa: amplitude scale (units of K, i.e. of damping); omega_n: frequency scale, rad/s.
    """

    p: np.ndarray
    q: np.ndarray
    kappa: float
    omega_n: float

    @property
    def order(self) -> int:
        return len(self.q) - 1

    # -- evaluation ------------------------------------------------------------------------
    def normalised_ratio(self, s_tilde) -> np.ndarray:
        """P~(s~) / Q~(s~) (the fitted G = K / (kappa s~))."""
        return npoly.polyval(s_tilde, self.p) / npoly.polyval(s_tilde, self.q)

    def response(self, omega) -> np.ndarray:
        """K(i omega) for real omega (rad/s)."""
        st = 1j * np.asarray(omega, float) / self.omega_n
        return self.kappa * st * self.normalised_ratio(st)

    def real_part(self, omega) -> np.ndarray:
        return self.response(omega).real

    # -- physical quantities ---------------------------------------------------------------
    def numerator(self) -> np.ndarray:
        """N(s) = s P(s) in physical units, ascending powers (N[0] = 0 exactly), length n."""
        n = self.order
        m = np.arange(n - 1)
        phys = self.kappa * self.omega_n ** (n - 1 - m) * self.p
        return np.concatenate([[0.0], phys])

    def denominator(self) -> np.ndarray:
        """Q(s), monic, physical, ascending powers, length n + 1."""
        n = self.order
        m = np.arange(n + 1)
        return self.omega_n ** (n - m) * self.q

    def poles(self) -> np.ndarray:
        """Roots of Q (rad/s), sorted by frequency."""
        return sort_roots(self.omega_n * npoly.polyroots(self.q))

    def zeros(self) -> np.ndarray:
        """Finite zeros of K, the one at s = 0 included (rad/s)."""
        inner = self.omega_n * npoly.polyroots(self.p) if len(self.p) > 1 else np.zeros(0, complex)
        return sort_roots(np.concatenate([[0.0 + 0.0j], inner]))

    def K0plus(self) -> float:
        """K(t = 0+) = lim s K(s) = lead(N) / lead(D) (P4)."""
        return float(self.kappa * self.omega_n * self.p[-1])

    def A0_minus_Ainf(self) -> float:
        """dK/ds at s = 0 = P(0)/Q(0), the model's A(0) - A(inf) (P10)."""
        return float(self.kappa / self.omega_n * self.p[0] / self.q[0])

    def stable(self, margin: float = 1e-6) -> bool:
        """All poles with Re < -margin * omega_n (P1)."""
        return bool(np.all(npoly.polyroots(self.q).real < -margin)) if self.order else True

    def with_numerator(self, p) -> RationalModel:
        return RationalModel(np.asarray(p, float), self.q, self.kappa, self.omega_n)


def sort_roots(z) -> np.ndarray:
    """Roots ordered by modulus, then imaginary part (a stable order for reports and storage)."""
    z = np.asarray(z, complex)
    return z[np.lexsort((z.imag, np.abs(z)))]


def from_physical(numerator, denominator, omega_n: float | None = None,
                  kappa: float = 1.0) -> RationalModel:
    """A model from physical coefficients of K = N/D in *descending* powers (MATLAB style).

    N must have a zero constant term and degree deg D - 1 (the FDI structure); D is made monic.
    """
    num = np.trim_zeros(np.asarray(numerator, float), "f")[::-1]
    den = np.trim_zeros(np.asarray(denominator, float), "f")[::-1]
    den_lead = den[-1]
    num, den = num / den_lead, den / den_lead
    n = len(den) - 1
    if len(num) != n or num[0] != 0.0:
        raise ValueError("numerator must be s*P(s) with deg P = deg Q - 2")
    omega_n = float(omega_n or 1.0)
    q = den * omega_n ** -(n - np.arange(n + 1))
    p = num[1:] / (kappa * omega_n ** (n - 1 - np.arange(n - 1)))
    return RationalModel(p, q, float(kappa), omega_n)


def reflect_unstable(q, margin: float = 1e-6) -> tuple[np.ndarray, int]:
    """Mirror roots of Q~ with Re >= -margin into the left half plane (§4.6).

    Re lambda := -max(|Re lambda|, margin |lambda|, margin); Im kept, so conjugate pairs stay pairs.
    Returns the new monic Q~ (ascending) and the number of reflected roots.
    """
    roots = npoly.polyroots(np.asarray(q, float))
    bad = roots.real >= -margin
    if not bad.any():
        return np.asarray(q, float), 0
    re = -np.maximum(np.maximum(np.abs(roots.real), margin * np.abs(roots)), margin)
    roots = np.where(bad, re + 1j * roots.imag, roots)
    new = npoly.polyfromroots(roots).real
    return new / new[-1], int(bad.sum())
