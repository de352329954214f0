"""``hydro2vessel report`` (issue 7, point 5): one HTML file, no external resources, holding the
particulars, the check table and the figures."""

from __future__ import annotations

import base64
import re
from html.parser import HTMLParser

import pytest
import scipy.io
from click.testing import CliRunner

import hydro2vessel as h2v
from hydro2vessel.fitting.report import load_report
from hydro2vessel import report
from hydro2vessel.check import run_checks
from hydro2vessel.cli import main
from hydro2vessel.errors import Hydro2VesselError
from hydro2vessel.fitting.statespace import assemble_mimo, store_state_space

from conftest import fitted_dataset, fixture_dataset, sample

pytestmark = pytest.mark.filterwarnings("error")


class _Collect(HTMLParser):
    """Every tag with its attributes (inline SVG included)."""

    def __init__(self):
        super().__init__()
        self.tags = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))


def _tags(page):
    parser = _Collect()
    parser.feed(page)
    return parser.tags


def _assert_self_contained(page):
    assert 'src="http' not in page and "<link" not in page.lower()
    for tag, attrs in _tags(page):
        assert tag not in ("link", "script", "iframe", "object", "embed"), tag
        for name, value in attrs.items():
            if name in ("src", "href", "xlink:href", "action", "poster", "data"):
                assert value.startswith(("data:", "#")), (tag, name, value[:80])
    assert not re.search(r"url\((?!#)", page), "CSS or SVG url() to the outside"
    assert not re.search(r"@import", page)


@pytest.fixture(scope="module")
def fitted_tanker():
    abc = scipy.io.loadmat(sample("mss-tanker-wamit", "mss-reference", "tankerABC.mat"))["vesselABC"][0, 0]
    blocks = {(i, k): (abc["Ar"][i, k], abc["Br"][i, k], abc["Cr"][i, k])
              for i in range(6) for k in range(6) if abc["Ar"][i, k].size > 0}
    return store_state_space(fixture_dataset("mss-tanker-wamit"), [assemble_mimo(blocks, 6)], "mss-reference")


def test_report_is_one_self_contained_file(tmp_path, fitted_tanker):
    path = tmp_path / "report.html"
    page = report.write_report(fitted_tanker, path, dpi=30)
    assert [p.name for p in tmp_path.iterdir()] == ["report.html"]
    assert path.read_text(encoding="utf-8") == page
    _assert_self_contained(page)
    images = [attrs["src"] for tag, attrs in _tags(page) if tag == "img"]
    assert len(images) == 6  # coefficients, motion RAO, force RAO, drift, fit, K(t)
    for src in images:
        assert base64.b64decode(src.split(",", 1)[1]).startswith(b"\x89PNG")
    # particulars and the check table, with the numbers of the dataset and of run_checks
    assert "<td>Lpp</td><td>246 m</td>" in page and "WAMIT 6.314" in page
    for result in run_checks(fitted_tanker):
        assert f"<td>{result.title.replace('>', '&gt;')}</td>" in page
        assert f'<td class="status {report._STATUS_CLASS[result.status]}">{result.status}</td>' in page
    assert "mss-reference (" in page  # the fitted model's method and states


def test_report_of_a_hydro2vessel_fit_has_the_fit_table_and_figures(tmp_path):
    """On a dataset fitted by hydro2vessel.fitting.fit: the fit and K(t) figures and one table row
    per fitted coupling and diagonal entry with the stored order, R^2 and A(inf)."""
    ds = fitted_dataset("capytaine-cylinder")
    page = report.write_report(ds, tmp_path / "fitted.html", dpi=20)
    _assert_self_contained(page)
    assert len([a for t, a in _tags(page) if t == "img"]) == 4  # coefficients, force RAO, fit, K(t)
    assert "<figcaption>Fluid-memory model against the data" in page and "<figcaption>Retardation" in page
    assert f"Method {load_report(ds)['method']}" in page and "Not fitted" not in page
    status = ds.radiation_model_status.values[0]
    shown = 0
    for c, label in enumerate(ds.coupling.values):
        if status[c] != "fitted":
            assert f"<tr><td>{label}</td>" not in page or label.split("-")[0] == label.split("-")[1]
            continue
        shown += 1
        order, r2a, r2b = (ds[f"radiation_model_{n}"].values[0, c] for n in ("order", "r2_A", "r2_B"))
        converged = ds.radiation_model_converged.values[0, c]
        cell = '<td>fitted</td>' if converged else '<td class="status warn">fitted (not converged)</td>'
        row = (f'<tr><td>{label}</td>{cell}<td class="num">{order}</td>'
               f'<td class="num">{r2a:.4f}</td><td class="num">{r2b:.4f}</td>')
        assert row in page, label
        ainf = ds.radiation_model_added_mass_infinite_frequency.values[0, c]
        assert f"{ainf:.6g} (computed)" in page
    assert shown == 7  # 11, 15, 22, 24, 33, 44, 55 of the cylinder
    unfitted = report.build_report(fixture_dataset("wecsim-sphere-drift-wamit"), dpi=20)
    assert "Not fitted (hydro2vessel fit)." in unfitted


def test_svg_report_is_self_contained_with_unique_ids(tmp_path):
    ds = fixture_dataset("wecsim-sphere-drift-wamit")
    page = report.write_report(ds, tmp_path / "sphere.html", image_format="svg")
    _assert_self_contained(page)
    ids = [attrs["id"] for _, attrs in _tags(page) if "id" in attrs]
    assert ids and len(ids) == len(set(ids))
    assert page.count("<svg") == 4  # coefficients, force RAO, drift, K(t): the sphere has no motion RAOs
    assert "Not shown" in page and "motion_rao" in page


def test_cli_report(tmp_path):
    source = tmp_path / "cyl.nc"
    h2v.save(fixture_dataset("wecsim-cylinder-wamit"), source)
    out = tmp_path / "cyl.html"
    result = CliRunner().invoke(main, ["report", str(source), "-o", str(out), "--dpi", "30"])
    assert result.exit_code == 0, result.output
    page = out.read_text(encoding="utf-8")
    _assert_self_contained(page)
    # the cylinder's negative roll restoring is in the table (the check fails; the report is still written)
    assert '<td>heave/roll/pitch restoring &gt; 0</td><td class="status fail">fail</td>' in page


def test_external_references_are_refused(tmp_path, monkeypatch):
    monkeypatch.setattr(report, "build_report", lambda ds, **o: '<img src="https://example.org/x.png">')
    with pytest.raises(Hydro2VesselError, match="external"):
        report.write_report(fixture_dataset("wecsim-sphere-drift-wamit"), tmp_path / "x.html")
    assert not (tmp_path / "x.html").exists()
