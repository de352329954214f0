"""The fit's numerical shortcuts against the straightforward computation they replace (issue 12
item 6): the response solves by low-rank updates, the transfer functions computed once.

References: ``np.linalg.solve`` of the equation of motion written out here, and the pole-residue
sum evaluated directly.
"""

from __future__ import annotations

import numpy as np

from hydro2vessel.fitting import response, storage


def _problem(n=40, hz=3, d=6, inactive=()):
    """A ResponseProblem at speed (one impedance per frequency and heading) with a random,
    well-posed impedance; ``inactive`` DOFs have a zero row and column."""
    rng = np.random.default_rng(7)
    omega = np.linspace(0.2, 2.0, n)
    omega_e = omega[:, None] * np.linspace(0.8, 1.2, hz)[None, :]
    M = np.eye(d) * 10.0 + 0.1 * rng.standard_normal((d, d))
    C = np.eye(d) * 5.0
    Z_rest = (C - omega_e[..., None, None] ** 2 * M + 0j).astype(complex)
    H = rng.standard_normal((n, hz, d, d)) + 1j * rng.standard_normal((n, hz, d, d)) + 3.0 * np.eye(d)
    F = rng.standard_normal((n, hz, d)) + 1j * rng.standard_normal((n, hz, d))
    active = np.ones(d, bool)
    for i in inactive:
        Z_rest[:, :, i, :] = Z_rest[:, :, :, i] = 0.0
        H[:, :, i, :] = H[:, :, :, i] = 0.0
        F[:, :, i] = 0.0
        active[i] = False
    prob = response.ResponseProblem(0.0, omega, np.arange(hz) * 0.5, "excitation_force", omega_e, Z_rest, H, F,
                                    np.ones((n, hz), bool), active, [f"D{i}" for i in range(d)], (0.2, 2.0),
                                    np.zeros(d), np.full(d, np.nan))
    return prob, rng


def _direct(prob, H):
    Z = prob.impedance(H)
    act = prob.active
    xi = np.zeros(prob.force.shape, complex)
    xi[:, :, act] = np.linalg.solve(Z[:, :, act][:, :, :, act], prob.force[:, :, act][..., None])[..., 0]
    return xi


def test_response_solves_by_low_rank_update_equal_the_direct_solve():
    """Impedances that differ from the data in one coupling, in a DOF group, everywhere, with an
    inactive DOF: the update path gives the direct solution to round-off; an unchanged impedance
    gives the data's response; the full solve is used when most DOFs change."""
    for inactive in ((), (3,)):
        prob, rng = _problem(inactive=inactive)
        np.testing.assert_allclose(prob.xi_data, _direct(prob, prob.H_data), rtol=1e-12, atol=1e-14)
        for dofs in ((1,), (0, 2), (1, 2, 4), tuple(range(6))):
            H = prob.H_data.copy()
            for j in dofs:
                for k in dofs:
                    H[:, :, j, k] += 0.5 * (rng.standard_normal(H.shape[:2]) + 1j * rng.standard_normal(H.shape[:2]))
            last = prob._bases[-1]
            xi = prob.solve(H)
            ref = _direct(prob, H)
            # the update path (no new full solution kept) where at most half the DOFs change
            assert (prob._bases[-1] is last) == (2 * len(dofs) <= prob.active.sum()), (inactive, dofs)
            assert np.abs(xi - ref).max() <= 1e-11 * np.abs(ref).max(), (inactive, dofs)
            # a second impedance of the same group, now relative to the kept solution
            H2 = H.copy()
            H2[:, :, dofs[0], dofs[0]] *= 1.3
            ref2 = _direct(prob, H2)
            assert np.abs(prob.solve(H2) - ref2).max() <= 1e-11 * np.abs(ref2).max(), (inactive, dofs)
        np.testing.assert_array_equal(prob.solve(prob.H_data.copy()), prob.xi_data)
        # negative control: the direct solution of a different impedance is not the data's
        assert np.abs(_direct(prob, H) - prob.xi_data).max() > 1e-3 * np.abs(prob.xi_data).max()


def test_coupling_transfer_function_is_the_pole_residue_sum_and_is_not_shared():
    """num/den of a real pole and a complex pair equal sum_p r_p / (s - a_p) at test points; the
    result handed out is a copy (changing it does not change the next call's)."""
    from hydro2vessel.fitting import vectorfit

    poles = vectorfit.sort_poles(np.array([-0.3, -0.05 + 1.2j, -0.05 - 1.2j, -0.4 + 2.0j, -0.4 - 2.0j]))
    x = np.array([0.7, 1.5, -0.4, 0.9, 0.2])
    num, den, a = storage.coupling_transfer_function(poles, x, False)
    s = 1j * np.array([0.1, 0.9, 1.2, 3.0])
    r = vectorfit.residues(poles, x)
    direct = (r[None, :] / (s[:, None] - poles[None, :])).sum(axis=1)
    np.testing.assert_allclose(np.polyval(num[::-1], s) / np.polyval(den[::-1], s), direct, rtol=1e-12)
    num[:] = 0.0
    again, _, _ = storage.coupling_transfer_function(poles, x, False)
    assert np.any(again != 0.0)
