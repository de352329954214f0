"""Simulation scenarios: TOML files (``hydro2vessel template scenario``) and their validation.

A scenario is a mapping of sections (``vessel``, ``simulation``, ``waves``, ``current``, ``wind``,
``mooring``, ``nonlinear_damping``, ``controller``, ``external_force``). :data:`SCHEMA` lists
every key with its default, so a typo is an error naming the file and the key, never a silently
ignored value. Angles are in radians; every direction key also has a ``*_deg`` form. Command-line
overrides are ``section.key=value`` pairs (:func:`apply_overrides`). :func:`dumps` writes the
scenario back as TOML text for the output's attributes.
"""

from __future__ import annotations

import copy
import math
import os
import tomllib

from ..errors import Hydro2VesselError
from ..io import read_text

AUTO = "auto"
NUM = (int, float)


def _choice(*values):
    return ("choice", values)


def _num_or(*words):
    return ("num_or", words)


def _list_or(*words):
    return ("list_or", words)


# section -> key -> (default, kind); kind: type tuple, ("choice", ...), "list", "any"
SCHEMA: dict = {
    "vessel": {
        "file": (None, str), "particulars": (None, str), "forward_speed_index": (0, int),
        "viscous_defaults": (False, bool), "roll_damping_ratio": (0.05, NUM),
        "symmetrise_restoring": (False, bool), "symmetrise_added_mass": (False, bool),
        "include_additional": (True, bool),
        "linearisation_frequency": (AUTO, _num_or(AUTO)),
    },
    "simulation": {
        "duration": (600.0, NUM), "time_step": (AUTO, _num_or(AUTO)), "output_interval": (AUTO, _num_or(AUTO)),
        "integrator": (AUTO, _choice(AUTO, "exact", "rk4")),
        "kinematics": ("linear", _choice("linear", "nonlinear")),
        "load_mode": ("force-rao", _choice("force-rao", "motion-rao")),
        "memory_input": ("nu_r", _choice("nu_r", "nu")),
        "coriolis": (False, bool), "added_mass_coriolis": (False, bool),
        "heading": (0.0, NUM), "position": ([0.0, 0.0], "list"),
        "initial_displacement": (None, "list"), "initial_velocity": (None, "list"),
        "ramp_time": (AUTO, _num_or(AUTO)), "seed": (1, int), "speed_tolerance": (AUTO, _num_or(AUTO)),
        "step_check": (False, bool), "verification": (False, bool), "save_memory_states": (False, bool),
        "chunk": (2048, int),
    },
    "waves": {
        "spectrum": ("none", _choice("none", "regular", "jonswap", "pierson-moskowitz", "pm", "ittc",
                                     "bretschneider", "torsethaugen")),
        "Hs": (None, NUM), "Tp": (None, NUM), "gamma": (None, NUM), "T1": (None, NUM), "Tz": (None, NUM),
        "wind_speed": (None, NUM), "normalise": ("parametric", _choice("parametric", "exact")),
        "amplitude": (1.0, NUM), "omega": (None, NUM), "period": (None, NUM), "phase": (0.0, NUM),
        "direction": (math.pi, NUM), "direction_from": (None, NUM),
        "spreading": ("none", _choice("none", "cos2s", "cosn")), "spreading_parameter": (2.0, NUM),
        "n_directions": (1, int), "direction_method": ("equal", _choice("equal", "random")),
        "n_frequencies": (200, int),
        "frequency_method": ("random-in-bin", _choice("random-in-bin", "equal-energy", "uniform")),
        "omega_range": (AUTO, _list_or(AUTO)), "random_amplitudes": (False, bool), "energy_centroid": (False, bool),
        "allow_repetition": (False, bool), "drift": ("mean", _choice("none", "mean", "newman")),
        "rao_frequency": ("wave", _choice("wave", "encounter")),
        "motion_rao": (AUTO, _choice(AUTO, "dataset", "solved")), "update_heading_every": (1, int),
    },
    "current": {
        "speed": (0.0, NUM), "direction": (0.0, NUM), "direction_from": (None, NUM),
        "coefficients": ("none", str), "frontal_area": (None, NUM), "lateral_area": (None, NUM),
        "length": (None, NUM),
    },
    "wind": {
        "speed": (0.0, NUM), "direction": (0.0, NUM), "direction_from": (None, NUM),
        "gust": ("none", _choice("none", "npd", "harris")), "gust_components": (100, int),
        "gust_omega_range": ([0.005, 1.0], "list"), "height": (10.0, NUM),
        "coefficients": ("default", str), "vessel_type": ("offshore supply vessel", str),
        "frontal_area": (None, NUM), "lateral_area": (None, NUM), "length_overall": (None, NUM),
        "lateral_height": (None, NUM), "lateral_centroid_x": (0.0, NUM), "lateral_centroid_height": (None, NUM),
        "rho_air": (1.225, NUM),
    },
    "mooring": {"stiffness": (None, "list"), "line": ([], "list")},
    "nonlinear_damping": {
        "enabled": (False, bool), "surge_area": (0.0, NUM), "surge_coefficient": (0.0, NUM),
        "crossflow_coefficient": ("hoerner", _num_or("hoerner")), "strips": (40, int),
    },
    "controller": {
        "type": ("none", _choice("none", "dp")), "setpoint": ([0.0, 0.0, 0.0], "list"),
        "setpoints": ([], "list"), "bandwidth": (None, NUM), "closed_loop_period": (120.0, NUM),
        "zeta": (0.9, NUM), "reference_periods": ([100.0, 100.0, 60.0], "list"),
        "reference_damping": (1.0, NUM), "saturation": ("none", _list_or("none")),
        "wave_filter": (AUTO, _num_or(AUTO, "none")), "filter_order": (2, int), "integral": (True, bool),
        "feedforward": (False, bool), "body": (0, int),
    },
    "external_force": {"tau": (None, "list"), "frame": ("body", _choice("body", "ned"))},
}

