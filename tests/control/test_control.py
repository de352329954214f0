"""Issue 17: models for control design (``docs/control-models.md``).

References, independent of ``hydro2vessel.control``:

* MSS's definitions, re-derived here from their equations (``vesselPeriods`` coupled: the root of
  omega^2 - lambda_sel(omega) on the data band, the mode with the largest eigenvector entry;
  ``shipPeriods`` decoupled: the fixed point at the CG; ``computeManeuveringModel``: trapz on 100
  points of the band, PM weighting exp(-0.74 (w_p/w)^4)), applied to MSS's own converted files;
* analytic solutions of a synthetic body;
* ``hydro2vessel simulate`` runs: free decays, a step in surge thrust, a 3-hour irregular sea;
* GNU Octave loading the exported files.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import warnings

import numpy as np
import pytest
import scipy.io
import scipy.linalg
import xarray as xr
from click.testing import CliRunner
from scipy.interpolate import PchipInterpolator
from scipy.optimize import brentq, curve_fit
from scipy.signal import welch

import hydro2vessel as h2v
import hydro2vessel.dataset as dsm
from hydro2vessel import completion, fitting, plotting
from hydro2vessel.control import periods as periods_module
from hydro2vessel.cli import main
from hydro2vessel.control import (SeaState, add_maneuvering_model, control_plant_model, equivalent_matrices,
                                  loading_conditions, natural_periods, read_control_model)
from hydro2vessel.errors import Hydro2VesselError
from hydro2vessel.formats.mss import writer as mss
from hydro2vessel.simulation import simulate
from hydro2vessel.simulation.model import CumminsModel

from conftest import ROOT, fitted_dataset, fixture_dataset, sample

RESTORING = {"Heave": 2, "Roll": 3, "Pitch": 4}
MSS_FILES = {"mss-tanker-wamit": ("mss-tanker-wamit", "mss-reference", "tanker.mat"),
             "mss-supply-veres-soding": ("mss-supply-shipx", "mss-reference", "supply.mat")}
VERES_ADDITIONAL = ["added_mass_additional", "radiation_damping_additional", "hydrostatic_stiffness_additional"]
OCTAVE = shutil.which("octave-cli") or shutil.which("octave")


# ---------------------------------------------------------------------------------------------
# MSS's definitions, written from their equations (MSS's code stays out of the repository)
# ---------------------------------------------------------------------------------------------
def mss_vessel(name):
    v = scipy.io.loadmat(sample(*MSS_FILES[name]), simplify_cells=True)["vessel"]
    w = np.asarray(v["freqs"], float)
    keep = np.abs(w - 10.0) > 1e-9            # the 10 rad/s slot stands for infinity
    A = np.asarray(v["A"], float)[:, :, keep]
    C = np.asarray(v["C"], float)
    C = C[:, :, 0] if C.ndim == 3 else C
    main_ = v["main"]
    r_g = np.array([main_["CG"][0], main_["CG"][1], main_["T"] - main_["CG"][2]])  # KG -> z_g (z down)
    return w[keep], np.asarray(v["MRB"], float), A, np.asarray(v["B"], float)[:, :, keep], C, r_g


def hmtrx(r):
    x, y, z = r
    S = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    H = np.eye(6)
    H[:3, 3:] = S.T
    return H


def mss_coupled_omega(w, MRB, A, C, dof):
    """vesselPeriods 'coupled': omega_n solving omega^2 = lambda_sel(omega) on [w_min, w_max],
    lambda_sel the positive eigenvalue of eig(C, MRB + A(omega)) whose (unit-norm) eigenvector has
    the largest entry in ``dof``."""
    A_of = PchipInterpolator(w, A, axis=2, extrapolate=True)

    def g(om):
        lam, V = scipy.linalg.eig(C, MRB + A_of(om))
        lam = lam.real
        V = V / np.linalg.norm(V, axis=0)
        valid = np.nonzero(np.isfinite(lam) & (lam > 1e-9))[0]
        k = valid[np.argmax(np.abs(V[dof, valid]))]
        return om**2 - lam[k]

    return brentq(g, max(w[0], 1e-3), w[-1], xtol=1e-12)


def mss_decoupled_omega(w, MRB, A, C, r_g, dof):
    """shipPeriods, dof = 0, at the true CG: w <- sqrt(C_ii / (M_ii + A_ii(w))), pchip clamped to the band."""
    Hinv = np.linalg.inv(hmtrx(r_g))
    M_cg, C_cg = Hinv.T @ MRB @ Hinv, Hinv.T @ C @ Hinv
    A_ii = np.array([(Hinv.T @ A[:, :, k] @ Hinv)[dof, dof] for k in range(w.size)])
    f = PchipInterpolator(w, A_ii)
    om = np.sqrt(C_cg[dof, dof] / (M_cg[dof, dof] + A_ii[A_ii.size // 2]))
    for _ in range(200):
        new = np.sqrt(C_cg[dof, dof] / (M_cg[dof, dof] + f(np.clip(om, w[0], w[-1]))))
        if abs(new - om) < 1e-12 * om:
            break
        om = new
    return float(new)


def mss_equivalent(w, A, B, omega_p):
    """computeManeuveringModel: trapz on linspace(w_min, w_max, 100), pchip, PM weight normalised there."""
    fine = np.linspace(max(w.min(), 1e-6), w.max(), 100)
    S = 8.1e-3 * 9.81**2 / fine**5 * np.exp(-0.74 * (omega_p / fine) ** 4)
    m0 = np.trapezoid(S, fine)
    eq = [np.trapezoid(PchipInterpolator(w, X, axis=2)(fine) * S, fine, axis=2) / m0 for X in (A, B)]
    return eq[0], eq[1]


# ---------------------------------------------------------------------------------------------
# natural periods
# ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def periods_of_fixtures():
    out = {name: natural_periods(fixture_dataset(name)) for name in MSS_FILES}
    out["supply-without-additional"] = natural_periods(
        fixture_dataset("mss-supply-veres-soding").drop_vars(VERES_ADDITIONAL))
    return out


@pytest.mark.parametrize("name", list(MSS_FILES))
def test_periods_equal_mss_definitions_on_mss_files(periods_of_fixtures, name):
    """Coupled and decoupled periods of heave, roll and pitch within 1 % of MSS's definitions on MSS's
    own conversion of the same files. MSS drops VERES's additional roll blocks: the supply's roll
    is compared on our dataset without them, and the full dataset's roll must differ (by design)."""
    w, MRB, A, _, C, r_g = mss_vessel(name)
    ours = periods_of_fixtures[name]
    for dof, i in RESTORING.items():
        reference = ours
        if name == "mss-supply-veres-soding" and dof == "Roll":
            reference = periods_of_fixtures["supply-without-additional"]
            full = ours.coupled[dof].period / (2 * np.pi / mss_coupled_omega(w, MRB, A, C, i))
            assert full > 1.05, f"the additional blocks lengthen the supply's roll period (ratio {full:.3f})"
        T_coupled = 2 * np.pi / mss_coupled_omega(w, MRB, A, C, i)
        T_decoupled = 2 * np.pi / mss_decoupled_omega(w, MRB, A, C, r_g, i)
        assert reference.coupled[dof].converged and reference.decoupled[dof].converged
        assert abs(reference.coupled[dof].period / T_coupled - 1) < 0.01, (dof, reference.coupled[dof].period, T_coupled)
        assert abs(reference.decoupled[dof].period / T_decoupled - 1) < 0.01, (dof, reference.decoupled[dof].period,
                                                                               T_decoupled)


