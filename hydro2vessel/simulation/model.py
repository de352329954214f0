"""The Cummins model of a vessel (simulation.md §1–2), assembled from a canonical dataset.

    (M_RB + A_inf + A_ext) nu' + mu + B_lin nu_r + (C + C_ext + C_moor + E_U) eta = tau,
    x_r' = A_r x_r + B_r delta_nu,   mu = C_r x_r,

about the dataset's reference point, in body axes; B_lin = B_v + B_ext + B_inf (never B(omega_max):
the memory model carries the whole frequency-dependent damping). The memory model is read only
through :func:`hydro2vessel.fitting.radiation_state_space`. Frequency-dependent extra matrices
(VERES additional blocks, heading-dependent roll damping) are evaluated at one linearisation
frequency and heading, and the model's ``notes`` say so.

At forward speed U (one ``forward_speed`` of the dataset) the radiation force is
F_rad = -A_inf(U) nu' - B_inf(U) nu - E_U eta - mu, the fitted radiation impedance
H(s) = s A_inf(U) + B_inf(U) + E_U / s + K_U(s) reproducing B(omega, U) + i omega A(omega, U): the
speed terms of the data that are not fluid memory (B_inf(U), the 1/omega^2 part of A(omega, U)
carried by the "radiation restoring" E_U) enter as constant matrices, only the strictly proper
remainder K_U is memory. A dataset at U > 0 without B_inf(U) and E_U (unfitted, or fitted by a
version that did not store them) is refused: its memory model lacks the speed terms.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from .. import dataset as dsm
from ..dataset import DIRECTION, INFLUENCED, OMEGA, RADIATING, SPEED
from ..errors import Hydro2VesselError
from ..fitting import frequency_response, radiation_state_space
from ..fitting.statespace import modal_form

# MSS-like viscous defaults (explicit option only): time constants of surge, sway, yaw (s)
DEFAULT_TIME_CONSTANTS = {"Surge": 50.0, "Sway": 100.0, "Yaw": 20.0}


@dataclass(kw_only=True)
class CumminsModel:
    """Matrices of the linear Cummins model (n = 6 N_bodies DOFs, n_r memory states), SI units."""

    dofs: list
    mass: np.ndarray                 # M_RB (n, n)
    added_mass: np.ndarray           # A_inf (n, n)
    damping: np.ndarray              # B_lin (n, n)
    restoring: np.ndarray            # C + C_ext + C_add (n, n)
    memory_A: np.ndarray             # A_r (n_r, n_r), 1/s
    memory_B: np.ndarray             # B_r (n_r, n)
    memory_C: np.ndarray             # C_r (n, n_r)
    extra_mass: np.ndarray | None = None        # A_ext + A_add (n, n)
    mooring_stiffness: np.ndarray | None = None  # linear mooring springs (n, n)
    added_mass_zero: np.ndarray | None = None   # A(0), for low-frequency controller design
    radiation_restoring: np.ndarray | None = None  # E_U (n, n): the 1/s term of the radiation impedance
    bodies: list = field(default_factory=lambda: [None])
    reference_points: np.ndarray = field(default_factory=lambda: np.zeros((1, 3)))  # per body, m from CO
    centers_of_gravity: np.ndarray | None = None  # per body, m from CO
    forward_speed: float = 0.0
    notes: list = field(default_factory=list)

    def __post_init__(self):
        n = len(self.dofs)
        for name in ("mass", "added_mass", "damping", "restoring"):
            value = np.asarray(getattr(self, name), float)
            if value.shape != (n, n):
                raise Hydro2VesselError(f"model matrix {name} has shape {value.shape}, expected ({n}, {n})")
            setattr(self, name, value)
        nr = int(round(np.sqrt(np.size(self.memory_A))))    # square; 0 states for a body without memory
        self.memory_A = np.asarray(self.memory_A, float).reshape(nr, nr)
        self.memory_B = np.asarray(self.memory_B, float).reshape(nr, n)
        self.memory_C = np.asarray(self.memory_C, float).reshape(n, nr)
        if self.extra_mass is None:
            self.extra_mass = np.zeros((n, n))
        if self.mooring_stiffness is None:
            self.mooring_stiffness = np.zeros((n, n))
        self.radiation_restoring = np.zeros((n, n)) if self.radiation_restoring is None else \
            np.asarray(self.radiation_restoring, float).reshape(n, n)
        self.reference_points = np.atleast_2d(np.asarray(self.reference_points, float))

    # -- sizes and totals -------------------------------------------------------------------
    @property
    def n(self) -> int:
        return len(self.dofs)

    @property
    def n_memory(self) -> int:
        return self.memory_A.shape[0]

    @property
    def n_states(self) -> int:
        return 2 * self.n + self.n_memory

    @property
    def total_mass(self) -> np.ndarray:
        """M = M_RB + A_inf + A_ext, the matrix multiplying nu'."""
        return self.mass + self.added_mass + self.extra_mass

    @property
    def stiffness(self) -> np.ndarray:
        """C + C_ext + C_moor + E_U, the linear restoring of the state equation (E_U: the
        forward-speed radiation restoring, zero at rest)."""
        return self.restoring + self.mooring_stiffness + self.radiation_restoring

    def low_frequency_added_mass(self) -> np.ndarray:
        """A(0): the dataset's when given, else A_inf - C_r A_r^-2 B_r from the memory model (fluid-memory P10)."""
        if self.added_mass_zero is not None and np.isfinite(self.added_mass_zero).all():
            return self.added_mass_zero
        if self.n_memory == 0:
            return self.added_mass
        Ainv = np.linalg.inv(self.memory_A)
        return self.added_mass - self.memory_C @ Ainv @ Ainv @ self.memory_B

    # -- state space ------------------------------------------------------------------------
    def system_matrices(self, memory_input: str = "nu_r"):
        """F (n_x, n_x) and G (n_x, 2n) of x' = F x + G [tau; nu_c], x = [eta, nu, x_r].

        tau is every load except memory, B_lin nu_r and restoring; nu_c the current velocity in
        body axes, entering through B_lin nu_r and (``memory_input="nu_r"``) the memory input.
        Linear kinematics: eta' = nu.
        """
        if memory_input not in ("nu_r", "nu"):
            raise Hydro2VesselError(f"memory_input must be 'nu_r' or 'nu', not {memory_input!r}")
        n = self.n
        Minv = np.linalg.inv(self.total_mass)
        F = np.zeros((self.n_states, self.n_states))
        F[:n, n:2 * n] = np.eye(n)
        F[n:2 * n, :n] = -Minv @ self.stiffness
        F[n:2 * n, n:2 * n] = -Minv @ self.damping
        F[n:2 * n, 2 * n:] = -Minv @ self.memory_C
        F[2 * n:, n:2 * n] = self.memory_B
        F[2 * n:, 2 * n:] = self.memory_A
        G = np.zeros((self.n_states, 2 * n))
        G[n:2 * n, :n] = Minv
        G[n:2 * n, n:] = Minv @ self.damping
        if memory_input == "nu_r":
            G[2 * n:, n:] = -self.memory_B
        return F, G

    def eigenvalues(self) -> np.ndarray:
        return np.linalg.eigvals(self.system_matrices()[0])

    def vessel_eigenvalues(self) -> np.ndarray:
        """The eigenvalues of the state matrix whose modes live mostly in the vessel states
        [eta, nu]: participation factors |l_k,i r_i,k| (left and right eigenvectors, scale-free)
        summed over the vessel states above one half. The others are the memory's own modes,
        which the RK4 path integrates exponentially (they set no step limit there)."""
        F = self.system_matrices()[0]
        lam, right = np.linalg.eig(F)
        try:
            left = np.linalg.inv(right)
        except np.linalg.LinAlgError:
            return lam
        share = np.abs(left * right.T)
        total = share.sum(axis=1)
        vessel = share[:, :2 * self.n].sum(axis=1) / np.where(total > 0, total, 1.0)
        return lam[vessel > 0.5]

    def restoring_modes(self) -> list:
        """(dof label, omega_n rad/s, zeta) of every DOF with restoring (C_ii > 0), from the model's
        own frequency response (simulation.md §9.1, decoupled estimate):
        omega_n^2 = C_ii / (M_ii + A_hat_ii(omega_n)) by fixed point, A_hat = A_inf + Im K_hat / omega,
        zeta = (Re K_hat_ii(omega_n) + B_lin,ii) / (2 omega_n (M_ii + A_hat_ii(omega_n))).

        These are the vessel's natural modes; the state matrix also has eigenvalues of memory states
        that the motions hardly excite (lightly damped poles of off-diagonal entries), which must not
        set transient allowances or resolution warnings."""
        C = np.diag(self.stiffness)
        M = np.diag(self.mass + self.extra_mass)
        kernel_diagonal = self._kernel_diagonal()
        modes = []
        for i in np.nonzero(C > 0)[0]:
            w = np.sqrt(C[i] / (M[i] + self.added_mass[i, i]))
            for _ in range(50):
                w_new = np.sqrt(C[i] / (M[i] + self.added_mass[i, i] + kernel_diagonal(w)[i].imag / w))
                if abs(w_new - w) < 1e-10 * w:
                    break
                w = w_new
            K = kernel_diagonal(w)[i]
            inertia = M[i] + self.added_mass[i, i] + K.imag / w
            modes.append((self.dofs[i], float(w), float((K.real + self.damping[i, i]) / (2.0 * w * inertia))))
        return modes

    def _kernel_diagonal(self):
        """w -> diag K_hat(i w) (n,), from one eigendecomposition of A_r (the fixed points of
        :meth:`restoring_modes` evaluate it dozens of times)."""
        if self.n_memory == 0:
            return lambda w: np.zeros(self.n, complex)
        modal = modal_form(self.memory_A, self.memory_B, self.memory_C)
        if modal is None:
            return lambda w: np.diag(self.memory_kernel([w])[0])
        lam, left, right = modal
        residues = left * right.T  # (n, n_r): the diagonal terms only
        return lambda w: residues @ (1.0 / (1j * w - lam))

    def memory_kernel(self, omega) -> np.ndarray:
        """K_hat(i omega) (n_omega, n, n) of the memory model."""
        return frequency_response(self.memory_A, self.memory_B, self.memory_C, omega)

    def added_mass_at(self, omega) -> np.ndarray:
        """A_hat(w) = A_inf + Im K_hat(i w)/w, the added mass the model carries (n, n) at one w."""
        return self.added_mass + self.memory_kernel([omega])[0].imag / omega

    def impedance(self, omega) -> np.ndarray:
        """Z_hat(w) = -w^2 M + i w (B_lin + K_hat(i w)) + C + E_U (n_omega, n, n): the model's own
        impedance; ``omega`` is the frequency of oscillation (omega_e at speed; negative values give
        the complex conjugate)."""
        omega = np.atleast_1d(np.asarray(omega, float))
        K = self.memory_kernel(omega)
        w = omega[:, None, None]
        return -w**2 * self.total_mass + 1j * w * self.damping + 1j * w * K + self.stiffness

    def motion_rao(self, omega, force) -> np.ndarray:
        """Model-consistent RAO xi_hat = Z_hat^-1 F (simulation.md §9); force (n_omega, ..., n)."""
        Z = self.impedance(omega)
        force = np.asarray(force, complex)
        extra = force.ndim - 2
        Zb = Z.reshape(Z.shape[:1] + (1,) * extra + Z.shape[1:])
        return np.linalg.solve(np.broadcast_to(Zb, force.shape[:-1] + Z.shape[1:]), force[..., None])[..., 0]

    def energy(self, eta, nu) -> np.ndarray:
        """E = nu^T M nu / 2 + eta^T C_sym eta / 2 for arrays (n_t, n) (J)."""
        C = 0.5 * (self.stiffness + self.stiffness.T)
        return 0.5 * np.einsum("ti,ij,tj->t", nu, self.total_mass, nu) + 0.5 * np.einsum("ti,ij,tj->t", eta, C, eta)

    def restoring_asymmetry(self) -> float:
        C = self.stiffness
        scale = np.abs(C).max()
        return float(np.abs(C - C.T).max() / scale) if scale > 0 else 0.0

    # -- construction -----------------------------------------------------------------------
    @classmethod
    def from_dataset(cls, ds: xr.Dataset, speed_index: int = 0, *, viscous_defaults: bool = False,
                     roll_damping_ratio: float = 0.05, symmetrise_restoring: bool = False,
                     symmetrise_added_mass: bool = False,
                     linearisation_frequency: float | None = None, heading: float | None = None,
                     include_additional: bool = True, mooring_stiffness=None) -> CumminsModel:
        """Build the model from a canonical dataset with a fitted memory model.

        ``linearisation_frequency`` (rad/s) and ``heading`` (rad, relative wave direction) pick the
        value of frequency- or heading-dependent extra matrices (viscous damping, external and
        additional blocks); defaults: the dataset's lowest frequency and the first heading, noted.
        ``viscous_defaults`` adds MSS-like viscous damping where the dataset has none.
        """
        notes: list = []
        speeds = ds[SPEED].values
        if not 0 <= speed_index < speeds.size:
            raise Hydro2VesselError(f"speed index {speed_index} outside the dataset's {speeds.size} speed(s)")
        dofs = [str(d) for d in ds[INFLUENCED].values]
        info = dsm.dof_info(dofs)
        if any(d.rigid is None for d in info):
            raise Hydro2VesselError("the simulator handles rigid-body modes only; this dataset has generalised "
                                    "modes")
        try:
            A_r, B_r, C_r = radiation_state_space(ds, speed_index)
            if str(ds.attrs.get("radiation_model_converged", "1")) == "0":
                warnings.warn("the fluid-memory model did not meet its target (hydro2vessel fit exited 1; see the "
                              "radiation_model_report): its motions differ from the data's", UserWarning, stacklevel=2)
        except KeyError as why:
            raise Hydro2VesselError(str(why).strip("'\"")) from None
        omega = ds[OMEGA].values
        w_lin = float(linearisation_frequency) if linearisation_frequency is not None else float(omega[0])
        beta_lin = float(heading) if heading is not None else None

        def matrix(name, required=False):
            return _constant_matrix(ds, name, speed_index, w_lin, beta_lin, notes, required)

        M = matrix("inertia_matrix", required=True)
        A_inf = matrix("added_mass_infinite_frequency", required=True)
        C = matrix("hydrostatic_stiffness", required=True)
        n = len(dofs)
        U = float(speeds[speed_index])
        B_inf = matrix("radiation_damping_infinite_frequency")
        E_U = matrix("radiation_restoring")
        if U != 0:
            missing = [name for name, value in (("radiation_damping_infinite_frequency", B_inf),
                                                ("radiation_restoring", E_U)) if value is None]
            if missing:
                raise Hydro2VesselError(
                    f"forward speed {U:g} m/s: the dataset has no {' and no '.join(missing)}, the speed terms "
                    "of the radiation force that are not fluid memory (B_inf(U), and E_U, the 1/omega^2 part of "
                    "A(omega, U)); without them the model would lose that damping and restoring. Fit the "
                    "dataset with this version: 'hydro2vessel fit'")
            notes.append(f"forward speed {U:g} m/s: B_inf(U) in B_lin and the radiation restoring E_U from the fit")
        if B_inf is None:
            B_inf = np.zeros((n, n))
        B_v = matrix("viscous_damping")
        if B_v is None:
            B_v = np.zeros((n, n))
            if not viscous_defaults:
                notes.append("no viscous_damping in the dataset: B_v = 0 (option viscous_defaults adds MSS-like values)")
        B_ext = matrix("external_damping")
        A_ext = matrix("external_mass")
        C_ext = matrix("external_stiffness")
        extra_mass = np.zeros((n, n)) if A_ext is None else A_ext
        B_lin = B_v + B_inf + (0 if B_ext is None else B_ext)
        C_tot = C + (0 if C_ext is None else C_ext)
        if include_additional:
            for name, role in (("added_mass_additional", "mass"), ("radiation_damping_additional", "damping"),
                               ("hydrostatic_stiffness_additional", "stiffness")):
                value = matrix(name)
                if value is None:
                    continue
                if role == "mass":
                    extra_mass = extra_mass + value
                elif role == "damping":
                    B_lin = B_lin + value
                else:
                    C_tot = C_tot + value
        A0 = matrix("added_mass_zero_frequency")
        if symmetrise_added_mass:
            asym = np.abs(A_inf - A_inf.T).max() / max(np.abs(A_inf).max(), 1e-300)
            notes.append(f"infinite-frequency added mass symmetrised (largest relative asymmetry {asym:.3g})")
            A_inf = 0.5 * (A_inf + A_inf.T)
        if symmetrise_restoring:
            asym = np.abs(C_tot - C_tot.T).max() / max(np.abs(C_tot).max(), 1e-300)
            notes.append(f"restoring matrix symmetrised (largest relative asymmetry {asym:.3g})")
            C_tot = 0.5 * (C_tot + C_tot.T)
        bodies = dsm.body_names(ds)
        refs = np.atleast_2d(ds["reference_point"].values.astype(float)) if "reference_point" in ds \
            else np.zeros((len(bodies), 3))
        cgs = np.atleast_2d(ds["center_of_gravity"].values.astype(float)) if "center_of_gravity" in ds else None
        model = cls(dofs=dofs, mass=M, added_mass=A_inf, damping=B_lin, restoring=C_tot, memory_A=A_r, memory_B=B_r,
                    memory_C=C_r, extra_mass=extra_mass, added_mass_zero=A0,
                    bodies=bodies, reference_points=refs, centers_of_gravity=cgs,
                    forward_speed=U, notes=notes, radiation_restoring=E_U)
        if mooring_stiffness is not None:
            model.mooring_stiffness = np.asarray(mooring_stiffness, float)
        if viscous_defaults:
            model.damping = model.damping + mss_like_viscous_damping(model, ds, speed_index, roll_damping_ratio, notes)
        return model


