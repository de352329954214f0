"""``fit(ds)``: fluid-memory models for every coupling and forward speed of a vessel dataset.

The steps (``fluid-memory.md``): per forward speed, the couplings to identify (§3.1–3.2), the
band and the removal of wild points and irregular frequencies (§3.3–3.4), one SISO identification
per coupling — FDI (§4, with the A(inf) profile of §5.1 where the source has no A(inf)) or the
Hankel route (§7) — symmetric copies at rest, the assembled MIMO model (§4.9) and its passivity
(§4.7), and the report (§6). Everything is stored in the returned dataset (see
:func:`store`) and ``hydro2vessel.save`` / ``load`` round-trip it.

No randomness anywhere: identical input gives bit-identical output.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from .. import dataset as dsm
from .._version import __version__
from ..dataset import INFLUENCED, SPEED
from ..errors import Hydro2VesselError
from ..lti import ascending, ss2tf
from . import ainf as ainf_mod
from . import fdi, hankel, mimo, passivity, prepare, report, spikes
from .kramers_kronig import ainf_estimate
from .rational import RationalModel, sort_roots
from .statespace import assemble_mimo, realise_normalised, store_state_space

METHODS = {"vf": "vf-common-poles", "fdi": "fdi-sk", "hankel": "realisation-hankel",
           "realisation-hankel": "realisation-hankel"}
MIMO_GRID_POINTS = 600


@dataclass(kw_only=True)
class Settings:
    method: str = "fdi"
    max_order: int = 20
    min_order: int = 2
    r2: tuple = (0.99, 0.99)
    omega_range: object = "auto"
    couplings: object = "auto"
    order_rule: str = "both"
    order: object = None
    cost_space: str = "F"
    ainf: str = "auto"
    exclude_frequencies: object = None
    detect_spikes: bool = True
    significance: tuple = (prepare.EPS_DIAGONAL, prepare.EPS_OFF_DIAGONAL)
    iterations: int = fdi.SK_ITERATIONS
    mss_compat: bool = False
    mimo_passivity: str = "repair"

    def as_dict(self) -> dict:
        out = dict(self.__dict__)
        out["r2"] = list(self.r2)
        out["significance"] = list(self.significance)
        return out


@dataclass
class CouplingFit:
    """One coupling's outcome at one speed."""

    i: int
    k: int
    status: str
    record: dict
    model: RationalModel | None = None
    realisation: tuple | None = None
    response: object = None              # callable omega -> K^(i omega)
    ainf: float = np.nan
    ainf_estimated: bool = False
    ainf_kk: float = np.nan
    extra: dict = field(default_factory=dict)


# ---------------------------------------------------------------------------------------------
# options
# ---------------------------------------------------------------------------------------------
def parse_couplings(spec, dofs: list[str]) -> set | str:
    """``"auto"``, ``"all"`` or a list of ``"3-5"`` (1-based DOF numbers) or ``"Heave-Pitch"``
    (labels) entries; returns the set of (i, k) index pairs (0-based) or the keyword."""
    if spec is None or (isinstance(spec, str) and spec.lower() in ("auto", "all")):
        return (spec or "auto").lower()
    items = spec.split(",") if isinstance(spec, str) else list(spec)
    out = set()
    for item in items:
        if isinstance(item, (tuple, list)) and len(item) == 2:
            out.add((int(item[0]), int(item[1])))
            continue
        text = str(item).strip()
        parts = text.split("-")
        try:
            if len(parts) == 2 and all(p.strip().isdigit() for p in parts):
                i, k = int(parts[0]) - 1, int(parts[1]) - 1
            elif len(parts) == 2 and len(parts[0]) == len(parts[1]) == 1 and text.replace("-", "").isdigit():
                i, k = int(parts[0]) - 1, int(parts[1]) - 1
            elif text.isdigit() and len(text) == 2:
                i, k = int(text[0]) - 1, int(text[1]) - 1
            else:
                i, k = _split_labels(text, dofs)
        except ValueError:
            raise Hydro2VesselError(f"coupling {text!r}: use i-j with DOF numbers 1..{len(dofs)} "
                                    f"or labels such as {dofs[0]}-{dofs[-1]}") from None
        if not (0 <= i < len(dofs) and 0 <= k < len(dofs)):
            raise Hydro2VesselError(f"coupling {text!r}: DOF numbers run from 1 to {len(dofs)}")
        out.add((i, k))
    return out


def _split_labels(text: str, dofs: list[str]) -> tuple[int, int]:
    for j in range(1, len(text)):
        if text[j] == "-" and text[:j] in dofs and text[j + 1:] in dofs:
            return dofs.index(text[:j]), dofs.index(text[j + 1:])
    raise ValueError(text)


def _band_mask(omega: np.ndarray, omega_range) -> np.ndarray:
    if omega_range is None or (isinstance(omega_range, str) and omega_range == "auto"):
        return np.ones(omega.size, bool)
    lo, hi = (float(v) for v in omega_range)
    if not lo < hi:
        raise Hydro2VesselError(f"omega range {lo:g}..{hi:g}: the lower limit must be below the upper")
    mask = (omega >= lo) & (omega <= hi)
    if mask.sum() < 4:
        raise Hydro2VesselError(f"omega range {lo:g}..{hi:g} rad/s holds {mask.sum()} data frequencies; "
                                f"the data span {omega.min():.4g}..{omega.max():.4g} rad/s")
    return mask


def _forced_order(order, label: str):
    if order is None:
        return None
    if isinstance(order, dict):
        return order.get(label)
    return int(order)


# ---------------------------------------------------------------------------------------------
# one coupling
# ---------------------------------------------------------------------------------------------
def _fit_fdi(kd: fdi.KernelData, *, diagonal: bool, estimate: bool, kk_seed: float, grid, settings, forced,
             accept=None):
    """The order loop for one coupling; returns (SisoFit, fitter), fitter(n) -> Candidate."""
    mss = settings.mss_compat
    common = dict(diagonal=diagonal, grid=grid, iterations=settings.iterations)
    if estimate:
        fitter = (ainf_mod.mss_fitter(kd, **common) if mss else
                  ainf_mod.profile_fitter(kd, seeds=[kk_seed], cost_space=settings.cost_space,
                                          refine_below=settings.r2, **common))
    else:
        norm = fdi.normalise(kd, settings.cost_space)
        fitter = (lambda n: fdi.fit_order(kd, n, norm=norm, stabilise=not mss, enforce_passivity=not mss,
                                          cost_space=settings.cost_space, refine_below=settings.r2, **common))
    rule = "either" if mss else settings.order_rule
    res = fdi.select_order(kd, diagonal=diagonal, min_order=settings.min_order, max_order=settings.max_order,
                           thresholds=settings.r2, rule=rule, order=forced, cost_space=settings.cost_space,
                           iterations=settings.iterations, stabilise=not mss, enforce_passivity=not mss,
                           grid=grid, mss_order_quirk=mss, fitter=fitter, accept=accept)
    return res, fitter


