"""Numba kernels of the MPS method: pure functions on flat arrays plus a neighbour list.

Conventions (see ``../shared/notes/mps-method.md``):
- particles are ordered fluid [0, n_fluid), wall [n_fluid, n_solve), dummy [n_solve, n);
- the neighbour list is CSR (``start``, ``nbr``, ``img``): neighbour ``nbr[k]`` of row ``i`` sits at
  ``pos[nbr[k]] + images[img[k]]``, so a periodic translation (seed eqs. (16)-(17)) is one more row of
  ``images``; without periodic boundaries ``images`` is ``[[0, 0]]``;
- r_ij = r_j - r_i, w(r) = re/r - 1 for r < re (seed eq. (4)).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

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
    return max(re / np.sqrt(max(r2, (_R_FLOOR * re) ** 2)) - 1.0, 0.0)


# ---------------------------------------------------------------------------------------------
# Neighbour search: cell lists, then a Verlet list with a skin.


@njit(cache=True)
def _cell_of(x, y, xmin, ymin, inv_cell, nx, ny):
    cx = int(np.floor((x - xmin) * inv_cell))
    cy = int(np.floor((y - ymin) * inv_cell))
    # Clamping is 1-Lipschitz in cell units, so pairs within one cell width stay in adjacent cells.
    cx = min(max(cx, 0), nx - 1)
    cy = min(max(cy, 0), ny - 1)
    return cx, cy


@njit(cache=True)
def build_cells(entry_pos, xmin, ymin, cell, nx, ny):
    """Counting sort of entries (particles and their periodic images) into square cells."""
    m = entry_pos.shape[0]
    inv_cell = 1.0 / cell
    cell_id = np.empty(m, np.int64)
    counts = np.zeros(nx * ny + 1, np.int64)
    for e in range(m):
        cx, cy = _cell_of(entry_pos[e, 0], entry_pos[e, 1], xmin, ymin, inv_cell, nx, ny)
        c = cy * nx + cx
        cell_id[e] = c
        counts[c + 1] += 1
    cell_start = np.cumsum(counts)
    fill = cell_start[:-1].copy()
    order = np.empty(m, np.int64)
    for e in range(m):
        c = cell_id[e]
        order[fill[c]] = e
        fill[c] += 1
    return cell_start, order


@njit(cache=True, parallel=True)
def verlet_list(pos, n_rows, entry_pos, entry_idx, entry_img, cell_start, order, xmin, ymin, cell, nx, ny, rc,
                capacity):
    """Neighbours within rc of each row particle i < n_rows: CSR (start, nbr, img).

    The cells are rc / 2 wide (a 5 x 5 stencil holds every pair within rc: 6.25 rc^2 of candidates
    instead of 9 rc^2 with rc-wide cells), and the entries are copied in cell order first, so each
    cell's candidates are read contiguously.  One pass writes each row into ``capacity`` slots of
    its own, then the rows are packed.  If a row needs more slots, ``start[-1]`` is -1 and the
    caller retries with a larger capacity."""
    m = order.shape[0]
    sx = np.empty(m)
    sy = np.empty(m)
    sidx = np.empty(m, np.int32)
    simg = np.empty(m, np.int8)
    for s in prange(m):
        e = order[s]
        sx[s] = entry_pos[e, 0]
        sy[s] = entry_pos[e, 1]
        sidx[s] = entry_idx[e]
        simg[s] = entry_img[e]
    inv_cell = 1.0 / cell
    rc2 = rc * rc
    width = capacity + 1  # a row's slots and one scratch slot (branch-free writes, below)
    slot_nbr = np.empty(n_rows * width, np.int32)
    slot_img = np.empty(n_rows * width, np.int8)
    counts = np.zeros(n_rows + 1, np.int64)
    overflow = 0
    for i in prange(n_rows):
        xi = pos[i, 0]
        yi = pos[i, 1]
        cx, cy = _cell_of(xi, yi, xmin, ymin, inv_cell, nx, ny)
        base = i * width
        c = 0
        for gy in range(max(cy - 2, 0), min(cy + 3, ny)):
            row = gy * nx
            for s in range(cell_start[row + max(cx - 2, 0)], cell_start[row + min(cx + 3, nx)]):
                # Branch-free: half the stencil's candidates are pairs, in no predictable order, so
                # each is written to the next slot (the scratch one once the row is full), which
                # only advances for a pair.
                dx = sx[s] - xi
                dy = sy[s] - yi
                j = sidx[s]
                q = base + min(c, capacity)
                slot_nbr[q] = j
                slot_img[q] = simg[s]
                c += 1 if (dx * dx + dy * dy < rc2) & ((j != i) | (simg[s] != 0)) else 0
        if c > capacity:
            overflow += 1
        counts[i + 1] = c
    start = np.cumsum(counts)
    if overflow > 0:
        start[-1] = -1
        return start, slot_nbr[:0], slot_img[:0]
    nbr = np.empty(start[-1], np.int32)
    img = np.empty(start[-1], np.int8)
    for i in prange(n_rows):
        base = i * width
        q = start[i]
        for c in range(start[i + 1] - start[i]):
            nbr[q + c] = slot_nbr[base + c]
            img[q + c] = slot_img[base + c]
    return start, nbr, img


@njit(cache=True, parallel=True)
def near_sublist(pos, images, start, nbr, img, n_rows, rc_near):
    """The entries of a Verlet list within rc_near of their row particle, as a CSR list of their own
    (same order): loops with the short radius (number density, gradient, collision) then skip the
    pairs that only the Laplacian's longer radius needs."""
    rc2 = rc_near * rc_near
    counts = np.zeros(n_rows + 1, np.int64)
    for i in prange(n_rows):
        c = 0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            dx = pos[j, 0] + images[img[k], 0] - pos[i, 0]
            dy = pos[j, 1] + images[img[k], 1] - pos[i, 1]
            c += 1 if dx * dx + dy * dy < rc2 else 0  # a select, not a branch
        counts[i + 1] = c
    near_start = np.cumsum(counts)
    near_nbr = np.empty(near_start[-1], np.int32)
    near_img = np.empty(near_start[-1], np.int8)
    for i in prange(n_rows):
        q = near_start[i]
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            dx = pos[j, 0] + images[img[k], 0] - pos[i, 0]
            dy = pos[j, 1] + images[img[k], 1] - pos[i, 1]
            if dx * dx + dy * dy < rc2:
                near_nbr[q] = j
                near_img[q] = img[k]
                q += 1
    return near_start, near_nbr, near_img


@njit(cache=True, parallel=True)
def shift_pair_images(start, nbr, img, n_rows, sigma):
    """Keep a Verlet list valid across a periodic wrap: particle j moved by sigma_j xi
    (sigma in {-1, 0, 1}), so a pair's image multiple m (img 0, 1, 2: 0, +1, -1) becomes
    m + sigma_i - sigma_j and r_j + m xi - r_i is unchanged.  Returns how many pairs would need
    a multiple outside {-1, 0, 1} (then the list must be rebuilt)."""
    bad = 0
    for i in prange(n_rows):
        si = sigma[i]
        for k in range(start[i], start[i + 1]):
            sj = sigma[nbr[k]]
            if si == sj:
                continue
            c = img[k]
            m = 0 if c == 0 else (1 if c == 1 else -1)
            m += si - sj
            if m == 0:
                img[k] = 0
            elif m == 1:
                img[k] = 1
            elif m == -1:
                img[k] = 2
            else:
                bad += 1
    return bad


@njit(cache=True)
def max_displacement(pos, ref, n):
    """Largest |pos - ref| over the first n particles (the moving ones)."""
    m = 0.0
    for i in range(n):
        dx = pos[i, 0] - ref[i, 0]
        dy = pos[i, 1] - ref[i, 1]
        d = dx * dx + dy * dy
        if d > m:
            m = d
    return np.sqrt(m)


# ---------------------------------------------------------------------------------------------
# Per-particle updates of the step (one thread: a few thousand rows cost less than a parallel
# region, and the numpy forms allocate a temporary each).


@njit(cache=True)
def advance(pos, vel, acc, dt, n):
    """Seed eq. (8)-(9), the explicit stage: u* = u + dt a, r* = r + dt u*, for rows < n."""
    for i in range(n):
        for c in range(2):
            vel[i, c] += dt * acc[i, c]
            pos[i, c] += dt * vel[i, c]


@njit(cache=True)
def apply_pressure_correction(pos, vel, grad, coeff, dt, n):
    """Seed eqs. (10)-(11): u' = coeff grad p (coeff = -dt/rho), u += u', r += dt u', rows < n."""
    for i in range(n):
        for c in range(2):
            du = coeff * grad[i, c]
            vel[i, c] += du
            pos[i, c] += dt * du


@njit(cache=True)
def max_speed2(vel, n):
    """max |u|^2 over rows < n (NaN if any component is NaN: the step size check sees it)."""
    m = 0.0
    for i in range(n):
        s = vel[i, 0] * vel[i, 0] + vel[i, 1] * vel[i, 1]
        if s != s:
            return s
        m = max(m, s)
    return m


