"""Nemoh v2 results and capytaine's Nemoh-format export (formats/nemoh.md)."""

from __future__ import annotations

import hashlib
import json
import shutil

import numpy as np
import pytest

import hydro2vessel as h2v
from hydro2vessel.errors import FormatError, ParseError
from hydro2vessel.formats.nemoh import reader as nemoh

from conftest import sample
from fuzzing import check_outcome, mutants

CASE = sample("wecsim-cylinder", "nemoh")
EXPORT = sample("capytaine-cylinder", "nemoh")


@pytest.fixture(scope="module")
def cylinder():
    return h2v.read(CASE)


def copy_case(tmp_path, source=CASE):
    target = tmp_path / "case"
    shutil.copytree(source, target)
    return target


def test_nemoh_v2_case(cylinder):
    ds = cylinder
    # Nemoh.cal: 525 frequencies from 0.04 to 21 rad/s, one heading 0 deg, rho, g, 3 m depth
    np.testing.assert_allclose(ds["omega"].values, np.linspace(0.04, 21.0, 525), rtol=1e-6)
    assert ds["wave_direction"].values.tolist() == [0.0]
    assert (float(ds["rho"]), float(ds["g"]), float(ds["water_depth"])) == (1000.0, 9.81, 3.0)
    # the excitation file's zones are titled "Diffraction force": the quantity is the file's
    title = (CASE / "Results" / "ExcitationForce.tec").read_text().splitlines()[7]
    assert "Diffraction force" in title
    X, FK, D = (ds[n].values for n in ("excitation_force", "Froude_Krylov_force", "diffraction_force"))
    assert np.max(np.abs(X - D)) > 0.1 * np.max(np.abs(X))
    np.testing.assert_allclose(X, FK + D, rtol=0, atol=2e-6 * np.abs(X).max())   # 7 printed digits
    # KH.dat (dimensional): K33 = rho g A_wp with A_wp = 0.3837467 m2 of Hydrostatics.dat
    C33 = float(ds["hydrostatic_stiffness"].sel(influenced_dof="Heave", radiating_dof="Heave"))
    assert C33 == pytest.approx(1000 * 9.81 * 0.3837467, rel=1e-5)
    np.testing.assert_allclose(ds["center_of_buoyancy"].values, [0, 0, 0.315])   # ZF = -0.315 (z up)
    assert float(ds["displacement_volume"]) == pytest.approx(0.2417603)
    assert float(ds["mass"]) == pytest.approx(1000 * 0.2417603)
    assert "inertia_matrix" not in ds     # Nemoh gives none; not invented
    # provenance: every file with its sha256
    records = {r["path"]: r["sha256"] for r in json.loads(ds.attrs["source_files"])}
    for name in ("Nemoh.cal", "RadiationCoefficients.tec", "KH.dat"):
        path = next(CASE.rglob(name))
        assert records[name] == hashlib.sha256(path.read_bytes()).hexdigest()
    assert ds.attrs["source_code"] == "Nemoh" and ds.attrs["source_version"] == "v2"
    assert ds.attrs["added_mass_infinite_frequency_source"] == "missing"
    assert "conjugated" in ds.attrs["history"]
    assert not [f for f in h2v.validate(ds) if f.level == "error"]


def test_radiation_zones_are_radiating_dofs(cylinder):
    """Zone 'Motion of body 1 in DoF j' holds A(i, j) over the influenced DOFs i."""
    lines = (CASE / "Results" / "RadiationCoefficients.tec").read_text().splitlines()
    pitch_zone = next(k for k, line in enumerate(lines) if "in DoF   5" in line)
    row = [float(v) for v in lines[pitch_zone + 1].split()]     # omega = 0.04: A(i, 5), B(i, 5)
    A_surge_pitch = row[1 + 2 * 0]
    got = float(cylinder["added_mass"].isel(forward_speed=0, omega=0).sel(influenced_dof="Surge",
                                                                           radiating_dof="Pitch"))
    assert got == pytest.approx(-A_surge_pitch, rel=1e-12)       # T1 T5 = -1


def test_rotation_point_of_nemoh_cal_is_the_reference_point(tmp_path, cylinder):
    case = copy_case(tmp_path)
    cal = case / "Nemoh.cal"
    text = cal.read_text().replace("0. 0. 0.000000\t! Roll", "0. 0. -0.5\t! Roll").replace(
        "0. 0. 0.000000\t! Pitch", "0. 0. -0.5\t! Pitch").replace("0. 0. 0.000000\t! Yaw", "0. 0. -0.5\t! Yaw")
    text = text.replace("0. 0. 0.000000\t! Moment force in x", "0. 0. -0.5\t! Moment force in x").replace(
        "0. 0. 0.000000\t! Moment force in y", "0. 0. -0.5\t! Moment force in y").replace(
        "0. 0. 0.000000\t! Moment force in z", "0. 0. -0.5\t! Moment force in z")
    assert text.count("-0.5") == 6
    cal.write_text(text)
    src = h2v.read(case, reference="source")
    np.testing.assert_array_equal(src["reference_point"].values, [0, 0, 0.5])   # z up -0.5 m
    at_co = h2v.read(case)
    # moment about CO = moment about the rotation point + r x F, r = (0, 0, 0.5) m canonical
    F = src["excitation_force"].isel(forward_speed=0, wave_direction=0)
    got = at_co["excitation_force"].isel(forward_speed=0, wave_direction=0).sel(influenced_dof="Pitch")
    np.testing.assert_allclose(got.values, F.sel(influenced_dof="Pitch") + 0.5 * F.sel(influenced_dof="Surge"),
                               rtol=1e-12)


