"""The dask executor: cases on a dask.distributed cluster (optional dependency).

* ``DaskExecutor(workers=N)`` starts a LocalCluster of N worker processes with one thread each
  (the simulator is single-threaded numpy; processes avoid the GIL); ``scheduler=ADDRESS`` joins
  any running cluster instead. Workers need hydro2vessel importable, nothing else: the vessel
  datasets (:meth:`map`'s ``shared``) are scattered from the client — up to four are copied to every
  worker, more are placed once and copied where needed — never read from paths by the workers.
* BLAS: dask's nanny starts local workers with OPENBLAS/OMP/MKL_NUM_THREADS=1, and every case runs
  inside :func:`~hydro2vessel._blas.single_threaded_blas` as well. Our LocalCluster does
  not set dask's MALLOC_TRIM_THRESHOLD_ (it slows the simulator's large temporaries, see below)
  and turns off the workers' statistical profiler (it competes for the GIL).
* Faults: results are fetched as soon as each case finishes, so a worker that dies holds at most
  the case it was running. The scheduler re-runs that case on another worker (a LocalCluster
  allows ``retries`` worker deaths per case); a case whose worker died more often, or whose
  shared data were lost with the last worker holding them, is resubmitted by the client up to
  ``retries`` times, with the data scattered again. An exception raised by a case is not retried
  (a case is deterministic): it is reported in that case's outcome.
"""

from __future__ import annotations

import logging
import time
import uuid

from ..errors import Hydro2VesselError
from .outcome import Outcome, describe_error

BROADCAST = 4  # shared datasets up to which each is copied to every worker

# exceptions that mean "the worker (or the data the task needed) went away", not "the case failed"
LOST = ("KilledWorker", "CancelledError", "FutureCancelledError", "CommClosedError", "FutureLost")


def _worker_loss(exc) -> bool:
    return any(cls.__name__ in LOST for cls in type(exc).__mro__)


def _unexpected_removals(client, since: float) -> int | None:
    """Workers the scheduler removed without expecting it (killed, out of memory, network) since
    ``since``; the scale-down of an adaptive cluster and closing workers are expected removals
    (the scheduler's ``remove-worker`` events say which). None when the events are unavailable."""
    try:
        events = client.get_events("all")
    except Exception:  # noqa: BLE001 - an old or restricted scheduler
        return None
    return sum(1 for stamp, msg in events
               if stamp >= since - 1.0 and isinstance(msg, dict) and msg.get("action") == "remove-worker"
               and not msg.get("expected", False))


def _allowed_failures(client) -> str:
    try:
        return str(client.run_on_scheduler(
            lambda dask_scheduler: dask_scheduler.allowed_failures))
    except Exception:  # noqa: BLE001
        return "the scheduler's setting"


