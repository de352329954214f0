"""One mutation-fuzzing harness over every reader and every bundled fixture (issue 16).

Two layers, fixed seeds, all in-process:

* **file level**: every input file of every fixture in ``sample_data/`` (WAMIT, VERES, SEAWAY,
  capytaine netCDF, Nemoh, AQWA, HAMS control files) is mutated (truncated, lines deleted,
  duplicated, swapped or blanked, numbers replaced by text or NaN, fields dropped or added; bytes
  cut or flipped for netCDF) and handed as a stream to its ``parse_*`` function. Large tables are
  cut to their first lines first (the parsers take any prefix), so that a mutant costs
  milliseconds.
* **MSS MAT-files**: MSS's own ``tanker.mat`` and ``supply.mat`` cut or with a byte flipped, and
  with one field of ``vessel`` removed, made text, NaN or reshaped (written back with
  ``scipy.io.savemat``), read with the MSS reader.
* **case level** (cross-file cuts): one file of a real case is cut or loses a line while its
  siblings stay good (a truncated ``.out`` beside good numeric files, a VERES run with one file
  cut, a Nemoh result or an AQWA file cut) and the whole case is read with ``hydro2vessel.read``.

The only acceptable outcomes: a result (a dataset that validates without errors, at case level),
or a :class:`~hydro2vessel.errors.Hydro2VesselError` that names the file, with ``FILE:LINE:`` for
every text-file error. Anything else is an internal error. The counts are printed.
"""

from __future__ import annotations

import io
import re
import shutil
import warnings
from collections import Counter

import numpy as np

import hydro2vessel as h2v
from hydro2vessel.errors import Hydro2VesselError, ParseError
from hydro2vessel.formats.aqwa import reader as aqwa
from hydro2vessel.formats.capytaine import reader as capytaine
from hydro2vessel.formats.mss import reader as mss
from hydro2vessel.formats.nemoh import reader as nemoh
from hydro2vessel.formats.veres import reader as veres
from hydro2vessel.formats.veres import seaway
from hydro2vessel.formats.wamit import hams
from hydro2vessel.formats.wamit import reader as wamit
from hydro2vessel.formats._text import TextBuffer

from conftest import sample
from fuzzing import check_outcome, mutants
from test_dropped_inputs import CERTTEST_CONTROL

PREFIX_LINES = 400   # large numeric tables are cut to this many lines before mutating


def _wamit_parser(ext):
    if ext == ".1":
        return wamit.parse_radiation
    if ext in (".7", ".8", ".9"):
        return wamit.parse_drift
    if ext in (".2", ".3", ".3fk", ".3sc", ".4"):
        return wamit.parse_response
    return {".hst": wamit.parse_hst, ".mmx": wamit.parse_mmx, ".out": wamit.parse_out, ".cfg": wamit.parse_cfg,
            ".pot": wamit.parse_pot, ".frc": wamit.parse_frc}[ext]


def _veres_parser(path):
    kind = veres.identify(path)
    return seaway.parse_swy if kind == "swy" else veres.PARSERS[kind]


NEMOH = {"nemoh.cal": nemoh.parse_cal, "hydrostatics.dat": nemoh.parse_hydrostatics, "kh.dat": nemoh.parse_kh}


def _text_files():
    """(label, text, parser, count, shortened) for every text input of every fixture."""
    out = []
    for case in ("mss-tanker-wamit", "wecsim-rm3-wamit", "wecsim-sphere-drift-wamit", ("wecsim-cylinder", "wamit"),
                 "capytaine-cylinder"):
        folder = sample(*((case,) if isinstance(case, str) else case))
        for path in sorted(folder.iterdir()):
            ext = path.suffix.lower()
            if path.is_file() and ext in wamit.EXTENSIONS:
                out.append((path, _wamit_parser(ext)))
    run = sample("mss-supply-shipx")
    out += [(p, _veres_parser(p)) for p in sorted(run.iterdir()) if p.is_file() and veres.identify(p)]
    for folder in (sample("wecsim-cylinder", "nemoh"), sample("capytaine-cylinder", "nemoh")):
        for path in sorted(folder.rglob("*")):
            name = path.name.lower()
            if path.suffix.lower() == ".tec":
                out.append((path, nemoh.parse_tec))
            elif name in NEMOH:
                out.append((path, NEMOH[name]))
    out += [(sample("wecsim-cylinder", "aqwa", "cylinder.AH1"), aqwa.parse_ah1),
            (sample("wecsim-cylinder", "aqwa", "cylinder.LIS"), aqwa.parse_lis)]
    files = []
    for path, parser in out:
        text = path.read_text(encoding="utf-8", errors="replace")
        lines = text.splitlines(keepends=True)
        shortened = False
        if path.suffix.lower() == ".out":        # only the part before the force output is parsed
            end = next((k for k, line in enumerate(lines) if wamit.OUT_HEADER_END in line), len(lines))
            text, shortened = "".join(lines[:end + 3]), True
        elif parser in (wamit.parse_radiation, wamit.parse_response, wamit.parse_drift, wamit.parse_hst,
                        nemoh.parse_tec) and len(lines) > PREFIX_LINES and parser is not nemoh.parse_tec:
            text, shortened = "".join(lines[:PREFIX_LINES]), True
        size = len(text)
        count = 30 if size < 20_000 else (25 if size < 200_000 else (12 if size < 1_000_000 else 5))
        files.append((str(path.relative_to(sample())), text, parser, count, shortened))
    files.append(("HAMS/Input/ControlFile.in", CERTTEST_CONTROL, hams.parse_control, 60, False))
    return files


