"""Environmental loads besides the waves (simulation.md §2.1): wind (tabulated or Blendermann
coefficients, NPD and Harris gust spectra), current-load coefficients, quasi-static mooring
lines and nonlinear viscous loads (surge resistance, cross-flow drag by strips, Hoerner's curve).

Coefficients are functions of the relative angle gamma the flow comes FROM, clockwise from the
bow (0 head-on, pi/2 from starboard). Every load vector is in body axes at the reference point
o (N, N m).
"""

from __future__ import annotations

import csv
import io
import warnings
from importlib import resources

import numpy as np

from ..constants import TWO_PI
from ..errors import Hydro2VesselError

RHO_AIR = 1.225  # kg/m3, ISO standard atmosphere at 15 C


# ---------------------------------------------------------------------------------------------
# coefficient tables (wind, current): C(gamma) with gamma the relative angle the flow comes from
# ---------------------------------------------------------------------------------------------
COEFFICIENT_KEYS = ("CX", "CY", "CK", "CN")

# Blendermann (1994) parameters (CD_t, CD_lAF(0), CD_lAF(pi), delta, kappa), as tabulated in
# Fossen, Handbook of Marine Craft Hydrodynamics and Motion Control (2021), Table 10.2.
BLENDERMANN_TYPES = {
    "car carrier": (0.95, 0.55, 0.60, 0.80, 1.2),
    "cargo vessel, loaded": (0.85, 0.65, 0.55, 0.40, 1.7),
    "cargo vessel, container on deck": (0.85, 0.55, 0.50, 0.40, 1.4),
    "container ship, loaded": (0.90, 0.55, 0.55, 0.40, 1.4),
    "destroyer": (0.85, 0.60, 0.65, 0.65, 1.1),
    "diving support vessel": (0.90, 0.60, 0.80, 0.55, 1.7),
    "drilling vessel": (1.00, 0.85, 0.925, 0.10, 1.7),
    "ferry": (0.90, 0.45, 0.50, 0.80, 1.1),
    "fishing vessel": (0.95, 0.70, 0.70, 0.40, 1.1),
    "lng tanker": (0.70, 0.60, 0.65, 0.50, 1.1),
    "offshore supply vessel": (0.90, 0.55, 0.80, 0.55, 1.2),
    "passenger liner": (0.90, 0.40, 0.40, 0.80, 1.2),
    "research vessel": (0.85, 0.55, 0.65, 0.60, 1.4),
    "speed boat": (0.90, 0.55, 0.60, 0.60, 1.1),
    "tanker, loaded": (0.70, 0.90, 0.55, 0.40, 3.1),
    "tanker, in ballast": (0.70, 0.75, 0.55, 0.40, 2.2),
    "tender": (0.85, 0.55, 0.55, 0.65, 1.1),
}


def blendermann_coefficients(gamma, vessel_type: str, frontal_to_lateral: float, sL_over_Loa: float = 0.0,
                             sH_over_Hm: float = 1.0) -> dict:
    """Wind coefficients of Blendermann (1994) in hydro2vessel's signs.

    ``gamma`` (rad): relative angle the wind comes from, clockwise from the bow (0 head wind,
    pi/2 from starboard). Loads: X = q A_F CX, Y = q A_L CY, K = q A_L H_m CK, N = q A_L L_oa CN,
    with H_m = A_L/L_oa. Body axes (y starboard): head wind gives CX < 0, wind from starboard
    CY < 0, and K < 0 for a lateral-area centroid above the waterline. sL is the centroid's
    distance forward of midships, sH its height above the waterline.
    """
    key = vessel_type.lower()
    if key not in BLENDERMANN_TYPES:
        raise Hydro2VesselError(f"unknown Blendermann vessel type {vessel_type!r}; known: "
                                f"{', '.join(sorted(BLENDERMANN_TYPES))}")
    CDt, CDl_bow, CDl_stern, delta, kappa = BLENDERMANN_TYPES[key]
    gamma = np.asarray(gamma, float)
    g = np.abs(np.angle(np.exp(1j * gamma)))  # |gamma| in [0, pi]; sway/yaw take the sign of sin(gamma)
    CDlAF = np.where(g <= np.pi / 2, CDl_bow, CDl_stern)
    CDl = CDlAF * frontal_to_lateral
    den = 1 - 0.5 * delta * (1 - CDl / CDt) * np.sin(2 * g) ** 2
    side = np.sign(np.sin(gamma))
    CX = -CDlAF * np.cos(g) / den
    CY = -side * CDt * np.sin(g) / den       # wind from starboard pushes to port
    CK = kappa * sH_over_Hm * CY
    CN = (sL_over_Loa - 0.18 * (g - np.pi / 2)) * CY
    return {"CX": CX, "CY": CY, "CK": CK, "CN": CN}


