"""Nothing a user ran is lost, every bad input gets a clear one-line error (issue 30): runs stopped
by real signals resume bit for bit, folders that are not a tool's own are refused, guards act
before work, the suite's own files are read back with one-line errors, and nothing a user types
reaches a shell or a page unescaped."""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fishway import (
    Snapshot,
    TooLargeError,
    claim_folder,
    dump_toml,
    markdown_text,
    scene_file_tree,
    scene_from_tree,
    write_water,
)
from mps import Simulation, SimulationError, load_scene

from .conftest import ROOT, SCENES, scene

SMALL = ("geometry.d0=0.0146", "run.end_time=0.6", "run.output_interval=0.05", "run.frames=false",
         "run.checkpoint_wall_seconds=1e-9")
"""The dam break at a/10 (10 x 20 fluid particles), a checkpoint at every output time: 4-6 s of run."""
CLOSURES = {"laminar": (), "k_epsilon": ('effects.turbulence={model="k_epsilon"}',)}


def _cli(*args, env=None, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", *args], cwd=ROOT, capture_output=True, text=True,
                          env={**os.environ, **(env or {})}, **kw)


def _sets(*sets: str) -> list[str]:
    out = []
    for s in sets:
        out += ["--set", s]
    return out


def _one_line_error(r: subprocess.CompletedProcess, code: int, *words: str) -> str:
    """The run failed with ``code`` and one line on stderr naming ``words`` (no traceback)."""
    assert r.returncode == code, (r.returncode, r.stderr[-2000:])
    assert "Traceback" not in r.stderr, r.stderr[-2000:]
    last = [line for line in r.stderr.splitlines() if line.strip()][-1]
    for w in words:
        assert w in last, (w, last)
    return last


def _final_state(folder: Path) -> dict:
    with np.load(folder / "checkpoint.npz") as z:
        return {k: z[k] for k in z.files if k != "meta"}


@pytest.fixture(scope="module", params=list(CLOSURES))
def uninterrupted(request, tmp_path_factory):
    """The reference: the same small run by the same command, never stopped (a process of its own,
    so with numba's default threads whatever this one was set to: the thread count changes sums)."""
    folder = tmp_path_factory.mktemp("reference") / "run"
    r = _cli("mps", "run", str(SCENES / "dam_break.toml"), *_sets(*SMALL, *CLOSURES[request.param]), "--out",
             str(folder), "--no-progress")
    assert r.returncode == 0, r.stderr[-2000:]
    return request.param, folder


