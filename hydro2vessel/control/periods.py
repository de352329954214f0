"""Natural periods, damping ratios and DP time constants from frequency-domain data.

The definitions are MSS's (``shipPeriods``, ``vesselPeriods``, ``DPperiods``), written from their
equations, with the differences ``docs/control-models.md`` lists:

* **decoupled** (at the CG): M_RB, A(omega), C moved from the reference point to the CG
  (X -> H(-r_g)^T X H(-r_g)); per restoring DOF i the root of omega^2 (M_ii + A_ii(omega)) = C_ii,
  and zeta_i = B_ii(omega_n) / (2 omega_n (M_ii + A_ii(omega_n)));
* **coupled** (at the reference point, normally CO): the generalised eigenproblem
  C x = omega^2 (M_RB + A(omega)) x over all six DOFs (free DOFs included: their inertia
  couplings are part of the mode), solved as omega^2 = lambda(omega) for the mode that stores the
  largest share of its potential energy in DOF i; zeta from the modal (Rayleigh-quotient)
  quantities x^T B x / (2 sqrt(x^T C x x^T M x));
* **time constants** of the unrestrained DOFs: T_i = (M_RB,ii + A_ii(0)) / D_ii with D the linear
  damping the simulator uses (viscous, external and additional damping, B(inf) at U > 0).

M and B include the extra mass and damping the hydro code used (``Coefficients``), so the periods
are those of the data RAO's equation of motion. Frequencies in rad/s, periods in s.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
from scipy.optimize import brentq

from .coefficients import Coefficients, coefficients

RESTORING_DOFS = ("Heave", "Roll", "Pitch")
UNRESTRAINED_DOFS = ("Surge", "Sway", "Yaw")


@dataclass
class Mode:
    """A natural mode: undamped natural frequency ``omega`` (rad/s) and damping ratio."""

    dof: str
    omega: float
    damping_ratio: float
    converged: bool
    in_band: bool = True
    note: str = ""
    shape: np.ndarray | None = None   # coupled modes: the undamped mode shape, entry of ``dof`` = 1
    root: complex = complex("nan")    # complex natural frequency omega_d + i sigma of the free decay


    @property
    def period(self) -> float:
        """Natural period 2 pi / omega_n (s)."""
        return float(2 * np.pi / self.omega) if self.omega > 0 else float("nan")

    @property
    def damped_period(self) -> float:
        """2 pi / omega_d (s), omega_d the real part of the complex natural frequency: the period
        of the free decay x ~ exp(-sigma t) cos(omega_d t)."""
        return float(2 * np.pi / self.root.real) if self.root.real > 0 else float("nan")

    def as_dict(self) -> dict:
        out = {"omega": _number(self.omega), "period": _number(self.period),
               "damping_ratio": _number(self.damping_ratio), "damped_omega": _number(self.root.real),
               "damped_period": _number(self.damped_period), "decay_rate": _number(self.root.imag),
               "converged": self.converged, "in_band": self.in_band}
        if self.shape is not None:
            out["mode_shape"] = [float(v) for v in self.shape]
        if self.note:
            out["note"] = self.note
        return out


def _number(x):
    return float(x) if x is not None and np.isfinite(x) else None


@dataclass
class Periods:
    """Result of :func:`natural_periods`."""

    coupled: dict
    decoupled: dict
    time_constants: dict
    forward_speed: float
    reference_point: list
    center_of_gravity: list
    added_mass_zero_source: str
    notes: list = field(default_factory=list)

    @property
    def converged(self) -> bool:
        return all(m.converged for m in list(self.coupled.values()) + list(self.decoupled.values()))

    def as_dict(self) -> dict:
        """The JSON layout of ``hydro2vessel periods --json``."""
        return {"coupled": {d: m.as_dict() for d, m in self.coupled.items()},
                "decoupled": {d: m.as_dict() for d, m in self.decoupled.items()},
                "time_constants": {d: _number(t) for d, t in self.time_constants.items()},
                "forward_speed": self.forward_speed, "reference_point": self.reference_point,
                "center_of_gravity": self.center_of_gravity,
                "added_mass_zero_frequency": self.added_mass_zero_source,
                "converged": self.converged, "notes": self.notes}


# ---------------------------------------------------------------------------------------------
# the complex natural frequency of the free decay
# ---------------------------------------------------------------------------------------------
def complex_root(coef: Coefficients, dofs, i: int, omega_n: float, zeta: float, iterations: int = 50) -> complex:
    """The root omega* = omega_d + i sigma of det Z(omega) = 0 nearest the mode of DOF ``i``
    (index into ``dofs``), Z(omega) = C - omega^2 M(omega) + i omega B(omega) over the DOFs
    ``dofs`` of ``coef`` (e^{+i omega t}: a decaying mode has Im omega* > 0).

    A(omega) and B(omega) are continued into the complex plane by their first-order Taylor
    expansion about Re omega*; since K(i w) = B + i w (A - A_inf) is then continued to first order
    too, this is the damped mode of the time-domain model, which differs from
    omega_n sqrt(1 - zeta^2) when A and B vary over the resonance's bandwidth. The extra matrices
    (additional blocks, external and viscous damping) are held at Re omega*, as the simulator
    holds them at its linearisation frequency. Solved as the cubic polynomial eigenproblem of the
    expansion (companion form), re-expanded about the new Re omega* until it settles.
    """
    sub = np.ix_(dofs, dofs)
    guess = complex(omega_n * np.sqrt(max(1 - zeta**2, 0.0)), zeta * omega_n)
    root = guess
    for _ in range(iterations):
        w0 = root.real
        h = 1e-6 * w0
        A0, B0, A_x, B_x, C = (x[sub] for x in coef.at(w0))
        Ap, Bp = (x[sub] for x in coef.at(w0 + h)[:2])
        Am, Bm = (x[sub] for x in coef.at(w0 - h)[:2])
        dA, dB = (Ap - Am) / (2 * h), (Bp - Bm) / (2 * h)
        M0 = coef.rigid_mass[sub] + A0 + A_x
        # Z(w) = P0 + w P1 + w^2 P2 + w^3 P3 with A, B linear in w about w0
        P = [C.astype(complex), 1j * (B0 + B_x - dB * w0), -(M0 - dA * w0) + 1j * dB, -dA.astype(complex)]
        n = M0.shape[0]
        eye, zero = np.eye(n), np.zeros((n, n))
        left = np.block([[zero, eye, zero], [zero, zero, eye], [-P[0], -P[1], -P[2]]])
        right = np.block([[eye, zero, zero], [zero, eye, zero], [zero, zero, P[3]]])
        lam, vec = scipy.linalg.eig(left, right)
        finite = np.isfinite(lam) & (np.nan_to_num(lam).real > 0)
        if not finite.any():
            return complex("nan")
        x = vec[:n]
        weight = np.abs(x[i]) / np.maximum(np.abs(x).max(axis=0), 1e-300)
        score = np.where(finite, np.abs(np.nan_to_num(lam) - guess) / np.maximum(weight, 1e-12), np.inf)
        new = complex(lam[int(np.argmin(score))])
        if abs(new - root) <= 1e-11 * abs(new):
            return new
        root = new
    return root


# ---------------------------------------------------------------------------------------------
# decoupled
# ---------------------------------------------------------------------------------------------
def _scan_grid(coef: Coefficients) -> np.ndarray:
    w = coef.nodes[coef.nodes > 0]
    return np.unique(np.concatenate([w, 0.5 * (w[1:] + w[:-1])]))


def _lowest_root(f, grid: np.ndarray, edge_root) -> tuple[float, bool, int]:
    """The lowest root of f (f < 0 at omega -> 0): (root, inside the grid, number of sign changes)."""
    values = np.array([f(w) for w in grid])
    positive = np.nonzero(values > 0)[0]
    changes = int(np.count_nonzero(np.diff(np.sign(values)) > 0))
    if not positive.size:
        return edge_root(), False, changes
    k = int(positive[0])
    lo = grid[k - 1] if k else 1e-9 * grid[0]
    return float(brentq(f, lo, grid[k], xtol=1e-14, rtol=1e-13)), True, changes + (k == 0)


def decoupled_modes(coef: Coefficients, dofs=RESTORING_DOFS) -> dict:
    """Decoupled natural frequencies and damping ratios at the CG (MSS ``shipPeriods``, dof = 0)."""
    at_cg = coef.moved(coef.center_of_gravity)
    out = {}
    for dof in dofs:
        i = at_cg.index(dof)

        def parts(w):
            M, B, C = at_cg.total(w)
            return M[i, i], B[i, i], C[i, i]

        C_low = parts(at_cg.omega[0])[2]
        if not C_low > 0:
            out[dof] = Mode(dof, float("nan"), float("nan"), False, note=f"no restoring in {dof} (C = {C_low:.4g})")
            continue

        def f(w):
            M, _, C = parts(w)
            return w**2 * M - C

        def edge():
            M, _, C = parts(at_cg.nodes[-1])
            return float(np.sqrt(C / M))

        w, inside, roots = _lowest_root(f, _scan_grid(at_cg), edge)
        M, B, _ = parts(w)
        note = "" if inside and at_cg.in_band(w) else "outside the data band: edge coefficients used"
        if roots > 1:
            note = (note + "; " if note else "") + f"{roots} roots of omega^2 M(omega) = C; the lowest is given"
        zeta = float(B / (2 * w * M))
        out[dof] = Mode(dof, w, zeta, True, at_cg.in_band(w), note, root=complex_root(at_cg, [i], 0, w, zeta))
    return out


# ---------------------------------------------------------------------------------------------
# coupled
# ---------------------------------------------------------------------------------------------
def _modes_at(coef: Coefficients, w: float):
    """Finite eigenpairs (lambda = omega^2, real vectors) of C x = lambda M(w) x, with the share of
    each mode's potential energy in every DOF (n, n_modes)."""
    M, B, C = coef.total(w)
    lam, vec = scipy.linalg.eig(C, M)
    keep = np.isfinite(lam) & (lam.real > 1e-12 * max(1.0, np.abs(lam[np.isfinite(lam)]).max(initial=0)))
    lam, vec = lam[keep].real, vec[:, keep].real
    pe = vec * (C @ vec)
    total = pe.sum(axis=0)
    share = pe / np.where(np.abs(total) > 0, total, np.inf)
    return lam, vec, share, M, B, C


