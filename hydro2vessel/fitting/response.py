"""The response metric of a fluid-memory model: the vessel's motion RAO with the model against the
frequency-domain solution of its own data (issue 12).

For every forward speed and heading, on a fine grid over the fitted band (``POINTS`` wave
frequencies, A, B and F interpolated linearly between data frequencies):

    data:   [-w_e^2 (M + A(w_e)) + i w_e (B(w_e) + B_v) + C] xi_data = F(w)
    model:  [-w_e^2 M + i w_e (H^(i w_e) + B_v) + C]          xi_model = F(w)
            H^(s) = s A_inf + B_inf + E / s + K~(s)          (radiation impedance of the model)

    error_i = max_w |xi_model,i - xi_data,i| / max_w |xi_data,i|      per DOF i and heading.

A DOF whose peak response in a case is below :data:`NOISE` of the largest of that case (rotations
times the length L) is numerical noise of the data (sway of a symmetric hull in head seas) and is
reported as NaN, not judged.

M, C and the damping are everything the source used besides radiation (inertia, external and
additional mass, damping and stiffness, viscous damping) and B_v adds the light damping users add
(:data:`LIGHT_DAMPING`: 5 % of critical in roll, 2 % in heave and pitch at the natural
frequency, omega_n^2 = C_ii / (M_ii + A_ii(omega_n))). At U > 0 the oscillation frequency is the
encounter frequency w_e = w - k(w) U cos(beta) (signed: Z(-w_e) is the conjugate of Z(w_e) for
real coefficients, so following seas with w_e < 0 need no special case); coefficients that depend
on heading (VERES) are the values at the (w, beta) grid point, heading-independent ones are
interpolated at |w_e|. Points whose |w_e| leaves the fitted band are not compared. Without an
excitation force the dataset is forced by a unit load in each DOF in turn (the receptance), and
the result says so. Without an inertia matrix, a single freely floating body's displaced mass
inferred from the long-wave surge excitation on the translations
(:func:`.prepare.inferred_rigid_body_mass`), else M_RB = 0 (the RAO of the fluid loads alone, a
stricter test); the notes say which.

The same quantities give the response-sensitivity weights of the fit: linearised,
delta xi = -Z^-1 (i w_e delta H) xi, so an error delta H_jk moves DOF i by
|w_e (Z^-1)_ij xi_k| |delta H_jk| / max|xi_i| of its peak (:meth:`ResponseProblem.sensitivity`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from .. import physics
from ..dataset import DIRECTION, INFLUENCED, OMEGA, RADIATING, SPEED, dof_info
from ..transforms import dispersion_parameters, wavenumber
from .report import REPORT_ATTR, TARGET, load_report

POINTS = 1000
LIGHT_DAMPING = {"Heave": 0.02, "Roll": 0.05, "Pitch": 0.02}   # fraction of critical
NOISE = 1e-3             # a DOF whose peak is below 0.1 % of the case's largest (rotations times L) is
                         # the data's numerical noise (sway of a symmetric hull in head seas): not judged
UNIT_FORCE = "unit_force_dof"
BASES = 2                # full solutions a ResponseProblem keeps as bases of low-rank updates


@dataclass
class _Base:
    """A full solution of :meth:`ResponseProblem.solve`: the impedance, the response and (once
    an update needs it) the inverse of the active block of Z."""

    H: np.ndarray
    xi: np.ndarray
    Y: np.ndarray | None = None


# ---------------------------------------------------------------------------------------------
# coefficients on the fine grid
# ---------------------------------------------------------------------------------------------
def _speed_slice(var: xr.DataArray, s: int) -> xr.DataArray:
    return var.isel({SPEED: s}) if SPEED in var.dims else var


def _per_heading(var: xr.DataArray) -> bool:
    return DIRECTION in var.dims


def _interp_rows(x_data, values, x, keep=None):
    """Linear interpolation along axis 0 of ``values`` (n_data, ...) at ``x`` (any shape),
    clamped at the ends; ``keep`` (n_data, ...) masks points per trailing index."""
    values = np.asarray(values)
    flat = values.reshape(values.shape[0], -1)
    out = np.empty(np.shape(x) + flat.shape[1:], dtype=flat.dtype)
    for c in range(flat.shape[1]):
        col, xd = flat[:, c], x_data
        ok = np.isfinite(col) if keep is None else (np.isfinite(col) & keep.reshape(keep.shape[0], -1)[:, c])
        if not ok.any():
            out[..., c] = 0.0
            continue
        col, xd = col[ok], x_data[ok]
        if np.iscomplexobj(col):
            out[..., c] = np.interp(x, xd, col.real) + 1j * np.interp(x, xd, col.imag)
        else:
            out[..., c] = np.interp(x, xd, col)
    return out.reshape(np.shape(x) + values.shape[1:])


def _matrix_term(ds, name, s, omega_data, omega_grid, osc, headings, keep=None):
    """(n, hz, d, d) values of a matrix variable on the grid: per-heading variables at the grid
    point of their own heading (wave frequency), others at the oscillation frequency |osc|
    (n, hz). Missing entries (NaN) are 0, as the source code treated them."""
    if name not in ds:
        return None
    var = _speed_slice(ds[name], s)
    n, hz = osc.shape
    if OMEGA not in var.dims and DIRECTION not in var.dims:
        m = np.nan_to_num(var.transpose(INFLUENCED, RADIATING).values.astype(float))
        return np.broadcast_to(m, (n, hz) + m.shape)
    if OMEGA not in var.dims:
        var = var.expand_dims({OMEGA: omega_data})
    if _per_heading(var):
        vals = var.transpose(OMEGA, DIRECTION, INFLUENCED, RADIATING).values
        vals = vals[:, _heading_index(var[DIRECTION].values, headings)]
        mask = None if keep is None else np.broadcast_to(keep[:, None], vals.shape)
        grid = _interp_rows(omega_data, vals, omega_grid, mask)          # (n, h, d, d)
        if hz == 1:
            grid = grid[:, :1]
        return np.nan_to_num(grid)
    vals = var.transpose(OMEGA, INFLUENCED, RADIATING).values
    return np.nan_to_num(_interp_rows(omega_data, vals, np.abs(osc), keep))


def _heading_index(beta_var, headings):
    return np.array([int(np.argmin(np.abs(np.angle(np.exp(1j * (beta_var - b)))))) for b in headings])


# ---------------------------------------------------------------------------------------------
# the problem of one forward speed
# ---------------------------------------------------------------------------------------------
@dataclass
class ResponseProblem:
    """Everything of one forward speed that the response comparison needs.

    Shapes: n fine-grid wave frequencies, h headings (or unit-force cases), hz = 1 when nothing
    depends on heading (at rest) else h, d DOFs.
    """

    speed: float
    omega: np.ndarray            # (n,) wave frequency, rad/s
    cases: np.ndarray            # (h,) headings (rad), or DOF indices of the unit forces
    forcing: str                 # "excitation_force" or "unit forces"
    omega_e: np.ndarray          # (n, hz) oscillation (encounter) frequency, signed
    Z_rest: np.ndarray           # (n, hz, d, d) impedance without radiation, light damping included
    H_data: np.ndarray           # (n, hz, d, d) radiation impedance of the data, B + i w A
    force: np.ndarray            # (n, h, d)
    valid: np.ndarray            # (n, h)
    active: np.ndarray           # (d,) DOFs with a non-zero impedance row
    dofs: list
    band: tuple
    light_damping: np.ndarray    # (d,) N s/m (SI) added on the diagonal
    natural_frequency: np.ndarray  # (d,) rad/s, NaN without restoring
    unit: np.ndarray | None = None   # (d,) 1 for translations, L for rotations
    notes: list = field(default_factory=list)
    mass: np.ndarray | None = None       # (d, d) M_RB and extra mass (first grid point), SI
    damping: np.ndarray | None = None    # (d, d) the source's damping besides radiation (no light damping)
    stiffness: np.ndarray | None = None  # (d, d) restoring, SI
    xi_data: np.ndarray | None = None
    peak: np.ndarray | None = None
    judged: np.ndarray | None = None  # (h, d) responses above the noise level
    _bases: list = field(default_factory=list, init=False, repr=False, compare=False)   # kept full solutions (_Base)

    def __post_init__(self):
        self.xi_data = self.solve(self.H_data)
        mag = np.where(self.valid[..., None], np.abs(self.xi_data), 0.0)
        self.peak = mag.max(axis=0)                      # (h, d)
        unit = np.ones(self.peak.shape[1]) if self.unit is None else self.unit
        scaled = self.peak * unit[None, :]
        self.judged = (scaled > NOISE * scaled.max(axis=1, keepdims=True)) & self.active[None, :]

    # -- evaluation -----------------------------------------------------------------------
    def impedance(self, H) -> np.ndarray:
        return self.Z_rest + 1j * self.omega_e[..., None, None] * H

    def solve(self, H) -> np.ndarray:
        """xi (n, h, d) for a radiation impedance H (n, hz, d, d) on the grid.

        The fit asks for many impedances that differ from an earlier one in a few DOFs only (the
        order loop replaces one DOF group, the significance test one coupling). Where the
        impedance depends on the heading (at speed: one matrix per frequency and heading) those
        are solved as a low-rank update of the earlier solution (Woodbury, :meth:`_update`), the
        rest in full; the last few full solutions are kept for that (:data:`BASES`). At rest one
        factorisation per frequency serves every heading, and a full solve costs no more."""
        H = np.asarray(H)
        if H.shape[1] == 1:
            return self._solve_full(H)
        for base in reversed(self._bases):          # the latest first: the order loop's group
            changed = self._changed_dofs(H, base.H)
            if 2 * changed.size <= self._active_index.size:
                return self._update(base, changed, H)
        xi = self._solve_full(H)
        self._remember(H, xi)
        return xi

    def _solve_full(self, H) -> np.ndarray:
        Z = self.impedance(H)
        act = self.active
        xi = np.zeros(self.force.shape, complex)
        every = bool(act.all())
        Za = Z if every else Z[:, :, act][:, :, :, act]
        Fa = self.force if every else self.force[:, :, act]
        if Z.shape[1] == 1:
            sol = np.ascontiguousarray(np.swapaxes(np.linalg.solve(Za[:, 0], np.swapaxes(Fa, 1, 2)), 1, 2))
        else:
            sol = np.linalg.solve(Za, Fa[..., None])[..., 0]
        if every:
            return sol
        xi[:, :, act] = sol
        return xi

    @property
    def _active_index(self) -> np.ndarray:
        return np.flatnonzero(self.active)

    def _changed_dofs(self, H, H_base) -> np.ndarray:
        """Positions (among the active DOFs) of the rows and columns where H differs from H_base."""
        ia = self._active_index
        if H.shape != H_base.shape:
            return np.arange(ia.size)
        differs = np.any(H != H_base, axis=(0, 1))[np.ix_(ia, ia)]
        return np.flatnonzero(differs.any(axis=0) | differs.any(axis=1))

    def _remember(self, H, xi) -> None:
        """Keep a full solution as a base of later updates: the first one (the data) and the
        latest :data:`BASES` - 1."""
        base = _Base(np.array(H, copy=True), xi)
        if len(self._bases) >= BASES:
            del self._bases[1]
        self._bases.append(base)

    def _inverse(self, base) -> np.ndarray:
        """Z^-1 of a base restricted to the active DOFs (n, hz, da, da), computed once."""
        if base.Y is None:
            ia = self._active_index
            Z = self.impedance(base.H)[:, :, ia[:, None], ia[None, :]]
            base.Y = np.linalg.inv(Z)
        return base.Y

    def _update(self, base, changed, H) -> np.ndarray:
        """xi for an H that differs from ``base.H`` only in the rows and columns ``changed``
        (positions among the active DOFs): with Z = Z_0 + P D P^T, D = i w_e (H - H_0) on the
        changed block, xi = xi_0 - Y_0 P (I + D P^T Y_0 P)^-1 D P^T xi_0 (Woodbury), Y_0 = Z_0^-1."""
        if changed.size == 0:
            return base.xi.copy()
        ia = self._active_index
        g = ia[changed]
        Y = self._inverse(base)
        w = self.omega_e[..., None, None]
        D = 1j * w * (H[:, :, g[:, None], g[None, :]] - base.H[:, :, g[:, None], g[None, :]])     # (n, hz, c, c)
        Yc = Y[:, :, :, changed]                                                                 # (n, hz, da, c)
        M = np.eye(g.size) + _small_matmul(D, Yc[:, :, changed, :])
        xi0 = base.xi if ia.size == self.active.size else base.xi[:, :, ia]                      # (n, h, da)
        rhs = _small_matmul(D, xi0[:, :, changed, None])                                         # (n, h, c, 1)
        y = _small_solve(M, rhs)
        sol = xi0 - _small_matmul(Yc, y)[..., 0]
        if ia.size == self.active.size:
            return sol
        xi = np.zeros(self.force.shape, complex)
        xi[:, :, ia] = sol
        return xi

    def errors(self, xi_model) -> np.ndarray:
        """max_w |xi_model - xi_data| / max_w |xi_data| per case and DOF (h, d); NaN where the
        DOF does not respond."""
        diff = np.where(self.valid[..., None], np.abs(xi_model - self.xi_data), 0.0).max(axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            out = np.where(self.peak > 0, diff / np.where(self.peak > 0, self.peak, 1.0), np.nan)
        out[~self.judged] = np.nan
        return out

    def error_of(self, H) -> np.ndarray:
        return self.errors(self.solve(H))

    def sensitivity(self) -> np.ndarray:
        """w_jk(omega) (n, hz, d, d): the largest fraction of any DOF's peak response that a unit
        error of H_jk at that grid point produces, linearised, max over cases
        (|w_e (Z^-1)_ij xi_k| / max|xi_i|)."""
        Z = self.impedance(self.H_data)
        ia = self._active_index
        Zinv = np.zeros_like(Z)
        if self._bases:
            Zinv[:, :, ia[:, None], ia[None, :]] = self._inverse(self._bases[0])     # the data's own solution
        else:
            Zinv[:, :, ia[:, None], ia[None, :]] = np.linalg.inv(Z[:, :, ia[:, None], ia[None, :]])
        with np.errstate(divide="ignore", invalid="ignore"):
            inv_peak = np.where(self.judged, 1.0 / np.where(self.peak > 0, self.peak, 1.0), 0.0)  # (h, d)
        absZ = np.abs(Zinv) * np.abs(self.omega_e)[..., None, None]          # (n, hz, i, j)
        xi = np.where(self.valid[..., None], np.abs(self.xi_data), 0.0)       # (n, h, k)
        if Z.shape[1] == 1:
            # max_i |Zinv_ij| / peak_hi for each case h, then times |xi_hk|, max over h
            a = (absZ[:, 0][:, None, :, :] * inv_peak[None, :, :, None]).max(axis=2)   # (n, h, j)
            w = (a[:, :, :, None] * xi[:, :, None, :]).max(axis=1)                    # (n, j, k)
            return w[:, None]
        a = (absZ * inv_peak[None, :, :, None]).max(axis=2)                           # (n, h, j)
        return a[:, :, :, None] * xi[:, :, None, :]                                   # (n, h, j, k)


def _small_matmul(a, b) -> np.ndarray:
    """a @ b over stacks of small matrices, summed over the (short) inner dimension with
    elementwise operations (numpy's matmul calls BLAS once per small matrix)."""
    out = a[..., :, :1] * b[..., :1, :]
    for k in range(1, a.shape[-1]):
        out = out + a[..., :, k:k + 1] * b[..., k:k + 1, :]
    return out


def _small_solve(M, b) -> np.ndarray:
    """M^-1 b over stacks of small systems: 1 x 1 by division, 2 x 2 by Cramer's rule (forward
    stable for n = 2, Higham 2002 section 1.10.1), larger ones by LAPACK (one call per matrix)."""
    c = M.shape[-1]
    if c == 1:
        return b / M
    if c == 2:
        a11, a12, a21, a22 = M[..., 0, 0, None], M[..., 0, 1, None], M[..., 1, 0, None], M[..., 1, 1, None]
        det = a11 * a22 - a12 * a21
        b1, b2 = b[..., 0, :], b[..., 1, :]
        return np.stack([(a22 * b1 - a12 * b2) / det, (a11 * b2 - a21 * b1) / det], axis=-2)
    return np.linalg.solve(M, b)


def natural_frequencies(omega, A, M, C):
    """Decoupled natural frequencies omega_n^2 = C_ii / (M_ii + A_ii(omega_n)) by fixed point
    (NaN where C_ii <= 0); A (n, d, d) on ``omega``, M and C (d, d)."""
    d = C.shape[0]
    out = np.full(d, np.nan)
    for i in range(d):
        if not C[i, i] > 0:
            continue
        Aii = A[:, i, i]
        w = np.sqrt(C[i, i] / max(M[i, i] + Aii[0], 1e-300))
        for _ in range(100):
            inertia = M[i, i] + np.interp(w, omega, Aii)
            if inertia <= 0:
                w = np.nan
                break
            w_new = np.sqrt(C[i, i] / inertia)
            if abs(w_new - w) <= 1e-12 * w:
                w = w_new
                break
            w = w_new
        out[i] = w
    return out


def _total(terms, shape):
    out = np.zeros(shape, complex)
    for t in terms:
        if t is not None:
            out = out + t
    return out


def build_problem(ds: xr.Dataset, s: int, band=None, *, points: int = POINTS, keep=None,
                  light_damping=None, data_A=None, data_B=None) -> ResponseProblem:
    """The response problem of speed index ``s`` on ``points`` wave frequencies over ``band``
    (default: the data range). ``keep`` (n_data, d, d) masks removed data points per entry
    (wild points, irregular frequencies); ``data_A``/``data_B`` replace the dataset's A and B
    (same layout) e.g. with a symmetrised copy."""
    light = LIGHT_DAMPING if light_damping is None else light_damping
    notes = []
    omega_data = np.asarray(ds[OMEGA].values, float)
    lo, hi = (float(omega_data.min()), float(omega_data.max())) if band is None else map(float, band)
    U = float(ds[SPEED].values[s])
    dofs = [str(d) for d in ds[INFLUENCED].values]
    d = len(dofs)
    A_var = _speed_slice(ds["added_mass"], s) if data_A is None else data_A
    B_var = _speed_slice(ds["radiation_damping"], s) if data_B is None else data_B
    heading_dependent = _per_heading(A_var) or _per_heading(B_var)
    if "excitation_force" in ds and np.isfinite(ds["excitation_force"].values).any():
        headings = np.asarray(ds[DIRECTION].values, float)
        forcing = "excitation_force"
    else:
        headings = None
        forcing = "unit forces"
        notes.append("no excitation force: each DOF forced by a unit load in turn (receptance)")
    # the grid: wave frequencies whose oscillation frequency lies in the band
    if U == 0:
        omega = np.linspace(lo, hi, points)
        osc = omega[:, None]
    else:
        beta = headings if headings is not None else np.array([np.pi / 2])
        depth, g = dispersion_parameters(ds)
        omega = np.linspace(float(omega_data.min()), float(omega_data.max()), points)
        osc = omega[:, None] - wavenumber(omega, depth, g)[:, None] * U * np.cos(beta)[None, :]
    hz = osc.shape[1]
    cases_h = headings if headings is not None else np.arange(d)
    h = cases_h.size
    inside = (np.abs(osc) >= lo * (1 - 1e-12)) & (np.abs(osc) <= hi * (1 + 1e-12))
    valid = np.broadcast_to(inside, (omega.size, h)).copy() if hz == 1 else inside.copy()
    if heading_dependent and U != 0:
        valid &= (omega >= omega_data.min())[:, None] & (omega <= omega_data.max())[:, None]
    hb = headings if headings is not None else np.array([np.pi / 2])

    def term(name, source=None):
        if source is not None:
            return _matrix_term(xr.Dataset({name: source}), name, 0, omega_data, omega, osc, hb, keep)
        return _matrix_term(ds, name, s, omega_data, omega, osc, hb)

    A = term("added_mass", A_var)
    B = term("radiation_damping", B_var)
    shape = (omega.size, hz, d, d)
    mass = [term("inertia_matrix"), term(physics.ADDITIONAL["mass"]), term(physics.EXTERNAL["mass"])]
    if mass[0] is None:
        from .prepare import inferred_rigid_body_mass

        M_rb, note = inferred_rigid_body_mass(ds)
        if M_rb is None:
            notes.append(f"no inertia matrix: M_RB = 0 (the RAO of the fluid loads alone; {note})")
        else:
            mass[0] = np.broadcast_to(M_rb, shape)
            notes.append(note)
    damping = [term(physics.ADDITIONAL["damping"]), term(physics.EXTERNAL["damping"]), term("viscous_damping")]
    stiff = [term("hydrostatic_stiffness"), term(physics.ADDITIONAL["stiffness"]), term(physics.EXTERNAL["stiffness"])]
    M, Bx, C = _total(mass, shape).real, _total(damping, shape).real, _total(stiff, shape).real
    # light damping at the natural frequencies (of the heading-averaged, zero-speed-like data)
    Av = np.asarray(A_var.transpose(OMEGA, ..., INFLUENCED, RADIATING).values, float).reshape(omega_data.size, -1, d, d)
    count = np.isfinite(Av).sum(axis=1)
    Am = np.where(count > 0, np.nansum(Av, axis=1) / np.maximum(count, 1), 0.0)   # no warning for all-NaN
    M0 = M[0, 0] if omega.size else np.zeros((d, d))
    C0 = C[0, 0] if omega.size else np.zeros((d, d))
    wn = natural_frequencies(omega_data, Am, M0, C0)
    info = dof_info(dofs)
    light_b = np.zeros(d)
    for i, dof in enumerate(info):
        zeta = light.get(dof.mode, 0.0) if dof.mode else 0.0
        if zeta and np.isfinite(wn[i]):
            light_b[i] = 2.0 * zeta * wn[i] * (M0[i, i] + np.interp(wn[i], omega_data, Am[:, i, i]))
    B0 = Bx[0, 0].copy() if omega.size else np.zeros((d, d))
    Bx = Bx + np.diag(light_b)[None, None]
    w = osc[..., None, None]
    Z_rest = C - w ** 2 * M + 1j * w * Bx
    H_data = B + 1j * w * A
    if forcing == "excitation_force":
        F = _speed_slice(ds["excitation_force"], s).transpose(OMEGA, DIRECTION, INFLUENCED).values
        F = np.nan_to_num(_interp_rows(omega_data, F, omega))           # (n, h, d), at the wave frequency
    else:
        F = np.broadcast_to(np.eye(d, dtype=complex), (omega.size, d, d)).copy()
    L = physics.length_scale(ds)
    unit = np.array([L if (x.rigid is not None and x.rigid >= 3) else 1.0 for x in info])
    # a DOF takes part if its own impedance (unit-scaled: Z_ii / u_i^2) is not numerical noise
    Zdiag = np.abs(np.diagonal(Z_rest + 1j * w * H_data, axis1=2, axis2=3)).max(axis=(0, 1)) / unit ** 2
    active = Zdiag > 1e-8 * Zdiag.max()
    if forcing != "excitation_force":
        valid[:, ~active] = False
    return ResponseProblem(U, omega, cases_h, forcing, osc, Z_rest, H_data, F, valid, active, dofs,
                           (lo, hi), light_b, wn, unit, notes, mass=M0, damping=B0, stiffness=C0)


# ---------------------------------------------------------------------------------------------
# the model's radiation impedance
# ---------------------------------------------------------------------------------------------
def model_impedance(omega_e, ainf, binf, restoring, state_space: tuple[np.ndarray, np.ndarray, np.ndarray]) -> np.ndarray:
    """H^(i w_e) = i w_e A_inf + B_inf + E/(i w_e) + C_r (i w_e - A_r)^-1 B_r on an (n, hz) grid
    of signed frequencies: (n, hz, d, d)."""
    from .statespace import frequency_response

    shape = omega_e.shape
    flat = omega_e.ravel()
    mag = np.abs(flat)
    K = frequency_response(*state_space, mag) if np.size(state_space[0]) else 0.0
    K = np.where((flat < 0)[:, None, None], np.conj(K), K) if np.size(state_space[0]) else 0.0
    s = 1j * flat[:, None, None]
    H = s * ainf + binf + restoring / s + K
    return H.reshape(shape + H.shape[-2:])


def fitted_terms(ds: xr.Dataset, s: int):
    """(A_inf, B_inf, E, (A_r, B_r, C_r)) of a fitted dataset at speed index ``s``."""
    from .statespace import radiation_state_space

    d = ds.sizes[INFLUENCED]

    def mat(name):
        if name not in ds:
            return np.zeros((d, d))
        return np.nan_to_num(_speed_slice(ds[name], s).transpose(INFLUENCED, RADIATING).values.astype(float))

    return (mat("added_mass_infinite_frequency"), mat("radiation_damping_infinite_frequency"),
            mat("radiation_restoring"), radiation_state_space(ds, s))


# ---------------------------------------------------------------------------------------------
# the public metric
# ---------------------------------------------------------------------------------------------
def response_error(ds_fit: xr.Dataset, *, points: int = POINTS, band=None) -> xr.Dataset:
    """Response error of a fitted dataset per forward speed, heading (or unit-force case) and DOF.

    Returns a Dataset with ``response_error`` (max_w |xi_model - xi_data| / max_w |xi_data|),
    ``response_peak`` (max_w |xi_data|, SI motion units), ``omega_at_max_error`` (wave frequency,
    rad/s), the per-speed band and natural frequencies, and attributes ``forcing``, ``target``,
    ``notes``. The band is the fitted one recorded in the model report (else the data range).
    """
    speeds = []
    for s in range(ds_fit.sizes[SPEED]):
        prob, xi = comparison(ds_fit, s, points=points, band=band)
        err = prob.errors(xi)
        diff = np.where(prob.valid[..., None], np.abs(xi - prob.xi_data), -1.0)
        at = prob.omega[np.argmax(diff, axis=0)]
        speeds.append((prob, err, at))
    prob0 = speeds[0][0]
    case_dim = DIRECTION if prob0.forcing == "excitation_force" else UNIT_FORCE
    case_coord = prob0.cases if case_dim == DIRECTION else np.array(prob0.dofs, dtype=object)[prob0.cases]
    dims = (SPEED, case_dim, RADIATING)
    out = xr.Dataset(
        {"response_error": (dims, np.stack([e for _, e, _ in speeds]),
                            {"long_name": "max |xi_model - xi_data| / max |xi_data| over the band", "units": "1"}),
         "response_peak": (dims, np.stack([p.peak for p, _, _ in speeds]),
                           {"long_name": "max |xi_data| over the band", "units": "SI (see units_by_block)"}),
         "omega_at_max_error": (dims, np.stack([a for _, _, a in speeds]),
                                {"long_name": "wave frequency of the largest difference", "units": "rad s-1"}),
         "band": ((SPEED, "band_edge"), np.array([p.band for p, _, _ in speeds]),
                  {"long_name": "oscillation frequencies compared", "units": "rad s-1"}),
         "natural_frequency": ((SPEED, RADIATING), np.array([p.natural_frequency for p, _, _ in speeds]),
                               {"long_name": "decoupled natural frequency of the data", "units": "rad s-1"}),
         "light_damping": ((SPEED, RADIATING), np.array([p.light_damping for p, _, _ in speeds]),
                           {"long_name": "light damping added to the diagonal (B_v)", "units": "SI damping"})},
        coords={SPEED: ds_fit[SPEED].values, case_dim: case_coord, RADIATING: ds_fit[RADIATING].values,
                "band_edge": ["low", "high"]},
        attrs={"forcing": prob0.forcing, "target": TARGET, "points": points,
               "light_damping_fraction_of_critical": str(LIGHT_DAMPING),
               "notes": "; ".join(sorted({n for p, _, _ in speeds for n in p.notes}))})
    return out


def comparison(ds_fit: xr.Dataset, s: int, *, points: int = POINTS, band=None):
    """(ResponseProblem, xi_model) of a fitted dataset at speed index ``s``: the data's RAO is
    ``problem.xi_data``, both (n, cases, d) on ``problem.omega``. The band and the removed data
    points are those of the fit's report (else the whole data range)."""
    rep = load_report(ds_fit) if REPORT_ATTR in ds_fit.attrs else {"speeds": []}
    rec = rep["speeds"][s] if s < len(rep.get("speeds", [])) else {}
    prob = build_problem(ds_fit, s, band or rec.get("band"), points=points, keep=_keep_mask(ds_fit, rec))
    return prob, prob.solve(model_impedance(prob.omega_e, *fitted_terms(ds_fit, s)))


def _keep_mask(ds, rec) -> np.ndarray | None:
    """Data points the fit removed (report ``removed``: frequency, coupling or 'all') as a
    (n_data, d, d) keep mask, so that the reference is the data the model was fitted to."""
    removed = rec.get("removed") or []
    if not removed:
        return None
    omega = np.asarray(ds[OMEGA].values, float)
    dofs = [str(x) for x in ds[INFLUENCED].values]
    keep = np.ones((omega.size, len(dofs), len(dofs)), bool)
    for r in removed:
        j = int(np.argmin(np.abs(omega - float(r["omega"]))))
        label = r.get("coupling", "all")
        if label == "all":
            keep[j] = False
            continue
        for a, da in enumerate(dofs):
            for b, db in enumerate(dofs):
                if label in (f"{da}-{db}", f"{db}-{da}"):
                    keep[j, a, b] = False
    return keep


def worst_case(err: xr.Dataset, dof=None) -> dict | None:
    """Where :func:`response_error`'s largest error is, over speeds and cases (and DOFs, unless
    ``dof`` names one): {"error", "dof", "speed" m/s, "case" (text), "omega" rad/s}; None when
    nothing was compared."""
    e = err["response_error"]
    if dof is not None:
        e = e.sel({RADIATING: dof}, drop=False).expand_dims(RADIATING, axis=-1)
    if not np.isfinite(e.values).any():
        return None
    idx = np.unravel_index(int(np.nanargmax(e.values)), e.shape)
    case_dim = e.dims[1]
    case = err[case_dim].values[idx[1]]
    omega = err["omega_at_max_error"].sel({RADIATING: e[RADIATING].values[idx[2]]}).values[idx[:2]]
    return {"error": float(e.values[idx]), "dof": str(e[RADIATING].values[idx[2]]),
            "speed": float(err[SPEED].values[idx[0]]), "omega": float(omega),
            "case": f"{np.degrees(float(case)):.0f} deg" if case_dim == DIRECTION else f"unit force in {case}"}


def table(err: xr.Dataset, target: float = TARGET) -> str:
    """Per-DOF table: worst error over cases and speeds, where, and whether it meets the target."""
    case_dim = [d for d in err["response_error"].dims if d not in (SPEED, RADIATING)][0]
    lines = [f"{'DOF':<18} {'worst error':>11} {'speed':>6} {case_dim:>15} {'omega':>7}  ok"]
    for dof in err[RADIATING].values:
        w = worst_case(err, dof)
        if w is None:
            lines.append(f"{str(dof):<18} {'-':>11}")
            continue
        case = w["case"].removeprefix("unit force in ")
        lines.append(f"{str(dof):<18} {w['error']:>10.2%} {w['speed']:>6g} {case:>15} "
                     f"{w['omega']:>7.3f}  {'yes' if w['error'] <= target else 'NO'}")
    return "\n".join(lines)
