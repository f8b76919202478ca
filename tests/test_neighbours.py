"""Neighbour search: cell lists + Verlet list against brute force, and periodic images."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mps import kernels as K
from mps._neighbours import NeighbourList


def brute_pairs(pos, n_rows, rc, images):
    out = set()
    for i in range(n_rows):
        for k, shift in enumerate(images):
            d = pos + shift - pos[i]
            r = np.sqrt((d * d).sum(axis=1))
            for j in np.nonzero(r < rc)[0]:
                if not (j == i and k == 0):
                    out.add((i, int(j), k))
    return out


def listed_pairs(nl):
    s = set()
    for i in range(nl.n_rows):
        for k in range(nl.start[i], nl.start[i + 1]):
            s.add((i, int(nl.nbr[k]), int(nl.img[k])))
    return s


@settings(max_examples=25, deadline=None)
@given(st.integers(min_value=2, max_value=120), st.integers(min_value=0, max_value=10_000))
def test_verlet_list_matches_brute_force(n, seed):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0.0, 0.2, size=(n, 2))
    nl = NeighbourList(cutoff=0.03, skin=0.005, n_rows=n, n_moving=n)
    nl.build(pos)
    assert listed_pairs(nl) == brute_pairs(pos, n, nl.rc, nl.images)


@settings(max_examples=25, deadline=None)
@given(st.integers(min_value=2, max_value=120), st.integers(min_value=0, max_value=10_000), st.booleans())
def test_near_list_is_the_verlet_lists_pairs_within_its_radius_in_order(n, seed, periodic):
    """The near list (the short radius's loops: number density, gradient, collision) is built in the
    Verlet list's own pass: every pair of the full list within near_cutoff + skin, in the full
    list's order, and nothing else; with periodic images too.  A small starting room makes the
    build retry with more slots."""
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0.0, 0.2, size=(n, 2))
    nl = NeighbourList(cutoff=0.03, skin=0.005, n_rows=n, n_moving=n, near_cutoff=0.015,
                       translation=(0.2, -0.01) if periodic else None)
    if periodic:
        nl.set_periodic_span(0.0, 0.2)
    nl.capacity, nl.near_capacity = 2, 1
    nl.build(pos)
    assert listed_pairs(nl) == brute_pairs(pos, n, nl.rc, nl.images)
    near_start, near_nbr, near_img = nl.near
    rc2 = (nl.near_cutoff + nl.skin) ** 2
    for i in range(n):
        full = [(int(nl.nbr[k]), int(nl.img[k])) for k in range(nl.start[i], nl.start[i + 1])]
        kept = [(j, m) for j, m in full if ((pos[j] + nl.images[m] - pos[i]) ** 2).sum() < rc2]
        assert [(int(near_nbr[k]), int(near_img[k])) for k in range(near_start[i], near_start[i + 1])] == kept


def test_far_flung_particle_is_still_found():
    # One particle far above the rest: the grid is capped and clamps it; pairs stay correct.
    pos = np.array([[0.0, 0.0], [0.01, 0.0], [0.0, 1e4], [0.0, 1e4 + 0.01]])
    nl = NeighbourList(cutoff=0.02, skin=0.0, n_rows=4, n_moving=4)
    nl.build(pos)
    assert listed_pairs(nl) == brute_pairs(pos, 4, nl.rc, nl.images)


def test_rebuild_only_after_half_skin():
    pos = np.random.default_rng(1).uniform(0, 0.1, size=(50, 2))
    nl = NeighbourList(cutoff=0.02, skin=0.004, n_rows=50, n_moving=50)
    assert nl.update(pos)
    pos[0] += [0.0019, 0.0]
    assert not nl.update(pos)
    pos[0] += [0.0002, 0.0]
    assert nl.update(pos)


def test_periodic_twin_has_same_neighbours_and_number_density():
    # Seed eqs. (16)-(17): translation xi = (L, -Delta).  A lattice block periodic in x with a drop:
    # the particle next to the cut must see the same neighbourhood as its twin in the middle.
    d0, L, drop = 0.01, 0.3, 0.03
    i, j = np.meshgrid(np.arange(30), np.arange(10), indexing="ij")
    x = (i.ravel() + 0.5) * d0
    # The block is a sloping strip: the y of a column falls by drop over one period, so that its
    # image across the cut continues it (this is the geometry of the fishway's step).
    y = (j.ravel() + 0.5) * d0 - drop * x / L
    pos = np.ascontiguousarray(np.column_stack([x, y]))
    nl = NeighbourList(cutoff=4.1 * d0, skin=0.5 * d0, n_rows=len(pos), n_moving=len(pos),
                       translation=(L, -drop))
    nl.set_periodic_span(0.0, L)
    nl.build(pos)
    assert listed_pairs(nl) == brute_pairs(pos, len(pos), nl.rc, nl.images)
    n = np.empty(len(pos))
    K.number_density(pos, nl.arrays, len(pos), 2.1 * d0, n)
    row = 5
    at_cut = n[(i.ravel() == 0) & (j.ravel() == row)][0]
    at_end = n[(i.ravel() == 29) & (j.ravel() == row)][0]
    middle = n[(i.ravel() == 15) & (j.ravel() == row)][0]
    # The strip is sheared by the slope, so n differs slightly from n0; all three must agree.
    assert np.isclose(at_cut, middle, rtol=1e-12) and np.isclose(at_end, middle, rtol=1e-12)


def test_crowded_rows_grow_the_slots():
    # 300 particles in a 2 cm square with rc = 2 cm: every row has ~300 neighbours, far over the
    # 64 slots a new list starts with; the single pass must retry and still list every pair.
    pos = np.random.default_rng(3).uniform(0.0, 0.02, size=(300, 2))
    nl = NeighbourList(cutoff=0.02, skin=0.0, n_rows=300, n_moving=300)
    nl.build(pos)
    assert nl.capacity > 64
    assert listed_pairs(nl) == brute_pairs(pos, 300, nl.rc, nl.images)


def _pair_vectors(pos, start, nbr, img, images):
    rows = np.repeat(np.arange(len(start) - 1), np.diff(start))
    return pos[nbr] + images[img] - pos[rows]


@settings(max_examples=15, deadline=None)
@given(st.integers(min_value=0, max_value=10_000))
def test_wrapped_particles_keep_their_pairs_without_a_rebuild(seed):
    # A periodic wrap moves a particle by +-xi without changing any pair's geometry.  Particles
    # move less than half the skin, some across either end of the span, and are wrapped back in;
    # re-pointing their pairs' images (shift_images) must keep every pair vector (full and near
    # lists) and leave a valid Verlet list: every pair now within the cut-off is in it.
    rng = np.random.default_rng(seed)
    L, drop, n, skin = 0.3, 0.03, 300, 0.005
    xi = np.array([L, -drop])
    pos = np.column_stack([rng.uniform(0.0, L, n), rng.uniform(0.0, 0.1, n)])
    pos[:5, 0], pos[5:10, 0] = L - 0.0005, 0.0005  # some particles right at either end
    nl = NeighbourList(cutoff=0.03, skin=skin, n_rows=n, n_moving=n, translation=tuple(xi), near_cutoff=0.02)
    nl.set_periodic_span(0.0, L)
    nl.build(pos)
    before = _pair_vectors(pos, nl.start, nl.nbr, nl.img, nl.images)
    near_before = _pair_vectors(pos, *nl.near, nl.images)
    step = rng.uniform(-1.0, 1.0, size=(n, 2)) * 0.2 * skin
    step[:, 0] += np.where(pos[:, 0] > L - 0.001, 1.2e-3, 0.0) - np.where(pos[:, 0] < 0.001, 1.2e-3, 0.0)
    assert (np.hypot(*step.T) < 0.5 * skin).all()
    new = pos + step
    sigma = np.where(new[:, 0] >= L, -1, np.where(new[:, 0] < 0.0, 1, 0)).astype(np.int8)
    assert (sigma == -1).any() and (sigma == 1).any()
    new += sigma[:, None] * xi
    assert nl.shift_images(sigma)
    assert not nl.update(new)  # no particle moved more than skin / 2 from its (wrapped) reference
    assert np.allclose(_pair_vectors(nl.ref_pos, nl.start, nl.nbr, nl.img, nl.images), before, rtol=0, atol=1e-15)
    assert np.allclose(_pair_vectors(nl.ref_pos, *nl.near, nl.images), near_before, rtol=0, atol=1e-15)
    assert brute_pairs(new, n, 0.03, nl.images) <= listed_pairs(nl)
