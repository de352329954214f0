"""WAMIT's conventions (``formats/wamit.md``), used by the reader and the writer alike.

* axes x forward, y to port, z up; x(t) = Re{X exp(+i omega t)}; beta in degrees, the propagation
  direction from +x towards +y (port); every body about its XBODY origin, phases relative to the
  incident wave at the global origin;
* files of one case share a stem; which quantity each extension holds (:data:`EXCITATION_FILES`,
  :data:`DRIFT_FILES`);
* the first column is the period (IPEROUT = 1, the default), the frequency (2) or a wavenumber
  (3, 4): :func:`omega_from_per`;
* mode numbering and non-dimensionalisation with the length scale ULEN = L (:class:`Modes`):
  A/(rho L^k), B/(rho omega L^k), C/(rho g L^(k-1)), X/(rho g L^m), Xi L^n, D/(rho g L^(m-1)) with
  k = 3 + p_i + p_j, m = 2 + p_i, n = p_i, and p = 1 for rotations, 0 for translations and
  generalised modes;
* the codes that write WAMIT's files with their own variations: capytaine writes the ``.1`` with I
  and J swapped and its ``.hst`` with k instead of k - 1 (wamit.md P2, P3); HAMS writes the
  excitation with the opposite sign of its imaginary part (P7).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np

from ... import dataset as dsm
from ...errors import ExportError, FormatError
from ...transforms import Z_UP_Y_PORT, SourceConvention

FRAME = SourceConvention("WAMIT", "x forward, y port, z up", Z_UP_Y_PORT, False)
HAMS_FRAME = SourceConvention("HAMS", "x forward, y port, z up", Z_UP_Y_PORT, False)

NUMERIC_EXTENSIONS = (".1", ".2", ".3", ".3fk", ".3sc", ".4", ".7", ".8", ".9", ".hst", ".mmx")
CONTROL_EXTENSIONS = (".cfg", ".pot", ".frc")
EXTENSIONS = (".out",) + NUMERIC_EXTENSIONS + CONTROL_EXTENSIONS
EXCITATION_FILES = {".2": "excitation_force_haskind", ".3": "excitation_force",
                    ".3fk": "Froude_Krylov_force", ".3sc": "diffraction_force"}
DRIFT_FILES = {".7": "mean_drift_force_control_surface", ".8": "mean_drift_force_momentum",
               ".9": "mean_drift_force_pressure"}
DRIFT_PREFERENCE = (".7", ".9", ".8")  # all six modes and robust first; momentum gives 1, 2, 6 only
DRIFT_METHOD = {".7": "control surface", ".8": "momentum conservation", ".9": "pressure integration"}
MOMENTUM_MODES = (0, 1, 5)             # surge, sway, yaw: the rigid modes WAMIT's .8 lists

# the codes whose WAMIT-format files the reader takes, and how each differs from WAMIT's own
SOURCE_CODES = ("wamit", "capytaine", "hams")
SOURCE_NAMES = {"wamit": "WAMIT", "capytaine": "capytaine (WAMIT format)", "hams": "HAMS (WAMIT format)"}
TRANSPOSED_RADIATION = ("capytaine",)   # .1 with I and J swapped (P2)
HST_EXPONENT_OFFSET = {"wamit": -1, "hams": -1, "capytaine": 0}   # .hst scaled by L^(k + offset) (P3)
CONJUGATED_EXCITATION = ("hams",)       # Im of the excitation with the opposite sign (P7)


def omega_from_per(per: np.ndarray, iperout: int, g: float, length: float, depth: float) -> np.ndarray:
    """Angular frequency (rad/s) of the first column's values for IPEROUT = 1 (period, s),
    2 (frequency, rad/s), 3 (infinite-depth wavenumber K L) or 4 (finite-depth wavenumber nu L)."""
    if iperout == 1:
        return 2.0 * np.pi / per
    if iperout == 2:
        return per.astype(float)
    if iperout == 3:
        return np.sqrt(g * per / length)
    if iperout == 4:
        nu = per / length
        return np.sqrt(g * nu * (np.tanh(nu * depth) if np.isfinite(depth) else 1.0))
    raise FormatError(f"IPEROUT={iperout} is not one of 1 (period), 2 (frequency), 3, 4 (wavenumber)")


def period(omega: float) -> float:
    """The first column the writer prints: the period (IPEROUT = 1), s."""
    return 2.0 * np.pi / omega


@dataclass(frozen=True)
class Modes:
    """WAMIT's modes of a case: the mode index I of each DOF over all bodies (6 rigid modes per
    body, then its generalised modes), and what the non-dimensionalisation needs."""

    labels: list[str]
    number: np.ndarray       # WAMIT mode index I (1-based, over all bodies)
    rigid: np.ndarray        # 0..5 for the rigid modes, -1 for generalised modes
    body: np.ndarray         # body index of each mode
    solved: np.ndarray       # IMODE of the .pot (generalised modes: always solved)

    @property
    def length_power(self) -> np.ndarray:
        """p: 1 for rotations, 0 for translations and generalised modes."""
        return ((self.rigid >= 3) & (self.rigid <= 5)).astype(int)

    @property
    def nbody(self) -> int:
        return int(self.body.max()) + 1 if self.body.size else 0

    def pair_exponent(self) -> np.ndarray:
        """k = 3 + p_i + p_j of the mode pairs (added mass, damping; the restoring takes k - 1)."""
        power = self.length_power
        return 3 + power[:, None] + power[None, :]

    @classmethod
    def of_case(cls, names: list[str], newmds: list[int], imodes: list[tuple]) -> Modes:
        """The modes of a case with these bodies, NEWMDS generalised modes and IMODE flags."""
        nbody = len(names)
        labels = dsm.dof_labels(names if nbody > 1 else None, [6 + n for n in newmds])
        rigid, solved, body = [], [], []
        for b in range(nbody):
            for k in range(6 + newmds[b]):
                rigid.append(k if k < 6 else -1)
                solved.append(bool(imodes[b][k]) if k < 6 else True)
                body.append(b)
        return cls(labels, np.arange(1, len(labels) + 1), np.array(rigid), np.array(body), np.array(solved))

    @classmethod
    def of_dataset(cls, ds) -> Modes:
        """The modes of a canonical dataset's DOFs (rigid modes only: WAMIT's numeric files do
        not say which generalised modes they hold)."""
        info = dsm.dof_info(ds[dsm.INFLUENCED].values)
        if any(d.rigid is None for d in info):
            raise ExportError("generalised modes cannot be written: WAMIT's numeric files do not say which modes "
                              "they are (that needs the .cfg NEWMDS) nor how they scale")
        return cls([d.label for d in info], np.array([6 * d.body_index + cast(int, d.rigid) + 1 for d in info]),
                   np.array([d.rigid for d in info]), np.array([d.body_index for d in info]),
                   np.ones(len(info), bool))
