"""Outputs never overwrite an input of the same command; ``-o -`` writes to standard output where
the format allows it (issue 16)."""

from __future__ import annotations

import hashlib
import io
import shutil

import pytest
from click.testing import CliRunner

import hydro2vessel as h2v
from hydro2vessel.cli import _common, main

from conftest import fixture_dataset, sample


def _digests(folder):
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture
def tanker_case(tmp_path):
    case = tmp_path / "case"
    shutil.copytree(sample("mss-tanker-wamit"), case, ignore=shutil.ignore_patterns("mss-reference"))
    return case


def test_convert_onto_any_file_of_the_case_refuses_and_leaves_it_byte_identical(tanker_case):
    before = _digests(tanker_case)
    runner = CliRunner()
    # every file the reader consumes, and the particulars file (demo_scenario.toml is no input of convert)
    targets = [p for p in sorted(tanker_case.iterdir()) if p.is_file() and p.name != "demo_scenario.toml"]
    assert {p.suffix for p in targets} >= {".out", ".1", ".3", ".4", ".9", ".hst", ".frc", ".pot", ".cfg", ".toml"}
    for target in targets:
        for entry in ("tanker.out", "tanker.1"):
            result = runner.invoke(main, ["convert", str(tanker_case / entry), "-o", str(target),
                                          "--particulars", str(tanker_case / "particulars.toml")])
            assert result.exit_code == 2, (entry, target.name, result.output)
            assert "is an input of 'hydro2vessel convert'" in result.output and "left as it was" in result.output
    # also through another spelling of the path, and the same file given as input and output
    odd = tanker_case / ".." / "case" / "." / "tanker.1"
    result = runner.invoke(main, ["convert", str(tanker_case / "tanker.out"), "-o", str(odd)])
    assert result.exit_code == 2
    assert _digests(tanker_case) == before
    # negative control: a new name in the same folder is written
    result = runner.invoke(main, ["convert", str(tanker_case / "tanker.out"), "-o", str(tanker_case / "tanker.nc")])
    assert result.exit_code == 0, result.output
    assert (tanker_case / "tanker.nc").exists()


def test_convert_onto_a_file_of_a_veres_run_given_by_its_folder(tmp_path):
    run = tmp_path / "run"
    shutil.copytree(sample("mss-supply-shipx"), run, ignore=shutil.ignore_patterns("mss-reference"))
    before = _digests(run)
    for name in ("input.re1", "input.hyd", "input.re7"):
        result = CliRunner().invoke(main, ["convert", str(run), "-o", str(run / name)])
        assert result.exit_code == 2 and "is an input" in result.output, (name, result.output)
    assert _digests(run) == before


def test_outputs_of_other_commands_never_overwrite_their_inputs(tmp_path):
    vessel = tmp_path / "vessel.nc"
    h2v.save(fixture_dataset("capytaine-cylinder"), vessel)
    (tmp_path / "scenario.toml").write_text(f'[vessel]\nfile = "{vessel}"\n')
    before = _digests(tmp_path)
    runner = CliRunner()
    cases = [
        (["fit", str(vessel), "-o", str(vessel)], "is an input of 'hydro2vessel fit'"),
        (["fit", str(vessel), "-o", str(tmp_path / "f.nc"), "--report", str(tmp_path / "f.nc")], "the same file as -o"),
        (["plot", "rao", str(vessel), "-o", str(vessel)], "is an input"),
        (["report", str(vessel), "-o", str(vessel)], "is an input"),
        (["export", "capytaine", str(vessel), "-o", str(vessel)], "is an input"),
        (["export", "mss", str(vessel), "-o", str(tmp_path / "v.mat"), "--abc", str(tmp_path / "v.mat")],
         "the same file as -o"),
        (["simulate", str(tmp_path / "scenario.toml"), "-o", str(tmp_path / "scenario.toml")], "is an input"),
        (["simulate", str(tmp_path / "scenario.toml"), "-o", str(vessel)], "is an input"),  # the scenario's vessel
        (["batch", "fit", str(vessel), "-o", str(tmp_path)], "is an input of 'hydro2vessel batch fit'"),
    ]
    for argv, message in cases:
        result = runner.invoke(main, argv)
        assert result.exit_code == 2 and message in result.output, (argv, result.output)
    assert _digests(tmp_path) == before


def test_dash_writes_netcdf_and_png_to_standard_output(tmp_path):
    runner = CliRunner()
    result = runner.invoke(main, ["convert", str(sample("capytaine-cylinder", "cylinder.nc")), "-o", "-"])
    assert result.exit_code == 0, result.stderr
    assert result.stdout_bytes[:4] == b"\x89HDF"          # netCDF-4 bytes, nothing else on stdout
    assert "wrote standard output" in result.stderr
    (tmp_path / "piped.nc").write_bytes(result.stdout_bytes)
    piped, direct = h2v.load(tmp_path / "piped.nc"), fixture_dataset("capytaine-cylinder")
    assert piped["added_mass"].equals(direct["added_mass"])
    assert not (tmp_path / "-").exists() and not (tmp_path.parent / "-").exists()
    result = runner.invoke(main, ["plot", "coefficients", str(tmp_path / "piped.nc"), "-o", "-", "--dof", "Heave"])
    assert result.exit_code == 0 and result.stdout_bytes[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("argv, reason", [
    (["export", "wamit", "IN", "-o", "-"], "WAMIT's format is a set of files"),
    (["batch", "convert", "IN", "-o", "-"], "one file per case"),
])
def test_dash_is_refused_where_the_format_cannot_go_to_standard_output(argv, reason):
    argv = [str(sample("capytaine-cylinder", "cylinder.nc")) if a == "IN" else a for a in argv]
    result = CliRunner().invoke(main, argv)
    assert result.exit_code == 2 and reason in result.output, result.output


def test_binary_output_is_not_written_to_a_terminal(monkeypatch):
    class Terminal(io.BytesIO):
        def isatty(self):
            return True

    monkeypatch.setattr(_common, "_binary_stdout", lambda: Terminal())
    result = CliRunner().invoke(main, ["convert", str(sample("capytaine-cylinder", "cylinder.nc")), "-o", "-"])
    assert result.exit_code == 2 and "not to a terminal" in result.output
