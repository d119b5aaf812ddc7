"""studies/ensemble_common.py: what an ensemble's members cost, from its record and, for members
restored from a kept copy (no process of theirs in the record), from their own summaries."""
import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "studies"))
import ensemble_common  # noqa: E402


def summary(d, loop_wall, wall, loop_cpu, resumed_from=0, duration=2.0):
    d.mkdir(parents=True)
    (d / "summary.json").write_text(json.dumps({
        "timing": {"loading_s": loop_wall}, "wall_time_s": wall, "resumed_from_step": resumed_from,
        "profile_cpu": {"total_s": loop_cpu}, "loading": {"duration": duration}}))


def test_a_restored_member_costs_its_own_loop_cpu_and_a_resumed_one_is_left_out(tmp_path):
    summary(tmp_path / "member_000", loop_wall=90.0, wall=100.0, loop_cpu=85.0)
    summary(tmp_path / "member_001", loop_wall=50.0, wall=60.0, loop_cpu=40.0)  # restored
    summary(tmp_path / "member_002", loop_wall=10.0, wall=12.0, loop_cpu=9.0, resumed_from=400)
    summary(tmp_path / "member_003", loop_wall=10.0, wall=12.0, loop_cpu=9.0)  # not completed
    record = {"_dir": str(tmp_path), "members": [
        {"dir": "member_000", "state": "completed", "cpu_s": 120.0},
        {"dir": "member_001", "state": "completed", "cpu_s": 0.0},
        {"dir": "member_002", "state": "completed", "cpu_s": 0.0},
        {"dir": "member_003", "state": "stopped", "cpu_s": 5.0}]}
    # member 0: its process's CPU times the loop's share of its wall time, 120 x 0.9 = 108 s;
    # member 1: restored, one process: its loop's own CPU, 40 s; member 2: restored from a run
    # of several processes, whose last one alone its summary times: left out.
    assert ensemble_common.member_costs(record) == [(pytest.approx(108.0), 2.0), (40.0, 2.0)]
    assert ensemble_common.cpu_per_simulated_second(record) == pytest.approx(148.0 / 4.0)
