"""The assembled fluid-memory model as it lives in a vessel dataset.

Per forward speed, one MIMO realisation of the memory force mu = C_r x_r, x_r' = A_r x_r + B_r nu
(``fluid-memory.md`` §4.9), stored as

* ``radiation_model_A`` (forward_speed, memory_state, memory_state_in), 1/s
* ``radiation_model_B`` (forward_speed, memory_state, radiating_dof)
* ``radiation_model_C`` (forward_speed, influenced_dof, memory_state)
* ``radiation_model_states`` (forward_speed): the number of states used at that speed.

Speeds with fewer states are padded with decoupled states (A = -1 on the diagonal, B = C = 0),
which leave the transfer function unchanged. The global attribute ``radiation_model`` names the
method. The simulator and the exporters read the model only through :func:`radiation_state_space`.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..dataset import INFLUENCED, RADIATING, SPEED, set_attrs
from ..lti import descending, ss2tf, tf2ss

STATE = "memory_state"
STATE_IN = "memory_state_in"


def companion(q, numerator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Controllable canonical form (MATLAB ``tf2ss``) of N(s)/Q(s), Q monic (``fluid-memory.md`` §4.9).

    q: Q in ascending powers (length n + 1, q[n] = 1); numerator: N in ascending powers, degree
    < n. A has first row [-q_{n-1} ... -q_0] and the identity below; B = e_1; C = [N_{n-1} ... N_0].
    """
    A, B, C, _ = tf2ss(descending(numerator), descending(q))
    return A, B[:, 0].copy(), C[0].copy()


