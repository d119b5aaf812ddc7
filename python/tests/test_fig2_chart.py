"""studies/fig2_chart.py on synthetic Fig. 2 ensembles whose answers are known: the paper's
statements found where the synthetic runs differ by construction, not found where two runs are
the same series, and the snapshot of ensembles still running (--completed-only)."""
import csv
import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "studies"))
import fig2_chart  # noqa: E402

RAMP_END = 0.17  # s
DURATION = 20.0  # s


def write_member(d, strain_ramp, strain_slope, nu_slope, rng_noise):
    """A member: strain and nu linear in t over the ramp, then growing by `*_slope` per decade
    of t over the hold, with the noise the caller draws (so twins can share it)."""
    d.mkdir(parents=True)
    t = np.concatenate([np.linspace(0.0, RAMP_END, 18), np.linspace(0.2, DURATION, 199)])
    hold = t >= RAMP_END
    decades = np.where(hold, np.log10(np.maximum(t, RAMP_END) / RAMP_END), 0.0)
    strain = np.where(hold, strain_ramp + strain_slope * decades, strain_ramp * t / RAMP_END)
    nu = np.where(hold, 0.05 + nu_slope * decades, 0.05 * t / RAMP_END)
    strain = strain + rng_noise[0] * strain_ramp * 0.05
    nu = nu + rng_noise[1] * 0.002
    write_run_files(d, t, strain, nu)


def write_run_files(d, t, strain, nu):
    """series.csv (time, a 400 kPa stress, strain, nu) and a completed run's summary.json."""
    with open(d / "series.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time [s]", "stress [Pa]", "strain [1]", "broken_fraction [1]"])
        w.writerows([[ti, 4e5, ei, ni] for ti, ei, ni in zip(t, strain, nu)])
    (d / "summary.json").write_text(json.dumps({
        "kind": "oedometer", "completed": True, "t_F": 0.2, "grains": 75, "particles": 4950,
        "material": {"eta": 1.0}, "loading": {"ramp_end_time": RAMP_END, "duration": DURATION},
        "first_fracture_time": 0.1, "wall_time_s": 60.0,
        "final": {"time": DURATION, "strain": float(strain[-1]), "broken_fraction": float(nu[-1])},
        "keys": {"supported": {"solver.tolerance": 1e-7}, "experimental": {}},
        "invariants": {"held": True, "checks": {}}}))


def write_fig2(root, n=8, missing=()):
    """The five runs of Fig. 2, n members each: fast_r050 creeps four times faster in strain
    than fast_r025 (and the same in nu: the same series), strong_r050 ends at twice
    strong_r017's strain, slow_r025 is fast_r025's series (their t_F are equal): nothing to
    find in (b). `missing`: (run, member) pairs given no summary.json (stopped members)."""
    rng = np.random.default_rng(5)
    for k in range(n):
        noise = rng.normal(size=2)
        spec = {"fast_r025": (0.05, 0.005, 0.02), "slow_r025": (0.05, 0.005, 0.02),
                "fast_r050": (0.05, 0.02, 0.02), "strong_r017": (0.02, 0.002, 0.01),
                "strong_r050": (0.04, 0.004, 0.01)}
        for run, (ramp, slope, nu_slope) in spec.items():
            d = root / run / f"member_{k:03d}"
            write_member(d, ramp, slope, nu_slope, noise)
            if (run, k) in missing:
                (d / "summary.json").unlink()


def cells(line):
    """A markdown table row's cells (escaped pipes kept inside their cell)."""
    return [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]


def verdicts(table):
    rows = [cells(line) for line in table.splitlines() if line.startswith("| (")
            or line.startswith("| nu and strain")]
    return [(r[0].strip(), r[1].strip(), r[-1].strip(), r[-2].strip()) for r in rows]


@pytest.fixture(scope="module")
def drawn(tmp_path_factory):
    root = tmp_path_factory.mktemp("fig2")
    write_fig2(root / "runs")
    assert fig2_chart.main(["--runs", str(root / "runs"), "--realisations", "8",
                            "--figures", str(root / "figures")]) == 0
    return root / "figures"


