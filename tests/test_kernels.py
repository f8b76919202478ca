"""Operator tests on the square lattice (interior particles see a full support)."""

from __future__ import annotations

import numpy as np
import pytest

from mps import kernels as K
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
    K.number_density(pos, nl.arrays, len(pos), 2.1 * d0, n)
    n0, _, _ = K.lattice_constants(2.1)
    # Exact lattice sums: only round-off differs.
    assert np.allclose(n[interior], n0, rtol=1e-12)


def test_gradient_of_linear_field_is_exact_inside():
    d0 = 0.01
    pos, nl, interior = _setup(d0)
    phi = 3.0 * pos[:, 0] - 2.0 * pos[:, 1] + 1.0
    n0, _, _ = K.lattice_constants(2.1)
    g = np.empty((len(pos), 2))
    K.scalar_gradient(pos, nl.arrays, len(pos), len(pos), phi, 2.1 * d0, 2 / n0, g)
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
    K.pressure_gradient(pos, nl.arrays, len(pos), len(pos), p, 2.1 * d0, n0, False, True, g)
    top_row = np.isclose(pos[:, 1], pos[:, 1].max()) & (pos[:, 0] > 5 * d0) & (pos[:, 0] < 15 * d0)
    assert np.allclose(g[top_row], [5.0, -1000.0], rtol=1e-9)
    # Without GC the truncated support underestimates the vertical gradient (the known defect).
    K.pressure_gradient(pos, nl.arrays, len(pos), len(pos), p, 2.1 * d0, n0, min_form, False, g)
    assert np.all(np.abs(g[top_row, 1]) < 1000.0)


def test_shell_gradient_is_exact_inside_and_repels_a_close_neighbour():
    """'corrected_shell': exact for a linear field on a full support (the shell's repulsion sums to
    zero there), and a neighbour that comes closer than d0 pushes the particle away."""
    d0 = 0.01
    pos, nl, interior = _setup(d0)
    p = 1000.0 * (1.0 - pos[:, 1]) + 5.0 * pos[:, 0]
    n0, n0s = K.lattice_constants(2.1)[0], K.lattice_constants(1.5)[0]
    g = np.empty((len(pos), 2))
    K.pressure_gradient_shell(pos, nl.arrays, len(pos), len(pos), p, 2.1 * d0, n0, 1.5 * d0, n0s, g)
    assert np.allclose(g[interior], [5.0, -1000.0], rtol=1e-9)
    # Move the right-hand neighbour of a centre particle to 0.7 d0: the repulsion (p_i - p_hat_i, the
    # 10 Pa step to the row above) points the gradient at it, so -grad p / rho pushes the particle away.
    i = int(np.argmin(np.hypot(*(pos - 10.5 * d0).T)))
    j = int(np.argmin(np.hypot(*(pos - pos[i] - [d0, 0.0]).T)))
    moved = pos.copy()
    moved[j, 0] -= 0.3 * d0
    p = 1000.0 * (1.0 - moved[:, 1])
    K.pressure_gradient_shell(moved, nl.arrays, len(pos), len(pos), p, 2.1 * d0, n0, 1.5 * d0, n0s, g)
    w = lambda r: 1.5 / r - 1.0  # noqa: E731 (shell weight, r in d0)
    expected = 2.0 * 10.0 * (w(0.7) / 0.7 - w(1.0)) / (n0s * d0)
    assert g[i, 0] == pytest.approx(expected, rel=1e-9)
    assert g[i, 1] == pytest.approx(-1000.0, rel=1e-9)  # GC keeps the linear part exact


def _shell_pre_stress(pos, p, i, n_solve, r_s):
    """tau_i of the docstring: p_i - p_hat_i, or the shell-interpolated pressure at zero pressure."""
    d = pos[:n_solve] - pos[i]
    r = np.hypot(d[:, 0], d[:, 1])
    r[i] = np.inf
    shell = r < r_s
    w_s = r_s / r[shell] - 1.0
    bias = p[i] - min(p[i], p[:n_solve][shell].min(initial=np.inf))
    if p[i] == 0.0 and w_s.sum() > 0.0:
        bias = (w_s * p[:n_solve][shell]).sum() / w_s.sum()
    return max(bias, 0.0)


