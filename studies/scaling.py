#!/usr/bin/python3
"""How the cost grows from 75 to 1200 grains (issue 34; docs/scaling.md).

For each grain count N in --counts (75, 150, 300, 600, 1200) and realisation k in 1..--realisations
(2; mesh and placement seeds k, as the Fig. 2 study), the paper scene
(pipeline/scenes/oedometer_large.toml --set grains.count=N: the file's 75 outlines and more drawn by the
generator that wrote them, the box widened as sqrt(N / 75)) is run twice with `fracture run`:
  sample:  mesh + deposit (+ one loading step), timing.mesh_s / deposit_s and the deposit's stage
           profile (wall and process CPU seconds);
  loading: from that sample.json, --duration (0.5 s) of the paper's fast ramp (2300 kPa/s), a
           series row every step (contacts and NLGS sweeps of each step), the step profile.
Each child is waited for with os.wait4: CPU time (user + system) and peak memory (ru_maxrss).
Runs whose summary.json exists are not run again (delete RESULTS/n<N>_r<k> to redo one), so the
study can be run count by count. Fits, per stage, the exponent b of seconds per step ~ N^b
(least squares in log-log over every run) and that of the work of the contact solve, the sum
over the steps of contacts x sweeps; a stage whose exponent exceeds the work's by more than
0.15 is flagged. Writes docs/figures/scaling.png and docs/figures/scaling.md, and
RESULTS/results.json.

    nice -n 10 /usr/bin/python3 studies/scaling.py [--counts 75,150,300,600,1200]
        [--realisations 2] [--duration 0.5] [--results runs/studies/scaling] [--chart-only]
        [--also OTHER_RESULTS]
"""
import argparse
import json
import math
import os
import platform
import subprocess
import time
from pathlib import Path

import numpy as np

from common import FIGURES, ROOT, fracture_exe, markdown_table, pyplot, read_series, read_summary

SCENE = ROOT / "pipeline" / "scenes" / "oedometer_large.toml"
STAGES = ["topology", "free_velocity", "broad_phase", "narrow_phase", "prepare", "warm_start",
          "iterate", "integrate", "interface_forces", "update_damage", "split", "store_impulses"]
COMMON = ["output.pictures=false", "output.frame_interval=0",
          # larger samples fall from higher: the rest criterion is the scene's, the cap longer
          "deposit.max_duration=30.0"]
MARGIN = 0.15  # a stage growing faster than the work by more than this is flagged
# What each stage works on: (column, stages, units of work of a run), CPU ns per unit.
UNITS = [
    ("iterate, ns per contact-sweep", ["iterate"], lambda r: r["contact_sweeps"]),
    ("interface_forces, ns per particle-step", ["interface_forces"],
     lambda r: r["particles"] * r["steps"]),
    ("interface_forces, ns per fragment-step", ["interface_forces"],
     lambda r: r["fragments_mean"] * r["steps"]),
    ("interface_forces, ns per broken interface-step (mean broken fraction x interfaces)",
     ["interface_forces"], lambda r: r["broken_mean"] * r["interfaces"] * r["steps"]),
    ("broad + narrow phase, ns per particle-step", ["broad_phase", "narrow_phase"],
     lambda r: r["particles"] * r["steps"]),
    ("free_velocity + integrate, ns per particle-step", ["free_velocity", "integrate"],
     lambda r: r["particles"] * r["steps"]),
    ("update_damage, ns per interface-step", ["update_damage"],
     lambda r: r["interfaces"] * r["steps"]),
    ("topology + split, ns per fracture", ["topology", "split"], lambda r: r["fractures"]),
    ("topology + split, ns per particle and fracture step", ["topology", "split"],
     lambda r: r["particles"] * r["fracture_steps"]),
]


def run_child(args, log):
    """Runs an argument vector, stderr to `log`; returns (exit status, wall s, CPU s, peak MiB)."""
    start = time.perf_counter()
    with open(log, "w") as err:
        proc = subprocess.Popen([str(a) for a in args], stdout=subprocess.DEVNULL, stderr=err)
        _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    wall = time.perf_counter() - start
    return proc.returncode, wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024.0


