"""The command line: convert/info end to end, errors as FILE:LINE messages, nothing written on
failure, no prompts (stdin closed), --help and --version."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import pytest
from click.testing import CliRunner

import hydro2vessel as h2v
from hydro2vessel.cli import COMMANDS, main

from conftest import ROOT, sample


def run_cli(*args, cwd=None):
    """The real console entry point in a subprocess, stdin closed, progress forced off."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), HYDRO2VESSEL_PROGRESS="0")
    return subprocess.run([sys.executable, "-m", "hydro2vessel", *map(str, args)], cwd=cwd, env=env,
                          stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=120)


def test_convert_and_info_end_to_end(tmp_path):
    out = tmp_path / "tanker.nc"
    result = run_cli("convert", sample("mss-tanker-wamit", "tanker.out"), "-o", out,
                     "--lpp", 246, "--beam", 46, "--draft", 10)
    assert result.returncode == 0, result.stderr
    assert "58 frequencies, 36 headings" in result.stdout
    ds = h2v.load(out)
    assert float(ds.Lpp) == 246 and ds.attrs["reference_point_name"] == "CO"
    info = run_cli("info", out, "--json")
    assert info.returncode == 0, info.stderr
    summary = json.loads(info.stdout)
    assert summary["frequencies"]["count"] == 58 and len(summary["headings_deg"]) == 36
    assert summary["quantities"]["motion_rao"] == "present"
    assert summary["dofs"] == ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]
    text = run_cli("info", out)
    assert "frequencies: 58 from 0.03834 to 5.984 rad/s" in text.stdout
    assert "validation:" in text.stdout


def test_truncated_input_exits_nonzero_with_file_line_and_writes_nothing(tmp_path):
    case = tmp_path / "case"
    shutil.copytree(sample("mss-tanker-wamit"), case)
    text = (case / "tanker.3").read_text()
    (case / "tanker.3").write_text(text[: len(text) // 2 - 17])
    out = tmp_path / "out.nc"
    result = run_cli("convert", case / "tanker.1", "-o", out)
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    line = result.stderr.strip().splitlines()[-1]
    assert line.startswith("error: ") and "tanker.3:" in line and ": expected " in line, line
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["case"]


def test_missing_physical_constant_is_a_clear_error(tmp_path):
    result = run_cli("convert", sample("wecsim-sphere-drift-wamit", "sphere.1"), "-o", tmp_path / "s.nc")
    assert result.returncode == 2 and "give g (CLI --g)" in result.stderr
    ok = run_cli("convert", sample("wecsim-sphere-drift-wamit", "sphere.1"), "-o", tmp_path / "s.nc",
                 "--rho", 1000, "--g", 9.81)
    assert ok.returncode == 0, ok.stderr


def test_unknown_input_and_bad_options():
    runner = CliRunner()
    result = runner.invoke(main, ["convert", str(sample("README.md")), "-o", "x.nc"])
    assert result.exit_code == 2 and "not a file of a known format" in result.output
    result = runner.invoke(main, ["convert", str(sample("mss-tanker-wamit", "tanker.out")), "-o", "x.nc",
                                  "--reference", "1,2"])
    assert result.exit_code == 2 and "three coordinates" in result.output


def test_reader_options_and_reference_point(tmp_path):
    runner = CliRunner()
    out = tmp_path / "cg.nc"
    result = runner.invoke(main, ["convert", str(sample("mss-tanker-wamit", "tanker.out")), "-o", str(out),
                                  "--reference", "cg", "-O", "drift_method=.9"])
    assert result.exit_code == 0, result.output
    ds = h2v.load(out)
    assert ds.attrs["reference_point_name"] == "CG"
    assert list(ds.reference_point.values) == pytest.approx([3.93, 0.0, -2.5])


def test_every_command_has_help_and_version():
    runner = CliRunner()
    assert runner.invoke(main, ["--version"]).output.startswith("hydro2vessel, version ")
    for name in COMMANDS:
        result = runner.invoke(main, [name, "--help"])
        assert result.exit_code == 0 and len(result.output) > 200, name


def test_template_particulars_is_valid(tmp_path):
    runner = CliRunner()
    out = tmp_path / "p.toml"
    assert runner.invoke(main, ["template", "particulars", "-o", str(out)]).exit_code == 0
    from hydro2vessel.particulars import load_particulars
    assert load_particulars(out)["vessel"]["Lpp"] == 246.0
    assert "particulars" in runner.invoke(main, ["template", "list"]).output


def test_several_inputs_must_be_one_case(tmp_path):
    runner = CliRunner()
    ok = runner.invoke(main, ["convert", str(sample("mss-tanker-wamit", "tanker.1")),
                              str(sample("mss-tanker-wamit", "tanker.3")), "-o", str(tmp_path / "a.nc")])
    assert ok.exit_code == 0, ok.output
    bad = runner.invoke(main, ["convert", str(sample("mss-tanker-wamit", "tanker.1")),
                               str(sample("wecsim-rm3-wamit", "rm3.1")), "-o", str(tmp_path / "b.nc")])
    assert bad.exit_code == 2 and "not part of the case" in bad.output
    assert not (tmp_path / "b.nc").exists()
