"""netCDF storage: identical round trip, capytaine's complex layout, atomic writes (issue 2, item 5)."""

from __future__ import annotations

import os

import numpy as np
import pytest
import xarray as xr

import hydro2vessel as h2v
from hydro2vessel.errors import Hydro2VesselError


def test_save_load_round_trip_is_identical(tanker, tmp_path):
    path = tmp_path / "tanker.nc"
    h2v.save(tanker, path)
    back = h2v.load(path)
    xr.testing.assert_identical(back, tanker)
    assert np.iscomplexobj(back.excitation_force.values)


def test_complex_values_use_capytaines_layout(tanker, tmp_path):
    path = tmp_path / "tanker.nc"
    h2v.save(tanker, path)
    with xr.open_dataset(path) as raw:
        var = raw["excitation_force"]
        assert var.dims[0] == "complex" and list(raw["complex"].values) == ["re", "im"]
        np.testing.assert_array_equal(var.sel(complex="re").values, tanker.excitation_force.real.values)
        np.testing.assert_array_equal(var.sel(complex="im").values, tanker.excitation_force.imag.values)


def test_save_writes_what_xarrays_to_netcdf_writes(tanker, tmp_path):
    """save() writes through xarray's netCDF4 store (no dask scheduler lookup): the file reads back
    identical, attributes, encodings of strings and complex layout included, to the file xarray's
    own to_netcdf writes of the same encoded dataset."""
    from hydro2vessel.io import _string_encoding, encode_complex

    h2v.save(tanker, tmp_path / "ours.nc")
    encoded = encode_complex(tanker)
    encoded.to_netcdf(tmp_path / "xarray.nc", engine="netcdf4", format="NETCDF4", encoding=_string_encoding(encoded))
    with xr.open_dataset(tmp_path / "ours.nc") as ours, xr.open_dataset(tmp_path / "xarray.nc") as theirs:
        xr.testing.assert_identical(ours.load(), theirs.load())
        assert {k: v.dtype for k, v in ours.variables.items()} == {k: v.dtype for k, v in theirs.variables.items()}
    xr.testing.assert_identical(h2v.load(tmp_path / "ours.nc"), tanker)


def test_failed_save_leaves_no_file(tanker, tmp_path, monkeypatch):
    path = tmp_path / "out.nc"

    def explode(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(xr.Dataset, "dump_to_store", explode)  # the file is open, half written
    with pytest.raises(RuntimeError):
        h2v.save(tanker, path)
    assert not path.exists()
    assert os.listdir(tmp_path) == []


def test_failed_save_keeps_the_previous_file(tanker, tmp_path, monkeypatch):
    path = tmp_path / "out.nc"
    h2v.save(tanker, path)
    before = path.read_bytes()
    monkeypatch.setattr(xr.Dataset, "dump_to_store", lambda *a, **k: (_ for _ in ()).throw(KeyboardInterrupt()))
    with pytest.raises(KeyboardInterrupt):
        h2v.save(tanker, path)
    assert path.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["out.nc"]


def test_attributes_that_cannot_round_trip_are_refused(tanker, tmp_path):
    bad = tanker.copy()
    bad.attrs["flag"] = True
    with pytest.raises(TypeError, match="set_attrs"):
        h2v.save(bad, tmp_path / "bad.nc")
    assert not (tmp_path / "bad.nc").exists()


def test_load_reports_missing_and_unreadable_files(tmp_path):
    with pytest.raises(Hydro2VesselError, match="no such file"):
        h2v.load(tmp_path / "none.nc")
    junk = tmp_path / "junk.nc"
    junk.write_text("not netcdf")
    with pytest.raises(Hydro2VesselError, match="not a readable netCDF"):
        h2v.load(junk)


def test_outputs_get_ordinary_permissions(tanker, tmp_path):
    """mkstemp creates 0600 files; outputs must follow the umask like any other written file."""
    path = tmp_path / "perm.nc"
    h2v.save(tanker, path)
    umask = os.umask(0)
    os.umask(umask)
    assert (path.stat().st_mode & 0o777) == (0o666 & ~umask)
