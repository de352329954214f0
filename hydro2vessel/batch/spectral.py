"""Statistics of a linear run from the RAOs and the wave spectrum, without time stepping.

For the same :class:`~hydro2vessel.simulation.setup.Setup` the simulator integrates:

* sigma_i^2 = sum_l w_l int |xi_i(omega, beta_l)|^2 S(omega) d omega over the band of the sea-state
  discretisation (all but 0.1 % of m0 unless ``omega_range`` is given), the directions beta_l and
  weights w_l of the scenario's spreading (``[statistics] spectral_directions`` equal sectors);
* T_z = 2 pi sqrt(m0 / m2), m2 = sum_l w_l int omega_e^2 |xi|^2 S d omega with the encounter frequency
  omega_e = omega - k U cos beta;
* the mean: C_tot^-1 (2 sum_l w_l int S D d omega + constant loads + B_lin nu_c) over the DOFs with
  restoring; a DOF without restoring under a mean load drifts off (NaN), without one its mean is 0;
* the MPM sigma sqrt(2 ln N) for N = window / T_z cycles; ``max`` is NaN (no record).

The RAO is xi = Z(omega_e)^-1 F with F interpolated by the simulator's own tables (the same
per-body phase references, long-wave blend and taper, the same ``rao_frequency`` rule). Z is
``model`` — the identified model's impedance -w^2 (M + A_inf) + i w (B_lin + K_hat(i w)) + C_tot,
exactly what is time-stepped (:meth:`CumminsModel.impedance`) — or ``data`` — the data RAO of
simulation.md §9, -w^2 (M + A(w)) + i w (B(w) + B_lin - B_inf) + C_tot with the dataset's A, B and the
simulator's constant matrices (viscous damping, mooring, linearised extras). The two differ by the
identification error. In motion-RAO load mode xi is the simulator's motion-RAO table.
"""

from __future__ import annotations

import numpy as np

from ..constants import TWO_PI
from ..dataset import INFLUENCED, OMEGA, RADIATING, SPEED
from ..errors import Hydro2VesselError
from ..simulation.rk4 import current_body
from ..simulation.waves import direction_set
from ..transforms import encounter_frequency, wavenumber
from .statistics import most_probable_maximum



def check_linear(setup) -> None:
    """Refuse setups the spectral method cannot represent (it is linear and time-invariant)."""
    problems = []
    if setup.kinematics != "linear":
        problems.append("nonlinear kinematics")
    if setup.controller is not None:
        problems.append("a controller")
    problems += [name.replace("tau_", "") + " loads" for name, _ in setup.feedback]
    if problems:
        raise Hydro2VesselError("the spectral method covers the linear model with known loads only; this scenario "
                                f"has {', '.join(problems)} (use --method time)")


def scenario_problems(sc) -> list:
    """What a validated scenario asks for that the spectral method cannot represent (checked in
    the client before a batch runs; :func:`check_linear` checks the built setup, particulars
    included)."""
    problems = []
    if sc["simulation"]["kinematics"] != "linear":
        problems.append("nonlinear kinematics")
    if sc["controller"]["type"] != "none":
        problems.append("a controller")
    if sc["wind"]["speed"]:
        problems.append("wind loads")
    if sc["current"]["speed"] and sc["current"]["coefficients"] not in ("none", None):
        problems.append("current coefficients")
    if sc["mooring"]["line"]:
        problems.append("mooring lines")
    if sc["nonlinear_damping"]["enabled"]:
        problems.append("nonlinear damping")
    if sc["external_force"]["tau"] is not None and sc["external_force"]["frame"] == "ned":
        problems.append("an external force fixed in NED")
    return problems


def _directions(setup, n_fine: int):
    w = setup.scenario["waves"]
    if w["spreading"] == "none" or w["n_directions"] == 1:
        return np.array([w["direction"]]), np.ones(1)
    chi, weights = direction_set(w["spreading"], w["spreading_parameter"], w["direction"], n_fine, "equal",
                                 None, 1)
    return chi[0], weights[0]


