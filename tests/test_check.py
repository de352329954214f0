"""``hydro2vessel check`` (issue 7, point 4): passes on the fixtures, names the fixtures' own
oddities (confirmed in their raw files), and fails with the right check on corrupted copies."""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.io
from click.testing import CliRunner

import hydro2vessel as h2v
from hydro2vessel import check
from hydro2vessel.cli import main
from hydro2vessel.fitting.statespace import assemble_mimo, store_state_space

from conftest import FIXTURE_CASES, NOT_FITTED, fitted_dataset, fixture_dataset, sample
from fitting_helpers import K33_TD


def _by_name(results) -> dict:
    return {r.name: r for r in results}


def _failing(results) -> set:
    return {r.name for r in results if r.status == check.FAIL}


_CHECKS: dict = {}


def _fixture_checks(name) -> list:
    """run_checks of a bundled fixture, once per module (the fixtures are read-only)."""
    if name not in _CHECKS:
        _CHECKS[name] = check.run_checks(fixture_dataset(name))
    return _CHECKS[name]


# ---------------------------------------------------------------------------------------------
# the fixtures
# ---------------------------------------------------------------------------------------------
# The fixtures' own unusual data, each confirmed from the raw files below.
EXPECTED_FAILURES = {
    # WEC-Sim's cylinder: the same body in four codes, each with negative roll and pitch restoring
    "wecsim-cylinder-wamit": {"restoring_positive"},
    "wecsim-cylinder-capytaine": {"restoring_positive"},
    "wecsim-cylinder-nemoh": {"restoring_positive"},
    "wecsim-cylinder-aqwa": {"restoring_positive"},
    "wecsim-rm3-wamit": {"symmetry_added_mass", "symmetry_radiation_damping", "kramers_kronig"},
}


@pytest.mark.parametrize("name", list(FIXTURE_CASES))
def test_fixtures_pass_or_fail_only_where_their_data_are_unusual(name):
    results = _fixture_checks(name)
    assert len(results) == 13 and all(r.status in ("pass", "warn", "fail", "n/a", "not available") for r in results)
    assert _failing(results) == EXPECTED_FAILURES.get(name, set()), check.format_table(results)
    assert _by_name(results)["structure"].status == "pass"


def test_tanker_numbers():
    """Haskind (WAMIT's own B33 against its own excitation) closes to 0.03 %; the RAOs follow
    from the coefficients; the irregular-frequency glitches of this run (no IRR) warn."""
    r = _by_name(_fixture_checks("mss-tanker-wamit"))
    assert r["haskind"].status == "pass" and r["haskind"].value < 1e-3
    assert "integrated over the headings" in r["haskind"].message
    assert r["rao_equation"].status == "pass" and r["rao_equation"].value < 0.01
    assert r["restoring_positive"].status == "pass"
    for name in ("symmetry_radiation_damping", "damping_positive"):
        assert r[name].status == "warn" and "irregular" in r[name].message
    assert r["inertia_cg"].status == "warn" and "M(2,6) = 0" in r["inertia_cg"].message
    assert r["model_stability"].status == r["model_passivity"].status == r["model_response"].status == "n/a"
    assert r["kramers_kronig"].status == "pass" and r["kramers_kronig"].value < 0.1


def test_haskind_holds_for_another_code_and_in_finite_depth():
    """capytaine (full circle after mirroring) and WAMIT at 3 m depth (one heading of an
    axisymmetric body, so |X_3| does not depend on the heading)."""
    capytaine = _by_name(_fixture_checks("capytaine-cylinder-wamit"))["haskind"]
    shallow = _by_name(_fixture_checks("wecsim-cylinder-wamit"))["haskind"]
    assert capytaine.status == "pass" and capytaine.value < 0.02
    assert shallow.status == "pass" and shallow.value < 0.005
    assert "axisymmetric" in shallow.message
    assert float(fixture_dataset("wecsim-cylinder-wamit").water_depth) == 3.0


def test_group_velocity_limits():
    g = 9.81
    w = np.array([0.5, 1.0, 2.0])
    np.testing.assert_allclose(check.group_velocity(w, np.inf, g), g / (2 * w))
    np.testing.assert_allclose(check.group_velocity(w, 1e4, g), g / (2 * w), rtol=1e-12)
    np.testing.assert_allclose(check.group_velocity([0.01], 1.0, g), np.sqrt(g * 1.0), rtol=1e-4)


