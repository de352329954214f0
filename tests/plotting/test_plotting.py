"""Plots (issue 7, point 3): every kind renders for every fixture it applies to without a warning
(the fit and K(t) plots also for every fixture fitted by ``hydro2vessel.fitting.fit``, the
simulation plots on a real simulator run), and the plotted data are the dataset's values (checked
on the axes' line data, not on pixels), or independent references where the plot computes
something (K(t), the model's A and B: from the fit's stored per-coupling polynomials)."""

from __future__ import annotations

import io

import matplotlib
import numpy as np
import pytest
import scipy.io
import xarray as xr
from click.testing import CliRunner

import hydro2vessel as h2v
from hydro2vessel import plotting
from hydro2vessel.cli import main
from hydro2vessel.errors import Hydro2VesselError
from hydro2vessel.fitting.statespace import assemble_mimo, store_state_space

from conftest import FIXTURE_CASES, NOT_FITTED, fitted_dataset, fixture_dataset, sample

pytestmark = pytest.mark.filterwarnings("error")  # "renders without warnings"

DOFS = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]


def _render(fig, fmt="png") -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format=fmt, dpi=30)
    return buffer.getvalue()


def _axis(fig, gid):
    hits = [ax for ax in fig.axes if ax.get_gid() == gid]
    assert len(hits) == 1, (gid, [ax.get_gid() for ax in fig.axes])
    return hits[0]


def _line(ax, label):
    hits = [line for line in ax.get_lines() if line.get_label() == label]
    assert len(hits) == 1, (label, [line.get_label() for line in ax.get_lines()])
    return hits[0]


@pytest.fixture(scope="module")
def mss_blocks():
    abc = scipy.io.loadmat(sample("mss-tanker-wamit", "mss-reference", "tankerABC.mat"))["vesselABC"][0, 0]
    return {(i, k): (abc["Ar"][i, k].astype(float), abc["Br"][i, k].astype(float), abc["Cr"][i, k].astype(float))
            for i in range(6) for k in range(6) if abc["Ar"][i, k].size > 0}


@pytest.fixture(scope="module")
def fitted_tanker(mss_blocks):
    """The tanker with MSS's own fluid-memory models assembled into the stored model."""
    return store_state_space(fixture_dataset("mss-tanker-wamit"), [assemble_mimo(mss_blocks, 6)], "mss-reference")


# ---------------------------------------------------------------------------------------------
# every kind, every fixture it applies to
# ---------------------------------------------------------------------------------------------
APPLIES = {
    "coefficients": lambda ds: "added_mass" in ds,
    "rao": lambda ds: "excitation_force" in ds or "motion_rao" in ds,
    "drift": lambda ds: "mean_drift_force" in ds,
    "irf": lambda ds: "radiation_damping" in ds,
    "fit": lambda ds: "radiation_model_A" in ds,
}


@pytest.mark.parametrize("kind", list(APPLIES))
@pytest.mark.parametrize("name", list(FIXTURE_CASES))
def test_every_kind_renders_for_every_fixture(name, kind):
    ds = fixture_dataset(name)
    function, _ = plotting.PLOTS[kind]
    options = {"kind": "motion" if "motion_rao" in ds else "force"} if kind == "rao" else {}
    if not APPLIES[kind](ds):
        with pytest.raises(Hydro2VesselError):
            function(ds, **options)
        return
    fig = function(ds, **options)
    assert _render(fig).startswith(b"\x89PNG")
    assert all(ax.get_ylabel() for ax in fig.axes), "every axis has a label with units"
    assert any(ax.get_legend() for ax in fig.axes)


@pytest.mark.parametrize("kind", ["fit", "irf"])
def test_model_plots_render_for_a_fitted_dataset(fitted_tanker, kind):
    fig = plotting.PLOTS[kind][0](fitted_tanker)
    assert _render(fig, "svg").lstrip().startswith(b"<?xml")


