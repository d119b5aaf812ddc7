#!/usr/bin/python3
"""Speed against accuracy, ensemble version: which solver settings are as good as the reference.

    /usr/bin/python3 studies/ensemble_settings.py [--scene small|paper] [--realisations N]
                                                  [--only NAME ...] [--runs DIR] [--chart-only]

For each setting of SETTINGS, an ensemble of N samples (`fracture ensemble`, --vary sample,
seeds 1..N) of the scene; the reference setting twice, with disjoint seeds (1..N and N+1..2N),
so that the reference's own noise (the distance between two ensembles of one setting) is
measured beside every setting's distance to the reference. Each point of the chart: the CPU
seconds per simulated second of the whole ensemble against the setting's comparison with the
second reference ensemble (`fracture.compare`: strain(t), nu(t), first fracture, end strain
and nu, fragments; the smallest min-P-adjusted p, and the end nu and strain differences with
the reference pair's band), and the fraction of its members inside the invariants
(summary.json "invariants"), whose per-member values (deepest overlap, energy rise) are also
tested against the reference's: a setting whose members break the invariants more than the
reference's is out whatever its physics statistics.

Ensembles are resumable: an interrupted call goes on where it stopped. Outputs:
docs/figures/ensemble_settings_<scene>.png and .md.
"""
import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "python"))
from common import FIGURES, ROOT, SCRATCH, pyplot, read_summary  # noqa: E402
from fracture import ReadError  # noqa: E402
from fracture.run import read_json  # noqa: E402
from ensemble_common import cpu_per_simulated_second, run_ensemble  # noqa: E402

SCENES = {
    # 12 grains, the README's scene: ramp to 300 kPa in 0.13 s, then the hold.
    "small": {"scene": "pipeline/scenes/oedometer_small.toml", "duration": 0.5, "n": 24},
    # the paper's 75 grains at 2 s (ramp to 400 kPa in 0.17 s).
    "paper": {"scene": "pipeline/scenes/oedometer.toml", "duration": 2.0, "n": 8},
}
COMMON = ["output.pictures=false", "output.frame_interval=0"]
# Every setting below is written against these values of the keys it varies (the shipped scenes'
# values before this chart chose their defaults), so that the chart measures the same settings
# whatever the scene files say now: a setting's own values replace them.
PINNED = {"deposit.overlap_correction": "0.0", "solver.overlap_correction": "0.0",
          "solver.tolerance": "1e-7", "solver.max_iterations": "3000", "solver.check_every": "1",
          "solver.skip_open_rows": "false", "solver.dt": "5e-4"}


def with_pinned(overrides):
    """PINNED with the setting's own KEY=VALUE overrides in their place, then the others."""
    own = dict(o.split("=", 1) for o in overrides)
    merged = {**PINNED, **own}
    return [f"{k}={v}" for k, v in merged.items()]

