"""Shared test helpers: paths of the bundled fixtures (tests never read ../shared)."""

from __future__ import annotations

import contextlib
import os
import warnings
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


# Every bundled fixture the importers read, with the reader options it needs (the sample_data
# README says which files need --rho/--g). Add a case here when an importer lands.
FIXTURE_CASES = {
    "mss-tanker-wamit": (("mss-tanker-wamit", "tanker.out"),
                         {"particulars": ("mss-tanker-wamit", "particulars.toml")}),
    "wecsim-cylinder-wamit": (("wecsim-cylinder", "wamit", "cyl.out"), {"rho": 1000.0}),
    "capytaine-cylinder-wamit": (("capytaine-cylinder", "cylinder.1"),
                                 {"rho": 1025.0, "g": 9.81, "source_code": "capytaine"}),
    "wecsim-rm3-wamit": (("wecsim-rm3-wamit", "rm3.out"), {"rho": 1000.0}),
    "wecsim-sphere-drift-wamit": (("wecsim-sphere-drift-wamit", "sphere.1"), {"rho": 1000.0, "g": 9.81}),
    "mss-supply-veres": (("mss-supply-shipx",), {}),
    "mss-supply-seaway": (("mss-supply-shipx", "input.swy"), {}),
    "capytaine-cylinder": (("capytaine-cylinder", "cylinder.nc"), {}),
    "wecsim-cylinder-capytaine": (("wecsim-cylinder", "capytaine", "cylinder_hydrodynamics.nc"), {}),
    "capytaine-cylinder-nemoh": (("capytaine-cylinder", "nemoh"),
                                 {"rho": 1025.0, "g": 9.81, "water_depth": float("inf")}),
    "wecsim-cylinder-nemoh": (("wecsim-cylinder", "nemoh"), {}),
    "wecsim-cylinder-aqwa": (("wecsim-cylinder", "aqwa", "cylinder.AH1"), {}),
}
# Further imports of the same files, for the tests that need them (not in the every-fixture loops).
DERIVED_CASES = {
    # the strip-theory surge terms estimated as MSS's veres2vessel does (Söding), as in supply.mat
    "mss-supply-veres-soding": (("mss-supply-shipx", "input.re7"), {"surge_estimate": "soding"}),
    # the tanker without its particulars (the writer tests' source)
    "mss-tanker-wamit-bare": (("mss-tanker-wamit", "tanker.out"), {}),
}
_FIXTURE_CACHE: dict = {}
_FIT_CACHE: dict = {}


def fixture_dataset(name: str):
    """A bundled fixture read once per session (treat it as read-only; copy before changing).

    The reader's own warnings (SEAWAY's pitch/roll deviation, AQWA's placeholder inertia) are
    left to the importer tests, which check them, so that tests turning warnings into errors see
    only their own code's."""
    if name not in _FIXTURE_CACHE:

        import hydro2vessel as h2v

        parts, options = {**FIXTURE_CASES, **DERIVED_CASES}[name]
        options = {k: sample(*v) if isinstance(v, tuple) else v for k, v in options.items()}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _FIXTURE_CACHE[name] = h2v.read(sample(*parts), **options)
    return _FIXTURE_CACHE[name]


@pytest.fixture(scope="session")
def wamit_cases():
    """The WAMIT fixtures the writer tests round-trip: cylinder, tanker (without particulars),
    sphere (drift), RM3 (two bodies)."""
    return {"cyl": fixture_dataset("wecsim-cylinder-wamit"), "tanker": fixture_dataset("mss-tanker-wamit-bare"),
            "sphere": fixture_dataset("wecsim-sphere-drift-wamit"), "rm3": fixture_dataset("wecsim-rm3-wamit")}


@contextlib.contextmanager
def no_warning(category=Warning):
    """Warnings of ``category`` become errors inside the block."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", category)
        yield


# fixtures whose default fit is too slow for the suite (RM3: 43 s, two bodies, 417 states) or that
# have nothing to fit (the SEAWAY export has no added mass or damping)
NOT_FITTED = {"wecsim-rm3-wamit": "the two-body RM3 (7 s fit, data not passive: tests/fitting/test_fitting_vf.py)", "mss-supply-seaway": "no A, B in a SEAWAY export"}


def fitted_dataset(name: str):
    """``hydro2vessel.fitting.fit`` of a fixture with default settings, once per session."""
    if name not in _FIT_CACHE:
        from hydro2vessel import fitting

        _FIT_CACHE[name] = fitting.fit(fixture_dataset(name))
    return _FIT_CACHE[name]
