"""Convert or fit many inputs on the batch machinery: one output per input, a summary table,
failures reported per case without stopping the batch.

* :func:`find_inputs` expands the inputs: glob patterns (``'cases/*/hull.out'``, quoted so that
  the shell leaves them alone; ``**`` recurses), files, and folders of cases (each entry of the
  folder that a reader recognises, or the folder itself when it is one case). Files of one case
  (the same name stem in one folder: ``tanker.out``, ``tanker.1``, ...) count once.
* :func:`output_names`: the input's stem when the stems are unique, else its path relative to the
  inputs' common folder joined with ``_`` (``cases/a/hull.out`` -> ``a_hull``; the stem is dropped
  when every input has the same one: ``a``).
* :func:`run_files` maps :func:`convert_task` or :func:`fit_task` over the cases on an executor;
  the client writes every output (atomically), so workers need no access to the output folder.
  ``convert`` workers read their input files by path (on a remote cluster the inputs must be on a
  file system the workers see); ``fit`` inputs are read here and shipped with the case.
"""

from __future__ import annotations

import csv
import glob
import io
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import Hydro2VesselError
from .executor import collect

GLOB_CHARS = set("*?[")


@dataclass(kw_only=True)
class FileCase:
    index: int
    name: str                   # output stem
    source: str                 # input path as found
    options: dict = field(default_factory=dict)
    dataset: object = None      # fit: the input dataset, read in the client
    function: object = None     # fit: the fitting function


def _recognised(path: Path) -> bool:
    from ..formats import detect_format

    try:
        detect_format(path)
    except Hydro2VesselError:
        return False
    return True


def _folder_cases(folder: Path) -> list:
    if _recognised(folder):
        return [folder]
    found = []
    for child in sorted(folder.iterdir()):
        if child.name.startswith("."):
            continue
        if _recognised(child):
            found.append(child)
        elif child.is_dir():
            found += [p for p in sorted(child.iterdir()) if p.is_file() and _recognised(p)]
    return found


def find_inputs(patterns, kind: str = "hydro") -> list:
    """The input paths of the cases (``kind``: ``hydro`` outputs to convert, or ``dataset``
    netCDF files to fit), in a stable sorted order."""
    paths = []
    for pattern in patterns:
        text = os.fspath(pattern)
        if GLOB_CHARS & set(text) and not os.path.exists(text):
            matches = sorted(glob.glob(text, recursive=True))
            if not matches:
                raise Hydro2VesselError(f"{text}: no input matches this pattern")
            paths += [Path(m) for m in matches]
        elif os.path.isdir(text):
            folder = Path(text)
            found = sorted(folder.glob("*.nc")) if kind == "dataset" else _folder_cases(folder)
            if not found:
                raise Hydro2VesselError(f"{text}: no case in this folder")
            paths += found
        elif os.path.exists(text):
            paths.append(Path(text))
        else:
            raise Hydro2VesselError(f"{text}: no such file or folder")
    unique, seen = [], set()
    for path in paths:
        key = (str(path.resolve().parent), path.stem) if kind == "hydro" and path.is_file() else str(path.resolve())
        if key not in seen:
            seen.add(key)
            unique.append(path)
    return unique


def output_names(paths) -> list:
    """Output stems (see the module docstring); an error when two inputs would share one."""
    paths = [Path(p).resolve() for p in paths]
    stems = [p.stem if p.is_file() else p.name for p in paths]
    if len(set(stems)) == len(stems):
        return stems
    common = Path(os.path.commonpath([str(p.parent) for p in paths]))
    same_stem = len(set(stems)) == 1
    names = []
    for path, stem in zip(paths, stems):
        parts = list(path.parent.relative_to(common).parts) if path.parent != common else []
        names.append("_".join(parts + ([] if same_stem and parts else [stem])))
    duplicated = sorted({n for n in names if names.count(n) > 1})
    if duplicated:
        raise Hydro2VesselError(f"several inputs would be written to the same output ({', '.join(duplicated)}); "
                                "give inputs with distinct names or folders")
    return names


def convert_task(case: FileCase):
    """Read one case (worker side); returns (dataset, seconds)."""
    from ..kinds import refuse_own_files
    from ..formats import read

    start = time.monotonic()
    refuse_own_files(case.source, "batch convert")
    ds = read(case.source, **case.options)
    return ds, time.monotonic() - start


def fit_task(case: FileCase):
    """Fit the memory model of one shipped dataset (worker side); returns (dataset, seconds)."""
    start = time.monotonic()
    ds = case.function(case.dataset, **case.options)
    return ds, time.monotonic() - start


def fitting_function():
    """``hydro2vessel.fitting.fit``, or a clear error while it is not part of this installation."""
    from .. import fitting

    fit = getattr(fitting, "fit", None)
    if fit is None:
        raise Hydro2VesselError("hydro2vessel.fitting.fit is not available in this version of hydro2vessel (the "
                                "fluid-memory identification is not installed); 'batch fit' needs it")
    return fit


@dataclass(kw_only=True)
class Row:
    case: str
    input: str
    output: str
    status: str
    seconds: float
    message: str


def run_files(cases, task, executor, outdir, describe, progress: bool | None = None, label: str = "batch") -> list:
    """Run ``task`` over ``cases``; write each result to OUTDIR/<name>.nc; one :class:`Row` per case."""
    from ..io import save

    os.makedirs(outdir, exist_ok=True)
    rows = {}
    runnable = [c for c in cases if not isinstance(c.dataset, Exception)]
    for case in cases:
        if isinstance(case.dataset, Exception):
            rows[case.index] = Row(case=case.name, input=case.source, output="", status="failed", seconds=0.0,
                                   message=str(case.dataset))
    outcomes = collect(executor.map(task, runnable, label=label), len(runnable), label, progress)
    for position, case in enumerate(runnable):
        outcome = outcomes.get(position)
        if outcome is None or not outcome.ok:
            rows[case.index] = Row(case=case.name, input=case.source, output="", status="failed", seconds=0.0,
                                   message=outcome.error if outcome is not None else "not run")
            continue
        ds, seconds = outcome.value
        path = os.path.join(outdir, case.name + ".nc")
        try:
            save(ds, path)
        except (OSError, TypeError, ValueError, Hydro2VesselError) as exc:
            rows[case.index] = Row(case=case.name, input=case.source, output="", status="failed", seconds=seconds,
                                   message=f"writing {path}: {exc}")
            continue
        rows[case.index] = Row(case=case.name, input=case.source, output=path, status="ok", seconds=seconds,
                               message=describe(ds))
    return [rows[c.index] for c in cases]


def summary_csv(rows) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["case", "input", "output", "status", "seconds", "message"])
    for r in rows:
        writer.writerow([r.case, r.input, r.output, r.status, f"{r.seconds:.2f}", r.message])
    return buffer.getvalue()


def summary_table(rows) -> str:
    """An aligned text table of the rows (case, status, seconds, output or error)."""
    width = max([len("case")] + [len(r.case) for r in rows])
    lines = [f"{'case':<{width}}  status  seconds  output / message"]
    for r in rows:
        detail = f"{r.output}: {r.message}" if r.status == "ok" else r.message
        lines.append(f"{r.case:<{width}}  {r.status:<6}  {r.seconds:7.2f}  {detail}")
    return "\n".join(lines)