def _selected(coef: Coefficients, w: float, i: int):
    lam, vec, share, M, B, C = _modes_at(coef, w)
    if not lam.size:
        return None
    k = int(np.argmax(share[i]))
    return lam[k], vec[:, k], M, B, C


def coupled_modes(coef: Coefficients, dofs=RESTORING_DOFS, guesses: dict | None = None,
                  iterations: int = 200, tol: float = 1e-12) -> dict:
    """Coupled natural frequencies at the reference point (MSS ``vesselPeriods``, 'coupled'):
    omega^2 = lambda_i(omega) by fixed-point iteration from ``guesses`` (default: the decoupled
    values), then a bracketed root when the iteration does not settle."""
    guesses = guesses or {d: m.omega for d, m in decoupled_modes(coef, dofs).items()}
    out = {}
    for dof in dofs:
        i = coef.index(dof)
        w = guesses.get(dof, float("nan"))
        if not np.isfinite(w) or w <= 0:
            out[dof] = Mode(dof, float("nan"), float("nan"), False, note=f"no restoring mode in {dof}")
            continue
        converged = False
        for _ in range(iterations):
            sel = _selected(coef, w, i)
            if sel is None:
                break
            w_new = float(np.sqrt(sel[0]))
            if abs(w_new - w) <= tol * w:
                w, converged = w_new, True
                break
            w = w_new
        if not converged:
            w, converged = _bracketed(coef, i, w)
        sel = _selected(coef, w, i) if np.isfinite(w) else None
        if sel is None:
            out[dof] = Mode(dof, float("nan"), float("nan"), False, note=f"no finite mode dominated by {dof}")
            continue
        _, x, M, B, C = sel
        zeta = float(x @ B @ x / (2 * np.sqrt(abs(x @ C @ x) * (x @ M @ x))))
        note = "" if coef.in_band(w) else "outside the data band: edge coefficients used"
        if not converged:
            note = (note + "; " if note else "") + "the iteration omega^2 = lambda(omega) did not converge"
        out[dof] = Mode(dof, w, zeta, converged, coef.in_band(w), note, x / x[i],
                        complex_root(coef, list(range(coef.n)), i, w, zeta))
    return out


