"""studies/two_arms.py: how long a member's overlaps stay, from its series rows."""
import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "studies"))
import two_arms  # noqa: E402


def member(d, overlaps, bound=1e-4):
    d.mkdir(parents=True)
    rows = "\n".join(f"{0.01 * i},{o}" for i, o in enumerate(overlaps))
    (d / "series.csv").write_text("time [s],max_overlap [m]\n" + rows + "\n")
    (d / "summary.json").write_text(json.dumps({
        "completed": True, "invariants": {"held": False, "checks": {"overlap": {"bound": bound}}}}))


def test_overlap_rows_are_the_share_beyond_each_members_bound_in_seed_order(tmp_path):
    # Member of seed 2 first in the record: the rows come out in seed order all the same.
    member(tmp_path / "member_001", [0.0, 5e-4, 5e-4, 5e-4])    # made at the 2nd row, kept
    member(tmp_path / "member_000", [0.0, 5e-4, 0.0, 0.0])      # made and removed
    member(tmp_path / "member_002", [0.0, 5e-4, 5e-4], bound=1e-3)  # never beyond its own bound
    member(tmp_path / "member_003", [9.0, 9.0])                 # stopped: not counted
    (tmp_path / "ensemble.json").write_text(json.dumps({"members": [
        {"dir": "member_001", "seed": 2, "state": "completed"},
        {"dir": "member_000", "seed": 1, "state": "completed"},
        {"dir": "member_002", "seed": 3, "state": "completed"},
        {"dir": "member_003", "seed": 4, "state": "stopped"}]}))
    rows = two_arms.overlap_rows(tmp_path)
    assert rows.shape == (3, 2)
    assert rows[:, 0] == pytest.approx([0.25, 0.75, 0.0])
    assert rows[:, 1] == pytest.approx([0.0, 0.5, 0.5])  # mm, the median over the rows
