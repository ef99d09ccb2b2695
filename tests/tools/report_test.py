"""tools/report.py: the calibration fit recovers a known load scale, says which end fails when
none fits, and the report fills its template from stored results (synthetic ones here, and
the repository's own committed results)."""
import json
import math
import os
import sys
import tempfile
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import report  # noqa: E402

K, M = 7.58, 0.232  # the paper's power law at phi 0.10
GAMMAS = [1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0, 1000.0]


def write_point(study, index, gamma, eta, err=0.01, load_scale=1.0):
    path = os.path.join(study, "point_%03d_contact.shear_rate=%g" % (index, gamma))
    os.makedirs(path)
    averages = {name: {"mean": value, "stderr": err, "drifting": False}
                for name, value in [("eta_r", eta), ("eta_contact", eta - 1.5),
                                    ("mu_avg", 0.27 + 1.0 / (1 + gamma)),
                                    ("contacts_per_fiber", 2.0), ("N1", 1.0), ("N2", -0.2),
                                    ("max_overlap", 0.01), ("end_to_end", 0.99)]}
    summary = {"status": "done", "strain": 30.0, "averaging": {"from": 15.0},
               "wall_seconds": 1800.0,
               "parameters": {"contact": {"shear_rate": gamma, "load_scale": load_scale}},
               "averages": averages,
               "wall_stress_check": {"eta_r": {"mean": eta, "stderr": err},
                                     "wall_minus_reynolds": {"mean": eta, "stderr": err}}}
    with open(os.path.join(path, "summary.json"), "w") as f:
        json.dump(summary, f)
    with open(os.path.join(path, "log.txt"), "w") as f:
        f.write("... done: 150000 steps, strain 15, 900 s in all\n")
        f.write("... done: 300000 steps, strain 30, 1000 s in all\n")


class Fit(unittest.TestCase):
    def test_recovers_the_shift_of_an_exact_power_law(self):
        # A curve that is the paper's power law shifted by c0: log-log interpolation of a
        # power law is exact, so the fit must return c0 to the golden search's tolerance.
        for c0 in (3.0, 316.0, 2500.0):
            ys = [K * (c0 * x) ** -M for x in GAMMAS]
            c, cost = report.fit_load_scale(GAMMAS, ys, K, M)
            self.assertAlmostEqual(math.log(c), math.log(c0), places=6)
            self.assertLess(cost, 1e-12)

    def test_window_outside_the_curve_gives_no_fit(self):
        self.assertIsNone(report.fit_load_scale([1.0, 10.0], [2.0, 1.9], K, M))
        # Exactly the window's three decades: c is pinned, not fitted.
        self.assertIsNone(report.fit_load_scale([1e-4, 1e-3, 1e-2, 1e-1], [6, 5, 3.5, 2.3], K, M))
        self.assertIsNotNone(report.fit_load_scale([1e-4, 1e-2, 1.0], [6, 3.5, 2.3], K, M))

    def test_the_fit_says_which_end_fails(self):
        # A curve with a ceiling at 3 and a floor at 1.9: no shift reaches the paper's 7.58 at
        # Gamma 1 nor its 1.53 at Gamma 1000.
        with tempfile.TemporaryDirectory() as tmp:
            study = os.path.join(tmp, "results", "calibration", "phi010")
            for i, x in enumerate(GAMMAS):
                write_point(study, i, x, 1.9 + 1.1 / (1 + x))
            r = report.Report(os.path.join(tmp, "results"), os.path.join(ROOT, "docs", "reference"),
                              os.path.join(tmp, "figures"))
            r.build()
            verdict = r.values["calibration.verdict"]
            self.assertIn("No c fits", verdict)
            self.assertIn("at Gamma = 1 this code's eta_r", verdict)
            self.assertIn("at Gamma = 1000", verdict)
            # Cost over both attempts: 1900 s.
            self.assertEqual(r.values["calibration.core_hours"], report.g(8 * 1900 / 3600.0, 2))


class Template(unittest.TestCase):
    def test_fills_the_template_from_stored_results(self):
        with tempfile.TemporaryDirectory() as tmp:
            results = os.path.join(tmp, "results")
            study = os.path.join(results, "calibration", "phi010")
            for i, x in enumerate(GAMMAS):
                write_point(study, i, x, K * (100.0 * x) ** -M)
            with open(os.path.join(study, "sweep.toml"), "w") as f:
                f.write("# stored sweep\n")
            out = os.path.join(tmp, "reproduction.md")
            status = report.main(["--results", results, "--out", out,
                                  "--figures", os.path.join(tmp, "figures")])
            self.assertEqual(status, 0)
            with open(out) as f:
                text = f.read()
            self.assertNotIn("{{", text)
            self.assertIn("**c = 100 (log10 c = 2 +-", text)
            self.assertIn("| calibration/phi010 | 8 |", text)
            self.assertIn("One c fits both ends", text)

    def test_committed_report_is_what_the_committed_results_give(self):
        self.assertEqual(report.main(["--check"]), 0)

    def test_unknown_placeholder_is_an_error(self):
        with tempfile.TemporaryDirectory() as tmp:
            template = os.path.join(tmp, "t.md")
            with open(template, "w") as f:
                f.write("{{no.such.value}}\n")
            self.assertEqual(report.main(["--template", template, "--check",
                                          "--out", os.path.join(tmp, "r.md")]), 1)


if __name__ == "__main__":
    unittest.main()
