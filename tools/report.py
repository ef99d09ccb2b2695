#!/usr/bin/env python3
"""The reproduction report, generated from the committed study results.

    tools/report.py [--results results] [--template docs/reproduction.in.md]
                    [--out docs/reproduction.md] [--figures docs/figures] [--check]

Reads every study under RESULTS (one folder per sweep, as `fibershear sweep --results` writes:
POINT/{case.toml,config.toml,log.txt,timeseries.csv,summary.json}), computes the calibration of
the friction load scale and the studies' fits, and fills TEMPLATE: `{{name}}` is a number or a
sentence computed here, `{{table:name}}` a Markdown table. Figures (gnuplot, PNG) go to FIGURES.
No number in the output is typed by hand: they all come from the summaries and from the
paper's reported fits in docs/reference/. A placeholder this script does not know is an error.
--check writes nothing but fails (exit 1) on an unknown placeholder, an unreadable result, or
an OUT that differs from what the results give (a report not regenerated after new results).

The calibration (docs/design.md section 4 point 5): with the rate-independent Hertz
stiffness, Gamma and the load-scale factor c enter only as Gamma / c, so the runs at c = 1 over
Gamma = 1e-4 ... 1e3 are one curve eta_r(Gamma / c). The paper's eta_r = k Gamma^-m at phi 0.10
over Gamma = 1 ... 1000 is compared with that curve read at Gamma / c (monotone cubic interpolation,
PCHIP, of log eta_r in log Gamma), and c is the value that minimises the squared misfit of log eta_r at
Gamma = 1, 10, 100, 1000. Its uncertainty comes from refitting with every point's eta_r drawn
from a normal distribution of its standard error (fixed seed, 400 draws).
Standard library only (plus gnuplot for the figures, skipped with a note when absent).
"""
import argparse
import csv
import json
import math
import os
import random
import re
import shutil
import subprocess
import sys

PAPER_GAMMAS = [1.0, 10.0, 100.0, 1000.0]


# ---------------------------------------------------------------------------------------------
# Reading results


def read_points(study_dir):
    """The finished points of one stored sweep, sorted by directory name."""
    points = []
    if not os.path.isdir(study_dir):
        return points
    for name in sorted(os.listdir(study_dir)):
        path = os.path.join(study_dir, name)
        summary_path = os.path.join(path, "summary.json")
        if not name.startswith("point_") or not os.path.isfile(summary_path):
            continue
        with open(summary_path) as f:
            summary = json.load(f)
        if summary.get("status") != "done":
            continue
        points.append({"dir": name, "path": path, "summary": summary,
                       "core_hours": core_hours(path, summary)})
    return points


def core_hours(point_dir, summary):
    """Hours of one core over every attempt of a point: log.txt has one 'S s in all' line per
    attempt (a sweep point runs on one thread); else summary.json's wall_seconds."""
    total = 0.0
    log = os.path.join(point_dir, "log.txt")
    if os.path.isfile(log):
        with open(log) as f:
            for line in f:
                m = re.search(r"done: .* ([0-9.eE+-]+) s in all", line)
                if m:
                    total += float(m.group(1))
    if total <= 0.0:
        total = summary.get("wall_seconds", 0.0)
    threads = 1
    return total * threads / 3600.0


# Keys added after a point may have run: an older build's summary lacks them, and its run
# had their default.
ADDED_KEY_DEFAULTS = {"contact.load_scale": 1.0}


def param(point, dotted):
    node = point["summary"]["parameters"]
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            if dotted in ADDED_KEY_DEFAULTS:
                return ADDED_KEY_DEFAULTS[dotted]
            raise KeyError("%s: no parameter %s" % (point["dir"], dotted))
        node = node[part]
    return node


def average(point, name):
    """(mean, stderr, drifting) of an averaged column, or None."""
    entry = point["summary"].get("averages", {}).get(name)
    if not isinstance(entry, dict) or entry.get("mean") is None:
        return None
    return entry["mean"], entry.get("stderr") or 0.0, bool(entry.get("drifting"))


def read_reference(path):
    with open(path) as f:
        rows = [line for line in f if not line.startswith("#")]
    return list(csv.DictReader(rows))


