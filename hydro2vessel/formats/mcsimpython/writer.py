"""MCSimPython's vessel files: ``vessel_json.json`` and ``vesselABC_json.json`` (docs/exports.md §3).

MCSimPython (NTNU's Python successor of MSS's simulators) reads two JSON files: the vessel file
(``WaveLoad`` takes ``freqs``, ``headings``, ``forceRAO`` and ``driftfrc``; the vessel classes
``MRB``, ``A``, ``B``, ``C``, ``Bv``) and the fluid-memory file (``FluidMemory`` takes ``Ar``,
``Br``, ``Cr``; ``CSAD_DP_Seakeeping`` takes ``MRB``, ``MA``, ``G``). The layout is MSS's
``vessel``/``vesselABC`` structures as JSON, so this writer builds those with the MSS writer
(CO, 36 headings 0:10:350 deg, canonical axes, SI, radians) and changes only what MCSimPython
reads differently:

* **RAO phase** (:func:`mcsim_phase`): ``WaveLoad`` computes ``amp cos(w t - k.r - eps - phase)``
  against the wave ``cos(w t - k.r - eps)``, so its phase is a *lag*; the canonical phase is a
  lead. The phases are unwrapped along frequency, because ``WaveLoad`` interpolates them
  linearly in frequency.
* **frequency grid**: ``WaveLoad`` interpolates ``forceRAO`` over ``freqs``, so ``freqs``, ``A``,
  ``B`` and ``C`` share one grid (no MSS zero or 10 rad/s slot; A(inf) is the fluid-memory file's
  ``MA``): the data frequencies with ``refine - 1`` points between each pair, interpolated in
  Re/Im as the simulator does (:func:`refined`). ``WaveLoad`` interpolates amplitude and phase, which
  between the data points of a ship (10 % apart) gives up to 10 % more force than Re/Im where the
  phase turns fast; on the finer grid the two agree.
* **arrays**: ``forceRAO``/``motionRAO``/``driftfrc`` ``amp`` (and ``phase``) are one 4-D array
  (DOF, frequency, heading, speed); ``driftfrc`` rows are surge, sway, yaw (MSS's three drift
  cells, which ``WaveLoad`` moves to DOFs 1, 2, 6), rows 4-6 zero; ``Bv`` is one 6 x 6 matrix.
* **fluid memory**: the 36 couplings as flat lists in row-major order (index 6 i + k: force i,
  velocity k, as ``FluidMemory.integrate`` reads them); ``Br`` and ``Cr`` as vectors, ``Dr`` the
  scalar 0; a coupling without data the scalar 0 and one never modelled ``[]`` (both skipped).

``FluidMemory`` integrates with forward Euler: its time step must stay below
``euler_time_step_limit`` (recorded in the fluid-memory file) or the memory diverges.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import xarray as xr

from ..._version import __version__
from ...dataset import INFLUENCED, OMEGA, RADIATING, SPEED
from ...errors import ExportError
from ...io import write_text_atomic
from ..base import ExportWarning, Option, require_canonical
from ..mss import writer as mss

NAME = "mcsimpython"
DESCRIPTION = "MCSimPython's vessel_json.json and vesselABC_json.json"
EXTENSIONS = (".json",)
OPTIONS = (
    Option("abc_path", None, "also write the fluid-memory file (vesselABC_json.json); needs a fitted dataset", "path",
           cli="--abc", suffix=".json"),
    Option("name", None, "main.name [default: the dataset's vessel_name]", str),
    Option("speed_index", 0, "forward speed (index) of the fluid-memory model", int),
    Option("refine", 4, "tabulate the RAOs on a grid this many times finer, interpolated in Re/Im as hydro2vessel "
           "simulate does (MCSimPython interpolates amplitude and phase; 1: the data frequencies only)", int),
)
HELP = ("MCSimPython's vessel_json.json (and with --abc vesselABC_json.json): MSS's vessel structures as JSON, "
        "RAO phases as lags (MCSimPython's WaveLoad), about CO, 36 headings 0:10:350 deg.")
DISPLAY_NAME = "MCSimPython"
NOTES = "`vessel_json.json` (`--abc` `vesselABC_json.json` of a fit)"


def needs_fit(abc_path=None, **options) -> bool:
    """The fluid-memory file needs a fitted dataset."""
    return abc_path is not None
# MSS's importers drop frequencies at or above its 10 rad/s placeholder; MCSimPython's A, B must
# share the RAO grid, so those frequencies are left out of every array
MAX_OMEGA = mss.INFINITY_PLACEHOLDER


def mcsim_phase(lead: np.ndarray, frequency_axis: int) -> np.ndarray:
    """MCSimPython's RAO phase (rad, a lag, continuous in frequency) from a canonical phase lead."""
    return -np.unwrap(np.asarray(lead, float), axis=frequency_axis)


