"""OrcaFlex vessel-type text data (YAML) from a canonical dataset (docs/exports.md §5).

One ``VesselTypes`` entry with one draught: mass, CoG and inertia, displacement RAOs, load RAOs,
frequency-dependent added mass and damping (with the infinite-frequency added mass) and the mean
wave drift, in the conventions the file declares for itself (so OrcaFlex converts nothing):

* axes (:data:`ORCAFLEX`): OrcaFlex's vessel axes, x forward, y to port, z up, origin at CO (the
  vessel origin; ``RAOOrigin`` and the phase origin at it): T6 = diag(1, -1, -1, 1, -1, -1),
  declared as ``SurgePositive forward``, ``SwayPositive port``, ``HeavePositive up``,
  ``RollPositiveStarboard down``, ``PitchPositiveBow down``, ``YawPositiveBow port``;
* wave direction: the propagation direction relative to the vessel x axis, positive towards port
  (anticlockwise seen from above), degrees: 180 = head seas, 90 = waves travelling to port;
* phase (:func:`phase_lag_deg`): ``RAOPhaseConvention lags``, degrees, relative to the wave
  crest at the phase origin, x(t) = |X| cos(w t - phase), so phase = -arg X (the canonical
  phase is a lead), in [0, 360);
* units: OrcaFlex's SI (te, kN, m, s): masses /1000 (te, te m, te m2), forces and damping /1000
  (kN/m, kN m/m, kN/(m/s), kN m/(rad/s)); rotational RAOs in deg/m (``RAOResponseUnits
  degrees``); frequencies in rad/s (``WavesReferredToBy frequency (rad/s)``).

Not verified against OrcaFlex itself (no OrcaFlex here): the key names follow OrcaFlex's
published text-data layout; the conventions are what the tests check.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import xarray as xr

from ... import transforms
from ..._version import __version__
from ...dataset import DIRECTION, INFLUENCED, OMEGA, RADIATING, SPEED, dof_info
from ...errors import ExportError
from ...io import write_text_atomic
from ..base import ExportWarning, Option, require_canonical, without_fit

NAME = "orcaflex"
DISPLAY_NAME = "OrcaFlex"
DESCRIPTION = "OrcaFlex vessel type (YAML): RAOs, load RAOs, added mass, damping, drift"
EXTENSIONS = (".yml",)
OPTIONS = (
    Option("name", None, "vessel type name [default: the dataset's vessel_name]", str),
    Option("draught", "Draught1", "draught name", str),
)
NOTES = "`.yml` vessel type (kN, te; RAO phase lags; not checked with OrcaFlex itself)"
KEEPS_FIT = True   # the writer drops the model itself (with a warning)
# OrcaFlex's vessel axes and heading: those of WAMIT's files (x forward, y port, z up, e^{+iwt})
ORCAFLEX = transforms.WAMIT
KILO = 1e-3                     # N -> kN, kg -> te
DOFS = ("Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw")
CONVENTIONS = {"WavesReferredToBy": "frequency (rad/s)", "RAOResponseUnits": "degrees",
               "RAOWaveUnit": "amplitude", "RAOPhaseConvention": "lags", "RAOPhaseUnitsConvention": "degrees",
               "RAOPhaseRelativeToConvention": "crest", "SurgePositive": "forward", "SwayPositive": "port",
               "HeavePositive": "up", "RollPositiveStarboard": "down", "PitchPositiveBow": "down",
               "YawPositiveBow": "port"}


def phase_lag_deg(values) -> np.ndarray:
    """OrcaFlex's phase (deg, a lag in [0, 360)) of complex amplitudes X (e^{+iwt}, lead arg X)."""
    return np.mod(-np.degrees(np.angle(values)), 360.0)


def orcaflex_frame(ds: xr.Dataset) -> xr.Dataset:
    """The dataset about CO with phases at CO, in OrcaFlex's axes and wave direction (deg below)."""
    require_canonical(ds)
    if ds.sizes[SPEED] != 1 or float(ds[SPEED].values[0]) != 0:
        raise ExportError("OrcaFlex vessel types hold zero-speed data: select forward_speed=0")
    info = dof_info(ds[INFLUENCED].values)
    if len(info) != 6 or [d.rigid for d in info] != list(range(6)):
        raise ExportError("an OrcaFlex vessel type is one rigid body with 6 DOFs")
    for name in ("added_mass", "radiation_damping"):
        if name in ds and DIRECTION in ds[name].dims:
            raise ExportError(f"{name} depends on the wave direction, which a vessel type cannot hold")
    return transforms.from_canonical(transforms.move_reference_point(ds, "co"), ORCAFLEX).isel({SPEED: 0})


def _number(x: float) -> str:
    return "~" if not np.isfinite(x) else f"{x:.9g}"


def _row(values) -> str:
    return "[" + ", ".join(_number(float(v)) for v in values) + "]"


def _table(indent: str, header: str, rows) -> list[str]:
    return [f"{indent}{header}:"] + [f"{indent}  - {_row(r)}" for r in rows]


