"""Run the time loop with single-threaded BLAS.

The loop is made of many small matrix products (tens of states); a multi-threaded OpenBLAS
spends more on waking and synchronising its threads than on the products, and on a shared
machine it was measured 10x slower (24 ms instead of 2 ms per 2048-step block). This is what
``threadpoolctl`` does for OpenBLAS, without the dependency: find the loaded OpenBLAS libraries
(Linux: /proc/self/maps) and call their ``*openblas_set_num_threads*``. Elsewhere, or when the
symbols are missing, it does nothing.
"""

from __future__ import annotations

import contextlib
import ctypes
import os


def _openblas_handles():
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
def single_threaded_blas():
    """Limit OpenBLAS to one thread inside the block (unless HYDRO2VESSEL_BLAS_THREADS says otherwise)."""
    wanted = int(os.environ.get("HYDRO2VESSEL_BLAS_THREADS", "1"))
    handles = _openblas_handles() if wanted > 0 else []
    previous = []
    for get, set_ in handles:
        previous.append((set_, get()))
        set_(wanted)
    try:
        yield
    finally:
        for set_, count in previous:
            set_(count)
