"""Batches on dask LocalClusters (issue 8, items 1-3): the same results serially and on one or
two workers, bit for bit; time-domain vs spectral statistics over a 6 x 6 x 4 grid of the tanker;
a worker killed in the middle of a batch costs only its own case.

One LocalCluster of two workers and one of one worker serve the whole module (start-up costs
seconds). The fitted tanker is tests/simhelpers.fitted_tanker() (hydro2vessel's own fit).
"""

from __future__ import annotations

import collections
import functools

import numpy as np
import pytest

pytest.importorskip("distributed")

from hydro2vessel.batch import run_batch  # noqa: E402
from hydro2vessel.batch.cluster import DaskExecutor  # noqa: E402
from hydro2vessel.batch.files import FileCase, fit_task, run_files  # noqa: E402
from hydro2vessel.batch.serial import SerialExecutor  # noqa: E402
from batchhelpers import decoupled_box, fake_fit, logged_case  # noqa: E402
from simhelpers import fitted_tanker  # noqa: E402

SMALL_SCENARIO = {
    "waves": {"spectrum": "jonswap", "Hs": 3.0, "Tp": 10.0, "n_frequencies": 200},
    "simulation": {"duration": 900.0, "time_step": 0.1, "output_interval": 0.5},
    "criteria": {"roll_std_deg": 1.0, "heave_std": 0.4, "pitch_max_deg": 1.0},
}
SMALL_GRID = {"waves": {"Hs": [2.0, 4.0], "Tp": [8.0, 12.0], "direction_deg": [180.0, 120.0]},
              "weights": {"dims": ["Hs", "Tp"], "values": [[3.0, 1.0], [1.0, 1.0]]}}


@pytest.fixture(scope="module")
def clusters():
    with DaskExecutor(workers=2) as two, DaskExecutor(workers=1) as one:
        yield {1: one, 2: two}


@pytest.fixture(scope="module")
def serial_small():
    return run_batch(SMALL_SCENARIO, SMALL_GRID, vessel=fitted_tanker(), method="both", executor=SerialExecutor())


def assert_identical(a, b):
    """Every data variable and coordinate equal bit for bit (NaNs included)."""
    assert set(a.variables) == set(b.variables)
    for name in a.variables:
        x, y = a[name].values, b[name].values
        assert x.dtype == y.dtype and x.shape == y.shape, name
        if x.dtype.kind in "fciu":
            assert x.tobytes() == y.tobytes(), name
        else:
            assert x.tolist() == y.tolist(), name


