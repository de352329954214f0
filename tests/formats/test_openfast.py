"""The OpenFAST HydroDyn export: ``STEM.ss`` read back by a reader written from HydroDyn's
``SS_Rad_Init`` (title, enabled-DOF flags, state count, states per DOF, A, B, C), its kernel
against the fitted K(i w) in HydroDyn's frame and sign, on every fixture's fit; the WAMIT set
next to it; the CLI's refusal of an unfitted dataset and its --fit."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

import hydro2vessel as h2v
from hydro2vessel.cli import main
from hydro2vessel.errors import ExportError
from hydro2vessel.fitting.statespace import frequency_response, radiation_state_space
from hydro2vessel.formats.openfast import writer

from conftest import FIXTURE_CASES, NOT_FITTED, fitted_dataset, fixture_dataset

FITTED = [name for name in FIXTURE_CASES if name not in NOT_FITTED]
# canonical (x forward, y starboard, z down) -> HydroDyn's (WAMIT's: x forward, y port, z up)
T6 = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])


def read_ss(text: str, n_bodies: int = 1) -> dict:
    """HydroDyn's reading of a .ss file (SS_Rad_Init): line 1 a title; line 2 the 6 NBody
    enabled-DOF flags; line 3 the number of states N; line 4 the 6 NBody states per DOF, summing
    to N; then N rows of A, N rows of B (6 NBody columns), 6 NBody rows of C; nothing else."""
    lines = text.splitlines()
    ndof = 6 * n_bodies
    flags = [int(v) for v in lines[1].split()[:ndof]]
    n = int(lines[2].split()[0])
    per_dof = [int(v) for v in lines[3].split()[:ndof]]
    assert sum(per_dof) == n and len(lines) == 4 + 2 * n + ndof       # HydroDyn's two checks
    rows = [np.array(line.split(), float) for line in lines[4:]]
    A, B, C = np.array(rows[:n]), np.array(rows[n:2 * n]), np.array(rows[2 * n:])
    assert A.shape == (n, n) and B.shape == (n, ndof) and C.shape == (ndof, n)
    return {"title": lines[0], "flags": flags, "per_dof": per_dof, "A": A, "B": B, "C": C}


@pytest.mark.parametrize("name", FITTED)
def test_ss_of_every_fit_gives_the_kernel_in_hydrodyn_frame(name):
    """y = C x is HydroDyn's radiation force F_Rdtn: -K * v, in WAMIT's axes, within 1e-9 of each
    entry's scale; HydroDyn keeps DOF j's states for an enabled DOF j, so states driven by j's
    velocity are its block (no state is driven by another DOF's velocity)."""
    ds = fitted_dataset(name)
    ss = read_ss(writer.ss_text(ds))
    assert ss["flags"] == [1] * 6
    start = np.cumsum([0] + ss["per_dof"])
    for j in range(6):
        outside = np.ones(ss["A"].shape[0], bool)
        outside[start[j]:start[j + 1]] = False
        assert not np.any(ss["B"][outside, j]) and not np.any(ss["A"][np.ix_(~outside, outside)])
    omega = ds.omega.values
    K = frequency_response(*radiation_state_space(ds), omega)
    theirs = frequency_response(ss["A"], ss["B"], ss["C"], omega)
    peak = np.abs(K).max(axis=0)
    scale = np.sqrt(np.outer(np.diag(peak), np.diag(peak))) + 1e-300
    expected = -(T6[:, None] * K * T6[None, :])
    assert (np.abs(theirs - expected).max(axis=0) <= 1e-9 * scale).all()
    # negative control: the canonical frame and sign are far from it
    assert np.abs(theirs - K).max() > 0.5 * np.abs(K).max()


def test_openfast_set_with_the_fits_added_mass(tmp_path):
    """STEM.1 .3 .hst ... and STEM.ss together; the .1's A(inf) line is the A(inf) the model was
    fitted with (read back with the WAMIT reader)."""
    ds = fitted_dataset("wecsim-cylinder-wamit")
    writer.write(ds, tmp_path / "cyl")
    assert {p.suffix for p in tmp_path.iterdir()} >= {".1", ".3", ".hst", ".ss"}
    back = h2v.read(tmp_path / "cyl.1", rho=float(ds.rho), g=float(ds.g))
    fitted = ds.added_mass_infinite_frequency.isel(forward_speed=0).values
    got = back.added_mass_infinite_frequency.isel(forward_speed=0).values
    assert np.allclose(got, fitted, rtol=1e-6, atol=1e-6 * np.abs(fitted).max())


def test_refusals_and_cli(tmp_path):
    plain = fixture_dataset("wecsim-cylinder-wamit")
    with pytest.raises(ExportError, match="hydro2vessel fit"):
        writer.write(plain, tmp_path / "x")
    assert not list(tmp_path.iterdir())
    h2v.save(plain, tmp_path / "plain.nc")
    runner = CliRunner()
    result = runner.invoke(main, ["export", "openfast", str(tmp_path / "plain.nc"), "-o", str(tmp_path / "a")])
    assert result.exit_code == 2 and "--fit" in result.output and not (tmp_path / "a.ss").exists()
    result = runner.invoke(main, ["export", "openfast", str(tmp_path / "plain.nc"), "-o", str(tmp_path / "a"), "--fit"])
    assert result.exit_code == 0, result.output
    assert read_ss((tmp_path / "a.ss").read_text())["flags"] == [1] * 6


def test_a_fit_that_misses_its_target_exits_1_with_the_files_written(tmp_path, monkeypatch):
    """``--fit`` whose fit does not meet its target (flagged as hydro2vessel fit flags it): the files
    are written, the terminal says so, exit status 1 (as 'hydro2vessel fit')."""
    from hydro2vessel import fitting

    fitted = fitted_dataset("wecsim-cylinder-wamit").copy()
    fitted.attrs["radiation_model_converged"] = "0"
    monkeypatch.setattr(fitting, "fit", lambda ds, **_: fitted)
    h2v.save(fixture_dataset("wecsim-cylinder-wamit"), tmp_path / "plain.nc")
    result = CliRunner().invoke(main, ["export", "openfast", str(tmp_path / "plain.nc"), "-o", str(tmp_path / "a"),
                                       "--fit"])
    assert result.exit_code == 1, result.output
    assert "did not meet its target" in result.output and (tmp_path / "a.ss").exists()
