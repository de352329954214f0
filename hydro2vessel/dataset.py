"""The canonical vessel dataset: names, dimensions, units and global attributes.

One registry (:data:`VARIABLES`) says, for every variable hydro2vessel knows, what it is
(``kind``), its core dimensions and its units. Transforms, I/O, validation and ``info`` all work
from this table, so a new quantity is added in one place.

Frame (``docs/conventions.md``): body axes x forward, y starboard, z down; time
convention x(t) = Re{X exp(+i omega t)}; wave direction = propagation direction from +x towards
+y; SI units, radians; matrices X[i, j] = force in DOF i per unit motion of DOF j.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from collections.abc import Iterable, Mapping, Sequence

import numpy as np
import xarray as xr

from ._version import __version__

RIGID_DOFS = ("Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw")
SPACE = ("x", "y", "z")
BODY_SEPARATOR = "__"

# Dimension names (capytaine's where they exist).
OMEGA = "omega"
DIRECTION = "wave_direction"
SPEED = "forward_speed"
INFLUENCED = "influenced_dof"
RADIATING = "radiating_dof"
SPACE_DIM = "space_coordinate"
BODY = "body"
PEAK = "peak_frequency"  # of the weighting spectrum of the manoeuvring model's A_eq, B_eq

MATRIX = (INFLUENCED, RADIATING)
FREQ_MATRIX = (SPEED, OMEGA, INFLUENCED, RADIATING)
SPEED_MATRIX = (SPEED, INFLUENCED, RADIATING)
FORCE = (SPEED, OMEGA, DIRECTION, INFLUENCED)
MOTION = (SPEED, OMEGA, DIRECTION, RADIATING)

UNITS_BY_BLOCK = {
    "mass": "translation-translation kg; translation-rotation kg m; rotation-rotation kg m2",
    "damping": "translation-translation N s/m; translation-rotation N s; rotation-rotation N m s/rad",
    "stiffness": "translation-translation N/m; translation-rotation N/rad or N m/m; rotation-rotation N m/rad",
    "force": "translations N/m; rotations N m/m",
    "motion": "translations m/m; rotations rad/m",
    "drift": "translations N/m2; rotations N m/m2",
}


@dataclass(frozen=True)
class VarSpec:
    """What a variable is.

    kind:
      ``matrix``   force-per-motion matrix over (influenced_dof, radiating_dof);
      ``force``    force/moment vector over influenced_dof (complex RAO or real drift);
      ``motion``   motion vector over radiating_dof (complex RAO);
      ``position`` point over space_coordinate, m, relative to CO, canonical axes;
      ``other``    anything the transforms leave alone (scalars, magnitudes, labels).
    """

    kind: str
    long_name: str
    units: str
    dims: tuple[str, ...] = ()
    complex: bool = False
    block: str | None = None  # key of UNITS_BY_BLOCK
    optional_dims: tuple[str, ...] = ()  # extra dimensions the variable may carry


VARIABLES: dict[str, VarSpec] = {
    # rigid-body and hydrostatics
    "inertia_matrix": VarSpec("matrix", "rigid-body mass matrix M_RB about the reference point",
                              "SI (see units_by_block)", MATRIX, block="mass"),
    "hydrostatic_stiffness": VarSpec("matrix", "hydrostatic and gravitational restoring matrix C",
                                     "SI (see units_by_block)", MATRIX, block="stiffness"),
    # radiation
    "added_mass": VarSpec("matrix", "added mass A(omega)", "SI (see units_by_block)", FREQ_MATRIX,
                          block="mass", optional_dims=(DIRECTION,)),
    "radiation_damping": VarSpec("matrix", "potential (radiation) damping B(omega)",
                                 "SI (see units_by_block)", FREQ_MATRIX, block="damping",
                                 optional_dims=(DIRECTION,)),
    "added_mass_zero_frequency": VarSpec("matrix", "zero-frequency added mass A(0)",
                                         "SI (see units_by_block)", SPEED_MATRIX, block="mass"),
    "added_mass_infinite_frequency": VarSpec("matrix", "infinite-frequency added mass A(inf)",
                                             "SI (see units_by_block)", SPEED_MATRIX, block="mass"),
    "radiation_damping_infinite_frequency": VarSpec(
        "matrix", "infinite-frequency radiation damping B(inf) (forward speed)",
        "SI (see units_by_block)", SPEED_MATRIX, block="damping"),
    "radiation_restoring": VarSpec(
        "matrix", "radiation restoring E_U: the 1/s term of the radiation impedance (forward speed; 0 at rest)",
        "SI (see units_by_block)", SPEED_MATRIX, block="stiffness"),
    "added_mass_additional": VarSpec("matrix", "additional added mass (VERES version 2 block)",
                                     "SI (see units_by_block)", FREQ_MATRIX, block="mass",
                                     optional_dims=(DIRECTION,)),
    "radiation_damping_additional": VarSpec("matrix", "additional damping (VERES version 2 block)",
                                            "SI (see units_by_block)", FREQ_MATRIX, block="damping",
                                            optional_dims=(DIRECTION,)),
    "hydrostatic_stiffness_additional": VarSpec("matrix", "additional restoring (VERES version 2 block)",
                                                "SI (see units_by_block)", FREQ_MATRIX,
                                                block="stiffness", optional_dims=(DIRECTION,)),
    "viscous_damping": VarSpec("matrix", "linear viscous damping B_v (user or completion step)",
                               "SI (see units_by_block)", MATRIX, block="damping",
                               optional_dims=(SPEED, OMEGA)),
    # External matrices the source code used in its own motion RAOs (WAMIT .frc alternative 2;
    # VERES's linearised viscous roll damping). The frequency-domain RAO solve always adds them.
    "external_mass": VarSpec("matrix", "external mass matrix used by the source code",
                             "SI (see units_by_block)", MATRIX, block="mass",
                             optional_dims=(SPEED, OMEGA, DIRECTION)),
    "external_damping": VarSpec("matrix", "external linear damping used by the source code",
                                "SI (see units_by_block)", MATRIX, block="damping",
                                optional_dims=(SPEED, OMEGA, DIRECTION)),
    "external_stiffness": VarSpec("matrix", "external stiffness used by the source code",
                                  "SI (see units_by_block)", MATRIX, block="stiffness",
                                  optional_dims=(SPEED, OMEGA, DIRECTION)),
    # manoeuvring model (control.maneuvering): constant matrices weighted by a wave spectrum
    "added_mass_equivalent": VarSpec("matrix", "equivalent constant added mass A_eq = int A(omega) S_N(omega) "
                                     "d omega (manoeuvring model)", "SI (see units_by_block)",
                                     (SPEED, PEAK, INFLUENCED, RADIATING), block="mass"),
    "radiation_damping_equivalent": VarSpec("matrix", "equivalent constant potential damping B_eq = int B(omega) "
                                            "S_N(omega) d omega (manoeuvring model)", "SI (see units_by_block)",
                                            (SPEED, PEAK, INFLUENCED, RADIATING), block="damping"),
    # wave loads and responses
    "excitation_force": VarSpec("force", "first-order wave excitation force per unit wave amplitude",
                                "SI (see units_by_block)", FORCE, complex=True, block="force"),
    "Froude_Krylov_force": VarSpec("force", "Froude-Krylov part of the excitation force",
                                   "SI (see units_by_block)", FORCE, complex=True, block="force"),
    "diffraction_force": VarSpec("force", "diffraction (scattering) part of the excitation force",
                                 "SI (see units_by_block)", FORCE, complex=True, block="force"),
    "excitation_force_haskind": VarSpec("force", "excitation force from the Haskind relations",
                                        "SI (see units_by_block)", FORCE, complex=True, block="force"),
    "motion_rao": VarSpec("motion", "motion response amplitude operator per unit wave amplitude",
                          "SI (see units_by_block)", MOTION, complex=True, block="motion"),
    "mean_drift_force": VarSpec("force", "mean wave drift force per unit wave amplitude squared",
                                "SI (see units_by_block)", FORCE, block="drift"),
    "mean_drift_force_momentum": VarSpec("force", "mean drift force, momentum conservation (far field)",
                                         "SI (see units_by_block)", FORCE, block="drift"),
    "mean_drift_force_pressure": VarSpec("force", "mean drift force, pressure integration",
                                         "SI (see units_by_block)", FORCE, block="drift"),
    "mean_drift_force_control_surface": VarSpec("force", "mean drift force, control surface",
                                                "SI (see units_by_block)", FORCE, block="drift"),
    "mean_drift_force_pressure_alternative_moments": VarSpec(
        "force", "mean drift moments, pressure integration, WAMIT modes -4..-6 (a second set of moments; "
        "WAMIT's definition unverified), with the method's own forces", "SI (see units_by_block)", FORCE,
        block="drift"),
    "mean_drift_force_control_surface_alternative_moments": VarSpec(
        "force", "mean drift moments, control surface, WAMIT modes -4..-6 (a second set of moments; "
        "WAMIT's definition unverified), with the method's own forces", "SI (see units_by_block)", FORCE,
        block="drift"),
    "diffraction_force_without_speed_terms": VarSpec(
        "force", "diffraction part of the excitation force without the forward-speed terms (VERES .re8 "
        "9-number variant)", "SI (see units_by_block)", FORCE, complex=True, block="force"),
    "mean_drift_force_seaway_r1": VarSpec(
        "force", "first of the two surge added-resistance numbers R1 of the ShipX SEAWAY export (split "
        "guessed: motion-induced part); other DOFs NaN", "SI (see units_by_block)", FORCE, block="drift"),
    "mean_drift_force_seaway_r2": VarSpec(
        "force", "second of the two surge added-resistance numbers R2 of the ShipX SEAWAY export (split "
        "guessed: reflection part); other DOFs NaN", "SI (see units_by_block)", FORCE, block="drift"),
    # viscous roll damping of strip-theory codes (VERES .re7 roll line); roll-roll scalars about the
    # x axis through the reference point, unchanged by the frame and reference-point transforms
    "roll_damping_linear": VarSpec("other", "linear viscous roll damping (VERES VISCDL)", "N m s rad-1",
                                   (SPEED, OMEGA, DIRECTION)),
    "roll_damping_quadratic": VarSpec("other", "quadratic viscous roll damping coefficient (VERES VISCDN)",
                                      "N m s2 rad-2", (SPEED, OMEGA, DIRECTION)),
    "roll_damping_equivalent_linear": VarSpec(
        "other", "equivalent linear value of the quadratic roll damping at the source's linearisation "
        "amplitude (VERES VISCDNL)", "N m s rad-1", (SPEED, OMEGA, DIRECTION)),
    "roll_damping_wave_amplitude": VarSpec(
        "other", "wave amplitude at which the source linearised the quadratic roll damping "
        "(recovered: VISCDNL / ((8/(3 pi)) omega |roll RAO| VISCDN), median)", "m", (SPEED,)),
    "sinkage": VarSpec("other", "sinkage at this forward speed (source sign convention)", "m", (SPEED,)),
    "trim": VarSpec("other", "trim at this forward speed, positive by the stern (bow up)", "rad", (SPEED,)),
    # positions (relative to CO, canonical axes)
    "center_of_gravity": VarSpec("position", "centre of gravity relative to CO", "m", (SPACE_DIM,)),
    "center_of_buoyancy": VarSpec("position", "centre of buoyancy relative to CO", "m", (SPACE_DIM,)),
    "reference_point": VarSpec("position", "reference point of matrices, forces and motions, relative to CO",
                               "m", (SPACE_DIM,)),
    "source_reference_point": VarSpec("position", "the source's own reference point of each forward speed "
                                      "(e.g. VERES XMTN, ZMTN), relative to CO", "m", (SPACE_DIM,),
                                      optional_dims=(SPEED,)),
    "phase_reference_point": VarSpec("position", "horizontal point whose incident-wave elevation is the "
                                     "phase reference, relative to CO", "m", (SPACE_DIM,)),
    "radii_of_gyration": VarSpec("other", "radii of gyration about the centre of gravity", "m", (SPACE_DIM,)),
    # scalars
    "rho": VarSpec("other", "water density", "kg m-3"),
    "g": VarSpec("other", "acceleration of gravity", "m s-2"),
    "water_depth": VarSpec("other", "water depth (inf = deep water)", "m"),
    "mass": VarSpec("other", "vessel mass", "kg"),
    "displacement_volume": VarSpec("other", "displaced volume", "m3"),
    "Lpp": VarSpec("other", "length between perpendiculars", "m"),
    "beam": VarSpec("other", "beam", "m"),
    "draught": VarSpec("other", "draught at CO", "m"),
}

COORD_ATTRS = {
    OMEGA: {"long_name": "wave (absolute) frequency", "units": "rad s-1"},
    DIRECTION: {"long_name": "wave propagation direction from +x towards +y (starboard); "
                             "pi = head seas", "units": "rad"},
    SPEED: {"long_name": "forward speed along +x", "units": "m s-1"},
    INFLUENCED: {"long_name": "influenced degree of freedom (force)"},
    RADIATING: {"long_name": "radiating degree of freedom (motion)"},
    SPACE_DIM: {"long_name": "body axes: x forward, y starboard, z down"},
    BODY: {"long_name": "body name"},
    PEAK: {"long_name": "peak frequency of the weighting wave spectrum", "units": "rad s-1"},
    "encounter_omega": {"long_name": "encounter frequency omega - k U cos(beta) (signed)",
                        "units": "rad s-1"},
}

CANONICAL_ATTRS = {
    "Conventions": "CF-1.10 hydro2vessel-1",
    "coordinate_system": "body: x forward, y starboard, z down (Fossen/MSS)",
    "earth_frame": "NED",
    "euler_convention": "zyx",
    "time_convention": "x(t) = Re{X exp(+i omega t)}",
    "phase_convention": "lead, relative to incident wave elevation at phase_reference_point",
    "wave_elevation_positive": "up",
    "wave_direction_convention": "propagation direction from +x towards +y; 0 following, "
                                 "pi/2 towards starboard, pi head",
    "angle_units": "rad",
    "rao_normalisation": "per unit wave amplitude",
    "drift_normalisation": "per unit wave amplitude squared, signed",
    "frequency_type": "wave",
    "complex_encoding": "re_im_dimension",
}

HULL_ORIGIN_CO = "CO: Lpp/2 forward of AP, centre line, still waterline"


# ---------------------------------------------------------------------------------------------
# DOF labels
# ---------------------------------------------------------------------------------------------
def dof_labels(bodies: Sequence[str] | None = None, modes_per_body: Sequence[int] | None = None) -> list[str]:
    """DOF labels: ``Surge..Yaw`` for one body, ``<body>__Surge`` for several; generalised
    modes ``mode7``, ``mode8`` ... after the rigid modes of their body."""
    bodies = list(bodies or [None])
    modes_per_body = list(modes_per_body or [6] * len(bodies))
    labels = []
    for body, nmodes in zip(bodies, modes_per_body):
        names = list(RIGID_DOFS) + [f"mode{k}" for k in range(7, nmodes + 1)]
        names = names[:nmodes]
        labels += [f"{body}{BODY_SEPARATOR}{n}" if len(bodies) > 1 else n for n in names]
    return labels


@dataclass(frozen=True)
class Dof:
    label: str
    body: str | None      # None for single-body datasets
    body_index: int
    mode: str             # 'Surge' ... or 'modeN'
    rigid: int | None     # 0..5 for rigid modes, None for generalised modes


def dof_info(labels: Iterable[str]) -> list[Dof]:
    """Split DOF labels into body and mode (splitting on the last ``__``)."""
    out, bodies = [], []
    for label in labels:
        label = str(label)
        if BODY_SEPARATOR in label:
            body, mode = label.rsplit(BODY_SEPARATOR, 1)
        else:
            body, mode = None, label
        if body not in bodies:
            bodies.append(body)
        rigid = RIGID_DOFS.index(mode) if mode in RIGID_DOFS else None
        out.append(Dof(label, body, bodies.index(body), mode, rigid))
    return out


def body_names(ds: xr.Dataset) -> list[str | None]:
    if BODY in ds.dims:
        return [str(b) for b in ds[BODY].values]
    return [None]


# ---------------------------------------------------------------------------------------------
# construction
# ---------------------------------------------------------------------------------------------
def _is_number(value) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


def _as_attr(value):
    """A value netCDF stores and gives back unchanged: str, number or float array."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "none"
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, (list, tuple, np.ndarray)):
        if len(value) and all(_is_number(v) for v in np.ravel(np.asarray(value, dtype=object))):
            return np.asarray(value, dtype=float)
        return json.dumps(np.asarray(value, dtype=object).tolist() if isinstance(value, np.ndarray) else list(value))
    if isinstance(value, dict):
        return json.dumps(value)
    return value


