"""compare/_accuracy.py and compare/_sweep.py: error measures with known answers, the sweep's
resume and failure reporting, the Dask path, and the --quick sweep end to end."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from compare._accuracy import A, front_difference, observed_orders, plan
from compare._sweep import RESULT, Case, execute, scene_changed

from .conftest import ROOT
from .test_openfoam_cases import needs_foam


def test_observed_order_of_a_known_power_law():
    h = [0.04, 0.02, 0.01]
    e = [3.0 * x**2 for x in h]
    assert observed_orders(h, e) == pytest.approx([2.0, 2.0])


def test_observed_order_is_none_where_the_error_does_not_fall():
    assert observed_orders([0.04, 0.02, 0.01], [0.1, 0.2, 0.05])[0] is None
    assert observed_orders([0.04, 0.02], [0.1, None]) == [None]


def test_front_difference_known_offset():
    t = [i * 0.01 for i in range(30)]
    a = {"front_t": t, "front_Z": [1 + 5 * x for x in t]}
    b = {"front_t": t, "front_Z": [1.1 + 5 * x for x in t]}
    assert front_difference(a, a) == 0.0
    assert front_difference(a, b) == pytest.approx(0.1)  # 0.1 a everywhere


def test_plans_name_every_case_once_and_meet_the_issue():
    full = plan()
    ids = [c.id for c in full]
    assert len(ids) == len(set(ids))
    mps_db = [c for c in full if c.group == "dam_break" and c.solver == "mps"]
    assert 4 <= len(mps_db) <= 6 and min(c.resolution for c in mps_db) <= A / 40 + 1e-12  # >= 40 across a
    assert len([c for c in full if c.group == "dam_break" and c.solver == "interFoam"]) >= 3
    assert len([c for c in full if c.group == "plunging" and c.solver == "mps"]) >= 3
    assert {c.option.split("=")[0] for c in full if c.option} >= {
        "numerics.pressure.rtol", "numerics.courant", "numerics.re_laplacian", "numerics.gradient"}
    assert len({c.id for c in plan(quick=True)}) == len(plan(quick=True))
    # The fishway's own options, at the scene's d0, beside a resolution case of that d0.
    fish_opts = [c for c in full if c.group == "plunging" and c.option]
    assert {c.option for c in fish_opts} >= {"numerics.pressure.rtol=1e-6", "numerics.courant=0.2"}
    levels = {c.resolution for c in full if c.group == "plunging" and c.solver == "mps" and not c.option}
    assert all(c.solver == "mps" and c.resolution in levels for c in fish_opts)


def test_every_fishway_level_is_one_its_scene_accepts():
    """Each fishway case of the full sweep (both scenes) makes a valid scene: the MPS d0 fits the
    pool's lengths, the interFoam dx its mesh (a level that does not would only fail in the run)."""
    from compare._sweep import ROOT, _mps_sets
    from mps import load_scene
    from openfoam_cases import PoolMesh

    for c in plan(scenes=("plunging", "streaming")):
        if c.group not in ("plunging", "streaming"):
            continue
        if c.solver == "mps":
            s = load_scene(ROOT / c.scene, _mps_sets(c))
            assert s.geometry.d0 == c.resolution
            # The weir and the fill on whole lattice rows too: the scene accepts others (the particle
            # lattice rounds them), but a level would then hold another pool, and the streaming
            # pool's Qt moves up to 2x per centimetre of head (docs/notes/2026-12-scene-choices.md).
            fw = s.fishway
            for length in (fw.weir_height, fw.fill_depth, fw.weir_thickness, fw.pool_length):
                rows = length / c.resolution
                assert abs(rows - round(rows)) < 1e-6, (c.label, length)
        else:
            PoolMesh.of(load_scene(ROOT / c.scene, list(c.sets)).fishway, c.resolution)


