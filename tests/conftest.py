"""Shared test helpers: paths of the bundled fixtures (tests never read ../shared)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "sample_data"

os.environ.setdefault("HYDRO2VESSEL_PROGRESS", "0")


def sample(*parts) -> Path:
    path = SAMPLE.joinpath(*parts)
    assert path.exists(), f"missing fixture {path}"
    return path


@pytest.fixture(scope="session")
def tanker():
    """The MSS tanker, read once per session (canonical, at CO, headings mirrored)."""
    import hydro2vessel as h2v

    return h2v.read(sample("mss-tanker-wamit", "tanker.out"),
                    particulars=sample("mss-tanker-wamit", "particulars.toml"))


@pytest.fixture(scope="session")
def tanker_mss():
    """MSS's own conversion of the same tanker (scipy.io.loadmat, simplify_cells)."""
    import scipy.io

    return scipy.io.loadmat(sample("mss-tanker-wamit", "mss-reference", "tanker.mat"),
                            mat_dtype=True, simplify_cells=True)["vessel"]