def fracture_run(out, overrides, may_fail=False):
    """`fracture run` of the paper scene into `out` (kept when its summary.json exists);
    returns the record of the run (summary, wall, CPU, peak memory). With `may_fail` a run
    that exits non-zero is recorded too (kept as well): its status and its log's last line,
    no summary."""
    record = out / "record.json"
    if record.exists() and ((out / "summary.json").exists() or
                            cached_record(record).get("status", 0) != 0):
        return cached_record(record)
    out.parent.mkdir(parents=True, exist_ok=True)
    args = [fracture_exe(), "run", SCENE, "--out", out, "--force"]
    for o in COMMON + overrides:
        args += ["--set", o]
    log = out.parent / f"{out.name}.log"
    status, wall, cpu, rss = run_child(args, log)
    if status != 0 and may_fail:
        lines = [x for x in log.read_text(errors="replace").splitlines() if x.strip()]
        rec = {"wall_s": wall, "cpu_s": cpu, "peak_rss_mib": rss, "args": [str(a) for a in args],
               "status": status, "error": lines[-1] if lines else ""}
        record.write_text(json.dumps(rec, indent=1))
        return rec
    if status != 0:
        raise SystemExit(f"scaling: {' '.join(map(str, args))} exited {status}; "
                         f"see {out.parent / (out.name + '.log')}")
    rec = {"wall_s": wall, "cpu_s": cpu, "peak_rss_mib": rss, "args": [str(a) for a in args],
           "summary": read_summary(out)}
    record.write_text(json.dumps(rec, indent=1))
    return rec


def cached_record(path):
    """The record fracture_run wrote of an earlier child (the study's own cache, not a run)."""
    return json.loads(path.read_text())


def load_results(path):
    """The study's own RESULTS/results.json (a list of measure() records), or [] if none."""
    return json.loads(path.read_text()) if path.exists() else []


def measure(results, n, k, duration):
    """The sample run and the loading run of N grains, realisation k."""
    base = results / f"n{n}_r{k}"
    seeds = [f"grains.count={n}", f"grains.mesh_seed={k}", f"box.placement_seed={k}"]
    sample = fracture_run(base / "sample", seeds + ["loading.duration=0.0005"])
    loading = fracture_run(base / "loading", seeds + [
        f'sample.load="{(base / "sample" / "sample.json").resolve()}"',
        f"loading.duration={duration!r}", "output.interval=0"], may_fail=True)
    ss = sample["summary"]
    if loading.get("status", 0) != 0:  # the deposit's figures, and why the loading stopped
        return {"dir": str(base), "grains": n, "realisation": k, "failed": True,
                "error": loading["error"], "loading_status": loading["status"],
                "particles": ss["particles"], "settled_height_m": ss["sample_height"],
                "deposit_steps": ss["deposit"]["steps"], "sample_cpu_s": sample["cpu_s"],
                "sample_wall_s": sample["wall_s"], "sample_peak_mib": sample["peak_rss_mib"],
                "loading_cpu_s": loading["cpu_s"], "loading_peak_mib": loading["peak_rss_mib"]}
    s = loading["summary"]
    steps = s["steps"]
    ts, ss = sample["summary"]["timing"], sample["summary"]
    return {
        **series_stats(base), "dir": str(base), "grains": n, "realisation": k, "particles": ss["particles"],
        "interfaces": ss["interfaces_initial"], "box_width_m": ss["sample_width"],
        "settled_height_m": ss["sample_height"], "mesh_s": ts["mesh_s"],
        "deposit_s": ts["deposit_s"], "deposit_steps": ss["deposit"]["steps"],
        "deposit_profile": ts["deposit_profile"], "deposit_profile_cpu": ts["deposit_profile_cpu"],
        "sample_wall_s": sample["wall_s"], "sample_cpu_s": sample["cpu_s"],
        "sample_peak_mib": sample["peak_rss_mib"],
        "loading_wall_s": loading["wall_s"], "loading_cpu_s": loading["cpu_s"],
        "loading_peak_mib": loading["peak_rss_mib"], "loop_s": s["timing"]["loading_s"],
        "steps": steps, "profile": s["profile"], "profile_cpu": s["profile_cpu"],
        "fragments": s["final"]["fragments"],
        "broken_fraction": s["final"]["broken_fraction"], "strain": s["final"]["strain"],
        "capped_steps": s["contact_solver"]["capped_steps"],
        "row_visits": s.get("nlgs_row_visits"),
        **force_stats(s), **invariant_stats(s),
    }


