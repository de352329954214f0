"""Figures a naval architect expects, as importable functions returning matplotlib Figures.

Each function takes a dataset (a vessel dataset, or a simulation output for ``timeseries`` and
``spectrum``) and returns a :class:`matplotlib.figure.Figure`, made without pyplot and without
changing rcParams. Save with :func:`save_figure` (atomic; png, pdf or svg) or ``fig.savefig``.

* :func:`coefficients` — A(w), B(w) per DOF pair, A(0) and A(inf) marked;
* :func:`rao` — motion or force RAO amplitude and phase per DOF, several headings;
* :func:`drift` — mean drift coefficients;
* :func:`fit` — data against the fitted fluid-memory model per coupling, with its poles;
* :func:`irf` — K(t) from the damping data and from the model;
* :func:`timeseries`, :func:`spectrum` — simulation output against the input sea state;
* :func:`periods` — natural periods against GM_T, GM_L and draught (computed, MSS ``loadcond``);
* :func:`maneuvering` — A(w), B(w) with the manoeuvring model's A_eq, B_eq (MSS ``plotAB_eq``).
"""

from ._common import save_figure
from .control import maneuvering, periods
from .frequency import coefficients, drift, rao
from .model import fit, impulse_response_from_damping, impulse_response_from_model, irf
from .simulation import spectrum, timeseries

# plot kind (CLI) -> (function, what it reads: "vessel" or "simulation")
PLOTS = {
    "coefficients": (coefficients, "vessel"),
    "rao": (rao, "vessel"),
    "drift": (drift, "vessel"),
    "fit": (fit, "vessel"),
    "irf": (irf, "vessel"),
    "timeseries": (timeseries, "simulation"),
    "spectrum": (spectrum, "simulation"),
    "periods": (periods, "vessel"),
    "maneuvering": (maneuvering, "vessel"),
}

__all__ = ["PLOTS", "coefficients", "drift", "fit", "impulse_response_from_damping", "impulse_response_from_model",
           "irf", "maneuvering", "periods", "rao", "save_figure", "spectrum", "timeseries"]
