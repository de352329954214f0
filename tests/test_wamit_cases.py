"""The WAMIT importer on the other WAMIT fixtures (issue 2, items 2-4) and on generated cases
(length scale, IMODE, generalised modes, .frc detection, radiation-only input)."""

from __future__ import annotations

import shutil
import warnings

import numpy as np
import pytest
import xarray as xr

import hydro2vessel as h2v
from hydro2vessel.errors import ConventionError, FormatError, ParseError
from hydro2vessel.formats.wamit import reader as wamit
from hydro2vessel.transforms import move_reference_point

from conftest import sample

T6 = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])  # conventions.md §10.2/10.4: z up, y port -> canonical


# ---------------------------------------------------------------------------------------------
# capytaine-cylinder: the same run as netCDF (capytaine conventions) and as WAMIT files
# ---------------------------------------------------------------------------------------------
def _capytaine_netcdf_in_canonical_frame():
    """cylinder.nc converted by hand from conventions.md §10.4, independent of hydro2vessel:
    conjugate (exp(-i omega t) -> exp(+i omega t)); T = diag(1,-1,-1,1,-1,-1) on vectors and
    T X T on matrices; beta_can = -beta; omega = 0 and infinity split off. The rotation centre and
    the mesh origin are both at (0, 0, 0), so no reference-point move is needed."""
    raw = xr.open_dataset(sample("capytaine-cylinder", "cylinder.nc")).load()

    def cplx(name):
        v = raw[name]
        return (v.sel(complex="re") + 1j * v.sel(complex="im")).transpose("omega", "wave_direction", "influenced_dof")

    omega = raw.omega.values
    finite = np.isfinite(omega) & (omega > 0)
    A = raw.added_mass.transpose("omega", "influenced_dof", "radiating_dof").values
    B = raw.radiation_damping.transpose("omega", "influenced_dof", "radiating_dof").values
    M = np.outer(T6, T6)
    beta_can = np.mod(-raw.wave_direction.values, 2 * np.pi)
    order = np.argsort(beta_can)
    out = {
        "omega": omega[finite],
        "wave_direction": beta_can[order],
        "added_mass": A[finite] * M,
        "radiation_damping": B[finite] * M,
        "added_mass_zero_frequency": A[omega == 0][0] * M,
        "added_mass_infinite_frequency": A[np.isinf(omega)][0] * M,
        "hydrostatic_stiffness": raw.hydrostatic_stiffness.values * M,
    }
    for name in ("excitation_force", "Froude_Krylov_force", "diffraction_force"):
        out[name] = (np.conj(cplx(name).values[finite]) * T6)[:, order]
    return out


@pytest.fixture(scope="module")
def cylinder_wamit():
    return h2v.read(sample("capytaine-cylinder", "cylinder.1"), rho=1025.0, g=9.81,
                    source_code="capytaine", mirror=False)


def test_capytaine_wamit_files_agree_with_netcdf(cylinder_wamit):
    ref = _capytaine_netcdf_in_canonical_frame()
    ds = cylinder_wamit
    np.testing.assert_allclose(ds.omega.values, ref["omega"], rtol=1e-6)
    np.testing.assert_allclose(ds.wave_direction.values, ref["wave_direction"], atol=1e-9)
    for name in ("added_mass", "radiation_damping", "added_mass_zero_frequency",
                 "added_mass_infinite_frequency", "hydrostatic_stiffness"):
        ours = ds[name].values[0] if "forward_speed" in ds[name].dims else ds[name].values
        err = np.abs(ours - ref[name]).max() / np.abs(ref[name]).max()
        assert err < 1e-5, (name, err)
    for name in ("excitation_force", "Froude_Krylov_force", "diffraction_force"):
        ours = ds[name].values[0]
        err = np.abs(ours - ref[name]).max() / np.abs(ref[name]).max()
        assert err < 1e-5, (name, err)


def test_capytaine_dot1_holds_the_transpose_and_the_reader_does_not_guess():
    """wamit.md P2: capytaine writes added_mass[influenced=J, radiating=I] on a line 'I J'.

    A15 and A51 differ by 0.3 % in this run, so the swap is visible. Read as WAMIT's own file
    (the default), the matrix is the transpose of capytaine's; the reader only warns about the
    signature (no header, tabs, I fastest) and leaves the decision to the user."""
    raw = xr.open_dataset(sample("capytaine-cylinder", "cylinder.nc"))
    A_nc = raw.added_mass.sel(omega=raw.omega.values[1]).transpose("influenced_dof", "radiating_dof").values
    with pytest.warns(wamit.WamitWarning, match="capytaine"):
        as_wamit = h2v.read(sample("capytaine-cylinder", "cylinder.1"), rho=1025.0, g=9.81, mirror=False)
    A_file = as_wamit.added_mass.values[0, 0] * np.outer(T6, T6)
    assert abs(A_nc[0, 4] / A_nc[4, 0] - 1) > 1e-3  # detectable asymmetry
    np.testing.assert_allclose(A_file, A_nc.T, rtol=1e-5, atol=1e-8 * np.abs(A_nc).max())
    assert not np.allclose(A_file, A_nc, rtol=1e-4)
    assert "looks capytaine-written" in as_wamit.attrs["history"]