def _hst_diagonal(path, i):
    for line in open(path):
        parts = line.split()
        if len(parts) == 3 and int(parts[0]) == i and int(parts[1]) == i:
            return float(parts[2])
    raise AssertionError(f"no C({i},{i}) in {path}")


def _kh_diagonal(path, i):
    return float(open(path).read().split("\n")[i - 1].split()[i - 1])


def _ah1_stiffness_diagonal(path, i):
    lines = open(path).read().splitlines()
    start = next(n for n, line in enumerate(lines) if line.strip() == "HYDSTIFFNESS")
    row = lines[start + i].split()
    return float(row[i] if i == 1 else row[i - 1])  # the first row starts with the structure number


def _nc_diagonal(path, i):
    import xarray as xr

    with xr.open_dataset(path) as nc:
        return float(nc["hydrostatic_stiffness"].values[i - 1, i - 1])


# source files of the WEC-Sim cylinder and how to read C(i, i) from each (1-based DOF); every
# code's axes map roll and pitch onto themselves with sign +1 (T C T^T with T = diag(+-1))
CYLINDER_SOURCES = {
    "wecsim-cylinder-wamit": (("wecsim-cylinder", "wamit", "cyl.hst"), _hst_diagonal),
    "wecsim-cylinder-nemoh": (("wecsim-cylinder", "nemoh", "Mesh", "KH.dat"), _kh_diagonal),
    "wecsim-cylinder-capytaine": (("wecsim-cylinder", "capytaine", "cylinder_hydrodynamics.nc"), _nc_diagonal),
    "wecsim-cylinder-aqwa": (("wecsim-cylinder", "aqwa", "cylinder.AH1"), _ah1_stiffness_diagonal),
}


@pytest.mark.parametrize("name", list(CYLINDER_SOURCES))
def test_cylinder_negative_restoring_is_in_the_source_file(name):
    r = _by_name(_fixture_checks(name))["restoring_positive"]
    assert "Roll" in r.message and "Pitch" in r.message and "Heave" not in r.message
    parts, diagonal = CYLINDER_SOURCES[name]
    path = sample(*parts)
    assert diagonal(path, 4) < 0 and diagonal(path, 5) < 0 and diagonal(path, 3) > 0


def test_rm3_kramers_kronig_failure_is_in_the_source_file():
    """The spar's surge added mass in WAMIT's rm3.1 stays above its own infinite-frequency value
    at the highest frequency computed (A(5.2 rad/s) - A(inf) = +8.4e3 kg) although its damping has
    nearly vanished above 3 rad/s: Kramers-Kronig requires A(w) - A(inf) ~ -(2/pi) int B dnu / w^2 < 0
    there. The check names the spar, not the float."""
    r = _by_name(_fixture_checks("wecsim-rm3-wamit"))["kramers_kronig"]
    assert r.status == "fail" and "spar__Surge" in r.message
    rows = [line.split() for line in open(sample("wecsim-rm3-wamit", "rm3.1")).read().splitlines()[1:]]
    surge = {float(t[0]): float(t[3]) for t in rows if t[1] == "7" and t[2] == "7"}
    a_inf = surge[0.0]
    shortest = min(p for p in surge if p > 0)
    assert surge[shortest] - a_inf > 5.0           # non-dimensional (/rho): +8.37
    # dimensional damping / rho = Bbar * omega; above 3 rad/s it is a few percent of its peak
    damping = {2 * np.pi / float(t[0]): float(t[4]) * 2 * np.pi / float(t[0])
               for t in rows if len(t) == 5 and t[1] == "7" and t[2] == "7"}
    peak = max(abs(b) for b in damping.values())
    assert max(abs(b) for w, b in damping.items() if w > 3.0) < 0.05 * peak