def _shell_gradient_by_the_formula(pos, p, n_fluid, n_solve, re, n0, r_s, n0_s):
    """The 'corrected_shell' equation of ``K.pressure_gradient_shell``'s docstring, pair by pair in
    plain Python over every other particle (no neighbour list; dummies, j >= n_solve, left out):
    the pair pre-stress (tau_i + tau_j)/2 between fluid particles, tau_i against a wall."""
    tau = np.array([_shell_pre_stress(pos, p, i, n_solve, r_s) for i in range(n_fluid)])
    out = np.zeros((n_fluid, 2))
    for i in range(n_fluid):
        d = pos[:n_solve] - pos[i]
        r = np.hypot(d[:, 0], d[:, 1])
        r[i] = np.inf
        inside = r < re
        w = re / r[inside] - 1.0
        m = (w[:, None, None] * d[inside, :, None] * d[inside, None, :] / r[inside, None, None] ** 2).sum(0) / n0
        grad = ((p[:n_solve][inside] - p[i]) * w / r[inside] ** 2)[:, None] * d[inside]
        c = np.linalg.inv(m) if np.linalg.det(m) > 0.1 / 4.0 else 2.0 * np.eye(2)
        rep = np.zeros(2)
        for j in np.flatnonzero(r < r_s):
            t = 0.5 * (tau[i] + tau[j]) if j < n_fluid else tau[i]
            rep += t * (r_s / r[j] - 1.0) / r[j] ** 2 * d[j]
        out[i] = c @ grad.sum(0) / n0 + 2.0 * rep / n0_s
    return out


def test_shell_gradient_matches_its_formula_on_a_disordered_cloud_with_a_free_surface():
    """The kernel (two branch-free passes, order-key minimum) against the equation written out pair
    by pair, on a jittered lattice with a zero-pressure top row (the free-surface pre-stress), a
    clipped particle inside, wall rows (the own pre-stress) and a dummy row under the floor whose
    pressure must never be read."""
    d0 = 0.01
    rng = np.random.default_rng(7)
    pos = lattice(12, d0) + rng.uniform(-0.2, 0.2, (144, 2)) * d0
    order = np.argsort(pos[:, 1] < 1.2 * d0, kind="stable")  # the bottom row last: the dummies
    pos = np.ascontiguousarray(pos[order])
    n_solve = int((pos[:, 1] >= 1.2 * d0).sum())
    p = 1000.0 * 9.81 * (pos[:, 1].max() - pos[:, 1]) + rng.uniform(0.0, 5.0, len(pos))
    p[pos[:, 1] > pos[:, 1].max() - 0.5 * d0] = 0.0  # the free-surface row
    p[40] = 0.0  # a clipped negative pressure inside
    p[n_solve:] = np.nan  # a dummy's pressure is never read
    nl = NeighbourList(cutoff=3.1 * d0, skin=0.3 * d0, n_rows=len(pos), n_moving=len(pos))
    nl.build(pos)
    n0, n0s = K.lattice_constants(3.1)[0], K.lattice_constants(1.5)[0]
    n_fluid = n_solve - 20
    g = np.empty((n_fluid, 2))
    K.pressure_gradient_shell(pos, nl.arrays, n_fluid, n_solve, p, 3.1 * d0, n0, 1.5 * d0, n0s, g)
    expected = _shell_gradient_by_the_formula(pos, p, n_fluid, n_solve, 3.1 * d0, n0, 1.5 * d0, n0s)
    # Round-off only: sums of ~30 terms of size rho g re in a different order.
    assert np.allclose(g, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())
    assert (p[:n_fluid] == 0.0).sum() >= 5  # the zero-pressure branch was exercised (11 here)


