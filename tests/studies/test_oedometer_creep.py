#!/usr/bin/python3
"""studies/oedometer_creep.py: where a hold's delayed failure is found, and that the fits stop
before it (a straight line in log t through a collapse is neither the creep nor the rest)."""
import csv
import json
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "studies"))
import oedometer_creep  # noqa: E402


def write_run(run, t, eps, fracture_times, ramp_end):
    run.mkdir(parents=True)
    with open(run / "series.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time [s]", "strain [1]", "broken_fraction [1]"])
        for ti, ei in zip(t, eps):
            w.writerow([ti, ei, 0.0])
    with open(run / "fractures.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time [s]", "broken_fraction [1]"])
        for k, tf in enumerate(fracture_times):
            w.writerow([tf, (k + 1) / 100])
    (run / "summary.json").write_text(json.dumps({
        "completed": True, "particles": 10, "steps": 1000,
        "loading": {"ramp_end_time": ramp_end, "duration": float(t[-1]), "hold_stress": 5e5},
        "event_jump": {"steps_saved": 900, "jumps": 9, "frozen_displacement_bound_m": 1e-9},
        "timing": {"loading_s": 1.0}, "wall_time_s": 1.5,
        "final": {"broken_fraction": len(fracture_times) / 100},
        "fractures": {"count": len(fracture_times)},
        "contact_solver": {"newton_fallback_steps": 0}}))


class DelayedFailure(unittest.TestCase):
    t = np.concatenate([[0.0, 0.1, 0.2], np.arange(0.3, 1000.0, 0.1)])

    def test_a_jump_in_the_hold_is_found_at_its_row(self):
        eps = 1e-3 + 1e-7 * np.log10(np.maximum(self.t, 0.1))  # creep: 1e-7 per decade
        eps[self.t >= 10.8 - 1e-9] += 0.1                       # collapse at 10.8 s
        t_fail, fit_to = oedometer_creep.delayed_failure(self.t, eps, 0.2, 0.01)
        self.assertAlmostEqual(t_fail, 10.8, places=9)
        self.assertAlmostEqual(fit_to, 10.7, places=9)

    def test_a_creeping_hold_has_none_and_is_fitted_to_its_end(self):
        eps = 1e-3 + 1e-7 * np.log10(np.maximum(self.t, 0.1))
        self.assertEqual(oedometer_creep.delayed_failure(self.t, eps, 0.2, 0.01),
                         (None, float(self.t[-1])))

    def test_the_ramp_is_not_a_failure(self):
        eps = np.where(self.t <= 0.2, self.t * 0.5, 0.1)  # strain rate 0.5 /s in the ramp only
        self.assertIsNone(oedometer_creep.delayed_failure(self.t, eps, 0.2, 0.01)[0])


class Chart(unittest.TestCase):
    def test_the_fit_stops_before_the_failure_and_the_table_says_where(self):
        t = np.concatenate([[0.0, 0.1, 0.2], np.arange(0.3, 1000.0, 0.1)])
        slope = 2e-6
        eps = 1e-3 + slope * np.log10(np.maximum(t, 0.1))
        eps[t >= 50.0 - 1e-9] += 0.2
        with tempfile.TemporaryDirectory() as d:
            run, figures = Path(d) / "run", Path(d) / "figures"
            write_run(run, t, eps, [0.15, 5.0, 50.0, 51.0], 0.2)
            subprocess.run([sys.executable, str(ROOT / "studies" / "oedometer_creep.py"),
                            "--runs", str(run), "--figures", str(figures), "--name", "c",
                            "--label", "synthetic"], check=True, capture_output=True)
            table = (figures / "c.md").read_text()
            self.assertTrue((figures / "c.png").stat().st_size > 0)
        self.assertIn("| delayed failure (strain rate above 0.01 /s) | at 50 s:", table)
        row = [r for r in table.splitlines() if r.startswith("| d strain / d log10 t")][0]
        self.assertIn("fit 1 to 49.9 s", row)
        # The creep slope before the failure, not a line through the 0.2 jump.
        self.assertAlmostEqual(float(row.split("|")[2]), slope, delta=1e-3 * slope)


class BadArguments(unittest.TestCase):
    def test_a_failure_rate_or_fit_start_that_is_not_positive_is_refused_naming_the_option(self):
        for option, value in [("--failure-rate", "0"), ("--failure-rate", "-1"),
                              ("--failure-rate", "nan"), ("--failure-rate", "inf"),
                              ("--fit-from", "0"), ("--fit-from", "nan")]:
            with tempfile.TemporaryDirectory() as d:
                r = subprocess.run([sys.executable, str(ROOT / "studies" / "oedometer_creep.py"),
                                    "--runs", str(Path(d) / "none"), "--figures", d, option, value],
                                   capture_output=True, text=True)
                self.assertEqual(r.returncode, 2, (option, value, r.stderr))
                self.assertIn(option, r.stderr)
                self.assertEqual(list(Path(d).iterdir()), [], "nothing written")


if __name__ == "__main__":
    unittest.main()
