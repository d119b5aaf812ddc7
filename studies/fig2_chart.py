#!/usr/bin/python3
"""Fig. 2 (b), (c), (d) from finished oedometer runs, and the paper's statements tested.

    /usr/bin/python3 studies/fig2_chart.py --runs runs/ensembles/fig2 --realisations N
        [--panels b,c,d] [--figures docs/figures]

Reads the ensembles RUNS/<run>/ (`fracture ensemble`, one per run of studies/fig2_curves.py:
member_000 .. member_<N-1>, series.csv and summary.json each); the workflow (workflow/Snakefile,
target fig2) makes them. Each curve is the median over the N realisations
(samples with their own mesh and placement seeds) with the 10-90 % band; strain and nu are drawn
on separate axes. Writes FIGURES/fig2_<panel>.png, fig2_<panel>.csv (the plotted medians and
bands) and fig2_table.md: the values at the end of the ramp and at 1, 2, 5, 10 and 20 s, the
runs' CPU and wall time over every process that ran them (fracture.member_cost: the run's
`cost_all_processes`, the ensemble's record, or the cost.json of a kept member; RUNS may be the
kept members, results/ensembles/fig2, whose CSV files are gzip-compressed), and the paper's four statements, each with an effect size, its 95 %
bootstrap interval over realisations, a permutation p-value (of the rank sum) and a verdict,
"too few realisations" where the two groups are too small for any relabelling test to reach
p < 0.05 (3 against 3: 0.1 at best; 4 against 4: 0.029):

- (b) the loading rate changes the response: strain against t / t_F, fast against slow ramp
  (max-|t| permutation test over the common t / t_F range; effect: median strain difference at
  the largest common t / t_F);
- (c) at a given sigma0, r changes the creep kinetics: d strain / d log10 t and d nu / d log10 t
  over the hold (least squares per realisation from 0.1 s after the ramp's end), r = 0.5 against
  r = 0.25, the two p-values Holm-adjusted (one statement, two observables);
- (d) at a given sigma_f, r changes the strain amplitude: strain at the end, r = 0.5 against
  r = 0.17 (difference and ratio of medians);
- nu and strain evolve together in the creep phase: per run, Spearman's rho between the increments
  of strain and of nu over consecutive 0.1 s windows of the hold (does the strain grow where
  interfaces break?), the median over runs with its bootstrap interval, against the same median
  with each run's nu increments shifted circularly by a random lag (the same increments, their
  timing made independent of the strain's); "supported" when that permutation p < 0.05 and the
  interval excludes 0. (The rho of the two levels is no test: two series that both only grow
  have a rho near 1 whatever their timing.)
A curve whose runs stopped early is drawn as far as they got and the figure says so.
"""
import argparse
import csv
import json
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy import stats  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "python"))
from fig2_curves import PANELS  # noqa: E402
from fracture import member_cost, read_run  # noqa: E402
from fracture.stats import (bootstrap_median_difference, label_sets, max_t_test,  # noqa: E402
                            observed_mask, smallest_pvalue)
from fracture.tables import markdown_table  # noqa: E402

TABLE_TIMES = (1.0, 2.0, 5.0, 10.0, 20.0)  # s, plus the end of the ramp
RESAMPLES = 4000
PERMUTATIONS = 4000
ALPHA = 0.05
RHO_RUNS = 8  # runs the median rho's bootstrap interval needs before it is reported
# s: the windows whose strain and nu increments are compared. A collapse takes a few 10 ms
# series rows, and a fracture's strain may come a row after it; 0.1 s holds both.
INCREMENT_WINDOW = 0.1
CAPTION = ("Line: median of {n} realisations (own mesh and placement seeds); band: 10-90 %. "
           "t_F = F0f / |dT/dt|: the time the ramp takes to reach the fracture force of an "
           "interface of mean area; eta = 1 s: the damage viscosity (Eq. 4).")


