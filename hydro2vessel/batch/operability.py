"""The operability table of a batch: per grid point and criterion pass/fail, overall, and the
weighted operability of a scatter diagram.

* ``criterion_pass`` (grid..., method, criterion), int8: 1 the limit holds, 0 it is exceeded,
  -1 it cannot be evaluated (the case failed, or the statistic is NaN: e.g. ``max`` in the
  spectral method, the mean of a DOF without restoring);
* ``operable`` (grid..., method), int8: 0 if any criterion fails, else -1 if any cannot be
  evaluated, else 1;
* ``operability`` (the unweighted grid dims..., method), %: sum w [operable = 1] / sum w over the
  weighted dims (the grid's ``[weights]``), e.g. per heading over an Hs x Tp scatter diagram;
  NaN where a point of positive weight cannot be evaluated.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

FLAGS = {"flag_values": np.array([-1, 0, 1], dtype=np.int8),
         "flag_meanings": "not_evaluated exceeded within_limit"}


def criteria_table(results: xr.Dataset, criteria) -> xr.Dataset:
    """Add ``criterion_limit``, ``criterion_pass`` and ``operable`` to a results dataset."""
    if not criteria:
        return results
    names = [c.name for c in criteria]
    values = []
    for c in criteria:
        value = results[c.statistic].sel(dof=c.dof, drop=True)
        values.append(np.abs(value) if c.statistic == "eta_mean" else value)
    value = xr.concat(values, dim=xr.DataArray(names, dims="criterion", name="criterion"))
    limit = xr.DataArray([c.limit for c in criteria], dims="criterion", coords={"criterion": names})
    passed = xr.where(value.isnull(), -1, (value <= limit).astype(np.int8)).astype(np.int8)
    passed.attrs = {"long_name": "criterion holds (1), is exceeded (0) or cannot be evaluated (-1)", **FLAGS}
    any_fail = (passed == 0).any("criterion")
    any_unknown = (passed == -1).any("criterion")
    operable = xr.where(any_fail, 0, xr.where(any_unknown, -1, 1)).astype(np.int8)
    operable.attrs = {"long_name": "every criterion holds (1), one is exceeded (0), or one cannot be "
                                   "evaluated and none is exceeded (-1)", **FLAGS}
    out = results.assign(criterion_pass=passed.transpose(*results["eta_std"].dims[:-1], "criterion"),
                         operable=operable)
    out["criterion_limit"] = limit.assign_attrs(long_name="limit of the criterion (|mean|, std, max or mpm <= limit)",
                                                units="m (translations), rad (rotations)")
    out["criterion_description"] = xr.DataArray(np.array([c.describe() for c in criteria], dtype=object),
                                                dims="criterion", attrs={"long_name": "criterion as given"})
    return out


def operability(results: xr.Dataset, weight_dims, weights) -> xr.Dataset:
    """Add ``weight`` and ``operability`` (%) over the weighted dims (see the module docstring)."""
    if "operable" not in results or not weight_dims:
        return results
    w = xr.DataArray(weights, dims=list(weight_dims),
                     coords={d: results[d] for d in weight_dims})
    op = results["operable"]
    good = (op == 1).astype(float)
    unknown = ((op == -1) & (w > 0)).any(list(weight_dims))
    percent = 100.0 * (w * good).sum(list(weight_dims)) / w.sum()
    percent = percent.where(~unknown)
    percent.attrs = {"long_name": "operability: share of the weighted sea states where every criterion holds",
                     "units": "%", "weighted_dims": " ".join(weight_dims)}
    w.attrs = {"long_name": "normalised occurrence of the weighted grid points (product of the [weights] tables)",
               "units": "1"}
    return results.assign(weight=w, operability=percent)
