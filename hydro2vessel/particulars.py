"""Vessel particulars: what a hydrodynamic code's files do not say (Lpp, beam, draught, ...).

Read from a TOML file (``hydro2vessel template particulars`` writes a commented template) or
given as a mapping; validated here so that a typo is an error, not a silently ignored value.
"""

from __future__ import annotations

import os
import tomllib
from typing import Mapping

from .errors import Hydro2VesselError

VESSEL_KEYS = {
    "name": str, "Lpp": float, "beam": float, "draught": float, "displacement_volume": float,
    "center_of_gravity": list, "radii_of_gyration": list,
}
SECTIONS = ("vessel", "viscous_damping", "surge_estimate", "wind", "current", "mooring")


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
        if key not in VESSEL_KEYS:
            raise Hydro2VesselError(f"{origin}: [vessel] has no key {key!r}; known: {sorted(VESSEL_KEYS)}")
        kind = VESSEL_KEYS[key]
        if kind is float and not isinstance(value, (int, float)):
            raise Hydro2VesselError(f"{origin}: [vessel] {key} must be a number (m), not {value!r}")
        if kind is list and not (isinstance(value, list) and len(value) == 3
                                 and all(isinstance(v, (int, float)) for v in value)):
            raise Hydro2VesselError(f"{origin}: [vessel] {key} must be three numbers [x, y, z] (m)")
        if kind is float and key != "name" and value <= 0:
            raise Hydro2VesselError(f"{origin}: [vessel] {key} must be positive, not {value!r}")
    data["_origin"] = origin
    return data


def merge(particulars: dict, **overrides) -> dict:
    """Command-line values (not None) override the file's [vessel] values."""
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in (particulars or {}).items()}
    vessel = out.setdefault("vessel", {})
    for key, value in overrides.items():
        if value is not None:
            vessel[key] = value
    return out
