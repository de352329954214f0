"""The ShipX SEAWAY export ``.swy`` ("INPUT DATA FOR SEAWAY PROGRAM", ``formats/seaway.md``).

ShipX writes this file next to the VERES results of a run. It holds, per speed, heading and wave
frequency, two surge added-resistance numbers R1, R2 and the motion transfer functions, in the
VERES conventions (x aft, y starboard, z up; e^{+i omega t}; heading 0 = head sea; m/m and rad/m;
about the VERES motion reference point, which the file does not state). Its pitch and roll differ
from VERES's own ``.re1`` by a few per cent (seaway.md §2), so the VERES files are preferred when
they are present; reading a ``.swy`` always warns.

Conventions and what selects them:

* axes, time convention, headings, units: VERES's (verified on the fixture: no option);
* motion reference point: not in the file. ``motion_reference=(XMTN, ZMTN)`` (m, VERES coordinates:
  x from Lpp/2 positive aft, z above the baseline); default (LCG, T), i.e. the CG's longitudinal
  position in the waterline, which is ShipX's default and the fixture's (verified);
* the 3-number speed line: taken as speed, sinkage, trim (a guess; only the speed is used, the
  fixture has zeros);
* R1 + R2 = the non-dimensional surge added resistance F1' of the ``.re2`` (verified to 1.6 %),
  scaled by rho g B^2/Lpp; R1, R2 are stored separately as ``mean_drift_force_seaway_r1``/``_r2``
  (their split into a motion-induced and a reflection part is a guess);
* line 10 (C_B, C_W, C_M), line 9's ZG (CG height above the waterline) and line 11 (two x
  positions, probably AP and FP from AP: a guess) become attributes; VCG = T + ZG.

A ``.hyd`` data check with the same name stem is read too (mass, CB, radii of gyration).
Journée's own SEAWAY listing (Delft) is a different, undocumented text format and is not read.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import TextIO, cast

import numpy as np

from ... import dataset as dsm
from ...errors import FormatError, Hydro2VesselError
from . import reader as veres
from .._text import open_text
from ..assemble import assemble
from ..case import NO_POINT, SourceBody, SourceCase
from .conventions import FRAME, co_in_source, point
from .reader import TransferFile, parse_transfer

KINDS = ("swy", "hyd")


class SeawayWarning(UserWarning):
    """The .swy motions are not VERES's own RAOs."""


def parse_swy(stream: TextIO) -> TransferFile:
    """The motion block (VERES axes; speed lines with 3 columns) and, in ``resistance``, R1 R2
    (NV, NH, NF, 2)."""
    return parse_transfer(stream, "swy")


def can_read(path) -> bool:
    """True for a ``.swy`` file (by its title line) or a folder holding one."""
    try:
        files = veres.case_files(path, KINDS)
    except (OSError, Hydro2VesselError, TypeError):
        return False
    return "swy" in files


def case_paths(path) -> list[Path]:
    """The .swy (and .hyd) files the reader consumes."""
    return list(veres.case_files(path, KINDS).values())


