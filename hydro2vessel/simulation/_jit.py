"""Optional compilation of the RK4 kernels with numba.

The kernels of :mod:`.rk4` are written once, in the subset of numpy that numba compiles. With
numba installed (``pip install hydro2vessel[fast]``) they run compiled; without it the same
functions run as plain numpy (slower, same results to round-off). ``HYDRO2VESSEL_JIT=0`` forces
the plain path. numba is imported only when a run first needs the kernels (never for linear
runs), and compiled code is cached on disk next to the sources (``cache=True``): the compilation,
some seconds, is paid once per installation.
"""

from __future__ import annotations

import os
import types


def available() -> bool:
    if os.environ.get("HYDRO2VESSEL_JIT", "1") == "0":
        return False
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def compile_module(namespace: dict, names) -> dict:
    """Replace the functions ``names`` of a module namespace by numba dispatchers (when numba is
    available), all before any is called, so that compiled kernels call compiled kernels.
    Returns the plain functions by name."""
    plain = {name: namespace[name] for name in names}
    if available():
        import numba
        for name in names:
            namespace[name] = numba.njit(cache=True, nogil=True)(plain[name])
    return plain


def plain_namespace(plain: dict, namespace: dict, names, extra: dict | None = None) -> dict:
    """A copy of a module's ``namespace`` in which the kernels ``names`` are their plain versions
    (``plain``, rebound to it in turn), then ``extra`` added: plain numpy calling plain numpy, the
    reference of the compiled kernels."""
    namespace = dict(namespace)
    for name in names:
        namespace[name] = rebind(plain[name], namespace)
    namespace.update(extra or {})
    return namespace


def rebind(function, namespace: dict, **replacements):
    """A copy of a plain function whose globals are ``namespace`` with ``replacements``: a plain
    driver that calls some plain and some compiled kernels."""
    globals_ = dict(namespace)
    globals_.update(replacements)
    return types.FunctionType(function.__code__, globals_, function.__name__, function.__defaults__,
                              function.__closure__)