def test_plotting_leaves_no_global_state(fitted_tanker):
    before = dict(matplotlib.rcParams)
    backend = matplotlib.get_backend()
    for kind in ("coefficients", "drift"):
        plotting.PLOTS[kind][0](fixture_dataset("wecsim-sphere-drift-wamit"))
    assert dict(matplotlib.rcParams) == before and matplotlib.get_backend() == backend
    import sys

    if "matplotlib.pyplot" in sys.modules:  # no figure registered with pyplot
        assert sys.modules["matplotlib.pyplot"].get_fignums() == []


# ---------------------------------------------------------------------------------------------
# the plotted data
# ---------------------------------------------------------------------------------------------
def test_coefficients_show_the_dataset_values(tanker):
    fig = plotting.coefficients(tanker)
    # for a port/starboard-symmetric hull exactly these couplings are non-zero (fluid-memory §3.1)
    expected = {(0, 0), (0, 2), (0, 4), (1, 1), (1, 3), (1, 5), (2, 2), (2, 4), (3, 3), (3, 5), (4, 4), (5, 5)}
    shown = {(DOFS.index(g.split("/")[1]), DOFS.index(g.split("/")[2])) for g in
             (ax.get_gid() for ax in fig.axes) if g.startswith("added_mass/")}
    assert shown == expected
    w = tanker.omega.values
    for i, j in expected:
        ax = _axis(fig, f"added_mass/{DOFS[i]}/{DOFS[j]}")
        line = _line(ax, "A(ω)")
        np.testing.assert_array_equal(line.get_xdata(), w)
        np.testing.assert_array_equal(line.get_ydata(), tanker.added_mass.values[0, :, i, j])
        assert list(_line(ax, "A(0)").get_xdata()) == [0.0]
        assert list(_line(ax, "A(0)").get_ydata()) == [tanker.added_mass_zero_frequency.values[0, i, j]]
        assert set(_line(ax, "A(∞)").get_ydata()) == {tanker.added_mass_infinite_frequency.values[0, i, j]}
        b = _line(_axis(fig, f"radiation_damping/{DOFS[i]}/{DOFS[j]}"), "B(ω)")
        np.testing.assert_array_equal(b.get_ydata(), tanker.radiation_damping.values[0, :, i, j])
    assert "[kg m²]" in _axis(fig, "added_mass/Roll/Roll").get_ylabel()
    assert "[kg m]" in _axis(fig, "added_mass/Surge/Pitch").get_ylabel()
    assert "[N s/m]" in _axis(fig, "radiation_damping/Heave/Heave").get_ylabel()
    assert "[N m s]" in _axis(fig, "radiation_damping/Yaw/Yaw").get_ylabel()


def test_coefficients_dof_selection_and_errors(tanker):
    fig = plotting.coefficients(tanker, ["Heave", "Pitch"])
    assert sorted(ax.get_gid() for ax in fig.axes if ax.get_gid().startswith("added_mass/")) == \
        ["added_mass/Heave/Heave", "added_mass/Heave/Pitch", "added_mass/Pitch/Pitch"]
    with pytest.raises(Hydro2VesselError, match="'Bogus' is not in the data"):
        plotting.coefficients(tanker, ["Bogus"])
    with pytest.raises(Hydro2VesselError, match="forward speed 3"):
        plotting.coefficients(tanker, speed=3.0)


def test_multibody_labels_and_default_rows_stay_readable():
    rm3 = fixture_dataset("wecsim-rm3-wamit")
    fig = plotting.coefficients(rm3)
    rows = [ax for ax in fig.axes if ax.get_gid().startswith("added_mass/")]
    assert len(rows) <= 16
    assert "added_mass/float__Heave/float__Heave" in {ax.get_gid() for ax in rows}
    fig = plotting.coefficients(rm3, ["spar__Heave"])
    assert [ax.get_gid() for ax in fig.axes][0] == "added_mass/spar__Heave/spar__Heave"


