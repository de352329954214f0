"""Transfer function <-> state space of a SISO model, in one coefficient order.

Polynomials are in **descending** powers of s, the order of ``scipy.signal`` (and MATLAB): a
transfer function is ``(numerator, denominator)`` with ``numpy.polyval`` evaluating either. The
realisation is scipy's (and MATLAB's ``tf2ss``) controllable canonical form: A's first row
``[-q_{n-1} ... -q_0]`` with ones on the sub-diagonal, ``B = e_1``, ``C`` the numerator padded to
n. The fit, the simulator and the exports all convert through :func:`tf2ss` and :func:`ss2tf`.

Where a stored format keeps ascending powers (the dataset's ``radiation_model_numerator`` /
``denominator``, fluid-memory §4.9), :func:`ascending` / :func:`descending` turn the order at
that boundary only.
"""

from __future__ import annotations

import numpy as np


def descending(coefficients) -> np.ndarray:
    """Ascending-power coefficients -> descending (the order of this module)."""
    return np.asarray(coefficients, float)[::-1].copy()


ascending = descending  # reversing is its own inverse: descending -> ascending


def tf2ss(numerator, denominator) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C, D) of a strictly proper K(s) = numerator / denominator (descending powers): the
    controllable canonical form of ``scipy.signal.tf2ss`` (tested equal to it), B (n, 1),
    C (1, n) ending with 0 when K(0) = 0, D = 0 (1, 1). Written out rather than called: scipy
    warns (``BadCoefficients``) on every strictly proper input, as it pads the numerator with a
    leading zero before normalising.

    Raises ValueError for a denominator of degree < 1 or a K that is not strictly proper (the
    fluid memory is: K(s) -> 0 as s -> infinity)."""
    den = np.trim_zeros(np.atleast_1d(np.asarray(denominator, float)), "f")
    num = np.trim_zeros(np.atleast_1d(np.asarray(numerator, float)), "f")
    if den.size < 2:
        raise ValueError("the denominator must have degree >= 1")
    if num.size >= den.size:
        raise ValueError("K(s) must be strictly proper (deg numerator < deg denominator)")
    n = den.size - 1
    den, num = den / den[0], num / den[0]
    A = np.zeros((n, n))
    A[0] = -den[1:]
    A[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    C = np.concatenate([np.zeros(n - num.size), num]).reshape(1, n)
    return A, B, C, np.zeros((1, 1))


def ss2tf(A, B, C, *, zero_tol: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(numerator, denominator) of C (sI - A)^-1 B (SISO, no feed-through): descending powers,
    denominator monic, numerator of degree < n (``scipy.signal.ss2tf`` without its s^n term).

    ``zero_tol``: when given, the constant numerator coefficient is set to exactly 0 where
    |K(0)| <= zero_tol times the peak |K(i w)| over the model's frequencies (the round-off of a
    model with its zero at s = 0, fluid-memory P2)."""
    from scipy.signal import ss2tf as scipy_ss2tf

    A = np.atleast_2d(np.asarray(A, float))
    n = A.shape[0]
    num, den = scipy_ss2tf(A, np.asarray(B, float).reshape(n, 1), np.asarray(C, float).reshape(1, n),
                           np.zeros((1, 1)))
    num = np.asarray(num[0, 1:], float) / den[0]     # strictly proper: the s^n term is 0
    den = np.asarray(den, float) / den[0]
    if zero_tol is not None and den[-1] != 0:
        scale = np.abs(np.linalg.eigvals(A))
        w = np.logspace(np.log10(max(scale.min(), 1e-6)) - 2, np.log10(max(scale.max(), 1e-6)) + 2, 200)
        peak = np.max(np.abs(np.polyval(num, 1j * w) / np.polyval(den, 1j * w)))
        if abs(num[-1] / den[-1]) <= zero_tol * peak:
            num = num.copy()
            num[-1] = 0.0
    return num, den
