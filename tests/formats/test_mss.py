"""MSS export (issue 7, points 1 and 2) against MSS's own files for the same input.

The references are MSS's conversions of the same raw files (``mss-reference/*.mat``, made by
``wamit2vessel``/``veres2vessel`` and ``vessel2ss``): the field tree, shapes and MATLAB classes must
be MSS's, and the values agree where MSS is right (formats/mss.md §7.1). Where MSS is wrong
(formats/mss.md §5, formats/veres.md §9) the default export differs and ``mss_compat=True``
reproduces MSS; each such deviation has a named test that shows both values. The vesselABC of
hydro2vessel's own fit is compared with MSS's in structure and with the fit's own frequency
response in value; its models differ from MSS's (other orders, another A(inf) estimator for the
supply vessel): those differences are printed, not asserted.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import subprocess
import warnings

import numpy as np
import pytest
import scipy.io
import xarray as xr

from conftest import fitted_dataset, fixture_dataset, sample
from hydro2vessel import transforms
from hydro2vessel.errors import ConventionError
from hydro2vessel.formats.mss import writer as mss
from hydro2vessel.fitting.statespace import (assemble_mimo, coupling_transfer_functions, frequency_response,
                                             radiation_state_space, store_state_space)


@dataclasses.dataclass(frozen=True)
class Case:
    fixture: str
    reference: tuple          # path parts of MSS's vessel file
    abc_reference: tuple      # path parts of MSS's vesselABC file
    name: str                 # main.name of MSS's file
    wamit_style: bool = True  # freqs = [0, w..., 10] with A(0) and A(inf) slots
    drift_cells: int = 3      # 1x3 (WAMIT origin) or 1x6 (VERES origin)
    veres: bool = False       # VERES origin: MSS's RAOs and drift at the VERES motion reference point (D2)


CASES = {
    "tanker": Case("mss-tanker-wamit", ("mss-tanker-wamit", "mss-reference", "tanker.mat"),
                   ("mss-tanker-wamit", "mss-reference", "tankerABC.mat"), "tanker"),
    # with the surge terms estimated as veres2vessel does (Söding), as in supply.mat
    "supply": Case("mss-supply-veres-soding", ("mss-supply-shipx", "mss-reference", "supply.mat"),
                   ("mss-supply-shipx", "mss-reference", "supplyABC.mat"), "input", wamit_style=False,
                   drift_cells=6, veres=True),
}


@dataclasses.dataclass
class Exported:
    spec: Case
    ds: xr.Dataset            # the import
    fitted: xr.Dataset        # hydro2vessel.fitting.fit of it
    paths: dict               # default, compat (+ abc from MSS's own models), fit (+ fit_abc)
    log: list                 # of the default export
    fit_log: list
    mss: dict                 # MSS's vessel (simplify_cells)
    mss_abc: np.ndarray       # MSS's vesselABC (struct)


def _load(path, **options):
    return scipy.io.loadmat(path, **options)


def _cells(path, variable="vessel"):
    return _load(path, mat_dtype=True, simplify_cells=True)[variable]


def _has_model(A) -> bool:
    return A.size > 1 or (A.size == 1 and A.ravel()[0] != 0)


def _tfs_from_mss_abc(abc) -> dict:
    """{(i, k): (num, den)} of every non-empty SISO model of an MSS vesselABC (0-based)."""
    return {(i, k): mss.transfer_function(abc["Ar"][i, k], abc["Br"][i, k], abc["Cr"][i, k])
            for i in range(6) for k in range(6) if _has_model(abc["Ar"][i, k])}


def _mss_blocks(abc) -> dict:
    return {(i, k): (abc["Ar"][i, k], abc["Br"][i, k], abc["Cr"][i, k])
            for i in range(6) for k in range(6) if _has_model(abc["Ar"][i, k])}


def _with_mss_models(ds, abc):
    """The dataset with MSS's own fluid-memory models as its stored model (and, where the source
    has no A(inf), MSS's identified A(inf) = vesselABC.MA, as a fit stores its estimate)."""
    out = store_state_space(ds, [assemble_mimo(_mss_blocks(abc), 6)], method="mss-reference")
    if not np.isfinite(out["added_mass_infinite_frequency"].values).all():
        out["added_mass_infinite_frequency"] = out["added_mass_infinite_frequency"].copy(data=abc["MA"][None])
        out.attrs["added_mass_infinite_frequency_source"] = "estimated: MSS vessel2ss (supplyABC.mat)"
    return out


def _export(key, folder) -> Exported:
    spec = CASES[key]
    ds = fixture_dataset(spec.fixture)
    fitted = fitted_dataset(spec.fixture)
    ref_abc = _load(sample(*spec.abc_reference), mat_dtype=True)["vesselABC"][0, 0]
    paths = {name: folder / f"{name}.mat" for name in ("default", "compat", "abc", "fit", "fit_abc")}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        log = mss.export_mss(ds, paths["default"])
        mss.export_mss(_with_mss_models(ds, ref_abc), paths["compat"], paths["abc"], mss_compat=True, name=spec.name)
        fit_log = mss.export_mss(fitted, paths["fit"], paths["fit_abc"])
    return Exported(spec, ds, fitted, paths, log, fit_log, _cells(sample(*spec.reference)), ref_abc)


@pytest.fixture(scope="module")
def exports(tmp_path_factory):
    made = {}

    def get(key):
        if key not in made:
            made[key] = _export(key, tmp_path_factory.mktemp(key))
        return made[key]
    return get


@pytest.fixture(params=list(CASES))
def case(request, exports):
    return exports(request.param)


@pytest.fixture
def tanker_case(exports):
    """The tanker-specific value tests (WAMIT origin: MSS's bug 1 drift mirroring, GM_L approximation)."""
    return exports("tanker")


@pytest.fixture
def supply(exports):
    """The VERES-origin tests (formats/veres.md §9: D2, D3, D4, D6, D8)."""
    return exports("supply")


def _tree(value, path="vessel"):
    """{path: (kind, shape, dtype)} of a loadmat structure (structs and cells walked)."""
    out = {}
    if isinstance(value, np.ndarray) and value.dtype.names:
        out[path] = ("struct", value.shape, None, tuple(value.dtype.names))
        for name in value.dtype.names:
            out.update(_tree(value[0, 0][name], f"{path}.{name}"))
    elif isinstance(value, np.ndarray) and value.dtype == object:
        out[path] = ("cell", value.shape, None, None)
        for index in np.ndindex(value.shape):
            out.update(_tree(value[index], f"{path}{{{index}}}"))
    elif isinstance(value, np.ndarray) and value.dtype.kind == "U":
        out[path] = ("char", None, None, None)
    else:
        # MATLAB's [] loads as 0x0 (ours) or 1x0 (MSS's files): both are empty
        shape = (0,) if value.size == 0 else value.shape
        out[path] = ("numeric", shape, value.dtype.str, None)
    return out


def _complex(rao, dof):
    return np.asarray(rao["amp"][dof])[:, :, 0] * np.exp(1j * np.asarray(rao["phase"][dof])[:, :, 0])


def _point(case) -> np.ndarray:
    """The VERES motion reference point (canonical, from CO): (-XMTN, 0, -(ZMTN - T))."""
    return np.asarray(case.ds["source_reference_point"].values, float)[0]


