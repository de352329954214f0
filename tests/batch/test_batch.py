"""Batch runs without dask: grids, seeds, statistics, the spectral method against closed-form
integrals, criteria and operability, failures per case, and the absence of dask (issue 8).

The dask executors (serial = LocalCluster, worker faults) and the time-domain vs spectral
agreement on the tanker are in test_batch_dask.py.
"""

from __future__ import annotations

import hashlib
import json
import sys

import numpy as np
import pytest
import scipy.integrate

import hydro2vessel as h2v
from hydro2vessel.batch import make_executor, run_batch
from hydro2vessel.batch.case import CaseSpec, run_case
from hydro2vessel.batch.criteria import parse_criteria
from hydro2vessel.batch.grid import apply_point, load_grid, parse_grid
from hydro2vessel.batch.run import case_specs
from hydro2vessel.batch.seeding import case_seed
from hydro2vessel.batch.serial import SerialExecutor
from hydro2vessel.batch.spectral import motion_rao
from hydro2vessel.batch.statistics import record_statistics
from hydro2vessel.errors import Hydro2VesselError
from hydro2vessel.simulation.setup import build_setup, read_scenario
from hydro2vessel.simulation.spectra import make_spectrum
from hydro2vessel.simulation.verification import data_rao
from batchhelpers import decoupled_box
from conftest import fixture_dataset
from simhelpers import fitted_tanker

SERIAL = SerialExecutor()
BAND = (0.3, 2.3)


# -- grids -----------------------------------------------------------------------------------------
def test_grid_is_the_product_in_file_order_with_named_dimensions(tmp_path):
    path = tmp_path / "grid.toml"
    path.write_text('waves.Hs = [1, 2]\nwaves.Tp = [8.0, 10.0, 12.0]\nwaves.direction_deg = [180, 90]\n'
                    'current.direction_deg = [0, 90]\nvessel.file = ["a.nc"]\n'
                    '[weights]\ndims = ["Hs", "waves.Tp"]\nvalues = [[1, 2, 1], [0, 3, 1]]\n')
    grid = load_grid(path)
    assert grid.names == ["Hs", "Tp", "waves_direction_deg", "current_direction_deg", "vessel"]
    assert grid.shape == (2, 3, 2, 2, 1) and grid.size == 24
    assert grid.dimension("vessel").values == [str(tmp_path / "a.nc")]  # relative to the grid file
    points = list(grid.points())
    assert points[0][:2] == ((("waves", "Hs"), 1), (("waves", "Tp"), 8.0))
    assert points[1][3] == (("current", "direction_deg"), 90)  # the last dimension varies fastest
    names, w = grid.weight_array()
    assert names == ["Hs", "Tp"] and w.sum() == pytest.approx(1.0) and w[0, 1] == pytest.approx(2 / 8)
    assert grid.dimension("waves_direction_deg").units == "deg" and grid.dimension("Hs").units == "m"


@pytest.mark.parametrize("data,message", [
    ({"waves": {"HS": [1, 2]}}, r"\[waves\] has no key 'HS'"),
    ({"sea": {"Hs": [1]}}, "unknown section 'sea'"),
    ({"waves": {"Hs": 3.0}}, "must be a non-empty list"),
    ({"waves": {"Hs": [1, 1.0]}}, "repeats a value"),
    ({"waves": {"direction_deg": [0], "direction": [1.0]}}, "sweep the same quantity"),
    ({"waves": {"Hs": [1, 2]}, "weights": {"dims": ["Hs"], "values": [1, 2, 3]}}, "must have the shape"),
    ({"waves": {"Hs": [1, 2]}, "weights": {"dims": ["Tp"], "values": [1, 2]}}, "not a grid dimension"),
    ({"waves": {"Hs": [1, 2]}, "weights": {"dims": ["Hs"], "values": [1, -2]}}, "non-negative"),
    ({"waves": {"Hs": [1]}, "statistics": {"skipp": 1}}, r"\[statistics\] has no key"),
])
def test_grid_errors_name_what_is_wrong(data, message):
    with pytest.raises(Hydro2VesselError, match=message):
        parse_grid(data, "g.toml")