@njit(cache=True)
def all_finite(a, b, n):
    """Whether rows < n of both (n, 2) arrays are finite."""
    for i in range(n):
        for c in range(2):
            if not (np.isfinite(a[i, c]) and np.isfinite(b[i, c])):
                return False
    return True


@njit(cache=True)
def periodic_wrap(pos, n, x0, length, tx, ty, passes, moved):
    """Seed eqs. (16)-(17): a particle past x0 + L moves by -xi = (-L, +Delta), one before x0 by +xi
    (xi = (tx, ty) = (L, -Delta)); ``passes`` counts net downstream crossings, ``moved`` gets -1 / +1 / 0.
    Returns how many moved."""
    count = 0
    x1 = x0 + length
    for i in range(n):
        x = pos[i, 0]
        if x >= x1:
            pos[i, 0] -= tx
            pos[i, 1] -= ty
            passes[i] += 1
            moved[i] = -1
            count += 1
        elif x < x0:
            pos[i, 0] += tx
            pos[i, 1] += ty
            passes[i] -= 1
            moved[i] = 1
            count += 1
        else:
            moved[i] = 0
    return count


# ---------------------------------------------------------------------------------------------
# Operators.


@njit(cache=True, parallel=True, fastmath=_PAIR_SUMS)
def number_density(pos, images, start, nbr, img, n_rows, re, out):
    """Seed eq. (5): n_i = sum_{j != i} w(|r_ij|), over every neighbour (fluid, wall, dummy)."""
    for i in prange(n_rows):
        xi = pos[i, 0]
        yi = pos[i, 1]
        s = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            dx = pos[j, 0] + images[img[k], 0] - xi
            dy = pos[j, 1] + images[img[k], 1] - yi
            s += weight_r2(dx * dx + dy * dy, re)
        out[i] = s


@njit(cache=True, parallel=True, fastmath=_PAIR_SUMS)
def number_density_divergence(pos, vel, images, start, nbr, img, n_rows, n_solve, re, coeff, out, div):
    """``number_density`` and the velocity divergence (same radius, same positions) in one sweep
    of the neighbours, for the mixed PPE source: out_i = sum w (seed eq. (5)) and
    <div u>_i = coeff sum (u_j - u_i) . r_ij w / r^2 (coeff = d/n0) over fluid and wall neighbours
    (walls at rest; dummies count in n only).  Branch-free over the pairs (``weight_r2``)."""
    r2_floor = (_R_FLOOR * re) ** 2
    for i in prange(n_rows):
        xi = pos[i, 0]
        yi = pos[i, 1]
        ui = vel[i, 0]
        vi = vel[i, 1]
        s = 0.0
        d = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            dx = pos[j, 0] + images[img[k], 0] - xi
            dy = pos[j, 1] + images[img[k], 1] - yi
            r2 = max(dx * dx + dy * dy, r2_floor)
            w = weight_r2(r2, re)
            s += w
            moving = 1.0 if j < n_solve else 0.0  # a select, not a branch
            d += moving * ((vel[j, 0] - ui) * dx + (vel[j, 1] - vi) * dy) * w / r2
        out[i] = s
        div[i] = coeff * d


@njit(cache=True, parallel=True, fastmath=_PAIR_SUMS)
def viscous_acceleration(pos, vel, images, start, nbr, img, n_fluid, n_solve, re, coeff, acc):
    """Seed eq. (6): nu <lap u>_i = (2 d nu / (n0 lambda)) sum (u_j - u_i) w, added to acc.

    ``coeff`` = 2 d nu / (n0 lambda) with n0, lambda of the Laplacian radius.  Neighbours are fluid
    and wall particles (wall velocity zero: approximate no-slip); dummies hold no velocity.
    Branch-free over the pairs (``weight_r2``).
    """
    for i in prange(n_fluid):
        xi = pos[i, 0]
        yi = pos[i, 1]
        ui = vel[i, 0]
        vi = vel[i, 1]
        ax = 0.0
        ay = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            dx = pos[j, 0] + images[img[k], 0] - xi
            dy = pos[j, 1] + images[img[k], 1] - yi
            w = weight_r2(dx * dx + dy * dy, re) * (1.0 if j < n_solve else 0.0)  # dummies: none
            ax += (vel[j, 0] - ui) * w
            ay += (vel[j, 1] - vi) * w
        acc[i, 0] += coeff * ax
        acc[i, 1] += coeff * ay


@njit(cache=True)
def _strain2_of_gradient(gxx, gxy, gyx, gyy, grad_coeff):
    """2 S:S of the velocity gradient grad_coeff * (gxx, gxy; gyx, gyy), S its symmetric part."""
    sxx = grad_coeff * gxx
    syy = grad_coeff * gyy
    sxy = 0.5 * grad_coeff * (gxy + gyx)
    return 2.0 * (sxx * sxx + syy * syy + 2.0 * sxy * sxy)


@njit(cache=True)
def _strain2(i, pos, vel, images, start, nbr, img, n_solve, re, grad_coeff):
    """Particle i's 2 S:S, S the strain rate from the MPS velocity gradient
    (d/n0) sum (u_j - u_i) (x) r_ij w / r^2 over fluid and wall neighbours within ``re`` (walls at
    rest)."""
    xi = pos[i, 0]
    yi = pos[i, 1]
    gxx = 0.0
    gxy = 0.0
    gyx = 0.0
    gyy = 0.0
    for k in range(start[i], start[i + 1]):
        j = nbr[k]
        if j >= n_solve:
            continue
        dx = pos[j, 0] + images[img[k], 0] - xi
        dy = pos[j, 1] + images[img[k], 1] - yi
        r2 = dx * dx + dy * dy
        if r2 < re * re:
            r2 = max(r2, (_R_FLOOR * re) ** 2)
            f = weight(np.sqrt(r2), re) / r2
            dux = vel[j, 0] - vel[i, 0]
            duy = vel[j, 1] - vel[i, 1]
            gxx += f * dux * dx
            gxy += f * dux * dy
            gyx += f * duy * dx
            gyy += f * duy * dy
    return _strain2_of_gradient(gxx, gxy, gyx, gyy, grad_coeff)


@njit(cache=True, parallel=True)
def eddy_viscosity(pos, vel, images, start, nbr, img, n_fluid, n_solve, re, grad_coeff, cs_delta2, out):
    """Smagorinsky sub-particle-scale viscosity nu_t = (Cs Delta)^2 |S| (Gotoh, Shibahara & Sakai
    2001), |S| = sqrt(2 S_ab S_ab) (``_strain2``)."""
    for i in prange(n_fluid):
        out[i] = cs_delta2 * np.sqrt(_strain2(i, pos, vel, images, start, nbr, img, n_solve, re, grad_coeff))


@njit(cache=True, parallel=True)
def eddy_viscous_acceleration(pos, vel, images, start, nbr, img, n_fluid, n_solve, re, coeff, nu, nu_t, nu_t_wall,
                              acc):
    """<div ((nu + nu_t) grad u)>_i ~ (2d/(lambda n0)) sum (nu + nu_ij) (u_j - u_i) w with nu_ij the
    mean of the two particles' eddy viscosities; a wall neighbour (at rest) takes ``nu_t_wall[i]``
    (the particle's own nu_t, or a wall function's).  Added to acc.  ``nu`` > 0 folds the molecular
    term of ``viscous_acceleration`` (seed eq. (6)) into the same sweep; 0 leaves it to that kernel."""
    for i in prange(n_fluid):
        xi = pos[i, 0]
        yi = pos[i, 1]
        ax = 0.0
        ay = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            if j >= n_solve:
                continue
            dx = pos[j, 0] + images[img[k], 0] - xi
            dy = pos[j, 1] + images[img[k], 1] - yi
            r2 = dx * dx + dy * dy
            if r2 < re * re:
                w = weight(np.sqrt(r2), re)
                nu_ij = nu + (0.5 * (nu_t[i] + nu_t[j]) if j < n_fluid else nu_t_wall[i])
                ax += nu_ij * (vel[j, 0] - vel[i, 0]) * w
                ay += nu_ij * (vel[j, 1] - vel[i, 1]) * w
        acc[i, 0] += coeff * ax
        acc[i, 1] += coeff * ay


@njit(cache=True, parallel=True)
def shepard_velocity(pos, vel, images, start, nbr, img, n_fluid, n_solve, rf, out):
    """Shepard-smoothed velocity of each fluid particle, u_i = sum_j W_ij u_j / sum_j W_ij over
    itself and its fluid and wall neighbours within ``rf`` (walls at their own velocity), with the
    cone W = 1 - r/rf; wall rows of ``out`` keep their velocity.  Reproduces a linear field where
    the support is full; filters particle-scale noise by about the inverse root of the count."""
    for i in prange(n_fluid, n_solve):
        out[i, 0] = vel[i, 0]
        out[i, 1] = vel[i, 1]
    for i in prange(n_fluid):
        xi = pos[i, 0]
        yi = pos[i, 1]
        sw = 1.0
        sx = vel[i, 0]
        sy = vel[i, 1]
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            if j >= n_solve:
                continue
            dx = pos[j, 0] + images[img[k], 0] - xi
            dy = pos[j, 1] + images[img[k], 1] - yi
            r2 = dx * dx + dy * dy
            if r2 < rf * rf:
                w = 1.0 - np.sqrt(r2) / rf
                sw += w
                sx += w * vel[j, 0]
                sy += w * vel[j, 1]
        out[i, 0] = sx / sw
        out[i, 1] = sy / sw