# name -> (overrides, label). "reference" is the shipped NLGS 1e-7 / 3000 sweeps at dt 5e-4 s. The
# chart draws them in this order, which also orders its random relabellings (the table's p-values).
SETTINGS = {
    "reference": ([], "NLGS 1e-7 / 3000 (shipped)"),
    "candidate_1e-7": (["deposit.overlap_correction=1.0", "solver.check_every=10",
                        "solver.skip_open_rows=true"],
                       "deposit correction 1 + 1e-7, check_every 10 + skip_open_rows"),
    "candidate": (["deposit.overlap_correction=1.0", "solver.tolerance=1e-6",
                   "solver.check_every=10", "solver.skip_open_rows=true"],
                  "deposit correction 1 + 1e-6, check_every 10 + skip_open_rows"),
    "check10": (["solver.check_every=10", "solver.skip_open_rows=true"],
                "1e-7, check_every 10 + skip_open_rows"),
    "check10_1e-6": (["solver.tolerance=1e-6", "solver.check_every=10",
                      "solver.skip_open_rows=true"], "1e-6, check_every 10 + skip_open_rows"),
    "newton": (['solver.contact_solver="newton"'], "newton"),
    "event_jump": (["solver.event_jump=true"], "event jumps"),
    "tol_1e-6": (["solver.tolerance=1e-6", "solver.max_iterations=3000"], "NLGS 1e-6 / 3000"),
    "tol_1e-5": (["solver.tolerance=1e-5", "solver.max_iterations=1000"], "NLGS 1e-5 / 1000"),
    "tol_1e-4": (["solver.tolerance=1e-4", "solver.max_iterations=300"], "NLGS 1e-4 / 300"),
    "dt_1e-3": (["solver.dt=1e-3"], "dt 1e-3 s"),
    "dt_2.5e-4": (["solver.dt=2.5e-4"], "dt 2.5e-4 s"),
    "tol_1e-8": (["solver.tolerance=1e-8", "solver.max_iterations=10000"], "NLGS 1e-8 / 10000"),
    "deposit_beta_1": (["deposit.overlap_correction=1.0"],
                       "overlap correction 1 in the deposit only"),
    "deposit_beta_0.2": (["deposit.overlap_correction=0.2"],
                         "overlap correction 0.2 in the deposit only"),
    "beta_0.2": (["solver.overlap_correction=0.2"], "overlap correction 0.2"),
    "beta_1": (["solver.overlap_correction=1.0"], "overlap correction 1"),
    "candidate_newton": (["deposit.overlap_correction=1.0", 'solver.contact_solver="newton"'],
                         "deposit correction 1 + newton"),
    "deposit_tight": (["deposit.tolerance=1e-7", "deposit.max_iterations=3000"],
                      "deposit NLGS 1e-7 / 3000 (the loading's)"),
    "beta_0.2_1e-6": (["solver.overlap_correction=0.2", "solver.tolerance=1e-6",
                       "solver.check_every=10", "solver.skip_open_rows=true"],
                      "overlap correction 0.2, 1e-6, check_every 10 + skip"),
    "candidate_event_jump": (["deposit.overlap_correction=1.0", "solver.check_every=10",
                              "solver.skip_open_rows=true", "solver.event_jump=true"],
                             "deposit correction 1 + 1e-7, check_every 10 + skip + event jumps"),
    "candidate_cap1000": (["deposit.overlap_correction=1.0", "solver.check_every=10",
                           "solver.skip_open_rows=true", "solver.max_iterations=1000"],
                          "deposit correction 1 + 1e-7 / 1000, check_every 10 + skip"),
    "candidate_nncg": (["deposit.overlap_correction=1.0", "solver.check_every=10",
                        'experimental.acceleration="nncg"'],
                       "deposit correction 1 + 1e-7, check_every 10 + NNCG"),
    "candidate_projection": (["deposit.overlap_correction=1.0", "solver.check_every=10",
                              "solver.skip_open_rows=true", "experimental.overlap_projection=1.0"],
                             "deposit correction 1 + 1e-7, check_every 10 + skip + projection"),
    "candidate_substeps2": (["deposit.overlap_correction=1.0", "solver.check_every=10",
                             "solver.skip_open_rows=true", "experimental.substeps_after_capped=2"],
                            "deposit correction 1 + 1e-7, check_every 10 + skip + 2 substeps "
                            "after a capped step"),
}


# The settings run on the paper sample (the workflow's ensembles paper/<name>, 8 members each,
# the reference twice): the shipped one, those the 12-grain chart left in the running, and the
# deposit's overlap correction alone (which of the chosen default's changes moves the breakage).
PAPER_SETTINGS = ["reference", "candidate_1e-7", "check10_1e-6", "deposit_beta_1", "candidate_cap1000"]


def ensemble_dir(runs, scene, name, second=False):
    return Path(runs) / scene / (name + ("_b" if second else ""))


def run_all(args, names):
    spec = SCENES[args.scene]
    n = args.realisations or spec["n"]
    base = COMMON + [f"loading.duration={spec['duration']!r}"]
    jobs = [("reference", True)] + [(name, False) for name in names]
    for name, second in jobs:
        overrides, label = SETTINGS[name]
        out = ensemble_dir(args.runs, args.scene, name, second)
        if complete(out, n):
            continue  # nothing to run (an ensemble made before the pins were written holds)
        print(f"ensemble_settings: {args.scene} {name}{' (second reference)' if second else ''}: "
              f"{n} members into {out}", flush=True)
        run_ensemble(spec["scene"], out, n, base + with_pinned(overrides),
                     first_seed=(n + 1 if second else 1), jobs=args.jobs)


def complete(out, n):
    try:
        record = read_json(Path(out) / "ensemble.json")
    except ReadError:
        return False
    done = [m for m in record.get("members", []) if m.get("state") == "completed"]
    return len(done) >= n


def load(out):
    record = read_json(Path(out) / "ensemble.json")
    record["_dir"] = str(out)
    return record