class CoefficientTable:
    """C_X, C_Y, C_K, C_N versus relative angle gamma (rad), periodic linear interpolation.

    Tables given on [0, pi] only are completed by port/starboard symmetry: C_X(-g) = C_X(g),
    C_Y, C_K, C_N change sign.
    """

    def __init__(self, angle, coefficients: dict, source: str = "table"):
        angle = np.asarray(angle, float)
        coeffs = {k: np.asarray(coefficients.get(k, np.zeros_like(angle)), float) for k in COEFFICIENT_KEYS}
        for k, v in coeffs.items():
            if v.shape != angle.shape:
                raise Hydro2VesselError(f"{source}: coefficient {k} has {v.size} values for {angle.size} angles")
        if angle.min() >= -1e-9 and angle.max() <= np.pi + 1e-9:
            inner = (angle > 1e-9) & (angle < np.pi - 1e-9)
            angle_full = np.concatenate([angle, TWO_PI - angle[inner]])
            for k in coeffs:
                sign = 1.0 if k == "CX" else -1.0
                coeffs[k] = np.concatenate([coeffs[k], sign * coeffs[k][inner]])
            angle = angle_full
        angle = np.mod(angle, TWO_PI)
        order = np.argsort(angle)
        self.angle = angle[order]
        self.coefficients = {k: v[order] for k, v in coeffs.items()}
        self.source = source

    def __call__(self, gamma) -> dict:
        g = np.mod(np.asarray(gamma, float), TWO_PI)
        xp = np.concatenate([self.angle - TWO_PI, self.angle, self.angle + TWO_PI])
        return {k: np.interp(g, xp, np.tile(v, 3)) for k, v in self.coefficients.items()}


def read_coefficient_csv(path_or_text, source: str | None = None) -> CoefficientTable:
    """A coefficient table from CSV: columns angle_deg (or angle_rad), CX, CY, [CK], CN; '#' comments."""
    if hasattr(path_or_text, "read"):
        text, source = path_or_text.read(), source or "<stream>"
    elif "\n" in str(path_or_text):
        text, source = str(path_or_text), source or "<text>"
    else:
        source = source or str(path_or_text)
        try:
            with open(path_or_text, encoding="utf-8") as handle:
                text = handle.read()
        except FileNotFoundError:
            raise Hydro2VesselError(f"{source}: no such coefficient file") from None
    rows = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    if not rows:
        raise Hydro2VesselError(f"{source}: no coefficient rows")
    reader = csv.DictReader(io.StringIO("\n".join(rows)))
    header = [h.strip() for h in (reader.fieldnames or [])]
    if "angle_deg" not in header and "angle_rad" not in header:
        raise Hydro2VesselError(f"{source}:1: expected a header with angle_deg or angle_rad, found {header}")
    data = {h: [] for h in header}
    for lineno, row in enumerate(reader, start=2):
        for key, value in row.items():
            try:
                data[key.strip()].append(float(value))
            except (TypeError, ValueError):
                raise Hydro2VesselError(f"{source}:{lineno}: expected a number in column {key.strip()}, "
                                        f"found {value!r}") from None
    angle = np.radians(data["angle_deg"]) if "angle_deg" in data else np.asarray(data["angle_rad"])
    return CoefficientTable(angle, {k: data[k] for k in COEFFICIENT_KEYS if k in data}, source)


def default_wind_coefficients() -> CoefficientTable:
    """The documented default set shipped in ``templates/wind_coefficients.csv``."""
    text = resources.files("hydro2vessel.templates").joinpath("wind_coefficients.csv").read_text(encoding="utf-8")
    return read_coefficient_csv(text, "templates/wind_coefficients.csv")


def relative_flow(speed, direction, psi, u, v):
    """Relative flow speed and the angle it comes from (rad, clockwise from the bow).

    ``direction``: going-to direction of the flow in NED (rad). The flow relative to the hull in
    body axes is R(psi)^T V [cos, sin] - [u, v].
    """
    ua = speed * np.cos(direction - psi) - u
    va = speed * np.sin(direction - psi) - v
    return np.hypot(ua, va), np.arctan2(-va, -ua)