def synthetic_body(z_g=-2.0, A22=0.0, frequency_dependent=True):
    """A body with its CG on the vertical through CO (x_g = y_g = 0), diagonal A(w) and B(w) (no
    hydrodynamic couplings), restoring in heave, roll and pitch only."""
    omega = np.linspace(0.1, 3.0, 60)
    m = 1.0e7
    I_g = np.diag([2.0e9, 6.0e10, 6.0e10])
    M_cg = np.zeros((6, 6))
    M_cg[:3, :3] = m * np.eye(3)
    M_cg[3:, 3:] = I_g
    H = hmtrx([0.0, 0.0, z_g])
    M = H.T @ M_cg @ H                                      # about CO: m z_g couplings
    shape = (1.0 + 0.5 * np.exp(-omega)) if frequency_dependent else np.ones_like(omega)
    bell = np.exp(-((omega - 0.8) ** 2)) if frequency_dependent else np.ones_like(omega)
    diag_A = np.array([0.0, A22, 1.2e7, 4.0e9, 5.0e10, 3.0e10])
    diag_B = np.array([0.0, 0.0, 2.0e6, 4.0e7, 1.5e9, 0.0])
    A = np.zeros((1, omega.size, 6, 6))
    B = np.zeros_like(A)
    for k in range(6):
        A[0, :, k, k] = diag_A[k] * shape
        B[0, :, k, k] = diag_B[k] * bell
    C = np.diag([0.0, 0.0, 2.0e7, 8.0e8, 2.0e10, 0.0])
    return dsm.build_dataset(omega=omega, wave_direction=[0.0], forward_speed=[0.0], dofs=dsm.dof_labels(),
                             data={"inertia_matrix": M, "added_mass": A, "radiation_damping": B,
                                   "hydrostatic_stiffness": C, "center_of_gravity": np.array([0.0, 0.0, z_g]),
                                   "reference_point": np.zeros(3), "mass": m, "g": 9.81, "rho": 1025.0,
                                   "draught": 8.0},
                             attrs={"vessel_name": "synthetic"}), m, I_g, diag_A, C


def test_coupled_equals_decoupled_for_a_body_without_couplings():
    """CG on the vertical through CO, no hydrodynamic couplings, no horizontal added mass: the
    coupled problem about CO (with the m z_g couplings of M_RB and free surge and sway) and the
    decoupled one at the CG are the same problem."""
    ds, *_ = synthetic_body()
    p = natural_periods(ds)
    for dof in RESTORING:
        c, d = p.coupled[dof], p.decoupled[dof]
        assert c.converged and d.converged
        assert c.omega == pytest.approx(d.omega, rel=1e-9)
        assert c.damping_ratio == pytest.approx(d.damping_ratio, rel=1e-7)
        assert c.damped_period == pytest.approx(d.damped_period, rel=1e-7)


def test_coupled_roll_of_a_body_with_sway_added_mass_is_analytic():
    """With A22 > 0 the free sway takes part in the roll mode about CO:
    omega^2 = C44 / (I_g + A44 + m z_g^2 A22 / (m + A22)); the decoupled value at the CG is
    C44 / (I_g + A44 + z_g^2 A22) (A moved to the CG). A negative control for the test above."""
    z_g, A22 = -2.0, 8.0e6
    ds, m, I_g, diag_A, C = synthetic_body(z_g=z_g, A22=A22, frequency_dependent=False)
    p = natural_periods(ds)
    coupled = np.sqrt(C[3, 3] / (I_g[0, 0] + diag_A[3] + m * z_g**2 * A22 / (m + A22)))
    decoupled = np.sqrt(C[3, 3] / (I_g[0, 0] + diag_A[3] + z_g**2 * A22))
    assert p.coupled["Roll"].omega == pytest.approx(coupled, rel=1e-10)
    assert p.decoupled["Roll"].omega == pytest.approx(decoupled, rel=1e-10)
    assert abs(coupled / decoupled - 1) > 1e-3
    # constant A and B: the complex root is the classical damped frequency
    mode = p.coupled["Heave"]
    assert mode.root.real == pytest.approx(mode.omega * np.sqrt(1 - mode.damping_ratio**2), rel=1e-9)


