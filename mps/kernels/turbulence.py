"""The turbulence closures' kernels: the Smagorinsky eddy viscosity, the eddy-viscous stress, and the
k-epsilon transport with its wall functions."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .gradient import _correction_matrix
from .weights import _R_FLOOR, floored_sqrt, pair_offset, weight


@njit(cache=True)
def _strain2_of_gradient(gxx, gxy, gyx, gyy, grad_coeff):
    """2 S:S of the velocity gradient grad_coeff * (gxx, gxy; gyx, gyy), S its symmetric part."""
    sxx = grad_coeff * gxx
    syy = grad_coeff * gyy
    sxy = 0.5 * grad_coeff * (gxy + gyx)
    return 2.0 * (sxx * sxx + syy * syy + 2.0 * sxy * sxy)


@njit(cache=True)
def _strain2(i, pos, vel, pairs, n_solve, re, grad_coeff):
    """Particle i's 2 S:S, S the strain rate from the MPS velocity gradient
    (d/n0) sum (u_j - u_i) (x) r_ij w / r^2 over fluid and wall neighbours within ``re`` (walls at
    rest)."""
    images = pairs[0]
    start = pairs[1]
    nbr = pairs[2]
    img = pairs[3]
    xi = pos[i, 0]
    yi = pos[i, 1]
    gxx = 0.0
    gxy = 0.0
    gyx = 0.0
    gyy = 0.0
    for k in range(start[i], start[i + 1]):
        j = nbr[k]
        if j >= np.uint32(n_solve):
            continue
        dx, dy = pair_offset(pos, images, img, j, k, xi, yi)
        r2 = dx * dx + dy * dy
        if r2 < re * re:
            r2 = max(r2, (_R_FLOOR * re) ** 2)
            f = weight(floored_sqrt(r2, 0.0), re) / r2
            dux = vel[j, 0] - vel[i, 0]
            duy = vel[j, 1] - vel[i, 1]
            gxx += f * dux * dx
            gxy += f * dux * dy
            gyx += f * duy * dx
            gyy += f * duy * dy
    return _strain2_of_gradient(gxx, gxy, gyx, gyy, grad_coeff)


@njit(cache=True, parallel=True)
def eddy_viscosity(pos, vel, pairs, n_fluid, n_solve, re, grad_coeff, cs_delta2, out):
    """Smagorinsky sub-particle-scale viscosity nu_t = (Cs Delta)^2 |S| (Gotoh, Shibahara & Sakai
    2001), |S| = sqrt(2 S_ab S_ab) (``_strain2``)."""
    for i in prange(n_fluid):
        out[i] = cs_delta2 * np.sqrt(_strain2(i, pos, vel, pairs, n_solve, re, grad_coeff))


@njit(cache=True, parallel=True)
def eddy_viscous_acceleration(pos, vel, pairs, n_fluid, n_solve, re, coeff, nu, nu_t, nu_t_wall,
                              acc):
    """<div ((nu + nu_t) grad u)>_i ~ (2d/(lambda n0)) sum (nu + nu_ij) (u_j - u_i) w with nu_ij the
    mean of the two particles' eddy viscosities; a wall neighbour (at rest) takes ``nu_t_wall[i]``
    (the particle's own nu_t, or a wall function's).  Added to acc.  ``nu`` > 0 folds the molecular
    term of ``viscous_acceleration`` (seed eq. (6)) into the same sweep; 0 leaves it to that kernel."""
    images = pairs[0]
    start = pairs[1]
    nbr = pairs[2]
    img = pairs[3]
    for i in prange(n_fluid):
        xi = pos[i, 0]
        yi = pos[i, 1]
        ax = 0.0
        ay = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            if j >= np.uint32(n_solve):
                continue
            dx, dy = pair_offset(pos, images, img, j, k, xi, yi)
            r2 = dx * dx + dy * dy
            if r2 < re * re:
                w = weight(floored_sqrt(r2, 0.0), re)
                nu_ij = nu + (0.5 * (nu_t[i] + nu_t[j]) if j < np.uint32(n_fluid) else nu_t_wall[i])
                ax += nu_ij * (vel[j, 0] - vel[i, 0]) * w
                ay += nu_ij * (vel[j, 1] - vel[i, 1]) * w
        acc[i, 0] += coeff * ax
        acc[i, 1] += coeff * ay


@njit(cache=True, parallel=True)
def shepard_velocity(pos, vel, pairs, n_fluid, n_solve, rf, out):
    """Shepard-smoothed velocity of each fluid particle, u_i = sum_j W_ij u_j / sum_j W_ij over
    itself and its fluid and wall neighbours within ``rf`` (walls at their own velocity), with the
    cone W = 1 - r/rf; wall rows of ``out`` keep their velocity.  Reproduces a linear field where
    the support is full; filters particle-scale noise by about the inverse root of the count."""
    images = pairs[0]
    start = pairs[1]
    nbr = pairs[2]
    img = pairs[3]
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
            if j >= np.uint32(n_solve):
                continue
            dx, dy = pair_offset(pos, images, img, j, k, xi, yi)
            r2 = dx * dx + dy * dy
            if r2 < rf * rf:
                w = 1.0 - floored_sqrt(r2, 0.0) / rf
                sw += w
                sx += w * vel[j, 0]
                sy += w * vel[j, 1]
        out[i, 0] = sx / sw
        out[i, 1] = sy / sw


STRAIN_MPS, STRAIN_CORRECTED, STRAIN_CORRECTED_FLUID = 0, 1, 2
"""The velocity gradients of the k-epsilon strain rate (``k_epsilon_advance``'s gradient_mode)."""


@njit(cache=True, parallel=True)
def k_epsilon_advance(pos, vel, pairs, n_fluid, n_solve, operators, model, options, fields, out, stress):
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
    (``wall_function_stress``) or the particle's own nu_t.  One neighbour sweep fewer a step.

    The arguments that travel together, as tuples: ``operators`` (re_nd, grad_coeff, re, lap_coeff,
    n0_nd): the radii and coefficients of the gradient and Laplacian; ``model`` (nu, c_mu, c1, c2,
    sigma_k, sigma_eps, kappa, k_min, eps_min, e_log, y_plus_lam); ``options`` (gradient_mode,
    wall_production, wall_function_stress, wall_layer, wall_offset, dt); ``fields`` (k, eps, nu_t)
    read; ``out`` (k_out, eps_out, strain2, wall_dist) written; ``stress`` (stress_vel,
    molecular_nu, acc)."""
    images = pairs[0]
    start = pairs[1]
    nbr = pairs[2]
    img = pairs[3]
    re_nd = operators[0]
    grad_coeff = operators[1]
    re = operators[2]
    lap_coeff = operators[3]
    n0_nd = operators[4]
    nu = model[0]
    c_mu = model[1]
    c1 = model[2]
    c2 = model[3]
    sigma_k = model[4]
    sigma_eps = model[5]
    kappa = model[6]
    k_min = model[7]
    eps_min = model[8]
    e_log = model[9]
    y_plus_lam = model[10]
    gradient_mode = options[0]
    wall_production = options[1]
    wall_function_stress = options[2]
    wall_layer = options[3]
    wall_offset = options[4]
    dt = options[5]
    k = fields[0]
    eps = fields[1]
    nu_t = fields[2]
    k_out = out[0]
    eps_out = out[1]
    strain2 = out[2]
    wall_dist = out[3]
    stress_vel = stress[0]
    molecular_nu = stress[1]
    acc = stress[2]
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
            if j >= np.uint32(n_solve):
                continue
            dx, dy = pair_offset(pos, images, img, j, m, xi, yi)
            r2 = dx * dx + dy * dy
            if j >= np.uint32(n_fluid) and r2 < dmin2:
                dmin2 = r2
            if r2 >= r_far2:
                continue
            r = floored_sqrt(r2, 0.0)  # once for both radii (weight floors it)
            if r2 < re_nd * re_nd and (gradient_mode != STRAIN_CORRECTED_FLUID or j < np.uint32(n_fluid)):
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
                if j < np.uint32(n_fluid):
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