def test_grid_point_replaces_the_other_spellings_of_its_key():
    base = {"waves": {"direction_from_deg": 0.0, "Hs": 2.0}, "simulation": {"seed": 3}}
    out = apply_point(base, ((("waves", "direction_deg"), 90.0),))
    assert out["waves"] == {"Hs": 2.0, "direction_deg": 90.0}
    assert base["waves"] == {"direction_from_deg": 0.0, "Hs": 2.0}  # the base is left alone


# -- seeds -----------------------------------------------------------------------------------------
def test_seed_rule_is_the_documented_hash_and_independent_of_the_grid():
    point = ((("waves", "Tp"), 10), (("waves", "Hs"), 2.5))
    text = 'hydro2vessel-batch-seed-v1|7|waves.Hs=2.5|waves.Tp=10.0'
    expected = int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "big") & (2**63 - 1)
    assert case_seed(7, point) == expected
    assert case_seed(7, tuple(reversed(point))) == expected
    assert case_seed(8, point) != expected
    small = {"waves": {"Hs": [2.5], "Tp": [10.0]}}
    large = {"waves": {"Tp": [12.0, 10.0, 8.0], "Hs": [1.0, 2.5]}}  # bigger, other order
    scenario = {"waves": {"spectrum": "jonswap", "Hs": 1.0, "Tp": 8.0}, "simulation": {"seed": 7}}
    seeds = {}
    for grid in (small, large):
        for spec in case_specs(parse_grid(grid), scenario, ("time",), {"vessel": "model"}):
            seeds.setdefault(dict(spec.point)[("waves", "Hs")], {})[dict(spec.point)[("waves", "Tp")]] = spec.seed
            assert spec.scenario["simulation"]["seed"] == spec.seed
    assert seeds[2.5][10.0] == expected
    assert len({s for row in seeds.values() for s in row.values()}) == 6  # distinct points, distinct seeds


# -- statistics of a record ----------------------------------------------------------------------
def test_record_statistics_of_a_sinusoid():
    dt, w, a = 0.05, 0.7, 1.3
    t = np.arange(0, 200 * 2 * np.pi / w, dt)
    x = np.column_stack([a * np.sin(w * t) + 0.4, a * np.cos(w * t)])
    s = record_statistics(x, dt)
    assert s["mean"][0] == pytest.approx(0.4, abs=1e-3)
    assert s["std"] == pytest.approx(a / np.sqrt(2), rel=1e-3)
    assert s["max"] == pytest.approx(a, rel=1e-3)
    assert s["zero_crossing_period"] == pytest.approx(2 * np.pi / w, rel=1e-2)
    cycles = (t[-1] - t[0]) / s["zero_crossing_period"]
    assert s["most_probable_maximum"] == pytest.approx(s["std"] * np.sqrt(2 * np.log(cycles)))


# -- the spectral method against closed-form integrals ------------------------------------------
def box_scenario(direction_deg, **waves):
    return {"waves": {"spectrum": "jonswap", "Hs": 2.0, "Tp": 9.0, "normalise": "exact", "direction_deg": direction_deg,
                      "omega_range": list(BAND), "n_frequencies": 300, **waves},
            "simulation": {"duration": 3600.0, "time_step": 0.1, "output_interval": 0.5},
            "mooring": {"stiffness": [2e5, 2e5, 0, 0, 0, 4e8]}}


