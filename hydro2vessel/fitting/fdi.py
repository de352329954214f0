"""SISO frequency-domain identification of one fluid-memory kernel (Perez & Fossen).

``fluid-memory.md`` §4: K(i omega) = B(omega) - B_inf + i omega (A(omega) - A_inf) is fitted by
K^(s) = s P(s)/Q(s) (:class:`~.rational.RationalModel`) in normalised variables, by
Sanathanan–Koerner iterations of Levy's linearised least squares solved with an orthogonal
solver (never the normal equations), then stabilised by reflection with a numerator refit
(§4.6), checked and if need be repaired for passivity (§4.7, diagonal entries), and the order is
chosen automatically on R^2 of A and B (§4.8).

Data in, model out; no dataset, no I/O. Units: omega in rad/s, A in the units of added mass,
B and K in the units of damping.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from numpy.polynomial import polynomial as npoly

from . import passivity
from .rational import RationalModel, reflect_unstable

STABILITY_MARGIN = 1e-6       # eps_s, in normalised units (§4.6)
EXTRA_ORDERS = 3              # orders tried beyond the first one rejected by `accept` only
# Poles far above the fitted band are artefacts (a near feed-through): they make the model stiff
# (an RK4 step of 3e-6 s for a 7.7e5 rad/s pole seen on the tanker's roll-yaw entry) and say
# nothing the data support. Such a candidate is rejected like an unstable one.
MAX_POLE_RATIO = 10.0         # largest |pole| / highest band frequency accepted
WILD_MARGIN = 0.5             # a pairwise margin below -0.5 (unit-scaled) marks a wild model
SK_ITERATIONS = 20
SK_TOL = 1e-10


# ---------------------------------------------------------------------------------------------
# data in normalised form
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class KernelData:
    """Samples of one coupling on the fitted band.

    omega (rad/s, ascending, positive), A and B the data, ainf the A(inf) used, binf the
    B(inf) subtracted (forward speed; 0 at rest), u the user weights (default 1).
    """

    omega: np.ndarray
    A: np.ndarray
    B: np.ndarray
    ainf: float
    binf: float = 0.0
    u: np.ndarray | None = None

    @property
    def K(self) -> np.ndarray:
        return (self.B - self.binf) + 1j * self.omega * (self.A - self.ainf)

    def with_ainf(self, ainf: float) -> KernelData:
        return KernelData(self.omega, self.A, self.B, float(ainf), self.binf, self.u)


@dataclass(frozen=True)
class Normalised:
    """s~_k = i omega_k / omega_n and G_k = K_k / (kappa s~_k) (§4.2)."""

    st: np.ndarray
    G: np.ndarray
    u: np.ndarray
    kappa: float
    omega_n: float


def normalise(data: KernelData, cost_space: str = "F", kappa: float | None = None,
              omega_n: float | None = None) -> Normalised:
    omega_n = float(omega_n or data.omega.max())
    K = data.K
    kappa = float(kappa or np.abs(K).max() or 1.0)
    st = 1j * data.omega / omega_n
    u = np.ones_like(data.omega) if data.u is None else np.asarray(data.u, float)
    if cost_space == "K":
        u = u * (data.omega / omega_n) ** 2
    elif cost_space != "F":
        raise ValueError(f"cost_space must be 'F' or 'K', not {cost_space!r}")
    return Normalised(st, K / (kappa * st), u, kappa, omega_n)


# ---------------------------------------------------------------------------------------------
# linear least squares (Levy) and Sanathanan–Koerner
# ---------------------------------------------------------------------------------------------
def _solve_real(M: np.ndarray, rhs: np.ndarray):
    """Least squares on stacked real/imaginary rows, unit-norm columns, SVD solver (§4.3).

    Returns (solution, numerically full rank)."""
    Mr = np.vstack([M.real, M.imag])
    r = np.concatenate([rhs.real, rhs.imag])
    scale = np.linalg.norm(Mr, axis=0)
    scale[scale == 0] = 1.0
    theta, _, rank, _ = np.linalg.lstsq(Mr / scale, r, rcond=None)
    return theta / scale, rank == Mr.shape[1]


def levy(norm: Normalised, n: int, weights: np.ndarray, numerator_degree: int | None = None,
         powers: np.ndarray | None = None):
    """One weighted Levy solve: Q~ monic of degree n, numerator of degree ``numerator_degree``
    (default n - 2). Returns (q ascending incl. the leading 1, p ascending, full_rank)."""
    nd = n - 2 if numerator_degree is None else numerator_degree
    V = powers if powers is not None else norm.st[:, None] ** np.arange(n + 1)
    sw = np.sqrt(weights)[:, None]
    M = np.hstack([V[:, :n] * norm.G[:, None], -V[:, :nd + 1]]) * sw
    rhs = -V[:, n] * norm.G * sw[:, 0]
    theta, full = _solve_real(M, rhs)
    q = np.concatenate([theta[:n], [1.0]])
    return q, theta[n:], full


def cost(norm: Normalised, p, q) -> float:
    """J = sum u_k |G_k - P~/Q~|^2."""
    resid = norm.G - npoly.polyval(norm.st, p) / npoly.polyval(norm.st, q)
    return float(np.sum(norm.u * np.abs(resid) ** 2))


@dataclass
class SKResult:
    q: np.ndarray
    p: np.ndarray
    cost: float
    iterations: int
    full_rank: bool


def sanathanan_koerner(norm: Normalised, n: int, iterations: int = SK_ITERATIONS,
                       numerator_degree: int | None = None, tol: float = SK_TOL) -> SKResult:
    """SK iterations (§4.4): weights u / |Q~_(i-1)|^2; returns the iterate of lowest true cost."""
    V = norm.st[:, None] ** np.arange(n + 1)
    w = norm.u / norm.u.max()
    best = None
    q_prev, J_prev = None, None
    full_all = True
    for it in range(1, iterations + 1):
        q, p, full = levy(norm, n, w, numerator_degree, V)
        full_all &= full
        Qv = V @ q
        J = float(np.sum(norm.u * np.abs(norm.G - (V[:, :len(p)] @ p) / Qv) ** 2))
        if not np.isfinite(J):
            break
        if best is None or J < best.cost:
            best = SKResult(q, p, J, it, full)
        if q_prev is not None:
            dq = np.linalg.norm(q - q_prev) / max(np.linalg.norm(q), 1e-300)
            dJ = abs(J - J_prev) / max(J, 1e-300)
            if dq < tol or dJ < tol:
                break
        q_prev, J_prev = q, J
        w = norm.u / np.abs(Qv) ** 2
        w = w / w.max()
    if best is None:
        raise FloatingPointError("SK iteration produced no finite iterate")
    best.iterations = it
    best.full_rank = best.full_rank and full_all
    return best


def refit_numerator(norm: Normalised, q) -> np.ndarray:
    """Least-squares P~ for a fixed Q~ (regressors s~^m / Q~(s~)), weighted by u (§4.6)."""
    n = len(q) - 1
    Qv = npoly.polyval(norm.st, q)
    sw = np.sqrt(norm.u)[:, None]
    M = (norm.st[:, None] ** np.arange(n - 1)) / Qv[:, None] * sw
    p, _ = _solve_real(M, norm.G * sw[:, 0])
    return p


LM_MIN_DAMPING = 0.05   # damping ratio an LM step may not go below


def levenberg_marquardt(norm: Normalised, p, q, iterations: int = 50, tol: float = 1e-12,
                        min_damping: float = LM_MIN_DAMPING):
    """Gauss-Newton / Levenberg-Marquardt refinement of (p~, q~) on J = sum u |G - P~/Q~|^2
    (§4.5). Steps that make Q~ unstable are rejected (damping increased), never reflected; so
    are steps that bring a pole below ``min_damping`` (-Re/|lambda|), since the cost alone
    would push a reflected pole back towards the imaginary axis, into a lightly damped resonance
    outside the band that no radiation kernel has.
    Each step is an orthogonal least-squares solve of the damped system. Returns (p, q, cost,
    steps accepted)."""
    n = len(q) - 1
    st, sw = norm.st, np.sqrt(norm.u)
    V = st[:, None] ** np.arange(n + 1)

    def residual(p, q):
        r = sw * (norm.G - (V[:, :n - 1] @ p) / (V @ q))
        return np.concatenate([r.real, r.imag])

    p, q = np.asarray(p, float).copy(), np.asarray(q, float).copy()
    roots = npoly.polyroots(q)
    if np.any(roots.real >= -min_damping * np.abs(roots)):
        # start inside the admissible set: raise the damping of the poles below min_damping
        re = -np.maximum(np.abs(roots.real), 1.01 * min_damping * np.abs(roots))
        q = npoly.polyfromroots(re + 1j * roots.imag).real
        q = q / q[-1]
        p = refit_numerator(norm, q)
    r = residual(p, q)
    lam, accepted, rel = 1e-3, 0, 1.0
    for _ in range(iterations):
        Qv, Pv = V @ q, V[:, :n - 1] @ p
        dq = sw[:, None] * V[:, :n] * (Pv / Qv ** 2)[:, None]
        dp = -sw[:, None] * V[:, :n - 1] / Qv[:, None]
        Jc = np.hstack([dq, dp])
        Jr = np.vstack([Jc.real, Jc.imag])
        scale = np.linalg.norm(Jr, axis=0)
        scale[scale == 0] = 1.0
        Js = Jr / scale
        improved = False
        for _ in range(12):
            M = np.vstack([Js, np.sqrt(lam) * np.eye(Js.shape[1])])
            rhs = np.concatenate([-r, np.zeros(Js.shape[1])])
            step = np.linalg.lstsq(M, rhs, rcond=None)[0] / scale
            q_new = q.copy()
            q_new[:n] += step[:n]
            p_new = p + step[n:]
            roots = npoly.polyroots(q_new)
            if np.all(roots.real < -np.maximum(min_damping * np.abs(roots), STABILITY_MARGIN)):
                r_new = residual(p_new, q_new)
                J_new = float(r_new @ r_new)
                if J_new < float(r @ r):
                    rel = (float(r @ r) - J_new) / max(float(r @ r), 1e-300)
                    p, q, r = p_new, q_new, r_new
                    lam = max(lam / 10, 1e-12)
                    improved = True
                    accepted += 1
                    break
            lam *= 10
        if not improved or rel < tol:
            break
    return p, q, float(r @ r), accepted


# ---------------------------------------------------------------------------------------------
# quality measures
# ---------------------------------------------------------------------------------------------
def r_squared(data, model) -> float:
    data = np.asarray(data, float)
    ss = float(np.sum((data - data.mean()) ** 2))
    return 1.0 - float(np.sum((data - model) ** 2)) / ss if ss > 0 else (1.0 if np.allclose(data, model) else 0.0)


def quality(data: KernelData, model: RationalModel) -> dict:
    """R^2 of A and B on the band (§4.8), with the substitution for an almost constant A."""
    K = model.response(data.omega)
    B_hat = K.real + data.binf
    A_hat = data.ainf + K.imag / data.omega
    out = {"r2_B": r_squared(data.B, B_hat)}
    ss = float(np.sum((data.A - data.A.mean()) ** 2))
    if ss <= 1e-12 * float(np.sum(data.A ** 2)):
        span = float(np.abs(data.A - data.ainf).max())
        rms = float(np.sqrt(np.mean((data.A - A_hat) ** 2)))
        out["r2_A"] = 1.0 - rms / span if span > 0 else 1.0
        out["r2_A_substituted"] = True
    else:
        out["r2_A"] = r_squared(data.A, A_hat)
        out["r2_A_substituted"] = False
    Kd = data.K
    out["rms_rel_error_K"] = float(np.sqrt(np.mean(np.abs(Kd - K) ** 2)) / np.abs(Kd).max())
    return out


# ---------------------------------------------------------------------------------------------
# one order, and the order loop
# ---------------------------------------------------------------------------------------------
@dataclass
class Candidate:
    """One order's model with everything the order rule and the report need."""

    order: int
    model: RationalModel
    r2_A: float
    r2_B: float
    r2_A_substituted: bool
    rms_rel_error_K: float
    iterations: int
    full_rank: bool
    stable: bool
    n_reflected: int
    r2_before_stabilisation: tuple | None
    passive: bool | None
    passive_exact: bool | None
    violation: float
    passivity_repair: str
    cost: float
    warnings: list = field(default_factory=list)
    ainf_info: dict = field(default_factory=dict)
    accepted_extra: bool = True
    lm_steps: int = 0

    def meets(self, thresholds, rule: str) -> bool:
        ok_A, ok_B = self.r2_A >= thresholds[0], self.r2_B >= thresholds[1]
        return (ok_A and ok_B) if rule == "both" else (ok_A or ok_B)

    @property
    def score(self) -> float:
        return min(self.r2_A, self.r2_B)

    @property
    def pole_ratio(self) -> float:
        """Largest |pole| over the highest band frequency (the model is normalised by it)."""
        roots = npoly.polyroots(self.model.q) if self.model.order else np.zeros(0)
        return float(np.abs(roots).max()) if roots.size else 0.0

    @property
    def bounded(self) -> bool:
        return self.pole_ratio <= MAX_POLE_RATIO


