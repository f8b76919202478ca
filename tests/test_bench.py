"""The speed bench's own logic (``make bench`` runs it for real): sizes, the busy-machine test,
growth taken by size, and one tiny measured run with every recorded field."""

from __future__ import annotations

import pytest

from bench.bench_dam_break import BUSY_CORES, STREAM_SLOWER, _child, across_for, busy_reason, slow_phase, summarise


@pytest.mark.parametrize("solved", [1_000, 10_000, 16_000, 100_000, 1_000_000])
def test_a_level_has_about_the_asked_particle_count(solved):
    n = across_for(solved)
    # 2 n^2 fluid + 28 n wall particles; the rounding of n moves it by at most 4n + 30 (one step of n)
    assert abs(2 * n * n + 28 * n - solved) <= 4 * n + 30


def _run(n, threads, ns, busy=None, wall=1.0):
    return {"solved_particles": n, "total_particles": n + 100, "threads": threads, "ns_per_particle_step": ns,
            "ms_per_step": ns * n * 1e-6, "wall_s": wall, "busy": busy, "particle_steps_per_second": 1e9 / ns,
            "peak_rss_bytes": 1000 * n, "ppe_iterations": [1], "ppe_residuals": [1e-7]}


def test_growth_is_taken_by_size_and_busy_runs_are_left_out():
    runs = [_run(100_000, 1, 1500.0), _run(1_000, 1, 1000.0), _run(10_000, 1, 1200.0),
            _run(1_000, 1, 9000.0, busy="others"), _run(100_000, 2, 800.0), _run(16_000, 1, 1100.0),
            _run(16_000, 2, 600.0)]
    s = summarise(runs)
    assert s["cost_growth_by_size_one_thread"] == pytest.approx(1.5)  # 1500 / 1000, not in the given order
    assert s["two_thread_speedup"] == {"16000": pytest.approx(1100 / 600), "100000": pytest.approx(1500 / 800)}
    assert s["measured"]["two_thread_speedup_from_16k"] == pytest.approx(1100 / 600)
    assert s["measured"]["particle_steps_per_second_at_16k_one_thread"] == pytest.approx(1e9 / 1100)
    assert s["targets_met"]["cost_growth_1e3_to_1e6"] is False
    assert len(s["busy_runs"]) == 1
    assert s["memory_bytes_per_particle"]["1100-10100"] == pytest.approx(1000)


def test_the_memory_streams_two_thread_speed_up_is_recorded_beside_the_runs():
    from bench.bench_dam_break import markdown_table, threaded_stream_ms

    runs = [{**_run(1_000, 1, 1000.0), "stream_threads_ms": 6.0}, {**_run(1_000, 2, 600.0), "stream_threads_ms": 5.0},
            {**_run(16_000, 1, 1000.0), "stream_threads_ms": 6.4}, {**_run(16_000, 2, 600.0), "stream_threads_ms": 4.6}]
    s = summarise(runs)
    assert s["memory_stream_two_thread_speedup"] == pytest.approx(6.2 / 4.8)  # medians of each thread count
    assert summarise([_run(1_000, 1, 1000.0), _run(1_000, 2, 600.0)])["memory_stream_two_thread_speedup"] is None
    for r in s["levels"]:
        r.update(time_share={}, other_processes_cores=0.0, cpu_per_thread_wall=1.0, ppe_mean_iterations=1.0,
                 ppe_max_residual=1e-7, steps=1, window_s=[0.0, 0.005])
    table = markdown_table({"mps_dam_break": {**s, "machine": {"cpu_model": "x", "cpus": 2}}})
    assert "two threads stream 1.29x what one does" in table
    assert threaded_stream_ms(repeats=1) > 0.0  # the real triad, on this process's threads


def test_the_two_thread_speed_up_is_taken_within_each_sweep():
    # sweep 0 fast, sweep 1 slow (the machine drifted): each sweep's own ratio is 2, the medians' is not
    runs = [{**_run(16_000, 1, 1000.0), "sweep": 0}, {**_run(16_000, 2, 500.0), "sweep": 0},
            {**_run(16_000, 1, 3000.0), "sweep": 1}, {**_run(16_000, 2, 1500.0), "sweep": 1},
            {**_run(16_000, 1, 2000.0), "sweep": 2}, {**_run(16_000, 2, 1000.0), "sweep": 2, "busy": "others"}]
    s = summarise(runs)
    assert s["two_thread_speedup"]["16000"] == pytest.approx(2.0)


def test_a_run_beside_another_job_is_marked_busy():
    idle = {"other_processes_cores": 0.02, "cpu_per_thread_wall": 0.99}
    assert busy_reason(idle) is None
    assert "other processes" in busy_reason({**idle, "other_processes_cores": BUSY_CORES + 0.5})
    assert "waited for cores" in busy_reason({**idle, "threads": 1, "cpu_per_thread_wall": 0.5})
    assert busy_reason({**idle, "threads": 2, "cpu_per_thread_wall": 0.8}) is None  # serial parts, not a busy machine


