"""Wave field: directional spreading and discretisation into components (simulation.md §3.2–3.4).

The component table (omega_j, chi_j, a_j, eps_j, k_j) depends only on the sea-state
specification, the discretisation parameters and the seed — never on the duration or the time
step — so a longer run reproduces a shorter one over the common interval. Directions chi are
propagation directions in NED, from north towards east (rad); :func:`propagation_from_coming_from`
converts the met-ocean "coming from" convention.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
import xarray as xr
from scipy.special import gammaln

from ..constants import STANDARD_GRAVITY, TWO_PI
from ..dataset import set_attrs
from ..errors import Hydro2VesselError
from ..transforms import wavenumber
from .spectra import Spectrum, moment

# SeedSequence child streams, by index (a fixed index: adding a stream never changes the others)
STREAMS = {"frequency": 0, "direction": 1, "phase": 2, "amplitude": 3, "gust": 4}
FREQUENCY_METHODS = ("random-in-bin", "equal-energy", "uniform")


def propagation_from_coming_from(theta_from):
    """chi = theta_from + pi (mod 2 pi): met-ocean 'coming from' to propagation direction (rad)."""
    return np.mod(np.asarray(theta_from, float) + np.pi, TWO_PI)


def streams(seed: int) -> dict:
    """Independent numpy Generators for each random quantity, spawned from SeedSequence(seed)."""
    children = np.random.SeedSequence(int(seed)).spawn(len(STREAMS))
    return {name: np.random.default_rng(children[index]) for name, index in STREAMS.items()}


# ---------------------------------------------------------------------------------------------
# spreading
# ---------------------------------------------------------------------------------------------
def spreading_function(kind: str, parameter: float):
    """D(delta) for delta = chi - chi_mean (rad), normalised to unit integral over its support.

    ``cos2s``: C(s) cos^{2s}(delta/2), |delta| <= pi, C(s) = Gamma(s+1)/(2 sqrt(pi) Gamma(s+1/2)).
    ``cosn`` (DNV): Gamma(1+n/2)/(sqrt(pi) Gamma(1/2+n/2)) cos^n(delta), |delta| <= pi/2.
    Returns (D, half_width of the support).
    """
    p = float(parameter)
    if p <= 0:
        raise Hydro2VesselError(f"spreading parameter must be positive, not {p}")
    if kind == "cos2s":
        c = np.exp(gammaln(p + 1) - gammaln(p + 0.5)) / (2 * np.sqrt(np.pi))
        return (lambda d: c * np.abs(np.cos(np.asarray(d) / 2)) ** (2 * p) * (np.abs(d) <= np.pi)), np.pi
    if kind == "cosn":
        c = np.exp(gammaln(1 + p / 2) - gammaln(0.5 + p / 2)) / np.sqrt(np.pi)
        return (lambda d: c * np.abs(np.cos(np.asarray(d))) ** p * (np.abs(d) <= np.pi / 2)), np.pi / 2
    raise Hydro2VesselError(f"unknown spreading {kind!r}; use 'none', 'cos2s' or 'cosn'")


def direction_set(kind: str | None, parameter: float, mean_direction: float, n_directions: int,
                  method: str, rng, n_frequencies: int):
    """Directions (n_frequencies, n_directions) and normalised weights (same shape).

    Equal sectors over the support; ``method="equal"`` takes sector centres (the same for every
    frequency), ``"random"`` draws each component's direction uniformly in its sector. Weights
    D(chi) * dchi are normalised to sum to one per frequency.
    """
    if kind in (None, "none") or n_directions == 1:
        if kind not in (None, "none") and n_directions == 1:
            warnings.warn("directional spreading with n_directions = 1 is a long-crested sea", stacklevel=3)
        return (np.full((n_frequencies, 1), float(mean_direction)), np.ones((n_frequencies, 1)))
    D, half = spreading_function(kind, parameter)
    edges = np.linspace(-half, half, n_directions + 1)
    width = edges[1] - edges[0]
    if method == "equal":
        offsets = np.broadcast_to(0.5 * (edges[:-1] + edges[1:]), (n_frequencies, n_directions)).copy()
    elif method == "random":
        offsets = edges[:-1] + width * rng.random((n_frequencies, n_directions))
    else:
        raise Hydro2VesselError(f"direction_method must be 'equal' or 'random', not {method!r}")
    weights = D(offsets) * width
    weights /= weights.sum(axis=1, keepdims=True)
    return np.mod(mean_direction + offsets, TWO_PI), weights


# ---------------------------------------------------------------------------------------------
# components
# ---------------------------------------------------------------------------------------------
@dataclass(kw_only=True)
class WaveComponents:
    """Regular wave components of a sea state; zeta = sum a cos(w t - k (N cos chi + E sin chi) + eps)."""

    omega: np.ndarray       # rad/s
    direction: np.ndarray   # chi, propagation direction in NED, rad
    amplitude: np.ndarray   # m
    phase: np.ndarray       # rad
    wavenumber: np.ndarray  # rad/m
    repetition_period: float = np.inf  # s; finite for the uniform method
    attrs: dict = field(default_factory=dict)

    @property
    def size(self) -> int:
        return int(self.omega.size)

    def spatial_phase(self, north=0.0, east=0.0):
        """eps_j - k_j (N cos chi_j + E sin chi_j) at a fixed NED point (rad)."""
        return self.phase - self.wavenumber * (north * np.cos(self.direction) + east * np.sin(self.direction))

    def elevation(self, t, north=0.0, east=0.0):
        """Wave elevation (m, positive up) at fixed NED point(s) and times ``t`` (s)."""
        t = np.asarray(t, float)
        return np.cos(np.multiply.outer(t, self.omega) + self.spatial_phase(north, east)) @ self.amplitude

    def check_duration(self, duration: float, allow_repetition: bool = False) -> None:
        """Refuse (or warn) when a uniform-frequency record would repeat within ``duration``."""
        if duration > self.repetition_period:
            text = (f"the 'uniform' frequency discretisation repeats every {self.repetition_period:.1f} s "
                    f"(2 pi / d_omega), shorter than the duration {duration:.1f} s; use 'random-in-bin' or "
                    "'equal-energy', more components, or allow_repetition = true")
            if not allow_repetition:
                raise Hydro2VesselError(text)
            warnings.warn(text, stacklevel=2)

    def select(self, keep) -> WaveComponents:
        keep = np.asarray(keep)
        return WaveComponents(omega=self.omega[keep], direction=self.direction[keep], amplitude=self.amplitude[keep],
                              phase=self.phase[keep], wavenumber=self.wavenumber[keep],
                              repetition_period=self.repetition_period, attrs=dict(self.attrs))

    def to_dataset(self) -> xr.Dataset:
        dim = "component"
        out = xr.Dataset({
            "component_omega": (dim, self.omega, {"long_name": "wave component frequency", "units": "rad s-1"}),
            "component_direction": (dim, self.direction, {"long_name": "wave component propagation direction "
                                                          "chi in NED, from north towards east", "units": "rad"}),
            "component_amplitude": (dim, self.amplitude, {"long_name": "wave component amplitude", "units": "m"}),
            "component_phase": (dim, self.phase, {"long_name": "wave component phase eps at the NED origin",
                                                  "units": "rad"}),
            "component_wavenumber": (dim, self.wavenumber, {"long_name": "wave component wavenumber",
                                                            "units": "rad m-1"}),
        })
        return set_attrs(out, **self.attrs)


def frequency_range(spectrum: Spectrum, fraction: float = 1e-3, n: int = 40001):
    """[w_lo, w_hi] holding all but ``fraction`` of m0 (half below, half above)."""
    top = 40.0 * spectrum.peak_frequency
    w = np.linspace(0.0, top, n)
    S = spectrum(w)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (S[1:] + S[:-1]) * np.diff(w))])
    m0 = moment(spectrum, 0)
    lo = np.interp(0.5 * fraction * m0, cum, w)
    hi = np.interp((1 - 0.5 * fraction) * m0, cum, w) if cum[-1] >= (1 - 0.5 * fraction) * m0 else top
    return float(lo), float(hi)


def discretise(spectrum: Spectrum, *, n_frequencies: int = 200, mean_direction: float = 0.0,
               spreading: str | None = None, spreading_parameter: float = 2.0, n_directions: int = 1,
               direction_method: str = "equal", frequency_method: str = "random-in-bin",
               omega_range=None, seed: int = 0, random_amplitudes: bool = False,
               energy_centroid: bool = False, depth: float = np.inf, g: float = STANDARD_GRAVITY) -> WaveComponents:
    """Components of an irregular sea (simulation.md §3.3).

    ``frequency_method``: ``random-in-bin`` (default; MSS), ``equal-energy`` or ``uniform``
    (repeats with period 2 pi / d_omega). ``omega_range`` defaults to the band holding all but
    0.1 % of m0. Directions: ``spreading`` ``none``/``cos2s``/``cosn`` with ``n_directions``.
    """
    if frequency_method not in FREQUENCY_METHODS:
        raise Hydro2VesselError(f"frequency_method must be one of {FREQUENCY_METHODS}, not {frequency_method!r}")
    if n_frequencies < 1 or n_directions < 1:
        raise Hydro2VesselError("n_frequencies and n_directions must be at least 1")
    rng = streams(seed)
    lo, hi = omega_range if omega_range is not None else frequency_range(spectrum)
    if not 0 < lo < hi:
        raise Hydro2VesselError(f"invalid frequency range [{lo}, {hi}] rad/s")
    m0 = moment(spectrum, 0)
    repetition = np.inf
    if frequency_method == "equal-energy":
        w = np.linspace(lo, hi, 20001)
        S = spectrum(w)
        cum = np.concatenate([[0.0], np.cumsum(0.5 * (S[1:] + S[:-1]) * np.diff(w))])
        edges = np.interp(np.linspace(0, cum[-1], n_frequencies + 1), cum, w)
        if energy_centroid:
            # first moment of S per bin over its energy (m0 / N by construction)
            cum1 = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] * S[1:] + w[:-1] * S[:-1]) * np.diff(w))])
            first = np.diff(np.interp(edges, w, cum1))
            omega = first / (cum[-1] / n_frequencies)
        else:
            omega = edges[:-1] + np.diff(edges) * rng["frequency"].random(n_frequencies)
        energy = np.full(n_frequencies, cum[-1] / n_frequencies)  # 2 int S over the bin = a^2
        amp2 = 2 * energy
    else:
        dw = (hi - lo) / n_frequencies
        left = lo + dw * np.arange(n_frequencies)
        if frequency_method == "uniform":
            omega = left + 0.5 * dw
            repetition = TWO_PI / dw
        else:
            omega = left + dw * rng["frequency"].random(n_frequencies)
        amp2 = 2 * spectrum(omega) * dw
    chi, weights = direction_set(spreading, spreading_parameter, mean_direction, n_directions,
                                 direction_method, rng["direction"], n_frequencies)
    nd = chi.shape[1]
    amplitude = np.sqrt(amp2[:, None] * weights)
    if random_amplitudes:
        # Rayleigh variate with unit mean square
        amplitude = amplitude * np.sqrt(-np.log(1.0 - rng["amplitude"].random(amplitude.shape)))
    phase = TWO_PI * rng["phase"].random((n_frequencies, nd))
    omega2 = np.repeat(omega[:, None], nd, axis=1)
    k = wavenumber(omega2, depth, g)
    captured = float(np.sum(amplitude**2) / 2)
    attrs = {"frequency_method": frequency_method, "n_frequencies": n_frequencies, "n_directions": nd,
             "omega_range": [lo, hi], "seed": int(seed), "random_amplitudes": bool(random_amplitudes),
             "spreading": spreading or "none", "direction_method": direction_method,
             "component_variance": captured, "spectrum_m0": m0,
             "m0_fraction_outside_range": float(max(0.0, 1 - moment_between(spectrum, lo, hi) / m0))}
    if spreading not in (None, "none"):
        attrs["spreading_parameter"] = float(spreading_parameter)
    attrs["mean_direction"] = float(mean_direction)
    attrs.update(water_depth=float(depth), g=float(g))
    return WaveComponents(omega=omega2.ravel(), direction=chi.ravel(), amplitude=amplitude.ravel(), phase=phase.ravel(),
                          wavenumber=k.ravel(), repetition_period=repetition, attrs=attrs)


def moment_between(spectrum: Spectrum, lo: float, hi: float, n: int = 20001) -> float:
    w = np.linspace(lo, hi, n)
    return float(np.trapezoid(spectrum(w), w))


def regular(amplitude: float, omega: float, direction: float = 0.0, phase: float = 0.0,
            depth: float = np.inf, g: float = STANDARD_GRAVITY) -> WaveComponents:
    """One regular wave: zeta = a cos(w t - k (N cos chi + E sin chi) + eps), omega^2 = g k tanh(k h)."""
    if not omega > 0:
        raise Hydro2VesselError(f"regular wave frequency must be positive, not {omega}")
    a = np.array([float(amplitude)])
    w = np.array([float(omega)])
    return WaveComponents(omega=w, direction=np.array([float(direction)]), amplitude=a, phase=np.array([float(phase)]),
                          wavenumber=wavenumber(w, depth, g), repetition_period=np.inf,
                          attrs={"frequency_method": "regular", "n_frequencies": 1, "n_directions": 1,
                                   "mean_direction": float(direction), "water_depth": float(depth), "g": float(g)})
