"""Full WAMIT conversion of the MSS tanker against bare ``numpy.loadtxt`` of its numeric files.

The baseline reads the data tables only (.1 .3 .4 .9 with numpy.loadtxt, nothing else). The
conversion does everything ``hydro2vessel convert`` does before writing: .cfg/.pot/.frc/.out/.hst
parsing, sha256 of every input, checks, dimensionalisation, canonical axes, heading mirroring
and the reference point. Both run in this process, interleaved, after a warm-up; the best of N
runs is reported (the minimum is the least noisy estimate on a shared machine).

Run: python benchmarks/parse_wamit.py [--repeat N]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import hydro2vessel as h2v  # noqa: E402

CASE = ROOT / "sample_data" / "mss-tanker-wamit"


def baseline() -> None:
    # .1 starts with the 4-field omega = 0 / infinity lines; skip them (36 lines) so loadtxt can run
    np.loadtxt(CASE / "tanker.1", skiprows=36)
    for ext in ("3", "4", "9"):
        np.loadtxt(CASE / f"tanker.{ext}")


def conversion() -> None:
    h2v.read(CASE / "tanker.out")


def best_of(func, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=30)
    args = parser.parse_args()
    baseline(), conversion()  # warm-up: imports, page cache
    t_base, t_conv = [], []
    for _ in range(3):  # interleave so that both see the same machine load
        t_base.append(best_of(baseline, args.repeat))
        t_conv.append(best_of(conversion, args.repeat))
    base, conv = min(t_base), min(t_conv)
    print(f"numpy.loadtxt of tanker .1 .3 .4 .9 : {base * 1e3:8.2f} ms")
    print(f"hydro2vessel full conversion        : {conv * 1e3:8.2f} ms")
    print(f"ratio conversion / loadtxt          : {conv / base:8.2f}  (target <= 1.5)")


if __name__ == "__main__":
    main()