def test_each_statement_is_found_where_the_runs_differ_and_not_where_they_are_the_same(drawn):
    rows = verdicts((drawn / "fig2_table.md").read_text())
    by = {(s[:3], m.split(" ")[1] if s.startswith("(c)") else ""): (v, p) for s, m, v, p in rows}
    assert by[("(b)", "")][0] == "not shown"  # the same series: p = 1
    assert by[("(b)", "")][1].startswith("1 (")
    assert by[("(c)", "strain")][0] == "supported"  # four times the creep rate
    assert by[("(c)", "nu")][0] == "not shown"  # the same nu series
    assert by[("(d)", "")][0] == "supported"  # twice the end strain
    assert rows[-1][0].startswith("nu and strain") and rows[-1][2] == "supported"


def test_the_effects_are_the_constructed_ones(drawn):
    text = (drawn / "fig2_table.md").read_text()
    (c_strain,) = [line for line in text.splitlines() if "d strain / d log10 t" in line]
    effect = float(cells(c_strain)[4].split()[0])
    assert effect == pytest.approx(0.015, rel=0.05)  # 0.02 - 0.005 per decade
    (d_row,) = [line for line in text.splitlines() if line.startswith("| (d)")]
    assert "ratio of medians 2" in d_row  # 0.04 / 0.02 (plus the same noise)
    for panel in "bcd":
        assert (drawn / f"fig2_{panel}.png").stat().st_size > 10_000
        with open(drawn / f"fig2_{panel}.csv") as f:
            assert len(list(csv.reader(f))) > 50


def test_completed_only_draws_the_members_that_finished_and_leaves_out_empty_runs(tmp_path):
    missing = {("fast_r050", 3)} | {("strong_r017", k) for k in range(8)}
    write_fig2(tmp_path / "runs", missing=missing)
    args = ["--runs", str(tmp_path / "runs"), "--realisations", "8",
            "--figures", str(tmp_path / "figures")]
    with pytest.raises(Exception):
        fig2_chart.main(args)  # without the flag a missing summary is an error
    assert fig2_chart.main(args + ["--completed-only"]) == 0
    text = (tmp_path / "figures" / "fig2_table.md").read_text()
    assert "--completed-only" in text
    values = [cells(line) for line in text.splitlines() if line.startswith("| c ")]
    counts = {r[1]: int(r[2]) for r in values}
    assert counts == {"r = 0.25": 8, "r = 0.5": 7}
    assert not any(line.startswith("| (d)") for line in text.splitlines())  # no r = 0.17 run


def test_the_rank_sum_p_finds_separated_groups_and_holds_its_level_under_the_null():
    rng = np.random.default_rng(11)
    apart = fig2_chart.permutation_rank_p(np.full(8, 0.02), np.full(8, 0.005), rng)
    assert apart < 1e-3  # the median difference's permutation p was 0.62 here
    assert fig2_chart.permutation_rank_p(np.arange(8.0), np.arange(8.0), rng) == 1.0
    with_nan = fig2_chart.permutation_rank_p(np.r_[np.full(7, 1.0), np.nan], np.zeros(8), rng)
    assert with_nan < 1e-3  # a realisation without a slope is left out, not ranked
    null = [fig2_chart.permutation_rank_p(rng.normal(size=8), rng.normal(size=8), rng)
            for _ in range(300)]
    rate = np.mean(np.array(null) < 0.05)
    assert rate < 0.09  # 5 % nominal; 300 draws: 95 % of rates below about 0.075


