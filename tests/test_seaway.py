"""The ShipX SEAWAY export (.swy) of the supply vessel against VERES's own files of the same run
(formats/seaway.md: the motions are VERES-convention RAOs with a systematically different pitch and
roll; R1 + R2 is the .re2 surge added resistance)."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

import hydro2vessel as h2v
from hydro2vessel import physics
from hydro2vessel.formats.veres import reader as veres
from hydro2vessel.formats.veres import seaway

from conftest import sample
from fuzzing import check_outcome, mutants

SUPPLY = sample("mss-supply-shipx")


@pytest.fixture(scope="module")
def swy():
    with pytest.warns(seaway.SeawayWarning, match="pitch and roll deviate"):
        return seaway.read(SUPPLY / "input.swy")


@pytest.fixture(scope="module")
def ves():
    return veres.read(SUPPLY)


def test_detected_and_converted(swy):
    assert h2v.formats.detect_format(SUPPLY / "input.swy") == "seaway"
    assert h2v.formats.detect_format(SUPPLY) == "veres"             # the exact files win in a folder
    assert swy.attrs["source_code"].startswith("ShipX (SEAWAY")
    assert swy.motion_rao.shape == (1, 36, 19, 6)
    assert np.allclose(swy.reference_point.values, [-5.3859196, 0, 0])   # (LCG, waterline) assumed
    assert swy.center_of_gravity.values == pytest.approx([-5.3859196, 0, -1.3], abs=1e-6)  # VCG = T + ZG
    assert swy.attrs["swy_block_coefficient"] == pytest.approx(0.65073055)
    assert swy.radii_of_gyration.values.tolist() == [6.72, 20.7, 20.7]     # from input.hyd
    assert not [f for f in h2v.validate(swy) if f.level == "error"]


def test_motions_agree_with_re1(swy, ves):
    """seaway.md §2, relative to each DOF's largest value: surge, sway, yaw within 0.5 %; heave
    within 0.55 % (measured 0.54 %, which seaway.md rounds to 0.5 %); roll, pitch within 4 %."""
    limits = {"Surge": 0.005, "Sway": 0.005, "Heave": 0.0055, "Yaw": 0.005, "Roll": 0.04, "Pitch": 0.04}
    for dof, limit in limits.items():
        a = swy.motion_rao.sel(radiating_dof=dof).values
        b = ves.motion_rao.sel(radiating_dof=dof).values
        worst = np.abs(a - b).max() / np.abs(b).max()
        assert worst < limit, (dof, worst)
    # pitch: systematic, ~1.5 % typical (head-sea long-wave pitch 1.3 % larger)
    pitch = np.abs(swy.motion_rao.sel(radiating_dof="Pitch").values) / np.abs(ves.motion_rao.sel(radiating_dof="Pitch").values)
    head = int(np.argmin(np.abs(swy.wave_direction.values - np.pi)))
    assert pitch[0, 0, head] == pytest.approx(1.013, abs=0.002)


def test_pitch_row_of_the_export_uses_the_lever_arm_zg(swy, ves):
    """The exact relation of seaway.md §2 in canonical axes at the reference point: rows surge, sway,
    heave, yaw of Z X_swy equal F; the pitch row equals F5 + z_G F1 (z_G = -1.3 m, the CG above the
    reference point): the export writes the pitch equation about G."""
    Z = physics.impedance(ves).isel(forward_speed=0).values                # (omega, heading, i, j)
    X = swy.motion_rao.isel(forward_speed=0).values
    F = ves.excitation_force.isel(forward_speed=0).values
    ZX = np.einsum("wbij,wbj->wbi", Z, X)
    z_g = float(ves.center_of_gravity.values[2] - ves.reference_point.values[2])
    assert z_g == pytest.approx(-1.3, abs=1e-6)
    for i in (0, 1, 2, 5):
        assert np.abs(ZX[..., i] - F[..., i]).max() < 2e-6 * np.abs(F[..., i]).max()
    pitch = F[..., 4] + z_g * F[..., 0]
    assert np.abs(ZX[..., 4] - pitch).max() < 2e-6 * np.abs(F[..., 4]).max()
    assert np.abs(ZX[..., 4] - F[..., 4]).max() > 1e-2 * np.abs(F[..., 4]).max()   # without it: no closure


def test_added_resistance_agrees_with_re2(swy, ves):
    """seaway.md §3: R1 + R2 = the .re2 surge F1' (same scaling) to 1.6 % of max |F1'|, median 1e-4;
    exact in beam seas, where R1 = 0."""
    ours = swy.mean_drift_force.sel(influenced_dof="Surge").values
    theirs = ves.mean_drift_force.sel(influenced_dof="Surge").values
    scale = np.abs(theirs).max()
    assert np.abs(ours - theirs).max() < 0.016 * scale
    assert np.median(np.abs(ours - theirs)) < 2e-4 * scale
    beam = int(np.argmin(np.abs(swy.wave_direction.values - np.pi / 2)))
    r1 = swy.mean_drift_force_seaway_r1.sel(influenced_dof="Surge").values[:, :, beam]
    assert np.abs(r1).max() < 1e-7 * scale      # raw |R1| <= 1.9e-7 against max |F1'| = 8.6
    assert np.allclose(ours[:, :, beam], theirs[:, :, beam], rtol=2e-5, atol=1e-6 * scale)
    total = swy.mean_drift_force_seaway_r1 + swy.mean_drift_force_seaway_r2
    assert np.allclose(total.sel(influenced_dof="Surge").values, ours)
    assert np.isnan(swy.mean_drift_force.sel(influenced_dof=["Sway", "Heave", "Roll", "Pitch", "Yaw"]).values).all()


def test_options_and_mirroring(swy):
    with pytest.warns(seaway.SeawayWarning):
        moved = seaway.read([SUPPLY / "input.swy"], motion_reference=(0.0, 6.0))   # alone: no .hyd
    assert np.allclose(moved.reference_point.values, [0, 0, 0])
    assert np.isnan(moved.radii_of_gyration.values).all()
    with pytest.warns(seaway.SeawayWarning):
        full = h2v.read(SUPPLY / "input.swy")          # at CO, mirrored
    assert full.sizes["wave_direction"] == 36
    assert "mirror_headings" in full.attrs["completion_steps"]


def test_fuzzing(tmp_path):
    target = tmp_path / "input.swy"
    shutil.copy(SUPPLY / "input.hyd", tmp_path / "input.hyd")
    text = (SUPPLY / "input.swy").read_text()
    outcomes = {"dataset": 0, "error": 0}
    with pytest.warns(seaway.SeawayWarning):
        for n, (description, mutated) in enumerate(mutants(text, seed=11, count=220)):
            target.write_text(mutated)
            outcome = check_outcome(lambda: seaway.read([target, tmp_path / "input.hyd"]),
                                    f"swy mutant {n}: {description}", target.name)
            outcomes[outcome] += 1
    assert outcomes["error"] > 20 and sum(outcomes.values()) == 220