@pytest.mark.parametrize("direction_deg", [180.0, 120.0, 90.0])
def test_spectral_statistics_equal_the_closed_form_integrals(direction_deg):
    ds, p = decoupled_box()
    grid = {"waves": {"Tp": [7.0, 11.0]}, "statistics": {"skip": 600.0}}
    results = {kind: run_batch(box_scenario(direction_deg), {**grid, "statistics": {"skip": 600.0,
                                                                                    "spectral_rao": kind}},
                               vessel=ds, method="spectral", executor=SERIAL)
               for kind in ("model", "data")}
    beta = np.radians(direction_deg)
    K = np.diag(p["C"]) + np.array([2e5, 2e5, 0, 0, 0, 4e8])
    mass = np.diag(p["M"] + p["A"])
    damping = np.diag(p["Bv"])
    force = np.abs(np.array([p["F0"][0] * np.cos(beta), p["F0"][1] * np.sin(beta), p["F0"][2],
                             p["F0"][3] * np.sin(beta), p["F0"][4] * np.cos(beta), 0.0]))
    for Tp in (7.0, 11.0):
        S = make_spectrum("jonswap", Hs=2.0, Tp=Tp, normalise="exact")
        for i in range(6):
            if force[i] < 1e-6 * p["F0"][i] if p["F0"][i] else True:
                continue
            H2 = lambda w: force[i] ** 2 / ((K[i] - w**2 * mass[i]) ** 2 + (w * damping[i]) ** 2)  # noqa: E731
            m0 = scipy.integrate.quad(lambda w: H2(w) * S(w), *BAND, limit=400, points=[np.sqrt(K[i] / mass[i])])[0]
            m2 = scipy.integrate.quad(lambda w: w**2 * H2(w) * S(w), *BAND, limit=400)[0]
            for kind, r in results.items():
                case = r.sel(Tp=Tp, dof=r["dof"].values[i]).sel({"method": "spectral"})
                assert float(case["eta_std"]) == pytest.approx(np.sqrt(m0), rel=2e-4), (kind, Tp, i)
                tz = 2 * np.pi * np.sqrt(m0 / m2)
                assert float(case["eta_tz"]) == pytest.approx(tz, rel=2e-4)
                window = 3600.0 - 600.0
                assert float(case["eta_mpm"]) == pytest.approx(
                    np.sqrt(m0) * np.sqrt(2 * np.log(window / tz)), rel=3e-4)
                assert np.isnan(float(case["eta_max"]))
        # mean offset: 2 int S D dw / k for the moored surge and sway; nothing else is loaded
        drift = 2 * p["d0"] * scipy.integrate.quad(S, *BAND)[0]
        mean = results["model"]["eta_mean"].sel(Tp=Tp).sel({"method": "spectral"}).values
        assert mean[0] == pytest.approx(drift * np.cos(beta) / 2e5, rel=1e-4, abs=1e-12)
        assert mean[1] == pytest.approx(drift * np.sin(beta) / 2e5, rel=1e-4, abs=1e-12)
        assert np.abs(mean[2:]).max() < 1e-12