def test_shell_repulsion_between_fluid_particles_conserves_momentum():
    """The shell term's pair forces between fluid particles are equal and opposite (the pair
    pre-stress), so with no walls and no GC term (a uniform pressure makes it vanish) the total
    force is zero: the repulsion moves particles apart without pushing the water as a whole."""
    d0 = 0.01
    rng = np.random.default_rng(3)
    pos = np.ascontiguousarray(lattice(10, d0) + rng.uniform(-0.25, 0.25, (100, 2)) * d0)
    # A uniform pressure plus a smooth one: pre-stresses differ from particle to particle.
    p = 500.0 + 2000.0 * np.sin(pos[:, 0] / (3 * d0)) ** 2 + rng.uniform(0.0, 50.0, len(pos))
    nl = NeighbourList(cutoff=3.1 * d0, skin=0.3 * d0, n_rows=len(pos), n_moving=len(pos))
    nl.build(pos)
    n0, n0s = K.lattice_constants(3.1)[0], K.lattice_constants(1.5)[0]
    full, gc = np.empty((100, 2)), np.empty((100, 2))
    K.pressure_gradient_shell(pos, nl.arrays, 100, 100, p, 3.1 * d0, n0, 1.5 * d0, n0s, full)
    K.pressure_gradient_shell(pos, nl.arrays, 100, 100, p, 3.1 * d0, n0, 1e-12, n0s, gc)  # no shell
    shell = full - gc
    # Round-off: 100 particles' forces of size tau / d0 summed; each is far from zero.
    assert np.abs(shell).max() > 1e3
    assert np.allclose(shell.sum(axis=0), 0.0, atol=1e-9 * np.abs(shell).sum())


def test_laplacian_of_quadratic_is_exact_inside():
    d0 = 0.01
    pos, nl, interior = _setup(d0)
    phi = pos[:, 0] ** 2 + 3.0 * pos[:, 1] ** 2 + pos[:, 0] * pos[:, 1]
    n0, lam, _ = K.lattice_constants(4.1)
    out = np.empty(len(pos))
    K.scalar_laplacian(pos, nl.arrays, len(pos), len(pos), phi, 4.1 * d0, 2 * 2 / (n0 * lam * d0 * d0), out)
    # lap = 2 + 6 = 8; the lambda of seed eq. (7) makes the model exact for quadratics on a lattice.
    assert np.allclose(out[interior], 8.0, rtol=1e-9)


def test_ppe_matrix_is_symmetric_positive_definite():
    d0 = 0.01
    pos, nl, _ = _setup(d0, n=12)
    n = np.empty(len(pos))
    K.number_density(pos, nl.arrays, len(pos), 2.1 * d0, n)
    n0, _, count0 = K.lattice_constants(2.1)
    status = np.zeros(len(pos), np.int8)
    K.ppe_status(pos, nl.arrays, len(pos), len(pos), n, 0.97 * n0, 2.1 * d0, 0, 4.1 * d0, status)
    assert (status == K.DIRICHLET).sum() > 0  # the lattice's edges are free surface
    src = np.random.default_rng(0).normal(size=len(pos))
    upper, b = K.assemble_ppe(pos, nl.arrays, len(pos), status, src, 4.1 * d0, 1.0, 0.0)
    import scipy.sparse as sp

    indptr, indices, data = K.csr_from_upper(*upper)
    a = sp.csr_matrix((data, indices, indptr)).toarray()  # symmetric by construction: one triangle stored
    assert np.linalg.eigvalsh(a).min() > 0
    # Particles off the system (free surface) have identity rows and a zero right-hand side.
    off = status != K.UNKNOWN
    assert np.allclose(a[off][:, off], np.eye(off.sum())) and np.all(b[off] == 0)
    assert np.all(a[off][:, ~off] == 0)


# ---------------------------------------------------------------------------------------------
# The pair sweeps on a disordered cloud against a brute-force reference over every pair.  The
# kernels run branch-free over a Verlet list with a skin (``K.weight_r2``): the skin pairs, the
# dummies and the inactive walls must contribute exactly nothing, which a lattice alone does not
# show (its pairs sit at a few fixed distances).


def _cloud(seed, n_fluid=60, n_wall=15, n_dummy=10, d0=0.01):
    """Fluid jittered off a lattice, then walls, then dummies (the solver's particle order)."""
    rng = np.random.default_rng(seed)
    n = n_fluid + n_wall + n_dummy
    side = int(np.ceil(np.sqrt(n)))
    i, j = np.divmod(np.arange(n), side)
    pos = np.column_stack([i, j]) * d0 + rng.uniform(-0.35, 0.35, size=(n, 2)) * d0
    vel = rng.normal(size=(n, 2))
    vel[n_fluid:] = 0.0  # walls and dummies are at rest
    return np.ascontiguousarray(pos), np.ascontiguousarray(vel), n_fluid, n_fluid + n_wall