def _mss_raos_at_co(case, kind) -> np.ndarray:
    """MSS's RAOs (Nr, 36, 6) referred to CO. WAMIT origin: as stored. VERES origin (D2): moved
    from the VERES point P, phase at x_P, by rigid-body kinematics written out here (independent
    of transforms.move_reference_point): motions xi_O = xi_P - theta x r_P, forces F_O = F_P,
    moments M_O = M_P + r_P x F_P, phase referred to CO: x exp(-i k (x_P cos b + y_P sin b))."""
    rao = case.mss[kind]
    X = np.stack([_complex(rao, d) for d in range(6)], axis=-1)
    if not case.spec.veres:
        return X
    r = _point(case)
    lin, ang = X[..., :3], X[..., 3:]
    if kind == "motionRAO":
        lin = lin - np.cross(ang, r)
    else:
        ang = ang + np.cross(r, lin)
    k = np.asarray(rao["w"]) ** 2 / float(case.ds.g)  # deep water
    beta = np.asarray(case.mss["headings"])
    shift = np.exp(-1j * k[:, None] * (r[0] * np.cos(beta) + r[1] * np.sin(beta))[None, :])
    return np.concatenate([lin, ang], axis=-1) * shift[..., None]


def _mss_drift_at_co(case) -> list:
    """MSS's drift cells surge, sway, yaw (Nr, 36); VERES origin: the yaw moment about CO,
    N_O = N_P + x_P F_y - y_P F_x (D2)."""
    cells = [np.asarray(case.mss["driftfrc"]["amp"][c])[:, :, 0] for c in range(3)]
    if case.spec.veres:
        r = _point(case)
        cells[2] = cells[2] + r[0] * cells[1] - r[1] * cells[0]
    return cells


# ---------------------------------------------------------------------------------------------
# structure
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("which", ["default", "compat", "fit"])
@pytest.mark.parametrize("mat_dtype", [True, False])
def test_field_tree_shapes_and_classes_are_mss(case, mat_dtype, which):
    ours = _tree(_load(case.paths[which], mat_dtype=mat_dtype)["vessel"])
    theirs = _tree(_load(sample(*case.spec.reference), mat_dtype=mat_dtype)["vessel"])
    assert list(ours) == list(theirs)  # same fields, same order, same cells
    for key, (kind, shape, dtype, names) in theirs.items():
        assert ours[key][:2] == (kind, shape), key
        assert ours[key][3] == names, key
        if kind == "numeric":
            assert ours[key][2] == "<f8", key  # doubles only (formats/mss.md §7) ...
            if mat_dtype:
                assert dtype == "<f8", key  # ... the MATLAB class of MSS's own file


def test_structural_rules(case):
    """formats/mss.md §7.1: headings, cell sizes, WAMIT-style slots, phases wrapped, empty speed slots."""
    ds, spec = case.ds, case.spec
    v = _cells(case.paths["default"])
    np.testing.assert_array_equal(v["headings"], np.deg2rad(np.arange(0, 360, 10)))
    nr = ds.sizes["omega"]
    for kind in ("forceRAO", "motionRAO"):
        assert len(v[kind]["amp"]) == 6 and len(v[kind]["phase"]) == 6
        for dof in range(6):
            assert v[kind]["amp"][dof].shape == (nr, 36, 10)
            phase = v[kind]["phase"][dof]
            assert np.all(phase > -np.pi) and np.all(phase <= np.pi)
            assert not v[kind]["amp"][dof][:, :, 1:].any() and not phase[:, :, 1:].any()
    assert len(v["driftfrc"]["amp"]) == spec.drift_cells
    assert all(not cell.any() for cell in v["driftfrc"]["amp"][3:])
    if spec.wamit_style:
        assert v["freqs"][0] == 0 and v["freqs"][-1] == 10
        np.testing.assert_array_equal(v["A"][:, :, -1], ds.added_mass_infinite_frequency.values[0])
        np.testing.assert_array_equal(v["A"][:, :, 0], ds.added_mass_zero_frequency.values[0])
        assert not v["B"][:, :, -1].any() and not v["B"][:, :, 0].any()
    else:
        assert np.all(v["freqs"] < 10) and v["freqs"].size == ds.sizes["omega"]
        assert v["roll"]["Bv44"].shape == (nr,) and v["roll"]["veres"].shape == (3, nr)  # simplify_cells squeezes
    assert all(np.all(v["C"][:, :, k] == ds.hydrostatic_stiffness.values) for k in range(v["C"].shape[2]))


# ---------------------------------------------------------------------------------------------
# values where MSS is right
# ---------------------------------------------------------------------------------------------
def _rel(ours, theirs):
    return np.max(np.abs(np.asarray(ours) - np.asarray(theirs))) / np.max(np.abs(theirs))


@pytest.mark.parametrize("field, tol", [("A", 1e-6), ("B", 1e-6), ("MRB", 1e-6), ("freqs", 1e-6),
                                        ("C", 1e-4), ("headings", 1e-12), ("velocities", 0)])
def test_matrices_and_grids_agree_with_mss(case, field, tol):
    """At CO, to 1e-6 of each matrix's largest entry. C of the tanker to 1e-4: MSS reads the
    5-digit .out listing, hydro2vessel the 7-digit .hst (C33: 5e-5 relative). The supply vessel's
    A11, B11 are the Söding estimate in both (formats/veres.md §8 item 8)."""
    ours = _cells(case.paths["default"])[field]
    theirs = case.mss[field]
    assert np.shape(ours) == np.shape(theirs)
    assert np.max(np.abs(np.asarray(ours) - theirs)) <= tol * max(np.max(np.abs(theirs)), 1e-300)


def test_main_particulars(case):
    ds = case.ds
    ours, theirs = _cells(case.paths["default"])["main"], case.mss["main"]
    # k44 does not depend on the x position of the reference point (CO and the VERES point share y, z)
    same = ("T", "B", "Lpp", "m", "rho", "g", "nabla", "k44") + (() if case.spec.veres else ("k55", "k66"))
    for key in same:
        assert np.isclose(ours[key], theirs[key], rtol=1e-9), key
    np.testing.assert_allclose(ours["CG"], theirs["CG"], atol=1e-9)  # KG = T - z_g, height above keel
    np.testing.assert_allclose(ours["CB"], theirs["CB"], atol=1e-6)
    assert np.isclose(ours["GM_T"], theirs["GM_T"], rtol=1e-5)  # C44 from .hst vs .out; VERES: both the .hyd
    C = ds.hydrostatic_stiffness.values
    m, g = float(ds.mass), float(ds.g)
    if case.spec.veres:
        # the .hyd's GMt, GMl and Cb, as veres2vessel; Lwl and S its approximations (VERES gives neither)
        for key in ("GM_T", "GM_L", "C_B", "Lwl", "S"):
            assert ours[key] == theirs[key], key
        assert ours["S"] == pytest.approx(float(ds.beam) * (float(ds.Lpp) + 2 * float(ds.draught)), rel=1e-15)
        assert any("Lwl := Lpp" in line for line in case.log)
    else:
        # GM_L from the restoring matrix, (C55 - C35^2/C33)/(m g), not MSS's waterplane approximation
        assert np.isclose(ours["GM_L"], (C[4, 4] - C[2, 4] ** 2 / C[2, 2]) / (m * g), rtol=1e-12)
        assert abs(ours["GM_L"] / theirs["GM_L"] - 1) > 0.1