def _bracketed(coef: Coefficients, i: int, w0: float) -> tuple[float, bool]:
    """g(omega) = omega^2 - lambda_i(omega) = 0 by bisection on the sign change nearest ``w0``."""
    def g(w):
        sel = _selected(coef, w, i)
        return np.nan if sel is None else w**2 - sel[0]

    grid = _scan_grid(coef)
    values = np.array([g(w) for w in grid])
    ok = np.isfinite(values[:-1]) & np.isfinite(values[1:])
    change = np.nonzero(ok & (np.sign(values[:-1]) < 0) & (np.sign(values[1:]) > 0))[0]
    if not change.size:
        return w0, False
    k = int(change[np.argmin(np.abs(grid[change] - w0))])
    w = float(brentq(g, grid[k], grid[k + 1], xtol=1e-14, rtol=1e-13))
    return w, abs(g(w)) <= 1e-8 * w**2


# ---------------------------------------------------------------------------------------------
# low-frequency mass and damping, time constants
# ---------------------------------------------------------------------------------------------
def low_frequency_added_mass(ds, coef: Coefficients, speed_index: int = 0) -> tuple[np.ndarray, str]:
    """A(0) (n, n) and where it came from: computed by the hydro code; else the fitted memory
    model's A_inf + K_hat's low-frequency limit (the A(0) the simulator's vessel has, P10); else
    A at the lowest data frequency (noted)."""
    if coef.added_mass_zero is not None:
        return coef.added_mass_zero, "computed"
    if "radiation_model_A" in ds and coef.added_mass_infinite is not None:
        from ..fitting import radiation_state_space
        from ..simulation.model import CumminsModel

        n = coef.n
        model = CumminsModel(coef.dofs, coef.rigid_mass, coef.added_mass_infinite, np.zeros((n, n)),
                             np.zeros((n, n)), *radiation_state_space(ds, speed_index))
        return model.low_frequency_added_mass(), "fitted memory model (A_inf - C_r A_r^-2 B_r)"
    return coef.added_mass[0], f"A at the lowest data frequency {coef.omega[0]:.4g} rad/s (A(0) not known)"