def _reduce(var: xr.DataArray, name: str, speed_index: int, w_lin: float, beta_lin, notes) -> np.ndarray:
    if SPEED in var.dims:
        var = var.isel({SPEED: speed_index})
    if OMEGA in var.dims:
        values = var.transpose(OMEGA, ...).values
        if np.allclose(values, values[:1], rtol=1e-12, atol=0, equal_nan=True):
            var = var.isel({OMEGA: 0})
        else:
            var = var.interp({OMEGA: np.clip(w_lin, var[OMEGA].values[0], var[OMEGA].values[-1])})
            notes.append(f"{name} depends on frequency: evaluated at the linearisation frequency {w_lin:.4g} rad/s")
    if DIRECTION in var.dims:
        values = var.transpose(DIRECTION, ...).values
        if np.allclose(values, values[:1], rtol=1e-12, atol=0, equal_nan=True):
            var = var.isel({DIRECTION: 0})
        else:
            betas = var[DIRECTION].values
            b = betas[0] if beta_lin is None else betas[np.argmin(np.abs(np.angle(np.exp(1j * (betas - beta_lin)))))]
            var = var.sel({DIRECTION: b})
            notes.append(f"{name} depends on heading: taken at {np.degrees(b):.1f} deg")
    return var.transpose(INFLUENCED, RADIATING).values.astype(float)