@pytest.mark.parametrize("kind", ["forceRAO", "motionRAO"])
@pytest.mark.parametrize("dof", range(6))
def test_raos_agree_with_mss_at_every_heading(case, kind, dof):
    """Complex values (MSS adds pi to some phases without wrapping them). VERES origin: against
    MSS's RAOs moved to CO here (MSS leaves them at the VERES point, D2)."""
    ours = _cells(case.paths["default"])[kind]
    np.testing.assert_allclose(ours["w"], case.mss[kind]["w"], rtol=1e-12)
    a, b = _complex(ours, dof), _mss_raos_at_co(case, kind)[..., dof]
    significant = np.abs(b) > 1e-3 * np.abs(b).max()
    assert np.max(np.abs(a[significant] / b[significant] - 1)) < 1e-5
    assert np.max(np.abs(a - b)) < 1e-5 * np.abs(b).max()


def test_drift_agrees_where_mss_mirrors_right_and_compat_reproduces_the_rest(case):
    """0-180 deg: the default export equals MSS's drift (VERES: its yaw moment referred to CO);
    ``mss_compat`` equals MSS's file at every heading."""
    ours = _cells(case.paths["default"])["driftfrc"]
    compat = _cells(case.paths["compat"])["driftfrc"]
    theirs, at_co = case.mss["driftfrc"], _mss_drift_at_co(case)
    # .re2 prints the frequencies with 4 decimals, MSS keeps them; the export has the .re7/.re1 ones
    np.testing.assert_allclose(ours["w"], theirs["w"], rtol=0, atol=5e-5 + 1e-12)
    for cell in range(3):
        scale = np.abs(theirs["amp"][cell]).max()
        a, b, c = ours["amp"][cell][:, :, 0], at_co[cell], compat["amp"][cell]
        assert np.abs(a[:, :19] - b[:, :19]).max() < 1e-5 * scale
        assert np.abs(c - theirs["amp"][cell]).max() < 1e-5 * scale  # mss_compat: every heading


def test_drift_mirrored_without_reversal_by_mss_wamit(tanker_case):
    """MSS bug 1 (WAMIT origin): the default export is right where MSS is not: 220 deg is the
    mirror image of 140 deg; MSS has copied 40 deg there."""
    ours = _cells(tanker_case.paths["default"])["driftfrc"]
    theirs = tanker_case.mss["driftfrc"]
    k220, k140, k40 = 22, 14, 4
    np.testing.assert_allclose(ours["amp"][0][:, k220], ours["amp"][0][:, k140], rtol=1e-12)
    np.testing.assert_allclose(theirs["amp"][0][:, k220], theirs["amp"][0][:, k40], rtol=1e-5)
    assert _rel(ours["amp"][0][:, k220], theirs["amp"][0][:, k220]) > 0.1


def test_compat_reproduces_gm_l_and_viscous_defaults(tanker_case):
    compat = _cells(tanker_case.paths["compat"])
    ours = _cells(tanker_case.paths["default"])
    theirs = tanker_case.mss
    assert np.isclose(compat["main"]["GM_L"], theirs["main"]["GM_L"], rtol=1e-5)  # C55 .hst vs .out
    # Bv: surge, sway, yaw exp(-w) laws exact; roll from the natural frequency, which moves with C44
    np.testing.assert_allclose(compat["Bv"], theirs["Bv"], rtol=1e-4, atol=0)
    assert not ours["Bv"].any()  # the dataset has no viscous damping: nothing is invented by default
    for field in ("A", "B", "MRB", "freqs", "headings"):
        assert _rel(compat[field], theirs[field]) < 1e-6, field


def test_compat_viscous_defaults_of_the_supply_vessel(supply):
    """Surge, sway and yaw follow MSS's exp(-w) laws exactly; MSS's roll value, 3e7 N m s, was
    typed in interactively (viscous.m) and cannot be reproduced from the files (veres.md §8 item
    12): the compatibility mode gives the roll damping ratio 0.05 instead."""
    compat, theirs = _cells(supply.paths["compat"])["Bv"], supply.mss["Bv"]
    for k in (0, 1, 5):
        np.testing.assert_allclose(compat[k, k], theirs[k, k], rtol=1e-7)
    assert np.all(theirs[3, 3] == 3e7) and 1e7 < compat[3, 3, 0] < 2e7
    assert not (compat - compat * np.eye(6)[:, :, None]).any() and not (theirs - theirs * np.eye(6)[:, :, None]).any()


# ---------------------------------------------------------------------------------------------
# MSS's VERES deviations (formats/veres.md §9): both values, and mss_compat reproduces MSS
# ---------------------------------------------------------------------------------------------
def test_D2_veres_raos_left_at_the_motion_reference_point(supply):
    """MSS moves the matrices to CO but leaves the RAOs at the VERES point (5.386 m aft of
    midships), phase referred there. The default export refers them to CO (equal to MSS's moved
    to CO, test above); mss_compat reproduces MSS's numbers."""
    ours, compat = _cells(supply.paths["default"]), _cells(supply.paths["compat"])
    np.testing.assert_allclose(_point(supply), [-5.38592, 0.0, 0.0], atol=1e-6)
    for kind in ("forceRAO", "motionRAO"):
        theirs = np.stack([_complex(supply.mss[kind], d) for d in range(6)], axis=-1)
        mine = np.stack([_complex(ours[kind], d) for d in range(6)], axis=-1)
        theirs_compat = np.stack([_complex(compat[kind], d) for d in range(6)], axis=-1)
        scale = np.abs(theirs).max(axis=(0, 1))
        assert np.all(np.abs(theirs_compat - theirs).max(axis=(0, 1)) < 1e-9 * scale), kind
        assert (np.abs(mine - theirs).max(axis=(0, 1)) / scale).max() > 0.1, kind
    # heave force in long head waves (pitch lever 5.386 m): the phase shift k x_P is visible
    f_ours, f_mss = _complex(ours["forceRAO"], 4), _complex(supply.mss["forceRAO"], 4)
    assert abs(f_ours[0, 18] - f_mss[0, 18]) > 0.05 * abs(f_mss[0, 18])


def test_D3_yaw_drift_copied_when_mirroring(supply):
    """MSS fills 190-350 deg from 170-10 deg with the sway drift negated but the yaw moment
    copied; for a port/starboard-symmetric hull both change sign (conventions §9)."""
    ours = _cells(supply.paths["default"])["driftfrc"]["amp"]
    compat = _cells(supply.paths["compat"])["driftfrc"]["amp"]
    theirs = supply.mss["driftfrc"]["amp"]
    k320, k40 = 32, 4
    yaw = theirs[2][:, :, 0]
    assert np.abs(yaw[:, k40]).max() > 0
    np.testing.assert_allclose(yaw[:, k320], yaw[:, k40], rtol=1e-12)                      # MSS: +
    np.testing.assert_allclose(ours[2][:, k320, 0], -ours[2][:, k40, 0], rtol=1e-12)        # ours: -
    np.testing.assert_allclose(theirs[1][:, k320, 0], -theirs[1][:, k40, 0], rtol=1e-12)    # sway right in both
    np.testing.assert_allclose(compat[2][:, :, 0], yaw, rtol=0, atol=1e-9 * np.abs(yaw).max())