def test_loading_conditions_follow_the_analytic_periods():
    """GM by KG at constant displacement, constant A: T_roll = 2 pi sqrt((I_g + A44) / (m g GM_T))
    (the CG's inertia unchanged), and T_heave = 2 pi sqrt((m' + A33) / C33) with m' = m + rho A_wp dT."""
    ds, m, I_g, diag_A, C = synthetic_body(frequency_dependent=False)
    sweep = loading_conditions(ds, gm_t=[1.0, 4.0, 8.0], draught=[7.0, 8.0, 9.0])
    GM = sweep["GM_T"].values
    assert sweep.attrs["GM_T_design"] == pytest.approx(C[3, 3] / (m * 9.81), rel=1e-12)
    np.testing.assert_allclose(sweep["period_roll"].values, 2 * np.pi * np.sqrt((I_g[0, 0] + diag_A[3]) / (m * 9.81 * GM)),
                               rtol=1e-9)
    mass = m + 1025.0 * (C[2, 2] / (1025.0 * 9.81)) * (sweep["draught"].values - 8.0)
    np.testing.assert_allclose(sweep["period_heave"].values, 2 * np.pi * np.sqrt((mass + diag_A[2]) / C[2, 2]),
                               rtol=1e-9)


def free_decay(ds, mode, amplitude, periods=3.0):
    """``simulate`` released from rest in the coupled mode shape (entry of the mode's DOF =
    ``amplitude``); extra matrices at the mode's frequency, heading-dependent ones in beam seas (as
    ``periods``). Returns (time, eta)."""
    run = simulate({"simulation": {"duration": periods * mode.damped_period, "time_step": mode.period / 50,
                                   "initial_displacement": (mode.shape * amplitude).tolist()},
                    "vessel": {"linearisation_frequency": mode.root.real},
                    "waves": {"direction": np.pi / 2}}, vessel=ds)
    return run["time"].values, run["eta"].values


def mode_decay(ds, mode, dof_index, amplitude):
    """The period of the first two cycles of the free decay from the mode shape (the mean of the
    first four half-period intervals between zero crossings)."""
    t, eta = free_decay(ds, mode, amplitude)
    x = eta[:, dof_index]
    k = np.nonzero(np.sign(x[:-1]) != np.sign(x[1:]))[0]
    crossings = t[k] - x[k] * (t[k + 1] - t[k]) / (x[k + 1] - x[k])
    return 2 * float(np.mean(np.diff(crossings[:5])))


@pytest.mark.parametrize("name", list(MSS_FILES))
@pytest.mark.parametrize("dof, amplitude", [("Heave", 1.0), ("Roll", np.radians(5.0))])
def test_periods_equal_free_decays_of_simulate(name, dof, amplitude):
    """The damped period of ``periods`` equals the free decay of ``simulate`` within 2 % (default fit)."""
    ds = fitted_dataset(name)
    mode = natural_periods(ds).coupled[dof]
    measured = mode_decay(ds, mode, RESTORING[dof], amplitude)
    assert abs(measured / mode.damped_period - 1) < 0.02, \
        f"{name} {dof}: decay {measured:.3f} s, periods {mode.damped_period:.3f} s (undamped {mode.period:.3f} s)"


# ---------------------------------------------------------------------------------------------
# the coupled heave-pitch decay: both damped modes identified jointly
# ---------------------------------------------------------------------------------------------
HEAVE_PITCH = (RESTORING["Heave"], RESTORING["Pitch"])


def decay_poles(t, records, rtol=1e-8):
    """Poles s = -sigma + i omega_d (1/s) and residues (channels, poles) of free-decay records
    (channels, time) on a uniform time grid: a multi-channel matrix pencil (Hua & Sarkar) of the
    channels' stacked Hankel matrices, of the numerical rank of their singular values (``rtol``),
    residues by least squares. Every channel shares the poles, so two close, heavily damped modes
    that mix in each record are separated."""
    records = np.asarray(records, float)
    count = records.shape[1]
    width = count // 2
    hankel = np.vstack([np.lib.stride_tricks.sliding_window_view(y, width + 1) for y in records])
    _, singular, vh = np.linalg.svd(hankel, full_matrices=False)
    rank = int(np.count_nonzero(singular > rtol * singular[0]))
    basis = vh[:rank].conj().T
    z = np.linalg.eigvals(np.linalg.pinv(basis[:-1]) @ basis[1:]).astype(complex)
    powers = z[None, :] ** np.arange(count)[:, None]
    residues = np.linalg.lstsq(powers, records.T.astype(complex), rcond=None)[0].T
    return np.log(z) / (t[1] - t[0]), residues


def energy_scaled(ds, eta):
    """Heave and pitch records in units whose square is potential energy (x sqrt(C_ii)), so that
    metres and radians weigh alike when the mode of a channel is chosen."""
    C = np.diag(ds["hydrostatic_stiffness"].values)
    return np.array([eta[:, k] * np.sqrt(C[k]) for k in HEAVE_PITCH])


def dominant_pole(s, residues, channel, omega_min):
    """The oscillatory pole (omega_d > omega_min) with the most energy integral(|r e^{st}|^2 dt) =
    |r|^2 / (2 sigma) in ``channel``."""
    oscillatory = np.nonzero(s.imag > omega_min)[0]
    energy = np.abs(residues[channel, oscillatory]) ** 2 / (2 * np.maximum(-s[oscillatory].real, 1e-12))
    return s[oscillatory[int(np.argmax(energy))]]


def damped_period(pole) -> float:
    return float(2 * np.pi / pole.imag)


