"""Diagnostic: where two fishway runs differ, over the developed period, binned along the pool.

Not a test and not a benchmark: it prints what README "Fishway" quotes for the k-epsilon pairing.
Each argument is ``mps=RUN_DIR`` (frames of ``python -m mps run``) or ``vof=CASE_DIR`` (a finished
``python -m openfoam_cases run`` case).  Three tables per run:

- the water layer along the pool: its depth (MPS: particles with n >= 0.5 n0 times d0^2 over the
  band's width; interFoam: alpha-weighted cell area over the band's width), above the floor
  upstream of the weir and above the crest over it, and its mean streamwise velocity q / depth;
- the water by the crest, cell by cell (1 cm): the first row over the crest and the top of the
  upstream weir's face under the crest's downstream edge (MPS: particles a frame, the share of
  frames holding one, the share flagged free surface; interFoam: mean and least alpha);
- the closure's time-mean k (m^2/s^2), epsilon (m^2/s^3) and nu_t (m^2/s) of the water
  (MPS fluid particles; interFoam cells with alpha >= 0.5) in bands of x and in regions, when the
  run carried a RANS closure.

Run: ``python bench/diag_pool.py mps=runs/a vof=runs/b [--from 18]``.
"""

from __future__ import annotations

import argparse
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from mps._scene import SceneError, load_scene  # noqa: E402
from mps._simulation import Constants  # noqa: E402

LAYER_BANDS = ((0.40, 0.45), (0.50, 0.55), (0.55, 0.57), (0.57, 0.58), (0.58, 0.59), (0.59, 0.60))
"""x bands (m) of the layer table, as fractions of the plunging pool (Lp 0.6 m, a 3 cm crest)."""
CLOSURE_BANDS = ((0.0, 0.1), (0.1, 0.2), (0.2, 0.35), (0.35, 0.57))
"""x bands (m) of the closure table (the README's four bands)."""


def _pool(run_or_case: Path) -> tuple[float, float, float, float]:
    """(crest height P, crest upstream edge x, pool length Lp, drop Delta) of the run's scene (m)."""
    fw = load_scene(run_or_case / "scene.toml").fishway
    return fw.weir_height, fw.pool_length - fw.weir_thickness, fw.pool_length, fw.drop


def mps_samples(run: Path, t0: float) -> list[dict]:
    """Per frame: positions, velocities, surface flags and (when present) k, epsilon, nu_t of the
    water particles (fluid with n >= 0.5 n0: spray is not water, as in ``compare._snapshot``)."""
    import meshio

    scene = load_scene(run / "scene.toml")
    n0 = Constants.of(scene).n0_nd
    d0 = scene.geometry.d0
    entries = sorted((float(d.get("timestep")), d.get("file"))
                     for d in ET.parse(run / "frames.pvd").getroot().iter("DataSet"))
    frames = []
    for t, rel in entries:
        if t < t0 - 1e-9:
            continue
        m = meshio.read(run / rel)
        pd = m.point_data
        keep = (pd["kind"] == 0) & (pd["number_density"] >= 0.5 * n0)
        f = {"pos": m.points[keep, :2], "u": pd["velocity"][keep, 0], "area": np.full(int(keep.sum()), d0 * d0)}
        for k, name in (("k", "turbulent_kinetic_energy"), ("eps", "dissipation_rate"), ("nut", "eddy_viscosity"),
                        ("surface", "free_surface")):
            if name in pd:
                f[k] = pd[name][keep]
        frames.append(f)
    return frames


def vof_samples(case: Path, t0: float) -> list[dict]:
    """Per written time: cell centres, alpha-weighted areas, u and (when present) k, epsilon, nut."""
    from foamlib import FoamFieldFile

    from openfoam_cases import read_case_info
    from openfoam_cases._build import cell_centres
    from openfoam_cases._foam import time_dirs

    c = cell_centres(case)
    dx = read_case_info(case)["dx"]
    frames = []
    for t, p in time_dirs(case):
        if t < t0 - 1e-9 or not (p / "alpha.water").exists():
            continue
        alpha = np.asarray(FoamFieldFile(p / "alpha.water").internal_field, float)
        u = np.asarray(FoamFieldFile(p / "U").internal_field, float)[:, 0]
        f = {"pos": c, "u": u, "area": alpha * dx * dx, "water": alpha >= 0.5, "alpha": alpha}
        for k, name in (("k", "k"), ("eps", "epsilon"), ("nut", "nut")):
            if (p / name).exists():
                f[k] = np.asarray(FoamFieldFile(p / name).internal_field, float)
        frames.append(f)
    return frames


