"""One self-contained HTML page about a vessel dataset: ``hydro2vessel report``.

The page holds the particulars, the table of :func:`hydro2vessel.check.run_checks`, for a fitted
dataset the identification table of ``hydro2vessel fit``, and the main figures of
:mod:`hydro2vessel.plotting` (with the fit and K(t) figures when fitted), embedded as base64 PNG
(or inline SVG): no external resources, so it can be mailed or archived as one file. The layout is
``templates/report.html``.
"""

from __future__ import annotations

import base64
import html
import io
import json
import re
import string
from importlib import resources

import numpy as np
import xarray as xr

from . import plotting
from ._version import __version__
from .check import FAIL, NA, PASS, UNAVAILABLE, WARN, run_checks, worst_status
from .dataset import DIRECTION, INFLUENCED, OMEGA, SPEED
from .errors import Hydro2VesselError

# (plot function name, keyword options, caption) in page order; each is shown when the data allow
FIGURES = (
    ("coefficients", {}, "Added mass A(ω) with A(0) (marker at ω = 0) and A(∞) (dashed), and potential damping "
                         "B(ω), per DOF pair."),
    ("rao", {"kind": "motion"}, "Motion RAOs per unit wave amplitude: amplitude (rotations in deg/m) and phase "
                                "(lead relative to the wave at the phase reference point)."),
    ("rao", {"kind": "force"}, "First-order wave excitation forces per unit wave amplitude."),
    ("drift", {}, "Mean drift force coefficients per unit wave amplitude squared (signed)."),
    ("fit", {}, "Fluid-memory model against the data per coupling, with the poles of each coupling."),
    ("irf", {}, "Retardation functions K(t) from the damping data (cosine transform with the ω⁻² tail) and "
                "(when fitted) from the model."),
)
_STATUS_CLASS = {PASS: "pass", WARN: "warn", FAIL: "fail", NA: "na", UNAVAILABLE: "na"}


def _esc(value) -> str:
    return html.escape(str(value), quote=True)


def _number(value, unit: str = "") -> str:
    if value is None:
        return "–"
    array = np.atleast_1d(np.asarray(value, float))
    if not np.isfinite(array).any():
        return "not given"
    text = ", ".join(f"{v:.6g}" for v in array)
    text = f"[{text}]" if array.size > 1 else text
    return f"{text} {unit}".strip()


def _scalar_var(ds, name):
    return ds[name].values if name in ds else None


def particulars_rows(ds: xr.Dataset) -> list[tuple[str, str]]:
    """(quantity, value with units) rows describing the vessel and the data."""
    omega = ds[OMEGA].values
    beta = np.degrees(ds[DIRECTION].values)
    rows = [
        ("vessel", ds.attrs.get("vessel_name", "–")),
        ("source", f"{ds.attrs.get('source_code', '?')} {ds.attrs.get('source_version', '')}".strip()),
        ("Lpp", _number(_scalar_var(ds, "Lpp"), "m")),
        ("beam", _number(_scalar_var(ds, "beam"), "m")),
        ("draught at CO", _number(_scalar_var(ds, "draught"), "m")),
        ("mass", _number(_scalar_var(ds, "mass"), "kg")),
        ("displaced volume", _number(_scalar_var(ds, "displacement_volume"), "m³")),
        ("centre of gravity (from CO, x fwd, y stbd, z down)", _number(_scalar_var(ds, "center_of_gravity"), "m")),
        ("centre of buoyancy", _number(_scalar_var(ds, "center_of_buoyancy"), "m")),
        ("radii of gyration about CG", _number(_scalar_var(ds, "radii_of_gyration"), "m")),
        ("water density ρ, gravity g", f"{_number(_scalar_var(ds, 'rho'), 'kg/m³')}, {_number(_scalar_var(ds, 'g'), 'm/s²')}"),
        ("water depth", "deep water" if "water_depth" in ds and not np.isfinite(float(ds["water_depth"].values))
         else _number(_scalar_var(ds, "water_depth"), "m")),
        ("reference point", f"{ds.attrs.get('reference_point_name', '?')} at "
                            f"{_number(_scalar_var(ds, 'reference_point'), 'm')} from CO"),
        ("frequencies", f"{omega.size} from {omega.min():.4g} to {omega.max():.4g} rad/s" if omega.size else "none"),
        ("wave directions", f"{beta.size}: " + ", ".join(f"{b:g}" for b in np.round(beta, 3)) + " deg"),
        ("forward speeds", ", ".join(f"{u:g}" for u in ds[SPEED].values) + " m/s"),
        ("DOFs", " ".join(str(d) for d in ds[INFLUENCED].values)),
        ("hull symmetry", ds.attrs.get("hull_symmetry", "–")),
        ("A(0), A(∞)", f"{ds.attrs.get('added_mass_zero_frequency_source', '–')}, "
                       f"{ds.attrs.get('added_mass_infinite_frequency_source', '–')}"),
    ]
    if "radiation_model" in ds.attrs:
        states = ", ".join(str(int(n)) for n in np.atleast_1d(ds["radiation_model_states"].values))
        rows.append(("fluid-memory model", f"{ds.attrs['radiation_model']} ({states} states)"))
    return rows


