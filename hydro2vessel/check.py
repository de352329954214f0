"""Physical consistency checks of a vessel dataset: ``hydro2vessel check``.

:func:`run_checks` returns one :class:`CheckResult` per check, each with a status (``pass``,
``warn``, ``fail``, ``n/a`` when the check does not apply to the data, ``not available`` when the
code it needs is not installed), the number behind it and an explanation. Structural problems come
from :func:`hydro2vessel.validation.validate`, which this builds on.

The checks and what they measure:

* ``structure``: errors of :func:`validate` (registry dims, units, coordinates, attributes).
* ``symmetry_added_mass``, ``symmetry_damping``: reciprocity at zero speed (conventions §7),
  e_ij(w) = |X_ij - X_ji| / sqrt(max|X_ii| max|X_jj|), on unit-consistent entries (rotations
  divided by a length). Isolated violations (irregular frequencies) warn; violations above 10 %
  at more than 10 % of the frequencies fail.
* ``damping_positive``: B_ii >= 0 (fluid-memory P6 of the data); isolated negative values warn,
  negative values at more than 10 % of the frequencies of a DOF fail.
* ``kramers_kronig``: A(w) - A(inf) against the Kramers-Kronig transform of B (fluid-memory P11),
  through :func:`hydro2vessel.fitting.kramers_kronig` when it is installed.
* ``high_frequency_limit``: A_ii at the highest frequency against A_ii(inf), relative to the scale
  max(|A_ii(inf)|, max_w |A_ii - A_ii(inf)|).
* ``haskind``: the far-field (Newman 1962) relation between damping and excitation,
  B_jj(w) = k / (8 pi rho g c_g) * integral_0^{2 pi} |X_j(beta)|^2 d beta, applied to heave (see
  :func:`haskind_damping`).
* ``restoring_positive``: heave, roll and pitch restoring (plus external stiffness) > 0.
* ``inertia_cg``: M_RB against mass and CG (from :func:`validate`).
* ``rao_equation``: the source's motion RAOs against the RAOs solved from the coefficients
  (:func:`hydro2vessel.physics.solve_motion_rao`, conventions §5.2).
* ``model_stability``, ``model_passivity``: the stored fluid-memory model (eigenvalues of A_r;
  Re K(i w) on a dense logarithmic grid, fluid-memory P1 and P6).
* ``model_response``: the fitted vessel's motion RAO against the one solved from the data
  (fluid-memory §11, :func:`hydro2vessel.fitting.response.response_error`), every speed and heading.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import xarray as xr

from . import dataset as dsm
from .dataset import DIRECTION, INFLUENCED, OMEGA, RADIATING, SPEED
from .physics import unit_consistent_factors
from .transforms import wavenumber
from .validation import validate

PASS, WARN, FAIL, NA, UNAVAILABLE = "pass", "warn", "fail", "n/a", "not available"
_RANK = {PASS: 0, NA: 0, UNAVAILABLE: 0, WARN: 1, FAIL: 2}

# thresholds (relative values)
SYMMETRY_WARN, SYMMETRY_FAIL = 1e-2, 0.1
NEGATIVE_DAMPING_TOL = 1e-3          # of the DOF's peak, as validate()
SYSTEMATIC_FRACTION = 0.1            # of the frequencies: more is not an irregular-frequency glitch
NEGLIGIBLE = 1e-4                    # fluid-memory §3.2: entries below this (unit-consistent) are noise
HIGH_FREQUENCY = (0.4, 0.7)          # pass / warn limits of the high-frequency limit ratio
HASKIND = (0.03, 0.15)               # pass / warn limits of the median relative error
RAO = (0.02, 0.10)                   # pass / warn limits of the 90th percentile of the relative error
KRAMERS_KRONIG = (0.10, 0.30)        # pass / warn limits of rms(A - A_inf - KK[B]) / rms(A - A_inf)
STABILITY_MARGIN = 1e-6              # Re(lambda) < -margin * max|lambda| (fluid-memory §4.6)
PASSIVITY_TOL = 1e-6                 # of the largest diagonal damping (fluid-memory §4.7)
HASKIND_MAX_GAP_DEG = 45.0           # heading gap the quadrature over the circle may bridge


@dataclass(frozen=True)
class CheckResult:
    name: str
    title: str
    status: str
    value: float | None
    message: str

    def as_dict(self) -> dict:
        return asdict(self)


def worst_status(results) -> str:
    return max((r.status for r in results), key=lambda s: _RANK.get(s, 0), default=PASS)


def _grade(value: float, limits) -> str:
    return PASS if value <= limits[0] else (WARN if value <= limits[1] else FAIL)


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------
def _labels(ds) -> list[str]:
    return [str(d) for d in ds[INFLUENCED].values]


def _zero_speed(ds) -> list[int]:
    return [k for k, u in enumerate(ds[SPEED].values) if u == 0]


def _matrix_stack(ds, name, speeds) -> np.ndarray:
    """(n_cases, omega, i, j) over the selected speeds (and headings, if any), unit-consistent."""
    var = ds[name].isel({SPEED: speeds})
    order = [d for d in (SPEED, DIRECTION, OMEGA) if d in var.dims]
    values = np.nan_to_num(var.transpose(*order, INFLUENCED, RADIATING).values)
    values = values.reshape((-1, ds.sizes[OMEGA]) + values.shape[-2:])
    f = unit_consistent_factors(ds)
    return values * f[:, None] * f[None, :]


def _negligible_diagonal(diag_peak: np.ndarray) -> np.ndarray:
    return diag_peak <= NEGLIGIBLE * max(float(diag_peak.max()), 1e-300)


# ---------------------------------------------------------------------------------------------
# the checks
# ---------------------------------------------------------------------------------------------
def _structure(findings) -> CheckResult:
    errors = [f for f in findings if f.level == "error"]
    return CheckResult("structure", "dataset structure (validate)", FAIL if errors else PASS, float(len(errors)),
                       "; ".join(f"{f.code}: {f.message}" for f in errors) or "no structural errors")


def _symmetry(ds, name, title) -> CheckResult:
    speeds = _zero_speed(ds)
    check = f"symmetry_{name}"
    if name not in ds or not speeds:
        return CheckResult(check, title, NA, None, "no zero-speed data")
    X = _matrix_stack(ds, name, speeds)
    diag = np.abs(np.diagonal(X, axis1=-2, axis2=-1)).max(axis=(0, 1))
    scale = np.sqrt(np.outer(diag, diag))
    scale = np.maximum(scale, NEGLIGIBLE * diag.max()) if diag.max() > 0 else np.ones_like(scale)
    e = np.abs(X - np.swapaxes(X, -1, -2)) / scale  # (case, omega, i, j)
    worst = e.max(axis=(0, 1))
    fraction = (e > SYMMETRY_FAIL).mean(axis=(0, 1))
    systematic = float(fraction.max())
    # name the pair that decides the status: the most frequent large violation, else the largest
    i, j = np.unravel_index(np.argmax(fraction if systematic > SYSTEMATIC_FRACTION else worst), worst.shape)
    labels = _labels(ds)
    large = fraction[i, j]
    value = float(worst[i, j])
    where = (f"worst pair ({labels[i]}, {labels[j]}): |X_ij - X_ji| = {value:.2e} of sqrt(X_ii X_jj); above "
             f"{SYMMETRY_FAIL:.0%} at {large:.0%} of the frequencies")
    if systematic > SYSTEMATIC_FRACTION:
        return CheckResult(check, title, FAIL, value, "not reciprocal: " + where)
    if value > SYMMETRY_WARN:
        return CheckResult(check, title, WARN, value, "isolated asymmetry (irregular frequencies?): " + where)
    return CheckResult(check, title, PASS, value, where)


def _damping_positive(ds) -> CheckResult:
    title = "B_ii >= 0"
    if "radiation_damping" not in ds:
        return CheckResult("damping_positive", title, NA, None, "no radiation damping")
    B = _matrix_stack(ds, "radiation_damping", list(range(ds.sizes[SPEED])))
    diag = np.diagonal(B, axis1=-2, axis2=-1)  # (case, omega, dof)
    peak = np.abs(diag).max(axis=(0, 1))
    negligible = _negligible_diagonal(peak)
    labels = _labels(ds)
    worst_ratio, worst_fraction, notes = 0.0, 0.0, []
    for k, label in enumerate(labels):
        if negligible[k] or peak[k] == 0:
            continue
        ratio = float(diag[..., k].min() / peak[k])
        fraction = float((diag[..., k] < -NEGATIVE_DAMPING_TOL * peak[k]).mean())
        if fraction > 0:
            w = ds[OMEGA].values[np.unravel_index(np.argmin(diag[..., k]), diag[..., k].shape)[1]]
            notes.append(f"{label}: min {ratio:.1%} of peak at {w:.4g} rad/s, negative at {fraction:.0%} of frequencies")
        worst_ratio, worst_fraction = min(worst_ratio, ratio), max(worst_fraction, fraction)
    skipped = [labels[k] for k in np.nonzero(negligible)[0]]
    tail = f" (negligible, not checked: {', '.join(skipped)})" if skipped else ""
    if worst_fraction > SYSTEMATIC_FRACTION:
        return CheckResult("damping_positive", title, FAIL, worst_ratio, "negative damping: " + "; ".join(notes) + tail)
    if notes:
        return CheckResult("damping_positive", title, WARN, worst_ratio,
                           "isolated negative values (irregular frequencies?): " + "; ".join(notes) + tail)
    return CheckResult("damping_positive", title, PASS, worst_ratio, "no negative diagonal damping" + tail)


def _kramers_kronig(ds) -> CheckResult:
    """fluid-memory P11: A(w) - A(inf) must equal the Kramers-Kronig transform of B. The number is
    the worst rms residual relative to rms(A - A(inf)) over the non-negligible diagonal entries
    (``hydro2vessel.fitting.kramers_kronig``); where A(inf) is computed, the A(inf) that the data
    imply is reported next to it."""
    from .fitting import kramers_kronig

    title = "Kramers-Kronig consistency of A and B"
    speeds = _zero_speed(ds)
    if not speeds or "added_mass" not in ds or "radiation_damping" not in ds or ds.sizes.get(OMEGA, 0) < 8:
        return CheckResult("kramers_kronig", title, NA, None, "needs zero-speed A and B at 8 or more frequencies")
    s = speeds[0]
    kk = kramers_kronig(ds, speed_index=s)
    labels = _labels(ds)
    negligible = _negligible_diagonal(np.abs(np.diagonal(_matrix_stack(ds, "radiation_damping", [s]),
                                                          axis1=-2, axis2=-1)).max(axis=(0, 1)))
    ainf = (ds["added_mass_infinite_frequency"].isel({SPEED: s}).values
            if "added_mass_infinite_frequency" in ds else np.full((len(labels),) * 2, np.nan))
    worst, notes = 0.0, []
    for k, label in enumerate(labels):
        pair = f"{label}-{label}"
        error = float(kk["kk_relative_error"].sel(coupling=pair).values[0])
        if negligible[k] or not np.isfinite(error):
            continue
        note = f"{label} {error:.1%}"
        estimate = float(kk["kk_added_mass_infinite_frequency"].sel(coupling=pair).values[0])
        if np.isfinite(ainf[k, k]) and ainf[k, k] != 0:
            note += f" (A_inf implied {estimate:.4g}, computed {ainf[k, k]:.4g})"
        notes.append(note)
        worst = max(worst, error)
    if not notes:
        return CheckResult("kramers_kronig", title, NA, None, "no diagonal entry with data")
    return CheckResult("kramers_kronig", title, _grade(worst, KRAMERS_KRONIG), worst,
                       "rms(A - A_inf - KK[B]) / rms(A - A_inf): " + ", ".join(notes))


def _high_frequency_limit(ds) -> CheckResult:
    title = "A(w) -> A(inf)"
    if "added_mass" not in ds or "added_mass_infinite_frequency" not in ds or \
            not np.isfinite(ds["added_mass_infinite_frequency"].values).any():
        return CheckResult("high_frequency_limit", title, NA, None, "A(inf) not known")
    labels, worst, worst_label, below = _labels(ds), 0.0, "–", []
    for s in range(ds.sizes[SPEED]):
        A = np.nan_to_num(_matrix_stack(ds, "added_mass", [s]))
        ainf = ds["added_mass_infinite_frequency"].isel({SPEED: s}).values
        f = unit_consistent_factors(ds)
        ainf = np.nan_to_num(ainf * f[:, None] * f[None, :])
        diag = np.diagonal(A, axis1=-2, axis2=-1)  # (case, omega, dof)
        excess = diag - np.diagonal(ainf)
        scale = np.maximum(np.abs(np.diagonal(ainf)), np.abs(excess).max(axis=(0, 1)))
        for k, label in enumerate(labels):
            if _negligible_diagonal(scale)[k] or scale[k] == 0:
                continue
            ratio = float(np.abs(excess[:, -1, k]).max() / scale[k])
            if ratio > worst:
                worst, worst_label = ratio, label
            if np.all(excess[:, -1, k] < 0):
                below.append(label)
    if worst == 0.0 and not below:
        return CheckResult("high_frequency_limit", title, NA, None, "no diagonal added mass to compare")
    w_max = float(ds[OMEGA].values[-1])
    message = (f"|A_ii(w_max) - A_ii(inf)| / max(|A_ii(inf)|, max|A_ii - A_ii(inf)|) at w_max = {w_max:.4g} rad/s: "
               f"worst {worst:.3g} ({worst_label}); approaching from below (fluid-memory P9): "
               f"{', '.join(below) or 'none'}")
    return CheckResult("high_frequency_limit", title, _grade(worst, HIGH_FREQUENCY), worst, message)


def group_velocity(omega, depth, g) -> np.ndarray:
    """c_g = (omega / 2k)(1 + 2kh / sinh 2kh) (m/s); g / (2 omega) in deep water."""
    omega = np.asarray(omega, float)
    if depth is None or not np.isfinite(depth) or depth <= 0:
        return g / (2 * omega)
    k = wavenumber(omega, depth, g)
    kh2 = np.minimum(2 * k * depth, 700.0)
    return omega / (2 * k) * (1 + kh2 / np.sinh(kh2))


def haskind_damping(excitation, beta, omega, *, rho, g, depth=np.inf) -> np.ndarray:
    """Damping B_jj(omega) implied by the excitation over the circle of headings.

    Newman's far-field relation (J. N. Newman, "The exciting forces on fixed bodies in waves",
    J. Ship Res. 6, 1962; Marine Hydrodynamics §6.18), three-dimensional, finite or infinite
    depth:

        B_jj = k / (8 pi rho g c_g) * integral_0^{2 pi} |X_j(beta)|^2 d beta.

    Why: the power a body oscillating in mode j radiates, B_jj |U|^2 / 2, leaves through a far
    cylinder as the energy flux rho g c_g |A_j(theta)|^2 / (2 k) of the radiated wave amplitude
    A_j; by the Haskind relation the exciting force X_j(beta) is proportional to A_j in the
    direction theta = beta + pi. In deep water c_g = g / (2 omega), so the factor is
    omega^3 / (4 pi rho g^3). It holds for every rigid mode of a body at zero speed; the check uses
    heave, where it is best conditioned.

    excitation: complex (omega, heading) per unit wave amplitude; beta: ascending headings in
    [0, 2 pi) (rad), integrated by the periodic trapezoidal rule.
    """
    omega = np.asarray(omega, float)
    beta = np.asarray(beta, float)
    closed = np.concatenate([beta, [beta[0] + 2 * np.pi]])
    power = np.abs(np.asarray(excitation)) ** 2
    integral = np.trapezoid(np.concatenate([power, power[:, :1]], axis=1), closed, axis=1)
    k = wavenumber(omega, depth, g)
    return k / (8 * np.pi * rho * g * group_velocity(omega, depth, g)) * integral


def _axisymmetric(ds, body_dofs) -> bool:
    """The body's coefficients show symmetry about its vertical axis: A, B of surge = sway and
    roll = pitch (then |X_heave| does not depend on the heading)."""
    rigid = {d.rigid: k for k, d in body_dofs}
    if not {0, 1, 3, 4} <= set(rigid):
        return False
    body = [k for k, _ in body_dofs]
    for name in ("added_mass", "radiation_damping"):
        X = _matrix_stack(ds, name, [0])[0]  # unit-consistent, (omega, i, j)
        scale = np.abs(np.diagonal(X[:, body][:, :, body], axis1=-2, axis2=-1)).max()
        for a, b in ((0, 1), (3, 4)):
            x, y = X[:, rigid[a], rigid[a]], X[:, rigid[b], rigid[b]]
            if np.abs(x - y).max() > 1e-2 * max(np.abs(x).max(), NEGLIGIBLE * scale, 1e-300):
                return False
    return True


def _haskind(ds) -> CheckResult:
    title = "Haskind: B_33 from |X_3|^2 over headings"
    speeds = _zero_speed(ds)
    if "excitation_force" not in ds or "radiation_damping" not in ds or not speeds:
        return CheckResult("haskind", title, NA, None, "needs zero-speed excitation and damping")
    s = speeds[0]
    beta, omega = ds[DIRECTION].values, ds[OMEGA].values
    rho, g = float(ds["rho"].values), float(ds["g"].values)
    depth = float(ds["water_depth"].values) if "water_depth" in ds else np.inf
    X = ds["excitation_force"].isel({SPEED: s}).transpose(OMEGA, DIRECTION, INFLUENCED).values
    B = ds["radiation_damping"].isel({SPEED: s}).transpose(OMEGA, INFLUENCED, RADIATING).values
    full_circle = beta.size > 1 and np.degrees(np.max(np.diff(np.concatenate([beta, [beta[0] + 2 * np.pi]])))) \
        <= HASKIND_MAX_GAP_DEG
    dofs = dsm.dof_info(_labels(ds))
    worst, notes, how = None, [], set()
    for body in sorted({d.body_index for d in dofs}):
        body_dofs = [(k, d) for k, d in enumerate(dofs) if d.body_index == body]
        heave = [k for k, d in body_dofs if d.rigid == 2]
        if not heave or not np.isfinite(X[:, :, heave[0]]).all():
            continue
        k = heave[0]
        if full_circle:
            implied = haskind_damping(X[:, :, k], beta, omega, rho=rho, g=g, depth=depth)
            how.add("integrated over the headings")
        elif _axisymmetric(ds, body_dofs):
            power = np.mean(np.abs(X[:, :, k]) ** 2, axis=1)
            implied = haskind_damping(np.sqrt(power)[:, None], np.array([0.0]), omega, rho=rho, g=g, depth=depth)
            how.add("|X_3| independent of heading (axisymmetric coefficients)")
        else:
            continue
        b = B[:, k, k]
        significant = np.abs(b) >= 0.1 * np.abs(b).max()
        error = float(np.median(np.abs(implied[significant] - b[significant]) / np.abs(b[significant])))
        notes.append(f"{dofs[k].label}: median relative error {error:.2%} over {int(significant.sum())} frequencies")
        worst = error if worst is None else max(worst, error)
    if worst is None:
        return CheckResult("haskind", title, NA, None, "needs the excitation over the full circle of headings "
                           f"(gap <= {HASKIND_MAX_GAP_DEG:g} deg) or an axisymmetric body")
    form = "B_33 = k/(8 pi rho g c_g) int |X_3|^2 d beta (Newman 1962), " + "; ".join(sorted(how))
    return CheckResult("haskind", title, _grade(worst, HASKIND), worst, f"{'; '.join(notes)} [{form}]")


def _restoring(ds) -> CheckResult:
    title = "heave/roll/pitch restoring > 0"
    if "hydrostatic_stiffness" not in ds:
        return CheckResult("restoring_positive", title, NA, None, "no restoring matrix")
    C = np.nan_to_num(ds["hydrostatic_stiffness"].values).copy()
    added = []
    for extra in ("external_stiffness", "hydrostatic_stiffness_additional"):
        if extra in ds and ds[extra].dims == (INFLUENCED, RADIATING):
            C = C + np.nan_to_num(ds[extra].values)
            added.append(extra)
    bad, values = [], []
    for k, dof in enumerate(dsm.dof_info(_labels(ds))):
        if dof.rigid in (2, 3, 4):
            values.append(f"C[{dof.label}] = {C[k, k]:.4g}")
            if C[k, k] <= 0:
                bad.append(f"{dof.label} ({C[k, k]:.4g} {'N/m' if dof.rigid == 2 else 'N m/rad'})")
    if not values:
        return CheckResult("restoring_positive", title, NA, None, "no heave, roll or pitch DOF")
    worst = min(np.diag(C)[[k for k, d in enumerate(dsm.dof_info(_labels(ds))) if d.rigid in (2, 3, 4)]])
    notes = (" (with " + ", ".join(added) + ")") if added else ""
    if ds.attrs.get("restoring_includes_gravity") == "false":
        notes += "; the restoring matrix has no gravity terms"
    if bad:
        return CheckResult("restoring_positive", title, FAIL, float(worst),
                           "statically unstable (or constrained): " + ", ".join(bad) + notes)
    return CheckResult("restoring_positive", title, PASS, float(worst), ", ".join(values) + notes)


def _inertia(ds, findings) -> CheckResult:
    title = "M_RB consistent with mass and CG"
    hits = [f for f in findings if f.code == "inertia_cg"]
    if hits:
        return CheckResult("inertia_cg", title, WARN, None, hits[0].message)
    if "inertia_matrix" not in ds or "center_of_gravity" not in ds:
        return CheckResult("inertia_cg", title, NA, None, "no inertia matrix or CG")
    return CheckResult("inertia_cg", title, PASS, None, "M(1,5), M(2,4), M(2,6), M(3,5), M(1,6), M(3,4) = m r_g")


def _rao_equation(ds) -> CheckResult:
    title = "motion RAO = solution of the equation of motion"
    needed = ("motion_rao", "excitation_force", "added_mass", "radiation_damping", "hydrostatic_stiffness",
              "inertia_matrix")
    missing = [n for n in needed if n not in ds]
    if missing:
        return CheckResult("rao_equation", title, NA, None, f"needs {', '.join(missing)}")
    speeds = _zero_speed(ds)
    if not speeds:  # checked at rest only: how a source's RAOs at speed took its speed terms is unverified
        return CheckResult("rao_equation", title, NA, None, "needs zero-speed data")
    ds = ds.isel({SPEED: speeds})
    from .physics import rao_relative_errors, solve_motion_rao

    try:
        solved = solve_motion_rao(ds)
    except np.linalg.LinAlgError:
        return CheckResult("rao_equation", title, FAIL, None, "the equation of motion is singular at some frequency")
    errors = rao_relative_errors(ds["motion_rao"], solved, significance=0.1)
    if not errors:
        return CheckResult("rao_equation", title, NA, None, "no significant motion RAO components")
    p90 = {dof: float(np.percentile(rel, 90)) for dof, rel in errors.items()}
    dof = max(p90, key=p90.get)
    detail = ", ".join(f"{d} {np.median(rel):.2%}/{p90[d]:.2%}" for d, rel in errors.items())
    return CheckResult("rao_equation", title, _grade(p90[dof], RAO), p90[dof],
                       f"relative error per DOF, median/90th percentile over the components above 10 % of the "
                       f"DOF's peak: {detail}; worst {dof}")


def _models(ds):
    from .fitting.statespace import radiation_state_space

    return [radiation_state_space(ds, s) for s in range(ds.sizes[SPEED])]


def _stability(ds) -> CheckResult:
    title = "fitted memory model stable"
    if "radiation_model_A" not in ds:
        return CheckResult("model_stability", title, NA, None, "no fitted radiation model")
    worst, margin_ok = -np.inf, True
    for A_r, _, _ in _models(ds):
        if A_r.size == 0:
            continue
        lam = np.linalg.eigvals(A_r)
        worst = max(worst, float(lam.real.max()))
        margin_ok &= bool(lam.real.max() < -STABILITY_MARGIN * np.abs(lam).max())
    if not np.isfinite(worst):
        return CheckResult("model_stability", title, NA, None, "the model has no states")
    status = PASS if margin_ok else (WARN if worst < 0 else FAIL)
    return CheckResult("model_stability", title, status, worst, f"largest real part of the poles {worst:.4g} 1/s")


def _passivity(ds) -> CheckResult:
    title = "fitted memory model passive"
    if "radiation_model_A" not in ds:
        return CheckResult("model_passivity", title, NA, None, "no fitted radiation model")
    from .fitting.statespace import frequency_response

    omega = ds[OMEGA].values
    grid = np.union1d(np.logspace(np.log10(omega.min() / 100), np.log10(omega.max() * 100), 4000), omega)
    worst_diag, worst_mimo, detail, mimo_detail = 0.0, 0.0, "", ""
    labels = _labels(ds)
    f = unit_consistent_factors(ds)
    for A_r, B_r, C_r in _models(ds):
        K = frequency_response(A_r, B_r, C_r, grid) * f[None, :, None] * f[None, None, :]  # unit-consistent
        diag = np.real(np.diagonal(K, axis1=1, axis2=2))
        peak = np.abs(diag).max(axis=0)
        fitted = peak > 0
        violation = np.where(fitted, np.maximum(0.0, -diag.min(axis=0)) / np.where(fitted, peak, 1.0), 0.0)
        k = int(np.argmax(violation))
        if violation[k] > worst_diag:
            worst_diag = float(violation[k])
            detail = f"; worst diagonal {labels[k]} at {grid[np.argmin(diag[:, k])]:.4g} rad/s"
        hermitian = (K + np.conj(np.swapaxes(K, 1, 2))) / 2
        scale = max(float(peak.max()), 1e-300)
        lam, vectors = np.linalg.eigh(hermitian)
        j = int(np.argmin(lam[:, 0]))
        if -lam[j, 0] / scale > worst_mimo:
            worst_mimo = float(-lam[j, 0] / scale)
            # the DOFs the violating direction moves (components above 10 % of the largest)
            v = np.abs(vectors[j, :, 0])
            dofs = [labels[n] for n in np.nonzero(v >= 0.1 * v.max())[0]]
            mimo_detail = f"; worst MIMO direction at {grid[j]:.4g} rad/s in {', '.join(dofs)}"
    message = (f"max(0, -min Re K_ii) = {worst_diag:.2e} of the entry's peak, max(0, -min eig (K + K^H)/2) = "
               f"{worst_mimo:.2e} of the largest diagonal (unit-consistent), on {grid.size} frequencies "
               f"{grid[0]:.3g}..{grid[-1]:.3g} rad/s{detail}{mimo_detail if worst_mimo > PASSIVITY_TOL else ''}")
    if worst_diag > PASSIVITY_TOL:
        return CheckResult("model_passivity", title, FAIL, worst_diag, message)
    if worst_mimo > PASSIVITY_TOL:
        return CheckResult("model_passivity", title, WARN, worst_mimo, "diagonal entries passive, MIMO model not: "
                           + message)
    return CheckResult("model_passivity", title, PASS, worst_diag, message)


def _response(ds) -> CheckResult:
    title = "fitted model responds like its data"
    if "radiation_model_A" not in ds:
        return CheckResult("model_response", title, NA, None, "no fitted radiation model")
    from .errors import Hydro2VesselError
    from .fitting.response import TARGET, response_error, worst_case

    try:
        err = response_error(ds)
    except (Hydro2VesselError, KeyError, ValueError, np.linalg.LinAlgError) as why:
        return CheckResult("model_response", title, NA, None, f"the response cannot be compared: {why}")
    w = worst_case(err)
    if w is None:
        return CheckResult("model_response", title, NA, None, "no DOF has a response to compare")
    worst = w["error"]
    heading = w["case"] if w["case"].startswith("unit force") else f"heading {w['case']}"
    where = f"{w['dof']} at U = {w['speed']:g} m/s, {heading}, {w['omega']:.3g} rad/s"
    message = (f"max |xi_model - xi_data| / max |xi_data| per DOF (fluid-memory.md §11), worst "
               f"{100 * worst:.2f} % ({where}); target {100 * TARGET:g} %"
               + (f"; {err.attrs['notes']}" if err.attrs["notes"] else ""))
    return CheckResult("model_response", title, PASS if worst <= TARGET else FAIL, worst, message)


def run_checks(ds: xr.Dataset) -> list[CheckResult]:
    """Every check of the module docstring, in a fixed order."""
    findings = validate(ds)
    return [
        _structure(findings),
        _symmetry(ds, "added_mass", "A symmetric at zero speed"),
        _symmetry(ds, "radiation_damping", "B symmetric at zero speed"),
        _damping_positive(ds),
        _kramers_kronig(ds),
        _high_frequency_limit(ds),
        _haskind(ds),
        _restoring(ds),
        _inertia(ds, findings),
        _rao_equation(ds),
        _stability(ds),
        _passivity(ds),
        _response(ds),
    ]


def format_table(results, width: int = 100) -> str:
    """The results as a text table: check, status, value, then the explanation (wrapped)."""
    import textwrap

    name_w = max(len(r.title) for r in results)
    lines = [f"{'check':<{name_w}}  {'status':<13}  {'value':>10}  detail", "-" * width]
    for r in results:
        value = "" if r.value is None else f"{r.value:.3g}"
        head = f"{r.title:<{name_w}}  {r.status:<13}  {value:>10}  "
        wrapped = textwrap.wrap(r.message, max(width - len(head), 30)) or [""]
        lines.append(head + wrapped[0])
        lines += [" " * len(head) + line for line in wrapped[1:]]
    counts = {s: sum(r.status == s for r in results) for s in (PASS, WARN, FAIL)}
    lines.append("-" * width)
    lines.append(f"{counts[PASS]} passed, {counts[WARN]} warning(s), {counts[FAIL]} failed")
    return "\n".join(lines)
