"""The WAMIT format package: the reader on every WAMIT fixture and on generated cases (length scale,
IMODE, generalised modes, .frc detection, radiation-only input), against MSS's own conversion of the
tanker, and the writer (round trips, WAMIT's layout and non-dimensionalisation, OpenFAST's layout)."""

from __future__ import annotations

import os
import shutil
import warnings

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

import hydro2vessel as h2v
from hydro2vessel import transforms
from hydro2vessel.cli import main
from hydro2vessel.errors import ConventionError, ExportError, FormatError, ParseError
from hydro2vessel.formats.base import ExportWarning
from hydro2vessel.formats.capytaine import reader as capytaine_reader
from hydro2vessel.formats.wamit import reader as wamit
from hydro2vessel.formats.wamit import writer as wamit_export
from hydro2vessel.physics import rao_agreement, solve_motion_rao
from hydro2vessel.transforms import move_reference_point, wavenumber

from conftest import fixture_dataset, no_warning, sample

# ---------------------------------------------------------------------------------------------
# reader: the WAMIT fixtures and generated cases
# ---------------------------------------------------------------------------------------------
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

# ---------------------------------------------------------------------------------------------
# reader: against MSS's conversion of the tanker (tanker.mat, wamit2vessel)
# ---------------------------------------------------------------------------------------------
DOFS = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]


def _relative_to_largest(ours, theirs):
    return np.max(np.abs(ours - theirs)) / np.max(np.abs(theirs))


def _mss_complex(mss, kind, dof):
    """MSS RAO cell (omega, heading, speed slot 1) as complex numbers."""
    return mss[kind]["amp"][dof][:, :, 0] * np.exp(1j * mss[kind]["phase"][dof][:, :, 0])


def test_grids_match_mss_layout(tanker, tanker_mss):
    freqs = tanker_mss["freqs"]
    assert freqs[0] == 0 and freqs[-1] == 10  # MSS's placeholders for omega = 0 and infinity
    np.testing.assert_allclose(tanker.omega.values, freqs[1:-1], rtol=1e-12)
    np.testing.assert_allclose(tanker.omega.values, tanker_mss["motionRAO"]["w"], rtol=1e-12)
    np.testing.assert_allclose(tanker.wave_direction.values, tanker_mss["headings"], atol=1e-12)
    assert tanker.sizes["wave_direction"] == 36
    assert "omega" not in tanker["added_mass_infinite_frequency"].dims  # never a placeholder frequency


@pytest.mark.parametrize("ours, slot", [
    ("added_mass", slice(1, -1)), ("radiation_damping", slice(1, -1)),
    ("added_mass_zero_frequency", 0), ("added_mass_infinite_frequency", -1)])
def test_radiation_matrices_agree_with_mss(tanker, tanker_mss, ours, slot):
    name = "A" if ours != "radiation_damping" else "B"
    theirs = tanker_mss[name][:, :, slot]
    values = tanker[ours].values[0]
    if values.ndim == 3:
        values = values.transpose(1, 2, 0)
    assert _relative_to_largest(values, theirs) < 1e-6


def test_mss_damping_slots_at_zero_and_infinity_are_zero(tanker_mss):
    assert np.all(tanker_mss["B"][:, :, 0] == 0) and np.all(tanker_mss["B"][:, :, -1] == 0)


def test_rigid_body_mass_agrees_with_mss(tanker, tanker_mss):
    assert _relative_to_largest(tanker.inertia_matrix.values, tanker_mss["MRB"]) < 1e-6


def test_restoring_agrees_with_mss_to_out_precision(tanker, tanker_mss):
    # MSS reads C from the 5-digit .out listing; the .hst has 7 digits. MSS keeps C46, the
    # equilibrium residue hydro2vessel zeroes at import and records: put the recorded value back
    import json

    step = [s for s in json.loads(tanker.attrs["completion_steps"]) if s["step"] == "equilibrium_residues"][0]
    C = tanker.hydrostatic_stiffness.values.copy()
    labels = list(tanker.influenced_dof.values)
    for key, entry in step["zeroed"].items():
        i, j = (labels.index(part) for part in key.split("-"))
        assert C[i, j] == 0.0
        C[i, j] = entry["value"]
    assert list(step["zeroed"]) == ["Roll-Yaw"]
    C_mss = tanker_mss["C"][:, :, 0]
    assert _relative_to_largest(C, C_mss) < 1e-4
    # ... and the difference is print precision, not a convention: relative error per entry <= 5e-5
    mask = np.abs(C_mss) > 1e-6 * np.abs(C_mss).max()
    rel = np.abs(C[mask] / C_mss[mask] - 1)
    assert rel.max() < 6e-5


