"""The MPS weight function and the constants of the initial lattice (seed eq. (4))."""

from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.extending import overload

# A floor on pair distance: two coincident particles must not give an infinite weight.
_R_FLOOR = 1.0e-9


# Reassociation only (no approximate maths, NaN and infinity kept): it lets LLVM vectorise the
# sums over a row's pairs (AVX gathers), 1.25x on the number-density sweep at the streaming size;
# the sums then differ from the sequential order by round-off.  Not for the matrix products: their
# rows (~28 entries) are too short, and vectorised they are 1.4x slower.
_PAIR_SUMS = {"reassoc"}


@njit(cache=True, inline="always")
def weight(r, re):
    """Seed eq. (4): w(r) = re/r - 1 for r < re, else 0, written max(re/r - 1, 0) (the same
    number, without a branch)."""
    return max(re / max(r, _R_FLOOR * re) - 1.0, 0.0)


@njit(cache=True, inline="always")
def weight_r2(r2, re):
    """``weight`` from the squared distance r2, with no branch at all.

    The pair loops run over a Verlet list with a skin, where about a quarter of the pairs lie
    beyond re in no predictable order: a branch on r2 < re^2 is mispredicted so often that
    computing the weight of every pair (0 beyond re) is 1.4x faster (measured on the streaming
    pool's neighbour sweeps)."""
    return max(re / floored_sqrt(r2, (_R_FLOOR * re) ** 2) - 1.0, 0.0)


_TINY = 1e-300
"""A literal floor under every square root of a pair loop: it proves the argument non-negative, so
LLVM emits a vector square root (no libm call that could set errno); without it the loops stay
scalar, 3x slower (measured on the Laplacian-radius sweeps at 16k particles).  It changes nothing:
every distance floor is far above it."""


@njit(cache=True, inline="always")
def floored_sqrt(r2, floor2):
    """sqrt(max(r2, floor2)) in a form the pair loops vectorise (``_TINY``)."""
    return np.sqrt(max(max(r2, floor2), _TINY))


@njit(cache=True)
def lattice_constants(re):
    """n0 = sum w, lambda = sum w r^2 / sum w and the neighbour count within re, over a fully
    surrounded particle of the square lattice of unit spacing (re in d0; lambda in d0^2)."""
    m = int(np.ceil(re)) + 1
    sw = 0.0
    swr2 = 0.0
    count = 0
    for a in range(-m, m + 1):
        for c in range(-m, m + 1):
            if a == 0 and c == 0:
                continue
            r = np.sqrt(float(a * a + c * c))
            w = weight(r, re)
            sw += w
            swr2 += w * r * r
            if r < re:
                count += 1
    return sw, swr2 / sw, count


def _plain_offset(pos, images, img, j, k, xi, yi):
    return pos[j, 0] - xi, pos[j, 1] - yi


def _imaged_offset(pos, images, img, j, k, xi, yi):
    return pos[j, 0] + images[img[k], 0] - xi, pos[j, 1] + images[img[k], 1] - yi


def pair_offset(pos, images, img, j, k, xi, yi):
    """r_ij = r_j + image - r_i of pair ``k`` of a row at (xi, yi), neighbour ``j = nbr[k]``: the
    one place a pair's periodic image is applied (seed eqs. (16)-(17)).  ``img`` None (a scene
    without periodic images, ``NeighbourList.arrays``) compiles the kernels without the image
    lookup: 1.7x faster on the viscosity loop at 16k (measured; the same numbers, up to the order of a
    reassociated sum)."""
    return (_plain_offset if img is None else _imaged_offset)(pos, images, img, j, k, xi, yi)


@overload(pair_offset, inline="always")
def _pair_offset(pos, images, img, j, k, xi, yi):
    """``pair_offset`` compiled for the type of ``img``: the plain difference for None."""
    return _plain_offset if isinstance(img, types.NoneType) else _imaged_offset


def _no_image(img, k):
    return np.uint8(0)


def _stored_image(img, k):
    return img[k]


def pair_image(img, k):
    """The image index of pair ``k`` (0, the particle itself, where ``img`` is None)."""
    return (_no_image if img is None else _stored_image)(img, k)


@overload(pair_image, inline="always")
def _pair_image(img, k):
    """``pair_image`` compiled for the type of ``img``."""
    return _no_image if isinstance(img, types.NoneType) else _stored_image
