"""Wild points, irregular frequencies and the automatic frequency band (``fluid-memory.md`` §3.3–3.4).

Every point of A and of B of each coupling is predicted from its neighbours by a leave-one-out
local quadratic in omega (w = 3 points each side, shrunk at the ends). A point is flagged when its
residual exceeds tau_rob robust standard deviations (1.4826 MAD), tau_abs of the series' scale
(max |x|) and tau_loc of the local scale (max |x| of the neighbours it was predicted from). The
third condition is hydro2vessel's addition to §3.4: on real BEM data with geometric frequency
spacing (the MSS tanker) the first two alone flag the ordinary curvature of every resonance peak,
while wild points and irregular-frequency glitches are large *relative to their surroundings*.
A is passed as A - A_ref (A_ref = A(inf), or the value at the top of the band), so that the same
relative measures apply to both series. A frequency flagged in two diagonal couplings (itself or a neighbour), or in the A and the
B of one diagonal coupling, is *irregular* and removed from every coupling; other flags are removed only
from their coupling. Negative diagonal damping is removed, never clipped.

Two refinements of §3.4 make the detector usable on coarse, non-uniform grids (strip theory):
the residual is divided by its noise gain (end points are predicted by extrapolation and
scatter 3-5 times more), and a flag counts only if it stands out from its neighbours (ISOLATION
times their strength: a wild point spoils its neighbours' predictions a little, while a stretch
the local quadratic cannot follow flags several points alike); the detection is repeated on the
cleaned data until nothing new is flagged (at most MAX_PASSES passes; §3.4 says one repetition).
The erratic top end is recognised by flags of at least TAIL_STRENGTH in the diagonal entries.
The first and last points, predicted by extrapolation, are not judged, except a lonely one
(separated from the grid by more than END_GAP_FACTOR median spacings, e.g. a single very low
frequency of a strip-theory run): it is flagged on the ordinary thresholds (it has no neighbours
on one side to stand out from) and removed when two diagonal entries agree.

Data that turn erratic at the top of the band (too coarse a mesh for the short waves) are cut
off rather than thinned: when the flags form a dense cluster ending at the highest frequency,
the band's upper limit is lowered to the last point before it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

TAU_ROB = 6.0
TAU_ABS = 0.01
TAU_LOC = 0.1
TAU_NEG = 1e-3
HALF_WINDOW = 3
MAX_REMOVED_FRACTION = 0.10
TAIL_MIN_FLAGGED = 3
TAIL_MIN_FRACTION = 1.0 / 3.0
TAIL_MAX_GAP = 3
MAX_PASSES = 5
ISOLATION = 1.5
TAIL_STRENGTH = 3.0
END_GAP_FACTOR = 5.0


def loo_weights(omega: np.ndarray, half_window: int = HALF_WINDOW) -> np.ndarray:
    """W with (W x)_k = the local-quadratic prediction of x_k from its neighbours (not x_k)."""
    omega = np.asarray(omega, float)
    n = omega.size
    W = np.zeros((n, n))
    for k in range(n):
        lo, hi = max(0, k - half_window), min(n, k + half_window + 1)
        idx = [j for j in range(lo, hi) if j != k]
        if len(idx) < 3:
            continue
        h = (omega[idx[-1]] - omega[idx[0]]) or 1.0
        x = (omega[idx] - omega[k]) / h
        V = np.vander(x, 3, increasing=True)
        # prediction at x = 0 is the constant term: first row of pinv(V)
        W[k, idx] = np.linalg.pinv(V)[0]
    return W


def noise_gain(W: np.ndarray) -> np.ndarray:
    """How much more the LOO residual of each point scatters than an interior point's:
    sqrt((1 + |W_k|^2) / (1 + median |W_k|^2)). End points, predicted by extrapolation, have a
    gain of 3-5; their thresholds are raised by it."""
    norm2 = np.sum(W ** 2, axis=1)
    has = np.abs(W).sum(axis=1) > 0
    med = float(np.median(norm2[has])) if has.any() else 0.0
    return np.sqrt((1 + norm2) / (1 + med))


def flag_strength(x: np.ndarray, W: np.ndarray, reference: np.ndarray | None = None,
                  tau_rob=TAU_ROB, tau_abs=TAU_ABS, tau_loc=TAU_LOC) -> np.ndarray:
    """How far each point's leave-one-out residual exceeds the weakest of the three thresholds
    (robust, absolute, local; see the module docstring): > 1 means flagged. ``reference`` is the
    magnitude the local test compares with (default |x|). Points with a zero row of W get 0."""
    has = np.abs(W).sum(axis=1) > 0
    out = np.zeros(x.size)
    scale = float(np.abs(x[has]).max()) if has.any() else 0.0
    if has.sum() < 3 or scale <= 0:
        return out
    z = (x - W @ x) / noise_gain(W)
    med = np.median(z[has])
    sigma = 1.4826 * np.median(np.abs(z[has] - med))
    ref = np.abs(x) if reference is None else np.asarray(reference, float)
    local = np.max(np.where(np.abs(W) > 0, ref[None, :], 0.0), axis=1)
    tiny = 1e-300
    ratio = np.minimum(np.minimum(np.abs(z) / max(tau_rob * sigma, tiny), np.abs(z) / (tau_abs * scale)),
                       np.abs(z) / np.maximum(tau_loc * local, tiny))
    return np.where(has, ratio, 0.0)


def flag_series(x: np.ndarray, W: np.ndarray, reference: np.ndarray | None = None, **taus) -> np.ndarray:
    """Points flagged by :func:`flag_strength` (all of them, before the local-maximum rule)."""
    return flag_strength(x, W, reference, **taus) > 1.0


def isolated(strength: np.ndarray, half_window: int = HALF_WINDOW, factor: float = ISOLATION) -> np.ndarray:
    """Flagged points whose strength is at least ``factor`` times that of every other point in
    +-half_window: a wild point stands out from its neighbours, whose own (spoilt) residuals are
    a fraction of its own; a stretch the local quadratic cannot follow (a hump between sparse
    frequencies) gives similar strengths and is no wild point."""
    flagged = strength > 1.0
    out = np.zeros_like(flagged)
    for k in np.flatnonzero(flagged):
        lo, hi = max(0, k - half_window), min(strength.size, k + half_window + 1)
        others = np.concatenate([strength[lo:k], strength[k + 1:hi]])
        out[k] = others.size == 0 or strength[k] >= factor * others.max()
    return out


@dataclass
class Cleaning:
    """Which points each coupling keeps, and why the others went."""

    omega: np.ndarray                 # the band's frequencies (after truncation)
    keep: np.ndarray                  # (n_series, n_omega) bool
    removed: list = field(default_factory=list)   # {"omega", "coupling", "reason"}
    band_note: str | None = None
    warnings: list = field(default_factory=list)


def _near(mask: np.ndarray) -> np.ndarray:
    """mask | shifted by one either way (along the last axis)."""
    out = mask.copy()
    out[..., 1:] |= mask[..., :-1]
    out[..., :-1] |= mask[..., 1:]
    return out


def _erratic_tail(bad: np.ndarray, max_gap: int = TAIL_MAX_GAP) -> int:
    """Index where an erratic tail of the band starts (len(bad) if none): walking down from the
    top, the flagged points reached without crossing ``max_gap`` consecutive clean points, if
    there are at least TAIL_MIN_FLAGGED of them and they are a third of the tail or more."""
    n = bad.size
    start, gap = n, 0
    for k in range(n - 1, -1, -1):
        if bad[k]:
            start, gap = k, 0
        else:
            gap += 1
            if gap >= max_gap:
                break
    tail = bad[start:]
    if start < n and tail.sum() >= TAIL_MIN_FLAGGED and tail.mean() >= TAIL_MIN_FRACTION and start >= n // 4:
        return start
    return n


class _WeightCache:
    def __init__(self, omega):
        self.omega = omega
        self.cache = {}

    def get(self, keep: np.ndarray) -> np.ndarray:
        key = keep.tobytes()
        if key not in self.cache:
            idx = np.flatnonzero(keep)
            W = np.zeros((keep.size, keep.size))
            W[np.ix_(idx, idx)] = loo_weights(self.omega[idx])
            self.cache[key] = W
        return self.cache[key]


def _one_pass(omega, A, B, diagonal, keep, cache, ref_A, ref_B, local_max: bool = True):
    """Flags of one detection pass on the kept points: (flag_A, flag_B, negative)."""
    n_series = A.shape[0]
    fa = np.zeros_like(keep)
    fb = np.zeros_like(keep)
    neg = np.zeros_like(keep)
    for c in range(n_series):
        m = keep[c]
        if m.sum() < 4:
            continue
        W = cache.get(m)
        ends = _lonely_ends(omega, m) if local_max else np.zeros_like(m)

        idx = np.flatnonzero(m)
        interior = m.copy()
        interior[[idx[0], idx[-1]]] = False

        def pick(st):
            if not local_max:
                return st >= TAIL_STRENGTH
            # end points are predicted by extrapolation, too weak a basis for a verdict, except a
            # lonely one, which has no neighbours on one side to stand out from
            return (isolated(st) & interior) | (ends & (st > 1.0))
        a, b = np.where(m, A[c], 0.0), np.where(m, B[c], 0.0)
        fa[c] = pick(flag_strength(a, W, None if ref_A is None else ref_A[c])) & m
        fb[c] = pick(flag_strength(b, W, None if ref_B is None else ref_B[c])) & m
        if diagonal[c]:
            neg[c] = m & (B[c] < -TAU_NEG * max(B[c][m].max(), 0.0))
    return fa, fb, neg


def _lonely_ends(omega: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """The first/last kept frequency when it is separated from the next one by more than
    END_GAP_FACTOR times the median spacing (in log omega): e.g. a strip-theory run with one
    very low frequency below an otherwise dense grid."""
    out = np.zeros_like(keep)
    idx = np.flatnonzero(keep)
    if idx.size < 6:
        return out
    steps = np.diff(np.log(omega[idx]))
    med = float(np.median(steps))
    if med <= 0:
        return out
    if steps[0] > END_GAP_FACTOR * med:
        out[idx[0]] = True
    if steps[-1] > END_GAP_FACTOR * med:
        out[idx[-1]] = True
    return out


def _irregular(fa, fb, diagonal):
    """Frequencies confirmed as irregular (§3.4 item 4), as a bool array over omega."""
    any_flag = (fa | fb).any(axis=0)
    diag_hits = _near(fa[diagonal] | fb[diagonal]).sum(axis=0) if diagonal.any() else 0
    # A and B together: in a *diagonal* coupling (an off-diagonal term's A and B can share a
    # genuine local feature, e.g. a sign change, which is no evidence of an irregular frequency)
    both = (_near(fa[diagonal]) & _near(fb[diagonal])).any(axis=0) if diagonal.any() else False
    return any_flag & ((diag_hits >= 2) | both)


def clean(omega, A, B, diagonal, labels, *, reference_A=None, reference_B=None, exclude=None,
          detect: bool = True) -> Cleaning:
    """Band truncation, irregular frequencies and wild points for the couplings to fit.

    omega (n,) the band; A - A_ref and B, shaped (n_series, n), per coupling; diagonal (n_series,) bool; labels the
    coupling names for the report; ``reference_A``, ``reference_B`` (same shape) the magnitudes
    the local test compares with: |X_ii| for a diagonal entry, sqrt(|X_ii X_kk|) for an
    off-diagonal one (a wild point matters relative to the diagonal terms, and an off-diagonal
    term's own sign changes are no wild points); default |A|, |B|. ``exclude`` user-given frequencies (rad/s) that override
    detection (nothing else is removed then).
    """
    omega = np.asarray(omega, float)
    A, B = np.asarray(A, float), np.asarray(B, float)
    diagonal = np.asarray(diagonal, bool)
    finite = np.isfinite(A) & np.isfinite(B)
    removed: list = []
    warnings: list = []
    if exclude is not None:
        drop = np.zeros(omega.size, bool)
        for w in np.atleast_1d(np.asarray(exclude, float)):
            drop |= np.isclose(omega, w, rtol=1e-6, atol=0)
        for w in omega[drop]:
            removed.append({"omega": float(w), "coupling": "all", "reason": "excluded by the user"})
        return Cleaning(omega, finite & ~drop[None, :], removed, None, warnings)
    if not detect or A.shape[0] == 0:
        return Cleaning(omega, finite, removed, None, warnings)

    cache = _WeightCache(omega)
    # pass 0 on the whole band: is the top of the band erratic?
    ref_A, ref_B = reference_A, reference_B
    fa, fb, neg = _one_pass(omega, A, B, diagonal, finite, cache, ref_A, ref_B, local_max=False)
    bad = (fa | fb)[diagonal].any(axis=0) | neg.any(axis=0)
    note = None
    n = omega.size
    cut = _erratic_tail(bad)
    if cut < n:
        note = (f"upper limit lowered from {omega[-1]:.4g} to {omega[cut - 1]:.4g} rad/s: the data are "
                f"erratic above it ({int(bad[cut:].sum())} of {n - cut} points flagged)")
        omega, A, B, finite = omega[:cut], A[:, :cut], B[:, :cut], finite[:, :cut]
        ref_A = None if ref_A is None else np.asarray(ref_A)[:, :cut]
        ref_B = None if ref_B is None else np.asarray(ref_B)[:, :cut]
        cache = _WeightCache(omega)

    keep = finite.copy()
    for _ in range(MAX_PASSES):
        fa, fb, neg = _one_pass(omega, A, B, diagonal, keep, cache, ref_A, ref_B)
        if not (fa | fb | neg).any():
            break
        irregular = _irregular(fa, fb, diagonal)
        lonely = _lonely_ends(omega, keep.any(axis=0))
        if (irregular & lonely).any():
            # a lonely end point spoils its neighbours' predictions: remove it alone, then look again
            irregular &= lonely
            fa[:], fb[:], neg[:] = False, False, False
        for k in np.flatnonzero(irregular & keep.any(axis=0)):
            reason = ("lonely end point, inconsistent with the rest of the data" if lonely[k]
                      else "irregular frequency")
            removed.append({"omega": float(omega[k]), "coupling": "all", "reason": reason})
        keep &= ~irregular[None, :]
        for c in range(A.shape[0]):
            for k in np.flatnonzero(keep[c] & (fa[c] | fb[c] | neg[c])):
                what = "negative damping" if neg[c, k] else ("wild point in A and B" if fa[c, k] and fb[c, k]
                                                               else "wild point in A" if fa[c, k] else "wild point in B")
                removed.append({"omega": float(omega[k]), "coupling": labels[c], "reason": what})
            keep[c] &= ~(fa[c] | fb[c] | neg[c])
    for c in range(A.shape[0]):
        lost = finite[c].sum() - keep[c].sum()
        if finite[c].sum() and lost > MAX_REMOVED_FRACTION * finite[c].sum():
            warnings.append(f"{labels[c]}: {lost} of {finite[c].sum()} points flagged as wild or irregular "
                            f"(more than {MAX_REMOVED_FRACTION:.0%}): the data look unsuitable; check them "
                            "or give the band or the excluded frequencies yourself")
    return Cleaning(omega, keep, removed, note, warnings)