class _Impedance:
    """Z(omega) of the simulated model (``model``) or of the data (``data``), SI units."""

    def __init__(self, setup, kind: str):
        self.model = setup.model
        self.kind = kind
        if kind == "data":
            ds, s = setup.ds, setup.scenario["vessel"]["forward_speed_index"]
            A, B = ds["added_mass"].isel({SPEED: s}), ds["radiation_damping"].isel({SPEED: s})
            if len(A.dims) > 3 or len(B.dims) > 3:
                raise Hydro2VesselError("spectral_rao = 'data' needs A(omega), B(omega) independent of the heading; "
                                        "use spectral_rao = 'model'")
            self.omega = ds[OMEGA].values
            self.A = np.nan_to_num(A.transpose(OMEGA, INFLUENCED, RADIATING).values)
            self.B = np.nan_to_num(B.transpose(OMEGA, INFLUENCED, RADIATING).values)
            B_inf = np.zeros_like(self.model.damping)
            if "radiation_damping_infinite_frequency" in ds:
                B_inf = np.nan_to_num(ds["radiation_damping_infinite_frequency"].isel({SPEED: s})
                                      .transpose(INFLUENCED, RADIATING).values)
            self.mass = self.model.total_mass - self.model.added_mass
            self.damping = self.model.damping - B_inf

    def __call__(self, omega):
        omega = np.asarray(omega, float)
        if self.kind == "model":
            return self.model.impedance(omega)
        n = self.A.shape[1]
        A = np.empty((omega.size, n, n))
        B = np.empty((omega.size, n, n))
        for i in range(n):
            for j in range(n):
                A[:, i, j] = np.interp(omega, self.omega, self.A[:, i, j])
                B[:, i, j] = np.interp(omega, self.omega, self.B[:, i, j])
        w = omega[:, None, None]
        # the data's A(omega, U), B(omega, U) carry the speed terms the model splits into B_inf and E_U
        return -w**2 * (self.mass + A) + 1j * w * (self.damping + B) + self.model.stiffness \
            - self.model.radiation_restoring


def resolve_rao(kind: str, ds) -> str:
    if kind == "auto":
        return "model" if "radiation_model_A" in ds else "data"
    return kind


def _signed(values, negative):
    """Values at |omega_e| turned into the values at omega_e (Z(-w) = conj Z(w) for a real system)."""
    return np.where(negative.reshape((-1,) + (1,) * (values.ndim - 1)), np.conj(values), values)


def motion_rao(setup, omega, chi, impedance=None):
    """xi(omega, chi) (n_omega, n) of the simulated setup at wave frequencies ``omega`` for one
    propagation direction ``chi`` (NED), and the encounter frequencies (n_omega,)."""
    waves = setup.waves
    beta = float(np.mod(chi - setup.psi0, TWO_PI))
    k = wavenumber(omega, setup.water_depth, setup.g)
    omega_e = encounter_frequency(omega, beta, setup.speed, k=k)
    encounter = waves.rao_frequency == "encounter"
    w_R = np.abs(omega_e) if encounter else omega
    conj = (omega_e < 0) & encounter
    betas = np.full(omega.size, beta)
    tables = waves.force if waves.force is not None else waves.motion
    if tables is None:
        return np.zeros((omega.size, setup.n), complex), omega_e
    parts = []
    for b, table in enumerate(tables):
        N, E = waves._point_ned(waves.refs[b, :2])
        phase = np.exp(-1j * k * (N * np.cos(chi) + E * np.sin(chi)))  # body b's wave phase at t = 0
        parts.append(_signed(table(w_R, betas), conj) * phase[:, None])
    values = np.concatenate(parts, axis=1)
    if waves.force is None:
        return values, omega_e  # motion-RAO mode: the wave-frequency motion is the table itself
    Z = _signed(impedance(np.abs(omega_e)), omega_e < 0)
    return np.linalg.solve(Z, values[..., None])[..., 0], omega_e


