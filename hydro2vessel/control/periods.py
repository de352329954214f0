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

from ..transforms import dispersion_parameters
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
    root_source: str = ""             # how ``root`` was found (first-order continuation or model pole)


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
               "damped_period": _number(self.damped_period),
               "decay_rate": _number(self.root.imag if np.isfinite(self.root) else float("nan")),
               "converged": bool(self.converged), "in_band": bool(self.in_band)}
        if self.root_source:
            out["damped_root_from"] = self.root_source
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
                "converged": bool(self.converged), "notes": self.notes}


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
        if not (np.isfinite(root) and root.real > 0):
            return complex("nan")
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
        finite = np.nonzero(np.isfinite(lam))[0]
        finite = finite[lam[finite].real > 0]
        if not finite.size:
            return complex("nan")
        x = vec[:n, finite]
        weight = np.abs(x[i]) / np.maximum(np.abs(x).max(axis=0), 1e-300)
        score = np.abs(lam[finite] - guess) / np.maximum(weight, 1e-12)
        new = complex(lam[finite[int(np.argmin(score))]])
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


def _lowest_root(f, grid: np.ndarray, values: np.ndarray, edge_root) -> tuple[float, bool, int]:
    """The lowest root of f (f < 0 at omega -> 0; ``values`` = f on ``grid``): (root, found on the
    grid, number of upward sign changes)."""
    positive = np.nonzero(values > 0)[0]
    changes = int(np.count_nonzero(np.diff(np.sign(values)) > 0))
    if not positive.size:
        return edge_root(), False, changes
    k = int(positive[0])
    lo = grid[k - 1] if k else 1e-9 * grid[0]
    return float(brentq(f, lo, grid[k], xtol=1e-14, rtol=1e-13)), True, changes + (k == 0)


def decoupled_modes(coef: Coefficients, dofs=RESTORING_DOFS, damped: bool = True) -> dict:
    """Decoupled natural frequencies and damping ratios at the CG (MSS ``shipPeriods``, dof = 0);
    ``damped``: also the complex natural frequency of the free decay."""
    at_cg = coef.moved(coef.center_of_gravity)
    grid = _scan_grid(at_cg)
    M_grid, _, C_grid = at_cg.total(grid)
    out = {}
    for dof in dofs:
        i = at_cg.index(dof)
        if not C_grid[0, i, i] > 0:
            out[dof] = Mode(dof, float("nan"), float("nan"), False,
                            note=f"no restoring in {dof} (C = {C_grid[0, i, i]:.4g})")
            continue

        def f(w):
            M, _, C = at_cg.total(w)
            return w**2 * M[i, i] - C[i, i]

        def edge():
            M, _, C = at_cg.total(at_cg.nodes[-1])
            return float(np.sqrt(C[i, i] / M[i, i]))

        w, inside, roots = _lowest_root(f, grid, grid**2 * M_grid[:, i, i] - C_grid[:, i, i], edge)
        M, B, _ = at_cg.total(w)
        note = "" if inside and at_cg.in_band(w) else "outside the data band: edge coefficients used"
        if roots > 1:
            note = (note + "; " if note else "") + f"{roots} roots of omega^2 M(omega) = C; the lowest is given"
        zeta = float(B[i, i] / (2 * w * M[i, i]))
        root = complex_root(at_cg, [i], 0, w, zeta) if damped else complex("nan")
        out[dof] = Mode(dof, w, zeta, True, at_cg.in_band(w), note, root=root,
                        root_source=CONTINUATION if damped else "")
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


def _selected(coef: Coefficients, w: float, i: int, reference=None):
    """The mode of DOF i: the largest share of its potential energy in DOF i or, given a
    ``reference`` shape (continuation along a parameter), the largest mass-weighted correlation
    with it."""
    lam, vec, share, M, B, C = _modes_at(coef, w)
    if not lam.size:
        return None
    if reference is None:
        k = int(np.argmax(share[i]))
    else:
        Ms = 0.5 * (M + M.T)
        mac = np.abs(vec.T @ Ms @ reference) / np.sqrt(np.einsum("ik,ij,jk->k", vec, Ms, vec) * (reference @ Ms @ reference))
        k = int(np.argmax(mac))
    return lam[k], vec[:, k], M, B, C


