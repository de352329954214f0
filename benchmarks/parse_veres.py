"""The ShipX VERES supply run (sample_data/mss-supply-shipx) read by hydro2vessel and by
MCSimPython's VERES readers, side by side in one run.

MCSimPython (a peer, not a dependency: ``pip install MCSimPython`` into the benchmark's venv)
reads .re1 and .re8 with ``utils.read_tf``, .re2 with ``utils.read_wave_drift`` and .re7 with
``utils.read_hydrod``: numbers only, no checks, VERES axes. hydro2vessel's import of the same four
files is complete: every layout line checked, the headers compared across files, canonical axes,
the data moved to CO, headings mirrored to the full circle, the finishing steps of ``convert``.
Two bare conversions of the same numeric bodies, without any check, are printed for scale:
``np.array(text.split(), float)`` (Python's float per number) and ``np.fromstring(text, sep=" ")``
(one C strtod loop per file). Best of N runs each, interleaved.

    python benchmarks/parse_veres.py [--repeat N]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import hydro2vessel as h2v  # noqa: E402

RUN = ROOT / "sample_data" / "mss-supply-shipx"
FILES = [RUN / f"input.{kind}" for kind in ("re1", "re2", "re7", "re8")]
HEADER_LINES = {"re1": 10, "re8": 10, "re7": 11, "re2": 9}


def _bodies() -> list[str]:
    return ["\n".join(path.read_text().splitlines()[HEADER_LINES[path.suffix[1:]]:]) for path in FILES]


def bare_split():
    for body in _bodies():
        np.array(body.split(), dtype=float)


def bare_fromstring():
    for body in _bodies():
        np.fromstring(body, dtype=float, sep=" ")


def hydro2vessel_import():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        h2v.read([str(p) for p in FILES])


def hydro2vessel_parse_only():
    from hydro2vessel.formats.veres import reader as veres

    for path in FILES:
        veres.parse_file(path)


def mcsimpython_readers(utils):
    def run():
        with contextlib.redirect_stdout(io.StringIO()):
            utils.read_tf(str(RUN / "input.re1"), "motion")
            utils.read_tf(str(RUN / "input.re8"), "force")
            utils.read_wave_drift(str(RUN / "input.re2"))
            utils.read_hydrod(str(RUN / "input.re7"))
    return run


def best(func, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return min(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    try:
        from MCSimPython import utils
    except ImportError:
        sys.exit("MCSimPython is not installed: pip install MCSimPython (benchmark only, a peer)")
    peer = mcsimpython_readers(utils)
    runs = {"split": bare_split, "fromstring": bare_fromstring, "ours": hydro2vessel_import,
            "parse": hydro2vessel_parse_only, "peer": peer}
    for func in runs.values():
        func()  # warm-up
    times = {key: [] for key in runs}
    for _ in range(3):
        for key, func in runs.items():
            times[key].append(best(func, args.repeat))
    t = {key: min(values) for key, values in times.items()}
    print("supply run: input.re1 input.re2 input.re7 input.re8 (reading the files included in every line)")
    print(f"MCSimPython read_tf x2, read_wave_drift, read_hydrod          : {t['peer'] * 1e3:8.1f} ms")
    print(f"hydro2vessel complete import (checked, canonical, CO, 36 headings): {t['ours'] * 1e3:8.1f} ms")
    print(f"hydro2vessel parse_* of the four files (checked, VERES axes)  : {t['parse'] * 1e3:8.1f} ms")
    print(f"bare np.array(body.split(), float), no checks                 : {t['split'] * 1e3:8.1f} ms")
    print(f"bare np.fromstring(body, sep=' '), no checks                  : {t['fromstring'] * 1e3:8.1f} ms")
    print(f"speed-up, complete import vs MCSimPython : {t['peer'] / t['ours']:6.2f}x  (target >= 3)")
    print(f"speed-up, parse_* vs MCSimPython         : {t['peer'] / t['parse']:6.2f}x")
    print(f"complete import / bare fromstring        : {t['ours'] / t['fromstring']:6.2f}")


if __name__ == "__main__":
    main()