@pytest.mark.parametrize("kind, variable", [("motion", "motion_rao"), ("force", "excitation_force")])
def test_rao_amplitude_and_phase_are_the_dataset_values(tanker, kind, variable):
    fig = plotting.rao(tanker, kind=kind)
    beta = np.degrees(tanker.wave_direction.values)
    for k, dof in enumerate(DOFS):
        amp_ax = _axis(fig, f"{variable}/{dof}/amplitude")
        phase_ax = _axis(fig, f"{variable}/{dof}/phase")
        labels = [line.get_label() for line in amp_ax.get_lines()]
        assert labels == ["β = 0°", "β = 90°", "β = 180°"]  # 0, 45, 90, 135, 180 where present
        rotation = kind == "motion" and k >= 3
        for label in labels:
            b = int(np.nonzero(np.isclose(beta, float(label[4:-1])))[0][0])
            x = tanker[variable].values[0, :, b, k]
            np.testing.assert_allclose(_line(amp_ax, label).get_ydata(),
                                       np.abs(x) * (180 / np.pi if rotation else 1.0), rtol=1e-12)
            phase = _line(phase_ax, label).get_ydata()
            shown = np.isfinite(phase)
            np.testing.assert_allclose(np.exp(1j * np.radians(phase[shown])), np.exp(1j * np.angle(x[shown])),
                                       atol=1e-12)
        unit = {"motion": ("m/m", "deg/m"), "force": ("N/m", "N m/m")}[kind][k >= 3]
        assert f"[{unit}]" in amp_ax.get_ylabel()
    fig = plotting.rao(tanker, ["Roll"], kind=kind, headings=[270, 90])
    assert [line.get_label() for line in _axis(fig, f"{variable}/Roll/amplitude").get_lines()] == \
        ["β = 270°", "β = 90°"]
    with pytest.raises(Hydro2VesselError, match="heading 95 deg"):
        plotting.rao(tanker, headings=[95])


def test_drift_is_the_dataset_values(tanker):
    fig = plotting.drift(tanker, ["Surge", "Yaw"], headings=[180, 150])
    for k, dof in ((0, "Surge"), (5, "Yaw")):
        ax = _axis(fig, f"mean_drift_force/{dof}")
        for label, b in (("β = 180°", 18), ("β = 150°", 15)):
            np.testing.assert_array_equal(_line(ax, label).get_ydata(), tanker.mean_drift_force.values[0, :, b, k])
    assert "[N/m²]" in _axis(fig, "mean_drift_force/Surge").get_ylabel()
    assert "[N m/m²]" in _axis(fig, "mean_drift_force/Yaw").get_ylabel()


def _k33(mss_blocks):
    A, _, C = mss_blocks[(2, 2)]  # MSS's tf2ss form: den = [1, -A[0]], num = C
    return C.ravel(), np.concatenate([[1.0], -A[0]])


def test_fit_shows_data_and_the_model_from_its_transfer_function(fitted_tanker, mss_blocks):
    fig = plotting.fit(fitted_tanker)
    gids = {ax.get_gid() for ax in fig.axes}
    assert {f"fit/{DOFS[i]}/{DOFS[k]}/radiation_damping" for i, k in mss_blocks if i <= k} <= gids
    num, den = _k33(mss_blocks)
    b_ax = _axis(fig, "fit/Heave/Heave/radiation_damping")
    model = _line(b_ax, "model")
    w = np.asarray(model.get_xdata())
    K = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    np.testing.assert_allclose(model.get_ydata(), K.real, rtol=1e-9, atol=1e-9 * np.abs(K).max())
    ainf = float(fitted_tanker.added_mass_infinite_frequency.values[0, 2, 2])
    a_model = _line(_axis(fig, "fit/Heave/Heave/added_mass"), "model").get_ydata()
    np.testing.assert_allclose(a_model, ainf + K.imag / w, rtol=1e-9)
    np.testing.assert_array_equal(_line(b_ax, "data").get_ydata(), fitted_tanker.radiation_damping.values[0, :, 2, 2])
    poles = _axis(fig, "fit/Heave/Heave/poles").get_lines()[0]
    np.testing.assert_allclose(np.sort_complex(np.asarray(poles.get_xdata()) + 1j * np.asarray(poles.get_ydata())),
                               np.sort_complex(np.roots(den)), rtol=1e-9)