def realise_normalised(model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Simulation form of K = kappa s~ P~(s~)/Q~(s~): the companion form of the normalised model,
    scaled (A_r = omega_n A~, B_r = B~, C_r = kappa omega_n C~) and balanced by powers of two.

    C's last entry stays exactly 0 (the zero at s = 0), and balancing by powers of two is exact,
    so K(0) = -C A^-1 B = 0 holds to round-off.
    """
    from scipy.linalg import matrix_balance

    numerator = np.concatenate([[0.0], np.asarray(model.p, float)])   # s~ P~(s~)
    A, B, C = companion(model.q, numerator)
    A, B, C = model.omega_n * A, B, model.kappa * model.omega_n * C
    if A.shape[0] > 1:
        _, (scale, _) = matrix_balance(A, permute=False, separate=True)
        A = A * scale[None, :] / scale[:, None]
        B, C = B / scale, C * scale
    return A, B, C


def assemble_mimo(blocks: dict, ndof: int):
    """Stack SISO realisations ``blocks[(i, k)] = (A, B, C)`` of K_ik into one MIMO model.

    The state is [x_ik for each block]; input k feeds every block of column k, output i sums every
    block of row i (mu_i = sum_k K_ik nu_k). B of a block is (n, 1), C is (1, n).
    """
    sizes = [np.asarray(A).shape[0] for A, _, _ in blocks.values()]
    n = int(sum(sizes))
    A_r = np.zeros((n, n))
    B_r = np.zeros((n, ndof))
    C_r = np.zeros((ndof, n))
    offset = 0
    for (i, k), (A, B, C) in blocks.items():
        m = np.asarray(A).shape[0]
        sl = slice(offset, offset + m)
        A_r[sl, sl] = A
        B_r[sl, k] = np.asarray(B, float).reshape(m)
        C_r[i, sl] = np.asarray(C, float).reshape(m)
        offset += m
    return A_r, B_r, C_r


def modal_form(A_r, B_r, C_r):
    """(lambda, C_r V, V^-1 B_r) with A_r = V diag(lambda) V^-1, so that
    K(i w) = (C_r V) diag(1 / (i w - lambda)) (V^-1 B_r); None when A_r is not safely
    diagonalisable (cond V >= 1e10)."""
    lam, V = np.linalg.eig(A_r)
    if np.linalg.cond(V) >= 1e10:
        return None
    return lam, C_r @ V, np.linalg.solve(V, B_r)


def frequency_response(A_r, B_r, C_r, omega) -> np.ndarray:
    """K(i omega) = C_r (i omega I - A_r)^-1 B_r for each omega: array (n_omega, ndof, ndof)."""
    omega = np.atleast_1d(np.asarray(omega, float))
    n = A_r.shape[0]
    if n == 0:
        return np.zeros((omega.size, C_r.shape[0], B_r.shape[1]), complex)
    modal = modal_form(A_r, B_r, C_r)
    if modal is not None:
        lam, left, right = modal
        # K_w,ik = sum_n g_wn (left_in right_nk): one matrix product with the modes' residue
        # matrices as rows (einsum's three-operand loop is slow, and no (n_omega, ndof, n) temporary)
        g = 1.0 / (1j * omega[:, None] - lam[None, :])                              # (n_omega, n)
        residues = (left.T[:, :, None] * right[:, None, :]).reshape(n, -1)          # (n, ndof ndof)
        return (g @ residues).reshape(omega.size, left.shape[0], right.shape[1])
    eye = np.eye(n)
    return np.stack([C_r @ np.linalg.solve(1j * w * eye - A_r, B_r) for w in omega])


def store_state_space(ds: xr.Dataset, models: list, method: str) -> xr.Dataset:
    """Put one (A_r, B_r, C_r) per forward speed into the dataset (see the module docstring)."""
    speeds = ds[SPEED].values
    if len(models) != speeds.size:
        raise ValueError(f"{len(models)} models for {speeds.size} forward speeds")
    ndof = ds.sizes[INFLUENCED]
    nmax = max(1, max(np.asarray(A).shape[0] for A, _, _ in models))
    A_all = np.zeros((speeds.size, nmax, nmax))
    B_all = np.zeros((speeds.size, nmax, ndof))
    C_all = np.zeros((speeds.size, ndof, nmax))
    counts = np.zeros(speeds.size, dtype=np.int32)
    for s, (A, B, C) in enumerate(models):
        n = np.asarray(A).shape[0]
        counts[s] = n
        A_all[s] = -np.eye(nmax)
        A_all[s, :n, :n] = A
        B_all[s, :n] = B
        C_all[s, :, :n] = C
    out = ds.drop_vars([v for v in ds.data_vars if str(v).startswith("radiation_model_")] +
                       [d for d in (STATE, STATE_IN) if d in ds.coords], errors="ignore")
    out["radiation_model_A"] = xr.Variable((SPEED, STATE, STATE_IN), A_all,
                                           {"long_name": "fluid-memory state matrix A_r", "units": "s-1"})
    out["radiation_model_B"] = xr.Variable((SPEED, STATE, RADIATING), B_all,
                                           {"long_name": "fluid-memory input matrix B_r (input: body velocity)",
                                            "units": "see radiation_model_C"})
    out["radiation_model_C"] = xr.Variable((SPEED, INFLUENCED, STATE), C_all,
                                           {"long_name": "fluid-memory output matrix C_r (output: memory force mu)",
                                            "units": "SI: C_r (i w - A_r)^-1 B_r has the units of damping"})
    out["radiation_model_states"] = xr.Variable((SPEED,), counts,
                                                {"long_name": "number of memory states used at this speed",
                                                 "units": "1"})
    set_attrs(out, radiation_model=method)
    return out


def radiation_state_space(ds: xr.Dataset, speed_index: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A_r, B_r, C_r) of the fitted memory model at one forward speed (unpadded)."""
    if "radiation_model_A" not in ds:
        raise KeyError("the dataset has no fitted radiation model: run 'hydro2vessel fit' first")
    n = int(ds["radiation_model_states"].values[speed_index])
    A = ds["radiation_model_A"].values[speed_index, :n, :n]
    B = ds["radiation_model_B"].values[speed_index, :n, :]
    C = ds["radiation_model_C"].values[speed_index, :, :n]
    return A, B, C


def split_mimo(A_r, B_r, C_r) -> dict:
    """The SISO blocks of an assembled model: the inverse of :func:`assemble_mimo`.

    Returns ``{(i, k): (A, B, C)}`` (B of shape (n, 1), C of shape (1, n)) for every set of
    decoupled states driven by input k alone and read by output i alone. States that no input
    drives or no output reads (the padding of :func:`store_state_space`) are left out. Raises
    ValueError when a decoupled set of states is shared by several inputs or outputs: such a model
    has no per-coupling transfer functions.
    """
    from scipy.sparse.csgraph import connected_components

    A_r, B_r, C_r = (np.asarray(x, float) for x in (A_r, B_r, C_r))
    n = A_r.shape[0]
    if n == 0:
        return {}
    _, label = connected_components(np.abs(A_r) + np.abs(A_r.T) > 0, directed=False)
    states: dict[tuple[int, int], list[int]] = {}
    for component in np.unique(label):
        idx = np.nonzero(label == component)[0]
        inputs = np.nonzero(np.any(B_r[idx] != 0, axis=0))[0]
        outputs = np.nonzero(np.any(C_r[:, idx] != 0, axis=1))[0]
        if not inputs.size or not outputs.size:
            continue
        if inputs.size > 1 or outputs.size > 1:
            raise ValueError(f"states {idx.tolist()} couple inputs {inputs.tolist()} to outputs "
                             f"{outputs.tolist()}: not a stack of SISO blocks")
        states.setdefault((int(outputs[0]), int(inputs[0])), []).extend(idx.tolist())
    blocks = {}
    for (i, k), members in sorted(states.items()):
        idx = np.sort(members)
        blocks[(i, k)] = (A_r[np.ix_(idx, idx)], B_r[idx, k].reshape(-1, 1), C_r[i, idx].reshape(1, -1))
    return blocks


def coupling_transfer_functions(ds: xr.Dataset, speed_index: int = 0, rtol: float = 1e-12) -> dict:
    """{(i, k): (numerator, denominator)} of every non-zero entry K_ik(s) of the stored model at
    one speed, in *descending* powers of s (the order of ``scipy.signal``), denominator monic.

    A common-pole MIMO realisation is not a stack of SISO blocks; this is its per-coupling view:
    from the modal form, K_ik(s) = sum_p (C V)_ip (V^-1 B)_pk / (s - lambda_p) over the modes
    with a residue in that entry (below ``rtol`` of the entry's largest: left out), with the
    numerator's constant term set to exactly 0 when |K_ik(0)| is round-off (K(0) = 0 at rest).
    Any realisation works (the FDI route's block stack included)."""
    stored = _stored_transfer_functions(ds, speed_index)
    if stored is not None:
        return stored
    return modal_transfer_functions(*radiation_state_space(ds, speed_index), rtol=rtol)


def modal_transfer_functions(A_r, B_r, C_r, rtol: float = 1e-12) -> dict:
    """{(i, k): (num, den)} (descending powers) of the non-zero entries of C_r (sI - A_r)^-1 B_r,
    from its modal form (see :func:`coupling_transfer_functions`)."""
    from numpy.polynomial import polynomial as npoly

    out: dict = {}
    if A_r.shape[0] == 0:
        return out
    modal = modal_form(A_r, B_r, C_r)
    if modal is None:
        blocks = split_mimo(A_r, B_r, C_r)
        for key, (A, B, C) in blocks.items():
            out[key] = ss2tf(A, B, C)
        return out
    lam, left, right = modal
    d = C_r.shape[0]
    size = np.abs(left[:, :, None] * right[None, :, :]).sum(axis=1)          # (d, d): sum_p |r_p|
    for i in range(d):
        for k in range(B_r.shape[1]):
            r = left[i] * right[:, k]
            # entries at round-off of their diagonal partners (modes of other blocks mixing in)
            if not size[i, k] > 1e-9 * np.sqrt(size[i, i] * size[k, k]) or not np.any(np.abs(r) > 0):
                continue
            keep = np.abs(r) > rtol * np.abs(r).max()
            a, rr = lam[keep], r[keep]
            den = npoly.polyfromroots(a).real
            num = np.zeros(a.size, complex)
            for q in range(a.size):
                num += rr[q] * npoly.polyfromroots(np.delete(a, q))
            num = num.real
            K0 = abs(np.sum(rr / -a))
            if K0 <= 1e-9 * np.abs(rr / np.maximum(np.abs(a.real), 1e-300)).sum():
                num[0] = 0.0
            out[(i, k)] = (num[::-1], den[::-1])
    return out


def _stored_transfer_functions(ds: xr.Dataset, speed_index: int):
    """The fit's own per-coupling transfer functions (``radiation_model_numerator`` etc., both
    routes store them), descending powers; None when the dataset has none."""
    names = ("radiation_model_status", "radiation_model_order", "radiation_model_numerator",
             "radiation_model_denominator")
    if not all(n in ds for n in names) or "coupling_influenced_dof" not in ds.coords:
        return None
    labels = [str(d) for d in ds[INFLUENCED].values]
    at = {SPEED: speed_index}
    status, order = ds[names[0]].isel(at).values, ds[names[1]].isel(at).values
    num, den = ds[names[2]].isel(at).values, ds[names[3]].isel(at).values
    out = {}
    for c, (i, k) in enumerate(zip(ds["coupling_influenced_dof"].values, ds["coupling_radiating_dof"].values)):
        n = int(order[c])
        text = str(status[c])
        if n > 0 and (text == "fitted" or text.startswith("copied")):
            d = den[c, :n + 1][::-1]
            out[(labels.index(str(i)), labels.index(str(k)))] = (num[c, :n][::-1] / d[0], d / d[0])
    return out
