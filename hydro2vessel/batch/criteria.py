"""Operability criteria: the ``[criteria]`` section of a scenario.

Each key names a DOF, a statistic and optionally ``_deg``; its value is the limit a case must
not exceed::

    [criteria]
    roll_std_deg = 2.0      # standard deviation of roll <= 2 deg
    heave_std = 1.0         # m
    pitch_mpm_deg = 4.0     # most probable maximum amplitude of pitch in the run
    heave_max = 2.5         # largest |heave - mean| in the record (time domain only)

DOFs: surge, sway, heave, roll, pitch, yaw (multi-body: ``<body>__roll_std``, body as in the
dataset's DOF labels); statistics: ``mean`` (|mean| <= limit), ``std``, ``max``, ``mpm``.
Translations in m; rotations in rad, or in degrees with ``_deg``. A limit must be a positive
number. The simulator itself ignores this section (``hydro2vessel simulate`` runs the same file).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import Hydro2VesselError

MODES = ("surge", "sway", "heave", "roll", "pitch", "yaw")
ROTATIONS = ("roll", "pitch", "yaw")
# criterion statistic -> result variable
STATISTICS = {"mean": "eta_mean", "std": "eta_std", "max": "eta_max", "mpm": "eta_mpm"}
LABELS = {"eta_mean": "|mean|", "eta_std": "std", "eta_max": "max", "eta_mpm": "most probable maximum"}


@dataclass(kw_only=True, frozen=True)
class Criterion:
    name: str          # the key as written
    dof: str           # DOF label of the dataset (e.g. Roll, body__Roll)
    statistic: str     # results variable (eta_std, ...)
    limit: float       # SI (m, rad)
    given: float       # as written (deg when the key ends in _deg)
    units: str         # units of ``given``

    def describe(self) -> str:
        return f"{self.dof} {LABELS[self.statistic]} <= {self.given:g} {self.units}"


def parse_criteria(section, dofs, origin: str = "scenario") -> list:
    """Criteria of a ``[criteria]`` mapping, checked against the dataset's DOF labels."""
    if section is None:
        return []
    if not isinstance(section, dict):
        raise Hydro2VesselError(f"{origin}: [criteria] must be a table of limits")
    labels = {str(d).lower(): str(d) for d in dofs}
    out = []
    for name, value in section.items():
        parts = name.split("_")
        degrees = parts[-1] == "deg"
        if degrees:
            parts = parts[:-1]
        form = f"DOF_STATISTIC[_deg] with DOF in {', '.join(MODES)} and STATISTIC in {', '.join(STATISTICS)}"
        if len(parts) < 2 or parts[-1] not in STATISTICS:
            raise Hydro2VesselError(f"{origin}: [criteria] {name}: use {form}")
        dof_key = "_".join(parts[:-1]).lower()
        if dof_key not in labels:
            raise Hydro2VesselError(f"{origin}: [criteria] {name}: no DOF {dof_key!r} in the dataset "
                                    f"({', '.join(labels.values())}); use {form}")
        mode = dof_key.rsplit("__", 1)[-1]
        rotation = mode in ROTATIONS
        if degrees and not rotation:
            raise Hydro2VesselError(f"{origin}: [criteria] {name}: _deg applies to rotations only")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                or value <= 0:
            raise Hydro2VesselError(f"{origin}: [criteria] {name} must be a positive number, not {value!r}")
        units = "deg" if degrees else ("rad" if rotation else "m")
        limit = math.radians(value) if degrees else float(value)
        out.append(Criterion(name=name, dof=labels[dof_key], statistic=STATISTICS[parts[-1]], limit=limit,
                             given=float(value), units=units))
    return out