def test_capytaine_cylinder_heading_mirroring_confirmed_by_data():
    ds = h2v.read(sample("capytaine-cylinder", "cylinder.1"), rho=1025.0, g=9.81, source_code="capytaine")
    np.testing.assert_allclose(np.degrees(ds.wave_direction.values), np.arange(0, 360, 45), atol=1e-9)
    assert "confirmed by the data" in ds.attrs["history"]
    # the mirrored 45 deg heading equals s * X(315 deg)
    s = np.array([1, -1, 1, -1, 1, -1])
    X = ds.excitation_force.values[0]
    np.testing.assert_allclose(X[:, 1], s * X[:, 7], rtol=0, atol=0)


# ---------------------------------------------------------------------------------------------
# rm3: two bodies
# ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def rm3():
    return h2v.read(sample("wecsim-rm3-wamit", "rm3.out"), rho=1000.0)


def test_rm3_two_bodies_twelve_dofs(rm3):
    labels = [str(v) for v in rm3.influenced_dof.values]
    assert labels == [f"{b}__{d}" for b in ("float", "spar") for d in
                      ("Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw")]
    assert list(rm3.body.values) == ["float", "spar"]
    # body-body coupling blocks are present: rm3.1 (3,9) = -359.4 at the first period, dimensional x rho
    raw = [line.split() for line in open(sample("wecsim-rm3-wamit", "rm3.1")).read().splitlines()[1:]]
    row = next(r for r in raw if len(r) == 5 and r[1] == "3" and r[2] == "9")
    omega = 2 * np.pi / float(row[0])
    value = rm3.added_mass.sel(omega=omega, method="nearest").sel(
        influenced_dof="float__Heave", radiating_dof="spar__Heave").values[0]
    np.testing.assert_allclose(value, float(row[3]) * 1000.0 * 1.0, rtol=1e-7)  # heave-heave: T3*T3 = +1
    assert np.abs(rm3.added_mass.sel(influenced_dof=labels[:6], radiating_dof=labels[6:]).values).max() > 0


def test_rm3_per_body_reference_points_and_mass(rm3):
    # XBODY z = -0.72 and -21.29 (z up) -> canonical z down +0.72 and +21.29
    np.testing.assert_allclose(rm3.reference_point.values, [[0, 0, 0.72], [0, 0, 21.29]], atol=1e-12)
    # .mmx MASS(1,1)/RHO = 725.8333 and 886.6873
    np.testing.assert_allclose(rm3.inertia_matrix.values[0, 0], 725.8333 * 1000, rtol=1e-6)
    np.testing.assert_allclose(rm3.inertia_matrix.values[6, 6], 886.6873 * 1000, rtol=1e-6)
    # CB of the float: body z -0.573 below the body origin at -0.72 -> canonical 1.293 m below WL
    np.testing.assert_allclose(rm3.center_of_buoyancy.values[0, 2], 0.72 + 0.572734, rtol=1e-6)
    # headers (NUMHDR=1) were skipped and infinite-frequency and zero-frequency blocks kept
    assert rm3.attrs["added_mass_zero_frequency_source"] == "computed"
    assert rm3.attrs["added_mass_infinite_frequency_source"] == "computed"


# ---------------------------------------------------------------------------------------------
# sphere: header lines, .7/.8/.9 drift, no .out, only the infinite-frequency block
# ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def sphere():
    return h2v.read(sample("wecsim-sphere-drift-wamit", "sphere.1"), rho=1000.0, g=9.81)


def _surge_drift(sphere):
    sel = dict(influenced_dof="Surge", forward_speed=0, wave_direction=0)
    return (sphere.omega.values, sphere.mean_drift_force_momentum.sel(sel).values,
            sphere.mean_drift_force_pressure.sel(sel).values,
            sphere.mean_drift_force_control_surface.sel(sel).values)


