"""The frequency-dependent matrices of one forward speed, ready for the control-design models.

:func:`coefficients` reads a canonical vessel dataset once and returns :class:`Coefficients`:
M_RB, the hydrodynamic A(omega) and B(omega), the extra mass, damping and stiffness the hydro
code used (VERES additional blocks, external matrices, viscous damping) and the restoring matrix,
all about the dataset's reference point, as plain arrays on the data's frequency grid. Its
:meth:`Coefficients.at` evaluates them at any frequency with MSS's interpolation (pchip); A(0)
(when computed) is a node at omega = 0, and values are held beyond the data band.

Heading-dependent terms (VERES: A, B per heading at U > 0; the viscous roll damping linearised
per heading) are taken at one heading, by default beam seas (pi/2), where the encounter frequency
equals the wave frequency and roll damping matters; the notes say so.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import xarray as xr
from scipy.interpolate import PchipInterpolator

from .. import dataset as dsm
from ..dataset import DIRECTION, INFLUENCED, OMEGA, RADIATING, SPEED
from ..errors import Hydro2VesselError
from ..physics import ADDITIONAL, EXTERNAL

BEAM_SEAS = np.pi / 2


HINTS = {"inertia_matrix": "the mass properties (--particulars when converting)",
         "hydrostatic_stiffness": "the hydrostatics (--particulars when converting)",
         "added_mass": "the radiation coefficients", "radiation_damping": "the radiation coefficients"}


def require(ds: xr.Dataset, names, purpose: str) -> None:
    """Refuse a dataset without the variables ``names`` with a message naming what is missing
    and what ``purpose`` needs them for (the dataset-kind check of the new commands)."""
    missing = [name for name in names if name not in ds]
    if not missing:
        return
    if "time" in ds.dims or not any(name in ds for name in HINTS):
        raise Hydro2VesselError(f"{purpose} needs a vessel dataset (with {', '.join(missing)}); this is "
                                + ("a simulation output" if "time" in ds.dims else "not one")
                                + " (make one with 'hydro2vessel convert')")
    hints = sorted({HINTS.get(name, name) for name in missing})
    raise Hydro2VesselError(f"{purpose} needs a vessel dataset with {', '.join(missing)}, which this one does not "
                            f"have: give {' and '.join(hints)}")


def _speed_index(ds: xr.Dataset, speed_index: int) -> int:
    speeds = ds[SPEED].values
    if not -speeds.size <= speed_index < speeds.size:
        raise Hydro2VesselError(f"speed index {speed_index} outside the dataset's {speeds.size} forward speed(s) "
                                f"{np.round(speeds, 4).tolist()} m/s")
    return int(speed_index) % speeds.size


def heading_index(betas: np.ndarray, heading: float) -> int:
    """Index of the stored heading nearest ``heading`` (rad), periodically."""
    return int(np.argmin(np.abs(np.angle(np.exp(1j * (np.asarray(betas, float) - heading))))))


@dataclass(kw_only=True)
class Coefficients:
    """Matrices of one forward speed about the dataset's reference point (SI; n DOFs, N frequencies).

    ``added_mass``, ``damping``: hydrodynamic A(omega), B(omega) (N, n, n); ``extra_mass``,
    ``extra_damping``, ``stiffness``: A_add + A_ext, B_add + B_ext + B_v and C + C_add + C_ext on
    the same grid. Entries the source did not provide (NaN) are 0, listed in ``missing``.
    """

    dofs: list
    omega: np.ndarray
    rigid_mass: np.ndarray
    added_mass: np.ndarray
    damping: np.ndarray
    extra_mass: np.ndarray
    extra_damping: np.ndarray
    stiffness: np.ndarray
    added_mass_zero: np.ndarray | None
    added_mass_infinite: np.ndarray | None
    damping_infinite: np.ndarray | None
    center_of_gravity: np.ndarray
    reference_point: np.ndarray
    forward_speed: float
    heading: float | None
    missing: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)

    def __post_init__(self):
        nodes = self.omega
        stacks = [self.added_mass, self.damping, self.extra_mass, self.extra_damping, self.stiffness]
        if self.added_mass_zero is not None and self.forward_speed == 0.0 and nodes[0] > 0:
            # A(0) computed: a node at omega = 0 with B(0) = 0 (zero speed), as MSS's WAMIT-style grid
            nodes = np.concatenate([[0.0], nodes])
            first = [self.added_mass_zero, np.zeros_like(self.damping[0])] + [s[0] for s in stacks[2:]]
            stacks = [np.concatenate([f[None], s]) for f, s in zip(first, stacks)]
        self.nodes = nodes
        self._interpolators = [PchipInterpolator(nodes, s, axis=0) if nodes.size > 1 else None for s in stacks]
        self._stacks = stacks

    @property
    def n(self) -> int:
        return len(self.dofs)

    def index(self, dof: str) -> int:
        return self.dofs.index(dof)

    def at(self, w):
        """(A, B, extra mass, extra damping, C) at frequency ``w`` (rad/s; a scalar gives (n, n)
        matrices, an array (len(w), n, n)): pchip on the data grid (A(0) a node when computed),
        the edge values beyond it."""
        w = np.clip(np.asarray(w, float), self.nodes[0], self.nodes[-1])
        return tuple(np.broadcast_to(s[0], w.shape + s.shape[1:]) if f is None else f(w)
                     for f, s in zip(self._interpolators, self._stacks))

    def hydrodynamic(self, w) -> tuple[np.ndarray, np.ndarray]:
        """A(w), B(w) on an array of frequencies (rad/s): (len(w), n, n), held beyond the nodes."""
        return self.at(w)[:2]

    def in_band(self, w: float) -> bool:
        return bool(self.omega[0] <= w <= self.omega[-1])

    def total(self, w):
        """M(w) = M_RB + A + A_extra, B(w) = B + B_extra, C(w) at ``w`` (scalar or array): the
        matrices of the data RAO's impedance (conventions §5.2)."""
        A, B, A_x, B_x, C = self.at(w)
        return self.rigid_mass + A + A_x, B + B_x, C

    def moved(self, point) -> Coefficients:
        """The same coefficients about ``point`` (m from CO, canonical axes): X -> H(-d)^T X H(-d)
        with d = point - reference point (conventions §8.2)."""
        from ..transforms import H_matrix

        d = np.asarray(point, float) - self.reference_point
        H = H_matrix(-d)

        def move(X):
            return None if X is None else H.T @ X @ H

        return Coefficients(dofs=self.dofs, omega=self.omega, rigid_mass=move(self.rigid_mass),
                            added_mass=move(self.added_mass), damping=move(self.damping),
                            extra_mass=move(self.extra_mass), extra_damping=move(self.extra_damping),
                            stiffness=move(self.stiffness), added_mass_zero=move(self.added_mass_zero),
                            added_mass_infinite=move(self.added_mass_infinite),
                            damping_infinite=move(self.damping_infinite), center_of_gravity=self.center_of_gravity,
                            reference_point=np.asarray(point, float), forward_speed=self.forward_speed,
                            heading=self.heading, missing=self.missing, notes=list(self.notes))