def chart(args, names):
    from fracture import compare, read_ensemble
    from fracture.tables import markdown_table
    spec = SCENES[args.scene]
    ref_b_dir = ensemble_dir(args.runs, args.scene, "reference", second=True)
    ref_b = read_ensemble(ref_b_dir, keep_broken_invariants=True)
    ref_b_record = load(ref_b_dir)
    rng = np.random.default_rng(0)
    points = []
    for name in names:
        out = ensemble_dir(args.runs, args.scene, name)
        if not (out / "ensemble.json").exists():
            continue
        record = load(out)
        result = compare(read_ensemble(out, keep_broken_invariants=True), ref_b,
                         permutations=args.permutations, seed=0)
        members = [m for m in record["members"] if m.get("state") == "completed"]
        held = sum(1 for m in members if m.get("invariants_held") is True)
        failed = sum(1 for m in record["members"] if m.get("state") == "failed")
        broken = {}
        for m in members:
            for check in m.get("invariants_broken", []):
                broken[check] = broken.get(check, 0) + 1
        obs = result["observables"]
        worst = min(obs, key=lambda k: obs[k]["p_adjusted"])
        points.append({
            "name": name, "label": SETTINGS[name][1], "n": len(members), "held": held,
            "cost": cpu_per_simulated_second(record), "p": result["p_value"],
            "verdict": result["verdict"], "worst": worst,
            "nu": obs["nu_end"]["effect"], "strain": obs["strain_end"]["effect"],
            "overlap": max_overlap(record), "broken": broken, "failed": failed,
            "bias": {key: bias_test(member_values(record, key),
                                    member_values(ref_b_record, key), rng, args.permutations)
                     for key in ("overlap", "energy_gain")}})
    ref = next((p for p in points if p["name"] == "reference"), None)
    # The cost of the reference: both of its ensembles pooled (their own ratio is the cost's
    # noise between two ensembles of one setting, in the table's reference row).
    ref_cost = None
    if ref:
        ref_cost = (ref["cost"] + cpu_per_simulated_second(ref_b_record)) / 2
    plt = pyplot()
    from matplotlib.ticker import ScalarFormatter
    fig, axes = plt.subplots(2, 2, figsize=(12, 9))

    def mark(ax, p, y):
        color = "tab:green" if p["held"] == p["n"] else "tab:red"
        ax.scatter(p["cost"], y, marker="o" if p["verdict"] == "indistinguishable" else "x",
                   color=color, s=45, zorder=3)
        ax.annotate(p["name"], (p["cost"], y), textcoords="offset points", xytext=(4, 3),
                    fontsize=7)

    for ax, key, what in ((axes[0, 1], "nu", "nu at the end"),
                          (axes[1, 0], "strain", "strain at the end")):
        if ref:
            lo, hi = ref[key]["ci"]
            ax.axhspan(lo, hi, color="0.85", label="reference vs reference, 95 % (noise floor)")
        for p in points:
            lo, hi = p[key]["ci"]
            ax.errorbar(p["cost"], p[key]["estimate"],
                        yerr=[[p[key]["estimate"] - lo], [hi - p[key]["estimate"]]], fmt="none",
                        ecolor="0.4", capsize=3)
            mark(ax, p, p[key]["estimate"])
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_ylabel(f"{what}: setting - reference\n(difference of medians, 95 % CI)")
        ax.legend(fontsize=7, loc="best")
    ax = axes[0, 0]
    for p in points:
        mark(ax, p, p["p"])
    ax.axhline(0.05, color="k", ls="--", lw=0.8, label="alpha = 0.05 (below: different)")
    ax.set_yscale("log")
    # Room below the smallest p and above 1, so that no point sits on the frame.
    ax.set_ylim(min([0.01] + [0.5 * p["p"] for p in points if p["p"] > 0]), 1.5)
    ax.set_ylabel("smallest min-P-adjusted p\nover the observables (vs reference)")
    ax.legend(fontsize=7, loc="lower right")
    ax = axes[1, 1]
    for p in points:
        mark(ax, p, p["held"] / max(1, p["n"]))
    ax.set_ylim(-0.05, 1.05)
    ax.set_ylabel("fraction of members inside the invariants\n(overlap, box, mass, energy)")
    for ax in axes.flat:
        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(ScalarFormatter())
        ax.tick_params(axis="x", which="minor", labelsize=7)
        ax.set_xlabel("CPU s per simulated s (whole ensemble)")
        ax.grid(alpha=0.3, which="both")
    n = points[0]["n"] if points else 0
    fig.suptitle(f"{args.scene} scene, {spec['duration']} s of loading, {n} samples per setting, "
                 f"against the reference's second ensemble of {len(ref_b.members)} (disjoint "
                 "seeds)\no: indistinguishable from it, x: different (min-P, 5 %); green: every "
                 "member inside the invariants, red: not", fontsize=9)
    fig.tight_layout()
    png = FIGURES / f"ensemble_settings_{args.scene}.png"
    fig.savefig(png, dpi=100)
    header = ["setting", "members", "inside invariants", "broken (members)", "CPU s / simulated s",
              "cheaper than reference (x)", "p (min-P, smallest)", "verdict",
              "most different observable", "nu end: setting - reference [95 % CI]",
              "deepest overlap (mm)", "overlap vs reference: median diff (mm), p",
              "energy rise vs reference: median diff (J), p"]
    rows = []
    for p in points:
        ratio = ref_cost / p["cost"] if ref_cost and p["cost"] > 0 else float("nan")
        lo, hi = p["nu"]["ci"]
        broken = ", ".join(f"{k} {v}" for k, v in sorted(p["broken"].items()))
        if p["failed"]:
            broken += f"{', ' if broken else ''}run failed {p['failed']}"
        rows.append([p["label"], p["n"], p["held"], broken or "-", f"{p['cost']:.3g}",
                     f"{ratio:.2f}",
                     f"{p['p']:.3g}", p["verdict"], p["worst"],
                     f"{p['nu']['estimate']:+.3f} [{lo:+.3f}, {hi:+.3f}]",
                     f"{p['overlap'] * 1e3:.3g}",
                     f"{p['bias']['overlap'][1] * 1e3:+.3f}, {p['bias']['overlap'][0]:.3g}",
                     f"{p['bias']['energy_gain'][1]:+.3g}, {p['bias']['energy_gain'][0]:.3g}"])
    table = (f"# Solver settings against the reference ensemble ({args.scene} scene)\n\n"
             f"`/usr/bin/python3 studies/ensemble_settings.py --scene {args.scene}`: every "
             f"setting is an ensemble of samples (seeds 1..N), compared with the reference's "
             f"second ensemble (seeds N+1..2N) by `fracture.compare` (permutation tests over "
             f"members, Westfall-Young min-P over the observables). The reference row is the reference's first "
             f"ensemble against its second: the noise floor. CPU s / simulated s: the CPU time "
             f"of the members' loading loops per second of loading over the whole ensemble; "
             f"'cheaper' is against the two reference ensembles pooled (the second alone costs "
             f"{cpu_per_simulated_second(ref_b_record):.3g}: the cost's own noise).\n\n"
             + markdown_table(header, rows) + "\n")
    (FIGURES / f"ensemble_settings_{args.scene}.md").write_text(table)
    print(table)


