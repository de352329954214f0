"""The WAMIT importer against MSS's own conversion of the same tanker (issue 2, item 1).

MSS's ``tanker.mat`` (``wamit2vessel``) is an independent reference: A, B, A(0), A(inf), MRB at CO
(MSS stores infinity at the placeholder omega = 10 rad/s and zero at omega = 0), C from the 5-digit
``.out``, RAOs as amplitude/phase over 36 headings x 10 speed slots, drift cells surge/sway/yaw.
Where MSS is wrong (formats/wamit.md P1, §12; conventions.md §9.5) a test shows both values and
the physical argument.
"""

from __future__ import annotations

import numpy as np
import pytest

from hydro2vessel.physics import rao_agreement, solve_motion_rao
from hydro2vessel.transforms import wavenumber

DOFS = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]


def _relative_to_largest(ours, theirs):
    return np.max(np.abs(ours - theirs)) / np.max(np.abs(theirs))


def _mss_complex(mss, kind, dof):
    """MSS RAO cell (omega, heading, speed slot 1) as complex numbers."""
    return mss[kind]["amp"][dof][:, :, 0] * np.exp(1j * mss[kind]["phase"][dof][:, :, 0])


def test_grids_match_mss_layout(tanker, tanker_mss):
    freqs = tanker_mss["freqs"]
    assert freqs[0] == 0 and freqs[-1] == 10  # MSS's placeholders for omega = 0 and infinity
    np.testing.assert_allclose(tanker.omega.values, freqs[1:-1], rtol=1e-12)
    np.testing.assert_allclose(tanker.omega.values, tanker_mss["motionRAO"]["w"], rtol=1e-12)
    np.testing.assert_allclose(tanker.wave_direction.values, tanker_mss["headings"], atol=1e-12)
    assert tanker.sizes["wave_direction"] == 36
    assert "omega" not in tanker["added_mass_infinite_frequency"].dims  # never a placeholder frequency


@pytest.mark.parametrize("ours, slot", [
    ("added_mass", slice(1, -1)), ("radiation_damping", slice(1, -1)),
    ("added_mass_zero_frequency", 0), ("added_mass_infinite_frequency", -1)])
def test_radiation_matrices_agree_with_mss(tanker, tanker_mss, ours, slot):
    name = "A" if ours != "radiation_damping" else "B"
    theirs = tanker_mss[name][:, :, slot]
    values = tanker[ours].values[0]
    if values.ndim == 3:
        values = values.transpose(1, 2, 0)
    assert _relative_to_largest(values, theirs) < 1e-6


def test_mss_damping_slots_at_zero_and_infinity_are_zero(tanker_mss):
    assert np.all(tanker_mss["B"][:, :, 0] == 0) and np.all(tanker_mss["B"][:, :, -1] == 0)


def test_rigid_body_mass_agrees_with_mss(tanker, tanker_mss):
    assert _relative_to_largest(tanker.inertia_matrix.values, tanker_mss["MRB"]) < 1e-6


def test_restoring_agrees_with_mss_to_out_precision(tanker, tanker_mss):
    # MSS reads C from the 5-digit .out listing; the .hst has 7 digits. MSS keeps C46, the
    # equilibrium residue hydro2vessel zeroes at import and records: put the recorded value back
    import json

    step = [s for s in json.loads(tanker.attrs["completion_steps"]) if s["step"] == "equilibrium_residues"][0]
    C = tanker.hydrostatic_stiffness.values.copy()
    labels = list(tanker.influenced_dof.values)
    for key, entry in step["zeroed"].items():
        i, j = (labels.index(part) for part in key.split("-"))
        assert C[i, j] == 0.0
        C[i, j] = entry["value"]
    assert list(step["zeroed"]) == ["Roll-Yaw"]
    C_mss = tanker_mss["C"][:, :, 0]
    assert _relative_to_largest(C, C_mss) < 1e-4
    # ... and the difference is print precision, not a convention: relative error per entry <= 5e-5
    mask = np.abs(C_mss) > 1e-6 * np.abs(C_mss).max()
    rel = np.abs(C[mask] / C_mss[mask] - 1)
    assert rel.max() < 6e-5