@pytest.mark.parametrize("kind, var", [("forceRAO", "excitation_force"), ("motionRAO", "motion_rao")])
@pytest.mark.parametrize("dof", range(6))
def test_raos_agree_with_mss_on_all_headings(tanker, tanker_mss, kind, var, dof):
    """MSS mirrors the RAOs correctly in this file: all 36 headings agree.

    MSS stores amplitude and phase (phases not wrapped): compare complex values. Significant =
    amplitude above 1e-3 of the DOF's peak; the files print 7 digits.
    """
    ours = tanker[var].values[0][:, :, dof]
    theirs = _mss_complex(tanker_mss, kind, dof)
    significant = np.abs(theirs) > 1e-3 * np.abs(theirs).max()
    amplitude = np.abs(np.abs(ours[significant]) / np.abs(theirs[significant]) - 1)
    phase = np.abs(np.angle(ours[significant] / theirs[significant]))
    assert amplitude.max() < 1e-5
    assert phase.max() < 1e-5


@pytest.mark.parametrize("cell, dof", [(0, "Surge"), (1, "Sway"), (2, "Yaw")])
def test_drift_agrees_with_mss_on_0_to_180(tanker, tanker_mss, cell, dof):
    ours = tanker.mean_drift_force.sel(influenced_dof=dof).values[0][:, :19]
    theirs = tanker_mss["driftfrc"]["amp"][cell][:, :19, 0]
    assert _relative_to_largest(ours, theirs) < 1e-5


def test_mss_mirrors_drift_from_the_wrong_heading(tanker, tanker_mss):
    """MSS deviation (conventions.md §9.5 item 1): drift at 220 deg is copied from 40 deg.

    For a port/starboard-symmetric hull, reflection in the centre plane maps 220 deg to 140 deg
    (2 pi - beta), so D(220) = s D(140) with s = (+, -, -) for surge, sway, yaw. The 40 deg waves
    travel in a different direction altogether (they are the mirror image of 320 deg).
    """
    beta = np.round(np.degrees(tanker.wave_direction.values)).astype(int)
    k220, k140, k40 = (int(np.nonzero(beta == b)[0][0]) for b in (220, 140, 40))
    D = tanker.mean_drift_force.values[0]
    mss = [tanker_mss["driftfrc"]["amp"][c][:, :, 0] for c in range(3)]
    # ours follows the reflection rule exactly ...
    np.testing.assert_allclose(D[:, k220, 0], D[:, k140, 0], rtol=0, atol=0)
    np.testing.assert_allclose(D[:, k220, 1], -D[:, k140, 1], rtol=0, atol=0)
    np.testing.assert_allclose(D[:, k220, 5], -D[:, k140, 5], rtol=0, atol=0)
    # ... MSS copies 40 deg (surge +, yaw -), which differs from the correct values
    np.testing.assert_allclose(mss[0][:, k220], D[:, k40, 0], rtol=1e-5, atol=1e-6 * np.abs(D[:, :, 0]).max())
    np.testing.assert_allclose(mss[2][:, k220], -D[:, k40, 5], rtol=1e-5, atol=1e-6 * np.abs(D[:, :, 5]).max())
    assert _relative_to_largest(mss[0][:, k220], D[:, k220, 0]) > 0.1


def test_mss_uses_five_digit_restoring_from_the_out_file(tanker, tanker_mss):
    """MSS deviation: C33 from the .out (10222 x rho g) instead of the .hst (1.022150E+04)."""
    rho_g = 1025.0 * 9.80665
    assert np.isclose(tanker_mss["C"][2, 2, 0], 10222.0 * rho_g, rtol=1e-12)
    assert np.isclose(tanker.hydrostatic_stiffness.values[2, 2], 1.022150e4 * rho_g, rtol=1e-12)


def test_inertia_inconsistency_is_reported_not_corrected(tanker):
    """conventions.md §7: the .frc mass matrix has M(3,5) = -m x_g but M(2,6) = 0 although
    x_g = 3.93 m. hydro2vessel keeps the matrix (MSS copies it too) and says so."""
    M = tanker.inertia_matrix.values
    m, xg = M[0, 0], float(tanker.center_of_gravity.values[0])
    assert np.isclose(M[2, 4], -m * xg, rtol=1e-6) and M[1, 5] == 0
    assert "M(2,6) = 0" in tanker.attrs["history"]
    import hydro2vessel as h2v
    assert any(f.code == "inertia_cg" for f in h2v.validate(tanker))