# sections other commands read from the same file ('hydro2vessel batch': [criteria]); the simulator
# passes over them and their owner validates them
OTHER_SECTIONS = ("criteria",)

ANGLE_KEYS = {("simulation", "heading"), ("waves", "direction"), ("waves", "direction_from"),
              ("waves", "phase"), ("current", "direction"), ("current", "direction_from"),
              ("wind", "direction"), ("wind", "direction_from")}


def _check_value(origin, section, key, value, kind):
    where = f"{origin}: [{section}] {key}"
    is_number = isinstance(value, NUM) and not isinstance(value, bool)
    if kind == "list":
        if not isinstance(value, list):
            raise Hydro2VesselError(f"{where} must be a list, not {value!r}")
        return value
    if isinstance(kind, tuple) and len(kind) == 2 and isinstance(kind[0], str):
        tag, words = kind
        if tag == "choice":
            if value not in words:
                raise Hydro2VesselError(f"{where} must be one of {', '.join(map(repr, words))}, not {value!r}")
            return value
        if tag == "num_or":
            if is_number:
                return float(value)
            if value in words:
                return value
            raise Hydro2VesselError(f"{where} must be a number or one of {', '.join(map(repr, words))}, "
                                    f"not {value!r}")
        if tag == "list_or":
            if isinstance(value, list) or value in words:
                return value
            raise Hydro2VesselError(f"{where} must be a list or one of {', '.join(map(repr, words))}, "
                                    f"not {value!r}")
    if kind is bool:
        if not isinstance(value, bool):
            raise Hydro2VesselError(f"{where} must be true or false, not {value!r}")
        return value
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise Hydro2VesselError(f"{where} must be an integer, not {value!r}")
        return value
    if kind is str:
        if not isinstance(value, str):
            raise Hydro2VesselError(f"{where} must be a string, not {value!r}")
        return value
    if kind == NUM:
        if not is_number:
            raise Hydro2VesselError(f"{where} must be a number, not {value!r}")
        return float(value)
    raise AssertionError(kind)


