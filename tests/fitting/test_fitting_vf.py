"""The default identification (vector fitting with common poles, accepted by the vessel's response;
issue 12, and the fit side of issue 13).

The references are independent of the fit: the motion RAO solved from the data themselves
(response.build_problem, [-w^2 (M + A(w)) + i w (B(w) + B_v) + C] xi = F), transfer functions
sampled exactly, and for passivity a dense-grid eigenvalue evaluation next to the exact test.
"""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

import hydro2vessel as h2v
from conftest import FIXTURE_CASES, fitted_dataset, fixture_dataset
from fitting_helpers import K33_FD, K33_TD, K35_FD, K55_FD, heave_pitch_dataset, stf_speed_dataset
from hydro2vessel.fitting import fit, passivity, radiation_state_space, response
from hydro2vessel.fitting.report import load_report

TARGET = response.TARGET
# RM3 is not in the loop: test_rm3_data_are_not_passive shows why its data cannot be matched by a
# passive model (the fit says so and exits 1)
FIXTURES = [n for n in FIXTURE_CASES if n not in ("mss-supply-seaway", "wecsim-rm3-wamit")] + ["mss-supply-veres-soding"]
# Measured, not tuned away (see the issue notes): where the target is not met yet, and why.
KNOWN = {
}


def _table(ds) -> str:
    err = response.response_error(ds)
    return response.table(err) + (f"\n({err.attrs['notes']})" if err.attrs["notes"] else "")


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.xfail(reason=KNOWN[n], strict=True))
                                  if n in KNOWN else n for n in FIXTURES])
def test_response_error_within_two_percent_on_every_fixture(name, capsys):
    """Issue 12: per DOF, heading and speed, max_w |xi_model - xi_data| / max_w |xi_data| <= 2 % at
    default settings; the exact passivity test passes; every DOF with restoring keeps its memory."""
    fitted = fitted_dataset(name)
    err = response.response_error(fitted)
    with capsys.disabled():
        print(f"\n{name}: {int(fitted.radiation_model_states.max())} states\n{_table(fitted)}")
    e = err["response_error"].values
    assert np.isfinite(e).any()
    rep = load_report(fitted)
    assert rep["speeds"][0]["passivity"]["passive"]
    status = dict(zip(fitted.coupling.values, fitted.radiation_model_status.values[0]))
    C = np.diag(np.nan_to_num(fitted.hydrostatic_stiffness.values.reshape(-1, *fitted.hydrostatic_stiffness.shape[-2:])[0]))
    for i, dof in enumerate(fitted.influenced_dof.values):
        if C[i] > 0:
            assert status[f"{dof}-{dof}"] == "fitted", dof
    assert np.nanmax(e) <= TARGET, _table(fitted)
    assert int(fitted.attrs["radiation_model_converged"]) == 1
    # the fit's own acceptance (engine, before storing) is the public metric of the stored model
    for sp, e_s in zip(rep["speeds"], e):
        assert sp["response_error_max"] == pytest.approx(np.nanmax(e_s), rel=1e-6, abs=1e-12)


def test_metric_controls():
    """The metric is 0 for the data's own coefficients as the model, and a 10 % heave memory error
    of the tanker's model shows up as far more than 2 % in heave (negative control)."""
    fitted = fitted_dataset("mss-tanker-wamit")
    prob, xi = response.comparison(fitted, 0)
    assert np.nanmax(prob.errors(prob.xi_data)) == 0.0
    ainf, binf, E, (A, B, C) = response.fitted_terms(fitted, 0)
    C_bad = C.copy()
    C_bad[2] *= 1.1
    xi_bad = prob.solve(response.model_impedance(prob.omega_e, ainf, binf, E, (A, B, C_bad)))
    assert np.nanmax(prob.errors(xi_bad)[:, 2]) > 2 * TARGET
    assert np.nanmax(prob.errors(xi)[:, 2]) <= TARGET