def test_sparse_pairs_are_zero_by_symmetry_not_missing(tanker):
    A = tanker.added_mass.values[0]
    assert np.all(A[:, 0, 1] == 0) and not np.isnan(A).any()  # surge-sway never written: zero
    assert tanker.attrs["hull_symmetry"] == "xz"


def test_rao_equation_closes_with_external_damping(tanker):
    """conventions.md §5.2: the .4 RAOs solve the equation of motion with the .frc external
    damping, up to 1.5 rad/s: median below 0.5 % per DOF, worst a few percent (surge); with
    -i omega the solve misses by tens of percent."""
    band = dict(omega=slice(0, 1.5))
    ours = solve_motion_rao(tanker).sel(band)
    agreement = rao_agreement(tanker.motion_rao.sel(band), ours, significance=0.1)
    assert set(agreement) == set(DOFS)
    for dof, (median, worst) in agreement.items():
        assert median < 5e-3, (dof, median)
        assert worst < 0.06, (dof, worst)
    flipped = tanker.copy()
    flipped["radiation_damping"] = -tanker.radiation_damping
    flipped["external_damping"] = -tanker.external_damping
    wrong = rao_agreement(tanker.motion_rao.sel(band), solve_motion_rao(flipped).sel(band), 0.1)
    assert max(w for _, w in wrong.values()) > 0.2


def test_long_wave_limits(tanker):
    """conventions.md §5.3 at the lowest frequency (0.038 rad/s), canonical frame.

    Checked in head, following and beam seas: in oblique seas the free (unrestrained) yaw
    response of the tanker couples into sway at CO, which the simple limits ignore."""
    w = float(tanker.omega[0])
    k = float(wavenumber(w, np.inf, float(tanker.g)))
    xi = tanker.motion_rao.isel(forward_speed=0, omega=0)
    for beta_deg in (0, 90, 180, 270):
        sel = xi.sel(wave_direction=np.radians(beta_deg), method="nearest")
        b = np.radians(beta_deg)
        np.testing.assert_allclose(complex(sel.sel(radiating_dof="Heave")), -1.0, atol=0.02)
        if abs(np.sin(b)) > 0.5:
            np.testing.assert_allclose(complex(sel.sel(radiating_dof="Sway")), -1j * np.sin(b), atol=0.03)
            np.testing.assert_allclose(complex(sel.sel(radiating_dof="Roll")), 1j * k * np.sin(b),
                                       rtol=0.05)
        if abs(np.cos(b)) > 0.5:
            np.testing.assert_allclose(complex(sel.sel(radiating_dof="Pitch")), -1j * k * np.cos(b),
                                       rtol=0.05)
    # heave force -> -C33 (the hydrostatic part dominates in heave at this frequency)
    F3 = complex(tanker.excitation_force.isel(forward_speed=0, omega=0).sel(
        wave_direction=np.pi, influenced_dof="Heave"))
    C33 = float(tanker.hydrostatic_stiffness.sel(influenced_dof="Heave", radiating_dof="Heave"))
    np.testing.assert_allclose(F3, -C33, rtol=0.02)


def test_provenance_and_conventions_are_recorded(tanker):
    import json

    attrs = tanker.attrs
    files = json.loads(attrs["source_files"])
    assert {f["path"] for f in files} >= {"tanker.1", "tanker.3", "tanker.4", "tanker.9", "tanker.out"}
    assert all(len(f["sha256"]) == 64 for f in files)
    assert attrs["source_code"] == "WAMIT" and attrs["source_version"] == "6.314"
    assert attrs["time_convention"] == "x(t) = Re{X exp(+i omega t)}"
    assert attrs["reference_point_name"] == "CO"
    assert attrs["Lpp"] == 246.0 and float(tanker.draught) == 10.0
    assert attrs["added_mass_infinite_frequency_source"] == "computed"
    for name, var in tanker.data_vars.items():
        assert "units" in var.attrs and "long_name" in var.attrs, name

# ---------------------------------------------------------------------------------------------
# writer: WAMIT numeric files
# ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def cyl(wamit_cases):
    return wamit_cases["cyl"]