def invariant_stats(summary):
    """Whether the loading held the invariants (docs/ensembles.md), and its deepest overlap."""
    return {"invariants_held": summary["invariants"]["held"],
            "max_overlap_m": summary["max_overlap_m"]}


def force_stats(summary):
    """The interface-force stage's counts of a loading summary: factorisations of cracked
    fragments, and the solves whose closed cracks' Coulomb iteration stalled."""
    return {"force_factorizations": summary["force_factorizations"],
            "crack_stalled_solves": summary["crack_stalled_solves"]}


def series_stats(base):
    """What the loading's series (a row per step) and fractures.csv say of run `base`: the
    mean contacts and sweeps per step, their product summed over the steps (the work of the
    contact solve), the mean fragments and broken fraction, the steps with a fracture."""
    series = read_series(base / "loading" / "series.csv")
    contacts = np.array(series["contacts"][1:])  # row 0: the start, before any step
    sweeps = np.array(series["iterations"][1:])
    fractures = read_series(base / "loading" / "fractures.csv")
    return {"contacts_mean": float(np.mean(contacts)), "sweeps_mean": float(np.mean(sweeps)),
            "contact_sweeps": float(np.sum(contacts * sweeps)),
            "fragments_mean": float(np.mean(series["fragments"][1:])),
            "broken_mean": float(np.mean(series["broken_fraction"][1:])),
            "fractures": len(fractures.get("step", [])),
            "fracture_steps": len(set(fractures.get("step", [])))}


def exponent(ns, ys):
    """Least-squares slope of log y against log N (points with y > 0), or nan."""
    pts = [(math.log(n), math.log(y)) for n, y in zip(ns, ys) if y > 0]
    if len({p[0] for p in pts}) < 2:
        return float("nan")
    x, y = np.array(pts).T
    return float(np.polyfit(x, y, 1)[0])


def exponents_given(ns, xs, ys):
    """Least squares log y = a + b log N + c log x over the points with x, y > 0: (b, c), the
    growth in N at a fixed x and the growth in x at a fixed N; (nan, nan) when the points do
    not separate them (fewer than 4, or log N and log x collinear)."""
    pts = [(math.log(n), math.log(x), math.log(y)) for n, x, y in zip(ns, xs, ys)
           if x > 0 and y > 0]
    if len(pts) < 4:
        return float("nan"), float("nan")
    a = np.array([[1.0, p[0], p[1]] for p in pts])
    if np.linalg.matrix_rank(a) < 3:
        return float("nan"), float("nan")
    coef = np.linalg.lstsq(a, np.array([p[2] for p in pts]), rcond=None)[0]
    return float(coef[1]), float(coef[2])


# What a flagged stage's cost is driven by besides N: (stage, label, quantity of a run).
DRIVERS = [
    ("interface_forces", "broken interfaces (mean over the steps)",
     lambda r: r["broken_mean"] * r["interfaces"]),
    ("split", "fractures", lambda r: r["fractures"]),
    ("iterate", "contacts x sweeps per step", lambda r: r["contact_sweeps"] / r["steps"]),
]


