"""The capytaine format package: the reader on both layouts in use (capytaine 3.0 and 2.3, complex
values split or native, every frequency-like dimension) and the writer (round trips through
capytaine's own reader, capytaine's frame, mesh axes); formats/capytaine.md, conventions §10.4."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest
import xarray as xr

import hydro2vessel as h2v
from hydro2vessel import io as h2v_io
from hydro2vessel import transforms
from hydro2vessel.formats.finish import finish
from hydro2vessel.errors import ExportError, Hydro2VesselError
from hydro2vessel.formats.base import ExportWarning
from hydro2vessel.formats.capytaine import reader as capytaine
from hydro2vessel.formats.capytaine import writer as capytaine_export

from conftest import fixture_dataset, no_warning, sample
from fuzzing import check_outcome

# ---------------------------------------------------------------------------------------------
# reader
# ---------------------------------------------------------------------------------------------
V3 = sample("capytaine-cylinder", "cylinder.nc")
V23 = sample("wecsim-cylinder", "capytaine", "cylinder_hydrodynamics.nc")
T = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])   # mesh x forward, y port, z up -> canonical
DOFS = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]


def raw(path=V3):
    """The file as capytaine's users open it, complex values merged (independent of the reader)."""
    return h2v_io.decode_complex(xr.load_dataset(path))


@pytest.fixture(scope="module")
def v3():
    return h2v.read(V3)


def test_capytaine_3_file(v3):
    file = raw()
    case = json.loads(sample("capytaine-cylinder", "case.json").read_text())
    # omega = 0 and inf are split off; the grid is the run's 40 frequencies
    np.testing.assert_allclose(v3["omega"].values, case["omegas_rad_s"], rtol=1e-12)
    for which, w in (("zero", 0.0), ("infinite", np.inf)):
        A = file["added_mass"].sel(omega=w).transpose("influenced_dof", "radiating_dof").values
        np.testing.assert_array_equal(v3[f"added_mass_{which}_frequency"].values[0], T[:, None] * A * T[None, :])
        assert v3.attrs[f"added_mass_{which}_frequency_source"] == "computed"
    assert np.isnan(file["excitation_force"].sel(omega=0.0)).all()   # forces there are NaN in the file
    assert np.isfinite(v3["excitation_force"].values).all()
    # exp(-i omega t) -> exp(+i omega t): conjugate; beta = 0 stays 0, beta = pi/4 becomes 7 pi/4
    X = file["excitation_force"].sel(omega=v3["omega"].values)
    for beta_file, beta_can in ((0.0, 0.0), (np.pi / 4, 7 * np.pi / 4), (np.pi, np.pi)):
        expected = T * np.conj(X.sel(wave_direction=beta_file, method="nearest").transpose("omega", "influenced_dof").values)
        got = v3["excitation_force"].isel(forward_speed=0).sel(wave_direction=beta_can, method="nearest").values
        np.testing.assert_array_equal(got, expected)
    # positions: centre of mass -6 m (z up) is 6 m below the waterline (z down)
    np.testing.assert_allclose(v3["center_of_gravity"].values, [0, 0, 6.0])
    # conventions §7: M(1,5) = m z_g, M(2,4) = -m z_g about the reference point (CO)
    M, m = v3["inertia_matrix"].values, float(v3["mass"])
    assert m == pytest.approx(case["mass_kg"], rel=1e-12)
    assert M[0, 4] == pytest.approx(m * 6.0, rel=1e-9) and M[1, 3] == pytest.approx(-m * 6.0, rel=1e-9)
    assert v3.attrs["restoring_includes_gravity"] == "true"
    # provenance
    record = json.loads(v3.attrs["source_files"])[0]
    assert record == {"path": "cylinder.nc", "sha256": hashlib.sha256(V3.read_bytes()).hexdigest()}
    assert v3.attrs["source_code"] == "capytaine" and v3.attrs["source_version"] == "3.0.0"
    assert float(v3["rho"]) == 1025.0 and float(v3["g"]) == 9.81 and np.isinf(float(v3["water_depth"]))
    assert "conjugated" in v3.attrs["history"]
    assert not [f for f in h2v.validate(v3) if f.level == "error"]


