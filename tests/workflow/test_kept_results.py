#!/usr/bin/python3
"""workflow/scripts/kept_results.py with the real `fracture ensemble`: a small ensemble run,
kept (with each member's cost from the ensemble's record), its run folder deleted, restored, and taken as done by the ensemble command (no member
runs again, the same series byte for byte); a member job restores its member only under the
settings it would run with; the workflow keeps what it ran and restores it after the run folder
is gone, and a kept folder of other settings does not fail the members it has just run; a member that had not completed is neither kept nor
restored, unless parked: a stopped member's run folder parked, unpacked on a new checkout and
resumed there ends with the same bits as the same member resumed where it stopped, and is no
longer parked once kept completed; the workflow parks a member job it stopped and resumes it
after the run folder is gone; a running member is not parked, a parked folder with a path
outside the run folder is refused; `status` says where each member stands (kept, running, stopped
in the run folder or parked, not started) with its simulated time and cost; the ensemble command refuses restored members when it is
asked for other settings; an unreadable record is an error exit naming the file.

    test_kept_results.py FRACTURE_EXE
"""
import fcntl
import gzip
import io
import json
import os
import shutil
import subprocess
import sys
import tarfile
import tempfile
import unittest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "workflow" / "scripts" / "kept_results.py"
SCENE = ROOT / "pipeline" / "scenes" / "oedometer_small.toml"
SETS = ["loading.duration=0.02", "output.pictures=false", "output.frame_interval=0"]
EXE = None


def ensemble(out, sets=SETS, realisations=2):
    args = [EXE, "ensemble", str(SCENE), "--realisations", str(realisations), "--jobs", "2",
            "--out", str(out)]
    for s in sets:
        args += ["--set", s]
    return subprocess.run(args, capture_output=True, text=True)


def kept(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True,
                          text=True)


