"""Wave loads of the time-domain model (simulation.md §4, §5).

* :class:`DirectionalTable` — the interpolation rules for RAO-type data over (omega, heading):
  Re/Im linear in omega, periodic linear in heading, long-wave blend below the band, taper above.
* :class:`HarmonicSum` — sums sum_j c_j exp(i w_j t) on a uniform time grid, in chunks of fixed
  length (the same BLAS call for every chunk, so results do not depend on the duration).
* :class:`WaveLoads` — first-order loads (force-RAO mode), mean and Newman slowly-varying drift,
  wave-frequency motions (motion-RAO mode), per body; :func:`ramp`.

At forward speed every component is met at its encounter frequency omega_e = omega - k U cos(beta)
(:func:`hydro2vessel.transforms.encounter_frequency`), through the moving wave phase. Solved motion
RAOs are the equation of motion at omega_e (:func:`hydro2vessel.physics.solve_motion_rao`), the
wave-frequency velocity is nu_wf = i omega_e eta_wf, and ``rao_frequency = "encounter"`` takes
the force, motion and drift tables at |omega_e| (conjugated where omega_e < 0).

Wind, current coefficients, mooring lines and nonlinear damping are in :mod:`.environment`.
Every load vector is in body axes at the reference point o (N, N m).
"""

from __future__ import annotations

import numpy as np

from ..constants import TWO_PI
from ..errors import Hydro2VesselError
from ..transforms import encounter_frequency, periodic_heading_weights



# ---------------------------------------------------------------------------------------------
# interpolation of RAO-type data
# ---------------------------------------------------------------------------------------------
class DirectionalTable:
    """Data over (omega, heading, dof) with the interpolation rules of simulation.md §5.1.

    ``values``: array (n_omega, n_heading, n_dof), real or complex. ``low``: the value at
    omega = 0 (vector over dof) towards which the data blend linearly below omega_min; ``None``
    holds the lowest-frequency value. ``high``: ``"taper"`` (linear to zero at 1.5 omega_max) or
    ``"hold"`` (constant up to 1.5 omega_max); beyond 1.5 omega_max the value is zero. Headings
    are periodic; a query inside a gap of the heading grid wider than twice its usual spacing is
    refused (mirror the headings or compute the full circle).
    """

    def __init__(self, omega, heading, values, *, low=None, high: str = "taper", name: str = "data"):
        omega = np.asarray(omega, float)
        heading = np.mod(np.asarray(heading, float), TWO_PI)
        values = np.asarray(values)
        order = np.argsort(heading)
        self.omega = omega
        self.heading = heading[order]
        self.values = values[:, order, :]
        self.low = None if low is None else np.asarray(low)
        self.high = high
        self.name = name
        if np.isnan(self.values).any():
            raise Hydro2VesselError(f"{name}: the dataset has NaN entries (not provided); cannot simulate with them")
        nb = self.heading.size
        gaps = np.diff(np.concatenate([self.heading, [self.heading[0] + TWO_PI]])) if nb > 1 else np.array([TWO_PI])
        usual = np.median(gaps) if nb > 2 else np.inf
        self.gap_after = gaps > 2.0 * usual + 1e-9  # heading i -> i+1 interval is not interpolable

    @property
    def omega_max(self) -> float:
        return float(self.omega[-1])

    def _heading_weights(self, beta):
        beta = np.mod(np.asarray(beta, float), TWO_PI)
        nb = self.heading.size
        if nb == 1:
            if np.any(np.abs(np.angle(np.exp(1j * (beta - self.heading[0])))) > 1e-6):
                raise Hydro2VesselError(f"{self.name}: the dataset has one heading "
                                        f"({np.degrees(self.heading[0]):.1f} deg); cannot evaluate others")
            return np.zeros(beta.shape, int), np.zeros(beta.shape, int), np.zeros(beta.shape)
        i, i1, w = periodic_heading_weights(self.heading, beta)
        exact = np.isclose(w, 0.0, atol=1e-9) | np.isclose(w, 1.0, atol=1e-9)
        bad = self.gap_after[i] & ~exact
        if np.any(bad):
            b = np.degrees(beta[bad][0])
            raise Hydro2VesselError(f"{self.name}: relative wave direction {b:.1f} deg lies outside the "
                                    "dataset's headings; mirror the headings (symmetric hull) or compute "
                                    "the full circle")
        return i, i1, w

    def at_headings(self, omega):
        """Values for every data heading: (n_q, n_heading, n_dof). ``omega``: (n_q,), the same
        frequency at every heading, or (n_q, n_heading), one per heading (|omega_e| differs by heading)."""
        omega = np.asarray(omega, float)
        nh, grid = self.heading.size, self.omega
        w = np.broadcast_to(omega[:, None] if omega.ndim == 1 else omega, (omega.shape[0], nh))
        j = np.clip(np.searchsorted(grid, w, side="right") - 1, 0, grid.size - 2)
        t = np.clip((w - grid[j]) / (grid[j + 1] - grid[j]), 0.0, 1.0)[..., None]
        h = np.arange(nh)[None, :]
        out = (1 - t) * self.values[j, h] + t * self.values[j + 1, h]
        below = w < grid[0]
        if np.any(below):
            first = self.values[0]
            low = first if self.low is None else np.broadcast_to(self.low, (1,) + first.shape)[0]
            blend = low[None] + (w / grid[0])[..., None] * (first - low)[None]
            out = np.where(below[..., None], blend, out)
        above = w > grid[-1]
        if np.any(above):
            if self.high == "taper":
                scale = np.clip((1.5 * grid[-1] - w) / (0.5 * grid[-1]), 0.0, 1.0)
            else:
                scale = (w <= 1.5 * grid[-1]).astype(float)
            out = np.where(above[..., None], scale[..., None] * self.values[-1][None], out)
        return out

    def interpolate_heading(self, per_heading, beta):
        """Periodic linear interpolation of :meth:`at_headings` output at headings ``beta`` (n_q,)."""
        i0, i1, w = self._heading_weights(beta)
        rows = np.arange(per_heading.shape[0])
        return (1 - w)[:, None] * per_heading[rows, i0] + w[:, None] * per_heading[rows, i1]

    def __call__(self, omega, beta):
        """Values at (omega_q, beta_q) pairs: (n_q, n_dof)."""
        omega = np.atleast_1d(np.asarray(omega, float))
        beta = np.broadcast_to(np.asarray(beta, float), omega.shape)
        return self.interpolate_heading(self.at_headings(omega), beta)


