"""How batch cases are run: :func:`make_executor` picks the serial executor or a dask cluster.

An executor maps ``function(item, shared[key(item)])`` (or ``function(item)``) over items and
yields one :class:`Outcome` per item as it completes. A case that raises is reported in its
outcome and the batch goes on. dask is optional: without it a batch runs serially, with the same
results (every case is deterministic and BLAS is single-threaded inside it).
"""

from __future__ import annotations

import warnings

from ..errors import Hydro2VesselError
from ..progress import Progress
from .cluster import DaskExecutor
from .outcome import Outcome
from .serial import SerialExecutor

__all__ = ["Outcome", "collect", "dask_available", "make_executor"]


def dask_available() -> bool:
    try:
        import dask  # noqa: F401
        import distributed  # noqa: F401
    except ImportError:
        return False
    return True


def make_executor(scheduler: str | None = None, workers: int | None = None, serial: bool = False,
                  retries: int = 2, scheduler_file: str | None = None):
    """The serial executor (``serial``, or dask not installed) or a :class:`~.cluster.DaskExecutor`
    on the cluster at ``scheduler`` or on a new LocalCluster of ``workers`` processes."""
    if scheduler and scheduler_file:
        raise Hydro2VesselError("--scheduler and --scheduler-file exclude each other")
    scheduler_given = scheduler or scheduler_file
    if serial:
        if scheduler_given:
            raise Hydro2VesselError("--serial and --scheduler exclude each other")
        return SerialExecutor()
    if not dask_available():
        if scheduler_given:
            raise Hydro2VesselError("--scheduler needs dask.distributed: pip install 'hydro2vessel[dask]'")
        warnings.warn("dask is not installed: the batch runs serially in this process "
                      "(pip install 'hydro2vessel[dask]' for a local or remote cluster)", stacklevel=2)
        return SerialExecutor()
    return DaskExecutor(scheduler=scheduler, workers=workers, retries=retries, scheduler_file=scheduler_file)


def collect(outcomes, total: int, label: str, progress: bool | None = None) -> dict:
    """{index: Outcome} from an executor's stream, with a progress bar on a terminal."""
    bar = Progress(total, label)
    if progress is not None:
        bar.active = progress
    results, failed = {}, 0
    try:
        for outcome in outcomes:
            results[outcome.index] = outcome
            failed += not outcome.ok
            bar.update(1, f"{failed} failed" if failed else "")
    finally:
        bar.close()
    return results