def test_groups_too_small_for_the_test_get_no_verdict_and_no_p(tmp_path):
    # Three members a run: 3 against 3 can reach p = 0.1 at best, so no statement is decided,
    # however far apart the runs are (fast_r050 creeps four times faster than fast_r025).
    write_fig2(tmp_path / "runs", n=3)
    assert fig2_chart.main(["--runs", str(tmp_path / "runs"), "--realisations", "3",
                            "--figures", str(tmp_path / "figures")]) == 0
    rows = verdicts((tmp_path / "figures" / "fig2_table.md").read_text())
    tested = [r for r in rows if r[0].startswith("(")]
    assert len(tested) == 4
    for statement, _, verdict, p in tested:
        assert verdict == "too few realisations (smallest attainable p 0.1)", statement
        assert p == "-"
    # One member a run: 5 runs, fewer than the rho interval needs.
    write_fig2(tmp_path / "one", n=1)
    assert fig2_chart.main(["--runs", str(tmp_path / "one"), "--realisations", "1",
                            "--figures", str(tmp_path / "figures_one")]) == 0
    rows = verdicts((tmp_path / "figures_one" / "fig2_table.md").read_text())
    assert not any(r[0].startswith("nu and strain") for r in rows)
    assert all(r[2].startswith("too few realisations (smallest attainable p 1)") for r in rows)
    assert fig2_chart.smallest_p(4, 4) == pytest.approx(2 / 70)
    assert fig2_chart.too_few(4, 4) is None and fig2_chart.too_few(1, 8) is not None
    assert fig2_chart.too_few(3, 4) is not None and fig2_chart.too_few(3, 5) is None


def test_each_members_cost_is_summed_over_its_processes(tmp_path):
    write_fig2(tmp_path / "runs", n=8)
    runs = tmp_path / "runs"
    # fast_r025: an ensemble record that added up three processes per member; strong_r017:
    # members kept with cost.json; the others: summary.json alone (its last process).
    members = [{"dir": f"member_{k:03d}", "state": "completed", "wall_s": 1000.0 + k,
                "cpu_s": 500.0} for k in range(8)]
    (runs / "fast_r025" / "ensemble.json").write_text(json.dumps({"members": members}))
    for k in range(8):
        (runs / "strong_r017" / f"member_{k:03d}" / "cost.json").write_text(
            json.dumps({"wall_s": 300.0, "cpu_s": 200.0}))
    # strong_r050: the runs' own record, complete for all but member 0 (which falls back to
    # its wall_time_s).
    for k in range(8):
        summary = runs / "strong_r050" / f"member_{k:03d}" / "summary.json"
        s = json.loads(summary.read_text())
        s["cost_all_processes"] = {"wall_s": 90.0, "cpu_s": 80.0, "processes": 2,
                                   "complete": k != 0}
        summary.write_text(json.dumps(s))
    assert fig2_chart.main(["--runs", str(runs), "--realisations", "8",
                            "--figures", str(tmp_path / "figures")]) == 0
    text = (tmp_path / "figures" / "fig2_table.md").read_text()
    values = {(r[0], r[1]): r for r in (cells(line) for line in text.splitlines()
                                        if re.match(r"\| [bcd] \|", line))}
    assert values[("b", "2300 kPa/s")][-2:] == ["500-500", "1000-1007"]
    assert values[("d", "r = 0.17")][-2:] == ["200-200", "300-300"]
    assert values[("b", "230 kPa/s")][-2:] == ["-", ">= 60-60"]  # summary wall_time_s only
    assert values[("d", "r = 0.5")][-2:] == ["-", ">= 60-90"]
    # fast_r025 is drawn in (b) and (c) but counted once: 8 x 500 + 8 x 200 + 7 x 80 s of CPU.
    assert "Cost of the 40 runs" in text and "CPU 6160 s" in text
    assert "For 17 runs only the last process's wall time is known" in text


def test_completed_only_leaves_out_a_stopped_members_summary(tmp_path):
    write_fig2(tmp_path / "runs", n=8)
    summary = tmp_path / "runs" / "fast_r050" / "member_002" / "summary.json"
    s = json.loads(summary.read_text())
    s["completed"] = False
    summary.write_text(json.dumps(s))
    assert fig2_chart.main(["--runs", str(tmp_path / "runs"), "--realisations", "8",
                            "--completed-only", "--figures", str(tmp_path / "figures")]) == 0
    text = (tmp_path / "figures" / "fig2_table.md").read_text()
    counts = {r[1]: int(r[2]) for r in (cells(line) for line in text.splitlines()
                                        if line.startswith("| c "))}
    assert counts == {"r = 0.25": 8, "r = 0.5": 7}


