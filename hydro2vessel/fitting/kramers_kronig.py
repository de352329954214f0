"""Kramers–Kronig (Ogilvie) relation between A(omega) and B(omega) (``fluid-memory.md`` §5.2, P11).

    A(omega) - A_inf = (2/pi) PV int_0^inf B(nu) / (nu^2 - omega^2) dnu

evaluated in closed form: B piecewise linear on the data nodes with B(0) = 0 prepended, and the
Greenhow tail B(nu) = B(Omega) Omega^2 / nu^2 beyond the last node Omega. On each segment the
integrand (alpha + gamma nu)/(nu^2 - omega^2) integrates to logarithms; where omega is a node
the log|nu - omega| parts of the two adjacent segments (or of the last segment and the tail)
cancel exactly because B is continuous, and are dropped on both sides.

:func:`kk_transform` is the numerical core; :func:`ainf_estimate` the per-coupling A(inf)
estimate; :func:`kramers_kronig` the dataset-level consistency number used by ``validate``.
"""

from __future__ import annotations

import numpy as np
import xarray as xr


def kk_transform(nu, B, omega) -> np.ndarray:
    """(2/pi) PV int_0^inf B(x)/(x^2 - omega^2) dx for piecewise-linear B on nodes ``nu``
    (ascending, > 0; B(0) = 0 is prepended) with the omega^-2 tail beyond nu[-1].

    ``omega`` must lie in (0, nu[-1]]. Returns an array shaped like omega (units of B times s,
    i.e. of added mass).
    """
    nu = np.concatenate([[0.0], np.asarray(nu, float)])
    B = np.concatenate([[0.0], np.asarray(B, float)])
    w = np.atleast_1d(np.asarray(omega, float))[:, None]
    if np.any(w <= 0) or np.any(w > nu[-1] * (1 + 1e-12)):
        raise ValueError("omega must lie in (0, highest data frequency]")
    a, b = nu[:-1][None, :], nu[1:][None, :]
    gamma = (B[1:] - B[:-1]) / (nu[1:] - nu[:-1])
    alpha = B[:-1] - gamma * nu[:-1]
    alpha, gamma = alpha[None, :], gamma[None, :]

    def f(x):
        # ln(|x - w| / (x + w)) = -2 atanh(min/max); at x == w only the finite part -ln(2w) is kept
        lo, hi = np.minimum(x, w), np.maximum(x, w)
        with np.errstate(divide="ignore"):
            val = -2.0 * np.arctanh(np.where(x == w, 0.0, lo / hi))
        return np.where(x == w, -np.log(2 * w), val)

    def g(x):
        # ln|x^2 - w^2|; at x == w only the finite part ln(2w) is kept
        with np.errstate(divide="ignore"):
            val = np.log(np.abs(x - w)) + np.log(x + w)
        return np.where(x == w, np.log(2 * w), val)

    segments = (alpha / (2 * w)) * (f(b) - f(a)) + 0.5 * gamma * (g(b) - g(a))
    total = segments.sum(axis=1)
    # tail: beta int_Omega^inf dx / (x^2 (x^2 - w^2)), beta = B(Omega) Omega^2
    Om, beta = nu[-1], B[-1] * nu[-1] ** 2
    w1 = w[:, 0]
    r = w1 / Om
    at_end = w1 == Om
    safe_r = np.where(at_end, 0.0, r)
    # (1/2w) ln((Om + w)/(Om - w)) = atanh(w/Om)/w; at w == Om the ln|Om - w| part is dropped
    log_part = np.where(at_end, np.log(2 * Om) / (2 * w1), np.arctanh(safe_r) / w1)
    tail_direct = beta / w1 ** 2 * (log_part - 1.0 / Om)
    series = beta / Om ** 3 * (1 / 3 + r ** 2 / 5 + r ** 4 / 7 + r ** 6 / 9 + r ** 8 / 11)
    tail = np.where(r < 1e-2, series, tail_direct)
    return (2.0 / np.pi) * (total + tail)


