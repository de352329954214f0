"""The MCSimPython writer, checked with MCSimPython itself (its WaveLoad, FluidMemory and 6-DOF
vessel read our files): the first-order force against the canonical excitation, the memory
model against our K(i w), and a 100 s run against ``hydro2vessel simulate`` on the same waves."""

from __future__ import annotations

import contextlib
import io
import json

import numpy as np
import pytest

from hydro2vessel.cli import main
from hydro2vessel.errors import ExportError
from hydro2vessel.fitting.statespace import frequency_response, radiation_state_space
from hydro2vessel.formats.mcsimpython import writer

from conftest import fitted_dataset

mcsim = pytest.importorskip("MCSimPython", reason="MCSimPython (the test extra) is not installed")
from MCSimPython.simulator.csad import CSAD_DP_Seakeeping  # noqa: E402
from MCSimPython.waves.wave_loads import FluidMemory, WaveLoad  # noqa: E402

HEAD, BEAM = np.pi, np.pi / 2


@pytest.fixture(scope="module")
def tanker():
    return fitted_dataset("mss-tanker-wamit")


@pytest.fixture(scope="module")
def files(tanker, tmp_path_factory):
    folder = tmp_path_factory.mktemp("mcsim")
    vessel, abc = folder / "vessel_json.json", folder / "vesselABC_json.json"
    writer.write(tanker, vessel, abc_path=abc)
    return vessel, abc


@pytest.fixture(scope="module")
def lead_phases(files, tmp_path_factory):
    """The vessel file with the canonical (lead) phases: what WaveLoad must not be given."""
    lead = strict_json(files[0])
    lead["forceRAO"]["phase"] = (-np.asarray(lead["forceRAO"]["phase"])).tolist()
    path = tmp_path_factory.mktemp("mcsim-lead") / "vessel_json.json"
    path.write_text(json.dumps(lead))
    return path


def quiet(make):
    """MCSimPython prints progress banners; keep them out of the test log."""
    with contextlib.redirect_stdout(io.StringIO()):
        return make()


def strict_json(path):
    def refuse(name):
        raise AssertionError(f"{path.name} holds {name}, which is not JSON")

    return json.loads(path.read_text(), parse_constant=refuse)


def test_layout_is_what_mcsimpython_reads(files, tanker):
    vessel, abc = (strict_json(p) for p in files)
    nf = 4 * (int((tanker.omega.values < writer.MAX_OMEGA).sum()) - 1) + 1     # refine = 4 by default
    assert np.shape(vessel["forceRAO"]["amp"]) == np.shape(vessel["forceRAO"]["phase"]) == (6, nf, 36, 1)
    assert np.shape(vessel["A"]) == np.shape(vessel["C"]) == (6, 6, nf) and np.shape(vessel["Bv"]) == (6, 6)
    assert np.allclose(vessel["headings"], np.deg2rad(np.arange(0, 360, 10)))
    # drift rows surge, sway, yaw (WaveLoad moves row 3 to yaw): the canonical yaw drift is in row 3
    D = tanker.mean_drift_force.isel(forward_speed=0).sel(wave_direction=np.deg2rad(150), method="nearest")
    assert np.allclose(np.asarray(vessel["driftfrc"]["amp"])[2, ::4, 15, 0], D.sel(influenced_dof="Yaw").values)
    # the WAMIT .frc's external surge and roll damping are in Bv, as the simulator adds them
    assert np.allclose(np.diag(vessel["Bv"])[[0, 3]], np.diag(tanker.external_damping.values)[[0, 3]])
    assert len(abc["Ar"]) == 36 and np.shape(abc["MA"]) == (6, 6)


@pytest.mark.parametrize("beta", [HEAD, BEAM], ids=["head", "beam"])
def test_waveload_gives_the_first_order_force(files, lead_phases, tanker, beta):
    """Regular waves of 1 m at four data frequencies (0.08 to 0.96 rad/s), superposed:
    MCSimPython's tau_wf(t) equals sum Re{F_j e^{i w_j t}} of the canonical excitation within 2 %
    of each DOF's sum |F_j|; with the phases written as leads (the canonical sign) it does not."""
    F_all = tanker.excitation_force.isel(forward_speed=0).sel(wave_direction=beta, method="nearest")
    picks = [8, 20, 28, 36]
    w = tanker.omega.values[picks]
    F = F_all.isel(omega=picks).values                              # (4, 6)
    t = np.linspace(0.0, 2 * np.pi / w[0], 61)
    ours = np.real(F[None] * np.exp(1j * w[None, :, None] * t[:, None, None])).sum(axis=1)
    scale = np.abs(F).sum(axis=0)
    for path, holds in ((files[0], True), (lead_phases, False)):
        wl = quiet(lambda: WaveLoad(np.ones(w.size), w, np.zeros(w.size), np.full(w.size, beta), str(path),
                                    rho=float(tanker.rho), g=float(tanker.g), qtf_interp_angles=False))
        theirs = np.array([wl.first_order_loads(tt, np.zeros(6)) for tt in t])
        big = scale > 1e-6 * scale.max()                             # sway, roll, yaw vanish in head seas
        error = (np.abs(theirs - ours).max(axis=0) / np.maximum(scale, 1e-300))[big]
        assert (error.max() < 0.02) == holds, error


