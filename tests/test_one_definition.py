"""One implementation per idea (issue 14 item 4): transfer function <-> state space in scipy's
coefficient order, the length scale, the periodic heading interpolation, the constants.

References: scipy.signal (tf2ss, ss2tf, freqresp) on random systems, analytic periodic functions,
length scales stated by hand for datasets built here."""

from __future__ import annotations

import ast
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
import scipy.signal
import xarray as xr

from hydro2vessel import check, lti, physics
from hydro2vessel.exporters import mss
from hydro2vessel.fitting import identification, prepare, statespace
from hydro2vessel.simulation import loads, rk4
from hydro2vessel.transforms import periodic_heading_weights

PACKAGE = Path(__file__).resolve().parents[1] / "hydro2vessel"


def _random_system(rng, n: int):
    """A strictly proper SISO K(s) of order n: stable poles, random numerator of degree < n,
    a non-monic denominator (scale 0.5 .. 3)."""
    poles = -rng.uniform(0.05, 3.0, n) + 0j
    pairs = n // 2
    poles[:2 * pairs:2] += 1j * rng.uniform(0.1, 2.0, pairs)
    poles[1:2 * pairs:2] = np.conj(poles[:2 * pairs:2])
    den = np.real(np.poly(poles)) * rng.uniform(0.5, 3.0)
    num = rng.normal(size=rng.integers(1, n + 1))
    return num, den


def _scipy_tf2ss(num, den):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", scipy.signal.BadCoefficients)   # every strictly proper input
        return scipy.signal.tf2ss(num, den)


@pytest.mark.parametrize("seed", range(6))
def test_tf2ss_and_ss2tf_are_scipys_on_random_systems(seed):
    rng = np.random.default_rng(seed)
    num, den = _random_system(rng, int(rng.integers(1, 9)))
    A, B, C, D = lti.tf2ss(num, den)
    As, Bs, Cs, Ds = _scipy_tf2ss(num, den)
    np.testing.assert_allclose(A, As, rtol=1e-14, atol=0)
    np.testing.assert_array_equal(B, Bs)
    np.testing.assert_allclose(C, Cs, rtol=1e-13, atol=1e-15 * np.abs(Cs).max())
    assert D.shape == (1, 1) and D[0, 0] == 0 == Ds[0, 0]
    # the response against scipy's own evaluation of the polynomials
    w = np.logspace(-2, 1, 40)
    _, H = scipy.signal.freqs(num, den, worN=w)
    np.testing.assert_allclose((C @ np.linalg.solve(1j * w[:, None, None] * np.eye(A.shape[0]) - A, B))[:, 0, 0],
                               H, rtol=1e-9)
    # back: scipy's ss2tf, monic, strictly proper, on a similarity-transformed realisation
    T = rng.normal(size=A.shape) + 3 * np.eye(A.shape[0])
    At, Bt, Ct = np.linalg.solve(T, A @ T), np.linalg.solve(T, B), C @ T
    n2, d2 = lti.ss2tf(At, Bt, Ct)
    ns, ds = scipy.signal.ss2tf(At, Bt, Ct, np.zeros((1, 1)))
    np.testing.assert_allclose(d2, ds / ds[0], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(n2, ns[0, 1:] / ds[0], rtol=1e-7, atol=1e-9 * np.abs(num).max() / abs(den[0]))
    np.testing.assert_allclose(d2, den / den[0], rtol=1e-9, atol=1e-12)
    padded = np.concatenate([np.zeros(d2.size - 1 - num.size), num / den[0]])
    np.testing.assert_allclose(n2, padded, rtol=1e-7, atol=1e-9 * np.abs(padded).max())


def test_the_other_conversions_are_this_one():
    """The fit's companion form (ascending in, as the FDI route stores), the MSS export's
    tf2ss/transfer_function and the FDI route's ss2tf are the one implementation."""
    rng = np.random.default_rng(11)
    num, den = _random_system(rng, 5)
    den = den / den[0]
    A, B, C, D = lti.tf2ss(num, den)
    Ac, Bc, Cc = statespace.companion(den[::-1], num[::-1])          # ascending
    np.testing.assert_array_equal(Ac, A)
    np.testing.assert_array_equal(Bc, B[:, 0])
    np.testing.assert_array_equal(Cc, C[0])
    for got, want in zip(mss.tf2ss(num, den), (A, B, C, D)):
        np.testing.assert_array_equal(got, want)
    n_asc, d_asc = identification._ss2tf(A, B[:, 0], C[0])
    n_lti, d_lti = lti.ss2tf(A, B, C)
    np.testing.assert_array_equal(n_asc, n_lti[::-1])
    np.testing.assert_array_equal(d_asc, d_lti[::-1])
    for got, want in zip(mss.transfer_function(A, B, C), lti.ss2tf(A, B, C, zero_tol=1e-9)):
        np.testing.assert_array_equal(got, want)


def test_ss2tf_sets_the_zero_at_the_origin_exactly_and_only_there():
    """K(s) = s / (s^2 + s + 1) realised in a rotated basis: K(0) is round-off, set to exactly 0;
    K(s) = (s + 1e-3) / (...) keeps its constant term (0.1 % of the peak is no round-off)."""
    T = np.array([[1.0, 0.3], [-0.2, 0.9]])
    for c0, snapped in ((0.0, True), (1e-3, False)):
        A, B, C, _ = lti.tf2ss([1.0, c0], [1.0, 1.0, 1.0])
        At, Bt, Ct = np.linalg.solve(T, A @ T), np.linalg.solve(T, B), C @ T
        num, _ = lti.ss2tf(At, Bt, Ct, zero_tol=1e-9)
        assert bool(num[-1] == 0.0) is snapped and num[-1] == pytest.approx(c0, abs=1e-12)
    with pytest.raises(ValueError, match="strictly proper"):
        lti.tf2ss([1.0, 2.0], [1.0, 3.0])
    with pytest.raises(ValueError, match="degree"):
        lti.tf2ss([], [2.0])


# ---------------------------------------------------------------------------------------------
# the length scale
# ---------------------------------------------------------------------------------------------
def _dataset(variables: dict, attrs: dict | None = None) -> xr.Dataset:
    dofs = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]
    ds = xr.Dataset({name: (("body",) if np.ndim(v) else (), v) for name, v in variables.items()},
                    coords={"influenced_dof": dofs, "radiating_dof": dofs}, attrs=attrs or {})
    return ds


