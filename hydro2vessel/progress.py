"""Progress on a terminal, silence when piped.

``for item in progress(items, label="fitting"): ...`` draws a one-line bar on stderr only when
stderr is a terminal (and ``HYDRO2VESSEL_PROGRESS`` is not ``0``), so logs and pipes stay clean.
"""

from __future__ import annotations

import os
import sys
import time
from typing import TypeVar
from collections.abc import Iterable, Iterator

T = TypeVar("T")


def enabled(stream=None) -> bool:
    stream = stream or sys.stderr
    if os.environ.get("HYDRO2VESSEL_PROGRESS", "") == "0":
        return False
    if os.environ.get("HYDRO2VESSEL_PROGRESS", "") == "1":
        return True
    return bool(getattr(stream, "isatty", lambda: False)())


class Progress:
    """A manual progress bar: ``bar.update(n)``; ``bar.close()``."""

    def __init__(self, total: int | None, label: str = "", stream=None, width: int = 30,
                 min_interval: float = 0.1):
        self.total = total
        self.label = label
        self.stream = stream or sys.stderr
        self.width = width
        self.count = 0
        self.start = time.monotonic()
        self.last = 0.0
        self.min_interval = min_interval
        self.active = enabled(self.stream)
        self.suffix = ""

    def update(self, n: int = 1, suffix: str | None = None) -> None:
        self.count += n
        if suffix is not None:
            self.suffix = suffix
        if not self.active:
            return
        now = time.monotonic()
        if now - self.last < self.min_interval and (self.total is None or self.count < self.total):
            return
        self.last = now
        elapsed = now - self.start
        if self.total:
            frac = min(self.count / self.total, 1.0)
            filled = int(round(frac * self.width))
            eta = elapsed / frac - elapsed if frac > 0 else 0.0
            text = (f"\r{self.label} [{'#' * filled}{'.' * (self.width - filled)}] "
                    f"{self.count}/{self.total} {elapsed:5.1f}s eta {eta:5.1f}s {self.suffix}")
        else:
            text = f"\r{self.label} {self.count} {elapsed:5.1f}s {self.suffix}"
        self.stream.write(text[:200])
        self.stream.flush()

    def close(self) -> None:
        if self.active:
            self.last = 0.0
            self.update(0)
            self.stream.write("\n")
            self.stream.flush()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def progress(items: Iterable[T], label: str = "", total: int | None = None, stream=None) -> Iterator[T]:
    """Iterate over ``items`` with a progress bar on a terminal."""
    if total is None:
        try:
            total = len(items)  # type: ignore[arg-type]
        except TypeError:
            total = None
    with Progress(total, label, stream) as bar:
        for item in items:
            yield item
            bar.update(1)