def analyse(runs):
    """Exponents per stage (CPU and wall seconds per step), of the work and its factors."""
    ns = [r["grains"] for r in runs]
    per_step = {st: [r["profile_cpu"][f"{st}_s"] / r["steps"] for r in runs] for st in STAGES}
    per_step_wall = {st: [r["profile"][f"{st}_s"] / r["steps"] for r in runs] for st in STAGES}
    total = [r["profile_cpu"]["total_s"] / r["steps"] for r in runs]
    out = {
        "work": exponent(ns, [r["contact_sweeps"] / r["steps"] for r in runs]),
        "contacts": exponent(ns, [r["contacts_mean"] for r in runs]),
        "sweeps": exponent(ns, [r["sweeps_mean"] for r in runs]),
        "particles": exponent(ns, [r["particles"] for r in runs]),
        "fragments": exponent(ns, [r["fragments"] for r in runs]),
        "step_cpu": exponent(ns, total),
        "deposit_steps": exponent(ns, [r["deposit_steps"] for r in runs]),
        "deposit_cpu_per_step": exponent(ns, [r["deposit_profile_cpu"]["total_s"] /
                                              r["deposit_steps"] for r in runs]),
        "mesh": exponent(ns, [r["mesh_s"] for r in runs]),
        "stages_cpu": {st: exponent(ns, per_step[st]) for st in STAGES},
        "stages_wall": {st: exponent(ns, per_step_wall[st]) for st in STAGES},
        "deposit_stages_cpu": {st: exponent(ns, [r["deposit_profile_cpu"][f"{st}_s"] /
                                                 r["deposit_steps"] for r in runs])
                               for st in STAGES},
    }
    largest = max(ns)
    big = [r for r in runs if r["grains"] == largest]
    share = {st: sum(r["profile_cpu"][f"{st}_s"] for r in big) /
             sum(r["profile_cpu"]["total_s"] for r in big) for st in STAGES}
    out["share_at_largest"] = share
    out["flagged"] = [st for st in STAGES if out["stages_cpu"][st] > out["work"] + MARGIN]
    out["drivers"] = {st: exponents_given(ns, [f(r) for r in runs], per_step[st])
                      for st, _, f in DRIVERS}
    return out


def by_count(runs):
    groups = {}
    for r in runs:
        groups.setdefault(r["grains"], []).append(r)
    return dict(sorted(groups.items()))


def ns_per_contact_sweep(r, key="profile_cpu"):
    return 1e9 * r[key]["iterate_s"] / r["contact_sweeps"] if r["contact_sweeps"] else float("nan")


def ns_per_row_visit(r):
    """CPU ns of the iterate stage per NLGS row update (summary nlgs_row_visits): a contact-sweep
    counts every contact of every sweep, the open rows that solver.skip_open_rows skips too."""
    visits = r.get("row_visits")
    return 1e9 * r["profile_cpu"]["iterate_s"] / visits if visits else float("nan")


def open_share(r):
    """Share of the contact-sweeps that were skipped as open: 1 - row updates / contact-sweeps
    (interface rows counted among the updates, so a lower bound of the skipped share)."""
    visits = r.get("row_visits")
    return 1.0 - visits / r["contact_sweeps"] if visits and r["contact_sweeps"] else float("nan")


