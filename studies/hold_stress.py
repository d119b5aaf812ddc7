#!/usr/bin/python3
"""The hold stress, which the paper does not give: the creep over the hold against it.

    /usr/bin/python3 studies/hold_stress.py --ensembles KPA=DIR [KPA=DIR ...]
        [--figures docs/figures]

For each hold stress (kPa) an ensemble of the paper sample at Fig. 2 (c)'s r = 0.25 setting
(sigma0 = 900 kPa, 2300 kPa/s) to 20 s (the workflow's target hold_stress makes them:
runs/ensembles/hold/<kPa>; the 400 kPa ensemble is Fig. 2's fast_r025). Per member:
d nu / d log10 t and d strain / d log10 t over the hold (least squares from 0.1 s after the
ramp's end to the end, collapses included, as Fig. 2's creep kinetics), and whether it is
still breaking at 2, 5, 10 and 20 s (a fracture in the 10 % of time before that instant:
fractures.csv). Chart: the medians with their 95 % bootstrap intervals against the hold stress,
and the fraction of members still breaking; table docs/figures/hold_stress.md.
"""
import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "python"))
from fracture import read_ensemble  # noqa: E402
from fracture.tables import markdown_table  # noqa: E402

CHECK_TIMES = (2.0, 5.0, 10.0, 20.0)  # s


def slopes(run):
    """(d nu / d log10 t, d strain / d log10 t) of a member: least squares over every hold row
    from 0.1 s after the ramp's end, collapses included (in this rigid model the hold's strain
    comes in collapses of the skeleton: docs/oedometer.md), as fig2_chart.Curve.hold_slope."""
    t, eps, nu = (run.series[c] for c in ("time", "strain", "broken_fraction"))
    ramp_end = run.summary["loading"]["ramp_end_time"]
    inside = t >= ramp_end + 0.1
    if inside.sum() < 3:
        return np.nan, np.nan
    x = np.log10(t[inside])
    return np.polyfit(x, nu[inside], 1)[0], np.polyfit(x, eps[inside], 1)[0]


def breaking_at(run, t):
    """Whether the run broke an interface in [0.9 t, t] (None when it did not reach t)."""
    if run.series["time"][-1] < t - 1e-9:
        return None
    times = run.fractures["time"] if run.fractures is not None else np.array([])
    return bool(np.any((times >= 0.9 * t) & (times <= t)))


CI_MEMBERS = 4  # fewer members give no interval: a bootstrap of 1-3 values is no measure


def median_ci(values, rng, resamples=4000):
    """Median and its 95 % percentile-bootstrap interval; the interval NaN with fewer than
    CI_MEMBERS finite values."""
    v = np.asarray([x for x in values if np.isfinite(x)])
    if len(v) == 0:
        return np.nan, np.nan, np.nan
    if len(v) < CI_MEMBERS:
        return float(np.median(v)), np.nan, np.nan
    med = np.median(v[rng.integers(0, len(v), (resamples, len(v)))], axis=1)
    return float(np.median(v)), float(np.quantile(med, 0.025)), float(np.quantile(med, 0.975))


def ci_cell(m):
    if np.isnan(m[1]):
        return f"{m[0]:.3g} (no interval: fewer than {CI_MEMBERS} members)"
    return f"{m[0]:.3g} [{m[1]:.3g}, {m[2]:.3g}]"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--ensembles", nargs="+", required=True, metavar="KPA=DIR")
    p.add_argument("--figures",
                   default=str(Path(__file__).resolve().parent.parent / "docs" / "figures"))
    a = p.parse_args(argv)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rng = np.random.default_rng(400)
    rows, points = [], []
    pairs = sorted((int(k), d) for k, d in (x.split("=", 1) for x in a.ensembles))
    for kpa, directory in pairs:
        e = read_ensemble(directory, keep_broken_invariants=True)
        s = np.array([slopes(r) for r in e.members])
        nu_slope, eps_slope = median_ci(s[:, 0], rng), median_ci(s[:, 1], rng)
        breaking = {t: [b for b in (breaking_at(r, t) for r in e.members) if b is not None]
                    for t in CHECK_TIMES}
        held = sum(1 for r in e.members if r.invariants_held)
        points.append((kpa, nu_slope, eps_slope, breaking))
        rows.append([kpa, len(e.members), held, ci_cell(nu_slope), ci_cell(eps_slope)]
                    + [f"{sum(b)}/{len(b)}" if b else "-" for b in breaking.values()])
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    x = [pt[0] for pt in points]
    for ax, k, label in ((axes[0], 1, "d nu / d log10 t"), (axes[0], 2, "d strain / d log10 t")):
        med = [pt[k][0] for pt in points]
        line, = ax.plot(x, med, marker="o", label=label + " (median, 95 % CI)")
        # Bars only where there is an interval (CI_MEMBERS members or more).
        have = [i for i, pt in enumerate(points) if not np.isnan(pt[k][1])]
        if have:
            err = [[points[i][k][0] - points[i][k][1] for i in have],
                   [points[i][k][2] - points[i][k][0] for i in have]]
            ax.errorbar([x[i] for i in have], [med[i] for i in have], yerr=err, fmt="none",
                        capsize=3, ecolor=line.get_color())
    axes[0].set_xlabel("hold stress (kPa)")
    axes[0].set_ylabel("creep slope over the hold (1 per decade of t)")
    axes[0].legend(fontsize=8)
    for t in CHECK_TIMES:
        frac = [sum(pt[3][t]) / len(pt[3][t]) if pt[3][t] else np.nan for pt in points]
        axes[1].plot(x, frac, marker="o", label=f"at {t:g} s")
    axes[1].set_xlabel("hold stress (kPa)")
    axes[1].set_ylabel("fraction of members still breaking\n(a fracture in the last 10 % of t)")
    axes[1].set_ylim(-0.05, 1.05)
    axes[1].legend(fontsize=8)
    fig.suptitle("Paper sample, Fig. 2 (c)'s r = 0.25 setting, 20 s: the creep against the hold "
                 "stress (members: own mesh and placement seeds)", fontsize=9)
    fig.tight_layout()
    figures = Path(a.figures)
    figures.mkdir(parents=True, exist_ok=True)
    fig.savefig(figures / "hold_stress.png", dpi=120)
    text = ("# Creep over the hold against the hold stress (paper sample, 20 s)\n\n"
            "`snakemake -s workflow/Snakefile hold_stress` (studies/hold_stress.py). Slopes: least squares against log10 t from 0.1 s "
            "after the ramp's end to the end, collapses included; median over members with "
            "its 95 % bootstrap interval. Still breaking at t: a fracture in [0.9 t, t].\n\n"
            + markdown_table(["hold (kPa)", "members", "inside the invariants",
                              "d nu / d log10 t", "d strain / d log10 t"]
                             + [f"breaking at {t:g} s" for t in CHECK_TIMES], rows) + "\n")
    (figures / "hold_stress.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
