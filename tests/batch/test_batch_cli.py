"""The ``batch`` command: grid runs, convert and fit over many inputs, the grid template,
progress on a terminal and silence when piped (issue 8)."""

from __future__ import annotations

import csv
import os
import shutil
import subprocess
import sys
import tomllib

import numpy as np
import pytest
from click.testing import CliRunner

import hydro2vessel as h2v
from hydro2vessel import fitting
from hydro2vessel.batch.grid import STATISTICS, parse_grid
from hydro2vessel.cli import main
from batchhelpers import decoupled_box
from conftest import ROOT, sample
from simhelpers import fitted_tanker

SCENARIO = """[vessel]
file = "vessel.nc"
[simulation]
duration = 900.0
time_step = 0.1
output_interval = 0.5
[waves]
spectrum = "jonswap"
Hs = 2.0
Tp = 9.0
direction_deg = 150.0
mooring = "ignored"
[criteria]
heave_std = 0.3
roll_std_deg = 2.0
"""
GRID = """waves.Hs = [1.0, 3.0]
waves.Tp = [7.0, 11.0]
[weights]
dims = ["Hs", "Tp"]
values = [[2, 1], [1, 0]]
[statistics]
skip = 300.0
"""


@pytest.fixture(scope="module")
def case_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("batch")
    ds, _ = decoupled_box()
    h2v.save(ds, folder / "vessel.nc")
    (folder / "scenario.toml").write_text(SCENARIO.replace('mooring = "ignored"\n', ""))
    (folder / "grid.toml").write_text(GRID)
    return folder


def run_cli(*args, cwd=None, progress=None):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    env.pop("HYDRO2VESSEL_PROGRESS", None)
    if progress is not None:
        env["HYDRO2VESSEL_PROGRESS"] = progress
    return subprocess.run([sys.executable, "-m", "hydro2vessel", *map(str, args)], cwd=cwd, env=env,
                          stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=300)


def test_grid_template_is_valid_and_documented():
    result = CliRunner().invoke(main, ["template", "grid"])
    assert result.exit_code == 0
    data = tomllib.loads(result.output)
    grid = parse_grid(data, "template")
    assert grid.names == ["Hs", "Tp", "direction_deg"] and grid.weights
    for key in STATISTICS:
        assert key in result.output
    for word in ("seed", "[criteria]", "roll_std_deg", "[[weights]]", "vessel.file"):
        assert word in result.output


def test_batch_run_writes_results_and_reports_operability(case_folder):
    out = case_folder / "results.nc"
    result = CliRunner().invoke(main, ["batch", str(case_folder / "scenario.toml"), "--grid",
                                       str(case_folder / "grid.toml"), "-o", str(out), "--method", "both",
                                       "--serial"])
    assert result.exit_code == 0, result.output
    assert "4 cases (2 Hs x 2 Tp), methods time spectral, 0 failed" in result.output
    assert "operability (%, weighted over Hs Tp):" in result.output
    r = h2v.load(out)
    assert r["eta_std"].dims == ("Hs", "Tp", "method", "dof")
    expected = 100 * (np.array([[2, 1], [1, 0]]) * (r["operable"].sel({"method": "time"}).values == 1)).sum() / 4
    assert float(r["operability"].sel({"method": "time"})) == pytest.approx(expected)
    assert f"time: {expected:.1f}" in result.output
    explicit = CliRunner().invoke(main, ["batch", "run", str(case_folder / "scenario.toml"), "--grid",
                                         str(case_folder / "grid.toml"), "-o", str(case_folder / "again.nc"),
                                         "--serial", "--set", "waves.Tp=9.5"])
    assert explicit.exit_code == 0, explicit.output