def test_sphere_drift_methods_agree_in_surge(sphere):
    """.8 (momentum, far field), .7 (control surface) and .9 (pressure integration) in surge.

    The run has no irregular-frequency removal (IRR=0 in sphere.cfg): above kR ~ pi (about
    5.5 rad/s for R = 1 m) all methods carry irregular-frequency errors, so the comparison stops
    there. Momentum and control surface agree within 5 % wherever the drift is significant
    (above 5 % of its peak). Pressure integration agrees within 5 % where the sphere is short
    compared with the wavelength (kR <= 0.85, omega <= 2.9 rad/s); at shorter waves the .9 file
    itself departs (see the next test), as pressure integration does on a coarse mesh."""
    omega, d8, d9, d7 = _surge_drift(sphere)
    significant = (np.abs(d8) > 0.05 * np.abs(d8).max()) & (omega**2 / 9.81 * 1.0 < np.pi)
    assert significant.sum() > 50
    assert np.max(np.abs(d7[significant] / d8[significant] - 1)) < 0.05
    resolved = significant & (omega**2 / 9.81 * 1.0 <= 0.85)
    assert resolved.sum() >= 2  # 2.80 and 2.85 rad/s: the only significant points with kR <= 0.85
    assert np.max(np.abs(d9[resolved] / d8[resolved] - 1)) < 0.05
    # waves travel towards +x (beta = 0): the drift pushes the sphere along +x
    assert np.all(d8[significant] > 0)


def test_sphere_pressure_drift_departs_in_short_waves_in_the_file_itself(sphere):
    """Not a parsing effect: the raw .9 line at T = 1.256637 s (omega = 5 rad/s) holds a surge
    drift of -0.1302422 rho g A^2 L where .8 and .7 hold +0.5319 and +0.5336."""
    omega, d8, d9, d7 = _surge_drift(sphere)
    k = int(np.argmin(np.abs(omega - 5.0)))
    np.testing.assert_allclose(d9[k] / (1000 * 9.81), -0.1302422, rtol=1e-6)
    np.testing.assert_allclose(d8[k] / (1000 * 9.81), 0.5319165, rtol=1e-6)
    np.testing.assert_allclose(d7[k] / (1000 * 9.81), 0.5336120, rtol=1e-6)


def test_sphere_modes_of_each_drift_method(sphere):
    m8 = sphere.mean_drift_force_momentum
    assert np.isnan(m8.sel(influenced_dof=["Heave", "Roll", "Pitch"]).values).all()  # .8 has 1, 2, 6 only
    assert np.isfinite(m8.sel(influenced_dof=["Surge", "Sway", "Yaw"]).values).all()
    assert np.isfinite(sphere.mean_drift_force_control_surface.values).all()
    alt = sphere.mean_drift_force_pressure_alternative_moments
    pressure = sphere.mean_drift_force_pressure
    np.testing.assert_array_equal(alt.sel(influenced_dof=["Surge", "Sway", "Heave"]).values,
                                  pressure.sel(influenced_dof=["Surge", "Sway", "Heave"]).values)
    assert np.isfinite(alt.values).all()
    assert sphere.attrs["mean_drift_force_source"].startswith("WAMIT .7")


def test_sphere_has_infinite_but_no_zero_frequency_block(sphere):
    """conventions.md §11: the omega = 0 input became the PER = 0 (infinite-frequency) block."""
    A_inf = sphere.added_mass_infinite_frequency.sel(influenced_dof="Heave", radiating_dof="Heave").item()
    assert sphere.attrs["added_mass_infinite_frequency_source"] == "computed"
    assert np.isnan(sphere.added_mass_zero_frequency.values).all()
    assert sphere.attrs["added_mass_zero_frequency_source"] == "missing"
    # short-wave value: A33(inf) = 1.040 rho, A33(10 rad/s) = 0.989 rho, A33(0.05) = 1.733 rho (wamit.md §3)
    np.testing.assert_allclose(A_inf / 1000, 1.040, atol=0.005)


def test_sphere_without_rho_or_g_is_a_clear_error():
    with pytest.raises(FormatError, match="give g"):
        h2v.read(sample("wecsim-sphere-drift-wamit", "sphere.1"), rho=1000.0)
    with pytest.raises(FormatError, match="give rho"):
        h2v.read(sample("wecsim-sphere-drift-wamit", "sphere.1"), g=9.81)