def _brute(pos, re):
    """(dx, dy, r2, w) for every ordered pair i != j, as dense arrays, w = 0 beyond re."""
    d = pos[None, :, :] - pos[:, None, :]
    dx, dy = d[..., 0], d[..., 1]
    r2 = dx * dx + dy * dy
    np.fill_diagonal(r2, np.inf)
    r = np.sqrt(r2)
    w = np.where(r < re, re / r - 1.0, 0.0)
    return dx, dy, r2, w


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_pair_sweeps_match_brute_force_on_a_disordered_cloud(seed):
    d0, re = 0.01, 3.1 * 0.01
    pos, vel, nf, ns = _cloud(seed)
    n = len(pos)
    nl = NeighbourList(cutoff=re, skin=0.5 * d0, n_rows=ns, n_moving=nf)
    nl.build(pos)
    dx, dy, r2, w = _brute(pos, re)
    moving = np.arange(n) < ns  # fluid and wall neighbours; dummies count in n only
    # Round-off only: the kernels sum the same terms in another order (rtol 1e-12).
    n_star = np.empty(ns)
    K.number_density(pos, nl.arrays, ns, re, n_star)
    assert np.allclose(n_star, w[:ns].sum(axis=1), rtol=1e-12, atol=0.0)

    coeff = 2.0 / 7.0
    n_div, div = np.empty(ns), np.empty(ns)
    K.number_density_divergence(pos, vel, nl.arrays, ns, ns, re, coeff, n_div, div)
    du = vel[None, :, :] - vel[:, None, :]
    f = np.where(np.isfinite(r2), w / r2, 0.0) * moving[None, :]
    ref_div = coeff * (f * (du[..., 0] * dx + du[..., 1] * dy)).sum(axis=1)[:ns]
    assert np.allclose(n_div, n_star, rtol=1e-12, atol=0.0)
    assert np.allclose(div, ref_div, rtol=1e-10, atol=1e-12 * np.abs(ref_div).max())

    acc = np.zeros((nf, 2))
    K.viscous_acceleration(pos, vel, nl.arrays, nf, ns, re, coeff, acc)
    wm = w * moving[None, :]
    ref_acc = coeff * np.einsum("ij,ijk->ik", wm, du)[:nf]
    assert np.allclose(acc, ref_acc, rtol=1e-10, atol=1e-12 * np.abs(ref_acc).max())


@pytest.mark.parametrize("min_form", [False, True], ids=["seed_form", "min_pressure"])
@pytest.mark.parametrize("corrected", [False, True], ids=["plain", "GC"])
def test_pressure_gradient_matches_brute_force_on_a_disordered_cloud(min_form, corrected):
    d0, re = 0.01, 3.1 * 0.01
    pos, _, nf, ns = _cloud(7)
    n = len(pos)
    rng = np.random.default_rng(8)
    p = np.zeros(n)
    p[:ns] = rng.uniform(-50.0, 100.0, ns)  # negative too (unclipped PPE); dummies hold none
    nl = NeighbourList(cutoff=re, skin=0.5 * d0, n_rows=ns, n_moving=nf)
    nl.build(pos)
    n0 = K.lattice_constants(3.1)[0]
    out = np.empty((nf, 2))
    K.pressure_gradient(pos, nl.arrays, nf, ns, p, re, n0, min_form, corrected, out)
    dx, dy, r2, w = _brute(pos, re)
    w = w * (np.arange(n) < ns)[None, :]
    ref = np.empty((nf, 2))
    for i in range(nf):
        near = w[i] > 0.0
        p_hat = min(p[i], p[near].min()) if min_form and near.any() else p[i]
        f = w[i] / r2[i]
        g = np.array([(f * (p - p_hat) * dx[i]).sum(), (f * (p - p_hat) * dy[i]).sum()])
        c = 2.0 * np.eye(2)
        if corrected:
            m = np.array([[(f * dx[i] * dx[i]).sum(), (f * dx[i] * dy[i]).sum()],
                          [(f * dx[i] * dy[i]).sum(), (f * dy[i] * dy[i]).sum()]]) / n0
            if np.linalg.det(m) > 0.1 / 4.0:  # the kernel's trust threshold (det of a full lattice: 1/4)
                c = np.linalg.inv(m)
        ref[i] = c @ g / n0
    # Round-off of sums of terms up to ~1e6 Pa/m: rtol 1e-9 of the largest component.
    assert np.allclose(out, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())


