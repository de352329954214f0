"""The default identification (``method="vf"``): the radiation impedance of one forward speed fitted
by vector fitting with common poles per DOF group, accepted by the vessel's response.

Model (one structure for every speed; ``fluid-memory.md`` §10.1, §13):

    H^(s) = s A_inf + B_inf + E / s + K~(s),      K~(s) = sum_p R_p / (s - a_p)  (strictly proper)

* U = 0: B_inf = 0, E = 0, K~(0) = 0 (a linear constraint on the residues), R_p symmetric
  (reciprocity: the upper triangle is fitted and copied) — unless the data's asymmetry alone moves
  the response beyond the group margin: then the full matrix (both triangles, residues
  unconstrained, passive in its Hermitian part), kept when it is sound, else the symmetric fit.
  A_inf from the data, or estimated with the memory (the s-term of the fit) where the source has
  none, where the data are Kramers-Kronig-inconsistent (``ainf="auto"``) or on request
  (``ainf="estimate"``).
* U > 0: A_inf(U), B_inf(U) and E_U are identified with the memory (VF's s, constant and 1/s
  terms), K~_U(0) is free. Nothing at speed is symmetric; every entry with data is fitted.

Steps for one speed: the band and the cleaned data (``fluid-memory.md`` §3.3–3.4, shared with the
FDI route); the response problem (:mod:`.response`) built from those data; response-sensitivity
weights w_jk(omega) (fraction of any DOF's peak response per unit error of H_jk); couplings whose
removal changes no response by 0.2 % of its peak are dropped (never the diagonal of a DOF with
restoring); DOF groups = connected components of the kept couplings; per group the number of
poles is raised until the response error of every DOF (other groups at their data) is below
``margin * target``; the group is realised (Gilbert), its passivity tested exactly at rest
(:func:`.passivity.hermitian_test`) and enforced by a weighted residue perturbation
(:func:`enforce_passivity`); if that costs the target, the next order is tried.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from ..dataset import DIRECTION, INFLUENCED, OMEGA, RADIATING
from ..transforms import dataset_encounter_frequency
from . import passivity, vectorfit
from .kramers_kronig import ainf_estimate
from .response import TARGET, ResponseProblem, build_problem
from .vectorfit import Terms

SIGNIFICANCE = 0.002          # a coupling is dropped when removing it moves no response by 0.2 %
MARGIN = 0.5                  # a group is accepted at MARGIN * target (the groups' errors add up)
MAX_POLES = 40
WEIGHT_FLOOR = 0.05           # an error of 5 % of an entry's magnitude counts like a target-size response error
COUPLING_NOISE = 1e-3          # a coupling below 0.1 % of its diagonal partners is numerical noise
KK_INCONSISTENT = 0.1         # |A_inf(KK) - A_inf| > 10 % of the range of A: estimate A_inf


@dataclass(kw_only=True)
class Settings:
    target: float = TARGET
    margin: float = MARGIN
    max_poles: int = MAX_POLES
    min_poles: int = 2
    ainf: str = "auto"
    significance: float = SIGNIFICANCE
    weight_floor: float = WEIGHT_FLOOR
    relocations: int = vectorfit.RELOCATIONS
    passivity: str = "enforce"      # "enforce" | "check"
    points: int = 1000


@dataclass
class GroupModel:
    dofs: list                      # global DOF indices
    entries: list                   # (j, k) global, j <= k at rest
    poles: np.ndarray
    fits: list                      # vectorfit.EntryFit per entry
    terms: list
    record: dict = field(default_factory=dict)
    symmetric: bool = True          # at rest and reciprocal: entries j <= k, copied to (k, j)

    def model_residues(self, d: int) -> np.ndarray:
        """R_p (P, d, d) of the model: symmetric copies when the group is reciprocal."""
        return self.residue_matrices(d) if self.symmetric else self.residue_matrices_general(d)

    def residue_matrices(self, d: int) -> np.ndarray:
        """R_p (P, d, d) complex in global DOF indices, symmetric (entries j <= k at rest)."""
        R = self.residue_matrices_general(d)
        for j, k in self.entries:
            R[:, k, j] = R[:, j, k]
        return R

    def residue_matrices_general(self, d: int) -> np.ndarray:
        """R_p (P, d, d) with only the fitted entries (every (j, k) at speed)."""
        R = np.zeros((self.poles.size, d, d), complex)
        for (j, k), f in zip(self.entries, self.fits):
            R[:, j, k] = vectorfit.residues(self.poles, f.x)
        return R


# ---------------------------------------------------------------------------------------------
# realisation
# ---------------------------------------------------------------------------------------------
def realise(poles: np.ndarray, R: np.ndarray, rtol: float = 1e-12) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Real state space (A, B, C) of sum_p R_p / (s - a_p), R (P, d, d) complex, poles in
    :func:`vectorfit.sort_poles` order (pairs adjacent): one state per singular value of each
    residue matrix (Gilbert), 2 per complex pair."""
    d = R.shape[1]
    blocks_A, blocks_B, blocks_C = [], [], []
    p = 0
    while p < poles.size:
        a = poles[p]
        U, S, Vh = np.linalg.svd(R[p])
        r = int(np.sum(S > rtol * max(S.max(), 1e-300))) if S.size else 0
        if r:
            root = np.sqrt(S[:r])
            Cc, Bc = U[:, :r] * root, root[:, None] * Vh[:r]       # balanced: |B row| = |C column|
            if a.imag == 0:
                blocks_A.append(a.real * np.eye(r))
                blocks_B.append(Bc.real)
                blocks_C.append(Cc.real)
            else:
                I = np.eye(r)
                blocks_A.append(np.block([[a.real * I, -a.imag * I], [a.imag * I, a.real * I]]))
                blocks_B.append(np.vstack([Bc.real, Bc.imag]))
                blocks_C.append(2.0 * np.hstack([Cc.real, -Cc.imag]))
        p += 1 if a.imag == 0 else 2
    if not blocks_A:
        return np.zeros((0, 0)), np.zeros((0, d)), np.zeros((d, 0))
    from scipy.linalg import block_diag

    return block_diag(*blocks_A), np.vstack(blocks_B), np.hstack(blocks_C)