# ---------------------------------------------------------------------------------------------
# generated cases
# ---------------------------------------------------------------------------------------------
def _rescale_tanker(folder, L):
    """Copy of the tanker with the length scale L: the physical (dimensional) case is unchanged,
    so every non-dimensional number is re-expressed with the exponents of wamit.md §8:
    A/(rho L^k), B/(rho omega L^k), C/(rho g L^(k-1)), X/(rho g L^m), Xi*L^n, F/(rho g L^m)
    with k = 3/4/5, m = 2 (forces) / 3 (moments), n = 0/1, drift m = 1/2."""
    src = sample("mss-tanker-wamit")
    for ext in ("cfg", "pot", "frc", "out", "hst"):
        shutil.copy(src / f"tanker.{ext}", folder / f"tanker.{ext}")
    out = (folder / "tanker.out").read_text()
    (folder / "tanker.out").write_text(out.replace("Length scale:        1.00000", f"Length scale:        {L:.5f}"))
    rot = lambda i: 1 if (i - 1) % 6 >= 3 else 0  # noqa: E731

    def rewrite(ext, scale_of_row, value_cols):
        lines = (src / f"tanker.{ext}").read_text().splitlines()
        new = []
        for line in lines:
            t = line.split()
            factor = scale_of_row(t)
            for c in value_cols(t):
                t[c] = f"{float(t[c]) * factor:.6E}"
            new.append(" ".join(t))
        (folder / f"tanker.{ext}").write_text("\n".join(new) + "\n")

    rewrite("1", lambda t: L ** -(3 + rot(int(t[1])) + rot(int(t[2]))), lambda t: range(3, len(t)))
    rewrite("3", lambda t: L ** -(2 + rot(int(t[2]))), lambda t: (3, 5, 6))
    rewrite("4", lambda t: L ** rot(int(t[2])), lambda t: (3, 5, 6))
    rewrite("9", lambda t: L ** -(1 + rot(abs(int(t[3])))), lambda t: (4, 6, 7))
    rewrite("hst", lambda t: L ** -(2 + rot(int(t[0])) + rot(int(t[1]))), lambda t: (2,))


@pytest.mark.parametrize("L", [2.5])
def test_length_scale_is_undone_exactly(tmp_path, tanker, L):
    _rescale_tanker(tmp_path, L)
    scaled = h2v.read(tmp_path / "tanker.out", particulars=sample("mss-tanker-wamit", "particulars.toml"))
    assert scaled.attrs["length_scale"] == L
    for name in ("added_mass", "radiation_damping", "added_mass_infinite_frequency", "hydrostatic_stiffness",
                 "excitation_force", "motion_rao", "mean_drift_force"):
        a, b = scaled[name].values, tanker[name].values
        err = np.nanmax(np.abs(a - b)) / np.nanmax(np.abs(b))
        assert err < 2e-6, (name, err)


def _mini_case(folder, *, imode=(1, 1, 1, 1, 1, 1), newmds=0, pairs=None, cfg=True):
    """A two-period radiation-only WAMIT case written by the test."""
    n = 6 + newmds
    if cfg:
        text = "IPERIO=1\nNUMHDR=0\n" + (f"NEWMDS(1)={newmds}\n" if newmds else "")
        (folder / "mini.cfg").write_text(text)
    (folder / "mini.pot").write_text("mini\n-1 HBOT\n1 1\n2 NPER\n5.0 10.0\n1\n0.0\n1\nmini.gdf\n0 0 0 0\n"
                                     + " ".join(map(str, imode)) + "\n")
    pairs = pairs or [(i, j) for i in range(1, n + 1) for j in range(1, n + 1)]
    rows = []
    for per in (5.0, 10.0):
        for i, j in pairs:
            rows.append(f"{per:.6E} {i} {j} {i * 10 + j + per:.6E} {0.5 * (i + j) + per:.6E}")
    (folder / "mini.1").write_text("\n".join(rows) + "\n")
    return folder / "mini.1"


def test_modes_not_solved_are_nan_and_absent_pairs_zero(tmp_path):
    solved = [1, 2, 3, 4, 5]
    pairs = [(i, j) for i in solved for j in solved if (i + j) % 2 == 0]
    path = _mini_case(tmp_path, imode=(1, 1, 1, 1, 1, 0), pairs=pairs)
    ds = h2v.read(path, rho=1000.0, g=9.81, mirror=False)
    A = ds.added_mass.values[0]
    assert np.isnan(A[:, 5, :]).all() and np.isnan(A[:, :, 5]).all()  # yaw not computed
    assert np.all(A[:, 0, 1] == 0)  # (1, 2) never written, both solved: zero by symmetry
    assert "excitation_force" not in ds and "motion_rao" not in ds  # radiation only