def heave_pitch_body(pitch_stiffness=1.1e11):
    """A body whose heave and pitch modes lie 8 % apart with 26 % and 29 % of critical damping,
    coupled through C35 and A35, as on both ships; constant A, no radiation damping (so no fluid
    memory: the fitted model has zero states) and linear viscous damping, so that the damped
    modes are exactly those of C x + s B_v x + s^2 (M_RB + A) x = 0."""
    omega = np.linspace(0.1, 3.0, 60)
    m = 1.0e7
    M_cg = np.zeros((6, 6))
    M_cg[:3, :3] = m * np.eye(3)
    M_cg[3:, 3:] = np.diag([2.0e9, 6.0e10, 6.0e10])
    H = hmtrx([0.0, 0.0, -2.0])
    A = np.diag([1.0e6, 5.0e6, 1.2e7, 4.0e9, 5.0e10, 3.0e10])
    A[2, 4] = A[4, 2] = -5.0e7
    C = np.diag([0.0, 0.0, 2.0e7, 8.0e8, pitch_stiffness, 0.0])
    C[2, 4] = C[4, 2] = 5.0e7
    ds = dsm.build_dataset(
        omega=omega, wave_direction=[0.0], forward_speed=[0.0], dofs=dsm.dof_labels(),
        data={"inertia_matrix": H.T @ M_cg @ H, "added_mass": np.broadcast_to(A, (1, omega.size, 6, 6)).copy(),
              "radiation_damping": np.zeros((1, omega.size, 6, 6)), "added_mass_infinite_frequency": A[None],
              "hydrostatic_stiffness": C, "center_of_gravity": np.array([0.0, 0.0, -2.0]),
              "reference_point": np.zeros(3), "mass": m, "g": 9.81, "rho": 1025.0, "draught": 8.0},
        attrs={"vessel_name": "heave-pitch"})
    ds = completion.add_viscous_damping(ds, damping_ratios={"Heave": 0.25, "Pitch": 0.3})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fitting.fit(ds)


def analytic_damped_modes(ds):
    """Heave- and pitch-dominant roots (omega_d + i sigma, e^{+i omega t}) of the damped
    eigenproblem, by numpy's companion form, independent of ``periods``."""
    M = ds["inertia_matrix"].values + ds["added_mass_infinite_frequency"].values[0]
    B, C = ds["viscous_damping"].values[0], ds["hydrostatic_stiffness"].values
    n = M.shape[0]
    lam, vec = np.linalg.eig(np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, C), -np.linalg.solve(M, B)]]))
    oscillatory = np.nonzero(lam.imag > 1e-6)[0]
    energy = np.abs(vec[:n, oscillatory]) ** 2 * np.diag(C)[:, None]       # potential energy per DOF
    share = energy / energy.sum(axis=0)
    return {dof: complex(-1j * lam[oscillatory[int(np.argmax(share[k]))]]) for dof, k in zip(("Heave", "Pitch"), HEAVE_PITCH)}


@pytest.fixture(scope="module")
def heave_pitch():
    return heave_pitch_body()


def test_coupled_heave_pitch_decay_identifies_both_damped_modes(heave_pitch):
    """Heave and pitch 8 % apart, 26-29 % damped: one record mixes both modes (the pitch record
    of a decay from the pitch mode carries a heave part that zero crossings cannot separate). The
    joint identification of the heave and pitch records of ``simulate`` gives each mode's damped
    period, which equals ``periods``' within 0.5 %; ``periods``' complex roots equal the analytic
    damped eigenvalues. Negative controls: the undamped periods (MSS's numbers) and the periods of
    a body with a 10 % stiffer pitch both fail the 2 % check."""
    ds = heave_pitch
    p = natural_periods(ds)
    exact = analytic_damped_modes(ds)
    assert abs(p.coupled["Pitch"].omega / p.coupled["Heave"].omega - 1) < 0.1
    stiffer = natural_periods(heave_pitch_body(pitch_stiffness=1.21e11)).coupled["Pitch"]
    for dof, channel, amplitude in (("Heave", 0, 1.0), ("Pitch", 1, np.radians(2.0))):
        mode = p.coupled[dof]
        assert mode.root == pytest.approx(exact[dof], rel=1e-4), dof     # (periods: companion form, 5e-5)
        assert mode.damping_ratio > 0.25
        t, eta = free_decay(ds, mode, amplitude)
        s, residues = decay_poles(t, energy_scaled(ds, eta))
        measured = damped_period(dominant_pole(s, residues, channel, 0.2 * mode.omega))
        assert abs(measured / mode.damped_period - 1) < 0.005, (dof, measured, mode.damped_period)
        assert abs(measured / mode.period - 1) > 0.02, (dof, measured, mode.period)          # undamped: wrong
    t, eta = free_decay(ds, p.coupled["Pitch"], np.radians(2.0))
    s, residues = decay_poles(t, energy_scaled(ds, eta))
    measured = damped_period(dominant_pole(s, residues, 1, 0.2 * p.coupled["Pitch"].omega))
    assert abs(measured / stiffer.damped_period - 1) > 0.02                                  # wrong body: fails


def _model_pitch_pole(ds, mode, amplitude):
    """The pole carrying the most pitch energy in the free response of the simulator's own linear
    model from the same initial state: x(t) = sum_k v_k (w_k^H x0 / w_k^H v_k) e^{lambda_k t} over
    the eigenvalues of its state matrix (a modal superposition, no time stepping)."""
    model = CumminsModel.from_dataset(ds, linearisation_frequency=mode.root.real, heading=np.pi / 2)
    lam, left, right = scipy.linalg.eig(model.system_matrices()[0], left=True, right=True)
    x0 = np.zeros(lam.size)
    x0[:model.n] = mode.shape * amplitude
    residues = right[:model.n] * ((left.conj().T @ x0) / np.einsum("ij,ij->j", left.conj(), right))[None]
    scale = np.sqrt(np.diag(ds["hydrostatic_stiffness"].values))
    return dominant_pole(lam, residues[list(HEAVE_PITCH)] * scale[list(HEAVE_PITCH), None], 1, 0.2 * mode.omega)


