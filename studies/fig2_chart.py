#!/usr/bin/python3
"""Fig. 2 (b), (c), (d) from finished oedometer runs: median over realisations with a min-max
band, and a table of the values at the end of the ramp and at 1, 2, 4, 5, 10 and 20 s, with
the wall time of the runs.

    /usr/bin/python3 studies/fig2_chart.py --runs runs/fig2 --realisations 3 [--panels b,c,d]
        [--figures docs/figures]

Reads RUNS/<run>_r<k>/series.csv and summary.json for the runs of studies/fig2_curves.py; the
workflow (workflow/Snakefile) makes them. Writes FIGURES/fig2_<panel>.png, fig2_<panel>.csv (the
plotted medians and bands) and fig2_table.md. A run that stopped early is drawn as far as it
got; the band is then taken over the realisations that reached each time, and the table says how
far each curve was simulated.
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

sys.path.insert(0, str(Path(__file__).resolve().parent))
from fig2_curves import PANELS  # noqa: E402

TABLE_TIMES = (1.0, 2.0, 4.0, 5.0, 10.0, 20.0)  # s, plus the end of the ramp


def read_run(run_dir):
    with open(run_dir / "series.csv") as f:
        rows = list(csv.reader(f))
    header = [h.split(" [")[0] for h in rows[0]]
    cols = {h: np.array([float(r[i]) for r in rows[1:]]) for i, h in enumerate(header)}
    summary = json.loads((run_dir / "summary.json").read_text())
    return cols, summary


def on_grid(realisations, name, grid):
    """(len(realisations), len(grid)) array of `name` at the grid times, NaN past a run's end."""
    out = np.full((len(realisations), len(grid)), np.nan)
    for i, (cols, _) in enumerate(realisations):
        t = cols["time"]
        inside = grid <= t[-1] + 1e-9
        out[i, inside] = np.interp(grid[inside], t, cols[name])
    return out


def band(values):
    """Median, min and max over realisations, per column, ignoring NaN (runs that ended)."""
    with np.errstate(all="ignore"):
        return np.nanmedian(values, axis=0), np.nanmin(values, axis=0), np.nanmax(values, axis=0)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--runs", default="runs/fig2")
    p.add_argument("--realisations", type=int, default=3)
    p.add_argument("--panels", default="b,c,d")
    p.add_argument("--figures", default=str(Path(__file__).resolve().parent.parent / "docs" / "figures"))
    a = p.parse_args()
    runs, figures = Path(a.runs), Path(a.figures)
    figures.mkdir(parents=True, exist_ok=True)
    table = ["| panel | curve | realisations | simulated to (s) | first fracture (s) | ramp end (s) | "
             "strain / nu at ramp end | " + " | ".join(f"at {t:g} s" for t in TABLE_TIMES) +
             " | wall time (s), min–max |",
             "|---|---|---|---|---|---|---|" + "---|" * (len(TABLE_TIMES) + 1)]
    wall = {}  # run directory -> wall time (s); a run shared by two panels counts once
    crack_rules = set()  # solver.crack_forces of the runs (the Coulomb rule since 2026-12-18)
    for panel in a.panels.split(","):
        fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=150)
        rows_out = []
        for colour, (label, run) in enumerate(PANELS[panel]):
            realisations = [read_run(runs / f"{run}_r{k}") for k in range(1, a.realisations + 1)]
            s0 = realisations[0][1]
            end = max(cols["time"][-1] for cols, _ in realisations)
            grid = np.linspace(0.0, end, 801)
            x = grid / (s0["t_F"] if panel == "b" else s0["material"]["eta"])
            eps = band(on_grid(realisations, "strain", grid))
            nu = band(on_grid(realisations, "broken_fraction", grid))
            c = f"C{colour}"
            ax.plot(x, eps[0], "-", color=c, label=f"strain, {label}")
            ax.fill_between(x, eps[1], eps[2], color=c, alpha=0.2, lw=0)
            if panel != "b":
                ax.plot(x, nu[0], "--", color=c, label=f"nu, {label}")
                ax.fill_between(x, nu[1], nu[2], color=c, alpha=0.12, lw=0, hatch="//")
            for i in range(len(grid)):
                rows_out.append([label, x[i], eps[0][i], eps[1][i], eps[2][i], nu[0][i], nu[1][i], nu[2][i]])
            # table row: medians (min-max) at the ramp end and the fixed times
            ramp_end = s0["loading"]["ramp_end_time"]
            cells = []
            for t in (ramp_end,) + TABLE_TIMES:
                e = band(on_grid(realisations, "strain", np.array([t])))
                n = band(on_grid(realisations, "broken_fraction", np.array([t])))
                cells.append("—" if np.isnan(e[0][0]) else
                             f"{e[0][0]:.4f} ({e[1][0]:.4f}–{e[2][0]:.4f}) / {n[0][0]:.3f} ({n[1][0]:.3f}–{n[2][0]:.3f})")
            firsts = [s.get("first_fracture_time") for _, s in realisations]
            firsts = [f for f in firsts if f is not None]
            reached = min(cols["time"][-1] for cols, _ in realisations)
            walls = [s["wall_time_s"] for _, s in realisations]
            crack_rules.update(s["keys"].get("solver.crack_forces", "opening (before the key)")
                               for _, s in realisations)
            for k, w in enumerate(walls, start=1):
                wall[f"{run}_r{k}"] = w
            table.append(f"| {panel} | {label} | {len(realisations)} | {reached:.2f} | "
                         f"{(min(firsts) if firsts else float('nan')):.4f}–{(max(firsts) if firsts else float('nan')):.4f} | "
                         f"{ramp_end:.3f} | " + " | ".join(cells) + f" | {min(walls):.0f}–{max(walls):.0f} |")
        s = realisations[0][1]
        ax.set_xlabel("t / t_F" if panel == "b" else "t / eta")
        ax.set_ylabel("axial strain" if panel == "b" else "axial strain, nu")
        ax.set_title(f"Fig. 2({panel}): {s['grains']} grains, {s['particles']} particles, "
                     f"median and min-max of {a.realisations} realisations", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(figures / f"fig2_{panel}.png")
        plt.close(fig)
        with open(figures / f"fig2_{panel}.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["curve", "t_over_tF" if panel == "b" else "t_over_eta", "strain_median",
                        "strain_min", "strain_max", "nu_median", "nu_min", "nu_max"])
            w.writerows(rows_out[::8] + rows_out[-1:])
    total = sum(wall.values())
    (figures / "fig2_table.md").write_text(
        "Medians over realisations with (min–max); strain / nu. Closed cracks: "
        + ", ".join(sorted(crack_rules)) + " (summary key solver.crack_forces); drawn "
        + time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()) + ".\n\n" + "\n".join(table) + "\n\n"
        f"Wall time of the {len(wall)} runs: {total:.0f} s in all (each run's `wall_time_s`; "
        "two run at a time on 2 cores).\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
