"""The fitted dataset of the default identification (``method="vf"``).

Per forward speed (dims ``forward_speed, influenced_dof, radiating_dof``), the interface the
simulator reads (F_rad = -A_inf nu' - B_inf nu - E eta - mu, mu from A_r, B_r, C_r):

* ``added_mass_infinite_frequency``: A_inf(U) the model uses; the source's values are kept in
  ``added_mass_infinite_frequency_of_source`` when they are replaced, and
  ``radiation_model_ainf_estimated`` (int8) says per entry and speed which were estimated;
* ``radiation_damping_infinite_frequency``: B_inf(U), exactly 0 at U = 0;
* ``radiation_restoring``: E_U, exactly 0 at U = 0;
* ``radiation_model_A/B/C/states``: the strictly proper K~_U (:mod:`.statespace`).

Per (forward_speed, coupling): the transfer-function view of K~_U entry by entry (``status``,
``order``, ``numerator``, ``denominator`` in ascending powers of s, physical units, as the FDI
route stores them, so that exporters read either the same way), ``poles``, R^2 of A and B (report
only), the A_inf used; per (forward_speed, case, radiating_dof) the response error of the
acceptance (``radiation_model_response_error``), and per speed ``radiation_model_converged``.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from .. import dataset as dsm
from ..dataset import INFLUENCED, RADIATING, SPEED
from . import prepare, report, vectorfit
from .statespace import store_state_space

COUPLING = "coupling"
POWER = "model_power"
ROOT = "model_root"
CASE_DIMS = ("wave_direction", "unit_force_dof")


def coupling_transfer_function(poles, x, zero_at_origin: bool, rtol: float = 1e-13):
    """(numerator, denominator) of sum_p r_p / (s - a_p), ascending powers, real; poles whose
    residue is below ``rtol`` of the largest are left out. The numerator's constant term is
    exactly 0 when K(0) = 0 holds by construction. The report and the dataset both ask for each
    entry: the result is computed once (:data:`_TRANSFER_CACHE`)."""
    poles, x = np.asarray(poles, complex), np.asarray(x, float)
    key = (poles.tobytes(), x.tobytes(), bool(zero_at_origin), float(rtol))
    if key not in _TRANSFER_CACHE:
        if len(_TRANSFER_CACHE) >= _TRANSFER_CACHE_SIZE:
            _TRANSFER_CACHE.pop(next(iter(_TRANSFER_CACHE)))
        _TRANSFER_CACHE[key] = _transfer_function(poles, x, zero_at_origin, rtol)
    num, den, a = _TRANSFER_CACHE[key]
    return num.copy(), den.copy(), a.copy()


_TRANSFER_CACHE: dict = {}
_TRANSFER_CACHE_SIZE = 512


def _transfer_function(poles, x, zero_at_origin: bool, rtol: float):
    r = vectorfit.residues(poles, x)
    if not np.any(r):
        return np.zeros(1), np.ones(1), np.zeros(0, complex)
    keep = np.abs(r) > rtol * np.abs(r).max()
    # keep conjugate pairs together
    p = 0
    while p < poles.size:
        if poles[p].imag != 0:
            keep[p] = keep[p + 1] = keep[p] or keep[p + 1]
            p += 2
        else:
            p += 1
    a, r = poles[keep], r[keep]
    den = _from_roots(a).real
    num = np.zeros(a.size, complex)
    for q in range(a.size):
        num += r[q] * _from_roots(np.delete(a, q))
    num = num.real
    if zero_at_origin:
        num[0] = 0.0
    return num, den, a


def _from_roots(roots) -> np.ndarray:
    """prod (s - a) in ascending powers (complex), one convolution per root."""
    out = np.ones(1, complex)
    for a in roots:
        out = np.convolve(out, np.array([-a, 1.0]))
    return out


def store(ds: xr.Dataset, fits: list, rep: dict, settings) -> xr.Dataset:
    """The dataset with the models of every speed (``fits``: engine.SpeedFit per speed)."""
    out = ds.drop_vars([v for v in ds.data_vars if str(v).startswith("radiation_model")] +
                       [c for c in (COUPLING, POWER, ROOT, "coupling_influenced_dof", "coupling_radiating_dof")
                        if c in ds.coords] + [c for c in CASE_DIMS if c in ds.coords and c not in ds.dims],
                       errors="ignore")
    out = store_state_space(out, [f.model for f in fits], "vf-common-poles")
    dofs = [str(d) for d in ds[INFLUENCED].values]
    n_s = len(fits)
    mdims = (SPEED, INFLUENCED, RADIATING)
    # A_inf, B_inf, E
    source = None
    if "added_mass_infinite_frequency" in ds:
        source = ds["added_mass_infinite_frequency"].transpose(*mdims).values.astype(float)
    ainf = np.stack([f.ainf for f in fits])
    est = np.stack([f.ainf_estimated for f in fits]).astype(np.int8)
    if source is not None and np.isfinite(source).any():
        out["added_mass_infinite_frequency_of_source"] = xr.Variable(
            mdims, source, {**dsm.variable_attrs("added_mass_infinite_frequency"),
                            "long_name": "infinite-frequency added mass of the source (before the fit)",
                            "source": ds.attrs.get("added_mass_infinite_frequency_source", "computed")})
    out["added_mass_infinite_frequency"] = xr.Variable(mdims, ainf, dsm.variable_attrs("added_mass_infinite_frequency"))
    out["radiation_model_ainf_estimated"] = xr.Variable(
        mdims, est, {"long_name": "1 where the model's A_inf was estimated with the memory (the s-term of the fit)",
                     "units": "1"})
    if est.any():
        had = source is not None and np.isfinite(source).any() and settings.ainf != "estimate"
        out.attrs["added_mass_infinite_frequency_source"] = ("computed; estimated:vf where the fit estimated it "
                                                             "(radiation_model_ainf_estimated)" if had else "estimated:vf")
        dsm.set_attrs(out, added_mass_infinite_frequency_estimator=report.dumps(
            {"method": "identified with the memory: the s A_inf term of the vector fit of the radiation "
                       "impedance B + i w A (engine.py)", "settings": settings.__dict__}))
    out["radiation_damping_infinite_frequency"] = xr.Variable(
        mdims, np.stack([f.binf for f in fits]), dsm.variable_attrs("radiation_damping_infinite_frequency"))
    out["radiation_restoring"] = xr.Variable(
        mdims, np.stack([f.restoring for f in fits]),
        {"long_name": "radiation restoring E_U of the forward-speed model (the E/s term of H(s); 0 at rest)",
         "units": "SI (see units_by_block of stiffness)"})
    # per coupling
    labels, pairs = prepare.coupling_labels(ds)
    n_c = len(pairs)
    recs = [_coupling_records(f, dofs) for f in fits]
    max_n = max([len(r["den"]) - 1 for rr in recs for r in rr.values()] + [1])
    status = np.empty((n_s, n_c), dtype=object)
    order = np.zeros((n_s, n_c), np.int32)
    num, den = np.zeros((n_s, n_c, max_n + 1)), np.zeros((n_s, n_c, max_n + 1))
    poles = np.full((n_s, n_c, max_n), np.nan + 0j)
    used = np.full((n_s, n_c), np.nan)
    converged, stable = np.zeros((n_s, n_c), np.int8), np.ones((n_s, n_c), np.int8)
    for s, (f, rr) in enumerate(zip(fits, recs)):
        for c, (i, k) in enumerate(pairs):
            r = rr[(i, k)]
            status[s, c] = r["status"]
            used[s, c] = f.ainf[i, k]
            converged[s, c] = int(r["converged"])
            n = len(r["den"]) - 1
            order[s, c] = n
            if n > 0:
                num[s, c, :len(r["num"])] = r["num"]
                den[s, c, :n + 1] = r["den"]
                poles[s, c, :n] = r["poles"]
                stable[s, c] = int(np.all(np.asarray(r["poles"]).real < 0))
    coords = {COUPLING: (COUPLING, np.asarray(labels, dtype=object), {"long_name": "coupling influenced-radiating DOF"}),
              "coupling_influenced_dof": (COUPLING, np.asarray([dofs[i] for i, _ in pairs], dtype=object),
                                          {"long_name": "influenced DOF of the coupling"}),
              "coupling_radiating_dof": (COUPLING, np.asarray([dofs[k] for _, k in pairs], dtype=object),
                                         {"long_name": "radiating DOF of the coupling"}),
              POWER: (POWER, np.arange(max_n + 1, dtype=np.int32), {"long_name": "power of s of the coefficient"}),
              ROOT: (ROOT, np.arange(max_n, dtype=np.int32), {"long_name": "root index"})}
    out = out.assign_coords({k: xr.Variable(*v) for k, v in coords.items()})
    cdims = (SPEED, COUPLING)

    def put(name, dims_, values, long_name, units="1"):
        out["radiation_model_" + name] = xr.Variable(dims_, values, {"long_name": long_name, "units": units})

    put("status", cdims, status, "fitted, copied from (k, i), skipped: ..., no data")
    put("order", cdims, order, "number of poles of this coupling's transfer function (0: no model)")
    put("numerator", cdims + (POWER,), num, "N(s) of K~_ik = N/D, ascending powers of s (N[0] = 0 at rest)",
        "SI: N/D has the units of damping")
    put("denominator", cdims + (POWER,), den, "D(s) of K~_ik = N/D, monic, ascending powers of s", "s-(n-m)")
    put("poles", cdims + (ROOT,), poles, "poles of K~_ik (the group's common poles with a residue; NaN padded)",
        "rad s-1")
    put("added_mass_infinite_frequency", cdims, used, "A(inf) used for this coupling", "SI (see units_by_block)")
    put("converged", cdims, converged, "1 if the coupling's DOF group met the response target and passivity")
    r2 = {name: np.full((n_s, n_c), np.nan) for name in ("r2_A", "r2_B")}
    for s, speed in enumerate(rep["speeds"]):
        for c, rec in enumerate(speed.get("couplings", [])):
            for name in r2:
                if rec.get(name) is not None:
                    r2[name][s, c] = rec[name]
    put("r2_A", cdims, r2["r2_A"], "R^2 of the added mass on the band (reported; the fit is accepted by the response)")
    put("r2_B", cdims, r2["r2_B"], "R^2 of the damping on the band (reported; the fit is accepted by the response)")
    put("stable", cdims, stable, "1 if all poles have Re < 0 (a zero model counts as stable)")
    # the response error of the acceptance
    case_dim = fits[0].problem.forcing == "excitation_force" and "wave_direction" or "unit_force_dof"
    cases = (fits[0].problem.cases if case_dim == "wave_direction"
             else np.array(dofs, dtype=object)[fits[0].problem.cases])
    if case_dim not in out.coords:
        out = out.assign_coords({case_dim: cases})
    if all(f.errors.shape == fits[0].errors.shape for f in fits):
        put("response_error", (SPEED, case_dim, RADIATING), np.stack([f.errors for f in fits]),
            "max |xi_model - xi_data| / max |xi_data| over the band (response.py); NaN: not judged")
    put("converged_speed", (SPEED,), np.array([int(f.converged) for f in fits], np.int8),
        "1 if every DOF, case and group met the target, and the model is passive (at rest) or stable")
    dsm.set_attrs(out, **{report.REPORT_ATTR: report.dumps(rep),
                          "radiation_model_settings": report.dumps(settings.__dict__),
                          "radiation_model_converged": int(all(f.converged for f in fits))})
    n_fit = sum(1 for f in fits for v in f.statuses.values() if v == "fitted")
    dsm.add_history(out, f"fluid-memory models identified (vf, common poles): {n_fit} coupling(s) over "
                         f"{n_s} forward speed(s), {rep['time_s']:.3g} s, "
                         f"{'converged' if all(f.converged for f in fits) else 'NOT converged'}")
    return out


def _coupling_records(f, dofs) -> dict:
    """{(i, k): {status, num, den, poles, converged}} for every ordered pair of one speed."""
    d = len(dofs)
    symmetric = getattr(f, "symmetric", f.speed == 0)       # reciprocal: (j, k) stands for (k, j)
    out = {}
    for i in range(d):
        for k in range(d):
            out[(i, k)] = {"status": "not in the model", "num": np.zeros(1), "den": np.ones(1), "poles": [],
                           "converged": True}
    for (j, k), text in f.statuses.items():
        out[(j, k)]["status"] = text
        if symmetric and j != k:
            out[(k, j)]["status"] = text if not text == "fitted" else f"copied from ({dofs[j]}, {dofs[k]})"
    for gm in f.groups:
        conv = bool(gm.record.get("converged"))
        for (j, k), fit_, t in zip(gm.entries, gm.fits, gm.terms):
            num, den, a = coupling_transfer_function(gm.poles, fit_.x, t.zero_at_origin)
            for pair in ({(j, k), (k, j)} if symmetric else {(j, k)}):
                out[pair].update(num=num, den=den, poles=a, converged=conv)
    return out
