#!/usr/bin/python3
"""The completed members of the long ensembles, kept in the repository (results/ensembles).

    kept_results.py save    [--runs runs/ensembles] [--kept results/ensembles] [NAME ...]
    kept_results.py restore [--runs runs/ensembles] [--kept results/ensembles] [NAME ...]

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
limits either to those ensembles (as `fig2/strong_r050`); without NAME, every ensemble found.

The workflow calls both itself for the ensembles of `kept_ensembles` (workflow/config.yaml): a
member job first restores its kept copy when the kept settings are the ones the job would run
with (`restore_member`), else runs, and then saves its ensemble's completed members (`save`).

Checkpoints, samples and VTK frames are not kept: a member stopped before its end runs again
from the start on a new machine. Every file is written to a temporary name in its folder and
renamed, summary.json last, so an interrupted save or restore leaves no member that looks
completed without its series. Exits 1, naming the file, when a record cannot be read.
"""
import argparse
import gzip
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path

from run_fracture import completed  # a run directory whose summary.json says it completed

ROOT = Path(__file__).resolve().parents[2]
RECORD = "ensemble.json"
# What a member keeps: (file, gzip-compressed when kept). summary.json goes last.
FILES = [("run.json", False), ("series.csv", True), ("fractures.csv", True),
         ("fragments.csv", True), ("summary.json", False)]
COST = "cost.json"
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
    """The ensemble folders under `base` (those holding ensemble.json), as {name: folder}."""
    if names:
        return {n: base / n for n in names if (base / n / RECORD).is_file()}
    return {str(p.parent.relative_to(base)): p.parent for p in sorted(base.rglob(RECORD))}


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
        target = kept / name
        previous = target / RECORD
        if previous.is_file() and settings_of(read_json(previous), previous) != settings:
            raise KeptError(f"{previous}: kept members of other settings than {folder / RECORD};"
                            " remove the kept folder to keep these instead")
        write_atomically(previous, (json.dumps(settings, indent=2) + "\n").encode())
        for member in done:
            cost = target / member.name / COST
            if member.name in costs and not cost.is_file():  # a member's cost does not change
                write_atomically(cost, (json.dumps(costs[member.name], indent=2) + "\n").encode())
            copy = target / member.name / "summary.json"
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
            if completed(out) or not (member / "summary.json").is_file():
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
    `wanted` (a path), the same scene file. Returns True if the member is there, completed,
    afterwards because of this call."""
    folder = kept / name
    source = folder / f"member_{member:03d}"
    if not (folder / RECORD).is_file() or not (source / "summary.json").is_file():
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


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("action", choices=["save", "restore"])
    p.add_argument("names", nargs="*", help="ensembles under --runs, as fig2/strong_r050")
    p.add_argument("--runs", type=Path, default=ROOT / "runs" / "ensembles")
    p.add_argument("--kept", type=Path, default=ROOT / "results" / "ensembles")
    a = p.parse_args(argv)
    try:
        if a.action == "save":
            save(a.runs, a.kept, a.names)
        else:
            restore(a.runs, a.kept, a.names)
    except KeptError as e:
        print(f"kept_results: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