STRAIN_MPS, STRAIN_CORRECTED, STRAIN_CORRECTED_FLUID = 0, 1, 2
"""The velocity gradients of the k-epsilon strain rate (``k_epsilon_advance``'s gradient_mode)."""


@njit(cache=True, parallel=True)
def k_epsilon_advance(pos, vel, images, start, nbr, img, n_fluid, n_solve, re_nd, grad_coeff, re, lap_coeff, nu, k,
                      eps, nu_t, wall_layer, wall_offset, dt, c_mu, c1, c2, sigma_k, sigma_eps, kappa, k_min, eps_min,
                      strain2, wall_dist, k_out, eps_out, gradient_mode, n0_nd, wall_production, e_log, y_plus_lam,
                      stress_vel, molecular_nu, wall_function_stress, acc):
    """One step of the standard k-epsilon model (Launder & Spalding 1974) on the particles, which
    carry k and epsilon (a Lagrangian frame, so no advection term):

        Dk/Dt   = P - eps + div((nu + nu_t/sigma_k) grad k),
        Deps/Dt = (eps/k)(C1 P - C2 eps) + div((nu + nu_t/sigma_eps) grad eps),

    P = nu_t 2 S:S, nu_t = C_mu k^2/eps (passed in, of the k and eps passed), S the strain rate of
    ``vel`` from the MPS velocity gradient (d/n0) sum (u_j - u_i) (x) r_ij w / r^2 within ``re_nd``
    over fluid and wall neighbours (walls at rest; as ``_strain2``), written to
    ``strain2`` (2 S:S), with the distance y to the wall surface in ``wall_dist`` (that to the
    nearest wall neighbour less ``wall_offset``, half a spacing; inf if none); one sweep over the
    neighbours serves both and the diffusion.  Diffusion by the
    Laplacian model with the pair's mean diffusivity over fluid neighbours only (zero flux through
    walls and the free surface); the sinks implicitly (k/(1 + dt eps/k)), so k and eps stay positive at any dt.  Within
    ``wall_layer`` of the wall surface eps takes the log-law value C_mu^0.75 k^1.5 / (kappa y) of the
    standard wall function (OpenFOAM's epsilonWallFunction).

    ``gradient_mode`` (the velocity gradient of S): STRAIN_MPS, the sums above; STRAIN_CORRECTED,
    the same sums with the correction matrix C_i = [(1/n0) sum w r (x) r / r^2]^-1 (GC) in place of
    d/n0 (``n0_nd``: the number density's n0), exact for a linear field on a truncated support;
    STRAIN_CORRECTED_FLUID, that over fluid neighbours only (the wall's zero velocity left out, as
    a cell-centred gradient leaves it out of every cell but the wall-adjacent one).
    ``wall_production``: within ``wall_layer`` P is the wall function's,
    (nu + nu_t,w) (|u_i| / y) C_mu^0.25 k^0.5 / (kappa y), nu_t,w the nutkWallFunction value
    (``e_log``, ``y_plus_lam``) - OpenFOAM's epsilonWallFunction replaces G so in wall cells -
    instead of nu_t 2 S:S.

    The same sweep adds the momentum stress to ``acc`` (skipped when it has no rows): the
    ``eddy_viscous_acceleration`` sum of ``stress_vel`` with the nu_t passed in, i.e. that of the
    step's start, as interFoam solves its momentum with the nut of the last turbulence correct;
    ``molecular_nu`` folded in, and wall pairs taking the wall function's nu_t,w of the k passed
    (``wall_function_stress``) or the particle's own nu_t.  One neighbour sweep fewer a step."""
    r_far2 = max(re_nd, re) ** 2
    stress = acc.shape[0] > 0
    for i in prange(n_fluid):
        xi = pos[i, 0]
        yi = pos[i, 1]
        nut_i = nu_t[i]
        dk = 0.0
        de = 0.0
        gxx = 0.0
        gxy = 0.0
        gyx = 0.0
        gyy = 0.0
        mxx = 0.0
        mxy = 0.0
        myy = 0.0
        dmin2 = np.inf
        ax = 0.0
        ay = 0.0
        awx = 0.0
        awy = 0.0
        for m in range(start[i], start[i + 1]):
            j = nbr[m]
            if j >= n_solve:
                continue
            dx = pos[j, 0] + images[img[m], 0] - xi
            dy = pos[j, 1] + images[img[m], 1] - yi
            r2 = dx * dx + dy * dy
            if j >= n_fluid and r2 < dmin2:
                dmin2 = r2
            if r2 >= r_far2:
                continue
            r = np.sqrt(r2)  # once for both radii (weight floors it)
            if r2 < re_nd * re_nd and (gradient_mode != STRAIN_CORRECTED_FLUID or j < n_fluid):
                f = weight(r, re_nd) / max(r2, (_R_FLOOR * re_nd) ** 2)
                dux = vel[j, 0] - vel[i, 0]
                duy = vel[j, 1] - vel[i, 1]
                gxx += f * dux * dx
                gxy += f * dux * dy
                gyx += f * duy * dx
                gyy += f * duy * dy
                if gradient_mode != STRAIN_MPS:
                    mxx += f * dx * dx
                    mxy += f * dx * dy
                    myy += f * dy * dy
            if r2 < re * re:
                w = weight(r, re)
                if j < n_fluid:
                    nut_ij = 0.5 * (nut_i + nu_t[j])
                    dk += (nu + nut_ij / sigma_k) * (k[j] - k[i]) * w
                    de += (nu + nut_ij / sigma_eps) * (eps[j] - eps[i]) * w
                    if stress:
                        ax += (molecular_nu + nut_ij) * (stress_vel[j, 0] - stress_vel[i, 0]) * w
                        ay += (molecular_nu + nut_ij) * (stress_vel[j, 1] - stress_vel[i, 1]) * w
                elif stress:  # a wall pair: its nu_t below, once the wall distance is known
                    awx += (stress_vel[j, 0] - stress_vel[i, 0]) * w
                    awy += (stress_vel[j, 1] - stress_vel[i, 1]) * w
        if gradient_mode != STRAIN_MPS:
            # grad u_a = C (b_a / n0), b_a = (g_ax, g_ay); written as d/n0 times C b_a / d.
            cxx, cxy, cyy = _correction_matrix(mxx, mxy, myy, n0_nd)
            gxx, gxy = (cxx * gxx + cxy * gxy) / 2.0, (cxy * gxx + cyy * gxy) / 2.0
            gyx, gyy = (cxx * gyx + cxy * gyy) / 2.0, (cxy * gyx + cyy * gyy) / 2.0
        s2 = _strain2_of_gradient(gxx, gxy, gyx, gyy, grad_coeff)
        # y: the distance to the wall surface, which lies half a spacing short of the nearest wall
        # particle (the first row's y is d0/2, as a wall-adjacent cell centre's in OpenFOAM).
        y_wall = max(np.sqrt(dmin2) - wall_offset, 0.2 * wall_offset)
        strain2[i] = s2
        wall_dist[i] = y_wall
        if stress:
            nut_w = _wall_function_nu_t(k[i], y_wall, nu, c_mu, kappa, e_log, y_plus_lam) if wall_function_stress \
                else nut_i
            acc[i, 0] += lap_coeff * (ax + (molecular_nu + nut_w) * awx)
            acc[i, 1] += lap_coeff * (ay + (molecular_nu + nut_w) * awy)
        production = nut_i * s2
        if wall_production and y_wall < wall_layer:
            ck = c_mu ** 0.25 * np.sqrt(k[i])
            nut_w = _wall_function_nu_t(k[i], y_wall, nu, c_mu, kappa, e_log, y_plus_lam)
            speed = np.sqrt(vel[i, 0] ** 2 + vel[i, 1] ** 2)
            production = (nu + nut_w) * (speed / y_wall) * ck / (kappa * y_wall)
        kn = (k[i] + dt * (production + lap_coeff * dk)) / (1.0 + dt * eps[i] / k[i])
        kn = max(kn, k_min)
        if y_wall < wall_layer:
            en = c_mu ** 0.75 * kn ** 1.5 / (kappa * y_wall)
        else:
            en = (eps[i] + dt * (c1 * eps[i] / k[i] * production + lap_coeff * de)) / (1.0 + dt * c2 * eps[i] / k[i])
        k_out[i] = kn
        eps_out[i] = max(en, eps_min)