def _file_outcome(parser, label, text, description, counts, problems):
    name = label.rsplit("/", 1)[-1]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            parser(TextBuffer(text, name))
        counts["parsed"] += 1
    except Hydro2VesselError as error:
        message = str(error)
        if name not in message:
            problems.append(f"{label}: {description}: error without the file name: {message}")
        elif isinstance(error, ParseError) and error.line is None:
            counts["errors without a line"] += 1
            problems.append(f"{label}: {description}: error without a line: {message}")
        elif isinstance(error, ParseError) and not re.search(re.escape(name) + r":\d+: expected", message):
            problems.append(f"{label}: {description}: not FILE:LINE: expected ...: {message}")
        else:
            counts["clear errors"] += 1
    except Exception as error:  # noqa: BLE001 - what the harness exists to find
        counts["internal errors"] += 1
        problems.append(f"{label}: {description}: internal error {type(error).__name__}: {error}")


def _netcdf_mutants(data: bytes, seed: int, count: int):
    rng = np.random.default_rng(seed)
    for n in range(count):
        if n % 2 == 0:
            cut = int(rng.integers(len(data)))
            yield f"cut at byte {cut}", data[:cut]
        else:
            k = int(rng.integers(len(data)))
            yield f"byte {k} flipped", data[:k] + bytes([data[k] ^ 0xFF]) + data[k + 1:]


def _cases(tmp):
    """(label, case folder copy, entry, options, [(file to damage, count)]) for the case layer."""
    def copy(*parts):
        target = tmp / "_".join(parts)
        shutil.copytree(sample(*parts), target, ignore=shutil.ignore_patterns("mss-reference"))
        return target

    tanker, supply, sphere = copy("mss-tanker-wamit"), copy("mss-supply-shipx"), copy("wecsim-sphere-drift-wamit")
    cyl_nemoh, cyl_aqwa = copy("wecsim-cylinder", "nemoh"), copy("wecsim-cylinder", "aqwa")
    particulars = {"particulars": tanker / "particulars.toml"}
    return [
        ("WAMIT tanker", tanker, "tanker.out", particulars,
         [("tanker.out", 14), ("tanker.1", 8), ("tanker.3", 6), ("tanker.4", 4), ("tanker.9", 4), ("tanker.hst", 6),
          ("tanker.frc", 6)]),
        ("WAMIT sphere", sphere, "sphere.1", {"rho": 1000.0, "g": 9.81},
         [("sphere.7", 5), ("sphere.8", 5), ("sphere.pot", 5)]),
        ("VERES supply", supply, ".", {}, [("input.re1", 6), ("input.re8", 4), ("input.re2", 4), ("input.hyd", 6),
                                           ("input.re7", 2)]),
        ("SEAWAY supply", supply, "input.swy", {}, [("input.swy", 4)]),
        ("Nemoh cylinder", cyl_nemoh, ".", {},
         [("Nemoh.cal", 6), ("Results/ExcitationForce.tec", 4), ("Mesh/KH.dat", 4)]),
        ("AQWA cylinder", cyl_aqwa, "cylinder.AH1", {}, [("cylinder.AH1", 4), ("cylinder.LIS", 3)]),
    ]


