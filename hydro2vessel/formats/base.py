"""What the writers share: canonical vessel datasets to the files other tools read.

:mod:`~hydro2vessel.formats.capytaine.writer` (capytaine netCDF), :mod:`~hydro2vessel.formats.wamit.writer`
(WAMIT numeric files), :mod:`~hydro2vessel.formats.mss.writer` (MSS ``vessel``/``vesselABC`` MAT-files).
One module per target format, each with ``write(ds, path, **options)`` (atomic: a failure
leaves nothing behind) and a function that builds the content without writing it. The
``hydro2vessel export`` command group (``cli/export.py``) exposes them.
"""


class ExportWarning(UserWarning):
    """Part of a dataset that an export leaves out (the target format has no place for it)."""


def require_canonical(ds) -> None:
    """Refuse anything but a canonical vessel dataset (e.g. a raw capytaine file opened with
    ``hydro2vessel.load``): exporters rely on its dimensions and conventions."""
    from .. import dataset as dsm
    from ..errors import ExportError

    needed = (dsm.SPEED, dsm.OMEGA, dsm.DIRECTION, dsm.INFLUENCED, dsm.RADIATING)
    missing = [d for d in needed if d not in ds.dims]
    if missing or ds.attrs.get("time_convention") != dsm.CANONICAL_ATTRS["time_convention"]:
        raise ExportError("not a canonical hydro2vessel dataset" + (f" (no dimension {', '.join(missing)})"
                          if missing else " (its time convention is not exp(+i omega t))")
                          + ": convert the source file first, or name its --format")
