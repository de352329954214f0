"""The same body computed by different codes lands on the same canonical dataset.

``sample_data/wecsim-cylinder``: one vertical cylinder (radius 0.35 m, draft 0.63 m) computed by
WAMIT, Nemoh, AQWA (3 m depth) and capytaine 2.3.1 (50 m depth), each in its own frame, time
convention and units. ``sample_data/capytaine-cylinder``: one capytaine 3.0 run written as
netCDF, as WAMIT files and as Nemoh files. Agreement after import is the independent evidence
that each reader's conjugation, axes, heading map and scaling are right: a sign or conjugation
error in any of them shows as O(1) differences (see the negative controls).
"""

from __future__ import annotations

import shutil

import numpy as np
import pytest

import hydro2vessel as h2v
from hydro2vessel import transforms
from hydro2vessel.errors import FormatError
from hydro2vessel.formats import detect_format

from conftest import sample

CYL = ("wecsim-cylinder",)
DEPTH_SHALLOW, DEPTH_CAPYTAINE = 3.0, 50.0
AMPLITUDES = {"ASurgeSurge", "AHeaveHeave", "BSurgeSurge", "BHeaveHeave", "XSurge", "XHeave"}


@pytest.fixture(scope="module")
def codes():
    """The four canonical imports, at CO, all with the default options.

    WAMIT 7.2's .out does not print the water density and its .frc (alternative 1) has none, so
    the reader needs it: rho = 1000 kg/m3 is what the WEC-Sim case used for its Nemoh and
    capytaine runs (and what BEMIO assumes). The comparison below normalises every code by its
    own rho and g (A/rho, B/rho, X/(rho g), as in formats/README.md §6), so
    the WAMIT numbers compared are the file's non-dimensional values whatever rho is chosen.
    """
    with pytest.warns(UserWarning):  # capytaine 2.3.1: no rotation_center; AQWA: placeholder inertia
        out = {
            "WAMIT": h2v.read(sample(*CYL, "wamit", "cyl.out"), rho=1000.0),
            "Nemoh": h2v.read(sample(*CYL, "nemoh")),
            "capytaine": h2v.read(sample(*CYL, "capytaine", "cylinder_hydrodynamics.nc")),
            "AQWA": h2v.read(sample(*CYL, "aqwa", "cylinder.AH1")),
        }
    return out


def normalised(ds):
    """{quantity: (omega, values)} at beta = 0 (following seas), each code by its own rho, g."""
    d = ds.isel(forward_speed=0).sel(wave_direction=0.0)
    rho, g = float(ds["rho"]), float(ds["g"])
    A = d["added_mass"] / rho
    B = d["radiation_damping"] / rho
    X = d["excitation_force"] / (rho * g)
    out = {}
    for i, j in (("Surge", "Surge"), ("Heave", "Heave"), ("Surge", "Pitch"), ("Pitch", "Surge"),
                 ("Sway", "Roll"), ("Roll", "Sway")):
        out[f"A{i}{j}"] = A.sel(influenced_dof=i, radiating_dof=j).values
        out[f"B{i}{j}"] = B.sel(influenced_dof=i, radiating_dof=j).values
    for dof in ("Surge", "Heave"):
        out[f"X{dof}"] = X.sel(influenced_dof=dof).values
    return d["omega"].values, out


def on_grid(omega_src, values, omega):
    """Linear interpolation in omega onto ``omega`` (real and imaginary parts separately); NaN
    outside the source's range (never extrapolated)."""
    def one(v):
        return np.interp(omega, omega_src, v, left=np.nan, right=np.nan)
    if np.iscomplexobj(values):
        return one(values.real) + 1j * one(values.imag)
    return one(values)


RADIUS, DRAFT = 0.35, 0.63   # the cylinder (formats/README.md §6)