def test_spectral_statistics_at_forward_speed_use_the_encounter_frequency():
    """U = 4 m/s in head and following seas: sigma^2 = int |H(omega_e)|^2 S(omega) d omega and
    m2 = int omega_e^2 |H(omega_e)|^2 S d omega with omega_e = omega - omega^2 U cos(beta) / g (deep
    water), closed form by quadrature; the time-domain zero-crossing period of heave follows."""
    ds, p = decoupled_box(speeds=(0.0, 4.0))
    U, g = 4.0, 9.80665
    K, mass, damping = p["C"][2, 2], p["M"][2, 2] + p["A"][2, 2], p["Bv"][2, 2]
    S = make_spectrum("jonswap", Hs=2.0, Tp=9.0, normalise="exact")
    for direction in (180.0, 0.0):
        sc = box_scenario(direction)
        sc["vessel"] = {"forward_speed_index": 1}
        sc["simulation"]["duration"] = 4 * 3600.0
        r = run_batch(sc, {"waves": {"Tp": [9.0]}, "statistics": {"skip": 300.0}}, vessel=ds, method="both",
                      executor=SERIAL)
        heave = r.isel(Tp=0).sel(dof="Heave")
        we = lambda w: w - w**2 * U * np.cos(np.radians(direction)) / g  # noqa: E731
        H2 = lambda w: p["F0"][2] ** 2 / ((K - we(w) ** 2 * mass) ** 2 + (we(w) * damping) ** 2)  # noqa: E731
        m0 = scipy.integrate.quad(lambda w: H2(w) * S(w), *BAND, limit=400)[0]
        m2 = scipy.integrate.quad(lambda w: we(w) ** 2 * H2(w) * S(w), *BAND, limit=400)[0]
        spectral = heave.sel({"method": "spectral"})
        assert float(spectral["eta_std"]) == pytest.approx(np.sqrt(m0), rel=2e-4), direction
        assert float(spectral["eta_tz"]) == pytest.approx(2 * np.pi * np.sqrt(m0 / m2), rel=2e-4)
        time = heave.sel({"method": "time"})
        assert float(time["eta_tz"]) == pytest.approx(2 * np.pi * np.sqrt(m0 / m2), rel=0.03)
        assert float(time["eta_std"]) == pytest.approx(np.sqrt(m0), rel=0.05)
    assert 2 * np.pi * np.sqrt(m0 / m2) > 9.0  # following seas: encounter periods longer than the waves'


def test_spectral_statistics_in_regular_waves_and_short_crested_seas():
    """Regular wave: sigma = a |H| / sqrt 2, max = MPM = a |H|, T_z = 2 pi / omega. Spreading:
    the box's heave force does not depend on the direction, so its sigma is the long-crested one;
    its roll force ~ sin(beta) gives sigma^2 = int D(delta) sin^2(chi + delta) d delta times the
    long-crested beam-sea value (the force table interpolates linearly between its 10-degree
    headings: 1 % tolerance)."""
    ds, p = decoupled_box()
    K, mass, damping = p["C"][2, 2], p["M"][2, 2] + p["A"][2, 2], p["Bv"][2, 2]
    sc = box_scenario(180.0)
    sc["waves"] = {"spectrum": "regular", "amplitude": 1.5, "omega": 0.8, "direction_deg": 180.0}
    r = run_batch(sc, {"waves": {"amplitude": [1.5]}, "statistics": {"skip": 600.0}}, vessel=ds, method="spectral",
                  executor=SERIAL).isel(amplitude=0).sel({"method": "spectral"}).sel(dof="Heave")
    H = p["F0"][2] / abs(K - 0.8**2 * mass + 1j * 0.8 * damping)
    assert float(r["eta_std"]) == pytest.approx(1.5 * H / np.sqrt(2), rel=1e-12)
    assert float(r["eta_max"]) == float(r["eta_mpm"]) == pytest.approx(1.5 * H, rel=1e-12)
    assert float(r["eta_tz"]) == pytest.approx(2 * np.pi / 0.8, rel=1e-12)
    long = run_batch(box_scenario(120.0), {"waves": {"Tp": [9.0]}}, vessel=ds, method="spectral", executor=SERIAL)
    beam = run_batch(box_scenario(90.0), {"waves": {"Tp": [9.0]}}, vessel=ds, method="spectral", executor=SERIAL)
    spread = run_batch(box_scenario(120.0, spreading="cos2s", spreading_parameter=4.0, n_directions=9),
                       {"waves": {"Tp": [9.0]}}, vessel=ds, method="spectral", executor=SERIAL)
    pick = lambda r, dof: float(r["eta_std"].isel(Tp=0).sel({"method": "spectral"}).sel(dof=dof))  # noqa: E731
    assert pick(spread, "Heave") == pytest.approx(pick(long, "Heave"), rel=1e-9)
    s = 4.0
    D = lambda d: np.cos(d / 2) ** (2 * s)  # noqa: E731
    share = scipy.integrate.quad(lambda d: D(d) * np.sin(np.radians(120.0) + d) ** 2, -np.pi, np.pi)[0] / \
        scipy.integrate.quad(D, -np.pi, np.pi)[0]
    assert pick(spread, "Roll") == pytest.approx(pick(beam, "Roll") * np.sqrt(share), rel=0.01)
    assert abs(pick(spread, "Roll") / pick(long, "Roll") - 1) > 0.02  # spreading does change it