def coupled_modes(coef: Coefficients, dofs=RESTORING_DOFS, guesses: dict | None = None,
                  iterations: int = 200, tol: float = 1e-12, shapes: dict | None = None,
                  damped: bool = True) -> dict:
    """Coupled natural frequencies at the reference point (MSS ``vesselPeriods``, 'coupled'):
    omega^2 = lambda_i(omega) by fixed-point iteration from ``guesses`` (default: the decoupled
    values), then a bracketed root when the iteration does not settle. ``shapes``: follow the
    modes most like these shapes (a sweep over a parameter) instead of the energy share;
    ``damped``: also the complex natural frequency of the free decay."""
    guesses = guesses or {d: m.omega for d, m in decoupled_modes(coef, dofs, damped=False).items()}
    shapes = shapes or {}
    out = {}
    for dof in dofs:
        i = coef.index(dof)
        w = guesses.get(dof, float("nan"))
        if not np.isfinite(w) or w <= 0:
            out[dof] = Mode(dof, float("nan"), float("nan"), False, note=f"no restoring mode in {dof}")
            continue
        converged = False
        reference = shapes.get(dof)
        for _ in range(iterations):
            sel = _selected(coef, w, i, reference)
            if sel is None:
                break
            w_new = float(np.sqrt(sel[0]))
            if abs(w_new - w) <= tol * w:
                w, converged = w_new, True
                break
            w = w_new
        if not converged:
            w, converged = _bracketed(coef, i, w, reference)
        sel = _selected(coef, w, i, reference) if np.isfinite(w) else None
        if sel is None:
            out[dof] = Mode(dof, float("nan"), float("nan"), False, note=f"no finite mode dominated by {dof}")
            continue
        _, x, M, B, C = sel
        zeta = float(x @ B @ x / (2 * np.sqrt(abs(x @ C @ x) * (x @ M @ x))))
        note = "" if coef.in_band(w) else "outside the data band: edge coefficients used"
        if not converged:
            note = (note + "; " if note else "") + "the iteration omega^2 = lambda(omega) did not converge"
        root = complex_root(coef, list(range(coef.n)), i, w, zeta) if damped else complex("nan")
        out[dof] = Mode(dof, w, zeta, converged, coef.in_band(w), note, x / x[i], root,
                        CONTINUATION if damped else "")
    return out


def _bracketed(coef: Coefficients, i: int, w0: float, reference=None) -> tuple[float, bool]:
    """g(omega) = omega^2 - lambda_i(omega) = 0 by bisection on the sign change nearest ``w0``."""
    def g(w):
        sel = _selected(coef, w, i, reference)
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
    result = periods_of(coef, *low_frequency_added_mass(ds, coef, speed_index))
    if "radiation_model_A" in ds:
        result.notes += model_roots(ds, speed_index, heading, result.coupled)
    return result


CONTINUATION = "first-order continuation of A(w), B(w) into the complex plane"
MODEL_POLE = "pole of the fitted fluid-memory model (the vessel simulate integrates)"
DOMINANT_SHARE = 2.0 / 3.0   # a pole is "the" mode's when it carries this share of its free response


def model_roots(ds, speed_index: int, heading: float | None, modes: dict) -> list:
    """Replace the damped root of each coupled mode by the pole of the dataset's fitted vessel
    model (M + A_inf, memory, B, C: the state matrix of ``simulate``) that carries the most of the
    mode's free response: the decay started in the undamped mode shape, x(t) = sum_k r_k e^{lambda_k t},
    r_k = v_k (w_k^H x0) / (w_k^H v_k), weighted by sqrt(C_ii) so that DOF channels compare as
    energies, among the poles within 30 % of the continued root — when one pole carries at least
    two thirds of it; a mode spread over several poles keeps the continued root, with a note. Heavily damped modes (pitch of a ship at 20-35 % of critical) are not fixed by
    real-axis data to better than a few per cent (docs/control-models.md §5); the model's pole is
    exact for the model every run uses. Extra matrices at Re omega* and ``heading`` as
    :func:`complex_root` holds them. Returns notes."""
    import warnings

    from ..simulation.model import CumminsModel

    notes: list = []
    for mode in modes.values():
        if mode.shape is None or not np.isfinite(mode.root):
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model = CumminsModel.from_dataset(ds, speed_index, linearisation_frequency=mode.root.real,
                                              heading=np.pi / 2 if heading is None else heading)
        n = model.n
        lam, left, right = scipy.linalg.eig(model.system_matrices()[0], left=True, right=True)
        x0 = np.zeros(lam.size, complex)
        x0[:n] = mode.shape
        share = (left.conj().T @ x0) / np.einsum("ij,ij->j", left.conj(), right)
        weight = np.sqrt(np.clip(np.diag(model.stiffness), 0.0, None))
        energy = np.abs(right[:n] * share[None]) * weight[:, None]
        i = model.dofs.index(mode.dof)
        # near the continued root (within 30 %): memory states have their own poles whose large,
        # mutually cancelling residues would otherwise win
        candidates = np.nonzero((lam.imag > 0) & (np.abs(lam - 1j * mode.root) < 0.3 * abs(mode.root)))[0]
        if not candidates.size:
            continue
        k = candidates[int(np.argmax(energy[i, candidates]))]
        dominance = energy[i, k] / energy[i, candidates].sum()
        if dominance < DOMINANT_SHARE:
            notes.append(f"coupled {mode.dof}: the mode is spread over several poles of the fitted model (the "
                         f"largest carries {100 * dominance:.0f} % of its free response): damped root from the "
                         "continuation")
            continue
        mode.root = complex(lam[k].imag, -lam[k].real)
        mode.root_source = MODEL_POLE
    return notes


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