@njit(cache=True, parallel=True)
def wall_function_eddy_viscosity(k, wall_dist, nu, c_mu, kappa, e_log, y_plus_lam, out):
    """The standard wall function's eddy viscosity (OpenFOAM's nutkWallFunction) of each fluid
    particle, for its wall pairs: y+ = C_mu^0.25 k^0.5 y / nu, nu_t,w = nu (kappa y+ / ln(E y+) - 1)
    above y+_lam, 0 below; y = ``wall_dist``, the distance to the wall surface."""
    for i in prange(out.shape[0]):
        out[i] = _wall_function_nu_t(k[i], wall_dist[i], nu, c_mu, kappa, e_log, y_plus_lam)


@njit(cache=True, inline="always")
def _wall_function_nu_t(k, y, nu, c_mu, kappa, e_log, y_plus_lam):
    """nutkWallFunction: nu (kappa y+ / ln(E y+) - 1) above y+_lam, 0 below or with no wall in reach."""
    yp = c_mu ** 0.25 * np.sqrt(k) * y / nu
    if yp > y_plus_lam and np.isfinite(yp):
        return nu * (kappa * yp / np.log(e_log * yp) - 1.0)
    return 0.0  # viscous sublayer, or no wall within reach (then unused)


# PPE row status.
UNKNOWN = 0
DIRICHLET = 1  # free surface: p = 0 (seed eq. (15))
INACTIVE = 2  # wall particle with no fluid within the Laplacian radius: left out of the PPE


@njit(cache=True, parallel=True)
def ppe_status(pos, images, start, nbr, img, n_fluid, n_solve, n_star, beta_n0, re_nd, min_count, re_lap, status):
    """Free surface n*_i < beta n0 -> DIRICHLET; wall particles out of the fluid's reach -> INACTIVE.

    With ``min_count`` > 0 the surface needs a second sign too: fewer than ``min_count`` neighbours
    within re_nd (a particle beside a small void keeps its count and stays in the PPE).
    """
    re2 = re_lap * re_lap
    rn2 = re_nd * re_nd
    for i in prange(n_solve):
        xi = pos[i, 0]
        yi = pos[i, 1]
        if n_star[i] < beta_n0:
            surface = True
            if min_count > 0:
                c = 0
                for k in range(start[i], start[i + 1]):
                    j = nbr[k]
                    dx = pos[j, 0] + images[img[k], 0] - xi
                    dy = pos[j, 1] + images[img[k], 1] - yi
                    if dx * dx + dy * dy < rn2:
                        c += 1
                surface = c < min_count
            if surface:
                status[i] = DIRICHLET
                continue
        st = UNKNOWN
        if i >= n_fluid:
            st = INACTIVE
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                if j < n_fluid:
                    dx = pos[j, 0] + images[img[k], 0] - xi
                    dy = pos[j, 1] + images[img[k], 1] - yi
                    if dx * dx + dy * dy < re2:
                        st = UNKNOWN
                        break
        status[i] = st


@njit(cache=True, parallel=True, fastmath=_PAIR_SUMS)
def assemble_ppe(pos, images, start, nbr, img, n_solve, status, source, re_lap, rhs_coeff, diag_shift):
    """The pressure Poisson equation as a symmetric positive definite CSR system A p = b.

    Koshizuka & Oka's PPE <lap p>_i = -(rho/dt^2) s_i (the seed's eq. (13) with the sign the method
    needs, see notes; s_i = (n*_i - n0)/n0 for the density source) with the Laplacian model
    (2d/(lambda n0_lap)) sum (p_j - p_i) w, multiplied by -lambda n0_lap/(2d):
    sum_j w_ij (p_i - p_j) = rhs_coeff s_i, rhs_coeff = lambda n0_lap rho / (2 d dt^2).
    Dirichlet neighbours (p = 0) add to the diagonal only; inactive walls and dummies are left out.
    ``diag_shift`` adds artificial compressibility: lambda n0_lap rho kappa / (2 d dt^2).
    One row per fluid and wall particle, so the size never changes: a particle that is not UNKNOWN
    has the row p_i = 0 (identity, decoupled), which lets a preconditioner outlive one step.
    """
    # One pass: row i goes into its own slots (at most its Verlet neighbours + the diagonal, at
    # start[i] + i), then the rows are packed.
    slot_idx = np.empty(start[n_solve] + n_solve, np.int32)
    slot_val = np.empty(start[n_solve] + n_solve, np.float64)
    counts = np.zeros(n_solve + 1, np.int64)
    b = np.zeros(n_solve, np.float64)
    for i in prange(n_solve):
        q0 = start[i] + i
        slot_idx[q0] = i
        if status[i] != UNKNOWN:
            slot_val[q0] = 1.0
            counts[i + 1] = 1
            continue
        q = q0 + 1
        xi = pos[i, 0]
        yi = pos[i, 1]
        diag = 0.0
        for k in range(start[i], start[i + 1]):
            # Branch-free (``weight_r2``): every pair is written to the next slot, which only
            # advances for a coupling (w > 0 to an unknown).
            j = nbr[k]
            jj = min(j, n_solve - 1)  # a dummy's status is never read: its weight is zeroed
            dx = pos[j, 0] + images[img[k], 0] - xi
            dy = pos[j, 1] + images[img[k], 1] - yi
            st = status[jj]
            w = weight_r2(dx * dx + dy * dy, re_lap) * (1.0 if (j < n_solve) & (st != INACTIVE) else 0.0)
            diag += w
            slot_idx[q] = j
            slot_val[q] = -w
            q += 1 if (w > 0.0) & (st == UNKNOWN) else 0
        slot_val[q0] = diag + diag_shift
        counts[i + 1] = q - q0
        b[i] = rhs_coeff * source[i]
    indptr = np.cumsum(counts)
    indices = np.empty(indptr[-1], np.int32)
    data = np.empty(indptr[-1], np.float64)
    for i in prange(n_solve):
        q0 = start[i] + i
        for c in range(indptr[i + 1] - indptr[i]):
            indices[indptr[i] + c] = slot_idx[q0 + c]
            data[indptr[i] + c] = slot_val[q0 + c]
    return indptr, indices, data, b


@njit(cache=True, parallel=True)
def csr_matvec(indptr, indices, data, x, out):
    for r in prange(out.shape[0]):
        s = 0.0
        for q in range(indptr[r], indptr[r + 1]):
            s += data[q] * x[indices[q]]
        out[r] = s


@njit(cache=True, parallel=True)
def dot(a, b):
    s = 0.0
    for i in prange(a.shape[0]):
        s += a[i] * b[i]
    return s


@njit(cache=True, parallel=True)
def relative_residual(indptr, indices, data, b, x):
    """||b - A x|| / ||b|| (1 where ||b|| = 0 and x != 0, 0 where both vanish), in one sweep."""
    nb2 = 0.0
    nr2 = 0.0
    for row in prange(b.shape[0]):
        s = b[row]
        for q in range(indptr[row], indptr[row + 1]):
            s -= data[q] * x[indices[q]]
        nr2 += s * s
        nb2 += b[row] * b[row]
    nb = np.sqrt(nb2)
    nr = np.sqrt(nr2)
    if nb == 0.0:
        return 0.0 if nr == 0.0 else 1.0
    return nr / nb


@njit(cache=True, parallel=True)
def _pcg_update(x, r, p, ap, z, inv_diag, alpha):
    """x += alpha p; r -= alpha Ap; z = M^-1 r; returns (r.z, r.r)."""
    rz = 0.0
    rr = 0.0
    for i in prange(x.shape[0]):
        x[i] += alpha * p[i]
        ri = r[i] - alpha * ap[i]
        r[i] = ri
        zi = inv_diag[i] * ri
        z[i] = zi
        rz += ri * zi
        rr += ri * ri
    return rz, rr


@njit(cache=True, parallel=True)
def cg_direction(p, z, beta):
    """p = z + beta p."""
    for i in prange(p.shape[0]):
        p[i] = z[i] + beta * p[i]


@njit(cache=True)
def pcg_jacobi(indptr, indices, data, b, x, rtol, max_iterations):
    """Jacobi-preconditioned conjugate gradients from the initial guess x (warm start), in place.

    Stops when ||b - A x|| <= rtol ||b||.  Returns (iterations, relative residual of the recurrence).
    """
    n = b.shape[0]
    nb = np.sqrt(dot(b, b))
    if nb == 0.0:
        x[:] = 0.0
        return 0, 0.0
    inv_diag = np.empty(n)
    for r in range(n):
        d = 0.0
        for q in range(indptr[r], indptr[r + 1]):
            if indices[q] == r:
                d = data[q]
        inv_diag[r] = 1.0 / d if d > 0.0 else 1.0
    ap = np.empty(n)
    csr_matvec(indptr, indices, data, x, ap)
    r = b - ap
    z = inv_diag * r
    p = z.copy()
    rz = dot(r, z)
    rr = dot(r, r)
    tol2 = (rtol * nb) ** 2
    it = 0
    while rr > tol2 and it < max_iterations:
        csr_matvec(indptr, indices, data, p, ap)
        pap = dot(p, ap)
        if pap <= 0.0:
            break
        alpha = rz / pap
        rz_new, rr = _pcg_update(x, r, p, ap, z, inv_diag, alpha)
        cg_direction(p, z, rz_new / rz)
        rz = rz_new
        it += 1
    return it, np.sqrt(rr) / nb