def test_rotation_points_must_agree(tmp_path):
    case = copy_case(tmp_path)
    cal = case / "Nemoh.cal"
    cal.write_text(cal.read_text().replace("0. 0. 0.000000\t! Roll", "0. 0. -0.5\t! Roll"))
    with pytest.raises(ParseError, match=r"Nemoh.cal:\d+: expected one rotation point"):
        h2v.read(case)


def test_nemoh_v3_frequency_line(tmp_path, cylinder):
    case = copy_case(tmp_path)
    cal = case / "Nemoh.cal"
    cal.write_text(cal.read_text().replace("525\t0.04\t21.0", "1\t525\t0.04\t21.0"))
    ds = h2v.read(case)
    assert ds.attrs["source_version"] == "v3"
    np.testing.assert_array_equal(ds["omega"].values, cylinder["omega"].values)


def test_capytaine_nemoh_export():
    with pytest.raises(FormatError, match="no Nemoh.cal, so rho"):
        h2v.read(EXPORT)
    with pytest.warns(nemoh.NemohWarning, match="mesh origin"):
        ds = h2v.read(EXPORT, rho=1025.0, g=9.81, water_depth=np.inf)
    lines = (EXPORT / "RadiationCoefficients.tec").read_text().splitlines()
    assert lines[:7] == ["..."] * 7 and lines[7] == "Surge"
    surge_inf = [float(v) for v in next(line for line in lines if line.split()[0] == "inf").split()[1:]]
    got = ds["added_mass_infinite_frequency"].isel(forward_speed=0).sel(radiating_dof="Surge").values
    np.testing.assert_array_equal(got, np.array(surge_inf[::2]) * [1, -1, -1, 1, -1, -1])
    assert ds.attrs["source_code"] == "capytaine (Nemoh format)"
    # the positional XF lines of its Hydrostatics.dat: CB at z = -5 m, CG at -6 m (z up)
    np.testing.assert_allclose(ds["center_of_buoyancy"].values, [0, 0, 5.0])
    np.testing.assert_allclose(ds["center_of_gravity"].values, [0, 0, 6.0])
    assert np.isfinite(ds["excitation_force"].values).all()       # the NaN rows at 0 and inf are limits


def test_detection():
    assert nemoh.can_read(CASE) and nemoh.can_read(CASE / "Nemoh.cal")
    assert nemoh.can_read(CASE / "Results" / "FKForce.tec") and nemoh.can_read(EXPORT)
    assert not nemoh.can_read(sample("wecsim-cylinder", "wamit", "cyl.1"))
    assert not nemoh.can_read(CASE / "Mesh" / "KH.dat")


# ---------------------------------------------------------------------------------------------
# fuzzing
# ---------------------------------------------------------------------------------------------
def _small_case(tmp_path):
    """The cylinder case cut to its first 12 frequencies (fast to read many times)."""
    case = copy_case(tmp_path)
    for path in (case / "Results").glob("*.tec"):
        out, rows = [], 0
        for line in path.read_text().splitlines():
            if line.startswith("Zone"):
                rows = 0
                out.append(line.replace("I=   525", "I=    12"))
            elif line.strip() and line.split()[0][0].isdigit():
                rows += 1
                if rows <= 12:
                    out.append(line)
            else:
                out.append(line)
        path.write_text("\n".join(out) + "\n")
    cal = case / "Nemoh.cal"
    cal.write_text(cal.read_text().replace("525\t0.04\t21.0", "12\t0.04\t0.48"))
    return case


@pytest.mark.parametrize("name, count", [("Nemoh.cal", 30), ("Results/RadiationCoefficients.tec", 25),
                                         ("Results/ExcitationForce.tec", 20), ("Mesh/Hydrostatics.dat", 10),
                                         ("Mesh/KH.dat", 10)])
def test_fuzzed_nemoh_files(tmp_path, name, count):
    case = _small_case(tmp_path)
    h2v.read(case)   # the reduced case itself reads
    target = case / name
    original = target.read_text()
    outcomes = []
    for description, text in mutants(original, seed=len(name), count=count):
        target.write_text(text)
        outcomes.append(check_outcome(lambda: h2v.read(case), description, target.name))
    assert "error" in outcomes