class Curve:
    """The realisations of one run: their series and summaries."""

    def __init__(self, runs, run, n, completed_only=False):
        self.name = run
        # The ensemble RUNS/<run> of `fracture ensemble` (the workflow's fig2/<run>): member
        # k - 1 is realisation k (seed k). With completed_only, the members without a
        # summary.json (not started, or stopped and not resumed yet) are left out.
        dirs = [runs / run / f"member_{k:03d}" for k in range(n)]
        if completed_only:
            dirs = [d for d in dirs if (d / "summary.json").exists()]
        self.runs = [read_run(d) for d in dirs]
        if completed_only:
            self.runs = [r for r in self.runs if r.completed]
        if not self.runs:
            raise LookupError(f"{runs / run}: no completed member")
        self.costs = [member_cost(r, runs / run) for r in self.runs]
        s = self.runs[0].summary
        self.t_F = s["t_F"]
        self.eta = s["material"]["eta"]
        self.ramp_end = s["loading"]["ramp_end_time"]
        self.asked = s["loading"]["duration"]
        self.reached = min(r.series["time"][-1] for r in self.runs)

    def on_grid(self, column, grid):
        """(realisations, len(grid)) values at the grid times, NaN past a run's end."""
        out = np.full((len(self.runs), len(grid)), np.nan)
        for i, r in enumerate(self.runs):
            t = r.series["time"]
            inside = grid <= t[-1] + 1e-9
            out[i, inside] = np.interp(grid[inside], t, r.series[column])
        return out

    def hold_slope(self, column):
        """Per realisation: least-squares slope of `column` against log10 t over the hold (from
        0.1 s after the ramp's end), 1 per decade."""
        slopes = []
        for r in self.runs:
            t, y = r.series["time"], r.series[column]
            inside = t >= self.ramp_end + 0.1
            if inside.sum() < 3:
                slopes.append(np.nan)
                continue
            slopes.append(np.polyfit(np.log10(t[inside]), y[inside], 1)[0])
        return np.array(slopes)

    def hold_increment_rhos(self):
        """Per realisation that moved in the hold: Spearman's rho between its strain and nu
        increments over consecutive INCREMENT_WINDOW windows from the ramp's end, at every
        circular lag of the nu increments against the strain's (lag 0, the run's own timing,
        first). A list of arrays."""
        out = []
        for r in self.runs:
            t = r.series["time"]
            grid = np.arange(self.ramp_end, t[-1] + 1e-9, INCREMENT_WINDOW)
            if len(grid) < 4:
                continue
            de = np.diff(np.interp(grid, t, r.series["strain"]))
            dn = np.diff(np.interp(grid, t, r.series["broken_fraction"]))
            if np.ptp(de) == 0 or np.ptp(dn) == 0:
                continue  # nothing moved: no association to measure
            a = stats.rankdata(de) - (len(de) + 1) / 2.0
            b = stats.rankdata(dn) - (len(dn) + 1) / 2.0
            # Pearson's r of the ranks (Spearman's rho) at every circular lag k of b: the
            # circular cross-correlation sum_j a[j] b[j + k], by FFT.
            c = np.fft.irfft(np.conj(np.fft.rfft(a)) * np.fft.rfft(b), n=len(a))
            out.append(c / np.sqrt(np.dot(a, a) * np.dot(b, b)))
        return out

    def end(self, column):
        return np.array([r.series[column][-1] for r in self.runs])


def smallest_p(n_a, n_b):
    """The smallest p the two-sided tests here can give for n_a against n_b realisations: the
    package's smallest one-sided p (fracture.stats.smallest_pvalue) twice, since the mirror of
    the observed labelling is as extreme (1 when a group is empty). Below 2 per group there is
    no spread either, so no Welch t."""
    if min(n_a, n_b) < 1:
        return 1.0
    return min(1.0, 2.0 * smallest_pvalue(n_a, n_b, PERMUTATIONS))


def too_few(n_a, n_b):
    """The verdict when n_a against n_b realisations cannot reach p < ALPHA, else None."""
    if min(n_a, n_b) >= 2 and smallest_p(n_a, n_b) < ALPHA:
        return None
    return f"too few realisations (smallest attainable p {smallest_p(n_a, n_b):.2g})"


def band(values):
    with np.errstate(all="ignore"):
        return (np.nanmedian(values, axis=0), np.nanpercentile(values, 10, axis=0),
                np.nanpercentile(values, 90, axis=0))