def test_time_domain_agrees_with_spectral_on_a_6x6x4_grid(clusters):
    """Item 2: Hs 1-6 m x Tp 6-16 s x headings 180, 135, 90, 45 deg (144 cases, --workers 2): the
    time-domain standard deviations of heave, roll and pitch are within 5 % of the spectral ones.

    The spectral method integrates the same model (the identified model's RAO, the simulator's own
    force interpolation, the same band), so what separates the two is the finite realisation:

    * random-in-bin frequencies make sum a_j^2 |xi_j|^2 / 2 a stratified-sampling estimate of the
      integral, whose error falls as N^-1.5 and is worst at the lightly damped roll resonance
      (zeta = 0.05, half-power width ~0.05 rad/s): 500 components over a band cut to
      [0.25, 1.8] rad/s (the tanker's heave/roll/pitch RAOs vanish above it; both methods use the
      band) put ~16 of them in that width;
    * beating between neighbouring components leaves a cross term of relative size
      ~1 / (T sqrt(b d_omega)) in the sample variance, so the record must be long: 5 h after the
      ramp and transients (a 6 h record of the 500-component sea gives the same figure);
    * the exact discretisation's first-order hold of the loads lowers each amplitude by
      (omega h)^2 / 12: at h = 0.25 s below 0.4 % at the Tp = 6 s peak.

    Measured before choosing these settings, over 16 seeds at bad cases (beam and bow-quartering
    seas near the roll period): the scatter of sigma_time / sigma_spectral is 0.3 % (heave, pitch)
    and 0.5 % (roll). On this grid (351 comparisons): rms 0.5 % (heave, pitch) and 0.75 % (roll),
    largest 2.0 % (heave, pitch) and 3.6 % (roll, quartering following seas near the roll period,
    where the scatter over the six Hs realisations is 1.3 %); the zero-crossing periods agree within
    1.8 %. The seeds follow from the grid points, so the run is reproducible bit for bit. Compared:
    every DOF whose spectral sigma / Hs is at least 5 % of its largest over the grid (no roll in
    head seas).
    """
    scenario = {"waves": {"spectrum": "jonswap", "Hs": 1.0, "Tp": 10.0, "normalise": "exact", "n_frequencies": 500,
                          "omega_range": [0.25, 1.8], "drift": "none"},
                "simulation": {"duration": 5 * 3600.0 + 300.0, "time_step": 0.25, "output_interval": 0.5}}
    grid = {"waves": {"Hs": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0], "Tp": [6.0, 8.0, 10.0, 12.0, 14.0, 16.0],
                      "direction_deg": [180.0, 135.0, 90.0, 45.0]},
            "statistics": {"skip": 300.0, "spectral_frequencies": 2001}}  # 60 points per roll half-power width
    r = run_batch(scenario, grid, vessel=fitted_tanker(), method="both", executor=clusters[2])
    assert r.attrs["cases"] == 144 and r.attrs["failed_cases"] == 0
    assert r.sizes["Hs"] == 6 and r.sizes["Tp"] == 6 and r.sizes["direction_deg"] == 4
    assert float(r["statistics_window"].min()) >= 5 * 3600.0
    std = r["eta_std"]
    time, spectral = std.sel({"method": "time"}), std.sel({"method": "spectral"})
    failures, compared, worst = [], 0, {}
    for dof in ("Heave", "Roll", "Pitch"):
        s = spectral.sel(dof=dof)
        significant = (s / r["Hs"]) >= 0.05 * float((s / r["Hs"]).max())
        error = np.abs(time.sel(dof=dof) / s - 1).where(significant)
        compared += int(significant.sum())
        worst[dof] = float(error.max())
        for index in zip(*np.nonzero((error > 0.05).values)):
            failures.append(f"{dof} at {dict(zip(error.dims, index))}: {100 * float(error.values[index]):.2f} %")
    assert compared >= 300
    assert not failures, "; ".join(failures)
    assert max(worst.values()) < 0.05, worst
    tz = r["eta_tz"]
    for dof in ("Heave", "Roll", "Pitch"):
        s = spectral.sel(dof=dof)
        significant = (s / r["Hs"]) >= 0.05 * float((s / r["Hs"]).max())
        error = np.abs(tz.sel({"method": "time"}).sel(dof=dof) / tz.sel({"method": "spectral"}).sel(dof=dof) - 1)
        assert float(error.where(significant).max()) < 0.03, dof
    # and the spectral statistics with the data's RAO (physics.solve_motion_rao's equation, the
    # simulator's damping) instead of the identified model's: within 5 % too, so the time domain
    # follows the hydrodynamic data, not only its own model
    data_grid = {**grid, "statistics": {**grid["statistics"], "spectral_rao": "data"}}
    data = run_batch(scenario, data_grid, vessel=fitted_tanker(), method="spectral", executor=clusters[2])
    for dof in ("Heave", "Roll", "Pitch"):
        s = data["eta_std"].sel({"method": "spectral"}).sel(dof=dof)
        significant = (s / r["Hs"]) >= 0.05 * float((s / r["Hs"]).max())
        error = np.abs(time.sel(dof=dof) / s - 1).where(significant)
        assert float(error.max()) < 0.05, (dof, float(error.max()))


@pytest.mark.parametrize("workers", [1, 2])
def test_serial_and_local_clusters_give_identical_results(clusters, serial_small, workers):
    """Item 1: the same grid (both methods, criteria, weights) serially and on LocalClusters of one
    and two workers: every variable identical bit for bit."""
    r = run_batch(SMALL_SCENARIO, SMALL_GRID, vessel=fitted_tanker(), method="both", executor=clusters[workers])
    assert r.attrs["executor"] == f"dask.distributed, LocalCluster, {workers} worker(s)"
    assert r.attrs["failed_cases"] == 0 and "operability" in r and "criterion_pass" in r
    assert_identical(serial_small, r)


@pytest.mark.parametrize("workers", [2, 1])
def test_a_killed_worker_costs_only_its_own_case(clusters, serial_small, tmp_path, workers):
    """Item 3: the worker running case 5 kills itself (SIGKILL) in the middle of that case. Every
    other case runs exactly once; case 5 runs again on a live worker (the nanny restarts the dead
    one); the results are complete and identical to the serial run. With one worker, the vessel
    dataset shipped to it is lost as well: it is scattered again and the waiting cases go on."""
    log, flag = tmp_path / "runs.log", tmp_path / "killed.flag"
    case = functools.partial(logged_case, log=str(log), victim=5, flag=str(flag))
    r = run_batch(SMALL_SCENARIO, SMALL_GRID, vessel=fitted_tanker(), method="both", executor=clusters[workers],
                  case_function=case)
    assert flag.exists()  # the victim did kill its worker
    runs = collections.Counter(int(line.split()[1]) for line in log.read_text().splitlines())
    assert runs[5] == 2
    assert {i: n for i, n in runs.items() if i != 5} == {i: 1 for i in range(8) if i != 5}
    assert r.attrs["workers_lost"] == 1 and r.attrs["failed_cases"] == 0
    assert_identical(serial_small, r)