@pytest.mark.parametrize("variables, attrs, expected, source", [
    ({"Lpp": 120.0, "displacement_volume": 8000.0}, {}, 120.0, "Lpp"),
    ({"Lpp": [np.nan, 80.0, 60.0]}, {}, 80.0, "Lpp"),                           # per body, one unknown
    ({"Lpp": np.nan, "displacement_volume": [np.nan, 27.0, 8.0]}, {}, 3.0, "displacement_volume"),
    ({"Lpp": -1.0, "displacement_volume": [np.nan, np.nan]}, {"Lpp": 50.0}, 50.0, "Lpp"),
    ({}, {}, 1.0, physics.NO_LENGTH),
])
def test_check_and_fit_scale_a_dataset_the_same(variables, attrs, expected, source):
    """One length scale with documented fallbacks: the check's unit-consistent factors and the
    fit's DOF scale are the same numbers, 1 for translations and 1/L for rotations."""
    ds = _dataset(variables, attrs)
    assert physics.length_scale_and_source(ds) == (pytest.approx(expected), source)
    L, L_source = prepare.length_scale(ds)
    assert (L, L_source) == (physics.length_scale(ds), source)
    want = np.array([1, 1, 1, 1 / expected, 1 / expected, 1 / expected])
    np.testing.assert_allclose(physics.unit_consistent_factors(ds), want, rtol=1e-15)
    np.testing.assert_array_equal(prepare.dof_scale(ds, L), physics.unit_consistent_factors(ds))
    assert check.unit_consistent_factors is physics.unit_consistent_factors


# ---------------------------------------------------------------------------------------------
# the periodic heading interpolation
# ---------------------------------------------------------------------------------------------
def _periodic(beta):
    return 1.0 + np.cos(beta) + 0.4 * np.sin(2 * beta)     # max |f''| <= 1 + 1.6