def test_a_grid_over_vessel_files(tmp_path):
    """vessel.file swept: each vessel read once in the client, shipped, and its cases run on it;
    relative paths are taken from the grid file's folder."""
    stiff, p = decoupled_box()
    soft = stiff.copy(deep=True)
    soft["hydrostatic_stiffness"] = stiff["hydrostatic_stiffness"] * 0.5
    h2v.save(stiff, tmp_path / "stiff.nc")
    h2v.save(soft, tmp_path / "soft.nc")
    (tmp_path / "grid.toml").write_text('vessel.file = ["stiff.nc", "soft.nc"]\nwaves.Tp = [8.0, 12.0]\n')
    r = run_batch(box_scenario(180.0), tmp_path / "grid.toml", method="spectral", executor=SERIAL)
    assert r["vessel"].values.tolist() == [str(tmp_path / "stiff.nc"), str(tmp_path / "soft.nc")]
    heave = r["eta_std"].sel(dof="Heave").sel({"method": "spectral"})
    alone = run_batch(box_scenario(180.0), {"waves": {"Tp": [8.0, 12.0]}}, vessel=soft, method="spectral",
                      executor=SERIAL)["eta_std"].sel(dof="Heave").sel({"method": "spectral"})
    assert np.array_equal(heave.isel(vessel=1).values, alone.values)
    assert not np.allclose(heave.isel(vessel=0).values, alone.values)
    assert len(json.loads(r.attrs["vessel_dataset_sha256"])) == 2


def test_spectral_time_domain_mean_drift_offset_on_the_box():
    """The time-domain mean of the moored box equals the spectral mean offset (discrete sum vs
    integral of the same drift coefficients: within the discretisation, 1 %)."""
    ds, _ = decoupled_box()
    r = run_batch(box_scenario(150.0, drift="mean"), {"waves": {"Tp": [9.0]}}, vessel=ds, method="both",
                  executor=SERIAL)
    mean = r["eta_mean"].isel(Tp=0)
    for dof in ("Surge", "Sway"):
        time, spectral = (float(mean.sel(dof=dof).sel({"method": m})) for m in ("time", "spectral"))
        assert time == pytest.approx(spectral, rel=0.01), dof


def test_spectral_rao_is_the_simulators_model_and_data_rao_on_the_tanker():
    """'model' is the identified model's RAO (CumminsModel.motion_rao, simulation.md §9); 'data'
    is the verification's data RAO (solve_motion_rao of the interpolated dataset) when the
    scenario adds nothing to the dataset's own matrices."""
    ds = fitted_tanker()
    sc, text, _ = read_scenario({"waves": {"spectrum": "jonswap", "Hs": 3.0, "Tp": 10.0}}, ())
    setup = build_setup(sc, text, ds)
    from hydro2vessel.batch.spectral import _Impedance
    from hydro2vessel.simulation.loads import DirectionalTable

    omega = np.linspace(0.2, 1.8, 41)
    F = ds["excitation_force"].isel(forward_speed=0).transpose("omega", "wave_direction", "influenced_dof").values
    table = DirectionalTable(ds["omega"].values, ds["wave_direction"].values, F)
    for beta in (np.pi, 2 * np.pi / 3, np.pi / 2):  # on the dataset's 10-degree heading grid
        xi_model, omega_e = motion_rao(setup, omega, beta, _Impedance(setup, "model"))
        assert np.array_equal(omega_e, omega)
        reference = setup.model.motion_rao(omega, table(omega, np.full(omega.size, beta)))
        assert np.allclose(xi_model, reference, rtol=1e-10, atol=1e-14)
        xi_data, _ = motion_rao(setup, omega, beta, _Impedance(setup, "data"))
        ib = int(np.argmin(np.abs(ds["wave_direction"].values - beta)))
        expected = data_rao(ds, omega)[:, ib, :]
        # data_rao refers the phase to the dataset's phase reference point, the simulator (and so the
        # spectral method) to the body's reference point: the same RAO up to a common phase factor
        assert np.allclose(np.abs(xi_data), np.abs(expected), rtol=1e-9, atol=1e-15)
        assert np.allclose(xi_data * np.conj(xi_data[:, 2:3]), expected * np.conj(expected[:, 2:3]),
                           rtol=1e-8, atol=1e-12 * np.abs(expected[:, 2:3]).max() ** 2)


