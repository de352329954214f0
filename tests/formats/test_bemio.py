"""The BEMIO (WEC-Sim .h5) writer and reader: the layout readBEMIOH5 reads, the round trip to the
source dataset, the state-space model against the fitted K(i w) about the CG, and the impulse
response against the fitted model's own."""

from __future__ import annotations

import numpy as np
import pytest

from hydro2vessel import transforms
from hydro2vessel.cli import main
from hydro2vessel.fitting.statespace import frequency_response, radiation_state_space
from hydro2vessel.formats.base import without_fit

from conftest import fitted_dataset

h5py = pytest.importorskip("h5py", reason="h5py (the bemio extra) is not installed")
from hydro2vessel.formats.bemio import reader, writer  # noqa: E402

# what readBEMIOH5.m reads without a try (its h5read calls), per body
REQUIRED = ["simulation_parameters/" + k for k in ("scaled", "wave_dir", "water_depth", "w", "T")] + [
    "body1/properties/" + k for k in ("name", "body_number", "cg", "cb", "disp_vol")] + [
    "body1/hydro_coeffs/" + k for k in ("linear_restoring_stiffness", "excitation/re", "excitation/im",
                                        "added_mass/all", "added_mass/inf_freq", "radiation_damping/all")]
T6 = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])
COMPARED = ("added_mass", "radiation_damping", "added_mass_infinite_frequency", "hydrostatic_stiffness",
            "excitation_force", "mean_drift_force_pressure", "center_of_gravity", "center_of_buoyancy")


@pytest.fixture(scope="module")
def tanker():
    return fitted_dataset("mss-tanker-wamit")


@pytest.fixture(scope="module")
def at_cg(tanker, tmp_path_factory):
    path = tmp_path_factory.mktemp("bemio") / "tanker.h5"
    writer.write(tanker, path, irf_steps=2001, irf_duration=100.0)
    return path


def plain(ds):
    return without_fit(ds)


def test_layout_and_normalisation(at_cg, tanker):
    """Every path readBEMIOH5 reads unconditionally; A/rho, B/(rho w), X/(rho g) in WAMIT's frame
    (heave sign flipped, heading -beta in degrees) about the CG; phases at the origin."""
    with h5py.File(at_cg) as f:
        missing = [k for k in REQUIRED if k not in f]
        assert not missing, missing
        rho, g = float(tanker.rho), float(tanker.g)
        w = f["simulation_parameters/w"][()].ravel()
        assert np.allclose(w, tanker.omega.values) and f["simulation_parameters/w"].shape == (w.size, 1)
        heave = f["body1/hydro_coeffs/added_mass/all"][2, 2]             # C order = BEMIO's (i, j, k)
        moved = transforms.move_reference_point(plain(tanker), "cg", move_phase_reference=False)
        A33 = moved.added_mass.isel(forward_speed=0).sel(influenced_dof="Heave", radiating_dof="Heave").values
        assert np.allclose(heave * rho, A33)
        B = f["body1/hydro_coeffs/radiation_damping/all"][2, 2] * rho * w
        assert np.allclose(B, moved.radiation_damping.isel(forward_speed=0)[:, 2, 2].values)
        dirs = f["simulation_parameters/wave_dir"][()].ravel()
        k = int(np.argmin(np.abs(np.mod(dirs, 360) - 180)))             # WAMIT 180 deg = canonical head seas
        X = (f["body1/hydro_coeffs/excitation/re"][2, k] + 1j * f["body1/hydro_coeffs/excitation/im"][2, k]) * rho * g
        F = moved.excitation_force.isel(forward_speed=0).sel(wave_direction=np.pi, method="nearest")[:, 2].values
        assert np.allclose(X, -F)                                        # z up: heave force sign flipped


@pytest.mark.parametrize("reference", ["dataset", "cg"])
def test_round_trip(tanker, reference, tmp_path):
    path = tmp_path / "t.h5"
    writer.write(tanker, path, reference=reference, irf_steps=11)
    back = reader.read(path)
    source = plain(tanker)
    if reference == "cg":
        source = transforms.move_reference_point(source, "cg", move_phase_reference=False)
    for name in COMPARED + ("reference_point",):
        a, b = back[name].values, source[name].transpose(*back[name].dims).values
        assert np.allclose(a, b, rtol=1e-12, atol=1e-12 * np.abs(b).max()), name


def test_state_space_is_the_fit_about_the_cg(at_cg, tanker):
    """sum over couplings of C (sI - A)^-1 B (BEMIO's K/rho) times rho = T6 H(-r_g)^T K_CO H(-r_g) T6
    of the fitted model within 1e-6; the impulse response K(t)/rho gives back the file's B(w) by
    Ogilvie's B(w) = int K(t) cos(w t) dt within 1 % of its peak inside the band (0.3-2.5 rad/s)."""
    omega = tanker.omega.values
    rho = float(tanker.rho)
    A_r, B_r, C_r = radiation_state_space(tanker)
    H = transforms.H_matrix(-np.asarray(tanker.center_of_gravity.values, float))
    expected = (T6[:, None] * (H.T @ frequency_response(A_r, B_r, C_r, omega) @ H) * T6[None, :])
    with h5py.File(at_cg) as f:
        ss = f["body1/hydro_coeffs/radiation_damping/state_space"]
        A, B, C, order = ss["A/all"][()], ss["B/all"][()], ss["C/all"][()], ss["it"][()].astype(int)
        K_t = f["body1/hydro_coeffs/radiation_damping/impulse_response_fun/K"][()] * rho
        t = f["body1/hydro_coeffs/radiation_damping/impulse_response_fun/t"][()].ravel()
    got = np.zeros_like(expected)
    for i, k in zip(*np.nonzero(order)):
        n = order[i, k]
        got[:, i, k] = frequency_response(A[i, k, :n, :n], B[i, k, :n, None], C[i, k, :, :n], omega)[:, 0, 0] * rho
    peak = np.abs(expected).max(axis=0)
    scale = np.sqrt(np.outer(np.diag(peak), np.diag(peak)))
    assert (np.abs(got - expected).max(axis=0) <= 1e-6 * scale).all()
    with h5py.File(at_cg) as f:
        B_file = f["body1/hydro_coeffs/radiation_damping/all"][()] * rho * omega
    inside = (omega > 0.3) & (omega < 2.5)
    for i in (2, 4):                                                     # heave and pitch
        B_back = np.trapezoid(K_t[i, i][None] * np.cos(np.outer(omega[inside], t)), t, axis=1)
        assert np.abs(B_back - B_file[i, i][inside]).max() < 0.01 * np.abs(B_file[i, i]).max(), i


def test_cli(tanker, tmp_path):
    from click.testing import CliRunner

    from hydro2vessel import io as h2v_io

    h2v_io.save(tanker, tmp_path / "fitted.nc")
    result = CliRunner().invoke(main, ["export", "bemio", str(tmp_path / "fitted.nc"), "-o", str(tmp_path / "t.h5")])
    assert result.exit_code == 0, result.output
    with h5py.File(tmp_path / "t.h5") as f:
        assert "state_space" in f["body1/hydro_coeffs/radiation_damping"]