def test_common_poles_recover_a_known_mimo_kernel():
    """Heave-pitch kernels of Perez & Fossen's container ship (K33, K35, K55) sampled exactly, in
    a dataset with its mass and restoring: the fit meets the response target, and reproduces
    K(i w) to a few percent of each entry's peak (the acceptance is the response, not K)."""
    omega = np.linspace(0.05, 2.5, 120)
    ds = heave_pitch_dataset(omega, {(2, 2): K33_FD, (2, 4): K35_FD, (4, 4): K55_FD})
    M = np.diag([1e8, 1e8, 1e8, 1e11, 5e11, 5e11])
    C = np.zeros((6, 6))
    C[2, 2], C[4, 4] = 3e8, 4e11
    ds["inertia_matrix"] = (("influenced_dof", "radiating_dof"), M)
    ds["hydrostatic_stiffness"] = (("influenced_dof", "radiating_dof"), C)
    out = fit(ds)
    assert int(out.attrs["radiation_model_converged"]) == 1
    A_r, B_r, C_r = radiation_state_space(out, 0)
    from fitting_helpers import kernel
    from hydro2vessel.fitting.statespace import frequency_response

    K = frequency_response(A_r, B_r, C_r, omega)
    for (i, k), tf in {(2, 2): K33_FD, (2, 4): K35_FD, (4, 4): K55_FD}.items():
        true = kernel(tf, omega)
        assert np.abs(K[:, i, k] - true).max() <= 0.05 * np.abs(true).max(), (i, k)
        assert np.abs(K[:, k, i] - K[:, i, k]).max() <= 1e-12 * np.abs(K).max()   # reciprocity
    assert np.abs(C_r @ np.linalg.solve(A_r, B_r)).max() <= 1e-9 * np.abs(K).max()   # K(0) = 0


def _dense_min_eigenvalue(model, scale, lo, hi):
    w = np.geomspace(lo, hi, 40000)
    lam, _ = passivity.hermitian_min_eigenvalue(*model, w, scale)
    return w, lam


def test_exact_passivity_test_agrees_with_a_dense_grid_and_fails_a_non_passive_model():
    """The Rosenbrock-pencil test: passes on the assembled tanker model (and a 40 000-point grid
    finds no violation beyond its tolerance); made non-passive by hand (the heave residues
    scaled so that Re K33 < 0 somewhere) it fails, and the violation intervals it reports contain
    the grid's most negative point. The published non-passive K33_TD fails too."""
    fitted = fitted_dataset("mss-tanker-wamit")
    model = radiation_state_space(fitted, 0)
    B = fitted.radiation_damping.values[0]
    scale = 1 / np.sqrt(np.nanmax(np.abs(np.diagonal(B, axis1=1, axis2=2)), axis=0))
    exact = passivity.hermitian_test(*model, scale=scale)
    w, lam = _dense_min_eigenvalue(model, scale, 1e-4, 1e3)
    assert exact["passive"] and lam.min() >= -passivity.HERMITIAN_TOLERANCE
    # negative control: the heave row of C_r doubled breaks the Hermitian part (K33 2x, K35 2x, K53 1x)
    A, Bm, C = model
    C_bad = C.copy()
    C_bad[2] *= 2.0
    bad = passivity.hermitian_test(A, Bm, C_bad, scale=scale)
    w, lam = _dense_min_eigenvalue((A, Bm, C_bad), scale, 1e-4, 1e3)
    assert not bad["passive"] and lam.min() < -passivity.HERMITIAN_TOLERANCE
    worst = w[np.argmin(lam)]
    assert any(lo <= worst <= hi for lo, hi, _ in bad["violations"])
    from hydro2vessel.formats.mss.writer import tf2ss

    A1, B1, C1, _ = tf2ss(*K33_TD)
    assert not passivity.hermitian_test(A1, B1, C1)["passive"]
    A2, B2, C2, _ = tf2ss(*K33_FD)
    assert passivity.hermitian_test(A2, B2, C2)["passive"]


def test_zero_speed_interface_variables():
    """The simulator's interface at rest: B_inf and E exactly 0, A_inf the model's, the source's
    kept; per-coupling transfer functions consistent with the assembled model."""
    fitted = fitted_dataset("mss-tanker-wamit")
    assert np.all(fitted.radiation_damping_infinite_frequency.values == 0.0)
    assert np.all(fitted.radiation_restoring.values == 0.0)
    src = fixture_dataset("mss-tanker-wamit").added_mass_infinite_frequency.values
    np.testing.assert_array_equal(fitted.added_mass_infinite_frequency_of_source.values, src)
    from hydro2vessel.fitting.statespace import coupling_transfer_functions, frequency_response

    w = np.array([0.3, 0.7])
    K = frequency_response(*radiation_state_space(fitted, 0), w)
    for (i, k), (num, den) in coupling_transfer_functions(fitted).items():
        Kt = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
        np.testing.assert_allclose(Kt, K[:, i, k], rtol=1e-7, atol=1e-9 * np.abs(K).max())