def ainf_series(omega, A, B) -> np.ndarray:
    """A(inf) estimates A(omega_k) - KK[B](omega_k) at every data frequency."""
    return np.asarray(A, float) - kk_transform(omega, B, omega)


def interior(omega) -> np.ndarray:
    """Mask of the interior of the band: the first and last 10 % of the band dropped."""
    omega = np.asarray(omega, float)
    lo, hi = omega.min(), omega.max()
    span = hi - lo
    return (omega >= lo + 0.1 * span) & (omega <= hi - 0.1 * span)


def ainf_estimate(omega, A, B) -> dict:
    """The KK estimate of A(inf): median over the band interior, with its spread."""
    est = ainf_series(omega, A, B)
    inner = interior(omega)
    if inner.sum() < 3:
        inner = np.ones_like(inner)
    med = float(np.median(est[inner]))
    spread = float(np.std(est[inner]))
    return {"ainf": med, "spread": spread,
            "relative_spread": spread / abs(med) if med != 0 else np.inf}


def consistency(omega, A, B, ainf=None) -> float:
    """rms(A - A_inf - KK[B]) / rms(A - A_inf) over the band without its two first and two last
    points (where the B(0) = 0 node and the tail assumption dominate): 0 for consistent data,
    0.5 if B were half what A implies.

    A_inf is the given value (computed by the source) or, when None or NaN, the KK median —
    then the number measures how far A and B are from *some* consistent A_inf.
    """
    A = np.asarray(A, float)
    est = ainf_series(omega, A, B)
    ref = ainf_estimate(omega, A, B)["ainf"] if ainf is None or not np.isfinite(ainf) else float(ainf)
    sl = slice(2, -2) if A.size > 8 else slice(None)
    scale = float(np.sqrt(np.mean((A[sl] - ref) ** 2)))
    if scale == 0:
        return 0.0
    return float(np.sqrt(np.mean((est[sl] - ref) ** 2)) / scale)


def kramers_kronig(ds: xr.Dataset, speed_index: int | None = None) -> xr.Dataset:
    """The A–B consistency of every coupling with data, as a number (0 = consistent).

    Returns a dataset over (forward_speed, coupling) with ``kk_relative_error`` (see
    :func:`consistency`), ``kk_added_mass_infinite_frequency`` (the KK estimate of A(inf)) and
    ``kk_relative_spread``. Couplings whose data are missing or identically zero are NaN.
    At forward speed B - B(inf) is transformed.
    """
    from .prepare import coupling_labels, speed_data

    speeds = range(ds.sizes["forward_speed"]) if speed_index is None else [speed_index]
    labels, pairs = coupling_labels(ds)
    err = np.full((len(speeds), len(pairs)), np.nan)
    est = np.full_like(err, np.nan)
    spread = np.full_like(err, np.nan)
    for row, s in enumerate(speeds):
        data = speed_data(ds, s)
        for col, (i, k) in enumerate(pairs):
            A, B = data.A[:, i, k], data.B[:, i, k] - np.nan_to_num(data.binf[i, k])
            ok = np.isfinite(A) & np.isfinite(B)
            if ok.sum() < 4 or not np.any(B[ok] != 0):
                continue
            w = data.omega[ok]
            e = ainf_estimate(w, A[ok], B[ok])
            est[row, col], spread[row, col] = e["ainf"], e["relative_spread"]
            err[row, col] = consistency(w, A[ok], B[ok], data.ainf[i, k])
    speed_values = ds["forward_speed"].values[list(speeds)]
    coords = {"forward_speed": speed_values, "coupling": np.asarray(labels, dtype=object)}
    dims = ("forward_speed", "coupling")
    return xr.Dataset({
        "kk_relative_error": (dims, err, {"long_name": "rms(A - A_inf - KK[B]) / rms(A - A_inf)",
                                          "units": "1"}),
        "kk_added_mass_infinite_frequency": (dims, est, {"long_name": "Kramers-Kronig estimate of A(inf)",
                                                          "units": "SI (see units_by_block)"}),
        "kk_relative_spread": (dims, spread, {"long_name": "std/|median| of the per-frequency A(inf) "
                                                            "estimates", "units": "1"}),
    }, coords=coords)