def fit_order(data: KernelData, n: int, *, diagonal: bool, grid: np.ndarray,
              norm: Normalised | None = None, cost_space: str = "F", iterations: int = SK_ITERATIONS,
              stabilise: bool = True, enforce_passivity: bool = True, sk: SKResult | None = None,
              model: RationalModel | None = None, refine: bool = True,
              refine_below: tuple | None = None) -> Candidate:
    """SK fit at order n, then stabilisation (§4.6) and, for diagonal entries, the passivity
    check and repair (§4.7). ``grid`` is the dense check grid (rad/s).

    ``refine``: when stabilisation had to reflect poles, the reflected model (with its refitted
    numerator) is the start of an LM refinement that keeps the poles stable (§4.5); SK often
    reaches its best fit with a pole in the right half plane, and reflection alone can cost
    several percent of R^2. With ``refine_below`` = (R2_A, R2_B) the refinement runs only when
    the reflected model misses one of them."""
    norm = norm or normalise(data, cost_space)
    warnings = []
    if model is None:
        sk = sk or sanathanan_koerner(norm, n, iterations)
        model = RationalModel(sk.p, sk.q, norm.kappa, norm.omega_n)
    n_reflected, before, lm_steps = 0, None, 0
    if stabilise:
        q_stable, n_reflected = reflect_unstable(model.q, STABILITY_MARGIN)
        if n_reflected:
            qb = quality(data, model)
            before = (qb["r2_A"], qb["r2_B"])
            model = RationalModel(refit_numerator(norm, q_stable), q_stable, norm.kappa, norm.omega_n)
            qa = quality(data, model) if refine_below is not None else None
            if refine and (qa is None or qa["r2_A"] < refine_below[0] or qa["r2_B"] < refine_below[1]):
                # reflection keeps |Q| but not the fit: recover it by LM from the stable model (§4.5)
                p_lm, q_lm, J_lm, lm_steps = levenberg_marquardt(norm, model.p, model.q)
                # LM starts from the reflected model with its poles damped to LM_MIN_DAMPING;
                # keep it only if it beats the reflected model on the fitting cost itself
                if lm_steps and J_lm < cost(norm, model.p, model.q):
                    model = RationalModel(p_lm, q_lm, norm.kappa, norm.omega_n)
                else:
                    lm_steps = 0
    b_scale = float(np.abs(data.B - data.binf).max()) or 1.0
    repair = "none"
    passive = exact = None
    violation = passivity.violation(model, grid, b_scale)
    if diagonal:
        exact = passivity.exact_test(model.p, model.q)
        passive = violation <= passivity.TOLERANCE
        if enforce_passivity and not (passive and exact):
            repaired = passivity.repair_numerator(model, norm, grid, b_scale)
            if repaired is not None:
                model = repaired
                repair = "numerator-qp"
                violation = passivity.violation(model, grid, b_scale)
                exact = passivity.exact_test(model.p, model.q)
                passive = violation <= passivity.TOLERANCE
            else:
                warnings.append(f"order {n}: passivity repair failed")
    q = quality(data, model)
    return Candidate(order=n, model=model, r2_A=q["r2_A"], r2_B=q["r2_B"],
                     r2_A_substituted=q["r2_A_substituted"], rms_rel_error_K=q["rms_rel_error_K"],
                     iterations=sk.iterations if sk else 0, full_rank=sk.full_rank if sk else True,
                     stable=model.stable(STABILITY_MARGIN / 2), n_reflected=n_reflected,
                     r2_before_stabilisation=before, passive=passive, passive_exact=exact,
                     violation=violation, passivity_repair=repair, cost=cost(norm, model.p, model.q),
                     warnings=warnings, lm_steps=lm_steps)


