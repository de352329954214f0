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
    return fixture_dataset("mss-tanker-wamit")


@pytest.fixture(scope="session")
def tanker_mss():
    """MSS's own conversion of the same tanker (scipy.io.loadmat, simplify_cells)."""
    import scipy.io

    return scipy.io.loadmat(sample("mss-tanker-wamit", "mss-reference", "tanker.mat"),
                            mat_dtype=True, simplify_cells=True)["vessel"]


# Every bundled fixture the current importers read, with the reader options it needs (the
# sample_data README says which files need --rho/--g). Add a case here when an importer lands.
FIXTURE_CASES = {
    "mss-tanker-wamit": (("mss-tanker-wamit", "tanker.out"),
                         {"particulars": ("mss-tanker-wamit", "particulars.toml")}),
    "wecsim-cylinder-wamit": (("wecsim-cylinder", "wamit", "cyl.out"), {"rho": 1000.0}),
    "capytaine-cylinder-wamit": (("capytaine-cylinder", "cylinder.1"),
                                 {"rho": 1025.0, "g": 9.81, "source_code": "capytaine"}),
    "wecsim-rm3-wamit": (("wecsim-rm3-wamit", "rm3.out"), {"rho": 1000.0}),
    "wecsim-sphere-drift-wamit": (("wecsim-sphere-drift-wamit", "sphere.1"), {"rho": 1000.0, "g": 9.81}),
}
_FIXTURE_CACHE: dict = {}


def fixture_dataset(name: str):
    """A bundled fixture read once per session (treat it as read-only; copy before changing)."""
    if name not in _FIXTURE_CACHE:
        import hydro2vessel as h2v

        parts, options = FIXTURE_CASES[name]
        options = {k: sample(*v) if isinstance(v, tuple) else v for k, v in options.items()}
        _FIXTURE_CACHE[name] = h2v.read(sample(*parts), **options)
    return _FIXTURE_CACHE[name]
