"""MSS export (issue 7, points 1 and 2) against MSS's own files for the same input.

The references are MSS's conversions of the same raw files (``mss-reference/*.mat``, made by
``wamit2vessel`` and ``vessel2ss``): the field tree, shapes and MATLAB classes must be MSS's, and
the values agree where MSS is right (mss-export.md §7.1). Where MSS is wrong (§5) the default
export differs and ``mss_compat=True`` reproduces MSS. A second fixture (the supply vessel) is one
more entry in ``CASES`` once the VERES importer lands.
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

from conftest import fixture_dataset, sample
from hydro2vessel import transforms
from hydro2vessel.errors import ConventionError
from hydro2vessel.exporters import mss
from hydro2vessel.fitting.statespace import assemble_mimo, frequency_response, store_state_space


@dataclasses.dataclass(frozen=True)
class Case:
    fixture: str
    reference: tuple          # path parts of MSS's vessel file
    abc_reference: tuple      # path parts of MSS's vesselABC file
    drift_correct_deg: tuple  # headings where MSS's drift is right (bug 1 / bug 2 elsewhere)
    wamit_style: bool = True  # freqs = [0, w..., 10] with A(0) and A(inf) slots
    drift_cells: int = 3      # 1x3 (WAMIT origin) or 1x6 (VERES origin)


CASES = {
    "mss-tanker-wamit": Case("mss-tanker-wamit", ("mss-tanker-wamit", "mss-reference", "tanker.mat"),
                             ("mss-tanker-wamit", "mss-reference", "tankerABC.mat"), (0, 180)),
    # Once the VERES importer lands:
    # "mss-supply-shipx": Case("mss-supply-shipx", ("mss-supply-shipx", "mss-reference", "supply.mat"),
    #                          ("mss-supply-shipx", "mss-reference", "supplyABC.mat"), (0, 180),
    #                          wamit_style=False, drift_cells=6),
    # with the expected differences of mss-export.md §7.1 (RAO reference point, yaw drift, Bv,
    # and Minv, MA in supplyABC.mat); the tanker-specific value tests then need a case filter.
}


def _load(path, **options):
    return scipy.io.loadmat(path, **options)


def _tfs_from_mss_abc(abc) -> dict:
    """{(i, k): (num, den)} of every non-empty SISO model of an MSS vesselABC (0-based)."""
    out = {}
    for i in range(6):
        for k in range(6):
            A = abc["Ar"][i, k]
            if A.size > 1 or (A.size == 1 and A.ravel()[0] != 0):
                out[(i, k)] = mss.transfer_function(A, abc["Br"][i, k], abc["Cr"][i, k])
    return out


def _mss_blocks(abc) -> dict:
    return {(i, k): (abc["Ar"][i, k], abc["Br"][i, k], abc["Cr"][i, k])
            for i in range(6) for k in range(6) if abc["Ar"][i, k].size > 1 or
            (abc["Ar"][i, k].size == 1 and abc["Ar"][i, k].ravel()[0] != 0)}


@pytest.fixture(scope="module", params=list(CASES))
def case(request, tmp_path_factory):
    spec = CASES[request.param]
    ds = fixture_dataset(spec.fixture)
    out = tmp_path_factory.mktemp(request.param)
    ref_abc = _load(sample(*spec.abc_reference), mat_dtype=True)["vesselABC"][0, 0]
    fitted = store_state_space(ds, [assemble_mimo(_mss_blocks(ref_abc), 6)], method="mss-reference")
    paths = {"default": out / "vessel.mat", "compat": out / "compat.mat", "abc": out / "vesselABC.mat"}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        log = mss.export_mss(ds, paths["default"])
        mss.export_mss(fitted, paths["compat"], paths["abc"], mss_compat=True, name="tanker")
    return dataclasses.replace(spec), ds, paths, log, ref_abc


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


# ---------------------------------------------------------------------------------------------
# structure
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("mat_dtype", [True, False])
def test_field_tree_shapes_and_classes_are_mss(case, mat_dtype):
    spec, _, paths, _, _ = case
    ours = _tree(_load(paths["default"], mat_dtype=mat_dtype)["vessel"])
    theirs = _tree(_load(sample(*spec.reference), mat_dtype=mat_dtype)["vessel"])
    assert list(ours) == list(theirs)  # same fields, same order, same cells
    for key, (kind, shape, dtype, names) in theirs.items():
        assert ours[key][:2] == (kind, shape), key
        assert ours[key][3] == names, key
        if kind == "numeric":
            assert ours[key][2] == "<f8", key  # doubles only (mss-export.md §7) ...
            if mat_dtype:
                assert dtype == "<f8", key  # ... the MATLAB class of MSS's own file


def test_structural_rules(case):
    """mss-export.md §7.1: headings, cell sizes, WAMIT-style slots, phases wrapped, empty speed slots."""
    _, ds, paths, _, _ = case
    v = _load(paths["default"], mat_dtype=True, simplify_cells=True)["vessel"]
    np.testing.assert_array_equal(v["headings"], np.deg2rad(np.arange(0, 360, 10)))
    nr = ds.sizes["omega"]
    for kind in ("forceRAO", "motionRAO"):
        assert len(v[kind]["amp"]) == 6 and len(v[kind]["phase"]) == 6
        for dof in range(6):
            assert v[kind]["amp"][dof].shape == (nr, 36, 10)
            phase = v[kind]["phase"][dof]
            assert np.all(phase > -np.pi) and np.all(phase <= np.pi)
            assert not v[kind]["amp"][dof][:, :, 1:].any() and not phase[:, :, 1:].any()
    spec = case[0]
    assert len(v["driftfrc"]["amp"]) == spec.drift_cells
    assert all(not cell.any() for cell in v["driftfrc"]["amp"][3:])
    if spec.wamit_style:
        assert v["freqs"][0] == 0 and v["freqs"][-1] == 10
        np.testing.assert_array_equal(v["A"][:, :, -1], ds.added_mass_infinite_frequency.values[0])
        np.testing.assert_array_equal(v["A"][:, :, 0], ds.added_mass_zero_frequency.values[0])
        assert not v["B"][:, :, -1].any() and not v["B"][:, :, 0].any()
    else:
        assert np.all(v["freqs"] < 10) and v["freqs"].size == ds.sizes["omega"]
    assert all(np.all(v["C"][:, :, k] == ds.hydrostatic_stiffness.values) for k in range(v["C"].shape[2]))


# ---------------------------------------------------------------------------------------------
# values where MSS is right
# ---------------------------------------------------------------------------------------------
def _rel(ours, theirs):
    return np.max(np.abs(np.asarray(ours) - np.asarray(theirs))) / np.max(np.abs(theirs))


@pytest.mark.parametrize("field, tol", [("A", 1e-6), ("B", 1e-6), ("MRB", 1e-6), ("freqs", 1e-6),
                                        ("C", 1e-4), ("headings", 1e-12), ("velocities", 0)])
def test_matrices_and_grids_agree_with_mss(case, field, tol):
    """C: MSS reads the 5-digit .out listing, hydro2vessel the 7-digit .hst (C33: 5e-5 relative)."""
    spec, _, paths, _, _ = case
    ours = _load(paths["default"], mat_dtype=True, simplify_cells=True)["vessel"][field]
    theirs = _load(sample(*spec.reference), mat_dtype=True, simplify_cells=True)["vessel"][field]
    assert np.shape(ours) == np.shape(theirs)
    assert np.max(np.abs(np.asarray(ours) - theirs)) <= tol * max(np.max(np.abs(theirs)), 1e-300)


def test_main_particulars(case):
    spec, ds, paths, _, _ = case
    ours = _load(paths["default"], mat_dtype=True, simplify_cells=True)["vessel"]["main"]
    theirs = _load(sample(*spec.reference), mat_dtype=True, simplify_cells=True)["vessel"]["main"]
    for key in ("T", "B", "Lpp", "m", "rho", "g", "nabla", "k44", "k55", "k66"):
        assert np.isclose(ours[key], theirs[key], rtol=1e-9), key
    np.testing.assert_allclose(ours["CG"], theirs["CG"], atol=1e-9)  # KG = T - z_g, height above keel
    np.testing.assert_allclose(ours["CB"], theirs["CB"], atol=1e-6)
    assert np.isclose(ours["GM_T"], theirs["GM_T"], rtol=1e-5)  # C44 from .hst vs .out
    # GM_L from the restoring matrix, (C55 - C35^2/C33)/(m g), not MSS's waterplane approximation
    C = ds.hydrostatic_stiffness.values
    m, g = float(ds.mass), float(ds.g)
    assert np.isclose(ours["GM_L"], (C[4, 4] - C[2, 4] ** 2 / C[2, 2]) / (m * g), rtol=1e-12)
    assert abs(ours["GM_L"] / theirs["GM_L"] - 1) > 0.1


def _complex(rao, dof):
    return rao["amp"][dof][:, :, 0] * np.exp(1j * rao["phase"][dof][:, :, 0])


@pytest.mark.parametrize("kind", ["forceRAO", "motionRAO"])
@pytest.mark.parametrize("dof", range(6))
def test_raos_agree_with_mss_at_every_heading(case, kind, dof):
    spec, _, paths, _, _ = case
    ours = _load(paths["default"], mat_dtype=True, simplify_cells=True)["vessel"][kind]
    theirs = _load(sample(*spec.reference), mat_dtype=True, simplify_cells=True)["vessel"][kind]
    np.testing.assert_allclose(ours["w"], theirs["w"], rtol=1e-12)
    a, b = _complex(ours, dof), _complex(theirs, dof)
    significant = np.abs(b) > 1e-3 * np.abs(b).max()
    assert np.max(np.abs(a[significant] / b[significant] - 1)) < 1e-5
    assert np.max(np.abs(a - b)) < 1e-5 * np.abs(b).max()


def test_drift_agrees_where_mss_mirrors_right_and_compat_reproduces_the_rest(case):
    spec, _, paths, _, _ = case
    ours = _load(paths["default"], mat_dtype=True, simplify_cells=True)["vessel"]["driftfrc"]
    compat = _load(paths["compat"], mat_dtype=True, simplify_cells=True)["vessel"]["driftfrc"]
    theirs = _load(sample(*spec.reference), mat_dtype=True, simplify_cells=True)["vessel"]["driftfrc"]
    lo, hi = (d // 10 for d in spec.drift_correct_deg)
    for cell in range(3):
        scale = np.abs(theirs["amp"][cell]).max()
        a, b, c = ours["amp"][cell], theirs["amp"][cell], compat["amp"][cell]
        assert np.abs(a[:, lo:hi + 1] - b[:, lo:hi + 1]).max() < 1e-5 * scale
        assert np.abs(c - b).max() < 1e-5 * scale  # mss_compat: every heading
    # the default export is right where MSS is not: 220 deg is the mirror image of 140 deg
    k220, k140, k40 = 22, 14, 4
    np.testing.assert_allclose(ours["amp"][0][:, k220], ours["amp"][0][:, k140], rtol=1e-12)
    np.testing.assert_allclose(theirs["amp"][0][:, k220], theirs["amp"][0][:, k40], rtol=1e-5)
    assert _rel(ours["amp"][0][:, k220], theirs["amp"][0][:, k220]) > 0.1


def test_compat_reproduces_gm_l_and_viscous_defaults(case):
    spec, _, paths, _, _ = case
    compat = _load(paths["compat"], mat_dtype=True, simplify_cells=True)["vessel"]
    ours = _load(paths["default"], mat_dtype=True, simplify_cells=True)["vessel"]
    theirs = _load(sample(*spec.reference), mat_dtype=True, simplify_cells=True)["vessel"]
    assert np.isclose(compat["main"]["GM_L"], theirs["main"]["GM_L"], rtol=1e-5)  # C55 .hst vs .out
    # Bv: surge, sway, yaw exp(-w) laws exact; roll from the natural frequency, which moves with C44
    np.testing.assert_allclose(compat["Bv"], theirs["Bv"], rtol=1e-4, atol=0)
    assert not ours["Bv"].any()  # the dataset has no viscous damping: nothing is invented by default
    for field in ("A", "B", "MRB", "freqs", "headings"):
        assert _rel(compat[field], theirs[field]) < 1e-6, field


# ---------------------------------------------------------------------------------------------
# the exporter's choices (mss-export.md §4)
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
    """mss-export.md §3: K33 of tankerABC.mat."""
    A, B, C, D = mss.tf2ss([3.962e7, 0.0], [1.0, 0.5085, 0.1823])
    np.testing.assert_array_equal(A, [[-0.5085, -0.1823], [1.0, 0.0]])
    np.testing.assert_array_equal(B, [[1.0], [0.0]])
    np.testing.assert_array_equal(C, [[3.962e7, 0.0]])
    assert D.shape == (1, 1) and D[0, 0] == 0
    with pytest.raises(ValueError, match="strictly proper"):
        mss.tf2ss([1.0, 2.0], [1.0, 3.0])


def test_abc_tree_and_values_agree_with_mss(case):
    """Through the dataset route: MSS's models assembled into the stored MIMO model, exported
    back per coupling in tf2ss form. The canonical form is unique, so the matrices agree."""
    spec, ds, paths, _, ref = case
    ours = _tree(_load(paths["abc"], mat_dtype=True)["vesselABC"], "vesselABC")
    theirs = _tree(_load(sample(*spec.abc_reference), mat_dtype=True)["vesselABC"], "vesselABC")
    assert list(ours) == list(theirs)
    for key, value in theirs.items():
        assert ours[key][:2] == value[:2], key
    abc = _load(paths["abc"], mat_dtype=True)["vesselABC"][0, 0]
    for i in range(6):
        for k in range(6):
            if ref["Ar"][i, k].size == 0:
                continue
            for cell in ("Ar", "Br", "Cr"):
                np.testing.assert_allclose(abc[cell][i, k], ref[cell][i, k], rtol=1e-8,
                                           atol=1e-8 * np.abs(ref[cell][i, k]).max())
            assert abc["Dr"][i, k].shape == (1, 1) and abc["Dr"][i, k][0, 0] == 0
    assert _rel(abc["MRB"], ref["MRB"]) < 1e-6
    assert _rel(abc["MA"], ref["MA"]) < 1e-6  # MSS's MA = its A(:,:,end) = A(inf) computed by WAMIT
    assert _rel(abc["G"], ref["G"]) < 1e-4
    np.testing.assert_allclose(abc["Minv"] @ (abc["MRB"] + abc["MA"]), np.eye(6), atol=1e-12)
    np.testing.assert_allclose(abc["r_g"], ref["r_g"], atol=1e-12)


def test_abc_frequency_responses_equal_the_stored_model(case):
    """The exported SISO blocks reproduce K(i w) of the dataset's MIMO model on a dense grid."""
    _, ds, paths, _, ref = case
    abc = _load(paths["abc"], mat_dtype=True)["vesselABC"][0, 0]
    blocks = {(i, k): (abc["Ar"][i, k], abc["Br"][i, k], abc["Cr"][i, k])
              for i in range(6) for k in range(6) if abc["Ar"][i, k].size > 1}
    w = np.logspace(-2, 1, 200)
    K_export = frequency_response(*assemble_mimo(blocks, 6), w)
    K_ref = frequency_response(*assemble_mimo(_mss_blocks(ref), 6), w)
    assert np.abs(K_export - K_ref).max() <= 1e-9 * np.abs(K_ref).max()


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


