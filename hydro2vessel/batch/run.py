"""``run_batch``: a scenario over a grid, on an executor, to one results dataset."""

from __future__ import annotations

import json
import os
import time

import numpy as np
import xarray as xr

from .._version import __version__
from ..dataset import INFLUENCED, SPEED, set_attrs
from ..errors import Hydro2VesselError
from ..simulation import scenario as scn
from . import seeding, shipping
from .case import METHODS, CaseSpec, run_case
from .criteria import parse_criteria
from .executor import collect, make_executor
from .grid import apply_point, load_grid
from .operability import criteria_table, operability
from .results import assemble
from .spectral import resolve_rao, scenario_problems

METHOD_CHOICES = {"time": ("time",), "spectral": ("spectral",), "both": METHODS}
BATCH_SECTIONS = ("criteria",)


def _scenario(scenario, overrides):
    if scenario is None:
        raw, text = {}, ""
    elif isinstance(scenario, dict):
        raw, text = dict(scenario), None
    else:
        raw, text = scn.load(scenario)
    if overrides:
        raw, text = scn.apply_overrides(raw, overrides), None
    return raw, scn.dumps(raw) if text is None else text


def _without_memory(ds):
    """The dataset with a null memory model (one decoupled state, K_hat = 0): the spectral data
    RAO needs no fit, the simulator's model builder needs a memory model."""
    from ..fitting import store_state_space

    n, speeds = ds.sizes[INFLUENCED], ds.sizes[SPEED]
    empty = (-np.eye(1), np.zeros((1, n)), np.zeros((n, 1)))
    return store_state_space(ds, [empty] * speeds, "none (spectral method with the data RAO)")


def _vessels(grid, raw, vessel, methods, rao_option):
    """({key: dataset}, {key: spectral RAO}) of the vessel(s) of the batch, read here once."""
    from ..kinds import VESSEL, open_input, require_dataset

    if "vessel" in grid.names:
        sources = {v: v for v in grid.dimension("vessel").values}
    elif vessel is not None:
        sources = {"vessel": vessel}
    else:
        path = raw.get("vessel", {}).get("file")
        if not path:
            raise Hydro2VesselError("no vessel: give [vessel] file in the scenario, --vessel, or sweep vessel.file")
        sources = {"vessel": path}
    datasets, raos, fits = {}, {}, {}
    for key, source in sources.items():
        ds = (require_dataset(source, key, "batch", VESSEL) if isinstance(source, xr.Dataset)
              else open_input(source, "batch", VESSEL))
        fitted = "radiation_model_A" in ds
        if "time" in methods and not fitted:
            raise Hydro2VesselError(f"{key if isinstance(source, xr.Dataset) else source}: no fitted memory model "
                                    "('hydro2vessel fit'); the time-domain method needs one (--method spectral "
                                    "works without)")
        raos[key] = resolve_rao(rao_option, ds)
        if raos[key] == "model" and not fitted:
            raise Hydro2VesselError(f"spectral_rao = 'model' needs a fitted memory model ({key})")
        datasets[key] = ds if fitted else _without_memory(ds)
        fits[key] = fitted
    labels = {tuple(str(d) for d in ds[INFLUENCED].values) for ds in datasets.values()}
    if len(labels) > 1:
        raise Hydro2VesselError(f"the vessels of one batch need the same DOFs; found {sorted(labels)}")
    return datasets, raos, fits, list(labels.pop())


def describe_point(point) -> str:
    return ", ".join(f"{section}.{key} = {value}" for (section, key), value in point) or "the scenario"