def test_fishway_levels_finer_than_the_scene_solve_the_ppe_tighter():
    """The ladder's levels finer than the scene's d0 run at FINE_LEVEL_RTOL, the others (and the
    options, beside the default run of the scene's d0) at the scene's own tolerance."""
    from compare._accuracy import FINE_LEVEL_RTOL
    from compare._sweep import ROOT, _mps_sets
    from mps import load_scene

    finer = set()
    for c in plan(scenes=("plunging", "streaming")):
        if c.group not in ("plunging", "streaming") or c.solver != "mps" or c.option:
            continue
        own = load_scene(ROOT / c.scene)
        ran = load_scene(ROOT / c.scene, _mps_sets(c))
        if c.resolution < own.geometry.d0:
            finer.add(c.group)
            assert ran.numerics.pressure.rtol == FINE_LEVEL_RTOL, c.label
        else:
            assert ran.numerics.pressure.rtol == own.numerics.pressure.rtol, c.label
    assert finer == {"plunging", "streaming"}
    # The quick sweep's levels are the scene's d0 and coarser: nothing changes there.
    assert not any("rtol" in s for c in plan(quick=True) if not c.option for s in c.sets)


def _tiny(option: str = "") -> Case:
    sets = (option,) if option else ()
    # a/5 for 0.08 s (T = 0.93: two measured points with the release shift too): well under a second.
    return Case("dam_break", "mps", "scenes/dam_break.toml", A / 5, 0.08, sets=sets, option=option, label="a/5")


def test_sweep_reuses_finished_cases_and_reports_failures(tmp_path):
    good = _tiny()
    bad = _tiny("numerics.re_laplacian=0.5")  # re <= d0: the scene refuses it, naming the key
    first = execute([good, bad], tmp_path, workers=1, progress=False)
    assert first[0]["status"] == "completed" and math.isfinite(first[0]["front_error_rms_a"])
    assert first[1]["status"] == "failed" and "re_laplacian" in first[1]["error"]
    stamp = (tmp_path / "cases" / good.id / RESULT).stat().st_mtime_ns
    again = execute([good, bad], tmp_path, workers=1, progress=False)
    assert (tmp_path / "cases" / good.id / RESULT).stat().st_mtime_ns == stamp  # read back, not rerun
    assert again[1]["status"] == "failed"  # a failure is a result too: kept until --retry-failed
    (tmp_path / "cases" / good.id / RESULT).unlink()  # an interrupted case: run again whole
    assert execute([good], tmp_path, workers=1, progress=False)[0]["status"] == "completed"
    # The sweep's own provenance.json (each case's run folder has the run's): its last session.
    prov = json.loads((tmp_path / "provenance.json").read_text())
    assert prov["cases"] == prov["finished"] == 1 and prov["threads"]["workers"] == 1
    assert len(prov["earlier_sessions"]) == 2 and prov["started"] <= prov["ended"]
    assert (tmp_path / "cases" / good.id / "run" / "provenance.json").exists()


def test_a_case_run_on_another_scene_is_kept_aside_and_run_again(tmp_path):
    """A finished case whose scene has changed since (here its recorded scene is edited, which is
    the same comparison) is moved to stale/ and run again; an unchanged one is read back."""
    case = _tiny()
    execute([case], tmp_path, workers=1, progress=False)
    ran = tmp_path / "cases" / case.id / "run" / "scene.toml"
    text = ran.read_text()
    ran.write_text(text + "\n# a comment is not a change\n")
    stamp = (tmp_path / "cases" / case.id / RESULT).stat().st_mtime_ns
    execute([case], tmp_path, workers=1, progress=False)
    assert (tmp_path / "cases" / case.id / RESULT).stat().st_mtime_ns == stamp
    assert "density = 1000.0" in text
    ran.write_text(text.replace("density = 1000.0", "density = 998.0"))
    res = execute([case], tmp_path, workers=1, progress=False)
    assert res[0]["status"] == "completed"
    stale = list((tmp_path / "stale").iterdir())
    assert len(stale) == 1 and "density = 998.0" in (stale[0] / "run" / "scene.toml").read_text()
    assert "density = 1000.0" in ran.read_text()  # the new run, on today's scene