def first_irregular_frequency(radius=RADIUS, draft=DRAFT, g=9.81):
    """The lowest irregular frequency of a truncated vertical cylinder: the first eigenvalue of
    the interior Dirichlet problem, k = (j01 / a) coth(j01 T / a) (deep water; kh > 20 here).
    Nemoh v2, AQWA and capytaine 2.3.1 (no lid) did not remove irregular frequencies (WAMIT did,
    IRR = 1); above this one they are dense (8.2, 10.4, 12.0, 12.4 rad/s, ...) and those codes'
    results are no longer a reference for each other."""
    from scipy.special import jn_zeros

    j01 = jn_zeros(0, 1)[0]
    k = j01 / radius / np.tanh(j01 * draft / radius)
    return float(np.sqrt(g * k))


def comparable(omega, code):
    """Where a code is compared with WAMIT: below the first irregular frequency, and for the
    50 m capytaine run only where kh > pi at both depths."""
    mask = omega < first_irregular_frequency()
    return mask & kh_deep_enough(omega) if code == "capytaine" else mask


def kh_deep_enough(omega):
    """kh > pi at both 3 m and 50 m depth: where the depth no longer matters."""
    k3 = transforms.wavenumber(omega, DEPTH_SHALLOW, 9.81)
    k50 = transforms.wavenumber(omega, DEPTH_CAPYTAINE, 9.81)
    return (k3 * DEPTH_SHALLOW > np.pi) & (k50 * DEPTH_CAPYTAINE > np.pi)


def agreement(reference, candidate, omega_ref, omega_cand, mask=None):
    """The issue's criterion for one code against WAMIT. Returns {check: (passed, detail)}.

    Points: WAMIT's frequencies; the candidate is interpolated onto them where its grid differs
    (AQWA: 50 frequencies, 0.04-10.5 rad/s). Significant points: WAMIT value above 5 % of its
    maximum. At least 90 % of them must lie within 5 % (A, B of surge and heave; |X| of surge and
    heave) and within 10 degrees (phase of X); every coupling term (1-5, 2-4 of A and B) must have
    WAMIT's sign at every significant point.
    """
    same_grid = omega_cand.shape == omega_ref.shape and np.allclose(omega_cand, omega_ref, rtol=1e-6)
    results = {}
    for key, ref in reference.items():
        cand = candidate[key] if same_grid else on_grid(omega_cand, candidate[key], omega_ref)
        keep = np.isfinite(cand) & np.isfinite(ref) & (np.ones(ref.shape, bool) if mask is None else mask)
        significant = keep & (np.abs(ref) > 0.05 * np.nanmax(np.abs(ref[keep])))
        r, c = ref[significant], cand[significant]
        if key in AMPLITUDES:
            rel = np.abs(np.abs(c) - np.abs(r)) / np.abs(r)
            share = float(np.mean(rel <= 0.05))
            results[f"{key} amplitude"] = (share >= 0.9, f"{share:.1%} of {r.size} within 5 %")
            if key.startswith("X"):
                dphase = np.degrees(np.abs(np.angle(c / r)))
                share = float(np.mean(dphase <= 10.0))
                results[f"{key} phase"] = (share >= 0.9, f"{share:.1%} of {r.size} within 10 deg")
        else:  # coupling terms: the sign everywhere
            same = np.sign(c) == np.sign(r)
            results[f"{key} sign"] = (bool(same.all()), f"{int((~same).sum())} of {r.size} with the other sign")
    return results


def failures(results):
    return {k: v[1] for k, v in results.items() if not v[0]}


def test_the_compared_range():
    assert 8.1 < first_irregular_frequency() < 8.3   # AQWA's listing shows its spike at 8.15 rad/s
    omega = np.arange(1, 526) * 0.04
    assert comparable(omega, "Nemoh").sum() == 205                          # 0.04 - 8.20 rad/s
    assert comparable(omega, "capytaine").sum() == 126                      # 3.20 - 8.20 rad/s


# Nemoh v2's heave damping oscillates by up to 17 % around the other three codes between 4.5
# and 6.3 rad/s (in its own file; AQWA and capytaine agree with WAMIT to 3 % there), so it meets
# 5 % at 78 % of the significant points only. That one quantity is held to what it achieves.
KNOWN_DEVIATIONS = {("Nemoh", "BHeaveHeave amplitude"): (0.75, 0.20)}


