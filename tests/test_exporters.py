"""Exporters: capytaine netCDF and WAMIT numeric files (round trips and the target formats' own
readers and layouts)."""

from __future__ import annotations

import os

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

import hydro2vessel as h2v
from hydro2vessel import transforms
from hydro2vessel.cli import main
from hydro2vessel.completion import finish
from hydro2vessel.errors import ExportError
from hydro2vessel.formats.base import ExportWarning
from hydro2vessel.formats.capytaine import writer as capytaine_export
from hydro2vessel.formats.wamit import writer as wamit_export
from hydro2vessel.formats.capytaine import reader as capytaine_reader

from conftest import sample

cpt_xarray = pytest.importorskip("capytaine.io.xarray")   # the test extra installs capytaine
cpt_wamit = pytest.importorskip("capytaine.io.wamit")

T = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])   # canonical <-> z up, y port
EXPORTED = ("added_mass", "radiation_damping", "added_mass_zero_frequency", "added_mass_infinite_frequency",
            "excitation_force", "Froude_Krylov_force", "diffraction_force", "hydrostatic_stiffness",
            "inertia_matrix", "center_of_gravity", "center_of_buoyancy", "reference_point", "rho", "g")


@pytest.fixture(scope="module")
def capy():
    return h2v.read(sample("capytaine-cylinder", "cylinder.nc"))


@pytest.fixture(scope="module")
def cyl():
    return h2v.read(sample("wecsim-cylinder", "wamit", "cyl.out"), rho=1000.0)


@pytest.fixture(scope="module")
def tanker():
    return h2v.read(sample("mss-tanker-wamit", "tanker.out"))


def capytaines_reader(path):
    """What a capytaine user does: open the file and merge the complex values with capytaine."""
    with xr.open_dataset(path) as handle:
        return cpt_xarray.merge_complex_values(handle.load())


# ---------------------------------------------------------------------------------------------
# capytaine
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("source, reference", [("capytaine", "co"), ("capytaine", [1.0, 0.5, 2.0]),
                                               ("tanker", "co"), ("tanker", "cg"), ("rm3", "source")])
def test_capytaine_round_trip_through_capytaines_reader(tmp_path, capy, tanker, wamit_cases, source, reference):
    original = {"capytaine": capy, "tanker": tanker, "rm3": wamit_cases["rm3"]}[source]
    if reference != "source":
        original = transforms.move_reference_point(original, reference)
    path = tmp_path / "export.nc"
    with pytest.warns(ExportWarning) if source == "tanker" else _no_warning():   # RAOs, drift
        capytaine_export.write(original, path)
    merged = capytaines_reader(path)
    assert merged["excitation_force"].dtype.kind == "c"
    if source == "rm3":   # two bodies: labels body__DOF, one rotation centre per body
        assert merged["rotation_center"].dims == ("body", "space_coordinate")
        assert list(merged["body"].values) == ["float", "spar"]
    back = capytaine_reader.parse_dataset(merged, "export.nc")
    back = finish(back, reference=reference, mirror=False)
    for name in EXPORTED:
        if name in original:
            np.testing.assert_allclose(back[name].values, original[name].values, rtol=1e-12, atol=1e-300,
                                       err_msg=name)
    np.testing.assert_allclose(back["wave_direction"].values, original["wave_direction"].values, atol=1e-12)
    np.testing.assert_array_equal(back["omega"].values, original["omega"].values)


class _no_warning:
    def __enter__(self):
        import warnings
        self._catch = warnings.catch_warnings()
        self._catch.__enter__()
        warnings.simplefilter("error", ExportWarning)

    def __exit__(self, *exc):
        self._catch.__exit__(*exc)