def _fdi_record(res: fdi.SisoFit, kd: fdi.KernelData, grid, b_scale) -> dict:
    c = res.chosen
    m = c.model
    K_band = m.response(kd.omega)
    return {
        "order": c.order, "order_rule": res.order_rule, "threshold": list(res.thresholds),
        "r2_A": c.r2_A, "r2_B": c.r2_B, "r2_A_substituted": c.r2_A_substituted,
        "r2_before_stabilisation": c.r2_before_stabilisation,
        "rms_rel_error_K": c.rms_rel_error_K, "converged": res.converged, "iterations": c.iterations,
        "stable": c.stable, "poles": m.poles(), "n_reflected": c.n_reflected, "zeros": m.zeros(),
        "passive_exact": c.passive_exact, "passivity_violation": c.violation,
        "passivity_margin": passivity.margin(m, grid, b_scale), "passivity_repair": c.passivity_repair,
        "K0": 0.0, "K0plus": m.K0plus(), "A0_minus_Ainf_model": m.A0_minus_Ainf(),
        "numerator": m.numerator(), "denominator": m.denominator(),
        "max_abs_K_model": float(np.abs(K_band).max()),
        "orders_tried": res.tried, "time_s": res.time_s, "warnings": list(res.warnings),
    }


def _fit_one(i, k, label, w, A, B, *, ainf_known, binf, diagonal, settings, forced, A0, estimated_note,
             accept=None):
    start = time.perf_counter()
    estimate = not np.isfinite(ainf_known)
    kk = ainf_estimate(w, A, B - binf)
    kd = fdi.KernelData(w, A, B, ainf_known if not estimate else np.nan, binf)
    grid = fdi.check_grid(w.min(), w.max(), w)
    b_scale = float(np.abs(B - binf).max()) or 1.0
    out = CouplingFit(i, k, "fitted", {}, ainf_kk=kk["ainf"])
    rec = {"ainf_kramers_kronig": kk["ainf"], "ainf_kramers_kronig_relative_spread": kk["relative_spread"],
           "K0plus_integral": hankel.k0plus_integral(w, B - binf)}
    if settings.method == "fdi":
        res, fitter = _fit_fdi(kd, diagonal=diagonal, estimate=estimate, kk_seed=kk["ainf"], grid=grid,
                               settings=settings, forced=forced, accept=accept)
        out.extra["fitter"], out.extra["siso"] = fitter, res
        c = res.chosen
        a = c.ainf_info.get("ainf", kd.ainf) if estimate else kd.ainf
        rec.update(_fdi_record(res, kd.with_ainf(a), grid, b_scale))
        rec["method"] = "fdi-sk" + ("+mss-compat" if settings.mss_compat else "")
        if estimate:
            rec["ainf_profile"] = c.ainf_info
        out.model = c.model
        out.extra["kernel"] = kd.with_ainf(a)
        out.extra["norm"] = fdi.normalise(kd.with_ainf(a), settings.cost_space)
        out.extra["grid"], out.extra["b_scale"] = grid, b_scale
        out.realisation = realise_normalised(c.model)
        out.response = c.model.response
        passive = bool(c.passive) if diagonal else None
    else:
        res = hankel.realise(w, B - binf, max_order=settings.max_order, min_order=settings.min_order,
                             irf_r2=min(settings.r2))
        a = kd.ainf if not estimate else kk["ainf"]
        Kb = res.response(w)
        q = fdi.quality(kd.with_ainf(a), _ResponseModel(res))
        margin = hankel.passivity_margin(res, grid, b_scale)
        lam = np.linalg.eigvals(res.A)
        num, den = _ss2tf(res.A, res.B, res.C)
        rec.update({
            "method": "realisation-hankel", "order": res.order, "order_rule": "irf-r2",
            "threshold": [min(settings.r2)], "irf_r2": res.irf_r2, "r2_A": q["r2_A"], "r2_B": q["r2_B"],
            "r2_A_substituted": q["r2_A_substituted"], "rms_rel_error_K": q["rms_rel_error_K"],
            "converged": res.converged, "stable": bool(np.all(lam.real < 0)), "poles": sort_roots(lam),
            "n_reflected": res.n_reflected, "zeros": sort_roots(np.roots(num[::-1])) if np.any(num) else [],
            "passivity_violation": max(0.0, -margin), "passivity_margin": margin, "passivity_repair": "none",
            "K0": res.K0_after_repair, "K0_before_repair": res.K0_before_repair,
            "feedthrough_tustin": res.feedthrough_tustin,
            "feedthrough_tustin_relative": res.feedthrough_tustin / (float(np.abs(Kb).max()) or 1.0),
            "dt": res.dt, "t_end": res.t_end, "tail_from": res.omega_tail,
            "K0plus": float(res.C @ res.B), "A0_minus_Ainf_model": float(-res.C @ np.linalg.solve(res.A @ res.A, res.B)),
            "numerator": num, "denominator": den, "max_abs_K_model": float(np.abs(Kb).max()),
            "orders_tried": res.tried, "warnings": list(res.warnings),
        })
        out.realisation = (res.A, res.B, res.C)
        out.response = res.response
        out.extra["hankel"] = res
        # FDI on the same points, for the comparison the report shows next to the Hankel figures
        try:
            ref, _ = _fit_fdi(kd, diagonal=diagonal, estimate=estimate, kk_seed=kk["ainf"], grid=grid,
                              settings=settings, forced=None)
            rec["fdi"] = {"order": ref.chosen.order, "r2_A": ref.chosen.r2_A, "r2_B": ref.chosen.r2_B,
                          "K0": 0.0, "feedthrough": 0.0, "passivity_margin": passivity.margin(
                              ref.chosen.model, grid, b_scale)}
        except (np.linalg.LinAlgError, FloatingPointError, ValueError) as exc:
            rec["fdi"] = {"failed": str(exc)}
        passive = (max(0.0, -margin) <= passivity.TOLERANCE) if diagonal else None
    out.ainf, out.ainf_estimated = float(a), bool(estimate)
    rec.update({
        "ainf": float(a),
        "ainf_source": ("computed" if not estimate else
                        ("estimated:kramers-kronig" if settings.method != "fdi" else "estimated:fdi")),
        "passive": passive, "n_points": int(w.size), "band": [float(w.min()), float(w.max())],
        "A_lo_minus_Ainf": float(A[0] - a),
        "A0_minus_Ainf_data": float(A0 - a) if np.isfinite(A0) else None,
    })
    if rec.get("K0plus_integral"):
        rec["K0plus_ratio"] = rec["K0plus"] / rec["K0plus_integral"]
    if np.isfinite(ainf_known):
        rec["ainf_kramers_kronig_relative_difference"] = abs(kk["ainf"] - ainf_known) / abs(ainf_known) \
            if ainf_known else None
        span = float(np.ptp(A))
        if diagonal and span > 0 and abs(kk["ainf"] - ainf_known) > 0.1 * span:
            rec["warnings"].append(f"the source's A_inf {ainf_known:.5g} is inconsistent with A and B: the "
                                   f"Kramers-Kronig estimate {kk['ainf']:.5g} differs by "
                                   f"{abs(kk['ainf'] - ainf_known) / span:.0%} of the range of A; a kernel "
                                   "fit with it cannot reproduce A (consider ainf='estimate')")
    elif settings.method == "fdi" and diagonal and abs(a) > 0 and abs(kk["ainf"] - a) > 0.05 * abs(a):
        rec["warnings"].append(f"A_inf: joint FDI estimate {a:.5g} and Kramers-Kronig estimate "
                               f"{kk['ainf']:.5g} differ by {abs(kk['ainf'] - a) / abs(a):.1%}")
    if estimated_note:
        rec["data_estimated"] = estimated_note
        rec["warnings"].append(f"the data of this coupling are an estimate ({estimated_note})")
    rec["time_s"] = time.perf_counter() - start
    out.record = rec
    return out