def _wait_for_rows(folder: Path, rows: int, proc: subprocess.Popen, timeout: float = 120.0) -> None:
    """Until the run's series has ``rows`` rows (it is stepping, past its start-up)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        series = folder / "series.csv"
        if series.exists() and len(series.read_text().splitlines()) > rows:
            return
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.02)
    raise AssertionError(f"{folder}: no {rows} rows within {timeout} s")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL], ids=["SIGINT", "SIGTERM", "SIGKILL"])
def test_run_stopped_by_a_signal_resumes_bit_for_bit(uninterrupted, sig, tmp_path):
    """A real signal to ``python -m mps run`` mid-run, then ``--resume``: the final state and every
    series row equal the uninterrupted run's exactly.  SIGINT and SIGTERM finish the step in hand
    and checkpoint at that step boundary (exit 130 / 143); SIGKILL leaves the last output time's
    checkpoint."""
    closure, reference = uninterrupted
    folder = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "mps", "run", str(SCENES / "dam_break.toml"),
                             *_sets(*SMALL, *CLOSURES[closure]), "--out", str(folder), "--no-progress"],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_for_rows(folder, 3, proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    expected = {signal.SIGINT: 130, signal.SIGTERM: 143, signal.SIGKILL: -9}[sig]
    assert proc.returncode == expected, err[-2000:]
    assert "Traceback" not in err
    if sig != signal.SIGKILL:
        summary = json.loads((folder / "summary.json").read_text())
        assert summary["status"] == "interrupted" and f"interrupted by {sig.name}" in err
    with np.load(folder / "checkpoint.npz") as z:
        assert json.loads(str(z["meta"]))["t"] < 0.6  # stopped before the end
    r = _cli("mps", "run", "--resume", str(folder), "--no-progress")
    assert r.returncode == 0, r.stderr[-2000:]
    assert json.loads((folder / "summary.json").read_text())["status"] == "completed"
    want, got = _final_state(reference), _final_state(folder)
    for k in ("pos", "vel", "p", "n", *(("effect.turbulence.k", "effect.turbulence.epsilon")
                                       if closure == "k_epsilon" else ())):
        assert np.array_equal(want[k], got[k]), k
    assert (folder / "series.csv").read_text() == (reference / "series.csv").read_text()


def test_resume_of_a_finished_run_changes_nothing(uninterrupted, tmp_path):
    _, reference = uninterrupted
    folder = tmp_path / "run"
    shutil.copytree(reference, folder)
    before = {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file() and not p.name.startswith(".")}
    r = _cli("mps", "run", "--resume", str(folder), "--no-progress")
    assert r.returncode == 0 and "complete" in r.stderr
    assert {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file() and not p.name.startswith(".")} == before


def test_folder_stopped_before_its_first_checkpoint_runs_again(tmp_path):
    """A run killed before its first checkpoint left a scene.toml and no checkpoint: both ``run
    --out`` into it and ``--resume`` start it again from t = 0 (no dead end)."""
    s = scene("dam_break", *SMALL, "run.end_time=0.1")
    for how in ("again", "resume"):
        folder = tmp_path / how
        sim = Simulation.start(s, folder, log=lambda m: None)
        sim.out.write_scene(dump_toml(scene_file_tree(s)))  # as far as a run gets before its first checkpoint
        sim.out.write_series([{"t": 0.0, "stale": 1.0}])
        sim.close()
        assert not (folder / "checkpoint.npz").exists()
        if how == "again":
            r = _cli("mps", "run", str(SCENES / "dam_break.toml"), *_sets(*SMALL, "run.end_time=0.1"),
                     "--out", str(folder), "--no-progress")
            assert "starting it again from t = 0" in r.stderr
        else:
            r = _cli("mps", "run", "--resume", str(folder), "--no-progress")
            assert "no checkpoint" in r.stderr
        assert r.returncode == 0, r.stderr[-2000:]
        assert json.loads((folder / "summary.json").read_text())["status"] == "completed"
        assert "stale" not in (folder / "series.csv").read_text()


def test_a_run_folder_with_a_run_is_kept_unless_forced(uninterrupted, tmp_path):
    _, reference = uninterrupted
    folder = tmp_path / "run"
    shutil.copytree(reference, folder)
    args = ("mps", "run", str(SCENES / "dam_break.toml"), *_sets(*SMALL, "run.end_time=0.1"), "--out", str(folder),
            "--no-progress")
    _one_line_error(_cli(*args), 2, "already holds a run", "--resume", "--force")
    assert json.loads((folder / "summary.json").read_text())["t"] == pytest.approx(0.6)
    r = _cli(*args, "--force")
    assert r.returncode == 0, r.stderr[-2000:]
    assert json.loads((folder / "summary.json").read_text())["t"] == pytest.approx(0.1)


def test_a_second_run_in_a_live_run_folder_is_refused(tmp_path):
    folder = tmp_path / "run"
    s = scene("dam_break", *SMALL)
    sim = Simulation.start(s, folder, log=lambda m: None)
    sim.out.write_scene(dump_toml(scene_file_tree(s)))
    try:
        r = _cli("mps", "run", "--resume", str(folder), "--no-progress")
        _one_line_error(r, 2, "already running here")
    finally:
        sim.close()


# ---------------------------------------------------------------------------------------------
# Folders: a writer refuses what it did not write.


def test_mps_refuses_a_folder_of_foreign_files_unless_forced(tmp_path):
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "series.csv").write_text("my own data\n")
    (folder / "frames").mkdir()
    args = ("mps", "run", str(SCENES / "dam_break.toml"), *_sets(*SMALL, "run.end_time=0.05"), "--out", str(folder),
            "--no-progress")
    _one_line_error(_cli(*args), 2, "holds files this suite did not write", "frames, series.csv", "--force")
    assert (folder / "series.csv").read_text() == "my own data\n"
    r = _cli(*args, "--force")
    assert r.returncode == 0, r.stderr[-2000:]


@pytest.mark.parametrize("tool, mark", [("interFoam", "case.json"), ("compare", "comparison.json"),
                                        ("accuracy", ".fishway-tool")])
def test_no_tool_writes_into_another_tools_folder(tmp_path, tool, mark):
    folder = tmp_path / "other"
    folder.mkdir()
    (folder / mark).write_text(tool + "\n" if mark.startswith(".") else "{}")
    for force in ((), ("--force",)):
        _one_line_error(_cli("mps", "run", str(SCENES / "dam_break.toml"), *_sets(*SMALL), "--out", str(folder),
                             "--no-progress", *force), 2, "another tool's folder")


def test_comparison_refuses_a_run_folder_as_its_output(tmp_path):
    mps_dir = tmp_path / "results" / "mps"
    Simulation.start(scene("dam_break", *SMALL, "run.end_time=0.05"), mps_dir, log=lambda m: None).run()
    _one_line_error(_cli("compare", str(mps_dir), str(mps_dir), "--out", str(mps_dir)), 2, "--out")
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "report.md").write_text("mine")
    with pytest.raises(ValueError, match="holds files this suite did not write"):
        claim_folder(foreign, "compare", runs_inside=True)
    claim_folder(tmp_path / "results", "compare", runs_inside=True)  # beside run folders: allowed


def test_files_take_the_users_umask(tmp_path):
    folder = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "mps", "run", str(SCENES / "dam_break.toml"),
                        *_sets("geometry.d0=0.0146", "run.end_time=0.02", "run.output_interval=0.01"),
                        "--out", str(folder), "--no-progress"], cwd=ROOT, capture_output=True, text=True,
                       preexec_fn=lambda: os.umask(0o027))
    assert r.returncode == 0, r.stderr[-2000:]
    paths = [folder, *folder.rglob("*")]
    assert len(paths) > 8
    for p in paths:
        mode = stat.S_IMODE(p.stat().st_mode)
        assert mode == (0o750 if p.is_dir() else 0o640), (p, oct(mode))


# ---------------------------------------------------------------------------------------------
# Bad input: one line naming the key or the file.


def _finished(tmp_path: Path) -> Path:
    folder = tmp_path / "run"
    Simulation.start(scene("dam_break", *SMALL, "run.end_time=0.05"), folder, log=lambda m: None).run()
    return folder


def _rewrite_checkpoint(folder: Path, change) -> None:
    path = folder / "checkpoint.npz"
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    change(arrays)
    with open(path, "wb") as f:
        np.savez(f, **arrays)


def _nan_velocity(a):
    a["vel"][0, 0] = np.nan


def _nan_time(a):
    meta = json.loads(str(a["meta"]))
    meta["t"] = float("nan")
    a["meta"] = np.array(json.dumps(meta))


def _truncate(path: Path, keep: float) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * keep)])


def _scramble(path: Path) -> None:
    data = bytearray(path.read_bytes())
    mid = len(data) // 2
    data[mid: mid + 64] = bytes(range(64))
    path.write_bytes(bytes(data))


CHECKPOINT_DAMAGE = {
    "truncated": (lambda f: _truncate(f / "checkpoint.npz", 0.5), "truncated or corrupt"),
    "scrambled": (lambda f: _scramble(f / "checkpoint.npz"), "truncated or corrupt"),
    "empty": (lambda f: _truncate(f / "checkpoint.npz", 0.0), "truncated or corrupt"),
    "nan_velocity": (lambda f: _rewrite_checkpoint(f, _nan_velocity), "vel holds 1 non-finite value"),
    "nan_time": (lambda f: _rewrite_checkpoint(f, _nan_time), "t = nan is not a finite number"),
    "other_scene": (lambda f: (f / "scene.toml").write_text((f / "scene.toml").read_text().replace(
        "d0 = 0.0146", "d0 = 0.0125")), "does not belong to this run's scene.toml"),
    "scene_not_toml": (lambda f: (f / "scene.toml").write_text("[scene\nname = 1"), "not valid TOML"),
    "initial_state": (lambda f: (f / "initial_state.npz").write_bytes(b"PK\x03\x04 cut"), "truncated or corrupt"),
}


@pytest.mark.parametrize("damage", list(CHECKPOINT_DAMAGE))
def test_resume_of_a_damaged_run_is_one_line_and_changes_nothing(tmp_path, damage):
    folder = _finished(tmp_path)
    make, words = CHECKPOINT_DAMAGE[damage]
    make(folder)
    summary = (folder / "summary.json").read_text()
    last = _one_line_error(_cli("mps", "run", "--resume", str(folder), "--no-progress"), 2, words)
    assert str(folder) in last
    assert (folder / "summary.json").read_text() == summary  # a completed summary stays completed


BAD_RUNS = {
    # id: (scene, sets, extra args, words of the one-line error)
    "binary_scene": ("BINARY", (), (), ("not a text file (a scene file)",)),
    "folder_as_scene": ("FOLDER", (), (), ("a folder, not a file (a scene file)",)),
    "out_under_a_file": ("dam_break", (), ("--out", "FILE/run"), ("cannot be made",)),
    "out_is_a_file": ("dam_break", (), ("--out", "FILE"), ("a file, not a folder",)),
    "courant_tiny": ("dam_break", ("numerics.courant=1e-300",), (), ("numerics.courant", "steps")),
    "dt_max_tiny": ("dam_break", ("numerics.dt_max=1e-12",), (), ("numerics.dt_max", "steps")),
    "gravity_huge": ("dam_break", ("effects.gravity.acceleration=[0.0, -1e12]",), (),
                     ("effects.gravity.acceleration", "steps")),
    "output_interval_tiny": ("dam_break", ("run.output_interval=1e-9",), (), ("run.output_interval", "steps")),
    "too_many_particles": ("dam_break", ("geometry.d0=1e-6",), (), ("geometry.d0", "particles", "memory")),
    "solid_outside_the_tank": ("still_tank", ("geometry.solid=[{x=[1.0,1.1],y=[0.0,0.1]}]",), (),
                               ("geometry.solid[0]", "outside the tank")),
    "nan_override": ("dam_break", ("run.end_time=nan",), (), ("run.end_time", "finite")),
    "initial_water_of_another_pool": ("plunging", (), ("--initial-water", "WATER"),
                                      ("another geometry", "fishway.slope")),
}


@pytest.mark.parametrize("case", list(BAD_RUNS))
def test_bad_input_to_a_run_is_one_line(tmp_path, case):
    name, sets, extra, words = BAD_RUNS[case]
    if name == "BINARY":
        path = tmp_path / "scene.toml"
        path.write_bytes(bytes(range(256)) * 4)
    elif name == "FOLDER":
        path = tmp_path / "scene_dir"
        path.mkdir()
    else:
        path = SCENES / f"{name}.toml"
    (tmp_path / "FILE").write_text("a file")
    water = write_water(tmp_path / "water.npz", Snapshot(18.0, np.array([[0.1, 0.1]]), np.zeros((1, 2)),
                                                          spacing=0.01), scene("streaming"), "another pool")
    extra = [a.replace("FILE", str(tmp_path / "FILE")).replace("WATER", str(water))
             if a in ("FILE", "FILE/run", "WATER") else a for a in extra]
    out = [] if "--out" in extra else ["--out", str(tmp_path / "out")]
    r = _cli("mps", "run", str(path), *_sets(*sets), *out, *extra, "--no-progress", timeout=120)
    _one_line_error(r, 2, *words)
    assert not (tmp_path / "out" / "summary.json").exists()


def _comparable(tmp_path: Path) -> tuple[Path, Path]:
    """An MPS folder and an interFoam folder of the same pool with measures a comparison reads."""
    measures = {"q_crest": 0.01, "Qt": 0.2, "u_crest": 1.0, "surface_x": [0.1], "surface_mean": [0.5],
                "regime": "plunging", "R": 0.3, "q_spread_1s": 0.001, "developed_period_s": [18, 24]}
    mps_dir, vof_dir = tmp_path / "mps", tmp_path / "vof"
    for d, tool in ((mps_dir, "mps"), (vof_dir, "interFoam")):
        d.mkdir()
        (d / ".fishway-tool").write_text(tool + "\n")
        shutil.copyfile(SCENES / "plunging.toml", d / "scene.toml")
    (mps_dir / "fishway.json").write_text(json.dumps(measures))
    (mps_dir / "summary.json").write_text(json.dumps({"status": "completed"}))
    (vof_dir / "summary.json").write_text(json.dumps(measures))
    return mps_dir, vof_dir


@pytest.mark.parametrize("damage, words", [
    (lambda m, v: (m / "fishway.json").write_text('{"q_crest": 0.01, "Qt'), ("fishway.json", "not valid JSON")),
    (lambda m, v: (v / "summary.json").write_text(""), ("summary.json", "empty")),
    (lambda m, v: (v / "summary.json").write_text("[1, 2]"), ("summary.json", "expected a JSON object")),
    (lambda m, v: (m / "fishway.json").write_text('{"q_crest": 0.01}'), ("fishway.json", "lacks Qt")),
    (lambda m, v: (m / "summary.json").write_text("\x00\xff"), ("summary.json",)),
], ids=["fishway_cut", "summary_empty", "summary_not_an_object", "fishway_lacks_keys", "summary_binary"])
def test_comparison_of_damaged_files_is_one_line(tmp_path, damage, words):
    mps_dir, vof_dir = _comparable(tmp_path)
    damage(mps_dir, vof_dir)
    _one_line_error(_cli("compare", str(mps_dir), str(vof_dir), "--out", str(tmp_path / "out")), 2, *words)


@pytest.mark.parametrize("text, words", [
    ("{", ("case.json", "not valid JSON")),
    ('{"dx": 0.01}', ("case.json", "lacks end_time")),
    ('{"dx": NaN, "end_time": 1, "output_interval": 0.1, "wall_time_s": 0}', ("case.json", "dx = nan")),
], ids=["cut", "lacks_keys", "nan_dx"])
def test_interfoam_run_of_a_damaged_case_is_one_line(tmp_path, text, words):
    case = tmp_path / "case"
    case.mkdir()
    (case / "case.json").write_text(text)
    _one_line_error(_cli("openfoam_cases", "run", str(case), "--no-progress"), 2, *words)


@pytest.mark.parametrize("args, words", [
    (("--dx", "nan"), ("--dx", "finite")),
    (("--dx", "1e-5"), ("--dx", "cells", "memory")),
    (("--dx", "0.01", "--end-time", "inf"), ("--end-time", "finite")),
    (("--dx", "0.01", "--cascade", "many"), ("--cascade", "whole number")),
], ids=["dx_nan", "dx_too_fine", "end_time_inf", "cascade_word"])
def test_interfoam_build_of_bad_numbers_is_one_line(tmp_path, args, words):
    r = _cli("openfoam_cases", "build", str(SCENES / "plunging.toml"), *args, "--out", str(tmp_path / "c"))
    _one_line_error(r, 2, *words)
    assert not (tmp_path / "c").exists()


def test_water_export_of_a_bad_time_is_one_line(tmp_path):
    r = _cli("openfoam_cases", "water", str(tmp_path), "--time", "nan", "--out", str(tmp_path / "w.npz"))
    _one_line_error(r, 2, "--time", "finite")


def test_bad_make_variable_is_one_line(tmp_path):
    r = _cli("compare.pipeline", str(SCENES / "plunging.toml"), "--out", str(tmp_path / "r"),
             env={"FISHWAY_VOF_DX": "abc"})
    _one_line_error(r, 2, "FISHWAY_VOF_DX", "not a number")
    assert not (tmp_path / "r").exists()


# ---------------------------------------------------------------------------------------------
# Guards during the run: the time step, progress, finiteness.


def _still(*sets):
    return Simulation(scene("still_tank", "run.end_time=0.05", "run.frames=false", *sets), log=lambda m: None)


def test_collapsing_time_step_ends_the_run_naming_the_keys():
    sim = _still()
    sim.vel[0] = (1.0e5, 0.0)  # a particle blown up to 1e5 m/s
    with pytest.raises(SimulationError, match=r"time step collapsed .* at step 0, t = 0 s: .*numerics.courant"):
        sim.run()


def test_time_that_no_longer_advances_ends_the_run():
    sim = _still()
    sim.t = 1.0e17  # t + dt == t for dt below 8 s
    with pytest.raises(SimulationError, match="no longer advances .* numerics.dt_max"):
        sim.step(1.0e-4)


def test_non_finite_state_ends_the_run_naming_the_keys():
    sim = _still()
    sim.vel[3] = (math.nan, 0.0)
    with pytest.raises(SimulationError, match=r"non-finite .* at step 1, t = .* numerics.courant"):
        sim.step(1.0e-4)


def test_frames_that_would_fill_the_disk_are_refused_up_front(tmp_path, monkeypatch):
    import fishway._machine as machine

    monkeypatch.setattr(machine, "free_disk", lambda path: 1.0e6)  # 1 MB free
    with pytest.raises(TooLargeError, match=r"run.output_interval .* frames"):
        Simulation(scene("dam_break", "geometry.d0=0.0146", "run.end_time=0.5"), out=tmp_path / "run")
    assert not (tmp_path / "run" / "scene.toml").exists()


# ---------------------------------------------------------------------------------------------
# Text a scene supplies: read back, escaped.


@settings(max_examples=200, deadline=None)
@given(st.text())
def test_any_string_field_reads_back_from_the_runs_scene_file(text):
    import tomllib

    assert tomllib.loads(dump_toml({"scene": {"description": text}}))["scene"]["description"] == text


def test_scene_with_a_newline_in_its_description_resumes(tmp_path):
    import tomllib

    description = 'scene.description="two\\nlines \\"q\\" \\u0007"'
    s = load_scene(SCENES / "dam_break.toml", [*SMALL, "run.end_time=0.05", description])
    assert "\n" in s.scene.description
    again = scene_from_tree(tomllib.loads(dump_toml(scene_file_tree(s))))
    assert again == s
    folder = tmp_path / "run"
    Simulation.start(s, folder, log=lambda m: None).run(until=0.02)
    r = _cli("mps", "run", "--resume", str(folder), "--no-progress")
    assert r.returncode == 0, r.stderr[-2000:]


def test_markdown_text_leaves_nothing_for_markdown_or_html_to_act_on():
    import markdown

    nasty = "<script>alert(1)</script> *bold* [link](javascript:x) `code` | cell\nnext & </td>"
    html = markdown.markdown(markdown_text(nasty), extensions=["tables"])
    assert "<script" not in html and "<em>" not in html and "<a " not in html and "<code>" not in html
    assert "&lt;script&gt;" in html


def test_make_variables_cannot_run_commands(tmp_path):
    """Each value reaches the tools through the environment as typed: neither make's $(shell) nor
    the shell's ; and quotes run anything (``make -n`` expands every variable a recipe uses)."""
    marks = [tmp_path / f"m{i}" for i in range(6)]
    r = subprocess.run(["make", "-n", "plunging", "vof_convergence", "vof_cascade", "accuracy", "test",
                        f"SET=x$(shell touch {marks[0]})", f"VOF_DX=0.01; touch {marks[1]}",
                        f"VOF_SET=it's\"; touch {marks[2]}; \"", f"CASE=plunging; touch {marks[3]}",
                        f"ACCURACY_ARGS=--quick; touch {marks[4]}", f"TEST_WORKERS=2; touch {marks[5]}"],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert not any(m.exists() for m in marks)
    assert "touch" not in r.stdout and "shell" not in r.stdout
    # A CASE that is not one of the two scenes is refused before anything runs.
    r = subprocess.run(["make", "-n", "vof_convergence", f"CASE=x; touch {marks[3]}"], cwd=ROOT, capture_output=True,
                       text=True)
    assert "scenes/.toml" in r.stdout and "touch" not in r.stdout.replace("CASE must", "")


@pytest.mark.parametrize("solver", sorted(__import__("mps").PRESSURE_SOLVERS))
def test_signal_between_output_times_checkpoints_that_step_with_each_solver(solver, tmp_path, monkeypatch):
    """SIGINT in the middle of an output interval (step 7 of 50): the checkpoint is of that step
    boundary, the pressure solver's reused set-up included, and the resumed run is the
    uninterrupted one bit for bit, with every registered pressure solver."""
    sets = (*SMALL, "run.end_time=0.1", f"numerics.pressure.solver={solver!r}")
    reference = Simulation(scene("dam_break", *sets), log=lambda m: None)
    reference.run()
    real_step = Simulation.step

    def step_then_signal(self, dt):
        real_step(self, dt)
        if self.steps == 7:
            os.kill(os.getpid(), signal.SIGINT)  # the real handler, mid-interval

    monkeypatch.setattr(Simulation, "step", step_then_signal)
    sim = Simulation.start(scene("dam_break", *sets), tmp_path / "run", log=lambda m: None)
    with pytest.raises(KeyboardInterrupt) as stopped:
        sim.run()
    assert stopped.value.exit_code == 130 and stopped.value.steps == 7
    monkeypatch.setattr(Simulation, "step", real_step)
    resumed = Simulation.resume(tmp_path / "run", log=lambda m: None)
    assert resumed.steps == 7 and 0.0 < resumed.t < 0.05  # between the first two output times
    resumed.run()
    assert resumed.steps == reference.steps
    assert np.array_equal(resumed.pos, reference.pos) and np.array_equal(resumed.vel, reference.vel)
    assert np.array_equal(resumed.p, reference.p)


# ---------------------------------------------------------------------------------------------
# The interFoam runner: a lock, and no solver outlives it.

needs_foam = pytest.mark.skipif(
    shutil.which("interFoam") is None and os.environ.get("FISHWAY_REQUIRE_OPENFOAM") != "1",
    reason="interFoam not installed (make test installs it)",
)


def _case(tmp_path: Path, end_time: float = 1.5) -> Path:
    from openfoam_cases import build_case

    return build_case(SCENES / "plunging.toml", 0.01, tmp_path / "case", ["fishway.developed_from=0.5"],
                      end_time=end_time)


def _solvers_in(case: Path) -> list[int]:
    """Processes working in ``case`` (interFoam, mpirun)."""
    pids = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                if Path(os.readlink(p / "cwd")).resolve() == case.resolve():
                    pids.append(int(p.name))
            except OSError:
                pass
    return pids


def _start_runner(case: Path) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "-m", "openfoam_cases", "run", str(case), "--no-progress"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    while time.monotonic() - t0 < 120:  # until interFoam is stepping
        log = case / "log.interFoam"
        if log.exists() and log.read_text(errors="replace").count("\nTime = ") >= 20:
            return proc
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    raise AssertionError("interFoam did not start")


def _wait_gone(case: Path, timeout: float = 120.0) -> None:
    t0 = time.monotonic()
    while _solvers_in(case):
        assert time.monotonic() - t0 < timeout, f"a solver outlived its runner: {_solvers_in(case)}"
        time.sleep(0.1)


@needs_foam
def test_killed_interfoam_runner_takes_its_solver_down_and_resumes(tmp_path):
    """kill -9 of ``python -m openfoam_cases run``: interFoam is told to write its time and stop, so
    no orphan keeps running in the case, and the same command resumes it to the end."""
    from openfoam_cases._foam import time_dirs
    from openfoam_cases._run import _complete

    case = _case(tmp_path)
    proc = _start_runner(case)
    assert _solvers_in(case)
    proc.kill()
    proc.wait()
    _wait_gone(case)
    t, folder = time_dirs(case)[-1]
    assert 0.0 < t < 1.5 and _complete(folder)
    r = _cli("openfoam_cases", "run", str(case), "--no-progress")
    assert r.returncode == 0, r.stderr[-2000:]
    summary = json.loads((case / "summary.json").read_text())
    assert summary["t"] == pytest.approx(1.5) and summary["snapshots"] == 11  # the frames 0.5, 0.6, ..., 1.5 alone


@needs_foam
def test_interfoam_beside_a_live_run_is_refused_and_ctrl_c_writes_the_current_time(tmp_path):
    from openfoam_cases._run import latest_time

    # 4 s of pool (about 20 s of interFoam): the run must outlast the second command's start, which
    # took over 8 s on a loaded machine (make test's two workers), when 1.5 s of pool had ended first.
    end_time = 4.0
    case = _case(tmp_path, end_time)
    proc = _start_runner(case)
    second = _cli("openfoam_cases", "run", str(case), "--no-progress")
    _one_line_error(second, 2, "interFoam is already running here", "process group")
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err[-2000:]
    assert "wrote its current time" in err and "Traceback" not in err, err[-2000:]
    _wait_gone(case)
    t = latest_time(case)
    assert 0.0 < t < end_time, (t, err[-2000:])  # written where it stopped
    r = _cli("openfoam_cases", "run", str(case), "--no-progress")
    assert r.returncode == 0, r.stderr[-2000:]
    assert (case / "summary.json").exists()


def _whole(x: float) -> bool:
    return abs(x - round(x)) < 1e-6 and round(x) >= 1


def _stage_grid(plan: list[tuple[float, float]], t: float) -> tuple[float, float]:
    """(origin, write interval) of the stage that a leg starting at ``t`` runs in."""
    origin = 0.0
    for t_end, interval in plan:
        if t < t_end - 1e-9:
            return origin, interval
        origin = t_end
    raise AssertionError(t)


@given(dev=st.integers(0, 40), tail=st.integers(2, 30), frac=st.floats(0.0, 1.0))
@settings(max_examples=200, deadline=None)
def test_resumed_legs_reach_the_end_on_the_write_and_sampling_grids(dev, tail, frac):
    """Legs from any stop time: they chain to the end, each writes a whole number of times, each
    write interval is a whole number of sampling intervals, and after the first two (realigning)
    legs every leg starts on its stage's write and sampling grids."""
    from openfoam_cases._run import legs, stages

    dt_out = 0.1
    t_dev, t_end = dev * dt_out, dev * dt_out + tail * dt_out
    plan = stages({"developed_from": t_dev, "end_time": t_end, "output_interval": dt_out})
    start = frac * t_end
    out = legs(plan, start, dt_out)
    assert math.isclose(out[-1][0], t_end) if out else start >= t_end - 1e-9
    for i, (end, interval, sample) in enumerate(out):
        assert end > start
        assert _whole((end - start) / interval), (start, end, interval)
        assert _whole(interval / sample), (interval, sample)
        if i >= 2:
            origin, grid = _stage_grid(plan, start)
            assert _whole((start - origin) / grid + 1) and _whole((start - origin) / dt_out + 1), (start, out)
        start = end


def _stop_interfoam_at(case: Path, t: float) -> float:
    """Run interFoam from t = 0 to ``t`` with fields and samples written there alone, as a solver
    stopped at ``t`` leaves the case; returns the time step it stopped with (s)."""
    from foamlib import FoamFile

    from openfoam_cases._foam import foam_run

    cd = FoamFile(case / "system" / "controlDict")
    cd["endTime"], cd["writeInterval"] = t, t
    cd["functions", "freeSurface", "writeInterval"] = t
    foam_run(["interFoam"], case, "interFoam.stopped")
    return float(FoamFile(case / f"{t:g}" / "uniform" / "time")["deltaT"])


@needs_foam
@pytest.mark.parametrize("stop, frames", [
    # 1e-4 s short of the 0.5 s checkpoint with a step about 40 times that: OpenFOAM shrinks a step
    # at most five-fold to land on a write time, so the resumed step must start capped
    (0.4999, [0.0, 0.5, 0.6, 0.7, 0.8]),
    # halfway between frames: the free-surface sampler counts its 0.1 s from the resumed start and
    # would pull the step past the frame at 0.6 s onto its own time 0.65 s
    (0.55, [0.0, 0.6, 0.7, 0.8]),
])
def test_interfoam_stopped_off_the_write_grid_resumes_onto_it(tmp_path, stop, frames):
    from openfoam_cases import run_case
    from openfoam_cases._foam import time_dirs

    case = _case(tmp_path, end_time=0.8)
    dt = _stop_interfoam_at(case, stop)
    assert dt > 10 * 1e-4  # the premise of the first case: one step is many gaps long
    run_case(case, progress=False, log=lambda m: None)
    assert [t for t, _ in time_dirs(case)] == frames
    samples = sorted(float(p.name) for p in (case / "postProcessing" / "freeSurface").iterdir())
    assert [t for t in samples if t > stop] == [t for t in frames if t > stop]  # on the frames' grid


@needs_foam
def test_half_written_time_folder_is_dropped_before_resuming(tmp_path):
    from openfoam_cases._run import drop_incomplete_times, latest_time

    case = _case(tmp_path)
    half = case / "0.7"
    shutil.copytree(case / "0", half)
    _truncate(half / "U", 0.5)
    drop_incomplete_times(case, log=lambda m: None)
    assert not half.exists() and latest_time(case) == 0.0


# ---------------------------------------------------------------------------------------------
# make plunging's stages (compare.pipeline): after any interruption, finished stages are reused.

PIPELINE_SETS = ("geometry.d0=0.02", "run.end_time=1.5", "fishway.developed_from=1.0",
                 "fishway.picture_times=[1.2, 1.5]")


def _pipeline(out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "compare.pipeline", str(SCENES / "plunging.toml"), "--out", str(out),
            "--vof-dx", "0.01", *_sets(*PIPELINE_SETS), *extra]


@needs_foam
def test_pipeline_interrupted_in_interfoam_reuses_the_finished_mps_run(tmp_path):
    out = tmp_path / "plunging"
    proc = subprocess.Popen(_pipeline(out), cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    log = out / "vof" / "log.interFoam"
    while not (log.exists() and log.read_text(errors="replace").count("\nTime = ") >= 20):
        assert proc.poll() is None and time.monotonic() - t0 < 300, proc.communicate()
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err[-2000:]
    mps_summary = (out / "mps" / "summary.json").read_bytes()
    assert not (out / "vof" / "summary.json").exists() and not (out / "comparison.json").exists()

    r = subprocess.run(_pipeline(out), cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "the MPS run is complete; reused" in r.stderr
    assert (out / "mps" / "summary.json").read_bytes() == mps_summary
    assert (out / "vof" / "summary.json").exists() and (out / "report.md").exists()

    report = (out / "report.md").read_bytes()
    again = subprocess.run(_pipeline(out), cwd=ROOT, capture_output=True, text=True)
    assert again.returncode == 0, again.stderr[-2000:]
    for stage in ("the MPS run is complete; reused", "the interFoam run is complete; reused",
                  "the comparison of these runs is done; reused"):
        assert stage in again.stderr
    assert (out / "report.md").read_bytes() == report

    # Another interFoam closure: that stage alone runs again, the old case kept as vof.prev.
    other = subprocess.run(_pipeline(out, "--vof-set", "effects.turbulence=false"), cwd=ROOT, capture_output=True,
                           text=True)
    assert other.returncode == 0, other.stderr[-2000:]
    assert "holds an interFoam case of another scene; moved to" in other.stderr
    assert (out / "vof.prev" / "summary.json").exists() and "the MPS run is complete; reused" in other.stderr