def test_the_capytaine_export_is_in_capytaines_frame(tmp_path, capy):
    """Exporting the import of a capytaine file gives back capytaine's own numbers."""
    path = tmp_path / "export.nc"
    capytaine_export.write(capy, path)
    ours = capytaines_reader(path)
    theirs = capytaines_reader(sample("capytaine-cylinder", "cylinder.nc"))
    np.testing.assert_array_equal(ours["omega"].values, theirs["omega"].values)   # incl. 0 and inf
    for coord in ("period", "wavenumber", "wavelength", "freq"):
        np.testing.assert_allclose(ours[coord].values, theirs[coord].values, rtol=1e-12)
    for name in ("added_mass", "radiation_damping", "hydrostatic_stiffness", "inertia_matrix"):
        np.testing.assert_allclose(ours[name].transpose(*theirs[name].dims).values, theirs[name].values,
                                   rtol=1e-14, atol=1e-300, err_msg=name)
    for name in ("excitation_force", "Froude_Krylov_force", "diffraction_force"):
        mine = ours[name].sel(wave_direction=theirs["wave_direction"].values, method="nearest")
        np.testing.assert_allclose(mine.values, theirs[name].values, rtol=1e-13, atol=1e-300, err_msg=name)
    np.testing.assert_array_equal(ours["rotation_center"].values, theirs["rotation_center"].values)
    np.testing.assert_array_equal(ours["center_of_mass"].values, theirs["center_of_mass"].values)
    for key in ("g", "rho", "water_depth", "forward_speed"):
        assert float(ours[key]) == float(theirs[key])


def test_capytaines_wamit_export_reads_our_file(tmp_path, capy):
    """capytaine's own tools consume the file: its WAMIT writer, then our WAMIT reader."""
    path = tmp_path / "export.nc"
    capytaine_export.write(capy, path)
    merged = capytaines_reader(path)
    subset = merged.isel(omega=[0, 1, 2, 20, 41])            # 0, three frequencies, inf
    stem = tmp_path / "capy"
    cpt_wamit.export_wamit_1(subset, f"{stem}.1")
    cpt_wamit.export_wamit_3(subset, f"{stem}.3")
    back = h2v.read(f"{stem}.1", source_code="capytaine", rho=1025.0, g=9.81, water_depth=np.inf, mirror=False)
    expected = capy.sel(omega=back["omega"].values, method="nearest")
    for name in ("added_mass", "radiation_damping", "added_mass_zero_frequency", "added_mass_infinite_frequency",
                 "excitation_force"):
        a, b = expected[name].values, back[name].values
        assert np.allclose(b, a, rtol=2e-6, atol=1e-9 * np.abs(a).max()), name


def test_capytaine_export_refuses_forward_speed(capy):
    moving = capy.assign_coords(forward_speed=[2.0])
    with pytest.raises(ExportError, match="forward speed"):
        capytaine_export.to_capytaine(moving)


def test_capytaine_export_x_aft(tmp_path, capy):
    path = tmp_path / "aft.nc"
    capytaine_export.write(capy, path, mesh_axes="x-aft")
    back = finish(capytaine_reader.read(path, mesh_axes="x-aft"), mirror=False)
    np.testing.assert_allclose(back["excitation_force"].values, capy["excitation_force"].values, rtol=1e-12)
    merged = capytaines_reader(path)
    # x aft: the canonical surge force is minus the mesh x force
    w = float(capy["omega"][15])
    got = merged["excitation_force"].sel(influenced_dof="Surge").sel(wave_direction=np.pi, omega=w)
    want = capy["excitation_force"].isel(forward_speed=0).sel(influenced_dof="Surge").sel(wave_direction=0.0, omega=w)
    assert complex(got) == pytest.approx(-np.conj(complex(want)), rel=1e-12)


