"""The serial executor: cases one after another in this process (no dask needed)."""

from __future__ import annotations

from .outcome import Outcome, describe_error


class SerialExecutor:
    name = "serial"
    workers = 1

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def describe(self) -> str:
        return "serial (in-process)"

    def map(self, function, items, shared=None, key=None, label: str = "batch"):
        for index, item in enumerate(items):
            try:
                value = function(item, shared[key(item)]) if shared is not None else function(item)
            except Exception as exc:  # noqa: BLE001 - one failed case never stops the batch
                yield Outcome(index=index, error=describe_error(exc))
            else:
                yield Outcome(index=index, value=value)