def _table(header, rows, classes=None) -> str:
    head = "".join(f"<th>{_esc(h)}</th>" for h in header)
    body = []
    for k, row in enumerate(rows):
        cells = []
        for c, cell in enumerate(row):
            cls = (classes[k][c] if classes else "") or ""
            cells.append(f'<td class="{cls}">{_esc(cell)}</td>' if cls else f"<td>{_esc(cell)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def _checks_html(results) -> str:
    rows, classes = [], []
    for r in results:
        rows.append((r.title, r.status, "" if r.value is None else f"{r.value:.3g}", r.message))
        classes.append(("", f"status {_STATUS_CLASS.get(r.status, 'na')}", "num", ""))
    counts = {s: sum(r.status == s for r in results) for s in (PASS, WARN, FAIL)}
    overall = worst_status(results)
    summary = (f'<p class="summary">Overall: <span class="status {_STATUS_CLASS[overall]}">{_esc(overall)}</span> '
               f"— {counts[PASS]} passed, {counts[WARN]} warning(s), {counts[FAIL]} failed.</p>")
    return summary + _table(("check", "status", "value", "detail"), rows, classes)


def _embed(fig, image_format: str, dpi: int, alt: str, number: int) -> str:
    buffer = io.BytesIO()
    if image_format == "svg":
        fig.savefig(buffer, format="svg")
        svg = buffer.getvalue().decode("utf-8")
        svg = svg[svg.index("<svg"):]  # drop the XML prolog and DOCTYPE: inline SVG in HTML5
        # ids are per document in HTML: give each figure its own (glyphs, clip paths)
        prefix = f"fig{number}-"
        svg = re.sub(r'\bid="([^"]+)"', lambda m: f'id="{prefix}{m.group(1)}"', svg)
        return re.sub(r'(href="#|url\(#)([^")]+)', lambda m: f"{m.group(1)}{prefix}{m.group(2)}", svg)
    fig.savefig(buffer, format="png", dpi=dpi)
    data = base64.b64encode(buffer.getvalue()).decode("ascii")
    return f'<img alt="{_esc(alt)}" src="data:image/png;base64,{data}">'


def _figures_html(ds, image_format: str, dpi: int) -> str:
    parts, skipped = [], []
    for name, options, caption in FIGURES:
        function, _ = plotting.PLOTS[name]
        label = name + (f" ({options['kind']})" if "kind" in options else "")
        try:
            fig = function(ds, **options)
        except Hydro2VesselError as why:
            skipped.append(f"{label}: {why}")
            continue
        parts.append(f"<figure>{_embed(fig, image_format, dpi, label, len(parts))}"
                     f"<figcaption>{_esc(caption)}</figcaption></figure>")
    if skipped:
        parts.append('<p class="note">Not shown: ' + "; ".join(_esc(s) for s in skipped) + ".</p>")
    return "\n".join(parts)


def _fit_html(ds) -> str:
    """The fluid-memory identification per coupling (the JSON report of ``hydro2vessel fit``, as
    :func:`hydro2vessel.fitting.report.table` prints it): fitted couplings and the diagonal
    entries, with order, R² of A and B, stability, passivity and the A(∞) used."""
    from .fitting.report import _fmt as fmt
    from .fitting.report import load_report

    try:
        rep = load_report(ds)
    except KeyError:
        if "radiation_model_A" in ds:
            return (f'<p class="note">Stored model {_esc(ds.attrs.get("radiation_model", "?"))} without an '
                    "identification report.</p>")
        return '<p class="note">Not fitted (hydro2vessel fit).</p>'
    parts = [f"<p>Method {_esc(rep.get('method', '?'))}; settings and every record in the dataset's "
             "<code>radiation_model_report</code> attribute.</p>"]

    for speed in rep.get("speeds", []):
        rows, classes = [], []
        for rec in speed.get("couplings", []):
            status = rec.get("status", "")
            if status.startswith("copied") or status == "not requested" or \
                    (not rec.get("diagonal") and status.startswith("skipped")):
                continue
            fitted = status == "fitted"
            note = status + ("" if not fitted or rec.get("converged", True) else " (not converged)")
            ainf = (f"{rec['ainf']:.6g} ({rec.get('ainf_source', '?')})" if fitted and rec.get("ainf") is not None
                    else "–")
            rows.append((rec.get("pair_label", "?"), note, str(rec.get("order", "–")) if fitted else "–",
                         fmt(rec.get("r2_A")) if fitted else "–", fmt(rec.get("r2_B")) if fitted else "–",
                         fmt(rec.get("stable")) if fitted else "–",
                         fmt(rec.get("passive")) if fitted and rec.get("diagonal") else "–", ainf))
            bad = fitted and not rec.get("converged", True)
            classes.append(("", "status warn" if bad else "", "num", "num", "num", "", "", "num"))
        heading = (f"<h3>forward speed {speed['forward_speed']:g} m/s</h3>" if len(rep["speeds"]) > 1 else "")
        header = ("coupling", "status", "order", "R² A", "R² B", "stable", "passive", "A(∞) used")
        parts.append(heading + _table(header, rows, classes))
        notes = []
        band = speed.get("band")
        if band:
            notes.append(f"band {band[0]:.4g}–{band[1]:.4g} rad/s")
        mimo = speed.get("mimo") or {}
        if mimo:
            notes.append(f"MIMO: {mimo.get('states', 0)} states, min eigenvalue of the Hermitian part of K(iω) "
                         f"(unit-scaled) {fmt(mimo.get('min_eigenvalue_scaled'), '.3g')}")
        if speed.get("removed"):
            notes.append(f"{len(speed['removed'])} data point(s) removed (irregular frequencies, wild points)")
        if notes:
            parts.append(f'<p class="note">{_esc("; ".join(notes))}.</p>')
    return "\n".join(parts)


def _provenance_html(ds) -> str:
    files = ds.attrs.get("source_files")
    rows = []
    try:
        rows = [(f.get("path", "?"), f.get("sha256", "")) for f in json.loads(files)] if files else []
    except (TypeError, ValueError):
        pass
    parts = [_table(("source file", "sha256"), rows)] if rows else []
    history = ds.attrs.get("history", "")
    if history:
        parts.append("<details><summary>history (one line per transformation)</summary>"
                     f"<pre>{_esc(history)}</pre></details>")
    parts.append(f'<p class="note">Frame: {_esc(ds.attrs.get("coordinate_system", "?"))}; '
                 f'{_esc(ds.attrs.get("time_convention", "?"))}; wave direction: '
                 f'{_esc(ds.attrs.get("wave_direction_convention", "?"))}.</p>')
    return "\n".join(parts)


def build_report(ds: xr.Dataset, *, title: str | None = None, image_format: str = "png", dpi: int = 80) -> str:
    """The report page as one HTML string (figures as base64 PNG or inline SVG)."""
    if image_format not in ("png", "svg"):
        raise Hydro2VesselError("the report's images are png or svg")
    results = run_checks(ds)
    name = ds.attrs.get("vessel_name") or ds.attrs.get("source_code", "vessel")
    template = string.Template(resources.files("hydro2vessel.templates").joinpath("report.html").read_text("utf-8"))
    page = template.substitute(
        version=_esc(__version__),
        title=_esc(title or f"{name}: hydrodynamic data report"),
        subtitle=_esc(f"hydro2vessel {__version__} — checks: {worst_status(results)}"),
        particulars=_table(("quantity", "value"), particulars_rows(ds)),
        checks=_checks_html(results),
        fit=_fit_html(ds),
        figures=_figures_html(ds, image_format, dpi),
        provenance=_provenance_html(ds),
    )
    return page


EXTERNAL = re.compile(r"""(?:src|href)\s*=\s*["']\s*(?!data:|#)[^"']+["']""", re.IGNORECASE)


def write_report(ds: xr.Dataset, path, **options) -> str:
    """Write the report atomically; returns the HTML. Refuses to write a page that would load
    anything from outside itself."""
    from .io import write_text_atomic

    page = build_report(ds, **options)
    outside = EXTERNAL.findall(page)
    if outside:
        raise Hydro2VesselError(f"the report would reference external resources: {outside[:3]}")
    write_text_atomic(path, page)
    return page