def _array(cells, speeds: int) -> np.ndarray:
    """MSS cells (1 x n, each Nf x 36 x 10 slots) -> (n, Nf, 36, speeds)."""
    return np.stack([np.asarray(c, float)[:, :, :speeds] for c in np.ravel(cells)])


def _data_frequencies(ds: xr.Dataset) -> xr.Dataset:
    omega = ds[OMEGA].values
    keep = omega < MAX_OMEGA
    if not keep.any():
        raise ExportError(f"no frequency below {MAX_OMEGA:g} rad/s")
    if not keep.all():
        warnings.warn(f"{int((~keep).sum())} frequency(ies) at or above {MAX_OMEGA:g} rad/s left out", ExportWarning,
                      stacklevel=3)
        ds = ds.isel({OMEGA: np.nonzero(keep)[0]})
    return ds


# what the source code added to the body, and where MCSimPython's vessel classes take it
EXTRAS = {"damping": ("viscous_damping", "external_damping", "radiation_damping_additional"),
          "mass": ("external_mass", "added_mass_additional"),
          "stiffness": ("external_stiffness", "hydrostatic_stiffness_additional")}


def linear_extras(ds: xr.Dataset, log: list, speed_index: int = 0) -> dict[str, np.ndarray]:
    """The linear blocks beyond the potential-flow ones, summed per role (6 x 6 each), as the
    simulator adds them: viscous, external (WAMIT .frc) and additional (VERES) damping -> ``Bv``;
    external and additional mass -> ``MRB``; external and additional stiffness -> ``C``, ``G``.
    Frequency- or heading-dependent blocks are taken at the lowest frequency and first heading
    (MSS's DP model takes Bv there); NaN entries count as 0."""
    out = {}
    for role, names in EXTRAS.items():
        total = np.zeros((6, 6))
        for name in names:
            if name not in ds:
                continue
            var = ds[name]
            var = var.isel({d: (speed_index if d == SPEED else 0) for d in var.dims
                            if d not in (INFLUENCED, RADIATING)})
            total = total + np.nan_to_num(var.transpose(INFLUENCED, RADIATING).values)
            log.append(f"{name} added to the {role} matrix")
        out[role] = total
    return out


def refined(ds: xr.Dataset, refine: int) -> xr.Dataset:
    """``ds`` with ``refine - 1`` frequencies inserted between data frequencies, every
    frequency-dependent variable interpolated linearly (complex ones in Re and Im, as the
    simulator's loads): MCSimPython then interpolates between nearly collinear points."""
    if refine <= 1:
        return ds
    omega = ds[OMEGA].values
    steps = [omega[:-1] + (omega[1:] - omega[:-1]) * k / refine for k in range(1, refine)]
    return ds.interp({OMEGA: np.sort(np.concatenate([omega, *steps]))})


def vessel_json(ds: xr.Dataset, *, name: str | None = None, refine: int = 4) -> tuple[dict, list[str]]:
    """The content of ``vessel_json.json`` and the export log."""
    require_canonical(ds)
    ds = refined(_data_frequencies(ds), int(refine))
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="A\\(0\\) is not known")  # MCSimPython has no zero slot
        vessel, log = mss.vessel_struct(ds, name=name, ainf_slot="none")
    log = [line for line in log if not line.startswith("Bv:")]  # Bv is built here, not MSS's way
    nv = ds.sizes[SPEED]
    extras = linear_extras(ds, log)
    freqs = np.ravel(vessel["freqs"])
    main = {k: (v if isinstance(v, str) else np.ravel(v).tolist() if np.size(v) > 1 else float(v))
            for k, v in vessel["main"].items()}
    out = {
        "main": main,
        "MRB": vessel["MRB"] + extras["mass"],
        "A": vessel["A"], "B": vessel["B"],
        "C": np.asarray(vessel["C"]) + (extras["stiffness"][:, :, None] if np.ndim(vessel["C"]) == 3
                                        else extras["stiffness"][:, :, None, None]),
        "Bv": extras["damping"],
        "freqs": freqs,
        "headings": np.ravel(vessel["headings"]),
        "velocities": np.ravel(vessel["velocities"]),
    }
    for field in ("forceRAO", "motionRAO"):
        if field in vessel:
            amp = _array(vessel[field]["amp"], nv)
            out[field] = {"amp": amp, "phase": mcsim_phase(_array(vessel[field]["phase"], nv), frequency_axis=1),
                          "w": freqs}
    if "driftfrc" in vessel:
        drift = np.zeros((6, freqs.size, mss.MSS_HEADINGS.size, nv))
        drift[:3] = _array(vessel["driftfrc"]["amp"], nv)[:3]
        out["driftfrc"] = {"amp": drift, "w": freqs}
    log.append("RAO phases as MCSimPython's WaveLoad reads them: lags, unwrapped in frequency")
    if refine > 1:
        log.append(f"RAOs, A, B, drift tabulated {int(refine)}x finer than the data, interpolated linearly (Re/Im)")
    out["hydro2vessel"] = _provenance(ds)
    return out, log