@dataclass
class SisoFit:
    """The outcome of one coupling's identification."""

    chosen: Candidate
    converged: bool
    order_rule: str
    thresholds: tuple
    tried: list            # (order, r2_A, r2_B, stable, passive, accepted) per order tried
    time_s: float
    warnings: list = field(default_factory=list)
    ainf: float = np.nan
    ainf_estimated: bool = False
    ainf_info: dict = field(default_factory=dict)


def _badness(c: Candidate) -> float:
    """How far a candidate that met the R^2 rule misses the extra criteria (0: tame enough)."""
    margin = getattr(c, "pairwise_margin", 0.0)
    wild = 0.0 if margin >= -WILD_MARGIN else -margin
    return wild + float(c.ainf_info.get("relative_uncertainty", 0.0))


def check_grid(omega_lo: float, omega_hi: float, data_omega=None, n: int = passivity.GRID_POINTS) -> np.ndarray:
    """The dense passivity grid: log-spaced from omega_lo/100 to 100 omega_hi, plus the data."""
    grid = np.geomspace(omega_lo / 100.0, omega_hi * 100.0, n)
    if data_omega is not None:
        grid = np.union1d(grid, np.asarray(data_omega, float))
    return grid


def select_order(data: KernelData, *, diagonal: bool, min_order: int = 2, max_order: int = 20,
                 thresholds=(0.99, 0.99), rule: str = "both", order: int | None = None,
                 cost_space: str = "F", iterations: int = SK_ITERATIONS, stabilise: bool = True,
                 enforce_passivity: bool = True, grid=None, mss_order_quirk: bool = False,
                 fitter=None, accept=None) -> SisoFit:
    """The order loop of §4.8: the first order meeting the R^2 rule, stable and (diagonal)
    passive; otherwise the best stable (passive if possible) candidate with converged=False.

    ``order`` forces one order (no loop; stabilisation, passivity and report still run).
    ``fitter(n)`` may replace :func:`fit_order` (used by the unknown-A(inf) profile).
    ``accept(candidate) -> bool`` is an extra acceptance test (the pairwise passivity of an
    off-diagonal entry with its diagonal partners); candidates passing it are preferred.
    """
    if rule not in ("both", "either"):
        raise ValueError(f"order_rule must be 'both' or 'either', not {rule!r}")
    start = time.perf_counter()
    grid = check_grid(data.omega.min(), data.omega.max(), data.omega) if grid is None else grid
    norm = normalise(data, cost_space) if fitter is None else None
    warnings = []
    n_points = data.omega.size
    limit = max(2, n_points // 2)   # at least max(2 n_max, 10) points (§3.3 item 5)
    if n_points < 10:
        warnings.append(f"only {n_points} points in the band (at least 10 are needed for a reliable fit)")
    if order is None and max_order > limit:
        warnings.append(f"max order lowered from {max_order} to {limit}: only {n_points} points in the band")
        max_order = limit
    orders = [order] if order is not None else list(range(min_order, max_order + 1))

    def one(n):
        if fitter is not None:
            return fitter(n)
        return fit_order(data, n, diagonal=diagonal, grid=grid, norm=norm, iterations=iterations,
                         stabilise=stabilise, enforce_passivity=enforce_passivity, refine_below=thresholds)

    tried, candidates, chosen = [], [], None
    first_rejected = None      # order of the first candidate that met the rule but failed `accept`
    for n in orders:
        if first_rejected is not None and n > first_rejected + EXTRA_ORDERS:
            break
        try:
            cand = one(n)
        except (np.linalg.LinAlgError, FloatingPointError, ValueError) as exc:
            warnings.append(f"order {n} failed: {exc}")
            continue
        ok = (cand.full_rank and cand.meets(thresholds, rule) and cand.stable and cand.bounded
              and (not diagonal or not enforce_passivity or bool(cand.passive)))
        if cand.stable and not cand.bounded:
            warnings.append(f"order {n}: a pole at {cand.pole_ratio:.3g} x the band's top frequency "
                            f"(above {MAX_POLE_RATIO:g} x): rejected")
        cand.accepted_extra = True
        if ok:
            if accept is not None:
                cand.accepted_extra = accept(cand)
            if not cand.ainf_info.get("identified", True):
                cand.accepted_extra = False     # A(inf) estimated, but poorly identified at this order
        if ok and not cand.accepted_extra and first_rejected is None:
            first_rejected = n
        ok = ok and cand.accepted_extra
        tried.append({"order": n, "r2_A": cand.r2_A, "r2_B": cand.r2_B, "stable": cand.stable,
                      "bounded": cand.bounded, "passive": cand.passive, "rank_deficient": not cand.full_rank,
                      "accepted": ok})
        if accept is not None and hasattr(cand, "pairwise_margin"):
            tried[-1]["pairwise_margin"] = cand.pairwise_margin
            tried[-1]["pairwise_omega"] = cand.pairwise_omega
        candidates.append(cand)
        if ok:
            chosen = cand
            break
    converged = chosen is not None
    if chosen is None and mss_order_quirk and order is None:
        chosen = one(max_order + 1)  # MSS's off-by-one when the loop runs past OrdMax
        candidates.append(chosen)
    if chosen is None:
        pool = ([c for c in candidates if c.stable and c.bounded] or [c for c in candidates if c.stable]
                or candidates)
        if not pool:
            raise FloatingPointError("no order could be fitted")
        passive_pool = [c for c in pool if c.passive or not diagonal]
        pool = passive_pool or pool
        good = [c for c in pool if c.meets(thresholds, rule)]   # met the R2 rule, failed only `accept`
        if good:
            chosen = min(good, key=lambda c: (_badness(c), c.order))
        else:
            chosen = max(pool, key=lambda c: (c.score, -c.order))
        if order is None:
            warnings.append(f"no order in {orders[0]}..{orders[-1]} met the {rule!r} rule at "
                            f"R2 >= {thresholds}; kept order {chosen.order} "
                            f"(R2_A = {chosen.r2_A:.4f}, R2_B = {chosen.r2_B:.4f})")
    if order is not None:
        converged = chosen.meets(thresholds, rule) and chosen.stable and (not diagonal or bool(chosen.passive))
    return SisoFit(chosen=chosen, converged=converged, order_rule=rule, thresholds=tuple(thresholds),
                   tried=tried, time_s=time.perf_counter() - start, warnings=warnings + chosen.warnings,
                   ainf=data.ainf)
