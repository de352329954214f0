"""Forward-speed test data (issue 13): the bundled supply vessel (ShipX VERES, zero speed, surge
terms estimated as MSS does, ``--surge-estimate soding``) given the Salvesen–Tuck–Faltinsen
heave–pitch speed terms, indexed by the frequency of oscillation omega:

    A35 - U/w^2 B33,  A53 + U/w^2 B33,  B35 + U A33,  B53 - U A33,  A55 + U^2/w^2 A33,  B55 + U^2/w^2 B33.

In impedance form (H = B + i w A, s = i w) these are H35 += (U/s) H33, H53 -= (U/s) H33,
H55 -= (U^2/s^2) H33 with H33(s) = s A33_inf + K33(s). For a rational K33 (a fitted zero-speed
model) that gives the exact forward-speed structure of the simulator's model,
H_U(s) = s A_inf + B_inf(U) + E_U/s + K_U(s):

    B_inf,35 = U A33_inf,  B_inf,53 = -U A33_inf,  E_U,55 = -U^2 A33(0),
    K_U = K_0 + U K33/s (35) - U K33/s (53) - U^2 (K33(s) - s K33'(0))/s^2 (55),

and with K33 = c (sI - a)^-1 b, K33/s = c a^-1 (sI - a)^-1 b (K33(0) = 0) and
(K33 - s K33'(0))/s^2 = c a^-2 (sI - a)^-1 b. :func:`exact_speed_dataset` builds that case:
coefficients A(w, U), B(w, U) that a stored model reproduces exactly, to test the simulator
before (and independently of) the forward-speed fit.

The vessel is simplified for clean references: the VERES additional blocks and its
heading-dependent roll damping are dropped (frequency-dependent extras the time-domain model takes
at one frequency) and a constant viscous damping is added instead (surge, sway, yaw time constants
50, 100, 20 s; 5 % of critical in roll, 2 % in heave and pitch), the damping users add.
"""

from __future__ import annotations

import functools

import numpy as np
import xarray as xr

from conftest import fixture_dataset

SPEEDS = (2.5, 5.0, 7.5)
HEAVE, PITCH = 2, 4
DROPPED = ("added_mass_additional", "radiation_damping_additional", "hydrostatic_stiffness_additional",
           "external_damping", "roll_damping_linear", "roll_damping_quadratic", "roll_damping_equivalent_linear",
           "roll_damping_wave_amplitude", "motion_rao", "encounter_omega")


@functools.cache
def supply_at_rest():
    from hydro2vessel import completion

    ds = fixture_dataset("mss-supply-veres-soding").drop_vars(list(DROPPED), errors="ignore")
    return completion.add_viscous_damping(ds, time_constants={"Surge": 50.0, "Sway": 100.0, "Yaw": 20.0},
                                          damping_ratios={"Roll": 0.05, "Heave": 0.02, "Pitch": 0.02})


def stf_terms(omega, A, B, U):
    """(dA, dB) (n_omega, 6, 6) of the heave-pitch speed terms from A33(omega), B33(omega)."""
    w = np.asarray(omega, float)
    A33, B33 = A[:, HEAVE, HEAVE], B[:, HEAVE, HEAVE]
    dA, dB = np.zeros_like(A), np.zeros_like(B)
    dA[:, HEAVE, PITCH], dA[:, PITCH, HEAVE] = -U / w**2 * B33, U / w**2 * B33
    dB[:, HEAVE, PITCH], dB[:, PITCH, HEAVE] = U * A33, -U * A33
    dA[:, PITCH, PITCH], dB[:, PITCH, PITCH] = U**2 / w**2 * A33, U**2 / w**2 * B33
    return dA, dB


def stf_dataset(base: xr.Dataset, speeds=SPEEDS) -> xr.Dataset:
    """``base`` (one speed, at rest) at each forward speed with the STF terms added to A and B; the
    excitation and drift are the zero-speed ones at the wave frequency, the viscous damping is kept."""
    from hydro2vessel import transforms

    base = base.drop_vars("encounter_omega", errors="ignore")
    w = base["omega"].values
    A0 = base["added_mass"].isel(forward_speed=0).transpose("omega", "influenced_dof", "radiating_dof").values
    B0 = base["radiation_damping"].isel(forward_speed=0).transpose("omega", "influenced_dof", "radiating_dof").values
    parts = []
    for U in speeds:
        dA, dB = stf_terms(w, np.nan_to_num(A0), np.nan_to_num(B0), U)
        one = base.assign_coords(forward_speed=[float(U)])
        one["added_mass"] = (("forward_speed", "omega", "influenced_dof", "radiating_dof"), (A0 + dA)[None])
        one["radiation_damping"] = (("forward_speed", "omega", "influenced_dof", "radiating_dof"), (B0 + dB)[None])
        parts.append(one)
    out = xr.concat(parts, dim="forward_speed", data_vars="minimal", coords="minimal", compat="override",
                    combine_attrs="override")
    for name in ("added_mass", "radiation_damping"):
        out[name].attrs = base[name].attrs
    return transforms.add_encounter_frequency(out)


def _heave_kernel(A_r, B_r, C_r):
    """(a, b, c) of K33(s) = c (sI - a)^-1 b: its own SISO block when the model is a stack of them."""
    from hydro2vessel.fitting.statespace import split_mimo

    try:
        a, b, c = split_mimo(A_r, B_r, C_r)[(HEAVE, HEAVE)]
        return a, b[:, 0], c[0]
    except (ValueError, KeyError):
        return A_r, B_r[:, HEAVE], C_r[HEAVE]


