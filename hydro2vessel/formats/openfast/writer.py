"""OpenFAST HydroDyn's potential-flow input: the WAMIT set and the state-space radiation file
``STEM.ss`` (``RdtnMod = 2``) from a fitted dataset (docs/exports.md §1).

HydroDyn reads ``PotFile`` + ``.1 .3 .hst`` (written by the WAMIT writer, without header lines)
and, for ``RdtnMod = 2``, ``PotFile.ss`` (``SS_Rad_Init`` in HydroDyn's ``SS_Radiation`` module,
the layout SS_Fitting writes):

    line 1        a title
    line 2        6 NBody flags 0/1, the DOFs the model covers ("%Enabled DoFs")
    line 3        N, the number of states
    line 4        6 NBody integers, the states belonging to each DOF (they sum to N)
    N lines       A (N x N)
    N lines       B (N x 6 NBody), input: the body velocities
    6 NBody lines C (6 NBody x N), output: the radiation memory force

HydroDyn adds ``C x`` to the body loads as it is (``F_Rdtn = y``), so the file's
C (sI - A)^-1 B is **minus** the retardation kernel K(s) of the Cummins equation
(:func:`hydrodyn_frame`); units SI (N, N m, m/s, rad/s), WAMIT's axes (x forward, y to port,
z up; every body about the global origin), so T6 K T6 with T6 = diag(1, -1, -1, 1, -1, -1)
(conventions §10.2). HydroDyn keeps the states of DOF j only when DOF j is enabled in OpenFAST,
so the states are grouped by the velocity that drives them (:func:`per_input_realisation`); every
flag is 1, because HydroDyn refuses a file whose flag is 0 for a DOF OpenFAST enables. All
bodies go into one file, HydroDyn's ``NBodyMod = 1``.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import xarray as xr

from ..._version import __version__
from ...dataset import INFLUENCED, SPEED, dof_info
from ...errors import ExportError, NotConvergedWarning
from ...io import write_text_atomic
from ..base import Option, require_canonical, without_fit
from ..wamit import writer as wamit

NAME = "openfast"
DESCRIPTION = "OpenFAST HydroDyn: the WAMIT files and the state-space radiation .ss"
EXTENSIONS = (*wamit.EXTENSIONS, ".ss")
OPTIONS = (
    Option("fit", False, "fit the fluid-memory model first when the dataset has none (hydro2vessel fit's "
           "defaults); without it an unfitted dataset is refused", bool, cli="--fit"),
    Option("length_scale", 1.0, "WAMIT length scale ULEN (m) of the numeric files", float, cli="--ulen"),
    Option("header", False, "start every WAMIT numeric file with a header line (HydroDyn wants none)", bool,
           cli="--header/--no-header"),
)
HELP = ("HydroDyn's potential-flow input for PotMod = 1, RdtnMod = 2: the WAMIT numeric files without header "
        "lines and STEM.ss, the fitted radiation model in HydroDyn's layout (WAMIT axes about CO, output = the "
        "radiation force, states grouped by DOF).")
DISPLAY_NAME = "OpenFAST HydroDyn"
NOTES = "`STEM.1 .3 .hst ...` and `STEM.ss` (HydroDyn `RdtnMod = 2`); needs a fit, or `--fit`"


def output_paths(path, **options) -> list[str]:
    """Every file of the export (STEM.1 ... STEM.ss)."""
    stem = Path(path)
    stem = stem.with_suffix("") if stem.suffix.lower() in EXTENSIONS else stem
    return [str(stem.with_name(stem.name + ext)) for ext in EXTENSIONS]
# canonical (x forward, y starboard, z down) -> WAMIT/HydroDyn (x forward, y port, z up), per DOF
WAMIT_SIGNS = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])


def per_input_realisation(A, B, C) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The same K(s) = C (sI - A)^-1 B with its states grouped by input: for each input j, the
    states j reaches (its columns' nonzeros closed under A's couplings), copied into their own
    block. Returns (A', B', C', states per input); exact, not a reduction."""
    from scipy.sparse.csgraph import connected_components

    A, B, C = (np.asarray(x, float) for x in (A, B, C))
    n, m = B.shape
    blocks_A, blocks_C, counts = [], [], []
    if n:
        _, label = connected_components(np.abs(A) + np.abs(A.T) > 0, directed=False)
    for j in range(m):
        reached = np.unique(label[B[:, j] != 0]) if n else np.zeros(0, int)
        idx = np.nonzero(np.isin(label, reached))[0] if n else np.zeros(0, int)
        blocks_A.append((A[np.ix_(idx, idx)], B[idx, j]))
        blocks_C.append(C[:, idx])
        counts.append(idx.size)
    total = int(sum(counts))
    A2, B2, C2 = np.zeros((total, total)), np.zeros((total, m)), np.zeros((C.shape[0], total))
    at = 0
    for j, ((a, b), c) in enumerate(zip(blocks_A, blocks_C)):
        k = a.shape[0]
        A2[at:at + k, at:at + k], B2[at:at + k, j], C2[:, at:at + k] = a, b, c
        at += k
    return A2, B2, C2, np.array(counts, int)