def permutation_rank_p(a, b, rng):
    """Two-sided permutation p of the rank sum (Wilcoxon-Mann-Whitney; ties share their mean
    rank), members relabelled. Not of the difference of medians, the effect the table reports:
    the median of 8 is one member's value, so most relabellings of two well separated groups
    keep both medians (two groups of 8 apart by 0.015 with no spread inside either gave p 0.62),
    while the rank sum sees every member."""
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    ranks = stats.rankdata(np.concatenate([a, b]))
    masks, exact = label_sets(len(a), len(b), PERMUTATIONS, rng)
    centre = len(a) * (len(ranks) + 1) / 2.0

    def stat(m):
        return np.abs(np.where(m, ranks, 0.0).sum(axis=1) - centre)
    observed = stat(observed_mask(len(a), len(b)))[0]
    permuted = stat(masks)
    extreme = np.count_nonzero(permuted >= observed - 1e-9)
    return (extreme / len(masks)) if exact else (extreme + 1) / (len(masks) + 1)


def effect(a, b, rng):
    """(median difference, its 95 % interval's ends, 'too few' text or None, permutation p or
    None) of realisations a against b."""
    est, lo, hi = bootstrap_median_difference(a, b, RESAMPLES, rng)
    few = too_few(np.isfinite(a).sum(), np.isfinite(b).sum())
    return est, lo, hi, few, (None if few else permutation_rank_p(a, b, rng))


def effect_row(statement, what, a, b, label_a, label_b, rng, unit="1", parts=None, note=""):
    """A statement's table row; `parts` (from effect(), its p possibly adjusted) when the
    caller computed them, `note` after the p."""
    est, lo, hi, few, p = parts if parts is not None else effect(a, b, rng)
    supported = p is not None and p < ALPHA and (lo > 0 or hi < 0)
    return [statement, what, f"{label_a} - {label_b}", f"{len(a)} / {len(b)}",
            f"{est:+.4g} {unit}", f"[{lo:+.4g}, {hi:+.4g}]",
            "-" if p is None else f"{p:.3g}{note}", few or ("supported" if supported else "not shown")]


def holm(ps):
    """Holm's step-down adjustment of the p-values `ps` (a family of tests of one statement)."""
    order = np.argsort(ps)
    adjusted, running = np.empty(len(ps)), 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(ps) - rank) * ps[i]))
        adjusted[i] = running
    return adjusted