def chart(runs, fit, name, duration):
    plt = pyplot()
    groups = by_count(runs)
    counts = list(groups)
    fig, axes = plt.subplots(1, 4, figsize=(22, 5.5))
    ax = axes[0]
    mean = lambda rs, f: float(np.mean([f(r) for r in rs]))  # noqa: E731
    shown = [st for st in STAGES if fit["share_at_largest"][st] >= 0.005]
    for st in shown:
        ys = [mean(rs, lambda r: 1e3 * r["profile_cpu"][f"{st}_s"] / r["steps"])
              for rs in groups.values()]
        flag = " (flagged)" if st in fit["flagged"] else ""
        ax.loglog(counts, ys, "o-", label=f"{st}: N^{fit['stages_cpu'][st]:.2f}{flag}")
    work = [mean(rs, lambda r: r["contact_sweeps"] / r["steps"]) for rs in groups.values()]
    scale = mean(groups[counts[0]], lambda r: 1e3 * r["profile_cpu"]["iterate_s"] / r["steps"])
    ax.loglog(counts, [scale * w / work[0] for w in work], "k--",
              label=f"contacts x sweeps (scaled to iterate): N^{fit['work']:.2f}")
    ax.set_xlabel("grains N")
    ax.set_ylabel("CPU ms per loading step (mean of realisations)")
    ax.set_title("Loading, per stage (stages >= 0.5 % of the step)")
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)

    ax = axes[1]
    ax.semilogx(counts, [mean(rs, ns_per_contact_sweep) for rs in groups.values()], "o-",
                label="ns per contact-sweep (CPU; wall: the table)")
    visits = [mean(rs, ns_per_row_visit) for rs in groups.values()]
    if not all(np.isnan(visits)):
        ax.semilogx(counts, visits, "s-", label="ns per NLGS row update (CPU)")
    ax.set_xlabel("grains N")
    ax.set_ylabel("CPU ns of iterate per contact-sweep / row update")
    ax.set_ylim(bottom=0)
    ax2 = ax.twinx()
    ax2.semilogx(counts, [mean(rs, lambda r: r["sweeps_mean"]) for rs in groups.values()],
                 "^:", color="grey", label="sweeps per step")
    ax2.set_ylabel("NLGS sweeps per step")
    ax2.set_ylim(bottom=0)
    ax.legend(loc="lower left", fontsize=8)
    ax2.legend(loc="lower right", fontsize=8)
    ax.set_title(f"Contact solve: contacts N^{fit['contacts']:.2f}, sweeps N^{fit['sweeps']:.2f}")
    ax.grid(True, which="both", alpha=0.3)

    ax = axes[2]
    ax.loglog(counts, [mean(rs, lambda r: r["sample_cpu_s"]) for rs in groups.values()], "o-",
              label="mesh + deposit, CPU s")
    ax.loglog(counts, [mean(rs, lambda r: r["loading_cpu_s"]) for rs in groups.values()], "s-",
              label=f"{duration} s of loading, CPU s")
    ax.loglog(counts, [mean(rs, lambda r: r["deposit_steps"]) for rs in groups.values()], "^:",
              label=f"deposit steps: N^{fit['deposit_steps']:.2f}")
    ax.loglog(counts, [max(r["sample_peak_mib"], r["loading_peak_mib"]) for r in
                       [max(rs, key=lambda r: r["loading_peak_mib"]) for rs in groups.values()]],
              "d-.", label="peak memory, MiB")
    ax.set_xlabel("grains N")
    ax.set_title("Whole runs")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    ax = axes[3]
    for n, rs in groups.items():
        ax.loglog([r["broken_mean"] * r["interfaces"] for r in rs],
                  [1e3 * r["profile_cpu"]["interface_forces_s"] / r["steps"] for r in rs],
                  "o", label=f"{n} grains")
    bn, bx = fit["drivers"]["interface_forces"]
    ax.set_xlabel("broken interfaces (mean over the loading's steps)")
    ax.set_ylabel("interface_forces, CPU ms per loading step")
    ax.set_title(f"Interface forces: N^{bn:.2f} x broken^{bx:.2f} (one point a run)")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.suptitle("Paper scene scaled to N grains (oedometer_large.toml --set grains.count=N), "
                 f"realisations {sorted({r['realisation'] for r in runs})}, the 2-core machine "
                 "(its load: docs/scaling.md): CPU seconds")
    fig.tight_layout()
    fig.savefig(FIGURES / f"{name}.png", dpi=110)
    plt.close(fig)


def failures_text(failed):
    """The loadings that stopped with an error exit (their deposits are in the targets)."""
    if not failed:
        return "Every loading ran to its end."
    lines = [f"{len(failed)} loading(s) stopped with an error exit and are left out of every "
             "figure but the deposit target:"]
    for r in failed:
        lines.append(f"- {r['grains']} grains, realisation {r['realisation']} (exit "
                     f"{r['loading_status']}, {r['loading_cpu_s']:.0f} s of CPU): {r['error']}")
    return "\n".join(lines)