def test_irf_from_data_and_model(fitted_tanker, mss_blocks):
    """Model line: the analytic inverse Laplace transform of MSS's second-order K33. Data line: the
    cosine transform of WAMIT's B33, which that fit approximates: K(0+) within 3 %, rms 6 % of
    K(0+) (the irregular-frequency spikes of this run, which MSS's fit smooths, make it ring)."""
    fig = plotting.irf(fitted_tanker, ["Heave"])
    ax = _axis(fig, "irf/Heave/Heave")
    model = _line(ax, "model")
    t = np.asarray(model.get_xdata())
    num, den = _k33(mss_blocks)
    p = np.roots(den)  # K(s) = c s / ((s - p1)(s - p2)): residues c p_k / (p_k - p_other)
    analytic = np.real(num[0] * (p[0] * np.exp(p[0] * t) - p[1] * np.exp(p[1] * t)) / (p[0] - p[1]))
    np.testing.assert_allclose(model.get_ydata(), analytic, atol=1e-9 * np.abs(analytic).max())
    data = np.asarray(_line(ax, "from B(ω) (cosine transform + tail)").get_ydata())
    assert abs(data[0] / analytic[0] - 1) < 0.05
    assert np.sqrt(np.mean((data - analytic) ** 2)) < 0.1 * analytic[0]
    assert t[-1] < 120 and np.diff(t).max() <= 2 * np.pi / (20 * fitted_tanker.omega.values[-1]) + 1e-12
    assert "[N/m]" in ax.get_ylabel()


# ---------------------------------------------------------------------------------------------
# hydro2vessel's own fits
# ---------------------------------------------------------------------------------------------
FITTED = [name for name in FIXTURE_CASES if name not in NOT_FITTED]
OWN_FITS = ["mss-tanker-wamit", "mss-supply-veres-soding", "capytaine-cylinder"]


@pytest.mark.parametrize("kind", ["fit", "irf"])
@pytest.mark.parametrize("name", FITTED)
def test_model_plots_render_for_every_fitted_fixture(name, kind):
    ds = fitted_dataset(name)
    fig = plotting.PLOTS[kind][0](ds)
    assert _render(fig).startswith(b"\x89PNG")
    assert all(ax.get_ylabel() for ax in fig.axes) and any(ax.get_legend() for ax in fig.axes)


def _stored_tf(ds, i, k):
    """K_ik = N/D of the fit's per-coupling results (ascending powers stored; descending here)."""
    c = list(ds.coupling.values).index(f"{DOFS[i]}-{DOFS[k]}")
    n = int(ds.radiation_model_order.values[0, c])
    return (ds.radiation_model_numerator.values[0, c, :n][::-1],
            ds.radiation_model_denominator.values[0, c, :n + 1][::-1], c)


def _fitted_pairs(ds):
    status = ds.radiation_model_status.values[0]
    pairs = set()
    for c, label in enumerate(ds.coupling.values):
        i, k = (DOFS.index(x) for x in str(label).split("-"))
        if status[c] == "fitted" or str(status[c]).startswith("copied"):
            pairs.add((min(i, k), max(i, k)))
    return pairs