def hydrodyn_frame(A, B, C, n_bodies: int):
    """(A, B, C) of the canonical kernel K -> HydroDyn's: WAMIT axes, output the force -K * v."""
    T = np.tile(WAMIT_SIGNS, n_bodies)
    return A, B * T[None, :], -(T[:, None] * C)


def _require_hydrodyn_model(ds: xr.Dataset) -> int:
    """Refuse what HydroDyn's .ss cannot hold; returns the number of bodies."""
    require_canonical(ds)
    if "radiation_model_A" not in ds:
        raise ExportError("the dataset has no fitted fluid-memory model, which HydroDyn's .ss holds: run "
                          "'hydro2vessel fit' first, or export with --fit")
    speeds = ds[SPEED].values
    if speeds.size != 1 or speeds[0] != 0:
        raise ExportError(f"HydroDyn's potential-flow model is for zero speed; this dataset has forward speed(s) "
                          f"{speeds.tolist()} m/s: select forward_speed=0 before fitting")
    info = dof_info(ds[INFLUENCED].values)
    if any(d.rigid is None for d in info):
        raise ExportError("generalised modes cannot be written: HydroDyn's .ss has 6 DOFs per body")
    reference = np.asarray(ds["reference_point"].values, float) if "reference_point" in ds else np.zeros(3)
    if np.abs(reference).max() > 1e-9:
        raise ExportError("the fitted model is not about CO (WAMIT's origin, where HydroDyn and the WAMIT files "
                          "refer every body): convert with '--reference co', fit, then export")
    return max(d.body_index for d in info) + 1


def ss_text(ds: xr.Dataset, *, title: str | None = None) -> str:
    """The content of HydroDyn's ``.ss`` for a fitted zero-speed dataset about CO."""
    from ...fitting.statespace import radiation_state_space

    nbody = _require_hydrodyn_model(ds)
    A, B, C, counts = per_input_realisation(*radiation_state_space(ds, 0))
    A, B, C = hydrodyn_frame(A, B, C, nbody)
    ndof = 6 * nbody
    title = title or (f"hydro2vessel {__version__}: state-space radiation model ({ds.attrs.get('radiation_model', 'fit')}"
                      f") of {ds.attrs.get('vessel_name', ds.attrs.get('source_code', 'the vessel'))}, "
                      "HydroDyn's frame (x forward, y port, z up, about CO), output = radiation force")
    lines = [title.replace("\n", " "),
             " ".join(["1"] * ndof) + "   %Enabled DoFs",
             f"{A.shape[0]}   %Radiation states",
             " ".join(str(int(c)) for c in counts) + "   %Radiation states per DOFs"]
    for matrix in (A, B, C):
        lines.extend(" ".join(f"{v:.16e}" for v in row) for row in matrix)
    return "\n".join(lines) + "\n"


def write(ds: xr.Dataset, path, *, fit: bool = False, length_scale: float = 1.0, header: bool = False) -> list[str]:
    """Write the WAMIT set and ``STEM.ss`` (``path`` without extension: STEM); returns the log.
    ``fit``: fit the memory model first (hydro2vessel fit's defaults) when the dataset has none;
    a fit that misses its target is warned about (:class:`NotConvergedWarning`: the CLI exits 1)."""
    if fit and "radiation_model_A" not in ds:
        from ... import fitting

        ds = fitting.fit(ds)
        if str(ds.attrs.get("radiation_model_converged", "1")) == "0":
            warnings.warn("the fluid-memory fit did not meet its target (see 'hydro2vessel fit'): the .ss model's "
                          "motions differ from the data's", NotConvergedWarning, stacklevel=2)
    text = ss_text(ds)                      # refuses before anything is written
    stem = Path(path)
    if stem.suffix.lower() in EXTENSIONS:
        stem = stem.with_suffix("")
    # the .1's A(inf) is the one the model was fitted with (HydroDyn adds -A(inf) dv/dt to C x)
    paths = wamit.write(without_fit(ds), stem, length_scale=length_scale, header=header)
    target = stem.with_name(stem.name + ".ss")
    write_text_atomic(target, text)
    return [f"wrote {', '.join(p.name for p in [*paths, target])} in {target.parent} (ULEN = {length_scale:g}); "
            f"HydroDyn: PotFile = {stem.name}, RdtnMod = 2"]
