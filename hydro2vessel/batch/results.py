"""The results dataset of a batch: statistics over the grid dimensions, method and DOF."""

from __future__ import annotations

import json

import numpy as np
import xarray as xr

from .statistics import LONG_NAMES, MOTION_UNITS, NAMES, UNITS, VARIABLES


def _coordinate(dim):
    values = dim.values
    if all(isinstance(v, bool) for v in values):
        data = np.asarray(values, dtype=np.int8)
    elif all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        data = np.asarray(values, dtype=np.int64)
    elif all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        data = np.asarray(values, dtype=float)
    else:
        data = np.asarray([str(v) for v in values], dtype=object)
    attrs = {"long_name": f"scenario key {dim.path}", "scenario_key": dim.path}
    if dim.units:
        attrs["units"] = dim.units
    return (dim.name, data, attrs)


def assemble(grid, specs, outcomes: dict, methods, dofs) -> xr.Dataset:
    """Statistics (grid..., method, dof) and per-case seed, status and notes (grid...)."""
    shape = grid.shape
    n_dof = len(dofs)
    stats = {name: np.full(shape + (len(methods), n_dof), np.nan) for name in NAMES}
    seed = np.zeros(shape, dtype=np.int64)
    skip = np.full(shape, np.nan)
    window = np.full(shape, np.nan)
    status = np.empty(shape, dtype=object)
    notes = np.empty(shape, dtype=object)
    for spec in specs:
        where = np.unravel_index(spec.index, shape) if shape else ()
        seed[where] = spec.seed
        outcome = outcomes.get(spec.index)
        if outcome is None or not outcome.ok:
            status[where] = "failed"
            notes[where] = json.dumps([outcome.error if outcome is not None else "not run"])
            continue
        value = outcome.value
        status[where] = "ok"
        notes[where] = json.dumps(value["notes"])
        skip[where], window[where] = value["skip"], value["window"]
        for m, method in enumerate(methods):
            for name in NAMES:
                stats[name][where + (m,)] = value["statistics"][method][name]
    gdims = tuple(grid.names)
    coords = {d.name: _coordinate(d) for d in grid.dims}
    coords["method"] = ("method", np.asarray(methods, dtype=object),
                        {"long_name": "time: time-domain simulation; spectral: RAOs and the wave spectrum"})
    coords["dof"] = ("dof", np.asarray([str(d) for d in dofs], dtype=object))
    data = {}
    for name in NAMES:
        data[VARIABLES[name]] = (gdims + ("method", "dof"), stats[name],
                      {"long_name": LONG_NAMES[name], "units": UNITS.get(name, MOTION_UNITS)})
    data["case_seed"] = (gdims, seed, {"long_name": "seed of the case's wave realisation (hydro2vessel.batch.seeding)"})
    data["statistics_skip"] = (gdims, skip, {"long_name": "start of the statistics window (ramp and transients "
                                                          "discarded)", "units": "s"})
    data["statistics_window"] = (gdims, window, {"long_name": "length of the analysed record (also the exposure of "
                                                              "the most probable maximum)", "units": "s"})
    data["case_status"] = (gdims, status, {"long_name": "ok, or failed (the reason is in case_notes)"})
    data["case_notes"] = (gdims, notes, {"long_name": "JSON list of the case's notes and warnings, or its error"})
    return xr.Dataset(data, coords=coords)