def statements(curves, rng):
    rows = []
    fast, slow = curves.get("fast_r025"), curves.get("slow_r025")
    if fast and slow:
        top = min(fast.reached / fast.t_F, slow.reached / slow.t_F)
        x = np.linspace(0.0, top, 200)
        values = np.vstack([fast.on_grid("strain", x * fast.t_F),
                            slow.on_grid("strain", x * slow.t_F)])
        few = too_few(len(fast.runs), len(slow.runs))
        if not few:
            masks, exact = label_sets(len(fast.runs), len(slow.runs), PERMUTATIONS, rng)
            stat, p, at, _, _ = max_t_test(values[:, 1:], len(fast.runs), masks, exact)
        a, b = values[:len(fast.runs), -1], values[len(fast.runs):, -1]
        est, lo, hi = bootstrap_median_difference(a, b, RESAMPLES, rng)
        rows.append(["(b) the loading rate changes the response",
                     f"strain against t/t_F (0..{top:.3g}); effect at t/t_F = {top:.3g}",
                     "2300 - 230 kPa/s", f"{len(a)} / {len(b)}", f"{est:+.4g}",
                     f"[{lo:+.4g}, {hi:+.4g}]",
                     "-" if few else f"{p:.3g} (max-|t|, whole curve)",
                     few or ("supported" if p < ALPHA else "not shown")])
    r25, r50 = curves.get("fast_r025"), curves.get("fast_r050")
    if r25 and r50:
        # One statement, two observables: their p-values Holm-adjusted as a family of two.
        columns = ("strain", "broken_fraction")
        data = [(r50.hold_slope(c), r25.hold_slope(c)) for c in columns]
        parts = [effect(a, b, rng) for a, b in data]
        if all(x[4] is not None for x in parts):
            adjusted = holm(np.array([x[4] for x in parts]))
            parts = [x[:4] + (q,) for x, q in zip(parts, adjusted)]
        for column, (a, b), x in zip(columns, data, parts):
            rows.append(effect_row("(c) at sigma0 = 900 kPa, r changes the creep kinetics",
                                   f"d {'nu' if column != 'strain' else 'strain'} / d log10 t "
                                   "in the hold", a, b, "r = 0.5", "r = 0.25", rng,
                                   "1 / decade", parts=x,
                                   note=" (Holm, over strain and nu)" if x[4] is not None else ""))
    r17, r50d = curves.get("strong_r017"), curves.get("strong_r050")
    if r17 and r50d:
        a, b = r50d.end("strain"), r17.end("strain")
        row = effect_row("(d) at sigma_f = 5.5 MPa, r changes the strain amplitude",
                         f"strain at the end ({min(r17.reached, r50d.reached):.3g} s)", a, b,
                         "r = 0.5", "r = 0.17", rng)
        ratio = np.median(a) / np.median(b) if np.median(b) != 0 else float("inf")
        row[1] += f"; ratio of medians {ratio:.3g}"
        rows.append(row)
    lagged = [x for c in curves.values() for x in c.hold_increment_rhos()]
    if len(lagged) >= RHO_RUNS:
        rhos = np.array([x[0] for x in lagged])
        idx = rng.integers(0, len(rhos), (RESAMPLES, len(rhos)))
        med = np.median(rhos[idx], axis=1)
        lo, hi = np.quantile(med, 0.025, method="lower"), np.quantile(med, 0.975, method="higher")
        p = increment_p(lagged, rng)
        rows.append(["nu and strain evolve together in the creep phase",
                     f"Spearman rho of the strain and nu increments over {INCREMENT_WINDOW:g} s "
                     "windows of the hold, every run; p: each run's nu increments at a random "
                     "circular lag", "median rho",
                     f"{len(rhos)} runs", f"{np.median(rhos):.3f}", f"[{lo:.3f}, {hi:.3f}]",
                     f"{p:.3g}", "supported" if p < ALPHA and lo > 0 else "not shown"])
    return rows


def increment_p(lagged, rng):
    """One-sided permutation p of the median over runs of their lag-0 rho (hold_increment_rhos)
    against the median when each run's nu increments take an independent random nonzero
    circular lag: PERMUTATIONS draws."""
    observed = np.median([x[0] for x in lagged])
    draws = np.column_stack([x[rng.integers(1, len(x), PERMUTATIONS)] for x in lagged])
    null = np.median(draws, axis=1)
    return (np.count_nonzero(null >= observed - 1e-12) + 1) / (PERMUTATIONS + 1)


def draw(panel, curves, n, figures):
    entries = [(label, curves[run]) for label, run in PANELS[panel] if run in curves]
    if not entries:
        print(f"fig2_chart: panel ({panel}) has no run to draw: not drawn", file=sys.stderr)
        return
    axes_kinds = ["strain"] if panel == "b" else ["strain", "broken_fraction"]
    fig, axes = plt.subplots(len(axes_kinds), 1, figsize=(6.6, 3.0 + 2.4 * len(axes_kinds)),
                             dpi=140, sharex=True, squeeze=False)
    rows_out = []
    notes = []
    for colour, (label, c) in enumerate(entries):
        scale = c.t_F if panel == "b" else c.eta
        grid = np.linspace(0.0, c.reached, 801)
        x = grid / scale
        bands = {}
        for ax, column in zip(axes[:, 0], axes_kinds):
            med, lo, hi = band(c.on_grid(column, grid))
            bands[column] = (med, lo, hi)
            ax.plot(x, med, "-", color=f"C{colour}", label=f"{label}: median")
            ax.fill_between(x, lo, hi, color=f"C{colour}", alpha=0.22, lw=0,
                            label=f"{label}: 10-90 % of {len(c.runs)}")
        nu = bands.get("broken_fraction") or band(c.on_grid("broken_fraction", grid))
        for i in range(0, len(grid), 8):
            rows_out.append([label, x[i], *[b[i] for b in bands["strain"]], *[b[i] for b in nu]])
        if c.reached < c.asked - 1e-9:
            notes.append(f"{label}: simulated to {c.reached:.3g} s of the {c.asked:g} s asked")
        if panel == "b":
            notes.append(f"{label}: t_F = {c.t_F:.3g} s, ends at t/t_F = {c.reached / c.t_F:.3g}")
    axes[0, 0].set_ylabel("axial strain |U| / H")
    if panel != "b":
        axes[1, 0].set_ylabel("nu: broken / initially glued interfaces")
    axes[-1, 0].set_xlabel("t / t_F" if panel == "b" else "t / eta")
    for ax in axes[:, 0]:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    s = entries[0][1].runs[0].summary if entries else {}
    counts = sorted({len(c.runs) for _, c in entries}) or [n]
    title = (f"Fig. 2({panel}): {s.get('grains')} grains, {s.get('particles')} particles; "
             + CAPTION.format(n=" / ".join(str(k) for k in counts)))
    if notes:
        title += "\n" + "; ".join(notes)
    fig.suptitle(title, fontsize=7, wrap=True)
    fig.tight_layout()
    fig.savefig(figures / f"fig2_{panel}.png")
    plt.close(fig)
    with open(figures / f"fig2_{panel}.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["curve", "t_over_tF" if panel == "b" else "t_over_eta", "strain_median",
                    "strain_p10", "strain_p90", "nu_median", "nu_p10", "nu_p90"])
        w.writerows(rows_out)


