"""Two settings of one contact-law option, chosen by ensembles: the machinery of the studies
that compare a default against an alternative on the same samples (studies/gap_closure.py,
studies/redetections.py).

For each scene (the 12-grain one at 0.5 s, 24 samples; the paper's 75 grains at 2 s, 8 samples;
seeds 1..N, the scenes' own settings otherwise) both arms run as `fracture ensemble`s
(resumable: a second call skips completed members). Per arm: the members' deepest overlap
against the invariant's bound, how many hold each invariant, the physics by `fracture.compare`
(every member kept), the deepest overlaps and the energy the scheme makes by permutation tests
per member (the same seeds: Wilcoxon signed-rank too), how long the overlaps stay (the share of
a member's series rows whose deepest overlap is beyond the bound, and its median overlap over the
rows: an overlap the velocity law keeps is there at every row after it is made, one made within
a step and removed is not), and the cost (CPU s of the loading per simulated s over the whole
ensemble).
"""
import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "python"))

from common import FIGURES, ROOT, pyplot, read_summary  # noqa: E402
from ensemble_common import cpu_per_simulated_second, run_ensemble  # noqa: E402

SCENES = {
    "small": {"scene": "pipeline/scenes/oedometer_small.toml", "duration": 0.5, "n": 24,
              "label": "12 grains, 0.5 s"},
    "paper": {"scene": "pipeline/scenes/oedometer.toml", "duration": 2.0, "n": 8,
              "label": "75 grains (the paper's), 2 s"},
}
COMMON = ["output.pictures=false", "output.frame_interval=0"]
INVARIANTS = ["overlap", "outside_box", "energy_gain", "mass"]
COLORS = ("tab:red", "tab:blue")


@dataclass
class Arm:
    name: str       # as the table and the chart say it
    overrides: list  # --set KEY=VALUE beyond COMMON and the scene's duration
    folder: str     # the ensemble's folder under the runs directory, "{scene}" filled in


@dataclass
class Study:
    name: str        # figure files docs/figures/<name>.{png,md}
    runs: str        # the default runs directory, under the repository's runs/
    arms: tuple      # (default, alternative): two Arm
    column: str      # the table's column naming the arm
    title: str       # the chart's title
    preamble: str    # the table's first paragraph


def ensemble_dir(runs, scene, arm):
    return Path(runs) / arm.folder.format(scene=scene)


def members(out):
    """The ensemble's record and, per completed member in seed order, its summary."""
    from fracture.run import read_json
    record = read_json(out / "ensemble.json")
    record["_dir"] = str(out)
    found = []
    for m in sorted(record["members"], key=lambda m: m["seed"]):
        if m.get("state") == "completed":
            found.append(read_summary(out / m["dir"]))
    return record, found


def overlap_rows(out):
    """Per completed member in seed order: (share of its series rows whose `max_overlap` is
    beyond the member's overlap bound, median of `max_overlap` over the rows in mm)."""
    from fracture.run import read_json, read_run
    record = read_json(out / "ensemble.json")
    rows = []
    for m in sorted(record["members"], key=lambda m: m["seed"]):
        if m.get("state") != "completed":
            continue
        r = read_run(out / m["dir"])
        rows.append((r.overlap_rows_beyond, float(np.median(r.series["max_overlap"])) * 1e3))
    return np.array(rows).reshape(-1, 2)


def run(study, args, scene):
    spec = SCENES[scene]
    for arm in study.arms:
        overrides = COMMON + [f"loading.duration={spec['duration']!r}"] + list(arm.overrides)
        run_ensemble(spec["scene"], ensemble_dir(args.runs, scene, arm), spec["n"], overrides,
                     jobs=args.jobs)


