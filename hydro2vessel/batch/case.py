"""One case of a batch: a scenario with a grid point's values, run and reduced to statistics.

:func:`run_case` is what an executor calls, in-process or on a dask worker: it gets the case
(:class:`CaseSpec`, small) and the vessel dataset (shipped once per worker), runs the time-domain
simulation and/or the spectral method on the same :class:`~hydro2vessel.simulation.setup.Setup`,
and returns plain numbers. BLAS is single-threaded for the whole case, so a case gives the same
bits in the client, on a one-worker cluster or on many.
"""

from __future__ import annotations

import tempfile
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..errors import Hydro2VesselError
from .._blas import single_threaded_blas
from ..simulation.kinematics import linear_to_ned
from ..simulation.api import check_speed, execute
from ..simulation.setup import build_setup, read_scenario
from . import shipping
from .spectral import spectral_statistics
from .statistics import record_statistics

METHODS = ("time", "spectral")


@dataclass(kw_only=True)
class CaseSpec:
    """A case as shipped to a worker (everything but the vessel dataset)."""

    index: int                 # flat index in the grid (C order)
    point: tuple               # ((section, key), value) pairs of the grid point
    seed: int
    vessel: str                # key of the shipped vessel dataset
    scenario: dict             # the scenario mapping with the point's values and the seed set
    methods: tuple = ("time",)
    statistics: dict = field(default_factory=dict)
    rao: str = "model"         # RAO of the spectral method
    files: dict = field(default_factory=dict)   # shipping.pack of the scenario's files
    fitted: bool = True        # the vessel has a fitted memory model (else a null one, spectral only)


def decay_skip(setup) -> float:
    """Ramp plus five decay times 1/(zeta omega_n) of the slowest restoring mode (s), from
    the setup's :meth:`CumminsModel.restoring_modes` (simulation.md §9.2) — not from every eigenvalue of the
    state matrix, where lightly damped poles of off-diagonal memory entries (zeta ~ 0.01, hardly
    excited) would ask for records hours long."""
    times = [1.0 / (zeta * w) for _, w, zeta in setup.restoring_modes if zeta > 0]
    return setup.T_ramp + 5.0 * max(times, default=0.0)


def statistics_window(setup, skip, fitted: bool = True) -> tuple[float, float]:
    """(skip, window) in s: the start and the length of the analysed part of the record. Without
    a fitted memory model the model's eigenvalues mean nothing: ``auto`` is then the ramp."""
    if skip == "auto":
        start = decay_skip(setup) if fitted else setup.T_ramp
    else:
        start = float(skip)
    duration = setup.n_steps * setup.h
    if start >= duration:
        raise Hydro2VesselError(f"the statistics skip {start:.1f} s (ramp and transients) is not shorter than the "
                                f"duration {duration:.1f} s: run longer or set [statistics] skip")
    return start, duration - start


def perturbation(setup, record) -> np.ndarray:
    """Motion about the equilibrium (n_out, n): the linear displacement (plus the wave-frequency
    motion in motion-RAO mode), or the NED pose minus the moving equilibrium pose (nonlinear)."""
    n = setup.n
    eta = record.motion[:, :n]
    if setup.kinematics == "nonlinear":
        t = record.steps * setup.h
        eta = eta - linear_to_ned(setup, np.zeros_like(eta), t)
        c, s = np.cos(setup.psi0), np.sin(setup.psi0)
        for b in range(setup.n_bodies):
            i = 6 * b
            north, east = eta[:, i].copy(), eta[:, i + 1].copy()
            eta[:, i], eta[:, i + 1] = c * north + s * east, -s * north + c * east
            eta[:, i + 5] = np.angle(np.exp(1j * eta[:, i + 5]))
    if "eta_wf" in record.exogenous:
        eta = eta + record.exogenous["eta_wf"]
    return eta


def _time_domain(setup, start):
    record = execute(setup, progress=False)
    check_speed(setup, record)
    t = record.steps * setup.h
    keep = t >= start - 1e-9 * max(start, 1.0)
    dt = setup.h * setup.output_every
    return record_statistics(perturbation(setup, record)[keep], dt), dt * (keep.sum() - 1)


def run_case(spec: CaseSpec, vessel) -> dict:
    """Statistics of one case: {"statistics": {method: {name: (n,) array}}, "window": s,
    "skip": s, "notes": [...]}. Deterministic: the same case gives the same bits anywhere."""
    with single_threaded_blas(), warnings.catch_warnings(record=True) as caught, \
            tempfile.TemporaryDirectory(prefix="h2v-case-") as folder:
        warnings.simplefilter("always")
        raw = shipping.unpack(spec.scenario, spec.files, folder)
        sc, text, _ = read_scenario(raw, ())
        setup = build_setup(sc, text, vessel)
        start, window = statistics_window(setup, spec.statistics.get("skip", "auto"), spec.fitted)
        out, notes = {}, []
        if "time" in spec.methods:
            out["time"], window = _time_domain(setup, start)
        if "spectral" in spec.methods:
            out["spectral"], extra = spectral_statistics(
                setup, window, spec.rao, spec.statistics.get("spectral_frequencies", 4001),
                spec.statistics.get("spectral_directions", 121))
            notes += extra
    notes = list(dict.fromkeys(setup.notes + [str(w.message) for w in caught] + notes))
    return {"statistics": out, "skip": start, "window": window, "notes": notes}