@pytest.fixture(scope="module")
def stf_fit():
    ds = stf_speed_dataset(fixture_dataset("mss-supply-veres-soding"), speeds=(5.0,))
    return ds, fit(ds)


def test_forward_speed_interface_on_the_stf_supply(stf_fit):
    """Issue 13, fit side: at U = 5 m/s the model is H(s) = s A_inf + B_inf + E/s + K~(s), stable,
    with B_inf and E stored per speed, exactly 0 at rest and identified at speed (the STF terms
    carry B35 ~ U A33 and the U^2/w^2 terms of 55)."""
    ds, out = stf_fit
    assert np.all(out.radiation_damping_infinite_frequency.values[0] == 0)
    assert np.all(out.radiation_restoring.values[0] == 0)
    ainf, binf, E, model = response.fitted_terms(out, 1)
    assert np.all(np.linalg.eigvals(model[0]).real < 0)
    assert E[4, 4] != 0                       # the U^2/w^2 terms of 55 (E55 = -U^2 A33(0) in STF)
    assert E[0, 0] == E[1, 1] == E[5, 5] == 0  # no spring the data do not show (surge, sway, yaw)
    assert load_report(out)["speeds"][1]["passivity"]["stable"]
    # the assembled vessel (M + A_inf, B_inf + B_x, C + E, memory) is stable, computed here
    from hydro2vessel.simulation.model import CumminsModel

    lam = CumminsModel.from_dataset(out, 1).eigenvalues()
    assert lam.real.max() <= 1e-8 * np.abs(lam).max()
    assert np.all(np.linalg.eigvalsh(ds.inertia_matrix.values + ainf) > 0)


@pytest.mark.xfail(strict=True, reason="measured in the band (the lonely 0.105 rad/s point is outside it): 33 to "
                                       "3.5 %, 35 2.4 %, 53 2.7 %, 55 2.3 % of their peaks, all at the top end (3.14 "
                                       "rad/s); the acceptance is the response (<= 2 %), not H")
def test_forward_speed_impedance_reproduces_the_stf_data(stf_fit):
    ds, out = stf_fit
    lo, hi = load_report(out)["speeds"][1]["band"]
    w = ds.omega.values
    w = w[(w >= lo) & (w <= hi)]
    inband = np.isin(ds.omega.values, w)
    H = response.model_impedance(w[:, None], *response.fitted_terms(out, 1))[:, 0]
    data = (ds.radiation_damping.values[1] + 1j * ds.omega.values[:, None, None] * ds.added_mass.values[1])[inband]
    for i, k in ((2, 2), (2, 4), (4, 2), (4, 4)):
        assert np.abs(H[:, i, k] - data[:, i, k]).max() <= 0.02 * np.abs(data[:, i, k]).max(), (i, k)


def test_the_fit_s_vessel_stability_check_agrees_with_the_simulator_and_catches_a_negative_spring(stf_fit):
    """engine.vessel_stability (the fit's check of the assembled model at speed) against the
    simulator's own state matrix; a negative sway spring (E22 < 0, no restoring) makes it unstable,
    and both see it."""
    from hydro2vessel.fitting.engine import vessel_stability
    from hydro2vessel.simulation.model import CumminsModel

    _, out = stf_fit
    prob, _ = response.comparison(out, 1)
    ainf, binf, E, model = response.fitted_terms(out, 1)
    assert vessel_stability(prob, ainf, binf, E, model)["stable"]
    bad = out.copy()
    E_bad = E.copy()
    E_bad[1, 1] = -1e5
    bad["radiation_restoring"] = bad.radiation_restoring.copy(data=np.stack([out.radiation_restoring.values[0], E_bad]))
    check = vessel_stability(prob, ainf, binf, E_bad, model)
    assert not check["stable"] and 1 in check["dofs"]
    lam = CumminsModel.from_dataset(bad, 1).eigenvalues()
    assert lam.real.max() > 1e-8 * np.abs(lam).max()