def member_values(record, key):
    """Per completed member: the value of an invariant check (deepest overlap, m; largest
    energy rise, J) from its summary."""
    out = []
    for m in record["members"]:
        if m.get("state") != "completed":
            continue
        s = read_summary(Path(record["_dir"]) / m["dir"])
        out.append(s["invariants"]["checks"][key]["value"])
    return np.array(out)


def bias_test(a, b, rng, permutations):
    """(p, median(a) - median(b)): two-sided Anderson-Darling permutation test of a setting's
    per-member invariant values against the reference's, so that a setting whose overlaps or
    energy are worse shows even where its physics observables are inside the noise."""
    from fracture.stats import anderson_darling, label_sets, observed_mask, permutation_pvalue
    v = np.concatenate([a, b])
    masks, exact = label_sets(len(a), len(b), permutations, rng)
    stat = float(anderson_darling(v, observed_mask(len(a), len(b)))[0])
    return permutation_pvalue(stat, anderson_darling(v, masks), exact), float(
        np.median(a) - np.median(b))


def max_overlap(record):
    worst = 0.0
    for m in record["members"]:
        if m.get("state") != "completed":
            continue
        s = read_summary(Path(record["_dir"]) / m["dir"])
        worst = max(worst, s.get("max_overlap_m", 0.0))
    return worst


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scene", choices=SCENES, default="small")
    p.add_argument("--realisations", type=int, default=0)
    p.add_argument("--only", nargs="*", choices=SETTINGS, default=None)
    p.add_argument("--runs", default=str(SCRATCH / "ensemble_settings"))
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--permutations", type=int, default=2000)
    p.add_argument("--chart-only", action="store_true")
    args = p.parse_args()
    names = args.only or list(SETTINGS)
    if not args.chart_only:
        run_all(args, names)
    chart(args, names)


if __name__ == "__main__":
    main()