def test_periodic_heading_interpolation_converges_to_an_analytic_periodic_function():
    """Irregular grids from 12 to 96 headings: the interpolant of f matches f within the linear
    interpolation bound h^2/8 max|f''| everywhere (targets from -4 pi to 4 pi, so across the wrap
    and outside [0, 2 pi)), exactly at the nodes, and the error falls ~4x per halving of h."""
    rng = np.random.default_rng(3)
    target = np.linspace(-4 * np.pi, 4 * np.pi, 2001)
    errors = []
    for n in (12, 24, 48, 96):
        beta = np.sort(np.mod(np.arange(n) * 2 * np.pi / n + rng.uniform(0.05, 0.3) + rng.uniform(-0.2, 0.2, n) / n,
                              2 * np.pi))
        lo, hi, w = periodic_heading_weights(beta, target)
        value = (1 - w) * _periodic(beta[lo]) + w * _periodic(beta[hi])
        h = np.max(np.diff(np.concatenate([beta, [beta[0] + 2 * np.pi]])))
        error = np.max(np.abs(value - _periodic(target)))
        assert error <= h ** 2 / 8 * 2.6 * (1 + 1e-9)
        assert np.all((w >= 0) & (w <= 1))
        errors.append(error)
        lo, hi, w = periodic_heading_weights(beta, beta + 2 * np.pi * rng.integers(-2, 3, n))
        np.testing.assert_allclose((1 - w) * _periodic(beta[lo]) + w * _periodic(beta[hi]), _periodic(beta),
                                   rtol=0, atol=1e-12)
    assert all(3.0 < a / b < 5.5 for a, b in zip(errors, errors[1:])), errors


def test_the_simulator_and_the_export_interpolate_headings_with_it():
    """The MSS export's weights are these; the simulator's directional tables and the RK4 kernel's
    scalar form give the same interpolant of the analytic function (a single heading: constant)."""
    beta = np.radians([0.0, 30.0, 75.0, 90.0, 150.0, 200.0, 270.0, 330.0])
    target = np.linspace(-np.pi, 3 * np.pi, 301)
    lo, hi, w = periodic_heading_weights(beta, target)
    for got, want in zip(mss.periodic_interpolation_weights(beta, target), (lo, hi, w)):
        np.testing.assert_array_equal(got, want)
    expected = (1 - w) * _periodic(beta[lo]) + w * _periodic(beta[hi])
    omega = np.array([0.2, 0.5, 1.0])
    values = np.broadcast_to(_periodic(beta)[None, :, None], (3, beta.size, 1)).copy()
    table = loads.DirectionalTable(omega, beta, values)
    per_heading = np.broadcast_to(_periodic(beta)[None, :, None], (target.size, beta.size, 1))
    np.testing.assert_allclose(table.interpolate_heading(per_heading, target)[:, 0], expected, rtol=0, atol=1e-12)
    hd = np.stack([np.append(beta, 0.0), np.append(beta, beta[0] + 2 * np.pi), np.zeros(beta.size + 1)])
    # the kernel is given (chi - psi) % 2 pi, which is exactly 2 pi for chi - psi = -1e-17
    assert -1e-17 % (2 * np.pi) == 2 * np.pi
    target, expected = np.append(target, -1e-17), np.append(expected, _periodic(0.0))
    for t, e in zip(np.mod(target, 2 * np.pi), expected):
        i0, i1, wk, ok = rk4.heading_interval(float(t), hd)
        assert ok and (1 - wk) * _periodic(beta[i0]) + wk * _periodic(beta[i1]) == pytest.approx(e, abs=1e-12)
    lo1, hi1, w1 = periodic_heading_weights(beta[3:4], target)
    assert np.all(lo1 == 0) and np.all(hi1 == 0)


# ---------------------------------------------------------------------------------------------
# constants once
# ---------------------------------------------------------------------------------------------
def test_constants_are_defined_once():
    """No module but constants.py assigns TWO_PI or writes the value of 2 pi, standard gravity
    (or 9.81) or sea-water density as a literal; a planted literal is found (negative control)."""
    values = {2 * math.pi: "2 pi", 9.80665: "standard gravity", 9.81: "g = 9.81", 1025.0: "rho = 1025"}

    def offenders(tree):
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and isinstance(node.value, float) and node.value in values:
                yield f"{values[node.value]} at line {node.lineno}"
            if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "TWO_PI" for t in node.targets):
                yield f"TWO_PI assigned at line {node.lineno}"

    found = [f"{path.relative_to(PACKAGE)}: {o}" for path in sorted(PACKAGE.rglob("*.py"))
             if path.name != "constants.py" for o in offenders(ast.parse(path.read_text(encoding="utf-8")))]
    assert not found, "\n".join(found)
    assert list(offenders(ast.parse("import numpy as np\nTWO_PI = 2.0 * np.pi\nrho = 1025.0\n"))) == [
        "TWO_PI assigned at line 2", "rho = 1025 at line 3"]