@pytest.mark.skipif(OCTAVE is None, reason="GNU Octave is not installed (apt-get install -y octave); "
                                           "CI installs it")
def test_octave_loads_the_exported_files(case):
    _, ds, paths, _, _ = case
    nr = ds.sizes["omega"]
    script = f"""
    load('{paths["compat"]}'); load('{paths["abc"]}');
    v = vessel; a = vesselABC;
    printf('headings %d %d\\n', size(v.headings));
    printf('freqs %d %d %.17g %.17g\\n', size(v.freqs), v.freqs(1), v.freqs(end));
    printf('A %d %d %d\\n', size(v.A));
    printf('amp %d %d %d\\n', size(v.forceRAO.amp{{3}}));
    printf('drift %d %d\\n', size(v.driftfrc.amp));
    printf('classes %s %s %s\\n', class(v.main.T), class(v.A), class(v.main.name));
    printf('name %s\\n', v.main.name);
    printf('A33inf %.17g\\n', v.A(3,3,end));
    printf('KG %.17g\\n', v.main.CG(3));
    printf('F3 %.17g %.17g\\n', v.forceRAO.amp{{3}}(5,19,1), v.forceRAO.phase{{3}}(5,19,1));
    printf('cells %d %d\\n', size(a.Ar));
    printf('minv %.3g\\n', max(max(abs(a.Minv*(a.MRB+a.MA) - eye(6)))));
    K = a.Cr{{3,3}} * ((1i*0.5*eye(size(a.Ar{{3,3}})) - a.Ar{{3,3}}) \\ a.Br{{3,3}});
    printf('K33 %.17g %.17g\\n', real(K), imag(K));
    printf('empty %d %d\\n', size(a.Ar{{1,2}}));
    """
    result = subprocess.run([OCTAVE, "--no-gui", "--norc", "--quiet", "--eval", script], capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    got = {line.split()[0]: line.split()[1:] for line in result.stdout.splitlines() if line.strip()}
    assert got["headings"] == ["1", "36"]
    assert got["freqs"][:2] == ["1", str(nr + 2)] and float(got["freqs"][2]) == 0 and float(got["freqs"][3]) == 10
    assert got["A"] == ["6", "6", str(nr + 2)]
    assert got["amp"] == [str(nr), "36", "10"]
    assert got["drift"] == ["1", "3"]
    assert got["classes"] == ["double", "double", "char"]
    assert got["name"] == ["tanker"]
    assert float(got["A33inf"][0]) == ds.added_mass_infinite_frequency.values[0, 2, 2]
    assert np.isclose(float(got["KG"][0]), float(ds.draught) - float(ds.center_of_gravity.values[2]), rtol=1e-15)
    F = ds.excitation_force.values[0, 4, 18, 2]
    F_octave = float(got["F3"][0]) * np.exp(1j * float(got["F3"][1]))
    assert abs(F_octave - F) <= 1e-12 * abs(F)
    assert got["cells"] == ["6", "6"] and got["empty"] == ["0", "0"]
    assert float(got["minv"][0]) < 1e-12
    K33 = frequency_response(*assemble_mimo({(0, 0): tuple(_mss_blocks(case[4])[(2, 2)])}, 1), [0.5])[0, 0, 0]
    K_octave = float(got["K33"][0]) + 1j * float(got["K33"][1])
    assert abs(K_octave - K33) <= 1e-9 * abs(K33)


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


def test_cli_export(tmp_path, case):
    from click.testing import CliRunner

    import hydro2vessel as h2v
    from hydro2vessel.cli import main

    _, ds, paths, _, ref = case
    plain, fitted = tmp_path / "plain.nc", tmp_path / "fitted.nc"
    h2v.save(ds, plain)
    h2v.save(store_state_space(ds, [assemble_mimo(_mss_blocks(ref), 6)], method="mss-reference"), fitted)
    runner = CliRunner()
    out = tmp_path / "tanker.mat"
    result = runner.invoke(main, ["export", "mss", str(plain), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert _load(out, simplify_cells=True)["vessel"]["main"]["name"] == "tanker"
    result = runner.invoke(main, ["export", "mss", str(plain), "-o", str(out), "--abc", str(tmp_path / "a.mat")])
    assert result.exit_code == 2 and "hydro2vessel fit" in result.output
    assert not (tmp_path / "a.mat").exists()
    result = runner.invoke(main, ["export", "mss", str(fitted), "-o", str(out), "--abc", str(tmp_path / "a.mat"),
                                  "--mss-compat"])
    assert result.exit_code == 0, result.output
    abc = _load(tmp_path / "a.mat")["vesselABC"][0, 0]
    np.testing.assert_allclose(abc["Ar"][2, 2], ref["Ar"][2, 2], rtol=1e-9)


def test_export_is_atomic_and_leaves_nothing_on_failure(tmp_path, tanker):
    target = tmp_path / "vessel.mat"
    with pytest.raises(ConventionError):
        mss.export_mss(tanker.drop_vars("draught"), target)
    assert not os.listdir(tmp_path)
