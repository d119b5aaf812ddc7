#!/usr/bin/python3
"""workflow/scripts/run_fracture.py against a stand-in `fracture` that records its calls:
what the runner does with a fresh directory, a completed run, a completed run of another
duration, and a stopped run with a checkpoint; and which summaries the workflow forgets when it
loads (those of stopped runs only)."""
import json
import os
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
RUNNER = ROOT / "workflow" / "scripts" / "run_fracture.py"

# Writes OUT/summary.json (completed, the asked loading.duration) and appends argv to CALLS.
FAKE = """#!/usr/bin/python3
import json, sys
from pathlib import Path
args = sys.argv[1:]
with open(CALLS, "a") as f:
    f.write(json.dumps(args) + "\\n")
if args[:2] == ["run", "--resume"]:
    out = Path(args[2])
    duration = json.loads((out / "checkpoint.json").read_text())["duration"]
    (out / "checkpoint.json").unlink()
else:
    out = Path(args[args.index("--out") + 1])
    sets = [args[i + 1] for i, a in enumerate(args) if a == "--set"]
    duration = [float(s.split("=", 1)[1]) for s in sets if s.startswith("loading.duration=")][0]
    out.mkdir(parents=True, exist_ok=True)
(out / "summary.json").write_text(json.dumps({"completed": True, "loading": {"duration": duration}}))
"""


class RunFracture(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.tmp = Path(self.dir.name)
        self.calls = self.tmp / "calls.jsonl"
        self.exe = self.tmp / "fake fracture"  # a space: the runner must not use a shell
        self.exe.write_text(FAKE.replace("CALLS", repr(str(self.calls))))
        os.chmod(self.exe, 0o755)
        self.out = self.tmp / "run 'a'"

    def tearDown(self):
        self.dir.cleanup()

    def run_runner(self, duration):
        return subprocess.run([sys.executable, str(RUNNER), str(self.exe), "scene.toml", str(self.out),
                               "--set", f"loading.duration={duration}"], capture_output=True, text=True)

    def calls_made(self):
        if not self.calls.exists():
            return []
        return [json.loads(line) for line in self.calls.read_text().splitlines()]

    def duration_done(self):
        return json.loads((self.out / "summary.json").read_text())["loading"]["duration"]

    def test_fresh_run_then_nothing_to_do(self):
        self.assertEqual(self.run_runner(2.0).returncode, 0)
        self.assertEqual(len(self.calls_made()), 1)
        self.assertEqual(self.calls_made()[0][:2], ["run", "scene.toml"])
        self.assertEqual(self.run_runner(2.0).returncode, 0)
        self.assertEqual(len(self.calls_made()), 1)  # completed at that duration: not run again

    def test_another_duration_starts_over(self):
        self.run_runner(2.0)
        (self.out / "stale.txt").write_text("from the 2 s run")
        result = self.run_runner(4.0)
        self.assertEqual(result.returncode, 0)
        self.assertIn("starting over", result.stderr)
        self.assertEqual(len(self.calls_made()), 2)
        self.assertEqual(self.duration_done(), 4.0)
        self.assertFalse((self.out / "stale.txt").exists())

    def test_stopped_run_resumes(self):
        self.out.mkdir()
        (self.out / "checkpoint.json").write_text(json.dumps({"duration": 3.0}))
        self.assertEqual(self.run_runner(3.0).returncode, 0)
        self.assertEqual(self.calls_made(), [["run", "--resume", str(self.out)]])
        self.assertEqual(self.duration_done(), 3.0)


class ForgetStopped(unittest.TestCase):
    """run_fracture.forget_stopped: the summary of a stopped run goes (Snakemake then sees the
    run as missing and resumes it); a completed run, a run without a checkpoint and an
    unreadable summary are left alone."""

    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.root = Path(self.dir.name)
        sys.path.insert(0, str(RUNNER.parent))
        import run_fracture
        self.forget = run_fracture.forget_stopped

    def tearDown(self):
        self.dir.cleanup()

    def run_dir(self, name, summary, checkpoint=True):
        out = self.root / "ens" / name
        out.mkdir(parents=True)
        (out / "summary.json").write_text(summary if isinstance(summary, str) else json.dumps(summary))
        if checkpoint:
            (out / "checkpoint.json").write_text("{}")
        return out

    def test_only_stopped_runs_are_forgotten(self):
        stopped = self.run_dir("member_000", {"completed": False})
        done = self.run_dir("member_001", {"completed": True})
        no_checkpoint = self.run_dir("member_002", {"completed": False}, checkpoint=False)
        unreadable = self.run_dir("member_003", "{not json")
        self.assertEqual(self.forget(self.root), [stopped])
        self.assertFalse((stopped / "summary.json").exists())
        self.assertTrue((stopped / "checkpoint.json").exists())
        for out in (done, no_checkpoint, unreadable):
            self.assertTrue((out / "summary.json").exists(), out)
        self.assertEqual(self.forget(self.root), [])  # nothing left to forget

    def test_a_missing_root_is_no_run(self):
        self.assertEqual(self.forget(self.root / "absent"), [])


if __name__ == "__main__":
    unittest.main()