def write_staircase(d, strain_steps, nu_steps):
    """A member whose hold is a staircase: strain rises by 0.004 at each time of `strain_steps`
    and nu by 0.02 at each of `nu_steps` (s), flat between; both only grow."""
    d.mkdir(parents=True)
    t = np.concatenate([np.linspace(0.0, RAMP_END, 18), np.arange(0.18, DURATION + 1e-9, 0.01)])
    strain = 0.03 + 0.004 * np.searchsorted(np.sort(strain_steps), t, side="right")
    nu = 0.05 + 0.02 * np.searchsorted(np.sort(nu_steps), t, side="right")
    write_run_files(d, t, strain, nu)


@pytest.mark.parametrize("shared", [True, False])
def test_nu_and_strain_together_is_their_timing_not_their_growth(tmp_path, shared):
    # 10 members of one run, each a staircase of 12 strain steps at random times of the hold.
    # Shared: nu steps at the same times (the strain grows where interfaces break). Independent:
    # nu steps at other random times. Both series only grow in either case, so the rho of the
    # two levels is high in both (no test); the increments' rho tells them apart.
    rng = np.random.default_rng(11)
    level_rhos = []
    for k in range(10):
        steps = rng.uniform(0.5, DURATION - 0.5, 12)
        other = steps if shared else rng.uniform(0.5, DURATION - 0.5, 12)
        d = tmp_path / "runs" / "fast_r025" / f"member_{k:03d}"
        write_staircase(d, steps, other)
        series = np.genfromtxt(d / "series.csv", delimiter=",", skip_header=1)
        hold = series[:, 0] >= RAMP_END
        level_rhos.append(fig2_chart.stats.spearmanr(series[hold, 2], series[hold, 3])[0])
    assert np.median(level_rhos) > 0.8  # the levels' rho: high whether or not they move together
    assert fig2_chart.main(["--runs", str(tmp_path / "runs"), "--realisations", "10",
                            "--completed-only", "--figures", str(tmp_path / "figures")]) == 0
    rows = [r for r in verdicts((tmp_path / "figures" / "fig2_table.md").read_text())
            if r[0].startswith("nu and strain")]
    assert len(rows) == 1
    _, _, verdict, p = rows[0]
    if shared:
        assert verdict == "supported" and float(p) < 0.01
    else:
        assert verdict == "not shown" and float(p) > 0.05


def test_holm_adjusts_a_family_step_down():
    # Sorted 0.01, 0.03, 0.04: x3 = 0.03, x2 = 0.06, x1 = 0.04 raised to the running 0.06.
    assert fig2_chart.holm(np.array([0.01, 0.04, 0.03])) == pytest.approx([0.03, 0.06, 0.06])
    assert fig2_chart.holm(np.array([0.6, 0.7])) == pytest.approx([1.0, 1.0])  # capped at 1
    assert fig2_chart.holm(np.array([0.02])) == pytest.approx([0.02])


def test_overlap_rows_cell_is_the_share_of_rows_beyond_each_runs_bound():
    from fracture.run import Run

    def run(overlaps, bound):
        checks = {"overlap": {"bound": bound}} if bound is not None else {}
        return Run(Path("member"), {"invariants": {"checks": checks}},
                   {"max_overlap": np.array(overlaps)})
    runs = [run([0.0, 0.2, 0.3, 0.3], 0.1),   # 3 of 4 rows beyond
            run([0.0, 0.05, 0.2, 0.0], 0.1),  # 1 of 4
            run([0.5, 0.5], None)]            # no bound: left out
    assert fig2_chart.overlap_rows_cell(runs) == "0.50 (0.25-0.75)"
    assert fig2_chart.overlap_rows_cell([run([0.5], None)]) == "-"
