"""Pressure solvers, parametrised over the registry: every solver is tested by construction."""

from __future__ import annotations

import numpy as np
import pytest

from mps import PRESSURE_SOLVERS
from mps import kernels as K
from mps._neighbours import NeighbourList
from mps._pressure import PPESystem, ReusedSetup, make_solver, solve_pressure


def ppe_system(n=24, d0=0.01, seed=0, smooth=False, jitter=0.05, squeeze=1.0):
    """The PPE of a jittered n x n lattice (free surface all round); ``squeeze`` < 1 compresses it
    vertically, as a water column loading up."""
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    rng = np.random.default_rng(seed)
    pos = (np.column_stack([i.ravel(), j.ravel()]) + 0.5) * d0 + rng.normal(scale=jitter * d0, size=(n * n, 2))
    pos[:, 1] *= squeeze
    pos = np.ascontiguousarray(pos)
    nl = NeighbourList(cutoff=4.1 * d0, skin=0.5 * d0, n_rows=len(pos), n_moving=len(pos))
    nl.build(pos)
    nd = np.empty(len(pos))
    K.number_density(pos, nl.arrays, len(pos), 2.1 * d0, nd)
    n0, _, _ = K.lattice_constants(2.1)
    status = np.zeros(len(pos), np.int8)
    K.ppe_status(pos, nl.arrays, len(pos), len(pos), nd, 0.97 * n0, 2.1 * d0, 0, 4.1 * d0, status)
    src = np.full(len(pos), 0.01) if smooth else (nd - n0) / n0  # smooth: uniform compression
    upper, b = K.assemble_ppe(pos, nl.arrays, len(pos), status, src, 4.1 * d0, 1e5, 0.0)
    return PPESystem(upper, b), pos, d0


@pytest.mark.parametrize("name", sorted(PRESSURE_SOLVERS))
def test_solver_matches_direct_solution(name):
    system, pos, d0 = ppe_system()
    exact = np.zeros_like(system.b)
    solve_pressure("direct", system, exact, 1e-10, 10)
    x = np.zeros_like(system.b)
    res = solve_pressure(name, system, x, 1e-8, 5000, pos=pos, d0=d0)
    assert res.converged and res.residual <= 1e-7
    # rtol 1e-8 on a system with condition number ~1e3: the answer agrees to ~1e-5 relative.
    assert np.linalg.norm(x - exact) <= 1e-4 * np.linalg.norm(exact)


@pytest.mark.parametrize("name", sorted(set(PRESSURE_SOLVERS) - {"direct"}))
def test_warm_start_needs_fewer_iterations(name):
    system, pos, d0 = ppe_system()
    cold = np.zeros_like(system.b)
    r_cold = solve_pressure(name, system, cold, 1e-8, 5000, pos=pos, d0=d0)
    warm = cold * (1 + 1e-4)  # the last step's pressure: close to the answer
    r_warm = solve_pressure(name, system, warm, 1e-8, 5000, pos=pos, d0=d0)
    assert r_warm.iterations < r_cold.iterations


@pytest.mark.parametrize("name", sorted(set(PRESSURE_SOLVERS) - {"direct"}))
def test_unconverged_solve_is_reported(name):
    system, pos, d0 = ppe_system()
    x = np.zeros_like(system.b)
    res = solve_pressure(name, system, x, 1e-12, 1, pos=pos, d0=d0)
    assert not res.converged and res.residual > 1e-11


@pytest.mark.parametrize("name", ["pcg_two_level", "pcg_two_level_smoothed"])
def test_two_level_iterations_do_not_grow_with_size(name):
    # A smooth source (uniform compression) is Jacobi-CG's hard case: its iterations grow like
    # sqrt(N) (here n = sqrt N), while the coarse correction keeps the two-level count near constant.
    counts = {}
    for n in (24, 120):
        system, pos, d0 = ppe_system(n=n, smooth=True, jitter=0.005)  # few surface flags inside
        for solver in ("pcg_jacobi", name):
            x = np.zeros_like(system.b)
            r = solve_pressure(solver, system, x, 1e-8, 5000, pos=pos, d0=d0)
            assert r.converged
            counts[solver, n] = r.iterations
    # n x5: Jacobi at least triples (ideal: x5, measured 28 -> 121); two-level grows by less than
    # half (measured 20 -> 27 additive, 9 -> 11 smoothed) and needs under a third of Jacobi's.
    assert counts["pcg_jacobi", 120] >= 3 * counts["pcg_jacobi", 24], counts
    assert counts[name, 120] <= 1.5 * counts[name, 24], counts
    assert counts[name, 120] < counts["pcg_jacobi", 120] / 3, counts