def test_forward_speed_response_within_two_percent(stf_fit, capsys):
    _, out = stf_fit
    with capsys.disabled():
        print("\nSTF supply at 0 and 5 m/s\n" + _table(out))
    assert np.nanmax(response.response_error(out)["response_error"].values) <= TARGET


def test_cli_fit_exits_1_when_the_target_is_missed(tmp_path):
    from hydro2vessel.cli import main

    src = tmp_path / "cyl.nc"
    h2v.save(fixture_dataset("capytaine-cylinder"), src)
    good = CliRunner().invoke(main, ["fit", str(src), "-o", str(tmp_path / "a.nc")])
    assert good.exit_code == 0, good.output
    assert "response error" in good.output and "passive" in good.output
    bad = CliRunner().invoke(main, ["fit", str(src), "-o", str(tmp_path / "b.nc"), "-O", "target=0.0005",
                                    "-O", "max_poles=4"])
    assert bad.exit_code == 1 and "does not meet the target" in bad.output
    assert " NO" in bad.output
    written = h2v.load(tmp_path / "b.nc")                  # written all the same, figures recorded
    assert int(written.attrs["radiation_model_converged"]) == 0
    assert "radiation_model_response_error" in written
    unknown = CliRunner().invoke(main, ["fit", str(src), "-o", str(tmp_path / "c.nc"), "-O", "bogus=1"])
    assert unknown.exit_code == 2 and "bogus" in unknown.output


def test_simulate_warns_on_a_model_that_missed_the_target(tmp_path):
    from hydro2vessel.simulation.model import CumminsModel

    ds = fit(fixture_dataset("capytaine-cylinder"), target=0.0005, max_poles=4)
    assert int(ds.attrs["radiation_model_converged"]) == 0
    with pytest.warns(UserWarning, match="did not meet its target"):
        CumminsModel.from_dataset(ds)


def test_regular_waves_at_the_supply_resonances_follow_the_data_rao():
    """Issue 12: a regular-wave ``simulate`` of the fitted supply (VERES, Söding surge) at its
    heave, roll and pitch resonances reproduces the data's RAO (physics-based, with the damping
    the simulator uses) within 2 % in amplitude (the tanker: test_simulation_regular)."""
    from hydro2vessel.simulation.model import CumminsModel
    from hydro2vessel.simulation.verification import data_rao, natural_frequencies
    from simhelpers import steady_response

    ds = fitted_dataset("mss-supply-veres-soding")
    wn = natural_frequencies(ds)
    # transients die with the restoring modes (simulation.md 9.2), not the slowest memory pole
    modes = CumminsModel.from_dataset(ds).restoring_modes()
    decay = min(zeta * w for dof, w, zeta in modes if dof in ("Heave", "Roll", "Pitch") and zeta > 0)
    cases = [("Heave", 2, np.pi), ("Pitch", 4, np.pi), ("Roll", 3, np.pi / 2)]
    failures = []
    for name, i, beta in cases:
        omega = float(wn[name])
        sim, _ = steady_response(ds, omega, beta, decay, settle=5.0)   # e^-5: 0.7 % of the start
        ib = int(np.argmin(np.abs(ds.wave_direction.values - beta)))
        ref = data_rao(ds, [omega])[0, ib, i]
        amp = abs(abs(sim[name]) / abs(ref) - 1)
        if amp > 0.02:
            failures.append(f"{name} at {omega:.4f} rad/s: {100 * amp:.2f} %")
    assert not failures, "; ".join(failures)


def test_fdi_only_options_are_refused_by_the_vf_route_not_ignored(tmp_path):
    """r2, max_order, couplings steer the FDI route; the default route chooses orders and couplings by
    the response, and says so instead of ignoring them (library and CLI); an unknown -O name is a
    clear error (exit 2), not a traceback."""
    from hydro2vessel.cli import main
    from hydro2vessel.errors import Hydro2VesselError

    ds = fixture_dataset("capytaine-cylinder")
    for option in ({"r2": 0.9}, {"max_order": 6}, {"couplings": ["Heave-Heave"]}):
        with pytest.raises(Hydro2VesselError, match="belong to methods fdi and hankel"):
            fit(ds, **option)
    with pytest.raises(Hydro2VesselError, match="unknown fit option"):
        fit(ds, "fdi", bogus=1)
    src = tmp_path / "cyl.nc"
    h2v.save(ds, src)
    for argv in (["--r2", "0.9"], ["--max-order", "6"], ["--couplings", "3-3"], ["-O", "bogus=1"]):
        result = CliRunner().invoke(main, ["fit", str(src), "-o", str(tmp_path / "x.nc"), *argv])
        assert result.exit_code == 2 and "Traceback" not in result.output, (argv, result.output)