_SHIP_DECAYS: dict = {}


def ship_pitch_decay(name):
    """(periods' coupled pitch mode, the pitch pole identified from simulate's decay, the dominant
    pitch pole of the simulator's linear model), once per ship."""
    if name not in _SHIP_DECAYS:
        ds = fitted_dataset(name)
        mode = natural_periods(ds).coupled["Pitch"]
        t, eta = free_decay(ds, mode, np.radians(2.0))
        s, residues = decay_poles(t, energy_scaled(ds, eta))
        _SHIP_DECAYS[name] = (mode, dominant_pole(s, residues, 1, 0.2 * mode.omega),
                              _model_pitch_pole(ds, mode, np.radians(2.0)))
    return _SHIP_DECAYS[name]


@pytest.mark.parametrize("name", list(MSS_FILES))
def test_ship_pitch_decay_is_the_simulators_model_pole(name):
    """On both ships the identification of the pitch decay of ``simulate`` recovers the pitch pole
    of the simulator's linear model (modal superposition of its state matrix) within 1 %: the
    measurement behind the next test is right."""
    _, measured, model = ship_pitch_decay(name)
    assert abs(damped_period(measured) / damped_period(model) - 1) < 0.01, (damped_period(measured),
                                                                         damped_period(model))


@pytest.mark.parametrize("name", list(MSS_FILES))
def test_ship_pitch_damped_period_equals_the_free_decay(name):
    """The damped pitch period of ``periods`` (on a fitted dataset: the pole of the fitted vessel
    model) equals the pitch-dominant mode of the free decay of ``simulate`` (heave and pitch records
    identified jointly, a time-domain measurement) within 2 %. Negative control: the first-order
    continuation of A(w), B(w), which periods gives for data without a fit, misses the decay by more
    than 2 % on these heavily damped modes (3.0 % tanker, 4.5 % supply measured)."""
    mode, measured, _ = ship_pitch_decay(name)
    assert mode.root_source == periods_module.MODEL_POLE
    ds = fitted_dataset(name)
    coef = periods_module.coefficients(ds, 0, None, purpose="natural periods")
    continued = periods_module.periods_of(coef, *periods_module.low_frequency_added_mass(ds, coef)).coupled["Pitch"]
    assert continued.root_source == periods_module.CONTINUATION
    assert abs(damped_period(measured) / continued.damped_period - 1) > 0.02
    assert abs(damped_period(measured) / mode.damped_period - 1) < 0.02, (damped_period(measured),
                                                                           mode.damped_period)


# ---------------------------------------------------------------------------------------------
# control-plant model
# ---------------------------------------------------------------------------------------------
def supply_with_surge_damping():
    """The fitted supply vessel with viscous damping from time constants of 100 s (convert's
    --time-constants): it has no linear surge damping otherwise."""
    return completion.add_viscous_damping(fitted_dataset("mss-supply-veres-soding"),
                                          time_constants={"Surge": 100.0, "Sway": 100.0, "Yaw": 100.0})


@pytest.mark.parametrize("name", ["mss-tanker-wamit", "supply"])
def test_low_frequency_model_reproduces_a_surge_thrust_step(name):
    """Constant surge thrust from rest: simulate's surge speed has the time constant M_11 / D_11 of the
    3-DOF model within 5 %, its final speed F / D_11, and follows the first-order step response of
    the 3-DOF model within 5 % of the final speed."""
    ds = fitted_dataset(name) if name != "supply" else supply_with_surge_damping()
    plant = control_plant_model(ds, 3)
    T = plant.M[0, 0] / plant.D[0, 0]
    force = 1.0e-3 * plant.D[0, 0] * 100.0      # a final speed of 0.1 m/s
    run = simulate({"simulation": {"duration": 5.0 * T, "time_step": 1.0},
                    "external_force": {"tau": [force, 0.0, 0.0, 0.0, 0.0, 0.0]}}, vessel=ds)
    t, u = run["time"].values, run["nu"].values[:, 0]
    (u_end, T_fit), _ = curve_fit(lambda t, a, b: a * (1 - np.exp(-t / b)), t, u, p0=[u[-1], T])
    assert abs(T_fit / T - 1) < 0.05, f"{name}: simulated time constant {T_fit:.1f} s, M/D = {T:.1f} s"
    assert abs(u_end / (force / plant.D[0, 0]) - 1) < 0.01
    model = force / plant.D[0, 0] * (1 - np.exp(-t / T))
    assert np.abs(u - model).max() < 0.05 * force / plant.D[0, 0]
    periods = natural_periods(ds)
    assert periods.time_constants["Surge"] == pytest.approx(T, rel=1e-12)


def top_vertex(w, P, fraction=0.6):
    """Peak of a sampled spectrum: vertex of the parabola through the contiguous samples above
    ``fraction`` of the maximum (less sensitive to the estimate's scatter than the arg max)."""
    k = int(np.argmax(P))
    lo, hi = k, k
    while lo > 0 and P[lo - 1] >= fraction * P[k]:
        lo -= 1
    while hi < P.size - 1 and P[hi + 1] >= fraction * P[k]:
        hi += 1
    a, b, _ = np.polyfit(w[lo:hi + 1], P[lo:hi + 1], 2)
    return -b / (2 * a)