def test_ppe_assembly_matches_brute_force_with_every_row_status():
    import scipy.sparse as sp

    d0, re = 0.01, 3.1 * 0.01
    pos, _, nf, ns = _cloud(11)
    nl = NeighbourList(cutoff=re, skin=0.5 * d0, n_rows=ns, n_moving=nf)
    nl.build(pos)
    rng = np.random.default_rng(12)
    status = rng.choice([K.UNKNOWN, K.DIRICHLET], size=ns, p=[0.7, 0.3]).astype(np.int8)
    status[nf:nf + 5] = K.INACTIVE  # walls out of the fluid's reach
    source = rng.normal(size=ns)
    rhs, shift = 3.0, 0.25
    (u_ptr, u_idx, u_val, diag), b = K.assemble_ppe(pos, nl.arrays, ns, status, source, re, rhs, shift)
    indptr, indices, data = K.csr_from_upper(u_ptr, u_idx, u_val, diag)
    a = sp.csr_matrix((data, indices, indptr), shape=(ns, ns)).toarray()
    _, _, _, w = _brute(pos, re)
    w = w[:ns, :ns] * (status != K.INACTIVE)[None, :]  # dummies and inactive walls: left out
    w = w.astype(np.float32).astype(np.float64)  # each pair weight rounded to single precision, as documented
    ref = np.eye(ns)
    ref_b = np.zeros(ns)
    for i in np.nonzero(status == K.UNKNOWN)[0]:
        ref[i] = np.where(status == K.UNKNOWN, -w[i], 0.0)
        ref[i, i] = w[i].sum() + shift  # Dirichlet neighbours (p = 0) add to the diagonal only
        ref_b[i] = rhs * source[i]
    assert np.allclose(a, ref, rtol=1e-12, atol=1e-12)
    assert np.array_equal(b, ref_b)
    # No stored zeros: a coupling is stored only where w > 0 (the matrix product's cost).
    assert np.all(u_val != 0.0) and np.all(u_idx > np.repeat(np.arange(ns), np.diff(u_ptr)))
    assert u_val.dtype == np.float32  # single-precision weights: the couplings exactly in float32


@pytest.mark.parametrize("wall", [0.5, 0.75], ids=["walls_as_fluid", "walls_farther"])
@pytest.mark.parametrize("crowded", [False, True], ids=["few_candidates", "over_the_slots"])
def test_collision_matches_a_pass_over_every_pair(crowded, wall):
    """``K.collide`` scans for candidates in parallel, then collides them in order; a pass over
    every listed pair, in the same order, must give the same velocities and positions.  dt is
    small, so no pair outside the candidates' 1.5 distance is drawn in by the pass.  ``crowded``
    squeezes one fluid particle's neighbourhood so that its row has more candidates than
    ``K._COLLISION_SLOTS`` and the kernel falls back to the full pass."""
    d0 = 0.01
    pos, vel, nf, ns = _cloud(21)
    if crowded:
        pos[1:12] = pos[0] + np.random.default_rng(22).uniform(-0.2, 0.2, size=(11, 2)) * d0
    nl = NeighbourList(cutoff=3.1 * d0, skin=0.5 * d0, n_rows=ns, n_moving=nf)
    nl.build(pos)
    distance, restitution, dt = 0.5 * d0, 0.2, 1e-7
    p1, v1 = pos.copy(), vel.copy()
    count = K.collide(p1, v1, nl.arrays, nf, ns, distance, wall * d0, restitution, dt)
    p2, v2 = pos.copy(), vel.copy()
    ref = 0
    images, start, nbr, img = nl.images, nl.start, nl.nbr, nl.img  # the stored list (img 0: no periodic images)
    for i in range(nf):
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            if j >= ns or (j < nf and j <= i and img[k] == 0):
                continue  # each fluid pair once (j > i); walls always; dummies never
            ref += K._collide_pair(p2, v2, images, i, j, img[k], nf, distance**2, (wall * d0) ** 2, restitution, dt)
    assert count == ref and count > 0
    assert np.array_equal(v1, v2) and np.array_equal(p1, p2)