# ---------------------------------------------------------------------------------------------
# Calibration


def pchip_slopes(h, delta):
    """Fritsch-Carlson slopes of the monotone piecewise cubic Hermite interpolant (PCHIP)."""
    n = len(delta) + 1
    d = [0.0] * n
    for i in range(1, n - 1):
        if delta[i - 1] * delta[i] > 0:
            w1 = 2 * h[i] + h[i - 1]
            w2 = h[i] + 2 * h[i - 1]
            d[i] = (w1 + w2) / (w1 / delta[i - 1] + w2 / delta[i])
    for end, (i, j) in ((0, (0, 1)), (n - 1, (n - 2, n - 3))):
        if n == 2:
            d[end] = delta[0]
            continue
        hi, hj = h[i], h[j] if j >= 0 else h[i]
        di, dj = delta[i], delta[j]
        slope = ((2 * hi + hj) * di - hi * dj) / (hi + hj)
        if slope * di <= 0:
            slope = 0.0
        elif di * dj <= 0 and abs(slope) > 3 * abs(di):
            slope = 3 * di
        d[end] = slope
    return d


def interpolate_loglog(xs, ys, x):
    """log y against log x by PCHIP (smooth and monotone between the points, so that the
    calibration's misfit has no kinks at the points); None outside [xs[0], xs[-1]]."""
    if x < xs[0] * (1 - 1e-12) or x > xs[-1] * (1 + 1e-12):
        return None
    lx = [math.log(v) for v in xs]
    ly = [math.log(v) for v in ys]
    t = min(max(math.log(x), lx[0]), lx[-1])
    h = [lx[i + 1] - lx[i] for i in range(len(lx) - 1)]
    delta = [(ly[i + 1] - ly[i]) / h[i] for i in range(len(h))]
    d = pchip_slopes(h, delta)
    i = max(k for k in range(len(h)) if lx[k] <= t) if t < lx[-1] else len(h) - 1
    s = (t - lx[i]) / h[i]
    h00 = (1 + 2 * s) * (1 - s) ** 2
    h10 = s * (1 - s) ** 2
    h01 = s * s * (3 - 2 * s)
    h11 = s * s * (s - 1)
    return math.exp(h00 * ly[i] + h10 * h[i] * d[i] + h01 * ly[i + 1] + h11 * h[i] * d[i + 1])


def interpolate_loglin(xs, ys, x):
    """Linear interpolation of y in log x (for quantities that may be small or zero)."""
    if x < xs[0] * (1 - 1e-12) or x > xs[-1] * (1 + 1e-12):
        return None
    lx = min(max(math.log(x), math.log(xs[0])), math.log(xs[-1]))
    for i in range(len(xs) - 1):
        a, b = math.log(xs[i]), math.log(xs[i + 1])
        if a <= lx <= b:
            t = (lx - a) / (b - a) if b > a else 0.0
            return (1 - t) * ys[i] + t * ys[i + 1]
    return ys[-1]


def misfit(xs, ys, k, m, c):
    """Sum over the paper's Gammas of (log eta_code(Gamma/c) - log(k Gamma^-m))^2, or None
    when a Gamma / c falls outside the curve."""
    total = 0.0
    for g in PAPER_GAMMAS:
        e = interpolate_loglog(xs, ys, g / c)
        if e is None:
            return None
        total += (math.log(e) - math.log(k * g ** -m)) ** 2
    return total


def fit_load_scale(xs, ys, k, m):
    """The c in [Gamma_max / x_max, Gamma_min / x_min] that minimises misfit: a grid in log c,
    then golden-section refinement around the best grid point. (c, misfit), or None."""
    lo = math.log(PAPER_GAMMAS[-1] / xs[-1])
    hi = math.log(PAPER_GAMMAS[0] / xs[0])
    if hi - lo < math.log(10.0) * (1 - 1e-9):
        return None  # the curve spans less than a decade beyond the window: c is not free
    n = 400
    grid = [lo + (hi - lo) * i / n for i in range(n + 1)]
    values = [misfit(xs, ys, k, m, math.exp(g)) for g in grid]
    best = min((v, i) for i, v in enumerate(values) if v is not None)[1]
    a = grid[max(best - 1, 0)]
    b = grid[min(best + 1, n)]
    golden = (math.sqrt(5) - 1) / 2
    for _ in range(60):
        c1 = b - golden * (b - a)
        c2 = a + golden * (b - a)
        if misfit(xs, ys, k, m, math.exp(c1)) <= misfit(xs, ys, k, m, math.exp(c2)):
            b = c2
        else:
            a = c1
    c = math.exp(0.5 * (a + b))
    return c, misfit(xs, ys, k, m, c)