def test_batch_fit_on_the_cluster_ships_each_dataset_and_reports_failures(clusters, tmp_path):
    """batch fit machinery on the cluster with a stand-in fit that can be told to fail
    (tests/batchhelpers.fake_fit; the real fit runs in test_batch_cli): one output per input,
    written by the client; a case whose fit fails is reported and the others are written; the same
    outputs serially."""
    ds, _ = decoupled_box()
    bad = ds.copy()
    bad.attrs = {**ds.attrs, "bad_fit": "1"}
    cases = [FileCase(index=i, name=name, source=f"{name}.nc", options={"states": 3}, dataset=data, function=fake_fit)
             for i, (name, data) in enumerate([("a", ds), ("b", bad), ("c", ds)])]
    rows = run_files(cases, fit_task, clusters[2], tmp_path / "dask", lambda d: "ok", label="fit")
    assert [r.status for r in rows] == ["ok", "failed", "ok"]
    assert "marked bad_fit" in rows[1].message
    assert sorted(p.name for p in (tmp_path / "dask").iterdir()) == ["a.nc", "c.nc"]
    serial = run_files(cases, fit_task, SerialExecutor(), tmp_path / "serial", lambda d: "ok", label="fit")
    assert [r.status for r in serial] == ["ok", "failed", "ok"]
    import hydro2vessel as h2v

    for name in ("a", "c"):
        one, two = h2v.load(tmp_path / "dask" / f"{name}.nc"), h2v.load(tmp_path / "serial" / f"{name}.nc")
        assert int(one["radiation_model_states"].values[0]) == 3
        assert one["radiation_model_C"].equals(two["radiation_model_C"])


def test_any_cluster_by_scheduler_address(clusters, serial_small):
    """--scheduler ADDRESS: a client of a running cluster (here the module's two-worker one)."""
    address = clusters[2].cluster.scheduler_address
    with DaskExecutor(scheduler=address) as executor:
        r = run_batch(SMALL_SCENARIO, SMALL_GRID, vessel=fitted_tanker(), method="both", executor=executor)
    assert r.attrs["executor"] == f"dask.distributed, scheduler {address}, 2 worker(s)"
    assert_identical(serial_small, r)
    assert clusters[2].client.status == "running"  # the cluster outlives the client that joined it


def test_dask_scheduler_address_setting_and_scheduler_file_are_honoured(clusters, tmp_path, monkeypatch):
    """Issue 16: without --scheduler, DASK_SCHEDULER_ADDRESS (dask's scheduler-address setting)
    is the cluster; --scheduler-file (dask scheduler --scheduler-file, dask-mpi) too."""
    import dask

    address = clusters[2].cluster.scheduler_address
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", address)
    dask.config.refresh()
    try:
        with DaskExecutor() as executor:
            assert executor.address == address and executor.cluster is None and executor.workers == 2
    finally:
        monkeypatch.delenv("DASK_SCHEDULER_ADDRESS")
        dask.config.refresh()
    import json

    # the file 'dask scheduler --scheduler-file' writes holds the address (and more)
    (tmp_path / "scheduler.json").write_text(json.dumps({"type": "Scheduler", "address": address}))
    with DaskExecutor(scheduler_file=str(tmp_path / "scheduler.json")) as executor:
        assert executor.address == address and executor.workers == 2
        assert list(executor.map(abs, [-1, -2])) and executor.lost_workers == 0


def test_default_workers_come_from_dask_cpu_count(monkeypatch):
    """dask.system.CPU_COUNT (CPU affinity and cgroup limits), not os.cpu_count()."""
    import dask.system
    import distributed

    seen = {}

    class Stop(Exception):
        pass

    def local_cluster(n_workers, **kwargs):
        seen["n"] = n_workers
        raise Stop

    monkeypatch.setattr(dask.system, "CPU_COUNT", 3)
    monkeypatch.setattr(distributed, "LocalCluster", local_cluster)
    with pytest.raises(Stop):
        DaskExecutor().__enter__()
    assert seen["n"] == 3


def test_graceful_scale_down_is_not_a_lost_worker():
    """Workers retired on purpose (adaptive scale-down, closing) are not reported as lost."""
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=":0") as cluster, \
            Client(cluster) as client:
        executor = DaskExecutor(client=client)
        outcomes = []
        for outcome in executor.map(abs, list(range(-8, 0))):
            outcomes.append(outcome)
            if len(outcomes) == 1:
                client.retire_workers(workers=[sorted(client.scheduler_info()["workers"])[0]])
        assert len(outcomes) == 8 and all(o.ok for o in outcomes)
        assert len(client.scheduler_info()["workers"]) == 1
        assert executor.lost_workers == 0