def test_wave_model_peak_equals_the_simulated_response_spectrum_peak():
    """omega_0 of every DOF within 5 % of the peak of the Welch spectrum of a 3-hour simulate record
    (tanker, bow-quartering JONSWAP sea, first-order loads only)."""
    ds = fitted_dataset("mss-tanker-wamit")
    sea = SeaState(3.0, 10.0, np.radians(135.0))
    plant = control_plant_model(ds, 6, sea)
    assert plant.wave_source == ["response spectrum"] * 6
    run = simulate({"simulation": {"duration": 10800.0, "time_step": 0.125, "output_interval": 0.5, "seed": 1},
                    "waves": {"spectrum": "jonswap", "Hs": sea.Hs, "Tp": sea.Tp, "direction": sea.direction,
                              "drift": "none", "n_frequencies": 600},
                    "vessel": {"linearisation_frequency": 2 * np.pi / sea.Tp}}, vessel=ds)
    t = run["time"].values
    keep = t > float(run.attrs["ramp_time"])
    f, P = welch(run["eta"].values[keep], fs=1 / (t[1] - t[0]), nperseg=1200, axis=0)
    w = 2 * np.pi * f
    band = w > np.pi / sea.Tp
    for k, dof in enumerate(plant.dofs):
        peak = top_vertex(w[band], P[band, k])
        assert abs(plant.omega_0[k] / peak - 1) < 0.05, f"{dof}: omega_0 {plant.omega_0[k]:.4f}, peak {peak:.4f}"
    # the identified model carries the response's variance at the peak: K_w = 2 lambda omega_0 sigma
    np.testing.assert_allclose(plant.gain, 2 * plant.damping_ratio * plant.omega_0 * plant.sigma)


def test_simulated_identification_agrees_with_the_spectral_one():
    """--method simulated (Welch spectra of a 3-hour motion-RAO run, all three parameters fitted)
    against the spectral method: omega_0 within 5 %, the response's standard deviation within 3 %."""
    ds = fitted_dataset("mss-tanker-wamit")
    sea = SeaState(3.0, 10.0, np.radians(135.0))
    spectral = control_plant_model(ds, 6, sea)
    simulated = control_plant_model(ds, 6, sea, method="simulated", duration=10800.0, seed=1)
    np.testing.assert_allclose(simulated.omega_0, spectral.omega_0, rtol=0.05)
    np.testing.assert_allclose(simulated.response_std, spectral.response_std, rtol=0.03)
    assert simulated.method == "simulated" and "motion-RAO simulation" in simulated.notes[-1]


def test_head_seas_leave_sway_and_yaw_unexcited():
    plant = control_plant_model(fixture_dataset("mss-tanker-wamit"), 3, SeaState(3.0, 10.0, np.pi))
    assert plant.wave_source[0] == "response spectrum"
    assert all("not excited" in s for s in plant.wave_source[1:])
    assert np.all(plant.gain[1:] == 0) and np.all(np.isfinite(plant.omega_0))
    assert plant.mean_wave_drift[0] < 0 and abs(plant.mean_wave_drift[1]) < 1e-6 * abs(plant.mean_wave_drift[0])


def test_control_plant_model_round_trips_in_every_format(tmp_path):
    plant = control_plant_model(fixture_dataset("mss-tanker-wamit"), 6, SeaState(3.0, 10.0, np.radians(135.0)))
    for ext in ("json", "mat", "nc"):
        path = tmp_path / f"dp.{ext}"
        plant.write(path)
        back = read_control_model(path)
        assert back["dofs"] == plant.dofs
        for key in ("M", "D", "G", "Minv"):
            np.testing.assert_allclose(back[key], getattr(plant, key) if key != "Minv" else np.linalg.inv(plant.M),
                                       rtol=1e-12)
        np.testing.assert_allclose(back["wave"]["A_w"], plant.A_w, rtol=1e-12)
        np.testing.assert_allclose(back["wave"]["omega_0"], plant.omega_0, rtol=1e-12)
        assert back["sea"]["Hs"] == 3.0 and back["wave"]["source"] == plant.wave_source
    with pytest.raises(Hydro2VesselError, match=r"\.json, \.mat or \.nc"):
        plant.write(tmp_path / "dp.txt")


# ---------------------------------------------------------------------------------------------
# manoeuvring model
# ---------------------------------------------------------------------------------------------
PEAKS = [0.4, 0.6, 0.8]


@pytest.mark.parametrize("name", list(MSS_FILES))
def test_equivalent_matrices_equal_mss_definition(name):
    """A_eq, B_eq within 2 % of each matrix's largest entry of computeManeuveringModel's equation on
    MSS's own file, at three peak frequencies; a true-peaked PM (JONSWAP gamma = 1) is further away
    (the weighting matters, the comparison can fail)."""
    w, _, A, B, _, _ = mss_vessel(name)
    ours = equivalent_matrices(fixture_dataset(name), PEAKS)
    other = equivalent_matrices(fixture_dataset(name), PEAKS, "jonswap", gamma=1.0)
    worst_other = 0.0
    for k, wp in enumerate(PEAKS):
        A_ref, B_ref = mss_equivalent(w, A, B, wp)
        for var, ref in (("added_mass_equivalent", A_ref), ("radiation_damping_equivalent", B_ref)):
            scale = np.abs(ref).max()
            error = np.abs(ours[var].values[0, k] - ref).max() / scale
            assert error < 0.02, f"{var} at {wp} rad/s: {error:.4f} of the largest entry"
            worst_other = max(worst_other, np.abs(other[var].values[0, k] - ref).max() / scale)
    assert worst_other > 0.04
    assert ours["spectrum_energy_outside_band"].values.max() < 0.01


def test_equivalent_matrices_of_missing_entries_are_nan():
    ds = fixture_dataset("mss-supply-veres")   # strip theory without a surge estimate
    eq = equivalent_matrices(ds, [0.6])
    assert np.isnan(eq["added_mass_equivalent"].values[0, 0, 0, 0])
    assert np.isfinite(eq["added_mass_equivalent"].values[0, 0, 2, 2])
    with pytest.raises(Hydro2VesselError, match="added mass of Surge"):
        control_plant_model(ds, 3)