def _mean(setup, force):
    """Static offset C_tot^-1 force over the DOFs with restoring (C_ii > 0). A DOF without
    restoring has mean 0 when it carries no mean load; under a load it drifts off (NaN), and so do
    the restrained DOFs its displacement couples into."""
    C = setup.model.stiffness
    diagonal = np.abs(np.diag(C))
    held = diagonal > 1e-12 * max(diagonal.max(), 1e-300)
    out = np.zeros(setup.n)
    loaded = ~held & (np.abs(force) > 1e-9 * max(np.abs(force).max(), 1e-300))
    if held.any():
        out[held] = np.linalg.solve(C[np.ix_(held, held)], force[held])
        coupled = (np.abs(C[np.ix_(held, loaded)]) > 0).any(axis=1)
        out[np.nonzero(held)[0][coupled]] = np.nan
    out[loaded] = np.nan
    return out


def spectral_statistics(setup, window: float, rao: str = "model", n_frequencies: int = 4001,
                        n_directions: int = 121) -> tuple[dict, list]:
    """({statistic: (n,) array}, notes) for a record of ``window`` seconds (see the module docstring)."""
    check_linear(setup)
    notes = [f"spectral method: {rao} RAO"]
    sc = setup.scenario
    waves_sc = sc["waves"]
    n = setup.n
    impedance = _Impedance(setup, rao)
    mean_force = setup.constant_load + setup.model.damping @ current_body(setup, None)
    kind = waves_sc["spectrum"]
    var, m2 = np.zeros(n), np.zeros(n)
    largest = np.full(n, np.nan)
    if kind == "regular":
        c = setup.components
        xi, omega_e = motion_rao(setup, c.omega, float(c.direction[0]), impedance)
        amplitude = c.amplitude[0] * np.abs(xi[0])
        var = amplitude**2 / 2
        m2 = var * omega_e[0] ** 2
        largest = amplitude
        if setup.waves.drift_table is not None:
            mean_force = mean_force + setup.waves.mean_drift
    elif kind != "none":
        lo, hi = setup.components.attrs["omega_range"]
        omega = np.linspace(lo, hi, n_frequencies)
        S = setup.spectrum(omega)
        chis, weights = _directions(setup, n_directions)
        drift = np.zeros(n)
        for chi, weight in zip(chis, weights):
            xi, omega_e = motion_rao(setup, omega, chi, impedance)
            power = np.abs(xi) ** 2 * S[:, None]
            var += weight * np.trapezoid(power, omega, axis=0)
            m2 += weight * np.trapezoid(power * omega_e[:, None] ** 2, omega, axis=0)
            if setup.waves.drift_table is not None:
                beta = np.full(omega.size, np.mod(chi - setup.psi0, TWO_PI))
                D = setup.waves.drift_table(omega, beta)
                drift += weight * 2 * np.trapezoid(S[:, None] * D, omega, axis=0)
        mean_force = mean_force + drift
        if chis.size > 1:
            notes.append(f"spreading integrated over {chis.size} directions")
        if setup.waves.drift == "newman":
            notes.append("slowly varying (Newman) drift: its variance is not in the spectral statistics")
    std = np.sqrt(var)
    with np.errstate(divide="ignore", invalid="ignore"):
        tz = np.where(m2 > 0, TWO_PI * np.sqrt(var / np.where(m2 > 0, m2, 1.0)), np.nan)
    mpm = most_probable_maximum(std, window / tz) if kind != "regular" else largest
    mean = _mean(setup, mean_force)
    if np.isnan(mean).any():
        labels = [str(d) for d in setup.model.dofs]
        notes.append("no restoring against the mean load in " + ", ".join(
            l for l, m in zip(labels, np.isnan(mean)) if m) + ": the mean offset is unbounded (NaN)")
    return {"mean": mean, "std": std, "max": largest if kind == "regular" else np.full(n, np.nan),
            "most_probable_maximum": mpm, "zero_crossing_period": tz}, notes