def table(runs, fit, duration, name, failed=()):
    groups = by_count(runs)
    counts = list(groups)
    intro = (
        "Generated by `studies/scaling.py` (docs/scaling.md): "
        "`pipeline/scenes/oedometer_large.toml --set grains.count=N`, mesh + deposit, then "
        f"{duration} s of the fast ramp (2300 kPa/s) from the deposited sample; "
        f"{len(runs)} runs, realisations per count in the `runs` column, values are the mean "
        "over them (min-max where given). CPU: user + system time of the child (os.wait4), or "
        "process CPU per stage (summary.json `profile_cpu`); the machine "
        f"({platform.node()}, {os.cpu_count()} cores) was shared with other jobs, so wall times "
        "are inflated and CPU times are the figures to compare.")
    sections = [intro, overview_table(groups), targets_text(groups, failed),
                failures_text(failed),
                "Exponents b of a power law N^b (least squares over every run, seconds per "
                "loading step):", exponents_table(fit),
                stages_table(fit, counts[-1]),
                "A stage's growth in N separated from what else drives it (least squares "
                "log(CPU per step) = a + b log N + c log x over every run; realisations of one "
                "N differ in how much they break):", drivers_table(fit),
                "CPU per unit of what each stage works on (mean over the realisations): flat "
                "in N where the stage grows as that quantity:", units_table(groups),
                "CPU ms per loading step, by stage (mean over the realisations):",
                per_step_table(groups, "profile_cpu", "steps"),
                "CPU ms per deposit step, by stage:",
                per_step_table(groups, "deposit_profile_cpu", "deposit_steps")]
    (FIGURES / f"{name}.md").write_text("\n".join(s.rstrip("\n") + "\n" for s in sections[:1]) +
                                        "".join("\n" + s.rstrip("\n") + "\n"
                                                for s in sections[1:]))


def mean_of(rs, f):
    return float(np.mean([f(r) for r in rs]))


def span(rs, f, fmt):
    """min-max of f over the runs (one value if they agree)."""
    values = sorted({format(f(r), fmt) for r in rs}, key=float)
    return values[0] if len(values) == 1 else f"{values[0]}-{values[-1]}"


def peak_mib(r):
    return max(r["sample_peak_mib"], r["loading_peak_mib"])


def overview_table(groups):
    header = ["grains", "runs", "particles", "box width (m)", "settled height (m)", "mesh (s)",
              "deposit steps", "mesh + deposit CPU (s)", "mesh + deposit wall (s)",
              "peak memory (MiB)", "loading CPU (s)", "contacts (mean)", "sweeps per step",
              "fragments at the end", "ns per contact-sweep", "ns per contact-sweep (wall)",
              "ns per row update", "open rows skipped", "loadings inside the invariants",
              "deepest overlap (mm)"]
    rows = []
    for n, rs in groups.items():
        rows.append([
            n, len(rs), f"{mean_of(rs, lambda r: r['particles']):.0f}",
            f"{rs[0]['box_width_m']:.3f}", span(rs, lambda r: r["settled_height_m"], ".3f"),
            f"{mean_of(rs, lambda r: r['mesh_s']):.2f}", span(rs, lambda r: r["deposit_steps"], "d"),
            f"{mean_of(rs, lambda r: r['sample_cpu_s']):.0f}",
            f"{mean_of(rs, lambda r: r['sample_wall_s']):.0f}",
            f"{max(peak_mib(r) for r in rs):.0f}", f"{mean_of(rs, lambda r: r['loading_cpu_s']):.0f}",
            f"{mean_of(rs, lambda r: r['contacts_mean']):.0f}",
            f"{mean_of(rs, lambda r: r['sweeps_mean']):.0f}",
            span(rs, lambda r: r["fragments"], "d"), f"{mean_of(rs, ns_per_contact_sweep):.1f}",
            f"{mean_of(rs, lambda r: ns_per_contact_sweep(r, 'profile')):.1f}",
            f"{mean_of(rs, ns_per_row_visit):.1f}", f"{mean_of(rs, open_share):.2f}",
            f"{sum(r['invariants_held'] for r in rs)} of {len(rs)}",
            span(rs, lambda r: 1e3 * r["max_overlap_m"], ".2f")])
    return markdown_table(header, rows)


