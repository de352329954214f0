"""Every command on every kind of file (issue 16): no internal error (exit 3) anywhere, and every
refusal says what the file is and which command makes the right one (exit 2).

Kinds: a vessel dataset, a fitted one, a simulation output, batch results (hydro2vessel's own
files), a hydrodynamic code's output (capytaine's netCDF), a netCDF file of no known kind and a
text file of no known kind. The files are made once per module from the small capytaine cylinder.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

import hydro2vessel as h2v
from hydro2vessel.cli import COMMANDS, main
from hydro2vessel.kinds import BATCH, FITTED, HYDRO, KINDS, SIMULATION, UNKNOWN, UNKNOWN_NETCDF, VESSEL

from conftest import fitted_dataset, fixture_dataset, sample

SCENARIO = """[simulation]
duration = 10.0
time_step = 0.1
[waves]
spectrum = "jonswap"
Hs = 1.0
Tp = 8.0
n_frequencies = 12
"""


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    from hydro2vessel.batch import run_batch
    from hydro2vessel.batch.executor import make_executor
    from hydro2vessel.simulation import simulate

    folder = tmp_path_factory.mktemp("kinds")
    (folder / "scenario.toml").write_text(SCENARIO)
    (folder / "grid.toml").write_text("[waves]\nTp = [7.0, 9.0]\n")
    vessel, fitted = fixture_dataset("capytaine-cylinder"), fitted_dataset("capytaine-cylinder")
    h2v.save(vessel, folder / "vessel.nc")
    h2v.save(fitted, folder / "fitted.nc")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run = simulate(str(folder / "scenario.toml"), fitted)
        results = run_batch(str(folder / "scenario.toml"), str(folder / "grid.toml"), vessel=fitted,
                            method="spectral", executor=make_executor(serial=True))
    h2v.save(run, folder / "run.nc")
    h2v.save(results, folder / "results.nc")
    xr.Dataset({"temperature": ("x", np.arange(4.0))}).to_netcdf(folder / "other.nc")
    (folder / "notes.txt").write_text("a text file that no reader claims\n1 2 3\n")
    paths = {VESSEL: folder / "vessel.nc", FITTED: folder / "fitted.nc", SIMULATION: folder / "run.nc",
             BATCH: folder / "results.nc", HYDRO: sample("capytaine-cylinder", "cylinder.nc"),
             UNKNOWN_NETCDF: folder / "other.nc", UNKNOWN: folder / "notes.txt"}
    return folder, {k: str(v) for k, v in paths.items()}


# command -> (argv builder (file, output folder, work folder), kinds it accepts)
PLOTS = {"coefficients": (VESSEL, FITTED), "rao": (VESSEL, FITTED), "drift": (VESSEL, FITTED), "irf": (VESSEL, FITTED),
         "fit": (FITTED,), "timeseries": (SIMULATION,), "spectrum": (SIMULATION,), "periods": (VESSEL, FITTED)}
INVOCATIONS = {
    "convert": (lambda f, o, w: ["convert", f, "-o", f"{o}/x.nc"], (HYDRO,)),
    "info": (lambda f, o, w: ["info", f], (VESSEL, FITTED, HYDRO)),
    "check": (lambda f, o, w: ["check", f], (VESSEL, FITTED)),
    "fit": (lambda f, o, w: ["fit", f, "-o", f"{o}/x.nc", "--method", "fdi", "--couplings", "3-3"], (VESSEL, FITTED)),
    "report": (lambda f, o, w: ["report", f, "-o", f"{o}/x.html", "--dpi", "30"], (VESSEL, FITTED)),
    **{f"plot {k}": ((lambda k: lambda f, o, w: ["plot", k, f, "-o", f"{o}/x.png", "--dof", "Heave"])(k), kinds)
       for k, kinds in PLOTS.items()},
    "export capytaine": (lambda f, o, w: ["export", "capytaine", f, "-o", f"{o}/x.nc"], (VESSEL, FITTED, HYDRO)),
    "export wamit": (lambda f, o, w: ["export", "wamit", f, "-o", f"{o}/x"], (VESSEL, FITTED, HYDRO)),
    "export mss": (lambda f, o, w: ["export", "mss", f, "-o", f"{o}/x.mat"], (VESSEL, FITTED, HYDRO)),
    "export mss --abc": (lambda f, o, w: ["export", "mss", f, "-o", f"{o}/x.mat", "--abc", f"{o}/xABC.mat"], (FITTED,)),
    "export openfast": (lambda f, o, w: ["export", "openfast", f, "-o", f"{o}/x"], (VESSEL, FITTED, HYDRO)),
    "export bemio": (lambda f, o, w: ["export", "bemio", f, "-o", f"{o}/x.h5"], (VESSEL, FITTED, HYDRO)),
    "export orcaflex": (lambda f, o, w: ["export", "orcaflex", f, "-o", f"{o}/x.yml"], (VESSEL, FITTED, HYDRO)),
    "export mcsimpython": (lambda f, o, w: ["export", "mcsimpython", f, "-o", f"{o}/x.json"], (VESSEL, FITTED, HYDRO)),
    "simulate": (lambda f, o, w: ["simulate", f"{w}/scenario.toml", "--vessel", f, "-o", f"{o}/x.nc"], (FITTED,)),
    "batch": (lambda f, o, w: ["batch", f"{w}/scenario.toml", "--grid", f"{w}/grid.toml", "--vessel", f, "-o",
                               f"{o}/x.nc", "--method", "spectral", "--serial"], (VESSEL, FITTED)),
    "batch fit": (lambda f, o, w: ["batch", "fit", f, "-o", f"{o}/fits", "--serial", "-O", "couplings=3-3"],
                  (VESSEL, FITTED)),
    "batch convert": (lambda f, o, w: ["batch", "convert", f, "-o", f"{o}/converted", "--serial"], (HYDRO,)),
    "periods": (lambda f, o, w: ["periods", f, "--json"], (VESSEL, FITTED)),
    "maneuvering": (lambda f, o, w: ["maneuvering", f, "-o", f"{o}/x.nc", "--peak-frequencies", "0.6"], (VESSEL, FITTED)),
    "controlmodel": (lambda f, o, w: ["controlmodel", f, "-o", f"{o}/x.json"], (VESSEL, FITTED)),
}
NO_INPUT_FILE = {"template", "formats"}
# how a refusal names each kind (a hydrodynamic code's output by its format)
NAMED = {**{k: v.description for k, v in KINDS.items()}, HYDRO: "capytaine output (a hydrodynamic code's)"}


def test_every_command_is_in_the_table():
    """A new command must say here which kinds it reads (and get checked like the others)."""
    missing = set(COMMANDS) - NO_INPUT_FILE - {name.split()[0] for name in INVOCATIONS}
    assert not missing, f"add {sorted(missing)} to INVOCATIONS"
    writers = {f"export {name}" for name, fmt in h2v.list_formats().items() if fmt.can_write}
    assert not writers - set(INVOCATIONS), f"add {sorted(writers - set(INVOCATIONS))} to INVOCATIONS"


@pytest.fixture
def no_rasterising(monkeypatch):
    """Figures are built, laid out and saved, but not rasterised (the figures' content is the
    plotting tests' business; here it would cost most of the time)."""
    from matplotlib.figure import Figure

    def savefig(self, target, *args, **kwargs):
        if hasattr(target, "write"):
            target.write(b"<svg/>" if kwargs.get("format") == "svg" else b"\x89PNG")
        else:
            with open(target, "wb") as handle:
                handle.write(b"\x89PNG")

    monkeypatch.setattr(Figure, "savefig", savefig)


@pytest.mark.parametrize("command", sorted(INVOCATIONS))
def test_command_on_every_kind(command, files, tmp_path, no_rasterising):
    folder, paths = files
    build, accepted = INVOCATIONS[command]
    runner = CliRunner()
    problems = []
    for kind, path in paths.items():
        out = tmp_path / kind
        out.mkdir()
        result = runner.invoke(main, build(path, str(out), str(folder)), catch_exceptions=False)
        text = result.output + (result.stderr if result.stderr_bytes is not None else "")
        label = f"{command} on {kind}: exit {result.exit_code}: {text.strip()[-400:]}"
        if result.exit_code == 3 or "internal error" in text or "Traceback" in text:
            problems.append(label)
        elif kind in accepted or (kind == FITTED and VESSEL in accepted):
            # accepted: works (0; 1 = a check failed, a batch case failed), or a user error that is
            # not about the kind of file (e.g. the MSS export needs Lpp, which the cylinder lacks)
            if result.exit_code == 2 and "needs" in text and NAMED[kind] in text:
                problems.append(label + " (an accepted kind was refused)")
        elif kind in (UNKNOWN, UNKNOWN_NETCDF) and HYDRO in accepted:
            # the readers take the unknown file: their error names the file
            if result.exit_code not in (1, 2) or path not in text:
                problems.append(label)
        else:
            expected_exit = (1,) if command.startswith("batch ") else (2,)  # batch: a failed case
            wanted = [k for k in accepted if k != FITTED or VESSEL not in accepted]
            makers = [KINDS[k].made_by for k in wanted if k != HYDRO]
            ok = result.exit_code in expected_exit and NAMED[kind] in text.replace("\n", " ")
            ok = ok and (all(m in text for m in makers) if makers else KINDS[HYDRO].description in text)
            if not ok:
                problems.append(label + " (expected a refusal naming the kind and the command that makes one)")
    assert not problems, "\n".join(problems)


def test_own_files_are_told_from_their_header_alone(files, monkeypatch):
    """kinds.own_kind reads only the netCDF header (no xarray decoding, no capytaine parse): it
    names each of hydro2vessel's own kinds as kind_of_file does from the loaded dataset, and
    none for capytaine's results, another netCDF or a text file (negative controls)."""
    from hydro2vessel import kinds

    _, paths = files
    expected = {VESSEL: VESSEL, FITTED: FITTED, SIMULATION: SIMULATION, BATCH: BATCH, HYDRO: None,
                UNKNOWN_NETCDF: None, UNKNOWN: None}
    assert {kind: kinds.kind_of_file(path)[0] for kind, path in paths.items()} == {k: k for k in paths}
    monkeypatch.setattr(xr, "open_dataset", lambda *a, **k: pytest.fail("the header needs no xarray"))
    assert {kind: kinds.own_kind(path) for kind, path in paths.items()} == expected
