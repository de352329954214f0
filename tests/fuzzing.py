"""Mutation fuzzing shared by the parser tests (the harness: test_fuzz_all.py).

``mutants(text, seed, count)`` yields (description, mutated text) pairs: truncation, deleted or
duplicated lines, a number replaced by text or NaN, a field dropped or added. ``check_outcome``
asserts the only acceptable outcomes of reading a mutant: a dataset that validates without
errors, or a Hydro2VesselError whose message names the file (and a line where one applies).
"""

from __future__ import annotations

import re

import numpy as np
import xarray as xr

from hydro2vessel.errors import Hydro2VesselError
from hydro2vessel.validation import validate

NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[EeDd][-+]?\d+)?")
KINDS = ("truncate", "delete_line", "duplicate_line", "text_for_number", "nan_for_number",
         "drop_field", "add_field", "blank_line", "swap_lines")


def _number_spans(line: str):
    return [m.span() for m in NUMBER.finditer(line)]


class _Prepared:
    """The lines of a text and (lazily) which of them hold numbers: computed once per text, so that
    many mutants of a large file cost one split, not one per mutant."""

    def __init__(self, text: str):
        self.lines = text.splitlines(keepends=True)
        self._candidates = None

    @property
    def candidates(self) -> list[int]:
        if self._candidates is None:
            self._candidates = [i for i, line in enumerate(self.lines) if _number_spans(line)]
        return self._candidates


def mutate(text: str, kind: str, rng: np.random.Generator, prepared: _Prepared | None = None) -> tuple[str, str]:
    prepared = prepared or _Prepared(text)
    lines = list(prepared.lines)
    if not lines:
        return "empty", ""
    k = int(rng.integers(len(lines)))
    if kind == "truncate":
        cut = int(rng.integers(len(text)))
        return f"truncated at byte {cut}", text[:cut]
    if kind == "delete_line":
        return f"line {k + 1} deleted", "".join(lines[:k] + lines[k + 1:])
    if kind == "duplicate_line":
        return f"line {k + 1} duplicated", "".join(lines[:k + 1] + lines[k:])
    if kind == "blank_line":
        return f"blank line before {k + 1}", "".join(lines[:k] + ["\n"] + lines[k:])
    if kind == "swap_lines" and len(lines) > 1:
        j = int(rng.integers(len(lines)))
        lines[k], lines[j] = lines[j], lines[k]
        return f"lines {k + 1} and {j + 1} swapped", "".join(lines)
    # field-level mutations: pick a line with numbers
    candidates = prepared.candidates
    if not candidates:
        return "unchanged", text
    k = candidates[int(rng.integers(len(candidates)))]
    spans = _number_spans(lines[k])
    a, b = spans[int(rng.integers(len(spans)))]
    line = lines[k]
    if kind == "text_for_number":
        lines[k] = line[:a] + "abc" + line[b:]
    elif kind == "nan_for_number":
        lines[k] = line[:a] + "NaN" + line[b:]
    elif kind == "drop_field":
        lines[k] = line[:a] + line[b:]
    elif kind == "add_field":
        lines[k] = line[:b] + " 1.0" + line[b:]
    return f"{kind} on line {k + 1}", "".join(lines)


def mutants(text: str, seed: int, count: int):
    rng = np.random.default_rng(seed)
    prepared = _Prepared(text)
    for n in range(count):
        kind = KINDS[n % len(KINDS)]
        yield mutate(text, kind, rng, prepared)


def check_outcome(read, description: str, filename: str, *, need_line: bool = True):
    """Call ``read()``; accept a valid dataset or a clear error naming ``filename``."""
    try:
        result = read()
    except Hydro2VesselError as error:
        message = str(error)
        assert filename in message, f"{description}: error does not name {filename}: {message}"
        if need_line and getattr(error, "line", None) is not None:
            assert re.search(re.escape(filename) + r":\d+: expected", message), (description, message)
        return "error"
    assert isinstance(result, xr.Dataset), description
    errors = [f for f in validate(result) if f.level == "error"]
    assert not errors, f"{description}: dataset with validation errors {errors}"
    return "dataset"
