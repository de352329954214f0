"""The OrcaFlex vessel-type export: it parses as YAML, declares its conventions, and holds, by
hand from the canonical dataset, a head-seas heave RAO, a beam-seas roll RAO, a surge drift, a
load RAO and the added mass (OrcaFlex's axes x forward, y port, z up; phase lags in degrees;
direction 180 = head seas, towards port positive; kN, te)."""

from __future__ import annotations

import numpy as np
import pytest

from hydro2vessel.formats.orcaflex import writer

from conftest import fixture_dataset

yaml = pytest.importorskip("yaml", reason="PyYAML (the test extra) is not installed")
FREQ = "RAOPeriodOrFrequency"


@pytest.fixture(scope="module")
def tanker():
    return fixture_dataset("mss-tanker-wamit")


@pytest.fixture(scope="module")
def draught(tanker, tmp_path_factory):
    path = tmp_path_factory.mktemp("orcaflex") / "tanker.yml"
    writer.write(tanker, path)
    doc = yaml.safe_load(path.read_text())
    vessel_type = doc["VesselTypes"][0]
    assert vessel_type["RAOPhaseConvention"] == "lags" and vessel_type["RAOResponseUnits"] == "degrees"
    assert vessel_type["HeavePositive"] == "up" and vessel_type["SwayPositive"] == "port"
    assert vessel_type["WavesReferredToBy"] == "frequency (rad/s)"
    return vessel_type["Draughts"][0]


def table(block, direction):
    entry = next(e for e in block["RAOs"] if np.isclose(e["RAODirection"], direction))
    key = next(k for k in entry if k.startswith(FREQ))
    return [k.strip() for k in key.split(",")], np.array(entry[key], float)


def canonical(ds, var, beta, f, dof):
    return complex(ds[var].isel(forward_speed=0, omega=f).sel(wave_direction=beta, method="nearest")
                   .sel({ds[var].dims[-1]: dof}).values)


@pytest.mark.parametrize("f", [12, 26, 34])
def test_head_sea_heave_and_beam_sea_roll(draught, tanker, f):
    # head seas: canonical beta = pi -> OrcaFlex 180; heave up = -(canonical heave, z down)
    names, rows = table(draught["DisplacementRAOs"], 180.0)
    xi = -canonical(tanker, "motion_rao", np.pi, f, "Heave")
    assert np.isclose(rows[f, 0], tanker.omega.values[f])
    amp, lag = rows[f, names.index("RAOHeaveAmp")], rows[f, names.index("RAOHeavePhase")]
    assert np.isclose(amp, abs(xi), rtol=1e-8)
    assert np.isclose(np.cos(np.radians(lag)), np.cos(-np.angle(xi)), atol=1e-6)      # lag = -lead
    assert np.isclose(np.sin(np.radians(lag)), np.sin(-np.angle(xi)), atol=1e-6)
    # beam seas from port: canonical beta = pi/2 (travelling to starboard) -> OrcaFlex 270;
    # roll keeps its sign (about x forward in both); deg per m
    names, rows = table(draught["DisplacementRAOs"], 270.0)
    phi = canonical(tanker, "motion_rao", np.pi / 2, f, "Roll")
    assert np.isclose(rows[f, names.index("RAORollAmp")], np.degrees(abs(phi)), rtol=1e-8)
    lag = np.radians(rows[f, names.index("RAORollPhase")])
    assert abs(np.exp(1j * lag) - np.exp(-1j * np.angle(phi))) < 1e-6
    # negative control: the lead (canonical) phase is not what the file holds
    assert abs(np.exp(1j * lag) - np.exp(1j * np.angle(phi))) > 1e-3


def test_surge_drift_load_rao_and_added_mass(draught, tanker):
    f = 30
    names, rows = table(draught["WaveDrift"], 180.0)
    D = tanker.mean_drift_force.isel(forward_speed=0, omega=f).sel(wave_direction=np.pi, method="nearest")
    assert np.isclose(rows[f, names.index("RAOSurgeAmp")], float(D.sel(influenced_dof="Surge")) / 1000, rtol=1e-8)
    # load RAO, head seas, pitch moment: kN m/m, sign of pitch flipped (y to port)
    names, rows = table(draught["LoadRAOs"], 180.0)
    M5 = -canonical(tanker, "excitation_force", np.pi, f, "Pitch") / 1000
    assert np.isclose(rows[f, names.index("RAOPitchAmp")], abs(M5), rtol=1e-8)
    assert abs(np.exp(1j * np.radians(rows[f, names.index("RAOPitchPhase")])) - np.exp(-1j * np.angle(M5))) < 1e-6
    # added mass in te: heave-pitch coupling keeps its sign (both flipped), surge-pitch flips
    amd = next(e for e in draught["FrequencyDependentAddedMassAndDamping"]
               if e["AMDPeriodOrFrequency"] != "Infinity" and np.isclose(e["AMDPeriodOrFrequency"], tanker.omega.values[f]))
    A = np.array(amd[next(k for k in amd if k.startswith("AddedMassMatrixX"))], float)
    A_can = tanker.added_mass.isel(forward_speed=0, omega=f).values / 1000
    assert np.isclose(A[2, 4], A_can[2, 4], rtol=1e-8) and np.isclose(A[0, 4], -A_can[0, 4], rtol=1e-8)
    assert draught["Mass"] == pytest.approx(float(tanker.mass) / 1000)
