"""Benchmark of ``hydro2vessel batch`` on local dask clusters (issue 8, item 4).

The same grid of time-domain tanker cases (JONSWAP, 200 components, 3 h at dt = 0.1 s each,
exact discretisation) on a LocalCluster of one worker and on one of two workers, timed in one run
after a warm-up batch on each cluster (worker start-up and imports excluded), and serially in this
process for reference; prints the
throughput (cases per second) and the speed-up, with the load average of the machine before and
after (other users of the cores lower the speed-up). The results of the two runs are checked to
be identical.

    PYTHONPATH=. python benchmarks/batch.py [--cases 24] [--hours 3]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

os.environ.setdefault("HYDRO2VESSEL_PROGRESS", "0")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests"))

import numpy as np  # noqa: E402

from simhelpers import fitted_tanker  # noqa: E402  (the tanker with its memory model)

from hydro2vessel.batch import run_batch  # noqa: E402
from hydro2vessel.batch.cluster import DaskExecutor  # noqa: E402
from hydro2vessel.batch.serial import SerialExecutor  # noqa: E402


def scenario(hours):
    return {"waves": {"spectrum": "jonswap", "Hs": 3.0, "Tp": 10.0, "n_frequencies": 200, "drift": "none"},
            "simulation": {"duration": hours * 3600.0, "time_step": 0.1, "output_interval": 0.5}}


def grid(cases):
    tp = np.linspace(6.0, 16.0, max(1, cases // 4)).round(3).tolist()
    return {"waves": {"Tp": tp, "direction_deg": [180.0, 135.0, 90.0, 45.0]}}


def timed(workers, cases, hours, ds):
    with (DaskExecutor(workers=workers) if workers else SerialExecutor()) as executor:
        run_batch(scenario(0.1), grid(2 * workers), vessel=ds, executor=executor, progress=False)  # warm-up
        start = time.perf_counter()
        results = run_batch(scenario(hours), grid(cases), vessel=ds, executor=executor, progress=False)
        return time.perf_counter() - start, results


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=24, help="cases in the grid (a multiple of 4)")
    parser.add_argument("--hours", type=float, default=3.0, help="simulated hours per case")
    args = parser.parse_args()
    ds = fitted_tanker()
    load_before = os.getloadavg()
    one, r1 = timed(1, args.cases, args.hours, ds)
    two, r2 = timed(2, args.cases, args.hours, ds)
    serial, r0 = timed(0, args.cases, args.hours, ds)
    load_after = os.getloadavg()
    n = r1.attrs["cases"]
    same = all(r0[v].values.tobytes() == r1[v].values.tobytes() == r2[v].values.tobytes()
               for v in ("eta_mean", "eta_std", "eta_max", "case_seed"))
    print(f"{n} time-domain cases of the tanker ({args.hours:g} h, dt = 0.1 s, 200 wave components), {os.cpu_count()} CPUs")
    print(f"load average before: {load_before[0]:.2f} {load_before[1]:.2f} {load_before[2]:.2f}; "
          f"after: {load_after[0]:.2f} {load_after[1]:.2f} {load_after[2]:.2f}")
    print(f"serial, in this process: {serial:7.2f} s  {n / serial:6.2f} cases/s")
    print(f"LocalCluster, 1 worker : {one:7.2f} s  {n / one:6.2f} cases/s")
    print(f"LocalCluster, 2 workers: {two:7.2f} s  {n / two:6.2f} cases/s")
    print(f"speed-up 2 vs 1 worker: {one / two:.2f}x (results identical: {same})")


if __name__ == "__main__":
    main()