# physical sense of numbers (checked when given): (section, key) -> (lower bound, bound included)
POSITIVE, NON_NEGATIVE = (0.0, False), (0.0, True)
BOUNDS = {
    ("simulation", "output_interval"): POSITIVE, ("simulation", "ramp_time"): NON_NEGATIVE,
    ("waves", "Hs"): POSITIVE, ("waves", "Tp"): POSITIVE, ("waves", "T1"): POSITIVE, ("waves", "Tz"): POSITIVE,
    ("waves", "gamma"): (1.0, True), ("waves", "wind_speed"): POSITIVE, ("waves", "amplitude"): NON_NEGATIVE,
    ("waves", "omega"): POSITIVE, ("waves", "period"): POSITIVE, ("waves", "spreading_parameter"): POSITIVE,
    ("waves", "n_frequencies"): (1, True), ("waves", "n_directions"): (1, True),
    ("waves", "update_heading_every"): (1, True),
    ("current", "speed"): NON_NEGATIVE, ("current", "frontal_area"): POSITIVE, ("current", "lateral_area"): POSITIVE,
    ("current", "length"): POSITIVE,
    ("wind", "speed"): NON_NEGATIVE, ("wind", "height"): POSITIVE, ("wind", "frontal_area"): POSITIVE,
    ("wind", "lateral_area"): POSITIVE, ("wind", "length_overall"): POSITIVE, ("wind", "lateral_height"): POSITIVE,
    ("wind", "rho_air"): POSITIVE, ("wind", "gust_components"): (1, True),
    ("nonlinear_damping", "surge_area"): NON_NEGATIVE, ("nonlinear_damping", "strips"): (1, True),
    ("controller", "closed_loop_period"): POSITIVE, ("controller", "zeta"): POSITIVE,
    ("controller", "bandwidth"): POSITIVE,
}


def _check_bounds(out: dict, origin: str) -> None:
    for (section, key), (low, inclusive) in BOUNDS.items():
        value = out[section][key]
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            continue
        if not math.isfinite(value) or (value < low if inclusive else value <= low):
            need = f"{'at least' if inclusive else 'more than'} {low:g}"
            raise Hydro2VesselError(f"{origin}: [{section}] {key} = {value!r} must be finite and {need}")


def validate(data: dict, origin: str = "scenario") -> dict:
    """Scenario with every key checked and defaults filled in (a new dict)."""
    out = {}
    unknown = [s for s in data if s not in SCHEMA and s not in OTHER_SECTIONS]
    if unknown:
        raise Hydro2VesselError(f"{origin}: unknown section(s) {unknown}; known: {list(SCHEMA) + list(OTHER_SECTIONS)}")
    for section, keys in SCHEMA.items():
        given = dict(data.get(section, {}))
        if not isinstance(given, dict):
            raise Hydro2VesselError(f"{origin}: [{section}] must be a table")
        for key in list(given):
            if key.endswith("_deg") and (section, key[:-4]) in ANGLE_KEYS:
                if key[:-4] in given:
                    raise Hydro2VesselError(f"{origin}: [{section}] gives both {key[:-4]} and {key}")
                value = given.pop(key)
                if not isinstance(value, NUM) or isinstance(value, bool):
                    raise Hydro2VesselError(f"{origin}: [{section}] {key} must be a number (degrees)")
                given[key[:-4]] = math.radians(value)
            elif key == "setpoint_deg" and section == "controller":
                value = given.pop(key)
                given["setpoint"] = [value[0], value[1], math.radians(value[2])]
        bad = [k for k in given if k not in keys]
        if bad:
            raise Hydro2VesselError(f"{origin}: [{section}] has no key(s) {bad}; known: {sorted(keys)}")
        resolved = {}
        for key, (default, kind) in keys.items():
            if key in given and given[key] is not None:
                resolved[key] = _check_value(origin, section, key, given[key], kind)
            else:
                resolved[key] = copy.deepcopy(default)
        out[section] = resolved
    sim = out["simulation"]
    for key in ("duration", "time_step"):
        if sim[key] != AUTO and not (sim[key] > 0 and math.isfinite(sim[key])):
            raise Hydro2VesselError(f"{origin}: [simulation] {key} must be positive")
    _check_bounds(out, origin)
    if sim["chunk"] < 32 or sim["chunk"] % 32:
        raise Hydro2VesselError(f"{origin}: [simulation] chunk must be a positive multiple of 32")
    waves = out["waves"]
    if waves["direction_from"] is not None:
        if "direction" in data.get("waves", {}) or "direction_deg" in data.get("waves", {}):
            raise Hydro2VesselError(f"{origin}: [waves] gives both direction and direction_from")
        waves["direction"] = math.fmod(waves["direction_from"] + math.pi, 2 * math.pi)
    for section in ("current", "wind"):
        if out[section]["direction_from"] is not None:
            out[section]["direction"] = math.fmod(out[section]["direction_from"] + math.pi, 2 * math.pi)
    return out