# ---------------------------------------------------------------------------------------------
# loading conditions (MSS loadcond, computed)
# ---------------------------------------------------------------------------------------------
LOADING_MODEL = {
    "GM": "GM_T and GM_L varied together by moving the CG vertically (KG) at constant displacement: C44 and "
          "C55 change by m g dz_g, M_RB about the reference point follows the new CG with the radii of gyration "
          "about the CG kept; A(w), B(w) and the other restoring terms are unchanged, which is exact in linear "
          "theory (the hull and its waterline do not move)",
    "draught": "draught varied by adding or removing mass at the CG: the displacement changes by rho A_wp dT "
               "(wall-sided hull at the design waterline, A_wp = C33 / (rho g)), M_RB scales with it (same CG "
               "and radii of gyration), C44 and C55 scale with the displacement (GM_T and GM_L kept), C33 and the "
               "waterplane coupling terms are unchanged, and A(w), B(w) are those of the design draught: valid "
               "for small changes of the draught",
}


def _with_rigid_body(coef: Coefficients, scale: float, cg) -> np.ndarray:
    """M_RB about the reference point for the mass and inertias about the CG scaled by ``scale``
    and the CG moved to ``cg`` (conventions §8.4)."""
    from ..transforms import H_matrix

    to_cg = H_matrix(-(coef.center_of_gravity - coef.reference_point))
    at_cg = scale * (to_cg.T @ coef.rigid_mass @ to_cg)
    back = H_matrix(np.asarray(cg, float) - coef.reference_point)
    return back.T @ at_cg @ back


def _outwards(values: np.ndarray, design_value: float) -> list[int]:
    """Indices of ``values`` nearest the design value first (a continuation runs outwards)."""
    return [int(k) for k in np.argsort(np.abs(np.asarray(values) - design_value), kind="stable")]


def design_metacentric_heights(coef: Coefficients, g: float) -> tuple[float, float]:
    """GM_T = C44 / (m g), GM_L = (C55 - C35^2 / C33) / (m g) from the restoring about the reference
    point (gravity terms included; formats/mss.md §2.1)."""
    C = coef.stiffness[0]
    m = coef.rigid_mass[0, 0]
    i3, i4, i5 = (coef.index(d) for d in RESTORING_DOFS)
    return float(C[i4, i4] / (m * g)), float((C[i5, i5] - C[i3, i5] * C[i5, i3] / C[i3, i3]) / (m * g))