# ---------------------------------------------------------------------------------------------
# gust spectra (m^2/s per rad/s, one-sided)
# ---------------------------------------------------------------------------------------------
def npd_gust_spectrum(omega, mean_speed: float, height: float = 10.0):
    """NPD (Froya) wind spectrum, DNV-RP-C205 §2.3.5; ``mean_speed`` is the 1-hour mean at 10 m."""
    f = np.asarray(omega, float) / TWO_PI
    n = 0.468
    ft = 172.0 * f * (height / 10.0) ** (2.0 / 3.0) * (mean_speed / 10.0) ** -0.75
    S_f = 320.0 * (mean_speed / 10.0) ** 2 * (height / 10.0) ** 0.45 / (1 + ft**n) ** (5.0 / (3.0 * n))
    return S_f / TWO_PI


def harris_gust_spectrum(omega, mean_speed: float, length_scale: float = 1800.0, kappa: float = 0.002):
    """Harris wind spectrum: f S(f) = 4 kappa U^2 x / (2 + x^2)^(5/6), x = f L / U."""
    f = np.asarray(omega, float) / TWO_PI
    x = f * length_scale / mean_speed
    S_f = 4.0 * kappa * length_scale * mean_speed / (2.0 + x**2) ** (5.0 / 6.0)
    return S_f / TWO_PI


GUST_SPECTRA = {"npd": npd_gust_spectrum, "harris": harris_gust_spectrum}


# ---------------------------------------------------------------------------------------------
# state-dependent loads: f(t, eta, nu, nu_c) -> 6-vector per body (body axes)
# ---------------------------------------------------------------------------------------------
class WindLoad:
    """tau_wind = q [A_F C_X, A_L C_Y, 0, A_L H_L C_K, 0, A_L L_oa C_N], q = rho_a V_rw^2 / 2.

    ``speed(t)`` is the wind speed (mean plus gust, m/s), ``direction`` its going-to direction
    in NED (rad).
    """

    def __init__(self, table: CoefficientTable, *, speed, direction: float, frontal_area: float,
                 lateral_area: float, length: float, lateral_height: float, rho_air: float = RHO_AIR):
        self.table, self.speed, self.direction = table, speed, float(direction)
        self.AF, self.AL, self.L, self.HL = float(frontal_area), float(lateral_area), float(length), float(lateral_height)
        self.rho = float(rho_air)

    def __call__(self, k, eta, nu):
        V, gamma = relative_flow(self.speed(k), self.direction, eta[5], nu[0], nu[1])
        c = self.table(gamma)
        q = 0.5 * self.rho * V**2
        return np.array([q * self.AF * c["CX"], q * self.AL * c["CY"], 0.0, q * self.AL * self.HL * c["CK"],
                         0.0, q * self.AL * self.L * c["CN"]])


class CurrentLoad:
    """Current loads from coefficients: q [A_F C_X, A_L C_Y, 0, 0, 0, A_L L C_N], q = rho V_rc^2/2."""

    def __init__(self, table: CoefficientTable, *, speed: float, direction: float, frontal_area: float,
                 lateral_area: float, length: float, rho: float):
        self.table, self.V, self.direction = table, float(speed), float(direction)
        self.AF, self.AL, self.L, self.rho = float(frontal_area), float(lateral_area), float(length), float(rho)

    def __call__(self, k, eta, nu):
        V, gamma = relative_flow(self.V, self.direction, eta[5], nu[0], nu[1])
        c = self.table(gamma)
        q = 0.5 * self.rho * V**2
        return np.array([q * self.AF * c["CX"], q * self.AL * c["CY"], 0.0, 0.0, 0.0, q * self.AL * self.L * c["CN"]])


