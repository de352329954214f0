"""Benchmark: the whole MSS-tanker fluid-memory fit against a brute-force baseline, in one run.

hydro2vessel's ``fit`` (all couplings, automatic orders: the order loop stops at the first order
that meets the R^2 rule, stable and passive; then the MIMO passivity repair and the storage) is
timed side by side with a straightforward baseline: the same data preparation (band, wild points),
then a fixed-order SK fit (with stabilisation and the passivity repair) at every order from 2 to 20
for every coupling, picking afterwards the lowest order that meets the rule. Both are timed as
the best of REPEAT runs. Also reported: the per-coupling orders, and where hydro2vessel's order
coincides with MSS's (``tankerABC.mat``), the difference of the frequency responses over the band.

    PYTHONPATH=. python benchmarks/fit.py
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import scipy.io

import hydro2vessel as h2v
from hydro2vessel.fitting import fdi, fit, identification, prepare
from hydro2vessel.fitting.report import load_report

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "sample_data" / "mss-tanker-wamit"
REPEAT = 3
MSS_BAND = (0.03, 3.0)       # a guess at the band chosen by hand for tankerABC.mat
DOFS = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]


def baseline(ds, orders=range(2, 21), thresholds=(0.99, 0.99)):
    """Brute force: the same data preparation as ``fit``, then every order 2..20 for every
    coupling, and the lowest order that meets the rule picked afterwards."""
    labels, pairs = prepare.coupling_labels(ds)
    L, _ = prepare.length_scale(ds)
    prep = identification.prepare_speed(ds, 0, identification.Settings(), pairs, "auto",
                                        prepare.dof_scale(ds, L))
    chosen = {}
    for c, (i, k) in enumerate(prep.to_fit):
        kd = prep.kernel_data(c)
        grid = fdi.check_grid(kd.omega.min(), kd.omega.max(), kd.omega)
        norm = fdi.normalise(kd)
        cands = [fdi.fit_order(kd, n, diagonal=i == k, grid=grid, norm=norm) for n in orders
                 if n <= kd.omega.size // 2]
        ok = [c_ for c_ in cands if c_.meets(thresholds, "both") and c_.stable and (i != k or c_.passive)]
        chosen[(i, k)] = (min(ok, key=lambda c_: c_.order) if ok else max(cands, key=lambda c_: c_.score)).order
    return chosen


def best_time(func, *args, **kwargs):
    times, out = [], None
    for _ in range(REPEAT):
        start = time.perf_counter()
        out = func(*args, **kwargs)
        times.append(time.perf_counter() - start)
    return min(times), out


def mss_comparison(fitted):
    """Orders and frequency-response differences against MSS's tankerABC.mat."""
    abc = scipy.io.loadmat(DATA / "mss-reference" / "tankerABC.mat", simplify_cells=True)["vesselABC"]
    rep = load_report(fitted)["speeds"][0]
    lo, hi = rep["band"]
    w = fitted.omega.values
    w = w[(w >= lo) & (w <= hi)]
    rows = []
    for rec in rep["couplings"]:
        if rec["status"] != "fitted":
            continue
        i, k = DOFS.index(rec["pair"][0]), DOFS.index(rec["pair"][1])
        A = np.atleast_2d(abc["Ar"][i][k])
        if A.size == 0:
            continue
        Bm, Cm = np.atleast_1d(abc["Br"][i][k]).ravel(), np.atleast_1d(abc["Cr"][i][k]).ravel()
        K_mss = np.array([Cm @ np.linalg.solve(1j * x * np.eye(A.shape[0]) - A, Bm) for x in w])
        num = np.asarray(rec["numerator"], float)
        den = np.asarray(rec["denominator"], float)
        s = 1j * w
        K_ours = np.polynomial.polynomial.polyval(s, num) / np.polynomial.polynomial.polyval(s, den)
        diff = np.abs(K_ours - K_mss).max() / np.abs(K_mss).max()
        rows.append((rec["pair_label"], rec["order"], A.shape[0], diff))
    return rows


def main():
    ds = h2v.read(DATA / "tanker.out", particulars=DATA / "particulars.toml")
    fit(ds)                                            # warm-up (imports, caches)
    t_fit, fitted = best_time(fit, ds)
    t_base, orders_base = best_time(baseline, ds)
    rep = load_report(fitted)["speeds"][0]
    ours = {tuple(DOFS.index(x) for x in r["pair"]): r for r in rep["couplings"] if r["status"] == "fitted"}
    print(f"MSS tanker, {len(ours)} couplings, {fitted.sizes['omega']} frequencies "
          f"(band {rep['band'][0]:.3g}..{rep['band'][1]:.3g} rad/s), best of {REPEAT}")
    print(f"  hydro2vessel fit (automatic orders, MIMO repair, storage): {t_fit:8.3f} s")
    print(f"  baseline (SK fit at every order 2..20, then pick):          {t_base:8.3f} s")
    print(f"  ratio baseline / fit: {t_base / t_fit:.1f}x")
    print(f"  {'coupling':<14} {'fit':>4} {'baseline':>8} {'R2_A':>8} {'R2_B':>8}")
    for key, r in sorted(ours.items()):
        print(f"  {r['pair_label']:<14} {r['order']:>4} {orders_base.get(key, '-'):>8} "
              f"{r['r2_A']:8.4f} {r['r2_B']:8.4f}")
    print("  (fit orders can exceed the baseline's where the MIMO passivity repair raised them)")
    compat = fit(ds, mss_compat=True, omega_range=MSS_BAND)
    print("MSS tankerABC.mat (older MSS, interactively chosen band): order and max|K - K_MSS|/max|K_MSS|")
    print(f"  {'':<14} {'default fit':>24}   {'mss_compat, band %g..%g rad/s' % MSS_BAND:>32}")
    for (label, n, n_mss, diff), (_, n_c, _, diff_c) in zip(mss_comparison(fitted), mss_comparison(compat)):
        print(f"  {label:<14} MSS {n_mss:>2} | ours {n:>2} {diff:7.2%}{'' if n == n_mss else ' *':2} | "
              f"ours {n_c:>2} {diff_c:7.2%}{'' if n_c == n_mss else ' *':2}")
    print("  (* orders differ)")


if __name__ == "__main__":
    main()