def test_spectral_method_refuses_what_is_not_linear():
    ds = fitted_tanker()
    sc = {"waves": {"spectrum": "jonswap", "Hs": 3.0, "Tp": 10.0}, "simulation": {"duration": 600.0},
          "controller": {"type": "dp"}}
    with pytest.raises(Hydro2VesselError, match=r"grid point waves.Tp = 9.0: the spectral method .* a controller"):
        run_batch(sc, {"waves": {"Tp": [9.0]}}, vessel=ds, method="both", executor=SERIAL)
    # what only the built setup shows (loads from the particulars file; here mooring lines put into
    # the case after the client's check) fails that case in the worker
    del sc["controller"]
    spec = case_specs(parse_grid({"waves": {"Tp": [9.0]}}), sc, ("spectral",), {"vessel": "model"})[0]
    spec.scenario["mooring"] = {"line": [{"fairlead": [40.0, 8.0, -2.0], "anchor": [600.0, 400.0],
                                          "distance": [650.0, 700.0, 720.0, 730.0],
                                          "tension": [2e5, 5e5, 1e6, 2e6]}]}
    with pytest.raises(Hydro2VesselError, match="moor loads"):
        run_case(spec, ds)


def test_spectral_method_needs_no_memory_model():
    converted = fixture_dataset("mss-tanker-wamit")  # the tanker as converted, without a fit
    assert "radiation_model_A" not in converted
    sc = {"waves": {"spectrum": "jonswap", "Hs": 3.0, "Tp": 10.0, "direction_deg": 135.0},
          "simulation": {"duration": 3600.0}}
    r = run_batch(sc, {"waves": {"Hs": [1.0, 2.0]}}, vessel=converted, method="spectral", executor=SERIAL)
    assert json.loads(r.attrs["spectral_rao"]) == {"vessel": "data"}
    std = r["eta_std"].sel({"method": "spectral"})
    assert np.allclose(std.sel(Hs=2.0), 2 * std.sel(Hs=1.0), rtol=1e-12)  # linear in Hs
    with pytest.raises(Hydro2VesselError, match="no fitted memory model"):
        run_batch(sc, {"waves": {"Hs": [1.0]}}, vessel=converted, method="time", executor=SERIAL)


# -- criteria and operability --------------------------------------------------------------------
def test_criteria_schema():
    dofs = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]
    c = parse_criteria({"roll_std_deg": 2, "heave_mpm": 1.5, "surge_mean": 3.0}, dofs)
    assert [(x.dof, x.statistic) for x in c] == [("Roll", "eta_std"), ("Heave", "eta_mpm"), ("Surge", "eta_mean")]
    assert c[0].limit == pytest.approx(np.radians(2)) and c[0].describe() == "Roll std <= 2 deg"
    for bad, message in [({"heave_std_deg": 1}, "rotations only"), ({"roll_var": 1}, "use DOF_STATISTIC"),
                         ({"bow_std": 1}, "no DOF 'bow'"), ({"roll_std": -1}, "positive number"),
                         ({"roll_std": "2"}, "positive number")]:
        with pytest.raises(Hydro2VesselError, match=message):
            parse_criteria(bad, dofs, "s.toml")


