"""MIMO passivity: the Hermitian part of the assembled K^(i omega) positive semidefinite at every
frequency, enforced by a joint numerator refit (an extension of ``fluid-memory.md`` §4.7).

Why: at low frequency the radiation damping matrix of a ship is nearly singular (surge and pitch,
sway, roll and yaw radiate through almost the same far-field pattern; on the MSS tanker the
unit-scaled smallest eigenvalue of B(omega) is ~1e-9 below 0.2 rad/s). Couplings fitted one by
one carry independent errors of a fraction of a percent, which is enough to make the assembled
model non-passive there, and a non-passive memory model can feed energy into a simulation.

How: with every denominator fixed (stability is kept), Re{v^H K^(i omega) v} is linear in the
numerator coefficients of all couplings of a block, so "v^H H(omega) v >= 0" is a linear
constraint. A cutting-plane loop solves min sum_c J_c(p_c) (each coupling's own least-squares
cost) subject to such cuts, taken at the frequencies where the current model's smallest
eigenvalue (unit-scaled: each DOF by 1/sqrt(max B_ii)) is below -1e-8, with the eigenvector
there, until it is above that everywhere on the grid (from omega_lo/100 to 100 omega_hi). The
accepted violation is 1e-6 in these units, the tolerance of the diagonal test of §4.7: at the
ends of the grid H -> 0, so what remains beyond it is smaller still. Each step is a convex QP solved exactly
(:func:`passivity.constrained_least_squares`). The problem is always feasible (zero off-diagonal
numerators with passive diagonals), and the data, being passive, admit a close passive model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial as npoly

from . import passivity
from .rational import RationalModel

ROUNDS = 30
CUTS_PER_ROUND = 40
TOLERANCE = 1e-6        # accepted: unit-scaled smallest eigenvalue >= -TOLERANCE (as v <= 1e-6 of §4.7)
TARGET = 1e-8           # cuts are added where it is below -TARGET (a margin for the dips between
                        # grid points)


@dataclass
class Entry:
    """One identified coupling of a block: the matrix positions it fills, its model and data."""

    positions: list          # [(a, b), ...] in block-local indices; (i, k) and (k, i) at rest
    model: RationalModel
    norm: object             # fdi.Normalised, the data it was fitted to
    diagonal: bool


def _rows(model: RationalModel, omega: np.ndarray) -> np.ndarray:
    """Complex K^(i omega) per unit numerator coefficient: (n_omega, n - 1)."""
    n = model.order
    st = 1j * omega / model.omega_n
    return model.kappa * st[:, None] ** np.arange(1, n) / npoly.polyval(st, model.q)[:, None]


def hermitian_part(entries, d, omega, params=None, rows=None) -> np.ndarray:
    """H(omega) = (K + K^H)/2 of the block, (n_omega, d, d). ``rows``: precomputed
    :func:`_rows` per entry on ``omega``."""
    K = np.zeros((omega.size, d, d), complex)
    rows = rows or [_rows(e.model, omega) for e in entries]
    for e, p, R in zip(entries, params or [e.model.p for e in entries], rows):
        val = R @ p
        for a, b in e.positions:
            K[:, a, b] = val
    return 0.5 * (K + np.conj(np.swapaxes(K, 1, 2)))


def _cut(entries, offsets, nvar, v, rows_at) -> np.ndarray:
    """Linear row r with r . x = Re(v^H K(omega) v); ``rows_at`` the entries' rows at omega."""
    row = np.zeros(nvar)
    for e, off, base in zip(entries, offsets, rows_at):
        coef = sum(np.conj(v[a]) * v[b] for a, b in e.positions)
        row[off:off + base.size] = np.real(coef * base)
    return row


def repair(entries, d: int, grid: np.ndarray, scale: np.ndarray) -> dict:
    """Refit the numerators of a block so that H(omega) is PSD on ``grid``.

    ``scale`` (d,) makes eigenvalues unit-consistent (1/sqrt(max B_ii)). Returns
    {"params": [p per entry] or None, "rounds", "min_eigenvalue_before", "min_eigenvalue_after"}.
    """
    lo, hi = float(np.min(grid)), float(np.max(grid))
    probes = np.concatenate([passivity.resonance_probes(e.model.poles()) for e in entries])
    grid = np.union1d(grid, probes[(probes >= lo) & (probes <= hi)])
    sizes = [e.model.p.size for e in entries]
    offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(int)
    nvar = int(sum(sizes))
    params = [e.model.p.copy() for e in entries]

    rows = [_rows(e.model, grid) for e in entries]    # fixed denominators: computed once

    def min_eig(params):
        H = hermitian_part(entries, d, grid, params, rows) * scale[None, :, None] * scale[None, None, :]
        lam, vec = np.linalg.eigh(H)
        return lam[:, 0], vec[:, :, 0]

    lam, vec = min_eig(params)
    before = float(lam.min())
    # the least-squares blocks of every entry (block-diagonal M)
    rows_M, rows_g = [], []
    for e, off, size in zip(entries, offsets, sizes):
        nm = e.norm
        Qv = npoly.polyval(nm.st, e.model.q)
        sw = np.sqrt(nm.u)[:, None]
        V = nm.st[:, None] ** np.arange(size) / Qv[:, None] * sw
        block = np.zeros((2 * V.shape[0], nvar))
        block[:, off:off + size] = np.vstack([V.real, V.imag])
        rows_M.append(block)
        g = nm.G * sw[:, 0]
        rows_g.append(np.concatenate([g.real, g.imag]))
    M, g = np.vstack(rows_M), np.concatenate(rows_g)
    structural = []
    for e, off, size in zip(entries, offsets, sizes):
        if e.diagonal:
            r = np.zeros(nvar)
            r[off + size - 1] = 1.0          # K(0+) > 0 on the diagonal
            structural.append(r)
    cuts = []
    rounds = 0
    ok = lam.min() >= -TARGET
    while not ok and rounds < ROUNDS:
        rounds += 1
        bad = np.flatnonzero(lam < -TARGET)
        if bad.size:
            # local minima first, then the worst points
            order = bad[np.argsort(lam[bad])]
            picked: list = []
            for j in order:
                if all(abs(j - q) > 2 for q in picked):
                    picked.append(j)
                if len(picked) >= CUTS_PER_ROUND:
                    break
            for j in picked:
                cuts.append(_cut(entries, offsets, nvar, scale * vec[j], [R[j] for R in rows]))
        E = np.vstack(cuts + structural)
        try:
            x = passivity.constrained_least_squares(M, g, E)
        except (ValueError, np.linalg.LinAlgError):
            return {"params": None, "rounds": rounds, "min_eigenvalue_before": before,
                    "min_eigenvalue_after": before}
        params = [x[off:off + size] for off, size in zip(offsets, sizes)]
        lam, vec = min_eig(params)
        ok = lam.min() >= -TARGET
    return {"params": params if rounds else None, "rounds": rounds, "min_eigenvalue_before": before,
            "min_eigenvalue_after": float(lam.min()), "converged": bool(lam.min() >= -TOLERANCE)}


def blocks(pairs, d: int) -> list[list[int]]:
    """Connected groups of DOFs linked by identified off-diagonal couplings."""
    parent = list(range(d))

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for i, k in pairs:
        parent[find(i)] = find(k)
    groups: dict = {}
    for a in range(d):
        groups.setdefault(find(a), []).append(a)
    return [sorted(g) for g in groups.values()]
