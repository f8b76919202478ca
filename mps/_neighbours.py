"""Neighbour search: O(N) cell lists feeding a Verlet list with a skin, with periodic images.

Periodic translation xi (seed eqs. (16)-(17)): particles within the cut-off of either end of the
periodic span get an image at +xi or -xi, put into the cells like any particle; a pair then stores
which image it is (``img``), and every operator reads r_j + images[img].  Without periodic
boundaries there are no images beyond the identity and the search is the plain cell list.
"""

from __future__ import annotations

import numpy as np

from . import kernels as K


class NeighbourList:
    """Pairs within ``cutoff + skin`` of the row particles (the first ``n_rows``).

    The list stays valid while no moving particle has moved more than skin/2 since it was built;
    ``update`` rebuilds it when needed (or when forced, e.g. after a periodic wrap).
    """

    def __init__(self, cutoff: float, skin: float, n_rows: int, n_moving: int, translation=None,
                 near_cutoff: float | None = None):
        self.cutoff = float(cutoff)
        self.near_cutoff = None if near_cutoff is None or near_cutoff >= cutoff else float(near_cutoff)
        """A shorter radius with a sub-list of its own (``near_arrays``), valid as long as the full one."""
        self.skin = float(skin)
        self.rc = self.cutoff + self.skin
        self.n_rows = int(n_rows)
        self.n_moving = int(n_moving)
        if translation is None:
            self.images = np.zeros((1, 2))
        else:
            t = np.asarray(translation, float)
            self.images = np.array([[0.0, 0.0], t, -t])
        self.translation = translation
        self.periodic_x = None  # (x0, length) when periodic
        self.start = self.nbr = self.img = None
        self.near = None
        self.ref_pos = None
        self.builds = 0
        self.capacity = 64
        """Slots per row in K.verlet_list's single pass (grown on overflow, fitted after each build)."""
        self.near_capacity = 32
        """The same for the near list."""

    def set_periodic_span(self, x0: float, length: float) -> None:
        self.periodic_x = (float(x0), float(length))

    def _entries(self, pos: np.ndarray):
        n = pos.shape[0]
        if self.periodic_x is None:
            return pos, np.arange(n, dtype=np.int64), np.zeros(n, np.uint8)
        x0, length = self.periodic_x
        lo = np.nonzero(pos[:, 0] < x0 + self.rc)[0]  # imaged downstream by +xi
        hi = np.nonzero(pos[:, 0] > x0 + length - self.rc)[0]  # imaged upstream by -xi
        entry_pos = np.vstack([pos, pos[lo] + self.images[1], pos[hi] + self.images[2]])
        idx = np.concatenate([np.arange(n), lo, hi]).astype(np.int64)
        img = np.concatenate([np.zeros(n, np.uint8), np.ones(len(lo), np.uint8), np.full(len(hi), 2, np.uint8)])
        return np.ascontiguousarray(entry_pos), idx, img

    def build(self, pos: np.ndarray) -> None:
        entry_pos, entry_idx, entry_img = self._entries(pos)
        lo = entry_pos.min(axis=0)
        hi = entry_pos.max(axis=0)
        cell = 0.5 * self.rc  # K.verlet_list searches a 5 x 5 stencil of half-width cells
        nx = max(int((hi[0] - lo[0]) / cell) + 1, 1)
        ny = max(int((hi[1] - lo[1]) / cell) + 1, 1)
        # Far-flung particles are clamped into edge cells (still correct); cap the grid's size.
        nx, ny = min(nx, 4096), min(ny, 4096)
        cell_start, order = K.build_cells(entry_pos, lo[0], lo[1], cell, nx, ny)
        rc_near = 0.0 if self.near_cutoff is None else self.near_cutoff + self.skin
        while True:
            start, nbr, img, near_start, near_nbr, near_img = K.verlet_list(
                pos, self.n_rows, entry_pos, entry_idx, entry_img, cell_start, order, (lo[0], lo[1], cell, nx, ny),
                self.rc, self.capacity, rc_near, self.near_capacity)
            if start[-1] >= 0 and near_start[-1] >= 0:
                break
            # A row had more neighbours than slots: retry with twice as many.
            if start[-1] < 0:
                self.capacity *= 2
            if near_start[-1] < 0:
                self.near_capacity *= 2
        if self.n_rows:
            # Slots for the next build: the most crowded row now, with room to spare.
            self.capacity = max(16, int(1.25 * np.diff(start).max()) + 8)
            if rc_near > 0.0:
                self.near_capacity = max(16, int(1.25 * np.diff(near_start).max()) + 8)
        self.start, self.nbr, self.img = start, nbr, img
        if self.near_cutoff is not None:
            self.near = (near_start, near_nbr, near_img)
        self.ref_pos = pos[: self.n_moving].copy()
        self.builds += 1

    def shift_images(self, sigma: np.ndarray) -> bool:
        """Particles with sigma != 0 (int8, one per particle, every particle) were wrapped by
        sigma xi (a periodic crossing): re-point their pairs at the right image instead of
        rebuilding (the pairs' geometry is unchanged).  False if some pair cannot be re-pointed
        (the caller must rebuild)."""
        if self.start is None or self.translation is None:
            return False
        s = np.ascontiguousarray(sigma, np.int8)
        ok = K.shift_pair_images(self.start, self.nbr, self.img, self.n_rows, s) == 0
        if ok and self.near is not None:
            ok = K.shift_pair_images(self.near[0], self.near[1], self.near[2], self.n_rows, s) == 0
        if ok:
            moved = s[: self.n_moving] != 0
            self.ref_pos[moved] += s[: self.n_moving][moved, None] * np.asarray(self.translation, float)
        return ok

    def state(self) -> dict:
        """The list itself, for a checkpoint (``restore`` puts it back exactly)."""
        out = {"ref_pos": self.ref_pos, "start": self.start, "nbr": self.nbr, "img": self.img}
        if self.near is not None:
            out.update(near_start=self.near[0], near_nbr=self.near[1], near_img=self.near[2])
        return out

    def restore(self, state: dict) -> None:
        self.ref_pos = np.array(state["ref_pos"], float)
        kinds = {"start": np.int64, "nbr": np.uint32, "img": np.uint8}  # unsigned: no wrap-around test in numba
        self.start, self.nbr, self.img = (np.array(state[k], t) for k, t in kinds.items())
        if "near_start" in state:
            self.near = tuple(np.array(state[f"near_{k}"], t) for k, t in kinds.items())

    def update(self, pos: np.ndarray, force: bool = False) -> bool:
        """Rebuild if forced, never built, or a moving particle moved more than skin/2."""
        if (
            force
            or self.start is None
            or K.max_displacement(pos, self.ref_pos, self.n_moving) > 0.5 * self.skin
        ):
            self.build(pos)
            return True
        return False

    @property
    def arrays(self):
        """(images, start, nbr, img): the neighbour structure every operator kernel takes as one
        argument; img None without periodic images (every pair's is 0), which compiles the kernels
        without the image lookup (``K.pair_offset``)."""
        return self.images, self.start, self.nbr, self._image_indices(self.img)

    @property
    def near_arrays(self):
        """The same for the pairs within ``near_cutoff + skin`` (all pairs without a near cutoff)."""
        if self.near is None:
            return self.arrays
        return self.images, self.near[0], self.near[1], self._image_indices(self.near[2])

    def _image_indices(self, img):
        return None if self.translation is None else img
