"""The block recursion of the exact integrator against the plain step-by-step loop it replaces.

x_{k+1} = Phi x_k + B0 u_k + B1 u_{k+1} + c, with Phi made of two uncoupled subsystems (as the
symmetric and antisymmetric DOF sets of a port/starboard-symmetric hull give), in its three modes:
all states at every step, only the outputs O x at every step, and the states every p steps.
"""

from __future__ import annotations

import numpy as np
import pytest

from hydro2vessel.simulation.integrate import LinearRecursion


@pytest.fixture(scope="module")
def system():
    rng = np.random.default_rng(7)
    n, r = 9, 3
    Phi = np.zeros((n, n))
    for idx in (np.array([0, 2, 3, 7]), np.array([1, 4, 5, 6, 8])):
        block = rng.normal(size=(idx.size, idx.size))
        Phi[np.ix_(idx, idx)] = 0.97 * block / np.abs(np.linalg.eigvals(block)).max()  # stable
    B0, B1 = rng.normal(size=(n, r)), rng.normal(size=(n, r))
    c, x0 = rng.normal(size=n), rng.normal(size=n)
    U = rng.normal(size=(8 * 16 + 1, r))
    plain = np.empty((U.shape[0], n))
    plain[0] = x0
    for k in range(U.shape[0] - 1):
        plain[k + 1] = Phi @ plain[k] + B0 @ U[k] + B1 @ U[k + 1] + c
    return Phi, B0, B1, c, x0, U, plain


def test_the_three_modes_equal_the_plain_loop(system):
    Phi, B0, B1, c, x0, U, plain = system
    p = 16
    scale = np.abs(plain).max()
    states, end = LinearRecursion(Phi, B0, B1, c, p=p).run(x0, U)
    assert np.abs(states - plain[:-1]).max() < 1e-12 * scale
    assert np.abs(end - plain[-1]).max() < 1e-12 * scale
    O = np.random.default_rng(1).normal(size=(4, Phi.shape[0]))
    recursion = LinearRecursion(Phi, B0, B1, c, p=p, outputs=O)
    outputs, end = recursion.run(x0, U)
    assert outputs.shape == (U.shape[0] - 1, 4)
    assert np.abs(outputs - plain[:-1] @ O.T).max() < 1e-12 * np.abs(plain @ O.T).max()
    assert np.abs(end - plain[-1]).max() < 1e-12 * scale
    sparse, end = LinearRecursion(Phi, B0, B1, c, p=p, fill=False).run(x0, U)
    assert np.abs(sparse - plain[:-1:p]).max() < 1e-12 * scale
    # a second block continues from the state the first one left
    first, x_mid = recursion.run(x0, U[:8 * 8 + 1])
    second, _ = recursion.run(x_mid, U[8 * 8:])
    assert np.abs(np.concatenate([first, second]) - outputs).max() < 1e-12 * np.abs(outputs).max()


def test_a_block_that_is_not_a_whole_number_of_super_steps_is_refused(system):
    Phi, B0, B1, c, x0, U, _ = system
    with pytest.raises(ValueError, match="multiple of 16"):
        LinearRecursion(Phi, B0, B1, c, p=16).run(x0, U[:20])