def test_batch_run_failures_exit_1_after_writing(case_folder, tmp_path):
    (tmp_path / "grid.toml").write_text('simulation.time_step = [0.1, 0.3]\n')
    scenario = SCENARIO.replace('mooring = "ignored"\n', "").replace('file = "vessel.nc"', f'file = "{case_folder / "vessel.nc"}"')
    (tmp_path / "scenario.toml").write_text(scenario)
    result = CliRunner().invoke(main, ["batch", str(tmp_path / "scenario.toml"), "--grid",
                                                       str(tmp_path / "grid.toml"), "-o", str(tmp_path / "r.nc"),
                                                       "--serial"])
    assert result.exit_code == 1
    assert "1 failed" in result.stdout and "failed: simulation.time_step = 0.3: output_interval" in result.stderr
    assert (tmp_path / "r.nc").exists()


def test_batch_run_input_errors_are_one_line(case_folder):
    bad = case_folder / "bad_scenario.toml"
    bad.write_text(SCENARIO)
    result = CliRunner().invoke(main, ["batch", str(bad), "--grid", str(case_folder / "grid.toml"),
                                                       "-o", str(case_folder / "x.nc"), "--serial"])
    assert result.exit_code == 2
    assert result.stderr.strip().splitlines()[-1].startswith("error: grid point waves.Hs = 1.0, waves.Tp = 7.0: "
                                                              "[waves] has no key(s) ['mooring']")
    both = CliRunner().invoke(main, ["batch", str(case_folder / "scenario.toml"), "--grid",
                                     str(case_folder / "grid.toml"), "-o", "x.nc", "--serial", "--scheduler", "tcp://x:1"])
    assert both.exit_code == 2 and "exclude each other" in both.output


def test_batch_run_on_two_workers_is_quiet_when_piped_and_shows_progress_on_a_terminal(case_folder):
    pytest.importorskip("distributed")
    piped = run_cli("batch", "scenario.toml", "--grid", "grid.toml", "-o", "piped.nc", "--workers", "2",
                    cwd=case_folder)
    assert piped.returncode == 0, piped.stderr
    assert "LocalCluster, 2 worker(s)" in piped.stdout
    assert "\r" not in piped.stderr and "batch [" not in piped.stderr
    serial = h2v.load(case_folder / "results.nc") if (case_folder / "results.nc").exists() else None
    terminal = run_cli("batch", "scenario.toml", "--grid", "grid.toml", "-o", "terminal.nc", "--serial",
                       cwd=case_folder, progress="1")
    assert terminal.returncode == 0, terminal.stderr
    assert "batch [" in terminal.stderr and "4/4" in terminal.stderr
    one, two = h2v.load(case_folder / "piped.nc"), h2v.load(case_folder / "terminal.nc")
    for name in ("eta_mean", "eta_std", "eta_max", "eta_mpm", "eta_tz", "case_seed"):
        assert one[name].values.tobytes() == two[name].values.tobytes(), name
    if serial is not None:
        assert serial["eta_std"].sel({"method": "time"}).values.tobytes() == one["eta_std"].sel({"method": "time"}).values.tobytes()