def test_D4_roll_damping_from_the_following_sea_block(supply):
    """vessel.roll: MSS keeps the VERES roll-damping line of the last heading block it reads
    (VERES 180 deg, following seas: canonical 0 deg), where the equivalent-linear quadratic part
    VISCDNL nearly vanishes with the roll motion. The default export has no heading either, and
    takes the beam-sea block; mss_compat reproduces MSS's."""
    ds = supply.ds
    ours, compat = _cells(supply.paths["default"])["roll"], _cells(supply.paths["compat"])["roll"]
    theirs = supply.mss["roll"]
    lines = [ds[n].isel(forward_speed=0) for n in ("roll_damping_linear", "roll_damping_quadratic",
                                                   "roll_damping_equivalent_linear")]

    def at(beta):
        return np.stack([line.sel(wave_direction=beta, method="nearest").values for line in lines])

    np.testing.assert_allclose(theirs["veres"], at(0.0), rtol=1e-7)       # MSS: canonical 0 deg = VERES 180
    np.testing.assert_array_equal(compat["veres"], at(0.0))
    np.testing.assert_array_equal(ours["veres"], at(np.pi / 2))
    np.testing.assert_allclose(compat["Bv44"], theirs["Bv44"], rtol=1e-7)
    np.testing.assert_array_equal(ours["Bv44"], np.maximum(at(np.pi / 2)[0] + at(np.pi / 2)[2], 0))
    assert np.max(ours["Bv44"] / theirs["Bv44"]) > 2   # the beam-sea quadratic part


def test_D6_radii_of_gyration_about_the_motion_reference_point(supply):
    """main.k_ii = sqrt(MRB_ii / m) with MRB about CO (formats/mss.md §2.1). MSS takes M_RB before
    moving it to CO, about the VERES point (LCG, 0, waterline): its k55 is sqrt(r55^2 + z_g^2) of
    the .hyd's r55 = 20.7 m about the CG, without the 5.386 m lever to CO."""
    ours, compat = _cells(supply.paths["default"])["main"], _cells(supply.paths["compat"])["main"]
    theirs = supply.mss["main"]
    MRB, m = supply.ds.inertia_matrix.values, float(supply.ds.mass)
    xg, _, zg = supply.ds.center_of_gravity.values
    for key, k in (("k55", 4), ("k66", 5)):
        assert ours[key] == pytest.approx(np.sqrt(MRB[k, k] / m), rel=1e-12)
        assert abs(ours[key] / theirs[key] - 1) > 0.03
        assert compat[key] == pytest.approx(theirs[key], rel=1e-7)
    assert theirs["k55"] == pytest.approx(np.hypot(20.7, zg), rel=1e-6)
    assert ours["k55"] == pytest.approx(np.sqrt(20.7**2 + zg**2 + xg**2), rel=1e-6)


def test_D8_minv_with_the_added_mass_at_the_highest_frequency(supply):
    """vessel2ss computes Minv = inv(MRB + A(w_max)) before it replaces MA by its identified
    A(inf). The default is inv(MRB + MA) with the final MA (the fit's A(inf)); mss_compat
    reproduces MSS's."""
    theirs = supply.mss_abc
    ours = _load(supply.paths["fit_abc"], mat_dtype=True)["vesselABC"][0, 0]
    compat = _load(supply.paths["abc"], mat_dtype=True)["vesselABC"][0, 0]
    A_end = np.moveaxis(supply.mss["A"], -1, 0)[-1]
    np.testing.assert_allclose(theirs["Minv"], np.linalg.inv(theirs["MRB"] + A_end), rtol=1e-12, atol=1e-15)
    assert np.abs(theirs["Minv"] @ (theirs["MRB"] + theirs["MA"]) - np.eye(6)).max() > 0.1  # not its own MA
    assert _rel(compat["Minv"], theirs["Minv"]) < 1e-6
    np.testing.assert_allclose(ours["Minv"] @ (ours["MRB"] + ours["MA"]), np.eye(6), atol=1e-12)
    assert _rel(ours["Minv"], theirs["Minv"]) > 0.01