def open_case(path, *, motion_reference=None, water_depth: float = np.inf) -> SourceCase:
    """Read a ShipX ``.swy`` export (VERES's frame, about its motion reference point).

    ``motion_reference``: (XMTN, ZMTN) m in VERES coordinates; default (LCG, T) (see the module
    docstring). ``water_depth``: m, default deep water (the file does not say).
    """
    files = veres.case_files(path, KINDS)
    if "swy" not in files:
        raise FormatError(f"{path}: no .swy file (title 'INPUT DATA FOR SEAWAY PROGRAM')")
    with open_text(files["swy"]) as handle:
        motions = parse_swy(handle)
    hyd = veres.parse_file(files["hyd"], "hyd") if "hyd" in files else None
    head = motions.header
    notes = _warn_deviation(files, path)
    if hyd is not None:
        veres._check_hyd(hyd, head, files["swy"].name)
    hydv = hyd.values if hyd else {}
    if motion_reference is None:
        xm, zm = cast(float, head.lcg), head.draught   # a .swy header always has its LCG ZG line
        notes.append(f"motion reference point not in the .swy: (LCG, waterline) = ({xm:.6g}, {zm:.6g}) m in VERES "
                     "coordinates assumed (ShipX's default; option motion_reference)")
    else:
        xm, zm = (float(v) for v in motion_reference)
        notes.append(f"motion reference point (XMTN, ZMTN) = ({xm:.6g}, {zm:.6g}) m (VERES coordinates) as given")
    if not np.isfinite(water_depth):
        notes.append("water depth: not in the .swy; deep water assumed")
    order = np.argsort(motions.omega)
    nv = motions.values.shape[0]
    mass = hydv["displacement"]["used"] * 1000.0 if "displacement" in hydv else np.nan
    body = SourceBody(
        name="ship", reference_point=point(xm, zm),
        center_of_gravity=point(cast(float, head.lcg), cast(float, head.vcg)),
        center_of_buoyancy=point(head.lpp / 2.0 - hydv["LCB"]["used"], hydv["KB"]["used"])
        if "LCB" in hydv and "KB" in hydv else NO_POINT, mass=mass,
        displacement_volume=mass / head.rho if np.isfinite(mass) else np.nan,
        radii_of_gyration=np.array([hydv[k]["used"] for k in ("r44", "r55", "r66")])
        if all(k in hydv for k in ("r44", "r55", "r66")) else np.full(3, np.nan))
    speed_lines = np.column_stack([motions.speed_lines[:, :3], np.full((nv, 2), [xm, zm])])
    return SourceCase(
        source_code="ShipX (SEAWAY export)", source_version="unknown (the .swy has no version string)",
        source_files=[dsm.file_record(p) for p in files.values()], frame=FRAME,
        co_in_source=co_in_source(head.draught), omega=motions.omega[order],
        wave_direction=np.radians(motions.headings_deg), dofs=dsm.dof_labels(modes_per_body=[head.ndof]),
        bodies=[body], data={"Lpp": head.lpp, "beam": head.beam, "draught": head.draught, "rho": head.rho,
                             "g": head.g, "water_depth": water_depth},
        speeds=veres.speed_blocks(speed_lines, np.tile(body.reference_point, (nv, 1)), _speed_data(motions, order)),
        hull_origin_definition=dsm.HULL_ORIGIN_CO, hull_symmetry="xz", attrs=_attrs(head), notes=notes,
        reference_point_name="VERES motion reference point (assumed, see history)")


def read(path, **options):
    """:func:`open_case`, assembled: canonical, at the motion reference point."""
    return assemble(open_case(path, **options))


def _warn_deviation(files: dict, path) -> list[str]:
    siblings = _veres_siblings(files["swy"]) if not isinstance(path, (list, tuple)) else []
    advice = (f"; the VERES files of the same run are next to it ({', '.join(p.name for p in siblings)}): "
              "read those instead") if siblings else ""
    warnings.warn(f"{files['swy']}: the SEAWAY export's pitch and roll deviate by a few per cent from VERES's own "
                  f"RAOs (formats/seaway.md §2){advice}", SeawayWarning, stacklevel=4)
    return ["motions from the ShipX SEAWAY export: pitch and roll deviate by a few per cent from VERES's .re1 "
            "(seaway.md §2)"]


def _speed_data(motions: TransferFile, order) -> list[dict]:
    """Per speed: the motion RAOs and the drift R1 + R2 (surge; R1, R2 kept apart), dimensional."""
    head = motions.header
    scale = head.rho * head.g * head.beam**2 / head.lpp
    out = []
    for v in range(motions.values.shape[0]):
        R = cast(np.ndarray, motions.resistance)[v][:, order]                               # (NH, NF, 2)
        parts = []
        for values in (R[..., 0], R[..., 1], R[..., 0] + R[..., 1]):
            D = np.full((order.size, motions.headings_deg.size, head.ndof), np.nan)
            D[..., 0] = values.T * scale
            parts.append(D[None])
        out.append({"motion_rao": np.transpose(motions.values[v][:, order], (1, 0, 2))[None],
                    "mean_drift_force": parts[2], "mean_drift_force_seaway_r1": parts[0],
                    "mean_drift_force_seaway_r2": parts[1]})
    return out


def _attrs(head) -> dict:
    return {
        "swy_title": head.title, "veres_run": head.text,
        "swy_block_coefficient": head.extra["CB"], "swy_waterplane_coefficient": head.extra["CW"],
        "swy_midship_coefficient": head.extra["CM"], "swy_ZG": head.extra["ZG"],
        "swy_line11": np.asarray(head.extra["line11"], float),
        "hull_symmetry_basis": "strip theory (ShipX) models port/starboard-symmetric hulls",
        "mean_drift_force_source": "ShipX SEAWAY export: surge added resistance R1 + R2 x rho g B^2/Lpp "
                                   "(surge only; matches the .re2 F1 to about 1.6 %)",
        "strip_theory": "true",
    }


def _veres_siblings(swy: Path) -> list[Path]:
    out = []
    for item in sorted(swy.parent.iterdir()):
        if item.is_file() and veres._stem(item) == veres._stem(swy) and veres.identify(item) in ("re1", "re7", "re8"):
            out.append(item)
    return out
