"""What an executor yields per item: :class:`Outcome`, and how a case's exception is described.

Shared by the serial and the dask executor (:mod:`.serial`, :mod:`.cluster`) and by
:mod:`.executor`, which picks one of them; it imports neither.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import Hydro2VesselError


@dataclass(kw_only=True)
class Outcome:
    index: int               # position of the item in the submitted list
    value: object = None
    error: str | None = None
    attempts: int = 1

    @property
    def ok(self) -> bool:
        return self.error is None


def describe_error(exc: BaseException) -> str:
    if isinstance(exc, Hydro2VesselError):
        return str(exc)
    return f"{type(exc).__name__}: {exc}"