def test_rm3_asymmetry_is_in_the_source_file():
    """WAMIT's own rm3.1 has A(1,5) != A(5,1) for the float at every period."""
    r = _by_name(_fixture_checks("wecsim-rm3-wamit"))["symmetry_added_mass"]
    assert "float__Surge, float__Pitch" in r.message and "100%" in r.message
    rows = [line.split() for line in open(sample("wecsim-rm3-wamit", "rm3.1")).read().splitlines()[1:]]
    a15 = {p: float(a) for p, i, j, a, *_ in rows if (i, j) == ("1", "5") and float(p) > 0}
    a51 = {p: float(a) for p, i, j, a, *_ in rows if (i, j) == ("5", "1") and float(p) > 0}
    a11 = {p: float(a) for p, i, j, a, *_ in rows if (i, j) == ("1", "1") and float(p) > 0}
    a55 = {p: float(a) for p, i, j, a, *_ in rows if (i, j) == ("5", "5") and float(p) > 0}
    scale = np.sqrt(max(map(abs, a11.values())) * max(map(abs, a55.values())))
    assert all(abs(a15[p] - a51[p]) > 0.1 * scale for p in a15)


def test_soding_surge_estimate_is_not_the_surge_model_of_veres():
    """VERES's own motion RAOs follow from its coefficients (the plain import passes), but not
    once the strip-theory surge terms are replaced by the Söding estimate MSS uses: the surge RAO
    then departs by about 25 %, the other DOFs are unchanged. The check names surge."""
    plain = _by_name(_fixture_checks("mss-supply-veres"))["rao_equation"]
    soding = _by_name(_fixture_checks("mss-supply-veres-soding"))["rao_equation"]
    assert plain.status == "pass" and plain.value < 0.01
    assert soding.status == "fail" and "worst Surge" in soding.message and 0.15 < soding.value < 0.35


# ---------------------------------------------------------------------------------------------
# corrupted copies: each must fail, with the right check named
# ---------------------------------------------------------------------------------------------
def _flip_one_side(ds, i, j, names=("added_mass",)):
    for name in names:
        ds[name].values[..., i, j] *= -1


def _flip_coupling(ds, i, j):
    for name in ("added_mass", "radiation_damping", "added_mass_infinite_frequency", "added_mass_zero_frequency"):
        ds[name].values[..., i, j] *= -1
        ds[name].values[..., j, i] *= -1


def _negate_damping(ds, k):
    ds["radiation_damping"].values[..., k, k] *= -1


def _swap(ds):
    A = ds["added_mass"].values.copy()
    ds["added_mass"].values[:] = ds["radiation_damping"].values
    ds["radiation_damping"].values[:] = A


CORRUPTIONS = {
    # name: (fixture, corrupt(ds), checks that must fail, a word the message must hold)
    "A15 sign flipped on one side": ("mss-tanker-wamit", lambda ds: _flip_one_side(ds, 0, 4),
                                     {"symmetry_added_mass"}, "Surge, Pitch"),
    "B24 sign flipped on one side": ("mss-tanker-wamit", lambda ds: _flip_one_side(ds, 1, 3, ("radiation_damping",)),
                                     {"symmetry_radiation_damping"}, "Sway, Roll"),
    "heave-pitch coupling sign flipped": ("mss-tanker-wamit", lambda ds: _flip_coupling(ds, 2, 4),
                                          {"rao_equation"}, "Pitch"),
    "negative roll damping": ("mss-tanker-wamit", lambda ds: _negate_damping(ds, 3), {"damping_positive"}, "Roll"),
    "negative heave damping (cylinder)": ("capytaine-cylinder-wamit", lambda ds: _negate_damping(ds, 2),
                                          {"damping_positive", "haskind"}, "Heave"),
    "A and B swapped": ("mss-tanker-wamit", _swap, {"high_frequency_limit", "haskind", "rao_equation"}, ""),
    "A and B swapped (cylinder)": ("capytaine-cylinder-wamit", _swap, {"high_frequency_limit", "haskind"}, ""),
}


@pytest.mark.parametrize("corruption", list(CORRUPTIONS))
def test_corrupted_copies_fail_with_the_right_check(corruption):
    fixture, corrupt, expected, word = CORRUPTIONS[corruption]
    ds = fixture_dataset(fixture).copy(deep=True)
    corrupt(ds)
    results = check.run_checks(ds)
    failing = _failing(results)
    assert expected <= failing, check.format_table(results)
    assert "structure" not in failing
    assert all(word in _by_name(results)[name].message for name in expected if name != "haskind"), word


