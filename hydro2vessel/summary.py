"""A readable (and a JSON) summary of a vessel dataset, for ``hydro2vessel info``."""

from __future__ import annotations

import numpy as np
import xarray as xr

from . import dataset as dsm
from .validation import validate

QUANTITIES = (
    "inertia_matrix", "hydrostatic_stiffness", "added_mass", "radiation_damping",
    "added_mass_zero_frequency", "added_mass_infinite_frequency", "radiation_damping_infinite_frequency",
    "added_mass_additional", "radiation_damping_additional", "hydrostatic_stiffness_additional",
    "viscous_damping", "external_damping", "external_stiffness", "excitation_force", "Froude_Krylov_force",
    "diffraction_force", "excitation_force_haskind", "motion_rao", "mean_drift_force",
    "mean_drift_force_momentum", "mean_drift_force_pressure", "mean_drift_force_control_surface",
    "mean_drift_force_seaway_r1", "mean_drift_force_seaway_r2", "diffraction_force_without_speed_terms",
    "roll_damping_linear", "roll_damping_quadratic", "roll_damping_equivalent_linear", "roll_damping_wave_amplitude",
)


def _scalar(ds, name):
    if name in ds and ds[name].ndim == 0:
        value = float(ds[name].values)
        return value if np.isfinite(value) else (None if np.isnan(value) else "inf")
    return None


def _present(var: xr.DataArray) -> str:
    values = np.asarray(var.values)
    if values.dtype.kind not in "fc":
        return "present"
    finite = np.isfinite(values)
    if finite.all():
        return "present"
    if not finite.any():
        return "not provided (NaN)"
    return f"partial ({finite.mean():.0%} of values provided)"


def summarise(ds: xr.Dataset) -> dict:
    """Everything ``info`` prints, as plain JSON-able data."""
    omega = ds[dsm.OMEGA].values if dsm.OMEGA in ds.coords else np.zeros(0)
    beta = ds[dsm.DIRECTION].values if dsm.DIRECTION in ds.coords else np.zeros(0)
    out = {
        "source": {k: ds.attrs.get(k) for k in ("source_code", "source_version") if k in ds.attrs},
        "vessel": {k: _scalar(ds, k) for k in ("Lpp", "beam", "draught", "mass", "displacement_volume")
                   if k in ds and ds[k].ndim == 0},
        "environment": {k: _scalar(ds, k) for k in ("rho", "g", "water_depth")},
        "reference_point": {"name": ds.attrs.get("reference_point_name"),
                            "position_m": np.asarray(ds["reference_point"].values).tolist()
                            if "reference_point" in ds else None},
        "frequencies": {"count": int(omega.size),
                        "min_rad_s": float(omega.min()) if omega.size else None,
                        "max_rad_s": float(omega.max()) if omega.size else None},
        "headings_deg": np.round(np.degrees(beta), 6).tolist(),
        "forward_speeds_m_s": ds[dsm.SPEED].values.tolist() if dsm.SPEED in ds.coords else [],
        "dofs": [str(d) for d in ds[dsm.INFLUENCED].values] if dsm.INFLUENCED in ds.coords else [],
        "bodies": [b for b in dsm.body_names(ds) if b is not None],
        "quantities": {name: _present(ds[name]) for name in QUANTITIES if name in ds},
        "mirrored_headings": ds.attrs.get("mirrored_headings"),
        "completion_steps": [step.get("step") for step in dsm.get_json_attr(ds, "completion_steps", [])],
        "history": ds.attrs.get("history", "").splitlines(),
        "validation": [{"level": f.level, "code": f.code, "message": f.message} for f in validate(ds)],
    }
    for key in ("center_of_gravity", "center_of_buoyancy", "radii_of_gyration"):
        if key in ds and ds[key].ndim == 1:
            out["vessel"][key] = np.asarray(ds[key].values, float).tolist()
    for key in ("added_mass_zero_frequency_source", "added_mass_infinite_frequency_source"):
        if key in ds.attrs:
            out["quantities"][key] = ds.attrs[key]
    return out


def format_summary(summary: dict, title: str = "") -> str:
    lines = [title] if title else []
    src = summary["source"]
    if src:
        lines.append(f"  source: {src.get('source_code', '?')} {src.get('source_version', '')}".rstrip())
    vessel = ", ".join(f"{k}={_fmt(v)}" for k, v in summary["vessel"].items())
    lines.append(f"  vessel: {vessel or 'no particulars'}")
    env = summary["environment"]
    lines.append(f"  environment: rho={_fmt(env['rho'])} kg/m3, g={_fmt(env['g'])} m/s2, "
                 f"depth={_fmt(env['water_depth'])} m")
    ref = summary["reference_point"]
    lines.append(f"  reference point: {ref['name']} at {_fmt(ref['position_m'])} m from CO")
    f = summary["frequencies"]
    if f["count"]:
        lines.append(f"  frequencies: {f['count']} from {f['min_rad_s']:.4g} to {f['max_rad_s']:.4g} rad/s")
    else:
        lines.append("  frequencies: none")
    h = summary["headings_deg"]
    lines.append(f"  headings: {len(h)} ({_ranges(h)} deg); mirrored: {summary['mirrored_headings']}")
    lines.append(f"  forward speeds: {_fmt(summary['forward_speeds_m_s'])} m/s")
    lines.append(f"  DOFs: {' '.join(summary['dofs'])}")
    lines.append("  quantities:")
    for name, state in summary["quantities"].items():
        lines.append(f"    {name:<40s} {state}")
    if summary.get("completion_steps"):
        lines.append(f"  completion steps: {', '.join(summary['completion_steps'])}")
    findings = [v for v in summary["validation"] if v["level"] != "info"]
    lines.append(f"  validation: {'no problems' if not findings else f'{len(findings)} finding(s)'}")
    for v in findings:
        lines.append(f"    {v['level']}: {v['code']}: {v['message']}")
    return "\n".join(lines)


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    return str(value)


def _ranges(values) -> str:
    if not values:
        return "none"
    if len(values) > 2:
        steps = np.diff(values)
        if np.allclose(steps, steps[0]):
            return f"{values[0]:g}:{steps[0]:g}:{values[-1]:g}"
    return ", ".join(f"{v:g}" for v in values)