# ---------------------------------------------------------------------------------------------
# the exporter's choices (formats/mss.md §4)
# ---------------------------------------------------------------------------------------------
def _struct(ds, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return mss.vessel_struct(ds, **options)


def test_data_away_from_co_are_moved_to_co_first(tanker):
    at_cg = transforms.move_reference_point(tanker, "cg")
    v, log = _struct(at_cg)
    ref, _ = _struct(tanker)
    assert any("to CO" in line for line in log)
    for field in ("A", "B", "MRB", "C"):
        assert _rel(v[field], ref[field]) < 1e-9, field
    for kind in ("forceRAO", "motionRAO"):
        for dof in range(6):
            a = v[kind]["amp"][0, dof] * np.exp(1j * v[kind]["phase"][0, dof])
            b = ref[kind]["amp"][0, dof] * np.exp(1j * ref[kind]["phase"][0, dof])
            assert np.abs(a - b).max() < 1e-9 * np.abs(b).max(), (kind, dof)


def test_other_headings_are_interpolated_periodically_in_re_and_im(tanker):
    coarse = tanker.isel(wave_direction=slice(0, None, 3))  # 0:30:330 deg
    v, log = _struct(coarse)
    assert any("interpolated" in line for line in log)
    X = coarse.excitation_force.values[0]
    F = v["forceRAO"]["amp"][0, 2][:, :, 0] * np.exp(1j * v["forceRAO"]["phase"][0, 2][:, :, 0])
    np.testing.assert_allclose(F[:, 3], X[:, 1, 2], rtol=1e-12)  # 30 deg: a data heading
    np.testing.assert_allclose(F[:, 1], (2 * X[:, 0, 2] + X[:, 1, 2]) / 3, rtol=1e-12)  # 10 deg
    np.testing.assert_allclose(F[:, 35], (X[:, 11, 2] + 2 * X[:, 0, 2]) / 3, rtol=1e-12)  # 350 deg wraps
    D = v["driftfrc"]["amp"][0, 2][:, :, 0]
    np.testing.assert_allclose(D[:, 2], (coarse.mean_drift_force.values[0, :, 0, 5]
                                         + 2 * coarse.mean_drift_force.values[0, :, 1, 5]) / 3, rtol=1e-12)


def test_half_circle_of_a_symmetric_hull_is_mirrored(tanker):
    half = tanker.isel(wave_direction=slice(0, 19))  # 0..180 deg
    assert half.attrs["hull_symmetry"] == "xz"
    v, log = _struct(half)
    ref, _ = _struct(tanker)
    assert any("mirrored" in line for line in log)
    for dof in range(6):
        np.testing.assert_allclose(v["motionRAO"]["amp"][0, dof], ref["motionRAO"]["amp"][0, dof], rtol=1e-12)


def test_refusals_are_clear(tanker):
    one = tanker.isel(wave_direction=[18]).copy()
    one.attrs = {**one.attrs, "hull_symmetry": "none"}
    with pytest.raises(ConventionError, match="full circle"):
        _struct(one)
    with pytest.raises(ConventionError, match="one rigid body"):
        _struct(fixture_dataset("wecsim-rm3-wamit"))
    many = tanker.reindex(forward_speed=np.arange(11.0), method="nearest")
    with pytest.raises(ConventionError, match="at most 10"):
        _struct(many)
    no_lpp = tanker.drop_vars("Lpp")
    with pytest.raises(ConventionError, match="Lpp"):
        _struct(no_lpp)


def test_several_speeds_fill_the_speed_slots(tanker):
    two = xr.concat([tanker, tanker.assign_coords(forward_speed=[2.5])], dim="forward_speed", data_vars="minimal",
                    coords="minimal", compat="override", join="exact")
    two["excitation_force"][1] = 2 * tanker.excitation_force[0]
    v, _ = _struct(two)
    np.testing.assert_array_equal(v["velocities"], [[0.0, 2.5]])
    assert v["A"].shape == (6, 6, tanker.sizes["omega"] + 2, 2)
    amp = v["forceRAO"]["amp"][0, 2]
    np.testing.assert_allclose(amp[:, :, 1], 2 * amp[:, :, 0], rtol=1e-12)
    assert not amp[:, :, 2:].any()


def test_frequencies_at_the_placeholder_are_dropped_with_a_warning(tanker):
    fast = tanker.assign_coords(omega=tanker.omega * 2)  # 0.08 .. 12 rad/s
    with pytest.warns(UserWarning, match="10 rad/s"):
        v, _ = mss.vessel_struct(fast)
    assert v["freqs"][0, -1] == 10 and v["freqs"][0, -2] < 10
    assert v["freqs"].size == int((fast.omega.values < 10).sum()) + 2
    assert v["forceRAO"]["w"].size == fast.sizes["omega"]  # the RAO grid keeps every frequency


def test_grid_styles_follow_the_a_inf_and_a0_sources(tanker):
    no_a0 = tanker.copy()
    no_a0.attrs = {**tanker.attrs, "added_mass_zero_frequency_source": "missing"}
    with pytest.warns(UserWarning, match="A\\(0\\) is not known"):
        v, _ = mss.vessel_struct(no_a0)
    assert v["freqs"][0, 0] == tanker.omega.values[0] and v["freqs"][0, -1] == 10
    veres_style, _ = _struct(tanker, ainf_slot="none")
    np.testing.assert_array_equal(veres_style["freqs"][0], tanker.omega.values)
    assert veres_style["A"].shape == (6, 6, tanker.sizes["omega"])


def test_missing_values_are_zero_with_a_warning_not_silently(tanker):
    holey = tanker.copy(deep=True)
    holey["added_mass"][0, :, 0, 0] = np.nan
    with pytest.warns(UserWarning, match="vessel.A: 58 value"):
        v, log = mss.vessel_struct(holey)
    assert not v["A"][0, 0, 1:-1].any()


# ---------------------------------------------------------------------------------------------
# vesselABC
# ---------------------------------------------------------------------------------------------
def test_tf2ss_is_matlabs_controllable_canonical_form():
    """formats/mss.md §3: K33 of tankerABC.mat."""
    A, B, C, D = mss.tf2ss([3.962e7, 0.0], [1.0, 0.5085, 0.1823])
    np.testing.assert_array_equal(A, [[-0.5085, -0.1823], [1.0, 0.0]])
    np.testing.assert_array_equal(B, [[1.0], [0.0]])
    np.testing.assert_array_equal(C, [[3.962e7, 0.0]])
    assert D.shape == (1, 1) and D[0, 0] == 0
    with pytest.raises(ValueError, match="strictly proper"):
        mss.tf2ss([1.0, 2.0], [1.0, 3.0])


def _cell_kind(A) -> str:
    return "[]" if A.size == 0 else ("model" if _has_model(A) else "0")


def _abc_structure(abc) -> dict:
    return {(i, k): _cell_kind(abc["Ar"][i, k]) for i in range(6) for k in range(6)}


def test_abc_tree_and_values_agree_with_mss(case):
    """Through the dataset route: MSS's models assembled into the stored MIMO model, exported
    back per coupling in tf2ss form. The canonical form is unique, so the matrices agree; the
    couplings without a model (supply: 13, 15 and their copies) are MSS's scalar zeros."""
    ref = case.mss_abc
    ours = _tree(_load(case.paths["abc"], mat_dtype=True)["vesselABC"], "vesselABC")
    theirs = _tree(_load(sample(*case.spec.abc_reference), mat_dtype=True)["vesselABC"], "vesselABC")
    assert list(ours) == list(theirs)
    for key, value in theirs.items():
        assert ours[key][:2] == value[:2], key
    abc = _load(case.paths["abc"], mat_dtype=True)["vesselABC"][0, 0]
    assert _abc_structure(abc) == _abc_structure(ref)
    for i in range(6):
        for k in range(6):
            if ref["Ar"][i, k].size == 0:
                continue
            for cell in ("Ar", "Br", "Cr"):
                np.testing.assert_allclose(abc[cell][i, k], ref[cell][i, k], rtol=1e-8,
                                           atol=1e-8 * np.abs(ref[cell][i, k]).max())
            assert abc["Dr"][i, k].shape == (1, 1) and abc["Dr"][i, k][0, 0] == 0
    assert _rel(abc["MRB"], ref["MRB"]) < 1e-6
    assert _rel(abc["MA"], ref["MA"]) < 1e-6  # tanker: MSS's MA = A(inf) computed by WAMIT; supply: given
    assert _rel(abc["G"], ref["G"]) < 1e-4
    if not case.spec.veres:  # VERES: Minv of MRB + A(w_max) in compat mode (D8)
        np.testing.assert_allclose(abc["Minv"] @ (abc["MRB"] + abc["MA"]), np.eye(6), atol=1e-12)
    np.testing.assert_allclose(abc["r_g"], ref["r_g"], atol=1e-12)


def test_abc_frequency_responses_equal_the_stored_model(case):
    """The exported SISO blocks reproduce K(i w) of the dataset's MIMO model on a dense grid."""
    abc = _load(case.paths["abc"], mat_dtype=True)["vesselABC"][0, 0]
    blocks = {(i, k): (abc["Ar"][i, k], abc["Br"][i, k], abc["Cr"][i, k])
              for i in range(6) for k in range(6) if abc["Ar"][i, k].size > 1}
    w = np.logspace(-2, 1, 200)
    K_export = frequency_response(*assemble_mimo(blocks, 6), w)
    K_ref = frequency_response(*assemble_mimo(_mss_blocks(case.mss_abc), 6), w)
    assert np.abs(K_export - K_ref).max() <= 1e-9 * np.abs(K_ref).max()


def test_abc_of_our_own_fit(case):
    """vesselABC from hydro2vessel's fit (issue 7 point 2): MSS's cell structure exactly (a model,
    the scalar 0 or [] in the same cells), consistent inner sizes, Dr = 0, symmetric partners
    equal, MA = the A(inf) the fit used, Minv = inv(MRB + MA); each coupling's K(i w) equal to
    the fit's own frequency response to round-off. The models are not MSS's: the orders and MA
    differences are printed (pytest -s), not asserted."""
    fitted = case.fitted
    abc = _load(case.paths["fit_abc"], mat_dtype=True)["vesselABC"][0, 0]
    ref = case.mss_abc
    assert _abc_structure(abc) == _abc_structure(ref)
    for i in range(6):
        for k in range(6):
            A, B, C, D = (abc[c][i, k] for c in ("Ar", "Br", "Cr", "Dr"))
            if A.size:
                n = A.shape[0]
                assert A.shape == (n, n) and B.shape == (n, 1) and C.shape == (1, n) and D.shape == (1, 1)
                assert D[0, 0] == 0
                for c in ("Ar", "Br", "Cr"):
                    np.testing.assert_array_equal(abc[c][i, k], abc[c][k, i])  # at rest: the copy
    status = fitted.radiation_model_status.values[0]
    used = fitted.radiation_model_added_mass_infinite_frequency.values[0]
    dofs = list(fitted.influenced_dof.values)
    for c, label in enumerate(fitted.coupling.values):
        i, k = (dofs.index(x) for x in str(label).split("-"))
        if status[c] == "fitted" or str(status[c]).startswith("copied"):
            assert abc["MA"][i, k] == used[c], label
    if not case.spec.veres:  # computed A(inf): WAMIT's (symmetrised, P12) where the fit did not estimate it
        ainf = case.ds.added_mass_infinite_frequency.values[0]
        kept = fitted.radiation_model_ainf_estimated.values[0] == 0
        assert kept.any()
        np.testing.assert_allclose(abc["MA"][kept], ((ainf + ainf.T) / 2)[kept], rtol=0,
                                   atol=1e-9 * np.abs(ainf).max())
        np.testing.assert_array_equal(abc["MA"], abc["MA"].T)
    np.testing.assert_allclose(abc["Minv"] @ (abc["MRB"] + abc["MA"]), np.eye(6), atol=1e-12)
    w = np.logspace(-2, 1.5, 300)
    K_fit = frequency_response(*radiation_state_space(fitted), w)
    differences = []
    for (i, k), block in _mss_blocks(abc).items():
        K = frequency_response(*assemble_mimo({(0, 0): block}, 1), w)[:, 0, 0]
        assert np.abs(K - K_fit[:, i, k]).max() <= 1e-9 * np.abs(K_fit[:, i, k]).max(), (i, k)
        if i <= k:
            theirs = frequency_response(*assemble_mimo({(0, 0): _mss_blocks(ref)[(i, k)]}, 1), case.ds.omega.values)
            mine = frequency_response(*assemble_mimo({(0, 0): block}, 1), case.ds.omega.values)
            differences.append(f"{i + 1}{k + 1}: order {block[0].shape[0]} (MSS {ref['Ar'][i, k].shape[0]}), "
                               f"max|K - K_MSS| / max|K_MSS| = {_rel(mine, theirs):.3g}")
    ma = np.abs(abc["MA"] - ref["MA"]) / np.abs(ref["MA"]).max()
    print(f"\n{case.spec.name}: hydro2vessel's fit against MSS's vesselABC; MA differs by up to {ma.max():.3g} "
          f"of its largest entry\n  " + "\n  ".join(differences))


def test_no_data_couplings_of_strip_theory_without_the_surge_estimate():
    """Without the Söding estimate the strip-theory surge couplings 11, 13, 15 (and 31, 51) have
    no data: the scalar 0 of vessel2ss in all four cells, and MA's surge entries written as 0
    with a warning (MSS cannot use NaN)."""
    fitted = fitted_dataset("mss-supply-veres")
    status = dict(zip(fitted.coupling.values, fitted.radiation_model_status.values[0]))
    assert {status[p] for p in ("Surge-Surge", "Surge-Heave", "Surge-Pitch", "Heave-Surge")} == {"no data"}
    with pytest.warns(UserWarning, match="vesselABC.MA: 5 value"):
        abc, log = mss.vessel_abc_struct(fitted)
    for i, k in ((0, 0), (0, 2), (0, 4), (2, 0), (4, 0)):
        for cell in ("Ar", "Br", "Cr", "Dr"):
            assert abc[cell][i, k].shape == (1, 1) and abc[cell][i, k][0, 0] == 0, (cell, i, k)
    assert abc["MA"][0, 0] == 0 and np.all(abc["MA"][0, [2, 4]] == 0)
    assert abc["Ar"][0, 1].shape == (0, 0)  # negligible outside MSS's couplings: []
    assert _has_model(abc["Ar"][1, 1]) and any("Surge-Surge" in line for line in log)


def test_no_data_couplings_are_scalar_zeros_and_others_empty():
    tfs = {(2, 2): ([3.962e7, 0.0], [1.0, 0.5085, 0.1823]), (0, 2): None}
    s = mss.abc_struct(tfs, MRB=np.eye(6), MA=np.eye(6), G=np.zeros((6, 6)), r_g=[0, 0, 0])
    for cell in ("Ar", "Br", "Cr", "Dr"):
        assert s[cell][0, 2].shape == (1, 1) and s[cell][0, 2][0, 0] == 0
        assert s[cell][2, 0].shape == (1, 1)  # the symmetric copy
        assert s[cell][1, 1].shape == (0, 0)
    np.testing.assert_allclose(s["Minv"], np.eye(6) / 2)


def test_couplings_outside_the_simulink_set_warn():
    with pytest.warns(UserWarning, match="12, 21"):
        mss.abc_struct({(0, 1): ([1.0, 0.0], [1.0, 1.0, 1.0])}, MRB=np.eye(6), MA=np.eye(6),
                       G=np.zeros((6, 6)), r_g=[0, 0, 0])


def test_transfer_function_zero_at_origin_is_exact():
    A, B, C, _ = mss.tf2ss([2.0, 1.0, 0.0], [1.0, 3.0, 3.0, 1.0])
    num, den = mss.transfer_function(A, B, C)
    assert num[-1] == 0.0
    np.testing.assert_allclose(num, [2.0, 1.0, 0.0], rtol=1e-12)
    np.testing.assert_allclose(den, [1.0, 3.0, 3.0, 1.0], rtol=1e-12)


# ---------------------------------------------------------------------------------------------
# GNU Octave (issue 7 point 2): the files load in Octave with the same shapes and values
# ---------------------------------------------------------------------------------------------
OCTAVE = shutil.which("octave-cli") or shutil.which("octave")


@pytest.mark.skipif(OCTAVE is None, reason="GNU Octave is not installed (apt-get install -y octave-cli); "
                                           "CI installs it")
def test_octave_loads_the_exported_files(case):
    """The vessel and vesselABC files of hydro2vessel's own fit, loaded by Octave: sizes and
    classes as MSS's, and K_ii(0.5 i) of every fitted diagonal coupling evaluated in Octave from
    Ar, Br, Cr against the fit's own model in Python."""
    ds, fitted, spec = case.ds, case.fitted, case.spec
    nr = ds.sizes["omega"]
    nf = nr + 2 if spec.wamit_style else nr
    script = f"""
    load('{case.paths["fit"]}'); load('{case.paths["fit_abc"]}');
    v = vessel; a = vesselABC;
    printf('headings %d %d\\n', size(v.headings));
    printf('freqs %d %d %.17g %.17g\\n', size(v.freqs), v.freqs(1), v.freqs(end));
    printf('A %d %d %d\\n', size(v.A));
    printf('amp %d %d %d\\n', size(v.forceRAO.amp{{3}}));
    printf('drift %d %d\\n', size(v.driftfrc.amp));
    printf('classes %s %s %s\\n', class(v.main.T), class(v.A), class(v.main.name));
    printf('name %s\\n', v.main.name);
    printf('Aend %.17g\\n', v.A(3,3,end));
    printf('KG %.17g\\n', v.main.CG(3));
    printf('F3 %.17g %.17g\\n', v.forceRAO.amp{{3}}(5,19,1), v.forceRAO.phase{{3}}(5,19,1));
    if isfield(v, 'roll'), printf('roll %d %d %d %d %d\\n', size(v.roll.Bv44), size(v.roll.veres)); end
    printf('cells %d %d\\n', size(a.Ar));
    printf('minv %.3g\\n', max(max(abs(a.Minv*(a.MRB+a.MA) - eye(6)))));
    for i = 1:6
      A = a.Ar{{i,i}};
      if numel(A) > 1 || (numel(A) == 1 && A ~= 0)
        K = a.Cr{{i,i}} * ((1i*0.5*eye(size(A)) - A) \\ a.Br{{i,i}});
        printf('K%d %.17g %.17g %d\\n', i, real(K), imag(K), size(A, 1));
      end
    end
    printf('empty %d %d\\n', size(a.Ar{{1,2}}));
    printf('zero13 %d %d %.17g\\n', size(a.Ar{{1,3}}), a.Ar{{1,3}}(1));
    """
    result = subprocess.run([OCTAVE, "--no-gui", "--norc", "--quiet", "--eval", script], capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    got = {line.split()[0]: line.split()[1:] for line in result.stdout.splitlines() if line.strip()}
    assert got["headings"] == ["1", "36"]
    assert got["freqs"][:2] == ["1", str(nf)] and got["A"] == ["6", "6", str(nf)]
    if spec.wamit_style:
        assert float(got["freqs"][2]) == 0 and float(got["freqs"][3]) == 10
        assert float(got["Aend"][0]) == ds.added_mass_infinite_frequency.values[0, 2, 2]
    else:
        assert float(got["freqs"][3]) == ds.omega.values[-1] < 10
        assert float(got["Aend"][0]) == ds.added_mass.values[0, -1, 2, 2]
        assert got["roll"] == ["36", "1", "1", "3", "36"]
    assert got["amp"] == [str(nr), "36", "10"]
    assert got["drift"] == ["1", str(spec.drift_cells)]
    assert got["classes"] == ["double", "double", "char"]
    assert got["name"] == ["fit"]
    assert np.isclose(float(got["KG"][0]), float(ds.draught) - float(ds.center_of_gravity.values[2]), rtol=1e-15)
    F = ds.excitation_force.values[0, 4, 18, 2]
    F_octave = float(got["F3"][0]) * np.exp(1j * float(got["F3"][1]))
    assert abs(F_octave - F) <= 1e-12 * abs(F)
    assert got["cells"] == ["6", "6"] and got["empty"] == ["0", "0"]
    if spec.veres:  # strip theory: no memory in 13 (vessel2ss's scalar 0)
        assert got["zero13"] == ["1", "1", "0"]
    else:
        assert got["zero13"][0] == got["zero13"][1] and int(got["zero13"][0]) > 1
    assert float(got["minv"][0]) < 1e-12
    # K_ii(0.5 i) of the assembled MIMO model (whatever its realisation) against Octave's of the
    # exported per-coupling SISO model
    tfs = coupling_transfer_functions(fitted)
    diagonal = [i for i in range(6) if (i, i) in tfs]
    assert sorted(int(key[1:]) - 1 for key in got if key.startswith("K") and key[1:].isdigit()) == diagonal
    K_all = frequency_response(*radiation_state_space(fitted), [0.5])[0]
    for i in diagonal:
        K = K_all[i, i]
        K_octave = float(got[f"K{i + 1}"][0]) + 1j * float(got[f"K{i + 1}"][1])
        assert abs(K_octave - K) <= 1e-9 * abs(K), i
        assert int(got[f"K{i + 1}"][2]) == len(tfs[(i, i)][1]) - 1


def test_veres_origin_layout_follows_mss_own_veres_file(tanker):
    """Field order, the 1x6 drift cell and the yaw-drift defect of veres2vessel (bug 2), checked
    on the tanker relabelled as VERES output against the layout of MSS's supply.mat."""
    veres = tanker.copy()
    veres.attrs = {**tanker.attrs, "source_code": "ShipX VERES"}
    v, _ = _struct(veres, ainf_slot="none")
    ref = _load(sample("mss-supply-shipx", "mss-reference", "supply.mat"), mat_dtype=True)["vessel"][0, 0]
    assert list(v) == [n for n in ref.dtype.names if n in v]
    assert set(ref.dtype.names) - set(v) == {"roll"}  # VERES roll-damping data: not in a WAMIT dataset
    main_ref = ref["main"][0, 0].dtype.names
    assert list(v["main"]) == [n for n in main_ref if n in v["main"]]
    assert list(v["forceRAO"]) == list(ref["forceRAO"][0, 0].dtype.names)
    assert list(v["driftfrc"]) == list(ref["driftfrc"][0, 0].dtype.names)
    assert v["driftfrc"]["amp"].shape == (1, 6) and not v["driftfrc"]["amp"][0, 5].any()
    compat, _ = _struct(veres, ainf_slot="none", mss_compat=True, veres_motion_reference_point=(0.0, 0.0, 0.0))
    yaw, sway = compat["driftfrc"]["amp"][0, 2][:, :, 0], compat["driftfrc"]["amp"][0, 1][:, :, 0]
    np.testing.assert_array_equal(yaw[:, 32], yaw[:, 4])     # 320 deg = +(40 deg): the defect
    np.testing.assert_array_equal(sway[:, 32], -sway[:, 4])  # sway mirrored right
    right = v["driftfrc"]["amp"][0, 2][:, :, 0]
    np.testing.assert_allclose(right[:, 32], -right[:, 4], rtol=1e-12)
    with pytest.raises(ConventionError, match="motion reference point"):
        _struct(veres, ainf_slot="none", mss_compat=True)


def test_cli_export(tmp_path, tanker_case):
    """``hydro2vessel export mss fitted.nc -o v.mat --abc vABC.mat`` on hydro2vessel's own fit,
    saved and loaded back; an unfitted dataset is refused for --abc; MSS's models stored in the
    dataset come back unchanged with --mss-compat."""
    from click.testing import CliRunner

    import hydro2vessel as h2v
    from hydro2vessel.cli import main

    ds, ref = tanker_case.ds, tanker_case.mss_abc
    plain, fitted, mss_models = tmp_path / "plain.nc", tmp_path / "fitted.nc", tmp_path / "mss_models.nc"
    h2v.save(ds, plain)
    h2v.save(tanker_case.fitted, fitted)
    h2v.save(_with_mss_models(ds, ref), mss_models)
    runner = CliRunner()
    out = tmp_path / "tanker.mat"
    result = runner.invoke(main, ["export", "mss", str(plain), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert _load(out, simplify_cells=True)["vessel"]["main"]["name"] == "tanker"
    result = runner.invoke(main, ["export", "mss", str(plain), "-o", str(out), "--abc", str(tmp_path / "a.mat")])
    assert result.exit_code == 2 and "hydro2vessel fit" in result.output
    assert not (tmp_path / "a.mat").exists()
    result = runner.invoke(main, ["export", "mss", str(fitted), "-o", str(tmp_path / "v.mat"), "--abc",
                                  str(tmp_path / "vABC.mat")])
    assert result.exit_code == 0, result.output
    assert "numerators and denominators" in result.output
    ours = _load(tmp_path / "vABC.mat")["vesselABC"][0, 0]
    direct = _load(tanker_case.paths["fit_abc"])["vesselABC"][0, 0]
    for cell in ("Ar", "Br", "Cr"):
        for i in range(6):
            for k in range(6):
                np.testing.assert_array_equal(ours[cell][i, k], direct[cell][i, k])
    result = runner.invoke(main, ["export", "mss", str(mss_models), "-o", str(out), "--abc", str(tmp_path / "a.mat"),
                                  "--mss-compat"])
    assert result.exit_code == 0, result.output
    abc = _load(tmp_path / "a.mat")["vesselABC"][0, 0]
    np.testing.assert_allclose(abc["Ar"][2, 2], ref["Ar"][2, 2], rtol=1e-9)


def test_export_is_atomic_and_leaves_nothing_on_failure(tmp_path, tanker):
    target = tmp_path / "vessel.mat"
    with pytest.raises(ConventionError):
        mss.export_mss(tanker.drop_vars("draught"), target)
    assert not os.listdir(tmp_path)


# ---------------------------------------------------------------------------------------------
# reader: MSS's own files against our conversions of the same inputs (independent references),
# and our files back through it
# ---------------------------------------------------------------------------------------------
# largest difference relative to the variable's largest entry: the radiation matrices and M_RB are
# the same numbers; MSS's C comes from the 5-digit .out listing (ours from the 7-digit .hst); the
# RAOs and drift print 7 digits
TANKER_READ = {"added_mass": 1e-6, "radiation_damping": 1e-6, "inertia_matrix": 1e-6,
               "added_mass_zero_frequency": 1e-6, "added_mass_infinite_frequency": 1e-6,
               "hydrostatic_stiffness": 1e-4, "motion_rao": 1e-5, "excitation_force": 1e-5,
               "mean_drift_force": 1e-5}


def _relative(ours, theirs) -> float:
    ours, theirs = np.asarray(ours), np.asarray(theirs)
    return float(np.nanmax(np.abs(ours - theirs)) / np.nanmax(np.abs(theirs)))


def _read_mss(*parts, **options):
    import hydro2vessel as h2v

    return h2v.read(sample(*parts), reference="co", mirror=False, **options)


@pytest.fixture(scope="module")
def tanker_mat():
    return _read_mss("mss-tanker-wamit", "mss-reference", "tanker.mat")


def test_mss_tanker_mat_reads_as_our_wamit_conversion(tanker, tanker_mat):
    assert "wamit2vessel" in tanker_mat.attrs["source_code"]
    np.testing.assert_allclose(tanker_mat.omega.values, tanker.omega.values, rtol=1e-12)
    np.testing.assert_allclose(tanker_mat.wave_direction.values, tanker.wave_direction.values, atol=1e-12)
    for name, tolerance in TANKER_READ.items():
        assert _relative(tanker_mat[name].transpose(*tanker[name].dims).values, tanker[name].values) < tolerance, name
    for key in ("Lpp", "beam", "draught", "mass"):
        assert float(tanker_mat[key]) == pytest.approx(float(tanker[key]), rel=1e-6), key
    np.testing.assert_allclose(tanker_mat.center_of_gravity.values, tanker.center_of_gravity.values, atol=1e-3)


def test_mss_drift_mirroring_defect_is_undone_only_when_asked(tanker, tanker_mat):
    """Negative control: with MSS's values kept (defect 1: 190..350 deg copied from 10..170 deg
    without reversing the order), the drift is far from ours; undone, it is ours."""
    kept = _read_mss("mss-tanker-wamit", "mss-reference", "tanker.mat", undo_mss_defects=False)
    assert _relative(kept.mean_drift_force.values, tanker.mean_drift_force.values) > 1e-2
    assert "defect 1" in tanker_mat.attrs["history"]


def test_mss_supply_mat_reads_as_our_veres_conversion():
    """supply.mat (veres2vessel, Söding surge terms) against our VERES conversion of the same run:
    the RAOs, forces and drift are at the VERES motion reference point in MSS's file (defect 3),
    which ``rao_reference_point`` names; without it they differ (negative control)."""
    ours = fixture_dataset("mss-supply-veres-soding")
    point = np.asarray(ours["source_reference_point"].values, float).reshape(-1, 3)[0]
    theirs = _read_mss("mss-supply-shipx", "mss-reference", "supply.mat", rao_reference_point=point)
    assert "veres2vessel" in theirs.attrs["source_code"]
    for name in ("added_mass", "radiation_damping", "hydrostatic_stiffness", "inertia_matrix"):
        assert _relative(theirs[name].transpose(*ours[name].dims).values, ours[name].values) < 1e-7, name
    for name in ("motion_rao", "excitation_force", "mean_drift_force"):
        mine = theirs[name].sel(wave_direction=ours.wave_direction.values, method="nearest")
        assert _relative(mine.transpose(*ours[name].dims).values, ours[name].values) < 1e-12, name
    at_veres_point = _read_mss("mss-supply-shipx", "mss-reference", "supply.mat")
    mine = at_veres_point.motion_rao.sel(wave_direction=ours.wave_direction.values, method="nearest")
    assert _relative(mine.transpose(*ours.motion_rao.dims).values, ours.motion_rao.values) > 0.05


@pytest.mark.parametrize("fixture", ["mss-tanker-wamit", "mss-supply-veres-soding"])
def test_mss_writer_round_trips_through_the_mss_reader(tmp_path, fixture):
    """Our vessel file read back: MSS's doubles, so the dataset to round-off, on the variables the
    vessel structure holds (A(inf) of a VERES-style file is not one of them; the drift cells are
    surge, sway and yaw)."""
    import hydro2vessel as h2v

    original = fixture_dataset(fixture)
    h2v.write(original, tmp_path / "v.mat", format="mss")
    back = h2v.read(tmp_path / "v.mat", reference="co", mirror=False)
    compared = []
    for name in ("added_mass", "radiation_damping", "hydrostatic_stiffness", "inertia_matrix", "motion_rao",
                 "excitation_force", "mean_drift_force", "added_mass_zero_frequency",
                 "added_mass_infinite_frequency", "mass", "Lpp", "beam", "draught", "center_of_gravity"):
        if name in original and name in back and np.isfinite(original[name].values).any():
            mine, reference = back[name], original[name]
            if "wave_direction" in mine.dims:
                mine = mine.sel(wave_direction=original.wave_direction.values, method="nearest")
            if name == "mean_drift_force":
                mine, reference = (v.isel(influenced_dof=[0, 1, 5]) for v in (mine, reference))
            np.testing.assert_allclose(mine.transpose(*reference.dims).values, reference.values,
                                       rtol=1e-12, atol=1e-12 * float(np.nanmax(np.abs(reference.values))),
                                       err_msg=name)
            compared.append(name)
    assert {"added_mass", "radiation_damping", "motion_rao", "excitation_force", "mean_drift_force"} <= set(compared)