def value_cells(c):
    cells = []
    for t in (c.ramp_end,) + TABLE_TIMES:
        e = band(c.on_grid("strain", np.array([t])))
        n = band(c.on_grid("broken_fraction", np.array([t])))
        cells.append("-" if np.isnan(e[0][0]) else
                     f"{e[0][0]:.4f} ({e[1][0]:.4f}-{e[2][0]:.4f}) / "
                     f"{n[0][0]:.3f} ({n[1][0]:.3f}-{n[2][0]:.3f})")
    return cells



def cost_cells(costs):
    """The CPU and wall time cells of a curve's members: min-max, '>=' before a wall time known
    for the last process only, '-' for CPU time not known."""
    cpus = [cpu for _, cpu, every in costs if every and cpu is not None]
    walls = [wall for wall, _, _ in costs]
    part = "" if all(every for _, _, every in costs) else ">= "
    cpu = f"{min(cpus):.0f}-{max(cpus):.0f}" if len(cpus) == len(costs) else "-"
    return [cpu, f"{part}{min(walls):.0f}-{max(walls):.0f}"]


def cost_note(costs):
    """The sentence under the values: the runs' CPU and wall time over all their processes."""
    every = [c for c in costs.values() if c[2]]
    text = (f"Cost of the {len(costs)} runs over every process that ran them (a member stopped "
            "and resumed runs in several; the ensemble's record adds them up): "
            f"CPU {sum(c[1] or 0.0 for c in every):.0f} s, wall {sum(c[0] for c in every):.0f}"
            " s, two members at a time on 2 cores at nice 19 beside other work, so the wall "
            "time is the machine's share, the CPU time the cost.")
    if len(every) < len(costs):
        text += (f" For {len(costs) - len(every)} runs only the last process's wall time is "
                 "known (summary.json `wall_time_s`): not in the sums.")
    return text


def used_keys(summary):
    """summary.json's keys as one flat map: {"supported": {...}, "experimental": {...}}, or the
    flat map of runs written before the keys were split (solver.crack_forces under its name
    then)."""
    keys = summary.get("keys", {})
    if "supported" in keys:
        return {**keys["supported"], **keys.get("experimental", {})}
    flat = dict(keys)
    if "solver.crack_forces" in flat:
        flat["experimental.crack_forces"] = flat.pop("solver.crack_forces")
    return flat


