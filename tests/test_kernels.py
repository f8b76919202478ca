"""Operator tests on the square lattice (interior particles see a full support)."""

from __future__ import annotations

import numpy as np
import pytest

from mps import _kernels as K
from mps._neighbours import NeighbourList


def lattice(n=21, d0=0.01):
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    return np.ascontiguousarray(np.column_stack([i.ravel(), j.ravel()]) * d0 + 0.5 * d0).astype(float)


def test_lattice_constants_known_values():
    # Hand sums over the lattice rings r = 1, sqrt2, 2 (re = 2.1): 4(1.1) + 4(2.1/sqrt2 - 1) + 4(0.05).
    n0, lam, count = K.lattice_constants(2.1)
    assert n0 == pytest.approx(4 * 1.1 + 4 * (2.1 / np.sqrt(2) - 1) + 4 * 0.05, rel=1e-12)
    assert count == 12
    n0l, laml, _ = K.lattice_constants(4.1)
    assert n0l > n0 and 1.0 < laml < 4.1**2


def _setup(d0=0.01, re=2.1, n=21):
    pos = lattice(n, d0)
    nl = NeighbourList(cutoff=4.1 * d0, skin=0.5 * d0, n_rows=len(pos), n_moving=len(pos))
    nl.build(pos)
    interior = np.all((pos > 5 * d0) & (pos < (n - 5) * d0), axis=1)
    return pos, nl, interior


def test_number_density_interior_equals_n0():
    d0 = 0.01
    pos, nl, interior = _setup(d0)
    n = np.empty(len(pos))
    K.number_density(pos, *nl.arrays, len(pos), 2.1 * d0, n)
    n0, _, _ = K.lattice_constants(2.1)
    # Exact lattice sums: only round-off differs.
    assert np.allclose(n[interior], n0, rtol=1e-12)


def test_gradient_of_linear_field_is_exact_inside():
    d0 = 0.01
    pos, nl, interior = _setup(d0)
    phi = 3.0 * pos[:, 0] - 2.0 * pos[:, 1] + 1.0
    n0, _, _ = K.lattice_constants(2.1)
    g = np.empty((len(pos), 2))
    K.scalar_gradient(pos, *nl.arrays, len(pos), len(pos), phi, 2.1 * d0, 2 / n0, g)
    # The MPS gradient is exact for linear fields on an isotropic full support (round-off only).
    assert np.allclose(g[interior], [3.0, -2.0], rtol=1e-10)


@pytest.mark.parametrize("min_form", [True, False])
def test_pressure_gradient_with_correction_exact_at_truncated_support(min_form):
    # GC makes the gradient exact for a linear field even where the support is cut (the top rows).
    d0 = 0.01
    pos, nl, _ = _setup(d0)
    p = 1000.0 * (1.0 - pos[:, 1]) + 5.0 * pos[:, 0]  # increasing p everywhere has p_hat = p_i only if
    n0, _, _ = K.lattice_constants(2.1)
    g = np.empty((len(pos), 2))
    K.pressure_gradient(pos, *nl.arrays, len(pos), len(pos), p, 2.1 * d0, n0, False, True, g)
    top_row = np.isclose(pos[:, 1], pos[:, 1].max()) & (pos[:, 0] > 5 * d0) & (pos[:, 0] < 15 * d0)
    assert np.allclose(g[top_row], [5.0, -1000.0], rtol=1e-9)
    # Without GC the truncated support underestimates the vertical gradient (the known defect).
    K.pressure_gradient(pos, *nl.arrays, len(pos), len(pos), p, 2.1 * d0, n0, min_form, False, g)
    assert np.all(np.abs(g[top_row, 1]) < 1000.0)


def test_shell_gradient_is_exact_inside_and_repels_a_close_neighbour():
    """'corrected_shell': exact for a linear field on a full support (the shell's repulsion sums to
    zero there), and a neighbour that comes closer than d0 pushes the particle away."""
    d0 = 0.01
    pos, nl, interior = _setup(d0)
    p = 1000.0 * (1.0 - pos[:, 1]) + 5.0 * pos[:, 0]
    n0, n0s = K.lattice_constants(2.1)[0], K.lattice_constants(1.5)[0]
    g = np.empty((len(pos), 2))
    K.pressure_gradient_shell(pos, *nl.arrays, len(pos), len(pos), p, 2.1 * d0, n0, 1.5 * d0, n0s, g)
    assert np.allclose(g[interior], [5.0, -1000.0], rtol=1e-9)
    # Move the right-hand neighbour of a centre particle to 0.7 d0: the repulsion (p_i - p_hat_i, the
    # 10 Pa step to the row above) points the gradient at it, so -grad p / rho pushes the particle away.
    i = int(np.argmin(np.hypot(*(pos - 10.5 * d0).T)))
    j = int(np.argmin(np.hypot(*(pos - pos[i] - [d0, 0.0]).T)))
    moved = pos.copy()
    moved[j, 0] -= 0.3 * d0
    p = 1000.0 * (1.0 - moved[:, 1])
    K.pressure_gradient_shell(moved, *nl.arrays, len(pos), len(pos), p, 2.1 * d0, n0, 1.5 * d0, n0s, g)
    w = lambda r: 1.5 / r - 1.0  # noqa: E731 (shell weight, r in d0)
    expected = 2.0 * 10.0 * (w(0.7) / 0.7 - w(1.0)) / (n0s * d0)
    assert g[i, 0] == pytest.approx(expected, rel=1e-9)
    assert g[i, 1] == pytest.approx(-1000.0, rel=1e-9)  # GC keeps the linear part exact


def test_laplacian_of_quadratic_is_exact_inside():
    d0 = 0.01
    pos, nl, interior = _setup(d0)
    phi = pos[:, 0] ** 2 + 3.0 * pos[:, 1] ** 2 + pos[:, 0] * pos[:, 1]
    n0, lam, _ = K.lattice_constants(4.1)
    out = np.empty(len(pos))
    K.scalar_laplacian(pos, *nl.arrays, len(pos), len(pos), phi, 4.1 * d0, 2 * 2 / (n0 * lam * d0 * d0), out)
    # lap = 2 + 6 = 8; the lambda of seed eq. (7) makes the model exact for quadratics on a lattice.
    assert np.allclose(out[interior], 8.0, rtol=1e-9)


def test_ppe_matrix_is_symmetric_positive_definite():
    d0 = 0.01
    pos, nl, _ = _setup(d0, n=12)
    n = np.empty(len(pos))
    K.number_density(pos, *nl.arrays, len(pos), 2.1 * d0, n)
    n0, _, count0 = K.lattice_constants(2.1)
    status = np.zeros(len(pos), np.int8)
    K.ppe_status(pos, *nl.arrays, len(pos), len(pos), n, 0.97 * n0, 2.1 * d0, 0, 4.1 * d0, status)
    assert (status == K.DIRICHLET).sum() > 0  # the lattice's edges are free surface
    src = np.random.default_rng(0).normal(size=len(pos))
    indptr, indices, data, b = K.assemble_ppe(pos, *nl.arrays, len(pos), status, src, 4.1 * d0, 1.0, 0.0)
    import scipy.sparse as sp

    a = sp.csr_matrix((data, indices, indptr)).toarray()
    assert np.allclose(a, a.T)
    assert np.linalg.eigvalsh(a).min() > 0
    # Particles off the system (free surface) have identity rows and a zero right-hand side.
    off = status != K.UNKNOWN
    assert np.allclose(a[off][:, off], np.eye(off.sum())) and np.all(b[off] == 0)
    assert np.all(a[off][:, ~off] == 0)