@pytest.fixture(scope="module")
def capy():
    return fixture_dataset("capytaine-cylinder")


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


@pytest.mark.parametrize("length_scale", [1.0, 2.5])
@pytest.mark.parametrize("case", ["cyl", "tanker", "sphere", "rm3"])
def test_wamit_round_trip(tmp_path, wamit_cases, case, length_scale):
    original = wamit_cases[case]
    nbody = original.sizes.get("body", 1)
    if nbody > 1:   # the export refers every body to the global origin (XBODY = 0)
        original = transforms.move_reference_point(original, np.zeros((nbody, 3)))
    with pytest.warns(ExportWarning) if case in ("tanker", "sphere") else no_warning(ExportWarning):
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
def test_wamit_exponents_follow_wamit_md_8(tmp_path, cyl, wamit_cases):
    tanker = wamit_cases["tanker"]
    """ULEN = 2.5: the written numbers against the non-dimensionalisation table of wamit.md §8,
    computed here from the canonical dataset (WAMIT axes: T X T, beta_W = -beta)."""
    L = 2.5
    rho, g = 1000.0, 9.81
    wamit_export.write(cyl, tmp_path / "cyl", length_scale=L)
    f, w = 10, float(cyl["omega"][10])
    per = 2 * np.pi / w
    one = {(int(r[1]), int(r[2])): r[3:] for r in _lines(tmp_path / "cyl.1") if abs(r[0] - per) < 1e-6 * per}
    A = cyl["added_mass"].isel(forward_speed=0, omega=f).values * np.outer(T6, T6)
    B = cyl["radiation_damping"].isel(forward_speed=0, omega=f).values * np.outer(T6, T6)
    for (i, j), k in (((1, 1), 3), ((3, 3), 3), ((1, 5), 4), ((5, 1), 4), ((5, 5), 5), ((4, 4), 5)):
        assert one[(i, j)][0] == pytest.approx(A[i - 1, j - 1] / (rho * L**k), rel=1e-6)
        assert one[(i, j)][1] == pytest.approx(B[i - 1, j - 1] / (rho * w * L**k), rel=1e-6)
    hst = {(int(r[0]), int(r[1])): r[2] for r in _lines(tmp_path / "cyl.hst")}
    C = cyl["hydrostatic_stiffness"].values * np.outer(T6, T6)
    for (i, j), k in (((3, 3), 2), ((4, 4), 4), ((5, 5), 4)):
        assert hst[(i, j)] == pytest.approx(C[i - 1, j - 1] / (rho * g * L**k), rel=1e-6)
    three = {int(r[2]): complex(r[5], r[6]) for r in _lines(tmp_path / "cyl.3") if abs(r[0] - per) < 1e-6 * per}
    X = cyl["excitation_force"].isel(forward_speed=0, omega=f, wave_direction=0).values * T6
    for i, m in ((1, 2), (3, 2), (5, 3)):
        assert three[i] == pytest.approx(X[i - 1] / (rho * g * L**m), rel=1e-6)
    # RAOs: rotations Xi_bar = Xi L (rad/m -> per unit length scale), translations unchanged
    wamit_export.write(tanker, tmp_path / "tanker", length_scale=L)
    wt = float(tanker["omega"][5])
    pt = 2 * np.pi / wt
    beta_can = float(tanker["wave_direction"][3])                    # 30 deg canonical = WAMIT 330 deg
    four = {int(r[2]): complex(r[5], r[6]) for r in _lines(tmp_path / "tanker.4")
            if abs(r[0] - pt) < 1e-6 * pt and abs(r[1] - (360 - np.degrees(beta_can))) < 1e-4}
    xi = tanker["motion_rao"].isel(forward_speed=0, omega=5, wave_direction=3).values * T6
    assert four[3] == pytest.approx(xi[2], rel=1e-6)
    assert four[5] == pytest.approx(xi[4] * L, rel=1e-6)
    # mean drift: forces / (rho g L), moments / (rho g L^2)
    sphere = wamit_cases["sphere"]
    wamit_export.write(sphere, tmp_path / "sphere", length_scale=L)
    ws = float(sphere["omega"][3])
    ps = 2 * np.pi / ws
    eight = {int(r[3]): r[6] for r in _lines(tmp_path / "sphere.8") if abs(r[0] - ps) < 1e-6 * ps and r[1] == 0}
    D = sphere["mean_drift_force_momentum"].isel(forward_speed=0, omega=3).sel(wave_direction=0.0).values * T6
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