@pytest.mark.parametrize("code", ["Nemoh", "capytaine", "AQWA"])
def test_codes_agree_with_wamit_in_the_canonical_frame(codes, code):
    omega_w, wamit = normalised(codes["WAMIT"])
    omega_c, other = normalised(codes[code])
    results = agreement(wamit, other, omega_w, omega_c, comparable(omega_w, code))
    failed = failures(results)
    for (who, key), (share, tolerance) in KNOWN_DEVIATIONS.items():
        if who == code:
            assert key in failed, f"{key} of {code} now meets the criterion: remove it from KNOWN_DEVIATIONS"
            del failed[key]
            r, c = wamit[key.split()[0]], other[key.split()[0]]
            keep = comparable(omega_w, code) & (np.abs(r) > 0.05 * np.nanmax(np.abs(r)))
            rel = np.abs(c[keep] / r[keep] - 1)
            assert np.mean(rel <= 0.05) >= share and rel.max() <= tolerance
    assert not failed, failed
    # the comparison covers what the issue names
    assert {"ASurgeSurge amplitude", "AHeaveHeave amplitude", "BSurgeSurge amplitude", "BHeaveHeave amplitude",
            "XSurge amplitude", "XHeave amplitude", "XSurge phase", "XHeave phase", "ASurgePitch sign",
            "ASwayRoll sign", "BSurgePitch sign", "BSwayRoll sign"} <= set(results)


def test_aqwa_is_compared_on_wamits_grid_by_interpolation(codes):
    omega_w, _ = normalised(codes["WAMIT"])
    omega_a, aqwa = normalised(codes["AQWA"])
    assert omega_a.size == 50 and omega_w.size == 525  # the grids differ: AQWA is interpolated
    inside = on_grid(omega_a, aqwa["AHeaveHeave"], omega_w)
    assert np.isfinite(inside).sum() == np.sum((omega_w >= omega_a[0]) & (omega_w <= omega_a[-1]))


def _sign_error(ds):
    """The result of a reader that forgot the axis map (T6 applied twice is the identity)."""
    T6 = np.diag([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])
    return transforms.apply_dof_maps(ds, T6, T6)


def _conjugation_error(ds):
    """The result of a reader that forgot to conjugate an exp(-i omega t) source."""
    out = ds.copy()
    for name, var in ds.data_vars.items():
        if np.iscomplexobj(var.values):
            out[name] = var.copy(data=np.conj(var.values))
    return out


@pytest.mark.parametrize("code", ["Nemoh", "AQWA"])
@pytest.mark.parametrize("error", [_sign_error, _conjugation_error])
def test_a_sign_or_conjugation_error_fails_the_criterion(codes, code, error):
    """Negative control: the criterion above is able to fail."""
    omega_w, wamit = normalised(codes["WAMIT"])
    omega_c, broken = normalised(error(codes[code]))
    failed = failures(agreement(wamit, broken, omega_w, omega_c, comparable(omega_w, code)))
    if error is _conjugation_error:
        assert "XSurge phase" in failed  # surge force about +90 deg, conjugated about -90 deg
    else:
        assert "XHeave phase" in failed and "ASurgePitch sign" in failed and "BSwayRoll sign" in failed