@njit(cache=True, inline="always")
def _correction_matrix(mxx, mxy, myy, n0):
    """GC (Khayyer & Gotoh 2011): C = [(1/n0) sum w r (x) r / r^2]^-1 from the raw sums (symmetric:
    xx, xy, yy).  A full lattice gives det = 1/d^2; below a tenth of that the inverse is not
    trusted and d I (the uncorrected form) is kept."""
    dim = 2.0
    mxx /= n0
    mxy /= n0
    myy /= n0
    det = mxx * myy - mxy * mxy
    if det > 0.1 / (dim * dim):
        return myy / det, -mxy / det, mxx / det
    return dim, 0.0, dim


_KEY_MAX = np.int64(0x7FFFFFFFFFFFFFFF)


@njit(cache=True, inline="always")
def _order_key(bits):
    """An integer that orders as the float64 whose bits (int64) it is given: the bits themselves
    for a positive float, all but the sign bit flipped for a negative one (-0.0 orders just below
    +0.0).  The map is its own inverse."""
    return bits ^ ((bits >> 63) & _KEY_MAX)


@njit(cache=True, parallel=True, fastmath=_PAIR_SUMS)
def pressure_gradient(pos, images, start, nbr, img, n_fluid, n_solve, p, re, n0, min_form, corrected, out):
    """Seed eq. (3) with the d/n0 the text names: <grad p>_i = (d/n0) sum (p_j - p_hat_i) r_ij w / r^2.

    ``min_form``: p_hat_i = min(p_i, p_j over neighbours within re) (Koshizuka, always repulsive);
    otherwise p_hat_i = p_i (the seed's p_j - p_i).  Neighbours are fluid and wall particles.
    ``corrected`` (GC, Khayyer & Gotoh 2011): d/n0 becomes C_i/n0 with
    C_i = [(1/n0) sum w r_ij (x) r_ij / r^2]^-1, exact for linear fields on truncated supports (free
    surface, walls); where that matrix is near-singular (a few neighbours on a line) d I is kept.

    One pass over the pairs: sum (p_j - p_hat) v_ij = sum p_j v_ij - p_hat sum v_ij (v_ij =
    r_ij w / r^2), so p_hat can come last.  Its minimum is taken over the pressures' order keys
    (``_order_key``: integers, which the vectorised loop reduces; a floating-point minimum kept
    the loop scalar at twice the time), and a second, per-particle pass subtracts it.
    """
    dim = 2.0
    r2_floor = (_R_FLOOR * re) ** 2
    p_key = p.view(np.int64)
    sums = np.empty((n_fluid, 7))  # sum p_j v, sum v (x, y), then C (xx, xy, yy)
    hat_bits = np.empty(n_fluid, np.int64)
    for i in prange(n_fluid):
        xi = pos[i, 0]
        yi = pos[i, 1]
        key_hat = _order_key(p_key[i])
        gx = 0.0
        gy = 0.0
        sx = 0.0
        sy = 0.0
        mxx = 0.0
        mxy = 0.0
        myy = 0.0
        for k in range(start[i], start[i + 1]):
            # Branch-free over the pairs (``weight_r2``): w = 0 beyond re and for dummies.
            j = nbr[k]
            jj = min(j, n_solve - 1)  # a dummy's pressure is never used: its weight is zeroed
            dx = pos[j, 0] + images[img[k], 0] - xi
            dy = pos[j, 1] + images[img[k], 1] - yi
            r2 = max(dx * dx + dy * dy, r2_floor)
            w = weight_r2(r2, re) * (1.0 if j < n_solve else 0.0)
            pj = p[jj]
            if min_form:
                key_hat = min(key_hat, _order_key(p_key[jj]) if w > 0.0 else _KEY_MAX)
            f = w / r2
            gx += pj * f * dx
            gy += pj * f * dy
            sx += f * dx
            sy += f * dy
            if corrected:
                mxx += f * dx * dx
                mxy += f * dx * dy
                myy += f * dy * dy
        cxx, cxy, cyy = dim, 0.0, dim
        if corrected:
            cxx, cxy, cyy = _correction_matrix(mxx, mxy, myy, n0)
        hat_bits[i] = _order_key(key_hat)  # the key map is its own inverse: p_hat's bits
        sums[i, 0] = gx
        sums[i, 1] = gy
        sums[i, 2] = sx
        sums[i, 3] = sy
        sums[i, 4] = cxx
        sums[i, 5] = cxy
        sums[i, 6] = cyy
    p_hat = hat_bits.view(np.float64)
    for i in prange(n_fluid):
        gx = sums[i, 0] - p_hat[i] * sums[i, 2]
        gy = sums[i, 1] - p_hat[i] * sums[i, 3]
        out[i, 0] = (sums[i, 4] * gx + sums[i, 5] * gy) / n0
        out[i, 1] = (sums[i, 5] * gx + sums[i, 6] * gy) / n0


