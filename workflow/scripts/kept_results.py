#!/usr/bin/python3
"""The completed members of the long ensembles, kept in the repository (results/ensembles).

    kept_results.py save    [--runs runs/ensembles] [--kept results/ensembles] [NAME ...]
    kept_results.py park    [--runs runs/ensembles] [--kept results/ensembles] [NAME ...]
    kept_results.py restore [--runs runs/ensembles] [--kept results/ensembles] [NAME ...]
    kept_results.py status  [--runs runs/ensembles] [--kept results/ensembles] [--json] [NAME ...]

Fig. 2's members take minutes to hours each, and a run folder (runs/, not in git) does not
outlive the machine it was made on. `save` copies what the charts and `python3 -m fracture
compare` read of every completed member (summary.json, run.json, series.csv, fractures.csv,
fragments.csv; the CSV files gzip-compressed) into KEPT/<name>/member_<k>/, with the ensemble's
settings (KEPT/<name>/ensemble.json, the scene path relative to the repository) and the
member's cost over every process that ran it (KEPT/<name>/member_<k>/cost.json: `wall_s` and
`cpu_s` in seconds, from the ensemble's record; a run's own summary.json times its last
process only, which for a member resumed many times is a small part of its cost). `restore` puts
them back under RUNS/<name>/ where the member has no completed run, and writes the ensemble's
record when RUNS/<name> has none: the workflow then takes those members as done, and `fracture
ensemble` itself refuses the folder, naming the keys, if the workflow now asks for other
settings (another scene file, loading or seeds) than the kept members were run with. NAME
limits either to those ensembles (as `fig2/strong_r050`) or groups of them (`fig2`: every
ensemble under it); without NAME, every ensemble found.

The workflow calls both itself for the ensembles of `kept_ensembles` (workflow/config.yaml): a
member job first restores its kept copy when the kept settings are the ones the job would run
with (`restore_member`), else runs, and then saves its ensemble's completed members (`save`).

A member stopped before its end is kept only by `park`: its whole run folder (sample, state.bin,
checkpoint, series so far, first frames; 1-2 MB xz-compressed for the paper sample) goes to
KEPT/<name>/member_<k>/stopped.tar.xz, with stopped.json (the checkpoint's `steps`), so that a
new machine resumes it from its checkpoint instead of from the start. `restore` (and a member
job's `restore_member`) unpacks it where the run folder has no checkpoint as far on, and leaves
the member to the ensemble command, which resumes it; `save` removes it once the member is kept
completed. A member whose run.lock is held (running) is not parked. Every file is written to a
temporary name in its folder and renamed, summary.json last, and a parked folder is unpacked
into a temporary folder renamed whole, so an interrupted save or restore leaves no member that
looks completed without its series, nor a checkpoint without its state. Exits 1, naming the file, when a record cannot be read.

`status` only reads: where each member of the ensembles in RUNS and KEPT stands (completed and
kept, completed in RUNS only, running, stopped in RUNS or parked in KEPT with the simulated time
its series reached, or not started), what it cost (CPU seconds over every process that ran it:
cost.json, the ensemble's record, or the checkpoint's `cost`), which invariants a completed member
broke, and per ensemble how many completed. `--json` prints the same as one JSON object.
"""
import argparse
import fcntl
import gzip
import io
import json
import os
import shutil
import sys
import tarfile
import tempfile
from pathlib import Path

from run_fracture import completed  # a run directory whose summary.json says it completed

ROOT = Path(__file__).resolve().parents[2]
RECORD = "ensemble.json"
# What a member keeps: (file, gzip-compressed when kept). summary.json goes last.
FILES = [("run.json", False), ("series.csv", True), ("fractures.csv", True),
         ("fragments.csv", True), ("summary.json", False)]
COST = "cost.json"
# A stopped member's run folder, kept until the member completes (`park`), and its step count.
PARKED = "stopped.tar.xz"
PARKED_STEPS = "stopped.json"
# The keys of ensemble.json that say which ensemble it is (the member states are not kept).
SETTINGS = ["format", "scene", "scene_digest", "overrides", "realisations", "first_seed", "vary"]


class KeptError(Exception):
    pass