class _ResponseModel:
    """Adapter giving a realisation the ``response`` method :func:`fdi.quality` needs."""

    def __init__(self, res):
        self.res = res

    def response(self, omega):
        return self.res.response(omega)


def _ss2tf(A, B, C):
    """Numerator and denominator (physical, ascending, as the FDI route stores them) of
    C (sI - A)^-1 B (:func:`hydro2vessel.lti.ss2tf`, descending, turned at this boundary)."""
    if np.shape(A)[0] == 0:
        return np.zeros(1), np.ones(1)
    num, den = ss2tf(A, B, C)
    return ascending(num), ascending(den)


# ---------------------------------------------------------------------------------------------
# one forward speed
# ---------------------------------------------------------------------------------------------
@dataclass(kw_only=True)
class Prepared:
    """One forward speed's data, ready for the identification: the band, the couplings to fit
    (diagonal entries and the upper triangle at rest), the statuses of the others, the cleaning."""

    data: prepare.SpeedData
    dofs: list
    at_rest: bool
    asym: dict
    omega: np.ndarray
    A: np.ndarray
    B: np.ndarray
    ainf_known: np.ndarray
    A0: np.ndarray
    significance: dict
    results: dict
    to_fit: list
    labels: list
    cleaning: spikes.Cleaning

    def kernel_data(self, c: int) -> fdi.KernelData:
        """The c-th coupling to fit on its kept points (A(inf) NaN when it is to be estimated)."""
        i, k = self.to_fit[c]
        keep = self.cleaning.keep[c]
        n = self.cleaning.omega.size
        return fdi.KernelData(self.cleaning.omega[keep], self.A[:n, i, k][keep], self.B[:n, i, k][keep],
                              self.ainf_known[i, k], self.data.binf[i, k])


def prepare_speed(ds, s: int, settings: Settings, pairs, requested, scale) -> Prepared:
    """Couplings to fit, their statuses, band and wild points at speed index ``s`` (§3)."""
    data = prepare.speed_data(ds, s)
    dofs = [str(d) for d in ds[INFLUENCED].values]
    at_rest = data.speed == 0
    asym = prepare.symmetrise(data) if at_rest else {}
    mask = _band_mask(data.omega, settings.omega_range)
    omega = data.omega[mask]
    A_all, B_all = data.A[mask], data.B[mask]
    if settings.ainf == "estimate":
        ainf_known = np.full_like(data.ainf, np.nan)
    elif settings.ainf == "auto":
        ainf_known = data.ainf
    else:
        raise Hydro2VesselError(f"ainf must be 'auto' or 'estimate', not {settings.ainf!r}")
    A0 = (prepare._matrix(ds["added_mass_zero_frequency"], s, []) if "added_mass_zero_frequency" in ds
          else np.full_like(data.ainf, np.nan))
    candidates = [(i, k) for (i, k) in pairs if i <= k or not at_rest]
    sig = prepare.significance(data, scale, candidates, *settings.significance)
    results: dict = {}
    to_fit = []
    for (i, k) in candidates:
        has = np.isfinite(A_all[:, i, k]) & np.isfinite(B_all[:, i, k])
        wanted = (requested in ("auto", "all") or (i, k) in requested or (at_rest and (k, i) in requested))
        if not has.any():
            status = "no data"
        elif not wanted:
            status = "not requested"
        elif requested == "auto" and sig[(i, k)]["negligible"]:
            status = "skipped: negligible"
        else:
            to_fit.append((i, k))
            continue
        rec = {"significance": sig[(i, k)]}
        if status.startswith("skipped") and sig[(i, k)]["A_not_negligible"]:
            rec["warnings"] = [f"B is negligible ({sig[(i, k)]['B_relative']:.1e} of the largest diagonal) "
                               f"while omega (A - A_inf) reaches {sig[(i, k)]['A_relative']:.1e}: no memory "
                               "effect can produce that (Kramers-Kronig); skipped"]
        results[(i, k)] = CouplingFit(i, k, status, rec)
    # automatic band and wild points, over the couplings to fit
    ref = {}
    for (i, k) in to_fit:
        a = ainf_known[i, k]
        col = A_all[:, i, k]
        ref[(i, k)] = a if np.isfinite(a) else col[np.isfinite(col)][-1]
    diag_scale_A = {i: np.abs(A_all[:, i, i] - ref.get((i, i), np.nan)) for i in range(len(dofs))}
    diag_scale_B = {i: np.abs(B_all[:, i, i] - data.binf[i, i]) for i in range(len(dofs))}

    def reference(i, k, which):
        own = (np.abs(A_all[:, i, k] - ref[(i, k)]) if which == "A" else np.abs(B_all[:, i, k] - data.binf[i, k]))
        if i == k:
            return own
        d = diag_scale_A if which == "A" else diag_scale_B
        cross = np.sqrt(d[i] * d[k])
        return np.where(np.isfinite(cross), cross, own)

    fit_labels = [f"{dofs[i]}-{dofs[k]}" for i, k in to_fit]
    cleaning = spikes.clean(
        omega,
        np.array([A_all[:, i, k] - ref[(i, k)] for i, k in to_fit]).reshape(len(to_fit), omega.size),
        np.array([B_all[:, i, k] - data.binf[i, k] for i, k in to_fit]).reshape(len(to_fit), omega.size),
        np.array([i == k for i, k in to_fit], bool), fit_labels,
        reference_A=np.array([reference(i, k, "A") for i, k in to_fit]).reshape(len(to_fit), omega.size),
        reference_B=np.array([reference(i, k, "B") for i, k in to_fit]).reshape(len(to_fit), omega.size),
        exclude=settings.exclude_frequencies, detect=settings.detect_spikes and not settings.mss_compat)
    return Prepared(data=data, dofs=dofs, at_rest=at_rest, asym=asym, omega=omega, A=A_all, B=B_all,
                    ainf_known=ainf_known, A0=A0, significance=sig, results=results, to_fit=to_fit, labels=fit_labels,
                    cleaning=cleaning)


