"""The DP control-plant model (Sørensen; Fossen's handbook, ch. 13): what an observer or a DP
controller is designed on.

* low-frequency model  M nu' + D nu (+ G eta) = tau + b, with M = M_RB + A(0) (+ the extra mass the
  hydro code used) and D the linear damping the simulator uses (viscous, external and additional
  damping; B(inf) at U > 0), in surge, sway and yaw (``dofs=3``) or all six DOFs (``dofs=6``, with
  the restoring G);
* bias model  b' = -T_b^-1 b + E_b w_b, with the time constants T_b (a design choice) and, for
  scale, the mean wave-drift load of the sea state 2 int S(w) D(w, beta) dw;
* wave-frequency model per DOF  eta_w = K_w s / (s^2 + 2 lambda omega_0 s + omega_0^2) w, i.e.
  xi' = A_w xi + E_w w, eta_w = C_w xi with A_w = [[0, I], [-Omega^2, -2 Lambda Omega]],
  C_w = [0, I], E_w = [0; K_w], identified from the wave-frequency response spectrum
  S_i(w) = |xi_i(w, beta)|^2 S(w) in the given sea state (``method="spectral"``) or from a
  simulated record (``"simulated"``): omega_0 at the spectrum's peak, sigma^2 = S_i(omega_0),
  lambda by least squares of |h(i w)|^2 = 4 lambda^2 omega_0^2 sigma^2 w^2 /
  ((omega_0^2 - w^2)^2 + 4 lambda^2 omega_0^2 w^2) on S_i, K_w = 2 lambda omega_0 sigma.

Layout and loaders: :meth:`ControlPlantModel.write` (``.json``, ``.mat``, ``.nc``),
:func:`read_control_model`; ``docs/control-models.md`` lists every field.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field

import numpy as np
import xarray as xr
from scipy.optimize import minimize_scalar

from .. import dataset as dsm
from .._version import __version__
from ..dataset import DIRECTION, INFLUENCED, OMEGA, RADIATING, SPEED
from ..errors import Hydro2VesselError
from ..transforms import dispersion_parameters
from ..io import atomic_path
from .coefficients import coefficients
from .periods import low_frequency_added_mass, low_frequency_damping

FORMAT = "hydro2vessel control-plant model 1"
HORIZONTAL = ("Surge", "Sway", "Yaw")
DEFAULT_BIAS_TIME_CONSTANT = 1000.0   # s
NOT_EXCITED = 1e-6                    # response std below this share of Hs/4 (per L for rotations)


@dataclass
class SeaState:
    """Long-crested sea: Hs (m), Tp (s), direction (rad, canonical wave direction relative to the
    vessel: propagation from +x towards +y, pi = head seas), spectrum and JONSWAP gamma."""

    Hs: float
    Tp: float
    direction: float
    spectrum: str = "jonswap"
    gamma: float | None = None

    def make(self, g: float):
        from ..simulation.spectra import make_spectrum

        if self.spectrum == "jonswap":
            return make_spectrum("jonswap", Hs=self.Hs, Tp=self.Tp, gamma=self.gamma, normalise="exact", g=g)
        if self.gamma is not None:
            raise Hydro2VesselError("gamma applies to the JONSWAP spectrum only")
        return make_spectrum("pm", Hs=self.Hs, Tp=self.Tp, normalise="exact", g=g)

    def as_dict(self) -> dict:
        return {"Hs": self.Hs, "Tp": self.Tp, "direction": self.direction,
                "direction_deg": float(np.degrees(self.direction)), "spectrum": self.spectrum, "gamma": self.gamma}


@dataclass(kw_only=True)
class ControlPlantModel:
    """The control-plant model of one forward speed (SI units, body axes at the reference point)."""

    dofs: list
    M: np.ndarray
    D: np.ndarray
    G: np.ndarray
    rigid_mass: np.ndarray
    added_mass: np.ndarray
    added_mass_source: str
    bias_time_constants: np.ndarray
    mean_wave_drift: np.ndarray
    omega_0: np.ndarray
    damping_ratio: np.ndarray          # lambda
    gain: np.ndarray                   # K_w
    sigma: np.ndarray
    response_std: np.ndarray
    wave_source: list
    sea: SeaState | None
    forward_speed: float
    reference_point: np.ndarray
    vessel: str = ""
    method: str = "spectral"
    notes: list = field(default_factory=list)

    @property
    def n(self) -> int:
        return len(self.dofs)

    # -- the wave-frequency model in state-space form ------------------------------------------
    @property
    def A_w(self) -> np.ndarray:
        n = self.n
        out = np.zeros((2 * n, 2 * n))
        out[:n, n:] = np.eye(n)
        out[n:, :n] = -np.diag(self.omega_0**2)
        out[n:, n:] = -np.diag(2 * self.damping_ratio * self.omega_0)
        return out

    @property
    def C_w(self) -> np.ndarray:
        return np.hstack([np.zeros((self.n, self.n)), np.eye(self.n)])

    @property
    def E_w(self) -> np.ndarray:
        return np.vstack([np.zeros((self.n, self.n)), np.diag(self.gain)])

    def as_dict(self) -> dict:
        """Plain-Python layout of every output format (matrices as nested lists)."""
        def mat(x):
            return np.asarray(x, float).tolist()

        return {
            "format": FORMAT, "hydro2vessel_version": __version__, "vessel": self.vessel,
            "dofs": list(self.dofs), "forward_speed": self.forward_speed,
            "reference_point": mat(self.reference_point),
            "units": {"M": "kg, kg m, kg m2", "D": "N s/m, N s, N m s/rad", "G": "N/m, N/rad, N m/rad",
                      "omega_0": "rad/s", "time": "s", "mean_wave_drift": "N, N m",
                      "sigma": "m, rad (per DOF)", "gain": "m/s^(1/2)-type: K_w = 2 lambda omega_0 sigma"},
            "M": mat(self.M), "D": mat(self.D), "G": mat(self.G), "Minv": mat(np.linalg.inv(self.M)),
            "mass": {"rigid_body": mat(self.rigid_mass), "added_mass_low_frequency": mat(self.added_mass),
                     "added_mass_source": self.added_mass_source},
            "bias": {"model": "b' = -diag(1/T) b + E_b w_b", "T": mat(self.bias_time_constants),
                     "mean_wave_drift": mat(self.mean_wave_drift)},
            "wave": {"model": "xi' = A_w xi + E_w w, eta_w = C_w xi; per DOF K_w s / (s^2 + 2 lambda omega_0 s + "
                              "omega_0^2)",
                     "method": self.method, "omega_0": mat(self.omega_0), "lambda": mat(self.damping_ratio),
                     "K_w": mat(self.gain), "sigma": mat(self.sigma), "response_std": mat(self.response_std),
                     "source": list(self.wave_source), "A_w": mat(self.A_w), "E_w": mat(self.E_w),
                     "C_w": mat(self.C_w)},
            "sea": None if self.sea is None else self.sea.as_dict(),
            "notes": list(self.notes),
        }

    def write(self, path) -> None:
        """Write the model as ``.json``, ``.mat`` (MATLAB variable ``plant``) or ``.nc`` (atomic)."""
        path = os.fspath(path)
        ext = os.path.splitext(path)[1].lower()
        data = self.as_dict()
        if ext == ".json":
            with atomic_path(path, ".json") as tmp, open(tmp, "w", encoding="utf-8") as handle:
                json.dump(_json_safe(data), handle, indent=2, allow_nan=False)
                handle.write("\n")
        elif ext == ".mat":
            from scipy.io import savemat

            with atomic_path(path, ".mat") as tmp, open(tmp, "wb") as handle:
                savemat(handle, {"plant": _matlab(data)}, format="5", do_compression=True, oned_as="row")
        elif ext == ".nc":
            from ..io import save

            save(self.to_dataset(), path)
        else:
            raise Hydro2VesselError(f"{path}: the control-plant model is written as .json, .mat or .nc")

    def to_dataset(self) -> xr.Dataset:
        data = self.as_dict()
        dofs = np.asarray(self.dofs, dtype=object)
        states = np.asarray([f"xi_{d}" for d in self.dofs] + [f"eta_w_{d}" for d in self.dofs], dtype=object)
        matrix = (INFLUENCED, RADIATING)
        ds = xr.Dataset(
            {"M": (matrix, self.M), "D": (matrix, self.D), "G": (matrix, self.G), "Minv": (matrix, np.linalg.inv(self.M)),
             "rigid_mass": (matrix, self.rigid_mass), "added_mass_low_frequency": (matrix, self.added_mass),
             "bias_T": ("dof", self.bias_time_constants), "mean_wave_drift": ("dof", self.mean_wave_drift),
             "omega_0": ("dof", self.omega_0), "lambda": ("dof", self.damping_ratio), "K_w": ("dof", self.gain),
             "sigma": ("dof", self.sigma), "response_std": ("dof", self.response_std),
             "wave_source": ("dof", np.asarray(self.wave_source, dtype=object)),
             "A_w": (("state", "state_col"), self.A_w), "E_w": (("state", "dof"), self.E_w),
             "C_w": (("dof", "state_col"), self.C_w)},
            coords={INFLUENCED: dofs, RADIATING: dofs, "dof": dofs, "state": states, "state_col": states})
        dsm.set_attrs(ds, format=FORMAT, hydro2vessel_version=__version__, vessel=self.vessel,
                      forward_speed=self.forward_speed, reference_point=np.asarray(self.reference_point, float),
                      added_mass_source=self.added_mass_source, wave_method=self.method,
                      sea=json.dumps(data["sea"]), notes=json.dumps(self.notes))
        return ds


def _json_safe(value):
    """NaN (a model part that was not identified) -> null: JSON has no NaN."""
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_json_safe(v) for v in value]
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def _matlab(value):
    """dicts -> structs, lists of str -> cell rows, numbers -> double, None -> []."""
    if isinstance(value, dict):
        return {k: _matlab(v) for k, v in value.items()}
    if value is None:
        return np.zeros((0, 0))
    if isinstance(value, str):
        return value
    if isinstance(value, (list, tuple)) and value and all(isinstance(v, str) for v in value):
        cell = np.empty((1, len(value)), dtype=object)
        cell[0, :] = list(value)
        return cell
    if isinstance(value, (list, tuple)) and not value:
        return np.zeros((0, 0))
    return np.asarray(value, dtype=float)


def read_control_model(path) -> dict:
    """The layout of :meth:`ControlPlantModel.as_dict` (matrices as numpy arrays) from a ``.json``,
    ``.mat`` or ``.nc`` written by :meth:`ControlPlantModel.write`."""
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    if ext == ".json":
        with open(path, encoding="utf-8") as handle:
            data = json.load(handle)
    elif ext == ".mat":
        from scipy.io import loadmat

        data = loadmat(path, simplify_cells=True)["plant"]
        data["dofs"] = list(np.atleast_1d(data["dofs"]))
        data["notes"] = list(np.atleast_1d(data["notes"])) if np.size(data["notes"]) else []
        data["wave"]["source"] = list(np.atleast_1d(data["wave"]["source"]))
    elif ext == ".nc":
        from ..io import load

        ds = load(path)
        data = {"format": ds.attrs["format"], "dofs": [str(d) for d in ds["dof"].values],
                "forward_speed": ds.attrs["forward_speed"], "vessel": ds.attrs.get("vessel", ""),
                **{k: ds[k].values for k in ("M", "D", "G", "Minv")},
                "mass": {"rigid_body": ds["rigid_mass"].values,
                         "added_mass_low_frequency": ds["added_mass_low_frequency"].values,
                         "added_mass_source": ds.attrs["added_mass_source"]},
                "bias": {"T": ds["bias_T"].values, "mean_wave_drift": ds["mean_wave_drift"].values},
                "wave": {"method": ds.attrs["wave_method"], "source": [str(s) for s in ds["wave_source"].values],
                         **{k: ds[k].values for k in ("omega_0", "lambda", "K_w", "sigma", "response_std",
                                                       "A_w", "E_w", "C_w")}},
                "sea": json.loads(ds.attrs["sea"]), "notes": json.loads(ds.attrs["notes"])}
    else:
        raise Hydro2VesselError(f"{path}: expected a .json, .mat or .nc control-plant model")
    if data.get("format") != FORMAT:
        raise Hydro2VesselError(f"{path}: not a {FORMAT} file")

    def arrays(d):
        for key, value in d.items():
            if isinstance(value, dict):
                arrays(value)
            elif isinstance(value, list) and value and not isinstance(value[0], str):
                d[key] = np.asarray(value, float)

    arrays(data)
    return data


# ---------------------------------------------------------------------------------------------
# wave-frequency model identification
# ---------------------------------------------------------------------------------------------
def second_order_spectrum(w, omega_0: float, lam: float, sigma: float) -> np.ndarray:
    """|h(i w)|^2 of h(s) = K_w s / (s^2 + 2 lambda omega_0 s + omega_0^2), K_w = 2 lambda omega_0 sigma
    (its maximum sigma^2 at omega_0)."""
    w = np.asarray(w, float)
    num = (2 * lam * omega_0 * sigma) ** 2 * w**2
    return num / ((omega_0**2 - w**2) ** 2 + (2 * lam * omega_0 * w) ** 2)


def fit_wave_model(w, S, peak: str = "maximum") -> tuple[float, float, float]:
    """(omega_0, lambda, sigma) of the second-order model fitted to a one-sided spectrum S(w) (rad/s,
    units^2 s). ``peak="maximum"`` (an exact spectrum): omega_0 at the maximum (refined by a parabola
    through the three highest samples), sigma^2 = S(omega_0), lambda by least squares on S.
    ``peak="fit"`` (an estimated, scattered spectrum): all three by least squares, started there."""
    from scipy.optimize import least_squares

    w, S = np.asarray(w, float), np.asarray(S, float)
    k = int(np.argmax(S))
    if S[k] <= 0:
        raise Hydro2VesselError("the response spectrum is zero: nothing to identify")
    omega_0, top = w[k], S[k]
    if 0 < k < w.size - 1:
        x, y = w[k - 1:k + 2], S[k - 1:k + 2]
        a, b, c = np.polyfit(x, y, 2)
        if a < 0:
            omega_0 = float(np.clip(-b / (2 * a), x[0], x[-1]))
            top = float(np.polyval([a, b, c], omega_0))
    sigma = float(np.sqrt(top))

    def cost(lam):
        return float(np.sum((S - second_order_spectrum(w, omega_0, lam, sigma)) ** 2))

    lam = float(minimize_scalar(cost, bounds=(1e-3, 3.0), method="bounded", options={"xatol": 1e-7}).x)
    if peak == "fit":
        scale = np.array([omega_0, max(lam, 1e-2), sigma])
        sol = least_squares(lambda p: (S - second_order_spectrum(w, *(p * scale))) / top, np.ones(3),
                            bounds=([0.5, 1e-3, 0.1], [2.0, 300.0, 10.0]))
        omega_0, lam, sigma = (float(v) for v in sol.x * scale)
    return float(omega_0), lam, sigma


def _response_rao(ds: xr.Dataset, speed: int) -> tuple[xr.DataArray, str]:
    if "motion_rao" in ds:
        return ds["motion_rao"].isel({SPEED: speed}), "the dataset's motion RAO"
    if "excitation_force" not in ds:
        raise Hydro2VesselError("the wave-frequency model needs motion RAOs or excitation forces in the dataset")
    from ..physics import solve_motion_rao

    return solve_motion_rao(ds.isel({SPEED: [speed]})).isel({SPEED: 0}), "the motion RAO solved from the coefficients"


def response_spectra(ds: xr.Dataset, sea: SeaState, speed_index: int = 0, n: int = 4000):
    """(w, S_eta (n_w, 6), S_zeta, source): wave-frequency response spectra |xi_i(w, beta)|^2 S(w) of
    every DOF in the long-crested sea ``sea`` (rad/s; m^2 s, rad^2 s). At U > 0 the spectra are
    over the encounter frequency (following seas with a folding encounter frequency are refused)."""
    from ..simulation.loads import DirectionalTable

    rao, source = _response_rao(ds, speed_index)
    spectrum = sea.make(dispersion_parameters(ds)[1])
    omega = ds[OMEGA].values
    table = DirectionalTable(omega, rao[DIRECTION].values, rao.transpose(OMEGA, DIRECTION, RADIATING).values,
                             low=None, high="taper", name="motion_rao")
    w = np.linspace(omega[0], omega[-1], n)
    xi = table(w, np.full(w.size, sea.direction))
    S = spectrum(w)
    U = float(ds[SPEED].values[speed_index])
    if U > 0:
        from ..transforms import encounter_frequency

        we = encounter_frequency(w, sea.direction, U, *dispersion_parameters(ds))
        slope = np.gradient(we, w)
        if np.any(slope <= 0):
            raise Hydro2VesselError("following seas at this speed fold the encounter frequency; the wave-frequency "
                                    "model needs a monotonic encounter frequency (choose another direction)")
        return we, np.abs(xi) ** 2 * (S / slope)[:, None], S / slope, source
    return w, np.abs(xi) ** 2 * S[:, None], S, source


def _simulated_spectra(ds, sea: SeaState, speed_index: int, duration: float, seed: int):
    """Welch spectra of the wave-frequency motions of a motion-RAO-mode simulation."""
    from scipy.signal import welch

    from ..simulation import simulate
    from ..simulation.waves import frequency_range

    T_seg = min(40.0 * sea.Tp, duration / 8.0)   # resolves lightly damped peaks; >= 8 segments to average
    g = dispersion_parameters(ds)[1]
    h = min(sea.Tp / 40.0, 0.45 / frequency_range(sea.make(g))[1])  # the simulator's step guidance
    scenario = {"vessel": {"forward_speed_index": speed_index},
                "simulation": {"duration": duration, "time_step": h, "load_mode": "motion-rao", "seed": seed},
                "waves": {"spectrum": sea.spectrum, "Hs": sea.Hs, "Tp": sea.Tp, "direction": sea.direction,
                          "drift": "none", "n_frequencies": 400, "normalise": "exact",
                          **({"gamma": sea.gamma} if sea.gamma is not None else {})}}
    run = simulate(scenario, vessel=ds)
    t = run["time"].values
    keep = t >= float(run.attrs.get("ramp_time", 0.0))
    fs = 1.0 / (t[1] - t[0])
    f, P = welch(run["eta_wf"].values[keep], fs=fs, nperseg=int(T_seg * fs), axis=0)
    fz, Pz = welch(run["wave_elevation"].values[keep].reshape(keep.sum(), -1)[:, 0], fs=fs, nperseg=int(T_seg * fs))
    return 2 * np.pi * f, P / (2 * np.pi), Pz / (2 * np.pi)


def _reference_std(ds, sea: SeaState, dof: str) -> float:
    from ..physics import length_scale

    base = sea.Hs / 4.0
    return base / length_scale(ds) if dof in ("Roll", "Pitch", "Yaw") else base


def control_plant_model(ds: xr.Dataset, dofs: int = 3, sea: SeaState | None = None, *, speed_index: int = 0,
                        method: str = "spectral", bias_time_constants=None, duration: float = 3600.0,
                        seed: int = 1) -> ControlPlantModel:
    """The control-plant model of forward speed ``speed_index`` for ``dofs`` = 3 (surge, sway,
    yaw) or 6; the wave-frequency model from ``sea`` (none without it)."""
    if dofs not in (3, 6):
        raise Hydro2VesselError(f"the control-plant model has 3 or 6 DOFs, not {dofs}")
    if method not in ("spectral", "simulated"):
        raise Hydro2VesselError(f"method must be 'spectral' or 'simulated', not {method!r}")
    coef = coefficients(ds, speed_index, None if sea is None else sea.direction, purpose="the control-plant model")
    A0, source = low_frequency_added_mass(ds, coef, speed_index)
    labels = list(HORIZONTAL) if dofs == 3 else list(coef.dofs)
    idx = [coef.index(d) for d in labels]
    sub = np.ix_(idx, idx)
    notes = list(coef.notes)
    missing = {(i, j) for entries in coef.missing.values() for i, j in entries if i in idx and j in idx}
    if any(i == j for i, j in missing) and "added_mass" in coef.missing:
        bad = sorted({coef.dofs[i] for i, j in coef.missing["added_mass"] if i == j and i in idx})
        if bad:
            raise Hydro2VesselError(f"the control-plant model needs the added mass of {', '.join(bad)}, which the source "
                                    "did not provide (strip theory: convert with --surge-estimate soding)")
    M = (coef.rigid_mass + A0 + coef.extra_mass[0])[sub]
    D = low_frequency_damping(coef)[sub]
    G = coef.stiffness[0][sub]
    for k, d in enumerate(labels):
        if d in HORIZONTAL and D[k, k] <= 0:
            notes.append(f"{d}: no linear damping (viscous, external or additional): D_{d} = 0; add it with "
                         "'hydro2vessel convert --time-constants'")
    T_b = np.full(len(labels), DEFAULT_BIAS_TIME_CONSTANT) if bias_time_constants is None else \
        np.broadcast_to(np.asarray(bias_time_constants, float), (len(labels),)).copy()
    if np.any(T_b <= 0):
        raise Hydro2VesselError("bias time constants must be positive (s)")
    n = len(labels)
    omega_0, lam, sigma, gain, std = (np.full(n, np.nan) for _ in range(5))
    drift = np.zeros(n)
    wave_source = ["none"] * n
    if sea is not None:
        if method == "spectral":
            w, S_eta, S_zeta, rao_source = response_spectra(ds, sea, speed_index)
            notes.append(f"wave-frequency response spectra |xi|^2 S from {rao_source}")
        else:
            w, S_eta, S_zeta = _simulated_spectra(ds, sea, speed_index, duration, seed)
            notes.append(f"wave-frequency response spectra from a {duration:g} s motion-RAO simulation (Welch)")
        peak = "maximum" if method == "spectral" else "fit"
        wave_fit = fit_wave_model(w, S_zeta, peak)
        for k, (i, d) in enumerate(zip(idx, labels)):
            std[k] = float(np.sqrt(np.trapezoid(S_eta[:, i], w)))
            if std[k] > NOT_EXCITED * _reference_std(ds, sea, d):
                omega_0[k], lam[k], sigma[k] = fit_wave_model(w, S_eta[:, i], peak)
                gain[k] = 2 * lam[k] * omega_0[k] * sigma[k]
                wave_source[k] = "response spectrum"
            else:
                omega_0[k], lam[k] = wave_fit[:2]
                sigma[k] = gain[k] = 0.0
                wave_source[k] = "wave spectrum (DOF not excited in this sea state)"
        drift = _mean_drift(ds, sea, speed_index, idx, notes)
    else:
        notes.append("no sea state given: no wave-frequency model")
    return ControlPlantModel(dofs=labels, M=M, D=D, G=G, rigid_mass=coef.rigid_mass[sub],
                             added_mass=A0[sub] + coef.extra_mass[0][sub], added_mass_source=source,
                             bias_time_constants=T_b, mean_wave_drift=drift, omega_0=omega_0, damping_ratio=lam,
                             gain=gain, sigma=sigma, response_std=std, wave_source=wave_source, sea=sea,
                             forward_speed=coef.forward_speed, reference_point=coef.reference_point,
                             vessel=str(ds.attrs.get("vessel_name", "")), method=method, notes=notes)


def _mean_drift(ds, sea: SeaState, speed_index: int, idx, notes) -> np.ndarray:
    """2 int S(w) D_i(w, beta) dw (N, N m) for the model's DOFs; 0 without drift data."""
    if "mean_drift_force" not in ds:
        notes.append("no mean drift coefficients in the dataset: mean_wave_drift = 0")
        return np.zeros(len(idx))
    from ..simulation.loads import DirectionalTable

    D = ds["mean_drift_force"].isel({SPEED: speed_index}).transpose(OMEGA, DIRECTION, INFLUENCED)
    omega = ds[OMEGA].values
    table = DirectionalTable(omega, D[DIRECTION].values, np.nan_to_num(D.values), high="hold", name="mean_drift_force")
    g = dispersion_parameters(ds)[1]
    w = np.linspace(omega[0], omega[-1], 4000)
    S = sea.make(g)(w)
    values = table(w, np.full(w.size, sea.direction))
    return 2 * np.trapezoid(S[:, None] * values, w, axis=0)[list(idx)]


__all__ = ["SeaState", "ControlPlantModel", "control_plant_model", "read_control_model", "fit_wave_model",
           "second_order_spectrum", "response_spectra", "FORMAT"]