@njit(cache=True, parallel=True, fastmath=_PAIR_SUMS)
def pressure_gradient_shell(pos, images, start, nbr, img, n_fluid, n_solve, p, re, n0, r_shell, n0_shell, out):
    """Corrected gradient plus a first-shell repulsion (this project; docs/notes/2026-12-mps-numerics-measurements.md):

        <grad p>_i = C_i (1/n0) sum_{r < re} (p_j - p_i) r_ij w / r^2
                     + (d/n0_s) sum_{r < r_s} tau_ij r_ij w_s / r^2,

    C_i the GC matrix of Khayyer & Gotoh (2011) (d I where it is near-singular), w_s = r_s/r - 1,
    the pre-stress tau_i = p_i - p_hat_i with p_hat_i = min(p_i, p_j within r_s), and for a pair
    tau_ij = (tau_i + tau_j)/2 between fluid particles, tau_i against a wall.  The first term is
    exact for linear fields on any support; the second is Koshizuka's always-repulsive term,
    restricted to the first neighbour shell (r_s = 1.5 d0).  Why the shell: the repulsive term
    is a pre-stress of size p_i - p_hat_i (about k rho g d0 in still water, k the rows within its
    radius), and a pre-stressed square lattice is unstable to its rows sliding past each other
    when the transverse sum S = sum_{odd columns} d/dy (y w_s / r^2) is positive: S = +0.72 at
    2.1 d0 (growth sqrt(0.88 g/d0), measured by ``python -m mps stability``) but -0.06 at 1.5 d0,
    where the repulsion holds the lattice instead.  A particle at zero pressure (the free
    surface's Dirichlet rows; a clipped negative pressure) would get no repulsion in the standard
    form (p_hat_i = p_i = 0), and a free-surface row with none pairs up: it takes as its
    pre-stress the pressure at its centre interpolated from its shell, sum w_s p_j / sum w_s
    (about 0.4 rho g d0 on a still surface, whose particles sit d0/2 under it; zero in a jet whose
    neighbours are all at zero pressure).

    Why the pair pre-stress: with each particle's own tau_i the pair forces are not equal and
    opposite where tau changes (the surface row), a circulatory stiffness that does work on a
    gravity wave; with tau_ij the pair forces between fluid particles cancel (momentum).
    Measured: docs/notes/2026-12-docstring-measurements.md.

    Two passes over the pairs: the first takes p_hat_i and the interpolated pressure (so tau_i),
    the GC sums and the shell's sums per unit pre-stress; the second adds sum tau_j v_ij over the
    fluid shell (255 us a call on the plunging pool at 10 mm, 2 threads, against 164 us for the one
    pass of the particle's own pre-stress).  Branch-free in the pairs, as ``pressure_gradient``: the
    weights are zero beyond their radius and for dummies, sum (p_j - p_i) v_ij = sum p_j v_ij -
    p_i sum v_ij, and p_hat is reduced over the pressures' order keys.
    """
    dim = 2.0
    r2_floor = (_R_FLOOR * re) ** 2
    p_key = p.view(np.int64)
    # Per particle: sum p_j v, sum v (x, y) with v = r_ij w / r^2; the GC sums (xx, xy, yy); the
    # shell's sums of r_ij w_s / r^2 (x, y) over every solved neighbour and over fluid ones.
    sums = np.empty((n_fluid, 13))
    hat_bits = np.empty(n_fluid, np.int64)
    for i in prange(n_fluid):
        xi = pos[i, 0]
        yi = pos[i, 1]
        key_hat = _order_key(p_key[i])
        gx = 0.0
        gy = 0.0
        vx = 0.0
        vy = 0.0
        mxx = 0.0
        mxy = 0.0
        myy = 0.0
        sx = 0.0
        sy = 0.0
        fx = 0.0
        fy = 0.0
        pw = 0.0
        ws = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            jj = min(j, n_solve - 1)  # a dummy's pressure is never used: its weights are zeroed
            dx = pos[j, 0] + images[img[k], 0] - xi
            dy = pos[j, 1] + images[img[k], 1] - yi
            r2 = max(dx * dx + dy * dy, r2_floor)
            solved = 1.0 if j < n_solve else 0.0
            fluid = 1.0 if j < n_fluid else 0.0
            r = np.sqrt(r2)
            w = max(re / r - 1.0, 0.0) * solved  # zero beyond re
            w_s = max(r_shell / r - 1.0, 0.0) * solved  # zero beyond the shell
            pj = p[jj]
            key_hat = min(key_hat, _order_key(p_key[jj]) if w_s > 0.0 else _KEY_MAX)
            f = w / r2
            gx += pj * f * dx
            gy += pj * f * dy
            vx += f * dx
            vy += f * dy
            mxx += f * dx * dx
            mxy += f * dx * dy
            myy += f * dy * dy
            fs = w_s / r2
            sx += fs * dx
            sy += fs * dy
            fx += fluid * fs * dx
            fy += fluid * fs * dy
            pw += w_s * pj
            ws += w_s
        hat_bits[i] = _order_key(key_hat)  # the key map is its own inverse: p_hat's bits
        sums[i, 0] = gx
        sums[i, 1] = gy
        sums[i, 2] = vx
        sums[i, 3] = vy
        sums[i, 4] = mxx
        sums[i, 5] = mxy
        sums[i, 6] = myy
        sums[i, 7] = sx
        sums[i, 8] = sy
        sums[i, 9] = fx
        sums[i, 10] = fy
        sums[i, 11] = pw
        sums[i, 12] = ws
    p_hat = hat_bits.view(np.float64)
    tau = np.empty(n_fluid)
    for i in prange(n_fluid):
        bias = p[i] - p_hat[i]
        if p[i] == 0.0 and sums[i, 12] > 0.0:
            # Zero pressure (a free-surface row, or a clipped one): the pre-stress of the pressure
            # at the particle's centre, interpolated from its shell, which keeps the row from
            # pairing up; in a jet whose neighbours are all at zero pressure it is zero.
            bias = sums[i, 11] / sums[i, 12]
        tau[i] = max(bias, 0.0)
    for i in prange(n_fluid):
        xi = pos[i, 0]
        yi = pos[i, 1]
        tx = 0.0
        ty = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            jf = min(j, n_fluid - 1)
            dx = pos[j, 0] + images[img[k], 0] - xi
            dy = pos[j, 1] + images[img[k], 1] - yi
            r2 = max(dx * dx + dy * dy, r2_floor)
            fluid = 1.0 if j < n_fluid else 0.0
            fs = tau[jf] * fluid * max(r_shell / np.sqrt(r2) - 1.0, 0.0) / r2
            tx += fs * dx
            ty += fs * dy
        pi = p[i]
        gx = sums[i, 0] - pi * sums[i, 2]
        gy = sums[i, 1] - pi * sums[i, 3]
        t = tau[i]
        # sum tau_ij v_ij = tau_i (sum over all - sum over fluid / 2) + (sum tau_j v over fluid) / 2
        shx = t * (sums[i, 7] - 0.5 * sums[i, 9]) + 0.5 * tx
        shy = t * (sums[i, 8] - 0.5 * sums[i, 10]) + 0.5 * ty
        cxx, cxy, cyy = _correction_matrix(sums[i, 4], sums[i, 5], sums[i, 6], n0)
        out[i, 0] = (cxx * gx + cxy * gy) / n0 + dim * shx / n0_shell
        out[i, 1] = (cxy * gx + cyy * gy) / n0 + dim * shy / n0_shell


@njit(cache=True, parallel=True)
def scalar_gradient(pos, images, start, nbr, img, n_rows, n_solve, phi, re, coeff, out):
    """<grad phi>_i = (d/n0) sum (phi_j - phi_i) r_ij w / r^2 over fluid and wall neighbours."""
    for i in prange(n_rows):
        xi = pos[i, 0]
        yi = pos[i, 1]
        gx = 0.0
        gy = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            if j >= n_solve:
                continue
            dx = pos[j, 0] + images[img[k], 0] - xi
            dy = pos[j, 1] + images[img[k], 1] - yi
            r2 = dx * dx + dy * dy
            if r2 < re * re:
                f = (phi[j] - phi[i]) * weight(np.sqrt(r2), re) / max(r2, (_R_FLOOR * re) ** 2)
                gx += f * dx
                gy += f * dy
        out[i, 0] = coeff * gx
        out[i, 1] = coeff * gy


@njit(cache=True, parallel=True)
def scalar_laplacian(pos, images, start, nbr, img, n_rows, n_solve, phi, re, coeff, out):
    """<lap phi>_i = (2d/(lambda n0)) sum (phi_j - phi_i) w over fluid and wall neighbours."""
    for i in prange(n_rows):
        xi = pos[i, 0]
        yi = pos[i, 1]
        s = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            if j >= n_solve:
                continue
            dx = pos[j, 0] + images[img[k], 0] - xi
            dy = pos[j, 1] + images[img[k], 1] - yi
            s += (phi[j] - phi[i]) * weight(np.sqrt(dx * dx + dy * dy), re)
        out[i] = coeff * s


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


_COLLISION_SLOTS = 8


@njit(cache=True, parallel=True)
def _collision_candidates(pos, images, start, nbr, img, n_fluid, n_solve, scan2, slots):
    """The list entries k of the pairs (each once, as ``collide`` visits them) closer than
    sqrt(scan2), up to ``_COLLISION_SLOTS`` per row in rows of ``_COLLISION_SLOTS`` + 1 slots
    (the last one scratch); returns each row's count (a parallel scan).

    Branch-free: every entry is written to the row's next slot, which only advances for a
    candidate.  A branch on the pair's order (j > i, half the fluid pairs in no predictable order)
    made this scan cost as much as a number-density sweep."""
    width = _COLLISION_SLOTS + 1
    counts = np.zeros(n_fluid, np.int64)
    for i in prange(n_fluid):
        xi = pos[i, 0]
        yi = pos[i, 1]
        c = 0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            dx = pos[j, 0] + images[img[k], 0] - xi
            dy = pos[j, 1] + images[img[k], 1] - yi
            slots[i * width + min(c, _COLLISION_SLOTS)] = k
            # The rare close pair first: the order test after it is then seldom evaluated.
            close = dx * dx + dy * dy < scan2
            c += 1 if close and (j < n_solve) and ((j >= n_fluid) or (j > i) or (img[k] != 0)) else 0
        counts[i] = c
    return counts


@njit(cache=True)
def _collide_pair(pos, vel, images, i, j, im, n_fluid, d2, restitution, dt):
    """One pair of ``collide``; True if it collided."""
    dx = pos[j, 0] + images[im, 0] - pos[i, 0]
    dy = pos[j, 1] + images[im, 1] - pos[i, 1]
    r2 = dx * dx + dy * dy
    if r2 >= d2 or r2 == 0.0:
        return False
    r = np.sqrt(r2)
    nx = dx / r
    ny = dy / r
    vn = (vel[i, 0] - vel[j, 0]) * nx + (vel[i, 1] - vel[j, 1]) * ny
    if vn <= 0.0:
        return False
    if j < n_fluid:
        jmp = 0.5 * (1.0 + restitution) * vn
        vel[i, 0] -= jmp * nx
        vel[i, 1] -= jmp * ny
        vel[j, 0] += jmp * nx
        vel[j, 1] += jmp * ny
        pos[i, 0] -= dt * jmp * nx
        pos[i, 1] -= dt * jmp * ny
        pos[j, 0] += dt * jmp * nx
        pos[j, 1] += dt * jmp * ny
    else:
        jmp = (1.0 + restitution) * vn
        vel[i, 0] -= jmp * nx
        vel[i, 1] -= jmp * ny
        pos[i, 0] -= dt * jmp * nx
        pos[i, 1] -= dt * jmp * ny
    return True