def calibrate(points, k, m, draws=400, seed=1):
    """The calibration of c from points at load_scale 1 over Gamma: a dict of everything the
    report shows, or None when fewer than two points or the window does not fit."""
    rows = []
    for p in points:
        eta = average(p, "eta_r")
        if eta is None:
            continue
        x = param(p, "contact.shear_rate") / param(p, "contact.load_scale")
        rows.append((x, p, eta))
    rows.sort(key=lambda r: r[0])
    if len(rows) < 2:
        return None
    xs = [r[0] for r in rows]
    ys = [r[2][0] for r in rows]
    found = fit_load_scale(xs, ys, k, m)
    if found is None:
        return {"xs": xs, "rows": rows, "c": None}
    c, cost = found
    # A best c on the edge of the range the curve allows may have its optimum beyond it.
    edge = min(abs(math.log(c) - math.log(PAPER_GAMMAS[-1] / xs[-1])),
               abs(math.log(c) - math.log(PAPER_GAMMAS[0] / xs[0]))) < 1e-3
    rng = random.Random(seed)
    logs = []
    for _ in range(draws):
        drawn = [max(1e-6, r[2][0] + rng.gauss(0.0, r[2][1])) for r in rows]
        again = fit_load_scale(xs, drawn, k, m)
        if again is not None:
            logs.append(math.log10(again[0]))
    mean = sum(logs) / len(logs)
    spread = math.sqrt(sum((v - mean) ** 2 for v in logs) / max(1, len(logs) - 1))
    return {"xs": xs, "rows": rows, "c": c, "cost": cost, "log10_c_sd": spread, "edge": edge,
            "rms_log": math.sqrt(cost / len(PAPER_GAMMAS))}


# ---------------------------------------------------------------------------------------------
# Formatting


def g(value, digits=3):
    if value is None:
        return "-"
    if value == 0:
        return "0"
    text = "%.*g" % (digits, value)
    if "e+" in text and abs(value) < 1e6:
        text = "%d" % round(float(text))
    return text


def with_error(entry, digits=3):
    if entry is None:
        return "-"
    mean, err, drifting = entry
    return "%s +- %s%s" % (g(mean, digits), g(err, 2), " *" if drifting else "")


def markdown_table(head, rows):
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(out)


def wall_check(point):
    check = point["summary"].get("wall_stress_check", {})
    try:
        diff = check["eta_r"]["mean"] - check["wall_minus_reynolds"]["mean"]
        err = math.hypot(check["eta_r"]["stderr"], check["wall_minus_reynolds"]["stderr"])
    except (KeyError, TypeError):
        return "-"
    return "ok" if abs(diff) <= 2 * err + 1e-12 else "FAILS (%s +- %s)" % (g(diff), g(err))


def window(point):
    s = point["summary"]
    return "%s (%s-%s)" % (g(s.get("strain")), g(s.get("averaging", {}).get("from")),
                           g(s.get("strain")))


# ---------------------------------------------------------------------------------------------
# The report


