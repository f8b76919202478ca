"""Metrics that align two fishway results: pure functions of arrays, either solver on either side."""

from __future__ import annotations

import math

import numpy as np


def velocity_difference(ua: np.ndarray, ub: np.ndarray, u_ref: float) -> dict:
    """Two (m, 2) velocity fields on the same nodes, compared where both are finite (the water
    region both agree is water):

    - rms_difference = sqrt(mean |ua - ub|^2) / u_ref (u_ref: the mean crest velocity);
    - correlation = sum(ua . ub) / sqrt(sum |ua|^2 sum |ub|^2), the vector correlation: 1 for the
      same field up to a positive factor, 0 for unrelated fields, -1 for reversed.
    """
    both = np.isfinite(ua).all(axis=1) & np.isfinite(ub).all(axis=1)
    n = int(both.sum())
    if n == 0 or u_ref <= 0:
        return {"nodes": n, "rms_difference": math.nan, "correlation": math.nan}
    a, b = ua[both], ub[both]
    rms = float(np.sqrt(((a - b) ** 2).sum(axis=1).mean()) / u_ref)
    den = math.sqrt(float((a**2).sum()) * float((b**2).sum()))
    corr = float((a * b).sum() / den) if den > 0 else math.nan
    return {"nodes": n, "rms_difference": rms, "correlation": corr}


def scalar_difference(fa: np.ndarray, fb: np.ndarray, ref: float) -> dict:
    """Two scalar fields on the same nodes: RMS difference / ref and Pearson correlation where both
    are finite."""
    both = np.isfinite(fa) & np.isfinite(fb)
    n = int(both.sum())
    if n < 2 or ref <= 0:
        return {"nodes": n, "rms_difference": math.nan, "correlation": math.nan}
    a, b = fa[both], fb[both]
    rms = float(np.sqrt(((a - b) ** 2).mean()) / ref)
    corr = float(np.corrcoef(a, b)[0, 1]) if a.std() > 0 and b.std() > 0 else math.nan
    return {"nodes": n, "rms_difference": rms, "correlation": corr}


def surface_difference(eta_a, eta_b, mean_depth: float) -> dict:
    """RMS difference of two surface profiles eta(x) on the same stations / the mean depth, over the
    stations where both are defined."""
    a, b = np.asarray(eta_a, float), np.asarray(eta_b, float)
    both = np.isfinite(a) & np.isfinite(b)
    if not both.any() or mean_depth <= 0:
        return {"stations": int(both.sum()), "rms_over_depth": math.nan, "max_abs": math.nan}
    d = a[both] - b[both]
    return {"stations": int(both.sum()), "rms_over_depth": float(np.sqrt((d**2).mean()) / mean_depth),
            "max_abs": float(np.abs(d).max())}


def surface_peak(x, eta, x_from: float, x_to: float) -> dict:
    """Position and height of the surface maximum in [x_from, x_to] (near the downstream weir: a
    streaming feature the seed describes: the surface dips, then peaks just upstream of it)."""
    x, eta = np.asarray(x, float), np.asarray(eta, float)
    sel = (x >= x_from) & (x <= x_to) & np.isfinite(eta)
    if not sel.any():
        return {"x": math.nan, "height": math.nan}
    k = np.flatnonzero(sel)[int(np.argmax(eta[sel]))]
    return {"x": float(x[k]), "height": float(eta[k])}


def dips_then_peaks(x, eta, x_from: float, x_to: float) -> bool:
    """True if, in [x_from, x_to], the surface has a minimum followed downstream by a maximum higher
    than it (seed Fig. 5: 'once it descends, it peaks just upstream of the downstream weir')."""
    x, eta = np.asarray(x, float), np.asarray(eta, float)
    sel = (x >= x_from) & (x <= x_to) & np.isfinite(eta)
    if sel.sum() < 3:
        return False
    es = eta[sel]
    k_min = int(np.argmin(es))
    return k_min < len(es) - 1 and es[k_min + 1:].max() > es[k_min]


def relative_difference(a: float, b: float) -> float:
    """|a - b| / mean(|a|, |b|)."""
    m = 0.5 * (abs(a) + abs(b))
    return abs(a - b) / m if m > 0 else 0.0


def cross_section_profiles(grid, means: dict, stations, u_ref: float) -> dict:
    """Time-mean u(y) of each field in ``means`` ({name: (m, 2) on ``grid``}) in the grid column
    nearest to each station x, and the RMS difference of the two over the nodes both call water,
    divided by u_ref: {x: {"y", name..., "rms_over_u_ref", "nodes"}}."""
    xc, yc = grid.axes
    nx, ny = grid.shape
    (na, ua), (nb, ub) = means.items()
    out = {}
    for x in stations:
        i = int(np.argmin(np.abs(xc - x)))
        a = ua.reshape(nx, ny, 2)[i, :, 0]
        b = ub.reshape(nx, ny, 2)[i, :, 0]
        both = np.isfinite(a) & np.isfinite(b)
        rms = float(np.sqrt(np.mean((a[both] - b[both]) ** 2)) / u_ref) if both.any() and u_ref > 0 else math.nan
        out[float(xc[i])] = {"y": yc.tolist(), na: a.tolist(), nb: b.tolist(), "rms_over_u_ref": rms,
                             "nodes": int(both.sum())}
    return out
