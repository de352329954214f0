"""Batch grids: the scenario keys to sweep, their product, and the scatter-diagram weights.

A grid file is TOML (``hydro2vessel template grid``). Every table except the reserved ones names
a scenario section, and each of its keys a list of values to sweep::

    waves.Hs = [1.0, 2.0, 3.0]            # the same as [waves] Hs = [...]
    waves.Tp = [6.0, 8.0, 10.0]
    waves.direction_deg = [180, 135, 90]

The grid is the product of the lists, in the order of the file. Reserved tables: ``[weights]``
(or several ``[[weights]]``) with ``dims`` and ``values`` — occurrence of each cell of a scatter
diagram, any scale, normalised; several tables multiply (independent factors) — and
``[statistics]`` (how the cases are analysed, see :data:`STATISTICS`). A dimension is named by the
key (``Hs``, ``direction_deg``), or ``section_key`` where two sections sweep the same key;
``vessel.file`` is the dimension ``vessel`` (many vessels in one batch).
"""

from __future__ import annotations

import itertools
import math
import os
from dataclasses import dataclass, field

import numpy as np

from ..errors import Hydro2VesselError
from ..io import read_text
from ..simulation import scenario as scn

RESERVED = ("weights", "statistics")
# [statistics] key -> (default, description)
STATISTICS = {
    "skip": ("auto", "s discarded at the start of each record; auto: the ramp plus five times the longest "
                     "decay time 1/|Re lambda| of the model's oscillatory modes (the ramp alone "
                     "without a fitted memory model)"),
    "spectral_rao": ("auto", "RAO of the spectral method: model (the identified model the simulator "
                             "integrates), data (the dataset's A(w), B(w)); auto: model when the dataset has a "
                             "fitted memory model, else data"),
    "spectral_frequencies": (4001, "points of the spectral integration grid over the sea-state band"),
    "spectral_directions": (121, "directions of the spectral spreading integral (short-crested seas)"),
}
UNITS = {"Hs": "m", "Tp": "s", "T1": "s", "Tz": "s", "duration": "s", "time_step": "s", "speed": "m s-1",
         "wind_speed": "m s-1", "gamma": "1", "amplitude": "m", "omega": "rad s-1", "period": "s"}


@dataclass(kw_only=True)
class Dimension:
    """One swept scenario key."""

    name: str          # dimension name in the results
    section: str
    key: str           # as written (e.g. direction_deg)
    values: list

    @property
    def path(self) -> str:
        return f"{self.section}.{self.key}"

    @property
    def units(self) -> str | None:
        if self.key.endswith("_deg"):
            return "deg"
        if (self.section, self.key) in scn.ANGLE_KEYS:
            return "rad"
        return UNITS.get(self.key)


@dataclass(kw_only=True)
class Grid:
    """The product of the swept keys, with optional scatter-diagram weights."""

    dims: list
    weights: list = field(default_factory=list)     # [(dim names, normalised array)]
    statistics: dict = field(default_factory=dict)
    text: str = ""
    origin: str = "grid"

    @property
    def shape(self) -> tuple:
        return tuple(len(d.values) for d in self.dims)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape)) if self.dims else 1

    @property
    def names(self) -> list:
        return [d.name for d in self.dims]

    def dimension(self, name: str) -> Dimension:
        for d in self.dims:
            if name in (d.name, d.path):
                return d
        raise Hydro2VesselError(f"{self.origin}: no grid dimension {name!r}; the grid has {self.names}")

    def points(self):
        """Grid points in C order: tuples of ((section, key), value) per dimension."""
        for values in itertools.product(*(d.values for d in self.dims)):
            yield tuple(((d.section, d.key), v) for d, v in zip(self.dims, values))

    def weight_array(self):
        """(dims, weights) of the product of the weight tables over their dims (sum 1), or None."""
        if not self.weights:
            return None
        names, total = [], np.ones(())
        for dims, values in self.weights:
            total = np.multiply.outer(total, values)
            names += list(dims)
        return names, total / total.sum()


