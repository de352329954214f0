"""Nothing recognised is dropped without a word (issue 16): a VERES file without its title line,
a truncated WAMIT .out, HAMS control files with text after their End line, and the MSS k46."""

from __future__ import annotations

import shutil
import warnings

import numpy as np
import pytest
import scipy.io
from click.testing import CliRunner

import hydro2vessel as h2v
from hydro2vessel.cli import main
from hydro2vessel.errors import ParseError
from hydro2vessel.formats.wamit import hams
from hydro2vessel.formats._text import TextBuffer
from hydro2vessel.formats.wamit.reader import WamitWarning

from conftest import sample
from test_crosscode import make_hams_case


@pytest.fixture
def supply_run(tmp_path):
    run = tmp_path / "run"
    shutil.copytree(sample("mss-supply-shipx"), run, ignore=shutil.ignore_patterns("mss-reference"))
    return run


@pytest.mark.parametrize("name", ["input.re1", "input.re7", "input.re8", "input.re2"])
def test_veres_file_without_its_title_line_is_an_error_at_line_1(supply_run, name):
    text = (supply_run / name).read_text(encoding="latin-1").splitlines(keepends=True)
    (supply_run / name).write_text("".join(text[1:]), encoding="latin-1")
    for entry in (supply_run, supply_run / ("input.re7" if name != "input.re7" else "input.re1"), supply_run / name):
        with pytest.raises(ParseError, match=rf"{name}:1: expected the title line"):
            h2v.read(entry)
    result = CliRunner().invoke(main, ["convert", str(supply_run), "-o", str(supply_run / "x.nc")])
    assert result.exit_code == 2 and f"{name}:1: expected the title line" in result.output
    # the way to leave it out on purpose: name the other files
    others = [str(p) for p in sorted(supply_run.glob("input.re*")) if p.name != name]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert "omega" in h2v.read(others).dims


def test_veres_run_with_every_title_is_read_without_that_error(supply_run):
    """Negative control: the intact run is read (with its motion RAOs)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = h2v.read(supply_run)
    assert "motion_rao" in ds


@pytest.mark.parametrize("keep, expected", [
    (100, r"tanker\.out:100: the file ends before WAMIT's force output .* before its BODY PARAMETERS"),
    (113, r"tanker\.out:113: .* inside its BODY PARAMETERS \(body 1: no .*centre of gravity\)"),
])
def test_truncated_wamit_out_is_a_warning_naming_file_and_line(tmp_path, keep, expected):
    case = tmp_path / "case"
    shutil.copytree(sample("mss-tanker-wamit"), case, ignore=shutil.ignore_patterns("mss-reference"))
    lines = (case / "tanker.out").read_bytes().split(b"\n")
    (case / "tanker.out").write_bytes(b"\n".join(lines[:keep]) + b"\n")
    with pytest.warns(WamitWarning, match=expected):
        h2v.read(case / "tanker.out")
    result = CliRunner().invoke(main, ["convert", str(case / "tanker.out"), "-o", str(case / "t.nc")])
    assert result.exit_code == 0 and "warning: " in result.output and f"tanker.out:{keep}:" in result.output


def test_complete_wamit_out_gives_no_truncation_warning():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        h2v.read(sample("mss-tanker-wamit", "tanker.out"))
    assert not [w for w in caught if "force output" in str(w.message)]


# A control file in the layout of HAMS's certification cases (CertTest/*/Input/ControlFile.in):
# keys, '#' section marks, the End line, then HAMS's explanation of the frequency types.
CERTTEST_CONTROL = """   --------------HAMS Control file---------------

   Waterdepth  3.0D0

   #Start Definition of Wave Frequencies
    0_inf_frequency_limits      1
    Input_frequency_type        4
    Output_frequency_type       4
    Number_of_frequencies      -3
    Minimum_frequency_Wmin      1.0D0
    Frequency_step              1.0D0
   #End Definition of Wave Frequencies

   #Start Definition of Wave Headings
    Number_of_headings         1
    0.0D0
   #End Definition of Wave Headings

    Reference_body_center   0.000 0.000 0.000
    Reference_body_length   1.D0
    Wave_diffrac_solution    2
    If_remove_irr_freq       0
    Number of threads        1

   #Start Definition of Pressure and/or Elevation (PE)
    Number_of_field_points     0                           # number of field points where to calculate PE
   #End Definition of Pressure and/or Elevation

   ----------End HAMS Control file---------------

   Input_frequency_type options:
   1--deepwater wave number; 2--finite-depth wave number; 3--wave frequency; 4--wave period; 5--wave length
   Output_frequency_type options: same as Input_frequency_type options
   Waterdepth notes: negative for deep water
