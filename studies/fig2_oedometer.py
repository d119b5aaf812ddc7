#!/usr/bin/python3
"""Fig. 2 (b), (c), (d) of Silvani, Bonelli & Desoyer (2007): the oedometric crushing runs.

One command runs every curve of the chosen panels through `fracture run` with the scene
pipeline/scenes/oedometer.toml, from ONE deposited sample (prepared once, then reused with
sample.load, so every curve starts from the same grains), and draws docs/figures/fig2_<panel>.png
(and a CSV of the plotted points next to it):
  (b) strain eps against t / t_F for two loading rates (sigma0 = 900 kPa, r = 0.25);
  (c) eps and nu against t / eta, sigma0 = 900 kPa, 2300 kPa/s, r = 0.25 and 0.5;
  (d) the same with sigma_f = 5500 kPa, 180 kPa/s, r = 0.17 and 0.5.
Usage:
  /usr/bin/python3 studies/fig2_oedometer.py [--panels b,c,d] [--duration S] [--jobs 2]
      [--exe build/pipeline/fracture] [--runs runs/fig2] [--set KEY=VALUE ...]
--duration sets every run's loading time (default 4 s; the scene's 20 s takes one to two hours
per curve once the sample has collapsed); the charts say how far each run got. --twins 2 runs
each curve twice, the second with the hold stress changed by 1e-9. Finished or cleanly stopped
runs in --runs are reused.
"""
import argparse
import csv
import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "pipeline" / "scenes" / "oedometer.toml"

# Hold stresses (Pa) per panel: chosen so that breakage goes on through the creep phase
# (docs/oedometer.md, "Hold stress"). Panel (d)'s interfaces are stronger for r = 0.5.
PANELS = {
    "b": [
        {"label": "2300 kPa/s", "set": ["loading.stress_rate=2.3e6"]},
        {"label": "230 kPa/s", "set": ["loading.stress_rate=2.3e5"]},
    ],
    "c": [
        {"label": "r = 0.25", "set": ["material.r=0.25"]},
        {"label": "r = 0.5", "set": ["material.r=0.5"]},
    ],
    "d": [
        {"label": "r = 0.17", "set": ["material.r=0.17"]},
        {"label": "r = 0.5", "set": ["material.r=0.5"]},
    ],
}
PANEL_BASE = {
    "b": ["material.sigma0=0.9e6", "material.r=0.25"],
    "c": ["material.sigma0=0.9e6", "loading.stress_rate=2.3e6"],
    # sigma_f given, sigma0 = r sigma_f: the sigma0 key of the scene is replaced. The hold is
    # scaled with the fracture strength: 0.4 MPa x 5.5 / 3.6 = 0.61 MPa keeps hold / sigma_f at
    # panel (c)'s r = 0.25 value, so that the two panels load the grains alike.
    "d": ["loading.stress_rate=1.8e5", "loading.hold_stress=6.1e5"],
}


def run(exe, out, overrides, replace_sigma0=False):
    if (out / "summary.json").exists():
        # A finished (or cleanly stopped: summary.completed = false) run of an earlier call is
        # reused; delete the folder to redo it.
        print(f"reusing {out}", flush=True)
        return out
    args = [exe, "run", str(SCENE), "--out", str(out), "--force"]  # redo an unfinished run
    scene_text = SCENE.read_text()
    if replace_sigma0:
        # The scene gives sigma0; panel (d) gives sigma_f: write a copy without sigma0.
        copy = out.parent / (out.name + ".toml")
        copy.write_text("\n".join(line for line in scene_text.splitlines()
                                  if not line.strip().startswith("sigma0")).replace(
            '"../../shapes/', f'"{ROOT}/shapes/'))
        args[2] = str(copy)
    for o in overrides:
        args += ["--set", o]
    with open(str(out) + ".log", "w") as log:
        subprocess.run(args, check=True, stdout=log, stderr=subprocess.STDOUT)
    return out


def read_series(run_dir):
    with open(run_dir / "series.csv") as f:
        rows = list(csv.reader(f))
    header = [h.split(" [")[0] for h in rows[0]]
    cols = {h: [float(r[i]) for r in rows[1:]] for i, h in enumerate(header)}
    with open(run_dir / "summary.json") as f:
        summary = json.load(f)
    return cols, summary


def value_at(cols, name, t):
    """The series value of column `name` at the last row with time <= t (None past the end)."""
    times = cols["time"]
    if not times or t > times[-1] + 1e-9:
        return None
    i = max(j for j, tj in enumerate(times) if tj <= t + 1e-9)
    return cols[name][i]