def _rao_block(indent: str, values: np.ndarray, omega, directions, scale, amplitude_only=False) -> list[str]:
    """``RAOs:`` list, one entry per direction; values (omega, direction, dof) complex or real."""
    lines = [f"{indent}RAOs:"]
    if amplitude_only:
        header = ", ".join(["RAOPeriodOrFrequency"] + [f"RAO{d}Amp" for d in DOFS])
    else:
        header = ", ".join(["RAOPeriodOrFrequency"] + [f"RAO{d}{part}" for d in DOFS for part in ("Amp", "Phase")])
    for b, direction in enumerate(directions):
        lines.append(f"{indent}  - RAODirection: {_number(direction)}")
        rows = []
        for f, w in enumerate(omega):
            x = values[f, b] * scale
            if amplitude_only:
                rows.append([w, *x.real])
            else:
                rows.append([w, *np.column_stack([np.abs(x), phase_lag_deg(x)]).ravel()])
        lines += _table(indent + "    ", header, rows)
    return lines


def _scales(rotation_units: float) -> np.ndarray:
    return np.array([1.0, 1.0, 1.0, rotation_units, rotation_units, rotation_units])


def vessel_type_text(ds: xr.Dataset, *, name: str | None = None, draught: str = "Draught1") -> str:
    """The YAML text of the vessel type."""
    w = orcaflex_frame(ds)
    omega = w[OMEGA].values
    directions = np.mod(np.degrees(w[DIRECTION].values), 360.0)
    order = np.argsort(directions, kind="stable")
    name = name or str(ds.attrs.get("vessel_name", "vessel"))
    out = ["%YAML 1.1", f"# OrcaFlex vessel type written by hydro2vessel {__version__} (docs/exports.md section 5)",
           "---", "VesselTypes:", f"  - Name: {name}"]
    if "Lpp" in w and np.isfinite(float(w["Lpp"].values)):
        out.append(f"    Length: {_number(float(w['Lpp'].values))}")
    out += [f"    {k}: {v}" for k, v in CONVENTIONS.items()]
    out += ["    Draughts:", f"      - Name: {draught}"]
    d = "        "
    if "inertia_matrix" in w and "center_of_gravity" in w:
        M = np.asarray(w["inertia_matrix"].values, float)
        cg = np.asarray(w["center_of_gravity"].values, float)
        inertia = (transforms.H_matrix(-cg).T @ M @ transforms.H_matrix(-cg))[3:, 3:]   # about the CoG
        out += [f"{d}Mass: {_number(M[0, 0] * KILO)}", f"{d}CentreOfMass: {_row(cg)}"]
        out += _table(d, "MomentOfInertiaTensorX, MomentOfInertiaTensorY, MomentOfInertiaTensorZ", inertia * KILO)
    deg = _scales(180.0 / np.pi)
    for key, var, scale in (("DisplacementRAOs", "motion_rao", deg), ("LoadRAOs", "excitation_force", KILO)):
        if var in w:
            values = w[var].transpose(OMEGA, DIRECTION, ...).values[:, order]
            out += [f"{d}{key}:", f"{d}  RAOOrigin: [0, 0, 0]", f"{d}  PhaseOrigin: [0, 0, 0]"]
            out += _rao_block(d + "  ", values, omega, directions[order], scale)
    if "added_mass" in w and "radiation_damping" in w:
        out.append(f"{d}FrequencyDependentAddedMassAndDamping:")
        header_A = ", ".join(f"AddedMassMatrix{c}" for c in ("X", "Y", "Z", "Rx", "Ry", "Rz"))
        header_B = ", ".join(f"Damping{c}" for c in ("X", "Y", "Z", "Rx", "Ry", "Rz"))
        A = w["added_mass"].transpose(OMEGA, INFLUENCED, RADIATING).values * KILO
        B = w["radiation_damping"].transpose(OMEGA, INFLUENCED, RADIATING).values * KILO
        if "added_mass_infinite_frequency" in w and np.isfinite(w["added_mass_infinite_frequency"].values).all():
            out += [f"{d}  - AMDPeriodOrFrequency: Infinity"]
            out += _table(d + "    ", header_A, w["added_mass_infinite_frequency"].values * KILO)
            out += _table(d + "    ", header_B, np.zeros((6, 6)))
        for f, wf in enumerate(omega):
            out += [f"{d}  - AMDPeriodOrFrequency: {_number(wf)}"]
            out += _table(d + "    ", header_A, A[f]) + _table(d + "    ", header_B, B[f])
    if "mean_drift_force" in w:
        D = w["mean_drift_force"].transpose(OMEGA, DIRECTION, INFLUENCED).values[:, order] * KILO
        out += [f"{d}WaveDrift:", f"{d}  RAOOrigin: [0, 0, 0]"]
        out += _rao_block(d + "  ", D, omega, directions[order], 1.0, amplitude_only=True)
    return "\n".join(out) + "\n"


def write(ds: xr.Dataset, path, *, name: str | None = None, draught: str = "Draught1") -> list[str]:
    """Write the vessel type atomically; returns the export log."""
    if "radiation_model_A" in ds:
        warnings.warn("the fitted fluid-memory model is not exported: OrcaFlex computes its own from the added "
                      "mass and damping", ExportWarning, stacklevel=2)
        ds = without_fit(ds)
    text = vessel_type_text(ds, name=name, draught=draught)
    write_text_atomic(Path(path), text)
    return ["OrcaFlex conventions declared in the file: vessel axes x forward, y port, z up; RAO phase lags (deg); "
            "rotations in deg/m; kN, te"]
