"""Wave spectra: one-sided S(omega) in m^2 s, omega in rad/s, Hs = 4 sqrt(m0) (simulation.md §3.1).

:func:`make_spectrum` builds a :class:`Spectrum` from a name and parameters; the spectrum object is
a callable S(omega) that also knows its parameters (for the output attributes), its peak
frequency and its zeroth moment. ``normalise="exact"`` rescales so that m0 = Hs^2/16 exactly
(verification runs); the default keeps the parametric normalisation of the source formula.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..constants import STANDARD_GRAVITY
from ..errors import Hydro2VesselError



def dnv_gamma(Hs: float, Tp: float) -> float:
    """DNV-RP-C205 peak-enhancement rule: r = Tp/sqrt(Hs) (s, m); 5 below 3.6, 1 above 5."""
    r = Tp / np.sqrt(Hs)
    if r <= 3.6:
        return 5.0
    if r >= 5.0:
        return 1.0
    return float(np.exp(5.75 - 1.15 * r))


def _safe_power(omega, n):
    omega = np.asarray(omega, float)
    with np.errstate(divide="ignore", over="ignore"):
        return np.where(omega > 0, np.abs(omega) ** n, np.inf)


def pierson_moskowitz_AB(Hs=None, Tp=None, *, T1=None, Tz=None, wind_speed=None, g=STANDARD_GRAVITY):
    """(A, B) of S = A w^-5 exp(-B w^-4) for the (Hs, Tp), (Hs, T1), (Hs, Tz) or wind-speed forms."""
    given = [x is not None for x in (Tp, T1, Tz, wind_speed)]
    if sum(given) != 1:
        raise Hydro2VesselError("Pierson-Moskowitz needs exactly one of Tp, T1, Tz or wind_speed")
    if wind_speed is not None:
        # fully developed sea, wind speed at 19.5 m
        return 8.1e-3 * g**2, 0.74 * (g / wind_speed) ** 4
    if Hs is None or Hs <= 0:
        raise Hydro2VesselError("Pierson-Moskowitz needs a positive Hs (m)")
    if Tp is not None:
        wp = 2 * np.pi / Tp
        return 5.0 / 16.0 * Hs**2 * wp**4, 1.25 * wp**4
    if T1 is not None:
        return 173.0 * Hs**2 / T1**4, 691.0 / T1**4
    return 123.0 * Hs**2 / Tz**4, 495.0 / Tz**4


def pierson_moskowitz(omega, A, B):
    """S(w) = A w^-5 exp(-B w^-4) (modified PM / Bretschneider / ITTC two-parameter)."""
    omega = np.asarray(omega, float)
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        S = A * _safe_power(omega, -5.0) * np.exp(-B * _safe_power(omega, -4.0))
    return np.where(omega > 0, np.nan_to_num(S, nan=0.0, posinf=0.0), 0.0)


def _sigma(omega, wp):
    return np.where(omega <= wp, 0.07, 0.09)


def jonswap(omega, Hs, Tp, gamma):
    """DNV-RP-C205 JONSWAP with the A_gamma = 1 - 0.287 ln(gamma) normalisation."""
    wp = 2 * np.pi / Tp
    A, B = pierson_moskowitz_AB(Hs, Tp)
    omega = np.asarray(omega, float)
    shape = np.exp(-((omega - wp) ** 2) / (2 * _sigma(omega, wp) ** 2 * wp**2))
    return (1 - 0.287 * np.log(gamma)) * pierson_moskowitz(omega, A, B) * gamma**shape


def torsethaugen_systems(Hs, Tp, g=STANDARD_GRAVITY):
    """[(H_j, Tp_j, gamma_j)] of the two Torsethaugen systems (DNV-RP-C205 simplified form)."""
    Tf = 6.6 * Hs ** (1.0 / 3.0)
    if Tp <= Tf:  # wind dominated
        eps = np.clip((Tf - Tp) / (Tf - 2 * np.sqrt(Hs)), 0.0, 1.0)
        rw = 0.7 + 0.3 * np.exp(-((eps / 0.5) ** 2))
        H1, H2 = rw * Hs, np.sqrt(1 - rw**2) * Hs
        gamma1 = 35.0 * (2 * np.pi * H1 / (g * Tp**2)) ** 0.857
        return [(H1, Tp, max(gamma1, 1.0)), (H2, Tf + 2.0, 1.0)]
    eps = np.clip((Tp - Tf) / (25.0 - Tf), 0.0, 1.0)  # swell dominated
    rs = 0.6 + 0.4 * np.exp(-((eps / 0.3) ** 2))
    H1, H2 = rs * Hs, np.sqrt(1 - rs**2) * Hs
    gamma1 = 35.0 * (2 * np.pi * Hs / (g * Tf**2)) ** 0.857 * (1 + 6 * eps)
    return [(H1, Tp, max(gamma1, 1.0)), (H2, 6.6 * H2 ** (1.0 / 3.0), 1.0)]


def torsethaugen(omega, Hs, Tp, g=STANDARD_GRAVITY):
    """Two-peaked Torsethaugen spectrum (DNV-RP-C205 simplified form; note the w^-4 tail)."""
    omega = np.asarray(omega, float)
    total = np.zeros_like(omega)
    G0 = 3.26
    for Hj, Tpj, gj in torsethaugen_systems(Hs, Tp, g):
        if Hj <= 0:
            continue
        wpj = 2 * np.pi / Tpj
        x = omega / wpj
        Ag = (1 + 1.1 * np.log(gj) ** 1.19) / gj
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            core = _safe_power(x, -4.0) * np.exp(-_safe_power(x, -4.0))
        core = np.where(omega > 0, np.nan_to_num(core, nan=0.0, posinf=0.0), 0.0)
        peak = gj ** np.exp(-((x - 1) ** 2) / (2 * _sigma(omega, wpj) ** 2))
        total += G0 * Hj**2 / (16 * wpj) * Ag * core * peak
    return total


def moment(S, order: int = 0, omega_max: float | None = None, n: int = 40001) -> float:
    """Spectral moment m_n = int w^n S(w) dw on a fine grid, with a power-law tail beyond it."""
    wp = S.peak_frequency if isinstance(S, Spectrum) else None
    top = omega_max or (40.0 * (wp or 1.0))
    w = np.linspace(0.0, top, n)
    vals = w**order * S(w)
    m = float(np.trapezoid(vals, w))
    # tail: S ~ w^-p beyond 'top'; estimate p from the last points and integrate analytically
    if vals[-1] > 0 and vals[-2] > 0:
        p = -np.log(vals[-1] / vals[-2]) / np.log(w[-1] / w[-2])
        if p > 1.01:
            m += vals[-1] * top / (p - 1)
    return m


@dataclass(kw_only=True)
class Spectrum:
    """A wave spectrum S(omega) (m^2 s) with its parameters.

    kind: ``jonswap``, ``pierson-moskowitz`` (alias ``pm``, ``itt c``, ``bretschneider``),
    ``torsethaugen``. ``scale`` multiplies the parametric formula (1 unless normalised exactly).
    """

    kind: str
    Hs: float | None
    Tp: float | None
    params: dict = field(default_factory=dict)
    normalise: str = "parametric"
    scale: float = 1.0

    def raw(self, omega):
        p = self.params
        if self.kind == "jonswap":
            return jonswap(omega, self.Hs, self.Tp, p["gamma"])
        if self.kind == "pierson-moskowitz":
            return pierson_moskowitz(omega, p["A"], p["B"])
        if self.kind == "torsethaugen":
            return torsethaugen(omega, self.Hs, self.Tp, p.get("g", STANDARD_GRAVITY))
        raise Hydro2VesselError(f"unknown spectrum {self.kind!r}")

    def __call__(self, omega):
        return self.scale * self.raw(omega)

    @property
    def peak_frequency(self) -> float:
        if self.Tp:
            return 2 * np.pi / self.Tp
        return float((0.8 * self.params["B"]) ** 0.25)  # dS/dw = 0 of A w^-5 exp(-B w^-4)

    @property
    def m0(self) -> float:
        return moment(self, 0)

    @property
    def significant_wave_height(self) -> float:
        return 4.0 * np.sqrt(self.m0)

    def attrs(self) -> dict:
        out = {"spectrum": self.kind, "spectrum_normalisation": self.normalise,
               "spectrum_scale": self.scale}
        if self.Hs is not None:
            out["Hs"] = self.Hs
        if self.Tp is not None:
            out["Tp"] = self.Tp
        for key, value in self.params.items():
            out[f"spectrum_{key}"] = value
        return out


ALIASES = {"pm": "pierson-moskowitz", "pierson-moskowitz": "pierson-moskowitz", "ittc": "pierson-moskowitz",
           "bretschneider": "pierson-moskowitz", "modified-pm": "pierson-moskowitz",
           "jonswap": "jonswap", "torsethaugen": "torsethaugen"}


def make_spectrum(kind: str, *, Hs=None, Tp=None, gamma=None, T1=None, Tz=None, wind_speed=None,
                  normalise: str = "parametric", g: float = STANDARD_GRAVITY) -> Spectrum:
    """A spectrum by name. ``gamma=None`` for JONSWAP uses DNV's rule; ``normalise`` is
    ``"parametric"`` (the formula's own constant) or ``"exact"`` (m0 = Hs^2/16)."""
    name = ALIASES.get(str(kind).lower())
    if name is None:
        raise Hydro2VesselError(f"unknown wave spectrum {kind!r}; known: jonswap, pierson-moskowitz (pm, ittc, "
                                "bretschneider), torsethaugen, regular, none")
    if normalise not in ("parametric", "exact"):
        raise Hydro2VesselError(f"normalise must be 'parametric' or 'exact', not {normalise!r}")
    for label, value in (("Hs", Hs), ("Tp", Tp), ("T1", T1), ("Tz", Tz), ("wind_speed", wind_speed)):
        if value is not None and not value > 0:
            raise Hydro2VesselError(f"spectrum parameter {label} must be positive, not {value!r}")
    if name == "jonswap":
        if Hs is None or Tp is None:
            raise Hydro2VesselError("JONSWAP needs Hs (m) and Tp (s)")
        gamma_rule = "given" if gamma is not None else "DNV-RP-C205 rule"
        gamma = float(gamma) if gamma is not None else dnv_gamma(Hs, Tp)
        if gamma < 1:
            raise Hydro2VesselError(f"JONSWAP gamma must be >= 1, not {gamma}")
        spec = Spectrum(kind=name, Hs=float(Hs), Tp=float(Tp), params={"gamma": gamma, "gamma_rule": gamma_rule},
                        normalise=normalise)
    elif name == "pierson-moskowitz":
        A, B = pierson_moskowitz_AB(Hs, Tp, T1=T1, Tz=Tz, wind_speed=wind_speed, g=g)
        form = "Tp" if Tp else "T1" if T1 else "Tz" if Tz else "wind_speed"
        params = {"A": float(A), "B": float(B), "form": form}
        if wind_speed:
            params["wind_speed"] = float(wind_speed)
            Hs = 4 * np.sqrt(A / (4 * B))  # m0 = A/(4B) of the PM form
        spec = Spectrum(kind=name, Hs=None if Hs is None else float(Hs), Tp=None if Tp is None else float(Tp),
                        params=params, normalise=normalise)
        if T1 or Tz:
            spec.params.update({"T1": T1} if T1 else {"Tz": Tz})
    else:
        if Hs is None or Tp is None:
            raise Hydro2VesselError("Torsethaugen needs Hs (m) and Tp (s)")
        systems = torsethaugen_systems(Hs, Tp, g)
        spec = Spectrum(kind=name, Hs=float(Hs), Tp=float(Tp),
                        params={"g": g, "systems": [list(map(float, s)) for s in systems]}, normalise=normalise)
    if normalise == "exact":
        if spec.Hs is None:
            raise Hydro2VesselError("exact normalisation needs Hs")
        spec.scale = spec.Hs**2 / 16.0 / moment(spec, 0)
    return spec