def set_attrs(obj, **attrs):
    """Set attributes on a Dataset or DataArray, converted to netCDF-safe types.

    The attribute dict is replaced, not mutated: xarray's ``isel``/``sel`` results share their
    parent's dict, and an edit must not leak into the parent."""
    obj.attrs = {**obj.attrs, **{key: _as_attr(value) for key, value in attrs.items()}}
    return obj


def variable_attrs(name: str) -> dict:
    spec = VARIABLES.get(name)
    if spec is None:
        return {}
    attrs = {"long_name": spec.long_name, "units": spec.units}
    if spec.block:
        attrs["units_by_block"] = UNITS_BY_BLOCK[spec.block]
    return attrs


def build_dataset(*, omega, wave_direction, forward_speed, dofs: Sequence[str],
                  data: Mapping[str, object], attrs: Mapping[str, object] | None = None,
                  bodies: Sequence[str] | None = None) -> xr.Dataset:
    """Assemble a dataset from numpy arrays.

    ``data[name]`` is either an array whose shape matches the registry dims of ``name`` (with a
    leading ``body`` dimension added automatically for per-body positions/scalars when ``bodies``
    has more than one entry), or a ``(dims, array)`` tuple. Units and long names come from the
    registry. Nothing is converted: the caller passes values in whatever frame it states in
    ``attrs``.
    """
    coords = {
        SPEED: (SPEED, np.atleast_1d(np.asarray(forward_speed, float)), COORD_ATTRS[SPEED]),
        OMEGA: (OMEGA, np.asarray(omega, float), COORD_ATTRS[OMEGA]),
        DIRECTION: (DIRECTION, np.asarray(wave_direction, float), COORD_ATTRS[DIRECTION]),
        INFLUENCED: (INFLUENCED, np.asarray(list(dofs), dtype=object), COORD_ATTRS[INFLUENCED]),
        RADIATING: (RADIATING, np.asarray(list(dofs), dtype=object), COORD_ATTRS[RADIATING]),
        SPACE_DIM: (SPACE_DIM, np.asarray(SPACE, dtype=object), COORD_ATTRS[SPACE_DIM]),
    }
    multi = bodies is not None and len(bodies) > 1
    if multi:
        coords[BODY] = (BODY, np.asarray(list(bodies), dtype=object), COORD_ATTRS[BODY])
    variables = {}
    for name, value in data.items():
        if value is None:
            continue
        if isinstance(value, tuple):
            dims, array = value
        else:
            spec = VARIABLES.get(name)
            if spec is None:
                raise KeyError(f"variable {name!r} is not in the registry; pass (dims, array)")
            dims, array = spec.dims, value
            if multi and spec.kind in ("position", "other") and name in PER_BODY:
                dims = (BODY,) + tuple(dims)
        array = np.asarray(array)
        if array.ndim != len(dims):
            raise ValueError(f"{name}: array of shape {array.shape} does not match dims {dims}")
        variables[name] = xr.Variable(dims, array, variable_attrs(name))
    ds = xr.Dataset(variables, coords={k: xr.Variable(*v) for k, v in coords.items()})
    set_attrs(ds, hydro2vessel_version=__version__, **(attrs or {}))
    return ds