@njit(cache=True)
def collide(pos, vel, images, start, nbr, img, n_fluid, n_solve, distance, restitution, dt):
    """Collision step: a fluid pair (or fluid-wall pair) closer than ``distance`` that approaches
    loses its approach speed along the pair line, with restitution e (equal masses: each particle
    takes half the impulse; a wall is immovable).  Positions move with the velocity change.
    Sequential over pairs, each pair once (j > i for fluid pairs), so momentum is conserved exactly
    in fluid-fluid collisions.  Returns the number of collisions.

    A parallel scan first picks the pairs closer than 1.5 ``distance``; the sequential pass then
    visits only those, in the same order as a pass over every pair.  A pair outside could only
    join by earlier collisions of the same pass moving its particles 0.5 ``distance`` towards
    each other (each moves by dt |du|, a few percent of d0 at the Courant dt in these flows);
    it would then collide at the next step.  A row with more candidates than slots falls back
    to the pass over every pair."""
    d2 = distance * distance
    slots = np.empty(n_fluid * (_COLLISION_SLOTS + 1), np.int64)
    counts = _collision_candidates(pos, images, start, nbr, img, n_fluid, n_solve, 2.25 * d2, slots)
    count = 0
    if n_fluid > 0 and counts.max() > _COLLISION_SLOTS:
        for i in range(n_fluid):
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                if j >= n_solve or (j < n_fluid and j <= i and img[k] == 0):
                    continue
                if _collide_pair(pos, vel, images, i, j, img[k], n_fluid, d2, restitution, dt):
                    count += 1
        return count
    for i in range(n_fluid):
        for c in range(counts[i]):
            k = slots[i * (_COLLISION_SLOTS + 1) + c]
            if _collide_pair(pos, vel, images, i, nbr[k], img[k], n_fluid, d2, restitution, dt):
                count += 1
    return count


# ---------------------------------------------------------------------------------------------
# Two-level preconditioned CG in one call: the coarse solve uses the LU factors SuperLU computed
# (Pr A_c Pc = L U), so no step of the iteration returns to Python.


@njit(cache=True)
def lu_solve_csc(l_ptr, l_idx, l_val, u_ptr, u_idx, u_val, perm_r, perm_c, b, work, x):
    """x = A^-1 b from Pr A Pc = L U (scipy's SuperLU factors, CSC with sorted row indices;
    L unit lower, U upper triangular): L U y = Pr b, x = Pc y."""
    n = b.shape[0]
    for i in range(n):
        work[perm_r[i]] = b[i]
    for j in range(n):  # forward: L y = w (unit diagonal stored first in each column)
        yj = work[j]
        for q in range(l_ptr[j], l_ptr[j + 1]):
            i = l_idx[q]
            if i > j:
                work[i] -= l_val[q] * yj
    for j in range(n - 1, -1, -1):  # backward: U y = w (diagonal last in each column)
        d = u_val[u_ptr[j + 1] - 1]
        yj = work[j] / d
        work[j] = yj
        for q in range(u_ptr[j], u_ptr[j + 1] - 1):
            work[u_idx[q]] -= u_val[q] * yj
    for i in range(n):
        x[i] = work[perm_c[i]]


@njit(cache=True)
def coarse_matrix(indptr, indices, data, agg, n_agg):
    """A_c = P^T A P in CSR (sorted columns) for the piecewise-constant aggregation P (row i in
    aggregate agg[i], -1: in none): (A_c)_IJ = sum of a_ij over i in I, j in J.  O(nnz) with a
    dense marker per coarse row; A_c is symmetric when A is, so the arrays also read as its CSC."""
    n = indptr.shape[0] - 1
    count = np.zeros(n_agg + 1, np.int64)
    for i in range(n):
        if agg[i] >= 0:
            count[agg[i] + 1] += 1
    first = np.cumsum(count)
    members = np.empty(first[-1], np.int64)
    fill = first[:-1].copy()
    for i in range(n):
        if agg[i] >= 0:
            members[fill[agg[i]]] = i
            fill[agg[i]] += 1
    marker = np.full(n_agg, -1, np.int64)
    acc = np.zeros(n_agg)
    cols = np.empty(n_agg, np.int64)
    c_ptr = np.zeros(n_agg + 1, np.int64)
    c_idx = np.empty(max(indptr[-1], 1), np.int64)
    c_val = np.empty(max(indptr[-1], 1))
    nnz = 0
    for big in range(n_agg):
        m = 0
        for t in range(first[big], first[big + 1]):
            i = members[t]
            for q in range(indptr[i], indptr[i + 1]):
                col = agg[indices[q]]
                if col < 0:
                    continue
                if marker[col] != big:
                    marker[col] = big
                    acc[col] = 0.0
                    cols[m] = col
                    m += 1
                acc[col] += data[q]
        for t in range(1, m):  # insertion sort: a coarse row has ~10 columns
            v = cols[t]
            u = t - 1
            while u >= 0 and cols[u] > v:
                cols[u + 1] = cols[u]
                u -= 1
            cols[u + 1] = v
        for t in range(m):
            c_idx[nnz] = cols[t]
            c_val[nnz] = acc[cols[t]]
            nnz += 1
        c_ptr[big + 1] = nnz
    return c_ptr, c_idx[:nnz].copy(), c_val[:nnz].copy()


@njit(cache=True, parallel=True)
def _smooth(indptr, indices, data, r, z, inv_diag, omega, first):
    """One damped-Jacobi sweep on A z = r in place: z += omega D^-1 (r - A z) (z = 0 when ``first``)."""
    n = r.shape[0]
    if first:
        for i in prange(n):
            z[i] = omega * inv_diag[i] * r[i]
        return
    t = np.empty(n)
    for row in prange(n):
        s = 0.0
        for q in range(indptr[row], indptr[row + 1]):
            s += data[q] * z[indices[q]]
        t[row] = r[row] - s
    for i in prange(n):
        z[i] += omega * inv_diag[i] * t[i]


@njit(cache=True, parallel=True)
def _coarse_correct(indptr, indices, data, agg, r, rc, zc, work, l_ptr, l_idx, l_val, u_ptr, u_idx,
                    u_val, perm_r, perm_c, z, z_is_zero):
    """z += P A_c^-1 P^T (r - A z): the exact coarse correction of the current residual."""
    n = r.shape[0]
    if z_is_zero:
        t = r  # the residual itself: no product, no copy
    else:
        t = np.empty(n)
        for row in prange(n):
            s = 0.0
            for q in range(indptr[row], indptr[row + 1]):
                s += data[q] * z[indices[q]]
            t[row] = r[row] - s
    rc[:] = 0.0
    for i in range(n):  # scatter onto the aggregates: sequential (a race otherwise)
        if agg[i] >= 0:
            rc[agg[i]] += t[i]
    lu_solve_csc(l_ptr, l_idx, l_val, u_ptr, u_idx, u_val, perm_r, perm_c, rc, work, zc)
    for i in prange(n):
        if agg[i] >= 0:
            z[i] += zc[agg[i]]


@njit(cache=True)
def _two_level_precondition(indptr, indices, data, agg, inv_diag, omega, r, rc, zc, work, l_ptr, l_idx,
                            l_val, u_ptr, u_idx, u_val, perm_r, perm_c, z):
    """z = M^-1 r.  omega = 0: the additive cycle M^-1 = D^-1 + P B P^T (B = A_c^-1 from the LU
    factors).  omega > 0: the symmetric cycle, Jacobi pre-sweep, exact coarse correction, Jacobi
    post-sweep.  M^-1 = W(2W^-1 - A)W + (I - WA) P B P^T (I - AW) with W = omega D^-1: SPD for
    any SPD coarse inverse B (a stale one included) when 2W^-1 - A is, i.e. omega < 2 / lambda_max(D^-1 A);
    the PPE matrix is weakly diagonally dominant (lambda_max <= 2), so omega < 1 suffices."""
    if omega == 0.0:
        z[:] = 0.0
        if rc.shape[0] > 0:
            _coarse_correct(indptr, indices, data, agg, r, rc, zc, work, l_ptr, l_idx, l_val, u_ptr, u_idx,
                            u_val, perm_r, perm_c, z, True)
        for i in range(r.shape[0]):
            z[i] += inv_diag[i] * r[i]
        return
    _smooth(indptr, indices, data, r, z, inv_diag, omega, True)
    if rc.shape[0] > 0:
        _coarse_correct(indptr, indices, data, agg, r, rc, zc, work, l_ptr, l_idx, l_val, u_ptr, u_idx,
                        u_val, perm_r, perm_c, z, False)
    _smooth(indptr, indices, data, r, z, inv_diag, omega, False)