# ---------------------------------------------------------------------------------------------
# long-wave limits (conventions §5.3)
# ---------------------------------------------------------------------------------------------
def long_wave_force(ds, f):
    """F = [C - omega^2 (M_RB + A)] xi_w at frequency index f, beta = 0 (conventions §5.3),
    with xi_w the motion of a body that follows the wave: surge -i coth(kh) (the horizontal
    particle displacement at the surface; -i in deep water), heave -1, pitch -i k."""
    d = ds.isel(forward_speed=0, omega=f)
    w = float(d["omega"])
    k = float(transforms.wavenumber(w, float(ds["water_depth"]), float(ds["g"])))
    kh = k * float(ds["water_depth"])
    surge = -1j / np.tanh(kh) if np.isfinite(kh) else -1j
    xi = np.array([surge, 0, -1, 0, -1j * k, 0])
    if "inertia_matrix" in ds:
        M = ds["inertia_matrix"].values
    else:  # Nemoh: no mass matrix; m = rho * volume at the CG (rotational inertia enters at O(k^2))
        m = float(ds["mass"])
        r = ds["center_of_gravity"].values
        M = transforms.H_matrix(r).T @ np.diag([m, m, m, 0, 0, 0]) @ transforms.H_matrix(r)
    Z = ds["hydrostatic_stiffness"].values - w**2 * (M + d["added_mass"].values)
    return Z @ xi


@pytest.mark.parametrize("code", ["WAMIT", "Nemoh", "capytaine", "AQWA", "capytaine 3.0"])
def test_long_wave_limit_of_heave_and_pitch_force(codes, code):
    if code == "capytaine 3.0":
        ds = h2v.read(sample("capytaine-cylinder", "cylinder.nc"))
    else:
        ds = codes[code]
    X = ds["excitation_force"].isel(forward_speed=0).sel(wave_direction=0.0).values
    f = int(np.nonzero(np.isfinite(X).all(axis=1))[0][0])   # capytaine 2.3.1 has NaN at 0.04 rad/s
    expected = long_wave_force(ds, f)
    C33 = float(ds["hydrostatic_stiffness"].sel(influenced_dof="Heave", radiating_dof="Heave"))
    # F3 -> -C33 (+ the small inertial part): the hull rises with the crest and z is down
    assert X[f, 2].real < 0
    assert abs(X[f, 2] - expected[2]) < 0.005 * C33
    # F5 ~ i k C55 (+ the surge coupling): the O(k) terms together, within 3 %
    assert abs(X[f, 4] - expected[4]) < 0.03 * abs(expected[4])


# ---------------------------------------------------------------------------------------------
# capytaine 3.0: netCDF, WAMIT export and Nemoh export of one run
# ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def capytaine_run():
    netcdf = h2v.read(sample("capytaine-cylinder", "cylinder.nc"))
    # capytaine's WAMIT files need rho and g (no .out); its .1 holds the transpose (wamit.md P2)
    wamit = h2v.read(sample("capytaine-cylinder", "cylinder.1"), source_code="capytaine", rho=1025.0, g=9.81)
    with pytest.warns(UserWarning, match="rotation"):  # the Nemoh export has no Nemoh.cal
        nemoh = h2v.read(sample("capytaine-cylinder", "nemoh"), rho=1025.0, g=9.81, water_depth=np.inf)
    return netcdf, wamit, nemoh


VARIABLES = ("added_mass", "radiation_damping", "added_mass_zero_frequency", "added_mass_infinite_frequency",
             "excitation_force", "hydrostatic_stiffness")