def test_capytaine_2_3_dimension_order_is_read_by_name():
    with pytest.warns(capytaine.CapytaineWarning, match="rotation_center"):
        ds = h2v.read(V23)
    file = raw(V23)
    assert file["added_mass"].dims == ("omega", "radiating_dof", "influenced_dof")
    A = file["added_mass"].isel(omega=100)
    # the most asymmetric element pair shows which index is which
    values = A.transpose("influenced_dof", "radiating_dof").values
    i, j = np.unravel_index(np.argmax(np.abs(values - values.T)), values.shape)
    assert abs(values[i, j] - values[j, i]) > 1e-6 * np.abs(values).max()
    got = ds["added_mass"].isel(forward_speed=0, omega=100).values
    assert got[i, j] == T[i] * T[j] * values[i, j] and got[j, i] == T[i] * T[j] * values[j, i]
    assert ds.attrs["source_version"] == "2.3.1" and float(ds["water_depth"]) == 50.0
    assert ds.attrs["added_mass_zero_frequency_source"] == "missing"
    assert np.isnan(ds["added_mass_infinite_frequency"].values).all()
    assert ds.attrs["restoring_includes_gravity"] == "unknown"   # no centre of mass in the file


def _write(ds, path, **kw):
    ds.to_netcdf(path, engine="netcdf4", **kw)
    return path


def _variant(kind, tmp_path):
    file = xr.load_dataset(V3)
    if kind == "native complex":
        return _write(h2v_io.decode_complex(file), tmp_path / "native.nc", auto_complex=True)
    if kind in ("period", "freq", "wavenumber"):
        out = file.swap_dims({"omega": kind}).drop_vars("omega")
        return _write(out, tmp_path / f"{kind}.nc")
    if kind == "period with omega coordinate":
        return _write(file.swap_dims({"omega": "period"}), tmp_path / "period_omega.nc")
    if kind == "2.3 dimension order":
        for name in ("added_mass", "radiation_damping"):
            file[name] = file[name].transpose("omega", "radiating_dof", "influenced_dof")
        return _write(file, tmp_path / "order.nc")
    if kind == "netCDF-3":
        return _write(file, tmp_path / "classic.nc", format="NETCDF3_64BIT")
    raise ValueError(kind)


@pytest.mark.parametrize("kind", ["native complex", "period", "freq", "wavenumber", "period with omega coordinate",
                                  "2.3 dimension order", "netCDF-3"])
def test_layouts_give_the_same_dataset(v3, tmp_path, kind):
    path = _variant(kind, tmp_path)
    assert h2v.formats.detect_format(path) == "capytaine"
    ds = h2v.read(path)
    rtol = 1e-9 if kind == "wavenumber" else 1e-14   # omega = sqrt(g k) recomputed
    np.testing.assert_allclose(ds["omega"].values, v3["omega"].values, rtol=rtol)
    for name in ("added_mass", "radiation_damping", "added_mass_zero_frequency", "added_mass_infinite_frequency",
                 "excitation_force", "Froude_Krylov_force", "hydrostatic_stiffness", "inertia_matrix"):
        np.testing.assert_array_equal(ds[name].values, v3[name].values, err_msg=name)
    dimension = kind.split()[0] if kind.split()[0] in ("period", "freq", "wavenumber") else "omega"
    assert ds.attrs["capytaine_frequency_dimension"] == dimension