def _nearest_passive_data(name):
    """Reference computation from the data alone (no fit): on the response grid of the fit's band,
    the data's memory K~ = B + i w (A - A_inf) with A_inf the Kramers-Kronig estimate of each entry
    (both triangles), the smallest eigenvalue of its unit-scaled Hermitian part, and the response
    error of the nearest passive data (that Hermitian part with its negative eigenvalues set to 0,
    the skew-Hermitian part kept). Returns (lambda_min, that error, the error of the data's
    symmetric part)."""
    from hydro2vessel.fitting import identification, prepare
    from hydro2vessel.fitting.kramers_kronig import ainf_estimate

    ds = fixture_dataset(name)
    labels, pairs = prepare.coupling_labels(ds)
    scale = prepare.dof_scale(ds, prepare.length_scale(ds)[0])
    prep = identification.prepare_speed(ds, 0, identification.Settings(method="fdi", couplings="all"), pairs,
                                        "all", scale)
    prob = response.build_problem(ds, 0, (prep.cleaning.omega.min(), prep.cleaning.omega.max()))
    w = ds.omega.values
    A, B = ds.added_mass.values[0], ds.radiation_damping.values[0]
    d = A.shape[1]
    ainf = np.array([[ainf_estimate(w, A[:, j, k], B[:, j, k])["ainf"] if np.abs(B[:, j, k]).max() > 0
                      else A[-1, j, k] for k in range(d)] for j in range(d)])
    Bd = np.abs(np.diagonal(B, axis1=1, axis2=2)).max(axis=0)
    sc = np.where(Bd > 0, 1 / np.sqrt(np.where(Bd > 0, Bd, 1)), 0.0)
    inv = np.where(sc > 0, 1 / np.where(sc > 0, sc, 1), 0.0)
    sw = 1j * prob.omega_e[:, 0, None, None]
    K = prob.H_data[:, 0] - sw * ainf
    herm = 0.5 * (K + np.conj(np.swapaxes(K, 1, 2)))
    lam, vec = np.linalg.eigh(herm * sc[None, :, None] * sc[None, None, :])
    passive = np.einsum("wij,wj,wkj->wik", vec, np.maximum(lam, 0), np.conj(vec)) * inv[None, :, None] * inv[None, None, :]
    nearest = prob.error_of((passive + (K - herm) + sw * ainf)[:, None])
    sym = prob.error_of(0.5 * (prob.H_data + np.swapaxes(prob.H_data, 2, 3)))
    return float(lam[:, 0].min()), float(np.nanmax(nearest)), float(np.nanmax(sym))


def test_rm3_data_are_not_passive():
    """Why RM3 (WAMIT, float and spar) is not in the every-fixture loop: its data are neither
    reciprocal (the symmetric part alone moves the response by ~32 %) nor passive: the Hermitian
    part of the data's memory, which any passive model has positive semidefinite, reaches about
    -1.4 of the largest diagonal damping (unit-scaled) inside the fitted band, and the nearest
    passive data miss the response by far more than the target (>100 %, in the sways). A passive
    model differs from the data at least by that much at some frequency; the fit reports it and
    exits 1. Negative control: the WAMIT cylinder's data pass both checks. These assertions fail
    if the data could be followed by a passive model in the sense of the nearest passive data."""
    lam, nearest, sym = _nearest_passive_data("wecsim-rm3-wamit")
    assert sym > TARGET and lam < -0.1 and nearest > TARGET, (lam, nearest, sym)
    lam, nearest, sym = _nearest_passive_data("wecsim-cylinder-wamit")
    assert sym < 0.1 * TARGET and lam > -1e-3 and nearest < 0.1 * TARGET, (lam, nearest, sym)
    # the fit sees it from B alone (engine.data_damping_definiteness), says so and exits 1 without a
    # full-matrix attempt that could not be passive either; the cylinder's B is positive semidefinite
    from hydro2vessel.fitting.engine import DATA_NOT_PASSIVE, NOT_PASSIVE_SHARE, data_damping_definiteness
    from hydro2vessel.fitting.prepare import speed_data

    rm3 = fitted_dataset("wecsim-rm3-wamit")
    rec = load_report(rm3)["speeds"][0]
    assert int(rm3.attrs["radiation_model_converged"]) == 0 and "alternative_fit" not in rec
    assert any(n.startswith("the data are not passive") for n in rec["notes"]), rec["notes"]
    for name, bad in (("wecsim-rm3-wamit", True), ("wecsim-cylinder-wamit", False), ("mss-tanker-wamit", False)):
        lowest, _, share = data_damping_definiteness(speed_data(fixture_dataset(name), 0))
        assert (share >= NOT_PASSIVE_SHARE and lowest < -DATA_NOT_PASSIVE) == bad, (name, lowest, share)