@pytest.mark.parametrize("name", sorted(n for n, c in PRESSURE_SOLVERS.items() if issubclass(c, ReusedSetup)))
def test_reused_setup_is_renewed_once_the_iterations_grow(name):
    """A set-up reused while the matrix drifts: the lattice compressed by 2 % makes the stale
    set-up need more iterations than a fresh one (n = 40, rtol 1e-8; measured first stale solve
    against fresh: AMG 51 / 7, two-level 31 / 22, smoothed two-level 17 / 10), and the growth rule
    sets it up again within three solves instead of keeping it for ``max_age`` solves (the rule
    before, double plus four, kept both two-level ones)."""
    (s1, pos1), (s2, pos2) = ((ppe_system(n=40, squeeze=q)[:2]) for q in (1.0, 0.98))
    solver = make_solver(name)
    for _ in range(4):
        assert solve_pressure(solver, s1, np.zeros_like(s1.b), 1e-8, 5000, pos=pos1, d0=0.01).converged
    stale = [solve_pressure(solver, s2, np.zeros_like(s2.b), 1e-8, 5000, pos=pos2, d0=0.01).iterations
             for _ in range(5)]
    fresh = solve_pressure(make_solver(name), s2, np.zeros_like(s2.b), 1e-8, 5000, pos=pos2, d0=0.01).iterations
    assert stale[0] > (1 + solver.growth) * fresh + 1, (stale, fresh)  # the drift costs the stale set-up
    assert solver.setups == 2, (stale, fresh)
    assert stale[3:] == [fresh, fresh], (stale, fresh)  # renewed by the third solve: a fresh set-up's count


@pytest.mark.parametrize("blocks", [1, 2, 3])
def test_symmetric_matvec_matches_the_full_product(blocks):
    """The PPE matrix is symmetric, so its upper triangle and diagonal carry it whole: the product
    from them agrees with the full CSR one to round-off (a different order of the same sums), with
    the rows split among any number of blocks (threads)."""
    import scipy.sparse as sp

    system, _, _ = ppe_system(n=30, jitter=0.2)
    indptr, indices, data = system.csr
    p = np.random.default_rng(1).normal(size=system.n)
    full = sp.csr_matrix((data, indices.astype(np.int64), indptr), shape=(system.n, system.n)) @ p
    pap = p @ full
    u_ptr, u_idx, u_val, diag = system.upper
    assert len(u_val) < 0.6 * len(data)  # half the off-diagonals plus nothing of the diagonal
    sym = np.empty_like(system.b)
    pap_sym = K.symmetric_matvec_dot(u_ptr, u_idx, u_val, diag, p, sym, np.full((blocks, system.n), np.nan))
    assert np.allclose(sym, full, rtol=0, atol=1e-12 * np.abs(full).max())
    assert pap_sym == pytest.approx(pap, rel=1e-12)


def test_the_full_csr_and_the_upper_triangle_are_one_matrix():
    """``K.csr_from_upper`` and ``K.csr_upper`` invert each other: the full matrix made from the
    assembly's upper triangle is symmetric, holds its diagonal first in every row, and gives the
    upper triangle back exactly; a system made from it solves to the same pressure."""
    import scipy.sparse as sp

    system, pos, d0 = ppe_system()
    indptr, indices, data = system.csr
    a = sp.csr_matrix((data, indices.astype(np.int64), indptr), shape=(system.n, system.n))
    assert abs(a - a.T).max() == 0.0
    assert np.array_equal(indices[indptr[:-1]], np.arange(system.n))  # the diagonal first
    u_ptr, u_idx, u_val, diag = K.csr_upper(indptr, indices, data)
    assert np.array_equal(u_ptr, system.upper[0]) and np.array_equal(u_idx, system.upper[1])
    assert np.array_equal(u_val, system.upper[2]) and np.array_equal(diag, system.upper[3])
    answers = []
    for s in (system, PPESystem.from_csr(indptr, indices, data, system.b)):
        x = np.zeros_like(system.b)
        assert solve_pressure("pcg_two_level", s, x, 1e-8, 5000, pos=pos, d0=d0).converged
        answers.append(x)
    assert np.array_equal(answers[0], answers[1])  # the same numbers in the same order
