"""Scenario files, the ``simulate`` command and the output dataset (simulation.md §8)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tomllib

import numpy as np
import pytest
from click.testing import CliRunner

import hydro2vessel as h2v
from hydro2vessel.cli import main
from hydro2vessel.errors import Hydro2VesselError
from hydro2vessel.simulation import scenario, simulate
from simhelpers import fitted_tanker

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


@pytest.fixture(scope="module")
def vessel_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("vessel") / "tanker_fitted.nc"
    h2v.save(fitted_tanker(), path)
    return path


def test_template_is_valid_and_documents_every_key():
    runner = CliRunner()
    result = runner.invoke(main, ["template", "scenario"])
    assert result.exit_code == 0
    data = tomllib.loads(result.output)
    resolved = scenario.validate(data, "template")
    text = result.output
    for section, keys in scenario.SCHEMA.items():
        assert f"[{section}]" in text
        for key in keys:
            assert key in text, f"[{section}] {key} is not documented in the template"
    assert resolved["simulation"]["integrator"] == "auto"


def test_scenario_errors_name_the_file_and_key(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('[waves]\nspectrum = "jonswap"\nHS = 3.0\n')
    data, _ = scenario.load(path)
    with pytest.raises(Hydro2VesselError, match=r"bad.toml: \[waves\] has no key\(s\) \['HS'\]"):
        scenario.validate(data, str(path))
    with pytest.raises(Hydro2VesselError, match=r"\[simulation\] duration must be a number"):
        scenario.validate({"simulation": {"duration": "long"}})
    with pytest.raises(Hydro2VesselError, match="must be one of"):
        scenario.validate({"simulation": {"integrator": "euler"}})
    with pytest.raises(Hydro2VesselError, match="unknown section"):
        scenario.validate({"sea": {}})
    path.write_text("[waves\n")
    with pytest.raises(Hydro2VesselError, match="not valid TOML"):
        scenario.load(path)


def test_angles_overrides_and_round_trip():
    sc = scenario.validate(scenario.apply_overrides({"waves": {"direction_from_deg": 0.0}},
                                                    ["waves.Hs=4.5", "controller.setpoint=[1, 2, 0.5]",
                                                     "waves.spectrum=jonswap"]))
    assert sc["waves"]["direction"] == pytest.approx(np.pi)  # waves from north travel south
    assert sc["waves"]["Hs"] == 4.5 and sc["waves"]["spectrum"] == "jonswap"
    assert sc["controller"]["setpoint"] == [1, 2, 0.5]
    raw = {"waves": {"spectrum": "regular", "omega": 0.5}, "simulation": {"seed": 3, "position": [1.0, 2.0]}}
    assert tomllib.loads(scenario.dumps(raw)) == raw


def test_output_dataset_units_attributes_and_netcdf(tmp_path):
    sc = {"waves": {"spectrum": "jonswap", "Hs": 2.0, "Tp": 9.0, "n_frequencies": 200},
          "simulation": {"duration": 60.0, "time_step": 0.1, "output_interval": 0.5, "save_memory_states": True}}
    run = simulate(sc, vessel=fitted_tanker())
    assert run.sizes["time"] == 121 and run["time"].values[-1] == pytest.approx(60.0)
    for name in ("eta", "nu", "nu_dot", "wave_elevation", "tau_wave1", "tau_drift", "tau_memory",
                 "tau_added_mass_infinite_frequency", "tau_viscous", "tau_restoring", "tau_moor", "tau_ext",
                 "x_memory", "component_omega", "component_amplitude", "component_phase", "component_direction",
                 "component_wavenumber"):
        assert name in run, name
        assert run[name].attrs.get("units"), name
    for key in ("scenario", "seed", "integrator", "time_step", "output_interval", "ramp_time", "duration",
                "kinematics", "hydro2vessel_version", "vessel_dataset_sha256", "memory_model_sha256",
                "waves_spectrum", "waves_Hs", "waves_frequency_method", "step_guidance"):
        assert key in run.attrs, key
    assert json.loads(run.attrs["step_guidance"])["method"] == "exact"
    # Newton's second law closes: M_RB nu_dot = sum of all loads (including -A_inf nu_dot)
    M = fitted_tanker()["inertia_matrix"].values
    total = sum(run[name].values for name in run.data_vars if name.startswith("tau_"))
    np.testing.assert_allclose(run["nu_dot"].values @ M.T, total, rtol=1e-8, atol=1e-6 * np.abs(total).max())
    path = tmp_path / "run.nc"
    h2v.save(run, path)
    back = h2v.load(path)
    np.testing.assert_array_equal(back["eta"].values, run["eta"].values)
    assert back.attrs["scenario"] == run.attrs["scenario"]


def test_simulate_command(tmp_path, vessel_file):
    scenario_path = tmp_path / "scenario.toml"
    runner = CliRunner()
    assert runner.invoke(main, ["template", "scenario", "-o", str(scenario_path)]).exit_code == 0
    out = tmp_path / "run.nc"
    csv_path = tmp_path / "run.csv"
    result = runner.invoke(main, ["simulate", str(scenario_path), "-o", str(out), "--vessel", str(vessel_file),
                                  "--duration", "30", "--seed", "5", "--set", "waves.spectrum=jonswap",
                                  "--set", "waves.Hs=2.5", "--set", "waves.Tp=9.0", "--csv", str(csv_path)])
    assert result.exit_code == 0, result.output
    assert "wrote" in result.output
    run = h2v.load(out)
    text = tomllib.loads(run.attrs["scenario"])
    assert text["waves"]["Hs"] == 2.5 and text["simulation"]["seed"] == 5 and text["simulation"]["duration"] == 30
    assert run.attrs["seed"] == 5
    header = csv_path.read_text().splitlines()[0].split(",")
    assert header[0] == "time_s" and "eta_Heave" in header and "wave_elevation_earth_origin" in header
    # a user error is one line on stderr and exit code 2, no traceback, no output file
    bad = tmp_path / "bad.toml"
    bad.write_text("[vessel]\nfile = 'missing.nc'\n")
    result = subprocess.run([sys.executable, "-m", "hydro2vessel", "simulate", str(bad), "-o",
                             str(tmp_path / "no.nc")], capture_output=True, text=True,
                            env={**os.environ, "PYTHONPATH": ROOT})
    assert result.returncode == 2 and "error:" in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "no.nc").exists()


def test_no_memory_model_is_a_clear_error():
    plain = h2v.read(os.path.join(ROOT, "sample_data", "mss-tanker-wamit", "tanker.out"))
    with pytest.raises(Hydro2VesselError, match="fitted radiation model"):
        simulate({"simulation": {"duration": 10.0}}, vessel=plain)


def test_wind_and_mooring_from_the_particulars_file(tmp_path):
    path = tmp_path / "particulars.toml"
    path.write_text('[vessel]\nLpp = 246.0\n[wind]\nfrontal_area = 1000.0\nlateral_area = 4000.0\n'
                    '[mooring]\nstiffness = [1e6, 1e6, 0, 0, 0, 1e10]\n')
    sc = {"vessel": {"particulars": str(path), "viscous_defaults": True},
          "wind": {"speed": 15.0, "direction_deg": 270.0}, "simulation": {"duration": 20.0, "time_step": 0.5}}
    run = simulate(sc, vessel=fitted_tanker())
    assert run["tau_wind"].values[0, 1] == pytest.approx(0.5 * 1.225 * 15.0**2 * 4000.0 * -0.9, rel=1e-3)
    assert np.abs(run["tau_moor"].values).max() > 0
    path.write_text("[wind]\nfrontal_are = 1000.0\n")
    with pytest.raises(Hydro2VesselError, match=r"particulars.toml: \[wind\] has no key"):
        simulate(sc, vessel=fitted_tanker())