def _speed(ds, s, settings, pairs, requested, estimated_data, scale, bar):
    prep = prepare_speed(ds, s, settings, pairs, requested, scale)
    data, dofs, at_rest, asym, omega = prep.data, prep.dofs, prep.at_rest, prep.asym, prep.omega
    B_all, ainf_known, A0, sig = prep.B, prep.ainf_known, prep.A0, prep.significance
    results, to_fit, fit_labels, cleaning = prep.results, prep.to_fit, prep.labels, prep.cleaning
    n_band = cleaning.omega.size
    bar.total = (bar.total or 0) + len(to_fit)
    warnings = list(data.notes) + list(cleaning.warnings)
    # diagonal entries first: an off-diagonal order is accepted only if the 2x2 matrix it forms
    # with its two diagonal partners is passive (nearly: the MIMO repair does the rest)
    diag_max = {i: float(np.nanmax(np.abs(B_all[:, i, i] - data.binf[i, i])))
                for i in range(len(dofs)) if np.isfinite(B_all[:, i, i]).any()}
    pair_grid = (np.union1d(np.geomspace(omega.min() / 10, omega.max() * 10, 600), omega)
                 if omega.size else omega)
    order_fit = sorted(range(len(to_fit)), key=lambda c: to_fit[c][0] != to_fit[c][1])
    for c in order_fit:
        i, k = to_fit[c]
        label = fit_labels[c]
        accept = None
        if (at_rest and i != k and settings.method == "fdi" and not settings.mss_compat
                and (i, i) in results and (k, k) in results and results[(i, i)].response is not None
                and results[(k, k)].response is not None and diag_max.get(i) and diag_max.get(k)):
            accept = _pairwise(results[(i, i)].response(pair_grid), results[(k, k)].response(pair_grid),
                               pair_grid, diag_max[i], diag_max[k])
        kd = prep.kernel_data(c)
        w, A, B = kd.omega, kd.A, kd.B
        bar_label = f"U={data.speed:g} {label}" if ds.sizes[SPEED] > 1 else label
        try:
            fitted = _fit_one(i, k, label, w, A, B, ainf_known=ainf_known[i, k], binf=data.binf[i, k],
                              diagonal=(i == k), settings=settings, forced=_forced_order(settings.order, label),
                              A0=A0[i, k], estimated_note=estimated_data.get((i, k)), accept=accept)
        except (np.linalg.LinAlgError, FloatingPointError, ValueError) as exc:
            fitted = CouplingFit(i, k, f"failed: {exc}", {"warnings": [str(exc)]})
        fitted.record["significance"] = sig[(i, k)]
        fitted.record["removed"] = [r for r in cleaning.removed if r["coupling"] in ("all", label)]
        if (i, k) in asym or (k, i) in asym:
            fitted.record["asymmetry"] = asym.get((min(i, k), max(i, k)))
        results[(i, k)] = fitted
        bar.update(1, suffix=bar_label)
    if settings.method == "fdi" and not settings.mss_compat and settings.mimo_passivity == "repair":
        mimo_repairs = _repair_mimo(results, cleaning, data, len(dofs), at_rest, settings)
    else:
        mimo_repairs = []
    # symmetric copies at rest
    if at_rest:
        for (i, k) in list(results):
            if i < k:
                src = results[(i, k)]
                copy = CouplingFit(k, i, src.status if src.status != "fitted" else f"copied from ({dofs[i]}, {dofs[k]})",
                                   {"copied_from": f"{dofs[i]}-{dofs[k]}"}, src.model, src.realisation, src.response,
                                   src.ainf, src.ainf_estimated, src.ainf_kk)
                results[(k, i)] = copy
    # records for every ordered pair
    for (i, k) in pairs:
        if (i, k) not in results:
            results[(i, k)] = CouplingFit(i, k, "not requested", {})
        r = results[(i, k)]
        r.record.update({"pair": [dofs[i], dofs[k]], "pair_label": f"{dofs[i]}-{dofs[k]}", "status": r.status,
                         "diagonal": i == k})
    blocks = {(i, k): results[(i, k)].realisation for (i, k) in pairs if results[(i, k)].realisation is not None}
    model = assemble_mimo(blocks, len(dofs)) if blocks else (np.zeros((0, 0)), np.zeros((0, len(dofs))),
                                                            np.zeros((len(dofs), 0)))
    mimo = _mimo_record(results, data, cleaning, len(dofs), model[0].shape[0])
    mimo["repairs"] = mimo_repairs
    band = [float(cleaning.omega.min()), float(cleaning.omega.max())] if n_band else None
    record = {"forward_speed": data.speed, "band": band, "band_note": cleaning.band_note,
              "removed": cleaning.removed, "binf_source": data.binf_source, "warnings": warnings,
              "couplings": [results[p].record for p in pairs], "mimo": mimo}
    return results, model, record


PAIR_TOLERANCE = 0.05   # unit-scaled: what the MIMO repair is left to fix


def _pairwise(Kii, Kkk, grid, bii, bkk):
    """accept(candidate): the 2x2 Hermitian part [[Kii, Kik], [Kik, Kkk]] (at rest) nearly PSD."""
    a, c = Kii.real / bii, Kkk.real / bkk

    def accept(cand) -> bool:
        b = cand.model.response(grid).real / np.sqrt(bii * bkk)
        lam = 0.5 * (a + c) - np.sqrt(0.25 * (a - c) ** 2 + b ** 2)
        cand.pairwise_margin = float(lam.min())
        cand.pairwise_omega = float(grid[int(np.argmin(lam))])
        return bool(lam.min() >= -PAIR_TOLERANCE)
    return accept


def _update_model(r: CouplingFit, model: RationalModel, settings) -> None:
    """A coupling's model replaced (MIMO repair): realisation, response and report refreshed."""
    kd, grid, b_scale = r.extra["kernel"], r.extra["grid"], r.extra["b_scale"]
    q = fdi.quality(kd, model)
    rec = r.record
    r.model, r.realisation, r.response = model, realise_normalised(model), model.response
    old = (rec["r2_A"], rec["r2_B"])
    margin = passivity.margin(model, grid, b_scale)
    rec.update({"r2_A": q["r2_A"], "r2_B": q["r2_B"], "rms_rel_error_K": q["rms_rel_error_K"],
                "zeros": model.zeros(), "K0plus": model.K0plus(), "A0_minus_Ainf_model": model.A0_minus_Ainf(),
                "numerator": model.numerator(), "passivity_margin": margin,
                "passivity_violation": max(0.0, -margin), "r2_before_mimo_repair": list(old),
                "passivity_repair": (rec.get("passivity_repair", "none").replace("none", "") + "+mimo-qp").lstrip("+")})
    if rec["diagonal"] if "diagonal" in rec else (r.i == r.k):
        rec["passive"] = max(0.0, -margin) <= passivity.TOLERANCE
        rec["passive_exact"] = passivity.exact_test(model.p, model.q)
    rho = settings.r2
    if not (q["r2_A"] >= rho[0] and q["r2_B"] >= rho[1]) and (old[0] >= rho[0] and old[1] >= rho[1]):
        rec["converged"] = False
        rec["warnings"].append(f"after the MIMO passivity repair R2_A = {q['r2_A']:.4f}, R2_B = {q['r2_B']:.4f} "
                               f"(before: {old[0]:.4f}, {old[1]:.4f})")


def _apply_candidate(r: CouplingFit, cand: fdi.Candidate, settings) -> None:
    """Replace a coupling's per-coupling fit by another order's candidate (MIMO order change)."""
    siso = r.extra["siso"]
    a = cand.ainf_info.get("ainf", r.extra["kernel"].ainf) if r.ainf_estimated else r.extra["kernel"].ainf
    kd = r.extra["kernel"].with_ainf(a)
    diagonal = r.i == r.k
    converged = cand.meets(settings.r2, siso.order_rule) and cand.stable and (not diagonal or bool(cand.passive))
    new = fdi.SisoFit(chosen=cand, converged=converged, order_rule=siso.order_rule, thresholds=siso.thresholds,
                      tried=siso.tried + [{"order": cand.order, "r2_A": cand.r2_A, "r2_B": cand.r2_B,
                                           "stable": cand.stable, "passive": cand.passive,
                                           "accepted": converged, "reason": "MIMO passivity"}],
                      time_s=siso.time_s, warnings=list(siso.warnings) + cand.warnings, ainf=a)
    r.record.update(_fdi_record(new, kd, r.extra["grid"], r.extra["b_scale"]))
    r.record["ainf"] = float(a)
    if r.ainf_estimated:
        r.record["ainf_profile"] = cand.ainf_info
    r.model, r.realisation, r.response, r.ainf = cand.model, realise_normalised(cand.model), cand.model.response, a
    r.extra.update({"kernel": kd, "norm": fdi.normalise(kd, settings.cost_space), "siso": new})
    if diagonal:
        r.record["passive"] = bool(cand.passive)