def test_kernels_without_image_indices_give_the_numbers_of_an_all_zero_image_list():
    """A scene without periodic images hands the kernels no image indices (``NeighbourList.arrays``:
    img None), which compiles them without the image lookup; the numbers must be those of the
    same list with every pair's image 0: the same terms in the same order, so the same numbers
    to round-off."""
    d0, re = 0.01, 3.1 * 0.01
    pos, vel, nf, ns = _cloud(11)
    nl = NeighbourList(cutoff=re, skin=0.5 * d0, n_rows=ns, n_moving=nf)
    nl.build(pos)
    plain = nl.arrays
    zeros = (nl.images, nl.start, nl.nbr, np.zeros_like(nl.img))
    assert plain[3] is None and not nl.img.any()
    p = np.random.default_rng(12).uniform(0.0, 100.0, len(pos))
    status = np.zeros(ns, np.int8)
    status[::9] = K.DIRICHLET
    status[-3:] = K.INACTIVE

    def run(pairs):
        out = {}
        out["n"] = np.empty(ns)
        K.number_density(pos, pairs, ns, re, out["n"])
        out["visc"] = np.zeros((nf, 2))
        K.viscous_acceleration(pos, vel, pairs, nf, ns, re, 1.0, out["visc"])
        out["grad"] = np.empty((nf, 2))
        K.pressure_gradient(pos, pairs, nf, ns, p, re, K.lattice_constants(3.1)[0], True, True, out["grad"])
        (u_ptr, u_idx, u_val, diag), b = K.assemble_ppe(pos, pairs, ns, status, p[:ns], re, 1.0, 0.0)
        out.update(u_ptr=u_ptr, u_idx=u_idx, u_val=u_val, diag=diag, b=b)
        moved, moving = pos.copy(), vel.copy()
        out["collisions"] = np.array(K.collide(moved, moving, pairs, nf, ns, 0.5 * d0, 0.5 * d0, 0.2, 1e-4))
        out.update(moved=moved, moving=moving)
        return out

    a, b = run(plain), run(zeros)
    assert a["collisions"] > 0
    for key in a:
        # Round-off only: a sum the kernels let LLVM reassociate (``_PAIR_SUMS``) may be vectorised
        # in another order without the image gather (the number density: 1 ulp; the rest: exact).
        scale = np.abs(b[key]).max()
        assert np.allclose(a[key], b[key], rtol=0.0, atol=1e-14 * scale), key


@pytest.mark.parametrize("wall_distance, passes", [(0.5, True), (0.75, False)])
def test_a_fluid_particle_slips_between_two_wall_particles_only_below_half_d0(wall_distance, passes):
    """A fluid particle falling through the gap between two wall particles d0 apart comes no closer
    than d0/2 to either (the gap's midpoint), so a wall collision distance of d0/2 never acts and it
    passes into the wall; above d0/2 it is stopped at the gap (the plunging fishway's crest at
    d0 = 5 mm, docs/hard_cases.md).  dt and speed are chosen so a step moves it 0.01 d0."""
    d0 = 0.01
    pos = np.array([[0.5 * d0, 1.0 * d0], [0.0, 0.0], [d0, 0.0]])
    vel = np.array([[0.0, -1.0], [0.0, 0.0], [0.0, 0.0]])
    dt = 1e-4
    nl = NeighbourList(cutoff=2.1 * d0, skin=0.5 * d0, n_rows=3, n_moving=1)
    for _ in range(200):
        nl.build(pos)
        K.collide(pos, vel, nl.arrays, 1, 3, 0.5 * d0, wall_distance * d0, 0.0, dt)
        pos[0] += dt * vel[0]
    assert (pos[0, 1] < 0.0) == passes, pos[0]


def test_order_keys_order_as_the_floats():
    """``K._order_key`` (the gradient's integer minimum) orders as the float64s whose bits it
    maps, signs, zeros, subnormals and infinities included, and is its own inverse."""
    rng = np.random.default_rng(5)
    x = np.concatenate([rng.normal(size=500) * 10.0 ** rng.integers(-300, 300, 500),
                        [0.0, -0.0, 5e-324, -5e-324, np.inf, -np.inf, 1.0, -1.0]])
    bits = x.view(np.int64)
    keys = np.array([K._order_key(b) for b in bits])
    order = np.argsort(keys, kind="stable")
    assert np.all(np.diff(x[order]) >= 0.0)
    assert np.array_equal(np.array([K._order_key(k) for k in keys]), bits)