@pytest.mark.parametrize("name", OWN_FITS)
def test_fit_plot_of_a_hydro2vessel_fit(name):
    """The model lines are the fit's own transfer functions N/D per coupling (not the assembled
    model the plot evaluates), with the A(inf) the fit used; the data lines the dataset's."""
    ds = fitted_dataset(name)
    fig = plotting.fit(ds)
    shown = {(DOFS.index(g.split("/")[1]), DOFS.index(g.split("/")[2])) for g in
             (ax.get_gid() for ax in fig.axes) if g.endswith("/radiation_damping")}
    assert shown == _fitted_pairs(ds)
    for i, k in shown:
        num, den, c = _stored_tf(ds, i, k)
        b_ax = _axis(fig, f"fit/{DOFS[i]}/{DOFS[k]}/radiation_damping")
        model = _line(b_ax, "model")
        w = np.asarray(model.get_xdata())
        K = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
        scale = np.abs(K).max()
        np.testing.assert_allclose(model.get_ydata(), K.real, rtol=0, atol=1e-8 * scale)
        ainf = float(ds.radiation_model_added_mass_infinite_frequency.values[0, c])
        a_model = _line(_axis(fig, f"fit/{DOFS[i]}/{DOFS[k]}/added_mass"), "model").get_ydata()
        np.testing.assert_allclose(a_model, ainf + K.imag / w, rtol=0, atol=1e-8 * np.abs(K.imag / w).max())
        np.testing.assert_array_equal(_line(b_ax, "data").get_ydata(), ds.radiation_damping.values[0, :, i, k])
        plotted = _axis(fig, f"fit/{DOFS[i]}/{DOFS[k]}/poles").get_lines()[0]
        poles = ds.radiation_model_poles.values[0, c]
        shown_poles = np.asarray(plotted.get_xdata()) + 1j * np.asarray(plotted.get_ydata())
        np.testing.assert_allclose(np.sort_complex(shown_poles), np.sort_complex(poles[np.isfinite(poles)]), rtol=1e-7)


def _damping_kernel(omega, B, t):
    """(2/pi) int_0^inf B cos(w t) dw for B linear between the data points, B(0) = 0 and
    B(w_N) w_N^2 / w^2 above the data, by brute-force quadrature (trapezoid on a 2000-times finer
    grid; the tail by QAWO to 100 w_N plus the leading asymptotic term beyond), independent of the
    cosine-transform code."""
    from scipy.integrate import quad

    nodes = np.concatenate([[0.0], omega])
    fine = np.concatenate([np.linspace(a, b, 2000, endpoint=False) for a, b in zip(nodes[:-1], nodes[1:])]
                          + [[nodes[-1]]])
    b = np.interp(fine, nodes, np.concatenate([[0.0], B]))
    beta, top = B[-1] * omega[-1] ** 2, omega[-1]
    out = []
    for ti in t:
        body = np.trapezoid(b * np.cos(fine * ti), fine)
        far = 100 * top
        tail = beta / top if ti == 0 else (quad(lambda w: beta / w**2, top, far, weight="cos", wvar=ti, limit=500)[0]
                                           - beta * np.sin(far * ti) / (far**2 * ti))
        out.append(2 / np.pi * (body + tail))
    return np.array(out)


@pytest.mark.parametrize("name", OWN_FITS)
def test_irf_of_a_hydro2vessel_fit(name):
    """Model line: the inverse Laplace transform of the fit's own N/D per coupling (residues at
    the stored poles). Data line: the cosine transform of B with the w^-2 tail."""
    ds = fitted_dataset(name)
    fig = plotting.irf(ds)
    for i, k in _fitted_pairs(ds):
        ax = _axis(fig, f"irf/{DOFS[i]}/{DOFS[k]}")
        model = _line(ax, "model")
        t = np.asarray(model.get_xdata())
        num, den, _ = _stored_tf(ds, i, k)
        p = np.roots(den)
        residues = np.polyval(num, p) / np.polyval(np.polyder(den), p)
        analytic = np.real(np.exp(np.outer(t, p)) @ residues)
        np.testing.assert_allclose(model.get_ydata(), analytic, rtol=0, atol=1e-6 * np.abs(analytic).max())
        if i == k:
            data = np.asarray(_line(ax, "from B(ω) (cosine transform + tail)").get_ydata())
            pick = np.linspace(0, t.size - 1, 4).astype(int)
            expected = _damping_kernel(ds.omega.values, ds.radiation_damping.values[0, :, i, k], t[pick])
            np.testing.assert_allclose(data[pick], expected, rtol=0, atol=1e-5 * np.abs(data).max())


