"""The manoeuvring model's equivalent constant matrices (Fossen 2025, MSS ``computeManeuveringModel``).

    A_eq = int A_U(omega) S_N(omega) d omega,    B_eq = int B_U(omega) S_N(omega) d omega,

with S_N = S / m0 the wave spectrum normalised to unit area, per forward speed U and spectrum peak
frequency omega_p. ``spectrum="pm"`` is MSS's weighting: S = 8.1e-3 g^2 omega^-5
exp(-0.74 (omega_p / omega)^4), the Pierson-Moskowitz spectrum in its wind-speed form with
omega_p = g / U_19.5 (its maximum lies at (4 x 0.74 / 5)^(1/4) omega_p = 0.877 omega_p);
``"jonswap"`` is DNV-RP-C205's JONSWAP with its maximum at omega_p.

Where ours differs from MSS (``docs/control-models.md``): the integral runs over the whole
spectrum, normalised over [0, inf), on a fine grid, with the coefficients held at the band edges
(A(0) a node when computed) instead of MSS's 100-point grid over the data band (which in older
MSS versions ran up to the 10 rad/s placeholder of A(inf), interpolating towards it); the
fraction of the spectrum's energy outside the data band is stored and warned about.
"""

from __future__ import annotations

import warnings

import numpy as np
import xarray as xr

from .. import dataset as dsm
from ..constants import STANDARD_GRAVITY
from ..dataset import INFLUENCED, PEAK, RADIATING, SPEED
from ..errors import Hydro2VesselError
from ..transforms import dispersion_parameters
from ..simulation.spectra import make_spectrum
from .coefficients import coefficients, require

SPECTRA = ("pm", "jonswap")
DEFAULT_GAMMA = 3.3
OUTSIDE_BAND_WARNING = 0.01   # fraction of m0


def weighting_spectrum(kind: str, omega_p: float, gamma: float | None = None, g: float = STANDARD_GRAVITY):
    """S(omega) of the weighting (unnormalised): ``pm`` as MSS, ``jonswap`` peaked at omega_p."""
    if not omega_p > 0:
        raise Hydro2VesselError(f"peak frequencies must be positive (rad/s), not {omega_p!r}")
    if kind == "pm":
        if gamma is not None:
            raise Hydro2VesselError("--gamma applies to the JONSWAP spectrum only")
        return make_spectrum("pm", wind_speed=g / omega_p, g=g)
    if kind == "jonswap":
        return make_spectrum("jonswap", Hs=1.0, Tp=2 * np.pi / omega_p, gamma=DEFAULT_GAMMA if gamma is None else gamma)
    raise Hydro2VesselError(f"unknown weighting spectrum {kind!r}; use one of {', '.join(SPECTRA)}")


def _grid(omega_top: float, nodes: np.ndarray, n: int) -> np.ndarray:
    return np.unique(np.concatenate([np.linspace(0.0, omega_top, n), nodes[nodes <= omega_top]]))