def ratio_interval(first, last, f, draws=10000, level=0.90):
    """Bootstrap interval of mean f(last) / mean f(first): the realisations of each end
    resampled with replacement, each end on its own (seeded: the same text every time)."""
    rng = np.random.default_rng(1)
    a = np.array([f(r) for r in first])
    b = np.array([f(r) for r in last])
    ratios = (b[rng.integers(0, len(b), (draws, len(b)))].mean(axis=1)
              / a[rng.integers(0, len(a), (draws, len(a)))].mean(axis=1))
    return tuple(float(q) for q in np.quantile(ratios, [(1 - level) / 2, (1 + level) / 2]))


def ratio_text(first, last, f, what):
    """`what`'s ratio of the means, its bootstrap 90 % interval and each end's spread."""
    ratio = mean_of(last, f) / mean_of(first, f)
    lo, hi = ratio_interval(first, last, f)
    def spread(rs):
        return f"{span(rs, f, '.2f')} ns over {len(rs)} realisations"
    return (f"{what} {ratio:.2f}x (bootstrap 90 % interval {lo:.2f}-{hi:.2f}x; "
            f"{spread(first)}, {spread(last)})")


def targets_text(groups, failed=()):
    """The issue's targets against the measured figures; the deposits of the runs whose
    loading failed count in the deposit's."""
    counts = list(groups)
    first, last = groups[counts[0]], groups[counts[-1]]
    deposits = last + [r for r in failed if r["grains"] == counts[-1]]
    cpu = max(r["sample_cpu_s"] for r in deposits)
    wall = max(r["sample_wall_s"] for r in deposits)
    return (f"{counts[-1]} against {counts[0]} grains (CPU): "
            f"{ratio_text(first, last, ns_per_contact_sweep, 'ns per contact-sweep')} "
            f"(target: within 1.3x); "
            f"{ratio_text(first, last, ns_per_row_visit, 'per NLGS row update')}. "
            f"{counts[-1]} grains "
            f"meshed and deposited in at most {cpu:.0f} s of CPU and {wall:.0f} s of wall time "
            f"on the shared machine ({len(deposits)} samples; target: 600 s on 2 cores); peak "
            f"memory {max(max(peak_mib(r) for r in last), max(r['sample_peak_mib'] for r in deposits)):.0f} MiB.")


def exponents_table(fit):
    rows = [[label, f"{fit[key]:.2f}"] for key, label in [
        ("work", "contacts x sweeps per step (the work of the contact solve)"),
        ("contacts", "contacts per step"), ("sweeps", "sweeps per step"),
        ("particles", "particles"), ("fragments", "fragments at the end"),
        ("step_cpu", "CPU per loading step"), ("mesh", "mesh time"),
        ("deposit_steps", "deposit steps"), ("deposit_cpu_per_step", "CPU per deposit step")]]
    return markdown_table(["quantity", "exponent"], rows)


def stages_table(fit, largest):
    header = ["stage", "exponent (CPU)", "exponent (wall)",
              f"share of the loading step at {largest} grains (CPU)",
              "deposit: exponent (CPU per step)", f"above the work's {fit['work']:.2f} + {MARGIN}"]
    rows = [[st, f"{fit['stages_cpu'][st]:.2f}", f"{fit['stages_wall'][st]:.2f}",
             f"{100 * fit['share_at_largest'][st]:.1f} %", f"{fit['deposit_stages_cpu'][st]:.2f}",
             "yes" if st in fit["flagged"] else "no"] for st in STAGES]
    return markdown_table(header, rows)


def drivers_table(fit):
    rows = [[st, label, f"{fit['drivers'][st][0]:.2f}", f"{fit['drivers'][st][1]:.2f}",
             f"{fit['stages_cpu'][st]:.2f}"] for st, label, _ in DRIVERS]
    return markdown_table(["stage", "x", "exponent in N at fixed x", "exponent in x at fixed N",
                           "exponent in N alone"], rows)