def case_specs(grid, raw, methods, raos, fitted=None) -> list:
    """One :class:`CaseSpec` per grid point, each scenario validated here (errors name the point);
    ``raos``/``fitted``: per vessel key, the spectral RAO and whether the vessel has a memory fit."""
    fitted = fitted or {key: True for key in raos}
    base = {k: v for k, v in raw.items() if k not in BATCH_SECTIONS}
    specs = []
    for index, point in enumerate(grid.points()):
        scenario = apply_point(base, point)
        vessel_key = "vessel"
        if "vessel" in grid.names:
            vessel_key = dict(point)[("vessel", "file")]
        scenario.setdefault("vessel", {}).pop("file", None)
        sim = scenario.setdefault("simulation", {})
        seed = seeding.case_seed(sim.get("seed", 1), point)
        sim["seed"] = seed
        where = f"grid point {describe_point(point)}"
        resolved = scn.validate(scenario, where)
        problems = scenario_problems(resolved) if "spectral" in methods else []
        if problems:
            raise Hydro2VesselError(f"{where}: the spectral method covers the linear model with known loads only; "
                                    f"the scenario has {', '.join(problems)} (use --method time)")
        specs.append(CaseSpec(index=index, point=point, seed=seed, vessel=vessel_key, scenario=scenario,
                              methods=tuple(methods), statistics=dict(grid.statistics), rao=raos[vessel_key],
                              files=shipping.pack(scenario), fitted=fitted[vessel_key]))
    return specs


def run_batch(scenario, grid, *, vessel=None, overrides=(), method: str = "time", executor=None,
              case_function=None, progress: bool | None = None) -> xr.Dataset:
    """Run ``scenario`` (path, mapping) at every point of ``grid`` (path, mapping, Grid).

    ``vessel``: a dataset or path (else the scenario's ``[vessel] file`` or the grid's
    ``vessel.file``); ``method``: ``time``, ``spectral`` or ``both``; ``executor``: from
    :func:`make_executor` (entered by the caller), default a new one (dask LocalCluster when
    installed, else serial); ``case_function``: replaces :func:`~.case.run_case` (tests). Returns
    the results dataset (statistics, seeds, case status; criteria and operability when the
    scenario has ``[criteria]``).
    """
    if method not in METHOD_CHOICES:
        raise Hydro2VesselError(f"method must be one of {sorted(METHOD_CHOICES)}, not {method!r}")
    methods = METHOD_CHOICES[method]
    raw, text = _scenario(scenario, overrides)
    grid = load_grid(grid)
    vessels, raos, fitted, dofs = _vessels(grid, raw, vessel, methods, grid.statistics["spectral_rao"])
    criteria = parse_criteria(raw.get("criteria"), dofs, "scenario" if not isinstance(scenario, (str, os.PathLike))
                              else os.fspath(scenario))
    specs = case_specs(grid, raw, methods, raos, fitted)
    start = time.monotonic()
    own = executor is None
    executor = make_executor() if own else executor
    with (executor if own else _entered(executor)) as ex:
        outcomes = collect(ex.map(case_function or run_case, specs, shared=vessels, key=lambda s: s.vessel,
                                  label="batch"), len(specs), "batch", progress)
        where = ex.describe()
        lost = getattr(ex, "lost_workers", 0)
    elapsed = time.monotonic() - start
    results = assemble(grid, specs, outcomes, methods, dofs)
    results = criteria_table(results, criteria)
    weights = grid.weight_array()
    if weights is not None:
        results = operability(results, *weights)
    failed = [describe_point(s.point) + ": " + outcomes[s.index].error for s in specs
              if s.index in outcomes and not outcomes[s.index].ok]
    from ..simulation.output import _dataset_hash

    set_attrs(results, title="hydro2vessel batch results", hydro2vessel_version=__version__,
              scenario=text, grid=grid.text or json.dumps({d.path: d.values for d in grid.dims}),
              methods=" ".join(methods), spectral_rao=json.dumps(raos),
              seed_rule=seeding.__doc__.split("\n\n")[1].strip().replace("\n", " "),
              seed_base=int(raw.get("simulation", {}).get("seed", 1)),
              statistics=json.dumps(grid.statistics), cases=len(specs), failed_cases=len(failed),
              failures=json.dumps(failed), executor=where, workers_lost=lost, elapsed_seconds=elapsed,
              vessel_dataset_sha256=json.dumps({k: _dataset_hash(v) for k, v in vessels.items()}),
              motion_convention="displacement of each body's reference point about the equilibrium frame "
                                "(linear kinematics: surge/sway/heave in m along the equilibrium axes, roll/"
                                "pitch/yaw in rad)")
    return results


class _entered:
    """Use an executor the caller manages: enter it (idempotent) without closing it."""

    def __init__(self, executor):
        self.executor = executor

    def __enter__(self):
        return self.executor.__enter__()

    def __exit__(self, *exc):
        return False
