"""Benchmark: reading the ShipX VERES supply run (sample_data/mss-supply-shipx).

Compares, in one run, against a baseline that does the least any parser must do: read each file's
text and convert all its tokens to floats (``np.array(text.split()[k:], float)`` after the header).
Prints the times and the ratios (parse-only and the full canonical import against the baseline).

    PYTHONPATH=. python benchmarks/parse_veres.py [repeats]
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hydro2vessel.completion import finish  # noqa: E402
from hydro2vessel.parsers import veres  # noqa: E402

RUN = ROOT / "sample_data" / "mss-supply-shipx"
FILES = {"re1": 10, "re8": 10, "re7": 11, "re2": 9}   # numeric body starts after these header lines


def best(func, repeats: int) -> float:
    func()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return min(times)


def baseline():
    for kind, skip in FILES.items():
        text = (RUN / f"input.{kind}").read_text()
        lines = text.splitlines()[skip:]
        np.array(" ".join(lines).split(), dtype=float)


def parse_only():
    for kind in FILES:
        veres.parse_file(RUN / f"input.{kind}", kind)


def full_import():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        finish(veres.read(RUN))


def main():
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    t_base = best(baseline, repeats)
    t_parse = best(parse_only, repeats)
    t_full = best(full_import, repeats)
    print(f"baseline (read + float conversion of .re1 .re8 .re7 .re2): {t_base * 1e3:8.1f} ms")
    print(f"parse_* of the same files (layout checked):               {t_parse * 1e3:8.1f} ms  "
          f"ratio {t_parse / t_base:5.2f}")
    print(f"full import (all files, canonical, CO, mirrored):         {t_full * 1e3:8.1f} ms  "
          f"ratio {t_full / t_base:5.2f}")


if __name__ == "__main__":
    main()
