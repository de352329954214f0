"""Mutation fuzzing of the WAMIT importer (issue 2, item 6).

Each mutant (truncated, lines deleted/duplicated/swapped, blank lines, numbers replaced by text
or NaN, fields dropped or added) of one file of a real case must end in a dataset that validates
or in a clear error naming the file (with FILE:LINE where a line is at fault) — never another
exception.
"""

from __future__ import annotations

import shutil

import hydro2vessel as h2v

from conftest import sample
from fuzzing import check_outcome, mutants

TANKER_FILES = {"tanker.1": 30, "tanker.3": 30, "tanker.4": 30, "tanker.9": 30, "tanker.hst": 15,
                "tanker.frc": 15, "tanker.pot": 15, "tanker.cfg": 10, "tanker.out": 25}
SPHERE_FILES = {"sphere.7": 8, "sphere.8": 8, "sphere.1": 8, "sphere.frc": 6, "sphere.pot": 6}


def _fuzz(case_dir, tmp_path, files, entry, **options):
    work = tmp_path / "case"
    shutil.copytree(case_dir, work)
    outcomes = []
    for n, (name, count) in enumerate(files.items()):
        original = (work / name).read_bytes()
        text = original.decode()
        for description, mutated in mutants(text, seed=1000 + n, count=count):
            (work / name).write_text(mutated)
            outcomes.append(check_outcome(lambda: h2v.read(work / entry, **options),
                                          f"{name}: {description}", name))
        (work / name).write_bytes(original)
    return outcomes


def test_fuzz_tanker(tmp_path):
    outcomes = _fuzz(sample("mss-tanker-wamit"), tmp_path, TANKER_FILES, "tanker.out")
    assert len(outcomes) == sum(TANKER_FILES.values()) >= 200
    assert outcomes.count("error") > 100  # most mutants are damaged files


def test_fuzz_sphere_with_header_lines(tmp_path):
    outcomes = _fuzz(sample("wecsim-sphere-drift-wamit"), tmp_path, SPHERE_FILES, "sphere.1",
                     rho=1000.0, g=9.81)
    assert len(outcomes) == sum(SPHERE_FILES.values())