@pytest.fixture(scope="module")
def wamit_cases(tmp_path_factory):
    """cases/a, cases/b: the tanker; cases/c: the tanker with a truncated .3 file."""
    root = tmp_path_factory.mktemp("cases")
    for name in ("a", "b", "c"):
        shutil.copytree(sample("mss-tanker-wamit"), root / "cases" / name, ignore=shutil.ignore_patterns("mss-reference"))
    broken = root / "cases" / "c" / "tanker.3"
    text = broken.read_text()
    broken.write_text(text[: len(text) // 2 - 17])
    return root


def test_batch_convert_many_cases_one_output_each_and_a_summary(wamit_cases):
    root = wamit_cases
    particulars = str(sample("mss-tanker-wamit", "particulars.toml"))
    result = CliRunner().invoke(main, ["batch", "convert", str(root / "cases" / "*" / "tanker.out"), "-o",
                                       str(root / "out"), "--particulars", particulars, "--serial"])
    assert result.exit_code == 1, result.output  # one case failed
    assert "2 of 3 case(s) written" in result.output
    assert sorted(p.name for p in (root / "out").iterdir()) == ["a.nc", "b.nc", "summary.csv"]
    rows = list(csv.DictReader(open(root / "out" / "summary.csv", encoding="utf-8")))
    assert [(r["case"], r["status"]) for r in rows] == [("a", "ok"), ("b", "ok"), ("c", "failed")]
    assert "tanker.3:" in rows[2]["message"] and "expected" in rows[2]["message"]
    assert "58 frequencies, 36 headings" in rows[0]["message"]
    direct = h2v.read(sample("mss-tanker-wamit", "tanker.out"), particulars=particulars)
    converted = h2v.load(root / "out" / "a.nc")
    for name in ("added_mass", "radiation_damping", "excitation_force", "hydrostatic_stiffness"):
        assert np.array_equal(converted[name].values, direct[name].values, equal_nan=True), name
    # a folder of cases gives the same cases
    folder = CliRunner().invoke(main, ["batch", "convert", str(root / "cases"), "-o", str(root / "out2"),
                                       "--particulars", particulars, "--serial"])
    assert folder.exit_code == 1
    assert sorted(p.name for p in (root / "out2").iterdir()) == ["a.nc", "b.nc", "summary.csv"]


def test_batch_fit_runs_the_fit_on_every_input_and_reports_failures(tmp_path):
    """`batch fit` over a glob: one fitted file per input, identical to fitting.fit of that input;
    an unreadable input is reported (exit code 1) without stopping the others."""
    tanker = h2v.read(sample("mss-tanker-wamit", "tanker.out"),
                      particulars=sample("mss-tanker-wamit", "particulars.toml"))
    cylinder = h2v.read(sample("capytaine-cylinder", "cylinder.nc"))
    h2v.save(tanker, tmp_path / "one.nc")
    h2v.save(cylinder, tmp_path / "two.nc")
    (tmp_path / "broken.nc").write_text("not netCDF")
    result = CliRunner().invoke(main, ["batch", "fit", str(tmp_path / "*.nc"), "-o", str(tmp_path / "fits"),
                                       "--serial"])
    assert result.exit_code == 1, result.output
    assert sorted(p.name for p in (tmp_path / "fits").iterdir()) == ["one.nc", "summary.csv", "two.nc"]
    assert "broken" in result.output and "not a readable netCDF file" in result.output
    for name in ("one", "two"):
        fitted = h2v.load(tmp_path / "fits" / f"{name}.nc")
        direct = fitting.fit(h2v.load(tmp_path / f"{name}.nc"))
        np.testing.assert_array_equal(fitted["radiation_model_C"].values, direct["radiation_model_C"].values)
        np.testing.assert_array_equal(fitted["radiation_model_A"].values, direct["radiation_model_A"].values)


def test_tanker_scenario_template_runs_as_a_batch_scenario(tmp_path):
    """The scenario template with a [criteria] section is accepted by simulate and batch alike."""
    text = CliRunner().invoke(main, ["template", "scenario"]).output
    text = text.replace("# roll_std_deg = 2.0", "roll_std_deg = 2.0")
    text = text.replace('spectrum = "none" ', 'spectrum = "jonswap"\nHs = 2.0\nTp = 9.0\n#')
    text = text.replace("duration = 600.0", "duration = 300.0")
    (tmp_path / "scenario.toml").write_text(text)
    h2v.save(fitted_tanker(), tmp_path / "vessel.nc")
    (tmp_path / "grid.toml").write_text("waves.Hs = [1.0]\n[statistics]\nskip = 100.0\n")
    sim = CliRunner().invoke(main, ["simulate", str(tmp_path / "scenario.toml"), "-o", str(tmp_path / "run.nc")])
    assert sim.exit_code == 0, sim.output
    result = CliRunner().invoke(main, ["batch", str(tmp_path / "scenario.toml"), "--grid", str(tmp_path / "grid.toml"),
                                       "-o", str(tmp_path / "r.nc"), "--serial", "--method", "spectral"])
    assert result.exit_code == 0, result.output
    assert h2v.load(tmp_path / "r.nc")["criterion"].values.tolist() == ["roll_std_deg"]