# ---------------------------------------------------------------------------------------------
# WAMIT
# ---------------------------------------------------------------------------------------------
def assert_printed_precision(a, b, name):
    """7 printed significant digits; B also carries the 7-digit period: 2e-6 relative, and
    round-off-size entries (1e-9 of the largest) absolutely."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, (name, a.shape, b.shape)
    assert np.array_equal(np.isnan(a), np.isnan(b)), name
    ok = np.isfinite(a)
    if not ok.any():
        return
    floor = 1e-9 * np.abs(a[ok]).max()
    bad = np.abs(a[ok] - b[ok]) > 2e-6 * np.abs(a[ok]) + floor
    assert not bad.any(), f"{name}: {bad.sum()} of {bad.size} values beyond the printed precision"


CASES = {
    "cyl": (("wecsim-cylinder", "wamit", "cyl.out"), {"rho": 1000.0}),
    "tanker": (("mss-tanker-wamit", "tanker.out"), {}),
    "sphere": (("wecsim-sphere-drift-wamit", "sphere.1"), {"rho": 1000.0, "g": 9.81}),
    "rm3": (("wecsim-rm3-wamit", "rm3.out"), {"rho": 1000.0}),
}


@pytest.fixture(scope="module")
def wamit_cases(cyl, tanker):
    out = {"cyl": cyl, "tanker": tanker}
    for key in ("sphere", "rm3"):
        parts, options = CASES[key]
        out[key] = h2v.read(sample(*parts), **options)
    return out


@pytest.mark.parametrize("length_scale", [1.0, 2.5])
@pytest.mark.parametrize("case", list(CASES))
def test_wamit_round_trip(tmp_path, wamit_cases, case, length_scale):
    original = wamit_cases[case]
    nbody = original.sizes.get("body", 1)
    if nbody > 1:   # the export refers every body to the global origin (XBODY = 0)
        original = transforms.move_reference_point(original, np.zeros((nbody, 3)))
    with pytest.warns(ExportWarning) if case in ("tanker", "sphere") else _no_warning():
        paths = wamit_export.write(original, tmp_path / case, length_scale=length_scale)
    assert all(p.exists() for p in paths)
    back = h2v.read(tmp_path / f"{case}.1", rho=float(original["rho"]), water_depth=float(original["water_depth"]),
                    reference="source" if nbody > 1 else "co")
    assert float(back["g"]) == float(original["g"]) and back.attrs["length_scale"] == length_scale  # from .mmx
    np.testing.assert_allclose(back["omega"].values, original["omega"].values, rtol=1e-6)
    np.testing.assert_allclose(back["wave_direction"].values, original["wave_direction"].values, atol=1e-6)
    compared = []
    for name, var in original.data_vars.items():
        if name in back and var.dtype.kind in "fc" and name not in ("mass",):
            assert_printed_precision(var.values, back[name].values, name)
            compared.append(name)
    assert {"added_mass", "radiation_damping", "excitation_force", "hydrostatic_stiffness"} <= set(compared)
    expected = {"cyl": {"Froude_Krylov_force", "diffraction_force", "added_mass_infinite_frequency"},
                "tanker": {"motion_rao", "mean_drift_force_pressure", "inertia_matrix"},
                "sphere": {"mean_drift_force_momentum", "mean_drift_force_control_surface"},
                "rm3": {"inertia_matrix"}}[case]
    assert expected <= set(compared)


def _lines(path):
    rows = []
    for line in path.read_text().splitlines():
        try:
            rows.append([float(v) for v in line.split()])
        except ValueError:
            continue   # a header line
    return rows


@pytest.mark.filterwarnings("ignore::hydro2vessel.formats.base.ExportWarning")
def test_wamit_exponents_follow_wamit_md_8(tmp_path, cyl, tanker, wamit_cases):
    """ULEN = 2.5: the written numbers against the non-dimensionalisation table of wamit.md §8,
    computed here from the canonical dataset (WAMIT axes: T X T, beta_W = -beta)."""
    L = 2.5
    rho, g = 1000.0, 9.81
    wamit_export.write(cyl, tmp_path / "cyl", length_scale=L)
    f, w = 10, float(cyl["omega"][10])
    per = 2 * np.pi / w
    one = {(int(r[1]), int(r[2])): r[3:] for r in _lines(tmp_path / "cyl.1") if abs(r[0] - per) < 1e-6 * per}
    A = cyl["added_mass"].isel(forward_speed=0, omega=f).values * np.outer(T, T)
    B = cyl["radiation_damping"].isel(forward_speed=0, omega=f).values * np.outer(T, T)
    for (i, j), k in (((1, 1), 3), ((3, 3), 3), ((1, 5), 4), ((5, 1), 4), ((5, 5), 5), ((4, 4), 5)):
        assert one[(i, j)][0] == pytest.approx(A[i - 1, j - 1] / (rho * L**k), rel=1e-6)
        assert one[(i, j)][1] == pytest.approx(B[i - 1, j - 1] / (rho * w * L**k), rel=1e-6)
    hst = {(int(r[0]), int(r[1])): r[2] for r in _lines(tmp_path / "cyl.hst")}
    C = cyl["hydrostatic_stiffness"].values * np.outer(T, T)
    for (i, j), k in (((3, 3), 2), ((4, 4), 4), ((5, 5), 4)):
        assert hst[(i, j)] == pytest.approx(C[i - 1, j - 1] / (rho * g * L**k), rel=1e-6)
    three = {int(r[2]): complex(r[5], r[6]) for r in _lines(tmp_path / "cyl.3") if abs(r[0] - per) < 1e-6 * per}
    X = cyl["excitation_force"].isel(forward_speed=0, omega=f, wave_direction=0).values * T
    for i, m in ((1, 2), (3, 2), (5, 3)):
        assert three[i] == pytest.approx(X[i - 1] / (rho * g * L**m), rel=1e-6)
    # RAOs: rotations Xi_bar = Xi L (rad/m -> per unit length scale), translations unchanged
    wamit_export.write(tanker, tmp_path / "tanker", length_scale=L)
    wt = float(tanker["omega"][5])
    pt = 2 * np.pi / wt
    beta_can = float(tanker["wave_direction"][3])                    # 30 deg canonical = WAMIT 330 deg
    four = {int(r[2]): complex(r[5], r[6]) for r in _lines(tmp_path / "tanker.4")
            if abs(r[0] - pt) < 1e-6 * pt and abs(r[1] - (360 - np.degrees(beta_can))) < 1e-4}
    xi = tanker["motion_rao"].isel(forward_speed=0, omega=5, wave_direction=3).values * T
    assert four[3] == pytest.approx(xi[2], rel=1e-6)
    assert four[5] == pytest.approx(xi[4] * L, rel=1e-6)
    # mean drift: forces / (rho g L), moments / (rho g L^2)
    sphere = wamit_cases["sphere"]
    wamit_export.write(sphere, tmp_path / "sphere", length_scale=L)
    ws = float(sphere["omega"][3])
    ps = 2 * np.pi / ws
    eight = {int(r[3]): r[6] for r in _lines(tmp_path / "sphere.8") if abs(r[0] - ps) < 1e-6 * ps and r[1] == 0}
    D = sphere["mean_drift_force_momentum"].isel(forward_speed=0, omega=3).sel(wave_direction=0.0).values * T
    assert sorted(eight) == [1, 2, 6]                                  # .8 holds surge, sway, yaw
    assert eight[1] == pytest.approx(D[0] / (rho * 9.81 * L), rel=1e-6)
    assert eight[6] == pytest.approx(D[5] / (rho * 9.81 * L**2), rel=1e-6, abs=1e-12)


def test_exported_files_reproduce_wamits_own(tmp_path, cyl):
    """The cylinder read from WAMIT and written back gives WAMIT's numbers (same layout, same
    convention, ULEN = 1): .1 and .3 against the original files."""
    wamit_export.write(cyl, tmp_path / "cyl")
    for ext, key, value in ((".1", lambda r: (round(r[0], 4), int(r[1]), int(r[2])), lambda r: r[3:]),
                            (".3", lambda r: (round(r[0], 4), r[1], int(r[2])), lambda r: r[5:])):
        theirs = {key(r): value(r) for r in _lines(sample("wecsim-cylinder", "wamit", "cyl" + ext))}
        ours = {key(r): value(r) for r in _lines(tmp_path / ("cyl" + ext))}
        assert set(ours) == set(theirs)
        scale = max(abs(v) for row in theirs.values() for v in row)
        for k, row in theirs.items():
            assert np.allclose(ours[k], row, rtol=2e-6, atol=1e-12 * scale), (ext, k)


def test_openfast_layout_and_header_option(tmp_path, cyl):
    wamit_export.write(cyl, tmp_path / "plain")
    text = (tmp_path / "plain.1").read_text().splitlines()
    assert float(text[0].split()[0]) == -1.0                      # no header (NUMHDR = 0), OpenFAST P6
    limits = [line.split() for line in text if float(line.split()[0]) <= 0]
    assert {float(t[0]) for t in limits} == {-1.0, 0.0} and all(len(t) == 4 for t in limits)
    wamit_export.write(cyl, tmp_path / "headed", header=True)
    first = (tmp_path / "headed.3").read_text().splitlines()[0]
    assert first.split()[0] == "WAMIT-format"
    back = h2v.read(tmp_path / "headed.1", rho=1000.0, water_depth=3.0)
    np.testing.assert_allclose(back["added_mass"].values, cyl["added_mass"].values, rtol=2e-6, atol=1e-9)


def test_wamit_export_refuses_what_it_cannot_represent(cyl, capy):
    with pytest.raises(ExportError, match="forward speed"):
        wamit_export.file_texts(cyl.assign_coords(forward_speed=[3.0]), "x")
    holed = cyl.copy()
    values = holed["excitation_force"].values.copy()
    values[0, 7, 0, 2] = np.nan
    holed["excitation_force"] = holed["excitation_force"].copy(data=values)
    with pytest.raises(ExportError, match=r"excitation_force is missing \(NaN\) at omega = 0.32"):
        wamit_export.file_texts(holed, "x")
    raw = xr.load_dataset(sample("capytaine-cylinder", "cylinder.nc"))
    with pytest.raises(ExportError, match="not a canonical"):
        wamit_export.file_texts(raw, "x")
    with pytest.raises(ExportError, match="length scale"):
        wamit_export.file_texts(cyl, "x", length_scale=0.0)


def test_a_failed_multi_file_export_leaves_the_old_set(tmp_path, cyl):
    (tmp_path / "x.1").write_text("old\n")
    (tmp_path / "x.hst").mkdir()              # the rename onto it fails, after others succeeded
    with pytest.raises(OSError):
        wamit_export.write(cyl, tmp_path / "x")
    assert (tmp_path / "x.1").read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.1", "x.hst"]   # no new file, no temporary
    (tmp_path / "x.hst").rmdir()
    (tmp_path / "x.hst").write_text("old\n")
    # a rename that fails after two new files are in place: both are taken back
    real_replace, calls = os.replace, []

    def failing_replace(src, dst):
        if str(src).endswith(".tmp"):
            calls.append(dst)
            if len(calls) == 3:
                raise OSError("disk full")
        real_replace(src, dst)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(os, "replace", failing_replace)
        with pytest.raises(OSError, match="disk full"):
            wamit_export.write(cyl, tmp_path / "x")
    assert [(tmp_path / n).read_text() for n in ("x.1", "x.hst")] == ["old\n", "old\n"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.1", "x.hst"]
    (tmp_path / "x.4").write_text("a stale RAO file of another case\n")
    with pytest.raises(ExportError, match="x.4 already exist"):
        wamit_export.write(cyl, tmp_path / "x")
    assert (tmp_path / "x.1").read_text() == "old\n"


def test_export_cli(tmp_path, cyl):
    nc = tmp_path / "cyl.nc"
    h2v.save(cyl, nc)
    runner = CliRunner()
    result = runner.invoke(main, ["export", "wamit", str(nc), "-o", str(tmp_path / "out" / "cyl"), "--ulen", "2.5"])
    assert result.exit_code == 0, result.output
    assert sorted(os.listdir(tmp_path / "out")) == ["cyl.1", "cyl.3", "cyl.3fk", "cyl.3sc", "cyl.hst", "cyl.mmx"]
    result = runner.invoke(main, ["export", "capytaine", str(nc), "-o", str(tmp_path / "capy.nc")])
    assert result.exit_code == 0, result.output
    assert capytaine_reader.can_read(tmp_path / "capy.nc")
    # straight from a source file, and a refusal as one line with exit code 2
    result = runner.invoke(main, ["export", "wamit", str(sample("wecsim-cylinder", "capytaine",
                                                                 "cylinder_hydrodynamics.nc")),
                                  "-o", str(tmp_path / "bad" / "x")])
    assert result.exit_code == 2 and "missing (NaN) at omega = 0.04" in result.output
    assert not (tmp_path / "bad").exists() or not os.listdir(tmp_path / "bad")