def test_a_bench_in_a_slow_phase_of_the_host_is_kept_beside_the_record_not_over_it():
    """The host's memory speed drifts with what its neighbours run, with nothing of this machine
    busy: a bench whose stream calibration (median over its levels) is well above the record's, on
    the same CPU model and core count, is not recorded over it; another machine is not compared."""
    def bench(*streams, model="AMD EPYC", cpus=2):
        return {"machine": {"cpu_model": model, "cpus": cpus},
                "levels": [{"stream_calibration_ms": v} for v in streams]}

    record = bench(6.6, 6.1, 7.9)  # median 6.6
    assert slow_phase(bench(6.5, 7.0, 7.8), record) is None
    slowest_kept = STREAM_SLOWER * 6.6
    assert slow_phase(bench(slowest_kept - 0.01, 6.0, 9.0), record) is None
    assert "slow phase" in slow_phase(bench(7.7, 8.7, 10.4), record)  # 2026-12-24's slow run
    assert slow_phase(bench(7.7, 8.7, 10.4, model="Intel Xeon"), record) is None
    assert slow_phase(bench(7.7, 8.7, 10.4, cpus=16), record) is None
    assert slow_phase(bench(8.7), None) is None  # nothing recorded yet


def test_the_bench_keeps_its_record_when_a_later_run_caught_a_slow_phase(tmp_path, monkeypatch):
    import json

    import bench.bench_dam_break as bd

    stream = {"ms": 6.6}

    def child(across, threads, window):
        return {**_run(2 * across * across, threads, 1000.0), "steps": 4, "cpu_s": 1.0, "cpu_per_thread_wall": 1.0,
                "other_processes_cores": 0.0, "time_share": {}, "ppe_mean_iterations": 17.0,
                "stream_calibration_ms": stream["ms"]}

    monkeypatch.setattr(bd, "_child", child)
    out = tmp_path / "results.json"
    argv = ["--sizes", "1000", "--threads", "1", "--repeats", "1", "--out", str(out)]
    assert bd.main(argv) == 0
    first = json.loads(out.read_text())["mps_dam_break"]
    stream["ms"] = 9.0  # the host slowed down
    assert bd.main(argv) == 0
    data = json.loads(out.read_text())
    assert data["mps_dam_break"] == first
    assert "slow phase" in data["mps_dam_break_slow_phase"]["not_recorded_because"]
    assert bd.main([*argv, "--force"]) == 0
    data = json.loads(out.read_text())
    assert data["mps_dam_break"]["levels"][0]["stream_calibration_ms"] == 9.0
    assert "mps_dam_break_slow_phase" not in data


def test_the_fishway_bench_keeps_its_record_when_a_later_run_caught_a_slow_phase(tmp_path, monkeypatch):
    import json

    import bench.bench_fishway_levels as bf

    stream = {"ms": 6.6}

    def child(d0, threads):
        n = int(0.01 / d0 * 1000)
        return {**_run(n, threads, 1000.0), "d0_m": d0, "steps": 4, "cpu_s": 1.0, "cpu_per_thread_wall": 1.0,
                "other_processes_cores": 0.0, "time_share": {}, "ppe_mean_iterations": 8.0, "ppe_max_residual": 1e-4,
                "window_s": [0.5, 0.75], "stream_calibration_ms": stream["ms"]}

    monkeypatch.setattr(bf, "_child", child)
    out = tmp_path / "fishway.json"
    argv = ["--d0", "0.02", "--threads", "1", "--repeats", "1", "--out", str(out)]
    assert bf.main(argv) == 0
    first = json.loads(out.read_text())["levels"]
    stream["ms"] = 9.0  # the host slowed down: the record stays, the run is kept beside it
    assert bf.main(argv) == 0
    data = json.loads(out.read_text())
    assert data["levels"] == first
    assert "slow phase" in data["levels_slow_phase"]["not_recorded_because"]
    assert bf.main([*argv, "--force"]) == 0
    data = json.loads(out.read_text())
    assert data["levels"]["levels"][0]["stream_calibration_ms"] == 9.0
    assert "levels_slow_phase" not in data


def test_one_tiny_run_records_every_figure():
    """One level as the bench runs it: in a process of its own, so that its peak memory is its own
    (a test worker's high-water mark is whatever test before this one reached)."""
    r = _child(6, 1, 0.004)
    assert r["steps"] >= 3 and r["threads"] == 1
    assert len(r["ppe_iterations"]) == len(r["ppe_residuals"]) == r["steps"]
    assert max(r["ppe_residuals"]) <= 10 * r["ppe_rtol"]  # the solver's own acceptance: 10x rtol for round-off
    assert r["window_s"][1] == pytest.approx(0.004)
    assert r["cpu_s"] > 0 and r["wall_s"] > 0 and r["peak_rss_bytes"] > r["rss_after_imports_bytes"] > 0
    assert 0 < sum(r["time_share"].values()) <= 1.0 + 1e-9


def test_one_tiny_fishway_window_records_every_figure():
    """The fishway bench's run (issue 33 item 5): the same figures as the dam break's."""
    from bench.bench_fishway_levels import TABLE_BEGIN, markdown_table, measure, summarise

    r = measure(0.02, 1, window=(0.0, 0.02))
    assert r["steps"] >= 2 and r["threads"] == 1 and r["window_s"][1] == pytest.approx(0.02)
    assert len(r["ppe_iterations"]) == len(r["ppe_residuals"]) == r["steps"]
    assert max(r["ppe_residuals"]) <= 10 * r["ppe_rtol"]  # the solver's own acceptance: 10x rtol for round-off
    assert r["cpu_s"] > 0 and r["load_average_before"] >= 0 and r["stream_calibration_ms"] > 0
    r["busy"], r["sweep"] = None, 0
    s = summarise([r])
    assert s["levels"][0]["solved_particles"] == r["solved_particles"] and s["busy_runs"] == []
    table = markdown_table({"levels": {**s, "machine": {"cpu_model": "x", "cpus": 2}, "measured_on": "today"}})
    assert table.startswith(TABLE_BEGIN) and f"| 0.02 | {r['solved_particles']:,} | 1 |" in table
