"""Helpers of the batch tests that dask workers import (module-level, picklable by reference)."""

from __future__ import annotations

import os
import signal
import time

from hydro2vessel.batch.case import run_case


def logged_case(spec, vessel, *, log, victim=None, flag=None):
    """run_case that records each execution in ``log`` (one line per start: pid index) and, for
    the case ``victim`` on its first attempt (no ``flag`` file yet), kills its own worker process
    in the middle of the case (after a pause in which the client fetches the previous results)."""
    with open(log, "a", encoding="utf-8") as handle:
        handle.write(f"{os.getpid()} {spec.index}\n")
    if spec.index == victim and not os.path.exists(flag):
        with open(flag, "w", encoding="utf-8") as handle:
            handle.write(str(os.getpid()))
        time.sleep(1.0)
        os.kill(os.getpid(), signal.SIGKILL)
    return run_case(spec, vessel)