@pytest.mark.parametrize("kind, var", [("forceRAO", "excitation_force"), ("motionRAO", "motion_rao")])
@pytest.mark.parametrize("dof", range(6))
def test_raos_agree_with_mss_on_all_headings(tanker, tanker_mss, kind, var, dof):
    """MSS mirrors the RAOs correctly in this file: all 36 headings agree.

    MSS stores amplitude and phase (phases not wrapped): compare complex values. Significant =
    amplitude above 1e-3 of the DOF's peak; the files print 7 digits.
    """
    ours = tanker[var].values[0][:, :, dof]
    theirs = _mss_complex(tanker_mss, kind, dof)
    significant = np.abs(theirs) > 1e-3 * np.abs(theirs).max()
    amplitude = np.abs(np.abs(ours[significant]) / np.abs(theirs[significant]) - 1)
    phase = np.abs(np.angle(ours[significant] / theirs[significant]))
    assert amplitude.max() < 1e-5
    assert phase.max() < 1e-5


@pytest.mark.parametrize("cell, dof", [(0, "Surge"), (1, "Sway"), (2, "Yaw")])
def test_drift_agrees_with_mss_on_0_to_180(tanker, tanker_mss, cell, dof):
    ours = tanker.mean_drift_force.sel(influenced_dof=dof).values[0][:, :19]
    theirs = tanker_mss["driftfrc"]["amp"][cell][:, :19, 0]
    assert _relative_to_largest(ours, theirs) < 1e-5


def test_mss_mirrors_drift_from_the_wrong_heading(tanker, tanker_mss):
    """MSS deviation (conventions.md §9.5 item 1): drift at 220 deg is copied from 40 deg.

    For a port/starboard-symmetric hull, reflection in the centre plane maps 220 deg to 140 deg
    (2 pi - beta), so D(220) = s D(140) with s = (+, -, -) for surge, sway, yaw. The 40 deg waves
    travel in a different direction altogether (they are the mirror image of 320 deg).
    """
    beta = np.round(np.degrees(tanker.wave_direction.values)).astype(int)
    k220, k140, k40 = (int(np.nonzero(beta == b)[0][0]) for b in (220, 140, 40))
    D = tanker.mean_drift_force.values[0]
    mss = [tanker_mss["driftfrc"]["amp"][c][:, :, 0] for c in range(3)]
    # ours follows the reflection rule exactly ...
    np.testing.assert_allclose(D[:, k220, 0], D[:, k140, 0], rtol=0, atol=0)
    np.testing.assert_allclose(D[:, k220, 1], -D[:, k140, 1], rtol=0, atol=0)
    np.testing.assert_allclose(D[:, k220, 5], -D[:, k140, 5], rtol=0, atol=0)
    # ... MSS copies 40 deg (surge +, yaw -), which differs from the correct values
    np.testing.assert_allclose(mss[0][:, k220], D[:, k40, 0], rtol=1e-5, atol=1e-6 * np.abs(D[:, :, 0]).max())
    np.testing.assert_allclose(mss[2][:, k220], -D[:, k40, 5], rtol=1e-5, atol=1e-6 * np.abs(D[:, :, 5]).max())
    assert _relative_to_largest(mss[0][:, k220], D[:, k220, 0]) > 0.1


def test_mss_uses_five_digit_restoring_from_the_out_file(tanker, tanker_mss):
    """MSS deviation: C33 from the .out (10222 x rho g) instead of the .hst (1.022150E+04)."""
    rho_g = 1025.0 * 9.80665
    assert np.isclose(tanker_mss["C"][2, 2, 0], 10222.0 * rho_g, rtol=1e-12)
    assert np.isclose(tanker.hydrostatic_stiffness.values[2, 2], 1.022150e4 * rho_g, rtol=1e-12)


def test_inertia_inconsistency_is_reported_not_corrected(tanker):
    """conventions.md §7: the .frc mass matrix has M(3,5) = -m x_g but M(2,6) = 0 although
    x_g = 3.93 m. hydro2vessel keeps the matrix (MSS copies it too) and says so."""
    M = tanker.inertia_matrix.values
    m, xg = M[0, 0], float(tanker.center_of_gravity.values[0])
    assert np.isclose(M[2, 4], -m * xg, rtol=1e-6) and M[1, 5] == 0
    assert "M(2,6) = 0" in tanker.attrs["history"]
    import hydro2vessel as h2v
    assert any(f.code == "inertia_cg" for f in h2v.validate(tanker))