class DaskExecutor:
    name = "dask"

    def __init__(self, scheduler: str | None = None, workers: int | None = None, retries: int = 2, client=None,
                 scheduler_file: str | None = None):
        self.address = scheduler
        self.scheduler_file = scheduler_file
        self.n_workers = workers
        self.retries = int(retries)
        self.client = client
        self._own = client is None
        self.cluster = None
        self.lost_workers = 0
        self.started_with = 0

    def __enter__(self):
        import dask
        from distributed import Client, LocalCluster

        if self.client is None:
            if not self.address and not self.scheduler_file:
                # dask's own setting: DASK_SCHEDULER_ADDRESS or scheduler-address in dask's config
                self.address = dask.config.get("scheduler-address", None) or None
            if self.address or self.scheduler_file:
                where = self.address or f"the scheduler file {self.scheduler_file}"
                try:
                    self.client = (Client(self.address) if self.address else
                                   Client(scheduler_file=self.scheduler_file, timeout="30s"))
                except (OSError, TimeoutError, ValueError) as exc:
                    raise Hydro2VesselError(f"cannot reach the dask scheduler at {where}: {exc}") from None
                if self.scheduler_file:
                    self.address = self.client.scheduler.address
            else:
                n = self.n_workers or dask.system.CPU_COUNT or 1  # cgroups and CPU affinity honoured
                settings = {"distributed.scheduler.allowed-failures": self.retries,
                            # dask starts workers with MALLOC_TRIM_THRESHOLD_=65536; an explicit threshold
                            # turns off glibc's dynamic mmap threshold, so every large numpy temporary is
                            # mapped and unmapped again: a case ran 35 % slower. None leaves it unset.
                            "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
                            # the workers' statistical profiler samples every thread's stack every
                            # 10 ms under the GIL: a batch of cases took 1.2x (1 worker) to 1.5x (2) longer
                            "distributed.worker.profile.enabled": False}
                with dask.config.set(settings):
                    self.cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                                dashboard_address=":0", silence_logs=logging.ERROR)
                self.client = Client(self.cluster)
        return self

    def __exit__(self, *exc):
        if self._own and self.client is not None:
            self.client.close()
            if self.cluster is not None:
                self.cluster.close()
            self.client = self.cluster = None
        return False

    @property
    def workers(self) -> int:
        return len(self.client.scheduler_info()["workers"]) if self.client is not None else 0

    def describe(self) -> str:
        where = f"scheduler {self.address}" if self.address else "LocalCluster"
        return f"dask.distributed, {where}, {self.started_with} worker(s)"

    def map(self, function, items, shared=None, key=None, label: str = "batch"):
        from distributed import as_completed

        client = self.client
        token = uuid.uuid4().hex[:8]
        items = list(items)
        data = {}

        def scattered(name):
            future = data.get(name)
            if future is None or future.status != "finished":
                if not client.scheduler_info()["workers"]:
                    client.wait_for_workers(1)  # a nanny is restarting the last worker
                # a few vessels go to every worker (a case finds its vessel where it runs, and one dead
                # worker loses no data); many are placed once and copied where they are needed
                data[name] = future = client.scatter(shared[name], broadcast=len(shared) <= BROADCAST, hash=False)
            return future

        def submit(index, attempt):
            item = items[index]
            args = (item, scattered(key(item))) if shared is not None else (item,)
            future = client.submit(function, *args, key=f"{label}-{index}-{attempt}-{token}", pure=False)
            owner[future.key] = (index, attempt)
            return future

        owner = {}
        before = set(client.scheduler_info()["workers"])
        self.started_with = len(before)
        since = time.time()
        # the loop of this client: with several clients in one process the default one may be another
        completed = as_completed([submit(i, 1) for i in range(len(items))], loop=client.loop, with_results=True,
                                 raise_errors=False)
        for future, result in completed:
            index, attempt = owner.pop(future.key)
            if future.status == "finished":
                yield Outcome(index=index, value=result, attempts=attempt)
            else:
                exc = result[1] if isinstance(result, tuple) and len(result) > 1 else None
                # no exception: the task was lost with its worker or with the data it needed.
                # KilledWorker: the scheduler already ran it again on allowed-failures workers, each
                # of which died: not resubmitted on top of that
                killed = exc is not None and any(c.__name__ == "KilledWorker" for c in type(exc).__mro__)
                lost = exc is None or future.status != "error" or _worker_loss(exc)
                if lost and not killed and attempt <= self.retries:
                    completed.add(submit(index, attempt + 1))
                else:
                    error = describe_error(exc) if exc is not None else f"lost with its worker {attempt} times"
                    if killed:
                        error = (f"the case killed its worker each time it ran (dask's allowed-failures = "
                                 f"{_allowed_failures(client)}): {error}")
                    yield Outcome(index=index, error=error, attempts=attempt)
            future.release()
        losses = _unexpected_removals(client, since)
        if losses is None:  # no event log: workers of this map that went away, however they went
            losses = len(before - set(client.scheduler_info()["workers"]))
        self.lost_workers = losses
        for future in data.values():
            future.release()