def read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except OSError as e:
        raise KeptError(f"{path}: cannot be read ({e.strerror})") from None
    except ValueError as e:
        raise KeptError(f"{path}: is not JSON ({e})") from None


def write_atomically(path, data):
    """Writes bytes to `path` through a temporary file in its folder and a rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def ensembles(base, names):
    """The ensemble folders under `base` (those holding ensemble.json), as {name: folder}: all of
    them, or those named by `names`, each an ensemble (`fig2/strong_r050`) or a group of them
    (`fig2`: every ensemble under base/fig2)."""
    found = {str(p.parent.relative_to(base)): p.parent for p in sorted(base.rglob(RECORD))}
    if not names:
        return found
    return {k: v for k, v in found.items()
            if any(k == n.strip("/") or k.startswith(n.strip("/") + "/") for n in names)}


def settings_of(record, path):
    missing = [k for k in SETTINGS if k not in record]
    if missing:
        raise KeptError(f"{path}: no {', '.join(missing)} (not an ensemble's record)")
    return {k: record[k] for k in SETTINGS}


def relative_scene(scene):
    p = Path(scene)
    try:
        return str(p.resolve().relative_to(ROOT))
    except ValueError:
        return scene  # a scene outside the repository stays as it was


def member_costs(record):
    """{member folder name: {"wall_s", "cpu_s"}} of the completed members of an ensemble's
    record whose cost it measured (a member restored from a kept copy ran no process: none)."""
    costs = {}
    for m in record.get("members", []):
        if m.get("state") == "completed" and m.get("wall_s", 0.0) > 0.0:
            costs[m["dir"]] = {"wall_s": m["wall_s"], "cpu_s": m.get("cpu_s", 0.0)}
    return costs


def checkpoint_field(member, convert, *keys):
    """`convert` of checkpoint.json[keys...] in run folder `member`, or None without it."""
    try:
        value = json.loads((member / "checkpoint.json").read_text())
        for key in keys:
            value = value[key]
        return convert(value)
    except (OSError, ValueError, KeyError, TypeError):
        return None


def checkpoint_steps(member):
    """The step count of the checkpoint in run folder `member`, or -1 without one."""
    steps = checkpoint_field(member, int, "steps")
    return -1 if steps is None else steps


def parked_steps(member):
    """The step count of the parked checkpoint of kept folder `member`, or -1 without one."""
    if not (member / PARKED).is_file():
        return -1
    try:
        return int(json.loads((member / PARKED_STEPS).read_text())["steps"])
    except (OSError, ValueError, KeyError, TypeError):
        return -1


def pack(member):
    """The run folder `member` as xz-compressed tar bytes, its paths relative to the folder: every
    regular file but run.lock and unfinished temporary files (which a resume removes)."""
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:xz") as tar:
        for path in sorted(member.rglob("*")):
            if path.is_symlink() or not path.is_file():
                continue
            if path.name == "run.lock" or ".tmp." in path.name:
                continue
            info = tar.gettarinfo(str(path), arcname=str(path.relative_to(member)))
            info.uid = info.gid = 0
            info.uname = info.gname = ""
            info.mtime = 0
            with open(path, "rb") as f:
                tar.addfile(info, f)
    return buf.getvalue()


def unpack(data, source, target):
    """Writes the files of tar bytes `data` (from kept file `source`) under run folder `target`.
    Only regular files and folders whose paths stay inside `target` are accepted."""
    try:
        with tarfile.open(fileobj=io.BytesIO(data), mode="r:xz") as tar:
            entries = tar.getmembers()
            for e in entries:
                parts = Path(e.name).parts
                if Path(e.name).is_absolute() or ".." in parts or not (e.isfile() or e.isdir()):
                    raise KeptError(f"{source}: entry '{e.name}' is not a file inside the run "
                                    "folder")
            for e in entries:
                if e.isfile():
                    write_atomically(target / e.name, tar.extractfile(e).read())
    except (tarfile.TarError, EOFError, OSError) as e:
        raise KeptError(f"{source}: is not a readable tar.xz ({e})") from None


class RunLock:
    """Holds a run folder's run.lock (flock, as `fracture run` takes it) if no process holds it."""

    def __init__(self, member):
        self.fd = None
        self.held_elsewhere = False
        try:
            self.fd = os.open(member / "run.lock", os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
        except FileNotFoundError:
            return
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self.held_elsewhere = True

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.fd is not None:
            os.close(self.fd)  # releases the flock


def keep_record(target, settings, source):
    """Writes the settings of the ensemble record `source` to kept folder `target`, refusing a
    kept folder of other settings. Returns `target`."""
    previous = target / RECORD
    if previous.is_file() and settings_of(read_json(previous), previous) != settings:
        raise KeptError(f"{previous}: kept members of other settings than {source};"
                        " remove the kept folder to keep these instead")
    write_atomically(previous, (json.dumps(settings, indent=2) + "\n").encode())
    return target


def save(runs, kept, names):
    saved = 0
    for name, folder in ensembles(runs, names).items():
        record = read_json(folder / RECORD)
        settings = settings_of(record, folder / RECORD)
        costs = member_costs(record)
        settings["scene"] = relative_scene(settings["scene"])
        done = [m for m in sorted(folder.glob("member_*")) if completed(m)]
        if not done:
            continue
        target = keep_record(kept / name, settings, folder / RECORD)
        for member in done:
            cost = target / member.name / COST
            if member.name in costs and not cost.is_file():  # a member's cost does not change
                write_atomically(cost, (json.dumps(costs[member.name], indent=2) + "\n").encode())
            copy = target / member.name / "summary.json"
            for stale in (PARKED, PARKED_STEPS):  # a completed member needs no checkpoint
                if (target / member.name / stale).is_file():
                    (target / member.name / stale).unlink()
            if copy.is_file() and copy.read_bytes() == (member / "summary.json").read_bytes():
                continue  # kept by an earlier save: a completed member does not change
            for file, packed in FILES:
                source = member / file
                if not source.is_file():
                    continue
                data = source.read_bytes()
                if packed:
                    write_atomically(target / member.name / (file + ".gz"),
                                     gzip.compress(data, mtime=0))
                else:
                    write_atomically(target / member.name / file, data)
            saved += 1
        print(f"kept_results: {name}: {len(done)} completed members kept in {target}")
    return saved


def park(runs, kept, names):
    """Keeps the run folder of every stopped member (a checkpoint, not completed) whose
    checkpoint is further on than the one already parked. Returns how many were parked."""
    parked = 0
    for name, folder in ensembles(runs, names).items():
        settings = settings_of(read_json(folder / RECORD), folder / RECORD)
        settings["scene"] = relative_scene(settings["scene"])
        stopped = [m for m in sorted(folder.glob("member_*"))
                   if not completed(m) and checkpoint_steps(m) >= 0]
        if not stopped:
            continue
        target = keep_record(kept / name, settings, folder / RECORD)
        count = 0
        for member in stopped:
            with RunLock(member) as lock:
                if lock.held_elsewhere:
                    print(f"kept_results: {member}: running (its run.lock is held): not parked",
                          file=sys.stderr)
                    continue
                steps = checkpoint_steps(member)
                if steps <= parked_steps(target / member.name):
                    continue
                write_atomically(target / member.name / PARKED, pack(member))
                write_atomically(target / member.name / PARKED_STEPS,
                                 (json.dumps({"steps": steps}) + "\n").encode())
            count += 1
        parked += count
        print(f"kept_results: {name}: {count} stopped members parked in {target}")
    return parked


def unpark(kept_member, out):
    """Unpacks the parked run folder of kept folder `kept_member` into run folder `out` when it
    is further on than the checkpoint `out` holds (an attempt's folder is replaced). Returns True
    if it did."""
    steps = parked_steps(kept_member)
    if steps < 0 or completed(out) or checkpoint_steps(out) >= steps:
        return False
    data = (kept_member / PARKED).read_bytes()
    out.parent.mkdir(parents=True, exist_ok=True)
    # Staged beside the ensemble's folder, not in it: a leftover is nothing the ensemble
    # command would take for a member or refuse as foreign.
    staging = Path(tempfile.mkdtemp(dir=out.parent.parent, prefix=f".{out.name}."))
    try:
        unpack(data, kept_member / PARKED, staging)
    except BaseException:
        shutil.rmtree(staging)
        raise
    if out.exists():
        shutil.rmtree(out)
    os.replace(staging, out)
    return True


def restore(runs, kept, names, only=None):
    restored = 0
    for name, folder in ensembles(kept, names).items():
        settings = settings_of(read_json(folder / RECORD), folder / RECORD)
        target = runs / name
        record = target / RECORD
        if record.is_file():
            current = settings_of(read_json(record), record)
            current["scene"] = relative_scene(current["scene"])
            if current != settings:
                differ = [k for k in SETTINGS if current[k] != settings[k]]
                print(f"kept_results: {name}: not restored: {record} holds an ensemble of other "
                      f"settings ({', '.join(differ)} differ)", file=sys.stderr)
                continue
        else:
            scene = Path(settings["scene"])
            absolute = dict(settings, scene=str(scene if scene.is_absolute() else ROOT / scene))
            write_atomically(record, (json.dumps(absolute, indent=2) + "\n").encode())
        count = 0
        for member in sorted(folder.glob("member_*")):
            if only is not None and member.name != only:
                continue
            out = target / member.name
            if not (member / "summary.json").is_file():
                if unpark(member, out):
                    print(f"kept_results: {name}: {member.name}: its stopped run unpacked into "
                          f"{out} (step {parked_steps(member)}): the ensemble resumes it")
                continue
            if completed(out):
                continue
            for file, packed in FILES:
                source = member / (file + ".gz" if packed else file)
                if not source.is_file():
                    continue
                data = gzip.decompress(source.read_bytes()) if packed else source.read_bytes()
                write_atomically(out / file, data)
            count += 1
        restored += count
        print(f"kept_results: {name}: {count} completed members restored into {target}")
    return restored


def restore_member(runs, kept, name, member, wanted):
    """Restores member `member` (int) of ensemble `name` when its kept copy exists, the run has
    not completed, and the kept settings have the values of `wanted` (a dict of some of
    SETTINGS: overrides, realisations, first_seed, vary) and, with the scene file `scene` of
    `wanted` (a path), the same scene file. A parked stopped run is unpacked the same way (the
    ensemble command then resumes it). Returns True if the member is there, completed,
    afterwards because of this call."""
    folder = kept / name
    source = folder / f"member_{member:03d}"
    if not (folder / RECORD).is_file():
        return False
    if not (source / "summary.json").is_file() and not (source / PARKED).is_file():
        return False
    if completed(runs / name / source.name):
        return False
    settings = settings_of(read_json(folder / RECORD), folder / RECORD)
    for key, value in wanted.items():
        have = settings[key]
        if key == "scene":
            have, value = str((ROOT / have).resolve()), str(Path(value).resolve())
        if have != value:
            return False
    restore(runs, kept, [name], only=source.name)
    return completed(runs / name / source.name)


def series_end(text):
    """The time (s) of the last row of series.csv text, or None without a row."""
    lines = [line for line in text.splitlines() if line.strip()]
    if len(lines) < 2:
        return None
    try:
        return float(lines[-1].split(",")[0])
    except ValueError:
        return None


def parked_series_end(kept_member):
    """The time the parked run folder's series reached, read from its tar (None if unreadable)."""
    try:
        with tarfile.open(kept_member / PARKED, mode="r:xz") as tar:
            f = tar.extractfile("series.csv")
            return series_end(f.read().decode()) if f is not None else None
    except (tarfile.TarError, EOFError, OSError, KeyError, UnicodeDecodeError):
        return None


def broken_invariants(summary):
    checks = summary.get("invariants", {}).get("checks", {})
    return sorted(k for k, c in checks.items() if not c.get("held", True))


def member_status(index, run, kept, record_member):
    """Where member `index` stands: run folder `run` (in RUNS), kept folder `kept`, and its entry
    in the RUNS ensemble record (or None)."""
    s = {"member": index, "dir": run.name, "state": "not started", "simulated_s": None,
         "steps": None, "cpu_s": None, "invariants_broken": None, "where": None}
    summary = None
    if (kept / "summary.json").is_file():
        summary = read_json(kept / "summary.json")
        s.update(state="completed", where="kept")
        if (kept / COST).is_file():
            s["cpu_s"] = read_json(kept / COST).get("cpu_s")
    elif completed(run):
        summary = read_json(run / "summary.json")
        s.update(state="completed", where="runs (not kept)")
    if summary is not None:
        s["simulated_s"] = summary.get("final", {}).get("time")
        s["invariants_broken"] = broken_invariants(summary)
        if s["cpu_s"] is None and record_member and record_member.get("cpu_s", 0.0) > 0.0:
            s["cpu_s"] = record_member["cpu_s"]
        return s
    here, parked = checkpoint_steps(run), parked_steps(kept)
    with RunLock(run) as lock:
        running = lock.held_elsewhere
    if running:
        s.update(state="running", where="runs")
    if here >= 0 and here >= parked:
        # the CPU seconds of every process that ran it up to its checkpoint
        s.update(steps=here, cpu_s=checkpoint_field(run, float, "cost", "cpu_s"), where="runs")
        try:
            s["simulated_s"] = series_end((run / "series.csv").read_text())
        except OSError:
            pass
        if not running:
            s["state"] = "stopped"
    elif parked >= 0:
        s.update(steps=parked, simulated_s=parked_series_end(kept))
        if not running:
            s.update(state="stopped", where="parked")
    elif running:
        s["state"] = "running"  # started, no checkpoint yet
    return s


def status(runs, kept, names):
    """{ensemble name: {"realisations", "completed", "cpu_s_completed", "members": [...]}} over
    the ensembles found in RUNS and KEPT (or those of `names`)."""
    found = {**ensembles(kept, names), **ensembles(runs, names)}
    out = {}
    for name in sorted(found):
        run_record = runs / name / RECORD
        kept_record = kept / name / RECORD
        record = read_json(run_record) if run_record.is_file() else read_json(kept_record)
        settings_of(record, run_record if run_record.is_file() else kept_record)
        entries = {m["dir"]: m for m in record.get("members", []) if "dir" in m}
        n = int(record["realisations"])
        members = [member_status(k, runs / name / f"member_{k:03d}", kept / name /
                                 f"member_{k:03d}", entries.get(f"member_{k:03d}"))
                   for k in range(n)]
        done = [m for m in members if m["state"] == "completed"]
        costs = [m["cpu_s"] for m in done if m["cpu_s"] is not None]
        out[name] = {"realisations": n, "completed": len(done),
                     "cpu_s_completed": sum(costs) if costs else 0.0,
                     "members": members}
    return out


def print_status(report):
    for name, e in report.items():
        print(f"{name}: {e['completed']} of {e['realisations']} completed, "
              f"{e['cpu_s_completed']:.0f} CPU s over the completed members with a cost")
        for m in e["members"]:
            line = f"  {m['dir']}  {m['state']:<11}"
            if m["simulated_s"] is not None:
                line += f"  to {m['simulated_s']:.2f} s"
            if m["steps"] is not None:
                line += f" (step {m['steps']})"
            if m["where"]:
                line += f"  [{m['where']}]"
            if m["cpu_s"] is not None:
                line += f"  {m['cpu_s']:.0f} CPU s"
            if m["invariants_broken"]:
                line += "  broke: " + ", ".join(m["invariants_broken"])
            print(line)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("action", choices=["save", "park", "restore", "status"])
    p.add_argument("names", nargs="*", help="ensembles under --runs, as fig2/strong_r050")
    p.add_argument("--runs", type=Path, default=ROOT / "runs" / "ensembles")
    p.add_argument("--kept", type=Path, default=ROOT / "results" / "ensembles")
    p.add_argument("--json", action="store_true", help="status: one JSON object")
    a = p.parse_intermixed_args(argv)  # NAMEs before or after the options
    try:
        if a.action == "save":
            save(a.runs, a.kept, a.names)
        elif a.action == "park":
            park(a.runs, a.kept, a.names)
        elif a.action == "status":
            report = status(a.runs, a.kept, a.names)
            if a.json:
                print(json.dumps(report, indent=1))
            else:
                print_status(report)
        else:
            restore(a.runs, a.kept, a.names)
    except KeptError as e:
        print(f"kept_results: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