def _two_bodies(tmp_path, centre=(0.0, 0.0, -2.0)):
    """Two copies of the cylinder, the second named 'buoy__2' (a name with the separator in it)
    and with its rotations about ``centre``; no coupling."""
    file = raw()
    labels = [f"hull__{d}" for d in DOFS] + [f"buoy__2__{d}" for d in DOFS]
    out = xr.Dataset(coords={"omega": file["omega"].values, "wave_direction": file["wave_direction"].values,
                             "influenced_dof": labels, "radiating_dof": labels,
                             "body": ["hull", "buoy__2"], "space_coordinate": ["x", "y", "z"],
                             "g": 9.81, "rho": 1025.0, "water_depth": np.inf, "forward_speed": 0.0})
    for name in ("added_mass", "radiation_damping"):
        block = file[name].transpose("omega", "influenced_dof", "radiating_dof").values
        full = np.zeros((block.shape[0], 12, 12))
        full[:, :6, :6] = block
        full[:, 6:, 6:] = block
        out[name] = (("omega", "influenced_dof", "radiating_dof"), full)
    for name in ("excitation_force", "Froude_Krylov_force", "diffraction_force"):
        F = file[name].transpose("omega", "wave_direction", "influenced_dof").values
        out[name] = (("omega", "wave_direction", "influenced_dof"), np.concatenate([F, F], axis=-1))
    out.coords["rotation_center"] = (("body", "space_coordinate"), np.array([[0.0, 0, 0], centre]))
    out.attrs["capytaine_version"] = "3.0.0"
    return _write(h2v_io.encode_complex(out), tmp_path / "two.nc"), file


def test_several_bodies_split_on_the_last_separator_and_keep_their_rotation_centres(tmp_path):
    path, file = _two_bodies(tmp_path)
    ds = h2v.read(path)                          # several bodies: each about its own point
    assert list(ds["body"].values) == ["hull", "buoy__2"]
    assert ds["influenced_dof"].values[6] == "buoy__2__Surge"
    np.testing.assert_array_equal(ds["reference_point"].values, [[0, 0, 0], [0, 0, 2.0]])
    at_co = transforms.move_reference_point(ds, np.zeros((2, 3)))
    # moment about CO = moment about the rotation centre + r x F, r = (0, 0, 2) m (canonical)
    X = file["excitation_force"].sel(omega=ds["omega"].values, wave_direction=0.0)
    Fx = np.conj(X.sel(influenced_dof="Surge").values)
    My = -np.conj(X.sel(influenced_dof="Pitch").values)
    got = at_co["excitation_force"].isel(forward_speed=0).sel(wave_direction=0.0, influenced_dof="buoy__2__Pitch")
    np.testing.assert_allclose(got.values, My + 2.0 * Fx, rtol=1e-12)
    hull = at_co["excitation_force"].isel(forward_speed=0).sel(wave_direction=0.0, influenced_dof="hull__Pitch")
    np.testing.assert_allclose(hull.values, My, rtol=1e-12)


def test_rotation_centre_is_honoured(tmp_path):
    file = xr.load_dataset(V3)
    file.coords["rotation_center"] = ("space_coordinate", [1.5, 0.0, -2.0])
    path = _write(file, tmp_path / "moved.nc")
    ds = h2v.read(path)                           # moved to CO
    assert ds.attrs["reference_point_name"] == "CO"
    X = raw()["excitation_force"].sel(omega=ds["omega"].values, wave_direction=0.0)
    F = {d: T[k] * np.conj(X.sel(influenced_dof=d).values) for k, d in enumerate(DOFS)}
    # canonical r = (1.5, 0, 2): M_y(CO) = M_y + r_z F_x - r_x F_z; phases stay at the mesh origin (CO)
    got = ds["excitation_force"].isel(forward_speed=0).sel(wave_direction=0.0)
    np.testing.assert_allclose(got.sel(influenced_dof="Pitch").values, F["Pitch"] + 2.0 * F["Surge"] - 1.5 * F["Heave"],
                               rtol=1e-10)
    np.testing.assert_allclose(got.sel(influenced_dof="Heave").values, F["Heave"], rtol=1e-14)
    src = capytaine.read(path)                     # the reader itself keeps the rotation centre
    np.testing.assert_array_equal(src["reference_point"].values, [1.5, 0.0, 2.0])