# Per-body quantities get a leading body dimension in multi-body datasets.
PER_BODY = {"center_of_gravity", "center_of_buoyancy", "reference_point", "radii_of_gyration",
            "mass", "displacement_volume"}


def set_position_attrs(ds: xr.Dataset, reference_point_name: str) -> xr.Dataset:
    """Copy the stored points into the global attributes (§12): the reference point (the first
    body's for several bodies) with its name, the phase reference point, CG and CB."""
    return set_attrs(ds, reference_point_name=reference_point_name,
                     reference_point=np.asarray(ds["reference_point"].values, float).reshape(-1, 3)[0],
                     phase_reference_point=ds["phase_reference_point"].values.astype(float),
                     **{key: np.asarray(ds[key].values, float).ravel()
                        for key in ("center_of_gravity", "center_of_buoyancy") if key in ds})


# ---------------------------------------------------------------------------------------------
# history and provenance
# ---------------------------------------------------------------------------------------------
def add_history(ds: xr.Dataset, line: str) -> None:
    """Append one line to the ``history`` attribute (one line per transformation)."""
    previous = ds.attrs.get("history", "")
    ds.attrs = {**ds.attrs, "history": (previous + "\n" if previous else "") + line}


def record_step(ds: xr.Dataset, attr: str, step: dict) -> None:
    """Append a JSON record to a list-valued attribute (e.g. ``completion_steps``)."""
    steps = json.loads(ds.attrs.get(attr, "[]"))
    steps.append(step)
    ds.attrs = {**ds.attrs, attr: json.dumps(steps)}


def get_json_attr(ds: xr.Dataset, attr: str, default=None):
    text = ds.attrs.get(attr)
    if text is None:
        return default
    try:
        return json.loads(text)
    except (TypeError, ValueError):
        return default


def file_record(path) -> dict:
    """``{"path": ..., "sha256": ...}`` for the ``source_files`` attribute."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for chunk in iter(lambda: handle.read(1 << 20), b""):
            digest.update(chunk)
    return {"path": os.path.basename(os.fspath(path)), "sha256": digest.hexdigest()}


def is_complex_var(ds: xr.Dataset, name: str) -> bool:
    return np.iscomplexobj(ds[name].values)


def variables_of_kind(ds: xr.Dataset, kind: str) -> list[str]:
    return [n for n in ds.data_vars if n in VARIABLES and VARIABLES[n].kind == kind]