def units_table(groups):
    rows = []
    for n, rs in groups.items():
        cells = []
        for _, stages, units in UNITS:
            vals = [1e9 * sum(r["profile_cpu"][f"{st}_s"] for st in stages) / units(r)
                    for r in rs if units(r) > 0]
            cells.append(f"{np.mean(vals):.1f}" if vals else "-")
        rows.append([n] + cells)
    return markdown_table(["grains"] + [label for label, _, _ in UNITS], rows)


def per_step_table(groups, profile, steps):
    rows = []
    for n, rs in groups.items():
        cells = [f"{mean_of(rs, lambda r: 1e3 * r[profile][f'{st}_s'] / r[steps]):.3f}"
                 for st in STAGES]
        rows.append([n] + cells + [f"{mean_of(rs, lambda r: 1e3 * r[profile]['total_s'] / r[steps]):.2f}"])
    return markdown_table(["grains"] + STAGES + ["total"], rows)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--counts", default="75,150,300,600,1200")
    p.add_argument("--realisations", type=int, default=2)
    p.add_argument("--only-realisations", default="",
                   help="run these realisations only (e.g. 2), to run the others elsewhere")
    p.add_argument("--duration", type=float, default=0.5, help="s of loading")
    p.add_argument("--results", default=str(ROOT / "runs" / "studies" / "scaling"))
    p.add_argument("--name", default="scaling",
                   help="the chart and table: docs/figures/NAME.png and NAME.md")
    p.add_argument("--set", dest="extra", action="append", default=[],
                   help="one more scene key=value for every run (e.g. deposit.rest_speed=0.005)")
    p.add_argument("--chart-only", action="store_true",
                   help="chart the runs in RESULTS/results.json, run nothing")
    p.add_argument("--also", action="append", default=[],
                   help="another RESULTS folder whose runs are charted too (e.g. the largest "
                        "count run beside the others)")
    a = p.parse_args()
    COMMON.extend(a.extra)
    results = Path(a.results)
    results.mkdir(parents=True, exist_ok=True)
    store = results / "results.json"
    runs = load_results(store)
    if not a.chart_only:
        done = {(r["grains"], r["realisation"]) for r in runs}
        for n in [int(c) for c in a.counts.split(",")]:
            wanted = [int(k) for k in a.only_realisations.split(",")] if a.only_realisations \
                else range(1, a.realisations + 1)
            for k in wanted:
                if (n, k) in done:
                    continue
                runs.append(measure(results, n, k, a.duration))
                runs.sort(key=lambda r: (r["grains"], r["realisation"]))
                store.write_text(json.dumps(runs, indent=1))
                print(f"scaling: {n} grains, realisation {k} done", flush=True)
    for other in a.also:
        have = {(r["grains"], r["realisation"]) for r in runs}
        runs += [r for r in load_results(Path(other) / "results.json")
                 if (r["grains"], r["realisation"]) not in have]
    runs.sort(key=lambda r: (r["grains"], r["realisation"]))
    failed = [r for r in runs if r.get("failed")]
    runs = [r for r in runs if not r.get("failed")]
    for r in runs:  # records of an earlier version of this script: the run read again
        r.setdefault("dir", str(results / f"n{r['grains']}_r{r['realisation']}"))
        if "fracture_steps" not in r:
            r.update(series_stats(Path(r["dir"])))
        if "force_factorizations" not in r:
            r.update(force_stats(read_summary(Path(r["dir"]) / "loading")))
        if "invariants_held" not in r:
            r.update(invariant_stats(read_summary(Path(r["dir"]) / "loading")))
    if len({r["grains"] for r in runs}) < 2:
        raise SystemExit("scaling: need runs at two grain counts at least")
    fit = analyse(runs)
    chart(runs, fit, a.name, a.duration)
    table(runs, fit, a.duration, a.name, failed)
    print(json.dumps({k: v for k, v in fit.items() if not isinstance(v, dict)}, indent=1))


if __name__ == "__main__":
    main()