def _check_values(origin, path, values):
    if not isinstance(values, list) or not values:
        raise Hydro2VesselError(f"{origin}: {path} must be a non-empty list of values to sweep, not {values!r}")
    kinds = {type(v) for v in values}
    numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
    if not numeric and len(kinds) > 1:
        raise Hydro2VesselError(f"{origin}: {path} mixes value types {sorted(k.__name__ for k in kinds)}")
    if any(isinstance(v, (list, dict)) for v in values):
        raise Hydro2VesselError(f"{origin}: {path}: sweep scalar values (numbers, strings, booleans)")
    canonical = [_canonical(v) for v in values]
    if len(set(canonical)) != len(canonical):
        raise Hydro2VesselError(f"{origin}: {path} repeats a value")
    if numeric and any(isinstance(v, float) and not math.isfinite(v) for v in values):
        raise Hydro2VesselError(f"{origin}: {path} has a non-finite value")
    return values


def _canonical(value):
    if isinstance(value, bool):
        return ("bool", value)
    if isinstance(value, (int, float)):
        return ("number", float(value))
    return ("text", str(value))


def _known_key(section: str, key: str) -> bool:
    keys = scn.SCHEMA[section]
    if key in keys:
        return True
    return key.endswith("_deg") and (section, key[:-4]) in scn.ANGLE_KEYS


def _dimensions(data: dict, origin: str) -> list:
    found = []
    for section, table in data.items():
        if section in RESERVED:
            continue
        if section not in scn.SCHEMA:
            raise Hydro2VesselError(f"{origin}: unknown section {section!r}; sweep keys of the scenario sections "
                                    f"{list(scn.SCHEMA)} (reserved: {list(RESERVED)})")
        if not isinstance(table, dict):
            raise Hydro2VesselError(f"{origin}: {section} must be a table of key = [values]")
        for key, values in table.items():
            if not _known_key(section, key):
                raise Hydro2VesselError(f"{origin}: [{section}] has no key {key!r}; known: "
                                        f"{sorted(scn.SCHEMA[section])}")
            found.append((section, key, _check_values(origin, f"{section}.{key}", values)))
    base = {}
    for section, key, _ in found:
        base.setdefault(key[:-4] if key.endswith("_deg") else key, []).append(section)
    dims = []
    for section, key, values in found:
        stem = key[:-4] if key.endswith("_deg") else key
        if (section, key) == ("vessel", "file"):
            name = "vessel"
        elif len(base[stem]) > 1:
            name = f"{section}_{key}"
        else:
            name = key
        dims.append(Dimension(name=name, section=section, key=key, values=values))
    angle_stems = {}
    for d in dims:
        stem = d.key[:-4] if d.key.endswith("_deg") else d.key
        if stem.startswith("direction"):
            stem = "direction"
        angle_stems.setdefault((d.section, stem), []).append(d.path)
    for paths in angle_stems.values():
        if len(paths) > 1:
            raise Hydro2VesselError(f"{origin}: {' and '.join(paths)} sweep the same quantity; keep one")
    return dims