class Report:
    def __init__(self, results, reference, figures):
        self.results = results
        self.figures = figures
        self.values = {}
        self.tables = {}
        self.plots = []  # (name, gnuplot script)
        self.power_law = {round(float(r["phi"]), 4): (float(r["k"]), float(r["m"]))
                          for r in read_reference(os.path.join(reference, "seed_power_law.csv"))}

    def study(self, name):
        return read_points(os.path.join(self.results, name))

    def calibration(self):
        points = self.study("calibration/phi010")
        k, m = self.power_law[0.1]
        cal = calibrate(points, k, m)
        v = self.values
        v["calibration.points"] = str(len(points))
        v["calibration.core_hours"] = g(sum(p["core_hours"] for p in points), 2)
        v["paper.k010"], v["paper.m010"] = g(k), g(m)
        rows = []
        for p in sorted(points, key=lambda p: param(p, "contact.shear_rate")):
            rows.append([g(param(p, "contact.shear_rate") / param(p, "contact.load_scale")),
                         window(p), with_error(average(p, "eta_r")),
                         with_error(average(p, "eta_contact")),
                         with_error(average(p, "mu_avg")),
                         with_error(average(p, "contacts_per_fiber")),
                         with_error(average(p, "N1")), with_error(average(p, "N2")),
                         g(average(p, "max_overlap")[0] if average(p, "max_overlap") else None),
                         wall_check(p), g(p["core_hours"], 2)])
        self.tables["calibration"] = markdown_table(
            ["Gamma / c", "strain (window)", "eta_r", "eta_contact", "mu_avg",
             "contacts per fiber", "N1", "N2", "max overlap / d", "wall check", "core-h"],
            rows) if rows else "(no finished point yet)"
        drifting = [p for p in points if (average(p, "eta_r") or (0, 0, False))[2]]
        v["calibration.drifting"] = (
            "none" if not drifting else ", ".join(
                g(param(p, "contact.shear_rate")) for p in drifting))
        if cal is None or cal["c"] is None:
            for key in ("calibration.rms_percent", "calibration.thinning_here",
                        "calibration.thinning_paper", "calibration.curve_range",
                        "calibration.c_value"):
                v[key] = "-"
            v["calibration.c"] = "not yet determined"
            v["calibration.verdict"] = (
                "The curve does not yet span the paper's three decades Gamma = 1-1000 with a "
                "decade to spare, so c is not yet free to move (%s finished points)."
                % len(points))
            self.tables["calibration_fit"] = "(not enough points)"
            return
        c = cal["c"]
        xs = cal["xs"]
        ys = [r[2][0] for r in cal["rows"]]
        mus = [(average(r[1], "mu_avg") or (0.0, 0, False))[0] for r in cal["rows"]]
        contact = [(average(r[1], "eta_contact") or (0.0, 0, False))[0] for r in cal["rows"]]
        v["calibration.c"] = "%s (log10 c = %s +- %s)" % (g(c), g(math.log10(c)),
                                                          g(cal["log10_c_sd"], 2))
        v["calibration.c_value"] = g(c)
        v["calibration.rms_percent"] = g(100 * (math.exp(cal["rms_log"]) - 1), 2)
        fit_rows = []
        ratios = []
        for gamma in PAPER_GAMMAS:
            x = gamma / c
            e = interpolate_loglog(xs, ys, x)
            paper = k * gamma ** -m
            ratios.append(e / paper)
            fit_rows.append([g(gamma), g(x), g(e), g(paper), "%+.0f %%" % (100 * (e / paper - 1)),
                             g(interpolate_loglin(xs, mus, x)),
                             g(interpolate_loglin(xs, contact, x))])
        self.tables["calibration_fit"] = markdown_table(
            ["Gamma", "Gamma / c", "eta_r here", "eta_r paper", "misfit", "mu_avg here",
             "eta_contact here"], fit_rows)
        thinning_here = fit_rows and (interpolate_loglog(xs, ys, 1.0 / c) /
                                      interpolate_loglog(xs, ys, 1000.0 / c))
        v["calibration.thinning_here"] = g(thinning_here)
        v["calibration.thinning_paper"] = g(1000.0 ** m)
        v["calibration.curve_range"] = "%s to %s" % (g(min(ys)), g(max(ys)))
        low, high = ratios[0], ratios[-1]
        if abs(low - 1) < 0.1 and abs(high - 1) < 0.1:
            verdict = "One c fits both ends of the paper's window within 10 %."
        else:
            parts = []
            if low < 0.9:
                parts.append("at Gamma = 1 this code's eta_r is %s %% below the paper's: the "
                             "curve's highest eta_r, %s at Gamma / c = %s, is %s the paper's %s"
                             % (g(100 * (1 - low), 2), g(max(ys)), g(xs[ys.index(max(ys))]),
                                "below" if max(ys) < k else "above", g(k)))
            if high > 1.1:
                floor = k * 1000.0 ** -m
                if min(ys) > floor:
                    parts.append("at Gamma = 1000 it is %s %% above: its lowest eta_r, %s, is "
                                 "above the paper's %s" % (g(100 * (high - 1), 2), g(min(ys)),
                                                          g(floor)))
                else:
                    parts.append("at Gamma = 1000 it is %s %% above: the curve reaches the "
                                 "paper's %s (it falls to %s) but only further along, since "
                                 "it thins more slowly than the paper's power law"
                                 % (g(100 * (high - 1), 2), g(floor), g(min(ys))))
            if low > 1.1:
                parts.append("at Gamma = 1 it is %s %% above the paper's" % g(100 * (low - 1), 2))
            if high < 0.9:
                parts.append("at Gamma = 1000 it is %s %% below the paper's"
                             % g(100 * (1 - high), 2))
            verdict = "No c fits the whole window within 10 %: " + "; ".join(parts) + "."
        if cal["edge"]:
            verdict += (" The best c lies on the edge of the range that the finished points "
                        "allow: points further along the curve may move it.")
        v["calibration.verdict"] = verdict
        self.plot_calibration(cal, k, m)

    def plot_calibration(self, cal, k, m):
        c = cal["c"]
        data = "\n".join("%r %r %r" % (r[0], r[2][0], r[2][1]) for r in cal["rows"])
        script = (
            "set terminal pngcairo size 800,560\nset output '%s'\n"
            "set logscale x\nset logscale y\nset grid\nset key top right\n"
            "set format x '10^{%%L}'\nset ytics (1, 1.5, 2, 3, 4, 5, 6, 8, 10)\n"
            "set xlabel 'Gamma / c'\nset ylabel 'eta_r'\n"
            "set title 'Calibration at phi 0.10, AR 16: this code (c = 1) and the paper read at "
            "Gamma / c, c = %s'\n"
            "$data << EOD\n%s\nEOD\n"
            "set xrange [%r:%r]\n"
            "plot $data using 1:2:3 with yerrorlines lw 2 title 'this code, eta_r', "
            "(x >= %r && x <= %r) ? %r * (x * %r) ** (-%r) : 1/0 lw 2 dt 2 "
            "title 'paper: %r Gamma^{-%r} at Gamma = c (Gamma / c)'\n"
            % ("calibration_phi010.png", g(c), data, cal["xs"][0] / 2, cal["xs"][-1] * 2,
               1.0 / c, 1000.0 / c, k, c, m, k, m))
        self.plots.append(("calibration_phi010.png", script))

    def findings(self):
        """The paper's findings against the results so far: each computed where the data
        exist, else 'not yet run'."""
        points = self.study("calibration/phi010")
        cal_rows = sorted(((param(p, "contact.shear_rate"), p) for p in points),
                          key=lambda r: r[0])

        def trend(name):
            vals = [(x, average(p, name)) for x, p in cal_rows if average(p, name)]
            if len(vals) < 3:
                return None
            falls = all(b[1][0] <= a[1][0] + 2 * math.hypot(a[1][1], b[1][1])
                        for a, b in zip(vals, vals[1:]))
            return falls, vals[0][1][0], vals[-1][1][0], vals[0][0], vals[-1][0]

        rows = []
        t = trend("eta_r")
        rows.append(["1", "eta_r falls with Gamma and plateaus",
                     "-" if t is None else ("yes" if t[0] else "no") +
                     " at phi 0.10 (calibration): eta_r %s at Gamma / c = %s to %s at %s"
                     % (g(t[1]), g(t[3]), g(t[2]), g(t[4]))])
        t = trend("mu_avg")
        rows.append(["3", "mu_avg falls with Gamma",
                     "-" if t is None else ("yes" if t[0] else "no") +
                     ": mu_avg %s at Gamma / c = %s to %s at %s" % (g(t[1]), g(t[3]), g(t[2]),
                                                                      g(t[4]))])
        t = trend("end_to_end")
        rows.append(["7", "end-to-end distance rises with Gamma",
                     "-" if t is None else ("no: it does not rise" if t[0] and t[2] < t[1] else
                                            "yes or flat") +
                     " (%s at Gamma / c = %s, %s at %s)" % (g(t[1], 4), g(t[3]), g(t[2], 4),
                                                            g(t[4]))])
        others = {"2": "k and m rise with phi", "4": "constant mu: eta_r independent of Gamma",
                  "5": "contact stress dominates for phi > 5 %", "6": "contacts grow with phi",
                  "8": "orbit constant grows with phi", "9": "phi_m falls with AR, beta = 1",
                  "10": "phi_m falls with roughness", "11": "eta_r rises with B",
                  "12": "N1 > 0 > N2, |N2| < |N1|, both fall with B",
                  "13": "N1 rises with roughness, N2 flat",
                  "14": "phi / phi_m collapses eta_r"}
        for number, text in others.items():
            rows.append([number, text, "not yet run (its study has no committed point)"])
        rows.sort(key=lambda r: int(r[0]))
        self.tables["findings"] = markdown_table(["#", "paper", "here"], rows)

    def studies_status(self):
        rows = []
        base = self.results
        for root, dirs, files in sorted(os.walk(base)):
            if "sweep.toml" in files:
                points = read_points(root)
                rows.append([os.path.relpath(root, base), str(len(points)),
                             g(sum(p["core_hours"] for p in points), 2)])
        self.tables["studies"] = markdown_table(["study", "finished points", "core-hours"],
                                                rows) if rows else "(none)"

    def build(self):
        self.calibration()
        self.findings()
        self.studies_status()

    def fill(self, template):
        unknown = []

        def replace(match):
            key = match.group(1).strip()
            if key.startswith("table:"):
                name = key[len("table:"):]
                if name in self.tables:
                    return self.tables[name]
            elif key in self.values:
                return self.values[key]
            unknown.append(key)
            return match.group(0)

        text = re.sub(r"\{\{([^}]+)\}\}", replace, template)
        return text, unknown

    def draw(self):
        if shutil.which("gnuplot") is None:
            print("report: gnuplot not found: figures not drawn", file=sys.stderr)
            return
        os.makedirs(self.figures, exist_ok=True)
        for name, script in self.plots:
            path = os.path.join(self.figures, name)
            tmp = path + ".tmp.png"
            script = script.replace("set output '%s'" % name, "set output '%s'" % tmp)
            done = subprocess.run(["gnuplot"], input=script, text=True, capture_output=True)
            if done.returncode != 0:
                raise SystemExit("report: gnuplot failed on %s: %s" % (name, done.stderr))
            os.replace(tmp, path)


