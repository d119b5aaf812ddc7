#!/usr/bin/python3
"""Runs one `fracture run` into its run directory, resuming it if a previous attempt stopped.

    run_fracture.py EXE SCENE OUT [--set KEY=VALUE ...]

- OUT/summary.json of a completed run: nothing to do, unless the run was made with another
  loading.duration than the one asked for (then it starts over: a run cannot be extended).
- OUT/checkpoint.json of an unfinished run: `fracture run --resume OUT` continues it to the
  same final bits as an uninterrupted run.
- otherwise: a fresh run (an unfinished attempt without a checkpoint is cleared first).
Exits non-zero unless the run completed, so that Snakemake marks the job failed and keeps the
checkpoint for the next attempt. The child process gets an argument vector: no shell, so paths
with spaces or quotes are plain paths.
"""
import json
import shutil
import subprocess
import sys
from pathlib import Path


def summary(out):
    try:
        return json.loads((out / "summary.json").read_text())
    except (OSError, ValueError):
        return {}


def completed(out):
    return bool(summary(out).get("completed", False))


def forget_stopped(root):
    """Removes the summary.json of every stopped run under ROOT (a summary that says it did not
    complete, beside a checkpoint.json), so that Snakemake, which judges a job by its output's
    presence, sees the run as missing and its next job resumes it from the checkpoint. Nothing
    is lost: the checkpoint holds the run, and the resumed run writes its summary again (a
    resume refuses a run directory holding files it did not write, so the old summary cannot be
    kept beside it). Returns the run directories."""
    root = Path(root)
    if not root.is_dir():
        return []
    forgotten = []
    for path in sorted(root.glob("**/summary.json")):
        out = path.parent
        if (out / "checkpoint.json").is_file() and summary(out) and not completed(out):
            path.unlink()
            forgotten.append(out)
    return forgotten


def asked_duration(overrides):
    """The loading.duration of the --set overrides (s), or None."""
    for key, value in zip(overrides, overrides[1:]):
        if key == "--set" and value.startswith("loading.duration="):
            return float(value.split("=", 1)[1])
    return None


def main(argv):
    if len(argv) < 4:
        print(__doc__, file=sys.stderr)
        return 2
    exe, scene, out = argv[1], argv[2], Path(argv[3])
    overrides = argv[4:]
    asked = asked_duration(overrides)
    previous = summary(out)
    done = previous.get("loading", {}).get("duration")
    finished = bool(previous.get("completed", False))
    if finished and (asked is None or done is None or abs(done - asked) <= 1e-12 * asked):
        return 0
    if finished:
        print(f"run_fracture: {out} was run to {done} s, {asked} s asked: starting over",
              file=sys.stderr)
        shutil.rmtree(out)
    if (out / "checkpoint.json").exists():
        args = [exe, "run", "--resume", str(out)]
    else:
        if out.exists():
            shutil.rmtree(out)  # an attempt that left no checkpoint: start over
        args = [exe, "run", scene, "--out", str(out)] + overrides
    out.parent.mkdir(parents=True, exist_ok=True)
    log = Path(str(out) + ".log")
    with open(log, "a") as f:
        f.write("$ " + " ".join(args) + "\n")
        f.flush()
        rc = subprocess.run(args, stdout=f, stderr=subprocess.STDOUT).returncode
    if rc != 0 or not completed(out):
        print(f"run_fracture: {out} did not complete (exit {rc}); see {log}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