def _constant_matrix(ds, name, speed_index, w_lin, beta_lin, notes, required=False):
    if name not in ds:
        if required:
            raise Hydro2VesselError(f"the dataset has no {name}: cannot build the time-domain model")
        return None
    values = _reduce(ds[name], name, speed_index, w_lin, beta_lin, notes)
    bad = ~np.isfinite(values)
    if bad.any():
        if bad.all():
            if required:
                raise Hydro2VesselError(f"{name} is not given (NaN) in the dataset")
            return None
        labels = [str(d) for d in ds[INFLUENCED].values]
        where = ", ".join(f"{labels[i]}-{labels[j]}" for i, j in zip(*np.nonzero(bad)))
        notes.append(f"{name}: entries not provided (NaN) taken as 0: {where}")
        if name != "hydrostatic_stiffness_additional":
            warnings.warn(f"{name}: entries not provided by the source (NaN) are taken as 0 in the time-domain "
                          f"model: {where} (e.g. strip-theory surge: convert with --surge-estimate soding)",
                          UserWarning, stacklevel=3)
        values = np.where(bad, 0.0, values)
    return values


def rigid_natural_frequency(ds, speed_index, total_static_mass, stiffness, dof: int, iterations: int = 50) -> float:
    """omega_n^2 = C_ii / (M_ii + A_ii(omega_n)) by fixed-point iteration (decoupled estimate)."""
    A = ds["added_mass"].isel({SPEED: speed_index}).transpose(OMEGA, INFLUENCED, RADIATING).values
    omega = ds[OMEGA].values
    if stiffness[dof, dof] <= 0:
        return np.nan
    w = np.sqrt(stiffness[dof, dof] / (total_static_mass[dof, dof] + A[0, dof, dof]))
    for _ in range(iterations):
        w_new = np.sqrt(stiffness[dof, dof] / (total_static_mass[dof, dof] + np.interp(w, omega, A[:, dof, dof])))
        if abs(w_new - w) < 1e-12 * w:
            break
        w = w_new
    return float(w)