def test_irf_leaves_out_a_frequency_without_data():
    """WEC-Sim's capytaine run has one frequency with NaN coefficients: K(t) comes from the others."""
    ds = fixture_dataset("wecsim-cylinder-capytaine")
    B = ds.radiation_damping.values[0, :, 2, 2]
    assert np.isnan(B).sum() == 1
    fig = plotting.irf(ds, ["Heave"])
    line = _line(_axis(fig, "irf/Heave/Heave"), "from B(ω) (cosine transform + tail; 1 NaN frequency left out)")
    t = np.asarray(line.get_xdata())[:3]
    finite = np.isfinite(B)
    np.testing.assert_allclose(np.asarray(line.get_ydata())[:3], _damping_kernel(ds.omega.values[finite], B[finite], t),
                               rtol=1e-4)


# ---------------------------------------------------------------------------------------------
# simulation output (simulation.md §8), synthetic
# ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def simulation():
    rng = np.random.default_rng(7)
    Hs, Tp = 2.0, 10.0
    wp = 2 * np.pi / Tp
    edges = np.linspace(0.25, 2.0, 121)
    w = rng.uniform(edges[:-1], edges[1:])
    S = 5 / 16 * Hs**2 * wp**4 * w**-5 * np.exp(-1.25 * (wp / w) ** 4)  # Pierson-Moskowitz (Hs, Tp)
    a = np.sqrt(2 * S * np.diff(edges))
    eps = rng.uniform(0, 2 * np.pi, w.size)
    t = np.arange(0.0, 2400.0, 0.5)
    zeta = (a[None, :] * np.cos(w[None, :] * t[:, None] + eps[None, :])).sum(axis=1)
    eta = np.zeros((t.size, 6))
    eta[:, 2] = -0.9 * zeta                       # heave, z down: the hull rises with the crest
    eta[:, 3] = 0.02 * np.sin(0.5 * t)            # roll, rad
    eta[:, 4] = 0.01 * zeta                       # pitch, rad
    table = np.stack([w, np.zeros_like(w), a, eps, w**2 / 9.81], axis=1)
    return xr.Dataset(
        {"eta": (("time", "dof"), eta), "nu": (("time", "dof"), np.gradient(eta, t, axis=0)),
         "wave_elevation": (("time",), zeta), "tau_wave1": (("time", "dof"), np.zeros_like(eta)),
         "components": (("component", "field"), table)},
        coords={"time": t, "dof": DOFS, "field": ["omega", "direction", "amplitude", "phase", "wavenumber"]},
        attrs={"spectrum": "pierson-moskowitz", "Hs": Hs, "Tp": Tp, "T_ramp": 50.0, "seed": 7})


def test_timeseries_plots_the_output(simulation):
    fig = plotting.timeseries(simulation)
    _render(fig)
    zeta = _axis(fig, "timeseries/wave_elevation").get_lines()[0]
    np.testing.assert_array_equal(zeta.get_xdata(), simulation.time.values)
    np.testing.assert_array_equal(zeta.get_ydata(), simulation.wave_elevation.values)
    roll = _axis(fig, "timeseries/eta/Roll")
    np.testing.assert_allclose(roll.get_lines()[0].get_ydata(), np.degrees(simulation.eta.values[:, 3]), rtol=1e-12)
    assert "[deg]" in roll.get_ylabel() and "[m]" in _axis(fig, "timeseries/eta/Heave").get_ylabel()
    assert "Hs = 2 m" in fig.get_suptitle() and "Tp = 10 s" in fig.get_suptitle()
    fig = plotting.timeseries(simulation, ["Heave"], variable="nu")
    assert [ax.get_gid() for ax in fig.axes] == ["timeseries/wave_elevation", "timeseries/nu/Heave"]
    assert "[m/s]" in fig.axes[1].get_ylabel()