MIMO_ORDER_STEPS = 8


def _repair_mimo(results, cleaning, data, d, at_rest, settings) -> list:
    """Make the Hermitian part of the assembled K^ PSD, block by block (see :mod:`.mimo`).

    When the joint refit costs a coupling its R^2 threshold (which it met on its own), that
    coupling's order is raised by one and the block is repaired again (§4.7 item 2, order change).
    """
    fitted = {p: r for p, r in results.items() if r.status == "fitted" and r.model is not None}
    links = [(i, k) for (i, k) in fitted if i != k]
    if not links or not cleaning.omega.size:
        return []
    lo, hi = cleaning.omega.min(), cleaning.omega.max()
    grid = np.union1d(np.geomspace(lo / 100, hi * 100, passivity.GRID_POINTS // 2), data.omega)
    Bd = data.B - data.binf[None]
    diag_max = np.array([np.nanmax(np.abs(Bd[:, i, i])) if np.isfinite(Bd[:, i, i]).any() else 0.0
                         for i in range(d)])
    out = []
    for group in mimo.blocks(links, d):
        if len(group) < 2:
            continue
        local = {g: j for j, g in enumerate(group)}
        keys = [key for key in fitted if key[0] in local and key[1] in local]
        scale = np.array([1.0 / np.sqrt(diag_max[g]) if diag_max[g] > 0 else 0.0 for g in group])
        rec = {"dofs": [int(g) for g in group], "order_changes": []}
        for step in range(MIMO_ORDER_STEPS + 1):
            entries = [mimo.Entry([(local[i], local[k])] + ([(local[k], local[i])] if at_rest and i != k else []),
                                  fitted[(i, k)].model, fitted[(i, k)].extra["norm"], i == k) for i, k in keys]
            res = mimo.repair(entries, len(group), grid, scale)
            if res["params"] is None:
                break
            failing = []
            for key, p in zip(keys, res["params"]):
                r = fitted[key]
                q = fdi.quality(r.extra["kernel"], r.model.with_numerator(p))
                met_before = r.record["r2_A"] >= settings.r2[0] and r.record["r2_B"] >= settings.r2[1]
                # order changes for diagonal entries only: an off-diagonal entry that loses a little
                # of its R2 to the joint refit is reported, not raised to ever higher orders
                if key[0] == key[1] and met_before and not (q["r2_A"] >= settings.r2[0]
                                                            and q["r2_B"] >= settings.r2[1]):
                    failing.append(key)
            bumped = []
            if step < MIMO_ORDER_STEPS:
                for key in failing:
                    r = fitted[key]
                    old_n = r.record["order"]
                    # the next order that meets the thresholds on its own (as in the order loop)
                    for n in range(old_n + 1, min(settings.max_order, r.extra.get("max_order", settings.max_order)) + 1):
                        try:
                            cand = r.extra["fitter"](n)
                        except (np.linalg.LinAlgError, FloatingPointError, ValueError):
                            continue
                        if (cand.stable and cand.full_rank and (key[0] != key[1] or cand.passive)
                                and cand.meets(settings.r2, r.extra["siso"].order_rule)):
                            rec["order_changes"].append([[int(key[0]), int(key[1])], old_n, n])
                            _apply_candidate(r, cand, settings)
                            bumped.append(key)
                            break
            if not bumped:
                break
        rec.update({"rounds": res["rounds"], "min_eigenvalue_before": res["min_eigenvalue_before"],
                    "min_eigenvalue_after": res["min_eigenvalue_after"], "converged": res.get("converged", False)})
        if res["params"] is not None:
            for key, p in zip(keys, res["params"]):
                _update_model(fitted[key], fitted[key].model.with_numerator(p), settings)
        out.append(rec)
    return out


def _mimo_record(results, data, cleaning, d, states) -> dict:
    """min eigenvalue of the Hermitian part of K^(i omega) on an extended grid, raw relative to
    the largest diagonal and unit-scaled (each DOF by 1/sqrt(max B_ii)), with the data's."""
    if not cleaning.omega.size:
        return {"states": states}
    lo, hi = cleaning.omega.min(), cleaning.omega.max()
    grid = np.union1d(np.geomspace(lo / 100, hi * 100, MIMO_GRID_POINTS), data.omega)
    K = np.zeros((grid.size, d, d), complex)
    for (i, k), r in results.items():
        if r.response is not None:
            K[:, i, k] = r.response(grid)
    Bd = data.B - data.binf[None]
    diag_max = np.array([np.nanmax(np.abs(Bd[:, i, i])) if np.isfinite(Bd[:, i, i]).any() else 0.0
                         for i in range(d)])
    scale = passivity.unit_scale(diag_max)
    lam_raw = passivity.matrix_min_eigenvalue(K)
    lam = passivity.matrix_min_eigenvalue(K, scale)
    Bfin = np.nan_to_num(Bd)
    lam_data = passivity.matrix_min_eigenvalue(Bfin.astype(complex), scale)
    j = int(np.argmin(lam))
    return {"states": states, "grid": [float(grid.min()), float(grid.max()), int(grid.size)],
            "min_eigenvalue_relative": float(lam_raw.min() / (np.abs(np.real(np.diagonal(K, axis1=1, axis2=2))).max() or 1.0)),
            "min_eigenvalue_scaled": float(lam[j]), "omega_at_min": float(grid[j]),
            "data_min_eigenvalue_scaled": float(lam_data.min()),
            "data_omega_at_min": float(data.omega[int(np.argmin(lam_data))])}


# ---------------------------------------------------------------------------------------------
# the entry point
# ---------------------------------------------------------------------------------------------
VF_OPTIONS = ("target", "max_poles", "passivity", "points", "margin")


FDI_DEFAULTS = {"max_order": 20, "min_order": 2, "r2": 0.99, "couplings": "auto", "order_rule": "both",
                "order": None, "cost_space": "F", "iterations": fdi.SK_ITERATIONS, "mss_compat": False,
                "mimo_passivity": "repair"}


def fit(ds: xr.Dataset, method: str = "vf", *, max_order: int | None = None, min_order: int | None = None,
        r2=None, omega_range="auto", couplings=None, order_rule: str | None = None, order=None,
        cost_space: str | None = None, ainf: str = "auto", exclude_frequencies=None, detect_spikes: bool = True,
        significance=None, iterations: int | None = None, mss_compat: bool | None = None,
        mimo_passivity: str | None = None, **vf_options) -> xr.Dataset:
    """Identify the fluid-memory model of every coupling and forward speed; return a new dataset.

    method: ``"vf"`` (default): vector fitting with common poles per DOF group, orders and
        acceptance by the vessel's response (:mod:`.engine`; options ``target`` (default 0.02:
        2 % of each DOF's peak RAO), ``max_poles``, ``passivity`` (``"enforce"``/``"check"``),
        ``margin``, ``points``; ``ainf`` ``"auto"``/``"data"``/``"estimate"``; ``significance``:
        the response change below which a coupling is dropped, default 0.002; ``omega_range``,
        ``exclude_frequencies`` and ``detect_spikes`` as below).
        ``"fdi"``: Perez–Fossen FDI per coupling, R^2 order rule, or ``"hankel"`` (impulse
        response + Hankel-SVD realisation), for comparison; the options below.
    max_order, min_order: the order loop (n_max inclusive). r2: R^2 threshold for A and B
        (a number or a pair). order_rule: ``"both"`` (default) or ``"either"`` (MSS).
    omega_range: ``"auto"`` or (lo, hi) in rad/s; the automatic band still removes an erratic
        top end, wild points and irregular frequencies (``detect_spikes``).
    couplings: ``"auto"`` (all with data, negligible ones skipped), ``"all"`` (no significance
        test) or a list such as ``["3-3", "3-5"]`` / ``"Heave-Pitch"``.
    order: force one order (an int, or {label: order}). cost_space: ``"F"`` (K/s, default) or ``"K"``.
    ainf: ``"auto"`` (the dataset's A(inf) where finite, estimated elsewhere) or ``"estimate"``
        (withhold the dataset's value and estimate all). exclude_frequencies: user-given
        frequencies (rad/s) to drop; they replace the automatic detection.
    mss_compat: reproduce MSS's choices (either rule, whole band, no removal, no stabilisation or
        passivity repair, the c_{n-1} drop for unknown A(inf), the OrdMax + 1 quirk).
    mimo_passivity: ``"repair"`` (default: the assembled model's Hermitian part made positive
        semidefinite by a joint numerator refit, see :mod:`.mimo`) or ``"check"`` (report only).
    """
    given = {"max_order": max_order, "min_order": min_order, "r2": r2, "couplings": couplings,
             "order_rule": order_rule, "order": order, "cost_space": cost_space, "iterations": iterations,
             "mss_compat": mss_compat, "mimo_passivity": mimo_passivity}
    if method == "vf":
        unknown = set(vf_options) - set(VF_OPTIONS)
        if unknown:
            raise Hydro2VesselError(f"unknown fit option(s) {', '.join(sorted(unknown))} for method vf; "
                                    f"use {', '.join(VF_OPTIONS)} or the common ones")
        foreign = sorted(k for k, v in given.items() if v is not None)
        if foreign:
            # not silently ignored: the vf route chooses orders and couplings by the response
            raise Hydro2VesselError(f"option(s) {', '.join(foreign)} belong to methods fdi and hankel, not vf "
                                    "(vf raises its order until the response target holds: use target or max_poles)")
        return _fit_vf(ds, ainf=ainf, omega_range=omega_range, exclude_frequencies=exclude_frequencies,
                       detect_spikes=detect_spikes, significance=significance, **vf_options)
    if vf_options:
        known = set(VF_OPTIONS)
        raise Hydro2VesselError("; ".join(
            [f"option(s) {', '.join(sorted(set(vf_options) & known))} belong to method vf, not {method}"]
            * bool(set(vf_options) & known) +
            [f"unknown fit option(s) {', '.join(sorted(set(vf_options) - known))}"] * bool(set(vf_options) - known)))
    given = {k: (FDI_DEFAULTS[k] if v is None else v) for k, v in given.items()}
    max_order, min_order, r2, couplings = given["max_order"], given["min_order"], given["r2"], given["couplings"]
    order_rule, order, cost_space, iterations = given["order_rule"], given["order"], given["cost_space"], given["iterations"]
    mss_compat, mimo_passivity = given["mss_compat"], given["mimo_passivity"]
    if significance is None:
        significance = (prepare.EPS_DIAGONAL, prepare.EPS_OFF_DIAGONAL)
    if mimo_passivity not in ("repair", "check"):
        raise Hydro2VesselError(f"mimo_passivity must be 'repair' or 'check', not {mimo_passivity!r}")
    if method not in METHODS:
        raise Hydro2VesselError(f"unknown fit method {method!r}; use vf, fdi or hankel")
    r2 = (float(r2), float(r2)) if np.isscalar(r2) else tuple(float(v) for v in r2)
    if not (0 < min(r2) <= max(r2) < 1 + 1e-12):
        raise Hydro2VesselError(f"R2 thresholds must lie in (0, 1], not {r2}")
    if not 2 <= min_order <= max_order:
        raise Hydro2VesselError(f"orders must satisfy 2 <= min_order <= max_order (got {min_order}, {max_order})")
    settings = Settings(method="hankel" if method != "fdi" else "fdi", max_order=int(max_order),
                        min_order=int(min_order), r2=r2, omega_range=omega_range, couplings=couplings,
                        order_rule=order_rule, order=order, cost_space=cost_space, ainf=ainf,
                        exclude_frequencies=exclude_frequencies, detect_spikes=detect_spikes,
                        significance=tuple(significance), iterations=int(iterations), mss_compat=bool(mss_compat),
                        mimo_passivity=mimo_passivity)
    labels, pairs = prepare.coupling_labels(ds)
    dofs = [str(d) for d in ds[INFLUENCED].values]
    requested = parse_couplings(couplings, dofs)
    L, L_source = prepare.length_scale(ds)
    scale = prepare.dof_scale(ds, L)
    estimated_data = prepare.estimated_entries(ds)
    n_speeds = ds.sizes[SPEED]
    start = time.perf_counter()
    all_results, models, speed_records = [], [], []
    with _bar(ds, requested) as bar:
        for s in range(n_speeds):
            results, model, record = _speed(ds, s, settings, pairs, requested, estimated_data, scale, bar)
            all_results.append(results)
            models.append(model)
            speed_records.append(record)
    rep = {"method": METHODS[method], "settings": settings.as_dict(), "length_scale": [L, L_source],
           "speeds": speed_records, "time_s": time.perf_counter() - start,
           "hydro2vessel_version": __version__}
    return store(ds, all_results, models, rep, settings)


def _fit_vf(ds, *, ainf, omega_range, exclude_frequencies, detect_spikes, significance, **options):
    """The default route (:mod:`.engine`): every speed, the stored dataset (:mod:`.storage`)."""
    from .._blas import single_threaded_blas
    from . import engine, storage

    if ainf not in ("auto", "data", "estimate"):
        raise Hydro2VesselError(f"ainf must be auto, data or estimate, not {ainf!r}")
    vf = engine.Settings(ainf=ainf, **{k: v for k, v in options.items()})
    if significance is not None:
        vf.significance = float(np.atleast_1d(significance)[0])
    if vf.passivity not in ("enforce", "check"):
        raise Hydro2VesselError(f"passivity must be enforce or check, not {vf.passivity!r}")
    if not 0 < vf.target < 1:
        raise Hydro2VesselError(f"target must lie in (0, 1) (a fraction of each DOF's peak), not {vf.target}")
    # band and cleaning as the FDI route, every coupling requested; A(inf) chosen by the engine
    settings = Settings(method="fdi", omega_range=omega_range, couplings="all", ainf="auto",
                        exclude_frequencies=exclude_frequencies, detect_spikes=detect_spikes)
    labels, pairs = prepare.coupling_labels(ds)
    L, L_source = prepare.length_scale(ds)
    scale = prepare.dof_scale(ds, L)
    start = time.perf_counter()
    fits, records = [], []
    from ..progress import Progress

    bar = Progress(None, "fitting")
    try:
        with single_threaded_blas():
            for s in range(ds.sizes[SPEED]):
                prep = prepare_speed(ds, s, settings, pairs, "all", scale)
                f = engine.fit_speed(ds, s, prep, vf, bar)
                f.record["removed"] = prep.cleaning.removed if f.speed == 0 else f.record.pop("removed_at_speed")
                if not f.symmetric and f.speed == 0:
                    prep.data = prepare.speed_data(ds, s)       # the R^2 of each triangle against its own data
                f.record["couplings"] = _vf_coupling_records(f, prep, pairs)
                fits.append(f)
                records.append(f.record)
    finally:
        bar.close()
    rep = {"method": METHODS["vf"], "settings": {**vf.__dict__, "omega_range": omega_range},
           "length_scale": [L, L_source], "speeds": records, "time_s": time.perf_counter() - start,
           "converged": all(f.converged for f in fits), "hydro2vessel_version": __version__}
    return storage.store(ds, fits, rep, vf)


def _vf_coupling_records(f, prep, pairs) -> list:
    """One record per ordered pair (the FDI report's fields where they apply): status, order,
    R^2 of A and B of the model on the band (report only: the acceptance is the response), A_inf
    and its source, passivity of diagonal entries on a dense grid, group convergence."""
    from . import storage

    dofs = prep.dofs
    data = prep.data
    lo, hi = f.record["band"]
    w = data.omega[(data.omega >= lo) & (data.omega <= hi)]
    inband = (data.omega >= lo) & (data.omega <= hi)
    grid = np.geomspace(lo / 100, hi * 100, 2000)
    from .response import model_impedance

    K = model_impedance(np.concatenate([w, grid])[:, None], f.ainf, f.binf, f.restoring, f.model)[:, 0]
    Kw, Kg = K[:w.size], K[w.size:]
    groups = {jk: g for g in f.groups for jk in g.entries}
    out = []
    for i, k in pairs:
        key = (i, k) if (i, k) in f.statuses else (k, i)
        status = f.statuses.get(key, "not in the model")
        if f.symmetric and i > k and status == "fitted":
            status = f"copied from ({dofs[k]}, {dofs[i]})"
        rec = {"pair": [dofs[i], dofs[k]], "pair_label": f"{dofs[i]}-{dofs[k]}", "status": status,
               "diagonal": i == k}
        g = groups.get(key)
        if g is not None:
            num, den, a = storage.coupling_transfer_function(g.poles, g.fits[g.entries.index(key)].x, f.speed == 0)
            B, A = data.B[inband, i, k], data.A[inband, i, k]
            Bm, Am = Kw[:, i, k].real, Kw[:, i, k].imag / w
            rec.update({"order": int(len(den) - 1), "r2_A": fdi.r_squared(A, Am), "r2_B": fdi.r_squared(B, Bm),
                        "converged": bool(g.record.get("converged")), "stable": bool(np.all(a.real < 0)),
                        "ainf": float(f.ainf[i, k]),
                        "ainf_source": "estimated:vf" if f.ainf_estimated[i, k] else "computed",
                        "group": [dofs[x] for x in g.dofs], "poles": a})
            if i == k:
                scale = float(np.abs(B).max()) or 1.0
                rec["passivity_margin"] = float((Kg[:, i, i].real - (f.binf[i, i] if f.speed else 0.0)).min() / scale)
                rec["passive"] = rec["passivity_margin"] >= -1e-6
        out.append(rec)
    return out


class _bar:
    """Progress over couplings (a bar on a terminal only); each speed adds its couplings."""

    def __init__(self, ds, requested):
        from ..progress import Progress

        self.bar = Progress(0, "fitting")

    def __enter__(self):
        return self.bar

    def __exit__(self, *exc):
        self.bar.close()


# ---------------------------------------------------------------------------------------------
# storage
# ---------------------------------------------------------------------------------------------
COUPLING = "coupling"
POWER = "model_power"
ROOT = "model_root"


def store(ds: xr.Dataset, all_results: list, models: list, rep: dict, settings: Settings) -> xr.Dataset:
    """The fitted dataset: the MIMO model per speed (:func:`store_state_space`) and per coupling
    (forward_speed, coupling) order, status, R^2, stability and passivity flags (int8), A(inf)
    used, coefficients (ascending powers of s), poles and zeros; the JSON report in the
    ``radiation_model_report`` attribute; estimated A(inf) written into
    ``added_mass_infinite_frequency`` (conventions §11)."""
    out = ds.drop_vars([v for v in ds.data_vars if str(v).startswith("radiation_model")] +
                       [c for c in (COUPLING, POWER, ROOT, "coupling_influenced_dof", "coupling_radiating_dof")
                        if c in ds.coords], errors="ignore")
    method = rep["method"]
    out = store_state_space(out, models, method)
    labels, pairs = prepare.coupling_labels(ds)
    dofs = [str(d) for d in ds[INFLUENCED].values]
    n_s, n_c = len(all_results), len(pairs)
    max_n = max([r.record.get("order", 0) or 0 for res in all_results for r in res.values()] + [1])
    order = np.zeros((n_s, n_c), np.int32)
    status = np.empty((n_s, n_c), dtype=object)
    f = lambda: np.full((n_s, n_c), np.nan)  # noqa: E731
    r2A, r2B, margin, ainf_used, ainf_kk, wlo, whi, kappa, omega_n = f(), f(), f(), f(), f(), f(), f(), f(), f()
    stable, passive, converged, estimated = (np.zeros((n_s, n_c), np.int8) for _ in range(4))
    num, den = np.zeros((n_s, n_c, max_n + 1)), np.zeros((n_s, n_c, max_n + 1))
    num_n, den_n = np.full((n_s, n_c, max_n + 1), np.nan), np.full((n_s, n_c, max_n + 1), np.nan)
    poles = np.full((n_s, n_c, max_n), np.nan + 0j)
    zeros = np.full((n_s, n_c, max_n), np.nan + 0j)
    for s, res in enumerate(all_results):
        for c, pair in enumerate(pairs):
            r = res[pair]
            src = res[(pair[1], pair[0])] if r.status.startswith("copied") else r
            srec = src.record
            status[s, c] = r.status
            empty = src.realisation is None
            stable[s, c] = 1 if empty else int(bool(srec.get("stable")))
            margin_v = srec.get("passivity_margin")
            passive[s, c] = 1 if empty else int(margin_v is not None and margin_v >= -passivity.TOLERANCE)
            if empty:
                continue
            order[s, c] = srec["order"]
            converged[s, c] = int(bool(srec.get("converged")))
            r2A[s, c], r2B[s, c] = srec.get("r2_A", np.nan), srec.get("r2_B", np.nan)
            margin[s, c] = margin_v
            ainf_used[s, c], ainf_kk[s, c] = src.ainf, src.ainf_kk
            estimated[s, c] = int(src.ainf_estimated)
            wlo[s, c], whi[s, c] = srec["band"]
            nn, dd = np.asarray(srec["numerator"], float), np.asarray(srec["denominator"], float)
            num[s, c, :nn.size], den[s, c, :dd.size] = nn, dd
            if src.model is not None:
                m = src.model
                num_n[s, c, :m.p.size + 1] = np.concatenate([[0.0], m.p])
                den_n[s, c, :m.q.size] = m.q
                kappa[s, c], omega_n[s, c] = m.kappa, m.omega_n
            p = np.asarray(srec["poles"], complex)
            z = np.asarray(srec["zeros"], complex)
            poles[s, c, :p.size] = p
            zeros[s, c, :z.size] = z
    dims = (SPEED, COUPLING)
    coords = {COUPLING: (COUPLING, np.asarray(labels, dtype=object), {"long_name": "coupling influenced-radiating DOF"}),
              "coupling_influenced_dof": (COUPLING, np.asarray([dofs[i] for i, _ in pairs], dtype=object),
                                          {"long_name": "influenced DOF of the coupling"}),
              "coupling_radiating_dof": (COUPLING, np.asarray([dofs[k] for _, k in pairs], dtype=object),
                                         {"long_name": "radiating DOF of the coupling"}),
              POWER: (POWER, np.arange(max_n + 1, dtype=np.int32), {"long_name": "power of s of the coefficient"}),
              ROOT: (ROOT, np.arange(max_n, dtype=np.int32), {"long_name": "root index"})}
    out = out.assign_coords({k: xr.Variable(*v) for k, v in coords.items()})

    def put(name, dims_, values, long_name, units="1"):
        out["radiation_model_" + name] = xr.Variable(dims_, values, {"long_name": long_name, "units": units})

    put("order", dims, order, "model order n (number of states of the SISO model; 0: no model)")
    put("status", dims, status, "fitted, copied from (k, i), skipped: negligible, no data, not requested, failed")
    put("r2_A", dims, r2A, "R^2 of the added mass on the fitted band")
    put("r2_B", dims, r2B, "R^2 of the damping on the fitted band")
    put("passivity_margin", dims, margin, "min over the extended grid of Re K^(i omega) / max B (negative: violation; "
                                          "off-diagonal entries need not be positive)")
    put("stable", dims, stable, "1 if all poles have Re < 0 (a zero model counts as stable)")
    put("passive", dims, passive, "1 if Re K^(i omega) >= -1e-6 max B on the extended grid")
    put("converged", dims, converged, "1 if an order met the R^2 rule, stable and (diagonal) passive")
    put("added_mass_infinite_frequency", dims, ainf_used, "A(inf) used for this coupling",
        "SI (see units_by_block)")
    put("ainf_estimated", dims, estimated, "1 if A(inf) was estimated by the identification")
    put("ainf_kramers_kronig", dims, ainf_kk, "Kramers-Kronig estimate of A(inf) (diagnostic)",
        "SI (see units_by_block)")
    put("omega_min", dims, wlo, "lowest frequency used", "rad s-1")
    put("omega_max", dims, whi, "highest frequency used", "rad s-1")
    put("numerator", dims + (POWER,), num, "N(s) of K = N/D, ascending powers of s (N[0] = 0 for FDI)",
        "SI: N/D has the units of damping")
    put("denominator", dims + (POWER,), den, "D(s) of K = N/D, monic, ascending powers of s", "s-(n-m)")
    put("numerator_normalised", dims + (POWER,), num_n,
        "s~ P~(s~), ascending powers of s~ = s/omega_n: K = kappa s~ P~/Q~ (FDI)")
    put("denominator_normalised", dims + (POWER,), den_n, "Q~(s~), monic, ascending powers of s~ (FDI)")
    put("amplitude_scale", dims, kappa, "kappa of the normalised model", "SI (see units_by_block of damping)")
    put("frequency_scale", dims, omega_n, "omega_n of the normalised model", "rad s-1")
    put("poles", dims + (ROOT,), poles, "poles of K (NaN padded)", "rad s-1")
    put("zeros", dims + (ROOT,), zeros, "finite zeros of K, the one at s = 0 included (NaN padded)", "rad s-1")
    dsm.set_attrs(out, **{report.REPORT_ATTR: report.dumps(rep),
                          "radiation_model_settings": report.dumps(settings.as_dict())})
    _store_ainf(out, all_results, pairs, labels, rep, settings)
    n_fit = sum(1 for res in all_results for r in res.values() if r.status == "fitted")
    dsm.add_history(out, f"fluid-memory models identified ({rep['method']}): {n_fit} coupling fit(s) over "
                         f"{len(all_results)} forward speed(s), {rep['time_s']:.3g} s")
    return out


def _store_ainf(out, all_results, pairs, labels, rep, settings):
    """Estimated A(inf) into ``added_mass_infinite_frequency`` with its source and settings."""
    est = [(s, i, k, r) for s, res in enumerate(all_results) for (i, k), r in res.items() if r.ainf_estimated]
    if not est:
        return
    d = out.sizes[INFLUENCED]
    if "added_mass_infinite_frequency" in out:
        var = out["added_mass_infinite_frequency"].transpose(SPEED, INFLUENCED, dsm.RADIATING)
        values = np.array(var.values, float)
    else:
        values = np.full((out.sizes[SPEED], d, d), np.nan)
    before = np.isfinite(values)
    source = "estimated:fdi" if settings.method == "fdi" else "estimated:kramers-kronig"
    for s, i, k, r in est:
        values[s, i, k] = r.ainf
    # negligible couplings of an estimated matrix: the Kramers-Kronig value (0 for exact zeros)
    for s, res in enumerate(all_results):
        for (i, k), r in res.items():
            if not np.isfinite(values[s, i, k]) and r.status.startswith("skipped"):
                values[s, i, k] = _kk_value(out, s, i, k)
    out["added_mass_infinite_frequency"] = xr.Variable((SPEED, INFLUENCED, dsm.RADIATING), values,
                                                       dsm.variable_attrs("added_mass_infinite_frequency"))
    computed_kept = bool((before & np.isfinite(values)).any()) and settings.ainf != "estimate"
    out.attrs["added_mass_infinite_frequency_source"] = (source if not computed_kept else
                                                         f"computed; {source} where the source had none")
    estimator = {"method": "profile over A_inf of the SK cost (fluid-memory.md 5.1)" if settings.method == "fdi"
                 else "Kramers-Kronig median (fluid-memory.md 5.2)",
                 "settings": settings.as_dict(),
                 "entries": {labels[pairs.index((i, k))] + (f"@U{s}" if out.sizes[SPEED] > 1 else ""): r.ainf
                             for s, i, k, r in est}}
    dsm.set_attrs(out, added_mass_infinite_frequency_estimator=report.dumps(estimator))


def _kk_value(out, s, i, k) -> float:
    data = prepare.speed_data(out, s)
    a, b = data.A[:, i, k], data.B[:, i, k] - data.binf[i, k]
    ok = np.isfinite(a) & np.isfinite(b)
    if ok.sum() < 4:
        return 0.0
    return ainf_estimate(data.omega[ok], a[ok], b[ok])["ainf"]