def measure(study, args, scene):
    from fracture import compare, read_ensemble
    from scipy import stats
    out = {}
    for arm in study.arms:
        record, summaries = members(ensemble_dir(args.runs, scene, arm))
        checks = [s["invariants"]["checks"] for s in summaries]
        rows = overlap_rows(ensemble_dir(args.runs, scene, arm))
        out[arm.name] = {
            "rows_beyond": rows[:, 0],
            "row_overlap_mm": rows[:, 1],
            "n": len(summaries),
            "overlap_mm": np.array([s["max_overlap_m"] * 1e3 for s in summaries]),
            "bound_mm": float(np.median([c["overlap"]["bound"] for c in checks])) * 1e3,
            "energy_J": np.array([c["energy_gain"]["value"] for c in checks]),
            "held": {k: sum(1 for c in checks if c[k]["held"]) for k in INVARIANTS},
            "all": sum(1 for s in summaries if s["invariants"]["held"]),
            "cost": cpu_per_simulated_second(record),
            "nu": np.array([s["final"]["broken_fraction"] for s in summaries]),
        }
    a, b = (out[arm.name] for arm in study.arms)
    dirs = [ensemble_dir(args.runs, scene, arm) for arm in study.arms]
    physics = compare(read_ensemble(dirs[0], keep_broken_invariants=True),
                      read_ensemble(dirs[1], keep_broken_invariants=True), seed=1)
    paired = len(a["overlap_mm"]) == len(b["overlap_mm"])
    tests = {
        "overlap_p": stats.mannwhitneyu(a["overlap_mm"], b["overlap_mm"]).pvalue,
        "overlap_paired_p": (stats.wilcoxon(a["overlap_mm"], b["overlap_mm"]).pvalue
                             if paired else float("nan")),
        "energy_p": stats.mannwhitneyu(a["energy_J"], b["energy_J"]).pvalue,
        "inside_p": stats.fisher_exact([[a["all"], a["n"] - a["all"]],
                                        [b["all"], b["n"] - b["all"]]]).pvalue,
        "physics": physics,
    }
    return out, tests