def layer_table(frames: list[dict], crest_height: float, crest_x: float) -> list[str]:
    lines = []
    for lo, hi in LAYER_BANDS:
        y0 = crest_height if lo >= crest_x - 1e-9 else 0.0
        depth, flux = [], []
        for f in frames:
            sel = (f["pos"][:, 0] >= lo) & (f["pos"][:, 0] < hi) & (f["pos"][:, 1] > y0)
            depth.append(f["area"][sel].sum() / (hi - lo))
            flux.append((f["area"][sel] * f["u"][sel]).sum() / (hi - lo))
        h, q = float(np.mean(depth)), float(np.mean(flux))
        where = "over the crest" if y0 else "over the floor"
        lines.append(f"  x {lo:.2f}-{hi:.2f} m: depth {h:.4f} m {where}, q {q:.4f} m^2/s, u {q / h:.3f} m/s")
    return lines


def crest_cells(crest_height: float, crest_x: float, pool_length: float, drop: float) -> list[tuple]:
    """(label, x0, y0) of the 1-cm cells: the first row over the crest, and the face's top under
    the crest's downstream edge (the upstream weir's crest is at crest_height + drop)."""
    h = 0.01
    cells = [(f"crest row, x {x:.2f}", x, crest_height) for x in np.arange(crest_x, pool_length - 1e-9, h)]
    top = crest_height + drop
    cells += [(f"face top, x {x:.2f}, y {y:.2f}", x, y) for y in (top - h, top - 2 * h) for x in (0.0, h)]
    return cells


def cell_table(frames: list[dict], cells: list[tuple]) -> list[str]:
    h = 0.01
    lines = []
    for label, x0, y0 in cells:
        per = []
        for f in frames:
            s = (f["pos"][:, 0] >= x0) & (f["pos"][:, 0] < x0 + h) & (f["pos"][:, 1] >= y0) & (f["pos"][:, 1] < y0 + h)
            if "alpha" in f:
                per.append(f["alpha"][s].mean() if s.any() else np.nan)
            else:
                per.append((s.sum(), f["surface"][s].sum() if "surface" in f else 0))
        if frames and "alpha" in frames[0]:
            a = np.array(per)
            lines.append(f"  {label}: alpha mean {np.nanmean(a):.2f}, least {np.nanmin(a):.2f}")
        else:
            a = np.array(per, float)
            n = a[:, 0].sum()
            lines.append(f"  {label}: {n / len(a):.2f} particles a frame, held in {np.mean(a[:, 0] > 0):.2f} "
                         f"of the frames, {a[:, 1].sum() / max(n, 1):.2f} flagged free surface")
    return lines


def closure_table(frames: list[dict], crest_height: float, crest_x: float) -> list[str]:
    if not frames or "eps" not in frames[0]:
        return ["  (no RANS closure in this run)"]
    pts, fields = [], {k: [] for k in ("k", "eps", "nut")}
    for f in frames:
        w = f.get("water", slice(None))
        pts.append(f["pos"][w])
        for k in fields:
            fields[k].append(f[k][w])
    pts = np.concatenate(pts)
    fields = {k: np.concatenate(v) for k, v in fields.items()}
    regions = [(f"x {lo}-{hi} m", (lo, hi, 0.0, np.inf)) for lo, hi in CLOSURE_BANDS]
    regions.append(("over the crest", (crest_x, np.inf, crest_height, np.inf)))
    lines = []
    for name, (x0, x1, y0, y1) in regions:
        s = (pts[:, 0] >= x0) & (pts[:, 0] < x1) & (pts[:, 1] >= y0) & (pts[:, 1] < y1)
        lines.append(f"  {name}: k {fields['k'][s].mean():.4f}, epsilon {fields['eps'][s].mean():.4f}, "
                     f"nu_t {fields['nut'][s].mean():.2e}")
    return lines


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", metavar="mps=DIR|vof=DIR")
    ap.add_argument("--from", dest="t0", type=float, default=18.0, help="start of the developed period (s)")
    args = ap.parse_args()
    for arg in args.runs:
        kind, _, path = arg.partition("=")
        path = Path(path)
        if kind not in ("mps", "vof") or not path.is_dir():
            print(f"{arg}: expected mps=RUN_DIR or vof=CASE_DIR (an existing folder)", file=sys.stderr)
            return 2
        marker = "frames.pvd" if kind == "mps" else "case.json"
        if not (path / marker).exists():
            print(f"{path}: no {marker} (not a finished {'MPS run' if kind == 'mps' else 'interFoam case'})",
                  file=sys.stderr)
            return 2
        try:
            p, xc, lp, drop = _pool(path)
            frames = mps_samples(path, args.t0) if kind == "mps" else vof_samples(path, args.t0)
        except (SceneError, OSError, KeyError, ValueError) as e:
            print(f"{path}: {e}", file=sys.stderr)
            return 2
        if not frames:
            print(f"{path}: no frames or written times from {args.t0:g} s", file=sys.stderr)
            return 2
        print(f"{kind} {path} ({len(frames)} snapshots from {args.t0:g} s)")
        print("\n".join(layer_table(frames, p, xc)))
        print("\n".join(cell_table(frames, crest_cells(p, xc, lp, drop))))
        print("\n".join(closure_table(frames, p, xc)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