def assert_close(a, b, rtol, name):
    """Element-wise relative agreement; entries that are round-off noise (below 1e-9 of the
    variable's largest value) only need to be that small in both."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, (name, a.shape, b.shape)
    assert np.array_equal(np.isnan(a), np.isnan(b)), name
    ok = np.isfinite(a)
    floor = 1e-9 * np.abs(a[ok]).max()
    err = np.abs(a[ok] - b[ok])
    bad = err > rtol * np.abs(a[ok]) + floor
    assert not bad.any(), f"{name}: {bad.sum()} values differ, worst {np.max(err / (np.abs(a[ok]) + floor)):.2e}"


@pytest.mark.parametrize("other", ["wamit", "nemoh"])
def test_capytaine_netcdf_and_its_exports_agree(capytaine_run, other):
    netcdf, wamit, nemoh = capytaine_run
    ds = {"wamit": wamit, "nemoh": nemoh}[other]
    np.testing.assert_allclose(ds["omega"].values, netcdf["omega"].values, rtol=1e-6)
    np.testing.assert_allclose(ds["wave_direction"].values, netcdf["wave_direction"].values, atol=1e-6)
    names = VARIABLES + (("Froude_Krylov_force", "diffraction_force") if other == "wamit" else ())
    for name in names:
        assert_close(netcdf[name].values, ds[name].values, 1e-5, name)
    # the 0.3 % asymmetry of A15/A51 survives: the orientation (and P2's transpose) is right
    A = netcdf["added_mass"].isel(forward_speed=0, omega=0)
    assert abs(float(A.sel(influenced_dof="Surge", radiating_dof="Pitch")) /
               float(A.sel(influenced_dof="Pitch", radiating_dof="Surge")) - 1) > 1e-3


def test_capytaine_wamit_files_without_the_transpose_disagree(capytaine_run):
    """Negative control for P2: reading capytaine's .1 as WAMIT's swaps A15 and A51."""
    netcdf, _, _ = capytaine_run
    with pytest.warns(UserWarning, match="capytaine"):
        plain = h2v.read(sample("capytaine-cylinder", "cylinder.1"), rho=1025.0, g=9.81)
    with pytest.raises(AssertionError):
        assert_close(netcdf["added_mass"].values, plain["added_mass"].values, 1e-5, "added_mass")


# ---------------------------------------------------------------------------------------------
# HAMS: WAMIT's layout, the opposite sign of Im(excitation)
# ---------------------------------------------------------------------------------------------
def make_hams_case(tmp_path, control: str | None = "   Waterdepth  3.0D0\n    Output_frequency_type  4\n"):
    """A HAMS-style copy of the WAMIT cylinder: Output/Wamit_format/cyl.1 .3 .hst with the
    imaginary part (and phase) of the .3 excitation negated, as HAMS writes it."""
    case = tmp_path / "hams"
    folder = case / "Output" / "Wamit_format"
    folder.mkdir(parents=True)
    for ext in (".1", ".hst"):
        shutil.copy(sample(*CYL, "wamit", "cyl" + ext), folder / ("cyl" + ext))
    lines = sample(*CYL, "wamit", "cyl.3").read_text().splitlines()
    out = [lines[0]]  # header line
    for line in lines[1:]:
        per, beta, i, mod, phase, re, im = line.split()
        out.append(f"{per} {beta} {i} {mod} {-float(phase):.6E} {re} {-float(im):.6E}")
    (folder / "cyl.3").write_text("\n".join(out) + "\n")
    if control is not None:
        (case / "Input").mkdir()
        (case / "Input" / "ControlFile.in").write_text("   --------------HAMS Control file---------------\n" + control)
    return folder


def test_hams_output_is_detected_and_conjugated(tmp_path, codes):
    folder = make_hams_case(tmp_path)
    assert detect_format(folder / "cyl.1") == "hams"
    ds = h2v.read(folder / "cyl.1", rho=1000.0, g=9.81)
    wamit = codes["WAMIT"]
    assert float(ds["water_depth"]) == 3.0    # from ControlFile.in
    assert ds.attrs["source_code"] == "HAMS (WAMIT format)"
    np.testing.assert_allclose(ds["excitation_force"].values, wamit["excitation_force"].values, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(ds["added_mass"].values, wamit["added_mass"].values, rtol=1e-6)
    assert "ControlFile.in" in ds.attrs["source_files"]


def test_hams_refuses_non_period_output(tmp_path):
    folder = make_hams_case(tmp_path, control="   Waterdepth  3.0\n    Output_frequency_type  3\n")
    with pytest.raises(FormatError, match="Output_frequency_type = 3"):
        h2v.read(folder / "cyl.1", rho=1000.0, g=9.81)


def test_wamit_files_stay_wamit():
    for path in (sample(*CYL, "wamit", "cyl.out"), sample("wecsim-rm3-wamit"), sample("mss-tanker-wamit", "tanker.1"),
                 sample("wecsim-sphere-drift-wamit", "sphere.1"), sample("capytaine-cylinder", "cylinder.3")):
        assert detect_format(path) == "wamit", path