def test_spectrum_against_the_input_components(simulation):
    fig = plotting.spectrum(simulation, ["Heave", "Pitch"])
    _render(fig)
    ax = _axis(fig, "spectrum/wave_elevation")
    simulated, given = ax.get_lines()
    w_in, S_in = np.asarray(given.get_xdata()), np.asarray(given.get_ydata())
    a = simulation.components.values[:, 2]
    np.testing.assert_allclose(np.sort(w_in), np.sort(simulation.components.values[:, 0]))
    widths = np.diff(np.concatenate([[1.5 * w_in[0] - 0.5 * w_in[1]], (w_in[1:] + w_in[:-1]) / 2,
                                     [1.5 * w_in[-1] - 0.5 * w_in[-2]]]))
    assert np.isclose(np.sum(S_in * widths), np.sum(a**2) / 2, rtol=1e-12)  # m0 of the components
    w_s, S_s = np.asarray(simulated.get_xdata()), np.asarray(simulated.get_ydata())
    keep = simulation.time.values >= 50.0
    assert np.isclose(np.trapezoid(S_s, w_s), np.var(simulation.wave_elevation.values[keep]), rtol=0.02)
    assert abs(w_s[np.argmax(S_s)] - 2 * np.pi / 10) < 0.1  # the peak at 2 pi / Tp
    heave = _axis(fig, "spectrum/eta/Heave").get_lines()[0]
    ratio = np.trapezoid(heave.get_ydata(), heave.get_xdata()) / np.trapezoid(S_s, w_s)
    assert np.isclose(ratio, 0.81, rtol=1e-6)  # heave = -0.9 zeta
    assert "[deg² s]" in _axis(fig, "spectrum/eta/Pitch").get_ylabel()
    with pytest.raises(Hydro2VesselError, match="time"):
        plotting.spectrum(fixture_dataset("wecsim-sphere-drift-wamit"))


# ---------------------------------------------------------------------------------------------
# simulation output of the simulator itself: 600 s of JONSWAP on the fitted tanker
# ---------------------------------------------------------------------------------------------
HS, TP = 3.0, 10.0


@pytest.fixture(scope="module")
def run():
    from hydro2vessel.simulation import simulate

    return simulate({"waves": {"spectrum": "jonswap", "Hs": HS, "Tp": TP, "normalise": "exact",
                               "direction": 0.75 * np.pi, "n_frequencies": 300, "drift": "none"},
                     "simulation": {"duration": 600.0, "time_step": 0.1, "output_interval": 0.5, "seed": 3}},
                    vessel=fitted_dataset("mss-tanker-wamit"))


def test_timeseries_of_a_simulator_run(run):
    fig = plotting.timeseries(run)
    _render(fig)
    zeta = _line(_axis(fig, "timeseries/wave_elevation"), "ζ at earth_origin")
    np.testing.assert_array_equal(zeta.get_xdata(), run.time.values)
    np.testing.assert_array_equal(zeta.get_ydata(), run.wave_elevation.sel(elevation_point="earth_origin").values)
    for k, dof in enumerate(DOFS):
        line = _axis(fig, f"timeseries/eta/{dof}").get_lines()[0]
        factor = 180 / np.pi if k >= 3 else 1.0
        np.testing.assert_allclose(line.get_ydata(), run.eta.values[:, k] * factor, rtol=1e-12)
    assert "[deg]" in _axis(fig, "timeseries/eta/Roll").get_ylabel()
    title = fig.get_suptitle()
    assert "jonswap" in title and "Hs = 3 m" in title and "Tp = 10 s" in title


