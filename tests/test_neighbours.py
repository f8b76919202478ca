"""Neighbour search: cell lists + Verlet list against brute force, and periodic images."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mps import _kernels as K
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
    K.number_density(pos, *nl.arrays, len(pos), 2.1 * d0, n)
    row = 5
    at_cut = n[(i.ravel() == 0) & (j.ravel() == row)][0]
    at_end = n[(i.ravel() == 29) & (j.ravel() == row)][0]
    middle = n[(i.ravel() == 15) & (j.ravel() == row)][0]
    # The strip is sheared by the slope, so n differs slightly from n0; all three must agree.
    assert np.isclose(at_cut, middle, rtol=1e-12) and np.isclose(at_end, middle, rtol=1e-12)