"""


def test_hams_certtest_control_file_with_trailing_text_converts(tmp_path):
    keys = hams.parse_control(TextBuffer(CERTTEST_CONTROL, "ControlFile.in"))
    assert keys == {"water_depth": 3.0, "output_frequency_type": 4.0, "length_scale": 1.0}
    folder = make_hams_case(tmp_path, control=None)
    (folder.parent.parent / "Input").mkdir()
    (folder.parent.parent / "Input" / "ControlFile.in").write_text(CERTTEST_CONTROL)
    ds = h2v.read(folder / "cyl.1", rho=1000.0, g=9.81)
    assert float(ds["water_depth"]) == 3.0
    # negative control: the same keys as free text before the End line are still read as keys
    bad = CERTTEST_CONTROL.replace("   ----------End HAMS Control file---------------\n", "")
    with pytest.raises(ParseError, match="ControlFile.in:3[0-9]: expected a number after Output_frequency_type"):
        hams.parse_control(TextBuffer(bad, "ControlFile.in"))


def _cylinder_with_product_of_inertia(tmp_path, r13: float):
    """The WAMIT cylinder with a roll-yaw product radius R13 in its .frc (alternative 1); without
    its .mmx, so that the mass matrix comes from the .frc as in MSS."""
    case = tmp_path / "cyl"
    shutil.copytree(sample("wecsim-cylinder", "wamit"), case)
    (case / "cyl.mmx").unlink()
    lines = (case / "cyl.frc").read_text().splitlines()
    lines[3] = f" 0.200000      .0000000      {r13:.6f}"   # XPRDCT row 1: R11 R12 R13
    lines[5] = f" {r13:.6f}      .0000000      0.200000        XPRDCT"
    (case / "cyl.frc").write_text("\n".join(lines) + "\n")
    particulars = {"vessel": {"Lpp": 0.7, "beam": 0.7, "draught": 0.63}}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return h2v.read(case / "cyl.out", rho=1000.0, particulars=particulars)


def test_mss_export_writes_k46_for_a_frc_alternative_1(tmp_path):
    """wamit2vessel writes vessel.main.k46 (the .frc's XPRDCT(1,3)) for alternative 1: the export
    gives the same radius, in MSS's axes (y, z flipped: M46 changes sign) about CO, and the
    WAMIT-axes number with --mss-compat; the tanker (alternative 2) has none, as MSS's tanker.mat."""
    from hydro2vessel.formats.mss import writer as mss

    ds = _cylinder_with_product_of_inertia(tmp_path, 0.15)
    assert ds.attrs["wamit_frc_alternative"] == 1
    # the cylinder has one heading, too few for a whole vessel file: its main struct is checked
    MRB = ds["inertia_matrix"].values
    main_ = mss._main(ds, "cyl", MRB, "wamit", False, [])
    compat = mss._main(ds, "cyl", MRB, "wamit", True, [])
    assert main_["k46"] == pytest.approx(-0.15, rel=1e-5)
    assert compat["k46"] == pytest.approx(0.15, rel=1e-5)
    assert list(main_).index("k46") == list(main_).index("k66") + 1   # wamit2vessel's field order
    export_mss = mss.export_mss
    tanker = h2v.read(sample("mss-tanker-wamit", "tanker.out"), particulars=sample("mss-tanker-wamit", "particulars.toml"))
    export_mss(tanker, tmp_path / "t.mat")
    assert "k46" not in scipy.io.loadmat(tmp_path / "t.mat", simplify_cells=True)["vessel"]["main"]
    assert "k46" not in scipy.io.loadmat(sample("mss-tanker-wamit", "mss-reference", "tanker.mat"),
                                         simplify_cells=True)["vessel"]["main"]
    assert np.isfinite(main_["k55"])
