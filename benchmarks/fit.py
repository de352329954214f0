"""Benchmark: the default fluid-memory fit (vector fitting with common poles, accepted by the
response) on the supply, the tanker, the two-body RM3 and a cylinder, side by side in one run with
MCSimPython's ``system_identification`` (Perez-Fossen joint identification per coupling, order
raised until R^2 >= 0.99) on the supply's A and B, and with hydro2vessel's own FDI route.

Each hydro2vessel fit is timed as the best of REPEAT runs, in process (imports excluded), in wall
time and in CPU time of this process (BLAS single-threaded: on a shared machine the CPU time is the
steadier figure; the load average is printed before and after), and reported with its number of states, the worst response error over DOFs, headings and speeds
(``fitting.response_error``, issue 12's metric) and whether it converged. MCSimPython asks on the
terminal when an order exceeds its maximum; the benchmark answers "n" (skip the coupling), as a
batch run must, and counts the couplings it fitted. It runs in this interpreter when MCSimPython is
importable, else in the interpreter named by MCSIMPYTHON (a separate venv:
``python -m venv /tmp/mcsim && /tmp/mcsim/bin/pip install mcsimpython``).

    PYTHONPATH=. python benchmarks/fit.py
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

import hydro2vessel as h2v
from hydro2vessel.fitting import fit, response_error

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "sample_data"
REPEAT = 3
CASES = {
    "supply (VERES, Soding surge)": (SAMPLE / "mss-supply-shipx" / "input.re7", {"surge_estimate": "soding"}),
    "tanker (WAMIT)": (SAMPLE / "mss-tanker-wamit" / "tanker.out",
                       {"particulars": SAMPLE / "mss-tanker-wamit" / "particulars.toml"}),
    "RM3, two bodies (WAMIT)": (SAMPLE / "wecsim-rm3-wamit" / "rm3.out", {"rho": 1000.0}),
    "cylinder (capytaine)": (SAMPLE / "capytaine-cylinder" / "cylinder.nc", {}),
}

MCSIM_SNIPPET = r"""
import builtins, json, sys, time, numpy as np
builtins.input = lambda prompt="": "n"          # a batch run cannot answer: skip that coupling
import io, contextlib
from MCSimPython.utils import system_identification
data = np.load(sys.argv[1])
w, A, B = data["w"], data["A"], data["B"]
t, c = time.perf_counter(), time.process_time()
with contextlib.redirect_stdout(io.StringIO()):
    MA, Ar, Br, Cr = system_identification(w, A, B, max_order=10)
t, c = time.perf_counter() - t, time.process_time() - c
pairs = [(0, 0), (1, 1), (1, 3), (1, 5), (2, 2), (2, 4), (3, 3), (3, 5), (4, 4), (5, 5)]
fitted = sum(1 for i, k in pairs if isinstance(Ar[i][k], list) and isinstance(Ar[i][k][0], list))
print(json.dumps({"time_s": t, "cpu_s": c, "fitted": fitted, "couplings": len(pairs)}))
"""


def best_of(function, repeat=REPEAT):
    """(best wall time, best CPU time, last result) of ``repeat`` runs."""
    times, cpus, out = [], [], None
    for _ in range(repeat):
        start, cpu = time.perf_counter(), time.process_time()
        out = function()
        times.append(time.perf_counter() - start)
        cpus.append(time.process_time() - cpu)
    return min(times), min(cpus), out


def load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f} {five:.2f} {fifteen:.2f} on {os.cpu_count()} CPUs"


def mcsim(ds) -> dict:
    """MCSimPython's system_identification on the dataset's zero-speed A, B (shape (6, 6, n))."""
    A = np.nan_to_num(ds.added_mass.isel(forward_speed=0).transpose("influenced_dof", "radiating_dof", "omega").values)
    B = np.nan_to_num(ds.radiation_damping.isel(forward_speed=0).transpose("influenced_dof", "radiating_dof",
                                                                          "omega").values)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "ab.npz")
        np.savez(path, w=ds.omega.values, A=A, B=B)
        try:
            import MCSimPython  # noqa: F401

            python = sys.executable
        except ImportError:
            python = os.environ.get("MCSIMPYTHON")
            if not python:
                return {"error": "MCSimPython not installed here and MCSIMPYTHON not set"}
        runs = []
        for _ in range(REPEAT):
            done = subprocess.run([python, "-c", MCSIM_SNIPPET, path], capture_output=True, text=True)
            if done.returncode:
                return {"error": done.stderr.strip().splitlines()[-1] if done.stderr else "failed"}
            runs.append(json.loads(done.stdout.strip().splitlines()[-1]))
    best = min(runs, key=lambda r: r["time_s"])
    best["cpu_s"] = min(r.get("cpu_s", r["time_s"]) for r in runs)
    return best


def main():
    from hydro2vessel._blas import single_threaded_blas
    from hydro2vessel.fitting import identification  # noqa: F401  (import cost outside the timings)

    print(f"fluid-memory fit, best of {REPEAT} (in process; a shared machine: times are provisional)")
    print(f"before: {load()}\n")
    header = (f"{'case':<30} {'method':<22} {'wall':>8} {'cpu':>8} {'states':>7} {'worst response error':>21} "
              f"{'converged':>9}")
    print(header)
    print("-" * len(header))
    supply, supply_vf = None, None
    for name, (path, options) in CASES.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ds = h2v.read(path, **options)
        if supply is None:
            supply = ds
        for method in ("vf", "fdi") if name.startswith("supply") else ("vf",):
            with warnings.catch_warnings(), single_threaded_blas():
                warnings.simplefilter("ignore")
                t, c, out = best_of(lambda: fit(ds, method))
                err = response_error(out)["response_error"]
            if supply_vf is None and method == "vf":
                supply_vf = (t, c, out)
            conv = out.attrs.get("radiation_model_converged", "-")
            print(f"{name:<30} {'hydro2vessel ' + method:<22} {t:>7.2f}s {c:>7.2f}s "
                  f"{int(out.radiation_model_states.max()):>7d} {float(np.nanmax(err.values)):>20.2%} {str(conv):>9}")
    peer = mcsim(supply)
    if "error" in peer:
        print(f"{'supply (VERES, Soding surge)':<30} {'MCSimPython':<22} {'-':>8}  ({peer['error']})")
    else:
        print(f"{'supply (VERES, Soding surge)':<30} {'MCSimPython':<22} {peer['time_s']:>7.2f}s {peer['cpu_s']:>7.2f}s "
              f"{'-':>7} {'-':>21} {peer['fitted']}/{peer['couplings']} couplings fitted")
        t, c, out = supply_vf
        fitted = int(sum(str(v) == "fitted" for v in out.radiation_model_status.values.ravel()))
        print(f"\nsupply: hydro2vessel vf is {peer['time_s'] / t:.1f}x faster than MCSimPython in wall time, "
              f"{peer['cpu_s'] / c:.1f}x in CPU time ({fitted} couplings fitted, every one with data that the response "
              f"notices; MCSimPython {peer['fitted']}/{peer['couplings']})")
    print(f"after: {load()}")


if __name__ == "__main__":
    main()