class MooringLines:
    """Quasi-static mooring lines: horizontal tension T(d) along the fairlead-anchor direction.

    Each line: fairlead (body axes, m, relative to the reference point o), anchor [N, E] (m), and
    its characteristic: horizontal fairlead-anchor distance d (m, ascending) vs horizontal tension
    (N). Beyond the table the characteristic is extrapolated with its end slope (warned once).
    The horizontal force acts at the fairlead, so it also gives roll and pitch moments.
    """

    def __init__(self, lines: list):
        self.lines = []
        for n, line in enumerate(lines):
            d = np.asarray(line["distance"], float)
            T = np.asarray(line["tension"], float)
            if d.size < 2 or d.shape != T.shape or np.any(np.diff(d) <= 0):
                raise Hydro2VesselError(f"mooring line {n + 1}: 'distance' must be ascending with one "
                                        "'tension' per distance (at least two points)")
            self.lines.append((np.asarray(line["fairlead"], float), np.asarray(line["anchor"], float)[:2], d, T))
        self.warned = False

    def tension(self, line, dist):
        _, _, d, T = line
        if (dist < d[0] or dist > d[-1]) and not self.warned:
            warnings.warn(f"mooring line distance {dist:.1f} m outside its characteristic "
                          f"[{d[0]:.1f}, {d[-1]:.1f}] m: extrapolated", stacklevel=3)
            self.warned = True
        if dist < d[0]:
            return T[0] + (dist - d[0]) * (T[1] - T[0]) / (d[1] - d[0])
        if dist > d[-1]:
            return T[-1] + (dist - d[-1]) * (T[-1] - T[-2]) / (d[-1] - d[-2])
        return np.interp(dist, d, T)

    def __call__(self, k, eta, nu):
        psi = eta[5]
        c, s = np.cos(psi), np.sin(psi)
        tau = np.zeros(6)
        for line in self.lines:
            r, anchor = line[0], line[1]
            fair_ned = eta[:2] + np.array([c * r[0] - s * r[1], s * r[0] + c * r[1]])
            delta = anchor - fair_ned
            dist = float(np.hypot(*delta))
            F_ned = self.tension(line, dist) * delta / max(dist, 1e-9)
            f = np.array([c * F_ned[0] + s * F_ned[1], -s * F_ned[0] + c * F_ned[1], 0.0])
            tau[:3] += f
            tau[3:] += np.cross(r, f)
        return tau


def hoerner_crossflow(beam_over_2T: float) -> float:
    """2-D cross-flow drag coefficient from Hoerner's curve versus B/(2T) (templates/hoerner_crossflow.csv)."""
    text = resources.files("hydro2vessel.templates").joinpath("hoerner_crossflow.csv").read_text(encoding="utf-8")
    rows = [r.split(",") for r in text.splitlines() if r.strip() and not r.startswith("#")][1:]
    x, cd = np.array([[float(a), float(b)] for a, b in rows]).T
    if not x[0] <= beam_over_2T <= x[-1]:
        warnings.warn(f"B/(2T) = {beam_over_2T:.2f} outside Hoerner's curve [{x[0]:.2f}, {x[-1]:.2f}]: "
                      "end value used", stacklevel=2)
    return float(np.interp(beam_over_2T, x, cd))


class NonlinearDamping:
    """d_nl(nu_r): quadratic surge resistance and cross-flow drag by strip integration.

    X = -rho/2 S C_X |u_r| u_r;  Y = -rho/2 int T C_d |v_r + x r| (v_r + x r) dx;
    N = -rho/2 int T C_d x |v_r + x r| (v_r + x r) dx, x from o over the waterline length,
    ``n_strips`` midpoint strips. Returns the load (the negative of d_nl).
    """

    def __init__(self, *, rho: float, length: float, draught: float, beam: float, x_o: float = 0.0,
                 surge_area: float = 0.0, surge_coefficient: float = 0.0, crossflow_coefficient=None,
                 n_strips: int = 40):
        self.rho = float(rho)
        edges = np.linspace(-length / 2, length / 2, n_strips + 1)
        self.x = 0.5 * (edges[1:] + edges[:-1]) - x_o
        self.dx = edges[1] - edges[0]
        self.T = float(draught)
        self.Cd = float(crossflow_coefficient) if crossflow_coefficient is not None else \
            hoerner_crossflow(beam / (2 * draught))
        self.surge = 0.5 * self.rho * surge_area * surge_coefficient

    def __call__(self, nu_r):
        u, v, r = nu_r[0], nu_r[1], nu_r[5]
        vx = v + self.x * r
        q = 0.5 * self.rho * self.T * self.Cd * np.abs(vx) * vx * self.dx
        return np.array([-self.surge * abs(u) * u, -q.sum(), 0.0, 0.0, 0.0, -(q * self.x).sum()])


def feedback_loads(setup, k, eta_ned, nu, nu_r, names_out=None):
    """The sum of a setup's state-dependent loads (``setup.feedback``: wind, current coefficients,
    mooring lines, nonlinear damping, user loads) at step k, body axes (n-vector); each load by
    name into ``names_out`` when given."""
    total = np.zeros(setup.n)
    for name, f in setup.feedback:
        value = f(k, eta_ned, nu, nu_r)
        total += value
        if names_out is not None:
            names_out[name] = value
    return total
