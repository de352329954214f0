"""Library plumbing of issue 16: TOML writing, BLAS thread limits, durable atomic writes."""

from __future__ import annotations

import os
import re
import tomllib

import numpy as np
import pytest
import xarray as xr

from hydro2vessel import io as h2v_io
from hydro2vessel.simulation import scenario as scn
from hydro2vessel._blas import single_threaded_blas


def test_scenario_toml_quotes_keys_and_keeps_dotted_keys():
    """The keys that the hand-written writer got wrong (a space, a dot) come back from tomllib as
    the same keys; None (no TOML null) is left out."""
    data = {"criteria": {"roll std": 2, "a.b": 1.5, "plain": "x \"quoted\""},
            "waves": {"Hs": 2.0, "Tp": None, "omega_range": (0.2, 1.5)}}
    back = tomllib.loads(scn.dumps(data))
    assert back == {"criteria": {"roll std": 2, "a.b": 1.5, "plain": "x \"quoted\""},
                    "waves": {"Hs": 2.0, "omega_range": [0.2, 1.5]}}
    # negative control: the old writer's output for the same key is not TOML
    with pytest.raises(tomllib.TOMLDecodeError):
        tomllib.loads("[criteria]\nroll std = 2\n")


def test_blas_is_single_threaded_inside_the_block():
    """Measured with threadpoolctl's own introspection, for every BLAS it finds loaded."""
    threadpoolctl = pytest.importorskip("threadpoolctl")
    np.dot(np.ones((64, 64)), np.ones((64, 64)))  # make sure the BLAS is loaded
    before = [p["num_threads"] for p in threadpoolctl.threadpool_info() if p["user_api"] == "blas"]
    assert before, "no BLAS found by threadpoolctl"
    with single_threaded_blas():
        inside = [p["num_threads"] for p in threadpoolctl.threadpool_info() if p["user_api"] == "blas"]
    after = [p["num_threads"] for p in threadpoolctl.threadpool_info() if p["user_api"] == "blas"]
    assert inside == [1] * len(before)
    assert after == before


def test_atomic_write_syncs_file_before_and_folder_after_the_rename(tmp_path, monkeypatch):
    events = []
    real_fsync, real_replace = os.fsync, os.replace

    def fsync(fd):
        events.append(("fsync", os.path.isdir(f"/proc/self/fd/{fd}") if os.path.exists("/proc/self/fd") else None))
        return real_fsync(fd)

    def replace(src, dst):
        events.append(("replace", None))
        return real_replace(src, dst)

    monkeypatch.setattr(os, "fsync", fsync)
    monkeypatch.setattr(os, "replace", replace)
    target = tmp_path / "out.nc"
    h2v_io.save(xr.Dataset({"x": ("a", np.arange(3.0))}), target)
    kinds = [e[0] for e in events]
    assert kinds == ["fsync", "replace", "fsync"], events
    if events[0][1] is not None:  # on Linux: first the file, then its folder
        assert events[0][1] is False and events[2][1] is True
    assert h2v_io.load(target)["x"].values.tolist() == [0.0, 1.0, 2.0]


@pytest.mark.parametrize("vessel, message", [
    ({"Lpp": -246.0}, r"\[vessel\] Lpp must be positive"),
    ({"beam": float("nan")}, r"\[vessel\] beam must be a finite number"),
    ({"draught": True}, r"\[vessel\] draught must be a finite number"),
    ({"radii_of_gyration": [15.0, 0.0, 60.0]}, r"\[vessel\] radii_of_gyration must be positive"),
    ({"center_of_gravity": [0.0, 0.0]}, r"\[vessel\] center_of_gravity must be three finite numbers"),
])
def test_particulars_make_physical_sense_and_errors_name_key_and_file(tmp_path, vessel, message):
    import tomli_w

    from hydro2vessel.errors import Hydro2VesselError
    from hydro2vessel.particulars import load_particulars

    path = tmp_path / "ship.toml"
    path.write_text(tomli_w.dumps({"vessel": vessel}))
    with pytest.raises(Hydro2VesselError, match=re.escape(str(path)) + ": " + message):
        load_particulars(path)


def test_draught_must_be_less_than_the_water_depth_of_the_data():
    import hydro2vessel as h2v
    from hydro2vessel.errors import Hydro2VesselError

    from conftest import sample

    cylinder = sample("wecsim-cylinder", "wamit", "cyl.out")  # depth 3 m
    with pytest.raises(Hydro2VesselError, match=r"draught = 5.0 m is not less than the water depth of the data \(3 m\)"):
        h2v.read(cylinder, rho=1000.0, particulars={"vessel": {"draught": 5.0}})
    h2v.read(cylinder, rho=1000.0, particulars={"vessel": {"draught": 0.63}})  # negative control


def test_command_line_particulars_are_checked_too():
    from click.testing import CliRunner

    from hydro2vessel.cli import main

    from conftest import sample

    result = CliRunner().invoke(main, ["convert", str(sample("mss-tanker-wamit", "tanker.out")), "-o", "x.nc",
                                       "--lpp", "-246"])
    assert result.exit_code == 2 and "command line (--lpp): [vessel] Lpp must be positive" in result.output


@pytest.mark.parametrize("section, key, value", [("waves", "Hs", -1.0), ("waves", "gamma", 0.5),
                                                 ("current", "speed", -2.0), ("waves", "n_frequencies", 0),
                                                 ("wind", "rho_air", 0.0)])
def test_scenario_values_make_physical_sense(section, key, value):
    from hydro2vessel.errors import Hydro2VesselError

    with pytest.raises(Hydro2VesselError, match=rf"run.toml: \[{section}\] {key} = .* must be finite and"):
        scn.validate({section: {key: value}}, "run.toml")