def test_spectrum_of_a_simulator_run(run):
    """The input spectrum holds the energy of the simulator's components (and so Hs^2/16, the
    0.1 % left outside the band and the random-in-bin sampling aside); the simulated spectra
    integrate to the variance of the record after the ramp: the wave elevation within 2 %, the
    motions within 20 % (Welch over 8 segments of 550 s scatters by up to 13 % around the record
    variance, seeds 1-4): what this catches is a unit or scaling slip (deg^2 against rad^2 is a
    factor 3283, per Hz against per rad/s 6.3)."""
    fig = plotting.spectrum(run, ["Heave", "Roll", "Pitch"])
    _render(fig)
    simulated, given = _axis(fig, "spectrum/wave_elevation").get_lines()
    w_in, S_in = np.asarray(given.get_xdata()), np.asarray(given.get_ydata())
    widths = np.diff(np.concatenate([[1.5 * w_in[0] - 0.5 * w_in[1]], (w_in[1:] + w_in[:-1]) / 2,
                                     [1.5 * w_in[-1] - 0.5 * w_in[-2]]]))
    a = run.component_amplitude.values
    assert np.isclose(np.sum(S_in * widths), np.sum(a**2) / 2, rtol=1e-12)
    assert np.isclose(np.sum(a**2) / 2, HS**2 / 16, rtol=0.01)
    assert abs(w_in[np.argmax(S_in)] - 2 * np.pi / TP) < 0.05
    keep = run.time.values >= run.attrs["ramp_time"]
    zeta = run.wave_elevation.sel(elevation_point="earth_origin").values[keep]
    assert np.isclose(np.trapezoid(simulated.get_ydata(), simulated.get_xdata()), np.var(zeta), rtol=0.02)
    for k, dof in ((2, "Heave"), (3, "Roll"), (4, "Pitch")):
        line = _axis(fig, f"spectrum/eta/{dof}").get_lines()[0]
        factor = 180 / np.pi if k >= 3 else 1.0
        assert np.isclose(np.trapezoid(line.get_ydata(), line.get_xdata()), np.var(run.eta.values[keep, k] * factor),
                          rtol=0.2), dof
    assert "[deg² s]" in _axis(fig, "spectrum/eta/Roll").get_ylabel()


# ---------------------------------------------------------------------------------------------
# files and the command line
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("ext, magic", [("png", b"\x89PNG"), ("pdf", b"%PDF"), ("svg", b"<?xml")])
def test_save_figure_formats(tmp_path, ext, magic):
    fig = plotting.drift(fixture_dataset("wecsim-sphere-drift-wamit"), ["Surge"])
    path = tmp_path / f"drift.{ext}"
    plotting.save_figure(fig, path, dpi=30)
    assert path.read_bytes().lstrip().startswith(magic)
    assert [p.name for p in tmp_path.iterdir()] == [path.name]
    with pytest.raises(Hydro2VesselError, match="png, .pdf or .svg"):
        plotting.save_figure(fig, tmp_path / "drift.jpg")


def test_cli_plot(tmp_path, simulation):
    ds_path, sim_path = tmp_path / "sphere.nc", tmp_path / "sim.nc"
    h2v.save(fixture_dataset("wecsim-sphere-drift-wamit"), ds_path)
    simulation.to_netcdf(sim_path)
    runner = CliRunner()
    out = tmp_path / "coefficients.png"
    result = runner.invoke(main, ["plot", "coefficients", str(ds_path), "-o", str(out), "--dof", "Heave",
                                  "--dpi", "30"])
    assert result.exit_code == 0, result.output
    assert out.read_bytes().startswith(b"\x89PNG")
    out = tmp_path / "spectrum.svg"
    result = runner.invoke(main, ["plot", "spectrum", str(sim_path), "-o", str(out), "--dof", "Heave"])
    assert result.exit_code == 0, result.output
    result = runner.invoke(main, ["plot", "rao", str(ds_path), "-o", str(tmp_path / "x.png"), "--heading", "45"])
    assert result.exit_code == 2 and "heading 45 deg is not in the data" in result.output
    result = runner.invoke(main, ["plot", "fit", str(ds_path), "-o", str(tmp_path / "x.png")])
    assert result.exit_code == 2 and "hydro2vessel fit" in result.output
    assert not (tmp_path / "x.png").exists()