@njit(cache=True)
def pcg_two_level(indptr, indices, data, b, x, inv_diag, agg, n_agg, l_ptr, l_idx, l_val, u_ptr, u_idx,
                  u_val, perm_r, perm_c, omega, rtol, max_iterations, a_ptr, a_idx, a_val, a_diag, partial):
    """CG on A x = b (in place on x) preconditioned by ``_two_level_precondition`` (additive cycle
    for omega = 0, symmetric smoothed cycle for 0 < omega < 1); returns the iterations.
    Stops when ||b - A x|| <= rtol ||b|| (recurrence residual).  Where ``partial`` has rows, the
    iteration's matrix product runs on A's upper triangle (a_ptr, a_idx, a_val, a_diag from
    ``csr_upper``; ``symmetric_matvec_dot``), else on the full CSR."""
    n = b.shape[0]
    nb2 = dot(b, b)
    if nb2 == 0.0:
        x[:] = 0.0
        return 0
    ap = np.empty(n)
    csr_matvec(indptr, indices, data, x, ap)
    r = b - ap
    rc = np.empty(n_agg)
    zc = np.empty(n_agg)
    work = np.empty(n_agg)
    z = np.empty(n)
    _two_level_precondition(indptr, indices, data, agg, inv_diag, omega, r, rc, zc, work, l_ptr, l_idx,
                            l_val, u_ptr, u_idx, u_val, perm_r, perm_c, z)
    p = z.copy()
    rz = dot(r, z)
    rr = dot(r, r)
    tol2 = rtol * rtol * nb2
    it = 0
    while rr > tol2 and it < max_iterations:
        if partial.shape[0] > 0:
            pap = symmetric_matvec_dot(a_ptr, a_idx, a_val, a_diag, p, ap, partial)
        else:
            pap = _matvec_dot(indptr, indices, data, p, ap)
        if pap <= 0.0:
            break
        alpha = rz / pap
        if omega == 0.0 and n < SERIAL_VECTOR_ROWS:
            # Small system: the vector sweeps run on one thread, the update and the coarse
            # residual fused (a parallel region costs more than such a sweep).
            rr = _cg_step_coarse_residual(x, r, p, ap, alpha, agg, rc)
            rz_new = _additive_finish_serial(agg, inv_diag, r, rc, zc, work, l_ptr, l_idx, l_val, u_ptr,
                                             u_idx, u_val, perm_r, perm_c, z)
        elif omega == 0.0:
            rr = _cg_step(x, r, p, ap, alpha)
            # The additive cycle fused: coarse residual, coarse solve, then z and r.z in one sweep.
            rz_new = _additive_precondition_dot(agg, inv_diag, r, rc, zc, work, l_ptr, l_idx, l_val, u_ptr,
                                                u_idx, u_val, perm_r, perm_c, z)
        else:
            rr = _cg_step(x, r, p, ap, alpha)
            _two_level_precondition(indptr, indices, data, agg, inv_diag, omega, r, rc, zc, work, l_ptr,
                                    l_idx, l_val, u_ptr, u_idx, u_val, perm_r, perm_c, z)
            rz_new = dot(r, z)
        if n < SERIAL_VECTOR_ROWS:
            _cg_direction_serial(p, z, rz_new / rz)
        else:
            cg_direction(p, z, rz_new / rz)
        rz = rz_new
        it += 1
    return it


@njit(cache=True)
def _cg_direction_serial(p, z, beta):
    """p = z + beta p on one thread (``SERIAL_VECTOR_ROWS``)."""
    for i in range(p.shape[0]):
        p[i] = z[i] + beta * p[i]


@njit(cache=True, parallel=True)
def _matvec_dot(indptr, indices, data, p, ap):
    """ap = A p; returns p.ap (one sweep instead of two)."""
    s = 0.0
    for row in prange(p.shape[0]):
        t = 0.0
        for q in range(indptr[row], indptr[row + 1]):
            t += data[q] * p[indices[q]]
        ap[row] = t
        s += p[row] * t
    return s


@njit(cache=True, parallel=True)
def csr_upper(indptr, indices, data):
    """The strict upper triangle (columns j > i) of a symmetric CSR matrix, in CSR, and its diagonal:
    half the bytes for ``symmetric_matvec_dot`` to stream."""
    n = indptr.shape[0] - 1
    counts = np.zeros(n + 1, np.int64)
    diag = np.zeros(n)
    for i in prange(n):
        c = 0
        d = 0.0
        for q in range(indptr[i], indptr[i + 1]):
            j = indices[q]
            if j > i:
                c += 1
            elif j == i:
                d += data[q]
        counts[i + 1] = c
        diag[i] = d
    u_ptr = np.cumsum(counts)
    u_idx = np.empty(u_ptr[-1], np.int32)
    u_val = np.empty(u_ptr[-1], np.float64)
    for i in prange(n):
        c = u_ptr[i]
        for q in range(indptr[i], indptr[i + 1]):
            if indices[q] > i:
                u_idx[c] = indices[q]
                u_val[c] = data[q]
                c += 1
    return u_ptr, u_idx, u_val, diag


@njit(cache=True, parallel=True)
def symmetric_matvec_dot(u_ptr, u_idx, u_val, diag, p, ap, partial):
    """ap = A p from A's strict upper triangle and diagonal (``csr_upper``); returns p.ap.

    Each of the partial.shape[0] blocks of rows adds a_ij p_j to its row i and a_ij p_i to row j
    in its own partial sum (rows j of another block would race), then the partials are added:
    the matrix is read once, at half the bytes of ``_matvec_dot``."""
    n = p.shape[0]
    blocks = partial.shape[0]
    for t in prange(blocks):
        acc = partial[t]
        lo = t * n // blocks
        hi = (t + 1) * n // blocks
        acc[lo:] = 0.0  # a block's rows couple only to columns after them
        for i in range(lo, hi):
            pi = p[i]
            s = diag[i] * pi
            for q in range(u_ptr[i], u_ptr[i + 1]):
                j = u_idx[q]
                a = u_val[q]
                s += a * p[j]
                acc[j] += a * pi
            acc[i] += s
    total = 0.0
    for i in prange(n):
        v = 0.0
        for t in range(blocks):
            if i >= t * n // blocks:
                v += partial[t, i]
        ap[i] = v
        total += p[i] * v
    return total


@njit(cache=True, parallel=True)
def _additive_precondition_dot(agg, inv_diag, r, rc, zc, work, l_ptr, l_idx, l_val, u_ptr, u_idx, u_val,
                               perm_r, perm_c, z):
    """z = (D^-1 + P A_c^-1 P^T) r (the additive cycle of ``_two_level_precondition``); returns r.z."""
    n = r.shape[0]
    if rc.shape[0] > 0:
        rc[:] = 0.0
        for i in range(n):  # scatter onto the aggregates: sequential (a race otherwise)
            if agg[i] >= 0:
                rc[agg[i]] += r[i]
        lu_solve_csc(l_ptr, l_idx, l_val, u_ptr, u_idx, u_val, perm_r, perm_c, rc, work, zc)
    s = 0.0
    for i in prange(n):
        zi = inv_diag[i] * r[i]
        if agg[i] >= 0 and rc.shape[0] > 0:
            zi += zc[agg[i]]
        z[i] = zi
        s += r[i] * zi
    return s


SERIAL_VECTOR_ROWS = 16384
"""Below this many rows the CG vector sweeps (axpy, dot, coarse scatter) run on one thread: at the
plunging pool's 1212 rows the parallel ones cost 10 us more per iteration than the sweeps
themselves (measured on 2 cores; the matrix product stays parallel, it halves there)."""


@njit(cache=True)
def _cg_step_coarse_residual(x, r, p, ap, alpha, agg, rc):
    """x += alpha p; r -= alpha Ap; rc = P^T r (the coarse residual, when rc is not empty); returns
    r.r.  One sequential sweep (``SERIAL_VECTOR_ROWS``)."""
    coarse = rc.shape[0] > 0
    if coarse:
        rc[:] = 0.0
    rr = 0.0
    for i in range(x.shape[0]):
        x[i] += alpha * p[i]
        ri = r[i] - alpha * ap[i]
        r[i] = ri
        rr += ri * ri
        if coarse and agg[i] >= 0:
            rc[agg[i]] += ri
    return rr


@njit(cache=True)
def _additive_finish_serial(agg, inv_diag, r, rc, zc, work, l_ptr, l_idx, l_val, u_ptr, u_idx, u_val,
                            perm_r, perm_c, z):
    """The rest of ``_additive_precondition_dot`` once rc = P^T r is formed: the coarse solve, then
    z = D^-1 r + P zc and r.z, on one thread."""
    coarse = rc.shape[0] > 0
    if coarse:
        lu_solve_csc(l_ptr, l_idx, l_val, u_ptr, u_idx, u_val, perm_r, perm_c, rc, work, zc)
    s = 0.0
    for i in range(r.shape[0]):
        zi = inv_diag[i] * r[i]
        if coarse and agg[i] >= 0:
            zi += zc[agg[i]]
        z[i] = zi
        s += r[i] * zi
    return s


@njit(cache=True, parallel=True)
def _cg_step(x, r, p, ap, alpha):
    """x += alpha p; r -= alpha Ap; returns r.r."""
    rr = 0.0
    for i in prange(x.shape[0]):
        x[i] += alpha * p[i]
        ri = r[i] - alpha * ap[i]
        r[i] = ri
        rr += ri * ri
    return rr


@njit(cache=True, parallel=True)
def ppe_rows(indptr, indices, data, agg, inv_diag, unknown, agg_now):
    """Per row of the assembled PPE: 1/diagonal, whether it is an unknown (identity rows, off the
    system, hold a lone 1), and its aggregate (-1 once off the system), in one sweep."""
    for row in prange(indptr.shape[0] - 1):
        d = 0.0
        for q in range(indptr[row], indptr[row + 1]):
            if indices[q] == row:
                d += data[q]
        inv_diag[row] = 1.0 / d
        u = (indptr[row + 1] - indptr[row] > 1) or d != 1.0
        unknown[row] = u
        agg_now[row] = agg[row] if u and row < agg.shape[0] else -1