@pytest.mark.parametrize(("recorded", "stale"), [("now", False), (1, True), (None, True)])
def test_an_interfoam_case_of_an_older_generator_is_stale(tmp_path, recorded, stale):
    """A finished interFoam fishway case whose case.json names an older case format (or none: 1)
    counts as stale although its scene is today's: the generator changed what interFoam computes."""
    from fishway import dump_toml, load_scene, scene_file_tree
    from openfoam_cases._case import CASE_FORMAT

    case = Case("plunging", "interFoam", "scenes/plunging.toml", 0.01, 24.0, label="dx 10 mm")
    ran = tmp_path / case.id / "case"
    ran.mkdir(parents=True)
    ran.joinpath("scene.toml").write_text(dump_toml(scene_file_tree(load_scene(ROOT / case.scene, list(case.sets)))))
    info = {} if recorded is None else {"case_format": CASE_FORMAT["periodic"] if recorded == "now" else recorded}
    ran.joinpath("case.json").write_text(json.dumps(info))
    assert scene_changed(case, tmp_path / case.id) is stale


@pytest.mark.parametrize(("key", "value", "stale"), [
    ("gradient_correction", False, False),  # MPS's alone
    ("density", 998.0, True),
    ("solvers", ["mps", "interFoam"], False),  # interFoam ran the same closure
    ("solvers", ["mps"], True),  # it ran laminar then
])
def test_an_interfoam_case_is_stale_only_by_what_it_solves(tmp_path, key, value, stale):
    """An interFoam case whose recorded scene differs from today's in MPS's numerics alone, or in
    whether MPS runs the closure too, is still today's case; a change in what it solves (the
    water's density, or a closure it did not run) makes it stale."""
    from fishway import dump_toml, load_scene, scene_file_tree
    from openfoam_cases._case import CASE_FORMAT

    def edit(tree: dict) -> int:  # the key set wherever it sits in the tree: how many places
        n = 0
        for k, v in tree.items():
            if k == key:
                tree[k], n = value, n + 1
            elif isinstance(v, dict):
                n += edit(v)
        return n

    case = Case("plunging", "interFoam", "scenes/plunging.toml", 0.01, 24.0, label="dx 10 mm")
    ran = tmp_path / case.id / "case"
    ran.mkdir(parents=True)
    tree = scene_file_tree(load_scene(ROOT / case.scene, list(case.sets)))
    assert edit(tree) == 1
    ran.joinpath("scene.toml").write_text(dump_toml(tree))
    ran.joinpath("case.json").write_text(json.dumps({"case_format": CASE_FORMAT["periodic"]}))
    assert scene_changed(case, tmp_path / case.id) is stale


def test_sweep_runs_on_a_dask_scheduler(tmp_path):
    distributed = pytest.importorskip("distributed")
    # In-process workers: the Client/scheduler path without spawning interpreters (a real cluster's
    # workers import this repository from PYTHONPATH, docs/accuracy.md).
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        res = execute([_tiny()], tmp_path, scheduler=cluster.scheduler_address, progress=False)
    assert res[0]["status"] == "completed"
    assert (tmp_path / "cases" / _tiny().id / RESULT).exists()


@needs_foam
def test_quick_sweep_end_to_end(tmp_path):
    out = tmp_path / "accuracy"
    bench = tmp_path / "bench.json"
    p = subprocess.run([sys.executable, "-m", "compare.accuracy", "--quick", "--out", str(out), "--no-progress",
                        "--record", str(bench)], cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr[-3000:]
    data = json.loads((out / "accuracy.json").read_text())["analysis"]
    assert data["failed"] == []
    for solver in ("mps", "interFoam"):
        rows = data["dam_break"][solver]["rows"]
        assert len(rows) == 2 and all(math.isfinite(r["front_rms_raw"]) and r["wall_time_s"] > 0 for r in rows)
        # 0.1 s of collapse (T <= 1.2): the fronts of every level within 0.3 a of the measurement.
        assert all(r["front_rms_raw"] < 0.3 for r in rows), rows
    fish = data["fishway"]["plunging"]
    assert fish["mps"]["rows"][0]["q_vs_finest"] is not None
    assert math.isfinite(fish["matched_cost"][0]["velocity"])
    # The fishway option: measured against the default run of its d0, not counted as a level.
    (opt,) = fish["options"]
    assert opt["cost_vs_default"] > 0
    assert math.isfinite(opt["q_vs_default"]) and math.isfinite(opt["velocity_vs_default"])
    assert len(fish["mps"]["rows"]) == 2
    for f in ("report.md", "report.html", "dam_break_error_vs_time.png", "plunging_error_vs_time.png"):
        assert (out / f).exists(), f
    assert "accuracy_sweep_quick" in json.loads(bench.read_text())