def draw(study, results, path):
    plt = pyplot()
    fig, axes = plt.subplots(1, 4, figsize=(18, 4.4))
    names = [arm.name for arm in study.arms]
    colors = dict(zip(names, COLORS))
    rng = np.random.default_rng(0)
    for i, (scene, (out, _)) in enumerate(results.items()):
        for j, name in enumerate(names):
            x = 2 * i + j + 0.1 * rng.standard_normal(out[name]["n"])
            axes[0].scatter(x, np.maximum(out[name]["overlap_mm"], 1e-5), s=14,
                            color=colors[name], label=name if i == 0 else None)
        axes[0].hlines(out[names[0]]["bound_mm"], 2 * i - 0.4, 2 * i + 1.4, color="k",
                       linestyles="--", label="bound: 2 % of the particle size" if i == 0 else None)
    axes[0].set_yscale("log")
    axes[0].set_xticks([0.5 + 2 * i for i in range(len(results))],
                       [SCENES[s]["label"] for s in results])
    axes[0].set_ylabel("deepest overlap of a member (mm)")
    axes[0].legend(fontsize=8)
    for i, (scene, (out, _)) in enumerate(results.items()):
        for j, name in enumerate(names):
            x = 2 * i + j + 0.1 * rng.standard_normal(out[name]["n"])
            axes[3].scatter(x, out[name]["rows_beyond"], s=14, color=colors[name],
                            label=name if i == 0 else None)
    axes[3].set_xticks([0.5 + 2 * i for i in range(len(results))],
                       [SCENES[s]["label"] for s in results])
    axes[3].set_ylabel("share of a member's series rows\nbeyond the overlap bound")
    axes[3].set_ylim(-0.03, 1.03)
    axes[3].set_title("how long overlaps stay", fontsize=9)
    axes[3].legend(fontsize=8)
    width = 0.38
    labels = []
    for i, (scene, (out, _)) in enumerate(results.items()):
        for j, name in enumerate(names):
            vals = [out[name]["held"][k] / out[name]["n"] for k in INVARIANTS]
            vals.append(out[name]["all"] / out[name]["n"])
            pos = np.arange(len(vals)) + (len(INVARIANTS) + 2) * i + (j - 0.5) * width
            axes[1].bar(pos, vals, width, color=colors[name])
        labels += ["overlap", "box", "energy", "mass", "all"] + [""]
        axes[1].text((len(INVARIANTS) + 2) * i + 2, 1.02, SCENES[scene]["label"], ha="center",
                     fontsize=8)
    axes[1].set_xticks(range(len(labels)), labels, fontsize=7, rotation=45)
    axes[1].set_ylabel("members inside the invariant")
    axes[1].set_ylim(0, 1.05)
    for i, (scene, (out, _)) in enumerate(results.items()):
        for name in names:
            axes[2].scatter(out[name]["cost"], np.median(out[name]["overlap_mm"]),
                            color=colors[name], marker="os"[i], label=f"{name}, {scene}")
    axes[2].set_xscale("log")
    axes[2].set_yscale("log")
    axes[2].set_xlabel("CPU s of the loading per simulated s (whole ensemble)")
    axes[2].set_ylabel("median deepest overlap (mm)")
    axes[2].legend(fontsize=7)
    fig.suptitle(study.title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def table(study, results):
    from fracture.tables import markdown_table
    names = [arm.name for arm in study.arms]
    rows = []
    for scene, (out, tests) in results.items():
        for name in names:
            o = out[name]
            rows.append([SCENES[scene]["label"], name, o["n"],
                         f"{np.median(o['overlap_mm']):.4f} ({o['overlap_mm'].min():.4f}-"
                         f"{o['overlap_mm'].max():.3f})",
                         f"{o['held']['overlap']}", f"{o['held']['outside_box']}",
                         f"{o['held']['energy_gain']}", f"{o['held']['mass']}", f"{o['all']}",
                         f"{np.median(o['rows_beyond']):.3f} "
                         f"({o['rows_beyond'].min():.3f}-{o['rows_beyond'].max():.3f})",
                         f"{np.median(o['row_overlap_mm']):.4f} (max "
                         f"{o['row_overlap_mm'].max():.3f})",
                         f"{np.median(o['energy_J']):.2e} (max {o['energy_J'].max():.2g})",
                         f"{np.median(o['nu']):.3f}", f"{o['cost']:.1f}"])
    head = ["scene", study.column, "members", "deepest overlap, mm: median (min-max)",
            "inside: overlap", "box", "energy", "mass", "all",
            "share of the series rows beyond the overlap bound: median (min-max)",
            "overlap over the rows, mm: median of the members' medians (max)",
            "energy made, J: median",
            "nu at the end, median", "CPU s per simulated s"]
    lines = [markdown_table(head, rows), ""]
    for scene, (out, tests) in results.items():
        ph = tests["physics"]
        smallest = min(o["p_adjusted"] for o in ph["observables"].values())
        lines.append(
            f"- {SCENES[scene]['label']}: physics (`fracture.compare`, every member kept) "
            f"**{ph['verdict']}** (smallest Holm-adjusted p {smallest:.3g}); deepest overlaps "
            f"p {tests['overlap_p']:.2g} (Mann-Whitney), {tests['overlap_paired_p']:.2g} "
            f"(Wilcoxon, paired by seed); members inside every invariant p "
            f"{tests['inside_p']:.2g} (Fisher); energy made p {tests['energy_p']:.2g}; cost "
            f"ratio {names[1]} / {names[0]} "
            f"{out[names[1]]['cost'] / out[names[0]]['cost']:.2f}.")
    return "\n".join(lines)


def main(study, describe):
    p = argparse.ArgumentParser(description=describe,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenes", default="small,paper")
    p.add_argument("--runs", default=str(ROOT / "runs" / study.runs))
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--figures", default=str(FIGURES))
    args = p.parse_args()
    scenes = [s for s in args.scenes.split(",") if s]
    for s in scenes:
        if s not in SCENES:
            sys.exit(f"{study.name}: unknown scene '{s}' (expected one of {', '.join(SCENES)})")
    results = {}
    for s in scenes:
        run(study, args, s)
        results[s] = measure(study, args, s)
    figures = Path(args.figures)
    draw(study, results, figures / f"{study.name}.png")
    text = study.preamble + "\n\n" + table(study, results) + "\n"
    (figures / f"{study.name}.md").write_text(text)
    print(text)
    return results