def test_mss_export_writes_the_manoeuvring_fields(tmp_path):
    """vessel.omega_p (1 x Np), vessel.A_eq and vessel.B_eq (6 x 6 x Np x Nv) as plotAB_eq reads them;
    absent without the manoeuvring model."""
    ds = add_maneuvering_model(fixture_dataset("mss-tanker-wamit"), PEAKS)
    path = tmp_path / "tanker.mat"
    mss.export_mss(ds, path)
    v = scipy.io.loadmat(path, mat_dtype=True)["vessel"][0, 0]
    assert v["omega_p"].shape == (1, 3)
    np.testing.assert_array_equal(v["omega_p"][0], PEAKS)
    for key, var in (("A_eq", "added_mass_equivalent"), ("B_eq", "radiation_damping_equivalent")):
        assert v[key].dtype == np.float64
        np.testing.assert_array_equal(np.asarray(v[key]).reshape(6, 6, 3), ds[var].values[0].transpose(1, 2, 0))
    plain = tmp_path / "plain.mat"
    mss.export_mss(fixture_dataset("mss-tanker-wamit"), plain)
    assert "A_eq" not in scipy.io.loadmat(plain)["vessel"].dtype.names


@pytest.mark.skipif(OCTAVE is None, reason="GNU Octave is not installed (apt-get install -y octave-cli); CI installs it")
def test_octave_loads_the_manoeuvring_fields_and_the_plant(tmp_path):
    ds = add_maneuvering_model(fixture_dataset("mss-tanker-wamit"), PEAKS)
    mss.export_mss(ds, tmp_path / "tanker.mat")
    plant = control_plant_model(fixture_dataset("mss-tanker-wamit"), 3, SeaState(3.0, 10.0, np.radians(135.0)))
    plant.write(tmp_path / "dp.mat")
    script = f"""
    load('{tmp_path / "tanker.mat"}'); load('{tmp_path / "dp.mat"}');
    printf('Aeq %d %d %d\\n', size(vessel.A_eq));
    printf('wp %d %d\\n', size(vessel.omega_p));
    H = vessel.A_eq(:,:,:,1); h = squeeze(H(3,3,:));
    printf('A33 %.17g %.17g %.17g\\n', h);
    printf('M %d %d %s\\n', size(plant.M), class(plant.M));
    printf('w0 %d %.17g\\n', numel(plant.wave.omega_0), plant.wave.omega_0(1));
    printf('Aw %d %d\\n', size(plant.wave.A_w));
    printf('dofs %s %s\\n', class(plant.dofs), plant.dofs{{3}});
    """
    result = subprocess.run([OCTAVE, "--no-gui", "--norc", "--quiet", "--eval", script], capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    got = {line.split()[0]: line.split()[1:] for line in result.stdout.splitlines() if line.strip()}
    assert got["Aeq"] == ["6", "6", "3"] and got["wp"] == ["1", "3"]
    np.testing.assert_array_equal([float(x) for x in got["A33"]], ds["added_mass_equivalent"].values[0, :, 2, 2])
    assert got["M"] == ["3", "3", "double"] and got["Aw"] == ["6", "6"]
    assert got["w0"][0] == "3" and float(got["w0"][1]) == plant.omega_0[0]
    assert got["dofs"] == ["cell", "Yaw"]


# ---------------------------------------------------------------------------------------------
# command line and plots
# ---------------------------------------------------------------------------------------------
def test_periods_command_json_layout_and_exit_codes(tmp_path):
    runner = CliRunner()
    path = tmp_path / "tanker.nc"
    h2v.save(fixture_dataset("mss-tanker-wamit"), path)
    result = runner.invoke(main, ["periods", str(path), "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert set(data) >= {"coupled", "decoupled", "time_constants"}
    for kind in ("coupled", "decoupled"):
        assert list(data[kind]) == ["Heave", "Roll", "Pitch"]
        assert set(data[kind]["Roll"]) >= {"omega", "period", "damping_ratio"}
        assert data[kind]["Roll"]["period"] == pytest.approx(2 * np.pi / data[kind]["Roll"]["omega"])
    assert list(data["time_constants"]) == ["Surge", "Sway", "Yaw"] and data["time_constants"]["Sway"] is None
    text = runner.invoke(main, ["periods", str(path)])
    assert text.exit_code == 0 and "Roll" in text.output and "Surge 240." in text.output
    # no roll restoring: not converged -> exit code 1, the others still printed
    bad, *_ = synthetic_body()
    bad["hydrostatic_stiffness"].values[3, 3] = -1.0
    h2v.save(bad, tmp_path / "bad.nc")
    failed = runner.invoke(main, ["periods", str(tmp_path / "bad.nc")])
    assert failed.exit_code == 1 and "no converged natural frequency: coupled Roll" in failed.output
    assert "decoupled Roll (no restoring in Roll" in failed.output
    # not a vessel dataset: a clear error, exit code 2
    xr.Dataset({"eta": (("time",), np.zeros(3))}, coords={"time": [0.0, 1.0, 2.0]}).to_netcdf(tmp_path / "run.nc")
    for command in (["periods"], ["maneuvering", "-o", str(tmp_path / "m.nc"), "--peak-frequencies", "0.5"],
                    ["controlmodel", "-o", str(tmp_path / "dp.json")]):
        result = runner.invoke(main, [command[0], str(tmp_path / "run.nc"), *command[1:]])
        assert result.exit_code == 2 and "needs a vessel dataset" in result.output, result.output


def test_maneuvering_and_controlmodel_commands(tmp_path):
    runner = CliRunner()
    path = tmp_path / "supply.nc"
    h2v.save(fixture_dataset("mss-supply-veres-soding"), path)
    out = tmp_path / "supply_man.nc"
    result = runner.invoke(main, ["maneuvering", str(path), "-o", str(out), "--peak-frequencies", "0.4,0.6,0.8",
                                  "--spectrum", "jonswap", "--gamma", "2"])
    assert result.exit_code == 0, result.output
    ds = h2v.load(out)
    assert ds["added_mass_equivalent"].dims == ("forward_speed", "peak_frequency", "influenced_dof", "radiating_dof")
    np.testing.assert_array_equal(ds["peak_frequency"].values, PEAKS)
    assert "gamma = 2" in ds.attrs["maneuvering_spectrum_definition"]
    assert runner.invoke(main, ["maneuvering", str(path), "-o", str(out), "--peak-frequencies", "0.4",
                                "--gamma", "2"]).exit_code == 2
    assert runner.invoke(main, ["maneuvering", str(path), "-o", str(out), "--peak-frequencies", "0,-1"]).exit_code == 2
    dp = tmp_path / "dp.nc"
    result = runner.invoke(main, ["controlmodel", str(path), "-o", str(dp), "--dofs", "6", "--sea", "2.5,8,90"])
    assert result.exit_code == 0, result.output
    back = read_control_model(dp)
    assert len(back["dofs"]) == 6 and back["sea"]["direction_deg"] == pytest.approx(90.0)
    assert runner.invoke(main, ["controlmodel", str(path), "-o", str(dp), "--sea", "2.5,8"]).exit_code == 2


def test_plots_render(tmp_path):
    fig = plotting.periods(fixture_dataset("mss-tanker-wamit"), n=3)
    gids = {ax.get_gid() for ax in fig.axes}
    assert gids == {"periods/Roll", "periods/Pitch", "periods/Heave"}
    ds = add_maneuvering_model(fixture_dataset("mss-supply-veres-soding"), PEAKS)
    fig = plotting.maneuvering(ds, ["Surge", "Heave", "Pitch"])
    assert "added_mass_equivalent/Heave/Pitch" in {ax.get_gid() for ax in fig.axes}
    plotting.save_figure(fig, tmp_path / "ab_eq.png")
    with pytest.raises(Hydro2VesselError, match="no manoeuvring model"):
        plotting.maneuvering(fixture_dataset("mss-supply-veres-soding"))


# ---------------------------------------------------------------------------------------------
# the documented observer example
# ---------------------------------------------------------------------------------------------
def doc_blocks():
    text = (ROOT / "docs" / "control-models.md").read_text(encoding="utf-8")
    example = text[text.index("### Example"):]
    return {kind: body for kind, body in re.findall(r"```(toml|sh|python)\n(.*?)```", example, re.S)}


def test_documented_observer_runs_against_simulate(tmp_path, monkeypatch):
    """The example of docs/control-models.md as written: the commands, then the observer on the
    simulated record. Its low- and wave-frequency estimates must beat the unfiltered measurement
    (whose LF error is the whole wave motion) by a wide margin."""
    blocks = doc_blocks()
    monkeypatch.chdir(tmp_path)
    (tmp_path / "scenario.toml").write_text(blocks["toml"])
    runner = CliRunner()
    for line in blocks["sh"].replace("\\\n", " ").splitlines():
        args = line.split()
        assert args[0] == "hydro2vessel"
        args = [str(ROOT / a) if a.startswith("sample_data/") else a for a in args[1:]]
        result = runner.invoke(main, args)
        assert result.exit_code == 0, (line, result.output)
    namespace: dict = {}
    exec(compile(blocks["python"], "docs/control-models.md", "exec"), namespace)
    assert np.all(namespace["error_lf"] < 0.3 * namespace["wave_motion"])
    assert np.all(namespace["error_wf"] < 0.4 * namespace["wave_motion"])


def test_forward_speed_maps_the_response_to_the_encounter_frequency():
    """The tanker's RAOs relabelled as data at U = 3 m/s: in head seas the response moves to higher
    (encounter) frequencies with its variance unchanged (the map w -> w_e conserves energy); the
    manoeuvring model has one matrix per speed; following seas that fold w_e are refused."""
    base = fixture_dataset("mss-tanker-wamit")
    moving = base.assign_coords(forward_speed=[3.0])
    sea = SeaState(3.0, 10.0, np.pi)
    still, ahead = control_plant_model(base, 3, sea), control_plant_model(moving, 3, sea)
    assert ahead.forward_speed == 3.0
    assert ahead.response_std[0] == pytest.approx(still.response_std[0], rel=1e-3)
    assert ahead.omega_0[0] > 1.1 * still.omega_0[0]
    with pytest.raises(Hydro2VesselError, match="fold the encounter frequency"):
        control_plant_model(moving.assign_coords(forward_speed=[8.0]), 3, SeaState(3.0, 10.0, 0.0))
    two = xr.concat([base, moving], dim="forward_speed", data_vars="minimal", coords="minimal", compat="override")
    eq = equivalent_matrices(two[["added_mass", "radiation_damping", "inertia_matrix", "hydrostatic_stiffness",
                                  "center_of_gravity", "reference_point"]], [0.5])
    assert eq["added_mass_equivalent"].sizes["forward_speed"] == 2
    np.testing.assert_allclose(eq["added_mass_equivalent"].values[0], eq["added_mass_equivalent"].values[1])


def test_incomplete_vessel_datasets_are_refused_with_what_is_missing():
    with pytest.raises(Hydro2VesselError, match=r"inertia_matrix, which this one does not have: give the mass "
                                                r"properties \(--particulars"):
        natural_periods(fixture_dataset("capytaine-cylinder-wamit"))
    with pytest.raises(Hydro2VesselError, match="no positive mass or inertia in Roll, Pitch, Yaw"):
        control_plant_model(fixture_dataset("wecsim-cylinder-wamit"), 3)
    with pytest.raises(Hydro2VesselError, match="one rigid body"):
        natural_periods(fixture_dataset("wecsim-rm3-wamit"))
    # the manoeuvring model needs A and B only
    with pytest.warns(UserWarning, match=r"1\.9 % of the weighting spectrum's energy lies outside"):
        eq = equivalent_matrices(fixture_dataset("capytaine-cylinder-wamit"), [1.0])
    assert eq["added_mass_equivalent"].notnull().any()