def _matrix_stack(ds: xr.Dataset, name: str, speed: int, heading: float | None, omega: np.ndarray,
                  notes: list, missing: dict) -> np.ndarray | None:
    """Variable ``name`` as (N, n, n) on ``omega``: one speed, one heading; NaN entries -> 0."""
    if name not in ds:
        return None
    var = ds[name]
    if SPEED in var.dims:
        var = var.isel({SPEED: speed})
    if DIRECTION in var.dims:
        betas = var[DIRECTION].values
        values = var.transpose(DIRECTION, ...).values
        if np.allclose(values, values[:1], rtol=1e-12, atol=0, equal_nan=True):
            var = var.isel({DIRECTION: 0})
        else:
            k = heading_index(betas, BEAM_SEAS if heading is None else heading)
            var = var.isel({DIRECTION: k})
            notes.append(f"{name} depends on the wave direction: taken at {np.degrees(betas[k]):.1f} deg")
    if OMEGA in var.dims:
        values = var.transpose(OMEGA, INFLUENCED, RADIATING).values.astype(float)
    else:
        values = np.broadcast_to(var.transpose(INFLUENCED, RADIATING).values.astype(float),
                                 (omega.size,) + var.shape[-2:])
    bad = ~np.isfinite(values)
    if bad.any():
        entries = np.nonzero(bad.any(axis=0))
        missing[name] = list(zip(*(i.tolist() for i in entries)))
        values = np.where(bad, 0.0, values)
    return np.array(values)