def equivalent_matrices(ds: xr.Dataset, peak_frequencies, spectrum: str = "pm", gamma: float | None = None,
                        heading: float | None = None, n_grid: int = 8001) -> xr.Dataset:
    """``added_mass_equivalent`` and ``radiation_damping_equivalent`` over (forward_speed,
    peak_frequency, influenced_dof, radiating_dof), about the dataset's reference point, and
    ``spectrum_energy_outside_band`` (forward_speed, peak_frequency): the share of m0 outside the
    data's frequency band. Entries the source did not provide are NaN."""
    require(ds, ("added_mass", "radiation_damping"), "the manoeuvring model")
    peaks = np.atleast_1d(np.asarray(peak_frequencies, float))
    if peaks.size == 0 or not np.all(np.isfinite(peaks)) or np.any(peaks <= 0):
        raise Hydro2VesselError("peak frequencies must be positive numbers (rad/s)")
    if np.unique(peaks).size != peaks.size:
        raise Hydro2VesselError("peak frequencies must be distinct")
    g = dispersion_parameters(ds)[1]
    n = ds.sizes[INFLUENCED]
    nspeed = ds.sizes[SPEED]
    A_eq = np.full((nspeed, peaks.size, n, n), np.nan)
    B_eq = np.full_like(A_eq, np.nan)
    outside = np.zeros((nspeed, peaks.size))
    notes: list = []
    for v in range(nspeed):
        coef = coefficients(ds, v, heading, purpose="the manoeuvring model", hydrodynamics_only=True)
        notes += [note for note in coef.notes if note not in notes]
        for k, wp in enumerate(peaks):
            S = weighting_spectrum(spectrum, wp, gamma, g)
            w = _grid(max(40.0 * wp, 1.5 * coef.omega[-1]), coef.nodes, n_grid)
            s = S(w)
            m0 = np.trapezoid(s, w)
            A, B = coef.hydrodynamic(w)
            A_eq[v, k] = np.trapezoid(A * s[:, None, None], w, axis=0) / m0
            B_eq[v, k] = np.trapezoid(B * s[:, None, None], w, axis=0) / m0
            band = (w >= coef.omega[0]) & (w <= coef.omega[-1])
            outside[v, k] = 1.0 - np.trapezoid(np.where(band, s, 0.0), w) / m0
        for name, target in (("added_mass", A_eq), ("radiation_damping", B_eq)):
            for i, j in coef.missing.get(name, []):
                target[v, :, i, j] = np.nan
    worst = outside.max()
    if worst > OUTSIDE_BAND_WARNING:
        warnings.warn(f"{100 * worst:.1f} % of the weighting spectrum's energy lies outside the data's frequency band "
                      f"[{ds['omega'].values[0]:.4g}, {ds['omega'].values[-1]:.4g}] rad/s: A_eq and B_eq hold the "
                      "coefficients at the band edges there", UserWarning, stacklevel=2)
    dims = (SPEED, PEAK, INFLUENCED, RADIATING)
    definition = ("S = 8.1e-3 g^2 w^-5 exp(-0.74 (w_p/w)^4), MSS computeManeuveringModel's weighting "
                  "(PM, wind-speed form, w_p = g/U_19.5; maximum at 0.877 w_p)" if spectrum == "pm" else
                  f"DNV-RP-C205 JONSWAP, gamma = {DEFAULT_GAMMA if gamma is None else gamma}, maximum at w_p")
    out = xr.Dataset(
        {"added_mass_equivalent": xr.Variable(dims, A_eq, dsm.variable_attrs("added_mass_equivalent")),
         "radiation_damping_equivalent": xr.Variable(dims, B_eq, dsm.variable_attrs("radiation_damping_equivalent")),
         "spectrum_energy_outside_band": xr.Variable(
             (SPEED, PEAK), outside, {"long_name": "fraction of the weighting spectrum's m0 outside the data's "
                                                   "frequency band (coefficients held at the edges there)",
                                      "units": "1"})},
        coords={SPEED: ds[SPEED], PEAK: (PEAK, peaks, {**dsm.COORD_ATTRS[PEAK], "spectrum": definition}),
                INFLUENCED: ds[INFLUENCED], RADIATING: ds[RADIATING]})
    dsm.set_attrs(out, maneuvering_spectrum=spectrum, maneuvering_spectrum_definition=definition,
                  maneuvering_notes=notes)
    return out


def add_maneuvering_model(ds: xr.Dataset, peak_frequencies, spectrum: str = "pm", gamma: float | None = None,
                          heading: float | None = None) -> xr.Dataset:
    """The vessel dataset with the equivalent matrices of :func:`equivalent_matrices` (replacing
    earlier ones) and a history line."""
    eq = equivalent_matrices(ds, peak_frequencies, spectrum, gamma, heading)
    out = ds.drop_vars([v for v in (*eq.data_vars, PEAK) if v in ds.variables])
    out = out.assign(eq.data_vars)
    dsm.set_attrs(out, **{k: v for k, v in eq.attrs.items()})
    dsm.add_history(out, f"manoeuvring model: A_eq, B_eq for peak frequencies "
                         f"{', '.join(f'{w:g}' for w in eq[PEAK].values)} rad/s ({spectrum} weighting)")
    return out
