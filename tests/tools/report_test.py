"""tools/report.py: the calibration fit recovers a known load scale, says which end fails when
none fits, and the report fills its template from stored results (synthetic ones here, and
the repository's own committed results)."""
import json
import math
import os
import shutil
import sys
import tempfile
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import report  # noqa: E402

K, M = 7.58, 0.232  # the paper's power law at phi 0.10
GAMMAS = [1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0, 1000.0]


def write_point(study, index, gamma, eta, err=0.01, load_scale=1.0, fibers=None, contact=None,
                values=None, dt=1e-4, status="done", coupling=None, label=None):
    """A stored point; its directory named by its sweep label (zip sweeps with labels) or
    else by its shear rate."""
    path = os.path.join(study, "point_%03d_%s" % (index, label or "contact.shear_rate=%g" % gamma))
    os.makedirs(path)
    quantities = {"eta_r": eta, "eta_contact": eta - 1.5, "mu_avg": 0.27 + 1.0 / (1 + gamma),
                  "contacts_per_fiber": 2.0, "N1": 1.0, "N2": -0.2, "max_overlap": 0.01,
                  "end_to_end": 0.99, "orbit_constant": 0.5}
    quantities.update(values or {})
    averages = {name: {"mean": value, "stderr": err, "drifting": False}
                for name, value in quantities.items()}
    parameters = {"contact": {"shear_rate": gamma, "load_scale": load_scale, "roughness": 0.05,
                              "friction_coefficient": 0.5},
                  "fibers": {"volume_fraction": 0.1, "aspect_ratio": 16.0,
                             "bending_rigidity": 0.07},
                  "time": {"dt": dt}}
    if coupling:
        parameters["coupling"] = coupling
    parameters["contact"].update(contact or {})
    parameters["fibers"].update(fibers or {})
    summary = {"status": status, "strain": 30.0, "averaging": {"from": 15.0},
               "wall_seconds": 1800.0,
               "parameters": parameters,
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


class SecondCurve(unittest.TestCase):
    def test_the_curve_in_the_papers_gap_is_fitted_but_does_not_set_the_predictions_c(self):
        # The paper's power law shifted by c0 = 100 in calibration/gap8, nothing in
        # calibration/phi010: its own c is 100, and the predictions' c stays unset.
        with tempfile.TemporaryDirectory() as tmp:
            study = os.path.join(tmp, "results", "calibration", "gap8")
            for i, x in enumerate(GAMMAS):
                write_point(study, i, x, K * (100.0 * x) ** -M)
            r = report.Report(os.path.join(tmp, "results"), os.path.join(ROOT, "docs", "reference"),
                              os.path.join(tmp, "figures"))
            r.calibration("calibration/gap8", "calibration_gap8", primary=False)
            self.assertEqual(r.values["calibration_gap8.c_value"], "100")
            self.assertTrue(r.values["calibration_gap8.fit"].startswith("c = 100 (log10 c = 2"))
            self.assertIsNone(r.fitted_c)
            self.assertIsNone(r.curve)
            self.assertIn("calibration_gap8.png", [name for name, _ in r.plots])
            self.assertEqual(r.values["calibration.points"] if "calibration.points" in r.values
                             else None, None)

    def test_the_8_l_gaps_findings_read_its_own_calibration_curve(self):
        # eta_r = K (100 Gamma)^-M and mu_avg = 0.27 + 1 / (1 + Gamma) fall, end_to_end stays
        # 0.99, in calibration/gap8 only: its findings 1 and 3 say yes, 7 no trend, and the
        # reduced gap's table, with no calibration curve, says not yet run.
        with tempfile.TemporaryDirectory() as tmp:
            study = os.path.join(tmp, "results", "calibration", "gap8")
            for i, x in enumerate(GAMMAS):
                write_point(study, i, x, K * (100.0 * x) ** -M)
            r = new_report(tmp)
            r.build()
            g = report.g
            self.assertEqual(r.found_gap8["1"], "yes at phi 0.10 (calibration): eta_r %s at "
                             "Gamma / c = 0.0001 to %s at 1000" % (g(K * 1e-2 ** -M),
                                                                   g(K * 1e5 ** -M)))
            self.assertEqual(r.found_gap8["3"], "yes at phi 0.10 (calibration): mu_avg %s at "
                             "Gamma / c = 0.0001 to %s at 1000" % (g(0.27 + 1 / (1 + 1e-4)),
                                                                   g(0.27 + 1 / 1001.0)))
            self.assertTrue(r.found_gap8["7"].startswith("no: no significant trend at phi 0.10"))
            for number in ("1", "3", "7"):
                self.assertTrue(r.found_text(number).startswith("not yet run"))
            self.assertIn("| 1 | eta_r falls with Gamma and plateaus | %s |" % r.found_gap8["1"],
                          r.tables["findings_gap8"])
            self.assertIn("| 1 | eta_r falls with Gamma and plateaus | not yet run",
                          r.tables["findings"])


def new_report(tmp):
    return report.Report(os.path.join(tmp, "results"), os.path.join(ROOT, "docs", "reference"),
                         os.path.join(tmp, "figures"), os.environ.get("FIBERSHEAR"))


def needs_fibershear(test):
    return unittest.skipUnless(os.environ.get("FIBERSHEAR"),
                               "FIBERSHEAR (the fibershear executable) not set")(test)


class Trend(unittest.TestCase):
    def test_rises_falls_and_flat(self):
        rising = [(1, (1.0, 0.01, False)), (2, (1.5, 0.01, False)), (3, (1.49, 0.01, False))]
        self.assertTrue(report.trend(rising, +1))  # the last step is back by one error only
        self.assertFalse(report.trend(rising, -1))
        flat = [(1, (1.0, 0.1, False)), (2, (1.1, 0.1, False))]
        self.assertFalse(report.trend(flat, +1))
        self.assertFalse(report.trend(flat, -1))
        against = [(1, (1.0, 0.01, False)), (2, (2.0, 0.01, False)), (3, (1.5, 0.01, False))]
        self.assertFalse(report.trend(against, +1))
        self.assertIsNone(report.trend(rising[:1], +1))


class SeriesMean(unittest.TestCase):
    def test_window_mean_and_batch_error(self):
        # strain 0, 0.1, ..., 20: eta_r 5 before strain 10 (outside the window), then 1, 2,
        # 3, 4, 5 for 20 rows each over the window 10-19.95 (100 rows: five batches of 20).
        # The mean is 3, the error the batch means' standard error, sqrt(2.5 / 5).
        with tempfile.TemporaryDirectory() as tmp:
            rows = ["strain,eta_r"]
            for i in range(201):
                value = 5.0 if i < 100 else 1.0 + (i - 100) // 20
                rows.append("%g,%g" % (i / 10, value))
            with open(os.path.join(tmp, "timeseries.csv"), "w") as f:
                f.write("\n".join(rows) + "\n")
            point = {"path": tmp}
            mean, err, _ = report.series_mean(point, "eta_r", 10.0, 19.95)
            self.assertAlmostEqual(mean, 3.0, places=12)
            self.assertAlmostEqual(err, math.sqrt(2.5 / 5), places=12)
            self.assertIsNone(report.series_mean(point, "eta_r", 30.0, 40.0))
            self.assertIsNone(report.series_mean(point, "mu_avg", 10.0, 20.0))


class BatchDrift(unittest.TestCase):
    def write(self, tmp, values):
        rows = ["strain,eta_r"] + ["%g,%r" % (15.0 + 0.1 * i, v) for i, v in enumerate(values)]
        with open(os.path.join(tmp, "timeseries.csv"), "w") as f:
            f.write("\n".join(rows) + "\n")
        return {"path": tmp, "summary": {"averaging": {"from": 15.0},
                                         "strain": 15.0 + 0.1 * (len(values) - 1)}}

    def test_a_ramp_drifts_and_an_alternation_does_not(self):
        with tempfile.TemporaryDirectory() as tmp:
            # Five batches of 30 rows: a ramp with a small alternation on it has batch means
            # almost on a line (t in the hundreds); the alternation alone has equal batch
            # means, slope 0.
            ramp = [1.0 + 0.01 * i + (0.001 if i % 2 else -0.001) for i in range(150)]
            t, drifting = report.batch_drift(self.write(tmp, ramp))
            self.assertTrue(drifting)
            self.assertGreater(t, report.T_01[2])
            flat = [2.0 + (0.5 if i % 2 else -0.5) for i in range(150)]
            t, drifting = report.batch_drift(self.write(tmp, flat))
            self.assertFalse(drifting)
            self.assertEqual(t, 0.0)
            # Batch means 1, 2, 1, 2, 1: no trend beyond the critical t of 3 dof.
            zigzag = [1.0 + (b % 2) for b in range(5) for _ in range(30)]
            self.assertFalse(report.batch_drift(self.write(tmp, zigzag))[1])
            self.assertIsNone(report.batch_drift(self.write(tmp, [1.0] * 9)))


PAPER_LAWS = ((0.05, 2.86, 0.156), (0.15, 26.47, 0.381))  # (phi, k, m) beside phi 0.10's


def write_power_law_study(tmp, study, calibration, c, laws=PAPER_LAWS):
    """A shear-rate study at load scale c whose points follow the power laws `laws` (the
    paper's at phi 0.05 and 0.15) exactly over Gamma 1-1000, and its calibration curve: the
    paper's phi 0.10 law shifted by c."""
    i = 0
    for phi, k, m in laws:
        for gamma in (1.0, 10.0, 100.0, 1000.0):
            write_point(os.path.join(tmp, "results", study), i, gamma, k * gamma ** -m, err=1e-4,
                        load_scale=c, fibers={"volume_fraction": phi})
            i += 1
    for j, x in enumerate(GAMMAS):
        write_point(os.path.join(tmp, "results", calibration), j, x, K * (c * x) ** -M, err=1e-4)


class Studies(unittest.TestCase):
    @needs_fibershear
    def test_shear_rate_fits_recover_exact_power_laws(self):
        # Exact power laws at phi 0.05 and 0.15 with the paper's k and m; the phi 0.10 group
        # comes from the calibration curve read at Gamma = c (Gamma / c).
        with tempfile.TemporaryDirectory() as tmp:
            write_power_law_study(tmp, "prediction/shear_rate", "calibration/phi010", 100.0)
            r = new_report(tmp)
            r.build()
            for phi, k, m in ((0.05, 2.86, 0.156), (0.10, K, M), (0.15, 26.47, 0.381)):
                fit = r.state["shear_rate"][1][(100.0, phi)]
                self.assertAlmostEqual(fit["k"][0] / k, 1.0, places=5)
                self.assertAlmostEqual(fit["m"][0], m, places=6)
            # phi 0.10 at c = 100: Gamma/c 0.01, 0.1, 1, 10 fall in the window.
            self.assertEqual(r.state["shear_rate"][1][(100.0, 0.1)]["points"], 4)
            self.assertTrue(r.found_text("2").startswith("yes at c = 100"))
            self.assertIn("shear_rate.png", [name for name, _ in r.plots])

    @needs_fibershear
    def test_the_8_l_gaps_shear_rate_study_is_fitted_apart_from_the_reduced_gaps(self):
        # Exact power laws in gap8/shear_rate at c = 300 and the 8 L calibration curve shifted by
        # 300; the reduced gap's study is empty. The 8 L fits recover the laws, phi 0.10 from
        # the 8 L curve, and the findings (the reduced gap's fits) see none of them.
        with tempfile.TemporaryDirectory() as tmp:
            write_power_law_study(tmp, "gap8/shear_rate", "calibration/gap8", 300.0)
            r = new_report(tmp)
            r.build()
            self.assertEqual(r.state["shear_rate"], ({}, {}))
            self.assertEqual(r.values["shear_rate.points"], "0")
            self.assertEqual(r.values["shear_rate_gap8.points"], "8")
            table = r.tables["shear_rate_gap8_fits"]
            for k, m in (("2.86", "0.156"), ("7.58", "0.232"), ("26.5", "0.381")):
                self.assertRegex(table, r"\| %s \+- [^|]* \| %s \+- " % (k, m))
            # phi 0.10 at c = 300: Gamma / c from 1/300 to 1000/300 holds 1e-2, 1e-1 and 1.
            self.assertIn("| 300 | 0.1 | 3 |", table)
            self.assertIn("| gap8 |", r.tables["shear_rate_gap8"])
            self.assertIn("shear_rate_gap8.png", [name for name, _ in r.plots])
            # Finding 2 in the 8 L table: k and m rise with phi; the reduced table has no fit.
            self.assertEqual(r.found_gap8["2"], "yes at c = 300 (phi 0.05: k 2.86, m 0.156, "
                             "phi 0.1: k 7.58, m 0.232, phi 0.15: k 26.5, m 0.381)")
            self.assertTrue(r.found_text("2").startswith("not yet run"))

    @needs_fibershear
    def test_the_8_l_gaps_finding_2_says_which_exponent_does_not_rise(self):
        # In gap8/shear_rate, m at phi 0.15 (0.1) below phi 0.10's (the calibration's 0.232):
        # k rises, m does not.
        with tempfile.TemporaryDirectory() as tmp:
            write_power_law_study(tmp, "gap8/shear_rate", "calibration/gap8", 300.0,
                                  laws=((0.05, 2.86, 0.156), (0.15, 26.47, 0.1)))
            r = new_report(tmp)
            r.build()
            self.assertEqual(r.found_gap8["2"], "k rises, m does not rise at c = 300 (phi "
                             "0.05: k 2.86, m 0.156, phi 0.1: k 7.58, m 0.232, phi 0.15: k 26.5, "
                             "m 0.1)")

    @needs_fibershear
    def test_volume_fraction_fits_and_their_findings(self):
        # Exact Maron-Pierce laws (beta = 1) with the paper's alpha and phi_m at AR 10 and 16.
        with tempfile.TemporaryDirectory() as tmp:
            study = os.path.join(tmp, "results", "prediction", "volume_fraction")
            i = 0
            for ar, alpha, phi_m, phis in ((10, 1.54, 0.47, (0.1, 0.2, 0.3)),
                                           (16, 4.42, 0.22, (0.05, 0.1, 0.15, 0.2))):
                for phi in phis:
                    eta = alpha / (1 - phi / phi_m)
                    write_point(study, i, 10.0, eta, err=1e-4,
                                fibers={"aspect_ratio": float(ar), "volume_fraction": phi},
                                values={"eta_contact": 0.6 * (eta - 1),
                                        "contacts_per_fiber": 10 * phi})
                    i += 1
            r = new_report(tmp)
            r.build()
            fits = r.state["volume_fraction"][1]
            self.assertAlmostEqual(fits[10][0]["phi_m"][0], 0.47, places=5)
            self.assertAlmostEqual(fits[16][0]["alpha"][0], 4.42, places=4)
            self.assertAlmostEqual(fits[16][1]["beta"][0], 1.0, places=4)  # beta free
            self.assertIsNone(fits[10][1])  # three points: beta not free
            self.assertTrue(r.found_text("9").startswith("yes: phi_m 0.47, 0.22"))
            self.assertTrue(r.found_text("6").startswith("yes"))
            self.assertTrue(r.found_text("5").startswith("yes: the contact part is 60-60 %"))
            self.assertIn("within 0 %", r.found_text("14"))

    @needs_fibershear
    def test_the_8_l_gaps_volume_fraction_study_is_fitted_apart_from_the_reduced_gaps(self):
        # Exact Maron-Pierce laws (beta = 1) in gap8/volume_fraction, alpha 1.6, phi_m 0.5 at
        # AR 10 and alpha 4, phi_m 0.25 at AR 16 (not the paper's 1.54, 0.47 and 4.42, 0.22),
        # each point at the dt and sub-steps of the study file, its contacts per fiber 10 phi,
        # its contact part 0.6 (eta_r - 1) and its orbit constant rising with phi at AR 16
        # only; the reduced gap's study is empty. The 8 L fits recover both laws, the 8 L
        # findings read them, and the reduced gap's findings see none of them.
        with tempfile.TemporaryDirectory() as tmp:
            study = os.path.join(tmp, "results", "gap8", "volume_fraction")
            i = 0
            for ar, alpha, phi_m, cases in (
                    (16, 4.0, 0.25, ((0.05, 3e-4, 6), (0.10, 3e-4, 6), (0.15, 2e-4, 4),
                                     (0.20, 1e-4, 2))),
                    (10, 1.6, 0.5, ((0.10, 3e-4, 6), (0.18, 1e-4, 2), (0.24, 1e-4, 2),
                                    (0.30, 1e-4, 2)))):
                for phi, dt, m in cases:
                    write_point(study, i, 10.0, alpha / (1 - phi / phi_m), err=1e-4,
                                load_scale=4770.0, dt=dt, coupling={"substeps": m},
                                label="AR%d_phi%03d" % (ar, round(100 * phi)),
                                fibers={"aspect_ratio": float(ar), "volume_fraction": phi},
                                values={"contacts_per_fiber": 10 * phi,
                                        "eta_contact": 0.6 * (alpha / (1 - phi / phi_m) - 1),
                                        "orbit_constant": 0.5 + (phi if ar == 16 else -phi)})
                    i += 1
            r = new_report(tmp)
            r.build()
            groups, fits = r.state["volume_fraction_gap8"]
            for ar, alpha, phi_m in ((10, 1.6, 0.5), (16, 4.0, 0.25)):
                self.assertAlmostEqual(fits[ar][0]["phi_m"][0], phi_m, places=5)
                self.assertAlmostEqual(fits[ar][0]["alpha"][0], alpha, places=4)
                self.assertAlmostEqual(fits[ar][1]["beta"][0], 1.0, places=4)  # beta free
                self.assertEqual(len(groups[ar]), 4)
            table = r.tables["volume_fraction_gap8_fits"]
            self.assertRegex(table, r"\| 10 \| 4 \| 0.1-0.3 \| 1.6 \+- [^|]* \| 0.5 \+- [^|]* \|"
                                    r".* \| 1.54 \| 0.47 \|")
            self.assertRegex(table, r"\| 16 \| 4 \| 0.05-0.2 \| 4 \+- [^|]* \| 0.25 \+- ")
            self.assertEqual(r.values["volume_fraction_gap8.points"], "8")
            self.assertEqual(r.values["volume_fraction_gap8.core_hours"],
                             report.g(8 * 1900 / 3600.0, 2))
            self.assertIn("volume_fraction_gap8.png", [name for name, _ in r.plots])
            self.assertIn("figures/volume_fraction_gap8.png",
                          r.values["volume_fraction_gap8.figure"])
            # The reduced gap's keys, table, figure and the findings' state: untouched.
            self.assertEqual(r.values["volume_fraction.points"], "0")
            self.assertEqual(r.values["volume_fraction.core_hours"], "0")
            self.assertEqual(r.tables["volume_fraction"], "(no finished point yet)")
            self.assertEqual(r.tables["volume_fraction_fits"], "(no fit yet)")
            self.assertEqual(r.values["volume_fraction.figure"], "")
            self.assertNotIn("volume_fraction.png", [name for name, _ in r.plots])
            self.assertEqual(r.state["volume_fraction"], ({}, {}))
            for number in ("5", "6", "8", "9", "14"):
                self.assertTrue(r.found_text(number).startswith("not yet run"))
            found = r.found_gap8
            self.assertEqual(found["6"], "yes: contacts per fiber rises with phi at every AR "
                                         "tested (10, 16)")
            self.assertEqual(found["8"], "partly: the orbit constant rises with phi at AR 16 of "
                                         "the AR tested (10, 16)")
            self.assertEqual(found["9"], "yes: phi_m 0.5, 0.25 at AR 10, 16")
            # Seven points above phi 0.05; no shear-rate fit, so no calibrated c to name.
            self.assertTrue(found["5"].startswith("yes: the contact part is 60-60 % of eta_r - 1 "
                                                  "at phi > 0.05 (7 points"))
            self.assertIn("within 0 %", found["14"])

    def test_the_8_l_gaps_volume_fraction_shows_each_points_own_step(self):
        # AR 12 at phi 0.10 (dt 3e-4 in 6 sub-steps) and 0.15 (2e-4 in 4) finished, 0.25
        # (1e-4 in 2) stopped: the columns dt and sub-steps are each point's own, and so is
        # the stopped point's count; the reduced gap's one point stays in its own table. Two
        # points per AR at most: no fit, no executable needed.
        with tempfile.TemporaryDirectory() as tmp:
            study = os.path.join(tmp, "results", "gap8", "volume_fraction")
            for i, (phi, dt, m, status) in enumerate(((0.10, 3e-4, 6, "done"),
                                                      (0.15, 2e-4, 4, "done"),
                                                      (0.25, 1e-4, 2, "instability"))):
                write_point(study, i, 10.0, 3.0 + 10 * phi, dt=dt, coupling={"substeps": m},
                            status=status, label="AR12_phi%03d" % round(100 * phi),
                            fibers={"aspect_ratio": 12.0, "volume_fraction": phi})
            write_point(os.path.join(tmp, "results", "prediction", "volume_fraction"), 0, 10.0,
                        2.0, fibers={"aspect_ratio": 12.0, "volume_fraction": 0.1})
            r = new_report(tmp)
            r.build()
            table = r.tables["volume_fraction_gap8"]
            self.assertIn("| AR | phi | dt | sub-steps | eta_r |", table)
            self.assertIn("| 12 | 0.1 | 0.0003 | 6 | 4 +- 0.01 |", table)
            self.assertIn("| 12 | 0.15 | 0.0002 | 4 | 4.5 +- 0.01 |", table)
            self.assertEqual(len(table.split("\n")), 4)
            self.assertIn("AR 12, phi 0.25, 2 sub-steps: stopped at strain 30",
                          r.values["volume_fraction_gap8.stopped"])
            self.assertEqual(r.values["volume_fraction.stopped"],
                             "No point stopped on an instability.")
            self.assertNotIn("volume_fraction_gap8.substep_points", r.values)
            # The reduced gap's one point: in its own table, without the dt column.
            table = r.tables["volume_fraction"]
            self.assertIn("| AR | phi | sub-steps | eta_r |", table)
            self.assertIn("| 12 | 0.1 | 1 | 2 +- 0.01 |", table)
            self.assertEqual(len(table.split("\n")), 3)
            self.assertEqual(r.values["volume_fraction.points"], "1")
            self.assertEqual(r.values["volume_fraction_gap8.points"], "2")

    def test_the_8_l_gaps_roughness_and_rigidity_are_reported_apart(self):
        # Points in gap8/roughness and gap8/bending_rigidity only: their own keys count them,
        # the reduced gap's keys and the findings' state see none of them.
        with tempfile.TemporaryDirectory() as tmp:
            for i, eps in enumerate((0.01, 0.10)):
                write_point(os.path.join(tmp, "results", "gap8", "roughness"), i, 10.0,
                            3.0 + 10 * eps, contact={"roughness": eps},
                            fibers={"aspect_ratio": 12.0, "volume_fraction": 0.15})
            for i, b in enumerate((0.005, 0.2)):
                write_point(os.path.join(tmp, "results", "gap8", "bending_rigidity"), i, 10.0,
                            4.0 + b, fibers={"bending_rigidity": b, "volume_fraction": 0.15})
            r = new_report(tmp)
            r.build()
            self.assertEqual(r.values["roughness_gap8.points"], "2")
            self.assertIn("| 0.1 | 0.15 | 10 | 4 +- 0.01 |", r.tables["roughness_gap8"])
            self.assertEqual(r.values["rigidity_gap8.points"], "2")
            self.assertIn("| 10 | 0.2 | 4.2 +- 0.01 |", r.tables["rigidity_gap8"])
            self.assertEqual((r.values["roughness.points"], r.values["rigidity.points"]),
                             ("0", "0"))
            self.assertEqual(r.tables["roughness"], "(no finished point yet)")
            self.assertEqual(r.tables["rigidity"], "(no finished point yet)")
            self.assertEqual((r.state["roughness"], r.state["rigidity"]), (([], {}), []))
            for number in ("10", "11", "12", "13"):
                self.assertTrue(r.found_text(number).startswith("not yet run"))
            # The 8 L table's: eta_r rises with eps_r and B~, N1 (1) and N2 (-0.2) stay put.
            self.assertEqual(r.found_gap8["10"], "eta_r rises with eps_r at Gamma 10, phi 0.15")
            self.assertEqual(r.found_gap8["13"], "N1 does not rise, N2 flat (Gamma 10, phi 0.15)")
            self.assertEqual(r.found_gap8["11"], "eta_r rises with B~ at Gamma 10")
            self.assertEqual(r.found_gap8["12"], "N1 > 0 > N2 with |N2| < |N1| at every point; "
                                                 "N1 does not fall with B~ at Gamma 10")

    def test_sub_stepped_points_join_the_volume_fraction_and_stopped_ones_are_named(self):
        # AR 12: phi 0.10 run both ways, phi 0.15 stopped at dt 1e-4 alone and finished in 2
        # sub-steps. The table shows each case once, the sub-stepped run where there are two.
        with tempfile.TemporaryDirectory() as tmp:
            plain = os.path.join(tmp, "results", "prediction", "volume_fraction")
            stepped = os.path.join(tmp, "results", "prediction", "volume_fraction_substeps")
            write_point(plain, 0, 10.0, 3.0, fibers={"aspect_ratio": 12.0, "volume_fraction": 0.1})
            write_point(plain, 1, 10.0, 4.0, status="instability",
                        fibers={"aspect_ratio": 12.0, "volume_fraction": 0.15})
            write_point(stepped, 0, 10.0, 5.0,
                        fibers={"aspect_ratio": 12.0, "volume_fraction": 0.15})
            write_point(stepped, 1, 10.0, 3.1,
                        fibers={"aspect_ratio": 12.0, "volume_fraction": 0.1})
            r = new_report(tmp)
            r.build()
            table = r.tables["volume_fraction"]
            self.assertIn("| 12 | 0.1 | 2 | 3.1 +- 0.01 |", table)
            self.assertIn("| 12 | 0.15 | 2 | 5 +- 0.01 |", table)
            self.assertNotIn("| 1 | 3 +- 0.01 |", table)
            self.assertEqual(len(r.state["volume_fraction"][0][12]), 2)
            self.assertEqual(r.values["volume_fraction.points"], "1")
            self.assertEqual(r.values["volume_fraction.substep_points"], "2")
            self.assertIn("AR 12, phi 0.15, 1 sub-step: stopped at strain 30",
                          r.values["volume_fraction.stopped"])

    def test_the_core_shear_rate_of_a_profile_and_of_the_column(self):
        # profile.csv of 40 centres in Ly = 2.5: Couette flow gives 1, a plug 0 (its wall
        # layers outside the middle half); the averaged column wins over the profile.
        with tempfile.TemporaryDirectory() as tmp:
            study = os.path.join(tmp, "results", "prediction", "volume_fraction")
            write_point(study, 0, 10.0, 3.0)
            write_point(study, 1, 10.0, 8.0, values={"core_shear_rate": 0.02})
            points = report.read_points(study)
            ys = [(j + 0.5) / 16 for j in range(40)]
            for name, us in (("couette", [y - 1.25 for y in ys]),
                             ("plug", [max(-1.25, min(1.25, 0.1 + 20 * (y - 1.25) *
                                                      (abs(y - 1.25) > 0.7))) for y in ys])):
                with open(os.path.join(points[0]["path"], "profile.csv"), "w") as f:
                    f.write("y,u\n" + "".join("%r,%r\n" % (y, u) for y, u in zip(ys, us)))
                entry, source = report.core_shear(points[0])
                self.assertEqual(source, "end")
                self.assertAlmostEqual(entry[0], 1.0 if name == "couette" else 0.0, places=12)
                self.assertEqual(report.is_plug(points[0]), name == "plug")
            self.assertEqual(report.core_text(points[0]), "0 (end) plug")
            self.assertEqual(report.core_shear(points[1]), ((0.02, 0.01, False), "window"))
            self.assertEqual(report.core_text(points[1]), "0.02 +- 0.01 plug")
            os.remove(os.path.join(points[0]["path"], "profile.csv"))
            self.assertIsNone(report.is_plug(points[0]))
            self.assertEqual(report.core_text(points[0]), "-")

    def test_a_plug_in_a_wider_gap_and_a_flowing_suspension(self):
        # eta_r in proportion to Ly with the core at rest: a plug whose wall layers carry
        # the shear. The same eta_r in every gap with the core sheared: a flow.
        # (Ly / (2 eta_r) = 2.5 / (2 x 7) = 0.18 L in every gap.)
        for core, etas, words in ((0.01, [7.0, 10.5, 14.0], ["plug in every gap",
                                                              "in proportion", "= 0.18 L"]),
                                  (0.95, [3.0, 3.01, 2.99], ["shears in every gap",
                                                              "does not change"])):
            with tempfile.TemporaryDirectory() as tmp:
                study = os.path.join(tmp, "results", "mechanism", "gap")
                for i, (ly, eta) in enumerate(zip([2.5, 3.75, 5.0], etas)):
                    write_point(study, i, 10.0, eta, values={"core_shear_rate": core})
                    path = report.read_points(study)[i]["path"]
                    with open(os.path.join(path, "summary.json")) as f:
                        summary = json.load(f)
                    summary["parameters"]["domain"] = {"size": [2.0, ly, 2.0],
                                                       "cells": [32, int(16 * ly), 32]}
                    summary["fibers"] = {"count": int(200 * ly)}
                    with open(os.path.join(path, "summary.json"), "w") as f:
                        json.dump(summary, f)
                # The first run of the 2.5 L case, in the shear-rate study: set beside it.
                first = os.path.join(tmp, "results", "prediction", "shear_rate")
                write_point(first, 0, 10.0, etas[0] + 0.02)
                path = report.read_points(first)[0]["path"]
                with open(os.path.join(path, "summary.json")) as f:
                    summary = json.load(f)
                summary["parameters"]["domain"] = {"size": [2.0, 2.5, 2.0], "cells": [32, 40, 32]}
                with open(os.path.join(path, "summary.json"), "w") as f:
                    json.dump(summary, f)
                r = new_report(tmp)
                r.gap()
                self.assertEqual(r.values["gap.points"], "3")
                self.assertEqual(r.values["gap.reruns"], "1")
                # 0.02 apart, errors 0.01 each: 1.4 standard errors.
                self.assertIn("| %s +- 0.01 | %s +- 0.01 | 1.4 standard errors |" % (
                    report.g(etas[0] + 0.02), report.g(etas[0])), r.tables["core_reruns"])
                for word in words:
                    self.assertIn(word, r.values["gap.verdict"])
                self.assertIn("| 0.1 | 5 | 1 | 15-30 | 32 x 80 x 32 | 1000 |", r.tables["gap"])
                self.assertIn("At phi 0.1 in 1 sub-step,", r.values["gap.verdict"])
                # Two gaps in 2 fiber sub-steps: the verdict compares those.
                stepped = os.path.join(tmp, "results", "mechanism", "gap_substeps")
                for i, ly in enumerate([2.5, 5.0]):
                    write_point(stepped, i, 10.0, etas[0] * ly / 2.5,
                                values={"core_shear_rate": core})
                    path = report.read_points(stepped)[i]["path"]
                    with open(os.path.join(path, "summary.json")) as f:
                        summary = json.load(f)
                    summary["parameters"]["domain"] = {"size": [2.0, ly, 2.0],
                                                       "cells": [32, int(16 * ly), 32]}
                    summary["parameters"]["coupling"] = {"substeps": 2}
                    summary["parameters"]["walls"] = {"cutoff": 0.15}
                    summary["fibers"] = {"count": int(200 * ly)}
                    with open(os.path.join(path, "summary.json"), "w") as f:
                        json.dump(summary, f)
                r = new_report(tmp)
                r.gap()
                self.assertIn("At phi 0.1 in 2 sub-steps, from a gap of 2.5 L to 5 L", r.values["gap.verdict"])
                if core < 0.5:
                    # The paper's values read as plugs in its 8 L gap: 26.47 at phi 0.15,
                    # Gamma 1 needs layers of 8 / (2 x 26.47) = 0.151 L; the plugs here have
                    # 2.5 / 14 = 5 / 28 = 0.179 L, so 0.151 is 15 % thinner.
                    text = r.values["gap.paper"]
                    self.assertIn("phi 0.15: 0.15 L at Gamma 1, 0.36 L at Gamma 10", text)
                    self.assertIn("layers of 0.151 L", text)
                    self.assertIn("(0.15 L, walls.cutoff), and 15 % thinner", text)
                else:
                    self.assertEqual(r.values["gap.paper"], "")
                self.assertEqual(r.values["gap.points"], "5")

    def test_the_papers_gap_frees_the_reduced_gaps_plug(self):
        # phi 0.10, Gamma 10, c 2380: a plug in the reduced gap (mechanism/core, 1 sub-step)
        # and a flow in the 8 L gap (mechanism/gap_phi010, 2 sub-steps), where eta_r 3.7 is
        # the suspension's, 17 % below the paper's 7.58 x 10^-0.232 = 4.44.
        with tempfile.TemporaryDirectory() as tmp:
            for name, ly, eta, core, m in (("core", 2.5, 4.25, 0.45, 1),
                                           ("gap_phi010", 8.0, 3.7, 0.88, 2)):
                study = os.path.join(tmp, "results", "mechanism", name)
                write_point(study, 0, 10.0, eta, load_scale=2380.0,
                            values={"core_shear_rate": core})
                path = report.read_points(study)[0]["path"]
                with open(os.path.join(path, "summary.json")) as f:
                    summary = json.load(f)
                summary["parameters"]["domain"] = {"size": [2.0, ly, 2.0],
                                                   "cells": [32, int(16 * ly), 32]}
                summary["parameters"]["coupling"] = {"substeps": m}
                summary["fibers"] = {"count": int(130 * ly)}
                with open(os.path.join(path, "summary.json"), "w") as f:
                    json.dump(summary, f)
            r = new_report(tmp)
            r.gap()
            text = r.values["gap.verdict"]
            self.assertIn("At phi 0.1 in 1 and 2 sub-steps, from a gap of 2.5 L to 8 L", text)
            self.assertIn("The plug is in some gaps only (2.5 L: plug, 8 L: flows).", text)
            self.assertIn("eta_r = 3.7 +- 0.01 is a viscosity of the suspension; the paper's "
                          "power law gives 4.44 at phi 0.1, Gamma 10 (-17 %).", text)

    def test_a_plug_that_the_wide_box_keeps_and_one_it_lets_flow(self):
        # phi 0.15: a plug in 2 and in 4 L of width with eta_r 0.06 apart (errors 0.01 each:
        # 4.2 standard errors, +1 %): the gap's plug. phi 0.10: the narrow box's plug (core
        # 0.45) flows in the wide box (core 0.8): the periodic images' plug.
        def shape(study, i, size, substeps, count):
            path = report.read_points(study)[i]["path"]
            with open(os.path.join(path, "summary.json")) as f:
                summary = json.load(f)
            summary["parameters"]["domain"] = {"size": size,
                                               "cells": [int(16 * x) for x in size]}
            summary["parameters"]["coupling"] = {"substeps": substeps}
            summary["fibers"] = {"count": count}
            with open(os.path.join(path, "summary.json"), "w") as f:
                json.dump(summary, f)
        with tempfile.TemporaryDirectory() as tmp:
            results = os.path.join(tmp, "results", "mechanism")
            narrow15 = os.path.join(results, "gap_substeps")
            write_point(narrow15, 0, 10.0, 7.94, load_scale=2380.0,
                        fibers={"volume_fraction": 0.15}, values={"core_shear_rate": 0.003})
            shape(narrow15, 0, [2.0, 2.5, 2.0], 2, 489)
            narrow10 = os.path.join(results, "core")
            write_point(narrow10, 0, 10.0, 4.25, load_scale=2380.0,
                        values={"core_shear_rate": 0.45})
            shape(narrow10, 0, [2.0, 2.5, 2.0], 1, 326)
            wide = os.path.join(results, "box")
            write_point(wide, 0, 10.0, 3.5, load_scale=2380.0, values={"core_shear_rate": 0.8})
            shape(wide, 0, [4.0, 2.5, 4.0], 2, 1304)
            write_point(wide, 1, 10.0, 8.0, load_scale=2380.0,
                        fibers={"volume_fraction": 0.15}, values={"core_shear_rate": 0.01})
            shape(wide, 1, [4.0, 2.5, 4.0], 2, 1956)
            r = new_report(tmp)
            r.box()
            self.assertEqual(r.values["width.points"], "2")
            table = r.tables["box_width"]
            self.assertIn("| 0.15 | 2 x 2.5 x 2 | 489 | 2 | 7.94 +- 0.01 |", table)
            self.assertIn("| 0.15 | 4 x 2.5 x 4 | 1956 | 2 | 8 +- 0.01 |", table)
            self.assertIn("| 0.1 | 2 x 2.5 x 2 | 326 | 1 | 4.25 +- 0.01 |", table)
            verdict = r.values["width.verdict"]
            self.assertIn("At phi 0.1 the narrow box's plug flows in the wide one", verdict)
            self.assertIn("At phi 0.15 the middle of the gap is a plug in both widths", verdict)
            self.assertIn("(4.2 standard errors apart, +1 %)", verdict)
            # A wide box whose middle shears at 0.6 only: above the plug's 0.5, but not free.
            path = report.read_points(wide)[0]["path"]
            with open(os.path.join(path, "summary.json")) as f:
                summary = json.load(f)
            summary["averages"]["core_shear_rate"]["mean"] = 0.6
            with open(os.path.join(path, "summary.json"), "w") as f:
                json.dump(summary, f)
            r = new_report(tmp)
            r.box()
            self.assertIn("At phi 0.1 the middle of the gap shears a little faster in the wide "
                          "box than in the narrow one (core shear rate 0.6 +- 0.01 against "
                          "0.45 +- 0.01)", r.values["width.verdict"])
            # Without the narrow runs there is nothing to compare.
            r = report.Report(os.path.join(tmp, "results"), os.path.join(ROOT, "docs",
                                                                         "reference"),
                              os.path.join(tmp, "figures"))
            for name in ("gap_substeps", "core"):
                for root, dirs, files in os.walk(os.path.join(results, name), topdown=False):
                    for f in files:
                        os.remove(os.path.join(root, f))
                    os.rmdir(root)
            r.box()
            self.assertIn("No case has finished in both widths", r.values["width.verdict"])

    def test_maxwell_count_of_the_contacts_beside_the_core_shear_rate(self):
        # z (3 - 2 s) / 10: 5 contacts, 10 % sliding: 1.4 (a plug); 2 contacts, 90 % sliding:
        # 0.24 (flows); 4 contacts, none sliding: 1.2, but flows: named as the exception. The
        # same averages in a second study count once.
        with tempfile.TemporaryDirectory() as tmp:
            study = os.path.join(tmp, "results", "prediction", "volume_fraction")
            for i, (z, s, core) in enumerate(((5.0, 0.1, 0.01), (2.0, 0.9, 0.9),
                                              (4.0, 0.0, 0.7))):
                write_point(study, i, 10.0, 3.0, values={"contacts_per_fiber": z,
                                                          "sliding_fraction": s,
                                                          "core_shear_rate": core})
                path = report.read_points(study)[i]["path"]
                with open(os.path.join(path, "summary.json")) as f:
                    summary = json.load(f)
                summary["parameters"]["domain"] = {"size": [2.0, 2.5, 2.0]}
                with open(os.path.join(path, "summary.json"), "w") as f:
                    json.dump(summary, f)
            open(os.path.join(study, "sweep.toml"), "w").close()  # what marks a study
            self.assertAlmostEqual(report.constraint_ratio(report.read_points(study)[0]), 1.4,
                                   places=12)
            copy = os.path.join(tmp, "results", "prediction", "roughness")
            shutil.copytree(study, copy)
            r = new_report(tmp)
            r.contact_count()
            self.assertEqual(r.tables["contact_count"].count("| 1.4 |"), 1)
            text = r.values["gap.count"]
            self.assertIn("Of the 1 plugs, 1 have a ratio of 1 or more; of the 2 points that "
                          "are not plugs, 1 a ratio below 1.", text)
            # Its core shear rate, 0.7, is above a plug's 0.5 but below 0.75: "in part".
            self.assertIn("The exceptions: AR 16, phi 0.1, Gamma 10, c 1, 2x2.5x2 (1.2, shears "
                          "in part).",
                          text)

    def test_sub_steps_in_the_papers_gap_against_two_sub_steps(self):
        # (1e-4, 2) is the reference of timestep/substeps_gap8; (2e-4, 4) within one error.
        with tempfile.TemporaryDirectory() as tmp:
            study = os.path.join(tmp, "results", "timestep", "substeps_gap8")
            for i, (dt, m, eta) in enumerate(((1e-4, 2, 3.70), (2e-4, 4, 3.71))):
                write_point(study, i, 10.0, eta, dt=dt)
                path = report.read_points(study)[i]["path"]
                with open(os.path.join(path, "summary.json")) as f:
                    summary = json.load(f)
                summary["parameters"]["coupling"] = {"substeps": m}
                summary["parameters"]["time"]["strain"] = 10.0
                with open(os.path.join(path, "summary.json"), "w") as f:
                    json.dump(summary, f)
            r = new_report(tmp)
            r.substeps()
            self.assertIn("| 0.0001 | 2 |", r.tables["substeps_gap8"])
            self.assertIn("| reference |", r.tables["substeps_gap8"])
            self.assertIn("At phi 0.10 in the 8 L gap, dt = 0.0002 in 4 sub-step(s) agrees within "
                          "two standard errors with dt = 1e-4 in 2 sub-steps",
                          r.values["substeps.verdict"])

    def test_constant_friction_is_one_run(self):
        with tempfile.TemporaryDirectory() as tmp:
            study = os.path.join(tmp, "results", "prediction", "friction")
            write_point(study, 0, 1.0, 3.2, contact={"friction": "constant"})
            write_point(study, 1, 1000.0, 3.2, contact={"friction": "constant"})
            r = new_report(tmp)
            r.build()
            self.assertTrue(r.found_text("4").startswith("yes: eta_r 3.2, 3.2"))
        with tempfile.TemporaryDirectory() as tmp:
            study = os.path.join(tmp, "results", "prediction", "friction")
            write_point(study, 0, 1.0, 3.2)
            write_point(study, 1, 1000.0, 3.1)
            r = new_report(tmp)
            r.build()
            self.assertTrue(r.found_text("4").startswith("no"))

    def test_constant_friction_in_the_8_l_gap_beside_its_own_calibration_curve(self):
        # The paper's law shifted by 10 in calibration/phi010 and by 1000 in calibration/gap8;
        # constant-friction points at c = 1000, Gamma 1 and 1000, in both gaps. The
        # load-dependent eta_r at Gamma / c = Gamma / 1000 is K (Gamma / 100)^-M on the reduced
        # curve and K Gamma^-M on the 8 L one. The finding reads the reduced gap's points
        # (equal eta_r), not the 8 L gap's (3.2 and 3.3).
        with tempfile.TemporaryDirectory() as tmp:
            for name, c0 in (("phi010", 10.0), ("gap8", 1000.0)):
                for j, x in enumerate(GAMMAS):
                    write_point(os.path.join(tmp, "results", "calibration", name), j, x,
                                K * (c0 * x) ** -M)
            for study, etas in (("prediction", (3.2, 3.2)), ("gap8", (3.2, 3.3))):
                for i, (gamma, eta) in enumerate(zip((1.0, 1000.0), etas)):
                    write_point(os.path.join(tmp, "results", study, "friction"), i, gamma, eta,
                                load_scale=1000.0, contact={"friction": "constant"})
            r = new_report(tmp)
            r.build()
            for key, shift in (("friction", 10.0), ("friction_gap8", 1000.0)):
                rows = r.tables[key].split("\n")[2:]
                self.assertEqual(len(rows), 2)
                for row, gamma in zip(rows, (1.0, 1000.0)):
                    self.assertTrue(row.startswith("| %s | 0.5 |" % report.g(gamma)))
                    self.assertIn("| %s | ok |" % report.g(K * (shift * gamma / 1000.0) ** -M),
                                  row)
            self.assertIn("| 1 | 0.5 | 3.2 +- 0.01 |", r.tables["friction_gap8"])
            self.assertIn("| 1000 | 0.5 | 3.3 +- 0.01 |", r.tables["friction_gap8"])
            self.assertEqual(r.values["friction_gap8.points"], "2")
            self.assertEqual(r.values["friction_gap8.core_hours"], report.g(2 * 1900 / 3600.0, 2))
            # The primary curve is still the reduced gap's: the explicit study reads it.
            self.assertAlmostEqual(r.curve_at(1e-3), K * 1e-2 ** -M, places=9)
            self.assertAlmostEqual(r.curve_at(1e-3, "calibration/gap8"), K, places=9)
            self.assertEqual([os.path.relpath(p["path"], os.path.join(tmp, "results"))
                              for p in r.state["friction"]],
                             ["prediction/friction/point_000_contact.shear_rate=1",
                              "prediction/friction/point_001_contact.shear_rate=1000"])
            self.assertTrue(r.found_text("4").startswith("yes: eta_r 3.2, 3.2"))
            self.assertEqual(r.found_gap8["4"], "no: eta_r 3.2, 3.3 at Gamma 1, 1000 (relative "
                                                "spread %s)" % report.g(3.3 / 3.2 - 1, 2))

    def test_explicit_coupling_beside_the_implicit_curve(self):
        with tempfile.TemporaryDirectory() as tmp:
            cal = os.path.join(tmp, "results", "calibration", "phi010")
            for j, x in enumerate(GAMMAS):
                write_point(cal, j, x, K * (100.0 * x) ** -M)
            study = os.path.join(tmp, "results", "calibration", "explicit")
            # Twice the implicit eta_r at Gamma 1, the same at 1000.
            write_point(study, 0, 1.0, 2 * K * 1.0 ** -M, load_scale=100.0)
            write_point(study, 1, 1000.0, K * 1000.0 ** -M, load_scale=100.0)
            r = new_report(tmp)
            r.build()
            verdict = r.values["explicit.verdict"]
            self.assertIn("falls by a factor of %s, against %s" % (
                report.g(2 * 1000.0 ** M), report.g(1000.0 ** M)), verdict)
            self.assertIn("1-2 times the implicit", verdict)

    def test_explicit_coupling_in_the_8_l_gap_beside_each_implicit_case(self):
        # phi 0.10 beside the 8 L calibration curve (the paper's law shifted by 1000), phi 0.05
        # beside the shear-rate study's implicit points; the reduced curve is not read.
        with tempfile.TemporaryDirectory() as tmp:
            for name, c0 in (("phi010", 10.0), ("gap8", 1000.0)):
                for j, x in enumerate(GAMMAS):
                    write_point(os.path.join(tmp, "results", "calibration", name), j, x,
                                K * (c0 * x) ** -M)
            shear = os.path.join(tmp, "results", "gap8", "shear_rate")
            write_point(shear, 0, 1.0, 1.6, load_scale=1000.0, fibers={"volume_fraction": 0.05},
                        label="phi005_G1")
            write_point(shear, 1, 1000.0, 1.2, load_scale=1000.0,
                        fibers={"volume_fraction": 0.05}, label="phi005_G1000")
            study = os.path.join(tmp, "results", "calibration", "gap8_explicit")
            write_point(study, 0, 1000.0, 1.08, load_scale=1000.0,
                        fibers={"volume_fraction": 0.05}, label="phi005_G1000")
            write_point(study, 1, 1.0, 1.6, load_scale=1000.0, fibers={"volume_fraction": 0.05},
                        label="phi005_G1")
            write_point(study, 2, 1000.0, 0.5 * K * 1000.0 ** -M, load_scale=1000.0,
                        label="phi010_G1000")
            r = new_report(tmp)
            r.build()
            rows = r.tables["explicit_gap8"].split("\n")[2:]
            self.assertEqual(len(rows), 3)
            self.assertTrue(rows[0].startswith("| 0.05 | 1 | 1000 | 1.6 +- 0.01 | 1.6 |"))
            self.assertTrue(rows[1].startswith("| 0.05 | 1000 | 1000 | 1.08 +- 0.01 | 1.2 | %s | "
                                               "0.9 |" % report.g(2.86 * 1000.0 ** -0.156)))
            # At Gamma / c = 1 the 8 L curve gives K 1000^-M, the paper's law at Gamma 1000:
            # half of it explicit.
            implicit = K * 1000.0 ** -M
            self.assertTrue(rows[2].startswith("| 0.1 | 1000 | 1000 | %s +- 0.01 | %s | %s | 0.5 |"
                                               % (report.g(0.5 * implicit), report.g(implicit),
                                                  report.g(implicit))))
            verdict = r.values["explicit_gap8.verdict"]
            self.assertIn("At phi 0.05, between Gamma 1 and 1000 the explicit coupling's eta_r "
                          "falls by a factor of %s, against %s with the implicit coupling and %s "
                          "in the paper." % (report.g(1.6 / 1.08), report.g(1.6 / 1.2),
                                             report.g(1000.0 ** 0.156)), verdict)
            self.assertIn("At phi 0.1 the comparison needs both ends", verdict)
            self.assertIn("0.5-1 times the implicit", verdict)
            self.assertEqual(r.values["explicit_gap8.points"], "3")

    def test_time_step_verdict_and_a_stopped_point(self):
        # dt 5e-5 and 1e-4 agree; 2e-4 moves mu_avg by 5 standard errors; 4e-4 went unstable.
        with tempfile.TemporaryDirectory() as tmp:
            study = os.path.join(tmp, "results", "timestep", "dt_warm")
            for i, (dt, mu) in enumerate(((5e-5, 4.0), (1e-4, 4.01), (2e-4, 4.08))):
                write_point(study, i, 0.01, 3.5, dt=dt, values={"mu_avg": mu})
            write_point(study, 3, 0.01, 3.5, dt=4e-4, status="instability")
            r = new_report(tmp)
            r.build()
            self.assertTrue(r.values["time_step.verdict"].startswith(
                "The largest dt whose eta_r, contact part, N1, N2, contacts and mu_avg all agree "
                "with dt / 2 within two standard errors is 0.0001."))
            table = r.tables["time_step"]
            self.assertIn("| 0.0002 |", table)
            self.assertIn("4.9 (mu_avg)", table)
            self.assertIn("| 0.0004 | stopped at strain 30: - |", table)
            self.assertIn("dt = 0.0004 stopped on an instability", r.values["time_step.verdict"])

    def test_a_second_seed_is_set_beside_the_first(self):
        with tempfile.TemporaryDirectory() as tmp:
            first = os.path.join(tmp, "results", "calibration", "phi010")
            write_point(first, 0, 10.0, 1.50, err=0.02, fibers={"seed": 1})
            write_point(first, 1, 100.0, 1.42, err=0.02, fibers={"seed": 1})
            with open(os.path.join(first, "sweep.toml"), "w") as f:
                f.write("# stored sweep\n")
            second = os.path.join(tmp, "results", "calibration", "seed2")
            write_point(second, 0, 10.0, 1.56, err=0.02, fibers={"seed": 2})
            r = new_report(tmp)
            r.build()
            table = r.tables["seeds"]
            # Only the case that matches (Gamma 10), 0.06 / (0.02 sqrt 2) = 2.1 errors apart.
            self.assertEqual(table.count("\n"), 2)
            self.assertIn("| 1 | 2 | 1.5 +- 0.02 | 1.56 +- 0.02 | 2.1 |", table)

    def test_a_second_seed_in_the_8_l_gap_is_set_beside_its_study_point(self):
        with tempfile.TemporaryDirectory() as tmp:
            first = os.path.join(tmp, "results", "gap8", "shear_rate")
            write_point(first, 0, 10.0, 1.49, err=0.02, load_scale=4770.0,
                        fibers={"seed": 1, "volume_fraction": 0.05}, label="phi005_G10")
            with open(os.path.join(first, "sweep.toml"), "w") as f:
                f.write("# stored sweep\n")
            # The same point taken by another study (--reuse): its copy is not a second pair.
            copy = os.path.join(tmp, "results", "gap8", "volume_fraction")
            write_point(copy, 0, 10.0, 1.49, err=0.02, load_scale=4770.0,
                        fibers={"seed": 1, "volume_fraction": 0.05}, label="AR16_phi005")
            with open(os.path.join(copy, "sweep.toml"), "w") as f:
                f.write("# stored sweep\n")
            with open(os.path.join(copy, "point_000_AR16_phi005", "log.txt"), "a") as f:
                f.write("... reused: finished as results/gap8/shear_rate/point_000_phi005_G10\n")
            second = os.path.join(tmp, "results", "gap8", "seeds")
            write_point(second, 0, 10.0, 1.45, err=0.02, load_scale=4770.0,
                        fibers={"seed": 2, "volume_fraction": 0.05}, label="shear_rate_phi005_G10")
            r = new_report(tmp)
            r.build()
            table = r.tables["seeds"]
            self.assertEqual(table.count("\n"), 2)
            self.assertIn("gap8/seeds/point_000_shear_rate_phi005_G10 | 1 | 2 | 1.49 +- 0.02 | "
                          "1.45 +- 0.02 | 1.4 |", table)

    def test_mechanism_places_the_load_dependent_points_on_the_constant_mu_curve(self):
        with tempfile.TemporaryDirectory() as tmp:
            level = os.path.join(tmp, "results", "mechanism", "friction_level")
            # eta_contact = 2 + ln(mu): linear in log mu, so the interpolation is exact.
            for i, mu in enumerate((0.5, 2.0, 8.0)):
                write_point(level, i, 1.0, 4.0, load_scale=2380.0, fibers={"volume_fraction": 0.15},
                            contact={"friction": "constant", "friction_coefficient": mu},
                            values={"eta_contact": 2.0 + math.log(mu),
                                    "friction_ratio": min(mu, 1.5),
                                    "sliding_fraction": 0.5 if mu < 1.5 else 0.01})
            # Frictionless: in the table, off the log axis of the curve.
            write_point(level, 3, 1.0, 3.5, load_scale=2380.0, fibers={"volume_fraction": 0.15},
                        contact={"friction": "constant", "friction_coefficient": 0.0},
                        values={"eta_contact": 0.5, "friction_ratio": 0.0,
                                "sliding_fraction": 0.0})
            sliding = os.path.join(tmp, "results", "mechanism", "sliding")
            write_point(sliding, 0, 1.0, 7.8, load_scale=2380.0, fibers={"volume_fraction": 0.15},
                        values={"mu_load": 4.0, "friction_ratio": 1.6, "eta_contact": 3.3,
                                "sliding_fraction": 0.002})
            write_point(sliding, 1, 1000.0, 1.2, load_scale=2380.0,
                        fibers={"volume_fraction": 0.05},
                        values={"mu_load": 1.2, "friction_ratio": 1.0,
                                "sliding_fraction": 0.69})
            r = new_report(tmp)
            r.build()
            rows = r.tables["mechanism_sliding"].split("\n")[2:]
            self.assertEqual(len(rows), 2)
            # Sorted by phi; friction_ratio / mu_load and the sliding share as percentages.
            self.assertIn("| 0.05 | 2380 | 1000 |", rows[0])
            self.assertIn("| 83 % | 69.0 % |", rows[0])
            self.assertIn("| 40 % | 0.2 % |", rows[1])
            verdict = r.values["mechanism.verdict"]
            self.assertIn("From mu = 0.5 to 8 the contact part grows from %s to %s"
                          % (report.g(2.0 + math.log(0.5)), report.g(2.0 + math.log(8.0))),
                          verdict)
            # mu_load 4 on the curve: 2 + ln 4.
            self.assertIn("At Gamma 1 the contacts could carry mu_load = 4; the constant-mu "
                          "curve gives a contact part of %s there" % report.g(2.0 + math.log(4.0)),
                          verdict)
            self.assertIn("friction_level.png", r.values["mechanism.figure"])
            self.assertEqual(len(r.tables["mechanism_level"].split("\n")), 6)
            self.assertIn("Without friction eta_r is 3.5 +- 0.01 (its contact part 0.5 +- 0.01)",
                          verdict)
            # The paper's phi 0.15 law, 26.47 Gamma^-0.381, at Gamma 100 and 1000.
            self.assertIn("%s at Gamma 100, %s at Gamma 1000" % (
                report.g(26.47 * 100 ** -0.381), report.g(26.47 * 1000 ** -0.381)), verdict)
            # 3.5 lies above the paper's 1.91 at Gamma 1000, not above its 4.58 at Gamma 100.
            self.assertIn("So at Gamma 1000 the paper's eta_r is below this code's frictionless "
                          "suspension", verdict)

    def test_mechanism_compares_gamma_1_and_10_at_each_spring(self):
        with tempfile.TemporaryDirectory() as tmp:
            springs = os.path.join(tmp, "results", "mechanism", "tangential_stiffness")
            for i, (kt, gamma, eta) in enumerate(((2.0 / 7.0, 1.0, 7.8), (2.0 / 7.0, 10.0, 7.8),
                                                  (8.0 / 7.0, 1.0, 9.0), (8.0 / 7.0, 10.0, 8.0))):
                write_point(springs, i, gamma, eta, err=0.1, load_scale=2380.0,
                            contact={"tangential_stiffness": kt},
                            values={"mu_load": 7.0 / gamma, "friction_ratio": 1.5,
                                    "sliding_fraction": 0.01})
            r = new_report(tmp)
            r.build()
            self.assertEqual(len(r.tables["mechanism_spring"].split("\n")), 6)
            verdict = r.values["mechanism.spring_verdict"]
            # 1.0 / (0.1 sqrt 2) = 7.1 errors apart at the stiff spring, none at the default.
            self.assertIn("At k_t / k_n = 0.286, eta_r is 7.8 at Gamma 1 and 7.8 at Gamma 10 "
                          "(+0.0 %, 0 standard errors).", verdict)
            self.assertIn("At k_t / k_n = 1.14, eta_r is 9 at Gamma 1 and 8 at Gamma 10 "
                          "(-11.1 %, 7.1 standard errors).", verdict)
            # The two springs at the same Gamma: 1.2 / (0.1 sqrt 2) = 8.5 errors apart.
            self.assertIn("At Gamma 1 the spring 4 times as stiff gives eta_r 9 against 7.8 "
                          "(8.5 standard errors apart) and a contact part of 7.5 against 6.3, "
                          "with 1.0 % of the contacts sliding against 1.0 %.", verdict)

    def test_a_fit_without_the_executable_is_a_clear_error(self):
        with tempfile.TemporaryDirectory() as tmp:
            study = os.path.join(tmp, "results", "prediction", "shear_rate")
            for i, gamma in enumerate((1.0, 10.0, 100.0)):
                write_point(study, i, gamma, 3.0 * gamma ** -0.2, load_scale=100.0)
            r = report.Report(os.path.join(tmp, "results"),
                              os.path.join(ROOT, "docs", "reference"),
                              os.path.join(tmp, "figures"), None)
            with self.assertRaises(SystemExit) as raised:
                r.build()
            self.assertIn("FIBERSHEAR", str(raised.exception))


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