def dropped_energy_fraction(components, omega_max: float) -> float:
    """Fraction of the components' variance above 1.5 omega_max (loads dropped there)."""
    var = components.amplitude**2
    total = var.sum()
    return float(var[components.omega > 1.5 * omega_max].sum() / total) if total > 0 else 0.0


# ---------------------------------------------------------------------------------------------
# harmonic sums on a time grid
# ---------------------------------------------------------------------------------------------
class HarmonicSum:
    """z(t) = sum_j c_j,d exp(i w_j t) at t = m h, evaluated in chunks of ``chunk`` samples.

    The chunk starting at sample q*chunk uses the angle-addition rule with the precomputed
    cos/sin(w m h) of one chunk: two real matrix products per chunk, no transcendental function
    per sample. Every chunk is computed in full (the last one padded), so sample m has the same
    value whatever the total length. ``block`` returns the real part; ``block_complex`` both.
    """

    def __init__(self, omega, coefficients, h: float, chunk: int = 1024):
        self.omega = np.asarray(omega, float)
        c = np.asarray(coefficients, complex)
        self.coefficients = c[:, None] if c.ndim == 1 else c
        self.h = float(h)
        self.chunk = int(chunk)
        angle = np.multiply.outer(np.arange(self.chunk) * self.h, self.omega)
        self.cos, self.sin = np.cos(angle), np.sin(angle)
        self.re, self.im = self.coefficients.real.copy(), self.coefficients.imag.copy()

    def _rotated(self, q: int):
        theta = self.omega * (q * self.chunk * self.h)
        ct, st = np.cos(theta)[:, None], np.sin(theta)[:, None]
        # c exp(i theta) = (re ct - im st) + i (re st + im ct)
        return self.re * ct - self.im * st, self.re * st + self.im * ct

    def block(self, q: int) -> np.ndarray:
        """Re z at samples q*chunk ... (q+1)*chunk - 1: (chunk, n_out)."""
        a, b = self._rotated(q)
        return self.cos @ a - self.sin @ b

    def block_complex(self, q: int) -> np.ndarray:
        a, b = self._rotated(q)
        return (self.cos @ a - self.sin @ b) + 1j * (self.sin @ a + self.cos @ b)

    def samples(self, n: int, complex_values: bool = False) -> np.ndarray:
        """The first ``n`` samples, (n, n_out)."""
        blocks = [(self.block_complex if complex_values else self.block)(q) for q in range(-(-n // self.chunk))]
        return np.concatenate(blocks)[:n]


def ramp(t, T_ramp: float):
    """r(t) = (1 - cos(pi t / T_ramp))/2 for t < T_ramp, 1 afterwards (simulation.md §4)."""
    t = np.asarray(t, float)
    if T_ramp <= 0:
        return np.ones_like(t)
    return np.where(t < T_ramp, 0.5 * (1 - np.cos(np.pi * np.clip(t, 0, None) / T_ramp)), 1.0)


# ---------------------------------------------------------------------------------------------
# wave loads and wave-frequency motions of a vessel (simulation.md §5)
# ---------------------------------------------------------------------------------------------
def long_wave_motion(k, beta, n_bodies: int = 1):
    """xi_w at omega -> 0: [-i cos b, -i sin b, -1, i k sin b, -i k cos b, 0] per body (conventions §5.3)."""
    beta = np.asarray(beta, float)
    xi = np.stack([-1j * np.cos(beta), -1j * np.sin(beta), -np.ones_like(beta) + 0j,
                   1j * k * np.sin(beta), -1j * k * np.cos(beta), np.zeros_like(beta) + 0j], axis=-1)
    return np.tile(xi, n_bodies)


class WaveLoads:
    """First-order wave loads, drift and wave-frequency motions of one vessel model.

    Built from the dataset's ``excitation_force`` (force-RAO mode), ``mean_drift_force`` and
    ``motion_rao`` (motion-RAO mode) at one forward speed. Each body's RAOs are first shifted from
    the dataset's common phase reference to that body's own reference point (conventions §8.3,
    simulation.md §2.2): interpolating in omega a phase that rotates with k d would lose accuracy,
    and the phase of the wave is then taken at the body's position. ``psi0``, ``origin`` ([N0, E0]
    of the first body's reference point at t = 0) and ``speed`` U define the equilibrium frame of
    linear kinematics, which moves at U along psi0: the phases then see the encounter frequency.
    """

    def __init__(self, ds, components, *, n_bodies: int, speed_index: int = 0, load_mode: str = "force-rao",
                 drift: str = "mean", rao_frequency: str = "wave", motion_rao: str = "auto",
                 psi0: float = 0.0, origin=(0.0, 0.0), speed: float = 0.0, reference_points=None,
                 T_ramp: float = 0.0, notes: list | None = None):
        from ..dataset import DIRECTION, INFLUENCED, OMEGA, RADIATING, SPEED
        from ..physics import solve_motion_rao

        self.notes = notes if notes is not None else []
        self.c = components
        self.nb = n_bodies
        self.n = 6 * n_bodies
        self.load_mode, self.drift, self.rao_frequency = load_mode, drift, rao_frequency
        self.psi0, self.origin, self.U = float(psi0), np.asarray(origin, float), float(speed)
        self.T_ramp = float(T_ramp)
        self.refs = np.zeros((n_bodies, 3)) if reference_points is None else np.atleast_2d(reference_points)
        self.phase_ref = ds["phase_reference_point"].values.astype(float) if "phase_reference_point" in ds \
            else np.zeros(3)
        omega = ds[OMEGA].values
        beta = ds[DIRECTION].values
        sel = {SPEED: speed_index}
        C = np.nan_to_num(ds["hydrostatic_stiffness"].values.astype(float)) if "hydrostatic_stiffness" in ds \
            else np.zeros((self.n, self.n))
        heave_columns = [6 * b + 2 for b in range(n_bodies)]
        long_wave_force = -C[:, heave_columns].sum(axis=1) + 0j  # F(0): every body rises with the wave
        self.force = self.motion = None  # per-body DirectionalTables (lists), when used
        self.dropped = 0.0
        if load_mode == "force-rao" and components.size:
            if "excitation_force" not in ds:
                raise Hydro2VesselError("force-RAO mode needs excitation_force in the dataset")
            F = self._per_body(ds, ds["excitation_force"].isel(sel), INFLUENCED)
            self.force = [DirectionalTable(omega, beta, F[b], low=long_wave_force[6 * b:6 * b + 6], high="taper",
                                           name="excitation_force") for b in range(n_bodies)]
            self.dropped = dropped_energy_fraction(components, omega[-1])
            if self.dropped > 0:
                self.notes.append(f"{100 * self.dropped:.3g} % of the wave variance lies above 1.5 omega_max "
                                  "of the force RAOs: no load from it")
        if load_mode == "motion-rao" and components.size:
            use = motion_rao
            if use == "auto":
                use = "dataset" if "motion_rao" in ds and np.isfinite(ds["motion_rao"].values).all() else "solved"
            if use == "dataset":
                if "motion_rao" not in ds:
                    raise Hydro2VesselError("motion_rao = 'dataset' but the dataset has no motion_rao")
                xi = ds["motion_rao"].isel(sel)
            else:
                xi = solve_motion_rao(ds.isel({SPEED: [speed_index]})).isel({SPEED: 0})  # this speed only
            self.notes.append(f"motion-RAO mode: wave-frequency motions from the {use} motion RAOs")
            xi = self._per_body(ds, xi, RADIATING)
            # heading-dependent long-wave limit (omega -> 0), in the tables' sorted heading order
            low = long_wave_motion(0.0, np.sort(np.mod(beta, TWO_PI)), 1)[None]
            self.motion = []
            for b in range(n_bodies):
                table = DirectionalTable(omega, beta, xi[b], high="taper", name="motion_rao")
                table.low = low
                self.motion.append(table)
        self.drift_table = None
        if drift != "none" and components.size:
            if "mean_drift_force" not in ds:
                self.notes.append("no mean_drift_force in the dataset: drift loads off")
            else:
                D = ds["mean_drift_force"].isel(sel).transpose(OMEGA, DIRECTION, INFLUENCED).values
                missing = ~np.isfinite(D).all(axis=(0, 1))
                if missing.all():
                    self.notes.append("mean_drift_force not given: drift loads off")
                else:
                    if missing.any():
                        labels = [str(d) for d in ds[INFLUENCED].values]
                        self.notes.append("mean drift not given (taken as 0) in: "
                                          + ", ".join(l for l, m in zip(labels, missing) if m))
                    self.drift_table = DirectionalTable(omega, beta, np.nan_to_num(D), low=np.zeros(self.n),
                                                        high="hold", name="mean_drift_force")
        if drift == "newman" and self.drift_table is not None and components.attrs.get("n_directions", 1) > 1:
            self.notes.append("Newman drift in a short-crested sea pairs components of different directions "
                              "with their diagonal drift coefficients (an additional approximation)")
        self._prepare_linear()

    def _per_body(self, ds, var, dof_dim):
        """Per body: the body's rows of a complex RAO, shifted to its own reference point (omega, beta, 6)."""
        from ..dataset import DIRECTION, OMEGA
        from ..transforms import dispersion_parameters, wavenumber

        k = wavenumber(ds[OMEGA].values, *dispersion_parameters(ds))
        beta = ds[DIRECTION].values
        values = var.transpose(OMEGA, DIRECTION, dof_dim).values
        out = []
        for b in range(self.nb):
            d = self.refs[b, :2] - self.phase_ref[:2]
            factor = np.exp(1j * k[:, None] * (d[0] * np.cos(beta) + d[1] * np.sin(beta))[None, :])
            out.append(values[:, :, 6 * b:6 * b + 6] * factor[:, :, None])
        return out

    # -- linear kinematics: fixed relative directions, phases on the moving equilibrium frame --
    def _point_ned(self, body_xy):
        c, s = np.cos(self.psi0), np.sin(self.psi0)
        rel = body_xy - self.refs[0, :2]
        return self.origin + np.array([c * rel[0] - s * rel[1], s * rel[0] + c * rel[1]])

    def _encounter(self, beta):
        """omega_e of every component at relative directions ``beta`` (n_comp,) or (n_comp, n_heading)."""
        c = self.c
        shape = (-1,) + (1,) * (np.ndim(beta) - 1)
        return encounter_frequency(c.omega.reshape(shape), beta, self.U, k=c.wavenumber.reshape(shape))

    def _rao_frequency(self, omega_e):
        """(w_R, conjugate): the interpolation frequency of the tables (simulation.md §5.1) and where
        the value at |omega_e| must be conjugated (encounter mode, omega_e < 0)."""
        if self.rao_frequency == "encounter":
            return np.abs(omega_e), omega_e < 0
        return np.broadcast_to(self.c.omega.reshape((-1,) + (1,) * (np.ndim(omega_e) - 1)), np.shape(omega_e)), \
            np.zeros(np.shape(omega_e), bool)

    def _prepare_linear(self):
        c = self.c
        self.beta = np.mod(c.direction - self.psi0, TWO_PI)
        self.omega_e = self._encounter(self.beta)
        w_R, conj = self._rao_frequency(self.omega_e)
        conj = conj[:, None]
        self.phase_at_reference = c.spatial_phase(*self._point_ned(self.phase_ref[:2]))
        self.columns = {"wave_elevation_vessel": (c.amplitude * np.exp(1j * self.phase_at_reference))[:, None]}
        body_wave = [c.amplitude * np.exp(1j * c.spatial_phase(*self._point_ned(self.refs[b, :2])))
                     for b in range(self.nb)]  # a_j exp(i phase_j) at each body's reference point

        def stacked(tables, factor=1.0):
            parts = []
            for b, table in enumerate(tables):
                values = table(w_R, self.beta)
                parts.append((factor * body_wave[b])[:, None] * np.where(conj, np.conj(values), values))
            return np.concatenate(parts, axis=1)

        if self.force is not None:
            self.columns["tau_wave1"] = stacked(self.force)
        if self.motion is not None:
            self.columns["eta_wf"] = stacked(self.motion)
            self.columns["nu_wf"] = stacked(self.motion, 1j * self.omega_e)
        self.mean_drift = np.zeros(self.n)
        if self.drift_table is not None:
            self.D = self.drift_table(w_R, self.beta)  # (n_comp, n), real: no conjugation
            self.mean_drift = (c.amplitude[:, None] ** 2 * self.D).sum(axis=0)
            if self.drift == "newman":
                for b in range(self.nb):
                    self.columns[f"newman_Z{b}"] = body_wave[b][:, None]
                    self.columns[f"newman_ZD{b}"] = body_wave[b][:, None] * self.D[:, 6 * b:6 * b + 6]

    def sampler(self, h: float, chunk: int) -> WaveSampler:
        return WaveSampler(self, h, chunk)

    @property
    def omega_max_encounter(self) -> float:
        """Highest |omega_e| among components carrying 99.9 % of the variance (for step guidance)."""
        if self.c.size == 0:
            return 0.0
        order = np.argsort(np.abs(self.omega_e))
        var = np.cumsum(self.c.amplitude[order] ** 2)
        j = np.searchsorted(var, 0.999 * var[-1])
        return float(np.abs(self.omega_e)[order][min(j, order.size - 1)])

    def response_frequency(self, model, fraction: float = 0.999) -> float:
        """Highest |omega_e| below which ``fraction`` of the first-order motion variance of every
        DOF lies, from the model's own response Z_hat(omega_e)^-1 F to each component (force-RAO
        mode; for the RK4 step rules: the frequencies the integrated motion actually has). Zero
        in motion-RAO mode (RK4 does not integrate the wave-frequency motion) or without waves."""
        if self.force is None or self.c.size == 0:
            return 0.0
        we = np.abs(self.omega_e)
        order = np.argsort(we)
        xi = np.abs(model.motion_rao(self.omega_e, self.columns["tau_wave1"])) ** 2  # a_j^2 |xi_j|^2
        top = 0.0
        for i in range(self.n):
            weights = xi[order, i]
            total = weights.sum()
            if total > 0:
                j = np.searchsorted(np.cumsum(weights), fraction * total)
                top = max(top, float(we[order][min(j, order.size - 1)]))
        return top

    # -- nonlinear kinematics: per-body positions and headings at each evaluation --------------
    def prepare_nonlinear(self):
        """Per-body tables evaluated for every data heading at the interpolation frequency of each
        component there (the wave frequency, or |omega_e| at that heading in encounter mode)."""
        heading = self.force[0].heading if self.force is not None else (
            self.motion[0].heading if self.motion is not None else
            (self.drift_table.heading if self.drift_table is not None else np.zeros(1)))
        w, conj = self._rao_frequency(self._encounter(heading[None, :]))

        def evaluated(table, signed=True):
            values = table.at_headings(w)
            return np.where(conj[:, :, None], np.conj(values), values) if signed else values

        self.per_body = []
        for b in range(self.nb):
            rows = slice(6 * b, 6 * b + 6)
            entry = {}
            if self.force is not None:
                entry["force"] = (self.force[b], evaluated(self.force[b]))
            if self.drift_table is not None:
                entry["drift"] = (self.drift_table, evaluated(self.drift_table, signed=False)[:, :, rows])
            if self.motion is not None:
                entry["motion"] = (self.motion[b], evaluated(self.motion[b]))
            self.per_body.append(entry)
        self._kernel_data = None

    def evaluate(self, t: float, eta_ned: np.ndarray, update_heading: bool = True) -> dict:
        """Loads (body axes) and wave-frequency motions at time t for the actual per-body poses:
        the RK4 path's wave kernel (:func:`.rk4.wave_loads`, plain numpy) at one instant."""
        from . import rk4

        if getattr(self, "_kernel_data", None) is None:
            self._kernel_data = rk4.wave_data(self, 1.0)
        data = self._kernel_data
        comp = data["comp"]
        zt = comp[0] * np.exp(1j * (comp[1] * t + comp[2]))
        out = np.zeros((4, self.n))
        kernel = rk4.plain_kernels()["wave_loads"]
        update = update_heading or not data.get("updated")
        kernel(zt, float(ramp(t, self.T_ramp)), np.asarray(eta_ned, float), 0, True, update,
               *(data[name] for name in rk4.WAVE_ARGUMENTS), out)
        data["updated"] = True
        rk4.check_status(data)
        return dict(zip(("tau_wave1", "tau_drift", "eta_wf", "nu_wf"), out))


class WaveSampler:
    """Chunked samples of the linear-kinematics wave quantities at t = k h (ramp applied)."""

    def __init__(self, loads: WaveLoads, h: float, chunk: int):
        self.loads, self.h, self.chunk = loads, h, chunk
        self.newman = loads.drift == "newman" and loads.drift_table is not None
        cols = [v for k, v in loads.columns.items() if not k.startswith("newman")]
        origin = (loads.c.amplitude * np.exp(1j * loads.c.phase))[:, None]
        self.same_frequencies = bool(np.array_equal(loads.omega_e, loads.c.omega))
        if self.same_frequencies:
            cols.append(origin)  # one sum serves the earth origin too (U = 0)
        coeffs = np.concatenate(cols, axis=1) if cols else np.zeros((loads.c.size, 0), complex)
        self.vessel = HarmonicSum(loads.omega_e, coeffs, h, chunk)
        self.origin = None if self.same_frequencies else HarmonicSum(loads.c.omega, origin, h, chunk)
        if self.newman:
            ncols = [v for k, v in loads.columns.items() if k.startswith("newman")]
            self.newman_sum = HarmonicSum(loads.omega_e, np.concatenate(ncols, axis=1), h, chunk)
        self.layout, start = {}, 0
        for name, value in loads.columns.items():
            if not name.startswith("newman"):
                self.layout[name] = slice(start, start + value.shape[1])
                start += value.shape[1]
        self.layout["origin"] = slice(start, start + 1)

    def block(self, q: int) -> dict:
        loads = self.loads
        t = (q * self.chunk + np.arange(self.chunk)) * self.h
        r = ramp(t, loads.T_ramp)[:, None]
        z = self.vessel.block(q)
        origin = z[:, self.layout["origin"]] if self.same_frequencies else self.origin.block(q)
        out = {"time": t, "wave_elevation": np.concatenate([origin, z[:, self.layout["wave_elevation_vessel"]]],
                                                           axis=1)}
        n = loads.n
        out["tau_wave1"] = r * z[:, self.layout["tau_wave1"]] if "tau_wave1" in self.layout \
            else np.zeros((self.chunk, n))
        if self.newman:
            zc = self.newman_sum.block_complex(q)
            drift = np.zeros((self.chunk, n))
            for b in range(loads.nb):
                Z = zc[:, 7 * b:7 * b + 1]
                ZD = zc[:, 7 * b + 1:7 * b + 7]
                drift[:, 6 * b:6 * b + 6] = np.real(np.conj(Z) * ZD)
            out["tau_drift"] = r**2 * drift
        else:
            out["tau_drift"] = r**2 * loads.mean_drift[None, :]
        if "eta_wf" in self.layout:
            out["eta_wf"] = r * z[:, self.layout["eta_wf"]]
            out["nu_wf"] = r * z[:, self.layout["nu_wf"]]
        return out
