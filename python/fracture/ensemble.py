"""Reading an ensemble: the directory written by `fracture ensemble` (ensemble.json and one run
directory per member), the completed members of one kept by workflow/scripts/kept_results.py
(ensemble.json with the settings only, member_<k> folders), or any directory whose
subdirectories are run directories.

Only completed members whose invariants held are used (summary.json "invariants": the
comparison refuses a run that broke one, unless asked to keep it); the others are listed in
`skipped` with the reason, so that a partly finished ensemble can still be read.
"""
from dataclasses import dataclass, field
from pathlib import Path

from .errors import ReadError
from .run import is_run_dir, read_json, read_run

FORMAT = "fracture ensemble 1"


@dataclass
class Ensemble:
    """members: the usable runs (Run objects), in member order; skipped: (member dir name,
    reason) of the others; meta: ensemble.json as a dict, or None for a plain directory;
    kept_broken: names of members used although they broke an invariant (only when asked)."""
    path: Path
    members: list
    skipped: list = field(default_factory=list)
    meta: dict = None
    kept_broken: list = field(default_factory=list)

    @property
    def name(self):
        return self.path.name

    def __len__(self):
        return len(self.members)


def _usable(run, keep_broken):
    """None when the run can be compared, else why not."""
    if not run.completed:
        stopped = run.summary.get("stopped_in")
        return "not completed" + (f" (stopped in {stopped})" if stopped else "")
    if not run.invariants_held and not keep_broken:
        return "invariants broken: " + ", ".join(run.broken_invariants or ["held is false"])
    return None


def _add(ensemble, name, run, keep_broken):
    why = _usable(run, keep_broken)
    if why:
        ensemble.skipped.append((name, why))
        return
    ensemble.members.append(run)
    if not run.invariants_held:
        ensemble.kept_broken.append(name)


def _from_json(path, keep_broken):
    file = path / "ensemble.json"
    meta = read_json(file)
    if not isinstance(meta, dict):
        raise ReadError(file, "not a JSON object")
    if meta.get("format") != FORMAT:
        raise ReadError(file, f"format is {meta.get('format')!r}, expected {FORMAT!r}")
    entries = meta.get("members")
    if entries is None and isinstance(meta.get("overrides"), list):
        return _kept(path, meta, keep_broken)
    if not isinstance(entries, list):
        raise ReadError(file, "no 'members' list")
    ensemble = Ensemble(path, [], [], meta)
    # Member order is the index order, whatever order the file lists them in.
    try:
        entries = sorted(entries, key=lambda e: int(e["index"]))
    except (KeyError, TypeError, ValueError):
        raise ReadError(file, "a member has no integer 'index'") from None
    for e in entries:
        if not isinstance(e.get("dir"), str) or not isinstance(e.get("state"), str):
            raise ReadError(file, f"member {e['index']} has no 'dir' or 'state' string")
        if e["state"] != "completed":
            ensemble.skipped.append(
                (e["dir"], e["state"] + (f" ({e['exit']})" if e.get("exit") else "")))
            continue
        # A member the ensemble calls completed must be readable: anything else is damage.
        _add(ensemble, e["dir"], read_run(path / e["dir"]), keep_broken)
    return ensemble


def _kept(path, meta, keep_broken):
    """An ensemble's completed members kept by workflow/scripts/kept_results.py: ensemble.json
    holds the settings only, each member_<k> folder a completed run (CSV files gzipped)."""
    ensemble = Ensemble(path, [], [], meta)
    for d in sorted(p for p in path.glob("member_*") if p.is_dir() and is_run_dir(p)):
        _add(ensemble, d.name, read_run(d), keep_broken)
    if not ensemble.members and not ensemble.skipped:
        raise ReadError(path, "a kept ensemble (ensemble.json without members) with no "
                              "member_* run directory in it")
    return ensemble


def _from_runs(path, keep_broken):
    ensemble = Ensemble(path, [], [], None)
    dirs = sorted(p for p in path.iterdir() if p.is_dir() and is_run_dir(p))
    if not dirs:
        raise ReadError(path, "not an ensemble: no ensemble.json and no run directories "
                              "(subdirectories with a summary.json) in it")
    for d in dirs:
        _add(ensemble, d.name, read_run(d), keep_broken)
    return ensemble


def member_cost(run, ensemble_dir=None):
    """(wall s, CPU s, every) of one run over every process that ran it: the run's own record
    (summary.json `cost_all_processes`, when complete), else its ensemble's record
    (ENSEMBLE_DIR/ensemble.json, whose member entries add up the processes the ensemble
    started), else the run's cost.json (a member kept by workflow/scripts/kept_results.py),
    else summary.json's wall_time_s, which times its last process only: CPU None, every False.
    ReadError naming the file when a record is there but unreadable."""
    own = run.summary.get("cost_all_processes")
    if isinstance(own, dict) and own.get("complete"):
        return float(own["wall_s"]), float(own["cpu_s"]), True
    record = Path(ensemble_dir) / "ensemble.json" if ensemble_dir is not None else None
    if record is not None and record.is_file():
        meta = read_json(record)
        for m in meta.get("members", []) if isinstance(meta, dict) else []:
            if m.get("dir") == run.path.name and m.get("state") == "completed" \
                    and m.get("wall_s", 0.0) > 0.0:
                return float(m["wall_s"]), m.get("cpu_s"), True
    kept = run.path / "cost.json"
    if kept.is_file():
        cost = read_json(kept)
        if not isinstance(cost, dict) or "wall_s" not in cost:
            raise ReadError(kept, "no 'wall_s' (a kept member's cost: wall_s, cpu_s)")
        return float(cost["wall_s"]), cost.get("cpu_s"), True
    return run.summary.get("wall_time_s"), None, False


def is_ensemble_dir(path):
    path = Path(path)
    return (path / "ensemble.json").is_file() or (
        path.is_dir() and not is_run_dir(path)
        and any(p.is_dir() and is_run_dir(p) for p in path.iterdir()))


def read_ensemble(path, keep_broken_invariants=False):
    """Reads an ensemble directory (with ensemble.json) or a directory of run directories
    (sorted by name). ReadError naming the file at fault when it is neither, when ensemble.json
    is malformed, or when a member it calls completed cannot be read.

    Completed members that broke an invariant are skipped, or with keep_broken_invariants used
    and listed in `kept_broken` (their numbers are what the setting gives, but the setting is
    outside what the model is checked for)."""
    path = Path(path)
    if not path.is_dir():
        raise ReadError(path, "not a directory" if path.exists() else "missing")
    if (path / "ensemble.json").exists():
        return _from_json(path, keep_broken_invariants)
    if is_run_dir(path):
        raise ReadError(path, "a run directory, not an ensemble (no ensemble.json; an ensemble "
                              "is a directory of run directories)")
    return _from_runs(path, keep_broken_invariants)
