"""studies/hold_stress.py on synthetic hold ensembles whose creep is known: the slopes it fits
and the fraction of members still breaking, against the hold stress."""
import csv
import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "studies"))
import hold_stress  # noqa: E402

RAMP_END = 0.17  # s
DURATION = 20.0  # s


def write_member(d, nu_slope, strain_slope, last_fracture, jump_at=None):
    """nu and strain grow by their slopes per decade of t over the hold; fractures every 10 ms
    up to `last_fracture` (s); with jump_at a collapse (strain +0.01 in one 0.1 s row)."""
    d.mkdir(parents=True)
    t = np.concatenate([np.linspace(0.0, RAMP_END, 18), np.arange(0.2, DURATION + 1e-9, 0.1)])
    decades = np.log10(np.maximum(t, RAMP_END) / RAMP_END)
    nu = 0.05 + nu_slope * decades
    strain = 0.03 + strain_slope * decades
    if jump_at is not None:
        strain = strain + np.where(t >= jump_at, 0.01, 0.0)
    with open(d / "series.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time [s]", "stress [Pa]", "strain [1]", "broken_fraction [1]"])
        w.writerows([[ti, 4e5, ei, ni] for ti, ei, ni in zip(t, strain, nu)])
    times = np.arange(0.01, last_fracture + 1e-9, 0.01)
    with open(d / "fractures.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time [s]", "step [1]", "interface [1]", "particle_a [1]", "particle_b [1]",
                    "jumped [1]", "broken_fraction [1]"])
        w.writerows([[ti, int(ti / 5e-4), i, 2 * i, 2 * i + 1, 0, 0.0]
                     for i, ti in enumerate(times)])
    (d / "summary.json").write_text(json.dumps({
        "kind": "oedometer", "completed": True, "t_F": 0.2, "first_fracture_time": 0.01,
        "loading": {"ramp_end_time": RAMP_END, "duration": DURATION},
        "final": {"time": DURATION, "strain": float(strain[-1]), "broken_fraction": float(nu[-1])},
        "invariants": {"held": True, "checks": {}}}))


def write_ensemble(root, members):
    root.mkdir(parents=True)
    entries = []
    for i, kw in enumerate(members):
        write_member(root / f"member_{i:03d}", **kw)
        entries.append({"index": i, "dir": f"member_{i:03d}", "seed": 1 + i,
                        "perturbation": 0.0, "overrides": [], "state": "completed",
                        "exit": "exit 0", "wall_s": 1.0, "invariants_held": True})
    (root / "ensemble.json").write_text(json.dumps({
        "format": "fracture ensemble 1", "scene": "/abs/scene.toml", "overrides": [],
        "vary": "sample", "first_seed": 1, "realisations": len(members), "members": entries}))


def rows_of(table):
    return {int(c[0]): c for c in ([x.strip() for x in re.split(r"(?<!\\)\|", line)[1:-1]]
                                   for line in table.splitlines() if re.match(r"\| \d", line))}


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    """Three hold stresses, 6 members each: the nu slope 0.01, 0.02, 0.04 per decade (the
    strain's a fifth of it); the members stop breaking at 3, 8 and 30 s (never, by 20 s)."""
    root = tmp_path_factory.mktemp("hold")
    rng = np.random.default_rng(3)
    pairs = []
    for kpa, slope, stop in ((300, 0.01, 3.0), (400, 0.02, 8.0), (500, 0.04, 30.0)):
        members = [{"nu_slope": slope * (1 + 0.05 * rng.normal()), "strain_slope": slope / 5,
                    "last_fracture": stop} for _ in range(6)]
        write_ensemble(root / str(kpa), members)
        pairs.append(f"{kpa}={root / str(kpa)}")
    figures = root / "figures" / "new"  # a folder not there yet is made
    assert hold_stress.main(["--figures", str(figures), "--ensembles", *pairs]) == 0
    assert (figures / "hold_stress.png").stat().st_size > 10_000
    return rows_of((figures / "hold_stress.md").read_text())


def test_the_slopes_are_the_constructed_ones_with_intervals_around_them(table):
    for kpa, slope in ((300, 0.01), (400, 0.02), (500, 0.04)):
        med, lo, hi = (float(x) for x in re.findall(r"[-+0-9.e]+", table[kpa][3]))
        assert med == pytest.approx(slope, rel=0.06)
        assert lo <= med <= hi and hi - lo < 0.2 * slope
        strain = float(table[kpa][4].split()[0])
        assert strain == pytest.approx(slope / 5, rel=1e-6)


def test_still_breaking_is_the_fraction_of_members_with_a_fracture_in_the_last_tenth(table):
    # columns: breaking at 2, 5, 10, 20 s
    assert table[300][5:9] == ["6/6", "0/6", "0/6", "0/6"]
    assert table[400][5:9] == ["6/6", "6/6", "0/6", "0/6"]
    assert table[500][5:9] == ["6/6", "6/6", "6/6", "6/6"]


def test_a_collapse_in_the_hold_is_part_of_the_creep_it_fits(tmp_path):
    """A strain step of 0.01 at 5 s raises the fitted strain slope above the smooth 0.004 per
    decade (a fit stopped at the first collapse measured 0.004 and nothing of the step); early
    log-creep faster than 1 %/s is fitted, not taken for a failure."""
    write_ensemble(tmp_path / "600", [{"nu_slope": 0.03, "strain_slope": 0.004,
                                       "last_fracture": 20.0, "jump_at": 5.0}] * 3
                   + [{"nu_slope": 0.03, "strain_slope": 0.004, "last_fracture": 20.0}] * 2)
    assert hold_stress.main(["--figures", str(tmp_path),
                             "--ensembles", f"600={tmp_path / '600'}"]) == 0
    row = rows_of((tmp_path / "hold_stress.md").read_text())[600]
    med, lo, hi = (float(x) for x in re.findall(r"[-+0-9.e]+", row[4]))
    assert med > 0.004 + 0.003  # the step is in the median member's slope
    assert lo == pytest.approx(0.004, rel=1e-6)  # the smooth members' slope, exactly


def test_too_few_members_give_a_median_and_no_interval(tmp_path):
    members = [{"nu_slope": 0.02, "strain_slope": 0.004, "last_fracture": 8.0},
               {"nu_slope": 0.03, "strain_slope": 0.006, "last_fracture": 8.0}]
    write_ensemble(tmp_path / "400", members)
    assert hold_stress.main(["--figures", str(tmp_path), "--ensembles",
                             f"400={tmp_path / '400'}"]) == 0
    row = rows_of((tmp_path / "hold_stress.md").read_text())[400]
    assert row[1] == "2"
    assert row[3] == "0.025 (no interval: fewer than 4 members)"
    assert row[4] == "0.005 (no interval: fewer than 4 members)"
