"""Shared pieces of the plots: figures without pyplot, units per DOF, selections, saving.

Figures are :class:`matplotlib.figure.Figure` objects made directly (no pyplot, no change of
rcParams), so plotting leaves no global state behind and works with any backend.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..dataset import DIRECTION, INFLUENCED, SPEED, dof_info
from ..errors import Hydro2VesselError

ROW_HEIGHT = 2.3   # inches per row of axes
WIDTH = 11.0       # inches

# units per DOF kind (t: translation, r: rotation); the plotted values are in these units
MATRIX_UNITS = {
    "added_mass": {"tt": "kg", "tr": "kg m", "rr": "kg m²"},
    "radiation_damping": {"tt": "N s/m", "tr": "N s", "rr": "N m s"},
    "kernel": {"tt": "N/m", "tr": "N", "rr": "N m"},  # K(t): damping per second
}
VECTOR_UNITS = {
    "force": {"t": "N/m", "r": "N m/m"},
    "motion": {"t": "m/m", "r": "deg/m"},   # rotations plotted in degrees
    "drift": {"t": "N/m²", "r": "N m/m²"},
    "position": {"t": "m", "r": "deg"},
    "velocity": {"t": "m/s", "r": "deg/s"},
}
SYMBOLS = {"added_mass": "A", "radiation_damping": "B", "kernel": "K"}


# fixed margins (inches): a layout engine costs more than the drawing for tall figures
MARGINS = {"left": 1.0, "right": 0.25, "top": 0.75, "bottom": 0.6, "hspace": 0.75, "wspace": 0.85}


def new_figure(rows: int, cols: int, *, sharex: bool = True, row_height: float = ROW_HEIGHT, width: float = WIDTH):
    """A Figure with a rows x cols grid of axes (always a 2-D array) and fixed margins in inches,
    room for titles, labels with units and a suptitle."""
    from matplotlib.figure import Figure

    height = max(row_height * rows, 2.5) + MARGINS["top"] + MARGINS["bottom"]
    fig = Figure(figsize=(width, height))
    m = MARGINS
    panel_h = (height - m["top"] - m["bottom"] - m["hspace"] * (rows - 1)) / rows
    panel_w = (width - m["left"] - m["right"] - m["wspace"] * (cols - 1)) / cols
    fig.subplots_adjust(left=m["left"] / width, right=1 - m["right"] / width, bottom=m["bottom"] / height,
                        top=1 - m["top"] / height, hspace=m["hspace"] / panel_h, wspace=m["wspace"] / panel_w)
    axes = np.atleast_2d(fig.subplots(rows, cols, sharex=sharex, squeeze=False))
    return fig, axes


def dof_kind(label: str) -> str:
    """``t`` (translation), ``r`` (rotation) or ``g`` (generalised mode)."""
    rigid = dof_info([label])[0].rigid
    return "g" if rigid is None else ("t" if rigid < 3 else "r")


def matrix_unit(quantity: str, i: str, j: str) -> str:
    ki, kj = dof_kind(i), dof_kind(j)
    if "g" in (ki, kj):
        return "SI"
    return MATRIX_UNITS[quantity]["".join(sorted(ki + kj, key="tr".index))]


def vector_unit(quantity: str, label: str) -> str:
    kind = dof_kind(label)
    return "SI" if kind == "g" else VECTOR_UNITS[quantity][kind]


def angle_factor(label: str, quantity: str) -> float:
    """Plotted value per stored value: degrees for rotational motions and positions."""
    return float(np.degrees(1.0)) if quantity in ("motion", "position", "velocity") and dof_kind(label) == "r" else 1.0


def select_dofs(ds: xr.Dataset, dofs, available=None) -> list[str]:
    """DOF labels from names (``Heave`` matches every body's heave, ``float__Heave`` one of them)."""
    labels = [str(d) for d in ds[INFLUENCED].values]
    pool = labels if available is None else [label for label in labels if label in available]
    if not dofs:
        return pool
    chosen = []
    for name in ([dofs] if isinstance(dofs, str) else dofs):
        name = str(name).strip()
        hits = [label for label in pool if label.lower() == name.lower()
                or dof_info([label])[0].mode.lower() == name.lower()]
        if not hits:
            raise Hydro2VesselError(f"DOF {name!r} is not in the data (available: {', '.join(pool)})")
        chosen += [h for h in hits if h not in chosen]
    return [label for label in labels if label in chosen]


def select_speed(ds: xr.Dataset, speed) -> int:
    """Index of the forward speed ``speed`` (m/s); the first speed when None."""
    speeds = ds[SPEED].values
    if speed is None:
        return 0
    hits = np.nonzero(np.abs(speeds - float(speed)) <= 1e-9 + 1e-6 * abs(float(speed)))[0]
    if not hits.size:
        raise Hydro2VesselError(f"forward speed {speed} m/s is not in the data (available: "
                                f"{', '.join(f'{u:g}' for u in speeds)} m/s)")
    return int(hits[0])


DEFAULT_HEADINGS_DEG = (0.0, 45.0, 90.0, 135.0, 180.0)


def select_headings(ds: xr.Dataset, headings_deg) -> list[int]:
    """Indices of the requested headings (degrees, exact to 1e-6 deg); by default those of 0, 45,
    90, 135, 180 deg that the data have, else up to five spread over the data's headings."""
    beta = np.degrees(ds[DIRECTION].values)
    if headings_deg is None or len(headings_deg) == 0:
        hits = [int(np.nonzero(np.abs(beta - b) < 1e-6)[0][0]) for b in DEFAULT_HEADINGS_DEG
                if np.any(np.abs(beta - b) < 1e-6)]
        return hits or sorted(set(np.linspace(0, beta.size - 1, min(5, beta.size)).round().astype(int).tolist()))
    out = []
    for b in headings_deg:
        diff = np.abs((beta - float(b) + 180.0) % 360.0 - 180.0)
        if diff.min() > 1e-6:
            raise Hydro2VesselError(f"heading {float(b):g} deg is not in the data (available: "
                                    f"{', '.join(f'{x:g}' for x in np.round(beta, 4))} deg)")
        out.append(int(np.argmin(diff)))
    return out


def heading_label(beta_rad: float) -> str:
    return f"β = {np.degrees(beta_rad):.4g}°"


def suptitle(fig, text: str) -> None:
    """The figure title, 0.15 in below the top edge (inside the fixed top margin)."""
    fig.suptitle(text, y=1 - 0.15 / fig.get_figheight(), va="top")


def finish_axes(axes, xlabel: str) -> None:
    for ax in axes.ravel():
        ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel(xlabel)


def save_figure(fig, path, *, dpi: int = 150) -> None:
    """Write the figure atomically; the format follows the extension (png, pdf, svg)."""
    import os

    from ..io import atomic_path

    ext = os.path.splitext(os.fspath(path))[1].lower().lstrip(".")
    if ext not in ("png", "pdf", "svg"):
        raise Hydro2VesselError(f"{path}: the output must end in .png, .pdf or .svg")
    with atomic_path(path, suffix="." + ext) as tmp:
        fig.savefig(tmp, format=ext, dpi=dpi)
