"""Frame, reference-point and heading transforms against analytic identities."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

import hydro2vessel as h2v
from hydro2vessel import transforms as T
from hydro2vessel.errors import ConventionError
from hydro2vessel.physics import solve_motion_rao

from conftest import sample


def test_H_matrix_gives_the_velocity_of_another_point():
    rng = np.random.default_rng(1)
    nu, d = rng.normal(size=6), rng.normal(size=3)
    expected = np.concatenate([nu[:3] + np.cross(nu[3:], d), nu[3:]])
    np.testing.assert_allclose(T.H_matrix(d) @ nu, expected, rtol=1e-14)
    np.testing.assert_allclose(T.H_matrix(d) @ T.H_matrix(-d), np.eye(6), atol=1e-15)


def test_wavenumber_solves_the_dispersion_relation():
    omega = np.linspace(0.05, 20, 400)
    for depth in (0.5, 3.0, 50.0):
        k = T.wavenumber(omega, depth, 9.81)
        np.testing.assert_allclose(9.81 * k * np.tanh(k * depth), omega**2, rtol=1e-12)
    np.testing.assert_allclose(T.wavenumber(omega, np.inf, 9.81), omega**2 / 9.81)


def test_heading_maps_of_the_source_frames():
    beta = np.radians([0.0, 30.0, 90.0, 180.0, 270.0])
    np.testing.assert_allclose(T.heading_to_canonical(beta, T.WAMIT.R), T.wrap_heading(-beta))
    np.testing.assert_allclose(T.heading_to_canonical(beta, T.VERES.R), T.wrap_heading(np.pi - beta), atol=1e-12)


def _fossen_mass(m, r_g, I_g):
    """M_RB about CO from mass, CG and inertia about CG (Fossen, Handbook eq. 3.44)."""
    S = T.skew(r_g)
    M = np.zeros((6, 6))
    M[:3, :3] = m * np.eye(3)
    M[:3, 3:] = -m * S
    M[3:, :3] = m * S
    M[3:, 3:] = I_g - m * S @ S
    return M


def test_moving_mass_to_cg_gives_the_parallel_axis_theorem(tanker):
    m, r_g = 1.0e8, np.array([3.93, 0.5, -2.5])
    I_g = np.diag([2.7e10, 3.8e11, 4.1e11])
    ds = tanker.copy()
    ds["inertia_matrix"] = (("influenced_dof", "radiating_dof"), _fossen_mass(m, r_g, I_g))
    ds["inertia_matrix"].attrs = tanker.inertia_matrix.attrs
    ds["center_of_gravity"] = tanker.center_of_gravity.copy(data=r_g)
    at_cg = T.move_reference_point(ds, "cg")
    expected = np.zeros((6, 6))
    expected[:3, :3], expected[3:, 3:] = m * np.eye(3), I_g
    np.testing.assert_allclose(at_cg.inertia_matrix.values, expected, atol=1e-6 * np.abs(I_g).max())
    assert at_cg.attrs["reference_point_name"] == "CG"
    back = T.move_reference_point(at_cg, "co")
    for name in ("inertia_matrix", "added_mass", "radiation_damping", "hydrostatic_stiffness",
                 "excitation_force", "motion_rao", "mean_drift_force"):
        scale = np.nanmax(np.abs(ds[name].values))
        np.testing.assert_allclose(back[name].values, ds[name].values, rtol=0, atol=1e-10 * scale)


@pytest.mark.parametrize("point", [[3.93, 0.0, -2.5], [60.0, 8.0, 1.0]])
def test_moved_dataset_is_the_same_physics(tanker, point):
    """The RAO solved from the moved coefficients equals the moved RAO: matrices, forces,
    motions and the phase reference move consistently (conventions.md §8.2, §8.3)."""
    moved = T.move_reference_point(tanker, point)
    band = dict(omega=slice(0.2, 1.2))
    xi_moved = solve_motion_rao(moved).sel(band)
    d = np.asarray(point)
    k = T.wavenumber(tanker.omega.values, np.inf, float(tanker.g))
    beta = tanker.wave_direction.values
    phase = np.exp(1j * k[:, None] * (d[0] * np.cos(beta)[None] + d[1] * np.sin(beta)[None]))
    xi = solve_motion_rao(tanker).values[0]
    expected = np.einsum("ij,wbj->wbi", T.H_matrix(d), xi) * phase[..., None]
    expected = xr.DataArray(expected[None], dims=("forward_speed", "omega",
                            "wave_direction", "radiating_dof"), coords={"omega": tanker.omega}).sel(band)
    scale = np.abs(expected.values).max(axis=(0, 1, 2))
    np.testing.assert_allclose(xi_moved.values / scale, expected.values / scale, atol=1e-9)
    # and the stored (WAMIT) RAO moved by the same rule
    stored = np.einsum("ij,wbj->wbi", T.H_matrix(d), tanker.motion_rao.values[0]) * phase[..., None]
    np.testing.assert_allclose(moved.motion_rao.values[0], stored, rtol=0, atol=1e-12 * np.abs(stored).max())


def test_phase_reference_moves_with_the_point(tanker):
    """Long waves: the hull heaves with the wave at whichever point the phase refers to, so the
    heave RAO is -1 at the new reference point too (it would be -exp(-ik x cos beta) if the
    phase stayed at CO)."""
    moved = T.move_reference_point(tanker, [100.0, 0.0, 0.0])
    heave = moved.motion_rao.isel(forward_speed=0, omega=0).sel(radiating_dof="Heave")
    np.testing.assert_allclose(heave.sel(wave_direction=np.pi).item(), -1.0, atol=0.02)
    np.testing.assert_allclose(heave.sel(wave_direction=0.0).item(), -1.0, atol=0.02)
    stay = T.move_reference_point(tanker, [100.0, 0.0, 0.0], move_phase_reference=False)
    k = float(tanker.omega[0]) ** 2 / float(tanker.g)
    np.testing.assert_allclose(stay.motion_rao.isel(forward_speed=0, omega=0).sel(
        radiating_dof="Heave", wave_direction=0.0).item(), -np.exp(-1j * k * 100.0), atol=0.02)


def test_mirrored_headings_of_an_axisymmetric_body_follow_the_rotation():
    """For an axisymmetric body every heading is the 0-deg heading rotated: surge force
    F1(beta) = F1(0) cos beta, sway F2(beta) = F1(0) sin beta, heave unchanged (canonical axes).
    The capytaine cylinder computed 0, 45, ... 180 deg in its mesh axes (canonical 0, 315, 270,
    225, 180); 45, 90 and 135 come from mirroring and must satisfy the same identity."""
    ds = h2v.read(sample("capytaine-cylinder", "cylinder.1"), rho=1025.0, g=9.81, source_code="capytaine")
    X = ds.excitation_force.isel(forward_speed=0)
    F0 = X.sel(wave_direction=0.0)
    for deg in (45, 90, 135, 225, 270, 315):
        b = np.radians(deg)
        Xb = X.sel(wave_direction=b, method="nearest")
        scale = np.abs(F0.sel(influenced_dof="Surge")).max().item()
        np.testing.assert_allclose(Xb.sel(influenced_dof="Surge"), F0.sel(influenced_dof="Surge") * np.cos(b),
                                   atol=1e-4 * scale)
        np.testing.assert_allclose(Xb.sel(influenced_dof="Sway"), F0.sel(influenced_dof="Surge") * np.sin(b),
                                   atol=1e-4 * scale)
        np.testing.assert_allclose(Xb.sel(influenced_dof="Heave"), F0.sel(influenced_dof="Heave"),
                                   atol=1e-4 * np.abs(F0.sel(influenced_dof="Heave")).max().item())


def test_mirroring_refuses_an_asymmetric_hull(tanker):
    half = tanker.isel(wave_direction=np.nonzero(tanker.wave_direction.values <= np.pi + 1e-9)[0]).copy()
    half.attrs["hull_symmetry"] = "none"
    A = half.added_mass.values.copy()
    A[..., 0, 1] = A[..., 1, 0] = 0.2 * A[..., 1, 1]  # strong surge-sway coupling
    half["added_mass"] = half.added_mass.copy(data=A)
    with pytest.raises(ConventionError, match="not known to be port/starboard symmetric"):
        T.mirror_headings(half)


def test_mirroring_is_recorded(tanker):
    assert tanker.attrs["mirrored_headings"].startswith("true: 10, 20")
    assert "mirrored 17 heading(s)" in tanker.attrs["history"]


def test_moves_refuse_unregistered_dof_variables(tanker):
    ds = tanker.copy()
    ds["mystery"] = tanker.inertia_matrix * 2
    with pytest.raises(ConventionError, match="not registered"):
        T.move_reference_point(ds, [1.0, 0.0, 0.0])


def test_equilibrium_residues_of_the_restoring_are_zeroed_and_recorded():
    """The MSS tanker's .hst C46 = -3.77e6 N m/rad is m g (x_g - x_b) of a 4 mm CG-CB offset (the
    .frc CG against the panel CB): zeroed at import, recorded with the offset it implies, which
    matches the CG and CB of the dataset; the matrix is then symmetric. Negative control: a body
    1 % of Lpp out of balance keeps its terms and is warned about; moorings are never touched."""
    import json
    import warnings

    from hydro2vessel import completion
    from conftest import fixture_dataset

    tanker = fixture_dataset("mss-tanker-wamit")
    C = tanker.hydrostatic_stiffness.values
    assert np.abs(C - C.T).max() == 0.0
    step = [s for s in json.loads(tanker.attrs["completion_steps"]) if s["step"] == "equilibrium_residues"][0]
    zeroed = step["zeroed"]["Roll-Yaw"]
    m, g = float(tanker.inertia_matrix.values[0, 0]), float(tanker.g.values)
    assert zeroed["value"] == pytest.approx(-3.7655e6, rel=1e-4)
    x_offset = float(tanker.center_of_gravity.values[0] - tanker.center_of_buoyancy.values[0])
    assert zeroed["implied_offset_m"] == pytest.approx(abs(x_offset), rel=0.05)  # CB given to 0.1 mm
    assert zeroed["implied_offset_m"] == pytest.approx(abs(zeroed["value"]) / (m * g))
    assert step["threshold_m"] == pytest.approx(0.01 * 246.0)
    # a body far from equilibrium: C46 of a 3 m offset, above the 2.46 m threshold, is kept
    unbalanced = tanker.copy()
    C2 = C.copy()
    C2[3, 5] = -3.0 * m * g
    unbalanced["hydrostatic_stiffness"] = tanker.hydrostatic_stiffness.copy(data=C2)
    unbalanced["external_stiffness"] = tanker.hydrostatic_stiffness.copy(data=np.triu(np.ones((6, 6))))
    with pytest.warns(UserWarning, match="out of equilibrium"):
        kept = completion.remove_equilibrium_residues(unbalanced)
    assert kept.hydrostatic_stiffness.values[3, 5] == C2[3, 5]
    # a residue is zeroed, the asymmetric mooring is left alone
    C2[3, 5] = -0.002 * m * g
    unbalanced["hydrostatic_stiffness"] = tanker.hydrostatic_stiffness.copy(data=C2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fixed = completion.remove_equilibrium_residues(unbalanced)
    assert fixed.hydrostatic_stiffness.values[3, 5] == 0.0
    np.testing.assert_array_equal(fixed.external_stiffness.values, np.triu(np.ones((6, 6))))