def test_non_reciprocal_passive_data_get_a_non_symmetric_passive_model():
    """Where the data's asymmetry moves the response beyond the margin, the full matrix is fitted
    (common poles, residues unconstrained) and made passive in its Hermitian part: Perez &
    Fossen's K33, K35, K55 with K53 = 0.8 K35 (a symmetric model misses the response by ~13 %):
    the fit meets the target, is passive by the exact test, and its K53 follows 0.8 K35, not K35."""
    from fitting_helpers import kernel
    from hydro2vessel.fitting.statespace import frequency_response

    omega = np.linspace(0.05, 2.5, 120)
    ds = heave_pitch_dataset(omega, {(2, 2): K33_FD, (2, 4): K35_FD, (4, 4): K55_FD})
    ds["inertia_matrix"] = (("influenced_dof", "radiating_dof"), np.diag([1e8, 1e8, 1e8, 1e11, 5e11, 5e11]))
    C = np.zeros((6, 6))
    C[2, 2], C[4, 4] = 3e8, 4e11
    ds["hydrostatic_stiffness"] = (("influenced_dof", "radiating_dof"), C)
    for name in ("added_mass", "radiation_damping", "added_mass_infinite_frequency"):
        v = ds[name].values.copy()
        v[..., 4, 2] *= 0.8
        ds[name] = ds[name].copy(data=v)
    out = fit(ds)
    rep = load_report(out)["speeds"][0]
    assert int(out.attrs["radiation_model_converged"]) == 1 and rep["symmetric"] is False
    assert rep["reciprocity_response_error"] > 5 * TARGET          # a symmetric model cannot do it
    assert np.nanmax(response.response_error(out)["response_error"].values) <= TARGET
    model = radiation_state_space(out, 0)
    Bd = np.abs(np.diagonal(out.radiation_damping.values[0], axis1=1, axis2=2)).max(axis=0)
    scale = np.where(Bd > 0, 1 / np.sqrt(np.where(Bd > 0, Bd, 1)), 0.0)
    assert passivity.hermitian_test(*model, scale=scale)["passive"]
    K = frequency_response(*model, omega)
    k35 = kernel(K35_FD, omega)
    peak = np.abs(k35).max()
    assert np.abs(K[:, 4, 2] - 0.8 * k35).max() <= 0.1 * peak
    assert np.abs(K[:, 2, 4] - k35).max() <= 0.1 * peak


def test_rigid_body_mass_inferred_from_the_long_wave_surge_excitation():
    """A dataset without inertia (the WAMIT sphere: .frc alternative 1, no .out) is judged with a
    freely floating body's displaced mass from Taylor's long-wave limit
    F1 = (rho V + A11) w^2 cos(beta) / tanh(k h).
    References: the tanker's own rho V (its particulars, 9.462e7 kg) with its inertia withheld, and
    the sphere's geometry (radius from C33 = rho g pi r^2, half submerged: rho 2/3 pi r^3), the WEC-Sim
    cylinder's own mass in 3 m of water (the shallow-water acceleration w^2 / tanh(k h))."""
    from hydro2vessel.fitting.prepare import inferred_rigid_body_mass

    tanker = fixture_dataset("mss-tanker-wamit")
    M, note = inferred_rigid_body_mass(tanker.drop_vars("inertia_matrix"))
    rho_v = float(tanker.rho.values) * float(np.max(tanker.displacement_volume.values))
    assert abs(M[0, 0] / rho_v - 1) < 0.005 and M[1, 1] == M[2, 2] == M[0, 0] and np.all(M[3:, 3:] == 0)
    sphere = fixture_dataset("wecsim-sphere-drift-wamit")
    rho, g = float(sphere.rho.values), float(sphere.g.values)
    r = np.sqrt(float(sphere.hydrostatic_stiffness.values[2, 2]) / (rho * g * np.pi))
    M, note = inferred_rigid_body_mass(sphere)
    assert abs(M[0, 0] / (rho * 2 / 3 * np.pi * r ** 3) - 1) < 0.01, (M[0, 0], r)
    assert "inferred" in note
    cylinder = fixture_dataset("wecsim-cylinder-wamit")              # 3 m water: k h = 0.02 .. 0.07
    M, note = inferred_rigid_body_mass(cylinder.drop_vars("inertia_matrix"))
    assert abs(M[2, 2] / float(cylinder.inertia_matrix.values[2, 2]) - 1) < 0.005
    # negative controls: waves not long enough to agree (capytaine's 8.9 m cylinder from 0.1 rad/s), two bodies
    M, note = inferred_rigid_body_mass(fixture_dataset("capytaine-cylinder-wamit"))
    assert M is None and "does not give one displaced mass" in note
    assert inferred_rigid_body_mass(fixture_dataset("wecsim-rm3-wamit").drop_vars("inertia_matrix"))[0] is None


