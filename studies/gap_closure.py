"""Where an open contact gap may close (`experimental.gap_closure`, docs/solver.md): by the end
of the step (`end_of_step`, bias gap / (h theta)) or by the next step's prediction
(`next_prediction`, bias gap / h), chosen by ensembles.

For each scene (the 12-grain one at 0.5 s, 24 samples; the paper's 75 grains at 2 s, 8 samples;
seeds 1..N, the scenes' own settings otherwise) both rules run as `fracture ensemble`s
(resumable: a second call skips completed members). Per rule: the members' deepest overlap
against the invariant's bound, how many hold each invariant, the physics by `fracture.compare`
(every member kept), the deepest overlaps and the energy the scheme makes by permutation tests
per member (the same seeds: Wilcoxon signed-rank too), and the cost (CPU s of the loading per
simulated s over the whole ensemble). Writes docs/figures/gap_closure.{png,md}.

    /usr/bin/python3 studies/gap_closure.py [--scenes small,paper] [--runs runs/gapstudy]
"""
import argparse
import sys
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
RULES = ["end_of_step", "next_prediction"]
COMMON = ["output.pictures=false", "output.frame_interval=0"]
INVARIANTS = ["overlap", "outside_box", "energy_gain", "mass"]


def ensemble_dir(runs, scene, rule):
    return Path(runs) / f"{scene}_{rule}"


def members(out):
    """Per completed member, in seed order: its summary."""
    from fracture.run import read_json
    record = read_json(out / "ensemble.json")
    record["_dir"] = str(out)
    found = []
    for m in sorted(record["members"], key=lambda m: m["seed"]):
        if m.get("state") == "completed":
            found.append(read_summary(out / m["dir"]))
    return record, found


def run(args, scene):
    spec = SCENES[scene]
    for rule in RULES:
        overrides = COMMON + [f"loading.duration={spec['duration']!r}",
                              f'experimental.gap_closure="{rule}"']
        run_ensemble(spec["scene"], ensemble_dir(args.runs, scene, rule), spec["n"], overrides,
                     jobs=args.jobs)


def measure(args, scene):
    from fracture import compare, read_ensemble
    from scipy import stats
    out = {}
    for rule in RULES:
        record, summaries = members(ensemble_dir(args.runs, scene, rule))
        checks = [s["invariants"]["checks"] for s in summaries]
        out[rule] = {
            "n": len(summaries),
            "overlap_mm": np.array([s["max_overlap_m"] * 1e3 for s in summaries]),
            "bound_mm": float(np.median([c["overlap"]["bound"] for c in checks])) * 1e3,
            "energy_J": np.array([c["energy_gain"]["value"] for c in checks]),
            "held": {k: sum(1 for c in checks if c[k]["held"]) for k in INVARIANTS},
            "all": sum(1 for s in summaries if s["invariants"]["held"]),
            "cost": cpu_per_simulated_second(record),
            "nu": np.array([s["final"]["broken_fraction"] for s in summaries]),
        }
    a, b = (out[r] for r in RULES)
    physics = compare(read_ensemble(ensemble_dir(args.runs, scene, RULES[0]),
                                    keep_broken_invariants=True),
                      read_ensemble(ensemble_dir(args.runs, scene, RULES[1]),
                                    keep_broken_invariants=True), seed=1)
    tests = {
        "overlap_p": stats.mannwhitneyu(a["overlap_mm"], b["overlap_mm"]).pvalue,
        "overlap_paired_p": stats.wilcoxon(a["overlap_mm"], b["overlap_mm"]).pvalue,
        "energy_p": stats.mannwhitneyu(a["energy_J"], b["energy_J"]).pvalue,
        "inside_p": stats.fisher_exact([[a["all"], a["n"] - a["all"]],
                                        [b["all"], b["n"] - b["all"]]]).pvalue,
        "physics": physics,
    }
    return out, tests


