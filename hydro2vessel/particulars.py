"""Vessel particulars: what a hydrodynamic code's files do not say (Lpp, beam, draught, ...).

Read from a TOML file (``hydro2vessel template particulars`` writes a commented template) or
given as a mapping; validated here so that a typo is an error, not a silently ignored value.
"""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Mapping

from .completion import SURGE_METHODS
from .errors import Hydro2VesselError

VESSEL_KEYS = {
    "name": str, "Lpp": float, "beam": float, "draught": float, "displacement_volume": float,
    "center_of_gravity": list, "radii_of_gyration": list,
}
SECTIONS = ("vessel", "viscous_damping", "surge_estimate", "wind", "current", "mooring")

# [viscous_damping]: time constants (s) for the DOFs without restoring, extra damping ratios
# (fraction of critical) for the DOFs with restoring; see completion.add_viscous_damping.
TIME_CONSTANT_KEYS = {"surge_time_constant": "Surge", "sway_time_constant": "Sway", "yaw_time_constant": "Yaw"}
DAMPING_RATIO_KEYS = {"heave_damping_ratio": "Heave", "roll_damping_ratio": "Roll", "pitch_damping_ratio": "Pitch"}
# [surge_estimate]: the added mass/damping estimate for strip-theory data (completion.SURGE_METHODS)
SURGE_ESTIMATE_KEYS = {"method": str}


def load_particulars(source) -> dict:
    """A particulars mapping from a TOML path or a mapping; checks names and types."""
    if source is None:
        return {}
    if isinstance(source, Mapping):
        data = dict(source)
        origin = "particulars"
    else:
        origin = os.fspath(source)
        try:
            with open(origin, "rb") as handle:
                data = tomllib.load(handle)
        except FileNotFoundError:
            raise Hydro2VesselError(f"{origin}: no such particulars file") from None
        except tomllib.TOMLDecodeError as exc:
            raise Hydro2VesselError(f"{origin}: not valid TOML ({exc})") from None
    unknown = [k for k in data if k not in SECTIONS]
    if unknown:
        raise Hydro2VesselError(f"{origin}: unknown section(s) {unknown}; expected {list(SECTIONS)}")
    vessel = data.get("vessel", {})
    for key, value in vessel.items():
        check_vessel_value(key, value, origin)
    _check_viscous(data.get("viscous_damping", {}), origin)
    _check_surge_estimate(data.get("surge_estimate", {}), origin)
    data["_origin"] = origin
    return data


UNITS = {"Lpp": "m", "beam": "m", "draught": "m", "displacement_volume": "m3"}


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def check_vessel_value(key: str, value, origin: str) -> None:
    """Names, types and physical sense of one [vessel] value: lengths, the displaced volume and the
    radii of gyration are finite and positive; the CG is three finite numbers."""
    if key not in VESSEL_KEYS:
        raise Hydro2VesselError(f"{origin}: [vessel] has no key {key!r}; known: {sorted(VESSEL_KEYS)}")
    kind = VESSEL_KEYS[key]
    if kind is str:
        if not isinstance(value, str):
            raise Hydro2VesselError(f"{origin}: [vessel] {key} must be a string, not {value!r}")
    elif kind is float:
        if not _number(value):
            raise Hydro2VesselError(f"{origin}: [vessel] {key} must be a finite number ({UNITS[key]}), not {value!r}")
        if value <= 0:
            raise Hydro2VesselError(f"{origin}: [vessel] {key} must be positive ({UNITS[key]}), not {value!r}")
    elif not (isinstance(value, list) and len(value) == 3 and all(_number(v) for v in value)):
        raise Hydro2VesselError(f"{origin}: [vessel] {key} must be three finite numbers [x, y, z] (m), not {value!r}")
    elif key == "radii_of_gyration" and not all(v > 0 for v in value):
        raise Hydro2VesselError(f"{origin}: [vessel] radii_of_gyration must be positive (m): {value!r}")


def check_against_data(vessel: dict, ds, origin: str) -> None:
    """Particulars that contradict the hydrodynamic data: a draught not less than the water depth."""
    if "draught" in vessel and "water_depth" in ds:
        depth = float(ds["water_depth"].values)
        if math.isfinite(depth) and not float(vessel["draught"]) < depth:
            raise Hydro2VesselError(f"{origin}: [vessel] draught = {vessel['draught']} m is not less than the water "
                                    f"depth of the data ({depth:g} m)")


def _check_viscous(section: dict, origin: str) -> None:
    for key, value in section.items():
        if key in TIME_CONSTANT_KEYS:
            if not isinstance(value, (int, float)) or isinstance(value, bool) or not value > 0:
                raise Hydro2VesselError(f"{origin}: [viscous_damping] {key} must be a positive time constant "
                                        f"(s), not {value!r}")
        elif key in DAMPING_RATIO_KEYS:
            if not isinstance(value, (int, float)) or isinstance(value, bool) or not 0 <= value < 1:
                raise Hydro2VesselError(f"{origin}: [viscous_damping] {key} must be a damping ratio in [0, 1) "
                                        f"(fraction of critical), not {value!r}")
        else:
            known = sorted(TIME_CONSTANT_KEYS) + sorted(DAMPING_RATIO_KEYS)
            raise Hydro2VesselError(f"{origin}: [viscous_damping] has no key {key!r}; known: {known}")


def _check_surge_estimate(section: dict, origin: str) -> None:
    for key, value in section.items():
        if key not in SURGE_ESTIMATE_KEYS:
            raise Hydro2VesselError(f"{origin}: [surge_estimate] has no key {key!r}; known: {sorted(SURGE_ESTIMATE_KEYS)}")
        if key == "method" and value not in SURGE_METHODS:
            raise Hydro2VesselError(f"{origin}: [surge_estimate] method must be one of {list(SURGE_METHODS)}, "
                                    f"not {value!r}")


def viscous_settings(particulars: dict | None) -> dict:
    """``{"time_constants": {dof: s}, "damping_ratios": {dof: ratio}}`` from [viscous_damping]."""
    section = (particulars or {}).get("viscous_damping", {})
    return {"time_constants": {TIME_CONSTANT_KEYS[k]: float(v) for k, v in section.items() if k in TIME_CONSTANT_KEYS},
            "damping_ratios": {DAMPING_RATIO_KEYS[k]: float(v) for k, v in section.items() if k in DAMPING_RATIO_KEYS}}


def merge(particulars: dict, **overrides) -> dict:
    """Command-line values (not None) override the file's [vessel] values."""
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in (particulars or {}).items()}
    vessel = out.setdefault("vessel", {})
    for key, value in overrides.items():
        if value is not None:
            check_vessel_value(key, value, f"command line (--{ {'Lpp': 'lpp', 'draught': 'draft'}.get(key, key)})")
            vessel[key] = value
    return out