def speed_model(A_r, B_r, C_r, A_inf, U):
    """(A_U, B_U, C_U, B_inf(U), E_U) of the STF case at speed U from the zero-speed model."""
    a, b, c = _heave_kernel(A_r, B_r, C_r)
    ainv = np.linalg.inv(a)
    n, m, d = A_r.shape[0], a.shape[0], C_r.shape[0]
    A_U = np.zeros((n + 2 * m, n + 2 * m))
    A_U[:n, :n], A_U[n:n + m, n:n + m], A_U[n + m:, n + m:] = A_r, a, a
    B_U = np.zeros((n + 2 * m, d))
    B_U[:n] = B_r
    B_U[n:n + m, PITCH] = b   # driven by the pitch velocity: the 35 and 55 terms
    B_U[n + m:, HEAVE] = b    # driven by the heave velocity: the 53 term
    C_U = np.zeros((d, n + 2 * m))
    C_U[:, :n] = C_r
    C_U[HEAVE, n:n + m] = U * c @ ainv
    C_U[PITCH, n:n + m] = -U**2 * c @ ainv @ ainv
    C_U[PITCH, n + m:] = -U * c @ ainv
    A33_zero = A_inf[HEAVE, HEAVE] - c @ ainv @ ainv @ b   # P10: A(0) = A_inf + dK/ds(0)
    B_inf = np.zeros((d, d))
    B_inf[HEAVE, PITCH], B_inf[PITCH, HEAVE] = U * A_inf[HEAVE, HEAVE], -U * A_inf[HEAVE, HEAVE]
    E = np.zeros((d, d))
    E[PITCH, PITCH] = -U**2 * A33_zero
    return A_U, B_U, C_U, B_inf, E


def mss_model_at_rest():
    """(A_r, B_r, C_r, A_inf): MSS's own zero-speed fit of the same supply (``supplyABC.mat``,
    vessel2ss with the Söding surge terms; 49 states), about CO in canonical axes like the import.
    Any stable realisation serves: the exact case takes its coefficients from the model itself."""
    import scipy.io

    from conftest import sample
    from simhelpers import mss_memory_model

    path = sample("mss-supply-shipx", "mss-reference", "supplyABC.mat")
    A_inf = np.asarray(scipy.io.loadmat(path, simplify_cells=True)["vesselABC"]["MA"], float)
    return (*mss_memory_model(path), A_inf)


def _store_speed_models(ds, models, A_inf, method):
    from hydro2vessel import fitting

    dims = ("forward_speed", "influenced_dof", "radiating_dof")
    out = fitting.store_state_space(ds, [m[:3] for m in models], method)
    out["added_mass_infinite_frequency"] = (dims, np.stack([A_inf] * len(models)))
    out["radiation_damping_infinite_frequency"] = (dims, np.stack([m[3] for m in models]))
    out["radiation_restoring"] = (dims, np.stack([m[4] for m in models]))
    return out


@functools.cache
def exact_speed_dataset(speeds=SPEEDS):
    """The supply at ``speeds`` with coefficients its stored models reproduce exactly: a zero-speed
    model's own A = A_inf + Im K/w, B = Re K (:func:`mss_model_at_rest`), plus the STF terms; the
    models built by :func:`speed_model`. Checked here: H_U(i w) = B(w, U) + i w A(w, U) to 1e-9."""
    from hydro2vessel import fitting

    rest = supply_at_rest()
    A_r, B_r, C_r, A_inf = mss_model_at_rest()
    w = rest["omega"].values
    K = fitting.frequency_response(A_r, B_r, C_r, w)
    consistent = rest.drop_vars(["added_mass_infinite_frequency", "added_mass_zero_frequency"], errors="ignore")
    consistent["added_mass"] = rest["added_mass"].copy(data=(A_inf[None] + K.imag / w[:, None, None])[None])
    consistent["radiation_damping"] = rest["radiation_damping"].copy(data=K.real[None])
    ds = stf_dataset(consistent, speeds)
    models = [speed_model(A_r, B_r, C_r, A_inf, U) for U in speeds]
    for s, (A_U, B_U, C_U, B_inf, E) in enumerate(models):
        H = (1j * w[:, None, None] * A_inf + B_inf + E / (1j * w[:, None, None])
             + fitting.frequency_response(A_U, B_U, C_U, w))
        data = ds["radiation_damping"].values[s] + 1j * w[:, None, None] * ds["added_mass"].values[s]
        assert np.abs(H - data).max() <= 1e-9 * np.abs(data).max(), "the exact STF model is not exact"
    return _store_speed_models(ds, models, A_inf, "exact STF test model (speedhelpers)")


@functools.cache
def fit_stores_speed_terms() -> bool:
    """Whether ``hydro2vessel fit`` stores the forward-speed terms the simulator needs at U > 0
    (B_inf(U) and E_U: the fit side of issue 13), read from the session's fit of the STF supply
    (the tests that ask need that fit anyway: no separate probe fit)."""
    out = fitted_stf_dataset()
    return "radiation_restoring" in out and "radiation_damping_infinite_frequency" in out


@functools.cache
def fitted_stf_dataset(speeds=SPEEDS):
    """The supply's own data with the STF terms at ``speeds``, fitted by the default fit."""
    from hydro2vessel import fitting

    return fitting.fit(stf_dataset(supply_at_rest(), speeds))