def _weights(data, dims, origin):
    raw = data.get("weights")
    if raw is None:
        return []
    tables = raw if isinstance(raw, list) else [raw]
    names = {d.name: d for d in dims} | {d.path: d for d in dims}
    out, used = [], set()
    for table in tables:
        if not isinstance(table, dict) or set(table) - {"dims", "values"} or "dims" not in table \
                or "values" not in table:
            raise Hydro2VesselError(f"{origin}: [weights] needs exactly dims = [...] and values = [...]")
        wdims = table["dims"]
        if isinstance(wdims, str):
            wdims = [wdims]
        resolved = []
        for name in wdims:
            if name not in names:
                raise Hydro2VesselError(f"{origin}: [weights] dims: {name!r} is not a grid dimension "
                                        f"({[d.name for d in dims]})")
            dim = names[name]
            if dim.name in used:
                raise Hydro2VesselError(f"{origin}: [weights]: dimension {dim.name!r} appears in two weight tables")
            used.add(dim.name)
            resolved.append(dim)
        try:
            values = np.asarray(table["values"], float)
        except (TypeError, ValueError):
            raise Hydro2VesselError(f"{origin}: [weights] values must be a (nested) list of numbers") from None
        shape = tuple(len(d.values) for d in resolved)
        if values.shape != shape:
            raise Hydro2VesselError(f"{origin}: [weights] values over {[d.name for d in resolved]} must have the "
                                    f"shape {list(shape)} of those dimensions, not {list(values.shape)}")
        if not np.isfinite(values).all() or (values < 0).any() or not values.sum() > 0:
            raise Hydro2VesselError(f"{origin}: [weights] values must be finite, non-negative and not all zero")
        out.append(([d.name for d in resolved], values / values.sum()))
    return out


def _statistics(data, origin):
    given = data.get("statistics", {})
    if not isinstance(given, dict):
        raise Hydro2VesselError(f"{origin}: [statistics] must be a table")
    bad = sorted(set(given) - set(STATISTICS))
    if bad:
        raise Hydro2VesselError(f"{origin}: [statistics] has no key(s) {bad}; known: {sorted(STATISTICS)}")
    out = {key: given.get(key, default) for key, (default, _) in STATISTICS.items()}
    skip = out["skip"]
    if not (skip == "auto" or (isinstance(skip, (int, float)) and not isinstance(skip, bool) and skip >= 0)):
        raise Hydro2VesselError(f"{origin}: [statistics] skip must be 'auto' or a non-negative number (s)")
    if out["spectral_rao"] not in ("auto", "model", "data"):
        raise Hydro2VesselError(f"{origin}: [statistics] spectral_rao must be 'auto', 'model' or 'data'")
    for key, low in (("spectral_frequencies", 101), ("spectral_directions", 3)):
        value = out[key]
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise Hydro2VesselError(f"{origin}: [statistics] {key} must be an integer >= {low}")
    return out


def parse_grid(data: dict, origin: str = "grid", text: str = "", base: str | None = None) -> Grid:
    """A :class:`Grid` from the mapping of a grid file; relative ``vessel.file`` values are taken
    relative to ``base`` (the grid file's folder)."""
    dims = _dimensions(data, origin)
    for d in dims:
        if d.path == "vessel.file" and base:
            d.values = [v if os.path.isabs(v) else os.path.join(base, v) for v in d.values]
    return Grid(dims=dims, weights=_weights(data, dims, origin), statistics=_statistics(data, origin), text=text,
                origin=origin)


def load_grid(source) -> Grid:
    """A grid from a TOML path, a mapping or a :class:`Grid`."""
    if isinstance(source, Grid):
        return source
    if isinstance(source, dict):
        return parse_grid(source)
    origin = os.fspath(source)
    text = read_text(origin, "grid file")
    return parse_grid(scn.loads(text, origin), origin, text, os.path.dirname(os.path.abspath(origin)))


def alternative_spellings(section: str, key: str) -> list:
    """Scenario keys that set the same quantity as ``section.key`` (removed from the base scenario
    when a grid point sets it): ``x``/``x_deg`` and, for directions, the coming-from forms."""
    stem = key[:-4] if key.endswith("_deg") else key
    stems = [stem]
    if stem in ("direction", "direction_from"):
        stems = ["direction", "direction_from"]
    return [s + suffix for s in stems for suffix in ("", "_deg")]


def apply_point(raw: dict, point) -> dict:
    """The base scenario mapping with a grid point's values set (a new mapping)."""
    out = {section: dict(values) if isinstance(values, dict) else values for section, values in raw.items()}
    for (section, key), value in point:
        table = out.setdefault(section, {})
        for other in alternative_spellings(section, key):
            table.pop(other, None)
        table[key] = value
    return out
