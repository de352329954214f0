"""The WAMIT ``.out`` summary written next to the numeric files: read back with our WAMIT reader
(which takes gravity, density, length scale, depth, volumes, CB, CG and restoring from it), and
its period tables parsed as BEMIO's readWAMIT does (by the section titles) against the canonical
dataset, to printed precision."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

import hydro2vessel as h2v
from hydro2vessel.formats.wamit import writer

from conftest import fixture_dataset

T6 = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])      # canonical <-> WAMIT axes


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    ds = fixture_dataset("mss-tanker-wamit-bare")
    stem = tmp_path_factory.mktemp("out") / "tanker"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        writer.write(ds, stem, out=True)
    return ds, stem


def test_out_round_trip_through_our_reader(written):
    ds, stem = written
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        back = h2v.read(stem.with_suffix(".out"))
    for key in ("rho", "g", "water_depth"):
        assert float(back[key]) == float(ds[key])
    for name in ("center_of_gravity", "center_of_buoyancy", "displacement_volume", "hydrostatic_stiffness",
                 "added_mass", "radiation_damping", "added_mass_infinite_frequency", "excitation_force",
                 "motion_rao", "mean_drift_force"):
        a, b = back[name].values, ds[name].transpose(*back[name].dims).values
        assert np.allclose(a, b, rtol=2e-6, atol=2e-6 * np.nanmax(np.abs(b))), name


def blocks(text: str, title: str):
    """{period: section text} of every period's section titled ``title``."""
    out = {}
    for part in text.split("Wave period (sec) =")[1:]:
        period = float(part.split()[0])
        if title in part:
            out[period] = re.split(r"\n    [A-Z]", part.split(title, 1)[1])[0]   # up to the next section
    return out


def test_out_tables_are_the_dataset(written):
    """A(I,J)/rho and B(I,J)/(rho w) (L = 1), |X|/(rho g) and its phase, per heading, in WAMIT's axes."""
    ds, stem = written
    text = stem.with_suffix(".out").read_text()
    rho, g = float(ds.rho), float(ds.g)
    omega = ds.omega.values
    radiation = blocks(text, "ADDED-MASS AND DAMPING COEFFICIENTS")
    excitation = blocks(text, "DIFFRACTION EXCITING FORCES AND MOMENTS")
    assert len(radiation) == len(excitation) == omega.size
    for per, body in radiation.items():
        f = int(np.argmin(np.abs(2 * np.pi / omega - per)))
        A = ds.added_mass.isel(forward_speed=0, omega=f).values * np.outer(T6, T6) / rho
        B = ds.radiation_damping.isel(forward_speed=0, omega=f).values * np.outer(T6, T6) / (rho * omega[f])
        for i, j, a, b in re.findall(r"^\s+(\d)\s+(\d)\s+(\S+)\s+(\S+)\s*$", body, re.MULTILINE):
            i, j = int(i) - 1, int(j) - 1
            assert np.isclose(float(a), A[i, j], rtol=1e-6, atol=1e-6 * np.abs(A).max())
            assert np.isclose(float(b), B[i, j], rtol=1e-6, atol=1e-6 * np.abs(B).max())
    per = sorted(excitation)[20]
    f = int(np.argmin(np.abs(2 * np.pi / omega - per)))
    for heading, rows in re.findall(r"Wave Heading \(deg\) :\s*(\S+)\s*\n\n[^\n]*\n\n((?:\s+\d\s+\S+\s+\S+\n)+)",
                                    excitation[per]):
        beta = np.mod(-np.radians(float(heading)), 2 * np.pi)           # WAMIT's heading -> canonical
        F = ds.excitation_force.isel(forward_speed=0, omega=f).sel(wave_direction=beta, method="nearest").values * T6
        for i, mod, pha in re.findall(r"(\d)\s+(\S+)\s+(\S+)", rows):
            x = F[int(i) - 1] / (rho * g)                                 # L = 1
            assert np.isclose(float(mod), abs(x), rtol=1e-6, atol=1e-6 * np.abs(F).max() / (rho * g))
            if abs(x) > 1e-3 * np.abs(F).max() / (rho * g):
                assert abs(np.angle(np.exp(1j * (np.radians(float(pha)) - np.angle(x))))) < 1e-3


def test_cli_exports_a_fitted_dataset_with_out(tmp_path):
    """A fitted dataset exports to WAMIT (the model and the fit's companion variables dropped,
    with a warning) and, with --out, gets its .out; it used to stop at the fit's
    added_mass_infinite_frequency_of_source (exit 2)."""
    from click.testing import CliRunner

    from hydro2vessel.cli import main

    from conftest import fitted_dataset

    h2v.save(fitted_dataset("wecsim-cylinder-wamit"), tmp_path / "fitted.nc")
    result = CliRunner().invoke(main, ["export", "wamit", str(tmp_path / "fitted.nc"), "-o", str(tmp_path / "c"),
                                       "--out"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "c.out").exists() and (tmp_path / "c.1").exists()
