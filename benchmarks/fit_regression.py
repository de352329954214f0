"""Before/after check of a change to the fit's internals that must not change its behaviour: every
fixture's default fit (and a few option variants) summarised to JSON by one code version, compared
with another's.

    PYTHONPATH=/path/to/old/tree python benchmarks/fit_regression.py save old.json
    python benchmarks/fit_regression.py save new.json
    python benchmarks/fit_regression.py compare old.json new.json

Compared per case: the coupling statuses and orders, the number of states, the order trials of
each DOF group (poles, A_inf variant, passive, repair) — the same words and integers — and the
response errors (stored and recomputed by ``fitting.response_error``), the passivity test's
verdict and minimum eigenvalue, within ``--atol`` (default 1e-6, absolute).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))


def cases():
    """name -> (dataset factory, fit options): every fixture with A and B, the Soding supply, the
    STF supply at three speeds, and the option variants the tests use."""
    import conftest
    import speedhelpers

    out = {name: ((lambda n=name: conftest.fixture_dataset(n)), {})
           for name in {**conftest.FIXTURE_CASES, **conftest.DERIVED_CASES} if name != "mss-supply-seaway"}
    out["stf-supply-3-speeds"] = (lambda: speedhelpers.stf_dataset(speedhelpers.supply_at_rest()), {})
    out["stf-supply-probe-max4"] = (lambda: speedhelpers.stf_dataset(speedhelpers.supply_at_rest(), speeds=(5.0,)),
                                    {"max_poles": 4})
    out["tanker-ainf-estimate"] = ((lambda: conftest.fixture_dataset("mss-tanker-wamit")), {"ainf": "estimate"})
    out["supply-passivity-check"] = ((lambda: conftest.fixture_dataset("mss-supply-veres")), {"passivity": "check"})
    return out


def _floats(x):
    return [None if not np.isfinite(v) else float(v) for v in np.ravel(np.asarray(x, float))]


def summary(out) -> dict:
    from hydro2vessel.fitting import report, response_error

    rep = report.load_report(out)
    speeds = []
    for rec in rep["speeds"]:
        p = rec.get("passivity", {})
        speeds.append({
            "converged": bool(rec.get("converged")), "states": int(rec.get("states", 0)),
            "response_error_max": rec.get("response_error_max"),
            "passive": p.get("passive"), "stable": p.get("stable"), "min_eigenvalue": p.get("min_eigenvalue"),
            "groups": [{"dofs": g["dof_labels"], "poles": g["poles"], "ainf": g["ainf"], "states": g["states"],
                        "converged": g["converged"],
                        "tried": [{k: v for k, v in t.items() if k != "response_error"} for t in g["tried"]],
                        "tried_errors": [t.get("response_error") for t in g["tried"]],
                        "after_repair": [t.get("response_error_after_repair") for t in g["tried"]]}
                       for g in rec.get("groups", [])],
        })
    stored = out["radiation_model_response_error"].values if "radiation_model_response_error" in out else []
    return {"status": [str(v) for v in np.ravel(out["radiation_model_status"].values)],
            "order": [int(v) for v in np.ravel(out["radiation_model_order"].values)],
            "converged": int(out.attrs.get("radiation_model_converged", -1)),
            "stored_error": _floats(stored),
            "response_error": _floats(response_error(out)["response_error"].values),
            "speeds": speeds}


def save(path, only=None):
    from hydro2vessel.fitting import fit

    result = {}
    for name, (make, options) in cases().items():
        if only and name not in only:
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ds = make()
            t, c = time.perf_counter(), time.process_time()
            out = fit(ds, **options)
            elapsed, cpu = time.perf_counter() - t, time.process_time() - c
        result[name] = summary(out)
        result[name]["time_s"], result[name]["cpu_s"] = elapsed, cpu
        print(f"{name:<28} {elapsed:7.2f} s wall {cpu:7.2f} s cpu", flush=True)
    Path(path).write_text(json.dumps(result, indent=1))


def _close(a, b, atol):
    if a is None or b is None:
        return a is None and b is None
    if isinstance(a, bool) or isinstance(b, bool):
        return a == b
    return abs(float(a) - float(b)) <= atol


def _diff(a, b, atol, where, out):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k in ("time_s", "cpu_s"):
                continue
            if k not in a or k not in b:
                out.append(f"{where}.{k}: only in {'new' if k in b else 'old'}")
                continue
            _diff(a[k], b[k], atol, f"{where}.{k}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{where}: length {len(a)} != {len(b)}")
            return
        for i, (x, y) in enumerate(zip(a, b)):
            _diff(x, y, atol, f"{where}[{i}]", out)
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        if not _close(a, b, atol):
            out.append(f"{where}: {a!r} != {b!r} (|diff| {abs(a - b):.2e})")
    elif a != b and not (a is None and b is None):
        out.append(f"{where}: {a!r} != {b!r}")


def compare(old_path, new_path, atol) -> int:
    old, new = json.loads(Path(old_path).read_text()), json.loads(Path(new_path).read_text())
    bad = 0
    for name in old:
        if name not in new:
            print(f"{name:<28} missing in the new run")
            bad += 1
            continue
        diffs = []
        _diff(old[name], new[name], atol, name, diffs)
        # the errors of the order trials that were not kept are reported, not judged: a trial far
        # above the target (a high order of a group that never converges) is chaotic in its last
        # digits (relocation amplifies round-off), and only the kept model's figures are the fit's
        trials = [line for line in diffs if "tried_errors" in line or "after_repair" in line]
        diffs = [line for line in diffs if line not in trials]
        worst = max([abs(x - y) for x, y in zip(old[name]["response_error"], new[name]["response_error"])
                     if x is not None and y is not None] + [0.0])
        cpu = (f"cpu {old[name]['cpu_s']:6.2f} s -> {new[name]['cpu_s']:6.2f} s" if "cpu_s" in old[name] and "cpu_s" in new[name]
               else f"wall {old[name]['time_s']:6.2f} s -> {new[name]['time_s']:6.2f} s")
        print(f"{name:<28} {cpu}  "
              f"max |d response error| {worst:.1e}  {'same' if not diffs else f'{len(diffs)} DIFFERENCES'}"
              + (f"  ({len(trials)} trial error(s) moved: {'; '.join(t.split('.')[-1] for t in trials[:3])})"
                 if trials else ""))
        for line in diffs[:20]:
            print("    " + line)
        bad += bool(diffs)
    return 1 if bad else 0


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    s = sub.add_parser("save")
    s.add_argument("path")
    s.add_argument("--only", nargs="*")
    c = sub.add_parser("compare")
    c.add_argument("old")
    c.add_argument("new")
    c.add_argument("--atol", type=float, default=1e-6)
    args = parser.parse_args()
    if args.command == "save":
        save(args.path, args.only)
        return 0
    return compare(args.old, args.new, args.atol)


if __name__ == "__main__":
    sys.exit(main())
