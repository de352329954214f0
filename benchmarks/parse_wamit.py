"""WAMIT conversion of a 36-heading set against bare ``numpy.loadtxt`` of its numeric files.

The set is built here from the MSS tanker: read (its 19 headings 0:10:180 mirrored to 36), then
written back in WAMIT's format (``.1 .3 .4 .9 .hst .mmx``, 36 headings 0:10:350) into a temporary
folder, beside the run's own ``.out .frc .pot .cfg``. The baseline reads the data tables only (``numpy.loadtxt`` of .1 .3 .4 .9, nothing else);
the conversion does everything ``hydro2vessel convert`` does before writing (parsing, sha256 of
every input, checks, dimensionalisation, canonical axes, reference point). Both run in this
process, interleaved, after a warm-up; the best of N runs is reported (the minimum is the least
noisy estimate on a shared machine).

Run: python benchmarks/parse_wamit.py [--repeat N]
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import hydro2vessel as h2v  # noqa: E402
from hydro2vessel.formats.wamit import writer as wamit_export  # noqa: E402

CASE = ROOT / "sample_data" / "mss-tanker-wamit"
NUMERIC = (".1", ".3", ".4", ".9")


def build_set(folder: Path) -> Path:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = h2v.read(CASE / "tanker.out")
        assert ds.sizes["wave_direction"] == 36
        wamit_export.write(ds, folder / "tanker36")
    for ext in (".out", ".frc", ".pot", ".cfg"):  # the run's own control and summary files
        shutil.copy(CASE / f"tanker{ext}", folder / f"tanker36{ext}")
    return folder / "tanker36"


def limit_lines(path: Path) -> int:
    """The leading 4-field omega = 0 / infinity lines of a .1 (loadtxt needs 5 fields)."""
    count = 0
    with open(path) as handle:
        for line in handle:
            if len(line.split()) != 4:
                break
            count += 1
    return count


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=20)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        stem = build_set(Path(tmp))
        skip = limit_lines(stem.with_suffix(".1"))

        def baseline() -> None:
            np.loadtxt(stem.with_suffix(".1"), skiprows=skip)
            for ext in NUMERIC[1:]:
                np.loadtxt(stem.with_suffix(ext))

        def conversion() -> None:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                h2v.read(stem.with_suffix(".out"))

        baseline(), conversion()  # warm-up: imports, page cache
        t_base, t_conv = [], []
        for _ in range(3):  # interleave so that both see the same machine load
            t_base.append(best_of(baseline, args.repeat))
            t_conv.append(best_of(conversion, args.repeat))
        base, conv = min(t_base), min(t_conv)
        rows = sum(1 for ext in NUMERIC for _ in open(stem.with_suffix(ext)))
        print(f"36-heading WAMIT set from the tanker: {', '.join(stem.name + e for e in NUMERIC)} ({rows} rows)")
        print(f"numpy.loadtxt of .1 .3 .4 .9     : {base * 1e3:8.2f} ms")
        print(f"hydro2vessel full conversion     : {conv * 1e3:8.2f} ms")
        print(f"ratio conversion / loadtxt       : {conv / base:8.2f}  (target <= 1.5)")


def best_of(func, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return min(times)


if __name__ == "__main__":
    main()
