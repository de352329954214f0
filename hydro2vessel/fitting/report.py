"""The quality report of an identification (``fluid-memory.md`` §6): JSON-safe records and a
printable table.

One record per coupling (pair, status, method, A(inf) used and its source, band, removed points,
order and rule, R^2 of A and B, stability, poles and zeros, passivity, K(0), K(0+), A(0) - A(inf),
time, warnings), one MIMO record per forward speed, and the settings.
"""

from __future__ import annotations

import json
import math

import numpy as np
import xarray as xr

REPORT_ATTR = "radiation_model_report"
# The acceptance: response error <= 2 % per DOF, heading and speed (issue 12). Defined here, where the
# reports are read and printed; the fit (:mod:`.response`, :mod:`.engine`) imports it.
TARGET = 0.02


def jsonable(value):
    """Numbers, arrays and complex values in a form ``json`` writes (complex -> [re, im])."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return [jsonable(v) for v in value.tolist()]
    if isinstance(value, (complex, np.complexfloating)):
        return [jsonable(float(value.real)), jsonable(float(value.imag))]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    return value


def dumps(report: dict, indent: int | None = None) -> str:
    return json.dumps(jsonable(report), indent=indent)


def load_report(ds: xr.Dataset) -> dict:
    """The report stored with a fitted dataset."""
    text = ds.attrs.get(REPORT_ATTR)
    if not text:
        raise KeyError("the dataset has no fluid-memory report: run 'hydro2vessel fit' first")
    return json.loads(text)


def _fmt(value, spec=".4f"):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    return format(value, spec)


def table(report: dict, all_couplings: bool = False, errors=None) -> str:
    """The printable table: coupling, order, R2_A, R2_B, stable, passive (and status), per speed;
    for the default route (vf) the response error per DOF first (``errors``: the dataset's
    response-error DataArray, or the records)."""
    if report.get("method", "").startswith("vf"):
        return _table_vf(report, all_couplings, errors)
    lines = []
    multi = len(report.get("speeds", [])) > 1
    for speed in report.get("speeds", []):
        if multi:
            lines.append(f"forward speed {speed['forward_speed']:g} m/s")
        hankel = report.get("method") == "realisation-hankel"
        extra = f" {'D_tustin':>9} {'K0 before':>9} {'K0 after':>9} {'FDI n':>5} {'FDI K0':>6}" if hankel else ""
        header = (f"{'coupling':<24} {'order':>5} {'R2_A':>8} {'R2_B':>8} {'stable':>6} {'passive':>7}"
                  f"{extra}  status")
        lines.append(header)
        lines.append("-" * len(header))
        for rec in speed["couplings"]:
            status = rec["status"]
            if not all_couplings and (status.startswith("copied") or status == "not requested"):
                continue
            if not all_couplings and status.startswith("skipped") and not rec.get("diagonal"):
                continue
            fitted = status == "fitted"
            passive = rec.get("passive") if rec.get("diagonal") else None
            note = status if fitted and rec.get("converged", True) else (
                status + " (not converged)" if fitted else status)
            if fitted and rec.get("ainf_source", "").startswith("estimated"):
                note += f"; A_inf estimated {rec['ainf']:.4g}"
            cols = ""
            if hankel:
                fdi_rec = rec.get("fdi", {}) if fitted else {}
                cols = (f" {_fmt(rec.get('feedthrough_tustin_relative'), '.2e') if fitted else '-':>9}"
                        f" {_fmt(rec.get('K0_before_repair'), '.2e') if fitted else '-':>9}"
                        f" {_fmt(rec.get('K0'), '.2e') if fitted else '-':>9}"
                        f" {str(fdi_rec.get('order', '-')):>5} {_fmt(fdi_rec.get('K0'), '.0f') if fitted else '-':>6}")
            lines.append(f"{rec['pair_label']:<24} {(str(rec['order']) if fitted else '-'):>5} "
                         f"{_fmt(rec.get('r2_A')) if fitted else '-':>8} {_fmt(rec.get('r2_B')) if fitted else '-':>8} "
                         f"{_fmt(rec.get('stable')) if fitted else '-':>6} "
                         f"{(_fmt(passive) if fitted and passive is not None else '-'):>7}{cols}  {note}")
        mimo = speed.get("mimo", {})
        if mimo:
            lines.append(f"MIMO: {mimo.get('states', 0)} states; min eigenvalue of the Hermitian part of K(i w), "
                         f"unit-scaled: {_fmt(mimo.get('min_eigenvalue_scaled'), '.3g')} "
                         f"(data: {_fmt(mimo.get('data_min_eigenvalue_scaled'), '.3g')})")
        band = speed.get("band")
        if band:
            lines.append(f"band: {band[0]:.4g} .. {band[1]:.4g} rad/s"
                         + (f"; {speed['band_note']}" if speed.get("band_note") else ""))
        removed = speed.get("removed", [])
        if removed:
            lines.append(f"removed points: {len(removed)} (see the JSON report)")
    if any(s.get("couplings") for s in report.get("speeds", [])) and report.get("method") == "realisation-hankel":
        lines.append("D_tustin: feed-through of the bilinear conversion of the same realisation / max|K|; "
                     "K0: |K(0)| / max|K| before and after the constrained refit of C (FDI: 0 by construction)")
    return "\n".join(lines)


def _table_vf(report: dict, all_couplings: bool, errors) -> str:
    """Response error per DOF (worst case) and speed, then the DOF groups, then the couplings."""
    lines = []
    target = report.get("settings", {}).get("target", TARGET)
    for s, speed in enumerate(report.get("speeds", [])):
        U = speed["forward_speed"]
        lines.append(f"forward speed {U:g} m/s: band {speed['band'][0]:.4g} .. {speed['band'][1]:.4g} rad/s, "
                     f"{speed.get('states', 0)} states, forcing: {speed.get('forcing')}")
        if errors is not None:
            e = errors.isel(forward_speed=s)
            case_dim = [dim for dim in e.dims if dim != "radiating_dof"][0]
            header = f"  {'DOF':<18} {'response error':>14} {'worst case':>14}  ok"
            lines += [header, "  " + "-" * (len(header) - 2)]
            for dof in e["radiating_dof"].values:
                v = e.sel(radiating_dof=dof).values
                if not np.isfinite(v).any():
                    lines.append(f"  {str(dof):<18} {'-':>14} {'(noise level)':>14}")
                    continue
                j = int(np.nanargmax(v))
                case = e[case_dim].values[j]
                case_txt = f"{np.degrees(float(case)):.0f} deg" if case_dim == "wave_direction" else str(case)
                lines.append(f"  {str(dof):<18} {v[j]:>13.2%} {case_txt:>14}  {'yes' if v[j] <= target else 'NO'}")
        for g in speed.get("groups", []):
            dofs = "+".join(str(x) for x in g.get("dof_labels", g["dofs"]))
            repair = next((t.get("repair") for t in g.get("tried", []) if t.get("repair") and
                           t["poles"] == g["poles"] and t["ainf"] == g["ainf"]), None)
            lines.append(f"  group {dofs}: {g['poles']} poles, {g.get('states')} states, A_inf {g['ainf']}"
                         + (f", passivity repair: {repair}" if repair else "")
                         + ("" if g.get("converged") else "  NOT CONVERGED"))
        p = speed.get("passivity", {})
        if U == 0:
            lines.append(f"  passivity (exact test of the assembled model): {'passive' if p.get('passive') else 'NOT PASSIVE'}"
                         + (f"; violations {p.get('violations')}" if p.get("violations") else ""))
        else:
            lines.append(f"  stability: {'stable' if p.get('stable') else 'NOT STABLE'} (passivity is a zero-speed "
                         "property)")
        fitted = [r for r in speed.get("couplings", []) if r["status"] == "fitted"]
        skipped = [r for r in speed.get("couplings", []) if r["status"].startswith("skipped")
                   and (all_couplings or r["diagonal"])]
        lines.append(f"  {len(fitted)} coupling(s) fitted: " + ", ".join(r["pair_label"] for r in fitted))
        for r in skipped:
            lines.append(f"  {r['pair_label']}: {r['status']}")
        if all_couplings:
            for r in speed.get("couplings", []):
                if r["status"] == "fitted" or r["status"].startswith("copied"):
                    lines.append(f"    {r['pair_label']:<24} order {r.get('order', '-'):>3}  R2_A {_fmt(r.get('r2_A'))}"
                                 f"  R2_B {_fmt(r.get('r2_B'))}  {r['status']}")
        if speed.get("band_note"):
            lines.append(f"  {speed['band_note']}")
        removed = speed.get("removed", [])
        if removed:
            lines.append("  " + removed_points_line(removed))
    return "\n".join(lines)


def removed_points_line(removed: list, most: int = 12) -> str:
    """The data points the documented rules removed (fluid-memory §3.4), by frequency with their
    reasons: they are interpolated across in the fit and in the response comparison."""
    by_w: dict = {}
    for r in removed:
        by_w.setdefault(round(float(r["omega"]), 4), set()).add(str(r["reason"]).split(" (")[0].split(":")[0])
    items = sorted(by_w.items())
    text = "; ".join(f"{w:g} ({', '.join(sorted(why))})" for w, why in items[:most])
    more = f"; ... {len(items) - most} more (see the JSON report)" if len(items) > most else ""
    return (f"removed data points (fluid-memory §3.4; interpolated across in the fit and the response "
            f"comparison), rad/s: {text}{more}")
