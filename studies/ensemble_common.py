"""Running `fracture ensemble` from the study scripts (argument vectors, no shell).

An ensemble directory is resumable: calling run_ensemble again with the same settings skips the
completed members and resumes the others, so a study interrupted half-way goes on where it was.
"""
import subprocess
import sys
from pathlib import Path

from common import ROOT, fracture_exe, read_summary
from fracture.run import read_json

# Exit statuses of `fracture ensemble` that mean "every member completed" (4: some member broke
# an invariant; the study keeps it and marks the setting).
COMPLETED = (0, 4)


def run_ensemble(scene, out, realisations, overrides=(), first_seed=1, vary="sample", jobs=2,
                 quiet=True):
    """Runs (or resumes) an ensemble; returns its ensemble.json as a dict."""
    cmd = [fracture_exe(), "ensemble", str(ROOT / scene), "--realisations", str(realisations),
           "--first-seed", str(first_seed), "--vary", vary, "--jobs", str(jobs), "--out", str(out)]
    for o in overrides:
        cmd += ["--set", o]
    proc = subprocess.run(cmd, capture_output=quiet, text=True)
    record = Path(out) / "ensemble.json"
    # Exit 1 with a record: some member failed (its state says so); the study marks the
    # setting instead of stopping. Without a record the command itself was refused.
    if proc.returncode not in COMPLETED and not (proc.returncode == 1 and record.exists()):
        sys.exit(f"study: {' '.join(cmd)} failed (exit {proc.returncode}):\n{proc.stderr}")
    if proc.returncode == 1:
        print(f"study: {out}: {proc.stderr.strip().splitlines()[-1]}", file=sys.stderr)
    return read_json(record)


def member_costs(record):
    """Per completed member: (CPU s of its loading loop, simulated s). The ensemble's cpu_s is
    the child's whole CPU time (deposit included, from wait4); the loop's share is taken from
    the member's wall-time split in its summary. A member restored from a kept copy
    (workflow/scripts/kept_results.py) ran no process here, so its record has no CPU time: when
    its run was one process (summary `resumed_from_step` 0) its own measure of the loop's CPU
    (`profile_cpu.total_s`) stands in; otherwise it is left out."""
    out = []
    for m in record["members"]:
        if m.get("state") != "completed":
            continue
        summary = read_summary(Path(record["_dir"]) / m["dir"])
        loop = summary["timing"].get("loading_s", 0.0)
        wall = summary.get("wall_time_s", loop)
        cpu = m.get("cpu_s", 0.0)
        if cpu > 0.0:
            out.append((cpu * (loop / wall if wall > 0 else 1.0), summary["loading"]["duration"]))
        elif summary.get("resumed_from_step", 0) == 0 and "profile_cpu" in summary:
            out.append((summary["profile_cpu"]["total_s"], summary["loading"]["duration"]))
    return out


def cpu_per_simulated_second(record):
    """CPU seconds of the loading per simulated second over the whole ensemble (the sum over
    its members of their loops' CPU time over the sum of their loading durations): what an
    ensemble of this setting costs. A median member would say less: the cost of a member is
    decided by its sample's path (a collapse costs ten times a quiet hold), so it varies by an
    order of magnitude between members of one setting."""
    costs = member_costs(record)
    simulated = sum(d for _, d in costs)
    return sum(c for c, _ in costs) / simulated if simulated > 0 else float("nan")