def low_frequency_damping(coef: Coefficients) -> np.ndarray:
    """D = B_v + B_ext + B_add (at the lowest data frequency) + B(inf) (U > 0): the linear damping of
    the simulator's model, which the fluid memory leaves in steady state (K_hat(0) = 0)."""
    D = coef.extra_damping[0].copy()
    if coef.damping_infinite is not None:
        D = D + coef.damping_infinite
    return D


def time_constants(coef: Coefficients, A0: np.ndarray, dofs=UNRESTRAINED_DOFS) -> tuple[dict, list]:
    """T_i = (M_RB,ii + A_ii(0) + A_extra,ii) / D_ii (s) of the unrestrained DOFs; None where D_ii = 0."""
    D = low_frequency_damping(coef)
    out, notes = {}, []
    for dof in dofs:
        i = coef.index(dof)
        M = coef.rigid_mass[i, i] + A0[i, i] + coef.extra_mass[0][i, i]
        if D[i, i] > 0:
            out[dof] = float(M / D[i, i])
        else:
            out[dof] = None
            notes.append(f"{dof}: no linear damping (viscous, external or additional), so no time constant; "
                         "add it with 'hydro2vessel convert --time-constants'")
    return out, notes


def natural_periods(ds, speed_index: int = 0, heading: float | None = None) -> Periods:
    """Coupled and decoupled natural periods of heave, roll and pitch, their damping ratios and
    the time constants of surge, sway and yaw, at forward speed ``speed_index``; heading-dependent
    terms at ``heading`` (rad; default beam seas)."""
    coef = coefficients(ds, speed_index, heading, purpose="natural periods")
    return periods_of(coef, *low_frequency_added_mass(ds, coef, speed_index))


def periods_of(coef: Coefficients, A0: np.ndarray, A0_source: str = "") -> Periods:
    decoupled = decoupled_modes(coef)
    coupled = coupled_modes(coef, guesses={d: m.omega for d, m in decoupled.items()})
    taus, notes = time_constants(coef, A0)
    notes = list(coef.notes) + notes
    for name, entries in coef.missing.items():
        labels = ", ".join(f"{coef.dofs[i]}-{coef.dofs[j]}" for i, j in entries)
        notes.append(f"{name}: entries not provided by the source taken as 0: {labels}")
    for kind, modes in (("coupled", coupled), ("decoupled", decoupled)):
        notes += [f"{kind} {d}: {m.note}" for d, m in modes.items() if m.note]
    return Periods(coupled, decoupled, taus, coef.forward_speed, coef.reference_point.tolist(),
                   coef.center_of_gravity.tolist(), A0_source, notes)


__all__ = ["Mode", "Periods", "natural_periods", "periods_of", "coupled_modes", "decoupled_modes",
           "time_constants", "low_frequency_added_mass", "low_frequency_damping", "RESTORING_DOFS",
           "UNRESTRAINED_DOFS"]