def mss_like_viscous_damping(model: CumminsModel, ds, speed_index, zeta_roll: float, notes) -> np.ndarray:
    """B_v,ii = (M_RB,ii + A_ii(0))/T_i for surge, sway, yaw (T = 50, 100, 20 s) and roll damping
    raised to the ratio ``zeta_roll``; added only on request (simulation.md §2.1)."""
    n = model.n
    Bv = np.zeros((n, n))
    A0 = model.low_frequency_added_mass()
    B = ds["radiation_damping"].isel({SPEED: speed_index}).transpose(OMEGA, INFLUENCED, RADIATING).values
    omega = ds[OMEGA].values
    for i, d in enumerate(dsm.dof_info(model.dofs)):
        if d.mode in DEFAULT_TIME_CONSTANTS:
            Bv[i, i] = (model.mass[i, i] + A0[i, i]) / DEFAULT_TIME_CONSTANTS[d.mode]
        elif d.mode == "Roll":
            w = rigid_natural_frequency(ds, speed_index, model.mass + model.extra_mass, model.stiffness, i)
            if np.isfinite(w):
                A = ds["added_mass"].isel({SPEED: speed_index}).transpose(OMEGA, INFLUENCED, RADIATING).values
                critical = 2 * w * (model.total_mass[i, i] - model.added_mass[i, i] + np.interp(w, omega, A[:, i, i]))
                Bv[i, i] = max(0.0, zeta_roll * critical - np.interp(w, omega, np.nan_to_num(B[:, i, i]))
                               - model.damping[i, i])
    notes.append("MSS-like viscous damping added: surge/sway/yaw (M_RB + A(0))/T with T = 50, 100, 20 s; "
                 f"roll raised to damping ratio {zeta_roll}")
    return Bv


def modal_summary(model: CumminsModel) -> dict:
    """Eigenvalue summary of the linear state matrix: |lambda|max, oscillatory modes."""
    lam = model.eigenvalues()
    osc = lam[(lam.imag > 1e-6)]
    wn = np.abs(osc)
    zeta = -osc.real / np.where(wn > 0, wn, 1.0)
    order = np.argsort(wn)
    return {"max_abs_eigenvalue": float(np.abs(lam).max()) if lam.size else 0.0,
            "max_real_part": float(lam.real.max()) if lam.size else 0.0,
            "natural_frequencies": wn[order].tolist(), "damping_ratios": zeta[order].tolist()}


def check_stable(eigenvalues) -> None:
    """Warn when the linear model (its state matrix's ``eigenvalues``, :meth:`CumminsModel.eigenvalues`)
    has an eigenvalue with a clearly positive real part."""
    lam = np.asarray(eigenvalues)
    scale = max(np.abs(lam).max(), 1e-12)
    bad = lam[lam.real > 1e-8 * scale]
    if bad.size:
        warnings.warn(f"the linear model is unstable: eigenvalue(s) {bad[:3]} (non-passive memory model or "
                      "negative damping)", stacklevel=2)