# ---------------------------------------------------------------------------------------------
# the fitted model
# ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def mss_models():
    abc = scipy.io.loadmat(sample("mss-tanker-wamit", "mss-reference", "tankerABC.mat"))["vesselABC"][0, 0]
    return {(i, k): (abc["Ar"][i, k], abc["Br"][i, k], abc["Cr"][i, k])
            for i in range(6) for k in range(6) if abc["Ar"][i, k].size > 0}


def test_mss_fits_are_stable_but_not_passive_in_yaw(mss_models):
    """MSS does not enforce passivity: its yaw model of the tanker has Re K66 < 0 near 0.2 rad/s
    (1 % of its peak, the worst of its diagonal entries).
    Confirmed here from the transfer function itself (MSS's Ar, Br, Cr in tf2ss form)."""
    ds = store_state_space(fixture_dataset("mss-tanker-wamit"), [assemble_mimo(mss_models, 6)], "mss-reference")
    r = _by_name(check.run_checks(ds))
    assert r["model_stability"].status == "pass" and r["model_stability"].value < 0
    assert r["model_passivity"].status == "fail" and "Yaw" in r["model_passivity"].message
    re = _re_k(mss_models[(5, 5)], np.linspace(0.15, 0.25, 201))
    assert re.min() < -1e-3 * np.abs(re).max()


def _re_k(block, w):
    """Re K(i w) of a tf2ss companion-form block, from its polynomials (not from the check's code)."""
    A, _, C = block
    num, den = C.ravel(), np.concatenate([[1.0], -A[0]])
    return np.real(np.polyval(num, 1j * w) / np.polyval(den, 1j * w))


def test_passive_and_unstable_models(mss_models):
    w = np.logspace(-4, 3, 20000)
    passive = {(k, k): mss_models[(k, k)] for k in range(6) if _re_k(mss_models[(k, k)], w).min() >= 0}
    # MSS enforces no passivity: all but heave dip slightly below zero under the data band
    # (fluid-memory §4.7: common for low-order FDI fits)
    assert set(passive) == {(2, 2)}
    ds = store_state_space(fixture_dataset("mss-tanker-wamit"), [assemble_mimo(passive, 6)], "mss-reference")
    r = _by_name(check.run_checks(ds))
    assert r["model_passivity"].status == "pass", r["model_passivity"].message
    A, B, C = mss_models[(2, 2)]
    unstable = dict(mss_models)
    unstable[(2, 2)] = (np.array([[A[0, 0] * -1, A[0, 1]], [1.0, 0.0]]), B, C)  # q1 -> -q1: poles in the RHP
    ds = store_state_space(fixture_dataset("mss-tanker-wamit"), [assemble_mimo(unstable, 6)], "mss-reference")
    r = _by_name(check.run_checks(ds))
    assert r["model_stability"].status == "fail" and r["model_stability"].value > 0


FITTED = [name for name in FIXTURE_CASES if name not in NOT_FITTED]


def _exactly_passive(ds) -> bool:
    """The fit's own exact passivity test of the assembled zero-speed model (its report)."""
    from hydro2vessel.fitting.report import load_report

    return bool(load_report(ds)["speeds"][0]["passivity"].get("passive"))


@pytest.mark.parametrize("name", FITTED)
def test_checks_on_hydro2vessel_fits(name):
    """``check`` on ``hydro2vessel.fitting.fit`` outputs: the data checks as before the fit, the
    model stable (its largest pole real part equals the one of the fit's stored per-coupling
    poles: two storage routes), and passive on the check's own grid wherever the fit's exact test
    passed (two methods: the fit's Rosenbrock-pencil test, the check's dense grid); where the fit
    reports a non-passive model the check must not pass it."""
    fitted = fitted_dataset(name)
    results = check.run_checks(fitted)
    assert _failing(results) - {"model_passivity", "model_response"} == EXPECTED_FAILURES.get(name, set()), \
        check.format_table(results)
    r = _by_name(results)
    # the response row agrees with the fit's own acceptance (engine) through the public metric
    converged = str(fitted.attrs.get("radiation_model_converged")) == "1"
    assert (r["model_response"].status == "pass") == converged, r["model_response"].message
    assert r["model_stability"].status == "pass" and r["structure"].status == "pass"
    poles = fitted.radiation_model_poles.values
    assert r["model_stability"].value == pytest.approx(np.nanmax(poles.real), rel=1e-6)
    if _exactly_passive(fitted):
        assert r["model_passivity"].status == "pass", r["model_passivity"].message
    else:
        assert r["model_passivity"].status in ("warn", "fail"), r["model_passivity"].message