def _fixed(ds: xr.Dataset, name: str, speed: int) -> np.ndarray | None:
    if name not in ds:
        return None
    var = ds[name]
    if SPEED in var.dims:
        var = var.isel({SPEED: speed})
    values = var.transpose(INFLUENCED, RADIATING).values.astype(float)
    return values if np.isfinite(values).all() else None


def coefficients(ds: xr.Dataset, speed_index: int = 0, heading: float | None = None,
                 purpose: str = "this model", hydrodynamics_only: bool = False) -> Coefficients:
    """The :class:`Coefficients` of forward speed ``speed_index``; heading-dependent terms at
    ``heading`` (rad, canonical wave direction; default beam seas). Rigid-body DOFs of one body.
    ``hydrodynamics_only``: only A and B are needed (M_RB, C and the CG are zero when absent)."""
    needed = ("added_mass", "radiation_damping") if hydrodynamics_only else \
        ("inertia_matrix", "added_mass", "radiation_damping", "hydrostatic_stiffness")
    require(ds, needed, purpose)
    info = dsm.dof_info(ds[INFLUENCED].values)
    if any(d.rigid is None for d in info) or len({d.body for d in info}) > 1:
        raise Hydro2VesselError(f"{purpose} is defined for one rigid body (6 DOFs); this dataset has "
                                f"{len(info)} DOFs: {', '.join(d.label for d in info)}")
    speed = _speed_index(ds, speed_index)
    omega = ds[OMEGA].values.astype(float)
    notes: list = []
    missing: dict = {}

    def stack(name):
        return _matrix_stack(ds, name, speed, heading, omega, notes, missing)

    n = ds.sizes[INFLUENCED]
    zeros = np.zeros((omega.size, n, n))

    def total(names):
        out = zeros.copy()
        for name in names:
            value = stack(name)
            if value is not None:
                out = out + value
        return out

    extra_mass = total((ADDITIONAL["mass"], EXTERNAL["mass"]))
    extra_damping = total((ADDITIONAL["damping"], EXTERNAL["damping"], "viscous_damping"))
    stiffness = total(("hydrostatic_stiffness", ADDITIONAL["stiffness"], EXTERNAL["stiffness"]))
    reference = ds["reference_point"].values.astype(float) if "reference_point" in ds else np.zeros(3)
    rigid = _fixed(ds, "inertia_matrix", speed)
    cg = ds["center_of_gravity"].values.astype(float) if "center_of_gravity" in ds else None
    if hydrodynamics_only:
        rigid = np.zeros((n, n)) if rigid is None else rigid
        cg = reference if cg is None or not np.isfinite(cg).all() else cg
    else:
        if rigid is None:
            raise Hydro2VesselError(f"{purpose}: the inertia matrix has entries not provided (NaN)")
        empty = [d.label for d, m in zip(info, np.diag(rigid)) if not m > 0]
        if empty:
            raise Hydro2VesselError(f"{purpose}: the inertia matrix has no positive mass or inertia in "
                                    f"{', '.join(empty)}; give the radii of gyration with --particulars when converting")
        if cg is None or not np.isfinite(cg).all():
            raise Hydro2VesselError(f"{purpose} needs the centre of gravity (center_of_gravity); give it with "
                                    "--particulars when converting")
    if str(ds.attrs.get("restoring_includes_gravity", "")).lower() == "false" and not hydrodynamics_only:
        notes.append("the restoring matrix excludes the gravity terms (restoring_includes_gravity = false): roll "
                     "and pitch use it as given")
    return Coefficients(dofs=[str(d) for d in ds[INFLUENCED].values], omega=omega, rigid_mass=rigid,
                        added_mass=stack("added_mass"), damping=stack("radiation_damping"), extra_mass=extra_mass,
                        extra_damping=extra_damping, stiffness=stiffness,
                        added_mass_zero=_fixed(ds, "added_mass_zero_frequency", speed),
                        added_mass_infinite=_fixed(ds, "added_mass_infinite_frequency", speed),
                        damping_infinite=_fixed(ds, "radiation_damping_infinite_frequency", speed),
                        center_of_gravity=cg, reference_point=reference, forward_speed=float(ds[SPEED].values[speed]),
                        heading=heading, missing=missing, notes=notes)