def test_sparse_pairs_are_zero_by_symmetry_not_missing(tanker):
    A = tanker.added_mass.values[0]
    assert np.all(A[:, 0, 1] == 0) and not np.isnan(A).any()  # surge-sway never written: zero
    assert tanker.attrs["hull_symmetry"] == "xz"


def test_rao_equation_closes_with_external_damping(tanker):
    """conventions.md §5.2: the .4 RAOs solve the equation of motion with the .frc external
    damping, up to 1.5 rad/s: median below 0.5 % per DOF, worst a few percent (surge); with
    -i omega the solve misses by tens of percent."""
    band = dict(omega=slice(0, 1.5))
    ours = solve_motion_rao(tanker).sel(band)
    agreement = rao_agreement(tanker.motion_rao.sel(band), ours, significance=0.1)
    assert set(agreement) == set(DOFS)
    for dof, (median, worst) in agreement.items():
        assert median < 5e-3, (dof, median)
        assert worst < 0.06, (dof, worst)
    flipped = tanker.copy()
    flipped["radiation_damping"] = -tanker.radiation_damping
    flipped["external_damping"] = -tanker.external_damping
    wrong = rao_agreement(tanker.motion_rao.sel(band), solve_motion_rao(flipped).sel(band), 0.1)
    assert max(w for _, w in wrong.values()) > 0.2


def test_long_wave_limits(tanker):
    """conventions.md §5.3 at the lowest frequency (0.038 rad/s), canonical frame.

    Checked in head, following and beam seas: in oblique seas the free (unrestrained) yaw
    response of the tanker couples into sway at CO, which the simple limits ignore."""
    w = float(tanker.omega[0])
    k = float(wavenumber(w, np.inf, float(tanker.g)))
    xi = tanker.motion_rao.isel(forward_speed=0, omega=0)
    for beta_deg in (0, 90, 180, 270):
        sel = xi.sel(wave_direction=np.radians(beta_deg), method="nearest")
        b = np.radians(beta_deg)
        np.testing.assert_allclose(complex(sel.sel(radiating_dof="Heave")), -1.0, atol=0.02)
        if abs(np.sin(b)) > 0.5:
            np.testing.assert_allclose(complex(sel.sel(radiating_dof="Sway")), -1j * np.sin(b), atol=0.03)
            np.testing.assert_allclose(complex(sel.sel(radiating_dof="Roll")), 1j * k * np.sin(b),
                                       rtol=0.05)
        if abs(np.cos(b)) > 0.5:
            np.testing.assert_allclose(complex(sel.sel(radiating_dof="Pitch")), -1j * k * np.cos(b),
                                       rtol=0.05)
    # heave force -> -C33 (the hydrostatic part dominates in heave at this frequency)
    F3 = complex(tanker.excitation_force.isel(forward_speed=0, omega=0).sel(
        wave_direction=np.pi, influenced_dof="Heave"))
    C33 = float(tanker.hydrostatic_stiffness.sel(influenced_dof="Heave", radiating_dof="Heave"))
    np.testing.assert_allclose(F3, -C33, rtol=0.02)


def test_provenance_and_conventions_are_recorded(tanker):
    import json

    attrs = tanker.attrs
    files = json.loads(attrs["source_files"])
    assert {f["path"] for f in files} >= {"tanker.1", "tanker.3", "tanker.4", "tanker.9", "tanker.out"}
    assert all(len(f["sha256"]) == 64 for f in files)
    assert attrs["source_code"] == "WAMIT" and attrs["source_version"] == "6.314"
    assert attrs["time_convention"] == "x(t) = Re{X exp(+i omega t)}"
    assert attrs["reference_point_name"] == "CO"
    assert attrs["Lpp"] == 246.0 and float(tanker.draught) == 10.0
    assert attrs["added_mass_infinite_frequency_source"] == "computed"
    for name, var in tanker.data_vars.items():
        assert "units" in var.attrs and "long_name" in var.attrs, name