def test_response_row_fails_a_model_with_a_wrong_heave_memory():
    """Negative control of ``model_response``: the fitted tanker passes; its heave memory scaled by
    1.3 (the C_r row of heave: every K_3k of its DOF group) moves the response well beyond 2 %, and
    the row fails."""
    fitted = fitted_dataset("mss-tanker-wamit")
    assert _by_name(check.run_checks(fitted))["model_response"].status == "pass"
    bad = fitted.copy(deep=True)
    heave = list(bad.influenced_dof.values).index("Heave")
    bad["radiation_model_C"][:, heave, :] *= 1.3
    r = _by_name(check.run_checks(bad))["model_response"]
    assert r.status == "fail" and r.value > 2 * 0.02, r.message


def test_published_non_passive_kernel_fails_the_check(mss_models):
    """fluid-memory §9.2 test 5: the realisation-theory K33_TD = 1e7 (3.4522 s - 0.0524) /
    (s^2 + 0.7212 s + 0.2) has Re K(0) = -0.0524e7 / 0.2 < 0. Stored in place of the heave model
    of the fitted tanker, the check fails passivity in heave; it stays stable."""
    from hydro2vessel.exporters.mss import tf2ss
    from hydro2vessel.fitting.statespace import radiation_state_space, split_mimo

    fitted = fixture_dataset("mss-tanker-wamit")
    w = np.logspace(-4, 3, 20001)
    blocks = {key: m for key, m in mss_models.items() if key[0] != key[1] or _re_k(m, w).min() >= 0}
    blocks = {key: m for key, m in blocks.items() if (key[0], key[0]) in blocks and (key[1], key[1]) in blocks}
    A, B, C, _ = tf2ss(*K33_TD)
    blocks[(2, 2)] = (A, B, C)
    corrupted = store_state_space(fitted, [assemble_mimo(blocks, 6)], "published K33_TD in heave")
    r = _by_name(check.run_checks(corrupted))
    assert r["model_passivity"].status == "fail" and "worst diagonal Heave" in r["model_passivity"].message
    re = _re_k((A, B, C), np.logspace(-4, 3, 200001))  # from the polynomials, not the check's code
    assert re[0] < 0 and r["model_passivity"].value == pytest.approx(-re.min() / re.max(), rel=1e-3)
    assert r["model_stability"].status == "pass"


def test_kramers_kronig_check_catches_inconsistent_a_and_b():
    """A and B of a real run agree through Kramers-Kronig; damping scaled by 1.5 in heave no
    longer matches its added mass (the residual is then about half of A - A_inf)."""
    ds = fixture_dataset("capytaine-cylinder-wamit")
    assert _by_name(check.run_checks(ds))["kramers_kronig"].status == "pass"
    bad = ds.copy(deep=True)
    B = bad["radiation_damping"].values
    B[..., 2, 2] *= 1.5
    result = _by_name(check.run_checks(bad))["kramers_kronig"]
    assert result.status == "fail" and "Heave 4" in result.message
    assert result.value > 0.3


# ---------------------------------------------------------------------------------------------
# the command line
# ---------------------------------------------------------------------------------------------
def test_cli_exit_codes_and_json(tmp_path):
    runner = CliRunner()
    good, bad = tmp_path / "tanker.nc", tmp_path / "bad.nc"
    ds = fixture_dataset("mss-tanker-wamit")
    h2v.save(ds, good)
    corrupted = ds.copy(deep=True)
    corrupted["radiation_damping"].values[..., 3, 3] *= -1
    h2v.save(corrupted, bad)
    result = runner.invoke(main, ["check", str(good)])
    assert result.exit_code == 0, result.output
    assert "Haskind" in result.output and "0 failed" in result.output
    result = runner.invoke(main, ["check", str(bad), "--json"])
    assert result.exit_code == 1
    report = json.loads(result.output)
    assert report["status"] == "fail"
    assert {c["name"] for c in report["checks"] if c["status"] == "fail"} >= {"damping_positive"}
    result = runner.invoke(main, ["check", str(tmp_path / "missing.nc")])
    assert result.exit_code == 2
