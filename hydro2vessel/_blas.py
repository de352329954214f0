"""Run small-matrix loops (the time loop, the fit) with single-threaded BLAS.

The loop is made of many small matrix products (tens of states); a multi-threaded BLAS spends more
on waking and synchronising its threads than on the products, and on a shared machine it was
measured 10x slower (24 ms instead of 2 ms per 2048-step block). ``threadpoolctl`` limits every
BLAS it finds loaded (OpenBLAS, MKL, FlexiBLAS, BLIS; Linux, macOS, Windows). Should it be missing
or fail, a fallback finds OpenBLAS through ``/proc/self/maps`` (Linux only) and calls its
``*openblas_set_num_threads*``.
"""

from __future__ import annotations

import contextlib
import ctypes
import os


def _openblas_handles():
    """(get, set) thread-count functions of the OpenBLAS libraries mapped into this process."""
    handles = []
    try:
        with open("/proc/self/maps", encoding="utf-8", errors="replace") as maps:
            paths = sorted({line.split()[-1] for line in maps if "openblas" in line.lower()
                            and line.split()[-1].startswith("/")})
    except OSError:
        return handles
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for suffix in ("64_", ""):
            for prefix in ("scipy_openblas", "openblas"):
                get = getattr(lib, f"{prefix}_get_num_threads{suffix}", None)
                set_ = getattr(lib, f"{prefix}_set_num_threads{suffix}", None)
                if get is not None and set_ is not None:
                    handles.append((get, set_))
                    break
            else:
                continue
            break
    return handles


@contextlib.contextmanager
def _fallback_limits(wanted: int):
    previous = []
    for get, set_ in _openblas_handles():
        previous.append((set_, get()))
        set_(wanted)
    try:
        yield
    finally:
        for set_, count in previous:
            set_(count)


def _threadpool_limits(wanted: int):
    """threadpoolctl's context manager for the BLAS libraries, or None when it is unavailable."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return None
    try:
        return threadpool_limits(limits=wanted, user_api="blas")
    except Exception:  # noqa: BLE001 - a library threadpoolctl cannot drive: use the fallback
        return None


@contextlib.contextmanager
def single_threaded_blas():
    """Limit BLAS to one thread inside the block (HYDRO2VESSEL_BLAS_THREADS=N for N threads,
    0 to leave BLAS alone)."""
    wanted = int(os.environ.get("HYDRO2VESSEL_BLAS_THREADS", "1"))
    if wanted <= 0:
        yield
        return
    limits = _threadpool_limits(wanted)
    with limits if limits is not None else _fallback_limits(wanted):
        yield