def test_mesh_x_aft_is_the_x_forward_data_turned_by_pi(v3):
    aft = h2v.read(V3, mesh_axes="x-aft")
    turn = np.array([-1.0, -1.0, 1.0, -1.0, -1.0, 1.0])    # a half turn about z, in canonical axes
    for beta in aft["wave_direction"].values:
        other = transforms.wrap_heading(beta - np.pi)
        a = aft["excitation_force"].isel(forward_speed=0).sel(wave_direction=beta)
        f = v3["excitation_force"].isel(forward_speed=0).sel(wave_direction=other, method="nearest")
        np.testing.assert_allclose(a.values, f.values * turn, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(aft["added_mass"].values, v3["added_mass"].values * np.outer(turn, turn), rtol=1e-14)
    assert aft.attrs["source_frame"] == "mesh axes: x aft, y starboard, z up"


@pytest.mark.parametrize("change, message", [
    (lambda f: f.assign_coords(forward_speed=2.0), "forward speed 2 m/s"),
    (lambda f: f.drop_vars("rho"), "gives no rho"),
    (lambda f: f.assign_coords(complex=["a", "b"]), "complex coordinate labels"),
    (lambda f: f.assign_coords(omega=np.r_[0.0, np.full(41, 1.0)]), "distinct frequencies"),
])
def test_bad_datasets_are_refused_with_the_file_name(tmp_path, change, message):
    path = _write(change(xr.load_dataset(V3)), tmp_path / "bad.nc")
    with pytest.raises(Hydro2VesselError, match=message) as info:
        capytaine.read(path)
    assert "bad.nc" in str(info.value)


def test_a_file_open_elsewhere_is_read_safely(v3):
    with xr.open_dataset(V3) as lazily_open:   # e.g. the user's session
        ds = capytaine.read(V3)
        assert lazily_open["added_mass"].shape[0] == 42
    np.testing.assert_array_equal(ds["added_mass"].values, v3["added_mass"].values)


# ---------------------------------------------------------------------------------------------
# fuzzing: structural mutants of the dataset and damaged bytes
# ---------------------------------------------------------------------------------------------
def _structural_mutants(rng):
    base = xr.load_dataset(V3)
    names = list(base.data_vars)
    coords = [c for c in base.coords if c not in ("complex",)]
    for n in range(48):
        f = base.copy(deep=True)
        kind = n % 8
        if kind == 0:
            name = names[int(rng.integers(len(names)))]
            yield f"dropped variable {name}", f.drop_vars(name)
        elif kind == 1:
            name = coords[int(rng.integers(len(coords)))]
            yield f"dropped coordinate {name}", f.drop_vars(name)
        elif kind == 2:
            name = names[int(rng.integers(len(names)))]
            values = f[name].values.copy()
            flat = values.reshape(-1)
            flat[int(rng.integers(flat.size))] = [np.nan, np.inf, -np.inf, 1e300][n % 4]
            f[name] = f[name].copy(data=values)
            yield f"odd value in {name}", f
        elif kind == 3:
            name = names[int(rng.integers(len(names)))]
            dims = list(f[name].dims)
            if len(dims) > 1:
                new = dims[-1] + "_x"
                f[name] = (tuple(dims[:-1] + [new]), f[name].values)
            yield f"renamed a dimension of {name}", f
        elif kind == 4:
            w = f["omega"].values.copy()
            w[int(rng.integers(w.size))] = [-1.0, np.nan, 0.0, 5.0][n % 4]
            yield "odd omega", f.assign_coords(omega=w)
        elif kind == 5:
            labels = [str(v) for v in f["influenced_dof"].values]
            labels[int(rng.integers(6))] = ["", "Surge", "Flex", "a__Heave"][n % 4]
            yield "odd DOF label", f.assign_coords(influenced_dof=labels)
        elif kind == 6:
            yield "text scalar", f.assign_coords(g="nine")
        else:
            beta = f["wave_direction"].values.copy()
            beta[int(rng.integers(beta.size))] = [np.nan, np.inf, beta[0], 7.0][n % 4]
            yield "odd wave direction", f.assign_coords(wave_direction=beta)


def test_fuzzed_capytaine_files(tmp_path):
    rng = np.random.default_rng(4)
    outcomes = []
    for k, (description, mutant) in enumerate(_structural_mutants(rng)):
        path = tmp_path / f"mutant{k}.nc"
        try:
            mutant.to_netcdf(path, engine="netcdf4")
        except (ValueError, TypeError):
            continue   # xarray itself cannot write this one
        outcomes.append(check_outcome(lambda: h2v.read(path), description, path.name, need_line=False))
    data = V3.read_bytes()
    for k in range(12):
        cut = int(rng.integers(8, len(data)))
        path = tmp_path / f"truncated{k}.nc"
        path.write_bytes(data[:cut] if k % 3 else data[:cut] + b"\0" * 64)
        outcomes.append(check_outcome(lambda: capytaine.read(path), f"truncated at {cut}", path.name,
                                      need_line=False))
    assert len(outcomes) >= 55
    assert outcomes.count("error") > 10 and outcomes.count("dataset") > 5

# ---------------------------------------------------------------------------------------------
# writer: capytaine netCDF
# ---------------------------------------------------------------------------------------------
EXPORTED = ("added_mass", "radiation_damping", "added_mass_zero_frequency", "added_mass_infinite_frequency",
            "excitation_force", "Froude_Krylov_force", "diffraction_force", "hydrostatic_stiffness",
            "inertia_matrix", "center_of_gravity", "center_of_buoyancy", "reference_point", "rho", "g")




@pytest.fixture(scope="module")
def capy():
    return fixture_dataset("capytaine-cylinder")


def capytaines_reader(path):
    """What a capytaine user does: open the file and merge the complex values with capytaine."""
    cpt_xarray = pytest.importorskip("capytaine.io.xarray")   # the test extra installs capytaine
    with xr.open_dataset(path) as handle:
        return cpt_xarray.merge_complex_values(handle.load())



@pytest.mark.parametrize("source, reference", [("capytaine", "co"), ("capytaine", [1.0, 0.5, 2.0]),
                                               ("tanker", "co"), ("tanker", "cg"), ("rm3", "source")])
def test_capytaine_round_trip_through_capytaines_reader(tmp_path, capy, wamit_cases, source, reference):
    original = {"capytaine": capy, "tanker": wamit_cases["tanker"], "rm3": wamit_cases["rm3"]}[source]
    if reference != "source":
        original = transforms.move_reference_point(original, reference)
    path = tmp_path / "export.nc"
    with pytest.warns(ExportWarning) if source == "tanker" else no_warning(ExportWarning):   # RAOs, drift
        capytaine_export.write(original, path)
    merged = capytaines_reader(path)
    assert merged["excitation_force"].dtype.kind == "c"
    if source == "rm3":   # two bodies: labels body__DOF, one rotation centre per body
        assert merged["rotation_center"].dims == ("body", "space_coordinate")
        assert list(merged["body"].values) == ["float", "spar"]
    back = capytaine.parse_dataset(merged, "export.nc")
    back = finish(back, reference=reference, mirror=False)
    for name in EXPORTED:
        if name in original:
            np.testing.assert_allclose(back[name].values, original[name].values, rtol=1e-12, atol=1e-300,
                                       err_msg=name)
    np.testing.assert_allclose(back["wave_direction"].values, original["wave_direction"].values, atol=1e-12)
    np.testing.assert_array_equal(back["omega"].values, original["omega"].values)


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
    cpt_wamit = pytest.importorskip("capytaine.io.wamit")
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
    back = finish(capytaine.read(path, mesh_axes="x-aft"), mirror=False)
    np.testing.assert_allclose(back["excitation_force"].values, capy["excitation_force"].values, rtol=1e-12)
    merged = capytaines_reader(path)
    # x aft: the canonical surge force is minus the mesh x force
    w = float(capy["omega"][15])
    got = merged["excitation_force"].sel(influenced_dof="Surge").sel(wave_direction=np.pi, omega=w)
    want = capy["excitation_force"].isel(forward_speed=0).sel(influenced_dof="Surge").sel(wave_direction=0.0, omega=w)
    assert complex(got) == pytest.approx(-np.conj(complex(want)), rel=1e-12)