def test_generalised_modes_get_their_own_labels(tmp_path):
    path = _mini_case(tmp_path, newmds=1)
    ds = h2v.read(path, rho=1000.0, g=9.81, mirror=False)
    assert [str(v) for v in ds.influenced_dof.values][-1] == "mode7"
    # generalised modes are carried through untouched by the axis conversion: A(7,7) = rho (77 + PER)
    np.testing.assert_allclose(ds.added_mass.values[0, 1, 6, 6], 1000.0 * (77 + 5.0))
    with pytest.raises(ConventionError, match="generalised modes"):
        move_reference_point(ds, [1.0, 0.0, 0.0])


def test_a_pair_missing_at_one_period_is_an_error(tmp_path):
    path = _mini_case(tmp_path)
    lines = path.read_text().splitlines()
    del lines[40]  # one (I, J) row of the second period
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ParseError, match=r"mini\.1:\d+: expected a row for mode pair"):
        h2v.read(path, rho=1000.0, g=9.81, mirror=False)


def test_frc_alternative_detected_from_structure_and_checked_against_cfg(tmp_path):
    for ext in ("1", "3", "4", "hst", "pot", "frc", "out"):
        shutil.copy(sample("mss-tanker-wamit", f"tanker.{ext}"), tmp_path)
    ds = h2v.read(tmp_path / "tanker.1")  # no .cfg: alternative 2 from the structure, rho from the .out
    assert "alternative 2" in ds.attrs["inertia_matrix_source"]
    (tmp_path / "tanker.cfg").write_text("IALTFRC=1\nIALTPOT=1\n")
    with pytest.raises(ParseError, match=r"tanker\.frc:5: expected the layout of \.frc alternative 1"):
        h2v.read(tmp_path / "tanker.1")


def test_cfg_parsing_rules():
    import io

    cfg = wamit.parse_cfg(io.StringIO("! comment\n ipltdat=5\nIRR =1\nISOR=0 (omit ISOR)\nNEWMDS(2)=4\n"
                                      "USERID_PATH=c:\\WAMITv63"))
    assert dict(cfg) == {"IPLTDAT": "5", "IRR": "1", "ISOR": "0", "NEWMDS(2)": "4", "USERID_PATH": "c:\\WAMITv63"}


def test_old_pot_form_reads_only_nper_periods():
    with open(sample("mss-tanker-wamit", "tanker.pot")) as handle:
        pot = wamit.parse_pot(handle, 1)
    assert pot.form == "old" and pot.periods.size == 60  # the line holds 62 values
    assert pot.periods[0] == -1 and pot.periods[1] == 0 and pot.periods[-1] == 163.88
    assert pot.headings_deg.tolist() == list(range(0, 190, 10))


def test_hams_option_conjugates_the_excitation(tanker):
    ds = h2v.read(sample("mss-tanker-wamit", "tanker.out"), source_code="hams",
                  particulars=sample("mss-tanker-wamit", "particulars.toml"))
    np.testing.assert_allclose(ds.excitation_force.values, np.conj(tanker.excitation_force.values), rtol=0, atol=0)
    np.testing.assert_allclose(ds.motion_rao.values, tanker.motion_rao.values, rtol=0, atol=0)
    assert "HAMS" in ds.attrs["history"]


def test_no_warnings_on_clean_fixtures():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        h2v.read(sample("mss-tanker-wamit", "tanker.out"))
        h2v.read(sample("wecsim-cylinder", "wamit", "cyl.out"), rho=1000.0)


def test_cylinder_excitation_is_froude_krylov_plus_diffraction():
    """.3 = .3fk + .3sc (three files, one identity), and finite depth (3 m) read from the .out."""
    ds = h2v.read(sample("wecsim-cylinder", "wamit", "cyl.out"), rho=1000.0)
    total = ds.excitation_force.values
    parts = ds.Froude_Krylov_force.values + ds.diffraction_force.values
    np.testing.assert_allclose(parts, total, rtol=0, atol=2e-6 * np.abs(total).max())
    assert float(ds.water_depth) == 3.0 and ds.attrs["water_depth"] == 3.0


def test_frequency_output_column(tmp_path):
    """IPEROUT=2: the first column is omega (rad/s), not a period."""
    path = _mini_case(tmp_path, cfg=False)
    (tmp_path / "mini.cfg").write_text("IPERIN=2\nIPEROUT=2\n")  # .pot values are frequencies too
    ds = h2v.read(path, rho=1000.0, g=9.81, mirror=False)
    np.testing.assert_allclose(ds.omega.values, [5.0, 10.0])
    # damping is B = rho omega Bbar with omega the frequency itself: B(1,1) at omega 5 = 1000*5*(1+5)
    np.testing.assert_allclose(ds.radiation_damping.values[0, 0, 0, 0], 1000 * 5.0 * (1 + 5.0))