def loading_conditions(ds, speed_index: int = 0, heading: float | None = None, gm_t=None, draught=None,
                       n: int = 25):
    """Roll and pitch periods against GM_T and GM_L, heave period against draught, computed (coupled
    and decoupled) for the loading-condition model of :data:`LOADING_MODEL`. ``gm_t`` and
    ``draught``: the values (m) to compute (default 0.25-1.5 GM_T and 0.8-1.2 T). Returns an
    xarray Dataset."""
    import dataclasses

    import xarray as xr

    from ..errors import Hydro2VesselError

    if str(ds.attrs.get("restoring_includes_gravity", "true")).lower() == "false":
        raise Hydro2VesselError("the restoring matrix does not include the gravity terms: GM (and its change with "
                                "KG) cannot be taken from it")
    coef = coefficients(ds, speed_index, heading, purpose="the loading-condition periods")
    g = dispersion_parameters(ds)[1]
    rho = float(ds["rho"].values) if "rho" in ds else 1025.0
    T0 = float(ds["draught"].values) if "draught" in ds and np.isfinite(ds["draught"].values) else None
    GM_T0, GM_L0 = design_metacentric_heights(coef, g)
    if not GM_T0 > 0:
        raise Hydro2VesselError(f"the design GM_T = {GM_T0:.4g} m is not positive")
    gm_t = np.linspace(0.25 * GM_T0, 1.5 * GM_T0, n) if gm_t is None else np.asarray(gm_t, float)
    i3, i4, i5 = (coef.index(d) for d in RESTORING_DOFS)
    m = coef.rigid_mass[0, 0]

    design = periods_of(coef, coef.added_mass[0])
    track = {}

    def periods_for(c, start):
        """Periods of the modified coefficients, each coupled mode followed from the design point
        (sweeps run outwards from it) by its shape, so that veering modes keep their labels."""
        dec = decoupled_modes(c, damped=False)
        previous = track.get(start) or {d: (design.coupled[d].omega, design.coupled[d].shape) for d in RESTORING_DOFS}
        cpl = coupled_modes(c, guesses={d: previous[d][0] for d in RESTORING_DOFS},
                            shapes={d: previous[d][1] for d in RESTORING_DOFS}, damped=False)
        track[start] = {d: (cpl[d].omega, cpl[d].shape) for d in RESTORING_DOFS}
        return {d: (cpl[d].period, dec[d].period) for d in RESTORING_DOFS}


    gm_rows = [None] * gm_t.size
    for k in _outwards(gm_t, GM_T0):
        dz = gm_t[k] - GM_T0
        cg = coef.center_of_gravity + np.array([0.0, 0.0, dz])
        C = coef.stiffness.copy()
        C[:, i4, i4] += m * g * dz
        C[:, i5, i5] += m * g * dz
        gm_rows[k] = periods_for(dataclasses.replace(coef, rigid_mass=_with_rigid_body(coef, 1.0, cg),
                                                     stiffness=C, center_of_gravity=cg), np.sign(dz))
    out = {"period_roll": (("GM_T",), [r["Roll"][0] for r in gm_rows]),
           "period_roll_decoupled": (("GM_T",), [r["Roll"][1] for r in gm_rows]),
           "period_pitch": (("GM_T",), [r["Pitch"][0] for r in gm_rows]),
           "period_pitch_decoupled": (("GM_T",), [r["Pitch"][1] for r in gm_rows]),
           "GM_L": (("GM_T",), GM_L0 + gm_t - GM_T0)}
    coords = {"GM_T": gm_t}
    if T0 is not None:
        draught = np.linspace(0.8 * T0, 1.2 * T0, n) if draught is None else np.asarray(draught, float)
        A_wp = coef.stiffness[0][i3, i3] / (rho * g)
        rows = [None] * draught.size
        for k in _outwards(draught, T0):
            scale = (m + rho * A_wp * (draught[k] - T0)) / m
            if scale <= 0:
                raise Hydro2VesselError(f"draught {draught[k]:g} m leaves no displacement in the wall-sided model")
            C = coef.stiffness.copy()
            C[:, i4, i4] *= scale
            C[:, i5, i5] *= scale
            rows[k] = periods_for(dataclasses.replace(
                coef, rigid_mass=_with_rigid_body(coef, scale, coef.center_of_gravity), stiffness=C),
                2 + np.sign(draught[k] - T0))
        out["period_heave"] = (("draught",), [r["Heave"][0] for r in rows])
        out["period_heave_decoupled"] = (("draught",), [r["Heave"][1] for r in rows])
        coords["draught"] = draught
    result = xr.Dataset(out, coords=coords)
    result.attrs = {"GM_T_design": GM_T0, "GM_L_design": GM_L0, "draught_design": T0 if T0 is not None else np.nan,
                    **{f"period_{d.lower()}_design": design.coupled[d].period for d in RESTORING_DOFS},
                    **{f"period_{d.lower()}_decoupled_design": design.decoupled[d].period for d in RESTORING_DOFS},
                    "model_GM": LOADING_MODEL["GM"], "model_draught": LOADING_MODEL["draught"]}
    return result


__all__ = ["loading_conditions", "LOADING_MODEL", "Mode", "Periods", "natural_periods", "periods_of", "coupled_modes", "decoupled_modes",
           "time_constants", "low_frequency_added_mass", "low_frequency_damping", "RESTORING_DOFS",
           "UNRESTRAINED_DOFS"]