def stack(models: list, d: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Block-diagonal union of realisations (A, B, C) that act on all d DOFs."""
    from scipy.linalg import block_diag

    models = [m for m in models if m[0].shape[0]]
    if not models:
        return np.zeros((0, 0)), np.zeros((0, d)), np.zeros((d, 0))
    return (block_diag(*[m[0] for m in models]), np.vstack([m[1] for m in models]),
            np.hstack([m[2] for m in models]))


def _sample_weights(sens: np.ndarray, F: np.ndarray, entries, target: float, floor: float):
    """Weights (N, m) of the fit samples: the response sensitivity S (N, d, d) of each
    entry, plus a floor that makes an error of ``floor`` of the entry's scale anywhere count like
    a response error of ``target`` (nothing may drift where the response is insensitive: the
    simulation sees the whole kernel). The scale of an off-diagonal entry is that of its two
    diagonal partners, sqrt(max|F_jj| max|F_kk|), so that numerical noise is never fitted
    closely."""
    own = {jk: float(np.abs(F[:, e]).max()) for e, jk in enumerate(entries)}
    cols = []
    for j, k in entries:
        w = np.maximum(sens[:, j, k], sens[:, k, j])
        scale = np.sqrt(own.get((j, j), 0.0) * own.get((k, k), 0.0)) if j != k else own[(j, k)]
        scale = scale if scale > 0 else own[(j, k)]
        cols.append(w + (target / (floor * scale) if scale > 0 else 0.0))
    return np.stack(cols, axis=1)


def _ainf_plan(ds_prep, settings, entries):
    """Per entry: (A_inf of the fixed variant, estimated?, note). The data's value where it has
    one and it is Kramers-Kronig-consistent with A and B; the Kramers-Kronig estimate otherwise
    (no A_inf in the data, or an inconsistent one with ``ainf="auto"``). ``ainf="estimate"`` fits
    only the joint variant (A_inf identified with the memory); ``"auto"`` tries it after the fixed
    one."""
    data = ds_prep.data
    plan = {}
    for j, k in entries:
        a = data.ainf[j, k]
        kk = _ainf_guess(data, j, k)
        if not np.isfinite(a):
            plan[(j, k)] = (kk, True, "estimated: the data have no A_inf (Kramers-Kronig, or with the memory)")
            continue
        if settings.ainf == "auto" and j == k:
            span = float(np.nanmax(data.A[:, j, k]) - np.nanmin(data.A[:, j, k]))
            if span > 0 and abs(kk - a) > KK_INCONSISTENT * span:
                plan[(j, k)] = (kk, True, f"estimated: the data's A_inf {a:.5g} is Kramers-Kronig-inconsistent "
                                f"with A and B (estimate {kk:.5g}, {abs(kk - a) / span:.0%} of the range of A)")
                continue
        plan[(j, k)] = (a, False, "data")
    # an off-diagonal entry whose diagonal partner is estimated is estimated too (one model)
    for j, k in entries:
        if j != k and not plan[(j, k)][1] and (plan.get((j, j), (0, False))[1] or plan.get((k, k), (0, False))[1]):
            plan[(j, k)] = (_ainf_guess(data, j, k), True, "estimated with its diagonal partners")
    if settings.ainf == "estimate":
        plan = {jk: (v, True, "estimated with the memory (on request)") for jk, (v, _, _) in plan.items()}
    return plan


MAX_REMOVED = 0.10         # more removed frequencies than this: the detector is not trusted


def _jsonable_ptest(p):
    return {k: v for k, v in p.items() if k not in ("intervals_raw",)}


def _restoring(ds, s, i):
    total = 0.0
    for name in ("hydrostatic_stiffness", "hydrostatic_stiffness_additional", "external_stiffness"):
        if name in ds:
            v = ds[name]
            v = v.isel(forward_speed=s) if "forward_speed" in v.dims else v
            vals = np.nan_to_num(np.asarray(v.values, float))
            while vals.ndim > 2:
                vals = vals.reshape((-1,) + vals.shape[-2:])[0]
            total += vals[i, i]
    return total


def _ainf_guess(data, j, k):
    A = data.A[:, j, k]
    B = data.B[:, j, k]
    ok = np.isfinite(A) & np.isfinite(B)
    if ok.sum() >= 6:
        return float(ainf_estimate(data.omega[ok], A[ok], B[ok])["ainf"])
    return float(A[ok][-1]) if ok.any() else 0.0


def _unit_scale(data) -> np.ndarray:
    """1/sqrt(max B_ii) per DOF (0 where a DOF has no damping): the unit-consistent scaling of
    the passivity test."""
    return passivity.unit_scale(np.nan_to_num(np.abs(np.diagonal(data.B, axis1=1, axis2=2))).max(axis=0))


def _components(pairs, d) -> list:
    parent = list(range(d))

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    used = set()
    for j, k in pairs:
        used |= {j, k}
        parent[find(j)] = find(k)
    groups: dict = {}
    for a in sorted(used):
        groups.setdefault(find(a), []).append(a)
    return [sorted(g) for g in groups.values()]


# ---------------------------------------------------------------------------------------------
# one forward speed
# ---------------------------------------------------------------------------------------------
SAMPLES = 300              # fit samples at rest: every k-th response-grid point (k = points // SAMPLES)
SWITCH_POLES = 12          # ainf="auto": beyond this many poles with the data's A_inf, estimate it


@dataclass
class SpeedFit:
    """The outcome of one forward speed."""

    speed: float
    ainf: np.ndarray                # (d, d) A_inf the model uses
    binf: np.ndarray                # (d, d) B_inf (0 at rest)
    restoring: np.ndarray           # (d, d) E (0 at rest)
    ainf_estimated: np.ndarray      # (d, d) bool
    model: tuple                    # (A_r, B_r, C_r) of K~
    groups: list
    problem: ResponseProblem
    errors: np.ndarray              # (cases, d)
    statuses: dict                  # (j, k) -> status text
    passivity: dict
    converged: bool
    record: dict
    symmetric: bool = True          # the model is reciprocal (at rest, unless the data are not)


@dataclass
class Samples:
    """The fit samples of one speed: oscillation frequencies x (N,) > 0, the data's radiation
    impedance H (N, d, d) = B + i x A and the response-sensitivity weights S (N, d, d)."""

    x: np.ndarray
    H: np.ndarray
    S: np.ndarray
    data: np.ndarray | None = None      # (N,) bool: samples that are data points (not interpolated)


def _rest_samples(prob: ResponseProblem, sens, data_omega, symmetric: bool = True) -> Samples:
    """At rest the samples are every k-th point of the response grid (plus the points nearest to
    the data frequencies): the reference of the metric is that grid. The data's symmetric part
    (reciprocity, fluid-memory P12), or the data as they are when their asymmetry matters."""
    n = prob.omega.size
    stride = max(1, n // SAMPLES)
    idx = np.union1d(np.arange(0, n, stride), np.clip(np.searchsorted(prob.omega, data_omega), 0, n - 1))
    H = prob.H_data[idx, 0]
    return Samples(prob.omega[idx], 0.5 * (H + np.swapaxes(H, 1, 2)) if symmetric else H.copy(), sens[idx, 0])


def _speed_samples(ds, s, prob: ResponseProblem, sens, band) -> Samples:
    """At U > 0: heading-dependent coefficients give one sample per data point at its |w_e|
    (pooled over headings); heading-independent ones are sampled on a grid of oscillation
    frequencies. The weight of a sample is the largest sensitivity, over the headings, at that
    |w_e| (interpolated along each heading's grid)."""
    from .response import _interp_rows, _per_heading, _speed_slice

    A = _speed_slice(ds["added_mass"], s)
    B = _speed_slice(ds["radiation_damping"], s)
    omega = np.asarray(ds[OMEGA].values, float)
    d = ds.sizes[INFLUENCED]
    if _per_heading(A) and _per_heading(B):
        Av = A.transpose(OMEGA, DIRECTION, INFLUENCED, RADIATING).values
        Bv = B.transpose(OMEGA, DIRECTION, INFLUENCED, RADIATING).values
        we = np.abs(_encounter(ds, s))                               # (n_omega, n_beta)
        x = we.ravel()
        H = (Bv + 1j * we[..., None, None] * Av).reshape(-1, d, d)
        ok = (x >= band[0]) & (x <= band[1])
        order = np.argsort(x[ok])
        x, H = x[ok][order], np.nan_to_num(H[ok][order])
    else:
        points = omega[(omega >= band[0]) & (omega <= band[1])]
        x = np.union1d(np.linspace(band[0], band[1], SAMPLES), points)
        Av = A.transpose(OMEGA, ..., INFLUENCED, RADIATING).values.reshape(omega.size, -1, d, d).mean(axis=1)
        Bv = B.transpose(OMEGA, ..., INFLUENCED, RADIATING).values.reshape(omega.size, -1, d, d).mean(axis=1)
        H = np.nan_to_num(_interp_rows(omega, Bv, x) + 1j * x[:, None, None] * _interp_rows(omega, Av, x))
    S = np.zeros((x.size, d * d))
    for c in range(prob.omega_e.shape[1]):
        we = np.abs(prob.omega_e[:, c])
        ok = prob.valid[:, c]
        if ok.sum() < 2:
            continue
        order = np.argsort(we[ok])
        wsorted = we[ok][order]
        vals = sens[ok][order][:, c if sens.shape[1] > 1 else 0].reshape(wsorted.size, -1)
        for q in range(vals.shape[1]):
            S[:, q] = np.maximum(S[:, q], np.interp(x, wsorted, vals[:, q], left=0.0, right=0.0))
    is_data = np.isin(x, points) if not (_per_heading(A) and _per_heading(B)) else np.ones(x.size, bool)
    return Samples(x, H, S.reshape(x.size, d, d), is_data)


def _encounter(ds, s) -> np.ndarray:
    """Signed encounter frequency (n_omega, n_beta) of speed index s (conventions §6.3)."""
    return dataset_encounter_frequency(ds).values[s]


def _grid_values(prob: ResponseProblem, gm: GroupModel) -> np.ndarray:
    """The group's model on the response grid (n, hz, m), conjugated where w_e < 0."""
    we = prob.omega_e
    vals = vectorfit.evaluate(1j * np.abs(we).ravel(), gm.poles, gm.fits)
    vals = np.where((we.ravel() < 0)[:, None], np.conj(vals), vals)
    return vals.reshape(we.shape + (len(gm.entries),))


def _group_H(prob, base_H, gm: GroupModel, symmetric: bool):
    """The impedance on the response grid with the group's entries replaced by its model."""
    H = base_H.copy()
    vals = _grid_values(prob, gm)
    for e, (j, k) in enumerate(gm.entries):
        H[:, :, j, k] = vals[:, :, e]
        if symmetric:
            H[:, :, k, j] = vals[:, :, e]
    return H


def _replace(prob, H, pairs, values, symmetric):
    """H with entries replaced by their constant terms, values[(j, k)] = (A_inf, B_inf, E):
    i w A_inf + B_inf + E / (i w) on the response grid."""
    H = H.copy()
    s = 1j * prob.omega_e
    for j, k in pairs:
        a, b, e = values.get((j, k), (0.0, 0.0, 0.0))
        v = s * a + b + (e / s if e else 0.0)
        H[:, :, j, k] = v
        if symmetric:
            H[:, :, k, j] = v
    return H


def fit_speed(ds: xr.Dataset, s: int, prep, settings: Settings, bar=None, reciprocal=None) -> SpeedFit:
    """Fit one forward speed. ``prep`` is :func:`identification.prepare_speed`'s result with
    every coupling requested (band, cleaned data; A and B symmetrised at rest).

    At rest the model is symmetric (reciprocity). When that model misses the target and the data's
    asymmetry alone moves the response by more than a tenth of it, the full matrix is fitted too
    (both triangles, passive in its Hermitian part) and the better sound one (passive and stable,
    then the lower response error) kept. ``reciprocal``: True or False forces the choice."""
    first = _fit_speed(ds, s, prep, settings, bar, True if reciprocal is None else reciprocal)
    asymmetry = first.record.get("reciprocity_response_error") or 0.0
    if reciprocal is not None or first.speed != 0 or first.converged or asymmetry <= 0.1 * settings.target:
        return first
    lowest, at, share = data_damping_definiteness(prep.data)
    if reciprocal is None and share >= NOT_PASSIVE_SHARE:
        first.record["notes"].append(
            f"the data are not passive: the Hermitian part of B(w) (unit-scaled) is indefinite beyond "
            f"{DATA_NOT_PASSIVE:g} at {share:.0%} of the frequencies (down to {lowest:.3g} of the largest damping at "
            f"{at:.3g} rad/s), so no passive model can follow them; no full-matrix fit is tried "
            "(fluid-memory.md §10.1)")
        return first
    full = _fit_speed(ds, s, prep, settings, bar, False)

    def sound(f):
        return bool(f.passivity.get("passive")) and bool(f.passivity.get("vessel", {}).get("stable", True))

    keep_full = (sound(full), -full.record["response_error_max"]) > (sound(first), -first.record["response_error_max"])
    chosen, other = (full, first) if keep_full else (first, full)
    chosen.record["alternative_fit"] = {"symmetric": other.symmetric, "converged": other.converged,
                                        "response_error_max": other.record["response_error_max"],
                                        "passive": bool(other.passivity.get("passive")),
                                        "stable": bool(other.passivity.get("vessel", {}).get("stable", True)),
                                        "states": other.record["states"]}
    chosen.record["notes"].append(
        f"the symmetric fit missed the target ({first.record['response_error_max']:.2%}); the full-matrix fit "
        f"{'met' if full.converged else 'missed'} it ({full.record['response_error_max']:.2%}, "
        f"{'passive' if full.passivity.get('passive') else 'NOT passive'}, "
        f"{'stable' if full.passivity.get('vessel', {}).get('stable', True) else 'NOT stable'}): "
        f"the {'full-matrix' if keep_full else 'symmetric'} fit is kept")
    return chosen


DATA_NOT_PASSIVE = 1e-2    # of the largest (unit-scaled) damping: data this far from passive cannot be followed
NOT_PASSIVE_SHARE = 0.1    # ... at this share of the frequencies (not an isolated irregular-frequency glitch)


def data_damping_definiteness(data) -> tuple[float, float, float]:
    """(smallest eigenvalue of the Hermitian part of the data's B(w), unit-scaled so that the largest
    diagonal damping is 1; the frequency where it occurs; the share of the frequencies where it is
    below -DATA_NOT_PASSIVE). Radiated power is v^T B v >= 0 for every motion v, so systematically
    negative values mean data no passive model can reproduce."""
    B = np.nan_to_num(np.asarray(data.B, float))
    scale = _unit_scale(data)
    Bs = B * scale[None, :, None] * scale[None, None, :]
    lam = np.linalg.eigvalsh((Bs + np.swapaxes(Bs, 1, 2)) / 2)[:, 0]
    j = int(np.argmin(lam))
    return float(lam[j]), float(np.asarray(data.omega)[j]), float(np.mean(lam < -DATA_NOT_PASSIVE))


def _fit_speed(ds: xr.Dataset, s: int, prep, settings: Settings, bar=None, reciprocal=None) -> SpeedFit:
    from .response import model_impedance

    start = time.perf_counter()
    data = prep.data
    dofs = prep.dofs
    d = len(dofs)
    at_rest = data.speed == 0
    omega_data = data.omega
    notes = list(data.notes)
    heading_dependent = DIRECTION in ds["added_mass"].dims
    speed_removed = []
    if at_rest:
        band = (float(prep.cleaning.omega.min()), float(prep.cleaning.omega.max()))
        band_note = prep.cleaning.band_note
        trusted = lambda r: r["reason"].startswith(("lonely", "negative damping"))  # noqa: E731
        lonely = [r for r in prep.cleaning.removed if trusted(r)]
        flagged = {round(r["omega"], 12) for r in prep.cleaning.removed if not trusted(r)}
        n_band = int(((omega_data >= band[0]) & (omega_data <= band[1])).sum())
        if len(flagged) > MAX_REMOVED * n_band:
            # fluid-memory 3.4 step 6: so many flags mean the detector misreads the data, not wild
            # points (a lonely end point and negative damping are confident findings: removed)
            notes.append(f"the wild-point detection flagged {len(flagged)} of {n_band} frequencies (more than "
                         f"{MAX_REMOVED:.0%}): not removed; check the data, or give exclude_frequencies")
            prep.cleaning.removed = lonely
            labels = [f"{prep.dofs[j]}-{prep.dofs[k]}" for j, k in prep.to_fit]
            prep.cleaning.keep[:] = True
            for r in lonely:
                col = np.argmin(np.abs(prep.cleaning.omega - r["omega"]))
                rows = slice(None) if r["coupling"] == "all" else [labels.index(r["coupling"])]
                prep.cleaning.keep[rows, col] = False
        keep = _keep_mask(prep, omega_data, band, d, True)
        from .prepare import dof_scale, length_scale

        low = _kk_inconsistent_lowest(data, band, keep, dofs, dof_scale(ds, length_scale(ds)[0]))
        if low is not None:
            # fluid-memory 3.4 step 8: the point leaves the band (and the comparison)
            if low["record"] not in prep.cleaning.removed:
                prep.cleaning.removed.append(low["record"])
            band = (float(omega_data[low["index"] + 1]), band[1])
        # the reference is the data as they are; the fit targets their symmetric part (reciprocity)
        prob = build_problem(ds, s, band, points=settings.points, keep=keep)
    elif not heading_dependent:
        # the wild-point detection reads the speed terms' 1/w^2 rise as glitches: not used at speed
        inside = omega_data[(omega_data >= prep.omega.min()) & (omega_data <= prep.omega.max())]
        # a lonely end point (fluid-memory 3.4; spikes._lonely_ends: the grid gap alone decides at
        # speed) cannot be interpolated linearly towards its neighbour when A carries U^2/w^2 terms
        from .spikes import _lonely_ends

        lonely = _lonely_ends(inside, np.ones(inside.size, bool))
        speed_removed = [{"omega": float(w), "coupling": "all",
                          "reason": "lonely end point (grid gap): outside the band at speed"} for w in inside[lonely]]
        inside = inside[~lonely]
        band, band_note = (float(inside.min()), float(inside.max())), None
        notes.append("at speed the data are used as they are (no wild-point or irregular-frequency detection)")
        prob = build_problem(ds, s, band, points=settings.points)
    else:
        # the samples of every heading pooled on |w_e|: the band is that of the oscillation
        # frequencies; the cleaning of the beta = 90 deg block does not apply to the others
        we = np.abs(_encounter(ds, s))
        band, band_note = (float(max(we.min(), 1e-3 * we.max())), float(we.max())), None
        notes = [n for n in notes if "heading-dependent" not in n]
        notes.append("heading-dependent coefficients at speed: the samples of every heading pooled on |omega_e|")
        prob = build_problem(ds, s, band, points=settings.points)
    sens = prob.sensitivity()
    reciprocity, symmetric = None, at_rest
    if at_rest:
        sym = 0.5 * (prob.H_data + np.swapaxes(prob.H_data, 2, 3))
        err = prob.error_of(sym)
        reciprocity = float(np.nanmax(err)) if np.isfinite(err).any() else 0.0
        if reciprocal is False:
            # the target is the response of the data as given: the symmetric model did not meet it
            symmetric = False
            notes.append(f"the data are not reciprocal (A, B asymmetric): their symmetric part alone moves the "
                         f"response by up to {reciprocity:.2%}; the full (non-symmetric) matrix is fitted, "
                         "passive in its Hermitian part")
        elif reciprocity > 0.1 * settings.target:
            notes.append(f"the data are not reciprocal (A, B asymmetric): their symmetric part alone moves the "
                         f"response by up to {reciprocity:.2%}; the symmetric part is fitted")
    smp = (_rest_samples(prob, sens, omega_data, symmetric) if at_rest
           else _speed_samples(ds, s, prob, sens, band))
    if not symmetric:
        # the entries of both triangles, each with its own A_inf (the raw, unsymmetrised data)
        from .prepare import speed_data

        prep = _Prepared(speed_data(ds, s))
        data = prep.data
    C_diag = np.array([_restoring(ds, s, i) for i in range(d)])
    candidates = [(j, k) for j in range(d) for k in range(d) if (k >= j or not symmetric)
                  and np.isfinite(data.A[:, j, k]).any() and np.abs(smp.H[:, j, k]).max() > 0]
    plan = _ainf_plan(prep, settings, candidates)
    binf_data = data.binf if (not at_rest and data.binf_source == "dataset") else None
    binf_known = False
    if not at_rest:
        binf_known = binf_data is not None
        notes = [n for n in notes if "B(inf) taken as B at the highest" not in n]
        plan, binf_data, restoring_terms, low_damping = _speed_limits(smp, plan, prep, binf_data, candidates,
                                                                      settings)
    ref = {}
    for (j, k), (a, _, _) in plan.items():
        b = 0.0 if at_rest else (binf_data[j, k] if binf_data is not None else float(smp.H[-1, j, k].real))
        ref[(j, k)] = (a, b, 0.0)
    if at_rest:
        restoring_terms, low_damping = None, set()
    statuses, kept = _significance(prob, prob.H_data, candidates, C_diag, ref, settings, symmetric, at_rest)
    for j in range(d):
        for k in range(d):
            if (k >= j or not symmetric) and (j, k) not in statuses and (j, k) not in kept:
                statuses[(j, k)] = "no data" if not np.isfinite(data.A[:, j, k]).any() else "skipped: zero"
    skipped = [jk for jk, text in statuses.items() if text.startswith("skipped") and jk in ref]
    H_base = _replace(prob, prob.H_data, skipped, ref, symmetric)
    models, group_fits = [], []
    for gdofs in _components(kept, d):
        entries = [(j, k) for (j, k) in kept if j in gdofs]
        gm = _fit_group(prob, H_base, smp, entries, plan, binf_data, settings, band, at_rest, d, restoring_terms,
                        binf_known, low_damping, symmetric)
        group_fits.append(gm)
        models.append(gm.record.pop("_realisation"))
        for jk in entries:
            statuses[jk] = "fitted"
        if bar is not None:
            bar.update(1, suffix=(f"U={data.speed:g} " if not at_rest else "") + "+".join(dofs[i] for i in gdofs))
    model = stack(models, d)
    ainf, binf, E = np.zeros((d, d)), np.zeros((d, d)), np.zeros((d, d))
    ainf[~np.isfinite(data.A).any(axis=0)] = np.nan          # "no data" entries stay unknown
    estimated = np.zeros((d, d), bool)
    for gm in group_fits:
        for (j, k), f, t in zip(gm.entries, gm.fits, gm.terms):
            for a, b in ({(j, k), (k, j)} if symmetric else {(j, k)}):
                ainf[a, b], binf[a, b], E[a, b] = f.h, f.d, f.E
                estimated[a, b] = bool(t.s) or plan[(j, k)][1]
    for j, k in skipped:
        for a, b in ({(j, k), (k, j)} if symmetric else {(j, k)}):
            ainf[a, b], binf[a, b] = ref[(j, k)][0], ref[(j, k)][1]
            estimated[a, b] = plan[(j, k)][1]
    # judged as it is stored and simulated: a "no data" entry (NaN, unknown) contributes nothing
    # (response.fitted_terms); with the NaN the whole solve was NaN and the acceptance vacuous
    errors = prob.error_of(model_impedance(prob.omega_e, np.nan_to_num(ainf), binf, E, model))
    if at_rest:
        ptest = passivity.hermitian_test(*model, scale=_unit_scale(data))
        sound = ptest["passive"]
        if not symmetric:
            # a non-symmetric M + A_inf is not an energy: passivity of the memory alone does not
            # make the vessel stable; its state matrix decides
            ptest["vessel"] = vessel_stability(prob, np.nan_to_num(ainf), binf, E, model)
            sound = sound and ptest["vessel"]["stable"]
            if not ptest["vessel"]["stable"]:
                notes.append(f"the assembled vessel model at rest is unstable: eigenvalue(s) "
                             f"{ptest['vessel']['unstable'][:3]}")
    else:
        lam = np.linalg.eigvals(model[0]) if model[0].size else np.zeros(0)
        vessel = vessel_stability(prob, np.nan_to_num(ainf), binf, E, model)
        ptest = {"passive": None, "stable": bool(np.all(lam.real < 0)) and vessel["stable"],
                 "memory_stable": bool(np.all(lam.real < 0)), "vessel": vessel,
                 "note": "passivity is a zero-speed property; at speed the assembled vessel model must be stable"}
        sound = ptest["stable"]
        if not vessel["stable"]:
            notes.append(f"the assembled vessel model at U = {data.speed:g} m/s is unstable: eigenvalue(s) "
                         f"{vessel['unstable'][:3]} (DOFs {', '.join(dofs[i] for i in vessel['dofs'])})")
    worst = float(np.nanmax(errors)) if np.isfinite(errors).any() else 0.0
    converged = bool(worst <= settings.target and sound)
    record = {"forward_speed": float(data.speed), "band": list(band), "band_note": band_note, "method": "vf",
              "groups": [{**g.record, "dof_labels": [dofs[i] for i in g.dofs]} for g in group_fits],
              "response_error_max": worst,
              "passivity": _jsonable_ptest(ptest), "states": int(model[0].shape[0]),
              "ainf_plan": {f"{dofs[j]}-{dofs[k]}": note for (j, k), (_, _, note) in plan.items()},
              "binf_source": ("zero (at rest)" if at_rest else "dataset" if binf_known else
                              "per DOF group: 0, else the data's high-frequency limit (groups[].ainf)"),
              "forcing": prob.forcing, "notes": notes + list(prob.notes), "converged": converged,
              "reciprocity_response_error": reciprocity, "removed_at_speed": speed_removed,
              "symmetric": symmetric, "time_s": time.perf_counter() - start}
    if not symmetric:
        record["asymmetry"] = _asymmetry(data, dofs)
    return SpeedFit(float(data.speed), ainf, binf, E, estimated, model, group_fits, prob, errors, statuses,
                    ptest, converged, record, symmetric)


@dataclass
class _Prepared:
    """The data of one speed as :func:`_ainf_plan` reads them (``.data``)."""

    data: object


def _asymmetry(data, dofs, count: int = 8) -> list:
    """The largest asymmetries of the data, max_w |X_jk - X_kj| relative to sqrt(max|X_jj| max|X_kk|)
    for X = A and B: [(pair, A, B)], largest first (for the report)."""
    out = []
    d = len(dofs)
    scale = {}
    for name in ("A", "B"):
        X = getattr(data, name)
        scale[name] = np.sqrt(np.nan_to_num(np.abs(np.diagonal(X, axis1=1, axis2=2))).max(axis=0))
    for j in range(d):
        for k in range(j + 1, d):
            rel = []
            for name in ("A", "B"):
                X = getattr(data, name)
                sc = scale[name][j] * scale[name][k]
                diff = np.nan_to_num(np.abs(X[:, j, k] - X[:, k, j]))
                rel.append(float(diff.max() / sc) if sc > 0 else 0.0)
            out.append([f"{dofs[j]}-{dofs[k]}", rel[0], rel[1]])
    out.sort(key=lambda r: -max(r[1], r[2]))
    return out[:count]


def vessel_stability(prob: ResponseProblem, ainf, binf, E, model, dofs=None) -> dict:
    """Eigenvalues of the linear vessel the simulator builds at this speed, x = [eta, nu, x_r]:
    (M + A_inf) nu' + (B_inf + B_x) nu + (C + E) eta + C_r x_r = 0, x_r' = A_r x_r + B_r nu, with M,
    B_x and C everything the source gives besides radiation (not the metric's light damping).
    Stable when no eigenvalue has Re > 1e-8 |lambda|max (rigid-body integrators are 0). ``dofs``:
    the sub-vessel of those DOFs only (a group's own check)."""
    M, Bx, C = prob.mass, prob.damping, prob.stiffness
    act = np.flatnonzero(prob.active)
    if dofs is not None:
        act = np.intersect1d(act, dofs)
    A_r, B_r, C_r = model
    n, nr = act.size, A_r.shape[0]
    Mt = (M + np.nan_to_num(ainf))[np.ix_(act, act)]
    try:
        Minv = np.linalg.inv(Mt)
    except np.linalg.LinAlgError:
        return {"stable": False, "unstable": ["singular M + A_inf"], "dofs": act.tolist()}
    F = np.zeros((2 * n + nr, 2 * n + nr))
    F[:n, n:2 * n] = np.eye(n)
    F[n:2 * n, :n] = -Minv @ (C + E)[np.ix_(act, act)]
    F[n:2 * n, n:2 * n] = -Minv @ (Bx + binf)[np.ix_(act, act)]
    F[n:2 * n, 2 * n:] = -Minv @ C_r[act]
    F[2 * n:, n:2 * n] = B_r[:, act]
    F[2 * n:, 2 * n:] = A_r
    lam, vec = np.linalg.eig(F)
    scale = max(float(np.abs(lam).max()), 1e-12) if lam.size else 1.0
    bad = np.flatnonzero(lam.real > 1e-8 * scale)
    dofs = sorted({int(act[i]) for q in bad for i in np.flatnonzero(np.abs(vec[:2 * n, q]).reshape(2, n).max(axis=0)
                                                                   > 0.1 * np.abs(vec[:2 * n, q]).max())})
    return {"stable": not bad.size, "max_real_part": float(lam.real.max()) if lam.size else 0.0,
            "unstable": [complex(v) for v in lam[bad]], "dofs": dofs}


def _group_stable(prob, gm: GroupModel, d) -> bool:
    mats = np.zeros((3, d, d))
    for (j, k), f in zip(gm.entries, gm.fits):
        mats[:, j, k] = f.h, f.d, f.E
    real = realise(gm.poles, gm.residue_matrices_general(d))
    return vessel_stability(prob, *mats, real, dofs=gm.dofs)["stable"]


KK_LOW_END = 0.05          # the lowest point departs from Kramers-Kronig by 5 % of the range of A


def _kk_inconsistent_lowest(data, band, keep, dofs, unit=None):
    """The lowest data point of the band (when no other rule removed it) if its added mass
    contradicts its damping: A(w_k) -
    KK[B](w_k) is A_inf at every frequency of consistent data (fluid-memory 5.2), and at the
    lowest point of two diagonal entries (the confirmation of 3.4 step 4) it departs from the
    median over the other points by more than :data:`KK_LOW_END` of the entry's range of A (no
    causal model with that damping can follow it: Nemoh's finite-depth low end). Returns
    {"record", "index"} (the data index) or None. The end points escape the wild-point detector (3.4 step 6); this
    is their test at the low end (the top is the band's upper-limit rule). Entries whose range of
    A is below :data:`COUPLING_NOISE` of the largest (unit-scaled by ``unit``: 1, 1/L) are
    numerical noise and not judged (the yaw of a cylinder)."""
    from .kramers_kronig import kk_transform

    omega = data.omega
    inband = (omega >= band[0]) & (omega <= band[1])
    first = int(np.flatnonzero(inband)[0]) if inband.any() else 0
    if not inband.any() or not keep[first].all():
        return None                       # already removed (a lonely end point): nothing to judge
    d = data.A.shape[1]
    unit = np.ones(d) if unit is None else np.asarray(unit, float)
    spans = np.array([np.ptp(data.A[inband, i, i][np.isfinite(data.A[inband, i, i])]) * unit[i] ** 2
                      if np.isfinite(data.A[inband, i, i]).any() else 0.0 for i in range(d)])
    flagged = []
    for i in range(d):
        ok = inband & keep[:, i, i] & np.isfinite(data.A[:, i, i]) & np.isfinite(data.B[:, i, i])
        if ok.sum() < 8 or spans[i] < COUPLING_NOISE * spans.max():
            continue
        A, B = data.A[ok, i, i], data.B[ok, i, i]
        span = float(np.ptp(A))
        if not span > 0 or not np.any(B):
            continue
        # A - KK[B] at the lowest point and at up to 40 others for the median (O(n) each)
        at = np.unique(np.concatenate([[0], np.linspace(1, A.size - 1, min(40, A.size - 1)).astype(int)]))
        series = A[at] - kk_transform(omega[ok], B, omega[ok][at])
        departure = abs(series[0] - float(np.median(series[1:]))) / span
        if departure > KK_LOW_END:
            flagged.append((i, departure))
    if len(flagged) < 2:
        return None
    text = ", ".join(f"{dofs[i]} {dep:.0%}" for i, dep in flagged)
    return {"record": {"omega": float(omega[first]), "coupling": "all",
                       "reason": f"Kramers-Kronig-inconsistent lowest point (A departs from KK[B] by {text} of "
                                 "the range of A): outside the band"},
            "index": first}


def _keep_mask(prep, omega_data, band, d, symmetric) -> np.ndarray:
    """(n_data, d, d) points kept by the cleaning (outside the band everything is kept)."""
    keep = np.ones((omega_data.size, d, d), bool)
    n_band = prep.cleaning.omega.size
    band_idx = np.searchsorted(omega_data, prep.cleaning.omega)
    for c, (j, k) in enumerate(prep.to_fit):
        mask = np.zeros(omega_data.size, bool)
        mask[band_idx] = prep.cleaning.keep[c][:n_band]
        mask |= (omega_data < band[0]) | (omega_data > band[1])
        keep[:, j, k] &= mask
        if symmetric:
            keep[:, k, j] &= mask
    return keep


def _significance(prob, H_data, candidates, C_diag, ref, settings, symmetric, passive=None):
    """Drop couplings that no response notices (their model: the constant terms only).
    Diagonals first; at rest (``passive``) a coupling whose diagonal partner is not in the model
    is dropped too (a passive model needs |K_jk|^2 <= K_jj K_kk: it would be noise forced to
    zero). ``symmetric``: (j, k) stands for (k, j) too."""
    passive = symmetric if passive is None else passive
    statuses, kept = {}, []

    def change(pair):
        err = prob.error_of(_replace(prob, H_data, [pair], ref, symmetric))
        return float(np.nanmax(err)) if np.isfinite(err).any() else 0.0

    for j, k in [c for c in candidates if c[0] == c[1]]:
        if C_diag[j] > 0:
            kept.append((j, k))
            continue
        worst = change((j, k))
        if worst < settings.significance:
            statuses[(j, k)] = f"skipped: negligible (response change {worst:.2%})"
        else:
            kept.append((j, k))
    peak = {jk: float(np.abs(H_data[:, :, jk[0], jk[1]] - 1j * prob.omega_e * ref[jk][0]).max()) for jk in candidates}
    for j, k in [c for c in candidates if c[0] != c[1]]:
        if passive and ((j, j) not in kept or (k, k) not in kept):
            statuses[(j, k)] = "skipped: a diagonal partner is not in the model"
            continue
        partners = np.sqrt(peak.get((j, j), 0.0) * peak.get((k, k), 0.0))
        if partners > 0 and peak[(j, k)] < COUPLING_NOISE * partners:
            statuses[(j, k)] = (f"skipped: negligible ({peak[(j, k)] / partners:.1e} of its diagonal partners, "
                                "numerical noise)")
            continue
        worst = change((j, k))
        if worst < settings.significance:
            statuses[(j, k)] = f"skipped: negligible (response change {worst:.2%})"
        else:
            kept.append((j, k))
    return statuses, kept


LIMIT_POINTS = 6           # data points of each asymptote of an entry at speed
RESTORING_EVIDENCE = 10.0  # the 1/w term must lower the low-end residual tenfold
LOW_DAMPING = 0.05         # B extrapolated to w = 0 above 5 % of its peak: a finite low-frequency damping


def _lstsq_fit(basis, y):
    col = np.linalg.norm(basis, axis=0)
    col[col == 0] = 1.0
    coef, *_ = np.linalg.lstsq(basis / col, y, rcond=None)
    coef = coef / col
    return coef, float(np.linalg.norm(basis @ coef - y))


def _speed_limits(smp: Samples, plan, prep, binf_data, entries, settings):
    """The asymptotes of the data at U > 0, fixed before the memory is fitted (they make the
    assembled model physical: M + A_inf positive definite, no negative B_inf traded against a far
    pole, no spring the data do not show):

    * A_inf and B_inf from the top of the band, A ~ A_inf + a/w^2 and B ~ B_inf + b/w^2 (the tails
      of a strictly proper K~ and of E/s), where the dataset gives none;
    * E/s only on entries whose lowest points need it: Im H = -E/w + a w + c w^3 fits them at least
      RESTORING_EVIDENCE times better than without -E/w (the STF U^2/w^2 terms), and the term's
      response effect max_w S_jk |E|/w reaches the significance.

    Returns (plan, B_inf matrix, set of entries with E)."""
    x_all = smp.x[smp.data] if smp.data is not None else smp.x
    H_all = smp.H[smp.data] if smp.data is not None else smp.H
    order = np.argsort(x_all)
    x_all, H_all = x_all[order], H_all[order]
    top = slice(max(x_all.size - LIMIT_POINTS, 0), None)
    low = slice(0, min(LIMIT_POINTS + 2, x_all.size))
    xt, xl = x_all[top], x_all[low]
    tail = np.stack([np.ones_like(xt), 1.0 / xt ** 2], axis=1)
    d = smp.H.shape[1]
    binf = np.zeros((d, d)) if binf_data is None else np.array(binf_data, float)
    plan = dict(plan)
    restoring = set()
    for j, k in entries:
        Ht = H_all[top, j, k]
        if binf_data is None:
            binf[j, k] = _lstsq_fit(tail, Ht.real)[0][0]
        y = H_all[low, j, k].imag
        if xl.size < 5 or not np.any(y):
            continue
        with_e, r1 = _lstsq_fit(np.stack([-1.0 / xl, xl, xl ** 3], axis=1), y)
        _, r0 = _lstsq_fit(np.stack([xl, xl ** 3], axis=1), y)
        effect = float(np.max(np.maximum(smp.S[:, j, k], smp.S[:, k, j]) * abs(with_e[0]) / smp.x))
        if r0 > RESTORING_EVIDENCE * r1 and effect >= settings.significance:
            restoring.add((j, k))
    low_damping = set()
    for j, k in entries:
        # B(w) = b0 + b2 w^2 + b4 w^4 at the low end (Re H is even in w): a damping that stays
        # finite at w -> 0 (the STF U A33 of B35) leaves K~(0) free; elsewhere B(0) = 0
        b = H_all[low, j, k].real
        if xl.size >= 5 and np.any(b):
            b0 = _lstsq_fit(np.stack([np.ones_like(xl), xl ** 2, xl ** 4], axis=1), b)[0][0]
            if abs(b0) > LOW_DAMPING * np.abs(H_all[:, j, k].real).max():
                low_damping.add((j, k))
    for j, k in entries:
        # Kramers-Kronig holds for A, B without speed terms; where E/s (or a non-decaying B) is
        # present, the high-frequency limit of A is the estimate
        a, estimated, note = plan[(j, k)]
        if estimated and ((j, k) in restoring or abs(binf[j, k]) > 0.5 * np.abs(H_all[top, j, k].real).max()):
            Ht = H_all[top, j, k]
            plan[(j, k)] = (_lstsq_fit(tail, Ht.imag / xt)[0][0], True,
                            "estimated: the high-frequency limit of A at speed (A ~ A_inf + a/w^2)")
    return plan, binf, restoring, low_damping


STALL = 3                  # at rest a variant stops when 3 more orders did not lower its best error (6
                           # searched longer for the same models: every fixture and the held-out FPSO and
                           # semisub kept their errors, the supply and FPSO with fewer states)
STALL_AT_SPEED = 6         # at speed the error falls less steadily with the order (the asymptote variants):
                           # the STF supply's heave at 7.5 m/s needs 22 poles, reached only with 6


def _fit_group(prob, H_base, smp: Samples, entries, plan, binf_data, settings, band, at_rest, d,
               restoring_terms=None, binf_known=False, low_damping=(), symmetric=None) -> GroupModel:
    """The order loop of one DOF group (see the module docstring): the first order whose
    response error is below margin x target and that is (made) passive is accepted; failing
    that, the best candidates below the target are made passive; failing that, the best
    passive candidate (not converged)."""
    t0 = time.perf_counter()
    symmetric = at_rest if symmetric is None else symmetric
    gdofs = sorted({j for jk in entries for j in jk})
    sx = 1j * smp.x
    scale = passivity.unit_scale([np.abs(smp.H[:, i, i].real).max() for i in range(d)])
    # "fixed": every entry at its plan value (the data's, or the Kramers-Kronig estimate);
    # "estimated": A_inf identified with the memory (the s-term of the fit)
    variants = [] if settings.ainf == "estimate" else [("fixed", [True] * len(entries))]
    if settings.ainf != "data" and (at_rest or settings.ainf == "estimate"):
        # at speed A_inf is the data's high-frequency limit (_speed_limits): an s-term traded
        # against the memory can make M + A_inf indefinite
        variants.append(("estimated", [False] * len(entries)))
    enforce = at_rest and settings.passivity == "enforce"
    tried: list = []
    candidates: list = []
    notes: list = []
    budget = {"repairs": 0}

    def make_passive(c):
        """(model, realisation, error) of a candidate made passive, or None."""
        gm, ctx = c["model"], c["ctx"]
        real = realise(gm.poles, gm.model_residues(d))
        if passivity.hermitian_test(*real, scale=scale)["passive"]:
            c["entry"]["passive"] = True
            return gm, real, c["worst"]
        c["entry"]["passive"] = False
        if budget["repairs"] >= 2 * ENFORCE_ATTEMPTS:
            return None
        budget["repairs"] += 1
        enforced = enforce_passivity(gm, ctx["sx"], ctx["F"], ctx["W"], scale, d, band, ctx["real_only"])
        c["entry"]["enforcement_rounds"] = enforced["rounds"]
        if enforced["passive"]:
            fixed, real, how = enforced["model"], enforced["realisation"], "residue perturbation"
        else:
            # the PSD sections are symmetric by construction: a non-reciprocal group has no such fallback
            fixed = fit_passive_sections(gm, ctx["sx"], ctx["F"], ctx["W"], d, ctx["real_only"]) if symmetric else None
            if fixed is None:
                return None
            real, how = realise(fixed.poles, fixed.residue_matrices(d)), "psd sections"
            if not passivity.hermitian_test(*real, scale=scale)["passive"]:
                return None
        _add_known(fixed, ctx["known_a"], ctx["known_b"])
        worst = float(np.nanmax(prob.error_of(_group_H(prob, H_base, fixed, symmetric))))
        c["entry"].update(repair=how, response_error_after_repair=worst)
        return fixed, real, worst

    if not at_rest:
        # at speed A_inf is the data's (or its high-frequency limit, _speed_limits): an s-term traded
        # against the memory can make M + A_inf indefinite; B_inf is the dataset's, else 0 (entries
        # the speed leaves alone) or, failing that, the data's high-frequency limit
        if binf_known:
            options = [("dataset", binf_data)]
        else:
            offdiag = np.array(binf_data, float)
            np.fill_diagonal(offdiag, 0.0)
            # 0 (the entries the speed leaves alone), then the data's high-frequency limit everywhere,
            # then off the diagonal only (the speed's Coriolis-like terms, U A33_inf in B35 of strip
            # theory; a tail fitted on a diagonal trades against the memory's highest poles)
            options = [("zero", np.zeros((d, d))), ("tail", binf_data), ("tail off the diagonal", offdiag)]
        variants = [(f"fixed, B_inf {label}", [True] * len(entries), Bm) for label, Bm in options]
    else:
        variants = [(name, use, None) for name, use in variants]
    for vi, (name, use, binf_matrix) in enumerate(variants):
        known_a = {jk: (plan[jk][0] if u else 0.0) for jk, u in zip(entries, use)}
        known_b = {jk: (float(binf_matrix[jk]) if binf_matrix is not None else 0.0) for jk in entries}
        # K~(0) = -B_inf where the data's damping vanishes at zero frequency (always at rest)
        terms = [Terms(s=not u, const=False, inverse=(not at_rest and jk in restoring_terms),
                       zero_at_origin=at_rest or jk not in low_damping,
                       origin=0.0 if at_rest else -known_b[jk]) for jk, u in zip(entries, use)]
        F = np.stack([smp.H[:, j, k] - sx * known_a[(j, k)] - known_b[(j, k)] for j, k in entries], axis=1)
        W = _sample_weights(smp.S, F, entries, settings.target, settings.weight_floor)
        sx_fit, real_only = sx, None
        if enforce:
            F, projected = _passive_samples(F, entries, gdofs, scale, symmetric)
            if projected and not notes:
                notes.append(f"the data's damping matrix is not positive semidefinite (unit-scaled lambda_min "
                             f"down to {projected:.2e}); the fit targets its nearest PSD part")
        ctx = {"sx": sx_fit, "F": F, "W": W, "real_only": real_only, "known_a": known_a, "known_b": known_b}
        last = SWITCH_POLES if vi < len(variants) - 1 else settings.max_poles
        P, best_here, since = max(settings.min_poles, 2), np.inf, 0
        while P <= last and since < (STALL if at_rest else STALL_AT_SPEED):
            poles = vectorfit.relocate(sx_fit, F, W, vectorfit.initial_poles(band[0], band[1], P), terms,
                                       settings.relocations)
            gm = GroupModel(gdofs, entries, poles, vectorfit.fit_residues(sx_fit, F, W, poles, terms, real_only),
                            terms, symmetric=symmetric)
            _add_known(gm, known_a, known_b)
            err = prob.error_of(_group_H(prob, H_base, gm, symmetric))
            worst = float(np.nanmax(err)) if np.isfinite(err).any() else 0.0
            entry = {"ainf": name, "poles": int(P), "response_error": worst}
            if not at_rest and worst <= settings.margin * settings.target:
                # at speed nothing makes the memory passive: the group's own vessel must be stable
                entry["stable"] = _group_stable(prob, gm, d)
                if not entry["stable"]:
                    worst = max(worst, settings.target * (1 + 1e-9))     # not acceptable as it is
            tried.append(entry)
            c = {"model": gm, "worst": worst, "name": name, "ctx": ctx, "entry": entry}
            candidates.append(c)
            since = 0 if worst < 0.99 * best_here else since + 1
            best_here = min(best_here, worst)
            if worst <= settings.margin * settings.target:
                if not enforce:
                    return _finish(gm, None, gdofs, tried, True, t0, name, d, at_rest, notes)
                if budget["repairs"] < ENFORCE_ATTEMPTS:
                    done = make_passive(c)
                    if done is not None and done[2] <= settings.target * max(settings.margin, ENFORCED_MARGIN):
                        return _finish(done[0], done[1], gdofs, tried, True, t0, name, d, at_rest, notes)
                    c["repaired"] = done
            P += 2
    # no order met the margin: the best candidates below the target, made passive
    ranked = sorted(candidates, key=lambda c: c["worst"])
    if not enforce:
        c = ranked[0]
        return _finish(c["model"], None, gdofs, tried, c["worst"] <= settings.target, t0, c["name"], d, at_rest, notes)
    passive = []
    for c in ranked[:3]:
        done = c["repaired"] if "repaired" in c else make_passive(c)
        if done is not None:
            passive.append((done[2], done, c["name"]))
            if done[2] <= settings.target:
                return _finish(done[0], done[1], gdofs, tried, True, t0, c["name"], d, at_rest, notes)
    for c in candidates:
        if "repaired" in c and c["repaired"] is not None:
            passive.append((c["repaired"][2], c["repaired"], c["name"]))
    if passive:
        _, done, name = min(passive, key=lambda item: item[0])
        return _finish(done[0], done[1], gdofs, tried, False, t0, name, d, at_rest, notes)
    c = ranked[0]
    return _finish(c["model"], None, gdofs, tried, False, t0, c["name"], d, at_rest, notes)


PSD_FLOOR = 1e-3           # unit-scaled: 0.1 % of the largest diagonal damping
ENFORCED_MARGIN = 0.75     # after a passivity repair a group is accepted up to 0.75 x target


SECTION_ROUNDS = 50


def fit_passive_sections(gm: GroupModel, s_grid, F, W, d, real_only=None):
    """The group refitted as a sum of second-order sections s M_p / (s^2 + b_p s + c_p) on its
    poles, every M_p positive semidefinite: passive by construction (Re of each section is
    w^2 b_p / |Q_p(i w)|^2 >= 0) and K(0) = 0 exactly. Weighted least squares with the PSD
    conditions as cuts v^T M_p v >= 0 (a few small matrices: a few rounds); the last round's
    residual negative eigenvalues are clipped. Returns the GroupModel (pole-residue form, same
    entries) or None."""
    secs = vectorfit.sections(gm.poles)
    nsec = len(secs)
    gd = gm.dofs
    local = {g: i for i, g in enumerate(gd)}
    n = len(gd)
    Phi = vectorfit.section_basis(s_grid, secs)
    wi = np.ones(s_grid.size) if real_only is None else np.where(real_only, 0.0, 1.0)
    m = len(gm.entries)
    blocks, rhs = [], []
    for e in range(m):
        w = W[:, e]
        Ar = np.vstack([(Phi * w[:, None]).real, (Phi * (w * wi)[:, None]).imag])
        br = np.concatenate([(F[:, e] * w).real, (F[:, e] * w * wi).imag])
        Q, R = np.linalg.qr(Ar)
        blocks.append(R)
        rhs.append(Q.T @ br)
    from scipy.linalg import block_diag

    M = block_diag(*blocks)
    g = np.concatenate(rhs)

    def matrices(z):
        Ms = np.zeros((nsec, n, n))
        for e, (j, k) in enumerate(gm.entries):
            Ms[:, local[j], local[k]] = Ms[:, local[k], local[j]] = z[e * nsec:(e + 1) * nsec]
        return Ms

    cuts = []
    for e, (j, k) in enumerate(gm.entries):       # the diagonals first
        if j == k:
            for q in range(nsec):
                row = np.zeros(m * nsec)
                row[e * nsec + q] = 1.0
                cuts.append(row)
    z = None
    for _ in range(SECTION_ROUNDS):
        try:
            z = passivity.constrained_least_squares(M, g, np.vstack(cuts))
        except (ValueError, np.linalg.LinAlgError):
            return None
        lam, vec = np.linalg.eigh(matrices(z))
        scale = np.maximum(np.abs(lam).max(axis=1), 1e-300)
        bad = np.flatnonzero(lam[:, 0] < -1e-10 * scale)
        if not bad.size:
            break
        for q in bad:
            v = vec[q, :, 0]
            row = np.zeros(m * nsec)
            for e, (j, k) in enumerate(gm.entries):
                row[e * nsec + q] = v[local[j]] * v[local[k]] * (1.0 if j == k else 2.0)
            cuts.append(row)
    if z is None:
        return None
    lam, vec = np.linalg.eigh(matrices(z))
    Ms = np.einsum("qij,qj,qkj->qik", vec, np.maximum(lam, 0.0), vec)      # exactly PSD
    mvals = np.stack([Ms[:, local[j], local[k]] for j, k in gm.entries])    # (m, nsec)
    poles, x = vectorfit.section_residues(secs, mvals)
    fits = [vectorfit.EntryFit(x[e], f.h, f.d, f.E) for e, f in enumerate(gm.fits)]
    return GroupModel(gm.dofs, gm.entries, poles, fits, gm.terms, {}, gm.symmetric)


def _passive_samples(F, entries, gdofs, scale, symmetric=True):
    """The fit samples with their Hermitian part (Re F when symmetric) replaced by its nearest
    positive semidefinite part (unit-scaled, eigenvalues clipped at PSD_FLOOR) where the data are
    not passive: a passive model cannot follow such data, and fitting them first makes the repair
    large. A non-symmetric group keeps the skew-Hermitian part of its data (sym Im, skew Re).
    Returns (F, most negative scaled eigenvalue or 0)."""
    local = {g: i for i, g in enumerate(gdofs)}
    n = len(gdofs)
    Km = np.zeros((F.shape[0], n, n), complex)
    for e, (j, k) in enumerate(entries):
        Km[:, local[j], local[k]] = F[:, e]
        if symmetric:
            Km[:, local[k], local[j]] = F[:, e]
    herm = 0.5 * (Km + np.conj(np.swapaxes(Km, 1, 2)))
    if symmetric:
        herm = herm.real
    sc = scale[gdofs]
    inv = np.where(sc > 0, 1.0 / np.where(sc > 0, sc, 1.0), 0.0)
    lam, vec = np.linalg.eigh(herm * sc[None, :, None] * sc[None, None, :])
    worst = float(lam.min())
    if worst >= -passivity.HERMITIAN_TOLERANCE:
        return F, 0.0
    # clipped at a small positive level, so that a model following them has a margin
    fixed = (np.einsum("wij,wj,wkj->wik", vec, np.maximum(lam, PSD_FLOOR), np.conj(vec))
             * inv[None, :, None] * inv[None, None, :])
    target = fixed + (Km - herm)                  # the skew-Hermitian part as the data have it
    F = F.copy()
    for e, (j, k) in enumerate(entries):
        F[:, e] = (target[:, local[j], local[k]].real + 1j * F[:, e].imag) if symmetric \
            else target[:, local[j], local[k]]
    return F, worst


def _finish(gm, real, gdofs, tried, converged, t0, name, d, at_rest, notes=()):
    if real is None:
        real = realise(gm.poles, gm.model_residues(d))
    gm.record = {"dofs": gdofs, "poles": int(gm.poles.size), "ainf": name, "tried": tried,
                 "converged": bool(converged), "states": int(real[0].shape[0]), "notes": list(notes),
                 "time_s": time.perf_counter() - t0, "_realisation": real}
    return gm


def _add_known(gm: GroupModel, known_a, known_b):
    """Entries with a known A_inf (B_inf) carry it in h (d), flagged by terms.s (terms.const) =
    False so that it is not reported as estimated."""
    for jk, f, t in zip(gm.entries, gm.fits, gm.terms):
        if not t.s:
            f.h = float(known_a[jk])
        if not t.const:
            f.d = float(known_b[jk])


# ---------------------------------------------------------------------------------------------
# passivity enforcement by residue perturbation
# ---------------------------------------------------------------------------------------------
ENFORCE_ROUNDS = 25
ENFORCE_ATTEMPTS = 4       # passivity repairs tried per group (each at a higher order)
CUTS_PER_ROUND = 100
ACTIVE_SLACK = 100.0       # cuts further than 100 margins from binding are dropped between rounds
ENFORCE_MARGIN = 10.0   # cuts ask for lambda_min >= 10 x the test's tolerance (the dips between cuts)


def enforce_passivity(gm: GroupModel, s_grid, F, W, scale, d, band, real_only=None):
    """Perturb the residues of a group (poles fixed) as little as the fit weights allow, so that
    the unit-scaled Hermitian part of K~ is >= 0 at the frequencies the exact test flags (cuts
    added round by round until the test passes). K~(0) = 0 stays exact (null-space
    parametrisation of each entry)."""
    P = gm.poles.size
    m = len(gm.entries)
    Phi = vectorfit.basis(s_grid, gm.poles)
    # per entry: weighted least-squares factor R_e and null space N_e of the K(0) row
    g = vectorfit.constraint_row(gm.poles)
    _, _, Vt = np.linalg.svd(g[None, :])
    Nmat = Vt[1:].T                                    # (P, P - 1)
    blocks, rhs = [], []
    wi = np.ones(s_grid.size) if real_only is None else np.where(real_only, 0.0, 1.0)
    for e, (f, _t) in enumerate(zip(gm.fits, gm.terms)):
        w = W[:, e]
        Ar = np.vstack([(Phi * w[:, None]).real, (Phi * (w * wi)[:, None]).imag]) @ Nmat
        Q, R = np.linalg.qr(Ar)
        blocks.append(R)
        rhs.append(R @ (Nmat.T @ f.x))
    from scipy.linalg import block_diag

    M = block_diag(*blocks)
    gvec = np.concatenate(rhs)
    nz = P - 1
    gd = gm.dofs
    local = {g: i for i, g in enumerate(gd)}
    grid = _check_grid(gm.poles, band)
    # a non-symmetric group: the Hermitian part sym(Re K) + i skew(Im K) needs both parts
    GridPhi = vectorfit.basis(1j * grid, gm.poles) @ Nmat              # (n_grid, nz)
    RePhi = GridPhi.real
    cuts, floors = [], []
    result = {"passive": False, "rounds": 0, "exact_tests": 0}
    z = np.concatenate([Nmat.T @ f.x for f in gm.fits])
    margin = ENFORCE_MARGIN * passivity.HERMITIAN_TOLERANCE
    sc = scale[gd]

    def floor(w0):
        # the margin decays like Re K itself outside the band (w^2 below, w^-2 above)
        w0 = np.asarray(w0, float)
        return margin * np.minimum(1.0, np.minimum((w0 / band[0]) ** 2, (band[1] / w0) ** 2))

    grid_floor = floor(grid)

    for rnd in range(ENFORCE_ROUNDS + 1):
        result["rounds"] = rnd
        # lambda_min of the unit-scaled Hermitian part on the check grid (cheap, in the residue domain)
        if gm.symmetric:
            ReK = np.zeros((grid.size, len(gd), len(gd)))
            for e, (j, k) in enumerate(gm.entries):
                v = RePhi @ z[e * nz:(e + 1) * nz]
                ReK[:, local[j], local[k]] = v
                ReK[:, local[k], local[j]] = v
        else:
            Kg = np.zeros((grid.size, len(gd), len(gd)), complex)
            for e, (j, k) in enumerate(gm.entries):
                Kg[:, local[j], local[k]] = GridPhi @ z[e * nz:(e + 1) * nz]
            ReK = 0.5 * (Kg + np.conj(np.swapaxes(Kg, 1, 2)))
        lam, vec = np.linalg.eigh(ReK * sc[None, :, None] * sc[None, None, :])
        lam, vec = lam[:, 0], vec[:, :, 0]
        # every violating grid point (thinned to CUTS_PER_ROUND, the local minima first): cuts at
        # the minima alone only move the minima
        bad = np.flatnonzero(lam < -0.5 * passivity.HERMITIAN_TOLERANCE)
        new_cuts = []
        if bad.size:
            # and the points about to become violations (the cuts push the curve down elsewhere)
            near = np.flatnonzero(lam < grid_floor)
            bad = np.union1d(bad, near)      # a frequency cut before is cut again with its new eigenvector
            minima = bad[(lam[bad] <= lam[np.maximum(bad - 1, 0)]) & (lam[bad] <= lam[np.minimum(bad + 1, lam.size - 1)])]
            rest = np.setdiff1d(bad, minima)
            step = max(1, rest.size // max(CUTS_PER_ROUND - minima.size, 1))
            for i in np.concatenate([minima, rest[::step]])[:CUTS_PER_ROUND]:
                full = np.zeros(d, vec.dtype)
                full[gd] = vec[i]
                new_cuts.append((grid[i], full))
        else:
            trial = _with_x(gm, [Nmat @ z[e * nz:(e + 1) * nz] for e in range(m)])
            real = realise(trial.poles, trial.model_residues(d))
            test = passivity.hermitian_test(*real, scale=scale)
            result["exact_tests"] += 1
            if test["passive"]:
                result.update(passive=True, model=trial, realisation=real)
                return result
            new_cuts = test["worst"]
        if rnd == ENFORCE_ROUNDS or not new_cuts:
            break
        ws = np.array([w0 for w0, _ in new_cuts])
        rows = vectorfit.basis(1j * ws, gm.poles) @ Nmat                            # phi_p(i w)
        V = np.array([v for _, v in new_cuts])
        cuts.append(_cuts(gm.entries, V, scale, rows, gm.symmetric))
        floors.append(floor(ws))
        E, f = np.vstack(cuts), np.concatenate(floors)
        try:
            z = passivity.constrained_least_squares(M, gvec, E, f)
        except (ValueError, np.linalg.LinAlgError):
            return result
        # keep the cuts that bind (or nearly) and the newest ones: the LSI stays small
        slack = E @ z - f
        recent = np.arange(E.shape[0]) >= E.shape[0] - 2 * CUTS_PER_ROUND
        active = (slack <= ACTIVE_SLACK * margin) | recent
        cuts, floors = [E[active]], [f[active]]
    return result


def _check_grid(poles, band, n: int = 1500) -> np.ndarray:
    """Log grid from band/100 to 100 band, with probes around every lightly damped pole."""
    grid = np.geomspace(band[0] / 100, band[1] * 100, n)
    return np.union1d(grid, passivity.resonance_probes(poles))


def _cuts(entries, V, scale, basis_rows, symmetric=True):
    """Rows r with r . z = v^H S (K + K^H)/2 S v = Re(v^H S K S v) for the entries' reduced
    unknowns z, one per cut (eigenvectors V (n_cuts, d), complex basis rows phi(i w) (n_cuts, nz)).
    Symmetric: entry (j, k) also stands for (k, j) (Re K only; v real); otherwise each entry
    contributes Re(conj(v_j) v_k K_jk), through both Re and Im of its basis."""
    if symmetric:
        coef = np.stack([np.real(np.conj(V[:, j]) * V[:, k]) * scale[j] * scale[k] * (1.0 if j == k else 2.0)
                         for j, k in entries], axis=1)                              # (n_cuts, m)
        return (coef[:, :, None] * np.real(basis_rows)[:, None, :]).reshape(V.shape[0], -1)
    coef = np.stack([np.conj(V[:, j]) * V[:, k] * scale[j] * scale[k] for j, k in entries], axis=1)
    rows = coef.real[:, :, None] * basis_rows.real[:, None, :] - coef.imag[:, :, None] * basis_rows.imag[:, None, :]
    return rows.reshape(V.shape[0], -1)


def _asymptote_row(poles, kind):
    """The linear map x -> lim Re K(i w)/w^2 at w -> 0 (``"low"``) or lim w^2 Re K(i w) at
    infinity (``"high"``) of one entry; passivity needs both >= 0 on the diagonal."""
    return vectorfit.tail_rows(poles)[0 if kind == "low" else 1]


def _with_x(gm: GroupModel, xs) -> GroupModel:
    fits = [vectorfit.EntryFit(np.asarray(x, float), f.h, f.d, f.E) for x, f in zip(xs, gm.fits)]
    return GroupModel(gm.dofs, gm.entries, gm.poles, fits, gm.terms, dict(gm.record), gm.symmetric)