def test_fluid_memory_gives_our_kernel(files, tanker):
    """FluidMemory's couplings (index 6 i + k: force i per velocity k), evaluated as
    sum C (i w - A)^-1 B, equal the fitted K(i w) within 1e-6 of each entry's scale; its own
    forward-Euler time stepping with a heave velocity sin(w t) gives mu = Re{K e^{i w t}} (the
    memory force it subtracts) within 1 %."""
    A_r, B_r, C_r = radiation_state_space(tanker)
    omega = tanker.omega.values
    K = frequency_response(A_r, B_r, C_r, omega)
    fm = quiet(lambda: FluidMemory(0.01, str(files[1]), "tanker"))
    theirs = np.zeros_like(K)
    for n, index in enumerate(fm.indices):
        i, k = divmod(index, 6)
        A, B, C = fm._Ar[n], fm._Br[n], fm._Cr[n]
        eye = np.eye(A.shape[0])
        theirs[:, i, k] += [C @ np.linalg.solve(1j * w * eye - A, B) for w in omega]
    peak = np.abs(K).max(axis=0)
    scale = np.sqrt(np.outer(np.diag(peak), np.diag(peak)))
    assert (np.abs(theirs - K).max(axis=0) <= 1e-6 * scale).all()

    w, T = 0.5, 2 * np.pi / 0.5
    steps = int(round(4 * T / fm.dt))
    mu = np.empty((steps, 6))
    for s in range(steps):
        fm.integrate(np.array([0, 0, np.sin(w * s * fm.dt), 0, 0, 0]))
        mu[s] = fm.mu
    t = (np.arange(steps) + 1) * fm.dt
    expected = np.real(frequency_response(A_r, B_r, C_r, w)[0][:, 2][None] * np.exp(1j * w * t[:, None]) / 1j)
    late = t > 2 * T
    for dof in (2, 4):  # heave and pitch respond to heave velocity
        assert np.abs(mu[late, dof] - expected[late, dof]).max() < 0.01 * np.abs(expected[late, dof]).max()


def test_six_dof_run_matches_simulate(files, tanker):
    """100 s in JONSWAP head seas (Hs 4 m, Tp 11 s, 120 components as simulate draws them):
    MCSimPython's CSAD_DP_Seakeeping with our MRB, MA, G, Bv, its WaveLoad and FluidMemory gives
    heave and pitch standard deviations within 5 % of hydro2vessel simulate's on the same waves."""
    from hydro2vessel.simulation.api import simulate

    dt, duration = 0.05, 100.0
    ours = simulate({"simulation": {"duration": duration, "time_step": dt, "output_interval": dt, "ramp_time": 0.0},
                     "waves": {"spectrum": "jonswap", "Hs": 4.0, "Tp": 11.0, "direction": HEAD, "drift": "none",
                               "n_frequencies": 120}},
                    tanker, progress=False)
    c = {name: ours[f"component_{name}"].values for name in ("omega", "amplitude", "phase", "direction")}
    vessel, abc = (str(p) for p in files)
    # WaveLoad's phase eps enters as cos(w t - eps - phase); ours as cos(w t + eps)
    wl = quiet(lambda: WaveLoad(c["amplitude"], c["omega"], -c["phase"], c["direction"], vessel,
                                rho=float(tanker.rho), g=float(tanker.g), qtf_interp_angles=False))
    fm = quiet(lambda: FluidMemory(dt, abc, "tanker"))
    ship = CSAD_DP_Seakeeping(dt, method="RK4", config_file=vessel, vessel_abc=abc)
    eta = np.zeros((int(round(duration / dt)) + 1, 6))
    for s in range(eta.shape[0] - 1):
        ship.integrate(0.0, 0.0, wl.first_order_loads(s * dt, ship.get_eta()) - fm.mu)
        fm.integrate(ship.get_nu())
        eta[s + 1] = ship.get_eta()
    for dof in (2, 4):
        ratio = eta[:, dof].std() / ours["eta"].values[:, dof].std()
        assert abs(ratio - 1) < 0.05, (dof, ratio)


def test_refusals_and_cli(tanker, tmp_path):
    plain = tanker.drop_vars([v for v in tanker.data_vars if str(v).startswith("radiation_model")])
    with pytest.raises(ExportError, match="hydro2vessel fit"):
        writer.write(plain, tmp_path / "v.json", abc_path=tmp_path / "a.json")
    assert not (tmp_path / "v.json").exists()      # nothing written when one file cannot be
    from click.testing import CliRunner

    from hydro2vessel import io as h2v_io

    h2v_io.save(tanker, tmp_path / "fitted.nc")
    result = CliRunner().invoke(main, ["export", "mcsimpython", str(tmp_path / "fitted.nc"), "-o",
                                       str(tmp_path / "v.json"), "--abc", str(tmp_path / "a.json"), "--refine", "1"])
    assert result.exit_code == 0, result.output
    assert strict_json(tmp_path / "a.json")["hydro2vessel"]["euler_time_step_limit"] > 0