def overlap_rows_cell(runs):
    """How long the overlaps stay: per run the share of its series rows whose `max_overlap` is
    beyond its overlap bound (the velocity law keeps an overlap it finds, so one made in a
    collapse is there at every row after it); "-" for runs without the column or the bound."""
    shares = [r.overlap_rows_beyond for r in runs if r.overlap_rows_beyond is not None]
    if not shares:
        return "-"
    return f"{np.median(shares):.2f} ({min(shares):.2f}-{max(shares):.2f})"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--runs", default="runs/ensembles/fig2")
    p.add_argument("--realisations", type=int, default=8)
    p.add_argument("--panels", default="b,c,d")
    p.add_argument("--figures",
                   default=str(Path(__file__).resolve().parent.parent / "docs" / "figures"))
    p.add_argument("--completed-only", action="store_true",
                   help="draw each curve from its completed members only (a snapshot of "
                        "ensembles still running; a run with none is left out)")
    a = p.parse_args(argv)
    runs, figures = Path(a.runs), Path(a.figures)
    figures.mkdir(parents=True, exist_ok=True)
    panels = a.panels.split(",")
    names = sorted({run for panel in panels for _, run in PANELS[panel]})
    curves = {}
    for run in names:
        try:
            curves[run] = Curve(runs, run, a.realisations, a.completed_only)
        except LookupError as e:
            print(f"fig2_chart: {e}: left out", file=sys.stderr)
    if not curves:
        print("fig2_chart: no run to draw", file=sys.stderr)
        return 1
    names = [run for run in names if run in curves]
    for panel in panels:
        draw(panel, curves, a.realisations, figures)
    value_rows, wall = [], {}
    for panel in panels:
        for label, run in PANELS[panel]:
            if run not in curves:
                continue
            c = curves[run]
            firsts = [r.summary.get("first_fracture_time") for r in c.runs]
            firsts = [f for f in firsts if f is not None]
            for r, cost in zip(c.runs, c.costs):
                wall[f"{run}/{r.path.name}"] = cost
            held = sum(1 for r in c.runs if r.invariants_held)
            value_rows.append([panel, label, len(c.runs), f"{held}", overlap_rows_cell(c.runs),
                               f"{c.reached:.3g}",
                               f"{min(firsts):.4f}-{max(firsts):.4f}" if firsts else "-",
                               f"{c.ramp_end:.3f}", *value_cells(c), *cost_cells(c.costs)])
    rng = np.random.default_rng(2007)
    statement_rows = statements(curves, rng)
    keys = used_keys(curves[names[0]].runs[0].summary)
    solver = ", ".join(f"{k} = {keys[k]}" for k in sorted(keys)
                       if k in ("solver.tolerance", "solver.max_iterations", "solver.dt",
                                "deposit.overlap_correction",
                                "solver.overlap_correction", "solver.check_every",
                                "solver.skip_open_rows", "experimental.crack_forces",
                                "experimental.overlap_projection"))
    snapshot = " --completed-only" if a.completed_only else ""
    text = (f"# Fig. 2 reproduced: values and the paper's statements\n\n"
            f"`/usr/bin/python3 studies/fig2_chart.py --runs {a.runs} --realisations "
            f"{a.realisations}{snapshot}` (drawn {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}); "
            f"runs by `snakemake -s workflow/Snakefile fig2`. Solver: {solver or 'see summary'}.\n\n"
            "## The paper's statements, tested over realisations\n\n"
            "Effect: median of the first curve's realisations minus the second's, with its 95 % "
            "percentile-bootstrap interval (realisations resampled); p: permutation test "
            f"({PERMUTATIONS} relabellings of the realisations) of the rank sum "
            "(Wilcoxon-Mann-Whitney), for (b) of the max-|t| statistic over the whole curve; "
            "'supported' when p < 0.05 and the interval excludes 0. Last row: the median over "
            "runs of each run's rho between its strain and nu increments, its bootstrap interval "
            f"(runs resampled), and p from {PERMUTATIONS} draws of each run's nu increments at "
            "a random circular lag (one-sided).\n\n"
            + markdown_table(["statement", "measured", "effect of", "realisations",
                              "effect", "95 % interval", "p", "verdict"], statement_rows)
            + "\n\n## Values\n\nMedian (10-90 %) over realisations; strain / nu.\n\n"
            + markdown_table(["panel", "curve", "realisations", "inside the invariants",
                              "series rows beyond the overlap bound, share: median (min-max)",
                              "simulated to (s)", "first fracture (s)", "ramp end (s)",
                              "at ramp end"] + [f"at {t:g} s" for t in TABLE_TIMES]
                             + ["CPU time (s), min-max", "wall time (s), min-max"],
                             value_rows)
            + "\n\n" + cost_note(wall) + "\n")
    (figures / "fig2_table.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