def _coupling(A, B, C, D):
    """One coupling of the fluid-memory file: (Ar, Br, Cr, Dr) as FluidMemory reads them."""
    A = np.atleast_2d(np.asarray(A, float))
    if A.size == 0:
        return [], [], [], []
    if not np.any(A) and not np.any(B) and not np.any(C):
        return 0.0, 0.0, 0.0, 0.0
    return A, np.ravel(B), np.ravel(C), float(np.ravel(D)[0]) if np.size(D) else 0.0


def euler_time_step_limit(matrices) -> float:
    """The largest forward-Euler step (s) that keeps every mode of the memory models decaying:
    |1 + h lambda| < 1 for every eigenvalue lambda, i.e. h < -2 Re(lambda) / |lambda|^2."""
    limit = np.inf
    for A in matrices:
        A = np.asarray(A, float)
        if A.ndim == 2 and A.size:
            lam = np.linalg.eigvals(A)
            limit = min(limit, float(np.min(-2.0 * lam.real / np.abs(lam) ** 2)))
    return limit


def vessel_abc_json(ds: xr.Dataset, *, speed_index: int = 0) -> tuple[dict, list[str]]:
    """The content of ``vesselABC_json.json`` (needs a fitted dataset) and the export log."""
    require_canonical(ds)
    if "radiation_model_A" not in ds:
        raise ExportError("the fluid-memory file needs a fitted dataset: run 'hydro2vessel fit' first")
    speed = float(ds[SPEED].values[speed_index])
    if speed != 0.0:
        warnings.warn(f"forward speed {speed:g} m/s: MCSimPython's vessel models are zero-speed and its "
                      "FluidMemory has no place for B_inf(U) or E_U", ExportWarning, stacklevel=3)
    abc, log = mss.vessel_abc_struct(ds, speed_index=speed_index)
    cells: dict[str, list] = {key: [] for key in ("Ar", "Br", "Cr", "Dr")}
    for i, k in np.ndindex(6, 6):
        for key, value in zip(cells, _coupling(*(abc[key][i, k] for key in cells))):
            cells[key].append(value)
    limit = euler_time_step_limit(cells["Ar"])
    extras = linear_extras(ds, log, speed_index)
    MRB, G = abc["MRB"] + extras["mass"], abc["G"] + extras["stiffness"]
    out = {**cells, "MRB": MRB, "MA": abc["MA"], "G": G, "Minv": np.linalg.inv(MRB + abc["MA"]),
           "r_g": np.ravel(abc["r_g"]),
           "hydro2vessel": {**_provenance(ds), "forward_speed": speed, "euler_time_step_limit": limit}}
    log.append(f"FluidMemory integrates with forward Euler: keep its time step below {limit:.4g} s")
    return out, log


def _provenance(ds: xr.Dataset) -> dict:
    return {"written_by": f"hydro2vessel {__version__}",
            "source": str(ds.attrs.get("source_code", "unknown")),
            "frame": "Fossen/MSS body axes at CO (x forward, y starboard, z down), SI, rad",
            "phase": "lag: x(t) = amp cos(w t - k.r - phase) for the wave cos(w t - k.r) (MCSimPython's WaveLoad)",
            "wave_direction": "propagation direction: 0 following, pi/2 towards starboard, pi head seas"}


def _jsonable(value):
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def _dump(path, content: dict) -> None:
    try:
        text = json.dumps(_jsonable(content), allow_nan=False)
    except ValueError:  # only NaN/inf can fail: refuse rather than write invalid JSON
        raise ExportError("the vessel holds non-finite numbers that JSON cannot carry") from None
    write_text_atomic(path, text)


def write(ds: xr.Dataset, path, *, abc_path=None, name: str | None = None, speed_index: int = 0,
          refine: int = 4) -> list[str]:
    """Write ``vessel_json.json`` to ``path`` and, with ``abc_path``, ``vesselABC_json.json``
    (both atomically, both built before either is written). Returns the export log."""
    vessel, log = vessel_json(ds, name=name, refine=refine)
    abc = None
    if abc_path is not None:
        abc, abc_log = vessel_abc_json(ds, speed_index=speed_index)
        log += abc_log
    _dump(Path(path), vessel)
    if abc is not None:
        _dump(Path(abc_path), abc)
    return log
