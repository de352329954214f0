"""Retardation (memory) kernels K(t) for plots: from the damping data and from a state-space model.

``impulse_response_from_damping`` is the cosine transform of fluid-memory §7.1 (piecewise-linear
B with B(0) = 0, integrated exactly per segment, plus the closed-form w^-2 tail). It lives here
until :mod:`hydro2vessel.fitting` provides the same transform; then plots should use that one.
"""

from __future__ import annotations

import numpy as np
from scipy.special import sici


def _segment_moments(h: np.ndarray, t: np.ndarray):
    """Integrals over u in [0, h] of cos(ut), sin(ut), u cos(ut), u sin(ut), in forms that stay
    accurate for small x = h t. Shapes broadcast (t[:, None], h[None, :])."""
    x = h * t
    sinc = np.sinc(x / np.pi)                      # sin x / x
    half = 0.5 * np.sinc(x / (2 * np.pi)) ** 2     # (1 - cos x) / x^2
    small = np.abs(x) < 1e-2
    safe = np.where(small, 1.0, x)
    odd = np.where(small, x / 3 - x**3 / 30 + x**5 / 840, (np.sin(safe) - safe * np.cos(safe)) / safe**2)
    c0 = h * sinc
    s0 = h * x * half
    c1 = h**2 * (sinc - half)
    s1 = h**2 * odd
    return c0, s0, c1, s1


def cosine_transform_weights(omega, t, tail: bool = True) -> np.ndarray:
    """W (n_t, n_omega) with (2/pi) int_0^inf B(w) cos(wt) dw = W @ B for B piecewise linear on
    ``omega`` (rad/s, ascending, > 0), B(0) = 0 and, with ``tail``, B = B(w_N) w_N^2 / w^2 above
    the last frequency."""
    omega = np.asarray(omega, float)
    t = np.atleast_1d(np.asarray(t, float))
    nodes = np.concatenate([[0.0], omega])
    w0, h = nodes[:-1][None, :], np.diff(nodes)[None, :]
    tt = t[:, None]
    c0, s0, c1, s1 = _segment_moments(h, tt)
    cos, sin = np.cos(w0 * tt), np.sin(w0 * tt)
    first = cos * c1 - sin * s1       # int u cos(w t) du over the segment
    plain = cos * c0 - sin * s0       # int cos(w t) du over the segment
    W = np.zeros((t.size, nodes.size))
    W[:, :-1] += plain - first / h    # weight of the segment's left node
    W[:, 1:] += first / h             # weight of its right node
    if tail:
        Omega = omega[-1]
        si, _ = sici(Omega * t)
        W[:, -1] += Omega**2 * (np.cos(Omega * t) / Omega - t * (np.pi / 2 - si))
    return (2 / np.pi) * W[:, 1:]  # the node at w = 0 carries B(0) = 0


def impulse_response_from_damping(omega, damping, t, *, tail: bool = True) -> np.ndarray:
    """K(t) = (2/pi) int_0^inf B(w) cos(wt) dw (fluid-memory §7.1).

    omega: positive data frequencies (rad/s, ascending); damping: B along axis 0 (any trailing
    shape, SI damping units); t: times (s). Returns K with shape (t.size,) + damping.shape[1:], in
    damping units per second (N/m, N, N m for the translation, mixed and rotation blocks).
    """
    damping = np.asarray(damping, float)
    W = cosine_transform_weights(omega, t, tail)
    return (W @ damping.reshape(damping.shape[0], -1)).reshape((W.shape[0],) + damping.shape[1:])


def impulse_response_from_model(A, B, C, t) -> np.ndarray:
    """K(t) = C exp(A t) B of a state-space model (t in s): array (t.size, n_out, n_in)."""
    from scipy.linalg import expm

    A, B, C = (np.atleast_2d(np.asarray(x, float)) for x in (A, B, C))
    t = np.atleast_1d(np.asarray(t, float))
    if A.shape[0] == 0:
        return np.zeros((t.size, C.shape[0], B.shape[1]))
    lam, V = np.linalg.eig(A)
    if np.linalg.cond(V) < 1e8:
        left, right = C @ V, np.linalg.solve(V, B)
        return np.real(np.einsum("in,tn,nk->tik", left, np.exp(np.outer(t, lam)), right))
    return np.stack([C @ expm(A * ti) @ B for ti in t])