def write_table(jobs, path):
    """One row per curve: the figures docs/oedometer.md compares with the paper's statements."""
    lines = ["| panel | curve | first fracture (s) | ramp end (s) | strain / nu at ramp end | "
             "at 1 s | at 2 s | at 4 s | at 20 s | fragments | steps | wall time (s) | simulated to (s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for panel, _, label, out, _ in jobs:
        cols, s = read_series(out)
        te = s["loading"]["ramp_end_time"]
        cells = []
        for t in (te, 1.0, 2.0, 4.0, 20.0):
            eps, nu = value_at(cols, "strain", t), value_at(cols, "broken_fraction", t)
            cells.append("—" if eps is None else f"{eps:.4f} / {nu:.4f}")
        first = s.get("first_fracture_time")
        lines.append(f"| {panel} | {label} | {first if first is not None else '—'} | {te:.3f} | "
                     + " | ".join(cells)
                     + f" | {s['final']['fragments']} | {s['steps']} | {s['wall_time_s']:.0f} | "
                     + f"{s['final']['time']:.2f}{'' if s.get('completed', True) else ' (stopped)'} |")
    Path(path).write_text("\n".join(lines) + "\n")
    print(path, flush=True)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--panels", default="b,c,d")
    p.add_argument("--duration", type=float, default=4.0,
                   help="loading duration, s (default 4; the paper's length is 20: hours per curve)")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--twins", type=int, default=1, help="realisations per curve (1 = no twin)")
    p.add_argument("--twin-panels", default="b,c,d", help="panels whose curves get twins")
    p.add_argument("--exe", default=str(ROOT / "build" / "pipeline" / "fracture"))
    p.add_argument("--runs", default=str(ROOT / "runs" / "fig2"))
    p.add_argument("--figures", default=str(ROOT / "docs" / "figures"))
    p.add_argument("--set", action="append", default=[], help="extra override for every run")
    a = p.parse_args()
    runs = Path(a.runs).resolve()
    runs.mkdir(parents=True, exist_ok=True)
    figures = Path(a.figures)
    figures.mkdir(parents=True, exist_ok=True)
    common = list(a.set) + ["output.pictures=false", "output.frame_interval=0"]
    if a.duration:
        common.append(f"loading.duration={a.duration}")

    # One deposit for every curve.
    sample = runs / "sample" / "sample.json"
    if not sample.exists():
        print("depositing the sample ...", flush=True)
        run(a.exe, runs / "sample", common + ["loading.duration=0.001"])
    common.append(f'sample.load="{sample}"')

    # Each curve is run twice: as given, and with the hold stress changed by 1e-9 (a
    # rounding-level perturbation). The sample's response holds sudden collapses whose onset
    # two such twins do not share (docs/oedometer.md, "Realisations"), so the chart draws both.
    jobs = []
    for panel in a.panels.split(","):
        for k, curve in enumerate(PANELS[panel]):
            overrides = PANEL_BASE[panel] + curve["set"] + common
            if panel == "d":
                overrides.append("material.sigma_f=5.5e6")
            hold = next((float(o.split("=")[1]) for o in overrides if o.startswith("loading.hold_stress=")), 4e5)
            for twin in range(a.twins if panel in a.twin_panels.split(",") else 1):
                ov = list(overrides)
                label = curve["label"]
                if twin > 0:
                    ov.append(f"loading.hold_stress={hold * (1 + twin * 1e-9)!r}")
                    label += f" (twin {twin})"
                jobs.append((panel, k, label, runs / f"{panel}{k}{'' if twin == 0 else 't' + str(twin)}", ov))
    # A curve that another panel also draws (same overrides) is run once: (b)'s 2300 kPa/s is
    # (c)'s r = 0.25.
    first_of = {}
    unique = []
    for i, (panel, k, label, out, ov) in enumerate(jobs):
        key = (panel == "d", tuple(sorted(set(ov))))
        if key in first_of:
            jobs[i] = (panel, k, label, jobs[first_of[key]][3], ov)
        else:
            first_of[key] = i
            unique.append((panel, out, ov))
    with ThreadPoolExecutor(max_workers=a.jobs) as pool:
        futures = [pool.submit(run, a.exe, out, ov, panel == "d") for panel, out, ov in unique]
        for f in futures:
            f.result()
    write_table(jobs, figures / f"fig2_table_{''.join(a.panels.split(','))}.md")

    for panel in a.panels.split(","):
        curves = [(label, *read_series(out)) for pp, _, label, out, _ in jobs if pp == panel]
        colours = {}
        fig, ax = plt.subplots(figsize=(6, 4.2), dpi=150)
        table = []
        for label, cols, summary in curves:
            t = cols["time"]
            base = label.split(" (twin")[0]
            twin = base != label
            colour = colours.setdefault(base, f"C{len(colours)}")
            if panel == "b":
                x = [ti / summary["t_F"] for ti in t]
                ax.plot(x, cols["strain"], ":" if twin else "-", color=colour, label=label)
            else:
                eta = summary["material"]["eta"]
                x = [ti / eta for ti in t]
                ax.plot(x, cols["strain"], ":" if twin else "-", color=colour, label=f"strain, {label}")
                ax.plot(x, cols["broken_fraction"], "-." if twin else "--", color=colour,
                        label=f"nu, {label}")
            table.append((label, x, cols["strain"], cols["broken_fraction"]))
        s0 = curves[0][2]
        hold = s0["loading"]["hold_stress"]
        dur = max(c[1]["time"][-1] for c in curves)  # simulated end (runs may have been stopped)
        ax.set_xlabel("t / t_F" if panel == "b" else "t / eta")
        ax.set_ylabel("axial strain" if panel == "b" else "axial strain, nu")
        ax.set_title(f"Fig. 2({panel}): {s0['grains']} grains, {s0['particles']} particles, "
                     f"hold {hold / 1e3:.0f} kPa, up to {dur:.2f} s", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(figures / f"fig2_{panel}.png")
        plt.close(fig)
        with open(figures / f"fig2_{panel}.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["curve", "t_over_tF" if panel == "b" else "t_over_eta", "strain", "broken_fraction"])
            for label, x, eps, nu in table:
                for i, row in enumerate(zip(x, eps, nu)):
                    if i % 10 == 0 or i == len(x) - 1:  # every 10th series row, and the last
                        w.writerow([label, *row])
        print(f"docs/figures/fig2_{panel}.png", flush=True)


if __name__ == "__main__":
    sys.exit(main())