def main(argv):
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(here)
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--results", default=os.path.join(root, "results"))
    ap.add_argument("--template", default=os.path.join(root, "docs", "reproduction.in.md"))
    ap.add_argument("--out", default=os.path.join(root, "docs", "reproduction.md"))
    ap.add_argument("--figures", default=os.path.join(root, "docs", "figures"))
    ap.add_argument("--reference", default=os.path.join(root, "docs", "reference"))
    ap.add_argument("--check", action="store_true", help="write nothing; fail on an error")
    args = ap.parse_args(argv)
    report = Report(args.results, args.reference, args.figures)
    report.build()
    with open(args.template) as f:
        text, unknown = report.fill(f.read())
    if unknown:
        print("report: unknown placeholders: " + ", ".join(sorted(set(unknown))),
              file=sys.stderr)
        return 1
    text = ("<!-- Generated by tools/report.py from results/ and %s: edit the template, "
            "then run tools/report.py. -->\n" % os.path.relpath(args.template, root)) + text
    if args.check:
        current = open(args.out).read() if os.path.isfile(args.out) else None
        if current != text:
            print("report: %s is not what the results give: run tools/report.py" % args.out,
                  file=sys.stderr)
            return 1
        print("report: %d values, %d tables, %d figures: %s is up to date"
              % (len(report.values), len(report.tables), len(report.plots), args.out))
        return 0
    tmp = args.out + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, args.out)
    report.draw()
    print("report: wrote %s (%d figures)" % (args.out, len(report.plots)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
