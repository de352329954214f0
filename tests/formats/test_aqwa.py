"""AQWA .AH1 and .LIS import (formats/aqwa.md)."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from scipy.optimize import brentq

import hydro2vessel as h2v
from hydro2vessel import physics
from hydro2vessel.errors import FormatError
from hydro2vessel.formats.aqwa import reader as aqwa

from conftest import sample
from fuzzing import check_outcome, mutants

AH1 = sample("wecsim-cylinder", "aqwa", "cylinder.AH1")
LIS = sample("wecsim-cylinder", "aqwa", "cylinder.LIS")
RADIUS = 0.35


@pytest.fixture(scope="module")
def cylinder():
    with pytest.warns(aqwa.AqwaWarning, match="placeholder inertia"):
        return h2v.read(AH1)


def test_ah1(cylinder):
    ds = cylinder
    assert ds.sizes["omega"] == 50 and ds["omega"].values[0] == 0.04
    # directions -180, 0, 180 deg: the duplicate is kept once; AQWA's 180 is canonical pi
    np.testing.assert_allclose(ds["wave_direction"].values, [0.0, np.pi])
    assert "dropped 1 duplicate heading" in ds.attrs["history"]
    assert (float(ds["water_depth"]), float(ds["rho"]), float(ds["g"])) == (3.0, 1025.0, 9.807)
    assert ds.attrs["source_code"] == "AQWA" and ds.attrs["source_version"] == "2020 R1"
    # the placeholder inertia is kept (AQWA used it) but flagged
    M = ds["inertia_matrix"].values
    assert M[3, 3] == M[0, 0] == 247.77
    assert "placeholder" in ds.attrs["inertia_matrix_source"] and "placeholder" in ds.attrs["history"]
    # the 0.001 and 100 rad/s matrices are the limits, with where they come from
    assert ds.attrs["added_mass_zero_frequency_source"] == "computed at 0.001 rad/s (AQWA ADDEDMASS_LF)"
    assert ds["added_mass_infinite_frequency"].sel(influenced_dof="Heave", radiating_dof="Heave").item() == 85.189
    # FORCERAO amplitude and phase (deg), conjugated: heave at 0.04 rad/s, AQWA 180 deg
    X = ds["excitation_force"].isel(forward_speed=0).sel(wave_direction=np.pi, omega=0.04)
    assert complex(X.sel(influenced_dof="Heave")) == pytest.approx(-3859.1 * np.exp(-1j * np.radians(-0.00)), rel=1e-9)
    # coefficients about the CoG, which is the origin here; one phase reference (the origin)
    np.testing.assert_array_equal(ds["reference_point"].values, [0, 0, 0])
    assert not [f for f in h2v.validate(ds) if f.level == "error"]


def test_lis_split_and_raos(cylinder):
    ds = cylinder
    X, FK, D = (ds[n].values for n in ("excitation_force", "Froude_Krylov_force", "diffraction_force"))
    # FK + diffraction (LIS, 3 significant digits) = FORCERAO (AH1): within the listing's precision
    scale = np.abs(X).max(axis=(0, 1, 2))
    assert np.max(np.abs(FK + D - X) / scale) < 1e-2
    # the LIS RAOs are the solution of AQWA's own equation of motion with the file's
    # coefficients (its placeholder inertia included): checks the conjugation of forces and RAOs
    # alike and the listing's deg/m for rotations (conventions §5.2)
    solved = physics.solve_motion_rao(ds)
    agreement = physics.rao_agreement(ds["motion_rao"], solved, significance=0.1)
    assert set(agreement) == {"Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"}
    for dof, (median, _worst) in agreement.items():
        assert median < 0.01, (dof, median)
    # long waves: heave -1, surge -i coth(kh) (shallow water: the particle excursion), pitch -i k
    rao = ds["motion_rao"].isel(forward_speed=0, omega=0).sel(wave_direction=0.0)
    k = brentq(lambda k: 9.807 * k * np.tanh(3.0 * k) - 0.04**2, 1e-8, 10)
    assert complex(rao.sel(radiating_dof="Heave")) == pytest.approx(-1, abs=2e-3)
    assert complex(rao.sel(radiating_dof="Surge")) == pytest.approx(-1j / np.tanh(3.0 * k), rel=1e-3)
    assert complex(rao.sel(radiating_dof="Pitch")) == pytest.approx(-1j * k, rel=0.02)


def test_far_field_drift_tends_to_the_short_wave_limit(cylinder):
    """In short waves a vertical cylinder reflects the front half of the wave: the mean drift
    tends to (2/3) rho g R a^2 along the propagation direction (Havelock)."""
    D = cylinder["mean_drift_force_momentum"].isel(forward_speed=0)
    limit = 2.0 / 3.0 * 1025.0 * 9.807 * RADIUS
    short = D.sel(omega=slice(9.0, None))
    assert np.median(short.sel(wave_direction=0.0, influenced_dof="Surge")) == pytest.approx(limit, rel=0.08)
    assert np.median(short.sel(wave_direction=np.pi, influenced_dof="Surge")) == pytest.approx(-limit, rel=0.08)
    assert np.isnan(D.sel(influenced_dof="Heave")).all()      # far field: surge, sway, yaw only
    assert cylinder.attrs["mean_drift_force_source"].startswith("AQWA FARFIELD")


def test_without_lis(tmp_path):
    shutil.copy(AH1, tmp_path / "c.AH1")
    with pytest.warns(aqwa.AqwaWarning):
        ds = h2v.read(tmp_path / "c.AH1")
    assert "Froude_Krylov_force" not in ds and "motion_rao" not in ds
    with pytest.raises(FormatError, match="no .LIS"):
        aqwa.read(tmp_path / "c.AH1", lis=True)


def _two_structures(path, x2=2.0):
    """The cylinder twice: structure 2 a copy with its CoG at X = x2 (AQWA axes) and the same
    numbers, i.e. forces whose phases refer to the wave at its own CoG (no interaction)."""
    lines = AH1.read_text().splitlines()
    out, sections, keyword = [], {}, None
    for line in lines:
        if line[:1].isalpha():
            keyword = line.strip()
            sections[keyword] = []
        elif keyword is None:
            out.append(line)
        else:
            sections[keyword].append(line)
    counts = next(k for k, line in enumerate(out) if not line.startswith("*"))
    out[counts] = "  2" + out[counts][3:]
    for keyword, records in sections.items():
        out.append(keyword)
        out += records
        if keyword == "GENERAL":
            continue
        pair = keyword in ("ADDEDMASS", "DAMPING", "ADDEDMASS_LF", "DAMPING_LF", "ADDEDMASS_HF")
        for line in records:
            if line.startswith("  1"):          # a record's first line: its index integers
                if keyword == "COG":
                    line = f"  2 {x2:19.3f} {0.0:11.3f} {0.0:11.3f}"
                else:
                    line = ("  2  2" + line[6:]) if pair else ("  2" + line[3:])
            out.append(line)
    path.write_text("\n".join(out) + "\n")
    return path


def test_each_structures_phases_are_referred_to_the_origin(tmp_path):
    path = _two_structures(tmp_path / "two.AH1", x2=2.0)
    with pytest.warns(aqwa.AqwaWarning):
        ds = h2v.read(path)
    assert list(ds["body"].values) == ["structure1", "structure2"]
    np.testing.assert_array_equal(ds["reference_point"].values, [[0, 0, 0], [2.0, 0, 0]])
    np.testing.assert_array_equal(ds["phase_reference_point"].values, [0, 0, 0])
    # the wave reaches x = 2 m later: relative to the origin, structure 2's forces lag by k x cos(beta)
    omega = ds["omega"].values
    k = np.array([brentq(lambda k: 9.807 * k * np.tanh(3.0 * k) - w**2, 1e-9, 100) for w in omega])
    X = ds["excitation_force"].isel(forward_speed=0)
    for beta in (0.0, np.pi):
        one = X.sel(wave_direction=beta).values[:, :6]
        two = X.sel(wave_direction=beta).values[:, 6:]
        np.testing.assert_allclose(two, one * np.exp(-1j * k * 2.0 * np.cos(beta))[:, None], rtol=1e-9, atol=1e-12)
    assert "phase reference of each body moved" in ds.attrs["history"]


# ---------------------------------------------------------------------------------------------
# fuzzing
# ---------------------------------------------------------------------------------------------
@pytest.mark.filterwarnings("ignore::hydro2vessel.formats.aqwa.reader.AqwaWarning")
@pytest.mark.parametrize("name, count", [("cylinder.AH1", 60), ("cylinder.LIS", 16)])
def test_fuzzed_aqwa_files(tmp_path, name, count):
    for source in (AH1, LIS):
        shutil.copy(source, tmp_path / source.name)
    target = tmp_path / name
    original = target.read_text()
    outcomes = []
    for description, text in mutants(original, seed=7, count=count):
        target.write_text(text)
        outcomes.append(check_outcome(lambda: aqwa.read(tmp_path / "cylinder.AH1"), description, target.name))
    assert "error" in outcomes