def test_operability_table_and_weighted_percentage():
    ds, _ = decoupled_box()
    sc = box_scenario(135.0)
    sc["criteria"] = {"heave_std": 0.25, "roll_std_deg": 1.5, "pitch_max_deg": 3.0}
    grid = {"waves": {"Hs": [1.0, 2.0, 3.0], "Tp": [7.0, 11.0], "direction_deg": [180.0, 90.0]},
            "weights": {"dims": ["Hs", "Tp"], "values": [[4, 3], [2, 2], [1, 0]]}, "statistics": {"skip": 600.0}}
    r = run_batch(sc, grid, vessel=ds, method="spectral", executor=SERIAL)
    heave = r["eta_std"].sel(dof="Heave").sel({"method": "spectral"})
    roll = r["eta_std"].sel(dof="Roll").sel({"method": "spectral"})
    assert r["criterion"].values.tolist() == ["heave_std", "roll_std_deg", "pitch_max_deg"]
    passed = r["criterion_pass"].sel({"method": "spectral"})
    assert (passed.sel(criterion="heave_std") == (heave <= 0.25)).all()
    assert (passed.sel(criterion="roll_std_deg") == (roll <= np.radians(1.5))).all()
    assert (passed.sel(criterion="pitch_max_deg") == -1).all()  # the spectral method has no record maximum
    assert (r["operable"] <= 0).all()  # max cannot be evaluated: never 1
    # without the max criterion: the weighted share by hand
    sc["criteria"] = {"heave_std": 0.25, "roll_std_deg": 1.5}
    r = run_batch(sc, grid, vessel=ds, method="spectral", executor=SERIAL)
    weights = np.array([[4, 3], [2, 2], [1, 0]], float)
    for direction in (180.0, 90.0):
        ok = ((heave.sel(direction_deg=direction) <= 0.25) & (roll.sel(direction_deg=direction) <= np.radians(1.5)))
        expected = 100 * (weights * ok.values).sum() / weights.sum()
        got = float(r["operability"].sel(direction_deg=direction).sel({"method": "spectral"}))
        assert got == pytest.approx(expected)
    assert 0 < float(r["operability"].sel(direction_deg=90.0).sel({"method": "spectral"})) < 100


# -- the run as a whole --------------------------------------------------------------------------
def test_a_failing_case_is_reported_and_the_batch_goes_on(tmp_path):
    ds, _ = decoupled_box()
    grid = {"simulation": {"time_step": [0.1, 0.3]}, "waves": {"Tp": [8.0]}}
    r = run_batch(box_scenario(180.0), grid, vessel=ds, method="time", executor=SERIAL)
    status = r["case_status"].values[:, 0].tolist()
    assert status == ["ok", "failed"]
    assert "not a multiple of the time step" in json.loads(r["case_notes"].values[1, 0])[0]
    assert np.isfinite(r["eta_std"].values[0]).all() and np.isnan(r["eta_std"].values[1]).all()
    assert r.attrs["failed_cases"] == 1
    h2v.save(r, tmp_path / "r.nc")
    back = h2v.load(tmp_path / "r.nc")
    assert back["eta_std"].equals(r["eta_std"]) and back["case_status"].values.tolist() == r["case_status"].values.tolist()


def test_bad_grid_values_fail_before_anything_runs():
    ds, _ = decoupled_box()
    with pytest.raises(Hydro2VesselError, match=r"grid point waves.spectrum = jonswapp: \[waves\] spectrum"):
        run_batch(box_scenario(180.0), {"waves": {"spectrum": ["jonswapp"]}}, vessel=ds, executor=SERIAL)


