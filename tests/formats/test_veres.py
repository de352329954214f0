"""The veres format package: the ShipX VERES reader (the supply vessel against MSS's supply.mat,
VERES's own RAOs, physics; synthetic runs with several speeds) and the ShipX SEAWAY export
(.swy) against VERES's own files of the same run.

References: sample_data/mss-supply-shipx (VERES 4.02.3 files) and MSS's conversion of the same run
mss-reference/supply.mat (veres2vessel). Where MSS is wrong (formats/veres.md §9 D1-D8) a named
test shows both values and the physical argument. The SEAWAY motions are VERES-convention RAOs with
a systematically different pitch and roll (formats/seaway.md); R1 + R2 is the .re2 surge added
resistance."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.io

import hydro2vessel as h2v
from hydro2vessel import physics, transforms
from hydro2vessel.errors import FormatError, ParseError
from hydro2vessel.formats.veres import reader as veres
from hydro2vessel.formats.veres import seaway

from conftest import ROOT, sample
from fuzzing import check_outcome, mutants

# ---------------------------------------------------------------------------------------------
# VERES
# ---------------------------------------------------------------------------------------------
SUPPLY = sample("mss-supply-shipx")
DOFS = ("Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw")
T6 = np.array([-1.0, 1, -1, -1, 1, -1])   # VERES -> canonical axis signs


@pytest.fixture(scope="module")
def supply():
    """Default import: canonical, at CO, headings mirrored to 0..350 deg."""
    return h2v.read(SUPPLY)


@pytest.fixture(scope="module")
def supply_soding():
    return h2v.read(SUPPLY, surge_estimate="soding")


@pytest.fixture(scope="module")
def mss():
    return scipy.io.loadmat(sample("mss-supply-shipx", "mss-reference", "supply.mat"),
                            mat_dtype=True, simplify_cells=True)["vessel"]


@pytest.fixture(scope="module")
def raw():
    """The VERES files parsed, in VERES axes (the independent side of several checks)."""
    return {k: veres.parse_file(SUPPLY / f"input.{k}") for k in ("re1", "re2", "re7", "re8")}


def at_veres_point(ds):
    """Our dataset moved back from CO to the VERES motion reference point (XMTN, 0, ZMTN)."""
    return transforms.move_reference_point(ds, ds["source_reference_point"].isel(forward_speed=0).values)


def mss_complex(mss, key, dof):
    block = mss[key]
    return block["amp"][dof][:, :, 0] * np.exp(1j * block["phase"][dof][:, :, 0])   # (omega, heading)


def relative_to_largest(ours, theirs, mask=None):
    ours, theirs = np.asarray(ours), np.asarray(theirs)
    mask = np.isfinite(ours) if mask is None else mask
    return np.abs(ours - theirs)[mask].max() / np.abs(theirs).max()


# ---------------------------------------------------------------------------------------------
# 1. against MSS supply.mat
# ---------------------------------------------------------------------------------------------
def test_grids_and_headings_match_mss(supply, mss):
    assert np.allclose(supply.omega.values, mss["freqs"], rtol=0, atol=1e-12)
    assert np.allclose(supply.wave_direction.values, mss["headings"], atol=1e-9)   # 0:10:350 deg, canonical
    assert supply.forward_speed.values.tolist() == [0.0]


def test_matrices_at_co_match_mss_where_mss_is_right(supply, mss):
    """A, B, C, MRB about CO to 1e-6 of each matrix's largest entry. Excluded: the strip-theory
    surge terms, which MSS fills by alpha-scaling (D5) and we leave NaN by default."""
    assert relative_to_largest(supply.inertia_matrix.values, mss["MRB"]) < 1e-6
    assert relative_to_largest(supply.hydrostatic_stiffness.values, mss["C"][:, :, 0]) < 1e-6
    for name, key in (("added_mass", "A"), ("radiation_damping", "B")):
        ours = supply[name].isel(forward_speed=0).values            # (omega, i, j)
        theirs = np.moveaxis(mss[key], 2, 0)
        surge = np.zeros((6, 6), bool)
        for i, j in veres.SURGE_PAIRS:
            surge[i, j] = True
        assert np.isnan(ours[:, surge]).all()
        assert np.isfinite(ours[:, ~surge]).all()
        assert relative_to_largest(ours[:, ~surge], theirs[:, ~surge]) < 1e-6, name
    # the MSS C is frequency independent, as ours
    assert np.all(mss["C"] == mss["C"][:, :, :1])


def test_soding_surge_estimate_reproduces_mss(supply_soding, mss):
    """D5: MSS invents A11 = alpha A22, B11 = alpha B22; with --surge-estimate soding we give the same
    numbers, flagged as a model assumption with alpha and the formula recorded."""
    A = supply_soding.added_mass.isel(forward_speed=0).values
    B = supply_soding.radiation_damping.isel(forward_speed=0).values
    assert np.allclose(A[:, 0, 0], mss["A"][0, 0, :], rtol=1e-6)
    assert np.allclose(B[:, 0, 0], mss["B"][0, 0, :], rtol=1e-6)
    for i, j in ((0, 2), (0, 4), (2, 0), (4, 0)):
        assert np.all(A[:, i, j] == 0) and np.all(mss["A"][i, j, :] == 0)
    assert relative_to_largest(A, np.moveaxis(mss["A"], 2, 0)) < 1e-6
    step = [s for s in json.loads(supply_soding.attrs["completion_steps"]) if s["step"] == "surge_added_mass_damping"]
    assert len(step) == 1 and step[0]["model_assumption"] is True
    rho, lpp = 1025.0, 82.800003
    volume = 6362208.5 / rho
    assert step[0]["A11_zero_frequency_kg"] == pytest.approx(2.7 * rho * volume ** (5 / 3) / lpp**2, rel=1e-6)
    assert step[0]["alpha"][0] == pytest.approx(0.3004, abs=1e-4)          # veres.md §8 item 8
    assert "2.7 rho V^(5/3)" in step[0]["formula"]
    assert supply_soding.attrs["added_mass_surge_source"].startswith("estimated:soding")
    assert "surge added mass/damping estimated" in supply_soding.attrs["history"]


def test_raos_match_mss_at_the_veres_point(supply, mss):
    """D2 accounted for: MSS leaves the RAOs at (XMTN, 0, ZMTN). Our CO RAOs moved back there agree
    at all 36 headings (MSS's RAO mirroring is right): amplitudes 1e-6 relative, phases 1e-4 rad,
    wherever the amplitude is at least 1e-3 of the DOF's peak."""
    back = at_veres_point(supply)
    for var, key in (("excitation_force", "forceRAO"), ("motion_rao", "motionRAO")):
        ours = back[var].isel(forward_speed=0).values          # (omega, heading, dof)
        for k in range(6):
            theirs = mss_complex(mss, key, k)
            amp = np.abs(ours[..., k])
            significant = amp >= 1e-3 * amp.max()
            assert np.all(np.abs(np.abs(theirs) - amp)[significant] <= 1e-6 * amp[significant]), (var, k)
            assert np.all(np.abs(np.angle(theirs / ours[..., k]))[significant] <= 1e-4), (var, k)


def test_mean_drift_matches_mss_on_0_to_180(supply, mss):
    back = at_veres_point(supply)
    D = back.mean_drift_force.isel(forward_speed=0).values
    half = np.degrees(back.wave_direction.values) <= 180 + 1e-6
    for c, dof in enumerate((0, 1, 5)):     # driftfrc.amp{1,2,3} = surge, sway, yaw
        theirs = mss["driftfrc"]["amp"][c][:, :, 0]
        assert relative_to_largest(D[:, half, dof], theirs[:, half]) < 1e-6, DOFS[dof]
    # surge and sway agree on the mirrored half too (MSS mirrors them right)
    for c, dof in enumerate((0, 1)):
        assert relative_to_largest(D[:, ~half, dof], mss["driftfrc"]["amp"][c][:, ~half, 0]) < 1e-6
    assert np.isnan(D[..., 2:5]).all()          # VERES gives surge, sway, yaw only


# ---------------------------------------------------------------------------------------------
# the MSS deviations, each with both values and the physical argument
# ---------------------------------------------------------------------------------------------
def test_mss_deviation_D1_additional_blocks_dropped(supply, mss):
    """MSS drops A_add, B_add, C_add. They are an anti-roll device's data: A_add44 = 4.42e9 kg m2 at
    0.105 rad/s (15 times M44) and VERES's own RAOs need them: without them our solved roll misses
    the .re1 roll by far, with them it closes."""
    A_add = supply.added_mass_additional.isel(forward_speed=0).values
    B_add = supply.radiation_damping_additional.isel(forward_speed=0).values
    assert A_add[0, 3, 3] == pytest.approx(4.4201472e9, rel=1e-7)
    assert np.abs(B_add[:, 3, 3]).max() == pytest.approx(1e8, rel=0.5)
    others = np.ones((6, 6), bool)
    others[3, 3] = False
    assert np.all(A_add[:, others] == 0) and np.all(B_add[:, others] == 0)
    # MSS's A44 is the bare A44: the additional block is simply absent from supply.mat
    assert mss["A"][3, 3, 0] == pytest.approx(supply.added_mass.isel(forward_speed=0).values[0, 3, 3], rel=1e-6)
    assert not any("add" in key.lower() for key in mss)
    with_add = physics.rao_agreement(supply.motion_rao, physics.solve_motion_rao(supply))
    without = physics.rao_agreement(supply.motion_rao, physics.solve_motion_rao(supply, include_additional=False))
    print("roll median/max error with additional blocks", with_add["Roll"], "without (as MSS)", without["Roll"])
    assert with_add["Roll"][1] < 0.02
    assert without["Roll"][0] > 0.45


def test_mss_deviation_D2_reference_point(supply, mss):
    """MSS moved M_RB, A, B, C to CO (MRB(2,6) = -m 5.386) but left the RAOs at (XMTN, 0, ZMTN). The
    frequency-domain equation of motion then does not close on MSS's data; on ours (everything at CO)
    it does."""
    m = supply.mass.item()
    assert mss["MRB"][1, 5] == pytest.approx(-m * 5.3859196, rel=1e-6)
    assert supply.inertia_matrix.values[1, 5] == pytest.approx(mss["MRB"][1, 5], rel=1e-6)
    # both RAO sets at CO differ: heave gains -theta_pitch * d_x, and the phase reference moved
    ours = supply.motion_rao.isel(forward_speed=0).values[..., 2]
    theirs = mss_complex(mss, "motionRAO", 2)
    assert np.abs(ours - theirs).max() > 0.1 * np.abs(theirs).max()
    # closure of Z xi = F with the matrices at CO
    w = supply.omega.values[:, None, None, None]
    Z_mss = (np.moveaxis(mss["C"], 2, 0) - w[..., 0] ** 2 * (mss["MRB"] + np.moveaxis(mss["A"], 2, 0))
             + 1j * w[..., 0] * np.moveaxis(mss["B"], 2, 0))[:, None]
    Aadd = supply.added_mass_additional.isel(forward_speed=0).values[:, None]
    Badd = supply.radiation_damping_additional.isel(forward_speed=0).values[:, None]
    Bext = supply.external_damping.isel(forward_speed=0).values
    Z_mss = Z_mss - w**2 * Aadd + 1j * w * (Badd + Bext)      # give MSS the blocks it dropped (D1)
    xi_mss = np.stack([mss_complex(mss, "motionRAO", k) for k in range(6)], axis=-1)
    F_mss = np.stack([mss_complex(mss, "forceRAO", k) for k in range(6)], axis=-1)
    residual_mss = np.einsum("wbij,wbj->wbi", Z_mss, xi_mss) - F_mss
    heave_pitch = [2, 4]
    worst_mss = np.abs(residual_mss[..., heave_pitch]).max(axis=(0, 1)) / np.abs(F_mss[..., heave_pitch]).max(axis=(0, 1))
    xi = physics.solve_motion_rao(supply)
    ours_err = physics.rao_agreement(supply.motion_rao, xi)
    print("MSS data: worst |Z xi - F| / max|F| heave, pitch", worst_mss, "; ours: solved-vs-stored", ours_err)
    assert np.all(worst_mss > 0.05)
    assert ours_err["Heave"][1] < 1e-4 and ours_err["Pitch"][1] < 1e-4


def test_mss_deviation_D3_mirrored_yaw_drift_sign(supply, mss):
    """Reflection in the centre plane turns the yaw moment (an axial vector's z component) into its
    negative: N(360 - beta) = -N(beta). MSS copies it; ours changes sign (sway too, surge not)."""
    beta = np.round(np.degrees(supply.wave_direction.values), 6)
    i40, i320 = int(np.nonzero(beta == 40)[0][0]), int(np.nonzero(beta == 320)[0][0])
    back = at_veres_point(supply)     # MSS's drift is at the VERES point
    ours = back.mean_drift_force.isel(forward_speed=0).values
    theirs_yaw = mss["driftfrc"]["amp"][2][:, :, 0]
    significant = np.abs(ours[:, i40, 5]) > 1e-3 * np.abs(ours[:, :, 5]).max()
    assert significant.sum() > 10
    print("yaw drift at 40 / 320 deg (first significant frequency): ours",
          ours[significant, i40, 5][0], ours[significant, i320, 5][0], "MSS",
          theirs_yaw[significant, i40][0], theirs_yaw[significant, i320][0])
    assert np.allclose(theirs_yaw[:, i320], theirs_yaw[:, i40])                   # MSS: copied
    assert np.allclose(ours[:, i320, 5], -ours[:, i40, 5], rtol=1e-12, atol=0)     # ours: negated
    assert np.allclose(ours[:, i320, 1], -ours[:, i40, 1], rtol=1e-12, atol=0)     # sway negated
    assert np.allclose(ours[:, i320, 0], ours[:, i40, 0], rtol=1e-12, atol=0)      # surge kept
    assert np.allclose(ours[:, i40, 5], theirs_yaw[:, i40], rtol=1e-6, atol=0)


def test_mss_deviation_D4_roll_damping_from_one_heading(supply, mss):
    """MSS's roll.Bv44 is VISCDL + VISCDNL of the last block it read (VERES 180 deg = canonical 0,
    following seas). VISCDNL is linearised at the roll amplitude of each heading, so it is largest in
    beam seas (3.3 times MSS's value); MSS's single value under-damps beam-sea roll and misses
    VERES's RAO there by several per cent."""
    beta = np.round(np.degrees(supply.wave_direction.values), 6)
    following, beam = int(np.nonzero(beta == 0)[0][0]), int(np.nonzero(beta == 90)[0][0])
    Bext = supply.external_damping.isel(forward_speed=0).values[..., 3, 3]     # (omega, heading)
    assert np.allclose(mss["roll"]["Bv44"], Bext[:, following], rtol=1e-6)
    assert np.allclose(mss["roll"]["veres"][0], supply.roll_damping_linear.isel(forward_speed=0).values[:, following], rtol=1e-7)
    print("B44 viscous at the roll peak: beam sea", Bext[:, beam].max(), "MSS (following sea)", mss["roll"]["Bv44"].max())
    assert Bext[:, beam].max() > 3 * mss["roll"]["Bv44"].max()
    one_heading = supply.copy()
    one_heading["external_damping"] = supply.external_damping.copy(
        data=np.broadcast_to(supply.external_damping.values[:, :, [following]], supply.external_damping.shape).copy())
    ours = physics.rao_agreement(supply.motion_rao.isel(wave_direction=[beam]),
                                 physics.solve_motion_rao(supply).isel(wave_direction=[beam]))
    mss_like = physics.rao_agreement(supply.motion_rao.isel(wave_direction=[beam]),
                                     physics.solve_motion_rao(one_heading).isel(wave_direction=[beam]))
    print("beam-sea roll error: per-heading damping", ours["Roll"], "MSS's single heading", mss_like["Roll"])
    assert ours["Roll"][1] < 0.002 and mss_like["Roll"][1] > 0.04   # 0.08 % against 5.8 % here


def test_mss_deviation_D6_radii_of_gyration_about_cg(supply, mss):
    """MSS's k44 = sqrt(MRB44/m) about CO (6.845 m); the radius of gyration is about the CG: the
    .hyd's r44 = 6.72 m, which the inertia matrix moved to the CG reproduces."""
    assert mss["main"]["k44"] == pytest.approx(np.sqrt(mss["MRB"][3, 3] / mss["main"]["m"]), rel=1e-9)
    assert supply.radii_of_gyration.values.tolist() == [6.72, 20.7, 20.7]
    with pytest.warns(transforms.ConventionWarning, match="mixed missing"):   # A55 at CG needs A11, A15
        at_cg = transforms.move_reference_point(supply, "cg")
    radii = np.sqrt(np.diag(at_cg.inertia_matrix.values)[3:] / supply.mass.item())
    print("k44 MSS (about CO)", mss["main"]["k44"], "ours (about CG)", radii[0])
    assert radii == pytest.approx([6.72, 20.7, 20.7], abs=2e-4)
    assert abs(mss["main"]["k44"] - radii[0]) > 0.1


# ---------------------------------------------------------------------------------------------
# 2. the dataset's own coefficients reproduce VERES's RAOs
# ---------------------------------------------------------------------------------------------
def test_motion_rao_from_own_coefficients_reproduces_re1(supply):
    xi = physics.solve_motion_rao(supply)
    agreement = physics.rao_agreement(supply.motion_rao, xi)
    for dof in ("Heave", "Pitch", "Roll"):
        assert agreement[dof][1] < 0.02, (dof, agreement[dof])
    without = physics.rao_agreement(supply.motion_rao, physics.solve_motion_rao(supply, include_additional=False))
    assert without["Roll"][0] >= 0.45
    # the time convention: with exp(-i omega t) the solve fails in every DOF with restoring
    lag = physics.solve_motion_rao(supply, extra_damping=-2 * supply.radiation_damping.fillna(0) - 2 * supply.external_damping
                                   - 2 * supply.radiation_damping_additional)
    wrong = physics.rao_agreement(supply.motion_rao, lag)
    assert wrong["Roll"][0] > 0.1


def test_roll_damping_line_and_linearisation_amplitude(supply, raw):
    """VISCDNL = (8/(3 pi)) omega zeta_a |phi| VISCDN with zeta_a = 5.000 m (veres.md §2)."""
    za = supply.roll_damping_wave_amplitude.values
    assert za.shape == (1,) and za[0] == pytest.approx(5.0, abs=1e-3)
    spread = json.loads(supply.attrs["roll_damping_wave_amplitude_spread"])[0]
    assert 4.99 < spread["min_m"] <= spread["max_m"] < 5.01
    # the three columns per heading; VISCDL, VISCDN heading independent, VISCDNL not
    lin = supply.roll_damping_linear.isel(forward_speed=0).values
    quad = supply.roll_damping_quadratic.isel(forward_speed=0).values
    eq = supply.roll_damping_equivalent_linear.isel(forward_speed=0).values
    assert np.all(lin == lin[:, :1]) and np.all(quad == quad[:, :1])
    assert not np.all(eq == eq[:, :1])
    assert lin[0, 0] == pytest.approx(0.83058977e5) and quad[0, 0] == pytest.approx(0.22006764e8)
    Bext = supply.external_damping.isel(forward_speed=0).values
    assert np.allclose(Bext[..., 3, 3], lin + eq)
    Bext[..., 3, 3] = 0
    assert np.all(Bext == 0)


def test_strip_theory_gaps_are_nan_with_sources(supply):
    A = supply.added_mass.values
    assert np.isnan(A[..., 0, 0]).all() and np.isnan(A[..., 0, 2]).all() and np.isnan(A[..., 4, 0]).all()
    assert "not computed" in supply.attrs["added_mass_source"]
    assert np.isnan(supply.added_mass_infinite_frequency.values).all()
    assert supply.attrs["added_mass_infinite_frequency_source"] == "missing"
    assert supply.attrs["added_mass_zero_frequency_source"] == "missing"
    assert supply.added_mass.dims == ("forward_speed", "omega", "influenced_dof", "radiating_dof")  # U = 0: collapsed
    assert np.isnan(supply.mean_drift_force.sel(influenced_dof=["Heave", "Roll", "Pitch"]).values).all()
    assert not [f for f in h2v.validate(supply) if f.level == "error"]


def test_long_wave_limits(supply):
    """conventions §5.3 at the lowest frequency 0.105 rad/s (kL = 0.093, hence the tolerances)."""
    w = supply.omega.values[0]
    k = w**2 / supply.g.item()
    b = supply.wave_direction.values
    X = supply.motion_rao.isel(forward_speed=0, omega=0).values
    assert np.abs(X[:, 2] + 1).max() < 1e-3                                       # heave -> -1
    assert np.abs(X[:, 0] + 1j * np.cos(b)).max() < 0.01                          # surge -> -i cos b
    assert np.abs(X[:, 1] + 1j * np.sin(b)).max() < 0.01                          # sway -> -i sin b
    assert np.abs(X[:, 4] + 1j * k * np.cos(b)).max() < 0.04 * k                  # pitch -> -i k cos b
    # roll: the bare hull follows the wave slope; VERES's anti-roll device (A_add44 = 15 M44) makes
    # the effective roll stiffness C44 - w^2 (M + A + A_add)44 smaller, quasi-statically
    bare = physics.solve_motion_rao(supply, include_additional=False).isel(forward_speed=0, omega=0).values
    assert np.abs(bare[:, 3] - 1j * k * np.sin(b)).max() < 0.03 * k
    C, M = supply.hydrostatic_stiffness.values, supply.inertia_matrix.values
    A = np.nan_to_num(supply.added_mass.isel(forward_speed=0, omega=0).values)
    A_add = supply.added_mass_additional.isel(forward_speed=0, omega=0).values
    quasi_static = 1j * k * np.sin(b) * C[3, 3] / (C[3, 3] - w**2 * (M + A + A_add)[3, 3])
    assert np.abs(X[:, 3] - quasi_static).max() < 0.03 * np.abs(quasi_static).max()
    # forces: F = [C - w^2 (M + A)] xi_w, including the O(k) inertial part (measured: heave 1.1 %,
    # pitch 1.4 %, roll 2.1 % at 30 deg; the O((kL)^2) remainder)
    F = supply.excitation_force.isel(forward_speed=0, omega=0).values
    for kb, beta in enumerate(b):
        xw = np.array([-1j * np.cos(beta), -1j * np.sin(beta), -1, 1j * k * np.sin(beta), -1j * k * np.cos(beta), 0])
        expected = (C - w**2 * (M + A)) @ xw
        assert abs(F[kb, 2] - expected[2]) < 0.015 * abs(expected[2])
        assert abs(F[kb, 4] - expected[4]) < 0.02 * abs(expected[4])
        if abs(np.sin(beta)) > 0.5:
            assert abs(F[kb, 3] - expected[3]) < 0.03 * abs(expected[3])


# ---------------------------------------------------------------------------------------------
# completion steps: viscous damping from a particulars file
# ---------------------------------------------------------------------------------------------
def test_viscous_damping_and_surge_estimate_from_particulars(tmp_path, supply):
    path = tmp_path / "particulars.toml"
    path.write_text('[surge_estimate]\nmethod = "soding"\n[viscous_damping]\nsurge_time_constant = 50.0\n'
                    "yaw_time_constant = 80.0\nroll_damping_ratio = 0.08\n")
    ds = h2v.read(SUPPLY, particulars=path)
    Bv = ds.viscous_damping.isel(forward_speed=0).values
    m, rho, lpp = supply.mass.item(), 1025.0, 82.800003
    a11_zero = 2.7 * rho * (m / rho) ** (5 / 3) / lpp**2          # = A11(omega_1) by Soding's construction
    assert Bv[0, 0] == pytest.approx((m + a11_zero) / 50.0, rel=1e-6)
    I66 = supply.inertia_matrix.values[5, 5] + supply.added_mass.isel(forward_speed=0, omega=0).values[5, 5]
    assert Bv[5, 5] == pytest.approx(I66 / 80.0, rel=1e-9)
    # roll: the added damping is 0.08 of critical at the roll natural frequency of the whole
    # roll model (rigid body + added mass + the anti-roll device's additional mass)
    w = supply.omega.values
    inertia = (supply.inertia_matrix.values[3, 3] + supply.added_mass.isel(forward_speed=0).values[:, 3, 3]
               + supply.added_mass_additional.isel(forward_speed=0).values[:, 3, 3])
    C44 = supply.hydrostatic_stiffness.values[3, 3]
    fine = np.linspace(w[0], w[-1], 200001)
    residual = fine**2 * np.interp(fine, w, inertia) - C44
    wn = fine[np.nonzero(np.diff(np.sign(residual)))[0][0]]
    assert Bv[3, 3] / (2 * np.sqrt(C44 * np.interp(wn, w, inertia))) == pytest.approx(0.08, rel=1e-4)
    off = Bv.copy()
    for k in (0, 3, 5):
        off[k, k] = 0
    assert np.all(off == 0)
    steps = json.loads(ds.attrs["completion_steps"])
    assert [s["step"] for s in steps] == ["surge_added_mass_damping", "mirror_headings", "viscous_damping"]
    assert steps[2]["dofs"]["Roll"]["natural_frequency_rad_s"][0] == pytest.approx(wn, abs=1e-4)
    assert "viscous damping B_v added" in ds.attrs["history"]
    # the RAO solve now includes B_v: roll at resonance is lower than VERES's
    xi = physics.solve_motion_rao(ds)
    assert np.abs(xi.sel(radiating_dof="Roll")).max() < np.abs(ds.motion_rao.sel(radiating_dof="Roll")).max()


@pytest.mark.parametrize("text, message", [
    ("[viscous_damping]\nroll_damping_ratio = 2.0\n", "damping ratio"),
    ("[viscous_damping]\nsurge_time = 5.0\n", "no key"),
    ("[surge_estimate]\nmethod = \"guess\"\n", "method must be one of"),
])
def test_particulars_schema_errors(tmp_path, text, message):
    path = tmp_path / "p.toml"
    path.write_text(text)
    with pytest.raises(h2v.errors.Hydro2VesselError, match=message):
        h2v.read(SUPPLY, particulars=path)


# ---------------------------------------------------------------------------------------------
# heading mirroring on VERES data (transforms.mirror_headings)
# ---------------------------------------------------------------------------------------------
def test_mirroring_on_veres_data(supply):
    """Slot 360 - b is filled from b with s = (+,-,+,-,+,-) for forces, motions and drift; heading
    order 190 <- 170, ..., 350 <- 10; physical signs: waves travelling to starboard (90 deg) push the
    ship to starboard (sway drift > 0 in short waves), waves travelling to port (270) to port."""
    s = transforms.PARITY
    beta = np.round(np.degrees(supply.wave_direction.values), 6)
    assert beta.tolist() == list(range(0, 360, 10))
    for src in range(10, 180, 10):
        i, j = int(np.nonzero(beta == src)[0][0]), int(np.nonzero(beta == 360 - src)[0][0])
        for name in ("excitation_force", "motion_rao", "mean_drift_force"):
            a = supply[name].isel(forward_speed=0, wave_direction=i).values
            b = supply[name].isel(forward_speed=0, wave_direction=j).values
            assert np.array_equal(b, a * s, equal_nan=True), (name, src)
    D = supply.mean_drift_force.isel(forward_speed=0)
    short = supply.omega.values > 1.5
    assert np.all(D.sel(influenced_dof="Sway").values[short, beta == 90] > 0)
    assert np.all(D.sel(influenced_dof="Sway").values[short, beta == 270] < 0)
    # head seas (180 deg canonical) resist: surge drift < 0 in short waves
    assert np.all(D.sel(influenced_dof="Surge").values[short, beta == 180] < 0)
    assert "mirror_headings" in supply.attrs["completion_steps"]


# ---------------------------------------------------------------------------------------------
# 4. forward speed: a synthetic three-speed run built from the supply files
# ---------------------------------------------------------------------------------------------
def _fmt(values) -> str:
    return "".join(f"{v:16.8E}" for v in np.ravel(values))


def _speed_line(vel, xmtn, zmtn) -> str:
    sinkage, trim = 0.01 * vel, 0.02 * vel             # m, deg: distinct per speed block
    return f"{vel:15.7E}{sinkage:15.7E}{trim:15.7E}{xmtn:11.6f}{zmtn:15.6f}"


def write_synthetic_run(folder: Path, speeds) -> None:
    """Write .re1 .re8 .re7 .re2 with several speed blocks in VERES's layout (veres.md §1-4).

    ``speeds``: list of (VEL, XMTN, ZMTN, factor). Block k holds the supply values times ``factor``
    and, for VEL > 0, the .re7 matrices also times (1 + 0.01 * heading index): heading-dependent
    coefficients as VERES writes them with forward speed. The values are thus declared to be about
    (XMTN_k, 0, ZMTN_k) of their block.
    """
    lines = {k: (SUPPLY / f"input.{k}").read_text().splitlines() for k in ("re1", "re8", "re7", "re2")}
    recs = {k: veres.parse_file(SUPPLY / f"input.{k}") for k in ("re1", "re8", "re7", "re2")}
    nv = len(speeds)
    nh, nf = recs["re1"].headings_deg.size, recs["re1"].omega.size
    for kind in ("re1", "re8"):
        out = lines[kind][:9] + [f"{nv:6d}{nh:6d}{nf:6d}{6:6d}"]
        for vel, xm, zm, f in speeds:
            out.append(_speed_line(vel, xm, zm))
            for h in range(nh):
                out.append(f"{recs[kind].headings_deg[h]:11.2f}")
                for w in range(nf):
                    out.append(f"{recs[kind].omega[w]:12.7f}")
                    for d in range(6):
                        x = recs[kind].values[0, h, w, d] * f
                        out.append(f"{d + 1:3d}{x.real:16.8E}{x.imag:16.8E}")
        (folder / f"synth.{kind}").write_text("\r\n".join(out) + "\r\n")
    coef = recs["re7"]
    out = lines["re7"][:10] + [f"{nv:6d}{nh:6d}{nf:6d}{6:6d}"] + [_fmt(row) for row in coef.mass]
    for vel, xm, zm, f in speeds:
        out.append(_speed_line(vel, xm, zm))
        for h in range(nh):
            out.append(f"{coef.headings_deg[h]:11.2f}")
            g = f * (1 + 0.01 * h) if vel > 0 else f
            for w in range(nf):
                out.append(f"{coef.omega[w]:12.7f}")
                for name in ("A", "A_add", "B", "B_add", "C", "C_add"):
                    out += [_fmt(row) for row in coef.blocks[name][0, h, w] * g]
                out.append(_fmt(coef.roll[0, h, w] * f))
    (folder / "synth.re7").write_text("\r\n".join(out) + "\r\n")
    drift = recs["re2"]
    out = lines["re2"][:8] + [f"{nv:6d}{nh:6d}{nf:6d}"]
    for vel, _xm, _zm, f in speeds:
        for h in range(nh):
            out.append(f"{vel:11.5f}{drift.headings_deg[h]:11.2f}")
            for w in range(nf):
                out.append(f"{drift.omega[w]:9.4f}" + "".join(f"{x:15.6E}" for x in drift.values[0, h, w] * f))
    (folder / "synth.re2").write_text("\r\n".join(out) + "\r\n")


def test_forward_speed_round_trip(tmp_path, raw):
    speeds = [(5.0, 10.0, 6.0, 2.0), (0.0, 5.38592, 6.0, 1.0), (2.5, -3.0, 7.5, 3.0)]  # not in speed order
    write_synthetic_run(tmp_path, speeds)
    # the 2.5 m/s block's point is 1.5 m lower: moving it mixes the unknown surge terms into A55 (said)
    with pytest.warns(transforms.ConventionWarning, match="mixed missing"):
        source = veres.read(tmp_path / "synth.re1")      # canonical, at the first block's point
    assert source.forward_speed.values.tolist() == [0.0, 2.5, 5.0]
    assert np.allclose(source.sinkage.values, [0.0, 0.025, 0.05])
    assert np.allclose(source.trim.values, np.radians([0.0, 0.05, 0.1]))
    T = 6.0
    first = np.array([-10.0, 0.0, T - 6.0])
    assert np.allclose(source.reference_point.values, first)
    expected_points = {0.0: (5.38592, 6.0), 2.5: (-3.0, 7.5), 5.0: (10.0, 6.0)}
    factor = {0.0: 1.0, 2.5: 3.0, 5.0: 2.0}
    assert np.allclose(source.source_reference_point.values,
                       [[-expected_points[u][0], 0, T - expected_points[u][1]] for u in (0.0, 2.5, 5.0)])
    beta_v = raw["re1"].headings_deg                 # VERES headings: canonical = 180 - beta_V
    for k, u in enumerate(source.forward_speed.values):
        slot = source.isel(forward_speed=[k])
        xm, zm = expected_points[u]
        here = transforms.move_reference_point(slot, [-xm, 0.0, T - zm])    # back to the block's own point
        for var, kind in (("motion_rao", "re1"), ("excitation_force", "re8")):
            ours = here[var].isel(forward_speed=0).values                   # (omega, canonical heading, dof)
            for h, bv in enumerate(beta_v):
                c = int(np.argmin(np.abs(np.degrees(here.wave_direction.values) - (180 - bv) % 360)))
                theirs = raw[kind].values[0, h] * factor[u] * T6
                assert np.allclose(ours[:, c], theirs, rtol=1e-6, atol=1e-7 * np.abs(theirs).max()), (u, var, bv)
        # drift: surge and sway only (the yaw moment moves with the point; file values: 6 digits)
        D = here.mean_drift_force.isel(forward_speed=0).values
        scale = 1025.0 * 9.8100004 * 19.200001**2 / 82.800003
        c0 = int(np.argmin(np.abs(np.degrees(here.wave_direction.values) - 180)))
        assert np.allclose(D[:, c0, 0], -raw["re2"].values[0, 0, :, 0] * scale * factor[u], rtol=1e-5)
        # the .re7 matrices: heading-dependent for U > 0, identical headings at U = 0
        A = here.added_mass.isel(forward_speed=0).values                      # (omega, heading, i, j)
        for h, bv in enumerate(beta_v):
            c = int(np.argmin(np.abs(np.degrees(here.wave_direction.values) - (180 - bv) % 360)))
            g = factor[u] * (1 + 0.01 * h) if u > 0 else factor[u]
            theirs = raw["re7"].blocks["A"][0, h] * g * np.outer(T6, T6)
            mask = np.isfinite(A[:, c])
            assert np.allclose(A[:, c][mask], theirs[mask], rtol=1e-6, atol=1e-6 * np.abs(theirs).max()), (u, bv)
    assert source.added_mass.dims == ("forward_speed", "omega", "wave_direction", "influenced_dof", "radiating_dof")
    # a hand check of the move to CO, independent of transforms, for the 2.5 m/s block (point
    # p = (XMTN, ZMTN) = (-3, 7.5) VERES = (+3, 0, -1.5) canonical): d = CO - p = (-3, 0, 1.5),
    # translations gain theta x d, so heave_CO = heave_p - pitch_p d_x, and the phase reference
    # moves by d_x: factor exp(+i k d_x cos beta)
    with pytest.warns(transforms.ConventionWarning, match="mixed missing"):
        ds = h2v.read(tmp_path)
    k2 = int(np.nonzero(ds.forward_speed.values == 2.5)[0][0])
    omega, beta = ds.omega.values, ds.wave_direction.values
    wn = omega**2 / 9.8100004
    heave_co = ds.motion_rao.isel(forward_speed=k2).values[:, :, 2]
    d_x = -3.0
    for h, bv in enumerate(beta_v):
        c = int(np.argmin(np.abs(np.degrees(beta) - (180 - bv) % 360)))
        heave_p = -raw["re1"].values[0, h, :, 2] * 3.0       # canonical heave = -VERES heave; factor 3
        pitch_p = raw["re1"].values[0, h, :, 4] * 3.0        # pitch keeps its sign
        expected = (heave_p - pitch_p * d_x) * np.exp(1j * wn * d_x * np.cos(beta[c]))
        assert np.allclose(heave_co[:, c], expected, rtol=1e-6, atol=1e-9), bv
    # mirrored heading-dependent matrices: A(360 - b) = P A(b) P (= A(b) for this symmetric hull)
    A = ds.added_mass.isel(forward_speed=k2).values
    ss = np.outer(transforms.PARITY, transforms.PARITY)       # P A P elementwise (NaN-safe)
    degrees = np.round(np.degrees(beta), 6)
    for src in (10, 60, 150):
        i, j = int(np.nonzero(degrees == src)[0][0]), int(np.nonzero(degrees == 360 - src)[0][0])
        assert np.array_equal(A[:, j], A[:, i] * ss, equal_nan=True)
        assert not np.allclose(A[:, i], A[:, 0], equal_nan=True)        # they do depend on heading
    # the encounter frequency is a coordinate for U > 0: omega_e = omega - k U cos(beta)
    we = ds.encounter_omega.isel(forward_speed=k2).values
    assert np.allclose(we, omega[:, None] - wn[:, None] * 2.5 * np.cos(beta)[None, :])
    assert not [f for f in h2v.validate(ds) if f.level == "error"]


# ---------------------------------------------------------------------------------------------
# files, subsets, versions, errors
# ---------------------------------------------------------------------------------------------
def test_any_subset_and_identification_by_title(tmp_path, supply):
    shutil.copy(SUPPLY / "input.re8", tmp_path / "forces.txt")       # extension says nothing
    shutil.copy(SUPPLY / "input.re7", tmp_path / "forces.dat")
    ds = h2v.read(tmp_path / "forces.txt")
    assert "excitation_force" in ds and "added_mass" in ds and "motion_rao" not in ds
    assert np.allclose(ds.excitation_force.values, supply.excitation_force.values, rtol=1e-12)
    only = h2v.read([SUPPLY / "input.re1"])
    assert set(only.data_vars) >= {"motion_rao"} and "added_mass" not in only
    assert np.allclose(only.motion_rao.values, supply.motion_rao.values, rtol=1e-12)
    drift = h2v.read([SUPPLY / "input.re2", SUPPLY / "input.hyd"])     # no speed line: LCG from the .hyd
    assert np.allclose(np.nan_to_num(drift.mean_drift_force.values), np.nan_to_num(supply.mean_drift_force.values),
                       rtol=2e-3, atol=0)
    with pytest.raises(FormatError, match="motion_reference"):
        veres.read([SUPPLY / "input.re2"])
    by_file = h2v.read(SUPPLY / "input.hyd")                         # any one file names the run
    assert set(by_file.data_vars) == set(supply.data_vars)


def test_re7_version_1_and_re8_parts(tmp_path):
    """A version-1 .re7 (no additional blocks, no '-1 2' line) and the 9-number .re8 variant,
    written from the fixture's numbers."""
    coef = veres.parse_file(SUPPLY / "input.re7")
    lines = (SUPPLY / "input.re7").read_text().splitlines()
    out = [lines[0].replace(" (Version 2)", "")] + lines[1:9] + lines[10:17] + [lines[17]]
    for h in range(coef.headings_deg.size):
        out.append(f"{coef.headings_deg[h]:11.2f}")
        for w in range(coef.omega.size):
            out.append(f"{coef.omega[w]:12.7f}")
            for name in ("A", "B", "C"):
                out += [_fmt(row) for row in coef.blocks[name][0, h, w]]
            out.append(_fmt(coef.roll[0, h, w]))
    (tmp_path / "v1.re7").write_text("\n".join(out) + "\n")
    v1 = veres.parse_file(tmp_path / "v1.re7")
    assert v1.header.re7_version == 1 and set(v1.blocks) == {"A", "B", "C"}
    assert np.allclose(v1.blocks["B"], coef.blocks["B"], rtol=1e-7)
    ds = veres.read([tmp_path / "v1.re7"])
    assert "added_mass_additional" not in ds and "added_mass" in ds
    re8 = veres.parse_file(SUPPLY / "input.re8")
    text = (SUPPLY / "input.re8").read_text().splitlines()
    body = [line + line[3:] + line[3:] + line[3:] if len(line.split()) == 3 and line.startswith("  ") and
            line.split()[0] in "123456" and k > 12 else line for k, line in enumerate(text)]
    (tmp_path / "parts.re8").write_text("\n".join(body) + "\n")
    parts = veres.parse_file(tmp_path / "parts.re8")
    assert set(parts.parts) == {"Froude_Krylov_force", "diffraction_force", "diffraction_force_without_speed_terms"}
    assert np.array_equal(parts.parts["diffraction_force"], re8.values)
    ds = veres.read([tmp_path / "parts.re8"])
    assert {"Froude_Krylov_force", "diffraction_force", "diffraction_force_without_speed_terms"} <= set(ds.data_vars)


def test_clear_errors(tmp_path):
    bad = tmp_path / "bad.re1"
    text = (SUPPLY / "input.re1").read_text().splitlines()
    text[20] = "  1 -0.41546528E-02"
    bad.write_text("\n".join(text) + "\n")
    with pytest.raises(ParseError, match=r"bad\.re1:21: expected 3 numbers \(a DOF line IDOF Re Im\)"):
        veres.read([bad])
    text = (SUPPLY / "input.re1").read_text().splitlines()
    bad.write_text("\n".join(text[:-7]) + "\n")
    with pytest.raises(ParseError, match=r"bad\.re1:4812: expected 1 numbers .*end of file"):
        veres.read([bad])
    (tmp_path / "two").mkdir()
    shutil.copy(SUPPLY / "input.re1", tmp_path / "two" / "a.re1")
    shutil.copy(SUPPLY / "input.re1", tmp_path / "two" / "b.re1")
    with pytest.raises(FormatError, match="several runs"):
        veres.read(tmp_path / "two")
    with pytest.raises(FormatError, match="not a"):
        veres.read([sample("mss-tanker-wamit", "tanker.1")])


# ---------------------------------------------------------------------------------------------
# 5. fuzzing: 200+ mutants of every VERES file
# ---------------------------------------------------------------------------------------------
FUZZ_FILES = {"re1": (), "re8": (), "re7": (), "re2": ("hyd",), "re9": ("re1",), "hyd": ("re1",)}
FUZZ_COUNT = {"re7": 60}   # the .re7 read is the slow one (2 s of 10 per 100 mutants); the harness fuzzes it too


@pytest.mark.parametrize("kind", list(FUZZ_FILES))
def test_fuzzing(tmp_path, kind):
    """Each mutant of one file, read with the unchanged companions it needs, ends in a valid dataset
    or a FILE:LINE ParseError (or a FormatError naming the file)."""
    for other in FUZZ_FILES[kind]:
        shutil.copy(SUPPLY / f"input.{other}", tmp_path / f"input.{other}")
    target = tmp_path / f"input.{kind}"
    files = [target] + [tmp_path / f"input.{other}" for other in FUZZ_FILES[kind]]
    text = (SUPPLY / f"input.{kind}").read_text()
    outcomes = {"dataset": 0, "error": 0}
    count = FUZZ_COUNT.get(kind, 200)
    for n, (description, mutated) in enumerate(mutants(text, seed=3 + len(kind), count=count)):
        target.write_text(mutated)
        outcomes[check_outcome(lambda: veres.read(files), f"{kind} mutant {n}: {description}", target.name)] += 1
    assert outcomes["error"] > count // 10 and sum(outcomes.values()) == count


# ---------------------------------------------------------------------------------------------
# 6. the command line never asks
# ---------------------------------------------------------------------------------------------
def test_convert_and_info_with_stdin_closed(tmp_path):
    out = tmp_path / "supply.nc"
    env = {"PYTHONPATH": str(ROOT), "HYDRO2VESSEL_PROGRESS": "0", "PATH": "/usr/bin:/bin"}
    run = subprocess.run([sys.executable, "-m", "hydro2vessel", "convert", str(SUPPLY), "-o", str(out),
                          "--surge-estimate", "soding", "--damping-ratios", "-,0.05,-", "--time-constants",
                          "100,100,100"], stdin=subprocess.DEVNULL, capture_output=True, text=True, env=env,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    ds = h2v.load(out)
    steps = [s["step"] for s in json.loads(ds.attrs["completion_steps"])]
    assert steps == ["surge_added_mass_damping", "mirror_headings", "viscous_damping"]
    assert ds.viscous_damping.sel(influenced_dof="Roll", radiating_dof="Roll").item() > 0
    info = subprocess.run([sys.executable, "-m", "hydro2vessel", "info", str(out)], stdin=subprocess.DEVNULL,
                          capture_output=True, text=True, env=env, timeout=60)
    assert info.returncode == 0 and "ShipX VERES" in info.stdout and "added_mass_additional" in info.stdout
    assert "completion steps: surge_added_mass_damping, mirror_headings, viscous_damping" in info.stdout
    raw_info = subprocess.run([sys.executable, "-m", "hydro2vessel", "info", str(SUPPLY / "input.re1")],
                              stdin=subprocess.DEVNULL, capture_output=True, text=True, env=env, timeout=60)
    assert raw_info.returncode == 0 and "motion_rao" in raw_info.stdout and "added_mass " in raw_info.stdout
    bad = subprocess.run([sys.executable, "-m", "hydro2vessel", "convert", str(SUPPLY), "-o", str(out),
                          "--damping-ratios", "0.1,0.2"], stdin=subprocess.DEVNULL, capture_output=True,
                         text=True, env=env, timeout=60)
    assert bad.returncode == 2 and "HEAVE,ROLL,PITCH" in bad.stderr

# ---------------------------------------------------------------------------------------------
# SEAWAY (.swy)
# ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def swy():
    with pytest.warns(seaway.SeawayWarning, match="pitch and roll deviate"):
        return seaway.read(SUPPLY / "input.swy")


@pytest.fixture(scope="module")
def ves():
    return veres.read(SUPPLY)


def test_detected_and_converted(swy):
    assert h2v.formats.detect_format(SUPPLY / "input.swy") == "seaway"
    assert h2v.formats.detect_format(SUPPLY) == "veres"             # the exact files win in a folder
    assert swy.attrs["source_code"].startswith("ShipX (SEAWAY")
    assert swy.motion_rao.shape == (1, 36, 19, 6)
    assert np.allclose(swy.reference_point.values, [-5.3859196, 0, 0])   # (LCG, waterline) assumed
    assert swy.center_of_gravity.values == pytest.approx([-5.3859196, 0, -1.3], abs=1e-6)  # VCG = T + ZG
    assert swy.attrs["swy_block_coefficient"] == pytest.approx(0.65073055)
    assert swy.radii_of_gyration.values.tolist() == [6.72, 20.7, 20.7]     # from input.hyd
    assert not [f for f in h2v.validate(swy) if f.level == "error"]


def test_motions_agree_with_re1(swy, ves):
    """seaway.md §2, relative to each DOF's largest value: surge, sway, yaw within 0.5 %; heave
    within 0.55 % (measured 0.54 %, which seaway.md rounds to 0.5 %); roll, pitch within 4 %."""
    limits = {"Surge": 0.005, "Sway": 0.005, "Heave": 0.0055, "Yaw": 0.005, "Roll": 0.04, "Pitch": 0.04}
    for dof, limit in limits.items():
        a = swy.motion_rao.sel(radiating_dof=dof).values
        b = ves.motion_rao.sel(radiating_dof=dof).values
        worst = np.abs(a - b).max() / np.abs(b).max()
        assert worst < limit, (dof, worst)
    # pitch: systematic, ~1.5 % typical (head-sea long-wave pitch 1.3 % larger)
    pitch = np.abs(swy.motion_rao.sel(radiating_dof="Pitch").values) / np.abs(ves.motion_rao.sel(radiating_dof="Pitch").values)
    head = int(np.argmin(np.abs(swy.wave_direction.values - np.pi)))
    assert pitch[0, 0, head] == pytest.approx(1.013, abs=0.002)


def test_pitch_row_of_the_export_uses_the_lever_arm_zg(swy, ves):
    """The exact relation of seaway.md §2 in canonical axes at the reference point: rows surge, sway,
    heave, yaw of Z X_swy equal F; the pitch row equals F5 + z_G F1 (z_G = -1.3 m, the CG above the
    reference point): the export writes the pitch equation about G."""
    Z = physics.impedance(ves).isel(forward_speed=0).values                # (omega, heading, i, j)
    X = swy.motion_rao.isel(forward_speed=0).values
    F = ves.excitation_force.isel(forward_speed=0).values
    ZX = np.einsum("wbij,wbj->wbi", Z, X)
    z_g = float(ves.center_of_gravity.values[2] - ves.reference_point.values[2])
    assert z_g == pytest.approx(-1.3, abs=1e-6)
    for i in (0, 1, 2, 5):
        assert np.abs(ZX[..., i] - F[..., i]).max() < 2e-6 * np.abs(F[..., i]).max()
    pitch = F[..., 4] + z_g * F[..., 0]
    assert np.abs(ZX[..., 4] - pitch).max() < 2e-6 * np.abs(F[..., 4]).max()
    assert np.abs(ZX[..., 4] - F[..., 4]).max() > 1e-2 * np.abs(F[..., 4]).max()   # without it: no closure


def test_added_resistance_agrees_with_re2(swy, ves):
    """seaway.md §3: R1 + R2 = the .re2 surge F1' (same scaling) to 1.6 % of max |F1'|, median 1e-4;
    exact in beam seas, where R1 = 0."""
    ours = swy.mean_drift_force.sel(influenced_dof="Surge").values
    theirs = ves.mean_drift_force.sel(influenced_dof="Surge").values
    scale = np.abs(theirs).max()
    assert np.abs(ours - theirs).max() < 0.016 * scale
    assert np.median(np.abs(ours - theirs)) < 2e-4 * scale
    beam = int(np.argmin(np.abs(swy.wave_direction.values - np.pi / 2)))
    r1 = swy.mean_drift_force_seaway_r1.sel(influenced_dof="Surge").values[:, :, beam]
    assert np.abs(r1).max() < 1e-7 * scale      # raw |R1| <= 1.9e-7 against max |F1'| = 8.6
    assert np.allclose(ours[:, :, beam], theirs[:, :, beam], rtol=2e-5, atol=1e-6 * scale)
    total = swy.mean_drift_force_seaway_r1 + swy.mean_drift_force_seaway_r2
    assert np.allclose(total.sel(influenced_dof="Surge").values, ours)
    assert np.isnan(swy.mean_drift_force.sel(influenced_dof=["Sway", "Heave", "Roll", "Pitch", "Yaw"]).values).all()


def test_options_and_mirroring(swy):
    with pytest.warns(seaway.SeawayWarning):
        moved = seaway.read([SUPPLY / "input.swy"], motion_reference=(0.0, 6.0))   # alone: no .hyd
    assert np.allclose(moved.reference_point.values, [0, 0, 0])
    assert np.isnan(moved.radii_of_gyration.values).all()
    with pytest.warns(seaway.SeawayWarning):
        full = h2v.read(SUPPLY / "input.swy")          # at CO, mirrored
    assert full.sizes["wave_direction"] == 36
    assert "mirror_headings" in full.attrs["completion_steps"]


def test_seaway_fuzzing(tmp_path):
    target = tmp_path / "input.swy"
    shutil.copy(SUPPLY / "input.hyd", tmp_path / "input.hyd")
    text = (SUPPLY / "input.swy").read_text()
    outcomes = {"dataset": 0, "error": 0}
    with pytest.warns(seaway.SeawayWarning):
        for n, (description, mutated) in enumerate(mutants(text, seed=11, count=220)):
            target.write_text(mutated)
            outcome = check_outcome(lambda: seaway.read([target, tmp_path / "input.hyd"]),
                                    f"swy mutant {n}: {description}", target.name)
            outcomes[outcome] += 1
    assert outcomes["error"] > 20 and sum(outcomes.values()) == 220