def loads(text: str, origin: str = "scenario") -> dict:
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise Hydro2VesselError(f"{origin}: not valid TOML ({exc})") from None
    return data


FILE_KEYS = (("vessel", "file"), ("vessel", "particulars"), ("current", "coefficients"), ("wind", "coefficients"))
_NOT_FILES = ("none", "default", "blendermann", "particulars")


def load(path) -> tuple[dict, str]:
    """(raw mapping, text) of a scenario file; relative vessel/particulars paths are resolved
    against the scenario's folder."""
    origin = os.fspath(path)
    text = read_text(origin, "scenario file")
    data = loads(text, origin)
    base = os.path.dirname(os.path.abspath(origin))
    for section, key in FILE_KEYS:
        value = data.get(section, {}).get(key)
        if isinstance(value, str) and value not in _NOT_FILES and not os.path.isabs(value):
            data[section][key] = os.path.join(base, value)
    return data, text


def referenced_files(data: dict) -> list[str]:
    """The files a (raw, loaded) scenario names: the vessel, particulars and coefficient tables."""
    out = []
    for section, key in FILE_KEYS:
        value = data.get(section, {}).get(key) if isinstance(data.get(section), dict) else None
        if isinstance(value, str) and value not in _NOT_FILES:
            out.append(value)
    return out


def _parse_value(text: str):
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text  # a bare word: a string


def apply_overrides(data: dict, overrides) -> dict:
    """``section.key=value`` pairs (value in TOML syntax; bare words are strings) over ``data``."""
    out = copy.deepcopy(data)
    for item in overrides or ():
        if isinstance(item, tuple):
            path, value = item
        else:
            if "=" not in item:
                raise Hydro2VesselError(f"override {item!r}: use section.key=value")
            path, text = item.split("=", 1)
            value = _parse_value(text.strip())
        parts = path.strip().split(".")
        if len(parts) != 2:
            raise Hydro2VesselError(f"override {path!r}: use section.key (e.g. waves.Hs)")
        section, key = parts
        out.setdefault(section, {})[key] = value
    return out


def _plain(value):
    """A value tomli-w can write: None dropped (TOML has no null), tuples as lists, numpy scalars
    as Python numbers."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items() if v is not None}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value if v is not None]
    if hasattr(value, "item") and callable(value.item) and not isinstance(value, (str, bytes)):
        return value.item()
    return value


def dumps(data: dict) -> str:
    """TOML text of a scenario mapping (``tomli_w``: keys quoted where TOML needs it, so
    ``"roll std"`` and ``"a.b"`` come back as the keys they were; None values are left out)."""
    import tomli_w

    try:
        return tomli_w.dumps(_plain(data))
    except TypeError as exc:
        raise Hydro2VesselError(f"cannot write the scenario as TOML: {exc}") from None