class KeptResults(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.TemporaryDirectory()
        cls.tmp = Path(cls.dir.name)
        cls.runs = cls.tmp / "runs"
        first = ensemble(cls.runs / "fig" / "a")
        assert first.returncode == 0, first.stderr

    @classmethod
    def tearDownClass(cls):
        cls.dir.cleanup()

    def copy_runs(self):
        runs = Path(tempfile.mkdtemp(dir=self.tmp))
        shutil.copytree(self.runs, runs, dirs_exist_ok=True)
        return runs

    def test_kept_members_are_taken_as_done_and_hold_the_same_series(self):
        runs = self.copy_runs()
        store = runs.parent / (runs.name + "_kept")
        r = kept("save", "--runs", runs, "--kept", store)
        self.assertEqual(r.returncode, 0, r.stderr)
        member = store / "fig" / "a" / "member_000"
        self.assertEqual(gzip.decompress((member / "series.csv.gz").read_bytes()),
                         (runs / "fig" / "a" / "member_000" / "series.csv").read_bytes())
        settings = json.loads((store / "fig" / "a" / "ensemble.json").read_text())
        self.assertEqual(settings["scene"], "pipeline/scenes/oedometer_small.toml")
        self.assertNotIn("members", settings)
        # Each member's cost over its processes, from the ensemble's record.
        record = json.loads((runs / "fig" / "a" / "ensemble.json").read_text())
        for m in record["members"]:
            cost = json.loads((store / "fig" / "a" / m["dir"] / "cost.json").read_text())
            self.assertEqual(cost, {"wall_s": m["wall_s"], "cpu_s": m["cpu_s"]})
            self.assertGreater(cost["wall_s"], 0.0)

        fresh = runs.parent / (runs.name + "_fresh")
        r = kept("restore", "--runs", fresh, "--kept", store)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("2 completed members restored", r.stdout)
        for k in ("000", "001"):
            for f in ("series.csv", "fractures.csv", "summary.json", "run.json"):
                a = runs / "fig" / "a" / f"member_{k}" / f
                if a.exists():
                    self.assertEqual((fresh / "fig" / "a" / f"member_{k}" / f).read_bytes(),
                                     a.read_bytes(), f)
        # The ensemble command finds both members completed: nothing runs, the series stay.
        before = (fresh / "fig" / "a" / "member_001" / "series.csv").stat().st_mtime_ns
        again = ensemble(fresh / "fig" / "a")
        self.assertEqual(again.returncode, 0, again.stderr)
        self.assertNotIn("started", again.stderr)
        record = json.loads((fresh / "fig" / "a" / "ensemble.json").read_text())
        self.assertEqual([m["state"] for m in record["members"]], ["completed", "completed"])
        self.assertEqual((fresh / "fig" / "a" / "member_001" / "series.csv").stat().st_mtime_ns,
                         before)
        # A second restore leaves the completed members alone.
        r = kept("restore", "--runs", fresh, "--kept", store)
        self.assertIn("0 completed members restored", r.stdout)
        # Saved again from the restored folder, whose record measured no cost for them, the
        # kept costs stay.
        costs = [(store / "fig" / "a" / f"member_{k}" / "cost.json").read_bytes()
                 for k in ("000", "001")]
        kept("save", "--runs", fresh, "--kept", store)
        self.assertEqual([(store / "fig" / "a" / f"member_{k}" / "cost.json").read_bytes()
                          for k in ("000", "001")], costs)

        # Asked for other settings, the ensemble command refuses the restored folder by key.
        other = runs.parent / (runs.name + "_other")
        kept("restore", "--runs", other, "--kept", store)
        refused = ensemble(other / "fig" / "a", sets=SETS[:-1] + ["output.frame_interval=0.01"])
        self.assertNotEqual(refused.returncode, 0)
        self.assertIn("overrides", refused.stderr)

    def test_a_member_that_did_not_complete_is_not_kept(self):
        runs = self.copy_runs()
        summary = runs / "fig" / "a" / "member_001" / "summary.json"
        s = json.loads(summary.read_text())
        s["completed"] = False
        summary.write_text(json.dumps(s))
        store = runs.parent / (runs.name + "_kept")
        kept("save", "--runs", runs, "--kept", store)
        self.assertTrue((store / "fig" / "a" / "member_000" / "summary.json").is_file())
        self.assertFalse((store / "fig" / "a" / "member_001").exists())

    def test_restore_leaves_an_ensemble_of_other_settings_alone(self):
        runs = self.copy_runs()
        store = runs.parent / (runs.name + "_kept")
        kept("save", "--runs", runs, "--kept", store)
        target = runs.parent / (runs.name + "_target")
        (target / "fig" / "a").mkdir(parents=True)
        record = json.loads((runs / "fig" / "a" / "ensemble.json").read_text())
        record["first_seed"] = 7
        (target / "fig" / "a" / "ensemble.json").write_text(json.dumps(record))
        r = kept("restore", "--runs", target, "--kept", store)
        self.assertEqual(r.returncode, 0)
        self.assertIn("first_seed differ", r.stderr)
        self.assertFalse((target / "fig" / "a" / "member_000").exists())

    def test_a_member_job_restores_only_under_the_settings_it_would_run_with(self):
        sys.path.insert(0, str(SCRIPT.parent))
        import kept_results
        runs = self.copy_runs()
        store = runs.parent / (runs.name + "_kept")
        kept("save", "--runs", runs, "--kept", store)
        wanted = {"scene": str(SCENE), "overrides": SETS, "realisations": 2, "first_seed": 1,
                  "vary": "sample"}
        fresh = runs.parent / (runs.name + "_fresh")
        for key, other in [("overrides", SETS[:-1]), ("first_seed", 3), ("realisations", 4),
                           ("vary", "perturbation"), ("scene", str(ROOT / "pipeline" / "x.toml"))]:
            self.assertFalse(kept_results.restore_member(fresh, store, "fig/a", 1,
                                                         dict(wanted, **{key: other})), key)
            self.assertFalse((fresh / "fig" / "a" / "member_001").exists(), key)
        self.assertFalse(kept_results.restore_member(fresh, store, "fig/a", 5, wanted))
        self.assertTrue(kept_results.restore_member(fresh, store, "fig/a", 1, wanted))
        self.assertTrue((fresh / "fig" / "a" / "member_001" / "summary.json").is_file())
        self.assertFalse((fresh / "fig" / "a" / "member_000").exists())  # only the one asked
        self.assertFalse(kept_results.restore_member(fresh, store, "fig/a", 1, wanted))  # done

    def test_a_parked_stopped_member_resumes_on_a_new_checkout_to_the_same_bits(self):
        sys.path.insert(0, str(SCRIPT.parent))
        import kept_results
        base = Path(tempfile.mkdtemp(dir=self.tmp))
        sets = SETS + ["output.stop_at_step=20"]
        stopped = ensemble(base / "runs" / "fig" / "s", sets=sets, realisations=1)
        member = base / "runs" / "fig" / "s" / "member_000"
        self.assertEqual(stopped.returncode, 5, stopped.stderr)  # a scheduled stop
        self.assertIn("1 of 1 members stopped before their end", stopped.stderr)
        self.assertFalse(json.loads((member / "summary.json").read_text())["completed"])
        store = base / "kept"

        # A running member (its run.lock held) is not parked.
        fd = os.open(member / "run.lock", os.O_RDONLY)
        fcntl.flock(fd, fcntl.LOCK_EX)
        r = kept("park", "--runs", base / "runs", "--kept", store)
        os.close(fd)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("running (its run.lock is held): not parked", r.stderr)
        self.assertFalse((store / "fig" / "s" / "member_000" / "stopped.tar.xz").exists())

        r = kept("park", "--runs", base / "runs", "--kept", store)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("1 stopped members parked", r.stdout)
        parked = store / "fig" / "s" / "member_000"
        self.assertEqual(json.loads((parked / "stopped.json").read_text()), {"steps": 20})
        self.assertIn("0 stopped members parked", kept("park", "--runs", base / "runs",
                                                       "--kept", store).stdout)  # no further on

        # The twin: resumed where it stopped.
        here = ensemble(base / "runs" / "fig" / "s", sets=sets, realisations=1)
        self.assertEqual(here.returncode, 0, here.stderr)
        # A new checkout: the member job unpacks the parked folder (not completed, so it returns
        # False), and the ensemble command resumes it from step 20.
        fresh = base / "fresh"
        wanted = {"scene": str(SCENE), "overrides": sets, "realisations": 1, "first_seed": 1,
                  "vary": "sample"}
        self.assertFalse(kept_results.restore_member(fresh, store, "fig/s", 0, wanted))
        self.assertEqual(json.loads((fresh / "fig" / "s" / "member_000" / "checkpoint.json")
                                    .read_text())["steps"], 20)
        there = ensemble(fresh / "fig" / "s", sets=sets, realisations=1)
        self.assertEqual(there.returncode, 0, there.stderr)
        resumed = fresh / "fig" / "s" / "member_000"
        self.assertEqual(json.loads((resumed / "summary.json").read_text())["resumed_from_step"],
                         20)
        for f in ("series.csv", "fractures.csv", "fragments.csv"):
            self.assertEqual((resumed / f).read_bytes(), (member / f).read_bytes(), f)
        # Kept completed, the member is no longer parked; a restore then takes it as done.
        self.assertEqual(kept("save", "--runs", fresh, "--kept", store).returncode, 0)
        self.assertTrue((parked / "summary.json").is_file())
        self.assertFalse((parked / "stopped.tar.xz").exists())
        self.assertFalse((parked / "stopped.json").exists())

    def test_status_says_where_each_member_stands_across_runs_and_kept(self):
        base = Path(tempfile.mkdtemp(dir=self.tmp))
        runs, store = base / "runs", base / "kept"
        shutil.copytree(self.runs, runs)
        self.assertEqual(kept("save", "--runs", runs, "--kept", store).returncode, 0)
        shutil.rmtree(runs / "fig" / "a" / "member_001")  # kept only (a new checkout)
        sets = SETS + ["output.stop_at_step=20"]
        self.assertEqual(ensemble(runs / "fig" / "s", sets=sets, realisations=3).returncode, 5)
        shutil.rmtree(runs / "fig" / "s" / "member_002")  # as if never started
        self.assertEqual(kept("park", "--runs", runs, "--kept", store).returncode, 0)
        shutil.rmtree(runs / "fig" / "s" / "member_001")  # parked only
        fd = os.open(runs / "fig" / "s" / "member_000" / "run.lock", os.O_RDONLY)
        fcntl.flock(fd, fcntl.LOCK_EX)  # member 0 is running
        try:
            r = kept("status", "--json", "--runs", runs, "--kept", store)
            text = kept("status", "--runs", runs, "--kept", store)
            group = kept("status", "--json", "--runs", runs, "--kept", store, "fig")
            one = kept("status", "--json", "--runs", runs, "--kept", store, "fig/s")
        finally:
            os.close(fd)
        self.assertEqual(r.returncode, 0, r.stderr)
        report = json.loads(r.stdout)
        # A NAME is an ensemble or a group of them (every ensemble under it).
        self.assertEqual(json.loads(group.stdout), report)
        self.assertEqual(list(json.loads(one.stdout)), ["fig/s"])
        a, s = report["fig/a"], report["fig/s"]
        self.assertEqual((a["realisations"], a["completed"]), (2, 2))
        for m in a["members"]:
            summary = json.loads((store / "fig" / "a" / m["dir"] / "summary.json").read_text())
            cost = json.loads((store / "fig" / "a" / m["dir"] / "cost.json").read_text())
            self.assertEqual((m["state"], m["where"]), ("completed", "kept"))
            self.assertEqual(m["simulated_s"], summary["final"]["time"])
            self.assertEqual(m["cpu_s"], cost["cpu_s"])
            broken = sorted(k for k, c in summary["invariants"]["checks"].items()
                            if not c["held"])
            self.assertEqual(m["invariants_broken"], broken)
        self.assertAlmostEqual(a["cpu_s_completed"], sum(m["cpu_s"] for m in a["members"]))
        self.assertEqual((s["realisations"], s["completed"]), (3, 0))
        running, parked, pending = s["members"]
        series = (runs / "fig" / "s" / "member_000" / "series.csv").read_text().splitlines()
        self.assertEqual((running["state"], running["where"], running["steps"]),
                         ("running", "runs", 20))
        self.assertEqual(running["simulated_s"], float(series[-1].split(",")[0]))
        self.assertGreater(running["cpu_s"], 0.0)
        self.assertEqual((parked["state"], parked["where"], parked["steps"]),
                         ("stopped", "parked", 20))
        self.assertEqual(parked["simulated_s"], running["simulated_s"])  # the same 20 steps
        self.assertEqual(pending["state"], "not started")
        self.assertIsNone(pending["simulated_s"])
        self.assertEqual(text.returncode, 0, text.stderr)
        self.assertIn("fig/s: 0 of 3 completed", text.stdout)
        self.assertIn("member_001  stopped", text.stdout)
        self.assertIn("(step 20)  [parked]", text.stdout)
        self.assertIn("member_002  not started", text.stdout)

    def test_a_parked_folder_with_a_path_outside_the_run_folder_is_refused(self):
        base = Path(tempfile.mkdtemp(dir=self.tmp))
        store = base / "kept"
        shutil.copytree(self.runs, base / "runs")
        kept("save", "--runs", base / "runs", "--kept", store)
        member = store / "fig" / "a" / "member_002"
        member.mkdir()
        buf = io.BytesIO()
        with tarfile.open(fileobj=buf, mode="w:xz") as tar:
            info = tarfile.TarInfo("../../escaped.txt")
            info.size = 2
            tar.addfile(info, io.BytesIO(b"no"))
        (member / "stopped.tar.xz").write_bytes(buf.getvalue())
        (member / "stopped.json").write_text('{"steps": 5}')
        r = kept("restore", "--runs", base / "fresh", "--kept", store)
        self.assertEqual(r.returncode, 1)
        self.assertIn(f"{member / 'stopped.tar.xz'}: entry '../../escaped.txt' is not a file "
                      "inside the run folder", r.stderr)
        self.assertFalse(list(base.rglob("escaped.txt")))

    def workflow(self, work):
        config = [f"exe={EXE}", "kept_ensembles=[smoke]", f"ensemble_runs={work / 'runs'}",
                  f"kept_dir={work / 'kept'}"]
        return subprocess.run(["snakemake", "-s", str(ROOT / "workflow" / "Snakefile"), "-j2",
                               "ensemble_smoke", "--config", *config], cwd=work,
                              capture_output=True, text=True)

    def test_the_workflow_keeps_its_members_and_a_new_checkout_restores_them(self):
        work = Path(tempfile.mkdtemp(dir=self.tmp))

        def workflow():
            return self.workflow(work)

        first = workflow()
        self.assertEqual(first.returncode, 0, first.stderr[-2000:])
        self.assertEqual(first.stderr.count(") started"), 4)
        self.assertEqual(len(list((work / "kept" / "smoke").glob("member_*/summary.json"))), 4)
        shutil.rmtree(work / "runs")  # the new checkout: no run folder
        second = workflow()
        self.assertEqual(second.returncode, 0, second.stderr[-2000:])
        self.assertEqual(second.stderr.count(") started"), 0)
        self.assertEqual(second.stdout.count("completed members restored"), 4)
        record = json.loads((work / "runs" / "smoke.ensemble.json").read_text())
        self.assertEqual([m["state"] for m in record["members"]], ["completed"] * 4)

    def test_the_workflow_parks_a_stopped_member_and_a_new_checkout_resumes_it(self):
        work = Path(tempfile.mkdtemp(dir=self.tmp))
        config = work / "config.yaml"
        config.write_text(json.dumps({  # JSON is YAML
            "exe": EXE, "ensemble_runs": str(work / "runs"), "kept_dir": str(work / "kept"),
            "kept_ensembles": ["stops"],
            "ensembles": {"stops": {"scene": "pipeline/scenes/oedometer_small.toml",
                                    "realisations": 1, "vary": "sample", "first_seed": 1,
                                    "sets": SETS + ["output.stop_at_step=20"]}}}))
        target = str(work / "runs" / "stops" / "member_000" / "summary.json")

        def workflow():
            return subprocess.run(["snakemake", "-s", str(ROOT / "workflow" / "Snakefile"),
                                   "-j1", target, "--configfile", str(config)], cwd=work,
                                  capture_output=True, text=True)

        first = workflow()  # the member stops at step 20: a failed job, its run folder parked
        self.assertNotEqual(first.returncode, 0, first.stderr[-2000:])
        self.assertIn("1 stopped members parked", first.stdout)
        parked = work / "kept" / "stops" / "member_000"
        self.assertEqual(json.loads((parked / "stopped.json").read_text()), {"steps": 20})
        shutil.rmtree(work / "runs")  # the new checkout
        second = workflow()
        self.assertEqual(second.returncode, 0, second.stderr[-2000:])
        self.assertIn("its stopped run unpacked", second.stdout)
        summary = json.loads((work / "runs" / "stops" / "member_000" / "summary.json")
                             .read_text())
        self.assertTrue(summary["completed"])
        self.assertEqual(summary["resumed_from_step"], 20)
        self.assertTrue((parked / "summary.json").is_file())
        self.assertFalse((parked / "stopped.tar.xz").exists())

    def test_kept_members_of_other_settings_do_not_fail_the_members_just_run(self):
        work = Path(tempfile.mkdtemp(dir=self.tmp))
        (work / "kept" / "smoke").mkdir(parents=True)
        (work / "kept" / "smoke" / "ensemble.json").write_text(json.dumps(
            {"format": "fracture ensemble 1", "scene": "pipeline/scenes/oedometer_small.toml",
             "scene_digest": "0", "overrides": [], "realisations": 4, "first_seed": 1,
             "vary": "sample"}))
        r = self.workflow(work)
        self.assertEqual(r.returncode, 0, r.stderr[-2000:])
        self.assertIn("kept members of other settings", r.stderr)
        self.assertEqual(len(list((work / "runs" / "smoke").glob("member_*/summary.json"))), 4)
        self.assertFalse(list((work / "kept" / "smoke").glob("member_*")))

    def test_an_unreadable_record_is_an_error_naming_the_file(self):
        runs = self.copy_runs()
        (runs / "fig" / "a" / "ensemble.json").write_text("{ not json")
        r = kept("save", "--runs", runs, "--kept", runs.parent / "k")
        self.assertEqual(r.returncode, 1)
        self.assertIn(str(runs / "fig" / "a" / "ensemble.json"), r.stderr)
        self.assertIn("is not JSON", r.stderr)

    def test_a_record_without_the_ensemble_keys_is_an_error_naming_them(self):
        runs = self.copy_runs()
        record = runs / "fig" / "a" / "ensemble.json"
        r = json.loads(record.read_text())
        del r["scene_digest"], r["vary"]
        record.write_text(json.dumps(r))
        out = kept("save", "--runs", runs, "--kept", runs.parent / "k")
        self.assertEqual(out.returncode, 1)
        self.assertIn(f"{record}: no scene_digest, vary", out.stderr)
        self.assertFalse((runs.parent / "k").exists())


if __name__ == "__main__":
    EXE = str(Path(sys.argv.pop(1)).resolve())
    unittest.main()
