"""The simulator's entry point (simulation.md §7): :func:`simulate`.

Scenario (file, mapping or None) + vessel dataset with a fitted memory model -> :class:`.setup.Setup`
(:mod:`.setup`) -> a run by the setup's integrator (:mod:`.runner`: exact discretisation or RK4)
-> the output dataset (:mod:`.output`), with the run's checks (mean speed, energy outside the data,
the optional step check at h/2).
"""

from __future__ import annotations

import warnings

import numpy as np
import xarray as xr

from ..progress import Progress
from . import scenario as scn
from ._blas import single_threaded_blas
from .output import make_output
from .run_checks import warn_about_run
from .runner import Record, run_exact, run_rk4
from .setup import Setup, build_setup, load_vessel, read_scenario


def simulate(scenario=None, vessel: xr.Dataset | None = None, *, overrides=(), controller=None,
             external_load=None, progress: bool | None = None) -> xr.Dataset:
    """Run a time-domain simulation.

    ``scenario``: a TOML path, a mapping (sections as in ``templates/scenario.toml``) or None
    (defaults); ``vessel``: a canonical dataset with a fitted memory model (otherwise
    ``[vessel] file``); ``overrides``: ``"section.key=value"`` strings; ``controller``: any
    callable tau(t, eta, nu) or controller object (replaces ``[controller]``);
    ``external_load``: a callable tau_ext(t, eta, nu) (n-vector, body axes). Returns the output
    dataset of simulation.md §8.
    """
    sc, text, raw = read_scenario(scenario, overrides)
    ds = load_vessel(sc, vessel)
    setup = build_setup(sc, text, ds, controller=controller, external_load=external_load)
    record = execute(setup, progress)
    check_speed(setup, record)
    out = make_output(setup, record)
    warn_about_run(out, ds)  # energy outside the data, large drift or yaw: on the terminal (issue 16)
    if sc["simulation"]["step_check"]:
        half = dict(raw)
        half = scn.apply_overrides(half, [("simulation.time_step", setup.h / 2),
                                          ("simulation.output_interval", setup.h * setup.output_every),
                                          ("simulation.step_check", False)])
        sc2 = scn.validate(half)
        setup2 = build_setup(sc2, text, ds, controller=controller, external_load=external_load)
        out2 = make_output(setup2, execute(setup2, progress))
        diff = float(np.max(np.abs(out2["eta"].values - out["eta"].values)))
        out.attrs["step_check_max_eta_difference"] = diff
        out.attrs["step_check"] = f"rerun with h/2 = {setup.h / 2} s: max |eta difference| {diff:.3g}"
    return out


def speed_tolerance(setup: Setup) -> float:
    """The departure of the mean speed that is warned about (m/s): the scenario's, or (auto) 1 % of
    the forward speed (0.5 m/s at rest)."""
    tolerance = setup.scenario["simulation"]["speed_tolerance"]
    if tolerance == scn.AUTO:
        return 0.01 * setup.speed if setup.speed else 0.5
    return float(tolerance)


def check_speed(setup: Setup, record: Record) -> None:
    """Warn when the mean speed of the run departs from the dataset speed it uses (§2.3)."""
    u = record.motion[:, setup.n]  # surge velocity of the first body
    mean = float(u.mean()) + (setup.speed if setup.kinematics == "linear" else 0.0)
    tolerance = speed_tolerance(setup)
    if abs(mean - setup.speed) > tolerance:
        message = (f"the mean surge speed of the run, {mean:.3g} m/s, departs from the forward speed of the "
                   f"hydrodynamic data, {setup.speed:.3g} m/s, by more than {tolerance:.3g} m/s")
        setup.notes.append(message)
        warnings.warn(message, stacklevel=3)


def execute(setup: Setup, progress: bool | None = None) -> Record:
    bar = Progress(setup.n_steps + 1, "simulate")
    if progress is False:
        bar.active = False
    elif progress is True:
        bar.active = True
    try:
        with single_threaded_blas():
            if setup.integrator == "exact":
                return run_exact(setup, bar)
            return run_rk4(setup, bar)
    finally:
        bar.close()