def draw(results, path):
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.4))
    colors = {"end_of_step": "tab:red", "next_prediction": "tab:blue"}
    rng = np.random.default_rng(0)
    for i, (scene, (out, _)) in enumerate(results.items()):
        for j, rule in enumerate(RULES):
            x = 2 * i + j + 0.1 * rng.standard_normal(out[rule]["n"])
            axes[0].scatter(x, np.maximum(out[rule]["overlap_mm"], 1e-5), s=14,
                            color=colors[rule], label=rule if i == 0 else None)
        axes[0].hlines(out[RULES[0]]["bound_mm"], 2 * i - 0.4, 2 * i + 1.4, color="k",
                       linestyles="--", label="bound: 2 % of the particle size" if i == 0 else None)
    axes[0].set_yscale("log")
    axes[0].set_xticks([0.5 + 2 * i for i in range(len(results))],
                       [SCENES[s]["label"] for s in results])
    axes[0].set_ylabel("deepest overlap of a member (mm)")
    axes[0].legend(fontsize=8)
    width = 0.38
    labels = []
    for i, (scene, (out, _)) in enumerate(results.items()):
        for j, rule in enumerate(RULES):
            vals = [out[rule]["held"][k] / out[rule]["n"] for k in INVARIANTS]
            vals.append(out[rule]["all"] / out[rule]["n"])
            pos = np.arange(len(vals)) + (len(INVARIANTS) + 2) * i + (j - 0.5) * width
            axes[1].bar(pos, vals, width, color=colors[rule])
        labels += ["overlap", "box", "energy", "mass", "all"] + [""]
        axes[1].text((len(INVARIANTS) + 2) * i + 2, 1.02, SCENES[scene]["label"], ha="center",
                     fontsize=8)
    axes[1].set_xticks(range(len(labels)), labels, fontsize=7, rotation=45)
    axes[1].set_ylabel("members inside the invariant")
    axes[1].set_ylim(0, 1.05)
    for i, (scene, (out, _)) in enumerate(results.items()):
        for rule in RULES:
            axes[2].scatter(out[rule]["cost"], np.median(out[rule]["overlap_mm"]),
                            color=colors[rule], marker="os"[i],
                            label=f"{rule}, {scene}")
    axes[2].set_xscale("log")
    axes[2].set_yscale("log")
    axes[2].set_xlabel("CPU s of the loading per simulated s (whole ensemble)")
    axes[2].set_ylabel("median deepest overlap (mm)")
    axes[2].legend(fontsize=7)
    fig.suptitle("Where an open contact gap may close: end of the step (bias g/(h theta)) or "
                 "the next prediction (bias g/h)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def table(results):
    from fracture.tables import markdown_table
    rows = []
    for scene, (out, tests) in results.items():
        for rule in RULES:
            o = out[rule]
            rows.append([SCENES[scene]["label"], rule, o["n"],
                         f"{np.median(o['overlap_mm']):.4f} ({o['overlap_mm'].min():.4f}-"
                         f"{o['overlap_mm'].max():.3f})",
                         f"{o['held']['overlap']}", f"{o['held']['outside_box']}",
                         f"{o['held']['energy_gain']}", f"{o['held']['mass']}", f"{o['all']}",
                         f"{np.median(o['energy_J']):.2e} (max {o['energy_J'].max():.2g})",
                         f"{np.median(o['nu']):.3f}", f"{o['cost']:.1f}"])
    head = ["scene", "gap closes at", "members", "deepest overlap, mm: median (min-max)",
            "inside: overlap", "box", "energy", "mass", "all", "energy made, J: median",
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
            f"ratio next_prediction / end_of_step "
            f"{out['next_prediction']['cost'] / out['end_of_step']['cost']:.2f}.")
    return "\n".join(lines)


def main():
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenes", default="small,paper")
    p.add_argument("--runs", default=str(ROOT / "runs" / "gapstudy"))
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--figures", default=str(FIGURES))
    args = p.parse_args()
    scenes = [s for s in args.scenes.split(",") if s]
    for s in scenes:
        if s not in SCENES:
            sys.exit(f"gap_closure: unknown scene '{s}' (expected one of {', '.join(SCENES)})")
    results = {}
    for s in scenes:
        run(args, s)
        results[s] = measure(args, s)
    figures = Path(args.figures)
    draw(results, figures / "gap_closure.png")
    text = ("Generated by `studies/gap_closure.py` (docs/solver.md, \"Inelastic shock law\"): "
            "each scene's samples (seeds 1..N) under both rules of `experimental.gap_closure`, "
            "the scenes' own settings otherwise. Overlap: the deepest contact overlap of any "
            "step; inside: members that hold the invariant (docs/ensembles.md); cost: CPU s of "
            "the loading loops per simulated second over the whole ensemble.\n\n"
            + table(results) + "\n")
    (figures / "gap_closure.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