def test_fuzz_every_reader_and_fixture(tmp_path, capsys):
    counts, problems, per_reader = Counter(), [], Counter()
    for n, (label, text, parser, count, _) in enumerate(_text_files()):
        for description, mutated in mutants(text, seed=16_000 + n, count=count):
            _file_outcome(parser, label, mutated, description, counts, problems)
            counts["file mutants"] += 1
            per_reader[_format_of(parser)] += 1
    for n, path in enumerate((sample("capytaine-cylinder", "cylinder.nc"),
                              sample("wecsim-cylinder", "capytaine", "cylinder_hydrodynamics.nc"))):
        for description, data in _netcdf_mutants(path.read_bytes(), 16_500 + n, 20):
            per_reader["capytaine"] += 1
            _binary_outcome(lambda: capytaine.parse_dataset(capytaine.parse_netcdf(_named_bytes(data, path.name)),
                                                            path.name),
                            path.name, f"{path.name}: {description}", counts, problems)
    for path, mutated in _mat_mutants(tmp_path):
        per_reader["mss"] += 1
        _binary_outcome(lambda: mss.read(mutated), mutated.name, f"{path.name} as {mutated.name}", counts, problems)

    for label, folder, entry, options, damaged in _cases(tmp_path):
        for k, (name, count) in enumerate(damaged):
            original = (folder / name).read_bytes()
            text = original.decode("utf-8", errors="replace")
            for description, mutated in mutants(text, seed=17_000 + 31 * k + len(label), count=count):
                (folder / name).write_text(mutated, encoding="utf-8")
                counts["case mutants"] += 1
                try:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        outcome = check_outcome(lambda: h2v.read(folder / entry, **options),
                                                f"{label}: {name}: {description}", name.rsplit("/", 1)[-1])
                    counts["case " + ("clear errors" if outcome == "error" else "datasets")] += 1
                except AssertionError as failure:
                    problems.append(str(failure))
                except Exception as error:  # noqa: BLE001
                    counts["internal errors"] += 1
                    problems.append(f"{label}: {name}: {description}: internal error {type(error).__name__}: {error}")
            (folder / name).write_bytes(original)

    total = counts["file mutants"] + counts["case mutants"]
    with capsys.disabled():
        print(f"\nfuzz: {total} mutants ({counts['file mutants']} file level over {len(per_reader)} readers "
              f"{dict(sorted(per_reader.items()))}, {counts['case mutants']} case level): "
              f"{counts['clear errors'] + counts['case clear errors']} clear errors with file (and line), "
              f"{counts['parsed'] + counts['case datasets']} parsed or valid datasets, "
              f"{counts['internal errors']} internal errors, {len(problems)} problems")
    assert not problems, "\n".join(problems[:30])
    assert total >= 1000 and counts["internal errors"] == 0
    assert set(per_reader) >= {"wamit", "veres", "seaway", "capytaine", "nemoh", "aqwa", "hams", "mss"}


MAT_FIELDS = ("freqs", "headings", "velocities", "MRB", "C", "A", "B", "Bv", "forceRAO", "motionRAO", "driftfrc",
              "main")


def _mat_mutants(tmp):
    """(source, mutated file) pairs: MSS's own vessel files cut or byte-flipped (binary), and with
    one field of the ``vessel`` structure removed, made text, NaN or reshaped."""
    import scipy.io

    rng = np.random.default_rng(16_900)
    for source in (sample("mss-tanker-wamit", "mss-reference", "tanker.mat"),
                   sample("mss-supply-shipx", "mss-reference", "supply.mat")):
        data = source.read_bytes()
        for n, (_, damaged) in enumerate(_netcdf_mutants(data, 16_800 + len(data) % 97, 12)):
            target = tmp / f"bytes{n}_{source.name}"
            target.write_bytes(damaged)
            yield source, target
        vessel = scipy.io.loadmat(source, squeeze_me=False, struct_as_record=True)["vessel"][0, 0]
        fields = [f for f in MAT_FIELDS if f in vessel.dtype.names]
        for n in range(16):
            field, how = fields[n % len(fields)], ("drop", "text", "nan", "reshape")[int(rng.integers(4))]
            record = {name: vessel[name] for name in vessel.dtype.names if not (how == "drop" and name == field)}
            if how == "text":
                record[field] = "not a number"
            elif how == "nan" and np.issubdtype(np.asarray(vessel[field]).dtype, np.number):
                record[field] = np.full_like(np.asarray(vessel[field], float), np.nan)
            elif how == "reshape" and np.issubdtype(np.asarray(vessel[field]).dtype, np.number):
                record[field] = np.asarray(vessel[field], float).ravel()[:-1]
            target = tmp / f"{how}_{field}_{n}_{source.name}"
            scipy.io.savemat(target, {"vessel": record})
            yield source, target


def _binary_outcome(read, name: str, label: str, counts, problems) -> None:
    """A binary file's mutant: a valid dataset, or an error that names the file (no line to name)."""
    counts["file mutants"] += 1
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            outcome = check_outcome(read, label, name, need_line=False)
        counts["clear errors" if outcome == "error" else "parsed"] += 1
    except AssertionError as failure:
        problems.append(str(failure))
    except Exception as error:  # noqa: BLE001 - what the harness exists to find
        counts["internal errors"] += 1
        problems.append(f"{label}: internal error {type(error).__name__}: {error}")


def _format_of(parser) -> str:
    """The format a parse function belongs to: its module (hams, seaway) or its package (a reader)."""
    parts = parser.__module__.split(".")
    return parts[-2] if parts[-1] == "reader" else parts[-1]


def _named_bytes(data: bytes, name: str):
    stream = io.BytesIO(data)
    stream.name = name
    return stream
