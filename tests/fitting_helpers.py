"""Helpers of the fluid-memory tests: synthetic kernels and datasets built from arrays."""

from __future__ import annotations

import json

import numpy as np
import scipy.io

from hydro2vessel.dataset import CANONICAL_ATTRS, build_dataset, dof_labels

# Perez & Fossen (2008a), container ship (fluid-memory.md 9.2); descending powers of s.
K33_FD = ([3.124e7, 0.0], [1.0, 0.6258, 0.2088])
K35_FD = (1e9 * np.array([1.209, 0.3973, 0.0]), [1.0, 2.954, 1.149, 0.2478])
K55_FD = (1e11 * np.array([2.931, 0.902, 0.0]), [1.0, 1.974, 0.8207, 0.2819])
K33_TD = (1e7 * np.array([3.4522, -0.0524]), [1.0, 0.7212, 0.2])
A33_INF = 1.0397e8   # the container's A33(inf), Table 2 of the 2008b paper


def kernel(tf, omega) -> np.ndarray:
    """K(i omega) of num/den (descending powers)."""
    s = 1j * np.asarray(omega, float)
    return np.polyval(tf[0], s) / np.polyval(tf[1], s)


def samples(tf, omega, ainf=A33_INF):
    """(A, B) of a kernel: B = Re K, A = A_inf + Im K / omega."""
    K = kernel(tf, omega)
    return ainf + K.imag / omega, K.real


def dataset(omega, A, B, *, ainf=None, Lpp=300.0, attrs=None):
    """A canonical one-speed, 6-DOF dataset from (n_omega, 6, 6) arrays (NaN = no data)."""
    omega = np.asarray(omega, float)
    data = {"added_mass": np.asarray(A, float)[None], "radiation_damping": np.asarray(B, float)[None],
            "added_mass_infinite_frequency": (np.full((1, 6, 6), np.nan) if ainf is None
                                              else np.asarray(ainf, float)[None]),
            "Lpp": np.float64(Lpp)}
    base = dict(CANONICAL_ATTRS, reference_point_name="CO",
                added_mass_infinite_frequency_source="missing" if ainf is None else "computed")
    base.update(attrs or {})
    return build_dataset(omega=omega, wave_direction=[np.pi], forward_speed=[0.0], dofs=dof_labels(),
                         data=data, attrs=base)


def heave_pitch_dataset(omega, kernels, ainf=(A33_INF, 1.1785e9, 3.9617e11), noise=None):
    """The container ship's vertical-plane kernels (33, 35, 55) in a 6-DOF dataset; other entries 0."""
    A = np.zeros((omega.size, 6, 6))
    B = np.zeros((omega.size, 6, 6))
    Ainf = np.zeros((6, 6))
    places = {(2, 2): 0, (2, 4): 1, (4, 4): 2}
    for (i, k), tf in kernels.items():
        a = ainf[places[(i, k)]]
        Aik, Bik = samples(tf, omega, a)
        A[:, i, k] = A[:, k, i] = Aik
        B[:, i, k] = B[:, k, i] = Bik
        Ainf[i, k] = Ainf[k, i] = a
    return dataset(omega, A, B, ainf=Ainf)


def supply_from_mss(path):
    """TEMPORARY INPUT (until the VERES importer is merged): the MSS supply vessel's A(omega),
    B(omega) at CO from MSS's own ``supply.mat`` (``veres2vessel``: Fossen axes, CO), incl. MSS's
    Soding surge terms A11 = alpha A22, B11 = alpha B22. The strip-theory entries that VERES does
    not compute (13, 15 and transposes) are NaN ("no data"), A(inf) is missing, and the surge
    estimate is recorded as an import step, as the VERES importer does (formats/veres.md 8 item 8).
    """
    vessel = scipy.io.loadmat(path, simplify_cells=True)["vessel"]
    omega = np.asarray(vessel["freqs"], float)
    A = np.moveaxis(np.asarray(vessel["A"], float), -1, 0)
    B = np.moveaxis(np.asarray(vessel["B"], float), -1, 0)
    for i, k in ((0, 2), (0, 4), (2, 0), (4, 0)):
        A[:, i, k] = B[:, i, k] = np.nan
    steps = [{"step": "surge estimate (Soding): A11 = alpha A22, B11 = alpha B22", "alpha": 0.3004,
              "source": "MSS supply.mat"}]
    ds = dataset(omega, A, B, ainf=None, Lpp=float(vessel["main"]["Lpp"]),
                 attrs={"completion_steps": json.dumps(steps)})
    return ds


def stf_speed_dataset(ds0, speeds=(2.5, 5.0, 7.5)):
    """A zero-speed vessel dataset given the Salvesen-Tuck-Faltinsen heave-pitch speed terms at
    the forward speeds ``speeds`` (issue 13), indexed by the frequency of oscillation w:

        A35 - U/w^2 B33, A53 + U/w^2 B33, B35 + U A33, B53 - U A33, A55 + U^2/w^2 A33,
        B55 + U^2/w^2 B33;

    every other coefficient, the excitation (at the wave frequency) and the rest as at rest. The
    result has the zero speed first, then ``speeds``, and the encounter frequency coordinate."""
    from hydro2vessel.transforms import add_encounter_frequency

    out = ds0.isel(forward_speed=[0] * (len(speeds) + 1)).assign_coords(forward_speed=[0.0, *speeds])
    A = out.added_mass.transpose("forward_speed", "omega", "influenced_dof", "radiating_dof").values.copy()
    B = out.radiation_damping.transpose("forward_speed", "omega", "influenced_dof", "radiating_dof").values.copy()
    w2 = ds0.omega.values ** 2
    A33, B33 = A[0, :, 2, 2].copy(), B[0, :, 2, 2].copy()
    for s, U in enumerate(speeds, start=1):
        A[s, :, 2, 4] -= U / w2 * B33
        A[s, :, 4, 2] += U / w2 * B33
        B[s, :, 2, 4] += U * A33
        B[s, :, 4, 2] -= U * A33
        A[s, :, 4, 4] += U ** 2 / w2 * A33
        B[s, :, 4, 4] += U ** 2 / w2 * B33
    dims = ("forward_speed", "omega", "influenced_dof", "radiating_dof")
    out["added_mass"] = (dims, A, ds0.added_mass.attrs)
    out["radiation_damping"] = (dims, B, ds0.radiation_damping.attrs)
    return add_encounter_frequency(out)