def test_without_dask_the_batch_runs_serially_with_the_same_results(monkeypatch):
    ds, _ = decoupled_box()
    grid = {"waves": {"Tp": [8.0, 10.0]}}
    serial = run_batch(box_scenario(120.0), grid, vessel=ds, method="both", executor=SERIAL)
    for name in ("dask", "distributed"):
        monkeypatch.setitem(sys.modules, name, None)  # 'import dask' raises ImportError
    with pytest.warns(UserWarning, match="dask is not installed"):
        executor = make_executor()
    assert isinstance(executor, SerialExecutor)
    with pytest.raises(Hydro2VesselError, match="--scheduler needs dask"):
        make_executor(scheduler="tcp://127.0.0.1:8786")
    with pytest.warns(UserWarning, match="dask is not installed"):
        fallback = run_batch(box_scenario(120.0), grid, vessel=ds, method="both")
    for name in serial.data_vars:
        assert serial[name].equals(fallback[name]), name


def test_run_case_is_deterministic_and_blas_single_threaded():
    ds, _ = decoupled_box()
    grid = parse_grid({"waves": {"Tp": [8.0]}})
    spec = case_specs(grid, box_scenario(150.0), ("time", "spectral"), {"vessel": "model"})[0]
    assert isinstance(spec, CaseSpec)
    first, second = run_case(spec, ds), run_case(spec, ds)
    for method in ("time", "spectral"):
        for name, value in first["statistics"][method].items():
            assert np.array_equal(value, second["statistics"][method][name], equal_nan=True)


def test_files_the_scenario_names_are_shipped_with_the_case(tmp_path):
    """A particulars file (here: a soft mooring) is read in the client and travels with the case:
    the case runs where the file is not (deleted before the run) and still sees the mooring."""
    ds, _ = decoupled_box()
    (tmp_path / "moor.toml").write_text("[mooring]\nstiffness = [2e5, 2e5, 0.0, 0.0, 0.0, 4e8]\n")
    sc = box_scenario(150.0)
    del sc["mooring"]
    sc["vessel"] = {"particulars": str(tmp_path / "moor.toml")}
    spec = case_specs(parse_grid({"waves": {"Tp": [9.0]}}), sc, ("spectral",), {"vessel": "model"})[0]
    assert list(spec.files) == [("vessel", "particulars")]
    (tmp_path / "moor.toml").unlink()
    moored = run_case(spec, ds)["statistics"]["spectral"]["mean"]
    free = run_batch(box_scenario(150.0, drift="mean") | {"mooring": {}}, {"waves": {"Tp": [9.0]}}, vessel=ds,
                     method="spectral", executor=SERIAL)["eta_mean"].values.ravel()
    assert np.isfinite(moored[0]) and moored[0] < 0  # surge offset (waves towards 150 deg) against the mooring
    assert np.isnan(free[0])  # without it the drift force has nothing to push against


def test_automatic_skip_follows_the_restoring_modes_not_every_memory_pole():
    """simulation.md §9.2: ramp + 5/(zeta omega_n) of the slowest restoring mode. For the fitted
    tanker that is roll (omega_n 0.50 rad/s, zeta about 0.07 with the .frc roll damping): about
    200 s, whatever the memory poles (the FDI route's order-17 surge-heave entry had lightly damped
    ones that would have given ~1300 s; the vf model's slowest memory pole decays in ~70 s)."""
    from hydro2vessel.batch.case import decay_skip
    from hydro2vessel.simulation import scenario
    from hydro2vessel.simulation.setup import build_setup

    sc = scenario.validate({"waves": {"spectrum": "jonswap", "Hs": 3.0, "Tp": 10.0}, "simulation": {"duration": 600.0}})
    setup = build_setup(sc, "", fitted_tanker())
    skip = decay_skip(setup)
    lam = setup.model.eigenvalues()
    slowest_pole = float(np.max(-1.0 / lam[(np.abs(lam.imag) > 1e-6) & (lam.real < 0)].real))
    assert setup.T_ramp + 100.0 < skip < setup.T_ramp + 300.0
    assert skip < setup.T_ramp + 5 * max(slowest_pole, 1.0 / (0.01 * 0.5))  # never the lightly damped bound