def test_a_kramers_kronig_inconsistent_lowest_point_leaves_the_band():
    """Nemoh's WEC-Sim cylinder (3 m water): at 0.04 rad/s A11 and A55 sit 8 % and 12 % of their range
    below what their damping implies (A - KK[B] is A_inf at every frequency of consistent data;
    WAMIT's run of the same body is flat there), confirmed in two diagonal entries: the point leaves
    the band and is listed. Negative controls: WAMIT's cylinder keeps its lowest point, and the same
    cylinder with that defect put in by hand (A11, A55 lowered by 10 % of their range at the lowest
    frequency) loses it; one entry alone is not confirmed; a lowest point already removed (the
    supply's lonely 0.105 rad/s) is not judged again (its next point is not an end point of the grid)."""
    from hydro2vessel.fitting.engine import _kk_inconsistent_lowest
    from hydro2vessel.fitting.prepare import dof_scale, length_scale, speed_data

    def lowest(ds, entries=()):
        data = speed_data(ds, 0)
        for i in entries:
            data.A[0, i, i] -= 0.1 * np.ptp(data.A[:, i, i])
        keep = np.ones(data.A.shape, bool)
        dofs = [str(x) for x in ds.influenced_dof.values]
        unit = dof_scale(ds, length_scale(ds)[0])
        return _kk_inconsistent_lowest(data, (data.omega.min(), data.omega.max()), keep, dofs, unit)

    nemoh = lowest(fixture_dataset("wecsim-cylinder-nemoh"))
    assert nemoh is not None and nemoh["record"]["omega"] == pytest.approx(0.04) and nemoh["index"] == 0
    assert "Surge" in nemoh["record"]["reason"] and "Pitch" in nemoh["record"]["reason"]
    wamit = fixture_dataset("wecsim-cylinder-wamit")
    assert lowest(wamit) is None and lowest(wamit, (0,)) is None
    assert lowest(wamit, (0, 4)) is not None
    fitted = fitted_dataset("wecsim-cylinder-nemoh")
    assert load_report(fitted)["speeds"][0]["band"][0] == pytest.approx(0.08)
    from hydro2vessel.fitting.engine import _kk_inconsistent_lowest as judge

    supply = fixture_dataset("mss-supply-veres")
    data = speed_data(supply, 0)
    keep = np.ones(data.A.shape, bool)
    keep[0] = False                                        # the lonely end point, removed by 3.4 step 6
    assert judge(data, (data.omega.min(), data.omega.max()), keep, [str(x) for x in supply.influenced_dof.values],
                 dof_scale(supply, length_scale(supply)[0])) is None


def test_the_fit_s_data_are_copies_of_the_dataset():
    """prepare.speed_data hands out copies: a caller that edits them (the fit's cleaning, a test)
    leaves the dataset as it was."""
    from hydro2vessel.fitting.prepare import speed_data

    ds = fixture_dataset("capytaine-cylinder")
    before = ds.added_mass.values.copy()
    data = speed_data(ds, 0)
    data.A[...] = 0.0
    data.B[...] = 0.0
    np.testing.assert_array_equal(ds.added_mass.values, before)
