"""A WAMIT ``.out`` summary next to the numeric files (docs/exports.md §4), for the tools that parse
``.out`` rather than the numeric files: BEMIO's ``readWAMIT`` and OrcaFlex's WAMIT import.

The numbers are those of the numeric files, in WAMIT's layout of the ``.out`` (formats/wamit.md):
the header (gravity, length scale, depth, density), per body XBODY, volumes, centre of buoyancy,
the hydrostatic and gravitational restoring C(3,3)..C(5,6), the centre of gravity and the radii
of gyration; then, per period, the added mass (and damping) table ``I J A(I,J) B(I,J)``, the
diffraction excitation ``I Mod Pha`` per heading, the RAOs and the drift, all non-dimensional as in
the numeric files (formats/wamit.md §8) with their phases in degrees (4 decimals, where WAMIT
prints whole degrees). It is built from the numeric files' texts (:func:`out_text`), so the two
cannot disagree.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..._version import __version__
from ... import dataset as dsm

RULE = " " + "-" * 72 + "\n"
STARS = "\n " + "*" * 72 + "\n\n"
DRIFT_TITLES = {".8": "SURGE, SWAY & YAW DRIFT FORCES (Momentum Conservation)",
                ".9": "SURGE, SWAY, HEAVE, ROLL, PITCH & YAW DRIFT FORCES (Pressure Integration)",
                ".7": "SURGE, SWAY, HEAVE, ROLL, PITCH & YAW DRIFT FORCES (Control Surface)"}


def _rows(text: str, width: int | None = None) -> np.ndarray:
    """The numeric rows of a numeric file's text (header line skipped); ``width`` pads short
    rows (the .1's omega = 0 and infinity lines have no damping) with NaN."""
    lines = [line.split() for line in text.splitlines() if line.strip() and not line.lstrip()[0].isalpha()]
    if not lines:
        return np.zeros((0, width or 0))
    width = width or max(len(v) for v in lines)
    return np.array([[float(v) for v in line] + [np.nan] * (width - len(line)) for line in lines])


EMPTY = np.zeros((0, 0))


def _header(ds: xr.Dataset, rho: float, g: float, L: float, periods: np.ndarray, nbody: int, C: np.ndarray) -> list[str]:
    depth = float(ds["water_depth"].values) if "water_depth" in ds else np.inf
    out = [RULE, f"\n                        WAMIT-format summary written by hydro2vessel {__version__}\n\n", RULE,
           f"\n Input from Geometric Data File:         {ds.attrs.get('vessel_name', 'vessel')}.gdf\n\n",
           " POTEN run date and starting time:        (none: written from a hydro2vessel dataset)\n",
           "    Period       Time           RAD      DIFF  (max iterations)\n"]
    out += [f"  {p:9.4f}    00:00:00         -1 (-1)  -1 (-1)\n" for p in periods]
    out += [f"\n Gravity:  {g:12.6f}                Length scale:  {L:12.6f}\n",
            " Water depth:        infinite" if np.isinf(depth) else f" Water depth:  {depth / L:14.6E}",
            f"       Water density:  {rho:12.5f}\n\n BODY PARAMETERS:\n\n"]
    for b in range(nbody):
        sel = {dsm.BODY: b} if dsm.BODY in ds.dims else {}
        if nbody > 1:
            out.append(f" Body number: N= {b + 1:3d}\n")

        def point(name):
            return np.asarray(ds[name].isel(sel).values, float) / L if name in ds else np.full(3, np.nan)

        volume = float(ds["displacement_volume"].isel(sel).values) / L**3 if "displacement_volume" in ds else np.nan
        cb, cg = point("center_of_buoyancy"), point("center_of_gravity")
        c = C[6 * b:6 * b + 6, 6 * b:6 * b + 6]
        out += [" XBODY =    0.0000 YBODY =    0.0000 ZBODY =    0.0000 PHIBODY =   0.0\n",
                f" Volumes (VOLX,VOLY,VOLZ):    {volume:14.6E}{volume:14.6E}{volume:14.6E}\n",
                f" Center of Buoyancy (Xb,Yb,Zb): {cb[0]:14.6E}{cb[1]:14.6E}{cb[2]:14.6E}\n",
                " Hydrostatic and gravitational restoring coefficients:\n",
                f" C(3,3),C(3,4),C(3,5): {c[2, 2]:14.6E}{c[2, 3]:14.6E}{c[2, 4]:14.6E}\n",
                f" C(4,4),C(4,5),C(4,6): {c[3, 3]:14.6E}{c[3, 4]:14.6E}{c[3, 5]:14.6E}\n",
                f"        C(5,5),C(5,6): {c[4, 4]:14.6E}{c[4, 5]:14.6E}\n",
                f" Center of Gravity  (Xg,Yg,Zg): {cg[0]:14.6E}{cg[1]:14.6E}{cg[2]:14.6E}\n"]
        radii = _radii(ds, sel, cg * L, L)
        if radii is not None:
            out.append(" Radii of gyration:" + "\n".join(
                f"  {r[0]:14.6E}{r[1]:14.6E}{r[2]:14.6E}" for r in radii) + "\n")
        out.append("\n")
    return out + ["\n", RULE, "                            Output from  WAMIT\n", RULE]


def _radii(ds, sel, cg, L):
    """WAMIT's radii of gyration r_ij = sign(I_ij) sqrt(|I_ij| / m) about the CG (non-dimensional)."""
    if "inertia_matrix" not in ds or not np.isfinite(cg).all():
        return None
    from ... import transforms

    M = np.asarray(ds["inertia_matrix"].values, float)
    b = sel.get(dsm.BODY, 0)
    M = M[6 * b:6 * b + 6, 6 * b:6 * b + 6]
    m = M[0, 0]
    if not m > 0:
        return None
    # WAMIT axes, about the CG: the rotational block of H(cg)^-T M H(cg)^-1
    H = transforms.H_matrix(-cg)
    inertia = (H.T @ M @ H)[3:, 3:]
    return np.sign(inertia) * np.sqrt(np.abs(inertia) / m) / L


def _period_title(per: float) -> str:
    if per < 0:
        return " Wave period = infinite                                 Wavenumber = zero\n"
    if per == 0:
        return " Wave period = zero                                 Wavenumber = infinite\n"
    return f" Wave period (sec) = {per:13.6E}\n"


def _complex_block(title: str, rows: np.ndarray, per: float, drift: bool = False) -> list[str]:
    if rows.size == 0:
        return []
    here = rows[np.isclose(rows[:, 0], per, rtol=1e-9, atol=0)]
    if here.size == 0:
        return []
    col = 3 if drift else 2
    out = [f"\n\n    {title}\n"]
    for beta in dict.fromkeys(here[:, 1]):
        block = here[here[:, 1] == beta]
        out.append(f"\n  Wave Heading (deg) : {beta:11.4f}" + (f" {beta:11.4f}" if drift else "") + "\n\n")
        out.append(f"     I     Mod[{'F' if drift else 'Xh'}(I)]     Pha[{'F' if drift else 'Xh'}(I)]\n\n"
                   if not title.startswith("RESPONSE") else "     I    Mod[RAO(I)]    Pha[RAO(I)]\n\n")
        out += [f"{int(r[col]):6d}   {r[col + 1]:13.6E}  {r[col + 2]:11.4f}\n" for r in block]
    return out


def out_text(texts: dict[str, str], ds: xr.Dataset, *, rho: float, g: float, L: float, nbody: int) -> str:
    """The ``.out`` from the numeric files' texts (``file_texts``) and the dataset's points."""
    rad = _rows(texts.get(".1", ""), width=5)
    hst = _rows(texts.get(".hst", ""))
    C = np.zeros((6 * nbody, 6 * nbody))
    for i, j, value in hst:
        C[int(i) - 1, int(j) - 1] = value
    listed: list = [r[0] for r in rad] if rad.size else []
    for ext in (".3", ".4", ".7", ".8", ".9"):
        rows = _rows(texts.get(ext, ""))
        listed += list(rows[:, 0]) if rows.size else []
    periods = np.array(sorted(dict.fromkeys(listed), key=lambda p: (p > 0, p)))
    out = _header(ds, rho, g, L, periods, nbody, C)
    tables: dict[str, np.ndarray] = {ext: _rows(texts[ext]) for ext in (".3", ".4", ".7", ".8", ".9") if ext in texts}
    for per in periods:
        out += [STARS, _period_title(per), RULE]
        here = rad[np.isclose(rad[:, 0], per, rtol=1e-9, atol=0)] if rad.size else rad
        if here.size:
            both = np.isfinite(here[:, 4]).all()
            out.append("\n\n    ADDED-MASS AND DAMPING COEFFICIENTS\n     I     J         A(I,J)         B(I,J)\n\n"
                       if both else "\n\n    ADDED-MASS COEFFICIENTS\n     I     J         A(I,J)\n\n")
            out += [f"{int(r[1]):6d}{int(r[2]):6d}   {r[3]:13.6E}" + (f"  {r[4]:13.6E}" if both else "") + "\n"
                    for r in here]
        if per > 0:
            out += _complex_block("DIFFRACTION EXCITING FORCES AND MOMENTS", tables.get(".3", EMPTY), per)
            out += _complex_block("RESPONSE AMPLITUDE OPERATORS", tables.get(".4", EMPTY), per)
            for ext, title in DRIFT_TITLES.items():
                out += _complex_block(title, tables.get(ext, EMPTY), per, drift=True)
    return "".join(out)
